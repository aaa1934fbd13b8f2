//! The viewport: an image the particle renderer draws into on the render world (instanced,
//! from the particle set's display buffer), shown in egui's central panel with the colour bar,
//! time, probe markers, orbit/pan/zoom and click-to-probe.

use super::state::*;
use crate::workbench::camera::{pick, OrbitCamera};
use crate::workbench::fields::{colour_in, Field};
use crate::workbench::render::{srgb_to_linear, DrawInput, ViewportRenderer};
use bevy::asset::RenderAssetUsages;
use bevy::prelude::*;
use bevy::render::extract_resource::{ExtractResource, ExtractResourcePlugin};
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat, TextureUsages};
use bevy::render::renderer::{RenderDevice, RenderQueue};
use bevy::render::texture::GpuImage;
use bevy::render::{Render, RenderApp, RenderSystems};
use bevy_egui::egui;
use bevy_egui::EguiTextureHandle;
use std::sync::Arc;

pub const BACKGROUND: [f64; 3] = [0.06, 0.07, 0.09];

pub struct ViewportPlugin;

impl Plugin for ViewportPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<ViewportDraw>()
            .add_plugins(ExtractResourcePlugin::<ViewportDraw>::default())
            .add_systems(PostUpdate, prepare_draw);
        if let Some(render) = app.get_sub_app_mut(RenderApp) {
            render.add_systems(Render, draw_viewport.in_set(RenderSystems::Queue));
        }
    }
}

/// What the render world draws this frame.
#[derive(Resource, Clone, Default)]
pub struct ViewportDraw {
    image: Option<AssetId<Image>>,
    display: Option<wgpu::Buffer>,
    count: u32,
    view_proj: Mat4,
    right: Vec3,
    up: Vec3,
    half_size: f32,
    spheres: bool,
    range: (f32, f32),
    colour_map: u32,
    tool: Option<(Arc<Vec<Vec3>>, u64, Vec3)>,
    /// The session's display-buffer version.
    version: u64,
}

/// What a drawn frame depended on: the same again needs no redraw (the image keeps it).
#[derive(PartialEq, Clone, Copy)]
struct Drawn {
    image: AssetId<Image>,
    version: u64,
    view_proj: Mat4,
    range: (f32, f32),
    colour_map: u32,
    tool: Option<(u64, Vec3)>,
    count: u32,
}

impl ExtractResource for ViewportDraw {
    type Source = ViewportDraw;
    fn extract_resource(source: &Self::Source) -> Self {
        source.clone()
    }
}

fn prepare_draw(
    mut draw: ResMut<ViewportDraw>,
    view: Res<ViewState>,
    session: Res<Session>,
    history: Res<History>,
    sets: Query<&ParticleSet>,
    tools: Query<(&ToolBody, &Transform)>,
) {
    let (Some((image, _, size)), Some(cam), Some(info)) =
        (&view.image, &view.camera, &session.info)
    else {
        draw.image = None;
        return;
    };
    let aspect = size[0] as f32 / size[1].max(1) as f32;
    let (right, up) = cam.basis();
    let set = sets.iter().next();
    *draw = ViewportDraw {
        image: Some(image.id()),
        display: set.map(|s| s.display.clone()),
        count: set.map_or(0, |s| s.drawn),
        view_proj: cam.view_projection(aspect),
        right,
        up,
        // Plane strain: discs of radius 0.8 spacings cover the lattice (its widest gap is at
        // 0.71) and the shear of a chip without black gaps; 3-D: spheres of the spacing.
        half_size: if info.dim == 3 {
            crate::workbench::shell::SPHERE_RADIUS
        } else {
            0.8
        } * info.spacing as f32,
        spheres: info.dim == 3,
        range: (view.range.0 as f32, view.range.1 as f32),
        colour_map: view.colour_map as u32,
        tool: tools.iter().next().map(|(t, tr)| {
            // A scrubbed frame shows the tool where it was at the frame's time.
            let at = history
                .scrubbed
                .as_ref()
                .and_then(|f| history.tool_at(f.time))
                .map_or(tr.translation, |p| (p - info.origin).as_vec3());
            (t.vertices.clone(), t.generation, at)
        }),
        version: session.display_version,
    };
}

#[derive(Default)]
struct RendererSlot(Option<(TextureFormat, ViewportRenderer)>, Option<Drawn>);

