//! Numbers typed with a unit suffix (`3um`, `512MiB`), for command-line flags and settings.

/// `s` as a finite number times the factor of the first suffix in `units` it ends with (a bare
/// number takes factor 1). Suffixes are tried in order, so list longer ones first.
pub fn number_with_unit(s: &str, units: &[(&str, f64)]) -> Option<f64> {
    let t = s.trim();
    let (num, scale) = units
        .iter()
        .find_map(|(u, f)| t.strip_suffix(u).map(|n| (n, *f)))
        .unwrap_or((t, 1.0));
    num.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .map(|v| v * scale)
}

/// `v` to three significant digits, as a person reads it: plain between 0.001 and 99 950
/// (`167`, `0.0123`, `2.50`), with an exponent outside (`1.23e7`); 0 as `0`.
pub fn sig3(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    // Rounding can carry into the next decade (99.96 -> 100).
    let rounded = {
        let f = 10f64.powi(2 - mag);
        (v * f).round() / f
    };
    let mag = if rounded.abs() >= 10f64.powi(mag + 1) {
        mag + 1
    } else {
        mag
    };
    if !(-3..5).contains(&mag) {
        return format!("{v:.2e}");
    }
    let decimals = (2 - mag).max(0) as usize;
    format!("{rounded:.decimals$}")
}

