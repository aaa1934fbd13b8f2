//! A recording set: one TOML manifest describing the cuts of one experiment campaign, their
//! conditions (known or unknown), the measurement chain, and where the data are: reduced values
//! per cut (a table with uncertainties) and/or force time series (CSV or whitespace text with
//! declared columns, units, signs and offsets). Everything is converted to SI on reading.

use super::chain::MeasurementChain;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A condition of a cut: a number in SI units (given with its unit in the manifest), or unknown.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Condition {
    Number(f64),
    Text(String),
}

/// The manifest as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Where the data come from (paper, table, figure, instrument log).
    #[serde(default)]
    pub provenance: BTreeMap<String, String>,
    pub chain: MeasurementChain,
    /// How each cut engages (for simulated forces at the experiment's time scale); optional.
    #[serde(default)]
    pub engagement: Option<super::chain::Engagement>,
    /// Conditions every cut shares, with units: `cutting_speed = "10 m/s"`, `depth_of_cut =
    /// "unknown"`, `material = "silicon <100>"`.
    #[serde(default)]
    pub conditions: BTreeMap<String, Condition>,
    #[serde(default)]
    pub reduced: Option<ReducedTable>,
    #[serde(default)]
    pub cuts: Vec<CutEntry>,
}

/// A table of reduced values, one row per cut.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReducedTable {
    /// CSV file, relative to the manifest.
    pub file: PathBuf,
    /// Column naming the cut.
    pub cut_column: String,
    /// Columns that are per-cut conditions (numbers with `unit`, or text).
    #[serde(default)]
    pub conditions: Vec<Column>,
    pub observables: Vec<Observable>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Column {
    /// Name in the swarf set (e.g. depth_of_cut, removal_mode).
    pub name: String,
    pub column: String,
    /// Unit of the column's numbers; absent for text.
    #[serde(default)]
    pub unit: Option<String>,
}

/// A reduced observable: its column, unit, sign convention and uncertainty.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Observable {
    /// swarf's name: peak_normal_force, peak_cutting_force, mean_cutting_force,
    /// residual_depth, specific_cutting_force, chip_thickness_ratio, band_spacing, ...
    pub name: String,
    pub column: String,
    pub unit: String,
    /// +1 or -1: multiplies the column so that the value follows swarf's convention (forces
    /// the workpiece exerts on the tool, cutting force positive along the cut).
    #[serde(default = "one")]
    pub sign: f64,
    /// One standard uncertainty in the column's unit, if the table has no column for it.
    #[serde(default)]
    pub uncertainty: Option<f64>,
    /// Or a column holding each row's standard uncertainty (column's unit).
    #[serde(default)]
    pub uncertainty_column: Option<String>,
}

fn one() -> f64 {
    1.0
}

/// A cut with its own conditions and/or time series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CutEntry {
    pub id: String,
    #[serde(default)]
    pub conditions: BTreeMap<String, Condition>,
    #[serde(default)]
    pub series: Option<Series>,
}

/// A force time series file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Series {
    pub file: PathBuf,
    /// The column of times; without one (a data logger's export of its channels alone) the
    /// k-th row is at k / the chain's sampling rate.
    #[serde(default)]
    pub time_column: Option<String>,
    /// The unit of the time column and of `steady` (seconds where not given).
    #[serde(default = "seconds")]
    pub time_unit: String,
    /// Channels: `{ column = "Fz", quantity = "normal_force", unit = "N", sign = -1, offset = 0.0 }`.
    pub channels: Vec<Channel>,
    /// The steady part, [start, end] in the file's time unit, if the experiment marked one.
    #[serde(default)]
    pub steady: Option<[f64; 2]>,
    /// The part of the file that is this cut, [start, end] in the file's time unit, where one
    /// file holds several cuts (a sequence of scratches recorded in one go): only its rows
    /// are this cut's series, each cut of the file naming its own span.
    #[serde(default)]
    pub span: Option<[f64; 2]>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Channel {
    pub column: String,
    /// cutting_force, normal_force or passive_force.
    pub quantity: String,
    pub unit: String,
    #[serde(default = "one")]
    pub sign: f64,
    /// Subtracted (in the column's unit) before the sign is applied.
    #[serde(default)]
    pub offset: f64,
    /// Where the column is the amplifier's output voltage (`unit = "V"` or `"mV"`): the
    /// amplifier's scale, newtons per volt of output (its range setting).
    #[serde(default)]
    pub newtons_per_volt: Option<f64>,
}

fn seconds() -> String {
    "s".into()
}

/// A value with its standard uncertainty, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    pub value: f64,
    pub sigma: Option<f64>,
}

/// A force time series: time (s) and the channels (N) by quantity.
pub type ForceSeries = (Vec<f64>, BTreeMap<String, Vec<f64>>);

/// One cut, read and converted to SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Cut {
    pub id: String,
    /// Numeric conditions (SI); a condition the set says is unknown is absent here and named
    /// in `unknown`.
    pub conditions: BTreeMap<String, f64>,
    pub labels: BTreeMap<String, String>,
    pub unknown: Vec<String>,
    pub observables: BTreeMap<String, Measured>,
    /// Time (s) and channels (N) by quantity.
    pub series: Option<ForceSeries>,
}

/// A whole set, read and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingSet {
    pub manifest: Manifest,
    pub cuts: Vec<Cut>,
    pub path: PathBuf,
    /// The observables reduced from the cuts' series where the set gave no value of its own
    /// (`recording::reduce`), in the cuts' order.
    pub derived: Vec<Derived>,
    /// What could not be reduced from a series, and why.
    pub notes: Vec<String>,
}

/// An observable of a cut reduced from its recorded series.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Derived {
    pub cut: String,
    pub observable: String,
    pub reduced: super::reduce::SeriesReduced,
    /// Whether its standard error is stated with it (no replicate cut in the set), or left to
    /// the replicates' scatter.
    pub stated: bool,
}

/// SI factor of a unit, with its dimension, for the units a recording uses.
pub fn unit_factor(unit: &str) -> Option<(f64, &'static str)> {
    Some(match unit.trim() {
        "N" => (1.0, "force"),
        "mN" => (1e-3, "force"),
        "uN" | "µN" | "μN" => (1e-6, "force"),
        "kN" => (1e3, "force"),
        "m" => (1.0, "length"),
        "mm" => (1e-3, "length"),
        "um" | "µm" | "μm" => (1e-6, "length"),
        "nm" => (1e-9, "length"),
        "s" => (1.0, "time"),
        "ms" => (1e-3, "time"),
        "us" | "µs" | "μs" => (1e-6, "time"),
        "Pa" => (1.0, "stress"),
        "kPa" => (1e3, "stress"),
        "MPa" | "N/mm2" | "uN/um2" => (1e6, "stress"),
        "GPa" => (1e9, "stress"),
        "m/s" => (1.0, "speed"),
        "m/min" => (1.0 / 60.0, "speed"),
        "mm/s" => (1e-3, "speed"),
        "1" | "-" => (1.0, "ratio"),
        "K" => (1.0, "temperature"),
        _ => return None,
    })
}

const UNITS: &str = "N, mN, uN, kN; m, mm, um, nm; s, ms, us; Pa, kPa, MPa, GPa; m/s, m/min, mm/s; 1 or - (ratios); K";

/// The dimension an observable or condition of that name must have.
pub fn dimension_of(name: &str) -> Option<&'static str> {
    let n = name;
    let has = |w: &str| n.contains(w);
    if has("specific_cutting_force") || has("pressure") || has("stress") {
        Some("stress")
    } else if n.ends_with("force") {
        Some("force")
    } else if has("ratio") || has("index") {
        Some("ratio")
    } else if has("depth")
        || has("spacing")
        || has("thickness")
        || has("radius")
        || has("length")
        || has("width")
    {
        Some("length")
    } else if has("speed") {
        Some("speed")
    } else {
        None
    }
}

/// The physical range of a condition swarf sets in a run: whether it must be positive (a
/// depth or width of cut, a cutting speed) rather than only not negative (an edge radius, a
/// cut length before the cut), and what it is. Other conditions are the set's own and are
/// not checked.
fn condition_floor(name: &str) -> Option<(bool, &'static str)> {
    match name {
        "depth_of_cut" | "uncut_chip_thickness" => Some((true, "a depth of cut")),
        "width_of_cut" => Some((true, "a width of cut")),
        "cutting_speed" => Some((true, "a cutting speed")),
        "edge_radius" => Some((false, "an edge radius")),
        "cut_length_before" | "cumulative_cut_length" => {
            Some((false, "a cut length before the cut"))
        }
        _ => None,
    }
}