fn draw_viewport(
    draw: Res<ViewportDraw>,
    images: Res<RenderAssets<GpuImage>>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    mut slot: Local<RendererSlot>,
) {
    let (Some(id), Some(display)) = (draw.image, &draw.display) else {
        return;
    };
    let Some(gpu_image) = images.get(id) else {
        return;
    };
    let drawn = Drawn {
        image: id,
        version: draw.version,
        view_proj: draw.view_proj,
        range: draw.range,
        colour_map: draw.colour_map,
        tool: draw.tool.as_ref().map(|t| (t.1, t.2)),
        count: draw.count,
    };
    if slot.1 == Some(drawn) {
        return;
    }
    slot.1 = Some(drawn);
    let format = gpu_image.texture_descriptor.format;
    let device = device.wgpu_device();
    if slot.0.as_ref().is_none_or(|(f, _)| *f != format) {
        slot.0 = Some((format, ViewportRenderer::new(device, format)));
    }
    let renderer = &mut slot.0.as_mut().unwrap().1;
    if let Some((verts, generation, _)) = &draw.tool {
        renderer.set_tool(device, *generation, verts.as_slice());
    }
    renderer.draw(
        device,
        &queue.0,
        &gpu_image.texture_view,
        gpu_image.texture_descriptor.size,
        &DrawInput {
            display,
            particles: draw.count,
            view_proj: draw.view_proj,
            right: draw.right,
            up: draw.up,
            half_size: draw.half_size,
            spheres: draw.spheres,
            range: draw.range,
            colour_map: draw.colour_map,
            tool_offset: draw.tool.as_ref().map(|t| t.2),
            background: srgb_to_linear(BACKGROUND),
        },
    );
}

/// A viewport image of `size` pixels, drawable and sampled by egui.
fn viewport_image(size: [u32; 2]) -> Image {
    let mut image = Image::new_uninit(
        Extent3d {
            width: size[0].max(1),
            height: size[1].max(1),
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        TextureFormat::Rgba8UnormSrgb,
        RenderAssetUsages::RENDER_WORLD,
    );
    image.texture_descriptor.usage |=
        TextureUsages::RENDER_ATTACHMENT | TextureUsages::TEXTURE_BINDING | TextureUsages::COPY_SRC;
    image
}

/// What the viewport needs from the world, gathered by the UI system.
pub struct ViewportCtx<'a, 'b, 'c> {
    pub view: &'a mut ViewState,
    pub session: &'a Session,
    pub playback: &'a Playback,
    pub history: &'a History,
    pub images: &'a mut Assets<Image>,
    pub textures: &'a mut bevy_egui::EguiContexts<'b, 'c>,
    pub probes: Vec<(usize, Vec3)>,
}

