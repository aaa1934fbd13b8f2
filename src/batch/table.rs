//! `results.csv`: one row per point with its varied values, its state and reason, and every
//! summary quantity of its run (SI units in the header); and `plots/`, the summary quantities
//! against each numeric varied key (PNG).

use super::sweep::{io_error, PointState, Sweep, SweepError};
use crate::io::plot::{write_plot, Plot, Series, Style};
use crate::io::RunDir;

/// The summary quantities, their `summary.toml` keys, units and how a person reads them.
const QUANTITIES: &[(&str, &str, &str, f64, &str)] = &[
    // (key, CSV unit, label, plot scale, plot unit)
    ("cutting_force", "N", "cutting force", 1e3, "mN"),
    ("normal_force", "N", "normal force", 1e3, "mN"),
    ("passive_force", "N", "passive force", 1e3, "mN"),
    (
        "cutting_force_spread",
        "1",
        "cutting force spread",
        100.0,
        "%",
    ),
    (
        "specific_cutting_force",
        "Pa",
        "specific cutting force",
        1e-6,
        "MPa",
    ),
    (
        "chip_thickness_ratio",
        "1",
        "chip thickness ratio",
        1.0,
        "-",
    ),
    ("shear_band_spacing", "m", "shear band spacing", 1e6, "µm"),
    ("peak_temperature", "K", "peak temperature", 1.0, "K"),
    ("peak_von_mises", "Pa", "peak von Mises stress", 1e-6, "MPa"),
    ("peak_pressure", "Pa", "peak pressure", 1e-6, "MPa"),
    ("residual_depth", "m", "groove residual depth", 1e6, "µm"),
    ("elastic_recovery", "m", "elastic recovery", 1e6, "µm"),
];

/// One point's row: state, reason, and its summary values where its run has them.
pub struct Row {
    pub values: Vec<String>,
    pub state: String,
    pub reason: String,
    pub quantities: Vec<Option<f64>>,
    pub wall_s: Option<f64>,
}

pub fn rows(sweep: &Sweep) -> Vec<Row> {
    (0..sweep.len())
        .map(|i| {
            let state = sweep.state(i);
            let reason = match &state {
                PointState::Done(why) if why != "complete" => why.clone(),
                PointState::Failed(why) | PointState::Invalid(why) => why.clone(),
                PointState::Running(pid) => format!("process {pid}"),
                _ => String::new(),
            };
            let summary = std::fs::read_to_string(sweep.run_dir(i).join("summary.toml"))
                .ok()
                .and_then(|t| t.parse::<toml::Table>().ok())
                .filter(|_| matches!(state, PointState::Done(_)));
            let quantities = QUANTITIES
                .iter()
                .map(|(k, ..)| {
                    summary.as_ref().and_then(|s| {
                        s.get(*k)
                            .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
                    })
                })
                .collect();
            let wall_s = std::fs::read_to_string(sweep.log_path(i))
                .ok()
                .and_then(|log| wall_seconds(&log));
            Row {
                values: sweep.points[i]
                    .values
                    .iter()
                    .map(|(_, v)| v.clone())
                    .collect(),
                state: state.word().into(),
                reason,
                quantities,
                wall_s,
            }
        })
        .collect()
}

/// The wall time `swarf run` printed ("steps: N in X s wall").
fn wall_seconds(log: &str) -> Option<f64> {
    let line = log.lines().find(|l| l.starts_with("steps: "))?;
    let (_, rest) = line.split_once(" in ")?;
    rest.split_whitespace().next()?.parse().ok()
}

/// Write `results.csv` and the plots; returns the table's path.
pub fn write(sweep: &Sweep) -> Result<std::path::PathBuf, SweepError> {
    let rows = rows(sweep);
    let path = sweep.dir.join("results.csv");
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["point".to_string()];
    header.extend(sweep.keys.iter().cloned());
    header.extend(["state", "reason", "wall [s]"].map(String::from));
    header.extend(QUANTITIES.iter().map(|(k, u, ..)| format!("{k} [{u}]")));
    let csv_err = |e: csv::Error| SweepError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    w.write_record(&header).map_err(csv_err)?;
    for (i, r) in rows.iter().enumerate() {
        let mut rec = vec![i.to_string()];
        rec.extend(r.values.iter().cloned());
        rec.push(r.state.clone());
        rec.push(r.reason.clone());
        rec.push(r.wall_s.map_or(String::new(), |w| format!("{w}")));
        rec.extend(
            r.quantities
                .iter()
                .map(|q| q.map_or(String::new(), |v| format!("{v:e}"))),
        );
        w.write_record(&rec).map_err(csv_err)?;
    }
    let bytes = w.into_inner().map_err(|e| SweepError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    RunDir::write_atomic(&path, &bytes).map_err(io_error(&path))?;
    plots(sweep, &rows)?;
    Ok(path)
}

/// Per numeric key and quantity with data: the quantity against the key, points that are
/// done. With more keys, the other keys' values split the series.
fn plots(sweep: &Sweep, rows: &[Row]) -> Result<(), SweepError> {
    let dir = sweep.dir.join("plots");
    for (k, key) in sweep.keys.iter().enumerate() {
        let xs: Vec<Option<f64>> = rows.iter().map(|r| r.values[k].parse().ok()).collect();
        if xs.iter().all(Option::is_none) {
            continue;
        }
        for (q, (name, _, label, scale, unit)) in QUANTITIES.iter().enumerate() {
            // Series by the values of the other keys (one series for a one-key sweep).
            let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
            for (r, x) in rows.iter().zip(&xs) {
                let (Some(x), Some(y)) = (x, r.quantities[q]) else {
                    continue;
                };
                let others: Vec<String> = sweep
                    .keys
                    .iter()
                    .zip(&r.values)
                    .enumerate()
                    .filter(|(j, _)| *j != k)
                    .map(|(_, (kk, v))| format!("{kk}={v}"))
                    .collect();
                let label = if others.is_empty() {
                    label.to_string()
                } else {
                    others.join(", ")
                };
                match series.iter_mut().find(|(l, _)| *l == label) {
                    Some((_, pts)) => pts.push((*x, y * scale)),
                    None => series.push((label, vec![(*x, y * scale)])),
                }
            }
            if series.iter().all(|(_, p)| p.is_empty()) {
                continue;
            }
            let many = series.len() > 6;
            let plot = Plot {
                title: format!("{label} against {key}"),
                x_label: key.clone(),
                y_label: format!("{label} ({unit})"),
                log_x: false,
                series: series
                    .into_iter()
                    .take(if many { 6 } else { usize::MAX })
                    .map(|(l, mut p)| {
                        p.sort_by(|a, b| a.0.total_cmp(&b.0));
                        Series::new(l, p, Style::LinePoints)
                    })
                    .collect(),
            };
            let file = dir.join(format!("{name}-vs-{}.png", key.replace('.', "_")));
            write_plot(&plot, &file, (800, 520)).map_err(|m| SweepError::Io {
                path: file.display().to_string(),
                message: m,
            })?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_wall_time_is_read_from_the_run_output() {
        let log = "particles: 3648\nsteps: 53521 in 123.8 s wall (1.577e6 particle-steps/s)\n";
        assert_eq!(super::wall_seconds(log), Some(123.8));
        assert_eq!(super::wall_seconds("error: no"), None);
    }
}
