//! Playback: plain data changed through [`PlaybackCommand`]s and advanced
//! by the time the caller gives (the editor never reads a clock, so a test
//! drives it frame by frame).

/// Playback is plain data, changed through [`Playback::apply`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Playback {
    /// Index of the frame to show (0-based).
    pub frame: usize,
    pub playing: bool,
    pub looping: bool,
    pub fps: f32,
    #[serde(skip)]
    pub accumulated_secs: f64,
}

impl Default for Playback {
    fn default() -> Self {
        Self {
            frame: 0,
            playing: false,
            looping: true,
            fps: 25.0,
            accumulated_secs: 0.0,
        }
    }
}

/// What the user asked of the timeline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlaybackCommand {
    TogglePlay,
    Play,
    Pause,
    Step(i64),
    Home,
    End,
    Seek(usize),
    SetLooping(bool),
    /// Frames per second of playback (kept within 0.1 to 1000).
    SetFps(f32),
}

impl Playback {
    pub fn apply(&mut self, command: PlaybackCommand, frames: usize) {
        let last = frames.saturating_sub(1);
        match command {
            PlaybackCommand::TogglePlay => {
                let play = !self.playing;
                self.apply(
                    if play {
                        PlaybackCommand::Play
                    } else {
                        PlaybackCommand::Pause
                    },
                    frames,
                );
            }
            PlaybackCommand::Play if self.playing => {}
            PlaybackCommand::Play => {
                if self.frame >= last && !self.looping {
                    self.frame = 0;
                }
                self.playing = true;
                self.accumulated_secs = 0.0;
            }
            PlaybackCommand::Pause => {
                self.playing = false;
                self.accumulated_secs = 0.0;
            }
            PlaybackCommand::Step(d) => {
                self.playing = false;
                self.frame = (self.frame as i64 + d).clamp(0, last as i64) as usize;
            }
            PlaybackCommand::Home => self.frame = 0,
            PlaybackCommand::End => self.frame = last,
            PlaybackCommand::Seek(k) => self.frame = k.min(last),
            PlaybackCommand::SetLooping(looping) => self.looping = looping,
            PlaybackCommand::SetFps(fps) if fps.is_finite() => self.fps = fps.clamp(0.1, 1000.0),
            PlaybackCommand::SetFps(_) => {}
        }
    }

    /// Advances by the elapsed time while playing; playback waits at the
    /// last ready frame while the state is still being computed.
    pub fn advance(&mut self, dt_secs: f64, frames: usize, ready: usize) {
        if !self.playing || frames == 0 {
            return;
        }
        self.accumulated_secs += dt_secs;
        let step = 1.0 / self.fps.max(0.1) as f64;
        while self.accumulated_secs >= step {
            self.accumulated_secs -= step;
            if self.frame + 1 >= frames {
                if self.looping && ready >= frames {
                    self.frame = 0;
                } else {
                    self.playing = self.looping;
                    self.accumulated_secs = 0.0;
                    break;
                }
            } else if self.frame + 1 < ready.max(1) {
                self.frame += 1;
            } else {
                self.accumulated_secs = 0.0; // wait for the state to catch up
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn playback_steps_loops_and_waits_for_the_state() {
        let mut p = Playback {
            fps: 10.0,
            ..Default::default()
        };
        p.apply(PlaybackCommand::TogglePlay, 5);
        p.advance(0.35, 5, 5);
        assert_eq!(p.frame, 3);
        p.advance(0.2, 5, 5);
        assert_eq!(p.frame, 0, "loops back");
        p.advance(0.5, 5, 2);
        assert_eq!(p.frame, 1, "waits at the last ready frame");
        p.apply(PlaybackCommand::Step(-3), 5);
        assert_eq!(p.frame, 0);
        assert!(!p.playing);
        p.apply(PlaybackCommand::End, 5);
        assert_eq!(p.frame, 4);
        p.looping = false;
        p.apply(PlaybackCommand::TogglePlay, 5);
        assert_eq!(p.frame, 0, "playing from the end restarts");
        p.apply(PlaybackCommand::TogglePlay, 5);
        assert!(!p.playing, "toggles back to paused");
    }
}
