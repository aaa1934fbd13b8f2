//! The simulation plugin: starts the worker on Bevy's render device, asks it for the frame's
//! sub-steps, and turns its reports into history, frames, probe samples and entity updates.

use super::state::*;
use crate::workbench::fields::{histogram, range};
use crate::workbench::timeline::Timeline;
use crate::workbench::worker::{self, Report, Request, Worker};
use bevy::prelude::*;
use bevy::render::renderer::{RenderAdapterInfo, RenderDevice, RenderQueue};
use std::sync::Arc;
use std::time::Instant;

pub struct SimPlugin;

impl Plugin for SimPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            Update,
            (start_worker, collect_reports, dispatch_steps, follow_probes).chain(),
        );
    }
}

/// The entities a run owns (replaced on restart).
type RunEntities = Or<(With<ParticleSet>, With<ToolBody>)>;

/// Wall time of stepping between two reports to the window (s): the plots and the viewport follow
/// the run ten times a second whatever a step costs.
const UPDATE_S: f64 = 0.1;

/// Kept frames per cut: the timeline's resolution.
const FRAMES_PER_CUT: f64 = 200.0;

/// The spill file of a session's timeline.
pub fn spill_path() -> std::path::PathBuf {
    std::env::temp_dir().join(format!("swarf-timeline-{}.swarfsnap", std::process::id()))
}

#[allow(clippy::too_many_arguments)]
fn start_worker(
    mut commands: Commands,
    mut session: ResMut<Session>,
    mut playback: ResMut<Playback>,
    mut history: ResMut<History>,
    options: Res<Options>,
    view: Res<ViewState>,
    device: Option<Res<RenderDevice>>,
    queue: Option<Res<RenderQueue>>,
    adapter: Option<Res<RenderAdapterInfo>>,
    sets: Query<Entity, RunEntities>,
) {
    if !session.restart && (session.worker.is_some() || session.halted) {
        return;
    }
    let (Some(device), Some(queue)) = (device, queue) else {
        return;
    };
    // A restart (reset, applied change, another back end) keeps the play state; the first start
    // plays when the workbench was opened to play.
    let playing = if session.restart {
        playback.playing
    } else {
        options.autoplay
    };
    // Stop the old worker before the new one takes the device.
    session.worker = None;
    session.info = None;
    session.restart = false;
    session.halted = false;
    for e in &sets {
        commands.entity(e).despawn();
    }
    let engine = session
        .engine
        .resolve(adapter.as_ref().map(|a| a.device_type));
    let gpu = worker::Device {
        device: device.wgpu_device().clone(),
        queue: (**queue.0).clone(),
        adapter: adapter.map_or("Bevy render device".into(), |a| a.name.clone()),
    };
    session.worker = Some(Worker::spawn(
        gpu,
        engine,
        session.loaded.clone(),
        view.field,
        FRAMES_PER_CUT,
    ));
    let stop_at = playback.stop_at;
    *playback = Playback::new(playback.substeps, playing);
    playback.stop_at = stop_at;
    history.time.clear();
    history.force.clear();
    history.tool.clear();
    history.latest = None;
    history.scrubbed = None;
    history.timeline = Timeline::new(options.frame_budget, &spill_path());
}

