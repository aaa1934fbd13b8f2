//! The simulation worker: a thread that owns the GPU solver and steps it on request, so that
//! the workbench's frame never waits for the GPU. It runs on the device it is given (the
//! workbench passes Bevy's render device, so the renderer draws from the worker's display
//! buffer directly) and reports step statistics, kept frames and failures over a channel.

use crate::io::Frame;
use crate::scenario::LoadedScenario;
use crate::sim::gpu::GpuSolver;
use crate::sim::{build, Solver, StepStats};
use crate::workbench::fields::Field;
use glam::{DVec3, Vec3};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::thread::JoinHandle;
use std::time::Instant;

/// What the worker is asked to do.
pub enum Request {
    /// Advance up to this many steps (fewer at the end of the cut), then report.
    Steps(u32),
    /// Colour by another field: rewrite the display buffer from the live state.
    Display(Field),
    /// Send the current state as a frame (not kept on the timeline's schedule).
    Keep,
    /// End the thread.
    Stop,
}

/// The tool's triangles relative to its reference position, in display space (f32).
#[derive(Clone, Debug, Default)]
pub struct ToolShape {
    pub vertices: Vec<Vec3>,
}

/// What a started worker tells the workbench once.
pub struct Ready {
    pub display: wgpu::Buffer,
    pub particles: usize,
    /// Positions in the display buffer are relative to this point (m).
    pub origin: DVec3,
    pub dim: u32,
    pub spacing: f64,
    pub tool: Option<ToolShape>,
    pub tool_position: DVec3,
    pub end_time: f64,
    pub backend: String,
    /// The initial state, the timeline's first frame.
    pub initial: Frame,
}

pub enum Report {
    Ready(Box<Ready>),
    /// Steps done since the last report, with the wall time they took.
    Stepped {
        stats: Vec<StepStats>,
        wall_s: f64,
        finished: bool,
    },
    /// The display buffer holds the requested field now.
    Displayed(Field),
    /// A frame kept for the timeline (every `frame_interval` of simulated time).
    Frame(Box<Frame>),
    /// Setup failed or the run went unstable; the worker has stopped.
    Failed(String),
}

pub struct Worker {
    tx: Sender<Request>,
    /// In a mutex so that the worker can sit in a shared resource.
    rx: std::sync::Mutex<Receiver<Report>>,
    handle: Option<JoinHandle<()>>,
}

/// The device a worker runs on.
#[derive(Clone)]
pub struct Device {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub adapter: String,
}

impl Worker {
    /// Start a worker on `loaded`; `frames` frames are kept over the cut (evenly in
    /// simulated time). Setup happens on the thread: a failure arrives as [`Report::Failed`].
    pub fn spawn(gpu: Device, loaded: LoadedScenario, field: Field, frames: f64) -> Self {
        let (tx, req_rx) = channel::<Request>();
        let (rep_tx, rx) = channel::<Report>();
        let handle = std::thread::Builder::new()
            .name("swarf-sim".into())
            .spawn(move || {
                if let Err(msg) = work(gpu, &loaded, field, frames, &req_rx, &rep_tx) {
                    let _ = rep_tx.send(Report::Failed(msg));
                }
            })
            .expect("spawn the simulation thread");
        Worker {
            tx,
            rx: std::sync::Mutex::new(rx),
            handle: Some(handle),
        }
    }

    /// Send a request; false when the worker has ended.
    pub fn send(&self, r: Request) -> bool {
        self.tx.send(r).is_ok()
    }

    /// The next report, if one is waiting.
    pub fn try_recv(&self) -> Option<Report> {
        self.rx.lock().ok()?.try_recv().ok()
    }

