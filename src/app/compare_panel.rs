//! The compare window: the loaded recording set's cuts; one chosen, its conditions go into the
//! panel's draft (Apply runs them), its observables stand beside what the set's instrument
//! reads of the live run (the run's steady forces through the chain and reduction,
//! `diagnose::simulate::one_cut`), on the force plot too, and its recorded time series is
//! overlaid with the live run's history through the chain, at the experiment's time scale.
//! Compare runs `diagnose::comparison` (headless, the same as `swarf compare --scenario`) for
//! the whole set on a worker thread against the scenario as it is now, and shows the located
//! mismatch, the residual table and the values and residuals against the axis.

use crate::diagnose::comparison::{self, Against, Comparison, ScenarioRuns};
use crate::diagnose::report::{observable_cells, shown, OBSERVABLE_HEAD};
use crate::diagnose::simulate::{self, OneCut};
use crate::recording::set::{with_unit, RecordingSet};
use crate::scenario::LoadedScenario;
use bevy::prelude::Resource;
use bevy_egui::egui;
use egui_plot::{HLine, Legend, Line, LineStyle, Plot, PlotPoints, Points};
use std::path::PathBuf;
use std::sync::mpsc::{channel, Receiver};
use std::sync::Mutex;

type Done = Result<Comparison, String>;

struct Job {
    done_rx: Mutex<Receiver<Done>>,
    started: std::time::Instant,
    out: PathBuf,
    runs: usize,
}

/// The chosen cut against the live run: at which simulated time it was taken.
pub struct Live {
    pub cut: String,
    pub time: f64,
    pub depth: f64,
    pub steady: [f64; 2],
    pub found: OneCut,
}

#[derive(Resource, Default)]
pub struct CompareState {
    pub open: bool,
    /// The chosen cut (an index into the set's cuts).
    pub cut: usize,
    pub live: Option<Live>,
    /// A design of a condition the set does not know (KEY=V1,V2,...) and the axis to compare
    /// along (a measured observable), as `swarf compare --vary --along` takes them.
    pub vary: String,
    /// The vary keys' values taken together (`--together`) instead of every combination.
    pub together: bool,
    pub along: String,
    job: Option<Job>,
    pub result: Option<(PathBuf, Comparison)>,
    pub error: Option<String>,
}

/// The steady cutting and normal forces of a force history (N): the means over its last
/// `fraction` of time, as the run summary takes them; None before there is a history.
pub fn steady_forces(time: &[f64], force: &[[f64; 2]], fraction: f64) -> Option<[f64; 2]> {
    let last = *time.last()?;
    let t0 = last * (1.0 - fraction);
    let (mut sum, mut n) = ([0.0; 2], 0usize);
    for (t, f) in time.iter().zip(force) {
        if *t >= t0 {
            sum[0] += f[0];
            sum[1] += f[1];
            n += 1;
        }
    }
    (n > 0).then(|| [sum[0] / n as f64, sum[1] / n as f64])
}

/// The scenario keys (and SI values) a cut's known conditions set.
pub fn conditions_of(set: &RecordingSet, cut: usize) -> Vec<(&'static str, f64)> {
    set.cuts.get(cut).map_or_else(Vec::new, |c| {
        c.conditions
            .iter()
            .filter_map(|(name, v)| Some((simulate::condition_key(name)?, *v)))
            .collect()
    })
}

/// A cut in the chooser: its id and known conditions with units.
fn cut_label(set: &RecordingSet, k: usize) -> String {
    let c = &set.cuts[k];
    let conditions: Vec<String> = c
        .conditions
        .iter()
        .map(|(n, v)| format!("{n} {}", with_unit(n, *v)))
        .collect();
    let mut s = c.id.clone();
    if !conditions.is_empty() {
        s += &format!(" ({})", conditions.join(", "));
    }
    if !c.unknown.is_empty() {
        s += &format!(" [unknown: {}]", c.unknown.join(", "));
    }
    s
}

