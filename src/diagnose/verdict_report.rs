//! The diagnosis's report: `verdict.json` (everything), `report.md` and `report.html` (the
//! located mismatch, the ranked mechanisms, the verdict, the fitted parameters with intervals,
//! errors before and after on training and held-out conditions, every batch of runs), and
//! `plots/` (per observable: measured, base, fitted and held-out predictions along the axis).

use super::diagnosis::{Diagnosis, Errors};
use super::margins;
use super::report::{display_unit, html_escape, shown, write};
use crate::io::plot::{write_plot, Plot, Series, Style};
use std::path::Path;

fn err_cell(e: &Option<Errors>) -> String {
    e.map_or("—".into(), |e| {
        format!(
            "{:.2} σ RMS, {:.1} % mean |rel.| ({} values)",
            e.rms_sigma,
            100.0 * e.mean_abs_relative,
            e.n
        )
    })
}

/// Markdown table rows to HTML.
fn table_html(head: &[&str], rows: &[Vec<String>]) -> String {
    let mut t = String::from("<table><tr>");
    for h in head {
        t += &format!("<th>{}</th>", html_escape(h));
    }
    t += "</tr>";
    for r in rows {
        t += "<tr>";
        for c in r {
            t += &format!("<td>{}</td>", html_escape(c));
        }
        t += "</tr>";
    }
    t + "</table>"
}

fn table_md(head: &[&str], rows: &[Vec<String>]) -> String {
    let mut t = format!("| {} |\n|{}\n", head.join(" | "), "---|".repeat(head.len()));
    for r in rows {
        t += &format!("| {} |\n", r.join(" | "));
    }
    t
}

/// A table of the report: its title, column heads and rows.
type Section<'a> = (&'a str, &'a [&'a str], &'a [Vec<String>]);

/// Write the report with its plots along `along` (a measured observable, or the depth of cut
/// when None).
pub fn write_along(dir: &Path, d: &Diagnosis, along: Option<&str>) -> Result<(), String> {
    let axis = along.unwrap_or("depth_of_cut");
    let (unit, scale) = super::compare::axis_unit(axis);
    write_diagnosis(dir, d, axis, scale, unit)
}