/// Draw the central panel; returns the id of a particle the user clicked, if any.
pub fn viewport_ui(root: &mut egui::Ui, vc: ViewportCtx) -> Option<u32> {
    let mut picked = None;
    let ctx = root.ctx().clone();
    egui::CentralPanel::default()
        .frame(egui::Frame::NONE.fill(egui::Color32::from_rgb(15, 18, 23)))
        .show(root, |ui| {
            let avail = ui.available_size();
            let ppp = ctx.pixels_per_point();
            let want = [
                (avail.x * ppp).round().max(16.0) as u32,
                (avail.y * ppp).round().max(16.0) as u32,
            ];
            let view = vc.view;
            // A new image only for a real change of size (egui scales the old one meanwhile):
            // layouts that settle over a few frames must not replace it every frame.
            let stale = |s: &[u32; 2]| {
                (0..2).any(|k| {
                    (s[k] as i64 - want[k] as i64).unsigned_abs() > 8 + want[k] as u64 / 50
                })
            };
            if view.image.as_ref().is_none_or(|(_, _, s)| stale(s)) {
                // A fitted view the user has not moved is fitted again to the new shape.
                if view.camera_auto {
                    view.camera = None;
                }
                if let Some((old, _, _)) = view.image.take() {
                    vc.textures.remove_image(&old);
                    vc.images.remove(&old);
                }
                let handle = vc.images.add(viewport_image(want));
                let id = vc
                    .textures
                    .add_image(EguiTextureHandle::Strong(handle.clone()));
                view.image = Some((handle, id, want));
            }
            let (_, tex, size) = view.image.clone().unwrap();
            let aspect = size[0] as f32 / size[1] as f32;
            let Some(info) = &vc.session.info else {
                ui.centered_and_justified(|ui| {
                    ui.label(
                        egui::RichText::new("Setting up the particles and the solver...")
                            .color(egui::Color32::LIGHT_GRAY),
                    );
                });
                return;
            };
            if view.camera.is_none() {
                // Fitted to the workpiece as it was at the start, whenever the fit happens.
                let (lo, hi) = info.start_bounds;
                view.camera = Some(fit_box(lo, hi, info, aspect));
                view.camera_auto = true;
            }
            let response =
                ui.add(egui::Image::new((tex, avail)).sense(egui::Sense::click_and_drag()));
            let rect = response.rect;
            if let Some(cam) = view.camera.as_mut() {
                let d = response.drag_delta() * ppp;
                if response.dragged() && d != egui::Vec2::ZERO {
                    view.camera_auto = false;
                }
                if response.dragged_by(egui::PointerButton::Primary) {
                    if cam.flat {
                        cam.pan(d.x, d.y, size[1] as f32);
                    } else {
                        cam.orbit(d.x, d.y);
                    }
                } else if response.dragged_by(egui::PointerButton::Secondary)
                    || response.dragged_by(egui::PointerButton::Middle)
                {
                    cam.pan(d.x, d.y, size[1] as f32);
                }
                if response.hovered() {
                    let scroll = ui.input(|i| i.smooth_scroll_delta.y);
                    if scroll != 0.0 {
                        view.camera_auto = false;
                        // Toward the cursor.
                        let ndc = response.hover_pos().map_or(Vec2::ZERO, |pos| {
                            Vec2::new(
                                (pos.x - rect.min.x) / rect.width() * 2.0 - 1.0,
                                1.0 - (pos.y - rect.min.y) / rect.height() * 2.0,
                            )
                        });
                        cam.zoom_at((scroll * 0.004).exp(), ndc, aspect);
                    }
                }
                if response.double_clicked() {
                    if let Some(f) = vc.history.shown() {
                        *cam = fit_camera(f, info, aspect);
                    }
                } else if response.clicked() && view.probe_mode {
                    if let (Some(pos), Some(f)) =
                        (response.interact_pointer_pos(), vc.history.shown())
                    {
                        let ndc = Vec2::new(
                            (pos.x - rect.min.x) / rect.width() * 2.0 - 1.0,
                            1.0 - (pos.y - rect.min.y) / rect.height() * 2.0,
                        );
                        let o = info.origin;
                        let pts: Vec<[f32; 3]> = f
                            .positions
                            .iter()
                            .map(|x| {
                                [
                                    (x[0] as f64 - o.x) as f32,
                                    (x[1] as f64 - o.y) as f32,
                                    (x[2] as f64 - o.z) as f32,
                                ]
                            })
                            .collect();
                        let r = if cam.flat { 0.75 } else { 0.5 } * info.spacing as f32;
                        picked = pick(&pts, cam.ray(ndc, aspect), r).map(|k| k as u32);
                    }
                }
            }
            let painter = ui.painter_at(rect);
            let thermal = vc.session.loaded.scenario.thermal.enabled;
            overlay(
                &painter,
                rect,
                view,
                vc.playback,
                vc.history,
                (info, thermal),
            );
            if let Some(cam) = &view.camera {
                for (label, p) in &vc.probes {
                    let ndc = cam.project(*p, aspect);
                    let at = egui::pos2(
                        rect.min.x + (ndc.x + 1.0) * 0.5 * rect.width(),
                        rect.min.y + (1.0 - ndc.y) * 0.5 * rect.height(),
                    );
                    if rect.contains(at) {
                        painter.circle_stroke(
                            at,
                            6.0,
                            egui::Stroke::new(2.0, egui::Color32::WHITE),
                        );
                        painter.text(
                            at + egui::vec2(8.0, -8.0),
                            egui::Align2::LEFT_BOTTOM,
                            format!("P{label}"),
                            egui::FontId::proportional(13.0),
                            egui::Color32::WHITE,
                        );
                    }
                }
            }
        });
    picked
}

