//! The egui side panel: run controls and rates, the coloured field, the timeline slider,
//! probes, the material law and cut parameters (checked at the field, applied by restarting the
//! cut), and the file actions.

use super::dialogs::Purpose;
use super::draft::{self, damage_kind, damage_specs, NumberSpec, DAMAGE_NAMES};
use super::state::Playback;
use super::WorkbenchParams;
use crate::scenario::{Law, BUILTIN};
use crate::workbench::fields::{Field, ALL};
use crate::workbench::worker::EngineChoice;
use bevy::prelude::*;
use bevy_egui::egui;

const RED: egui::Color32 = egui::Color32::from_rgb(255, 110, 100);
const EDITED: egui::Color32 = egui::Color32::from_rgb(240, 190, 90);

/// What the panel asks for; carried out after it is drawn.
pub enum Action {
    Reset,
    Apply,
    Revert,
    Field(Field),
    Scrub(usize),
    Live,
    Dialog(Purpose),
    Builtin(&'static str),
    RemoveProbe(Entity),
    /// Place a probe on a particle id (a click in the viewport, or a headless request).
    PlaceProbe(u32),
    /// Show the last kept frame at or before this time (s).
    ScrubTime(f64),
    /// Import a tool mesh or grain measurement (a dialog's answer, or a headless request).
    ImportTool(std::path::PathBuf),
    /// Show the diagnosis window.
    ShowDiagnosis,
    /// Show the compare window.
    ShowCompare,
    /// Put a recording cut's conditions (scenario key, SI value) into the draft.
    UseConditions(Vec<(&'static str, f64)>),
    /// Choose the compare window's cut (an index into the loaded set's cuts).
    ChooseCut(usize),
    /// The chosen cut against the live run through the set's chain.
    ThroughChain,
    /// Compare the loaded set with the scenario (a batch on a worker thread).
    Compare,
    /// Load a recording set's manifest for the diagnosis.
    OpenRecordingSet(std::path::PathBuf),
    /// Show an earlier diagnosis from its verdict.json.
    OpenDiagnosis(std::path::PathBuf),
    /// Run the diagnosis of the loaded set against the scenario as it is.
    Diagnose,
    /// Step this back end (restarts the cut).
    Engine(EngineChoice),
    /// Preview at twice the particle spacing (true), or back to full resolution (false).
    Preview(bool),
    /// A plot into a window of its own (true) or back into the strip under the viewport.
    PlotWindow(super::plots::PlotKind, bool),
}

/// The fields of the wedge alone (a grain or mesh tool has none of them).
const WEDGE_ONLY: [&str; 3] = [
    "tool.rake_angle_deg",
    "tool.clearance_angle_deg",
    "tool.edge_radius",
];

fn number(ui: &mut egui::Ui, d: &mut draft::Draft, spec: &NumberSpec) {
    ui.horizontal(|ui| {
        // An edited field (its value differs from the running cut's) is marked.
        let label = if d.edited(spec) {
            egui::RichText::new(format!("● {}", spec.label)).color(EDITED)
        } else {
            egui::RichText::new(spec.label)
        };
        ui.add_sized([150.0, 18.0], egui::Label::new(label).truncate());
        let mut text = d.text(spec);
        let bad = d.error_for(spec.key).is_some();
        let edit = egui::TextEdit::singleline(&mut text)
            .desired_width(90.0)
            .text_color_opt(bad.then_some(RED));
        if ui.add(edit).changed() {
            d.enter(spec, &text);
        }
        ui.label(spec.unit);
    });
    if let Some(e) = d.error_for(spec.key) {
        ui.colored_label(RED, e);
    }
}

pub fn panel_ui(root: &mut egui::Ui, w: &mut WorkbenchParams) -> Vec<Action> {
    let mut actions = Vec::new();
    egui::Panel::left("swarf-panel")
        .resizable(true)
        .default_size(340.0)
        .show(root, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                ui.heading("swarf");
                let s = &w.session.loaded;
                ui.label(format!("{} ({})", s.scenario.name, s.source));
                if let Some(n) = &w.session.notice {
                    let c = if n.error {
                        RED
                    } else {
                        egui::Color32::LIGHT_GREEN
                    };
                    ui.colored_label(c, &n.text);
                }
                ui.separator();
                run_section(ui, w, &mut actions);
                ui.separator();
                view_section(ui, w, &mut actions);
                ui.separator();
                timeline_section(ui, w, &mut actions);
                ui.separator();
                probe_section(ui, w, &mut actions);
                ui.separator();
                settings_section(ui, w, &mut actions);
                ui.separator();
                files_section(ui, w, &mut actions);
            });
        });
    actions
}

