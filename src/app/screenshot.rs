//! Headless rendering of a particle state to a PNG: an image render target, no window, no
//! winit (the externally driven pattern of Bevy 0.19's examples), so it runs on lavapipe.

use crate::sim::Particles;
use crate::workbench::fields::{colour, range, Field};
use bevy::app::SubApps;
use bevy::asset::RenderAssetUsages;
use bevy::camera::RenderTarget;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use bevy::render::render_resource::{
    Extent3d, PollType, TextureDimension, TextureFormat, TextureUsages,
};
use bevy::render::renderer::RenderDevice;
use bevy::render::view::screenshot::{save_to_disk, Screenshot};
use bevy::render::RenderPlugin;
use bevy::window::ExitCondition;
use std::path::Path;

/// What to draw: the particles (xy plane), the tool's triangles, and the colour field.
pub struct Scene {
    pub positions: Vec<[f64; 2]>,
    pub values: Vec<f64>,
    pub tool: Vec<[[f64; 2]; 3]>,
    pub spacing: f64,
}

impl Scene {
    pub fn from_state(p: &Particles, tool: Vec<[[f64; 2]; 3]>, spacing: f64, field: Field) -> Self {
        Scene {
            positions: p.x.iter().map(|x| [x.x, x.y]).collect(),
            values: field.values(p),
            tool,
            spacing,
        }
    }
}

fn particle_mesh(scene: &Scene, width: u32, height: u32) -> (Mesh, Mesh) {
    // Fit the particles (and the tool near them) into the image with a margin.
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &scene.positions {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let pad = 0.15 * (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let (cx, cy) = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
    let scale = ((width as f64) / (hi[0] - lo[0] + 2.0 * pad))
        .min((height as f64) / (hi[1] - lo[1] + 2.0 * pad));
    let to_px = |x: f64, y: f64| [((x - cx) * scale) as f32, ((y - cy) * scale) as f32, 0.0];
    let r = range(&scene.values);
    let half = (0.5 * scene.spacing * scale).max(0.75) as f32;
    let (mut pos, mut col, mut idx) = (Vec::new(), Vec::new(), Vec::new());
    for (k, p) in scene.positions.iter().enumerate() {
        let c = to_px(p[0], p[1]);
        let t = (scene.values[k] - r.0) / (r.1 - r.0);
        let rgb = colour(t);
        let lin = Color::srgb_u8(rgb[0], rgb[1], rgb[2])
            .to_linear()
            .to_f32_array();
        let base = pos.len() as u32;
        for (dx, dy) in [(-half, -half), (half, -half), (half, half), (-half, half)] {
            pos.push([c[0] + dx, c[1] + dy, 0.0]);
            col.push(lin);
        }
        idx.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    let particles = Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, pos)
    .with_inserted_attribute(Mesh::ATTRIBUTE_COLOR, col)
    .with_inserted_indices(Indices::U32(idx));
    let mut tpos = Vec::new();
    for t in &scene.tool {
        for v in t {
            let mut p = to_px(v[0], v[1]);
            p[2] = 0.5;
            tpos.push(p);
        }
    }
    let grey = Color::srgb(0.65, 0.67, 0.72).to_linear().to_f32_array();
    let tcol = vec![grey; tpos.len()];
    let tidx: Vec<u32> = (0..tpos.len() as u32).collect();
    let tool = Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, tpos)
    .with_inserted_attribute(Mesh::ATTRIBUTE_COLOR, tcol)
    .with_inserted_indices(Indices::U32(tidx));
    (particles, tool)
}

/// Render `scene` to a `width` x `height` PNG at `out`.
pub fn render_png(scene: &Scene, width: u32, height: u32, out: &Path) -> Result<(), String> {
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
    let handle = world.resource_mut::<Assets<Image>>().add(image);
    let target: RenderTarget = handle.clone().into();
    world.spawn((
        Camera2d,
        Camera {
            clear_color: ClearColorConfig::Custom(Color::srgb(0.06, 0.07, 0.09)),
            ..default()
        },
        target,
    ));
    let (pm, tm) = particle_mesh(scene, width, height);
    let (pm, tm) = {
        let mut meshes = world.resource_mut::<Assets<Mesh>>();
        (meshes.add(pm), meshes.add(tm))
    };
    let mat = world
        .resource_mut::<Assets<ColorMaterial>>()
        .add(ColorMaterial::default());
    world.spawn((Mesh2d(pm), MeshMaterial2d(mat.clone())));
    world.spawn((
        Mesh2d(tm),
        MeshMaterial2d(mat),
        Transform::from_xyz(0.0, 0.0, 1.0),
    ));
    let pump = |apps: &mut SubApps| -> Result<(), String> {
        apps.update();
        apps.main
            .world()
            .resource::<RenderDevice>()
            .wgpu_device()
            .poll(PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map(|_| ())
            .map_err(|e| format!("GPU wait failed: {e}"))
    };
    // The first frames come out blank: render a few before capturing.
    for _ in 0..3 {
        pump(&mut apps)?;
    }
    let path = out.to_path_buf();
    apps.main
        .world_mut()
        .spawn(Screenshot::image(handle))
        .observe(save_to_disk(path));
    for _ in 0..4 {
        pump(&mut apps)?;
    }
    if !out.exists() {
        return Err(format!("{}: the screenshot was not written", out.display()));
    }
    Ok(())
}
