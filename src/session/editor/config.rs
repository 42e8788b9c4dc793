//! How an editor starts: what the last run left ([`Resume`]) and what the
//! caller gives it ([`EditorConfig`]: the input and preset asked for, a
//! waker, the GPU preview, the preview's settings).

use std::path::PathBuf;
use std::sync::Arc;

use super::{InputSource, Playback};
use crate::session::{GpuPreview, Overlay, PresetRef, Renderer, Waker};

/// What the last run left, to go on from (the GUI persists it).
#[derive(Debug, Clone, PartialEq)]
pub struct Resume {
    /// The simulation that was open.
    pub input: InputSource,
    pub preset: PresetRef,
    /// The values as preset TOML, so unsaved tweaks survive a restart.
    pub values: Option<String>,
    pub playback: Playback,
}

impl Default for Resume {
    fn default() -> Self {
        Self {
            input: InputSource::Default,
            preset: PresetRef::Builtin(crate::scenes::DEFAULT_PRESET.into()),
            values: None,
            playback: Playback::default(),
        }
    }
}

/// How an editor starts.
#[derive(Clone)]
pub struct EditorConfig {
    /// What the last run left; `None`: a fresh start (the first simulation
    /// opened starts at its showcase frame).
    pub resume: Option<Resume>,
    /// The simulation to open (default: the last one, else the embedded scene).
    pub input: Option<InputSource>,
    /// A preset name or file (default: the last one), see [`preset_argument`](super::preset_argument).
    pub preset: Option<String>,
    /// Where built-in scenes are simulated to.
    pub cache_dir: PathBuf,
    /// Called from background threads whenever there is something to poll.
    pub waker: Waker,
    /// The GPU preview renderers, and their adapter's name and whether it
    /// is hardware (not a software rasteriser).
    pub gpu: Option<GpuPreview>,
    pub gpu_adapter: Option<(String, bool)>,
    pub overlay: Overlay,
    /// The preview's resolution relative to the screen's (0.1 to 1).
    pub preview_scale: f32,
    /// The preview renderer picked; `None`: automatic.
    pub renderer: Option<Renderer>,
    /// The memory budget of the visual state, in MiB.
    pub state_memory_mb: usize,
}

impl EditorConfig {
    /// A fresh start on the default input, simulating scenes into `cache_dir`.
    pub fn new(cache_dir: PathBuf) -> Self {
        Self {
            resume: None,
            input: None,
            preset: None,
            cache_dir,
            waker: Arc::new(|| {}),
            gpu: None,
            gpu_adapter: None,
            overlay: Overlay::default(),
            preview_scale: 1.0,
            renderer: None,
            state_memory_mb: crate::state::DEFAULT_STATE_BUDGET >> 20,
        }
    }
}