fn run_section(ui: &mut egui::Ui, w: &mut WorkbenchParams, actions: &mut Vec<Action>) {
    let pb = &mut w.playback;
    ui.horizontal(|ui| {
        let label = if pb.playing { "Pause" } else { "Play" };
        if ui
            .add_enabled(!pb.finished, egui::Button::new(label))
            .clicked()
        {
            if pb.scrub.is_some() {
                actions.push(Action::Live);
            }
            pb.playing = !pb.playing;
        }
        if ui
            .add_enabled(!pb.playing && !pb.finished, egui::Button::new("Step"))
            .clicked()
        {
            if pb.scrub.is_some() {
                actions.push(Action::Live);
            }
            pb.step_once = true;
        }
        if ui.button("Reset").clicked() {
            actions.push(Action::Reset);
        }
    });
    ui.horizontal(|ui| {
        ui.label("most steps per update");
        ui.add(egui::DragValue::new(&mut pb.substeps).range(1..=1_000_000))
            .on_hover_text("The solver reports to the window every 0.1 s of stepping, or after this many steps if sooner.");
    });
    let end = w.session.info.as_ref().map_or(0.0, |i| i.end_time);
    ui.label(format!(
        "t = {} of {} µs, step {}",
        crate::units::sig3(pb.time * 1e6),
        crate::units::sig3(end * 1e6),
        pb.step
    ));
    // Two lines: a rate's digits must not decide whether the line wraps (the panel below would
    // move with every change of the frame rate).
    ui.label(format!(
        "{:.0} steps/s, {} µs simulated per wall second",
        pb.steps_per_s,
        crate::units::sig3(pb.sim_per_wall * 1e6),
    ));
    ui.label(format!("UI {:.0} frames/s", pb.fps));
    if let Some(eta) = time_to_end(pb, end) {
        ui.label(format!(
            "end of the cut in about {}",
            crate::units::duration(eta)
        ));
    }
    ui.horizontal(|ui| {
        let mut e = w.session.engine;
        egui::ComboBox::from_label("back end")
            .selected_text(e.label())
            .show_ui(ui, |ui| {
                for c in [EngineChoice::Auto, EngineChoice::Cpu, EngineChoice::Gpu] {
                    ui.selectable_value(&mut e, c, c.label());
                }
            })
            .response
            .on_hover_text(
                "auto: the CPU solver on a software adapter (no GPU), the GPU solver otherwise",
            );
        if e != w.session.engine {
            actions.push(Action::Engine(e));
        }
        if let Some(i) = &w.session.info {
            ui.label(&i.backend);
        }
    });
    let previewing = w.session.full_resolution.is_some();
    let mut preview = previewing;
    ui.checkbox(&mut preview, "Preview (twice the spacing)")
        .on_hover_text("A coarse cut in a fraction of the time; untick for full resolution.");
    if preview != previewing {
        actions.push(Action::Preview(preview));
    }
}

/// Wall seconds to the end of the cut at the rate measured while playing.
fn time_to_end(pb: &Playback, end: f64) -> Option<f64> {
    (pb.playing && !pb.finished && pb.sim_per_wall > 0.0 && end > pb.time)
        .then(|| (end - pb.time) / pb.sim_per_wall)
}