/// The box (display space) of a frame's particles.
pub fn bounds(f: &crate::io::Frame, origin: glam::DVec3) -> (Vec3, Vec3) {
    let o = origin;
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for x in &f.positions {
        let p = Vec3::new(
            (x[0] as f64 - o.x) as f32,
            (x[1] as f64 - o.y) as f32,
            (x[2] as f64 - o.z) as f32,
        );
        lo = lo.min(p);
        hi = hi.max(p);
    }
    if !lo.is_finite() {
        lo = Vec3::ZERO;
        hi = Vec3::ONE * 1e-6;
    }
    (lo, hi)
}

fn fit_camera(f: &crate::io::Frame, info: &RunInfo, aspect: f32) -> OrbitCamera {
    let (lo, hi) = bounds(f, info.origin);
    fit_box(lo, hi, info, aspect)
}

fn fit_box(lo: Vec3, mut hi: Vec3, info: &RunInfo, aspect: f32) -> OrbitCamera {
    // Room for the chip above the surface and the colour bar at the right.
    let pad = 0.12 * (hi - lo).max_element();
    hi.y += 0.25 * (hi.y - lo.y);
    OrbitCamera::fit(
        lo - pad,
        hi + Vec3::new(3.0 * pad, pad, pad),
        info.dim == 2,
        aspect,
    )
}

fn overlay(
    painter: &egui::Painter,
    rect: egui::Rect,
    view: &ViewState,
    playback: &Playback,
    history: &History,
    (info, thermal): (&RunInfo, bool),
) {
    let white = egui::Color32::from_rgb(235, 237, 242);
    let font = egui::FontId::proportional(13.0);
    // Colour bar at the right: low at the bottom.
    let (x0, x1) = (rect.max.x - 110.0, rect.max.x - 92.0);
    let (y0, y1) = (
        rect.center().y + 0.3 * rect.height(),
        rect.center().y - 0.3 * rect.height(),
    );
    // A dark backing so that the bar and its labels read over the tool or particles.
    let label_w = painter
        .layout_no_wrap(view.field.label().to_string(), font.clone(), white)
        .size()
        .x;
    painter.rect_filled(
        egui::Rect::from_min_max(
            egui::pos2((x0 - 8.0).min(rect.max.x - 16.0 - label_w), y1 - 34.0),
            egui::pos2(rect.max.x - 2.0, y0 + 12.0),
        ),
        4.0,
        backing(),
    );
    let segments = 32;
    for k in 0..segments {
        let (a, b) = (k as f32 / segments as f32, (k + 1) as f32 / segments as f32);
        let c = colour_in(view.colour_map, ((a + b) / 2.0) as f64);
        painter.rect_filled(
            egui::Rect::from_min_max(
                egui::pos2(x0, y0 + b * (y1 - y0)),
                egui::pos2(x1, y0 + a * (y1 - y0)),
            ),
            0.0,
            egui::Color32::from_rgb(c[0], c[1], c[2]),
        );
    }
    // A field the run does not compute says so instead of showing a range it never had.
    let (top, bottom) = if view.field == Field::Temperature && !thermal {
        ("thermal".to_string(), "off".to_string())
    } else {
        (
            view.field.format(view.range.1),
            view.field.format(view.range.0),
        )
    };
    painter.text(
        egui::pos2(x1 + 4.0, y1),
        egui::Align2::LEFT_CENTER,
        top,
        font.clone(),
        white,
    );
    painter.text(
        egui::pos2(x1 + 4.0, y0),
        egui::Align2::LEFT_CENTER,
        bottom,
        font.clone(),
        white,
    );
    painter.text(
        egui::pos2(rect.max.x - 8.0, y1 - 22.0),
        egui::Align2::RIGHT_CENTER,
        view.field.label(),
        font.clone(),
        white,
    );
    let (time, what) = match (playback.scrub, history.scrubbed.as_ref()) {
        (Some(k), Some(f)) => (
            f.time,
            format!("frame {}/{} (timeline)", k + 1, history.timeline.len()),
        ),
        _ => (playback.time, format!("step {} (live)", playback.step)),
    };
    // The time and run lines on a dark backing, so that they read over the tool.
    let line1 = format!("t = {} µs   {what}", crate::units::sig3(time * 1e6));
    let line2 = format!("{} particles   {}", info.particles, info.backend);
    let small = egui::FontId::proportional(11.0);
    let w1 = painter
        .layout_no_wrap(line1.clone(), font.clone(), white)
        .size()
        .x;
    let w2 = painter
        .layout_no_wrap(line2.clone(), small.clone(), white)
        .size()
        .x;
    painter.rect_filled(
        egui::Rect::from_min_size(
            rect.min + egui::vec2(4.0, 4.0),
            egui::vec2(w1.max(w2) + 16.0, 40.0),
        ),
        4.0,
        backing(),
    );
    painter.text(
        rect.min + egui::vec2(12.0, 16.0),
        egui::Align2::LEFT_CENTER,
        line1,
        font.clone(),
        white,
    );
    painter.text(
        rect.min + egui::vec2(12.0, 34.0),
        egui::Align2::LEFT_CENTER,
        line2,
        small.clone(),
        egui::Color32::from_rgb(160, 165, 175),
    );
    if let Some(cam) = &view.camera {
        scale_bar(painter, rect, cam, &small);
        if !cam.flat {
            axis_triad(painter, rect, cam, &small);
        }
    }
}