#[allow(clippy::too_many_arguments)]
fn collect_reports(
    mut commands: Commands,
    mut session: ResMut<Session>,
    mut playback: ResMut<Playback>,
    mut history: ResMut<History>,
    mut view: ResMut<ViewState>,
    mut tools: Query<&mut Transform, With<ToolBody>>,
    mut probes: Query<&mut ProbeMarker>,
    mut sets: Query<&mut ParticleSet>,
    queue: Option<Res<RenderQueue>>,
) {
    // The CPU worker's display data is written here, on the window's thread, into the buffer
    // the viewport draws (the set's; a set spawned by this call's Ready is not queryable yet).
    let mut display: Option<wgpu::Buffer> = sets.iter().next().map(|s| s.display.clone());
    let upload = |buffer: &Option<wgpu::Buffer>, update: &worker::DisplayUpdate| {
        if let (Some(q), Some(b)) = (&queue, buffer) {
            update.upload(&q.0, b);
        }
    };
    let mut reports = Vec::new();
    if let Some(w) = &session.worker {
        while let Some(r) = w.try_recv() {
            reports.push(r);
        }
    }
    for r in reports {
        match r {
            Report::Ready(ready) => {
                session.display_version += 1;
                display = Some(ready.display.clone());
                upload(&display, &ready.first_display);
                let origin = ready.origin;
                let generation = session.generation + 1;
                session.generation = generation;
                commands.spawn((
                    ParticleSet {
                        display: ready.display.clone(),
                        particles: ready.particles as u32,
                        drawn: ready.drawn as u32,
                    },
                    Name::new("workpiece particles"),
                ));
                if let Some(tool) = &ready.tool {
                    commands.spawn((
                        ToolBody {
                            vertices: Arc::new(tool.vertices.clone()),
                            generation,
                        },
                        Transform::from_translation((ready.tool_position - origin).as_vec3()),
                        Name::new("tool"),
                    ));
                }
                session.info = Some(RunInfo {
                    particles: ready.particles,
                    origin,
                    dim: ready.dim,
                    spacing: ready.spacing,
                    end_time: ready.end_time,
                    backend: ready.backend.clone(),
                    engine: ready.engine,
                    start_bounds: super::viewport::bounds(&ready.initial, origin),
                });
                let frame = ready.initial;
                history.time.push(0.0);
                history.force.push([0.0, 0.0]);
                history.tool.push(ready.tool_position);
                if let Err(e) = history.timeline.push_frame(frame.clone()) {
                    session.notify(format!("timeline: cannot keep a frame: {e}"), true);
                }
                for mut p in &mut probes {
                    p.probe.history.clear();
                }
                set_range(&mut view, &frame);
                history.latest = Some(frame);
                // A camera of the other dimension is refitted by the viewport.
                if view.camera.is_some_and(|c| c.flat != (ready.dim == 2)) {
                    view.camera = None;
                }
            }
            Report::Stepped {
                stats,
                wall_s,
                finished,
                display: update,
            } => {
                playback.in_flight = playback.in_flight.saturating_sub(1);
                session.display_version += 1;
                upload(&display, &update);
                set_drawn(&mut sets, update.shown);
                live_range(&mut view, &playback, update.shown);
                let Some(info) = &session.info else { continue };
                let origin = info.origin;
                for s in &stats {
                    history.time.push(s.time);
                    history.force.push([s.tool_force.x, s.tool_force.y]);
                    history.tool.push(s.tool_position);
                }
                if let Some(last) = stats.last() {
                    playback.time = last.time;
                    playback.step = last.step;
                    for mut t in &mut tools {
                        t.translation = (last.tool_position - origin).as_vec3();
                    }
                }
                let now = Instant::now();
                let start = (
                    now - std::time::Duration::from_secs_f64(wall_s),
                    playback.step - stats.len() as u64,
                    playback.time - stats.iter().map(|s| s.dt).sum::<f64>(),
                );
                let (t0, s0, time0) = *playback.rate_window.get_or_insert(start);
                let dt = now.duration_since(t0).as_secs_f64();
                if dt > 0.5 {
                    playback.steps_per_s = (playback.step - s0) as f64 / dt;
                    playback.sim_per_wall = (playback.time - time0) / dt;
                    playback.rate_window = Some((now, playback.step, playback.time));
                }
                if finished && !playback.finished {
                    playback.finished = true;
                    playback.playing = false;
                    session.notify(
                        format!(
                            "The cut is complete: {:.4} us simulated in {} steps.",
                            playback.time * 1e6,
                            playback.step
                        ),
                        false,
                    );
                }
            }
            Report::Frame(frame) => {
                if let Err(e) = history.timeline.push_frame((*frame).clone()) {
                    session.notify(format!("timeline: cannot keep a frame: {e}"), true);
                }
                for mut p in &mut probes {
                    p.probe.record_frame(&frame);
                }
                if playback.scrub.is_none() {
                    set_range(&mut view, &frame);
                }
                history.latest = Some(*frame);
            }
            Report::Displayed(_, update) => {
                session.display_version += 1;
                upload(&display, &update);
                set_drawn(&mut sets, update.shown);
                live_range(&mut view, &playback, update.shown);
            }
            Report::Failed(msg) => {
                playback.in_flight = 0;
                playback.playing = false;
                session.worker = None;
                session.halted = true;
                session.notify(
                    format!(
                        "The simulation stopped: {msg}. Change the settings and apply, or reset."
                    ),
                    true,
                );
            }
        }
    }
}