fn view_section(ui: &mut egui::Ui, w: &mut WorkbenchParams, actions: &mut Vec<Action>) {
    let mut field = w.view.field;
    egui::ComboBox::from_label("colour by")
        .selected_text(field.label())
        .show_ui(ui, |ui| {
            for f in ALL {
                ui.selectable_value(&mut field, f, f.label());
            }
        });
    if field != w.view.field {
        actions.push(Action::Field(field));
    }
    let maps = crate::workbench::fields::COLOUR_MAPS;
    egui::ComboBox::from_label("colour map")
        .selected_text(maps[w.view.colour_map].0)
        .show_ui(ui, |ui| {
            for (k, (name, _)) in maps.iter().enumerate() {
                ui.selectable_value(&mut w.view.colour_map, k, *name);
            }
        });
    // A fixed colour range, typed in the field's display unit.
    let field = w.view.field;
    let k = field.display_scale();
    let mut locked = w.view.range_lock.is_some();
    ui.horizontal(|ui| {
        ui.checkbox(&mut locked, "fixed range");
        let (lo, hi) = w.view.range_lock.unwrap_or(w.view.range);
        let (mut a, mut b) = (lo * k, hi * k);
        let speed = 0.01 * (b - a).abs().max(1e-9);
        let unit = format!(" {}", field.unit());
        let mut changed = false;
        ui.add_enabled_ui(locked, |ui| {
            changed |= ui
                .add(
                    egui::DragValue::new(&mut a)
                        .speed(speed)
                        .suffix(unit.clone()),
                )
                .changed();
            ui.label("to");
            changed |= ui
                .add(egui::DragValue::new(&mut b).speed(speed).suffix(unit))
                .changed();
        });
        if locked && (w.view.range_lock.is_none() || changed) && b > a {
            w.view.range_lock = Some((a / k, b / k));
            actions.push(Action::Field(field));
        } else if !locked && w.view.range_lock.is_some() {
            w.view.range_lock = None;
            actions.push(Action::Field(field));
        }
    });
    if w.session.info.as_ref().is_some_and(|i| i.dim == 3) {
        ui.horizontal(|ui| {
            ui.label("view:");
            for name in ["front", "side", "top", "iso"] {
                if ui.small_button(name).clicked() {
                    if let Some(c) = w.view.camera.as_mut() {
                        c.preset(name);
                        w.view.camera_auto = false;
                    }
                }
            }
        });
    }
    ui.checkbox(
        &mut w.view.probe_mode,
        "Probe mode: a click places a probe (P)",
    );
    ui.label(
        "Drag: orbit (3-D) or pan (plane strain); right drag: pan; wheel: zoom toward the cursor; double click or F: fit. Space: play / pause; arrows: step and scrub.",
    );
}

fn timeline_section(ui: &mut egui::Ui, w: &mut WorkbenchParams, actions: &mut Vec<Action>) {
    let tl = &w.history.timeline;
    let n = tl.len();
    ui.label(format!(
        "Timeline: {n} frames kept, {:.1} MiB in memory, {} spilled to disk",
        tl.memory_bytes() as f64 / 1048576.0,
        tl.spilled()
    ));
    if n > 0 {
        // Numbered from 1, as the viewport's "frame k/N".
        let mut k = w.playback.scrub.unwrap_or(n - 1) + 1;
        let r = ui.add(egui::Slider::new(&mut k, 1..=n).text(format!("frame of {n}")));
        if r.changed() {
            actions.push(Action::Scrub(k - 1));
        }
    }
    ui.horizontal(|ui| {
        if ui
            .add_enabled(
                w.playback.scrub.is_some(),
                egui::Button::new("Back to live"),
            )
            .clicked()
        {
            actions.push(Action::Live);
        }
        let mut mib = (w.history.timeline.budget() / 1048576) as u64;
        ui.label("memory budget");
        if ui
            .add(
                egui::DragValue::new(&mut mib)
                    .range(16..=65536)
                    .suffix(" MiB"),
            )
            .changed()
        {
            w.history.timeline.set_budget(mib as usize * 1048576);
        }
    });
}

fn probe_section(ui: &mut egui::Ui, w: &mut WorkbenchParams, actions: &mut Vec<Action>) {
    ui.label("Probes (click the workpiece to place one):");
    for (e, p, _) in &w.probes {
        ui.horizontal(|ui| {
            let last = p.probe.history.last();
            ui.label(format!(
                "P{} particle {}: {}",
                p.label,
                p.probe.id,
                last.map_or("no samples yet".into(), |s| format!(
                    "{:.1} MPa, eps_p {:.3}",
                    s.von_mises * 1e-6,
                    s.plastic_strain
                ))
            ));
            if ui.small_button("remove").clicked() {
                actions.push(Action::RemoveProbe(e));
            }
        });
    }
}

