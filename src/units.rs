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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suffixes_scale_and_junk_is_refused() {
        let u = [("um", 1e-6), ("m", 1.0)];
        assert_eq!(number_with_unit("3um", &u), Some(3e-6));
        assert_eq!(number_with_unit(" 2 m", &u), Some(2.0));
        assert_eq!(number_with_unit("5", &u), Some(5.0));
        assert_eq!(number_with_unit("deep", &u), None);
        assert_eq!(number_with_unit("infm", &u), None);
    }
}
