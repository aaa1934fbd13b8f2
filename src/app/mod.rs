//! The Bevy workbench: one plugin per concern (simulation, viewport, panel and plots, dialogs)
//! over the engine-free model in `crate::workbench`. Built with the `workbench` feature (on
//! by default).
//!
//! Entities: the particle set (drawn from its GPU display buffer), the tool, and one marker per
//! probe. The SPH step runs on a worker thread on Bevy's own render device; a system asks it
//! for the frame's sub-steps, so the UI never waits for the GPU.

pub mod compare_panel;
pub mod diagnose_panel;
mod dialogs;
mod draft;
pub mod grain_preview;
mod panel;
pub mod plots;
pub mod screenshot;
mod sim;
mod state;
mod viewport;

use crate::scenario::LoadedScenario;
use crate::workbench::fields::Field;
use crate::workbench::probes::Probe;
use crate::workbench::timeline::Timeline;
use crate::workbench::worker::{Engine, EngineChoice};
use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use bevy::render::renderer::RenderQueue;
use bevy_egui::{egui, EguiContexts, EguiPlugin, EguiPrimaryContextPass};
use dialogs::{Dialogs, Purpose, RecordingLoad};
pub use panel::Action;
pub use state::Options;
use state::*;

/// Actions asked for outside the panel (headless screenshots), carried out in the next UI pass.
#[derive(Resource, Default)]
pub struct Pending(pub Vec<Action>);

/// A measured grain imported and shown, waiting for the user to make it the tool.
#[derive(Resource, Default)]
pub struct GrainImport(Option<grain_preview::GrainPreview>);

/// Everything the UI pass reads and edits.
#[derive(SystemParam)]
pub struct WorkbenchParams<'w, 's> {
    session: ResMut<'w, Session>,
    playback: ResMut<'w, Playback>,
    history: ResMut<'w, History>,
    view: ResMut<'w, ViewState>,
    draft: ResMut<'w, draft::Draft>,
    dialogs: ResMut<'w, Dialogs>,
    images: ResMut<'w, Assets<Image>>,
    queue: Option<Res<'w, RenderQueue>>,
    options: Res<'w, Options>,
    pending: ResMut<'w, Pending>,
    grain: ResMut<'w, GrainImport>,
    recording_load: ResMut<'w, RecordingLoad>,
    diagnose: ResMut<'w, diagnose_panel::DiagnoseState>,
    compare: ResMut<'w, compare_panel::CompareState>,
    sets: Query<'w, 's, &'static mut ParticleSet>,
    probes: Query<'w, 's, (Entity, &'static ProbeMarker, &'static Transform)>,
    commands: Commands<'w, 's>,
}

/// The workbench's plugins and resources on an app that has Bevy's render plugins.
pub fn add_workbench(app: &mut App, options: Options) {
    let loaded = options.loaded.clone();
    app.add_plugins(EguiPlugin::default())
        .insert_resource(Session {
            loaded: loaded.clone(),
            worker: None,
            info: None,
            restart: false,
            halted: false,
            notice: None,
            probes_placed: 0,
            generation: 0,
            display_version: 0,
            engine: options.engine,
            full_resolution: None,
            discard_asked: None,
        })
        .insert_resource(Playback::new(options.substeps, options.autoplay))
        .insert_resource(History {
            time: Vec::new(),
            force: Vec::new(),
            tool: Vec::new(),
            timeline: Timeline::new(options.frame_budget, &sim::spill_path()),
            latest: None,
            scrubbed: None,
            recording: None,
        })
        .insert_resource(ViewState {
            field: options.field,
            camera: None,
            image: None,
            range: (0.0, 1.0),
            histogram: Vec::new(),
            redisplay: false,
            probe_mode: false,
            log_histogram: false,
            plot_windows: Vec::new(),
            camera_auto: true,
            range_lock: None,
            colour_map: 0,
        })
        .insert_resource(draft::Draft::new(loaded.scenario.clone()))
        .insert_resource(options)
        .init_resource::<Dialogs>()
        .init_resource::<Pending>()
        .init_resource::<GrainImport>()
        .init_resource::<RecordingLoad>()
        .init_resource::<diagnose_panel::DiagnoseState>()
        .init_resource::<compare_panel::CompareState>()
        .add_plugins((sim::SimPlugin, viewport::ViewportPlugin))
        .add_systems(EguiPrimaryContextPass, ui_system)
        .add_systems(
            Update,
            (finish_dialogs, measure_fps, capture_window, pace_window),
        );
}

