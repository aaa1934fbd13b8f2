//! The compare's report: `report.md`, `report.html` (tables, the located mismatch and the
//! plots, one page that opens in a browser), `compare.json`, and `plots/` — per observable, the
//! simulated and measured values against the axis, and the standardised residuals against it.

use super::compare::{Located, NoiseSource, Pair};
use super::series::{self, SeriesComparison};
use crate::io::plot::{write_plot, Plot, Series, Style};
use crate::io::RunDir;
use std::path::{Path, PathBuf};

/// What the report shows about the axis: its name, and the factor and unit its values print in.
pub struct Axis<'a> {
    pub name: &'a str,
    pub scale: f64,
    pub unit: &'a str,
}

/// A value of an observable in the unit a person reads it in: (factor, unit).
pub(super) fn display_unit(observable: &str) -> (f64, &'static str) {
    match crate::recording::set::dimension_of(observable) {
        Some("force") => (1e3, "mN"),
        Some("length") => (1e6, "µm"),
        Some("stress") => (1e-6, "MPa"),
        _ => (1.0, "-"),
    }
}

/// The value in the unit a person reads it in (forces in mN, lengths in µm, stresses in MPa),
/// four decimals.
pub fn shown(observable: &str, v: f64) -> String {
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

/// The per-observable table's head and one observable's cells (the report's and the
/// workbench's compare window).
pub const OBSERVABLE_HEAD: [&str; 7] = [
    "observable",
    "noise",
    "from",
    "cuts",
    "mean residual",
    "mean relative",
    "flagged cuts",
];

pub fn observable_cells(o: &super::compare::ObservableSummary) -> [String; 7] {
    [
        o.observable.clone(),
        shown(&o.observable, o.noise),
        format!("{:?}", o.noise_source),
        o.cuts.to_string(),
        format!("{:+.2} σ", o.mean_z),
        format!("{:+.1} %", 100.0 * o.mean_relative),
        o.flagged.join(" "),
    ]
}

/// Write the report into `dir`; returns the files written.
/// The time series compared, with each window's and band's significance (the flags in
/// `series::p_values` order, from the same false-discovery family as the located mismatch).
pub struct SeriesFound<'a> {
    pub comparisons: &'a [SeriesComparison],
    pub flags: &'a [bool],
}

