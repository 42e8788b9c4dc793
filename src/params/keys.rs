//! Keyframed parameters: any parameter of the table can hold values at
//! frames (its keys) instead of one value for the whole sequence. Between
//! two keys the value is interpolated — held (`constant`), straight
//! (`linear`) or eased in and out (`smooth`) — and before the first key
//! and after the last it holds. Keys are by frame number, the numbers in
//! the frame files' names that the timeline and `--frames` show.
//!
//! A [`Params`] carries its keys; [`Params::at_frame`] gives the plain
//! values of one frame. Every stage reads a frame's values that way: the
//! state machine steps each frame with that frame's state parameters, the
//! fields and the image of a frame take its shape and look parameters.

use std::collections::BTreeMap;

use super::table::{Params, spec};
use super::value::{ParamGroup, ParamKind, ParamValue, Rgba};

/// How a track's value goes from one key to the next.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// The key's value holds until the next key.
    Constant,
    /// A straight line between the keys (in the logarithm for a
    /// parameter whose slider is logarithmic).
    #[default]
    Linear,
    /// Eased in and out (smoothstep): the value leaves and reaches each
    /// key with zero slope, and never overshoots the keys.
    Smooth,
}

impl Interpolation {
    pub const ALL: [Interpolation; 3] = [
        Interpolation::Constant,
        Interpolation::Linear,
        Interpolation::Smooth,
    ];
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Constant => "constant",
            Interpolation::Linear => "linear",
            Interpolation::Smooth => "smooth",
        }
    }
    pub fn parse(text: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|i| i.name() == text)
    }
}

/// The keys of one parameter: values at frame numbers.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Track {
    pub interpolation: Interpolation,
    pub keys: BTreeMap<i64, ParamValue>,
}

impl Track {
    /// The value at frame `number` of a parameter of `kind`; `None` for a
    /// track without keys.
    pub fn value_at(&self, number: i64, kind: &ParamKind) -> Option<ParamValue> {
        let before = self.keys.range(..=number).next_back();
        let after = self.keys.range(number..).next();
        match (before, after) {
            (None, None) => None,
            (Some((_, &v)), None) | (None, Some((_, &v))) => Some(v),
            (Some((&a, &va)), Some((&b, &vb))) => {
                if a == b {
                    return Some(va);
                }
                // (In f64: frame numbers from a file may be any i64.)
                let t = (number as f64 - a as f64) / (b as f64 - a as f64);
                let t = match self.interpolation {
                    Interpolation::Constant => return Some(va),
                    Interpolation::Linear => t,
                    Interpolation::Smooth => t * t * (3.0 - 2.0 * t),
                };
                Some(between(va, vb, t, kind))
            }
        }
    }
}

/// The value a fraction `t` of the way from `a` to `b`: numbers and
/// colours blend, toggles and choices hold `a` until the next key.
fn between(a: ParamValue, b: ParamValue, t: f64, kind: &ParamKind) -> ParamValue {
    let mix = |x: f64, y: f64| x + (y - x) * t;
    match (a, b) {
        (ParamValue::Float(x), ParamValue::Float(y)) => {
            let logarithmic = matches!(
                kind,
                ParamKind::Float {
                    logarithmic: true,
                    ..
                }
            );
            if logarithmic && x > 0.0 && y > 0.0 {
                ParamValue::Float(mix((x as f64).ln(), (y as f64).ln()).exp() as f32)
            } else {
                ParamValue::Float(mix(x as f64, y as f64) as f32)
            }
        }
        (ParamValue::Int(x), ParamValue::Int(y)) => {
            ParamValue::Int(mix(x as f64, y as f64).round() as i64)
        }
        (ParamValue::Color(x), ParamValue::Color(y)) => {
            let mut c = [0u8; 4];
            for (i, c) in c.iter_mut().enumerate() {
                *c = mix(x.0[i] as f64, y.0[i] as f64).round().clamp(0.0, 255.0) as u8;
            }
            ParamValue::Color(Rgba(c))
        }
        (ParamValue::Vec3(x), ParamValue::Vec3(y)) => ParamValue::Vec3(std::array::from_fn(|i| {
            mix(x[i] as f64, y[i] as f64) as f32
        })),
        _ => a,
    }
}

/// Every keyed parameter's track, by key.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Keys {
    tracks: BTreeMap<&'static str, Track>,
}

/// Why a key is not taken.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KeyError {
    #[error("unknown parameter `{0}`")]
    UnknownParameter(String),
    #[error("`{key}` at frame {frame}: {error}")]
    Value {
        key: String,
        frame: i64,
        error: super::ParamError,
    },
}

