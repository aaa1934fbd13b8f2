//! The simulation worker: a thread that owns the solver and steps it on request, so that the
//! workbench's frame never waits for the simulation. It steps either back end ([`Engine`]):
//! the GPU solver on the device it is given (the workbench passes Bevy's render device, so the
//! renderer draws from the solver's display buffer directly), or the CPU solver, which fills
//! the same display layout in host memory after each batch of steps and hands it to the window
//! with its report ([`DisplayUpdate`]) — the faster choice on a software adapter, where GPU
//! compute shares the CPU with rendering and blocks the queue the window presents on. The CPU
//! worker never touches the GPU queue after set-up: the window uploads the data on its own
//! thread, so a frame never waits for a worker that holds the queue. It reports step
//! statistics, kept frames and failures over a channel.

use crate::io::Frame;
use crate::scenario::LoadedScenario;
use crate::sim::cpu::CpuSolver;
use crate::sim::gpu::GpuSolver;
use crate::sim::{build, Particles, Solver, StepStats};
use crate::workbench::fields::Field;
use glam::{DVec3, Vec3};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Instant;

/// What the worker is asked to do.
pub enum Request {
    /// Advance up to `max` steps (fewer at the end of the cut), stopping after the step that
    /// takes the batch past `wall_s` seconds, then report: the window is told about the run
    /// every `wall_s` whatever a step costs, and the solver never waits for a frame.
    Steps { max: u32, wall_s: f64 },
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
    pub engine: Engine,
    /// How many of the display buffer's particles to draw (its first ones; see
    /// [`Shown::drawn`]).
    pub drawn: usize,
    /// The initial state, the timeline's first frame.
    pub initial: Frame,
    /// The display buffer's first contents (the CPU engine's, for the window to upload).
    pub first_display: DisplayUpdate,
}

/// What a display update produced: the range of the field drawn (where the back end knows it
/// without a read-back: the CPU's) and, from the CPU engine, the display buffer's new contents
/// for the window to write ([`DisplayUpdate::upload`]); the GPU engine writes its buffer itself.
#[derive(Default)]
pub struct DisplayUpdate {
    pub shown: Option<Shown>,
    /// One `vec4` per particle (position relative to the origin, field value), in the display
    /// buffer's order.
    pub data: Option<Vec<[f32; 4]>>,
}

impl DisplayUpdate {
    /// Write the data (if any) into `display` through the window's queue; it reaches the GPU
    /// with the window's next submission, before the draw that reads it.
    pub fn upload(&self, queue: &wgpu::Queue, display: &wgpu::Buffer) {
        if let Some(d) = &self.data {
            queue.write_buffer(display, 0, bytemuck::cast_slice(d));
        }
    }
}

pub enum Report {
    Ready(Box<Ready>),
    /// Steps done since the last report, with the wall time they took, and the display
    /// update after them (the field, its range, so the colour bar matches what is drawn, and
    /// the CPU engine's data to upload).
    Stepped {
        stats: Vec<StepStats>,
        wall_s: f64,
        finished: bool,
        display: DisplayUpdate,
    },
    /// The display update for the requested field.
    Displayed(Field, DisplayUpdate),
    /// A frame kept for the timeline (every `frame_interval` of simulated time).
    Frame(Box<Frame>),
    /// Setup failed or the run went unstable; the worker has stopped.
    Failed(String),
}

pub struct Worker {
    tx: Sender<Request>,
    /// The field the display buffer shows (a snapshot store index), read by the worker at every
    /// display update, so a batch in progress ends with the field chosen meanwhile.
    field: Arc<AtomicUsize>,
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

/// Which back end a worker steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Engine {
    /// The CPU solver (threads: `solver.threads` of the scenario; 0 = all cores).
    Cpu,
    /// The WGSL solver on the worker's device.
    Gpu,
}

/// The workbench's choice of back end: the CPU where the adapter is a software one (Mesa's
/// lavapipe, any `DeviceType::Cpu` adapter), the GPU otherwise, or one named.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum EngineChoice {
    #[default]
    Auto,
    Cpu,
    Gpu,
}

impl EngineChoice {
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(Self::Auto),
            "cpu" => Ok(Self::Cpu),
            "gpu" => Ok(Self::Gpu),
            other => Err(format!(
                "--backend {other}: allowed are auto (the CPU on a software adapter, else the GPU), cpu and gpu"
            )),
        }
    }

    /// The engine for an adapter of this kind.
    pub fn resolve(self, adapter: Option<wgpu::DeviceType>) -> Engine {
        match self {
            Self::Cpu => Engine::Cpu,
            Self::Gpu => Engine::Gpu,
            Self::Auto => match adapter {
                Some(wgpu::DeviceType::Cpu) => Engine::Cpu,
                _ => Engine::Gpu,
            },
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Cpu => "CPU",
            Self::Gpu => "GPU",
        }
    }
}

