//! The workbench headless: the same app, drawn into an image render target with no window and
//! no winit (the externally driven pattern of Bevy 0.19's examples), so it runs on lavapipe
//! with no X server. `swarf screenshot` writes a PNG; `swarf bench --ui` measures frames per
//! second of the full UI while the simulation runs.

use super::state::{History, Playback, Session};

use super::{add_workbench, Options};
use bevy::app::SubApps;
use bevy::asset::RenderAssetUsages;
use bevy::camera::RenderTarget;
use bevy::prelude::*;
use bevy::render::render_resource::{
    Extent3d, PollType, TextureDimension, TextureFormat, TextureUsages,
};
use bevy::render::renderer::RenderDevice;
use bevy::render::view::screenshot::{save_to_disk, Screenshot};
use bevy::render::RenderPlugin;
use bevy::window::ExitCondition;
use bevy_egui::{EguiGlobalSettings, PrimaryEguiContext};
use std::path::Path;
use std::time::{Duration, Instant};

struct Headless {
    apps: SubApps,
    target: Handle<Image>,
}

impl Headless {
    fn new(options: Options, width: u32, height: u32) -> Result<Self, String> {
        // Bevy panics when it finds no adapter; ask first and say how to get one.
        crate::sim::gpu::GpuContext::new().map_err(|e| e.to_string())?;
        let mut app = App::new();
        app.add_plugins(
            DefaultPlugins
                .set(WindowPlugin {
                    primary_window: None,
                    exit_condition: ExitCondition::DontExit,
                    ..default()
                })
                .set(RenderPlugin {
                    synchronous_pipeline_compilation: true,
                    ..default()
                })
                .disable::<bevy::winit::WinitPlugin>(),
        );
        add_workbench(&mut app, options);
        app.world_mut()
            .resource_mut::<EguiGlobalSettings>()
            .auto_create_primary_context = false;
        app.finish();
        app.cleanup();
        let mut apps: SubApps = std::mem::take(app.sub_apps_mut());
        let world = apps.main.world_mut();
        let mut image = Image::new_uninit(
            Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            TextureDimension::D2,
            TextureFormat::Rgba8UnormSrgb,
            RenderAssetUsages::RENDER_WORLD,
        );
        image.texture_descriptor.usage |= TextureUsages::RENDER_ATTACHMENT;
        let target = world.resource_mut::<Assets<Image>>().add(image);
        world.spawn((
            Camera2d,
            Camera {
                clear_color: ClearColorConfig::Custom(Color::srgb(0.06, 0.07, 0.09)),
                ..default()
            },
            RenderTarget::from(target.clone()),
            bevy::render::view::Msaa::Off,
            PrimaryEguiContext,
        ));
        Ok(Headless { apps, target })
    }