impl Keys {
    pub fn is_empty(&self) -> bool {
        self.tracks.is_empty()
    }
    /// The keyed parameters' tracks, by key.
    pub fn tracks(&self) -> impl Iterator<Item = (&'static str, &Track)> {
        self.tracks.iter().map(|(k, t)| (*k, t))
    }
    pub fn track(&self, key: &str) -> Option<&Track> {
        self.tracks.get(key)
    }
    /// Whether parameter `key` has keys.
    pub fn is_keyed(&self, key: &str) -> bool {
        self.tracks.contains_key(key)
    }
    /// Whether parameter `key` has a key at frame `number`.
    pub fn has_key(&self, key: &str, number: i64) -> bool {
        self.tracks
            .get(key)
            .is_some_and(|t| t.keys.contains_key(&number))
    }
    /// Whether a parameter of `group` is keyed.
    pub fn keys_group(&self, group: ParamGroup) -> bool {
        self.tracks
            .keys()
            .any(|k| spec(k).is_some_and(|s| s.group == group))
    }
    /// The frame numbers that hold a key of any parameter, ascending.
    pub fn frames(&self) -> Vec<i64> {
        let mut frames: Vec<i64> = self
            .tracks
            .values()
            .flat_map(|t| t.keys.keys().copied())
            .collect();
        frames.sort_unstable();
        frames.dedup();
        frames
    }

    /// Keys `value` for parameter `key` at frame `number` (a track made
    /// where there is none), checking the value against the table.
    pub fn set(&mut self, key: &str, number: i64, value: ParamValue) -> Result<(), KeyError> {
        let spec = spec(key).ok_or_else(|| KeyError::UnknownParameter(key.to_string()))?;
        let value = spec.kind.check(value).map_err(|error| KeyError::Value {
            key: key.to_string(),
            frame: number,
            error,
        })?;
        let value = match (spec.kind, value) {
            (ParamKind::Float { .. }, ParamValue::Int(v)) => ParamValue::Float(v as f32),
            (_, v) => v,
        };
        self.tracks
            .entry(spec.key)
            .or_default()
            .keys
            .insert(number, value);
        Ok(())
    }

    /// Removes the key of `key` at frame `number`; the track goes with
    /// its last key. Returns the value the key held.
    pub fn remove(&mut self, key: &str, number: i64) -> Option<ParamValue> {
        let track = self.tracks.get_mut(key)?;
        let value = track.keys.remove(&number);
        if track.keys.is_empty() {
            self.tracks.remove(key);
        }
        value
    }

    /// Removes every key of `key`; returns its track.
    pub fn clear_track(&mut self, key: &str) -> Option<Track> {
        self.tracks.remove(key)
    }

    /// Moves the key of `key` at frame `from` to frame `to` (a key already
    /// at `to` is replaced). False when there is no key at `from`.
    pub fn move_key(&mut self, key: &str, from: i64, to: i64) -> bool {
        let Some(track) = self.tracks.get_mut(key) else {
            return false;
        };
        let Some(value) = track.keys.remove(&from) else {
            return false;
        };
        track.keys.insert(to, value);
        true
    }

    /// Sets how the track of `key` interpolates; false when it has no keys.
    pub fn set_interpolation(&mut self, key: &str, interpolation: Interpolation) -> bool {
        match self.tracks.get_mut(key) {
            Some(track) => {
                track.interpolation = interpolation;
                true
            }
            None => false,
        }
    }

    /// Puts a whole track in (a preset's), replacing any.
    pub(crate) fn insert_track(&mut self, key: &'static str, track: Track) {
        if track.keys.is_empty() {
            self.tracks.remove(key);
        } else {
            self.tracks.insert(key, track);
        }
    }

    /// The tracks of one group's parameters.
    pub fn of_group(&self, group: ParamGroup) -> Keys {
        Keys {
            tracks: self
                .tracks
                .iter()
                .filter(|(k, _)| spec(k).is_some_and(|s| s.group == group))
                .map(|(k, t)| (*k, t.clone()))
                .collect(),
        }
    }
}

impl Params {
    /// The values of frame `number`: every keyed parameter at its value
    /// there, the rest as they are; the result holds no keys.
    pub fn at_frame(&self, number: i64) -> Params {
        let mut p = self.clone();
        p.keys = Keys::default();
        for (key, track) in self.keys.tracks() {
            let Some(spec) = spec(key) else { continue };
            if let Some(value) = track.value_at(number, &spec.kind) {
                // Keys were checked against the table when they were set.
                let ok = p.set(key, value).is_ok();
                debug_assert!(ok, "key of {key} out of its range");
            }
        }
        p
    }

