//! The GPU back end: the SPH step as WGSL compute passes (`shaders/`) through wgpu.
//!
//! Particle state stays in storage buffers between steps; each step reads back only the
//! reduced statistics (largest signal speed, kinetic and internal energy, plastic work).
//! Whole fields come back only when [`Solver::particles`] is called (output intervals).
//!
//! Present scope (issue 3 is open): plane strain and 3-D, every flow law, damage, both
//! equations of state, artificial viscosity and stress, XSPH, the Randles-Libersky correction,
//! penalty contact with Coulomb friction against the tool mesh (brute force over its
//! triangles), particles thrown out of the domain frozen as debris (the CPU's rule),
//! plastic and friction heating, Brookshaw and PSE conduction, temperature-dependent
//! E, c_p and conductivity (analytic forms and tables of up to 8 points), heat-only runs, the
//! reaction on moving constraints. A model beyond that (a longer table) is refused with a
//! message naming the field.

mod context;
mod display;

pub use display::DISPLAY_STRIDE;

pub use context::{GpuContext, GpuError};

use super::particles::Particles;
use super::setup::Model;
use super::{SimError, Solver, StepStats};
use crate::material::{DamageModel, EquationOfState, FlowLaw};
use crate::scenario::{Conduction, KernelKind, Property};
use glam::{DMat3, DVec3};
use wgpu::util::DeviceExt;

const WG: u32 = 256;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    u: [[u32; 4]; 4],
    f: [[f32; 4]; 11],
    u4: [u32; 4],
    tool: [[f32; 4]; 4],
    props: [[f32; 4]; 4],
    f15: [f32; 4],
    f16: [f32; 4],
    f17: [f32; 4],
    tables: [[f32; 4]; 16],
}

/// Points a table property may have on the GPU.
const TABLE_POINTS: usize = 8;

/// A property as (form, a, b, c) for the shaders; a table goes into `tables` at slot `k`.
/// None for a table with more points than the GPU holds.
fn encode_property(p: &Property, k: usize, tables: &mut [[f32; 4]; 16]) -> Option<[f32; 4]> {
    Some(match p {
        Property::Constant { value } => [0.0, *value as f32, 0.0, 0.0],
        Property::ExpDecay { a, b, c } => [1.0, *a as f32, *b as f32, *c as f32],
        Property::Power { a, b, offset } => [2.0, *a as f32, *b as f32, *offset as f32],
        Property::Logarithmic { a, b, offset } => [3.0, *a as f32, *b as f32, *offset as f32],
        Property::Table { points } => {
            if points.is_empty() || points.len() > TABLE_POINTS {
                return None;
            }
            for (n, pt) in points.iter().enumerate() {
                let slot = &mut tables[4 * k + n / 2];
                let o = 2 * (n % 2);
                slot[o] = pt[0] as f32;
                slot[o + 1] = pt[1] as f32;
            }
            [4.0, k as f32, points.len() as f32, 0.0]
        }
    })
}

const PASSES: &[(&str, &str)] = &[
    (
        "grid_count",
        include_str!("../../../shaders/grid_count.wgsl"),
    ),
    ("grid_scan", include_str!("../../../shaders/grid_scan.wgsl")),
    (
        "grid_scatter",
        include_str!("../../../shaders/grid_scatter.wgsl"),
    ),
    ("grid_sort", include_str!("../../../shaders/grid_sort.wgsl")),
    (
        "correction",
        include_str!("../../../shaders/correction.wgsl"),
    ),
    ("forces", include_str!("../../../shaders/forces.wgsl")),
    ("contact", include_str!("../../../shaders/contact.wgsl")),
    ("kick", include_str!("../../../shaders/kick.wgsl")),
    ("update", include_str!("../../../shaders/update.wgsl")),
    ("drift", include_str!("../../../shaders/drift.wgsl")),
];
const COMMON: &str = include_str!("../../../shaders/common.wgsl");

