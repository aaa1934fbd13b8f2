//! Live plots under the viewport: tool forces against time with a loaded recording and the
//! diagnosis's measured, base and refitted forces (the cut nearest the depth of cut) overlaid,
//! von Mises stress and plastic strain at every probe, and a histogram of the coloured field;
//! each with units and a cursor at the time shown.

use super::WorkbenchParams;
use bevy_egui::egui;
use egui_plot::{Bar, BarChart, Corner, HLine, Legend, Line, LineStyle, Plot, PlotPoints, VLine};

/// A plot of the workbench's look: the legend at the top left (the newest data is at the
/// right), ticks in three significant digits, room for the axis label beside the ticks.
fn plot(id: &str, x: &str, y: &str, height: f32) -> Plot<'static> {
    Plot::new(id)
        .legend(Legend::default().position(Corner::LeftTop))
        .x_axis_label(x.to_string())
        .y_axis_label(y.to_string())
        .x_axis_formatter(|m, _| crate::units::tick(m.value))
        .y_axis_formatter(|m, _| crate::units::tick(m.value))
        .y_axis_min_width(44.0)
        .height(height)
}

/// What a plot's "CSV" button asked for: a file name and its table (header, rows, SI units).
pub struct CsvExport {
    pub name: String,
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

/// Write an exported plot to out/plots/NAME.csv; returns the path.
pub fn write_csv(e: &CsvExport) -> Result<std::path::PathBuf, String> {
    write_csv_in(&std::path::Path::new("out").join("plots"), e)
}

fn write_csv_in(dir: &std::path::Path, e: &CsvExport) -> Result<std::path::PathBuf, String> {
    let path = dir.join(format!("{}.csv", e.name));
    let mut text = e.header.join(",") + "\n";
    for r in &e.rows {
        let cells: Vec<String> = r.iter().map(|v| format!("{v:e}")).collect();
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
    }
    crate::io::RunDir::write_atomic(&path, text.as_bytes())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

fn title_and_csv(ui: &mut egui::Ui, title: &str) -> bool {
    ui.horizontal(|ui| {
        ui.label(title);
        ui.small_button("CSV")
            .on_hover_text("Write this plot's data to out/plots/ (SI units)")
            .clicked()
    })
    .inner
}

/// The plots; returns a plot's data when its "CSV" button was pressed.
pub fn plots_ui(root: &mut egui::Ui, w: &mut WorkbenchParams) -> Option<CsvExport> {
    let mut export = None;
    let step = w.playback.step;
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
                    if title_and_csv(ui, "tool force (N)") {
                        let h = &w.history;
                        export = Some(CsvExport {
                            name: format!("tool-force-step{step}"),
                            header: vec![
                                "time_s".into(),
                                "cutting_force_N".into(),
                                "normal_force_N".into(),
                            ],
                            rows: h
                                .time
                                .iter()
                                .zip(&h.force)
                                .map(|(t, f)| vec![*t, f[0], f[1]])
                                .collect(),
                        });
                    }
                    plot("forces", "t (µs)", "F (N)", height - 24.0).show(ui, |p| {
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
                        if title_and_csv(ui, title) {
                            let mut header = vec!["time_s".to_string()];
                            let mut rows: Vec<Vec<f64>> = Vec::new();
                            for (_, probe, _) in &w.probes {
                                header.push(format!(
                                    "P{}_particle{}_{id}",
                                    probe.label, probe.probe.id
                                ));
                                for (k, s) in probe.probe.history.iter().enumerate() {
                                    if rows.len() <= k {
                                        rows.push(vec![s.time]);
                                    }
                                    // SI: MPa back to Pa.
                                    let si = if unit == "MPa" { f(s) * 1e6 } else { f(s) };
                                    rows[k].push(si);
                                }
                            }
                            export = Some(CsvExport {
                                name: format!("{id}-step{step}"),
                                header,
                                rows,
                            });
                        }
                        plot(id, "t (µs)", unit, height - 24.0).show(ui, |p| {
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
                    ui.horizontal(|ui| {
                        ui.checkbox(&mut w.view.log_histogram, "log");
                        ui.add(
                            egui::Label::new(format!("histogram: {}", field.label())).truncate(),
                        );
                    });
                    let (lo, hi) = w.view.range;
                    let k = field.display_scale();
                    let n = w.view.histogram.len().max(1);
                    let bw = (hi - lo) * k / n as f64;
                    let bars: Vec<Bar> = w
                        .view
                        .histogram
                        .iter()
                        .enumerate()
                        .map(|(i, &c)| {
                            // Log: the decades of the count (a plastic strain's long tail).
                            let y = if w.view.log_histogram {
                                (c as f64 + 1.0).log10()
                            } else {
                                c as f64
                            };
                            Bar::new(lo * k + (i as f64 + 0.5) * bw, y).width(bw)
                        })
                        .collect();
                    let y = if w.view.log_histogram {
                        "log10(particles + 1)"
                    } else {
                        "particles"
                    };
                    plot("histogram", field.label(), y, height - 24.0).show(ui, |p| {
                        p.bar_chart(BarChart::new("particles", bars));
                    });
                });
            });
        });
    export
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plot_exports_its_table() {
        let dir = std::env::temp_dir().join(format!("swarf-plot-csv-{}", std::process::id()));
        let e = CsvExport {
            name: "tool-force-step2".into(),
            header: vec!["time_s".into(), "cutting_force_N".into()],
            rows: vec![vec![1e-9, 0.5], vec![2e-9, 0.25]],
        };
        let p = write_csv_in(&dir, &e).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "time_s,cutting_force_N");
        assert_eq!(lines.len(), 3);
        let back: Vec<f64> = lines[2].split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(back, vec![2e-9, 0.25]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