/// The pause between frames while the CPU back end plays (none otherwise). On a machine
/// without a GPU the window is drawn in software on the same cores the solver steps on, so it
/// redraws five times a second while the cut plays (the solver reports ten times a second) and
/// at once on any input: a pointer move, a click or a key wakes it.
pub fn frame_pause(session: &Session, playback: &Playback) -> Option<std::time::Duration> {
    let cpu = session
        .info
        .as_ref()
        .is_some_and(|i| i.engine == Engine::Cpu);
    (cpu && playback.playing && !playback.finished).then(|| std::time::Duration::from_millis(200))
}

/// The window's update mode follows [`frame_pause`] (headless there is no window to pace).
fn pace_window(
    session: Res<Session>,
    playback: Res<Playback>,
    settings: Option<ResMut<bevy::winit::WinitSettings>>,
) {
    let Some(mut settings) = settings else { return };
    let mode = match frame_pause(&session, &playback) {
        Some(wait) => bevy::winit::UpdateMode::reactive(wait),
        None => bevy::winit::UpdateMode::Continuous,
    };
    if settings.focused_mode != mode {
        settings.focused_mode = mode;
        settings.unfocused_mode = mode;
    }
}

fn ui_system(mut contexts: EguiContexts, mut w: WorkbenchParams) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    let mut root = egui::Ui::new(
        ctx.clone(),
        "swarf-root".into(),
        egui::UiBuilder::new()
            .layer_id(egui::LayerId::background())
            .max_rect(ctx.viewport_rect()),
    );
    let mut actions = std::mem::take(&mut w.pending.0);
    actions.extend(shortcuts(&ctx, &mut w));
    if w.options.panel {
        actions.extend(panel::panel_ui(&mut root, &mut w));
        if let Some(e) = plots::plots_ui(&mut root, &mut w) {
            match plots::write_csv(&e) {
                Ok(p) => w
                    .session
                    .notify(format!("Wrote the plot's data to {}.", p.display()), false),
                Err(e) => w
                    .session
                    .notify(format!("cannot write the plot: {e}"), true),
            }
        }
    }
    let probes: Vec<(usize, Vec3)> = w
        .probes
        .iter()
        .map(|(_, p, t)| (p.label, t.translation))
        .collect();
    let picked = viewport::viewport_ui(
        &mut root,
        viewport::ViewportCtx {
            view: &mut w.view,
            session: &w.session,
            playback: &w.playback,
            history: &w.history,
            images: &mut w.images,
            textures: &mut contexts,
            probes,
        },
    );
    if let Some(id) = picked {
        place_probe(&mut w, id);
    }
    if let Some(p) = w.grain.0.as_mut() {
        match grain_preview::preview_ui(&ctx, p) {
            Some(grain_preview::Choice::Use) => {
                let path = p.path.clone();
                w.grain.0 = None;
                use_tool(&mut w, &path);
            }
            Some(grain_preview::Choice::Cancel) => w.grain.0 = None,
            None => {}
        }
    }
    if let Some(r) = w.diagnose.poll() {
        notify_result(&mut w, r);
    }
    if let Some(r) = w.compare.poll() {
        notify_result(&mut w, r);
    }
    if let Some((purpose, path)) = dialogs::typed_path_window(&ctx, &mut w.dialogs) {
        chosen(&mut w, purpose, path);
    }
    let busy = w.dialogs.busy() || w.dialogs.typed.is_some();
    for ask in diagnose_panel::window(&ctx, &mut w.diagnose, busy) {
        actions.push(match ask {
            diagnose_panel::Ask::OpenSet => Action::Dialog(Purpose::OpenRecordingSet),
            diagnose_panel::Ask::OpenVerdict => Action::Dialog(Purpose::OpenDiagnosis),
            diagnose_panel::Ask::Diagnose => Action::Diagnose,
        });
    }
    for ask in compare_panel::window(&ctx, &mut w.compare, w.diagnose.set.as_ref(), busy) {
        actions.push(match ask {
            compare_panel::Ask::OpenSet => Action::Dialog(Purpose::OpenRecordingSet),
            compare_panel::Ask::UseConditions(c) => Action::UseConditions(c),
            compare_panel::Ask::ThroughChain => Action::ThroughChain,
            compare_panel::Ask::Compare => Action::Compare,
        });
    }
    for a in actions {
        act(&mut w, a);
    }
    Ok(())
}

