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
    pub field: Field,
    /// Simulated time of the state (s), printed in the image.
    pub time: f64,
}

impl Scene {
    pub fn from_state(
        p: &Particles,
        tool: Vec<[[f64; 2]; 3]>,
        spacing: f64,
        field: Field,
        time: f64,
    ) -> Self {
        Scene {
            positions: p.x.iter().map(|x| [x.x, x.y]).collect(),
            values: field.values(p),
            tool,
            spacing,
            field,
            time,
        }
    }
}

/// Vertex-coloured quads collected into one triangle mesh.
#[derive(Default)]
struct Quads {
    pos: Vec<[f32; 3]>,
    col: Vec<[f32; 4]>,
    idx: Vec<u32>,
}

impl Quads {
    /// A quad from four corners (counter-clockwise) at depth `z`, coloured by the map at `t`.
    fn push(&mut self, corners: [[f32; 2]; 4], z: f32, t: f64) {
        let rgb = colour(t);
        let lin = Color::srgb_u8(rgb[0], rgb[1], rgb[2])
            .to_linear()
            .to_f32_array();
        let base = self.pos.len() as u32;
        for c in corners {
            self.pos.push([c[0], c[1], z]);
            self.col.push(lin);
        }
        self.idx
            .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }

    fn mesh(self) -> Mesh {
        Mesh::new(
            PrimitiveTopology::TriangleList,
            RenderAssetUsages::default(),
        )
        .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, self.pos)
        .with_inserted_attribute(Mesh::ATTRIBUTE_COLOR, self.col)
        .with_inserted_indices(Indices::U32(self.idx))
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
    // The right-hand 150 px hold the colour bar and its labels.
    let avail = width as f64 - 150.0;
    let scale =
        (avail / (hi[0] - lo[0] + 2.0 * pad)).min((height as f64) / (hi[1] - lo[1] + 2.0 * pad));
    let to_px = |x: f64, y: f64| {
        [
            ((x - cx) * scale - 75.0) as f32,
            ((y - cy) * scale) as f32,
            0.0,
        ]
    };
    let r = range(&scene.values);
    let half = (0.5 * scene.spacing * scale).max(0.75) as f32;
    let mut quads = Quads::default();
    for (k, p) in scene.positions.iter().enumerate() {
        let c = to_px(p[0], p[1]);
        let (x0, x1, y0, y1) = (c[0] - half, c[0] + half, c[1] - half, c[1] + half);
        let t = (scene.values[k] - r.0) / (r.1 - r.0);
        quads.push([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], 0.0, t);
    }
    let particles = quads.mesh();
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

/// A colour-bar label: four significant digits, scientific outside 0.01..10000.
fn number(v: f64) -> String {
    if v != 0.0 && !(1e-2..1e4).contains(&v.abs()) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

/// A vertical colour bar at the right edge: `segments` quads from the bottom (low) to the top.
fn colour_bar(width: u32, height: u32) -> (Mesh, [f32; 4]) {
    let segments = 32;
    let (x0, x1) = (0.5 * width as f32 - 110.0, 0.5 * width as f32 - 92.0);
    let (y0, y1) = (-0.3 * height as f32, 0.3 * height as f32);
    let mut quads = Quads::default();
    for k in 0..segments {
        let (a, b) = (k as f32 / segments as f32, (k + 1) as f32 / segments as f32);
        let (ya, yb) = (y0 + a * (y1 - y0), y0 + b * (y1 - y0));
        quads.push(
            [[x0, ya], [x1, ya], [x1, yb], [x0, yb]],
            0.8,
            (a as f64 + b as f64) / 2.0,
        );
    }
    let mesh = quads.mesh();
    (mesh, [x0, x1, y0, y1])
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
        MeshMaterial2d(mat.clone()),
        Transform::from_xyz(0.0, 0.0, 1.0),
    ));
    // Colour bar with the field's name, unit and range, and the simulated time.
    let (bar, [_, x1, y0, y1]) = colour_bar(width, height);
    let bar = world.resource_mut::<Assets<Mesh>>().add(bar);
    world.spawn((
        Mesh2d(bar),
        MeshMaterial2d(mat),
        Transform::from_xyz(0.0, 0.0, 2.0),
    ));
    let (lo, hi) = range(&scene.values);
    let k = scene.field.display_scale();
    let font = TextFont {
        font_size: bevy::text::FontSize::Px(13.0),
        ..default()
    };
    let white = TextColor(Color::srgb(0.92, 0.93, 0.95));
    for (text, x, y, anchor) in [
        (
            number(hi * k),
            x1 + 4.0,
            y1,
            bevy::sprite::Anchor::CENTER_LEFT,
        ),
        (
            number(lo * k),
            x1 + 4.0,
            y0,
            bevy::sprite::Anchor::CENTER_LEFT,
        ),
        (
            scene.field.label().to_string(),
            0.5 * width as f32 - 8.0,
            y1 + 22.0,
            bevy::sprite::Anchor::CENTER_RIGHT,
        ),
        (
            format!("t = {:.4} us", scene.time * 1e6),
            -0.5 * width as f32 + 12.0,
            0.5 * height as f32 - 16.0,
            bevy::sprite::Anchor::CENTER_LEFT,
        ),
    ] {
        world.spawn((
            Text2d::new(text),
            font.clone(),
            white,
            anchor,
            Transform::from_xyz(x, y, 3.0),
        ));
    }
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
