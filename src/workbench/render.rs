//! The viewport renderer: plain wgpu, so it runs inside Bevy's render world (on Bevy's device,
//! into the viewport image) and in tests. Particles are one instanced draw of camera-facing
//! triangles (spheres) or quads (discs) read from the display buffer (`shaders/particles.wgsl`); the tool is a triangle list.

use crate::sim::gpu::buffer_entry;
use glam::{Mat4, Vec3};

/// Everything one frame of the viewport needs.
pub struct DrawInput<'a> {
    pub display: &'a wgpu::Buffer,
    pub particles: u32,
    pub view_proj: Mat4,
    pub right: Vec3,
    pub up: Vec3,
    /// Half the drawn size of a particle (m).
    pub half_size: f32,
    /// Spheres (3-D) or flat discs (plane strain).
    pub spheres: bool,
    /// Colour range of the field (SI).
    pub range: (f32, f32),
    /// The colour map (an index into `fields::COLOUR_MAPS`).
    pub colour_map: u32,
    /// The tool's offset in display space, when a tool is drawn.
    pub tool_offset: Option<Vec3>,
    pub background: [f64; 3],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ViewUniform {
    view_proj: [[f32; 4]; 4],
    right: [f32; 4],
    up: [f32; 4],
    range: [f32; 4],
    tool: [f32; 4],
}

pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

pub struct ViewportRenderer {
    particles: wgpu::RenderPipeline,
    tool: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    uniform: wgpu::Buffer,
    bind_group: Option<(wgpu::Buffer, wgpu::BindGroup)>,
    depth: Option<(wgpu::Extent3d, wgpu::TextureView)>,
    tool_vertices: Option<(u64, wgpu::Buffer, u32)>,
}

impl ViewportRenderer {
    /// Pipelines for a colour target of `format`.
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("particles"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/particles.wgsl").into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("viewport"),
            entries: &[
                buffer_entry(
                    0,
                    wgpu::ShaderStages::VERTEX_FRAGMENT,
                    wgpu::BufferBindingType::Uniform,
                ),
                buffer_entry(
                    1,
                    wgpu::ShaderStages::VERTEX,
                    wgpu::BufferBindingType::Storage { read_only: true },
                ),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("viewport"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let depth_stencil = Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        });
        let target = [Some(wgpu::ColorTargetState {
            format,
            blend: None,
            write_mask: wgpu::ColorWrites::ALL,
        })];
        let pipeline = |label: &str, vs: &str, fs: &str, buffers: &[wgpu::VertexBufferLayout]| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: depth_stencil.clone(),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &target,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let particles = pipeline("particles", "particle_vs", "particle_fs", &[]);
        let tool = pipeline(
            "tool",
            "tool_vs",
            "tool_fs",
            &[wgpu::VertexBufferLayout {
                array_stride: 12,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &[wgpu::VertexAttribute {
                    format: wgpu::VertexFormat::Float32x3,
                    offset: 0,
                    shader_location: 0,
                }],
            }],
        );
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("viewport view"),
            size: std::mem::size_of::<ViewUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ViewportRenderer {
            particles,
            tool,
            layout,
            uniform,
            bind_group: None,
            depth: None,
            tool_vertices: None,
        }
    }

    /// Upload the tool's triangles (display space, relative to the tool's reference point);
    /// `generation` changes when the tool does.
    pub fn set_tool(&mut self, device: &wgpu::Device, generation: u64, vertices: &[Vec3]) {
        if self
            .tool_vertices
            .as_ref()
            .is_some_and(|t| t.0 == generation)
        {
            return;
        }
        use wgpu::util::DeviceExt;
        let data: Vec<[f32; 3]> = vertices.iter().map(|v| v.to_array()).collect();
        let buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("tool vertices"),
            contents: if data.is_empty() {
                &[0u8; 12]
            } else {
                bytemuck::cast_slice(&data)
            },
            usage: wgpu::BufferUsages::VERTEX,
        });
        self.tool_vertices = Some((generation, buf, data.len() as u32));
    }

    /// Draw a frame into `target` (a view of a texture of `size`).
    pub fn draw(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: &wgpu::TextureView,
        size: wgpu::Extent3d,
        input: &DrawInput,
    ) {
        if self.depth.as_ref().is_none_or(|d| d.0 != size) {
            let tex = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("viewport depth"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            });
            self.depth = Some((size, tex.create_view(&Default::default())));
        }
        if self
            .bind_group
            .as_ref()
            .is_none_or(|(b, _)| b != input.display)
        {
            let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("viewport"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: self.uniform.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: input.display.as_entire_binding(),
                    },
                ],
            });
            self.bind_group = Some((input.display.clone(), bg));
        }
        let tool = input.tool_offset.unwrap_or(Vec3::ZERO);
        let u = ViewUniform {
            view_proj: input.view_proj.to_cols_array_2d(),
            right: input.right.extend(input.half_size).to_array(),
            up: input
                .up
                .extend(if input.spheres { 1.0 } else { 0.0 })
                .to_array(),
            range: [input.range.0, input.range.1, input.colour_map as f32, 0.0],
            tool: tool
                .extend(input.tool_offset.is_some() as u32 as f32)
                .to_array(),
        };
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let [r, g, b] = input.background;
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("viewport"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a: 1.0 }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth.as_ref().unwrap().1,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.bind_group.as_ref().unwrap().1, &[]);
            if input.particles > 0 {
                pass.set_pipeline(&self.particles);
                // Must match particle_vs: a triangle per sphere, a quad per disc.
                let corners = if input.spheres { 3 } else { 6 };
                pass.draw(0..corners * input.particles, 0..1);
            }
            if let (Some(_), Some((_, buf, count))) = (input.tool_offset, &self.tool_vertices) {
                if *count > 0 {
                    pass.set_pipeline(&self.tool);
                    pass.set_vertex_buffer(0, buf.slice(..));
                    pass.draw(0..*count, 0..1);
                }
            }
        }
        queue.submit([enc.finish()]);
    }
}