fn settings_section(ui: &mut egui::Ui, w: &mut WorkbenchParams, actions: &mut Vec<Action>) {
    let d = &mut *w.draft;
    egui::CollapsingHeader::new("Material")
        .default_open(true)
        .show(ui, |ui| {
            let mut law = d.scenario.material.law;
            egui::ComboBox::from_label("flow law")
                .selected_text(law_name(law))
                .show_ui(ui, |ui| {
                    for l in [
                        Law::Elastic,
                        Law::Bilinear,
                        Law::CowperSymonds,
                        Law::JohnsonCook,
                    ] {
                        ui.selectable_value(&mut law, l, law_name(l));
                    }
                });
            if law != d.scenario.material.law {
                d.set_law(law);
            }
            for spec in draft::ELASTIC {
                number(ui, d, spec);
            }
            if matches!(law, Law::Bilinear | Law::CowperSymonds) {
                for spec in draft::BILINEAR {
                    number(ui, d, spec);
                }
            }
            if law == Law::CowperSymonds {
                for spec in draft::COWPER_SYMONDS {
                    number(ui, d, spec);
                }
            }
            if law == Law::JohnsonCook {
                for spec in draft::JOHNSON_COOK {
                    number(ui, d, spec);
                }
            }
            let mut kind = damage_kind(&d.scenario.material.damage);
            egui::ComboBox::from_label("damage")
                .selected_text(DAMAGE_NAMES[kind])
                .show_ui(ui, |ui| {
                    for (k, name) in DAMAGE_NAMES.iter().enumerate() {
                        ui.selectable_value(&mut kind, k, *name);
                    }
                });
            if kind != damage_kind(&d.scenario.material.damage) {
                d.set_damage(kind);
            }
            for spec in damage_specs(kind) {
                number(ui, d, spec);
            }
        });
    egui::CollapsingHeader::new("Cut")
        .default_open(true)
        .show(ui, |ui| {
            let wedge = d
                .scenario
                .tool
                .as_ref()
                .is_some_and(|t| t.kind == crate::scenario::ToolKind::Wedge);
            for spec in draft::CUT {
                if wedge || !WEDGE_ONLY.contains(&spec.key) {
                    number(ui, d, spec);
                }
            }
            let mut thermal = d.scenario.thermal.enabled;
            ui.checkbox(
                &mut thermal,
                "heat (thermal model: friction and plastic work)",
            );
            if thermal != d.scenario.thermal.enabled {
                d.set_thermal(thermal);
            }
        });
    if let Some((field, msg)) = &d.invalid {
        if d.error_for(field).is_none() {
            ui.colored_label(RED, format!("{field}: {msg}"));
        }
    }
    ui.horizontal(|ui| {
        if ui
            .add_enabled(
                d.valid() && d.dirty,
                egui::Button::new("Apply (restarts the cut)"),
            )
            .clicked()
        {
            actions.push(Action::Apply);
        }
        if ui
            .add_enabled(d.dirty, egui::Button::new("Revert"))
            .clicked()
        {
            actions.push(Action::Revert);
        }
    });
}

fn law_name(l: Law) -> &'static str {
    match l {
        Law::Elastic => "elastic",
        Law::Bilinear => "bilinear elastic-plastic",
        Law::CowperSymonds => "Cowper-Symonds",
        Law::JohnsonCook => "Johnson-Cook",
    }
}

fn files_section(ui: &mut egui::Ui, w: &mut WorkbenchParams, actions: &mut Vec<Action>) {
    let busy = w.dialogs.busy();
    ui.add_enabled_ui(!busy, |ui| {
        ui.horizontal_wrapped(|ui| {
            for (label, p) in [
                ("Open scenario...", Purpose::OpenScenario),
                ("Save scenario...", Purpose::SaveScenario),
                ("Import tool mesh...", Purpose::ImportTool),
                ("Import recording...", Purpose::ImportRecording),
                ("Open recording set...", Purpose::OpenRecordingSet),
                ("Export screenshot...", Purpose::ExportScreenshot),
                ("Export VTK...", Purpose::ExportVtk),
            ] {
                if ui.button(label).clicked() {
                    actions.push(Action::Dialog(p));
                }
            }
        });
    });
    ui.checkbox(
        &mut w.dialogs.prefer_typed,
        "Type paths instead of file dialogs",
    );
    ui.horizontal(|ui| {
        ui.label("built-in:");
        for (name, _) in BUILTIN {
            if ui.small_button(*name).clicked() {
                actions.push(Action::Builtin(name));
            }
        }
    });
    ui.horizontal(|ui| {
        if ui
            .button("Compare...")
            .on_hover_text(
                "A recording set's cuts beside the run through its measurement chain, and where \
                 the scenario and the set disagree: swarf compare",
            )
            .clicked()
        {
            actions.push(Action::ShowCompare);
        }
        if ui
            .button("Diagnosis...")
            .on_hover_text(
                "What physics the scenario lacks against a recording set: swarf diagnose",
            )
            .clicked()
        {
            actions.push(Action::ShowDiagnosis);
        }
    });
    if let Some(r) = &w.history.recording {
        ui.label(format!(
            "recording: {} ({} points plotted)",
            r.name,
            r.time.len()
        ));
    }
}
