//! The display pass: the workbench draws particles from a GPU buffer of one `vec4` per particle
//! (position relative to the grid origin, field value) that this pass fills from the live state,
//! so drawing never reads the particles back to the host.

use super::GpuSolver;

/// Bytes per particle in the display buffer.
pub const DISPLAY_STRIDE: u64 = 16;

pub(super) struct DisplayPass {
    pub buffer: wgpu::Buffer,
    uniform: wgpu::Buffer,
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
}

impl DisplayPass {
    pub(super) fn new(s: &GpuSolver) -> Self {
        let device = &s.device;
        let n = s.n.max(1) as u64;
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("display"),
            size: DISPLAY_STRIDE * n,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST
                | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("display params"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let compute = wgpu::ShaderStages::COMPUTE;
        let storage = |binding: u32, read_only: bool| {
            super::buffer_entry(
                binding,
                compute,
                wgpu::BufferBindingType::Storage { read_only },
            )
        };
        let mut entries = vec![super::buffer_entry(
            0,
            compute,
            wgpu::BufferBindingType::Uniform,
        )];
        let inputs = ["pos", "vel", "s_a", "s_b", "back_b", "aux"];
        for k in 0..inputs.len() as u32 {
            entries.push(storage(k + 1, true));
        }
        entries.push(storage(inputs.len() as u32 + 1, false));
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("display"),
            entries: &entries,
        });
        let mut bind = vec![wgpu::BindGroupEntry {
            binding: 0,
            resource: uniform.as_entire_binding(),
        }];
        for (k, name) in inputs.iter().enumerate() {
            bind.push(wgpu::BindGroupEntry {
                binding: k as u32 + 1,
                resource: s.buffer(name).as_entire_binding(),
            });
        }
        bind.push(wgpu::BindGroupEntry {
            binding: inputs.len() as u32 + 1,
            resource: buffer.as_entire_binding(),
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("display"),
            layout: &layout,
            entries: &bind,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("display"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("display"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../../shaders/display.wgsl").into()),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("display"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        DisplayPass {
            buffer,
            uniform,
            pipeline,
            bind_group,
        }
    }

    pub(super) fn run(&self, s: &GpuSolver, field: u32) {
        let u = [field, s.n, 0, 0];
        s.queue
            .write_buffer(&self.uniform, 0, bytemuck::cast_slice(&u));
        let mut enc = s.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.dispatch_workgroups(s.n.div_ceil(256).max(1), 1, 1);
        }
        s.queue.submit([enc.finish()]);
    }
}