/// Linear RGB of an sRGB colour (the viewport clears in linear space).
pub fn srgb_to_linear(c: [f64; 3]) -> [f64; 3] {
    c.map(|v| {
        if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::gpu::GpuContext;
    use crate::workbench::camera::OrbitCamera;

    /// A colour target of `w` x `h` pixels with a renderer, read back after each draw.
    struct Target {
        tex: wgpu::Texture,
        renderer: ViewportRenderer,
        w: u32,
        h: u32,
    }

    impl Target {
        fn new(device: &wgpu::Device, w: u32, h: u32) -> Self {
            let format = wgpu::TextureFormat::Rgba8UnormSrgb;
            let tex = device.create_texture(&wgpu::TextureDescriptor {
                label: None,
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            Self {
                tex,
                renderer: ViewportRenderer::new(device, format),
                w,
                h,
            }
        }

        /// Draw and return the image's RGBA bytes, row by row.
        fn draw(
            &mut self,
            device: &wgpu::Device,
            queue: &wgpu::Queue,
            input: &DrawInput,
        ) -> Vec<u8> {
            let (w, h) = (self.w, self.h);
            let size = self.tex.size();
            let view = self.tex.create_view(&Default::default());
            self.renderer.draw(device, queue, &view, size, input);
            let staging = device.create_buffer(&wgpu::BufferDescriptor {
                label: None,
                size: (w * h * 4) as u64,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let mut enc = device.create_command_encoder(&Default::default());
            enc.copy_texture_to_buffer(
                self.tex.as_image_copy(),
                wgpu::TexelCopyBufferInfo {
                    buffer: &staging,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(w * 4),
                        rows_per_image: None,
                    },
                },
                size,
            );
            queue.submit([enc.finish()]);
            staging.slice(..).map_async(wgpu::MapMode::Read, |_| {});
            device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
            let px = staging.slice(..).get_mapped_range().to_vec();
            px
        }
    }

    fn context() -> GpuContext {
        GpuContext::new().unwrap_or_else(|e| {
            panic!("{e}\n(install a Vulkan driver: apt-get install mesa-vulkan-drivers libvulkan1)")
        })
    }

    /// A 3-D block drawn from its visible shell only looks as the whole block does, from an
    /// oblique view where a layer under the surface would show between touching spheres.
    #[test]
    fn a_block_drawn_from_its_shell_looks_as_the_whole_block() {
        let ctx = context();
        let (device, queue) = (&ctx.device, &ctx.queue);
        use wgpu::util::DeviceExt;
        let dx = 0.5e-6_f32;
        let n = [48usize, 24, 24];
        let mut pts = Vec::new();
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let x = [i as f32 * dx, j as f32 * dx, k as f32 * dx];
                    // A field that varies inside, so hidden colours would show if drawn wrong.
                    pts.push([x[0], x[1], x[2], ((i * 7 + j * 3 + k) % 10) as f32]);
                }
            }
        }
        let all = pts.len() as u32;
        let mut shell = pts.clone();
        let drawn = crate::workbench::shell::shell_first(&mut shell, dx) as u32;
        assert!(drawn < all / 2, "{drawn} of {all} drawn");
        let (w, h) = (320u32, 200u32);
        let aspect = w as f32 / h as f32;
        let extent = Vec3::new(n[0] as f32, n[1] as f32, n[2] as f32) * dx;
        // The default 3-D view (oblique: yaw and pitch off the axes).
        let cam = OrbitCamera::fit(Vec3::ZERO, extent, false, aspect);
        let (right, up) = cam.basis();
        let mut target = Target::new(device, w, h);
        let mut image = |data: &[[f32; 4]], particles: u32, radius: f32| {
            let display = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: None,
                contents: bytemuck::cast_slice(data),
                usage: wgpu::BufferUsages::STORAGE,
            });
            target.draw(
                device,
                queue,
                &DrawInput {
                    display: &display,
                    particles,
                    view_proj: cam.view_projection(aspect),
                    right,
                    up,
                    half_size: radius * dx,
                    spheres: true,
                    range: (0.0, 10.0),
                    colour_map: 0,
                    tool_offset: None,
                    background: [0.0; 3],
                },
            )
        };
        let differ = |a: &[u8], b: &[u8]| {
            a.chunks(4)
                .zip(b.chunks(4))
                .filter(|(a, b)| (0..3).any(|c| (a[c] as i32 - b[c] as i32).abs() > 8))
                .count()
        };
        let r = crate::workbench::shell::SPHERE_RADIUS;
        let whole = image(&pts, all, r);
        let lit = whole.chunks(4).filter(|p| p[..3] != [0, 0, 0]).count();
        assert!(lit > (w * h / 10) as usize, "the block covers {lit} pixels");
        let d = differ(&whole, &image(&shell, drawn, r));
        assert!(
            d * 200 < lit,
            "{d} of {lit} pixels differ between the whole block and its shell"
        );
        // The checks can fail: touching spheres (radius half a spacing) leave gaps between a
        // layer's spheres, through which the hidden layer under the shell shows.
        let touching = differ(&image(&pts, all, 0.5), &image(&shell, drawn, 0.5));
        assert!(
            touching * 200 > lit,
            "touching spheres: only {touching} pixels differ"
        );
        // One face only is plainly different.
        let mut thin = pts.clone();
        thin.sort_by_key(|p| std::cmp::Reverse((p[2] / dx).round() as i64));
        let one_face = (n[0] * n[1]) as u32;
        let d_face = differ(&whole, &image(&thin, one_face, r));
        assert!(
            d_face * 200 > lit,
            "one face only differs in {d_face} pixels"
        );
    }

    /// Render two particles, one at each end of the colour range, and read the image back:
    /// each appears where the camera projects it, in its colour-map colour; a NaN particle
    /// (failed) is left out.
    #[test]
    fn particles_are_drawn_from_the_display_buffer_in_their_colours() {
        let ctx = context();
        let (device, queue) = (&ctx.device, &ctx.queue);
        use wgpu::util::DeviceExt;
        let pts: [[f32; 4]; 3] = [
            [1e-6, 1e-6, 0.0, 0.0],
            [3e-6, 1e-6, 0.0, 10.0],
            [2e-6, 1e-6, 0.0, f32::NAN],
        ];
        let display = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytemuck::cast_slice(&pts),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let (w, h) = (64u32, 32u32);
        let aspect = w as f32 / h as f32;
        let cam = OrbitCamera::fit(Vec3::ZERO, Vec3::new(4e-6, 2e-6, 0.0), true, aspect);
        let (right, up) = cam.basis();
        let mut r = Target::new(device, w, h);
        // Every colour map, as the colour bar draws it.
        for map in 0..crate::workbench::fields::COLOUR_MAPS.len() {
            let px = r.draw(
                device,
                queue,
                &DrawInput {
                    display: &display,
                    particles: 3,
                    view_proj: cam.view_projection(aspect),
                    right,
                    up,
                    half_size: 0.25e-6,
                    spheres: false,
                    range: (0.0, 10.0),
                    colour_map: map as u32,
                    tool_offset: None,
                    background: [0.0; 3],
                },
            );
            let at = |p: [f32; 4]| {
                let ndc = cam.project(Vec3::new(p[0], p[1], p[2]), aspect);
                let x = ((ndc.x + 1.0) * 0.5 * w as f32) as usize;
                let y = ((1.0 - ndc.y) * 0.5 * h as f32) as usize;
                let o = 4 * (y * w as usize + x);
                [px[o], px[o + 1], px[o + 2]]
            };
            for (p, t) in [(pts[0], 0.0), (pts[1], 1.0)] {
                let want = crate::workbench::fields::colour_in(map, t);
                // The centre and four points at 0.7 of the radius toward the diagonals: the
                // whole disc is drawn, not a part of its quad.
                let r = 0.7 * 0.25e-6 / std::f32::consts::SQRT_2;
                for (dx, dy) in [(0.0, 0.0), (r, r), (-r, r), (r, -r), (-r, -r)] {
                    let q = [p[0] + dx, p[1] + dy, p[2], p[3]];
                    let got = at(q);
                    for c in 0..3 {
                        assert!(
                            (got[c] as i32 - want[c] as i32).abs() <= 3,
                            "map {map}, particle at {p:?}, point {q:?}: {got:?}, expected {want:?}"
                        );
                    }
                }
            }
            assert_eq!(at(pts[2]), [0, 0, 0], "a failed particle is not drawn");
        }
    }
}