fn backing() -> egui::Color32 {
    egui::Color32::from_rgba_unmultiplied(15, 18, 23, 215)
}

/// A length in metres near `target` that reads as a scale: 1, 2 or 5 times a power of ten.
pub fn nice_length(target: f64) -> f64 {
    if !(target.is_finite() && target > 0.0) {
        return 0.0;
    }
    let decade = 10f64.powf(target.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|k| k * decade)
        .rfind(|&l| l <= target)
        .unwrap_or(decade)
}

/// A scale bar at the bottom left: a round length at the target's depth (in 3-D the
/// perspective makes it exact there only).
fn scale_bar(painter: &egui::Painter, rect: egui::Rect, cam: &OrbitCamera, font: &egui::FontId) {
    let white = egui::Color32::from_rgb(235, 237, 242);
    let per_px = cam.metres_per_pixel(rect.height()) as f64;
    let len = nice_length(140.0 * per_px);
    if len <= 0.0 {
        return;
    }
    let px = (len / per_px) as f32;
    let base = egui::pos2(rect.min.x + 16.0, rect.max.y - 16.0);
    painter.rect_filled(
        egui::Rect::from_min_max(
            base + egui::vec2(-8.0, -26.0),
            base + egui::vec2(px + 8.0, 8.0),
        ),
        4.0,
        backing(),
    );
    let stroke = egui::Stroke::new(2.0, white);
    painter.line_segment([base, base + egui::vec2(px, 0.0)], stroke);
    for x in [0.0, px] {
        painter.line_segment(
            [base + egui::vec2(x, -5.0), base + egui::vec2(x, 0.0)],
            stroke,
        );
    }
    painter.text(
        base + egui::vec2(px / 2.0, -14.0),
        egui::Align2::CENTER_CENTER,
        crate::units::round_length(len),
        font.clone(),
        white,
    );
}

/// The x, y, z axes as the 3-D camera sees them, above the scale bar.
fn axis_triad(painter: &egui::Painter, rect: egui::Rect, cam: &OrbitCamera, font: &egui::FontId) {
    let (right, up) = cam.basis();
    let centre = egui::pos2(rect.min.x + 44.0, rect.max.y - 84.0);
    painter.circle_filled(centre, 34.0, backing());
    for (axis, name, colour) in [
        (Vec3::X, "x", egui::Color32::from_rgb(235, 90, 80)),
        (Vec3::Y, "y", egui::Color32::from_rgb(110, 210, 110)),
        (Vec3::Z, "z", egui::Color32::from_rgb(100, 150, 255)),
    ] {
        let d = egui::vec2(axis.dot(right), -axis.dot(up)) * 24.0;
        painter.line_segment([centre, centre + d], egui::Stroke::new(2.0, colour));
        painter.text(
            centre + d * 1.25,
            egui::Align2::CENTER_CENTER,
            name,
            font.clone(),
            colour,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::nice_length;

    #[test]
    fn scale_bars_take_round_lengths() {
        let close = |a: f64, b: f64| (a / b - 1.0).abs() < 1e-12;
        assert!(close(nice_length(3.7e-6), 2e-6));
        assert!(close(nice_length(7.0e-6), 5e-6));
        assert!(close(nice_length(1.2e-5), 1e-5));
        assert!(close(nice_length(4.0e-7), 2e-7));
        assert_eq!(nice_length(0.0), 0.0);
    }
}