impl CompareState {
    /// Choose cut `k` of the set shown; what was taken through the chain was another cut's.
    pub fn choose(&mut self, k: usize) {
        self.cut = k;
        self.live = None;
    }

    pub fn running(&self) -> bool {
        self.job.is_some()
    }

    /// The chosen cut against the run whose force history is `(time, force)`, at depth of cut
    /// `depth` (m), steady over the last `fraction` of its time.
    pub fn through_chain(
        &mut self,
        set: &RecordingSet,
        depth: f64,
        (time, force): (&[f64], &[[f64; 2]]),
        fraction: f64,
    ) -> Result<String, String> {
        let cut = set
            .cuts
            .get(self.cut)
            .ok_or("choose a cut of the recording set first")?;
        let steady = steady_forces(time, force, fraction)
            .ok_or("the run has no force history yet: play it first")?;
        let summary: toml::Table = [
            ("cutting_force".to_string(), toml::Value::Float(steady[0])),
            ("normal_force".to_string(), toml::Value::Float(steady[1])),
        ]
        .into_iter()
        .collect();
        let found = simulate::one_cut(set, cut, depth, &summary);
        let msg = format!(
            "Cut {} against the run at t = {:.4} µs (steady Fc {:.4} mN, Fn {:.4} mN): {} observables, {} time series compared{}.",
            cut.id,
            time.last().copied().unwrap_or(0.0) * 1e6,
            steady[0] * 1e3,
            steady[1] * 1e3,
            found.reduced.len(),
            found.series.len(),
            if found.notes.is_empty() {
                String::new()
            } else {
                format!("; {}", found.notes.join("; "))
            }
        );
        self.live = Some(Live {
            cut: cut.id.clone(),
            time: time.last().copied().unwrap_or(0.0),
            depth,
            steady,
            found,
        });
        Ok(msg)
    }

    /// The chosen cut's force observables on the live force plot: (label, measured, the run
    /// through the chain), N.
    pub fn force_lines(&self) -> Vec<(String, f64, f64)> {
        let Some(l) = &self.live else {
            return Vec::new();
        };
        l.found
            .reduced
            .iter()
            .filter(|r| r.observable.contains("force") && !r.observable.contains("specific"))
            .map(|r| {
                let short = if r.observable.contains("normal") {
                    "Fn"
                } else if r.observable.contains("passive") {
                    "Fp"
                } else {
                    "Fc"
                };
                (format!("{} {short}", l.cut), r.measured, r.simulated)
            })
            .collect()
    }

    /// Start `compare` of `set` against `loaded` on a worker thread, into
    /// out/compare-SETNAME with this executable's `swarf run` processes.
    pub fn start(&mut self, set: &RecordingSet, loaded: &LoadedScenario) -> Result<String, String> {
        let out = PathBuf::from("out").join(format!("compare-{}", set.manifest.name));
        let exe = std::env::current_exe().map_err(|e| e.to_string())?;
        self.start_in(set, loaded, out, exe)
    }

    /// [`Self::start`] into the folder `out` (runs in out/runs, the report beside them), the
    /// runs processes of the swarf executable `exe`.
    pub fn start_in(
        &mut self,
        set: &RecordingSet,
        loaded: &LoadedScenario,
        out: PathBuf,
        exe: PathBuf,
    ) -> Result<String, String> {
        if self.job.is_some() {
            return Err("a comparison is already running".into());
        }
        let scenario = super::diagnose_panel::scenario_spec(loaded, &out)?;
        let vary = crate::batch::VaryDesign::from_field(&self.vary, self.together)
            .map_err(|e| format!("vary: {e}"))?;
        let along = Some(self.along.trim().to_string()).filter(|a| !a.is_empty());
        let runs = if vary.is_empty() {
            set.cuts.len()
        } else {
            vary.points()?.len()
        };
        let against = Against::Scenario(Box::new(ScenarioRuns {
            scenario,
            sets: Vec::new(),
            vary,
            backend: crate::batch::cli::BackendArgs::default()
                .backend()
                .map_err(|e| e.to_string())?,
            exe,
            runs_dir: out.join("runs"),
            quiet: true,
        }));
        let (done_tx, done_rx) = channel();
        let (owned, dir) = (set.clone(), out.clone());
        std::thread::spawn(move || {
            let r = comparison::run(&owned, &against, along.as_deref(), 0.05).and_then(|c| {
                c.write_report(&dir, &owned.manifest.name)?;
                Ok(c)
            });
            let _ = done_tx.send(r);
        });
        self.error = None;
        self.job = Some(Job {
            done_rx: Mutex::new(done_rx),
            started: std::time::Instant::now(),
            out: out.clone(),
            runs,
        });
        Ok(format!(
            "Comparing {} with {} (up to {runs} runs; runs and report in {}).",
            set.manifest.name,
            loaded.source,
            out.display()
        ))
    }