    /// Wait for the next report (tests and headless rendering).
    pub fn recv(&self) -> Option<Report> {
        self.rx.lock().ok()?.recv().ok()
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        let _ = self.tx.send(Request::Stop);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

fn work(
    gpu: Device,
    loaded: &LoadedScenario,
    mut field: Field,
    frames: f64,
    rx: &Receiver<Request>,
    tx: &Sender<Report>,
) -> Result<(), String> {
    let (particles, model) =
        build(&loaded.scenario, &loaded.base_dir).map_err(|e| format!("{}: {e}", loaded.source))?;
    let tool = model.tool.as_ref().map(|t| ToolShape {
        vertices: t
            .mesh
            .triangles
            .iter()
            .flat_map(|tri| tri.iter().map(|&v| t.mesh.vertices[v as usize].as_vec3()))
            .collect(),
    });
    let tool_position = model.tool.as_ref().map_or(DVec3::ZERO, |t| t.position);
    let (dim, spacing, end_time) = (model.dim, model.spacing, model.end_time);
    let frame_interval = end_time / frames.max(1.0);
    let mut solver = GpuSolver::new(gpu.device, gpu.queue, gpu.adapter, model, particles)
        .map_err(|e| format!("{}: {e}", loaded.source))?;
    let display = solver.display_buffer();
    solver.update_display(field.store_index() as u32);
    let initial = Frame::from_particles(solver.particles(), 0.0, 0);
    let ready = Ready {
        display,
        particles: initial.positions.len(),
        origin: solver.origin(),
        dim,
        spacing,
        tool,
        tool_position,
        end_time,
        backend: solver.backend_name(),
        initial,
    };
    if tx.send(Report::Ready(Box::new(ready))).is_err() {
        return Ok(());
    }
    let mut next_frame = frame_interval;
    while let Ok(req) = rx.recv() {
        match req {
            Request::Stop => return Ok(()),
            Request::Keep => {
                let (t, step) = (solver.time(), solver.steps_done());
                let frame = Frame::from_particles(solver.particles(), t, step);
                let _ = tx.send(Report::Frame(Box::new(frame)));
            }
            Request::Display(f) => {
                field = f;
                solver.update_display(field.store_index() as u32);
                let _ = tx.send(Report::Displayed(f));
            }
            Request::Steps(n) => {
                let start = Instant::now();
                let mut stats = Vec::with_capacity(n as usize);
                let mut finished = false;
                for _ in 0..n {
                    if solver.time() >= end_time {
                        finished = true;
                        break;
                    }
                    let s = solver.step().map_err(|e| e.to_string())?;
                    stats.push(s);
                    if s.time >= next_frame {
                        next_frame =
                            (s.time / frame_interval).floor() * frame_interval + frame_interval;
                        let frame = Frame::from_particles(solver.particles(), s.time, s.step);
                        let _ = tx.send(Report::Frame(Box::new(frame)));
                    }
                }
                finished |= solver.time() >= end_time;
                solver.update_display(field.store_index() as u32);
                let wall_s = start.elapsed().as_secs_f64();
                if tx
                    .send(Report::Stepped {
                        stats,
                        wall_s,
                        finished,
                    })
                    .is_err()
                {
                    return Ok(());
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::gpu::GpuContext;

    #[test]
    fn the_worker_steps_keeps_frames_and_fills_the_display_buffer() {
        let ctx = GpuContext::new().unwrap_or_else(|e| {
            panic!("{e}\n(install a Vulkan driver: apt-get install mesa-vulkan-drivers libvulkan1)")
        });
        let name = ctx.describe();
        let gpu = Device {
            device: ctx.device.clone(),
            queue: ctx.queue.clone(),
            adapter: name,
        };
        let loaded = crate::scenario::load(
            "silk-orthogonal",
            &[
                "workpiece.spacing=0.8e-6".into(),
                "kinematics.cutting_speed=50".into(),
            ],
        )
        .unwrap();
        let w = Worker::spawn(gpu, loaded, Field::PlasticStrain, 2000.0);
        let Some(Report::Ready(ready)) = w.recv() else {
            panic!("the worker did not start")
        };
        assert_eq!(ready.particles, ready.initial.positions.len());
        assert!(ready.tool.as_ref().is_some_and(|t| t.vertices.len() >= 3));
        assert!(w.send(Request::Steps(40)));
        let mut frames = 0;
        let steps = loop {
            match w.recv().expect("a report") {
                Report::Frame(f) => {
                    frames += 1;
                    assert_eq!(f.positions.len(), ready.particles);
                }
                Report::Stepped { stats, .. } => break stats.len(),
                Report::Failed(m) => panic!("{m}"),
                _ => {}
            }
        };
        assert_eq!(steps, 40);
        assert!(frames >= 1, "frames are kept as the run goes");
        // The display buffer holds positions relative to the origin and the chosen field.
        let (device, queue) = (&ctx.device, &ctx.queue);
        let size = ready.display.size();
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(&ready.display, 0, &staging, 0, size);
        queue.submit([enc.finish()]);
        staging.slice(..).map_async(wgpu::MapMode::Read, |_| {});
        device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
        let data: Vec<[f32; 4]> =
            bytemuck::cast_slice(&staging.slice(..).get_mapped_range()).to_vec();
        assert_eq!(data.len(), ready.particles);
        let first = ready.initial.positions[0];
        let rel = [
            first[0] - ready.origin.x as f32,
            first[1] - ready.origin.y as f32,
        ];
        assert!((data[0][0] - rel[0]).abs() < 1e-8 && (data[0][1] - rel[1]).abs() < 1e-8);
        assert!(data.iter().all(|d| d[3].is_finite() && d[3] >= 0.0));
    }
}