/// How much of the display buffer the worker just wrote is drawn.
fn set_drawn(sets: &mut Query<&mut ParticleSet>, shown: Option<worker::Shown>) {
    if let Some(s) = shown {
        for mut set in sets.iter_mut() {
            set.drawn = s.drawn as u32;
        }
    }
}

/// The colour bar follows the live display buffer's range (the CPU worker reports it), unless
/// the user fixed it or the timeline is shown.
fn live_range(view: &mut ViewState, playback: &Playback, shown: Option<worker::Shown>) {
    let Some(s) = shown else { return };
    if view.range_lock.is_some() || playback.scrub.is_some() || s.field != view.field.store_index()
    {
        return;
    }
    view.range = flat_or(s.range, view.field);
}

/// A flat field (no stress yet) gets one display unit of range, not a round-off one.
fn flat_or((lo, hi): (f64, f64), field: crate::workbench::fields::Field) -> (f64, f64) {
    let unit = 1.0 / field.display_scale();
    if hi - lo < 1e-9 * unit {
        let mid = 0.5 * (lo + hi);
        (mid, mid + unit)
    } else {
        (lo, hi)
    }
}

/// Colour range and histogram of the view's field in `frame`.
pub fn set_range(view: &mut ViewState, frame: &crate::io::Frame) {
    let v: Vec<f64> = frame.values[view.field.store_index()]
        .iter()
        .map(|&x| x as f64)
        .collect();
    view.range = view
        .range_lock
        .unwrap_or_else(|| flat_or(range(&v), view.field));
    view.histogram = histogram(&v, view.range, 40);
}

fn dispatch_steps(
    session: Res<Session>,
    mut playback: ResMut<Playback>,
    mut view: ResMut<ViewState>,
) {
    let Some(w) = &session.worker else { return };
    if session.info.is_none() {
        return;
    }
    if view.redisplay && playback.scrub.is_none() {
        view.redisplay = false;
        w.set_field(view.field);
        w.send(Request::Display(view.field));
    }
    if playback.scrub.is_some() || playback.finished {
        playback.step_once = false;
        return;
    }
    // While playing freely, a second request waits behind the one being stepped, so the worker
    // goes on at once instead of waiting for the next frame to ask; otherwise one at a time.
    let ahead = if playback.playing && playback.stop_at.is_none() {
        2
    } else {
        1
    };
    // Each batch lasts at least as long as the pause between frames, so that the requests sent
    // in one frame keep the worker busy until the next.
    let wall_s =
        super::frame_pause(&session, &playback).map_or(UPDATE_S, |p| p.as_secs_f64().max(UPDATE_S));
    while playback.in_flight < ahead {
        let mut n = if playback.step_once {
            1
        } else if playback.playing {
            playback.substeps.max(1)
        } else {
            return;
        };
        if let Some(stop) = playback.stop_at {
            let left = stop.saturating_sub(playback.step);
            if left == 0 {
                playback.playing = false;
                playback.stop_at = None;
                w.send(Request::Keep);
                return;
            }
            n = n.min(left.min(u32::MAX as u64) as u32);
        }
        playback.step_once = false;
        if !w.send(Request::Steps { max: n, wall_s }) {
            return;
        }
        playback.in_flight += 1;
    }
}

/// Probe markers sit on their particle in the frame shown.
fn follow_probes(
    history: Res<History>,
    session: Res<Session>,
    mut probes: Query<(&ProbeMarker, &mut Transform)>,
) {
    let (Some(frame), Some(info)) = (history.shown(), &session.info) else {
        return;
    };
    for (p, mut t) in &mut probes {
        if let Some(x) = frame.positions.get(p.probe.id as usize) {
            t.translation = Vec3::new(
                (x[0] as f64 - info.origin.x) as f32,
                (x[1] as f64 - info.origin.y) as f32,
                (x[2] as f64 - info.origin.z) as f32,
            );
        }
    }
}