#[allow(clippy::too_many_arguments)]
pub fn write_report(
    dir: &Path,
    title: &str,
    source: &str,
    pairs: &[Pair],
    located: &Located,
    found: &SeriesFound,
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
    // Time series: recorded and simulated overlaid, the residual, the windows' edges marked.
    let mut series_md = String::new();
    let mut series_html = String::new();
    for (k, c) in found.comparisons.iter().enumerate() {
        let flags = series::flags_of(found.comparisons, found.flags, k);
        let ms = |t: f64| t * 1e3;
        let trace = |j: usize| -> Vec<(f64, f64)> {
            c.traces.iter().map(|r| (ms(r[0]), r[j] * 1e3)).collect()
        };
        let mut edges: Vec<(f64, f64)> = c
            .windows
            .iter()
            .flat_map(|w| [(ms(w.start), 0.0), (ms(w.end), 0.0)])
            .collect();
        edges.dedup();
        let plot = Plot {
            title: format!(
                "cut {}, {}: recorded and simulated through the chain",
                c.cut, c.quantity
            ),
            x_label: "time (ms)".into(),
            y_label: format!("{} (mN)", c.quantity),
            log_x: false,
            series: vec![
                Series::new("recorded", trace(1), Style::Line),
                Series::new("simulated, aligned", trace(2), Style::Line),
                Series::new(
                    "recorded − simulated",
                    c.traces
                        .iter()
                        .map(|r| (ms(r[0]), (r[1] - r[2]) * 1e3))
                        .collect(),
                    Style::Line,
                ),
                Series::new("window edges", edges, Style::Points),
            ],
        };
        let safe: String = format!("{}-{}", c.cut, c.quantity)
            .chars()
            .map(|ch| {
                if ch.is_ascii_alphanumeric() || ch == '-' || ch == '_' {
                    ch
                } else {
                    '_'
                }
            })
            .collect();
        let name = format!("plots/series-{safe}.png");
        write_plot(&plot, &dir.join(&name), (900, 500))?;
        files.push(dir.join(&name));
        let sentence = series::describe(c, flags);
        let (wf, bf) = flags.split_at(c.windows.len().min(flags.len()));
        let mut rows: Vec<Vec<String>> = c
            .windows
            .iter()
            .zip(wf)
            .map(|(w, f)| {
                vec![
                    w.name.clone(),
                    format!("{:.3}–{:.3} ms", ms(w.start), ms(w.end)),
                    format!("{:+.4} mN", w.mean * 1e3),
                    format!("{:+.1} %", 100.0 * w.relative),
                    format!("{:+.2} σ", w.z),
                    format!("{:.2e}", w.p),
                    if *f { "yes".into() } else { String::new() },
                ]
            })
            .collect();
        rows.extend(c.bands.iter().zip(bf).map(|(b, f)| {
            vec![
                "band".into(),
                format!("{:.0}–{:.0} Hz", b.low, b.high),
                format!("{:.2} × noise power", b.ratio),
                String::new(),
                format!("{:.0} dof", b.dof),
                format!("{:.2e}", b.p),
                if *f { "yes".into() } else { String::new() },
            ]
        }));
        let head = [
            "window or band",
            "span",
            "residual",
            "relative",
            "z",
            "p",
            "significant",
        ];
        let about = format!(
            "Aligned by {:+.4} ms (± {:.4} ms){}; correlation {:.3}; noise {:.3} mN from the {} (correlation time {:.1} samples).",
            c.shift * 1e3,
            c.shift_sigma * 1e3,
            if c.sign_flipped { ", the recording's sign flipped" } else { "" },
            c.correlation,
            c.noise * 1e3,
            match c.noise_source {
                series::SeriesNoise::QuietPart => "quiet part before entry",
                series::SeriesNoise::Differences => "first differences (white noise assumed)",
            },
            c.correlation_time
        );
        series_md.push_str(&format!(
            "\n### Cut {}, {}\n\n**{sentence}**\n\n{about}\n\n| {} |\n|{}\n",
            c.cut,
            c.quantity,
            head.join(" | "),
            "---|".repeat(head.len())
        ));
        for r in &rows {
            series_md.push_str(&format!("| {} |\n", r.join(" | ")));
        }
        series_md.push_str(&format!("\n![cut {} {}]({name})\n", c.cut, c.quantity));
        series_html.push_str(&format!(
            "<h3>Cut {}, {}</h3><p class=\"answer\">{}</p><p>{}</p><table><tr>",
            html_escape(&c.cut),
            html_escape(&c.quantity),
            html_escape(&sentence),
            html_escape(&about)
        ));
        for h in head {
            series_html.push_str(&format!("<th>{h}</th>"));
        }
        series_html.push_str("</tr>\n");
        for r in &rows {
            series_html.push_str("<tr>");
            for v in r {
                series_html.push_str(&format!("<td>{}</td>", html_escape(v)));
            }
            series_html.push_str("</tr>\n");
        }
        series_html.push_str(&format!(
            "</table><figure><img src=\"{name}\" alt=\"time series\"><figcaption>cut {}, {}</figcaption></figure>\n",
            html_escape(&c.cut),
            html_escape(&c.quantity)
        ));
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
    let obs_rows: Vec<[String; 7]> = located.observables.iter().map(observable_cells).collect();
    let pair_head = ["cut", "observable", axis.name, "simulated", "measured"];
    let obs_head = OBSERVABLE_HEAD;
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
    if !series_md.is_empty() {
        md.push_str("\n## Time series (windows of the engagement and frequency bands, in the same family)\n");
        md.push_str(&series_md);
    }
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
    if !series_html.is_empty() {
        html.push_str("<h2>Time series</h2><p>Windows of the engagement and frequency bands, tested in the same false-discovery family.</p>\n");
        html.push_str(&series_html);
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
        "series": found.comparisons.iter().enumerate().map(|(k, c)| serde_json::json!({
            "comparison": c,
            "significant": series::flags_of(found.comparisons, found.flags, k),
        })).collect::<Vec<_>>(),
        "notes": notes,
    }))
    .map_err(|e| e.to_string())?;
    let p = dir.join("compare.json");
    write(&p, &json)?;
    files.push(p);
    Ok(files)
}