/// Keyboard shortcuts, unless a text field has the keyboard: space play / pause, right arrow
/// one step (paused) or the next kept frame (scrubbing), left arrow the previous kept frame, F
/// fit the view, P probe mode.
fn shortcuts(ctx: &egui::Context, w: &mut WorkbenchParams) -> Vec<Action> {
    let mut actions = Vec::new();
    if ctx.egui_wants_keyboard_input() {
        return actions;
    }
    let pressed = |k: egui::Key| ctx.input(|i| i.key_pressed(k));
    let pb = &mut w.playback;
    if pressed(egui::Key::Space) && !pb.finished {
        if pb.scrub.is_some() {
            actions.push(Action::Live);
        }
        pb.playing = !pb.playing;
    }
    let n = w.history.timeline.len();
    if pressed(egui::Key::ArrowRight) {
        match pb.scrub {
            Some(k) if k + 1 < n => actions.push(Action::Scrub(k + 1)),
            Some(_) => actions.push(Action::Live),
            None if !pb.playing && !pb.finished => pb.step_once = true,
            None => {}
        }
    }
    if pressed(egui::Key::ArrowLeft) && n > 0 {
        let k = pb.scrub.unwrap_or(n - 1);
        actions.push(Action::Scrub(k.saturating_sub(1)));
    }
    if pressed(egui::Key::F) {
        w.view.camera = None;
    }
    if pressed(egui::Key::P) {
        w.view.probe_mode = !w.view.probe_mode;
    }
    actions
}

fn place_probe(w: &mut WorkbenchParams, id: u32) {
    if w.probes.iter().any(|(_, p, _)| p.probe.id == id) {
        return;
    }
    w.session.probes_placed += 1;
    let label = w.session.probes_placed;
    let mut probe = Probe::new(id);
    // The probe's history so far, from the kept frames.
    for k in 0..w.history.timeline.len() {
        if let Ok(f) = w.history.timeline.frame(k) {
            probe.record_frame(&f);
        }
    }
    w.commands.spawn((
        ProbeMarker { probe, label },
        Transform::default(),
        Name::new(format!("probe P{label}")),
    ));
    w.session
        .notify(format!("Probe P{label} on particle {id}."), false);
}

/// Show timeline frame `k` in place of the live state.
fn scrub_to(w: &mut WorkbenchParams, k: usize) {
    match w.history.timeline.frame(k) {
        Ok(f) => {
            w.playback.playing = false;
            w.playback.scrub = Some(k);
            show_frame(w, &f);
            sim::set_range(&mut w.view, &f);
            w.history.scrubbed = Some(f);
        }
        Err(e) => w.session.notify(format!("timeline: {e}"), true),
    }
}

/// Write a kept frame into the particle set's display buffer (the worker is idle while the
/// timeline is scrubbed).
fn upload_frame(w: &mut WorkbenchParams, f: &crate::io::Frame) {
    let (Some(queue), Some(mut set), Some(info)) =
        (&w.queue, w.sets.iter_mut().next(), &w.session.info)
    else {
        return;
    };
    let o = info.origin;
    let values = &f.values[w.view.field.store_index()];
    let mut data: Vec<[f32; 4]> = f
        .positions
        .iter()
        .zip(values)
        .take(set.particles as usize)
        .map(|(x, v)| {
            [
                (x[0] as f64 - o.x) as f32,
                (x[1] as f64 - o.y) as f32,
                (x[2] as f64 - o.z) as f32,
                *v,
            ]
        })
        .collect();
    set.drawn = crate::workbench::shell::visible_first(&mut data, info.dim, info.spacing) as u32;
    queue.write_buffer(&set.display, 0, bytemuck::cast_slice(&data));
}

/// Upload a frame and mark the viewport for a redraw.
fn show_frame(w: &mut WorkbenchParams, f: &crate::io::Frame) {
    upload_frame(w, f);
    w.session.display_version += 1;
}