/// Write verdict.json, report.md, report.html and the plots into `dir`.
pub fn write_diagnosis(
    dir: &Path,
    d: &Diagnosis,
    axis: &str,
    axis_scale: f64,
    axis_unit: &str,
) -> Result<(), String> {
    std::fs::create_dir_all(dir.join("plots")).map_err(|e| format!("{}: {e}", dir.display()))?;
    let json = serde_json::to_string_pretty(d).map_err(|e| e.to_string())?;
    write(&dir.join("verdict.json"), &json)?;
    // Plots.
    let mut figures = Vec::new();
    let observables: std::collections::BTreeSet<&str> =
        d.rows.iter().map(|r| r.observable.as_str()).collect();
    for obs in observables {
        let (f, u) = display_unit(obs);
        let rows: Vec<_> = d.rows.iter().filter(|r| r.observable == obs).collect();
        let pts = |get: &dyn Fn(&super::diagnosis::Row) -> Option<f64>| {
            let mut v: Vec<(f64, f64)> = rows
                .iter()
                .filter_map(|r| get(r).map(|y| (r.condition * axis_scale, y * f)))
                .collect();
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            v
        };
        let mut series = vec![
            Series::new("measured", pts(&|r| Some(r.measured)), Style::Points),
            Series::new("base scenario", pts(&|r| Some(r.base)), Style::LinePoints),
        ];
        if rows.iter().any(|r| r.fitted.is_some()) {
            series.push(Series::new(
                "refitted (run)",
                pts(&|r| r.fitted),
                Style::LinePoints,
            ));
        }
        if rows.iter().any(|r| r.held_out.is_some()) {
            series.push(Series::new(
                "held out: fit without this condition",
                pts(&|r| r.held_out),
                Style::Points,
            ));
        }
        let x_label = if axis_unit.is_empty() {
            axis.to_string()
        } else {
            format!("{axis} ({axis_unit})")
        };
        let plot = Plot {
            title: format!("{obs}: measured, base and refitted"),
            x_label,
            y_label: format!("{obs} ({u})"),
            log_x: false,
            series,
        };
        let name = format!("plots/{obs}-fit.png");
        write_plot(&plot, &dir.join(&name), (800, 500))?;
        figures.push((
            name,
            format!("{obs}: measured, base scenario, refit and held-out predictions"),
        ));
    }
    if !d.ranked.is_empty() {
        let plot = Plot {
            title: "candidate scores (score test, calibrated parameters projected out)".into(),
            x_label: "rank".into(),
            y_label: "score (χ²₁)".into(),
            log_x: false,
            series: vec![Series::new(
                "score",
                d.ranked
                    .iter()
                    .enumerate()
                    .map(|(i, s)| ((i + 1) as f64, s.score))
                    .collect(),
                Style::LinePoints,
            )],
        };
        write_plot(&plot, &dir.join("plots/scores.png"), (800, 400))?;
        figures.push((
            "plots/scores.png".into(),
            "scores by rank (names in the table)".into(),
        ));
    }
    // Tables.
    let ranked: Vec<Vec<String>> = d
        .ranked
        .iter()
        .enumerate()
        .map(|(i, s)| {
            vec![
                format!("{}", i + 1),
                s.candidate.id.clone(),
                s.candidate.name.clone(),
                format!("{:.2}", s.score),
                format!("{:.2e}", s.p_adjusted),
                format!("{:.0} %", 100.0 * s.explained),
                format!("{:.3e} {}", s.theta_linear, s.candidate.unit),
                format!("{:.2}", s.signature * s.candidate.step.abs()),
                format!("{:.0} %", 100.0 * s.signature_left),
                s.detectable_text(),
            ]
        })
        .collect();
    let rank_head = [
        "rank",
        "id",
        "mechanism",
        "score",
        "p (Bonferroni)",
        "share of misfit",
        "linear θ",
        "|signature| per step (σ)",
        "signature left by recalibration",
        "smallest detectable θ (80 % power)",
    ];
    let fitted: Vec<Vec<String>> = d
        .fitted
        .iter()
        .map(|f| {
            vec![
                f.id.clone(),
                f.parameter.clone(),
                format!("{:.4e} {}", f.theta, f.unit),
                if f.half_width_95.is_finite() {
                    format!("± {:.2e} {}", f.half_width_95, f.unit)
                } else {
                    "on a bound or undetermined".into()
                },
                f.overrides.join(" "),
            ]
        })
        .collect();
    let fit_head = [
        "id",
        "parameter",
        "fitted",
        "95 % interval",
        "as scenario options",
    ];
    let errs = vec![
        vec![
            "training, base scenario".into(),
            err_cell(&Some(d.training_before)),
        ],
        vec![
            "training, refitted (emulator)".into(),
            err_cell(&Some(d.training_after_emulated)),
        ],
        vec![
            "training, refitted (confirming run)".into(),
            err_cell(&d.training_after),
        ],
        vec![
            "held out, base scenario".into(),
            err_cell(&d.held_out_before),
        ],
        vec![
            "held out, recalibration alone (emulator)".into(),
            err_cell(&d.held_out_recalibrated),
        ],
        vec![
            format!(
                "held out, refitted with the verdict's mechanism ({})",
                if d.held_out_simulated {
                    "runs"
                } else {
                    "emulator"
                }
            ),
            err_cell(&d.held_out_after),
        ],
    ];
    let err_head = ["prediction", "error against the measurements"];
    let rows: Vec<Vec<String>> = d
        .rows
        .iter()
        .map(|r| {
            let o = &r.observable;
            vec![
                r.cut.clone(),
                o.clone(),
                format!("{:.4} {axis_unit}", r.condition * axis_scale),
                shown(o, r.measured),
                shown(o, r.sigma),
                shown(o, r.base),
                r.fitted.map_or("—".into(), |v| shown(o, v)),
                r.held_out.map_or("—".into(), |v| shown(o, v)),
            ]
        })
        .collect();
    let rows_head = [
        "cut",
        "observable",
        axis,
        "measured",
        "noise σ",
        "base",
        "refitted",
        "held out",
    ];
    let noise: Vec<Vec<String>> = d
        .noise
        .iter()
        .map(|n| {
            vec![
                n.observable.clone(),
                shown(&n.observable, n.measurement),
                format!("{:?}", n.source),
                format!(
                    "{} (mean of {} run(s), {:.0} dof){}",
                    shown(&n.observable, n.simulation),
                    n.replicates,
                    n.simulation_dof,
                    if n.process > 0.0 {
                        format!(
                            "; the recorded cut's own {}",
                            shown(&n.observable, n.process)
                        )
                    } else {
                        String::new()
                    }
                ),
                if n.discretisation_difference > 0.0 {
                    format!(
                        "{} (the difference {}, less both runs' scatter)",
                        shown(&n.observable, n.discretisation),
                        shown(&n.observable, n.discretisation_difference)
                    )
                } else {
                    shown(&n.observable, n.discretisation)
                },
            ]
        })
        .collect();
    let noise_head = [
        "observable",
        "measurement noise",
        "from",
        "simulation scatter (replicas pooled)",
        "discretisation (0.8 × spacing)",
    ];
    let runs: Vec<Vec<String>> = d
        .runs
        .iter()
        .map(|b| {
            vec![
                b.variant.clone(),
                b.overrides.join(" "),
                format!("{}", b.runs),
                if b.failed.is_empty() {
                    "none".into()
                } else {
                    b.failed.join("; ")
                },
                b.dir.clone(),
            ]
        })
        .collect();
    let runs_head = ["batch", "overrides", "runs", "failed", "folder"];
    let na: Vec<Vec<String>> = d
        .not_applicable
        .iter()
        .map(|(a, b)| vec![a.clone(), b.clone()])
        .collect();
    let method =
        "Sensitivities: forward finite differences at one step per parameter (the step is \
        listed in verdict.json), one batch of runs per parameter at every condition; the \
        calibrated parameters' signatures are projected out and each candidate is scored by the \
        score (Lagrange-multiplier) test, one-sided where the physics fixes the sign, Bonferroni \
        over the catalogue. The refit is Levenberg-Marquardt on the linear emulator of those \
        batches, within bounds, confirmed by a run at the fitted parameters; held out: each \
        condition's cuts in turn, fitted without them. Every figure below against the \
        measurements after the refit is fitted, not predicted, except the held-out rows.";
    let mut md = format!(
        "# Diagnosis of `{}` with `{}`\n\n**Verdict:** {}\n\n**How firm:** {}\n\n\
         **Located mismatch:** {}\n\n\
         χ² before anything is fitted: {:.1} on {} values; after recalibration: {:.1} on {} \
         degrees of freedom (p = {:.2e}).\n\n{method}\n\n",
        d.set,
        d.scenario,
        d.sentence,
        margins::sentence(&d.margins),
        d.located,
        d.chi2_base,
        d.rows.len(),
        d.chi2_recalibrated,
        d.dof_recalibrated,
        d.p_recalibrated
    );
    let deciding_head = [
        "extra cut",
        "conditions",
        "rivals apart (noise levels)",
        "|cos| with it",
    ];
    let deciding: Vec<Vec<String>> = d
        .deciding_cuts
        .iter()
        .map(|p| {
            vec![
                format!("{} = {:.3e} {}", p.condition, p.value, p.unit),
                p.conditions
                    .iter()
                    .map(|(k, v)| format!("{k} = {v:.3e}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                format!("{:.2}", p.divergence.sqrt()),
                format!("{:.3}", p.parallel_after),
            ]
        })
        .collect();
    let runs_title = format!("Runs ({} made, {:.0} s)", d.runs_made, d.seconds);
    // The tables, in order, for both documents (the plots go after the errors).
    let mut sections: Vec<Section> = vec![
        ("Ranked mechanisms", &rank_head, &ranked),
        (
            "Fitted parameters (fitted, not predicted)",
            &fit_head,
            &fitted,
        ),
        ("Errors before and after", &err_head, &errs),
    ];
    if !deciding.is_empty() {
        sections.push((
            "Extra cuts that would decide (simulated; best first)",
            &deciding_head,
            &deciding,
        ));
    }
    sections.extend([
        ("Noise", &noise_head[..], &noise[..]),
        ("Values", &rows_head, &rows),
        (
            "Not in this diagnosis's catalogue",
            &["candidate", "why"],
            &na,
        ),
        (runs_title.as_str(), &runs_head, &runs),
    ]);
    for (title, head, body) in &sections {
        md += &format!("## {title}\n\n{}\n", table_md(head, body));
    }
    if !d.notes.is_empty() {
        md += "## Notes\n\n";
        for n in &d.notes {
            md += &format!("- {n}\n");
        }
        md += "\n";
    }
    md += "## Plots\n\n";
    for (f, cap) in &figures {
        md += &format!("![{cap}]({f})\n\n");
    }
    write(&dir.join("report.md"), &md)?;
    let mut html = format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>swarf diagnosis: {}</title>\
         <style>body{{font-family:sans-serif;max-width:1100px;margin:2em auto}}table{{border-collapse:collapse;margin:1em 0}}\
         td,th{{border:1px solid #bbb;padding:3px 8px;font-size:13px}}th{{background:#eee}}\
         .verdict{{font-size:1.2em;background:#eef6ee;padding:0.6em;border-left:4px solid #393}}</style></head><body>\
         <h1>Diagnosis of {} with {}</h1><p class=\"verdict\"><b>Verdict:</b> {}</p>\
         <p><b>How firm:</b> {}</p><p><b>Located mismatch:</b> {}</p><p>χ² before anything is fitted: {:.1} on {} values; \
         after recalibration: {:.1} on {} degrees of freedom (p = {:.2e}).</p><p>{}</p>",
        html_escape(&d.set),
        html_escape(&d.set),
        html_escape(&d.scenario),
        html_escape(&d.sentence),
        html_escape(&margins::sentence(&d.margins)),
        html_escape(&d.located),
        d.chi2_base,
        d.rows.len(),
        d.chi2_recalibrated,
        d.dof_recalibrated,
        d.p_recalibrated,
        html_escape(method)
    );
    for (i, (title, head, body)) in sections.iter().enumerate() {
        html += &format!("<h2>{}</h2>{}", html_escape(title), table_html(head, body));
        if i == 2 {
            for (f, cap) in &figures {
                html += &format!(
                    "<figure><img src=\"{f}\" width=\"800\"><figcaption>{}</figcaption></figure>",
                    html_escape(cap)
                );
            }
        }
    }
    if !d.notes.is_empty() {
        html += "<h2>Notes</h2><ul>";
        for n in &d.notes {
            html += &format!("<li>{}</li>", html_escape(n));
        }
        html += "</ul>";
    }
    html += "</body></html>\n";
    write(&dir.join("report.html"), &html)
}