/// The field in the display buffer and the range of its finite values (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shown {
    pub field: usize,
    pub range: (f64, f64),
    /// The display buffer's first `drawn` particles are the ones that can be seen (the outer
    /// shell of a large 3-D set, [`crate::workbench::shell`]); the rest are hidden.
    pub drawn: usize,
}

/// The solver a worker steps, with what drawing needs of it.
enum Stepper {
    Gpu(Box<GpuSolver>),
    Cpu {
        solver: Box<CpuSolver>,
        /// One `vec4` per particle (position relative to `origin`, field value), as the GPU's
        /// display pass writes it: in particle id order, a 3-D set's visible shell first;
        /// written by the window from the data each update hands it.
        display: wgpu::Buffer,
        origin: DVec3,
        /// The set's dimension and lattice spacing (m): a 3-D set's hidden interior is left
        /// undrawn.
        lattice: (u32, f64),
    },
}

impl Stepper {
    fn new(
        engine: Engine,
        gpu: Device,
        model: crate::sim::Model,
        particles: Particles,
    ) -> Result<Self, String> {
        match engine {
            Engine::Gpu => {
                let s = GpuSolver::new(gpu.device, gpu.queue, gpu.adapter, model, particles)
                    .map_err(|e| e.to_string())?;
                Ok(Self::Gpu(Box::new(s)))
            }
            Engine::Cpu => {
                let origin = model.domain.0;
                let lattice = (model.dim, model.spacing);
                let n = particles.len().max(1) as u64;
                let display = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("display (CPU back end)"),
                    size: crate::sim::gpu::DISPLAY_STRIDE * n,
                    usage: wgpu::BufferUsages::STORAGE
                        | wgpu::BufferUsages::COPY_DST
                        | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                });
                Ok(Self::Cpu {
                    solver: Box::new(CpuSolver::new(model, particles)),
                    display,
                    origin,
                    lattice,
                })
            }
        }
    }

    fn solver(&mut self) -> &mut dyn Solver {
        match self {
            Self::Gpu(s) => s.as_mut(),
            Self::Cpu { solver, .. } => solver.as_mut(),
        }
    }

    fn time(&mut self) -> f64 {
        self.solver().time()
    }

    fn particles(&mut self) -> &Particles {
        match self {
            Self::Gpu(s) => s.particles(),
            Self::Cpu { solver, .. } => solver.particles(),
        }
    }

    fn frame(&mut self) -> Frame {
        let (t, step) = {
            let s = self.solver();
            (s.time(), s.steps_done())
        };
        Frame::from_particles(self.particles(), t, step)
    }

    fn origin(&self) -> DVec3 {
        match self {
            Self::Gpu(s) => s.origin(),
            Self::Cpu { origin, .. } => *origin,
        }
    }

    fn display_buffer(&mut self) -> wgpu::Buffer {
        match self {
            Self::Gpu(s) => s.display_buffer(),
            Self::Cpu { display, .. } => display.clone(),
        }
    }

    /// Show field `field` (the snapshot store's index) of the live state: the GPU engine
    /// rewrites its display buffer; the CPU engine returns the data for the window to upload.
    fn update_display(&mut self, field: usize) -> DisplayUpdate {
        match self {
            Self::Gpu(s) => {
                s.update_display(field as u32);
                DisplayUpdate::default()
            }
            Self::Cpu {
                solver,
                origin,
                lattice,
                ..
            } => {
                let p = solver.particles();
                let mut data: Vec<[f32; 4]> = p
                    .index_of_ids()
                    .iter()
                    .map(|&i| {
                        let i = i as usize;
                        let x = p.x[i] - *origin;
                        let v = crate::io::field_value(p, i, field);
                        [x.x as f32, x.y as f32, x.z as f32, v as f32]
                    })
                    .collect();
                let drawn = crate::workbench::shell::visible_first(&mut data, lattice.0, lattice.1);
                let (lo, hi) = data
                    .iter()
                    .map(|d| d[3] as f64)
                    .filter(|v| v.is_finite())
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                        (a.min(v), b.max(v))
                    });
                DisplayUpdate {
                    shown: (lo <= hi).then_some(Shown {
                        field,
                        range: (lo, hi),
                        drawn,
                    }),
                    data: Some(data),
                }
            }
        }
    }
}