fn go_live(w: &mut WorkbenchParams) {
    w.playback.scrub = None;
    w.history.scrubbed = None;
    w.view.redisplay = true;
    if let Some(f) = w.history.latest.clone() {
        sim::set_range(&mut w.view, &f);
    }
}

/// Restart the cut with `loaded`; false when it was refused (the current cut keeps running).
fn restart(w: &mut WorkbenchParams, loaded: LoadedScenario, why: String) -> bool {
    // A cut this machine cannot hold is refused before anything is allocated, for the back end
    // the restart will step (auto keeps the one the adapter gave).
    let engine = match w.session.engine {
        EngineChoice::Cpu => Some(Engine::Cpu),
        EngineChoice::Gpu => Some(Engine::Gpu),
        EngineChoice::Auto => w.session.info.as_ref().map(|i| i.engine),
    };
    let backend = match engine {
        Some(Engine::Cpu) => crate::run::Backend::Cpu,
        _ => crate::run::Backend::Gpu,
    };
    if let Err(e) = crate::run::check_memory(&loaded, backend) {
        w.session
            .notify(format!("{e} (the current cut keeps running)"), true);
        return false;
    }
    w.session.loaded = loaded;
    w.session.restart = true;
    w.playback.scrub = None;
    w.history.scrubbed = None;
    w.view.camera = None;
    *w.draft = draft::Draft::new(w.session.loaded.scenario.clone());
    w.session.notify(why, false);
    true
}

fn act(w: &mut WorkbenchParams, a: Action) {
    match a {
        Action::Reset => {
            let l = w.session.loaded.clone();
            restart(w, l, "Reset: the cut restarts from the beginning.".into());
        }
        Action::Apply => {
            if !w.draft.valid() {
                return;
            }
            let mut l = w.session.loaded.clone();
            l.scenario = w.draft.scenario.clone();
            if !l.source.ends_with("(edited)") {
                l.source = format!("{} (edited)", l.source);
            }
            restart(
                w,
                l,
                "Applied: the cut restarted with the new settings.".into(),
            );
        }
        Action::Engine(e) => {
            w.session.engine = e;
            let l = w.session.loaded.clone();
            restart(w, l, format!("Back end {}: the cut restarts.", e.label()));
        }
        Action::Preview(on) => {
            if on {
                let full = w.session.loaded.clone();
                match preview_of(&full) {
                    Ok(p) => {
                        let h = full.scenario.workpiece.spacing;
                        // Only a preview that started has a full resolution to go back to.
                        if restart(
                            w,
                            p,
                            format!(
                                "Preview: particle spacing {} instead of {} (about 8x faster in plane strain, 16x in 3-D); the cut restarts.",
                                crate::units::length(2.0 * h),
                                crate::units::length(h)
                            ),
                        ) {
                            w.session.full_resolution = Some(full);
                        }
                    }
                    Err(e) => w.session.notify(e, true),
                }
            } else if let Some(full) = w.session.full_resolution.take() {
                restart(w, full, "Full resolution: the cut restarts.".into());
            }
        }
        Action::Revert => {
            *w.draft = draft::Draft::new(w.session.loaded.scenario.clone());
        }
        Action::Field(f) => {
            // A fixed range belongs to its field.
            if f != w.view.field {
                w.view.range_lock = None;
            }
            w.view.field = f;
            // A batch being stepped ends with the new field in the display buffer.
            if let Some(worker) = &w.session.worker {
                worker.set_field(f);
            }
            if let Some(fr) = w.history.scrubbed.clone() {
                show_frame(w, &fr);
                sim::set_range(&mut w.view, &fr);
            } else {
                w.view.redisplay = true;
                if let Some(fr) = w.history.latest.clone() {
                    sim::set_range(&mut w.view, &fr);
                }
            }
        }
        Action::Scrub(k) => scrub_to(w, k),
        Action::Live => go_live(w),
        Action::Dialog(p) => w.dialogs.ask(p),
        Action::Builtin(name) => {
            // Unapplied edits are not thrown away on one click: the first says so, a second
            // click on the same built-in opens it.
            if w.draft.dirty && w.session.discard_asked != Some(name) {
                w.session.discard_asked = Some(name);
                w.session.notify(
                    format!("The panel has edits not applied: click {name} again to discard them and open it, or Apply / Revert first."),
                    true,
                );
            } else {
                w.session.discard_asked = None;
                open_scenario(w, name);
            }
        }
        Action::PlaceProbe(id) => place_probe(w, id),
        Action::PlotWindow(kind, window) => plots::set_window(&mut w.view, kind, window),
        Action::ImportTool(path) => import_tool(w, &path),
        Action::ScrubTime(t) => match w.history.timeline.index_at(t) {
            Some(k) => scrub_to(w, k),
            None => w
                .session
                .notify(format!("no kept frame at or before {t:e} s"), true),
        },
        Action::RemoveProbe(e) => {
            w.commands.entity(e).despawn();
        }
        Action::ShowDiagnosis => w.diagnose.open = true,
        Action::OpenRecordingSet(path) => {
            let r = w.diagnose.load_set(&path);
            if r.is_ok() {
                // Shown in the compare window when that is open, else in the diagnosis.
                if !w.compare.open {
                    w.diagnose.open = true;
                }
                w.compare.choose(0);
            }
            notify_result(w, r);
        }
        Action::OpenDiagnosis(path) => {
            let r = w.diagnose.load_verdict(&path);
            notify_result(w, r);
        }
        Action::Diagnose => {
            let loaded = w.session.loaded.clone();
            let r = w.diagnose.start(&loaded);
            notify_result(w, r);
        }
        Action::ShowCompare => w.compare.open = true,
        Action::ChooseCut(k) => w.compare.choose(k),
        Action::UseConditions(conditions) => use_conditions(w, &conditions),
        Action::ThroughChain => {
            let r = match &w.diagnose.set {
                Some(set) => {
                    let s = &w.session.loaded.scenario;
                    let (depth, fraction) = (s.kinematics.depth_of_cut, s.output.steady_fraction);
                    w.compare.through_chain(
                        set,
                        depth,
                        (&w.history.time, &w.history.force),
                        fraction,
                    )
                }
                None => Err("load a recording set first (Open recording set...)".into()),
            };
            notify_result(w, r);
        }
        Action::Compare => {
            let loaded = w.session.loaded.clone();
            let r = match &w.diagnose.set {
                Some(set) => w.compare.start(set, &loaded),
                None => Err("load a recording set first (Open recording set...)".into()),
            };
            notify_result(w, r);
        }
    }
}

