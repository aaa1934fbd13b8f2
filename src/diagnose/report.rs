//! The compare's report: `report.md`, `report.html` (tables, the located mismatch and the
//! plots, one page that opens in a browser), `compare.json`, and `plots/` — per observable, the
//! simulated and measured values against the axis, and the standardised residuals against it.

use super::compare::{Located, NoiseSource, Pair};
use crate::io::plot::{write_plot, Plot, Series, Style};
use crate::io::RunDir;
use crate::recording::set::with_unit;
use std::path::{Path, PathBuf};

/// What the report shows about the axis: its name, and the factor and unit its values print in.
pub struct Axis<'a> {
    pub name: &'a str,
    pub scale: f64,
    pub unit: &'a str,
}

/// A value of an observable in the unit a person reads it in: (factor, unit).
pub(super) fn display_unit(observable: &str) -> (f64, &'static str) {
    let s = with_unit(observable, 1.0);
    if s.ends_with(" N") {
        (1e3, "mN")
    } else if s.ends_with(" um") {
        (1e6, "µm")
    } else if s.ends_with(" MPa") {
        (1e-6, "MPa")
    } else {
        (1.0, "-")
    }
}

/// The value in the unit a person reads it in, four significant digits.
pub(super) fn shown(observable: &str, v: f64) -> String {
    let (f, u) = display_unit(observable);
    if u == "-" {
        format!("{:.4}", v)
    } else {
        format!("{:.4} {u}", v * f)
    }
}

