//! Importing a measured grain in the workbench: the file dialog's measurement is meshed at once
//! and shown (plan view coloured by height, the closed mesh's size, the seed 001 descriptors)
//! before the user makes it the tool.

use crate::tool::grain::Grain;
use crate::workbench::fields::colour;
use bevy_egui::egui;

pub struct GrainPreview {
    pub path: String,
    pub crop_depth: f64,
    pub report: String,
    image: egui::ColorImage,
    texture: Option<egui::TextureHandle>,
}

impl GrainPreview {
    pub fn new(path: String, grain: Grain, crop_depth: f64) -> Self {
        let report = format!(
            "{}\nclosed mesh: {} triangles\n{}",
            grain.notes.join("\n"),
            grain.triangles.len(),
            grain.report()
        );
        // One image pixel per measured sample across the cut.
        let (zlo, zhi) = grain
            .surface
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
                (a.0.min(p.z), a.1.max(p.z))
            });
        let width = (((zhi - zlo) / grain.sampling.max(1e-12)).round() as usize + 1).clamp(16, 640);
        let image = plan_view(&grain, crop_depth, width);
        GrainPreview {
            path,
            crop_depth,
            report,
            image,
            texture: None,
        }
    }
}

/// The measured surface seen from below the tool (x along the cut, z across), coloured by the
/// height above the tip up to the crop depth; grey beyond it.
fn plan_view(g: &Grain, crop: f64, width: usize) -> egui::ColorImage {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &g.surface {
        lo = [lo[0].min(p.z), lo[1].min(p.x)];
        hi = [hi[0].max(p.z), hi[1].max(p.x)];
    }
    let span = [(hi[0] - lo[0]).max(1e-12), (hi[1] - lo[1]).max(1e-12)];
    let height = ((width as f64 * span[1] / span[0]).round() as usize).clamp(16, 640);
    let mut best = vec![f64::INFINITY; width * height];
    for p in &g.surface {
        let c = (((p.z - lo[0]) / span[0]) * (width - 1) as f64).round() as usize;
        let r = (((p.x - lo[1]) / span[1]) * (height - 1) as f64).round() as usize;
        let k = r.min(height - 1) * width + c.min(width - 1);
        best[k] = best[k].min(p.y);
    }
    let mut px = Vec::with_capacity(width * height * 3);
    for v in best {
        let rgb = if !v.is_finite() {
            [20, 22, 28]
        } else if v > crop {
            [90, 92, 98]
        } else {
            colour(v / crop)
        };
        px.extend_from_slice(&rgb);
    }
    egui::ColorImage::from_rgb([width, height], &px)
}

pub enum Choice {
    Use,
    Cancel,
}

/// The preview window; returns the user's choice once made.
pub fn preview_ui(ctx: &egui::Context, p: &mut GrainPreview) -> Option<Choice> {
    let tex = p
        .texture
        .get_or_insert_with(|| {
            ctx.load_texture(
                "grain-preview",
                p.image.clone(),
                egui::TextureOptions::LINEAR,
            )
        })
        .clone();
    let mut choice = None;
    egui::Window::new("Grain preview")
        .collapsible(false)
        .default_width(360.0)
        .show(ctx, |ui| {
            ui.label(&p.path);
            ui.label(format!(
                "plan view from below, along the cut downward; colour: height above the tip, 0 to {:.2} um (the crop depth), grey above it",
                p.crop_depth * 1e6
            ));
            let size = tex.size_vec2();
            let scale = (320.0 / size.x).clamp(0.5, 4.0);
            ui.add(egui::Image::new((tex.id(), size * scale)));
            ui.horizontal(|ui| {
                if ui.button("Use as the tool (restarts the cut)").clicked() {
                    choice = Some(Choice::Use);
                }
                if ui.button("Cancel").clicked() {
                    choice = Some(Choice::Cancel);
                }
            });
            egui::ScrollArea::vertical()
                .max_height(220.0)
                .show(ui, |ui| ui.monospace(&p.report));
        });
    choice
}
