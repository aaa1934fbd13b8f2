//! The diagnosis in the workbench: a recording set loaded, the Diagnose button runs
//! `diagnose::diagnosis` (headless, the same as `swarf diagnose`) on a worker thread against the
//! scenario as it is now, with its progress; the verdict, ranking, fitted parameters and errors
//! show in a window, the measured, base and refitted values along the set's conditions in its
//! plot, and the cut nearest the current depth of cut on the force plot. An earlier diagnosis
//! opens from its verdict.json.

use crate::diagnose::diagnosis::{self, Diagnosis, Progress};
use crate::recording::set::RecordingSet;
use crate::scenario::LoadedScenario;
use bevy::prelude::Resource;
use bevy_egui::egui;
use egui_plot::{Legend, Line, LineStyle, Plot, PlotPoints, Points};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Receiver};
use std::sync::Mutex;

struct Job {
    progress_rx: Mutex<Receiver<Progress>>,
    done_rx: Mutex<Receiver<Result<Diagnosis, String>>>,
    progress: Option<Progress>,
    started: std::time::Instant,
    out: PathBuf,
}

/// The loaded set, the running diagnosis and the last result.
#[derive(Resource)]
pub struct DiagnoseState {
    pub open: bool,
    pub set: Option<RecordingSet>,
    pub budget: usize,
    job: Option<Job>,
    /// The diagnosis shown and the folder of its report.
    pub result: Option<(PathBuf, Diagnosis)>,
    pub error: Option<String>,
}

impl Default for DiagnoseState {
    fn default() -> Self {
        DiagnoseState {
            open: false,
            set: None,
            budget: 200,
            job: None,
            result: None,
            error: None,
        }
    }
}

/// The scenario as `swarf diagnose` and `swarf compare` take it: the built-in's name or the
/// file as it was read, or (edited in the panel, or opened with overrides) the scenario as it
/// runs now, written into the report folder.
pub(super) fn scenario_spec(loaded: &LoadedScenario, out: &Path) -> Result<String, String> {
    let spec = loaded
        .source
        .strip_prefix("builtin:")
        .unwrap_or(&loaded.source);
    let as_read = !loaded.source.ends_with("(edited)")
        && crate::scenario::load(spec, &[]).is_ok_and(|l| l.scenario == loaded.scenario);
    if as_read {
        return Ok(spec.to_string());
    }
    let path = out.join("scenario.toml");
    std::fs::create_dir_all(out).map_err(|e| format!("{}: cannot create: {e}", out.display()))?;
    crate::io::RunDir::write_atomic(&path, loaded.scenario.to_toml().as_bytes())
        .map_err(|e| format!("{}: cannot write: {e}", path.display()))?;
    Ok(path.display().to_string())
}

impl DiagnoseState {
    pub fn running(&self) -> bool {
        self.job.is_some()
    }

    /// Read a recording set's manifest; the message says what was read or what is wrong. The
    /// caller opens the window that shows it.
    pub fn load_set(&mut self, path: &Path) -> Result<String, String> {
        let s = RecordingSet::read(path)?;
        let msg = format!(
            "Loaded the recording set {} ({} cuts) from {}.",
            s.manifest.name,
            s.cuts.len(),
            path.display()
        );
        self.set = Some(s);
        Ok(msg)
    }

    /// Show an earlier diagnosis from its verdict.json.
    pub fn load_verdict(&mut self, path: &Path) -> Result<String, String> {
        let d = Diagnosis::read(path)?;
        let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let msg = format!("Opened the diagnosis of {} ({}).", d.set, path.display());
        self.result = Some((dir, d));
        self.open = true;
        Ok(msg)
    }