/// A recording cut's conditions into the panel's draft fields (the user applies them).
fn use_conditions(w: &mut WorkbenchParams, conditions: &[(&'static str, f64)]) {
    let mut set = Vec::new();
    for (key, v) in conditions {
        let Some(spec) = draft::CUT.iter().find(|s| s.key == *key) else {
            w.session.notify(
                format!("{key}: the panel has no field for it (set it in the scenario file)"),
                true,
            );
            return;
        };
        w.draft.enter(spec, &format!("{}", v / spec.factor));
        set.push(format!("{} {} {}", spec.label, v / spec.factor, spec.unit));
    }
    w.session.notify(
        format!(
            "The panel's draft has the cut's conditions ({}): Apply to run them.",
            set.join(", ")
        ),
        false,
    );
}

fn notify_result(w: &mut WorkbenchParams, r: Result<String, String>) {
    match r {
        Ok(m) => w.session.notify(m, false),
        Err(e) => w.session.notify(e, true),
    }
}

/// Load a scenario (a path or a built-in name); on failure the current one keeps running.
fn open_scenario(w: &mut WorkbenchParams, spec: &str) {
    match crate::scenario::load(spec, &[]) {
        Ok(l) => {
            let why = format!("Opened {}: the cut restarts.", l.source);
            restart(w, l, why);
        }
        Err(e) => w
            .session
            .notify(format!("{e} (the current scenario keeps running)"), true),
    }
}

fn finish_dialogs(mut w: WorkbenchParams) {
    if let Some((shown, r)) = w.recording_load.poll() {
        match r {
            Ok((r, samples)) => {
                w.session.notify(
                    format!(
                        "Loaded the recording {shown} ({samples} samples, {} plotted).",
                        r.time.len()
                    ),
                    false,
                );
                w.history.recording = Some(r);
            }
            Err(e) => w.session.notify(e, true),
        }
    }
    let Some((purpose, path)) = w.dialogs.poll() else {
        if w.dialogs.typed.as_ref().is_some_and(|t| t.why.is_some())
            && w.session
                .notice
                .as_ref()
                .is_none_or(|n| !n.text.starts_with("No file dialog"))
        {
            w.session.notify(
                "No file dialog could be shown (no XDG desktop portal, zenity or kdialog): type the path in the window.",
                true,
            );
        }
        return;
    };
    let Some(path) = path else {
        w.session.notify("No file chosen.", false);
        return;
    };
    chosen(&mut w, purpose, path);
}

/// A file the user chose (in a dialog or typed) for `purpose`.
fn chosen(w: &mut WorkbenchParams, purpose: Purpose, path: std::path::PathBuf) {
    let shown = path.display().to_string();
    match purpose {
        Purpose::OpenScenario => open_scenario(w, &shown),
        Purpose::SaveScenario => {
            let text = w.draft.scenario.to_toml();
            match crate::io::RunDir::write_atomic(&path, text.as_bytes()) {
                Ok(()) => w
                    .session
                    .notify(format!("Saved the scenario to {shown}."), false),
                Err(e) => w.session.notify(format!("{shown}: cannot save: {e}"), true),
            }
        }
        Purpose::ImportTool => import_tool(w, &path),
        Purpose::OpenRecordingSet => act(w, Action::OpenRecordingSet(path)),
        Purpose::OpenDiagnosis => act(w, Action::OpenDiagnosis(path)),
        Purpose::ImportRecording => {
            w.recording_load.start(path);
            w.session
                .notify(format!("Reading the recording {shown}..."), false);
        }
        Purpose::ExportScreenshot => {
            w.commands
                .spawn(bevy::render::view::screenshot::Screenshot::primary_window())
                .observe(bevy::render::view::screenshot::save_to_disk(path));
            w.session
                .notify(format!("Screenshot written to {shown}."), false);
        }
        Purpose::ExportVtk => match w.history.shown() {
            Some(f) => match crate::io::write_frame_vtu(&path, f) {
                Ok(()) => w.session.notify(
                    format!("Wrote the frame at t = {:.4} us to {shown}.", f.time * 1e6),
                    false,
                ),
                Err(e) => w.session.notify(e, true),
            },
            None => w.session.notify("No frame to export yet.", true),
        },
    }
}

/// A tool file chosen by the user: a measurement is meshed now and previewed before it becomes
/// the tool; a mesh becomes the tool at once.
fn import_tool(w: &mut WorkbenchParams, path: &std::path::Path) {
    let shown = path.display().to_string();
    if !crate::tool::grain::is_measurement(path) {
        use_tool(w, &shown);
        return;
    }
    let Some(t) = w.session.loaded.scenario.tool.clone() else {
        w.session
            .notify("This scenario has no [tool] section to replace.", true);
        return;
    };
    let o = crate::sim::grain_options(&t);
    match crate::tool::grain::import(path, &o) {
        Ok(g) => w.grain.0 = Some(grain_preview::GrainPreview::new(shown, g, o.crop_depth)),
        Err(e) => w
            .session
            .notify(format!("{e} (the current tool stays)"), true),
    }
}

/// Make the mesh or measurement at `path` the tool and restart the cut; a file that does not
/// build leaves the current tool.
fn use_tool(w: &mut WorkbenchParams, path: &str) {
    let mut l = w.session.loaded.clone();
    let Some(tool) = l.scenario.tool.as_mut() else {
        w.session
            .notify("This scenario has no [tool] section to replace.", true);
        return;
    };
    tool.kind = crate::scenario::ToolKind::Mesh;
    tool.mesh = Some(path.to_string());
    if let Err(e) = crate::sim::build(&l.scenario, &l.base_dir) {
        w.session
            .notify(format!("{path}: {e} (the current tool stays)"), true);
        return;
    }
    let plane = l.scenario.workpiece.dimension != crate::scenario::Dimension::ThreeD;
    restart(w, l, format!("Imported the tool {path}: the cut restarts."));
    if plane {
        // A mesh (a measured grain) is a 3-D body: in plane strain only its section through the
        // cut's plane touches the workpiece.
        w.session.notify(
            format!("Imported {path} into a plane-strain cut: only the mesh's section through the plane cuts. Open a 3-D scenario (grain-scratch) to scratch with the whole grain."),
            true,
        );
    }
}

fn measure_fps(time: Res<Time>, mut playback: ResMut<Playback>) {
    let dt = time.delta_secs_f64();
    if dt > 0.0 {
        let fps = 1.0 / dt;
        playback.fps = if playback.fps == 0.0 {
            fps
        } else {
            0.95 * playback.fps + 0.05 * fps
        };
    }
}

/// `--capture FILE --frames N`: after N frames, save the window and quit, reporting the
/// frame rate over those frames.
fn capture_window(
    mut commands: Commands,
    options: Res<Options>,
    playback: Res<Playback>,
    mut frames: Local<u32>,
    mut start: Local<Option<(std::time::Instant, u64)>>,
    mut exit: MessageWriter<AppExit>,
) {
    let Some((path, n)) = &options.capture else {
        return;
    };
    *frames += 1;
    // Count from the first frame the simulation runs in (or from frame 30 when paused).
    if start.is_none() && (playback.step > 0 || (!options.autoplay && *frames > 30)) {
        *start = Some((std::time::Instant::now(), playback.step));
        *frames = 0;
    }
    let Some((t0, s0)) = *start else { return };
    if *frames == *n {
        let wall = t0.elapsed().as_secs_f64();
        println!(
            "workbench window: {n} frames in {wall:.2} s = {:.1} frames/s while the simulation ran {} steps ({:.0} steps/s)",
            *n as f64 / wall,
            playback.step - s0,
            (playback.step - s0) as f64 / wall
        );
        commands
            .spawn(bevy::render::view::screenshot::Screenshot::primary_window())
            .observe(bevy::render::view::screenshot::save_to_disk(path.clone()));
    }
    if *frames > *n + 20 && path.exists() {
        exit.write(AppExit::Success);
    }
}

/// Open the workbench window.
pub fn open(options: Options) -> Result<(), String> {
    // winit panics without a display server; say what is missing instead.
    #[cfg(all(unix, not(target_os = "macos")))]
    if ["DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"]
        .iter()
        .all(|v| std::env::var_os(v).is_none())
    {
        return Err(
            "no display: none of DISPLAY, WAYLAND_DISPLAY, WAYLAND_SOCKET is set, and the workbench needs a desktop (X11 or XWayland); without one run the scenario headless with `swarf run`, or render it with `swarf screenshot`"
                .into(),
        );
    }
    crate::sim::gpu::GpuContext::new().map_err(|e| e.to_string())?;
    let title = format!("swarf - {}", options.loaded.scenario.name);
    let mut app = App::new();
    app.add_plugins(DefaultPlugins.set(WindowPlugin {
        primary_window: Some(Window {
            title,
            resolution: bevy::window::WindowResolution::new(1600, 960),
            ..default()
        }),
        ..default()
    }));
    app.insert_resource(ClearColor(Color::srgb(0.06, 0.07, 0.09)));
    app.add_systems(Startup, |mut commands: Commands| {
        // No multisampling: the window holds only egui (the viewport is an image drawn
        // elsewhere), and 4x MSAA of the whole window is costly on software renderers.
        commands.spawn((Camera2d, bevy::render::view::Msaa::Off));
    });
    add_workbench(&mut app, options);
    match app.run() {
        AppExit::Success => Ok(()),
        AppExit::Error(code) => Err(format!("the workbench exited with code {code}")),
    }
}

/// Defaults for the workbench's options.
pub fn options(loaded: LoadedScenario) -> Options {
    Options {
        loaded,
        field: Field::VonMises,
        substeps: 100_000,
        frame_budget: 512 * 1048576,
        panel: true,
        autoplay: true,
        capture: None,
        engine: Default::default(),
    }
}

/// The one-click preview of a cut: the particle spacing doubled (a quarter of the particles in
/// plane strain, an eighth in 3-D, and twice the time step), checked like any scenario.
pub(crate) fn preview_of(full: &LoadedScenario) -> Result<LoadedScenario, String> {
    let mut p = full.clone();
    p.scenario.workpiece.spacing *= 2.0;
    p.source = format!("{} (preview: 2x spacing)", full.source);
    crate::scenario::validate(&p.scenario, &p.source)
        .map_err(|e| format!("no preview at twice the spacing: {e}"))?;
    Ok(p)
}
