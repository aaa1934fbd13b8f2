//! Live plots under the viewport: tool forces against time with a loaded recording and the
//! diagnosis's measured, base and refitted forces (the cut nearest the depth of cut) overlaid,
//! von Mises stress and plastic strain at every probe, and a histogram of the coloured field;
//! each with units and a cursor at the time shown. The plots share a strip under the viewport
//! whose height the user drags, and any of them can go into a resizable window of its own.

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

/// The workbench's plots; each is in the strip under the viewport or in a window of its own.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotKind {
    Forces,
    ProbeVonMises,
    ProbePlasticStrain,
    Histogram,
}

impl PlotKind {
    pub const ALL: [PlotKind; 4] = [
        Self::Forces,
        Self::ProbeVonMises,
        Self::ProbePlasticStrain,
        Self::Histogram,
    ];

    /// The name on the command line (`swarf screenshot --plot-window NAME`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Forces => "forces",
            Self::ProbeVonMises => "probe-von-mises",
            Self::ProbePlasticStrain => "probe-plastic-strain",
            Self::Histogram => "histogram",
        }
    }

    pub fn parse(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::ALL.iter().map(|k| k.name()).collect();
                format!("unknown plot {s:?}: one of {}", names.join(", "))
            })
    }

    fn title(self) -> &'static str {
        match self {
            Self::Forces => "tool force (N)",
            Self::ProbeVonMises => "von Mises stress at probes (MPa)",
            Self::ProbePlasticStrain => "plastic strain at probes (-)",
            Self::Histogram => "histogram of the coloured field",
        }
    }
}

/// What a plot's title row asked for.
#[derive(Default)]
struct Asked {
    csv: bool,
    /// Into a window of its own (true) or back into the strip (false).
    window: Option<bool>,
}

fn title_row(ui: &mut egui::Ui, kind: PlotKind, in_window: bool, w: &mut WorkbenchParams) -> Asked {
    let mut asked = Asked::default();
    ui.horizontal(|ui| {
        // The buttons first, so that a narrow column truncates the title, not them.
        asked.csv = ui
            .small_button("CSV")
            .on_hover_text("Write this plot's data to out/plots/ (SI units)")
            .clicked();
        if in_window {
            if ui
                .small_button("dock")
                .on_hover_text("Back into the strip under the viewport")
                .clicked()
            {
                asked.window = Some(false);
            }
        } else if ui
            .small_button("window")
            .on_hover_text("Into a window of its own: move it, resize it")
            .clicked()
        {
            asked.window = Some(true);
        }
        if kind == PlotKind::Histogram {
            ui.checkbox(&mut w.view.log_histogram, "log");
            ui.add(egui::Label::new(format!("histogram: {}", w.view.field.label())).truncate());
        } else if !in_window {
            // A window has the title in its bar.
            ui.add(egui::Label::new(kind.title()).truncate());
        }
    });
    asked
}

/// The plots: the docked ones share the strip under the viewport (drag its top edge to resize
/// them), each detached one has a resizable window. Returns a plot's data when its "CSV"
/// button was pressed.
pub fn plots_ui(root: &mut egui::Ui, w: &mut WorkbenchParams) -> Option<CsvExport> {
    let mut export = None;
    let mut moves = Vec::new();
    let docked: Vec<PlotKind> = PlotKind::ALL
        .into_iter()
        .filter(|k| !w.view.plot_windows.contains(k))
        .collect();
    if !docked.is_empty() {
        egui::Panel::bottom("swarf-plots")
            .resizable(true)
            .default_size(230.0)
            .min_size(120.0)
            .show(root, |ui| {
                ui.columns(docked.len(), |columns| {
                    for (ui, &kind) in columns.iter_mut().zip(&docked) {
                        let asked = title_row(ui, kind, false, w);
                        // The rest of the strip's height, exactly: the panel keeps the size of
                        // its content, so a plot shorter than the room would shrink it frame
                        // by frame, a taller one grow it.
                        let height = ui.available_height().max(60.0);
                        if asked.csv {
                            export = Some(table(kind, w));
                        }
                        if let Some(m) = asked.window {
                            moves.push((kind, m));
                        }
                        plot_body(ui, kind, w, height);
                    }
                });
            });
    }
    let ctx = root.ctx().clone();
    // New windows open over the viewport, two to a row.
    let central = root.available_rect_before_wrap();
    for (i, kind) in w.view.plot_windows.clone().into_iter().enumerate() {
        let mut open = true;
        egui::Window::new(kind.title())
            .id(egui::Id::new(("swarf-plot-window", kind.name())))
            .default_pos(
                central.left_top()
                    + egui::vec2(24.0 + 548.0 * (i % 2) as f32, 48.0 + 340.0 * (i / 2) as f32),
            )
            .open(&mut open)
            .resizable(true)
            .default_size([520.0, 320.0])
            .min_size([240.0, 160.0])
            .show(&ctx, |ui| {
                let asked = title_row(ui, kind, true, w);
                if asked.csv {
                    export = Some(table(kind, w));
                }
                if let Some(m) = asked.window {
                    moves.push((kind, m));
                }
                let height = (ui.available_height() - 2.0).max(100.0);
                plot_body(ui, kind, w, height);
            });
        if !open {
            moves.push((kind, false));
        }
    }
    for (kind, window) in moves {
        set_window(&mut w.view, kind, window);
    }
    export
}

/// Put a plot into a window of its own or back into the strip.
pub fn set_window(view: &mut super::ViewState, kind: PlotKind, window: bool) {
    view.plot_windows.retain(|k| *k != kind);
    if window {
        view.plot_windows.push(kind);
    }
}

