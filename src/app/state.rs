//! The workbench's resources and components: the running session, playback, the recorded
//! history, the view, and the entities (particle set, tool, probes).

use crate::io::Frame;
use crate::recording::Recording;
use crate::scenario::LoadedScenario;
use crate::workbench::camera::OrbitCamera;
use crate::workbench::fields::Field;
use crate::workbench::probes::Probe;
use crate::workbench::timeline::Timeline;
use crate::workbench::worker::{Engine, EngineChoice, Worker};
use bevy::prelude::*;
use glam::DVec3;
use std::time::Instant;

/// What the workbench was opened with.
#[derive(Resource, Clone)]
pub struct Options {
    pub loaded: LoadedScenario,
    pub field: Field,
    /// Solver steps requested per frame.
    pub substeps: u32,
    /// Memory for kept frames before they spill to disk (bytes).
    pub frame_budget: usize,
    /// Show the side panel and plots (the screenshot can leave them out).
    pub panel: bool,
    /// Start playing at once.
    pub autoplay: bool,
    /// Capture the window to this PNG after this many frames, report the frame rate and
    /// quit (a look at the real window, e.g. under Xvfb).
    pub capture: Option<(std::path::PathBuf, u32)>,
    /// The solver's back end: auto (the CPU on a software adapter), CPU or GPU.
    pub engine: EngineChoice,
}

/// A message shown in the panel: information or an error.
#[derive(Clone, Debug)]
pub struct Notice {
    pub text: String,
    pub error: bool,
}

/// The scenario being simulated and its worker.
#[derive(Resource)]
pub struct Session {
    pub loaded: LoadedScenario,
    pub worker: Option<Worker>,
    /// Set once the worker reports ready.
    pub info: Option<RunInfo>,
    /// Restart the worker on the next frame (a reset or an applied change).
    pub restart: bool,
    /// The worker stopped on a failure; it stays stopped until a reset or an applied change.
    pub halted: bool,
    pub notice: Option<Notice>,
    /// Probes placed so far (labels P1, P2, ...).
    pub probes_placed: usize,
    /// Counts tool changes, so the renderer uploads a tool once.
    pub generation: u64,
    /// Counts writes to the display buffer, so the viewport is redrawn only when it changed.
    pub display_version: u64,
    /// The back end asked for (the panel can change it; a change restarts the cut).
    pub engine: EngineChoice,
    /// While a preview runs: the scenario at full resolution, to go back to.
    pub full_resolution: Option<LoadedScenario>,
    /// A built-in asked for once over unapplied edits (a second click opens it).
    pub discard_asked: Option<&'static str>,
}

#[derive(Clone, Debug)]
pub struct RunInfo {
    pub particles: usize,
    pub origin: DVec3,
    pub dim: u32,
    pub spacing: f64,
    pub end_time: f64,
    pub backend: String,
    pub engine: Engine,
    /// The particles' box at the start (display space), which an automatic view fits.
    pub start_bounds: (Vec3, Vec3),
}

impl Session {
    pub fn notify(&mut self, text: impl Into<String>, error: bool) {
        self.notice = Some(Notice {
            text: text.into(),
            error,
        });
    }
}

/// Play, pause, single step, sub-steps, scrubbing and the measured rates.
#[derive(Resource)]
pub struct Playback {
    pub playing: bool,
    pub substeps: u32,
    /// Requests with the worker (up to two while playing, so that it never waits for a frame).
    pub in_flight: u32,
    pub step_once: bool,
    pub finished: bool,
    /// Stop at this step and keep a frame of it (headless screenshots).
    pub stop_at: Option<u64>,
    /// The timeline frame shown instead of the live state.
    pub scrub: Option<usize>,
    pub time: f64,
    pub step: u64,
    /// Solver steps per wall second and simulated seconds per wall second (while playing).
    pub steps_per_s: f64,
    pub sim_per_wall: f64,
    /// Frames per second of the UI.
    pub fps: f64,
    pub(crate) rate_window: Option<(Instant, u64, f64)>,
}

impl Playback {
    pub fn new(substeps: u32, playing: bool) -> Self {
        Playback {
            playing,
            substeps,
            in_flight: 0,
            step_once: false,
            finished: false,
            stop_at: None,
            scrub: None,
            time: 0.0,
            step: 0,
            steps_per_s: 0.0,
            sim_per_wall: 0.0,
            fps: 0.0,
            rate_window: None,
        }
    }
}

/// What the run has produced: force history, kept frames, the frame shown, a recording.
#[derive(Resource)]
pub struct History {
    pub time: Vec<f64>,
    /// Cutting (x) and normal (y) force on the tool (N).
    pub force: Vec<[f64; 2]>,
    /// Tool reference position at each time (m), so a scrubbed frame shows the tool where it
    /// was.
    pub tool: Vec<DVec3>,
    pub timeline: Timeline,
    /// The newest kept frame (live) — colour range, histogram and picking use it.
    pub latest: Option<Frame>,
    /// The frame the slider shows while scrubbing.
    pub scrubbed: Option<Frame>,
    pub recording: Option<Recording>,
}

impl History {
    pub fn shown(&self) -> Option<&Frame> {
        self.scrubbed.as_ref().or(self.latest.as_ref())
    }

    /// The tool position at time `t` (the last recorded at or before it).
    pub fn tool_at(&self, t: f64) -> Option<DVec3> {
        let k = self.time.partition_point(|&x| x <= t);
        self.tool.get(k.checked_sub(1)?).copied()
    }
}

/// The view: coloured field, camera, viewport image, colour range.
#[derive(Resource)]
pub struct ViewState {
    pub field: Field,
    pub camera: Option<OrbitCamera>,
    /// The viewport image, its egui texture and size in pixels.
    pub image: Option<(Handle<Image>, bevy_egui::egui::TextureId, [u32; 2])>,
    /// Colour range (SI) of the shown frame.
    pub range: (f64, f64),
    pub histogram: Vec<u32>,
    /// The display buffer needs the field rewritten (field changed).
    pub redisplay: bool,
    /// A click in the viewport places a probe (otherwise clicks only navigate).
    pub probe_mode: bool,
    /// The histogram's counts on a log scale.
    pub log_histogram: bool,
    /// The plots in windows of their own (the others share the strip under the viewport).
    pub plot_windows: Vec<super::plots::PlotKind>,
    /// The colour map (an index into `fields::COLOUR_MAPS`).
    pub colour_map: usize,
    /// A colour range the user fixed (SI), kept whatever the frame shown.
    pub range_lock: Option<(f64, f64)>,
    /// The camera is a fit the user has not moved since (refitted when the viewport's shape
    /// changes).
    pub camera_auto: bool,
}

/// The particle set: drawn from its display buffer on the GPU.
#[derive(Component)]
pub struct ParticleSet {
    pub display: wgpu::Buffer,
    pub particles: u32,
    /// The display buffer's first `drawn` entries are drawn: the visible shell of a large
    /// 3-D set ([`crate::workbench::shell`]), all particles otherwise.
    pub drawn: u32,
}

/// The tool: triangles relative to its reference point, moved by the entity's translation
/// (display space).
#[derive(Component)]
pub struct ToolBody {
    pub vertices: std::sync::Arc<Vec<Vec3>>,
    pub generation: u64,
}

/// A probe: follows its particle (translation, display space) and records its history.
#[derive(Component)]
pub struct ProbeMarker {
    pub probe: Probe,
    /// Number shown next to the marker and in the plots.
    pub label: usize,
}