    /// Start the diagnosis of the loaded set against `loaded` on a worker thread.
    pub fn start(&mut self, loaded: &LoadedScenario) -> Result<String, String> {
        if self.job.is_some() {
            return Err("a diagnosis is already running".into());
        }
        let set = self
            .set
            .clone()
            .ok_or("load a recording set first (Open recording set...)")?;
        let out = PathBuf::from("out").join(format!("diagnose-{}", set.manifest.name));
        let scenario = scenario_spec(loaded, &out)?;
        let backend = crate::batch::cli::BackendArgs::default()
            .backend()
            .map_err(|e| e.to_string())?;
        let (tx, progress_rx) = channel();
        let (done_tx, done_rx) = channel();
        let o = diagnosis::Options {
            scenario,
            sets: Vec::new(),
            vary: crate::batch::VaryDesign::default(),
            along: None,
            calibrated: Vec::new(),
            resolution_check: true,
            runs: diagnosis::Runs {
                cache: out.join("runs"),
                budget: self.budget,
                replicates: 1,
                backend,
                exe: std::env::current_exe().map_err(|e| e.to_string())?,
                quiet: true,
            },
            out: out.clone(),
            progress: Some(tx),
        };
        std::thread::spawn(move || {
            let r = diagnosis::diagnose(&set, &o).and_then(|d| {
                crate::diagnose::verdict_report::write_along(&o.out, &d, None)?;
                Ok(d)
            });
            let _ = done_tx.send(r);
        });
        self.error = None;
        self.job = Some(Job {
            progress_rx: Mutex::new(progress_rx),
            done_rx: Mutex::new(done_rx),
            progress: None,
            started: std::time::Instant::now(),
            out: out.clone(),
        });
        Ok(format!(
            "Diagnosing against {} (runs and report in {}).",
            loaded.source,
            out.display()
        ))
    }

    /// Take what the worker sent; a message for the user when it has finished.
    pub fn poll(&mut self) -> Option<Result<String, String>> {
        let job = self.job.as_mut()?;
        if let Ok(rx) = job.progress_rx.lock() {
            while let Ok(p) = rx.try_recv() {
                job.progress = Some(p);
            }
        }
        let r = match job.done_rx.lock().ok()?.try_recv() {
            Ok(r) => r,
            Err(std::sync::mpsc::TryRecvError::Empty) => return None,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                Err("the diagnosis stopped without an answer (its thread panicked)".into())
            }
        };
        let out = job.out.clone();
        self.job = None;
        Some(match r {
            Ok(d) => {
                let msg = format!(
                    "Diagnosis done ({} runs, {:.0} s): {}",
                    d.runs_made, d.seconds, d.sentence
                );
                self.result = Some((out, d));
                Ok(msg)
            }
            Err(e) => {
                self.error = Some(e.clone());
                Err(format!("diagnosis failed: {e}"))
            }
        })
    }

    /// The measured, base and refitted force of the shown diagnosis's cut nearest `depth`
    /// (m), per force observable: (Fc or Fn, measured, base, fitted).
    pub fn forces_near(&self, depth: f64) -> Vec<(String, f64, f64, Option<f64>)> {
        let Some((_, d)) = &self.result else {
            return Vec::new();
        };
        let forces = |o: &str| o.contains("force") && !o.contains("specific");
        let Some(nearest) = d
            .rows
            .iter()
            .filter(|r| forces(&r.observable))
            .min_by(|a, b| {
                (a.condition - depth)
                    .abs()
                    .total_cmp(&(b.condition - depth).abs())
            })
        else {
            return Vec::new();
        };
        d.rows
            .iter()
            .filter(|r| r.cut == nearest.cut && forces(&r.observable))
            .map(|r| {
                let short = if r.observable.contains("normal") {
                    "Fn"
                } else {
                    "Fc"
                };
                (short.to_string(), r.measured, r.base, r.fitted)
            })
            .collect()
    }
}

/// What the window asks for.
pub enum Ask {
    OpenSet,
    OpenVerdict,
    Diagnose,
}

fn verdict_colour(d: &Diagnosis) -> egui::Color32 {
    match d.verdict {
        crate::diagnose::rank::Verdict::Explained { .. } => egui::Color32::from_rgb(120, 220, 130),
        crate::diagnose::rank::Verdict::NothingMissing => egui::Color32::from_rgb(150, 190, 255),
        _ => egui::Color32::from_rgb(255, 200, 100),
    }
}