    /// Take the worker's answer; a message for the user when it has finished.
    pub fn poll(&mut self) -> Option<Result<String, String>> {
        let job = self.job.as_mut()?;
        let r = match job.done_rx.lock().ok()?.try_recv() {
            Ok(r) => r,
            Err(std::sync::mpsc::TryRecvError::Empty) => return None,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                Err("the comparison stopped without an answer (its thread panicked)".into())
            }
        };
        let out = job.out.clone();
        self.job = None;
        Some(match r {
            Ok(c) => {
                let msg = format!("Compared: {}", c.located.sentence);
                self.result = Some((out, c));
                Ok(msg)
            }
            Err(e) => {
                self.error = Some(e.clone());
                Err(format!("compare failed: {e}"))
            }
        })
    }
}

/// What the window asks for.
pub enum Ask {
    OpenSet,
    /// Put these scenario keys' SI values into the panel's draft.
    UseConditions(Vec<(&'static str, f64)>),
    ThroughChain,
    Compare,
}

/// The compare window.
pub fn window(
    ctx: &egui::Context,
    st: &mut CompareState,
    set: Option<&RecordingSet>,
    dialog_busy: bool,
) -> Vec<Ask> {
    let mut asks = Vec::new();
    let mut open = st.open;
    egui::Window::new("Compare with a recording set")
        .open(&mut open)
        .default_size([620.0, 470.0])
        .default_pos([370.0, 40.0])
        .vscroll(true)
        .show(ctx, |ui| {
            let Some(set) = set else {
                ui.label("No recording set loaded (a manifest, docs/recordings.md).");
                ui.add_enabled_ui(!dialog_busy, |ui| {
                    if ui.button("Open recording set...").clicked() {
                        asks.push(Ask::OpenSet);
                    }
                });
                return;
            };
            ui.label(format!(
                "set: {} - {} cuts ({})",
                set.manifest.name,
                set.cuts.len(),
                set.path.display()
            ));
            if set.cuts.is_empty() {
                return;
            }
            st.cut = st.cut.min(set.cuts.len() - 1);
            let mut chosen = st.cut;
            egui::ComboBox::from_label("cut")
                .selected_text(cut_label(set, chosen))
                .width(420.0)
                .show_ui(ui, |ui| {
                    for k in 0..set.cuts.len() {
                        ui.selectable_value(&mut chosen, k, cut_label(set, k));
                    }
                });
            if chosen != st.cut {
                st.choose(chosen);
            }
            ui.horizontal(|ui| {
                let conditions = conditions_of(set, st.cut);
                if ui
                    .add_enabled(!conditions.is_empty(), egui::Button::new("Use its conditions"))
                    .on_hover_text(
                        "Puts the cut's known conditions (depth of cut, cutting speed, edge radius) \
                         into the panel's fields; Apply runs them.",
                    )
                    .clicked()
                {
                    asks.push(Ask::UseConditions(conditions));
                }
                if ui
                    .button("Through the chain")
                    .on_hover_text(
                        "What the set's instrument reads of the run so far: its steady forces \
                         along the set's engagement, through the dynamometer, filter and \
                         reduction; and each recorded channel against that history.",
                    )
                    .clicked()
                {
                    asks.push(Ask::ThroughChain);
                }
            });
            live_ui(ui, st);
            ui.separator();
            ui.horizontal(|ui| {
                ui.label("vary");
                ui.add(
                    egui::TextEdit::singleline(&mut st.vary)
                        .hint_text("KEY=V1,V2,... (unknown conditions)")
                        .desired_width(200.0),
                );
                ui.checkbox(&mut st.together, "together").on_hover_text(
                    "Take the vary keys' values together (the n-th run takes the n-th value \
                     of each, e.g. a depth of cut with its block) instead of every combination",
                );
                ui.label("along");
                ui.add(
                    egui::TextEdit::singleline(&mut st.along)
                        .hint_text("e.g. residual_depth")
                        .desired_width(120.0),
                );
            });
            if ui
                .add_enabled(st.job.is_none(), egui::Button::new("Compare the whole set"))
                .on_hover_text(
                    "swarf compare --scenario: runs the scenario as it is now (edits included) at \
                     every cut's conditions as `swarf run` processes (reused when done before), \
                     through the chain, and locates the mismatch.",
                )
                .clicked()
            {
                asks.push(Ask::Compare);
            }
            if let Some(j) = &st.job {
                ui.add(egui::Spinner::new());
                ui.label(format!(
                    "running up to {} runs into {}: {:.0} s",
                    j.runs,
                    j.out.display(),
                    j.started.elapsed().as_secs_f64()
                ));
                ui.ctx().request_repaint_after(std::time::Duration::from_millis(500));
            }
            if let Some(e) = &st.error {
                ui.colored_label(egui::Color32::from_rgb(255, 110, 100), e);
            }
            if let Some((dir, c)) = &st.result {
                ui.separator();
                result_ui(ui, dir, c);
            }
        });
    st.open = open;
    asks
}

/// A striped table: the head in bold, then the rows.
fn grid(ui: &mut egui::Ui, id: &str, head: &[&str], rows: &[Vec<String>]) {
    egui::Grid::new(id).striped(true).show(ui, |ui| {
        for h in head {
            ui.strong(*h);
        }
        ui.end_row();
        for row in rows {
            for cell in row {
                ui.label(cell);
            }
            ui.end_row();
        }
    });
}

/// A compared time series: one line on its alignment and noise, then its windows and bands
/// in a table, those more than the noise (`flags`, in `series::p_values` order) marked.
fn series_ui(ui: &mut egui::Ui, s: &crate::diagnose::series::SeriesComparison, flags: &[bool]) {
    let (wf, bf) = flags.split_at(s.windows.len().min(flags.len()));
    let hot = wf.iter().chain(bf).filter(|f| **f).count();
    ui.label(format!(
        "cut {}, {}: {} - shift {:+.3} ms{}, correlation {:.3}, noise {:.3} mN ({})",
        s.cut,
        s.quantity,
        if hot == 0 {
            "within the noise".to_string()
        } else {
            format!("{hot} windows or bands more than the noise")
        },
        s.shift * 1e3,
        if s.sign_flipped { ", sign flipped" } else { "" },
        s.correlation,
        s.noise * 1e3,
        match s.noise_source {
            crate::diagnose::series::SeriesNoise::QuietPart => "quiet part before entry",
            crate::diagnose::series::SeriesNoise::Differences => "first differences",
        }
    ));
    let mark = |f: Option<&bool>| {
        if f.copied().unwrap_or(false) {
            "more than noise"
        } else {
            ""
        }
    };
    let mut rows: Vec<Vec<String>> = s
        .windows
        .iter()
        .enumerate()
        .map(|(k, w)| {
            vec![
                w.name.clone(),
                format!("{:.3}-{:.3} ms", w.start * 1e3, w.end * 1e3),
                format!("{:+.4} mN", w.mean * 1e3),
                if w.relative.is_finite() {
                    format!("{:+.1} %", 100.0 * w.relative)
                } else {
                    "-".into()
                },
                format!("{:+.1} σ", w.z),
                mark(wf.get(k)).into(),
            ]
        })
        .collect();
    rows.extend(s.bands.iter().enumerate().map(|(k, b)| {
        vec![
            "band".into(),
            format!("{:.0}-{:.0} Hz", b.low, b.high),
            format!("power × {:.1}", b.ratio),
            String::new(),
            String::new(),
            mark(bf.get(k)).into(),
        ]
    }));
    egui::CollapsingHeader::new(format!("windows and bands: cut {}, {}", s.cut, s.quantity))
        .id_salt(format!("series-{}-{}", s.cut, s.quantity))
        .show(ui, |ui| {
            grid(
                ui,
                &format!("series-grid-{}-{}", s.cut, s.quantity),
                &[
                    "window",
                    "span",
                    "recorded − simulated",
                    "relative",
                    "z",
                    "",
                ],
                &rows,
            );
        });
}

fn live_ui(ui: &mut egui::Ui, st: &CompareState) {
    let Some(l) = &st.live else {
        ui.label("Through the chain: not taken for this cut yet.");
        return;
    };
    ui.label(format!(
        "Cut {} against the run at t = {:.4} µs, depth of cut {:.4} µm, steady Fc {:.4} mN, Fn {:.4} mN:",
        l.cut,
        l.time * 1e6,
        l.depth * 1e6,
        l.steady[0] * 1e3,
        l.steady[1] * 1e3
    ));
    let rows: Vec<Vec<String>> = l
        .found
        .reduced
        .iter()
        .map(|r| {
            vec![
                r.observable.clone(),
                match r.sigma {
                    Some(s) => format!(
                        "{} ± {}",
                        shown(&r.observable, r.measured),
                        shown(&r.observable, s)
                    ),
                    None => shown(&r.observable, r.measured),
                },
                shown(&r.observable, r.simulated),
                format!("{:+.1} %", 100.0 * (r.simulated / r.measured - 1.0)),
            ]
        })
        .collect();
    grid(
        ui,
        "one-cut",
        &[
            "observable",
            "measured",
            "this run, through the chain",
            "relative",
        ],
        &rows,
    );
    for n in &l.found.notes {
        ui.label(format!("- {n}"));
    }
    for (k, s) in l.found.series.iter().enumerate() {
        series_ui(ui, s, l.found.flags_of(k));
        Plot::new(format!("one-cut-series-{}", s.quantity))
            .legend(Legend::default())
            .height(170.0)
            .x_axis_label("t (ms, the recording's)")
            .y_axis_label(format!("{} (mN)", s.quantity))
            .show(ui, |p| {
                let pts = |k: usize| -> PlotPoints {
                    s.traces.iter().map(|r| [r[0] * 1e3, r[k] * 1e3]).collect()
                };
                p.line(Line::new("recorded", pts(1)));
                p.line(
                    Line::new("this run through the chain", pts(2))
                        .style(LineStyle::dashed_loose()),
                );
            });
    }
}

fn result_ui(ui: &mut egui::Ui, dir: &std::path::Path, c: &Comparison) {
    ui.label(egui::RichText::new(&c.located.sentence).strong());
    ui.label(format!(
        "report: {} ({} pairs{}; false discovery rate {})",
        dir.join("report.html").display(),
        c.pairs.len(),
        if c.outside > 0 {
            format!(", {} cuts outside the simulated range left out", c.outside)
        } else {
            String::new()
        },
        c.located.false_discovery_rate
    ));
    let axis = if c.unit.is_empty() {
        c.axis.clone()
    } else {
        format!("{} ({})", c.axis, c.unit)
    };
    egui::CollapsingHeader::new("Per observable")
        .default_open(true)
        .show(ui, |ui| {
            let rows: Vec<Vec<String>> = c
                .located
                .observables
                .iter()
                .map(|o| observable_cells(o).to_vec())
                .collect();
            grid(ui, "cmp-obs", &OBSERVABLE_HEAD, &rows);
        });
    let z = c.residuals();
    egui::CollapsingHeader::new(format!("Residuals ({} pairs)", c.pairs.len())).show(ui, |ui| {
        let rows: Vec<Vec<String>> = c
            .pairs
            .iter()
            .zip(&z)
            .map(|(p, z)| {
                vec![
                    p.cut.clone(),
                    format!("{:.4}", p.condition * c.scale),
                    p.observable.clone(),
                    shown(&p.observable, p.measured),
                    shown(&p.observable, p.simulated),
                    if z.is_finite() {
                        format!("{z:+.2} σ")
                    } else {
                        "noise unknown".into()
                    },
                ]
            })
            .collect();
        grid(
            ui,
            "cmp-pairs",
            &[
                "cut",
                &axis,
                "observable",
                "measured",
                "simulated",
                "residual",
            ],
            &rows,
        );
    });
    for (k, s) in c.series.iter().enumerate() {
        series_ui(ui, s, c.flags_of(k));
    }
    let observables: std::collections::BTreeSet<&str> =
        c.pairs.iter().map(|p| p.observable.as_str()).collect();
    for obs in observables {
        let idx: Vec<usize> = (0..c.pairs.len())
            .filter(|&i| c.pairs[i].observable == obs)
            .collect();
        let mut sorted = idx.clone();
        sorted.sort_by(|&a, &b| c.pairs[a].condition.total_cmp(&c.pairs[b].condition));
        ui.label(format!(
            "{obs} against {axis}: values, and residuals in noise levels"
        ));
        ui.horizontal(|ui| {
            let width = (ui.available_width() / 2.0 - 8.0).max(150.0);
            Plot::new(format!("cmp-values-{obs}"))
                .legend(Legend::default())
                .height(160.0)
                .width(width)
                .x_axis_label(axis.clone())
                .show(ui, |p| {
                    p.points(
                        Points::new(
                            "measured",
                            idx.iter()
                                .map(|&i| [c.pairs[i].condition * c.scale, c.pairs[i].measured])
                                .collect::<PlotPoints>(),
                        )
                        .radius(4.0),
                    );
                    p.line(Line::new(
                        "simulated",
                        sorted
                            .iter()
                            .map(|&i| [c.pairs[i].condition * c.scale, c.pairs[i].simulated])
                            .collect::<PlotPoints>(),
                    ));
                });
            Plot::new(format!("cmp-residuals-{obs}"))
                .height(160.0)
                .width(width)
                .x_axis_label(axis.clone())
                .show(ui, |p| {
                    p.points(
                        Points::new(
                            "residual",
                            idx.iter()
                                .filter(|&&i| z[i].is_finite())
                                .map(|&i| [c.pairs[i].condition * c.scale, z[i]])
                                .collect::<PlotPoints>(),
                        )
                        .radius(4.0),
                    );
                    for y in [-2.0, 2.0] {
                        p.hline(HLine::new("±2 σ", y).style(LineStyle::dotted_loose()));
                    }
                });
        });
    }
    if !c.notes.is_empty() {
        egui::CollapsingHeader::new(format!("Notes ({})", c.notes.len())).show(ui, |ui| {
            for n in &c.notes {
                ui.label(format!("- {n}"));
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steady_forces_are_the_means_over_the_last_fraction() {
        let time: Vec<f64> = (0..=10).map(|i| i as f64 * 1e-9).collect();
        let force: Vec<[f64; 2]> = (0..=10).map(|i| [i as f64, 2.0 * i as f64]).collect();
        // The last 30 %: t >= 7 ns, the samples 7..=10.
        let f = steady_forces(&time, &force, 0.3).unwrap();
        assert!(
            (f[0] - 8.5).abs() < 1e-12 && (f[1] - 17.0).abs() < 1e-12,
            "{f:?}"
        );
        assert!(steady_forces(&[], &[], 0.3).is_none());
    }
}