/// A condition's value (SI) inside its physical range ([`condition_floor`]); the message
/// names where it was read and shows the value as written (`shown`, with its unit).
fn in_range(at: &str, name: &str, v: f64, shown: &str) -> Result<(), String> {
    match condition_floor(name) {
        Some((strict, what)) if (strict && v <= 0.0) || v < 0.0 => Err(format!(
            "{at}: {name} = {shown}: must be {} 0 ({what} is {})",
            if strict { ">" } else { "≥" },
            if strict { "positive" } else { "not negative" }
        )),
        _ => Ok(()),
    }
}

/// A condition value with its unit ("10 m/s", "2 um", "unknown", a bare number for ratios) in
/// SI, or `Ok(None)` for unknown, or text kept as a label.
fn condition_value(at: &str, name: &str, c: &Condition) -> Result<CondValue, String> {
    match c {
        Condition::Number(v) => {
            if dimension_of(name).is_some_and(|d| d != "ratio") {
                return Err(format!(
                    "{at}: `{name} = {v}` needs a unit, e.g. \"{v} um\" (units: {UNITS})"
                ));
            }
            let v = finite(at, name, *v)?;
            in_range(at, name, v, &v.to_string())?;
            Ok(CondValue::Number(v))
        }
        Condition::Text(t) if t.trim().eq_ignore_ascii_case("unknown") => Ok(CondValue::Unknown),
        Condition::Text(t) => {
            let mut parts = t.split_whitespace();
            let (num, unit) = (parts.next(), parts.collect::<Vec<_>>().join(" "));
            match (num.and_then(|n| n.parse::<f64>().ok()), unit_factor(&unit)) {
                (Some(v), Some((f, dim))) => {
                    if let Some(want) = dimension_of(name) {
                        if want != dim {
                            return Err(format!(
                                "{at}: `{name} = \"{t}\"`: {name} is a {want}, {unit} is a {dim} unit"
                            ));
                        }
                    }
                    let si = finite(at, name, v * f)?;
                    in_range(at, name, si, t.trim())?;
                    Ok(CondValue::Number(si))
                }
                (Some(_), None) => Err(format!(
                    "{at}: `{name} = \"{t}\"`: unknown unit `{unit}` (units: {UNITS})"
                )),
                _ if dimension_of(name).is_some() => Err(format!(
                    "{at}: `{name} = \"{t}\"` is not a number with a unit nor \"unknown\""
                )),
                _ => Ok(CondValue::Label(t.clone())),
            }
        }
    }
}

enum CondValue {
    Number(f64),
    Unknown,
    Label(String),
}

fn finite(at: &str, name: &str, v: f64) -> Result<f64, String> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{at}: `{name}` = {v} is not a finite number"))
    }
}

/// Split a data line into cells: commas, or whitespace when the file has no comma.
/// How a table's cells are separated, from its header line: tabs, semicolons (a spreadsheet's
/// export where the decimal separator is a comma), commas, or runs of spaces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Delimiter {
    Tab,
    Semicolon,
    Comma,
    Whitespace,
}

impl Delimiter {
    fn of(head: &str) -> Delimiter {
        if head.contains('\t') {
            Delimiter::Tab
        } else if head.contains(';') {
            Delimiter::Semicolon
        } else if head.contains(',') {
            Delimiter::Comma
        } else {
            Delimiter::Whitespace
        }
    }
}

fn cells(line: &str, d: Delimiter) -> Vec<String> {
    let clean = |c: &str| c.trim().trim_matches('"').trim().to_string();
    match d {
        Delimiter::Tab => line.split('\t').map(clean).collect(),
        Delimiter::Semicolon => line.split(';').map(clean).collect(),
        Delimiter::Comma => line.split(',').map(clean).collect(),
        Delimiter::Whitespace => line.split_whitespace().map(clean).collect(),
    }
}

/// A cell as a number: with any delimiter but the comma, a decimal comma is read as a point
/// ("0,25" in a semicolon- or tab-separated export).
fn parse_number(cell: &str, d: Delimiter) -> Option<f64> {
    cell.parse::<f64>().ok().or_else(|| {
        (d != Delimiter::Comma && cell.contains(','))
            .then(|| cell.replacen(',', ".", 1).parse::<f64>().ok())
            .flatten()
    })
}

/// A table file: header and rows, `#` comments skipped; the line number of each row.
struct Table {
    file: String,
    header: Vec<String>,
    /// Each column's unit as the file states it: a row of units under the names (an
    /// instrument's or a spreadsheet's export), else a bracketed unit in the name ("Fx [N]").
    units: Vec<Option<String>>,
    rows: Vec<(usize, Vec<String>)>,
    delimiter: Delimiter,
}

/// A cell's unit, bare or in brackets ("N", "[N]", "(mN)"): the unit, if swarf knows it.
fn unit_cell(cell: &str) -> Option<&str> {
    let c = cell.trim();
    let bare = c
        .strip_prefix('[')
        .and_then(|c| c.strip_suffix(']'))
        .or_else(|| c.strip_prefix('(').and_then(|c| c.strip_suffix(')')))
        .unwrap_or(c)
        .trim();
    unit_scale(bare).map(|_| bare)
}

/// A unit's factor and dimension: a recording's units, and the amplifier's volts.
fn unit_scale(unit: &str) -> Option<(f64, &'static str)> {
    match unit.trim() {
        "V" => Some((1.0, "voltage")),
        "mV" => Some((1e-3, "voltage")),
        u => unit_factor(u),
    }
}

/// A line of units under the column names: no more cells than the names (the last ones may
/// be left empty), every non-empty one a unit, and at least one that is not a number ("1" is
/// a unit of ratios, and a row of ones is data).
fn is_units_row(cells: &[String], names: usize) -> bool {
    cells.len() <= names
        && cells.iter().all(|c| c.is_empty() || unit_cell(c).is_some())
        && cells
            .iter()
            .any(|c| !c.is_empty() && c.trim().parse::<f64>().is_err())
}

/// The cells without the empty ones after the last (a line that ends with its delimiter).
fn without_trailing_empty(mut cells: Vec<String>) -> Vec<String> {
    while cells.len() > 1 && cells.last().is_some_and(|c| c.is_empty()) {
        cells.pop();
    }
    cells
}

/// Each column's stated unit: its cell in the units row, else the one in its name.
fn stated_units(names: &[String], units_row: &[String]) -> Vec<Option<String>> {
    names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let u = units_row.get(i).and_then(|u| unit_cell(u));
            u.map(str::to_string).or_else(|| unit_in_name(n))
        })
        .collect()
}

/// The unit at the end of a column's name: "Fx [N]", "Fx (mN)", "Zeit [ms]".
fn unit_in_name(name: &str) -> Option<String> {
    let n = name.trim_end();
    let open = match n.chars().last()? {
        ']' => '[',
        ')' => '(',
        _ => return None,
    };
    let at = n.rfind(open)?;
    unit_cell(&n[at..]).map(str::to_string)
}

impl Table {
    /// A table whose header is its first line that is not a comment.
    fn read(path: &Path) -> Result<Table, String> {
        Self::read_with(path, false)
    }

    /// A table of numbers only (a force series), whose header is the last line before the first
    /// row of numbers: an instrument's export with lines of settings above its column names
    /// (sampling rate, channel ranges, date) is read without editing.
    fn read_numeric(path: &Path) -> Result<Table, String> {
        Self::read_with(path, true)
    }