fn errors_cell(e: Option<diagnosis::Errors>) -> String {
    e.map_or("-".into(), |e| {
        format!(
            "{:.2} sigma RMS, {:.1} % mean |rel.|",
            e.rms_sigma,
            100.0 * e.mean_abs_relative
        )
    })
}

/// The diagnosis window.
pub fn window(ctx: &egui::Context, st: &mut DiagnoseState, dialog_busy: bool) -> Vec<Ask> {
    let mut asks = Vec::new();
    let mut open = st.open;
    egui::Window::new("Diagnosis")
        .open(&mut open)
        .default_size([620.0, 560.0])
        .default_pos([360.0, 40.0])
        .vscroll(true)
        .show(ctx, |ui| {
            ui.horizontal(|ui| {
                ui.add_enabled_ui(!dialog_busy, |ui| {
                    if ui.button("Open recording set...").clicked() {
                        asks.push(Ask::OpenSet);
                    }
                    if ui.button("Open a diagnosis (verdict.json)...").clicked() {
                        asks.push(Ask::OpenVerdict);
                    }
                });
            });
            match &st.set {
                Some(s) => {
                    ui.label(format!(
                        "set: {} - {} cuts, observables {}",
                        s.manifest.name,
                        s.cuts.len(),
                        s.cuts
                            .iter()
                            .flat_map(|c| c.observables.keys())
                            .collect::<std::collections::BTreeSet<_>>()
                            .into_iter()
                            .cloned()
                            .collect::<Vec<_>>()
                            .join(", ")
                    ));
                }
                None => {
                    ui.label("No recording set loaded (a manifest, docs/recordings.md).");
                }
            }
            ui.horizontal(|ui| {
                ui.label("budget");
                ui.add(egui::DragValue::new(&mut st.budget).range(10..=5000));
                ui.label("runs");
                let can = st.set.is_some() && st.job.is_none();
                if ui
                    .add_enabled(can, egui::Button::new("Diagnose"))
                    .on_hover_text(
                        "Runs the scenario as it is now (edits included) at the set's conditions, \
                         its replicate, a finer resolution and one batch per candidate mechanism \
                         as `swarf run` processes; reuses earlier runs in the report folder.",
                    )
                    .clicked()
                {
                    asks.push(Ask::Diagnose);
                }
            });
            if let Some(j) = &st.job {
                let (made, budget, batch) = j.progress.as_ref().map_or((0, st.budget, ""), |p| {
                    (p.runs_made, p.budget, p.batch.as_str())
                });
                ui.add(
                    egui::ProgressBar::new(made as f32 / budget.max(1) as f32).text(format!(
                        "{made} of at most {budget} runs; now: {batch}; {:.0} s",
                        j.started.elapsed().as_secs_f64()
                    )),
                );
                ui.ctx().request_repaint();
            }
            if let Some(e) = &st.error {
                ui.colored_label(egui::Color32::from_rgb(255, 110, 100), e);
            }
            if let Some((dir, d)) = &st.result {
                ui.separator();
                result_ui(ui, dir, d);
            }
        });
    st.open = open;
    asks
}

