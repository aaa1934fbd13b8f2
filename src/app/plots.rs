//! Live plots under the viewport: tool forces against time with a loaded recording and the
//! diagnosis's measured, base and refitted forces (the cut nearest the depth of cut) overlaid,
//! von Mises stress and plastic strain at every probe, and a histogram of the coloured field;
//! each with units and a cursor at the time shown.

use super::WorkbenchParams;
use bevy_egui::egui;
use egui_plot::{Bar, BarChart, HLine, Legend, Line, LineStyle, Plot, PlotPoints, VLine};

pub fn plots_ui(root: &mut egui::Ui, w: &mut WorkbenchParams) {
    egui::Panel::bottom("swarf-plots")
        .resizable(true)
        .default_size(230.0)
        .show(root, |ui| {
            let now_us = match (&w.history.scrubbed, w.playback.scrub) {
                (Some(f), Some(_)) => f.time,
                _ => w.playback.time,
            } * 1e6;
            let width = ui.available_width() / 4.0 - 8.0;
            // A fixed height: plots that filled the panel would resize it every frame.
            let height = 200.0;
            ui.horizontal(|ui| {
                ui.vertical(|ui| {
                    ui.set_width(width);
                    ui.label("tool force (N)");
                    Plot::new("forces")
                        .legend(Legend::default())
                        .x_axis_label("t (us)")
                        .y_axis_label("F (N)")
                        .height(height - 20.0)
                        .show(ui, |p| {
                            let h = &w.history;
                            // Keep at most ~2000 points per line.
                            let stride = (h.time.len() / 2000).max(1);
                            let line = |k: usize| -> PlotPoints {
                                h.time
                                    .iter()
                                    .zip(&h.force)
                                    .step_by(stride)
                                    .map(|(t, f)| [t * 1e6, f[k]])
                                    .collect()
                            };
                            p.line(Line::new("cutting Fc", line(0)));
                            p.line(Line::new("normal Fn", line(1)));
                            if let Some(r) = &h.recording {
                                let pts = |v: &[f64]| -> PlotPoints {
                                    r.time.iter().zip(v).map(|(t, f)| [t * 1e6, *f]).collect()
                                };
                                p.line(
                                    Line::new(format!("{} Fc", r.name), pts(&r.cutting))
                                        .style(LineStyle::dashed_loose()),
                                );
                                p.line(
                                    Line::new(format!("{} Fn", r.name), pts(&r.normal))
                                        .style(LineStyle::dashed_loose()),
                                );
                            }
                            // The diagnosis's cut nearest this depth: measured, base and
                            // refitted steady forces.
                            let depth = w.session.loaded.scenario.kinematics.depth_of_cut;
                            for (obs, measured, base, fitted) in w.diagnose.forces_near(depth) {
                                p.hline(
                                    HLine::new(format!("measured {obs}"), measured)
                                        .style(LineStyle::dashed_dense()),
                                );
                                p.hline(
                                    HLine::new(format!("before {obs}"), base)
                                        .style(LineStyle::dotted_loose()),
                                );
                                if let Some(f) = fitted {
                                    p.hline(HLine::new(format!("after {obs}"), f));
                                }
                            }
                            p.vline(VLine::new("now", now_us));
                        });
                });
                for (title, id, unit, f) in [
                    (
                        "von Mises stress at probes (MPa)",
                        "probe-vm",
                        "MPa",
                        (|s: &crate::workbench::probes::ProbeSample| s.von_mises * 1e-6)
                            as fn(&crate::workbench::probes::ProbeSample) -> f64,
                    ),
                    (
                        "plastic strain at probes (-)",
                        "probe-ep",
                        "-",
                        |s: &crate::workbench::probes::ProbeSample| s.plastic_strain,
                    ),
                ] {
                    ui.vertical(|ui| {
                        ui.set_width(width);
                        ui.label(title);
                        Plot::new(id)
                            .legend(Legend::default())
                            .x_axis_label("t (us)")
                            .y_axis_label(unit)
                            .height(height - 20.0)
                            .show(ui, |p| {
                                for (_, probe, _) in &w.probes {
                                    let pts: PlotPoints = probe
                                        .probe
                                        .history
                                        .iter()
                                        .map(|s| [s.time * 1e6, f(s)])
                                        .collect();
                                    p.line(Line::new(format!("P{}", probe.label), pts));
                                }
                                p.vline(VLine::new("now", now_us));
                            });
                    });
                }
                ui.vertical(|ui| {
                    ui.set_width(width);
                    let field = w.view.field;
                    ui.label(format!("histogram: {}", field.label()));
                    let (lo, hi) = w.view.range;
                    let k = field.display_scale();
                    let n = w.view.histogram.len().max(1);
                    let bw = (hi - lo) * k / n as f64;
                    let bars: Vec<Bar> = w
                        .view
                        .histogram
                        .iter()
                        .enumerate()
                        .map(|(i, &c)| Bar::new(lo * k + (i as f64 + 0.5) * bw, c as f64).width(bw))
                        .collect();
                    Plot::new("histogram")
                        .x_axis_label(field.label())
                        .y_axis_label("particles")
                        .height(height - 20.0)
                        .show(ui, |p| {
                            p.bar_chart(BarChart::new("particles", bars));
                        });
                });
            });
        });
}