    fn read_with(path: &Path, preamble: bool) -> Result<Table, String> {
        let file = path.display().to_string();
        let size = std::fs::metadata(path)
            .map_err(|e| format!("{file}: cannot read: {e}"))?
            .len();
        if size > super::MAX_RECORDING_BYTES {
            return Err(format!(
                "{file}: {size} bytes is larger than a recording may be"
            ));
        }
        let text = crate::io::read_text(path)?;
        let lines: Vec<(usize, &str)> = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
            .collect();
        let numeric = |l: &str| {
            let d = Delimiter::of(l);
            let c = without_trailing_empty(cells(l, d));
            c.len() >= 2 && c.iter().all(|x| parse_number(x, d).is_some())
        };
        let at = if preamble {
            match lines.iter().position(|(_, l)| numeric(l)) {
                Some(0) => {
                    return Err(format!(
                        "{file}: the first line is numbers: a header naming the columns is needed"
                    ))
                }
                Some(k) => k - 1,
                None => return Err(format!("{file}: no row of numbers")),
            }
        } else {
            0
        };
        let (_, head) = lines
            .get(at)
            .copied()
            .ok_or_else(|| format!("{file}: no header line (only comments or empty)"))?;
        let mut delimiter = Delimiter::of(head);
        let mut header = without_trailing_empty(cells(head, delimiter));
        let mut units: Vec<Option<String>> = header.iter().map(|h| unit_in_name(h)).collect();
        let mut first = at + 1;
        // A line of units under the names: in a series (numbers below), the line found is the
        // units and the names are the one above it; in a table, the line after the names.
        if preamble && at >= 1 {
            let (_, names) = lines[at - 1];
            let d = Delimiter::of(names);
            let n = without_trailing_empty(cells(names, d));
            let u = without_trailing_empty(cells(head, d));
            if is_units_row(&u, n.len()) {
                delimiter = d;
                units = stated_units(&n, &u);
                header = n;
            }
        } else if !preamble {
            if let Some((_, next)) = lines.get(at + 1) {
                let u = without_trailing_empty(cells(next, delimiter));
                if is_units_row(&u, header.len()) {
                    units = stated_units(&header, &u);
                    first = at + 2;
                }
            }
        }
        let rows: Vec<(usize, Vec<String>)> = lines[first..]
            .iter()
            .map(|(i, l)| {
                let mut r = cells(l, delimiter);
                // A delimiter at the end of every line (some loggers write one) adds empty
                // cells past the last column: not cells of their own.
                if r.len() > header.len() && r[header.len()..].iter().all(|c| c.is_empty()) {
                    r.truncate(header.len());
                }
                (i + 1, r)
            })
            .collect();
        for (line, r) in &rows {
            if r.len() != header.len() {
                return Err(format!(
                    "{file}, line {line}: {} cells where the header has {}",
                    r.len(),
                    header.len()
                ));
            }
        }
        Ok(Table {
            file,
            header,
            units,
            rows,
            delimiter,
        })
    }

    /// Column `column`'s index, refused where the file states a unit for it (a units row or
    /// a bracketed unit in its name) that is not the manifest's `unit` (given by `unit_field`):
    /// a column in mN read as N would be a thousandfold error without a word.
    fn index_in(
        &self,
        column: &str,
        field: &str,
        unit: &str,
        unit_field: &str,
    ) -> Result<usize, String> {
        let i = self.index(column, field)?;
        if let (Some(stated), Some(said)) = (&self.units[i], unit_scale(unit)) {
            let file = unit_scale(stated).expect("a stated unit is a known one");
            if file != said {
                return Err(format!(
                    "{}: column `{column}` is in {stated} by the file, but {unit_field} = \"{unit}\": \
                     give the file's unit (or the column of the quantity meant)",
                    self.file
                ));
            }
        }
        Ok(i)
    }

    fn index(&self, column: &str, field: &str) -> Result<usize, String> {
        self.header.iter().position(|h| h == column).ok_or_else(|| {
            format!(
                "{}: no column `{column}` (named by {field}); the columns are: {}",
                self.file,
                self.header.join(", ")
            )
        })
    }

    fn number(&self, line: usize, cell: &str, column: &str) -> Result<f64, String> {
        match parse_number(cell, self.delimiter) {
            Some(v) if v.is_finite() => Ok(v),
            _ => Err(format!(
                "{}, line {line}, column `{column}`: `{cell}` is not a finite number",
                self.file
            )),
        }
    }
}

fn unit_of(at: &str, unit: &str, want: Option<&str>, what: &str) -> Result<f64, String> {
    let (f, dim) =
        unit_factor(unit).ok_or_else(|| format!("{at}: unknown unit `{unit}` (units: {UNITS})"))?;
    if let Some(w) = want {
        if w != dim {
            return Err(format!("{at}: {what} is a {w}, `{unit}` is a {dim} unit"));
        }
    }
    Ok(f)
}

/// A channel's factor to newtons: its force unit's, or for an amplifier's output voltage
/// (V, mV) the volts' times `newtons_per_volt`, which must then be given, positive and finite
/// (and not given for a force unit).
fn channel_factor(at: &str, c: &Channel) -> Result<f64, String> {
    let volts = unit_scale(&c.unit)
        .filter(|(_, dim)| *dim == "voltage")
        .map(|(f, _)| f);
    match (volts, c.newtons_per_volt) {
        (Some(v), Some(k)) if k.is_finite() && k > 0.0 => Ok(v * k),
        (Some(_), Some(k)) => Err(format!(
            "{at}.newtons_per_volt = {k}: must be a positive number of newtons per volt (the \
             amplifier's scale)"
        )),
        (Some(_), None) => Err(format!(
            "{at}: unit `{}` is the amplifier's output: give newtons_per_volt (the amplifier's \
             scale, N/V) to turn it into a force",
            c.unit
        )),
        (None, Some(_)) => Err(format!(
            "{at}.newtons_per_volt: only for a column in V or mV; `{}` is already a unit of its \
             own",
            c.unit
        )),
        (None, None) => unit_of(at, &c.unit, Some("force"), &c.quantity),
    }
}

impl RecordingSet {
    /// Read a manifest and everything it names; every mistake names the file, line and field.
    pub fn read(path: &Path) -> Result<RecordingSet, String> {
        let file = path.display().to_string();
        let text = crate::io::read_text(path)?;
        let manifest: Manifest = toml::from_str(&text).map_err(|e| format!("{file}: {e}"))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::from_manifest(manifest, dir, path)
    }

    fn from_manifest(manifest: Manifest, dir: &Path, path: &Path) -> Result<RecordingSet, String> {
        let file = path.display().to_string();
        manifest.chain.check(&format!("{file}: chain"))?;
        if let Some(e) = &manifest.engagement {
            e.check(&format!("{file}: engagement"))?;
        }
        let mut shared = (BTreeMap::new(), BTreeMap::new(), Vec::new());
        for (k, c) in &manifest.conditions {
            match condition_value(&format!("{file}: conditions"), k, c)? {
                CondValue::Number(v) => {
                    shared.0.insert(k.clone(), v);
                }
                CondValue::Label(t) => {
                    shared.1.insert(k.clone(), t);
                }
                CondValue::Unknown => shared.2.push(k.clone()),
            }
        }
        let new_cut = |id: &str| Cut {
            id: id.to_string(),
            conditions: shared.0.clone(),
            labels: shared.1.clone(),
            unknown: shared.2.clone(),
            observables: BTreeMap::new(),
            series: None,
        };
        let mut cuts: Vec<Cut> = Vec::new();
        // Each cut's marked steady part (s), by cut id.
        let mut steady: BTreeMap<String, [f64; 2]> = BTreeMap::new();
        if let Some(r) = &manifest.reduced {
            let t = Table::read(&dir.join(&r.file))?;
            let ic = t.index(&r.cut_column, "reduced.cut_column")?;
            let mut obs = Vec::new();
            for (k, o) in r.observables.iter().enumerate() {
                let at = format!("{file}: reduced.observables[{k}] ({})", o.name);
                let f = unit_of(&at, &o.unit, dimension_of(&o.name), &o.name)?;
                if o.sign != 1.0 && o.sign != -1.0 {
                    return Err(format!("{at}: sign = {}: allowed +1 or -1", o.sign));
                }
                let iu = match &o.uncertainty_column {
                    Some(c) => Some(t.index(c, &format!("{at}.uncertainty_column"))?),
                    None => None,
                };
                if let Some(u) = o.uncertainty {
                    if !(u.is_finite() && u > 0.0) {
                        return Err(format!("{at}: uncertainty = {u}: must be > 0 ({})", o.unit));
                    }
                }
                let i = t.index_in(
                    &o.column,
                    &format!("{at}.column"),
                    &o.unit,
                    &format!("{at}.unit"),
                )?;
                obs.push((o, i, f, iu));
            }
            let mut conds = Vec::new();
            for (k, c) in r.conditions.iter().enumerate() {
                let at = format!("{file}: reduced.conditions[{k}] ({})", c.name);
                let f = match &c.unit {
                    Some(u) => Some(unit_of(&at, u, dimension_of(&c.name), &c.name)?),
                    None => None,
                };
                let i = match &c.unit {
                    Some(u) => {
                        t.index_in(&c.column, &format!("{at}.column"), u, &format!("{at}.unit"))?
                    }
                    None => t.index(&c.column, &format!("{at}.column"))?,
                };
                conds.push((c, i, f));
            }
            for (line, row) in &t.rows {
                let id = row[ic].clone();
                if cuts.iter().any(|c| c.id == id) {
                    return Err(format!("{}, line {line}: cut `{id}` appears twice", t.file));
                }
                let mut cut = new_cut(&id);
                for (c, i, f) in &conds {
                    match f {
                        Some(f) => {
                            let v = t.number(*line, &row[*i], &c.column)? * f;
                            in_range(
                                &format!("{}, line {line}, column `{}`", t.file, c.column),
                                &c.name,
                                v,
                                &format!(
                                    "{} {}",
                                    row[*i].trim(),
                                    c.unit.as_deref().unwrap_or_default()
                                ),
                            )?;
                            cut.unknown.retain(|u| u != &c.name);
                            cut.conditions.insert(c.name.clone(), v);
                        }
                        None => {
                            cut.labels.insert(c.name.clone(), row[*i].clone());
                        }
                    }
                }
                for (o, i, f, iu) in &obs {
                    let v = t.number(*line, &row[*i], &o.column)? * f * o.sign;
                    let sigma = match iu {
                        Some(iu) => Some(t.number(*line, &row[*iu], &t.header[*iu])?.abs() * f),
                        None => o.uncertainty.map(|u| u * f),
                    };
                    cut.observables
                        .insert(o.name.clone(), Measured { value: v, sigma });
                }
                cuts.push(cut);
            }
        }
        for (k, e) in manifest.cuts.iter().enumerate() {
            let at = format!("{file}: cuts[{k}] ({})", e.id);
            let pos = match cuts.iter().position(|c| c.id == e.id) {
                Some(p) => p,
                None => {
                    cuts.push(new_cut(&e.id));
                    cuts.len() - 1
                }
            };
            for (name, c) in &e.conditions {
                match condition_value(&format!("{at}.conditions"), name, c)? {
                    CondValue::Number(v) => {
                        cuts[pos].unknown.retain(|u| u != name);
                        cuts[pos].conditions.insert(name.clone(), v);
                    }
                    CondValue::Label(t) => {
                        cuts[pos].labels.insert(name.clone(), t);
                    }
                    CondValue::Unknown => {
                        cuts[pos].conditions.remove(name);
                        if !cuts[pos].unknown.contains(name) {
                            cuts[pos].unknown.push(name.clone());
                        }
                    }
                }
            }
            if let Some(s) = &e.series {
                let (series, window) = read_series(&at, dir, s, manifest.chain.sampling_rate)?;
                cuts[pos].series = Some(series);
                if let Some(w) = window {
                    steady.insert(e.id.clone(), w);
                }
            }
        }
        if cuts.is_empty() {
            return Err(format!(
                "{file}: the set has no cut (give a [reduced] table or [[cuts]])"
            ));
        }
        let (derived, notes) = derive_from_series(&manifest.chain, &mut cuts, &steady);
        Ok(RecordingSet {
            manifest,
            cuts,
            path: path.to_path_buf(),
            derived,
            notes,
        })
    }