fn result_ui(ui: &mut egui::Ui, dir: &Path, d: &Diagnosis) {
    ui.label(egui::RichText::new(format!("{} with {}", d.set, d.scenario)).strong());
    ui.colored_label(verdict_colour(d), format!("Verdict: {}", d.sentence));
    let firm = format!(
        "How firm: {}",
        crate::diagnose::margins::sentence(&d.margins)
    );
    if crate::diagnose::margins::any_near(&d.margins) {
        ui.colored_label(ui.visuals().warn_fg_color, firm);
    } else {
        ui.label(firm);
    }
    ui.label(format!("Located: {}", d.located));
    ui.label(format!(
        "report: {} ({} runs, {:.0} s)",
        dir.join("report.html").display(),
        d.runs_made,
        d.seconds
    ));
    egui::CollapsingHeader::new("Ranked mechanisms")
        .default_open(true)
        .show(ui, |ui| {
            egui::Grid::new("ranked").striped(true).show(ui, |ui| {
                for h in [
                    "candidate",
                    "score",
                    "p (Bonferroni)",
                    "share of misfit",
                    "smallest detectable (80 % power)",
                ] {
                    ui.strong(h);
                }
                ui.end_row();
                for s in &d.ranked {
                    ui.label(&s.candidate.id);
                    ui.label(format!("{:.2}", s.score));
                    ui.label(format!("{:.2e}", s.p_adjusted));
                    ui.label(format!("{:.0} %", 100.0 * s.explained));
                    ui.label(s.detectable_text());
                    ui.end_row();
                }
            });
        });
    egui::CollapsingHeader::new("Fitted parameters (fitted, not predicted)")
        .default_open(true)
        .show(ui, |ui| {
            for f in &d.fitted {
                ui.label(if f.half_width_95.is_finite() {
                    format!(
                        "{} = {:.4e} ± {:.2e} {} (95 %)",
                        f.id, f.theta, f.half_width_95, f.unit
                    )
                } else {
                    format!(
                        "{} = {:.4e} {} (no interval: on a bound or undetermined)",
                        f.id, f.theta, f.unit
                    )
                });
            }
        });
    egui::CollapsingHeader::new("Errors before and after")
        .default_open(true)
        .show(ui, |ui| {
            egui::Grid::new("errors").striped(true).show(ui, |ui| {
                for (what, e) in [
                    ("training, base", Some(d.training_before)),
                    ("training, refitted (run)", d.training_after),
                    ("held out, base", d.held_out_before),
                    ("held out, recalibrated only", d.held_out_recalibrated),
                    (
                        if d.held_out_simulated {
                            "held out, refitted (runs)"
                        } else {
                            "held out, refitted (emulator)"
                        },
                        d.held_out_after,
                    ),
                ] {
                    ui.label(what);
                    ui.label(errors_cell(e));
                    ui.end_row();
                }
            });
        });
    if !d.deciding_cuts.is_empty() {
        egui::CollapsingHeader::new("Extra cuts that would decide")
            .default_open(true)
            .show(ui, |ui| {
                for p in &d.deciding_cuts {
                    ui.label(format!(
                        "{} = {:.3e} {}: rivals {:.1} noise levels apart, |cos| {:.3}",
                        p.condition,
                        p.value,
                        p.unit,
                        p.divergence.sqrt(),
                        p.parallel_after
                    ));
                }
            });
    }
    // Per observable: measured, base, refitted and held out along the condition.
    let observables: std::collections::BTreeSet<&str> =
        d.rows.iter().map(|r| r.observable.as_str()).collect();
    for obs in observables {
        let rows: Vec<&diagnosis::Row> = d.rows.iter().filter(|r| r.observable == obs).collect();
        let mut sorted = rows.clone();
        sorted.sort_by(|a, b| a.condition.total_cmp(&b.condition));
        let x = |r: &diagnosis::Row| r.condition * 1e6;
        ui.label(format!("{obs} against depth of cut (µm)"));
        Plot::new(format!("diagnosis-{obs}"))
            .legend(Legend::default())
            .height(170.0)
            .x_axis_label("depth of cut (µm)")
            .show(ui, |p| {
                p.points(
                    Points::new(
                        "measured",
                        rows.iter()
                            .map(|r| [x(r), r.measured])
                            .collect::<PlotPoints>(),
                    )
                    .radius(4.0),
                );
                p.line(Line::new(
                    "base",
                    sorted
                        .iter()
                        .map(|r| [x(r), r.base])
                        .collect::<PlotPoints>(),
                ));
                let fitted: PlotPoints = sorted
                    .iter()
                    .filter_map(|r| Some([x(r), r.fitted?]))
                    .collect();
                p.line(Line::new("refitted", fitted).style(LineStyle::dashed_loose()));
                let held: PlotPoints = rows
                    .iter()
                    .filter_map(|r| Some([x(r), r.held_out?]))
                    .collect();
                p.points(Points::new("held out (fit without it)", held).radius(3.0));
            });
    }
    if !d.notes.is_empty() {
        egui::CollapsingHeader::new(format!("Notes ({})", d.notes.len())).show(ui, |ui| {
            for n in &d.notes {
                ui.label(format!("- {n}"));
            }
        });
    }
}