pub(super) fn write(path: &Path, text: &str) -> Result<(), String> {
    RunDir::write_atomic(path, text.as_bytes())
        .map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

pub(super) fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Write the report into `dir`; returns the files written.
pub fn write_report(
    dir: &Path,
    title: &str,
    source: &str,
    pairs: &[Pair],
    located: &Located,
    notes: &[String],
    axis: &Axis,
) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir.join("plots")).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut files = Vec::new();
    // Plots per observable.
    let mut figures: Vec<(String, String)> = Vec::new();
    for o in &located.observables {
        let ps: Vec<&Pair> = pairs
            .iter()
            .filter(|p| p.observable == o.observable)
            .collect();
        let (f, u) = display_unit(&o.observable);
        let pts = |get: &dyn Fn(&Pair) -> f64| -> Vec<(f64, f64)> {
            let mut v: Vec<(f64, f64)> = ps
                .iter()
                .map(|p| (p.condition * axis.scale, get(p)))
                .collect();
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            v
        };
        let x_label = if axis.unit.is_empty() {
            axis.name.to_string()
        } else {
            format!("{} ({})", axis.name, axis.unit)
        };
        let values = Plot {
            title: format!("{}: simulated and measured", o.observable),
            x_label: x_label.clone(),
            y_label: format!("{} ({u})", o.observable),
            log_x: false,
            series: vec![
                Series::new("measured", pts(&|p| p.measured * f), Style::Points),
                Series::new("simulated", pts(&|p| p.simulated * f), Style::LinePoints),
            ],
        };
        let name = format!("plots/{}-values.png", o.observable);
        write_plot(&values, &dir.join(&name), (800, 500))?;
        files.push(dir.join(&name));
        figures.push((name, format!("{}: simulated and measured", o.observable)));
        if o.noise.is_finite() && o.noise > 0.0 {
            let resid = Plot {
                title: format!(
                    "{}: residuals in noise levels ({:?} noise {})",
                    o.observable,
                    o.noise_source,
                    shown(&o.observable, o.noise)
                ),
                x_label,
                y_label: "(simulated − measured) / noise".into(),
                log_x: false,
                series: vec![
                    Series::new(
                        "residual",
                        pts(&|p| {
                            let s = p
                                .stated_sigma
                                .filter(|_| o.noise_source == NoiseSource::Stated)
                                .unwrap_or(o.noise);
                            (p.simulated - p.measured) / s
                        }),
                        Style::Points,
                    ),
                    Series::new("zero", pts(&|_| 0.0), Style::Line),
                ],
            };
            let name = format!("plots/{}-residuals.png", o.observable);
            write_plot(&resid, &dir.join(&name), (800, 500))?;
            files.push(dir.join(&name));
            figures.push((name, format!("{}: standardised residuals", o.observable)));
        }
    }
    // Tables.
    let pair_rows: Vec<[String; 5]> = pairs
        .iter()
        .map(|p| {
            [
                p.cut.clone(),
                p.observable.clone(),
                format!("{:.4} {}", p.condition * axis.scale, axis.unit),
                shown(&p.observable, p.simulated),
                shown(&p.observable, p.measured),
            ]
        })
        .collect();
    let obs_rows: Vec<[String; 7]> = located
        .observables
        .iter()
        .map(|o| {
            [
                o.observable.clone(),
                shown(&o.observable, o.noise),
                format!("{:?}", o.noise_source),
                o.cuts.to_string(),
                format!("{:+.2} σ", o.mean_z),
                format!("{:+.1} %", 100.0 * o.mean_relative),
                o.flagged.join(" "),
            ]
        })
        .collect();
    let pair_head = ["cut", "observable", axis.name, "simulated", "measured"];
    let obs_head = [
        "observable",
        "noise",
        "from",
        "cuts",
        "mean residual",
        "mean relative",
        "flagged cuts",
    ];
    let md_table = |head: &[&str], rows: &[Vec<String>]| {
        let mut t = format!("| {} |\n|{}\n", head.join(" | "), "---|".repeat(head.len()));
        for r in rows {
            t.push_str(&format!("| {} |\n", r.join(" | ")));
        }
        t
    };
    let html_table = |head: &[&str], rows: &[Vec<String>]| {
        let mut t = String::from("<table><tr>");
        for h in head {
            t.push_str(&format!("<th>{}</th>", html_escape(h)));
        }
        t.push_str("</tr>\n");
        for r in rows {
            t.push_str("<tr>");
            for c in r {
                t.push_str(&format!("<td>{}</td>", html_escape(c)));
            }
            t.push_str("</tr>\n");
        }
        t + "</table>\n"
    };
    let pr: Vec<Vec<String>> = pair_rows.iter().map(|r| r.to_vec()).collect();
    let or: Vec<Vec<String>> = obs_rows.iter().map(|r| r.to_vec()).collect();
    let fdr = located.false_discovery_rate;
    let mut md = format!(
        "# swarf compare: {title}\n\n{source}\n\n**{}**\n\n",
        located.sentence
    );
    md.push_str(&format!(
        "Residual table (noise from the data; tests at false discovery rate {fdr}, Benjamini–Hochberg over all {} tests):\n\n",
        located.tests.len()
    ));
    md.push_str(&md_table(&obs_head, &or));
    md.push_str("\nPairs:\n\n");
    md.push_str(&md_table(&pair_head, &pr));
    for n in notes {
        md.push_str(&format!("\n- note: {n}"));
    }
    md.push_str("\n\n");
    for (f, cap) in &figures {
        md.push_str(&format!("![{cap}]({f})\n"));
    }
    let p = dir.join("report.md");
    write(&p, &md)?;
    files.push(p);
    let mut html = format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>swarf compare: {t}</title>\n\
         <style>body{{font-family:sans-serif;max-width:1000px;margin:2em auto;color:#222}}\
         table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #bbb;padding:4px 8px;text-align:left}}\
         th{{background:#eee}}.answer{{font-size:1.1em;background:#fff6d8;padding:0.8em;border-left:4px solid #e0a800}}\
         figure{{display:inline-block;margin:0.5em}}img{{max-width:480px;border:1px solid #ddd}}</style></head><body>\n\
         <h1>swarf compare: {t}</h1>\n<p>{s}</p>\n<p class=\"answer\">{a}</p>\n\
         <h2>Residuals</h2><p>Noise from the data; tests at false discovery rate {fdr}, Benjamini–Hochberg over all {n} tests.</p>\n",
        t = html_escape(title),
        s = html_escape(source),
        a = html_escape(&located.sentence),
        n = located.tests.len()
    );
    html.push_str(&html_table(&obs_head, &or));
    html.push_str("<h2>Plots</h2>\n");
    for (f, cap) in &figures {
        html.push_str(&format!(
            "<figure><img src=\"{f}\" alt=\"{c}\"><figcaption>{c}</figcaption></figure>\n",
            c = html_escape(cap)
        ));
    }
    html.push_str("<h2>Pairs</h2>\n");
    html.push_str(&html_table(&pair_head, &pr));
    if !notes.is_empty() {
        html.push_str("<h2>Notes</h2><ul>");
        for n in notes {
            html.push_str(&format!("<li>{}</li>", html_escape(n)));
        }
        html.push_str("</ul>\n");
    }
    html.push_str("</body></html>\n");
    let p = dir.join("report.html");
    write(&p, &html)?;
    files.push(p);
    let json = serde_json::to_string_pretty(&serde_json::json!({
        "title": title,
        "source": source,
        "axis": axis.name,
        "pairs": pairs,
        "located": located,
        "notes": notes,
    }))
    .map_err(|e| e.to_string())?;
    let p = dir.join("compare.json");
    write(&p, &json)?;
    files.push(p);
    Ok(files)
}