pub struct GpuSolver {
    model: Model,
    particles: Particles,
    device: wgpu::Device,
    queue: wgpu::Queue,
    adapter: String,
    params: Params,
    params_buf: wgpu::Buffer,
    buffers: Vec<wgpu::Buffer>,
    pipelines: Vec<wgpu::ComputePipeline>,
    bind_group: wgpu::BindGroup,
    staging: wgpu::Buffer,
    n: u32,
    groups: u32,
    ncells: u32,
    origin: DVec3,
    time: f64,
    step: u64,
    dt: f64,
    plastic_work: f64,
    friction_work: f64,
    external_work: f64,
    /// Particles thrown out of the domain and frozen at its edge, and those of them that were
    /// intact when thrown (the instability count; as on the CPU).
    ejected: u64,
    ejected_intact: u64,
    dirty: bool,
    display: Option<display::DisplayPass>,
}

/// A bind-group layout entry for a whole buffer.
pub fn buffer_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BufferBindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn unsupported(field: &str, why: &str) -> GpuError {
    GpuError::Unsupported(format!(
        "`{field}`: {why} is not on the GPU back end yet (issue 3); run without --gpu"
    ))
}

impl GpuSolver {
    /// Build the GPU solver on a device and queue (the workbench passes Bevy's own).
    pub fn new(
        device: wgpu::Device,
        queue: wgpu::Queue,
        adapter: String,
        model: Model,
        particles: Particles,
    ) -> Result<Self, GpuError> {
        let s = &model.scenario;
        let table = |field: &str| {
            unsupported(
                field,
                &format!("a table of more than {TABLE_POINTS} points"),
            )
        };
        let mut tables = [[0.0f32; 4]; 16];
        let pe = match &model.material.youngs_of_t {
            Some(p) => encode_property(p, 0, &mut tables)
                .ok_or_else(|| table("material.elastic_temperature"))?,
            None => [0.0, model.material.youngs as f32, 0.0, 0.0],
        };
        let pc = encode_property(&model.material.specific_heat, 1, &mut tables)
            .ok_or_else(|| table("material.specific_heat"))?;
        let pk = encode_property(&model.material.conductivity, 2, &mut tables)
            .ok_or_else(|| table("material.conductivity"))?;
        // No expansion: a coefficient of 0, which leaves the stress-free density at rho0.
        let (pa, t_exp) = match &model.material.expansion {
            Some((a, t0)) => (
                encode_property(a, 3, &mut tables)
                    .ok_or_else(|| table("material.thermal_expansion"))?,
                *t0,
            ),
            None => ([0.0; 4], 0.0),
        };
        let (t_melt, latent, melt_range) = model.material.melting.unwrap_or((0.0, 0.0, 0.0));
        let n = particles.len() as u32;
        let groups = n.div_ceil(WG).max(1);
        let k = model.kernel;
        let (lo, hi) = model.domain;
        let cell = k.support();
        let mut dims = ((hi - lo) / cell).ceil().as_uvec3().max(glam::UVec3::ONE);
        if model.dim == 2 {
            dims.z = 1;
        }
        let ncells = dims.x * dims.y * dims.z;
        let origin = lo;
        let mat = &model.material;
        let (g, kb) = mat.moduli(s.workpiece.initial_temperature);
        if let FlowLaw::Bilinear { soft: Some(_), .. } = mat.flow {
            return Err(unsupported(
                "material.bilinear.thermal_softening",
                "thermal softening of the bilinear / Cowper-Symonds law",
            ));
        }
        let (law, f5, f6a, f7, f8, has_cs) = match mat.flow {
            FlowLaw::Elastic => (0, [0.0; 4], [0.0, 0.0], [0.0; 4], [0.0; 4], 0),
            FlowLaw::Bilinear {
                sigma0,
                ep,
                beta,
                cs,
                soft: _,
            } => (
                1,
                [sigma0 as f32, ep as f32, beta as f32, 0.0],
                cs.map_or([1.0, 1.0], |(p, d)| [p as f32, d as f32]),
                [0.0; 4],
                [0.0; 4],
                cs.is_some() as u32,
            ),
            FlowLaw::JohnsonCook {
                a,
                b,
                n,
                c,
                m,
                eps0,
                t_ref,
                t_melt,
            } => (
                2,
                [0.0; 4],
                [1.0, 1.0],
                [a as f32, b as f32, n as f32, c as f32],
                [m as f32, eps0 as f32, t_ref as f32, t_melt as f32],
                0,
            ),
        };
        let (eos, c0, slope, gamma0) = match mat.eos {
            EquationOfState::Linear => (0, 0.0, 0.0, 0.0),
            EquationOfState::MieGruneisen { c0, s, gamma0 } => (1, c0, s, gamma0),
        };
        let (dmg, d, dlim) = match mat.damage {
            DamageModel::None => (0, [0.0; 5], 0.0),
            DamageModel::FailureStrain(e) => (1, [0.0; 5], e),
            DamageModel::JohnsonCook { d } => (2, d, 0.0),
            DamageModel::Tensile(st) => (3, [0.0; 5], st),
            // f9.yzw: K_IC, residual friction, band width; f10.z: tensile strength.
            DamageModel::Brittle(b) => (
                4,
                [b.toughness, b.residual_friction, b.band_width, 0.0, 0.0],
                b.tensile_strength,
            ),
        };
        let cp = match mat.specific_heat {
            Property::Constant { value } => value,
            _ => 1.0,
        };
        // Both kernels' shape functions are 1 at r = 0, so W(0) is the normalisation.
        let norm = k.eval(0.0).0;
        let sv = &s.solver;
        let params = Params {
            u: [
                [n, model.dim, (k.kind == KernelKind::Wendland) as u32, law],
                [sv.correction as u32, eos, dmg, has_cs],
                [dims.x, dims.y, dims.z, ncells],
                [
                    s.thermal.enabled as u32,
                    groups,
                    if s.thermal.enabled {
                        match s.thermal.conduction {
                            Conduction::None => 0,
                            Conduction::Brookshaw => 1,
                            Conduction::Pse => 2,
                        }
                    } else {
                        0
                    },
                    sv.mechanics as u32,
                ],
            ],
            f: [
                [
                    k.h as f32,
                    cell as f32,
                    norm as f32,
                    k.w(model.spacing) as f32,
                ],
                [0.0, 0.0, 0.0, cell as f32],
                [0.0, mat.rho0 as f32, g as f32, kb as f32],
                [
                    sv.av_alpha as f32,
                    sv.av_beta as f32,
                    sv.artificial_stress as f32,
                    sv.artificial_stress_exponent as f32,
                ],
                [
                    sv.xsph as f32,
                    mat.rate_divisor as f32,
                    s.thermal.taylor_quinney as f32,
                    cp as f32,
                ],
                [f5[0], f5[1], f5[2], t_exp as f32],
                [f6a[0], f6a[1], c0 as f32, slope as f32],
                f7,
                f8,
                [gamma0 as f32, d[0] as f32, d[1] as f32, d[2] as f32],
                [d[3] as f32, d[4] as f32, dlim as f32, 0.0],
            ],
            u4: [
                model.tool.is_some() as u32,
                model
                    .tool
                    .as_ref()
                    .map_or(0, |t| t.mesh.triangles.len() as u32),
                model.tool.is_some() as u32,
                0,
            ],
            tool: tool_params(&model, origin),
            props: [pe, pc, pk, pa],
            tables,
            f15: [
                model.material.poisson as f32,
                (2.0 / (k.second_moment() * k.h * k.h)) as f32,
                latent as f32,
                t_melt as f32,
            ],
            f16: {
                let e = (hi - lo).as_vec3();
                [e.x, e.y, e.z, melt_range as f32]
            },
            f17: [
                model.scenario.contact.friction_speed_drop as f32,
                model.scenario.contact.friction_decay_speed as f32,
                0.0,
                0.0,
            ],
        };
        let params_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("params"),
            contents: bytemuck::bytes_of(&params),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let p = &particles;
        let v4 = |f: &dyn Fn(usize) -> [f32; 4]| -> Vec<[f32; 4]> { (0..p.len()).map(f).collect() };
        let rel = |x: DVec3| (x - origin).as_vec3();
        let init: Vec<(&str, Vec<u8>)> = vec![
            (
                "pos",
                bytemuck::cast_slice(&v4(&|i| {
                    let x = rel(p.x[i]);
                    [x.x, x.y, x.z, p.m[i] as f32]
                }))
                .to_vec(),
            ),
            (
                "vel",
                bytemuck::cast_slice(&v4(&|i| {
                    let v = p.v[i].as_vec3();
                    [v.x, v.y, v.z, p.rho[i] as f32]
                }))
                .to_vec(),
            ),
            (
                "s_a",
                bytemuck::cast_slice(&v4(&|i| sym_a(&p.s[i]))).to_vec(),
            ),
            (
                "s_b",
                bytemuck::cast_slice(&v4(&|i| {
                    let s = &p.s[i];
                    [
                        s.z_axis.x as f32,
                        s.z_axis.y as f32,
                        p.p[i] as f32,
                        p.eps_p[i] as f32,
                    ]
                }))
                .to_vec(),
            ),
            (
                "back_a",
                bytemuck::cast_slice(&v4(&|i| sym_a(&p.back[i]))).to_vec(),
            ),
            (
                "back_b",
                bytemuck::cast_slice(&v4(&|i| {
                    let s = &p.back[i];
                    [
                        s.z_axis.x as f32,
                        s.z_axis.y as f32,
                        p.eps_p_rate[i] as f32,
                        p.strain_rate[i] as f32,
                    ]
                }))
                .to_vec(),
            ),
            (
                "aux",
                bytemuck::cast_slice(&v4(&|i| {
                    [
                        p.temp[i] as f32,
                        p.e[i] as f32,
                        p.damage[i] as f32,
                        f32::from_bits(p.flags[i] as u32),
                    ]
                }))
                .to_vec(),
            ),
            (
                "vfix",
                bytemuck::cast_slice(&v4(&|i| {
                    let v = p.v_fixed[i].as_vec3();
                    [v.x, v.y, v.z, 0.0]
                }))
                .to_vec(),
            ),
        ];
        // The triangles, then their grid (the contact pass looks up the particle's cell).
        let tri_records = model.tool.as_ref().map_or_else(
            || vec![[0.0f32; 4]; 10],
            |t| {
                let mut r = t.mesh.gpu_records();
                r.extend(t.mesh.gpu_grid());
                r
            },
        );
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC;
        let mut buffers: Vec<wgpu::Buffer> = init
            .iter()
            .map(|(name, bytes)| {
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(name),
                    contents: bytes,
                    usage: storage,
                })
            })
            .collect();
        let nn = n.max(1) as u64;
        let sizes: [(&str, u64); 10] = [
            ("acc", 16 * nn),
            ("minv", 32 * nn),
            ("art", 32 * nn),
            ("xsph", 16 * nn),
            ("cell_count", 4 * (ncells as u64 + 1)),
            ("cell_start", 4 * (ncells as u64 + 1)),
            ("sorted", 4 * nn),
            ("red", 32),
            ("partials", 32 * groups as u64),
            ("cpart", 32 * groups as u64),
        ];
        for (name, size) in sizes {
            if name == "cpart" {
                // The tool's triangles sit between `partials` and `cpart` (binding 21).
                buffers.push(
                    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("tri"),
                        contents: bytemuck::cast_slice(&tri_records),
                        usage: storage,
                    }),
                );
            }
            buffers.push(device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(name),
                size,
                usage: storage,
                mapped_at_creation: false,
            }));
        }
        let max_binding = device.limits().max_storage_buffer_binding_size;
        if let Some(b) = buffers.iter().find(|b| b.size() > max_binding) {
            return Err(GpuError::Unsupported(format!(
                "buffer of {} bytes exceeds the adapter's storage binding limit of {max_binding} bytes; use fewer particles or a coarser domain",
                b.size()
            )));
        }
        let compute = wgpu::ShaderStages::COMPUTE;
        let mut entries = vec![buffer_entry(0, compute, wgpu::BufferBindingType::Uniform)];
        for b in 1..=buffers.len() as u32 {
            entries.push(buffer_entry(
                b,
                compute,
                wgpu::BufferBindingType::Storage { read_only: false },
            ));
        }
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sph"),
            entries: &entries,
        });
        let mut bind = vec![wgpu::BindGroupEntry {
            binding: 0,
            resource: params_buf.as_entire_binding(),
        }];
        for (k, b) in buffers.iter().enumerate() {
            bind.push(wgpu::BindGroupEntry {
                binding: k as u32 + 1,
                resource: b.as_entire_binding(),
            });
        }
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sph"),
            layout: &layout,
            entries: &bind,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("sph"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        // Shader and pipeline errors are captured and returned, not left to wgpu's panicking
        // default handler.
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let pipelines: Vec<wgpu::ComputePipeline> = PASSES
            .iter()
            .map(|(name, src)| {
                let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(name),
                    source: wgpu::ShaderSource::Wgsl(format!("{COMMON}\n{src}").into()),
                });
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(name),
                    layout: Some(&pipeline_layout),
                    module: &module,
                    entry_point: Some("main"),
                    compilation_options: Default::default(),
                    cache: None,
                })
            })
            .collect();
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Unsupported(format!(
                "the adapter `{adapter}` rejected the compute shaders: {err}"
            )));
        }
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("staging"),
            // Whole fields are read back one 16-byte-per-particle array at a time.
            size: (16 * nn).max(64 * groups as u64 + 32),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut solver = GpuSolver {
            model,
            particles,
            device,
            queue,
            adapter,
            params,
            params_buf,
            buffers,
            pipelines,
            bind_group,
            staging,
            n,
            groups,
            ncells,
            origin,
            time: 0.0,
            step: 0,
            dt: 0.0,
            plastic_work: 0.0,
            friction_work: 0.0,
            external_work: 0.0,
            ejected: 0,
            ejected_intact: 0,
            dirty: false,
            display: None,
        };
        solver.dt = solver.initial_dt();
        Ok(solver)
    }

    /// The display buffer (one `vec4` per particle in id order: position relative to
    /// [`GpuSolver::origin`] and a field value), filled by [`GpuSolver::update_display`].
    pub fn display_buffer(&mut self) -> wgpu::Buffer {
        if self.display.is_none() {
            self.display = Some(display::DisplayPass::new(self));
        }
        self.display.as_ref().unwrap().buffer.clone()
    }

    /// Write field `field` (the snapshot store's field index) of the live state into the
    /// display buffer, on the GPU.
    pub fn update_display(&mut self, field: u32) {
        if self.display.is_none() {
            self.display = Some(display::DisplayPass::new(self));
        }
        let pass = self.display.as_ref().unwrap();
        pass.run(self, field);
    }

    /// The grid origin that GPU positions are relative to (m).
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// The device and queue the solver runs on.
    pub fn device(&self) -> (&wgpu::Device, &wgpu::Queue) {
        (&self.device, &self.queue)
    }

    /// Open the default adapter (see [`GpuContext::new`]) and build the solver on it.
    pub fn with_default_adapter(model: Model, particles: Particles) -> Result<Self, GpuError> {
        let ctx = GpuContext::new()?;
        let name = ctx.describe();
        Self::new(ctx.device, ctx.queue, name, model, particles)
    }

    fn initial_dt(&self) -> f64 {
        super::timestep::stable_dt(&self.model, &self.particles)
    }

    fn buffer(&self, name: &str) -> &wgpu::Buffer {
        let names = [
            "pos",
            "vel",
            "s_a",
            "s_b",
            "back_a",
            "back_b",
            "aux",
            "vfix",
            "acc",
            "minv",
            "art",
            "xsph",
            "cell_count",
            "cell_start",
            "sorted",
            "red",
            "partials",
            "tri",
            "cpart",
        ];
        debug_assert_eq!(names.len(), self.buffers.len());
        &self.buffers[names.iter().position(|n| *n == name).expect("buffer name")]
    }

    /// Copy `size` bytes of a buffer back to the host (blocking).
    fn read(&self, name: &str, size: u64) -> Result<Vec<u8>, GpuError> {
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(self.buffer(name), 0, &self.staging, 0, size);
        self.queue.submit([enc.finish()]);
        self.map_staging(size)
    }

    fn map_staging(&self, size: u64) -> Result<Vec<u8>, GpuError> {
        let slice = self.staging.slice(0..size);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| GpuError::Readback(e.to_string()))?
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        let out = slice.get_mapped_range().to_vec();
        self.staging.unmap();
        Ok(out)
    }

    fn do_step(&mut self) -> Result<StepStats, SimError> {
        let dt = self.dt;
        self.params.f[2][0] = dt as f32;
        self.params.tool = tool_params(&self.model, self.origin);
        self.queue
            .write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&self.params));
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.clear_buffer(self.buffer("cell_count"), 0, None);
        enc.clear_buffer(self.buffer("red"), 0, None);
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_bind_group(0, &self.bind_group, &[]);
            for (k, (name, _)) in PASSES.iter().enumerate() {
                pass.set_pipeline(&self.pipelines[k]);
                let groups = self.workgroups(name);
                pass.dispatch_workgroups(groups, 1, 1);
            }
        }
        // partials: two vec4 per workgroup; cpart: two vec4 per workgroup.
        let partial_bytes = 32 * self.groups as u64;
        enc.copy_buffer_to_buffer(self.buffer("partials"), 0, &self.staging, 0, partial_bytes);
        enc.copy_buffer_to_buffer(self.buffer("red"), 0, &self.staging, partial_bytes, 32);
        enc.copy_buffer_to_buffer(
            self.buffer("cpart"),
            0,
            &self.staging,
            partial_bytes + 32,
            partial_bytes,
        );
        self.queue.submit([enc.finish()]);
        let bytes = self
            .map_staging(2 * partial_bytes + 32)
            .map_err(|e| SimError::Neighbours {
                step: self.step,
                time: self.time,
                message: e.to_string(),
            })?;
        let parts: &[[f32; 4]] = bytemuck::cast_slice(&bytes[..partial_bytes as usize]);
        let (mut ke, mut ie, mut dwp, mut power) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let mut reaction = DVec3::ZERO;
        for pair in parts.chunks_exact(2) {
            ke += pair[0][0] as f64;
            ie += pair[0][1] as f64;
            dwp += pair[0][2] as f64;
            power += pair[0][3] as f64;
            reaction += DVec3::new(pair[1][0] as f64, pair[1][1] as f64, pair[1][2] as f64);
        }
        let cparts: &[[f32; 4]] = bytemuck::cast_slice(
            &bytes[partial_bytes as usize + 32..(2 * partial_bytes + 32) as usize],
        );
        let (mut force, mut friction, mut stored, mut count) =
            (DVec3::ZERO, 0.0f64, 0.0f64, 0.0f64);
        for pair in cparts.chunks_exact(2) {
            force += DVec3::new(pair[0][0] as f64, pair[0][1] as f64, pair[0][2] as f64);
            friction += pair[0][3] as f64;
            stored += pair[1][0] as f64;
            count += pair[1][1] as f64;
        }
        let max_speed = f32::from_bits(u32::from_le_bytes(
            bytes[partial_bytes as usize..partial_bytes as usize + 4]
                .try_into()
                .unwrap(),
        )) as f64;
        let peak = |k: usize| {
            let o = partial_bytes as usize + 4 * k;
            f32::from_bits(u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap())) as f64
        };
        self.time += dt;
        self.step += 1;
        self.dirty = true;
        // The drift pass froze particles that left the domain and counted them (red[5]: all,
        // red[6]: intact, red[7]: 1 + index of an intact one); the same rule as the CPU's.
        let word = |k: usize| {
            let o = partial_bytes as usize + 4 * k;
            u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap())
        };
        let (out, intact, last) = (word(5) as u64, word(6) as u64, word(7));
        if intact > 0 && self.ejected_intact + intact > (self.n as u64 / 100).max(1) {
            let i = (last - 1) as usize;
            let (step, time) = (self.step, self.time);
            if let Err(e) = self.sync() {
                eprintln!("warning: {e}");
            }
            let x = self.particles.x[i];
            return Err(SimError::LeftDomain {
                step,
                time,
                id: self.particles.id[i],
                x: x.x,
                y: x.y,
                z: x.z,
            });
        }
        self.ejected += out;
        self.ejected_intact += intact;
        if !max_speed.is_finite() || !ke.is_finite() || !ie.is_finite() {
            return Err(SimError::NonFinite {
                step: self.step,
                time: self.time,
                id: u32::MAX,
                field: "velocity or energy (GPU reduction)",
            });
        }
        self.plastic_work += dwp;
        self.friction_work += friction;
        let scale = self.model.force_scale;
        let tool_v = self.model.tool.as_ref().map_or(DVec3::ZERO, |t| t.velocity);
        self.external_work += -force.dot(tool_v) * scale * dt + power * scale * dt;
        if let Some(t) = self.model.tool.as_mut() {
            let lift = t.advance(dt, force * scale);
            self.external_work -= force.y * scale * lift;
        }
        let vt = self
            .model
            .tool
            .as_ref()
            .map_or(0.0, |t| t.velocity.length());
        let h = self.model.kernel.h;
        self.dt = self.model.scenario.solver.cfl * h / max_speed.max(vt).max(1e-30);
        let diffusivity = peak(4);
        if diffusivity > 0.0 {
            // Explicit diffusion limit, as on the CPU: dt <= 0.1 h^2 rho c_p / k.
            let limit = 0.1 * h * h / diffusivity;
            self.dt = if self.model.scenario.solver.mechanics {
                self.dt.min(limit)
            } else {
                limit
            };
        }
        Ok(StepStats {
            step: self.step,
            time: self.time,
            dt,
            tool_position: self.model.tool.as_ref().map_or(DVec3::ZERO, |t| t.position),
            tool_force: force * scale,
            kinetic: ke * scale,
            internal: ie * scale,
            plastic: self.plastic_work * scale,
            contact: (self.friction_work + stored) * scale,
            friction: self.friction_work * scale,
            external: self.external_work,
            particles_in_contact: count.round() as u32,
            max_von_mises: peak(1),
            max_temperature: peak(2),
            max_pressure: peak(3),
            reaction_moving: reaction * scale,
        })
    }

    /// Workgroups a pass dispatches: one for the scan, one thread per cell for the sort, one
    /// per particle otherwise.
    fn workgroups(&self, pass: &str) -> u32 {
        match pass {
            "grid_scan" => 1,
            "grid_sort" => self.ncells.div_ceil(WG).max(1),
            _ => self.groups,
        }
    }

    /// Bring the host copy of the particles up to date.
    fn sync(&mut self) -> Result<(), GpuError> {
        if !self.dirty {
            return Ok(());
        }
        let n = self.n as u64;
        let f4 = |bytes: Vec<u8>| -> Vec<[f32; 4]> { bytemuck::cast_slice(&bytes).to_vec() };
        let pos = f4(self.read("pos", 16 * n)?);
        let vel = f4(self.read("vel", 16 * n)?);
        let sa = f4(self.read("s_a", 16 * n)?);
        let sb = f4(self.read("s_b", 16 * n)?);
        let ba = f4(self.read("back_a", 16 * n)?);
        let bb = f4(self.read("back_b", 16 * n)?);
        let aux = f4(self.read("aux", 16 * n)?);
        let o = self.origin;
        let p = &mut self.particles;
        for i in 0..p.len() {
            p.x[i] = o + DVec3::new(pos[i][0] as f64, pos[i][1] as f64, pos[i][2] as f64);
            p.v[i] = DVec3::new(vel[i][0] as f64, vel[i][1] as f64, vel[i][2] as f64);
            p.rho[i] = vel[i][3] as f64;
            p.s[i] = sym_from(sa[i], sb[i]);
            p.p[i] = sb[i][2] as f64;
            p.eps_p[i] = sb[i][3] as f64;
            p.back[i] = sym_from(ba[i], bb[i]);
            p.eps_p_rate[i] = bb[i][2] as f64;
            p.strain_rate[i] = bb[i][3] as f64;
            p.temp[i] = aux[i][0] as f64;
            p.e[i] = aux[i][1] as f64;
            p.damage[i] = aux[i][2] as f64;
            p.flags[i] = (aux[i][3].to_bits() & 0xff) as u8;
        }
        self.dirty = false;
        Ok(())
    }

    /// Wall time of each pass over `steps` steps, each pass submitted alone and waited for
    /// (for the benchmark's split; slower than `step`, which submits a step at once).
    pub fn profile_passes(&mut self, steps: u32) -> Result<Vec<(&'static str, f64)>, GpuError> {
        let mut times = vec![0.0; PASSES.len() + 1];
        for _ in 0..steps {
            self.params.f[2][0] = self.dt as f32;
            self.params.tool = tool_params(&self.model, self.origin);
            self.queue
                .write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&self.params));
            for k in 0..=PASSES.len() {
                let t0 = std::time::Instant::now();
                let mut enc = self.device.create_command_encoder(&Default::default());
                if k == 0 {
                    enc.clear_buffer(self.buffer("cell_count"), 0, None);
                    enc.clear_buffer(self.buffer("red"), 0, None);
                } else {
                    let mut pass = enc.begin_compute_pass(&Default::default());
                    pass.set_bind_group(0, &self.bind_group, &[]);
                    pass.set_pipeline(&self.pipelines[k - 1]);
                    let groups = self.workgroups(PASSES[k - 1].0);
                    pass.dispatch_workgroups(groups, 1, 1);
                }
                self.queue.submit([enc.finish()]);
                self.device
                    .poll(wgpu::PollType::wait_indefinitely())
                    .map_err(|e| GpuError::Readback(e.to_string()))?;
                times[k] += t0.elapsed().as_secs_f64();
            }
            self.time += self.dt;
            self.step += 1;
            self.dirty = true;
        }
        let mut out = vec![("clear", times[0])];
        for (k, (name, _)) in PASSES.iter().enumerate() {
            out.push((name, times[k + 1]));
        }
        Ok(out)
    }

    /// GPU memory held by this solver's buffers (bytes).
    pub fn gpu_bytes(&self) -> u64 {
        self.buffers.iter().map(|b| b.size()).sum::<u64>()
            + self.staging.size()
            + self.params_buf.size()
    }

    pub fn cells(&self) -> u32 {
        self.ncells
    }
}