/// The plot's data as its "CSV" button writes it (SI units).
fn table(kind: PlotKind, w: &WorkbenchParams) -> CsvExport {
    let step = w.playback.step;
    match kind {
        PlotKind::Forces => {
            let h = &w.history;
            CsvExport {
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
            }
        }
        PlotKind::ProbeVonMises | PlotKind::ProbePlasticStrain => {
            let (id, value) = probe_value(kind);
            let mut header = vec!["time_s".to_string()];
            let mut rows: Vec<Vec<f64>> = Vec::new();
            for (_, probe, _) in &w.probes {
                header.push(format!("P{}_particle{}_{id}", probe.label, probe.probe.id));
                for (k, s) in probe.probe.history.iter().enumerate() {
                    if rows.len() <= k {
                        rows.push(vec![s.time]);
                    }
                    rows[k].push(value(s));
                }
            }
            CsvExport {
                name: format!("{id}-step{step}"),
                header,
                rows,
            }
        }
        PlotKind::Histogram => {
            let field = w.view.field;
            let (lo, hi) = w.view.range;
            let n = w.view.histogram.len().max(1);
            let bw = (hi - lo) / n as f64;
            // The column's SI unit (the display unit MPa is Pa in SI).
            let si = match field.unit() {
                "MPa" => "Pa",
                "" => "1",
                "1/s" => "per_s",
                "m/s" => "m_per_s",
                u => u,
            };
            CsvExport {
                name: format!("histogram-{}-step{step}", field.key()),
                header: vec![
                    format!("bin_low_{si}"),
                    format!("bin_high_{si}"),
                    "particles".into(),
                ],
                rows: w
                    .view
                    .histogram
                    .iter()
                    .enumerate()
                    .map(|(i, &c)| vec![lo + i as f64 * bw, lo + (i + 1) as f64 * bw, c as f64])
                    .collect(),
            }
        }
    }
}

type ProbeValue = fn(&crate::workbench::probes::ProbeSample) -> f64;

/// A probe plot's key and its value in SI units.
fn probe_value(kind: PlotKind) -> (&'static str, ProbeValue) {
    if kind == PlotKind::ProbeVonMises {
        ("probe-vm", |s| s.von_mises)
    } else {
        ("probe-ep", |s| s.plastic_strain)
    }
}

fn plot_body(ui: &mut egui::Ui, kind: PlotKind, w: &WorkbenchParams, height: f32) {
    let now_us = match (&w.history.scrubbed, w.playback.scrub) {
        (Some(f), Some(_)) => f.time,
        _ => w.playback.time,
    } * 1e6;
    match kind {
        PlotKind::Forces => {
            plot("forces", "t (µs)", "F (N)", height).show(ui, |p| {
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
                // The diagnosis's cut nearest this depth: measured, base and refitted steady
                // forces.
                let depth = w.session.loaded.scenario.kinematics.depth_of_cut;
                for (obs, measured, base, fitted) in w.diagnose.forces_near(depth) {
                    p.hline(
                        HLine::new(format!("measured {obs}"), measured)
                            .style(LineStyle::dashed_dense()),
                    );
                    p.hline(
                        HLine::new(format!("before {obs}"), base).style(LineStyle::dotted_loose()),
                    );
                    if let Some(f) = fitted {
                        p.hline(HLine::new(format!("after {obs}"), f));
                    }
                }
                // The compare window's chosen cut: what was measured, and what the set's
                // instrument reads of this run through its chain and reduction.
                for (label, measured, through) in w.compare.force_lines() {
                    p.hline(
                        HLine::new(format!("{label} measured"), measured)
                            .style(LineStyle::dashed_dense()),
                    );
                    p.hline(
                        HLine::new(format!("{label} run via chain"), through)
                            .style(LineStyle::dotted_dense()),
                    );
                }
                p.vline(VLine::new("now", now_us));
            });
        }
        PlotKind::ProbeVonMises | PlotKind::ProbePlasticStrain => {
            let (id, value) = probe_value(kind);
            // Shown in MPa; the CSV keeps pascals.
            let (unit, k) = if kind == PlotKind::ProbeVonMises {
                ("MPa", 1e-6)
            } else {
                ("-", 1.0)
            };
            plot(id, "t (µs)", unit, height).show(ui, |p| {
                for (_, probe, _) in &w.probes {
                    let pts: PlotPoints = probe
                        .probe
                        .history
                        .iter()
                        .map(|s| [s.time * 1e6, k * value(s)])
                        .collect();
                    p.line(Line::new(format!("P{}", probe.label), pts));
                }
                p.vline(VLine::new("now", now_us));
            });
        }
        PlotKind::Histogram => {
            let field = w.view.field;
            let (lo, hi) = w.view.range;
            let k = field.display_scale();
            let n = w.view.histogram.len().max(1);
            let bw = (hi - lo) * k / n as f64;
            let log = w.view.log_histogram;
            let bars: Vec<Bar> = w
                .view
                .histogram
                .iter()
                .enumerate()
                .map(|(i, &c)| {
                    // Log: the decades of the count (a plastic strain's long tail).
                    let y = if log {
                        (c as f64 + 1.0).log10()
                    } else {
                        c as f64
                    };
                    Bar::new(lo * k + (i as f64 + 0.5) * bw, y).width(bw)
                })
                .collect();
            let y = if log {
                "log10(particles + 1)"
            } else {
                "particles"
            };
            plot("histogram", field.label(), y, height).show(ui, |p| {
                p.bar_chart(BarChart::new("particles", bars));
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plot_exports_its_table() {
        let dir = crate::io::scratch_dir::ScratchDir::new("plot-csv");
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
    }
}