    /// [`at_frame`](Self::at_frame) without a copy where nothing is keyed.
    pub fn resolved(&self, number: i64) -> std::borrow::Cow<'_, Params> {
        if self.keys.is_empty() {
            std::borrow::Cow::Borrowed(self)
        } else {
            std::borrow::Cow::Owned(self.at_frame(number))
        }
    }

    /// The value of `key` at frame `number` (its keys', or its own).
    pub fn value_at(&self, key: &str, number: i64) -> Option<ParamValue> {
        let spec = spec(key)?;
        self.keys
            .track(key)
            .and_then(|t| t.value_at(number, &spec.kind))
            .or_else(|| self.get(key))
    }

    /// Sets `key` as an editor's control does at frame `number`: a keyed
    /// parameter gets a key there, any other its one value.
    pub fn set_at(&mut self, key: &str, number: i64, value: ParamValue) -> Result<(), KeyError> {
        if self.keys.is_keyed(key) {
            self.keys.set(key, number, value)
        } else {
            self.set(key, value).map_err(|error| KeyError::Value {
                key: key.to_string(),
                frame: number,
                error,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sequence::Dimension;

    fn keyed(interpolation: Interpolation) -> Params {
        let mut p = Params::defaults(Dimension::Two);
        p.keys
            .set("kappa_star", 10, ParamValue::Float(2.0))
            .unwrap();
        p.keys
            .set("kappa_star", 20, ParamValue::Float(8.0))
            .unwrap();
        p.keys.set_interpolation("kappa_star", interpolation);
        p
    }

    #[test]
    fn values_hold_outside_the_keys_and_blend_between() {
        let p = keyed(Interpolation::Linear);
        assert_eq!(p.at_frame(1).kappa_star, 2.0);
        assert_eq!(p.at_frame(10).kappa_star, 2.0);
        assert_eq!(p.at_frame(15).kappa_star, 5.0);
        assert_eq!(p.at_frame(20).kappa_star, 8.0);
        assert_eq!(p.at_frame(99).kappa_star, 8.0);
        assert!(p.at_frame(15).keys.is_empty());
        let c = keyed(Interpolation::Constant);
        assert_eq!(c.at_frame(19).kappa_star, 2.0);
        assert_eq!(c.at_frame(20).kappa_star, 8.0);
        let s = keyed(Interpolation::Smooth);
        assert_eq!(s.at_frame(15).kappa_star, 5.0);
        // Eased: slower than linear near the keys, never past them.
        assert!(s.at_frame(11).kappa_star < p.at_frame(11).kappa_star);
        assert!(s.at_frame(19).kappa_star > p.at_frame(19).kappa_star);
        for f in 10..=20 {
            let k = s.at_frame(f).kappa_star;
            assert!((2.0..=8.0).contains(&k), "{f}: {k}");
        }
    }

    #[test]
    fn keys_at_the_ends_of_the_frame_numbers_do_not_overflow() {
        let mut p = Params::defaults(Dimension::Two);
        p.keys
            .set("kappa_star", i64::MIN, ParamValue::Float(2.0))
            .unwrap();
        p.keys
            .set("kappa_star", i64::MAX, ParamValue::Float(8.0))
            .unwrap();
        let k = p.at_frame(0).kappa_star;
        assert!((4.9..=5.1).contains(&k), "{k}");
    }

    #[test]
    fn kinds_blend_as_they_can() {
        let mut p = Params::defaults(Dimension::Two);
        let k = &mut p.keys;
        k.set("water_fill", 0, ParamValue::Color(Rgba::rgb(0, 0, 0)))
            .unwrap();
        k.set("water_fill", 10, ParamValue::Color(Rgba::rgb(200, 100, 50)))
            .unwrap();
        k.set("bubbles_enabled", 0, ParamValue::Bool(false))
            .unwrap();
        k.set("bubbles_enabled", 10, ParamValue::Bool(true))
            .unwrap();
        k.set("history_frames", 0, ParamValue::Int(2)).unwrap();
        k.set("history_frames", 10, ParamValue::Int(6)).unwrap();
        k.set("camera_distance", 0, ParamValue::Float(1.0)).unwrap();
        k.set("camera_distance", 10, ParamValue::Float(4.0))
            .unwrap();
        let q = p.at_frame(5);
        assert_eq!(q.water_fill, Rgba::rgb(100, 50, 25));
        assert!(!q.bubbles_enabled, "a toggle holds until its next key");
        assert!(p.at_frame(10).bubbles_enabled);
        assert_eq!(q.history_frames, 4);
        // A logarithmic slider's parameter blends in its logarithm.
        assert!(
            (q.camera_distance - 2.0).abs() < 1e-5,
            "{}",
            q.camera_distance
        );
    }

    #[test]
    fn keys_are_checked_moved_and_removed() {
        let mut p = keyed(Interpolation::Linear);
        let e = p
            .keys
            .set("kappa_star", 30, ParamValue::Float(99.0))
            .unwrap_err();
        assert!(e.to_string().contains("kappa_star") && e.to_string().contains("30"));
        assert!(p.keys.set("nope", 1, ParamValue::Float(1.0)).is_err());
        assert!(p.keys.move_key("kappa_star", 20, 30));
        assert_eq!(p.at_frame(20).kappa_star, 5.0);
        assert!(!p.keys.move_key("kappa_star", 20, 31));
        assert_eq!(p.keys.frames(), vec![10, 30]);
        // A keyed parameter's control sets a key; another its value.
        p.set_at("kappa_star", 15, ParamValue::Float(4.0)).unwrap();
        assert!(p.keys.has_key("kappa_star", 15));
        p.set_at("contour_width", 15, ParamValue::Float(3.0))
            .unwrap();
        assert_eq!(p.contour_width, 3.0);
        assert_eq!(
            p.keys.remove("kappa_star", 10),
            Some(ParamValue::Float(2.0))
        );
        p.keys.remove("kappa_star", 15);
        p.keys.remove("kappa_star", 30);
        assert!(p.keys.is_empty());
    }
}