    fn pump(&mut self) -> Result<(), String> {
        self.apps.update();
        self.apps
            .main
            .world()
            .resource::<RenderDevice>()
            .wgpu_device()
            .poll(PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map(|_| ())
            .map_err(|e| format!("GPU wait failed: {e}"))
    }

    fn world(&self) -> &World {
        self.apps.main.world()
    }

    /// The cut's end time (s), once the solver has started (0 before).
    fn end_time(&self) -> f64 {
        self.world()
            .resource::<Session>()
            .info
            .as_ref()
            .map_or(0.0, |i| i.end_time)
    }

    /// Update until `done` holds; fails on a halted simulation or after `limit`.
    fn until(
        &mut self,
        what: &str,
        limit: Duration,
        done: impl Fn(&World) -> bool,
    ) -> Result<(), String> {
        let start = Instant::now();
        let mut said = Instant::now();
        loop {
            self.pump()?;
            // A long render says how far it is (every 10 s).
            if said.elapsed() > Duration::from_secs(10) {
                said = Instant::now();
                let pb = self.world().resource::<Playback>();
                let end = self.end_time();
                eprintln!(
                    "screenshot: waiting for {what}: step {}, t = {} of {} µs, {:.0} s so far",
                    pb.step,
                    crate::units::sig3(pb.time * 1e6),
                    crate::units::sig3(end * 1e6),
                    start.elapsed().as_secs_f64()
                );
            }
            let s = self.world().resource::<Session>();
            if s.halted {
                let why = s.notice.as_ref().map_or("", |n| n.text.as_str());
                return Err(format!("the simulation failed: {why}"));
            }
            if done(self.world()) {
                return Ok(());
            }
            if start.elapsed() > limit {
                return Err(format!("timed out after {limit:?} waiting for {what}"));
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

/// The moment of the cut a screenshot shows.
#[derive(Clone, Copy, Debug)]
pub enum Moment {
    /// After this many steps (exactly).
    Steps(u64),
    /// At this fraction of the cut's time (0..1; the first step at or after it, give or take
    /// the steps of one report).
    Fraction(f64),
}

/// Render the workbench at `moment` of the cut to a `width` x `height` PNG at `out`;
/// returns the time (s) and step of the state shown.
/// `actions` are carried out after the steps (a scrub back in time, probes).
pub fn render_png(
    mut options: Options,
    moment: Moment,
    width: u32,
    height: u32,
    out: &Path,
    actions: Vec<super::Action>,
) -> Result<(f64, u64), String> {
    options.autoplay = false;
    let mut h = Headless::new(options, width, height)?;
    h.until("the solver to start", Duration::from_secs(300), |w| {
        w.resource::<Session>().info.is_some()
    })?;
    let steps = match moment {
        Moment::Steps(n) => n,
        Moment::Fraction(f) => {
            let end = h.end_time();
            let t = f.clamp(0.0, 1.0) * end;
            h.apps.main.world_mut().resource_mut::<Playback>().playing = t > 0.0;
            h.until(
                &format!("t = {} µs", crate::units::sig3(t * 1e6)),
                Duration::from_secs(3 * 3600),
                |w| {
                    let pb = w.resource::<Playback>();
                    pb.time >= t || pb.finished
                },
            )?;
            h.apps.main.world_mut().resource_mut::<Playback>().playing = false;
            h.until("the last batch", Duration::from_secs(600), |w| {
                w.resource::<Playback>().in_flight == 0
            })?;
            h.world().resource::<Playback>().step
        }
    };
    {
        let mut pb = h.apps.main.world_mut().resource_mut::<Playback>();
        pb.substeps = steps.clamp(1, 100_000) as u32;
        pb.stop_at = Some(steps);
        pb.playing = steps > 0;
    }
    h.until(&format!("{steps} steps"), Duration::from_secs(1800), |w| {
        w.resource::<History>()
            .latest
            .as_ref()
            .is_some_and(|f| f.step >= steps)
            && w.resource::<Playback>().in_flight == 0
    })?;
    h.apps
        .main
        .world_mut()
        .resource_mut::<super::Pending>()
        .0
        .extend(actions);
    // Let the UI lay out (panel sizes settle over the first passes, and each change of the
    // viewport's size makes a new image), the image be drawn (the first frames of a new render
    // target come out blank).
    for _ in 0..14 {
        h.pump()?;
    }
    // A comparison the actions started (its batch of runs) is waited for, and its answer
    // laid out.
    if h.world()
        .resource::<super::compare_panel::CompareState>()
        .running()
    {
        h.until("the comparison", Duration::from_secs(3600), |w| {
            !w.resource::<super::compare_panel::CompareState>().running()
        })?;
        for _ in 0..8 {
            h.pump()?;
        }
    }
    let name = out
        .file_name()
        .map_or("swarf.png".into(), |n| n.to_string_lossy().into_owned());
    let partial = out.with_file_name(format!(".{name}.partial.png"));
    let _ = std::fs::remove_file(&partial);
    let target = h.target.clone();
    h.apps
        .main
        .world_mut()
        .spawn(Screenshot::image(target))
        .observe(save_to_disk(partial.clone()));
    for _ in 0..6 {
        h.pump()?;
        if partial.exists() {
            break;
        }
    }
    let shown = h
        .world()
        .resource::<History>()
        .shown()
        .map_or((0.0, 0), |f| (f.time, f.step));
    // The file is complete once written; give the writer a moment, then move it in place.
    for _ in 0..50 {
        if image::open(&partial).is_ok() {
            return std::fs::rename(&partial, out)
                .map(|_| shown)
                .map_err(|e| format!("{}: {e}", out.display()));
        }
        std::thread::sleep(Duration::from_millis(20));
        h.pump()?;
    }
    Err(format!("{}: the screenshot was not written", out.display()))
}

/// What `swarf bench --ui` measured.
pub struct UiBench {
    pub frames: u32,
    pub wall_s: f64,
    pub steps: u64,
    pub simulated_s: f64,
    /// The longest frame and the 99th percentile while the cut played (s).
    pub longest_frame_s: f64,
    pub p99_frame_s: f64,
    /// The frames longer than [`SLOW_FRAME_S`]: their index from the first timed frame and
    /// their time (s).
    pub slow_frames: Vec<(usize, f64)>,
    /// From launch to the solver's first report (s).
    pub ready_s: f64,
    /// From launch to the end of the cut (s), where it was reached.
    pub launch_to_end_s: f64,
    pub finished: bool,
    pub backend: String,
}

/// A frame longer than this (s) misses issue 21's goal; `swarf bench --ui` lists them.
pub const SLOW_FRAME_S: f64 = 0.1;

/// How long `swarf bench --ui` plays.
#[derive(Clone, Copy, Debug)]
pub enum UiBenchMode {
    Frames(u32),
    /// Until the cut is complete (at most three hours).
    ToEnd,
}

/// Run the full workbench (panel, plots, viewport) headless with the simulation playing and
/// time its frames; `preview` starts at the one-click preview resolution.
pub fn bench_ui(
    mut options: Options,
    mode: UiBenchMode,
    preview: bool,
    width: u32,
    height: u32,
) -> Result<UiBench, String> {
    let launch = Instant::now();
    options.autoplay = true;
    options.panel = true;
    if preview {
        options.loaded = super::preview_of(&options.loaded)?;
    }
    let mut h = Headless::new(options, width, height)?;
    h.until("the solver to start", Duration::from_secs(600), |w| {
        w.resource::<Session>().info.is_some()
    })?;
    let ready_s = launch.elapsed().as_secs_f64();
    for _ in 0..10 {
        h.pump()?;
    }
    let (s0, t0) = {
        let pb = h.world().resource::<Playback>();
        (pb.step, pb.time)
    };
    let start = Instant::now();
    let mut times = Vec::new();
    let limit = Duration::from_secs(3 * 3600);
    loop {
        let done = match mode {
            UiBenchMode::Frames(n) => times.len() as u32 >= n,
            UiBenchMode::ToEnd => h.world().resource::<Playback>().finished,
        };
        if done {
            break;
        }
        if start.elapsed() > limit {
            return Err(format!("the cut did not end within {limit:?}"));
        }
        let f = Instant::now();
        h.pump()?;
        times.push(f.elapsed().as_secs_f64());
        // Paced as the window is (no input arrives here).
        let pause = super::frame_pause(
            h.world().resource::<Session>(),
            h.world().resource::<Playback>(),
        );
        if let Some(left) = pause.and_then(|p| p.checked_sub(f.elapsed())) {
            std::thread::sleep(left);
        }
        let s = h.world().resource::<Session>();
        if s.halted {
            let why = s.notice.as_ref().map_or("", |n| n.text.as_str());
            return Err(format!("the simulation failed: {why}"));
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    let pb = h.world().resource::<Playback>();
    let finished = pb.finished;
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let p99 = sorted
        .get(((sorted.len() as f64 * 0.99) as usize).min(sorted.len().saturating_sub(1)))
        .copied()
        .unwrap_or(0.0);
    let backend = h
        .world()
        .resource::<Session>()
        .info
        .as_ref()
        .map_or(String::new(), |i| i.backend.clone());
    Ok(UiBench {
        frames: times.len() as u32,
        wall_s,
        steps: pb.step - s0,
        simulated_s: pb.time - t0,
        longest_frame_s: sorted.last().copied().unwrap_or(0.0),
        p99_frame_s: p99,
        slow_frames: times
            .iter()
            .enumerate()
            .filter(|(_, &t)| t > SLOW_FRAME_S)
            .map(|(i, &t)| (i, t))
            .collect(),
        ready_s,
        launch_to_end_s: launch.elapsed().as_secs_f64(),
        finished,
        backend,
    })
}