/// An axis tick: [`sig3`] without trailing zeros (`0.001`, `2.5`, `150`).
pub fn tick(v: f64) -> String {
    let s = sig3(v);
    if s.contains('e') || !s.contains('.') {
        return s;
    }
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A length in metres with the unit a person would use for it: nm below 1 µm, µm below 1 mm,
/// mm above (three significant digits).
pub fn length(m: f64) -> String {
    length_with(m, sig3)
}

/// A force in newtons with the unit a person would use for it: µN below 1 mN, mN below 1 N,
/// N above (three significant digits).
pub fn force(n: f64) -> String {
    scaled(
        n,
        "N",
        &[(1e-6, 1e6, "µN"), (1e-3, 1e3, "mN"), (1.0, 1.0, "N")],
        sig3,
    )
}

/// A round length (a scale bar's) without trailing zeros: `5 µm`, `200 nm`.
pub fn round_length(m: f64) -> String {
    length_with(m, tick)
}

/// `v` rounded to the three significant digits [`sig3`] prints.
fn rounded3(v: f64) -> f64 {
    sig3(v).parse().unwrap_or(v)
}

/// `v` to twelve significant digits: a value made by a unit's factor as it was typed
/// (0.0002, not 0.00019999999999999998; 199.98, not 199.98000000000002).
pub fn as_typed(v: f64) -> f64 {
    format!("{v:.11e}").parse().unwrap_or(v)
}

fn length_with(m: f64, digits: fn(f64) -> String) -> String {
    scaled(
        m,
        "m",
        &[(1e-9, 1e9, "nm"), (1e-6, 1e6, "µm"), (1e-3, 1e3, "mm")],
        digits,
    )
}

/// `v` (in the SI unit `si`) in the largest of `ladder`'s units (its size in `si`, the factor
/// to it, its name; ascending) it is at least one of, the smallest below them all, by the
/// value as it will print (0.99999 N is "1.00 N", not "1000 mN"); 0 as "0 `si`".
fn scaled(v: f64, si: &str, ladder: &[(f64, f64, &str)], digits: fn(f64) -> String) -> String {
    let a = rounded3(v).abs();
    if a == 0.0 {
        return format!("0 {si}");
    }
    let (_, factor, unit) = ladder
        .iter()
        .rev()
        .find(|(size, ..)| a >= *size)
        .unwrap_or(&ladder[0]);
    format!("{} {unit}", digits(v * factor))
}

/// A message's lengths as a person reads them: every "NUMBER m" (a number followed by the word
/// `m`, perhaps with closing punctuation, perhaps after an opening parenthesis) written with
/// [`length`]: "less than the height (0.0000096 m)" → "less than the height (9.60 µm)". Other
/// words, and numbers in other units, are left as they are.
pub fn lengths_for_person(text: &str) -> String {
    let words: Vec<&str> = text.split(' ').collect();
    let mut out: Vec<String> = Vec::with_capacity(words.len());
    let mut k = 0;
    while k < words.len() {
        let w = words[k];
        let (open, core) = match w.strip_prefix('(') {
            Some(c) => ("(", c),
            None => ("", w),
        };
        let next = words.get(k + 1).copied().unwrap_or("");
        let unit_m = next
            .strip_prefix('m')
            .is_some_and(|rest| rest.chars().all(|c| ",.;:)".contains(c)));
        match core.parse::<f64>() {
            Ok(v) if unit_m && v.is_finite() => {
                out.push(format!("{open}{}{}", length(v), &next[1..]));
                k += 2;
            }
            _ => {
                out.push(w.to_string());
                k += 1;
            }
        }
    }
    out.join(" ")
}

/// A short time in seconds with the unit a person would use for it: ns below 1 µs, µs below
/// 1 ms, ms below 1 s, s above (three significant digits).
pub fn time(s: f64) -> String {
    scaled(
        s,
        "s",
        &[
            (1e-9, 1e9, "ns"),
            (1e-6, 1e6, "µs"),
            (1e-3, 1e3, "ms"),
            (1.0, 1.0, "s"),
        ],
        sig3,
    )
}

/// A duration for a person: `45 s`, `3 min 20 s`, `1 h 05 min`.
pub fn duration(s: f64) -> String {
    if !s.is_finite() || s < 0.0 {
        return "unknown".into();
    }
    let t = s.round() as u64;
    if t < 60 {
        format!("{t} s")
    } else if t < 3600 {
        format!("{} min {:02} s", t / 60, t % 60)
    } else {
        format!("{} h {:02} min", t / 3600, (t % 3600) / 60)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_significant_digits_and_lengths_and_durations() {
        assert_eq!(sig3(167.1349), "167");
        assert_eq!(sig3(0.0123456), "0.0123");
        assert_eq!(sig3(2.5), "2.50");
        assert_eq!(sig3(99.96), "100");
        assert_eq!(sig3(-1234.5), "-1230");
        assert_eq!(sig3(12_345_678.0), "1.23e7");
        assert_eq!(sig3(0.000_123_4), "1.23e-4");
        assert_eq!(sig3(0.0), "0");
        assert_eq!(tick(0.001), "0.001");
        assert_eq!(tick(2.5), "2.5");
        assert_eq!(tick(150.0), "150");
        assert_eq!(tick(0.0), "0");
        assert_eq!(length(4e-7), "400 nm");
        assert_eq!(length(9.6e-6), "9.60 µm");
        assert_eq!(length(0.000_019_999_999_999_999_998), "20.0 µm");
        assert_eq!(length(2.5e-3), "2.50 mm");
        assert_eq!(round_length(5e-6), "5 µm");
        assert_eq!(round_length(2e-7), "200 nm");
        assert_eq!(duration(45.2), "45 s");
        assert_eq!(duration(200.0), "3 min 20 s");
        assert_eq!(duration(3900.0), "1 h 05 min");
        assert_eq!(duration(f64::INFINITY), "unknown");
    }

    #[test]
    fn a_message_s_lengths_read_as_a_person_reads_them() {
        assert_eq!(
            lengths_for_person("0.000019999999999999998 m"),
            "20.0 µm",
            "a value alone"
        );
        assert_eq!(
            lengths_for_person("must be less than the height (0.0000096 m), or 1e-7 m: 5 m/s"),
            "must be less than the height (9.60 µm), or 100 nm: 5 m/s"
        );
        // A range's ends and other units stay as they are.
        assert_eq!(
            lengths_for_person("allowed range is (0, inf) m"),
            "allowed range is (0, inf) m"
        );
        assert_eq!(lengths_for_person("3 mN"), "3 mN");
    }

    #[test]
    fn suffixes_scale_and_junk_is_refused() {
        let u = [("um", 1e-6), ("m", 1.0)];
        assert_eq!(number_with_unit("3um", &u), Some(3e-6));
        assert_eq!(force(1.0936e-3), "1.09 mN");
        assert_eq!(force(1.169e-4), "117 µN");
        assert_eq!(force(-2.5), "-2.50 N");
        // The unit by the value as printed: no "1000 mN" or "1000 nm".
        assert_eq!(force(0.999_99), "1.00 N");
        assert_eq!(force(-0.999_6e-3), "-1.00 mN");
        assert_eq!(length(0.999_96e-6), "1.00 µm");
        assert_eq!(time(0.005), "5.00 ms");
        assert_eq!(time(2e-4), "200 µs");
        assert_eq!(time(2.5), "2.50 s");
        assert_eq!(number_with_unit(" 2 m", &u), Some(2.0));
        assert_eq!(number_with_unit("5", &u), Some(5.0));
        assert_eq!(number_with_unit("deep", &u), None);
        assert_eq!(number_with_unit("infm", &u), None);
    }
}