    /// What was reduced from the cuts' series and what could not be, in sentences for a
    /// report's notes.
    pub fn series_notes(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !self.derived.is_empty() {
            let stated = self.derived.iter().filter(|d| d.stated).count();
            out.push(format!(
                "{} value(s) reduced from the cuts' recorded series ({}; tare and drift from the \
                 quiet parts before and after, docs/recordings.md): {} with the series' own \
                 standard error, {} left to the replicates' scatter",
                self.derived.len(),
                self.derived
                    .iter()
                    .map(|d| format!("{} {}", d.cut, d.observable))
                    .collect::<Vec<_>>()
                    .join(", "),
                stated,
                self.derived.len() - stated
            ));
        }
        out.extend(self.notes.iter().cloned());
        out
    }

    /// The set as a person reads it: conditions and observables with units.
    pub fn describe(&self) -> String {
        use std::fmt::Write;
        let m = &self.manifest;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "recording set `{}`: {} cuts ({})",
            m.name,
            self.cuts.len(),
            self.path.display()
        );
        if !m.description.is_empty() {
            let _ = writeln!(out, "  {}", m.description);
        }
        for (k, v) in &m.provenance {
            let _ = writeln!(out, "  {k}: {v}");
        }
        let c = &m.chain;
        let _ = writeln!(out, "  chain: sampling {} Hz", c.sampling_rate);
        if let Some(d) = &c.dynamometer {
            let _ = writeln!(
                out,
                "    dynamometer: eigenfrequency {} Hz, damping ratio {}",
                d.eigenfrequency, d.damping
            );
        }
        if let Some(a) = &c.amplifier {
            let _ = writeln!(
                out,
                "    amplifier: Butterworth order {}, cut-off {} Hz",
                a.order, a.cutoff
            );
        }
        let _ = writeln!(out, "    reduction: {}", c.reduction);
        for cut in &self.cuts {
            let mut line = format!("  cut {}:", cut.id);
            for (k, v) in &cut.conditions {
                line += &format!(" {k} = {}", with_unit(k, *v));
            }
            for (k, v) in &cut.labels {
                line += &format!(" {k} = {v}");
            }
            for k in &cut.unknown {
                line += &format!(" {k} = unknown");
            }
            for (k, o) in &cut.observables {
                line += &format!(" | {k} = {}", with_unit(k, o.value));
                if let Some(s) = o.sigma {
                    line += &format!(" ± {}", with_unit(k, s));
                }
                if let Some(d) = self
                    .derived
                    .iter()
                    .find(|d| d.cut == cut.id && &d.observable == k)
                {
                    let r = &d.reduced;
                    line += &format!(
                        " (from the series: {} to {}, baseline {}{}{})",
                        crate::units::time(r.window.0),
                        crate::units::time(r.window.1),
                        match r.baseline {
                            super::reduce::BaselineKind::BeforeAndAfter => "before and after",
                            super::reduce::BaselineKind::Before => "before",
                            super::reduce::BaselineKind::None => "none (taken as tared)",
                        },
                        if r.drift != 0.0 {
                            format!(", drift {}/s", with_unit(k, r.drift))
                        } else {
                            String::new()
                        },
                        if d.stated {
                            ""
                        } else {
                            ", error left to the replicates"
                        }
                    );
                }
            }
            if let Some((t, ch)) = &cut.series {
                line += &format!(
                    " | series: {} samples over {}, channels {}",
                    t.len(),
                    crate::units::time(t.last().unwrap_or(&0.0) - t.first().unwrap_or(&0.0)),
                    ch.keys().cloned().collect::<Vec<_>>().join(", ")
                );
            }
            let _ = writeln!(out, "{line}");
        }
        for n in &self.notes {
            let _ = writeln!(out, "  note: {n}");
        }
        out
    }
}

/// A value printed in the unit a person expects for its dimension.
pub fn with_unit(name: &str, v: f64) -> String {
    match dimension_of(name) {
        Some("force") => crate::units::force(v),
        Some("length") => crate::units::length(v),
        Some("stress") => format!("{:.1} MPa", v / 1e6),
        Some("speed") => format!("{} m/s", v),
        _ => format!("{v}"),
    }
}

/// The reduced observable a series channel gives under `reduction`: `peak_<quantity>` or
/// `mean_<quantity>`; the passive force is not compared (the runs do not give it).
fn derived_name(reduction: &super::chain::Reduction, quantity: &str) -> Option<String> {
    if !["cutting_force", "normal_force"].contains(&quantity) {
        return None;
    }
    Some(match reduction {
        super::chain::Reduction::Peak => format!("peak_{quantity}"),
        _ => format!("mean_{quantity}"),
    })
}

/// Each cut's series reduced (`recording::reduce`) to the observable the chain's reduction
/// names, where the set gives no value of that observable for the cut. A cut with a replicate
/// (another cut of the same conditions and labels) states no uncertainty with it: the
/// replicates' scatter, which holds the cut-to-cut variation, is its noise.
fn derive_from_series(
    chain: &MeasurementChain,
    cuts: &mut [Cut],
    steady: &BTreeMap<String, [f64; 2]>,
) -> (Vec<Derived>, Vec<String>) {
    let same = |a: &Cut, b: &Cut| {
        a.labels == b.labels
            && a.conditions.len() == b.conditions.len()
            && a.conditions
                .iter()
                .zip(&b.conditions)
                .all(|((ka, va), (kb, vb))| ka == kb && va.to_bits() == vb.to_bits())
    };
    let replicated: Vec<bool> = (0..cuts.len())
        .map(|i| (0..cuts.len()).any(|j| j != i && same(&cuts[i], &cuts[j])))
        .collect();
    let (mut derived, mut notes) = (Vec::new(), Vec::new());
    for (cut, replicated) in cuts.iter_mut().zip(replicated) {
        let Some((t, channels)) = &cut.series else {
            continue;
        };
        for (quantity, y) in channels {
            let Some(name) = derived_name(&chain.reduction, quantity) else {
                continue;
            };
            if cut.observables.contains_key(&name) {
                continue;
            }
            match super::reduce::reduce_series(t, y, chain, steady.get(&cut.id).copied()) {
                Ok(r) => {
                    cut.observables.insert(
                        name.clone(),
                        Measured {
                            value: r.value,
                            sigma: (!replicated).then_some(r.sigma),
                        },
                    );
                    derived.push(Derived {
                        cut: cut.id.clone(),
                        observable: name,
                        reduced: r,
                        stated: !replicated,
                    });
                }
                Err(e) => notes.push(format!(
                    "cut `{}`, {quantity}: not reduced to {name}: {e}",
                    cut.id
                )),
            }
        }
    }
    (derived, notes)
}