/// Tool rows of the parameters: offset of the tool frame from the local origin, contact offset,
/// velocity, penalty, mesh bounds, friction and friction heat fraction.
fn tool_params(model: &Model, origin: DVec3) -> [[f32; 4]; 4] {
    let c = &model.scenario.contact;
    let th = &model.scenario.thermal;
    match &model.tool {
        None => [[0.0; 4]; 4],
        Some(t) => {
            let off = (t.position - origin).as_vec3();
            let v = t.velocity.as_vec3();
            let (lo, hi) = t.mesh.bounds();
            let heat = if th.enabled {
                th.friction_heat_fraction
            } else {
                0.0
            };
            [
                [off.x, off.y, off.z, (c.offset * model.spacing) as f32],
                [v.x, v.y, v.z, c.penalty as f32],
                [lo.x as f32, lo.y as f32, lo.z as f32, c.friction as f32],
                [hi.x as f32, hi.y as f32, hi.z as f32, heat as f32],
            ]
        }
    }
}

fn sym_a(s: &DMat3) -> [f32; 4] {
    [
        s.x_axis.x as f32,
        s.y_axis.y as f32,
        s.z_axis.z as f32,
        s.y_axis.x as f32,
    ]
}

fn sym_from(a: [f32; 4], b: [f32; 4]) -> DMat3 {
    let (xx, yy, zz, xy, xz, yz) = (
        a[0] as f64,
        a[1] as f64,
        a[2] as f64,
        a[3] as f64,
        b[0] as f64,
        b[1] as f64,
    );
    DMat3::from_cols(
        DVec3::new(xx, xy, xz),
        DVec3::new(xy, yy, yz),
        DVec3::new(xz, yz, zz),
    )
}

impl Solver for GpuSolver {
    fn step(&mut self) -> Result<StepStats, SimError> {
        self.do_step()
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn steps_done(&self) -> u64 {
        self.step
    }
    fn particles(&mut self) -> &Particles {
        if let Err(e) = self.sync() {
            eprintln!("warning: {e}");
        }
        &self.particles
    }
    fn model(&self) -> &Model {
        &self.model
    }
    fn ejected(&self) -> u64 {
        self.ejected
    }
    fn backend_name(&self) -> String {
        format!("gpu ({})", self.adapter)
    }
    fn stepping(&mut self, steps: &mut (dyn FnMut(&mut dyn Solver) + Send)) {
        steps(self)
    }
}