impl Worker {
    /// Start a worker on `loaded`; `frames` frames are kept over the cut (evenly in
    /// simulated time). Setup happens on the thread: a failure arrives as [`Report::Failed`].
    pub fn spawn(
        gpu: Device,
        engine: Engine,
        loaded: LoadedScenario,
        field: Field,
        frames: f64,
    ) -> Self {
        let (tx, req_rx) = channel::<Request>();
        let (rep_tx, rx) = channel::<Report>();
        let shown = Arc::new(AtomicUsize::new(field.store_index()));
        let field = shown.clone();
        let handle = std::thread::Builder::new()
            .name("swarf-sim".into())
            .spawn(move || {
                if let Err(msg) = work(gpu, engine, &loaded, &field, frames, &req_rx, &rep_tx) {
                    let _ = rep_tx.send(Report::Failed(msg));
                }
            })
            .expect("spawn the simulation thread");
        Worker {
            tx,
            field: shown,
            rx: std::sync::Mutex::new(rx),
            handle: Some(handle),
        }
    }

    /// Show another field from the next display update on (ask [`Request::Display`] to rewrite
    /// the buffer now).
    pub fn set_field(&self, f: Field) {
        self.field.store(f.store_index(), Ordering::Relaxed);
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
    engine: Engine,
    loaded: &LoadedScenario,
    field: &AtomicUsize,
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
    let mut solver = Stepper::new(engine, gpu, model, particles)
        .map_err(|e| format!("{}: {e}", loaded.source))?;
    let display = solver.display_buffer();
    let first_display = solver.update_display(field.load(Ordering::Relaxed));
    let initial = solver.frame();
    let drawn = first_display
        .shown
        .map_or(initial.positions.len(), |s| s.drawn);
    let ready = Ready {
        display,
        particles: initial.positions.len(),
        origin: solver.origin(),
        dim,
        spacing,
        tool,
        tool_position,
        end_time,
        backend: solver.solver().backend_name(),
        engine,
        drawn,
        initial,
        first_display,
    };
    if tx.send(Report::Ready(Box::new(ready))).is_err() {
        return Ok(());
    }
    let mut next_frame = frame_interval;
    while let Ok(req) = rx.recv() {
        match req {
            Request::Stop => return Ok(()),
            Request::Keep => {
                let _ = tx.send(Report::Frame(Box::new(solver.frame())));
            }
            Request::Display(f) => {
                field.store(f.store_index(), Ordering::Relaxed);
                let display = solver.update_display(f.store_index());
                let _ = tx.send(Report::Displayed(f, display));
            }
            Request::Steps { max, wall_s } => {
                let start = Instant::now();
                let mut stats = Vec::new();
                let mut finished = false;
                let mut fault = None;
                // Where the back end's steps start cheapest (the CPU's: on a pool worker).
                solver.solver().stepping(&mut |solver: &mut dyn Solver| {
                    for _ in 0..max {
                        if !stats.is_empty() && start.elapsed().as_secs_f64() >= wall_s {
                            break;
                        }
                        if solver.time() >= end_time {
                            finished = true;
                            break;
                        }
                        let s = match solver.step() {
                            Ok(s) => s,
                            Err(e) => {
                                fault = Some(e.to_string());
                                return;
                            }
                        };
                        stats.push(s);
                        if s.time >= next_frame {
                            next_frame =
                                (s.time / frame_interval).floor() * frame_interval + frame_interval;
                            let (t, step) = (solver.time(), solver.steps_done());
                            let frame = Frame::from_particles(solver.particles(), t, step);
                            let _ = tx.send(Report::Frame(Box::new(frame)));
                        }
                    }
                });
                if let Some(e) = fault {
                    return Err(e);
                }
                finished |= solver.time() >= end_time;
                let display = solver.update_display(field.load(Ordering::Relaxed));
                let wall_s = start.elapsed().as_secs_f64();
                if tx
                    .send(Report::Stepped {
                        stats,
                        wall_s,
                        finished,
                        display,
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

    /// Both engines: the worker starts, steps, keeps frames and fills the display buffer with
    /// positions relative to its origin and the chosen field.
    fn steps_keeps_frames_and_fills_the_display_buffer(engine: Engine) {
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
        let w = Worker::spawn(gpu, engine, loaded, Field::PlasticStrain, 2000.0);
        let Some(Report::Ready(ready)) = w.recv() else {
            panic!("the worker did not start")
        };
        assert_eq!(ready.particles, ready.initial.positions.len());
        assert!(ready.tool.as_ref().is_some_and(|t| t.vertices.len() >= 3));
        assert_eq!(
            ready.backend.starts_with("cpu"),
            engine == Engine::Cpu,
            "{}",
            ready.backend
        );
        assert!(w.send(Request::Steps {
            max: 40,
            wall_s: 1e9
        }));
        let mut last = None;
        let steps = loop {
            match w.recv().expect("a report") {
                Report::Frame(f) => {
                    assert_eq!(f.positions.len(), ready.particles);
                    last = Some(f);
                }
                Report::Stepped { stats, display, .. } => {
                    // As the window does: the CPU engine's data written through its queue.
                    assert_eq!(display.data.is_some(), engine == Engine::Cpu);
                    display.upload(&ctx.queue, &ready.display);
                    break stats.len();
                }
                Report::Failed(m) => panic!("{m}"),
                _ => {}
            }
        };
        assert_eq!(steps, 40);
        let last = last.expect("frames are kept as the run goes");
        // The display buffer holds positions relative to the origin and the chosen field.
        let read_display = || {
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
            data
        };
        let data = read_display();
        assert_eq!(data.len(), ready.particles);
        assert!(data.iter().all(|d| d[3].is_finite() && d[3] >= 0.0));
        if engine == Engine::Cpu {
            // In id order, the state after the last step.
            assert!(w.send(Request::Keep));
            let now = loop {
                if let Some(Report::Frame(f)) = w.recv() {
                    break f;
                }
            };
            assert_eq!(now.step, 40);
            assert!(now.step >= last.step);
            for i in [0, 7, ready.particles - 1] {
                let x = now.positions[i];
                assert!((data[i][0] - (x[0] - ready.origin.x as f32)).abs() < 1e-9);
                assert!((data[i][1] - (x[1] - ready.origin.y as f32)).abs() < 1e-9);
                assert_eq!(
                    data[i][3],
                    now.values[Field::PlasticStrain.store_index()][i]
                );
            }
            // Another field chosen while the worker steps reaches the next batch's update
            // without a Display request.
            w.set_field(Field::Temperature);
            assert!(w.send(Request::Steps {
                max: 3,
                wall_s: 1e9
            }));
            let shown = loop {
                if let Some(Report::Stepped { display, .. }) = w.recv() {
                    display.upload(&ctx.queue, &ready.display);
                    break display
                        .shown
                        .expect("the CPU worker reports the range it drew");
                }
            };
            assert!(w.send(Request::Keep));
            let now = loop {
                if let Some(Report::Frame(f)) = w.recv() {
                    break f;
                }
            };
            let data = read_display();
            // Temperatures (about 293 K) are told apart from the plastic strains shown before
            // (0 this early in the cut).
            let temperature = &now.values[Field::Temperature.store_index()];
            assert!(temperature.iter().all(|&v| v > 100.0));
            for (i, d) in data.iter().enumerate() {
                assert_eq!(d[3], temperature[i], "particle {i}");
            }
            // The reported range is the drawn field's.
            assert_eq!(shown.field, Field::Temperature.store_index());
            let lo = temperature.iter().copied().fold(f32::INFINITY, f32::min) as f64;
            let hi = temperature
                .iter()
                .copied()
                .fold(f32::NEG_INFINITY, f32::max) as f64;
            assert_eq!(shown.range, (lo, hi));
        } else {
            let first = ready.initial.positions[0];
            let rel = [
                first[0] - ready.origin.x as f32,
                first[1] - ready.origin.y as f32,
            ];
            assert!((data[0][0] - rel[0]).abs() < 1e-8 && (data[0][1] - rel[1]).abs() < 1e-8);
        }
    }

    #[test]
    fn the_gpu_worker_steps_keeps_frames_and_fills_the_display_buffer() {
        steps_keeps_frames_and_fills_the_display_buffer(Engine::Gpu);
    }

    #[test]
    fn the_cpu_worker_steps_keeps_frames_and_fills_the_display_buffer() {
        steps_keeps_frames_and_fills_the_display_buffer(Engine::Cpu);
    }

    #[test]
    fn auto_takes_the_cpu_on_a_software_adapter() {
        let auto = EngineChoice::Auto;
        assert_eq!(auto.resolve(Some(wgpu::DeviceType::Cpu)), Engine::Cpu);
        assert_eq!(
            auto.resolve(Some(wgpu::DeviceType::DiscreteGpu)),
            Engine::Gpu
        );
        assert_eq!(
            EngineChoice::Gpu.resolve(Some(wgpu::DeviceType::Cpu)),
            Engine::Gpu
        );
        assert_eq!(EngineChoice::parse("cpu"), Ok(EngineChoice::Cpu));
        assert!(EngineChoice::parse("fast").unwrap_err().contains("auto"));
    }
}