/// A series file read to SI, with the cut's marked steady part (s) if it has one.
/// `fs` (Hz): the chain's sampling rate, which times the rows of a file without a time column.
fn read_series(
    at: &str,
    dir: &Path,
    s: &Series,
    fs: f64,
) -> Result<(ForceSeries, Option<[f64; 2]>), String> {
    let t = Table::read_numeric(&dir.join(&s.file))?;
    let ft = unit_of(
        &format!("{at}.series.time_unit"),
        &s.time_unit,
        Some("time"),
        "time",
    )?;
    let it = match &s.time_column {
        Some(c) => Some((
            t.index_in(
                c,
                &format!("{at}.series.time_column"),
                &s.time_unit,
                &format!("{at}.series.time_unit"),
            )?,
            c.as_str(),
        )),
        None => None,
    };
    let mut chans = Vec::new();
    for (k, c) in s.channels.iter().enumerate() {
        let cat = format!("{at}.series.channels[{k}]");
        if !["cutting_force", "normal_force", "passive_force"].contains(&c.quantity.as_str()) {
            return Err(format!(
                "{cat}: quantity `{}`: allowed cutting_force, normal_force, passive_force",
                c.quantity
            ));
        }
        if c.sign != 1.0 && c.sign != -1.0 {
            return Err(format!("{cat}: sign = {}: allowed +1 or -1", c.sign));
        }
        let f = channel_factor(&cat, c)?;
        let i = t.index_in(
            &c.column,
            &format!("{cat}.column"),
            &c.unit,
            &format!("{cat}.unit"),
        )?;
        chans.push((c, i, f));
    }
    let mut time = Vec::with_capacity(t.rows.len());
    let mut out: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for (k, (line, row)) in t.rows.iter().enumerate() {
        let tv = match it {
            Some((it, column)) => t.number(*line, &row[it], column)? * ft,
            None => k as f64 / fs,
        };
        if let Some(&last) = time.last() {
            if tv <= last {
                return Err(format!(
                    "{}, line {line}: time {} s does not follow {} s (times must increase)",
                    t.file, tv, last
                ));
            }
        }
        time.push(tv);
        for (c, i, f) in &chans {
            let v = (t.number(*line, &row[*i], &c.column)? - c.offset) * c.sign * f;
            out.entry(c.quantity.clone()).or_default().push(v);
        }
    }
    let interval = |field: &str, [a, b]: [f64; 2]| {
        if a.is_finite() && b.is_finite() && b > a {
            Ok([a * ft, b * ft])
        } else {
            Err(format!(
                "{at}.series.{field} = [{a}, {b}] {}: the end must follow the start",
                s.time_unit
            ))
        }
    };
    let span = s.span.map(|w| interval("span", w)).transpose()?;
    if let (Some([a, b]), Some((&first, &last))) = (span, time.first().zip(time.last())) {
        let keep: Vec<bool> = time.iter().map(|t| (a..=b).contains(t)).collect();
        if keep.iter().filter(|k| **k).count() < 2 {
            return Err(format!(
                "{at}.series.span = [{}, {}] {u}: fewer than two samples of {} in it (its times \
                 run from {} to {} {u})",
                crate::units::as_typed(a / ft),
                crate::units::as_typed(b / ft),
                t.file,
                crate::units::as_typed(first / ft),
                crate::units::as_typed(last / ft),
                u = s.time_unit
            ));
        }
        let crop = |v: &mut Vec<f64>| {
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap_or(&false));
        };
        crop(&mut time);
        out.values_mut().for_each(crop);
    }
    if time.len() < 2 {
        return Err(format!(
            "{}: a time series needs at least two samples",
            t.file
        ));
    }
    let window = s.steady.map(|w| interval("steady", w)).transpose()?;
    if let (Some([a, b]), Some([sa, sb])) = (span, window) {
        if sa < a || sb > b {
            return Err(format!(
                "{at}.series.steady = [{}, {}] {u}: outside the cut's span [{}, {}] {u}",
                crate::units::as_typed(sa / ft),
                crate::units::as_typed(sb / ft),
                crate::units::as_typed(a / ft),
                crate::units::as_typed(b / ft),
                u = s.time_unit
            ));
        }
    }
    Ok(((time, out), window))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    /// An instrument's export as Windows writes it: settings above the column names with `±`
    /// and `µ` in Windows-1252, tabs, decimal commas, CRLF; and the same as UTF-8 with a
    /// byte-order mark and as UTF-16: all read to the same header and numbers.
    #[test]
    fn a_windows_instrument_export_reads_in_any_of_its_encodings() {
        let dir = crate::io::scratch_dir::ScratchDir::new("set-encodings");
        let text =
            "DynoWare\r\nRange\t±500 N\r\nZeit [ms]\tFx [µN]\r\n0,02\t1,5\r\n0,04\t-2,25\r\n";
        let cp1252 = encoding_rs::WINDOWS_1252.encode(text).0.into_owned();
        let mut utf8_bom = vec![0xEF, 0xBB, 0xBF];
        utf8_bom.extend_from_slice(text.as_bytes());
        let mut utf16 = vec![0xFF, 0xFE];
        utf16.extend(text.encode_utf16().flat_map(|u| u.to_le_bytes()));
        for (name, bytes) in [("cp1252", cp1252), ("bom", utf8_bom), ("utf16", utf16)] {
            let p = dir.join(name);
            std::fs::write(&p, bytes).unwrap();
            let t = Table::read_numeric(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(t.header, ["Zeit [ms]", "Fx [µN]"], "{name}");
            let second = t.number(t.rows[1].0, &t.rows[1].1[1], "Fx [µN]").unwrap();
            assert_eq!((t.rows.len(), second), (2, -2.25), "{name}");
        }
        // A binary file is refused as one, naming the file.
        let p = dir.join("binary.txt");
        std::fs::write(&p, b"Zeit\x00\x01").unwrap();
        let e = Table::read_numeric(&p).err().unwrap();
        assert!(
            e.contains("binary.txt") && e.contains("not a text file"),
            "{e}"
        );
    }

    /// 4 000 samples at 20 kHz of a cut engaged from 50 to 150 ms: (t s, F_c N, F_n N), the
    /// normal force in the tool's convention, with deterministic "noise" (incommensurate tones).
    fn logger_samples() -> Vec<(f64, f64, f64)> {
        (0..4000)
            .map(|i| {
                let t = i as f64 / 20_000.0;
                let on = ((t - 0.05) / 1e-3).clamp(0.0, 1.0) * ((0.15 - t) / 1e-3).clamp(0.0, 1.0);
                let n = 0.01 * ((1.7 * i as f64).sin() + (0.37 * i as f64).cos());
                (t, 0.8 * on + 0.02 + n, 0.3 * on + 0.01 + n)
            })
            .collect()
    }

    /// A manifest's head for [`logger_samples`]: its chain (20 kHz, steady mean) and speed.
    fn logger_head(name: &str) -> String {
        format!(
            "name = \"{name}\"\n[chain]\nsampling_rate = 20000.0\nreduction = {{ kind = \
             \"steady-mean\", after = 0.005 }}\n[conditions]\ncutting_speed = \"3 m/s\"\n"
        )
    }

    /// A data logger's export of its channels alone (no time column): the rows are timed by
    /// the chain's sampling rate, and the steady mean comes out as with a time column.
    #[test]
    fn a_series_without_a_time_column_is_timed_by_the_sampling_rate() {
        let dir = crate::io::scratch_dir::ScratchDir::new("set-no-time");
        let (mut with_time, mut without) = (
            String::from("t_s;Fx;Fz\n"),
            String::from("Logger v2\nFx;Fz\n"),
        );
        for (t, fx, fz) in logger_samples() {
            let fz = -fz;
            with_time += &format!("{t};{fx};{fz}\n").replace('.', ",");
            without += &format!("{fx};{fz}\n").replace('.', ",");
        }
        write(&dir, "with.csv", &with_time);
        write(&dir, "without.csv", &without);
        let chans = r#"channels = [{ column = "Fx", quantity = "cutting_force", unit = "N" },
            { column = "Fz", quantity = "normal_force", unit = "N", sign = -1 }]"#;
        let manifest = format!(
            r#"{}[[cuts]]
id = "with"
conditions = {{ depth_of_cut = "2 um" }}
series = {{ file = "with.csv", time_column = "t_s", time_unit = "s", {chans} }}
[[cuts]]
id = "without"
conditions = {{ depth_of_cut = "3 um" }}
series = {{ file = "without.csv", {chans} }}
"#,
            logger_head("logger")
        );
        let s = RecordingSet::read(&write(&dir, "set.toml", &manifest)).unwrap();
        let value = |id: &str, name: &str| {
            let c = s.cuts.iter().find(|c| c.id == id).unwrap();
            c.observables.get(name).unwrap().value
        };
        for name in ["mean_cutting_force", "mean_normal_force"] {
            let (a, b) = (value("with", name), value("without", name));
            assert_eq!(a, b, "{name}: the same samples, the same times");
        }
        assert!((value("without", "mean_cutting_force") - 0.8).abs() < 4e-3);
        let series = &s.cuts.iter().find(|c| c.id == "without").unwrap().series;
        let (time, _) = series.as_ref().unwrap();
        assert_eq!((time[0], time[3999]), (0.0, 3999.0 / 20_000.0));
    }

    /// A row of units under the column names (a DynoWare or LabVIEW export, a spreadsheet's
    /// second header line): the names are the line above it and the units are checked against
    /// the manifest's, so a column in mN declared as N is refused naming both instead of read a
    /// thousandfold off; a unit in brackets in the name ("Fz [mN]") is checked the same way, and
    /// a reduced table's units row is skipped as data. A delimiter at the end of each line adds
    /// no column.
    #[test]
    fn a_units_row_under_the_names_is_read_and_checked_against_the_manifest() {
        let dir = crate::io::scratch_dir::ScratchDir::new("set-units-row");
        // Every line ends with its delimiter, as some loggers write them.
        let mut file =
            String::from("DynoWare 3.2\r\nRate;20000 Hz\r\nTime;Fx;Fz;\r\n[s];N;mN;\r\n");
        for (t, fx, fz) in logger_samples() {
            file += &format!("{t};{fx};{};\r\n", -fz * 1e3).replace('.', ",");
        }
        write(&dir, "dyno.txt", &file);
        let manifest = |fz_unit: &str| {
            format!(
                r#"{}[[cuts]]
id = "1"
conditions = {{ depth_of_cut = "2 um" }}
series = {{ file = "dyno.txt", time_column = "Time", time_unit = "s", channels = [
  {{ column = "Fx", quantity = "cutting_force", unit = "N" }},
  {{ column = "Fz", quantity = "normal_force", unit = "{fz_unit}", sign = -1 }}] }}
"#,
                logger_head("dyno")
            )
        };
        let s = RecordingSet::read(&write(&dir, "ok.toml", &manifest("mN"))).unwrap();
        let fn_ = s.cuts[0].observables["mean_normal_force"].value;
        assert!((fn_ - 0.3).abs() < 4e-3, "normal force {fn_} N");
        let e = RecordingSet::read(&write(&dir, "bad.toml", &manifest("N"))).unwrap_err();
        for part in [
            "dyno.txt",
            "column `Fz` is in mN",
            "channels[1].unit = \"N\"",
        ] {
            assert!(e.to_string().contains(part), "`{part}` missing from: {e}");
        }
        // A bracketed unit in a reduced table's name, and a units row under its names.
        write(
            &dir,
            "t.csv",
            "cut,doc,Fc [mN]\n,um,\n1,2.0,1.5\n2,3.0,2.0\n",
        );
        let table = |unit: &str| {
            format!(
                "{}[reduced]\nfile = \"t.csv\"\ncut_column = \"cut\"\n\
                 conditions = [{{ name = \"depth_of_cut\", column = \"doc\", unit = \"um\" }}]\n\
                 observables = [{{ name = \"mean_cutting_force\", column = \"Fc [mN]\", \
                 unit = \"{unit}\", uncertainty = 0.1 }}]\n",
                logger_head("t")
            )
        };
        let s = RecordingSet::read(&write(&dir, "t.toml", &table("mN"))).unwrap();
        assert_eq!(s.cuts.len(), 2, "the units row is not a cut");
        assert_eq!(s.cuts[1].observables["mean_cutting_force"].value, 2.0e-3);
        assert_eq!(s.cuts[1].conditions["depth_of_cut"], 3.0e-6);
        let e = RecordingSet::read(&write(&dir, "t2.toml", &table("N"))).unwrap_err();
        assert!(e.to_string().contains("column `Fc [mN]` is in mN"), "{e}");
        // A second line of ones is data, not units.
        write(&dir, "ones.csv", "cut,doc,n\n1,1,1\n2,1,1\n");
        let t = Table::read(&dir.join("ones.csv")).unwrap();
        assert_eq!((t.rows.len(), t.units[1].clone()), (2, None));
    }

    /// One file holding two scratches: each cut names its span of it and reads its own steady
    /// force; a span outside the file, or a steady part outside the span, is refused naming the
    /// field, the values and the file's times.
    #[test]
    fn two_cuts_in_one_file_are_told_apart_by_their_spans() {
        let dir = crate::io::scratch_dir::ScratchDir::new("set-spans");
        let mut text = String::from("t_ms,Fx,Fz\n");
        for i in 0..10_000 {
            let t = i as f64 * 0.02; // ms, 50 kHz
            let pass =
                |a: f64, b: f64| ((t - a) / 0.5).clamp(0.0, 1.0) * ((b - t) / 0.5).clamp(0.0, 1.0);
            let f = 1.0 * pass(30.0, 70.0) + 2.0 * pass(130.0, 170.0);
            let n = 0.01 * ((1.7 * i as f64).sin() + (0.37 * i as f64).cos());
            text += &format!("{t},{},{}\n", f + 0.03 + n, -(0.4 * f + n));
        }
        write(&dir, "both.csv", &text);
        let series = |span: &str, extra: &str| {
            format!(
                r#"series = {{ file = "both.csv", time_column = "t_ms", time_unit = "ms", span = {span},{extra} channels = [{{ column = "Fx", quantity = "cutting_force", unit = "N" }}, {{ column = "Fz", quantity = "normal_force", unit = "N", sign = -1 }}] }}"#
            )
        };
        let manifest = |first: &str, second: &str| {
            format!(
                r#"name = "one file"
[chain]
sampling_rate = 50000.0
reduction = {{ kind = "steady-mean", after = 0.002 }}
[conditions]
cutting_speed = "3 m/s"
[[cuts]]
id = "first"
conditions = {{ depth_of_cut = "2 um" }}
{first}
[[cuts]]
id = "second"
conditions = {{ depth_of_cut = "4 um" }}
{second}
"#
            )
        };
        let m = manifest(&series("[0.0, 100.0]", ""), &series("[100.0, 199.98]", ""));
        let set = RecordingSet::read(&write(&dir, "set.toml", &m)).unwrap();
        let value = |id: &str, name: &str| {
            let c = set.cuts.iter().find(|c| c.id == id).unwrap();
            c.observables.get(name).unwrap().value
        };
        for (id, f) in [("first", 1.0), ("second", 2.0)] {
            let fc = value(id, "mean_cutting_force");
            let fnn = value(id, "mean_normal_force");
            assert!((fc - f).abs() < 5e-3 * f, "{id}: {fc}");
            assert!((fnn - 0.4 * f).abs() < 5e-3 * f, "{id}: {fnn}");
        }
        let refused = |first: &str| {
            let m = manifest(first, &series("[100.0, 199.98]", ""));
            RecordingSet::read(&write(&dir, "bad.toml", &m))
                .err()
                .unwrap()
        };
        let e = refused(&series("[300.0, 400.0]", ""));
        assert!(
            e.contains("series.span = [300, 400] ms")
                && e.contains("both.csv")
                && e.contains("from 0 to 199.98 ms"),
            "{e}"
        );
        let e = refused(&series("[0.0, 100.0]", " steady = [40.0, 120.0],"));
        assert!(
            e.contains("steady = [40, 120] ms: outside the cut's span [0, 100] ms"),
            "{e}"
        );
        let e = refused(&series("[50.0, 10.0]", ""));
        assert!(
            e.contains("span = [50, 10] ms: the end must follow the start"),
            "{e}"
        );
    }

    /// An amplifier's output recorded in volts: with its scale (N/V) the channel reads to the
    /// same forces as one recorded in newtons; without it, with it on a force unit, or with a
    /// non-physical scale, refused naming the channel's field.
    #[test]
    fn a_channel_in_volts_reads_through_the_amplifiers_scale() {
        let dir = crate::io::scratch_dir::ScratchDir::new("set-volts");
        let (mut newtons, mut volts) = (String::from("t,Fx,Fz\n"), String::from("t,Ux,Uz\n"));
        for (t, fx, fz) in logger_samples() {
            newtons += &format!("{t},{fx},{fz}\n");
            // 50 N/V: Ux in V, Uz in mV.
            volts += &format!("{t},{},{}\n", fx / 50.0, fz / 50.0 * 1e3);
        }
        write(&dir, "n.csv", &newtons);
        write(&dir, "v.csv", &volts);
        let manifest = |x: &str, z: &str| {
            format!(
                r#"{}[[cuts]]
id = "newtons"
conditions = {{ depth_of_cut = "2 um" }}
series = {{ file = "n.csv", time_column = "t", channels = [{{ column = "Fx", quantity = "cutting_force", unit = "N" }}, {{ column = "Fz", quantity = "normal_force", unit = "N" }}] }}
[[cuts]]
id = "volts"
conditions = {{ depth_of_cut = "3 um" }}
series = {{ file = "v.csv", time_column = "t", channels = [{{ column = "Ux", quantity = "cutting_force", {x} }}, {{ column = "Uz", quantity = "normal_force", {z} }}] }}
"#,
                logger_head("volts")
            )
        };
        let m = manifest(
            r#"unit = "V", newtons_per_volt = 50.0"#,
            r#"unit = "mV", newtons_per_volt = 50.0"#,
        );
        let s = RecordingSet::read(&write(&dir, "set.toml", &m)).unwrap();
        let value = |id: &str, name: &str| {
            let c = s.cuts.iter().find(|c| c.id == id).unwrap();
            c.observables.get(name).unwrap().value
        };
        for name in ["mean_cutting_force", "mean_normal_force"] {
            let (a, b) = (value("newtons", name), value("volts", name));
            assert!(
                (a - b).abs() < 1e-9 * a.abs(),
                "{name}: {a} N against {b} N"
            );
        }
        for (x, expect) in [
            (
                r#"unit = "V""#,
                "channels[0]: unit `V` is the amplifier's output: give newtons_per_volt",
            ),
            (
                r#"unit = "N", newtons_per_volt = 50.0"#,
                "channels[0].newtons_per_volt: only for a column in V or mV",
            ),
            (
                r#"unit = "V", newtons_per_volt = -5.0"#,
                "channels[0].newtons_per_volt = -5: must be a positive number",
            ),
        ] {
            let m = manifest(x, r#"unit = "mV", newtons_per_volt = 50.0"#);
            let e = RecordingSet::read(&write(&dir, "bad.toml", &m))
                .err()
                .unwrap();
            assert!(e.contains(expect) && e.contains("(volts)"), "{e}");
        }
    }

    const MANIFEST: &str = r#"
name = "test"
[chain]
sampling_rate = 10000.0
reduction = { kind = "peak" }
[chain.amplifier]
order = 2
cutoff = 1000.0
[conditions]
cutting_speed = "10 m/s"
depth_of_cut = "unknown"
material = "silicon"
[reduced]
file = "table.csv"
cut_column = "cut"
conditions = [{ name = "removal_mode", column = "mode" }]
observables = [
  { name = "peak_normal_force", column = "fn_mN", unit = "mN", uncertainty = 5.0 },
  { name = "peak_cutting_force", column = "fc_N", unit = "N", sign = -1 },
  { name = "residual_depth", column = "depth_um", unit = "um" },
]
[[cuts]]
id = "2"
conditions = { depth_of_cut = "1.5 um" }
series = { file = "s2.txt", time_column = "t", time_unit = "ms", channels = [{ column = "Fz", quantity = "normal_force", unit = "N", sign = -1, offset = 0.01 }] }
"#;

    /// The set's folder (removed when the guard drops) and its manifest.
    fn fixture(tag: &str) -> (crate::io::scratch_dir::ScratchDir, PathBuf) {
        let dir = crate::io::scratch_dir::ScratchDir::new(&format!("set-{tag}"));
        let manifest = fill(&dir);
        (dir, manifest)
    }

    /// The set's files written (again) into `dir`; the manifest's path.
    fn fill(dir: &Path) -> PathBuf {
        write(dir, "table.csv", "# a comment\ncut,mode,fn_mN,fc_N,depth_um\n1,ductile,129,-0.071,0.55\n2,brittle,440,-0.174,1.48\n");
        write(dir, "s2.txt", "t Fz\n0.0 0.01\n0.5 -0.2\n1.0 -0.4\n");
        write(dir, "set.toml", MANIFEST)
    }

    #[test]
    fn a_set_reads_to_si_with_its_conditions_series_and_uncertainties() {
        let (_dir, p) = fixture("ok");
        let s = RecordingSet::read(&p).unwrap();
        assert_eq!(s.cuts.len(), 2);
        let c1 = &s.cuts[0];
        assert_eq!(c1.unknown, vec!["depth_of_cut".to_string()]);
        assert_eq!(c1.conditions["cutting_speed"], 10.0);
        assert_eq!(c1.labels["removal_mode"], "ductile");
        let fn1 = c1.observables["peak_normal_force"];
        assert!((fn1.value - 0.129).abs() < 1e-12 && (fn1.sigma.unwrap() - 0.005).abs() < 1e-12);
        assert!((c1.observables["peak_cutting_force"].value - 0.071).abs() < 1e-12);
        assert!((c1.observables["residual_depth"].value - 0.55e-6).abs() < 1e-15);
        let c2 = &s.cuts[1];
        assert!(c2.unknown.is_empty());
        assert!((c2.conditions["depth_of_cut"] - 1.5e-6).abs() < 1e-15);
        let (t, ch) = c2.series.as_ref().unwrap();
        assert_eq!(t, &vec![0.0, 0.5e-3, 1.0e-3]);
        assert!((ch["normal_force"][2] - 0.41).abs() < 1e-12);
        let text = s.describe();
        assert!(
            text.contains("depth_of_cut = unknown") && text.contains("129 mN"),
            "{text}"
        );
        // Round trip: the manifest written back reads to the same set.
        let back = toml::to_string(&s.manifest).unwrap();
        let p2 = write(p.parent().unwrap(), "again.toml", &back);
        assert_eq!(RecordingSet::read(&p2).unwrap().cuts, s.cuts);
    }

    /// A laboratory's series-only set: each cut a dynamometer file (quiet, the cut, quiet) with
    /// a tare and a drift, reduced on reading to its steady mean with a standard error; the two
    /// cuts at one condition are replicates and leave their error to the replicates' scatter.
    #[test]
    fn a_series_only_set_is_reduced_to_steady_means_like_a_laboratorys() {
        let dir = crate::io::scratch_dir::ScratchDir::new("set-series-only");
        let file = |name: &str, force: f64, tare: f64, phase: f64| {
            let mut text = String::from("time_ms,Fx_N,Fz_N\n");
            for i in 0..6000 {
                let t = i as f64 * 0.02; // ms, 50 kHz
                let on = ((t - 30.0) / 0.5).clamp(0.0, 1.0) * ((90.0 - t) / 0.5).clamp(0.0, 1.0);
                // Deterministic "noise": incommensurate tones of 1 % of the force.
                let n = 0.01 * force * ((1.7 * i as f64 + phase).sin() + (0.37 * i as f64).cos());
                let drift = 0.002 * t; // N per ms
                text += &format!(
                    "{t},{},{}\n",
                    force * on + tare + drift + n,
                    -(0.4 * force * on + tare + n)
                );
            }
            write(&dir, name, &text);
        };
        file("a.csv", 1.0, 0.05, 0.0);
        file("b.csv", 1.1, -0.02, 1.0);
        file("c.csv", 2.0, 0.1, 2.0);
        let flat: String = (0..100).map(|i| format!("{i},0.1,0.1\n")).collect();
        write(&dir, "flat.csv", &format!("time_ms,Fx_N,Fz_N\n{flat}"));
        let chans = r#"channels = [{ column = "Fx_N", quantity = "cutting_force", unit = "N" },
            { column = "Fz_N", quantity = "normal_force", unit = "N", sign = -1 }]"#;
        let manifest = format!(
            r#"name = "lab"
[chain]
sampling_rate = 50000.0
reduction = {{ kind = "steady-mean", after = 0.005 }}
[chain.amplifier]
order = 2
cutoff = 2000.0
[conditions]
cutting_speed = "3 m/s"
[[cuts]]
id = "a"
conditions = {{ depth_of_cut = "2 um" }}
series = {{ file = "a.csv", time_column = "time_ms", time_unit = "ms", {chans} }}
[[cuts]]
id = "b"
conditions = {{ depth_of_cut = "2 um" }}
series = {{ file = "b.csv", time_column = "time_ms", time_unit = "ms", {chans} }}
[[cuts]]
id = "c"
conditions = {{ depth_of_cut = "4 um" }}
series = {{ file = "c.csv", time_column = "time_ms", time_unit = "ms", steady = [40.0, 80.0], {chans} }}
[[cuts]]
id = "flat"
conditions = {{ depth_of_cut = "3 um" }}
series = {{ file = "flat.csv", time_column = "time_ms", time_unit = "ms", {chans} }}
"#
        );
        let p = write(&dir, "set.toml", &manifest);
        let s = RecordingSet::read(&p).unwrap();
        let obs = |id: &str, name: &str| {
            s.cuts
                .iter()
                .find(|c| c.id == id)
                .unwrap()
                .observables
                .get(name)
                .copied()
        };
        for (id, force) in [("a", 1.0), ("b", 1.1), ("c", 2.0)] {
            let fc = obs(id, "mean_cutting_force").unwrap();
            let fnn = obs(id, "mean_normal_force").unwrap();
            // Tare and drift taken out: within 0.5 % of the force.
            assert!((fc.value - force).abs() < 5e-3 * force, "{id}: {fc:?}");
            assert!(
                (fnn.value - 0.4 * force).abs() < 5e-3 * force,
                "{id}: {fnn:?}"
            );
        }
        // a and b are replicates: their error is left to the replicates' scatter.
        assert_eq!(obs("a", "mean_cutting_force").unwrap().sigma, None);
        assert_eq!(obs("b", "mean_normal_force").unwrap().sigma, None);
        let sc = obs("c", "mean_cutting_force").unwrap().sigma.unwrap();
        assert!(sc > 0.0 && sc < 0.01, "{sc}");
        let dc = s.derived.iter().find(|d| d.cut == "c").unwrap();
        assert!(
            (dc.reduced.window.0 - 0.040).abs() < 1e-4,
            "{:?}",
            dc.reduced.window
        );
        let da = s
            .derived
            .iter()
            .find(|d| d.cut == "a" && d.observable == "mean_cutting_force")
            .unwrap();
        assert_eq!(
            da.reduced.baseline,
            super::super::reduce::BaselineKind::BeforeAndAfter
        );
        assert!(
            (da.reduced.drift - 2.0).abs() < 0.1,
            "drift {} N/s",
            da.reduced.drift
        );
        // The flat file cannot be reduced: said, and the cut keeps no value.
        assert!(obs("flat", "mean_cutting_force").is_none());
        assert!(
            s.notes
                .iter()
                .any(|n| n.contains("cut `flat`") && n.contains("steady = [start, end]")),
            "{:?}",
            s.notes
        );
        let text = s.describe();
        assert!(
            text.contains("from the series")
                && text.contains("error left to the replicates")
                && text.contains("note: cut `flat`"),
            "{text}"
        );
    }

    /// An instrument's export as it comes: lines of settings above the column names, tabs
    /// between cells, names with spaces and brackets, decimal commas, the micro sign's Greek
    /// twin in a condition.
    #[test]
    fn an_instruments_export_with_settings_tabs_and_decimal_commas_reads() {
        let dir = crate::io::scratch_dir::ScratchDir::new("set-export");
        let mut text = String::from(
            "Export of measurement\tcut 7\nSampling rate:\t50000 Hz\nDate:\t2026-12-20\nTime [s]\tFx [N]\tFz [N]\n",
        );
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        for i in 0..5000 {
            let t = i as f64 / 50_000.0;
            let on = ((t - 0.03) / 5e-4).clamp(0.0, 1.0) * ((0.07 - t) / 5e-4).clamp(0.0, 1.0);
            // Uniform noise of ±0.002 N (xorshift).
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let n = 0.004 * ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
            let cell = |v: f64| format!("{v:.6}").replace('.', ",");
            text += &format!(
                "{}\t{}\t{}\n",
                cell(t),
                cell(1.5 * on + n),
                cell(-0.5 * on - n)
            );
        }
        write(&dir, "cut7.txt", &text);
        let p = write(
            &dir,
            "set.toml",
            r#"name = "export"
[chain]
sampling_rate = 50000.0
reduction = { kind = "steady-mean", after = 0.002 }
[[cuts]]
id = "7"
conditions = { depth_of_cut = "3 μm", cutting_speed = "180 m/min" }
series = { file = "cut7.txt", time_column = "Time [s]", time_unit = "s", channels = [
  { column = "Fx [N]", quantity = "cutting_force", unit = "N" },
  { column = "Fz [N]", quantity = "normal_force", unit = "N", sign = -1 }] }
"#,
        );
        let s = RecordingSet::read(&p).unwrap();
        let c = &s.cuts[0];
        assert!((c.conditions["depth_of_cut"] - 3e-6).abs() < 1e-15);
        assert!((c.conditions["cutting_speed"] - 3.0).abs() < 1e-12);
        let (t, ch) = c.series.as_ref().unwrap();
        assert_eq!(t.len(), 5000);
        assert!((t[1] - 2e-5).abs() < 1e-12, "{}", t[1]);
        assert!((ch["normal_force"][2500] - 0.5).abs() < 0.01);
        assert!(
            (c.observables["mean_cutting_force"].value - 1.5).abs() < 0.005,
            "{}",
            s.describe()
        );
        assert!((c.observables["mean_normal_force"].value - 0.5).abs() < 0.005);
    }

    #[test]
    fn every_mistake_names_file_line_and_field() {
        let (dir, p) = fixture("bad");
        let cases: &[(&str, &str, &str, &str)] = &[
            ("set.toml", "fn_mN", "fn_kN", "no column `fn_kN`"),
            (
                "set.toml",
                "unit = \"mN\"",
                "unit = \"mm\"",
                "peak_normal_force is a force",
            ),
            (
                "set.toml",
                "\"10 m/s\"",
                "\"10 furlongs\"",
                "unknown unit `furlongs`",
            ),
            ("set.toml", "\"1.5 um\"", "1.5", "needs a unit"),
            (
                "set.toml",
                "cutoff = 1000.0",
                "cutoff = 9000.0",
                "chain.amplifier.cutoff",
            ),
            (
                "set.toml",
                "quantity = \"normal_force\"",
                "quantity = \"torque\"",
                "allowed cutting_force",
            ),
            ("table.csv", "0.55", "NaN", "line 3, column `depth_um`"),
            (
                "table.csv",
                "2,brittle",
                "1,brittle",
                "cut `1` appears twice",
            ),
            ("table.csv", "1.48\n", "1.48,7\n", "line 4: 6 cells"),
            ("s2.txt", "1.0 -0.4", "0.5 -0.4", "times must increase"),
            // Non-physical conditions: where they were read, the value as written, the range.
            (
                "set.toml",
                "\"1.5 um\"",
                "\"-1.5 um\"",
                "cuts[0] (2).conditions: depth_of_cut = -1.5 um: must be > 0",
            ),
            (
                "set.toml",
                "\"10 m/s\"",
                "\"0 m/s\"",
                "conditions: cutting_speed = 0 m/s: must be > 0",
            ),
            (
                "set.toml",
                "column = \"mode\" }]",
                "column = \"mode\" }, { name = \"depth_of_cut\", column = \"fc_N\", unit = \"um\" }]",
                "line 3, column `fc_N`: depth_of_cut = -0.071 um: must be > 0",
            ),
        ];
        for (target, from, to, expect) in cases {
            fill(&dir);
            let f = dir.join(target);
            let text = std::fs::read_to_string(&f).unwrap();
            assert!(text.contains(from), "{target} lacks {from}");
            std::fs::write(&f, text.replacen(from, to, 1)).unwrap();
            let e = RecordingSet::read(&p).unwrap_err();
            assert!(e.contains(expect), "{target}: {from} -> {to}: {e}");
        }
    }
}
