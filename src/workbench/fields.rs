//! The fields a user can colour particles by, their units, ranges, colour map and histogram.

use crate::sim::Particles;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Field {
    VonMises,
    PlasticStrain,
    PlasticStrainRate,
    Temperature,
    Pressure,
    Damage,
    Speed,
}

pub const ALL: [Field; 7] = [
    Field::VonMises,
    Field::PlasticStrain,
    Field::PlasticStrainRate,
    Field::Temperature,
    Field::Pressure,
    Field::Damage,
    Field::Speed,
];

impl Field {
    /// Name as typed on the command line (`--field von-mises`).
    pub fn key(self) -> &'static str {
        match self {
            Field::VonMises => "von-mises",
            Field::PlasticStrain => "plastic-strain",
            Field::PlasticStrainRate => "plastic-strain-rate",
            Field::Temperature => "temperature",
            Field::Pressure => "pressure",
            Field::Damage => "damage",
            Field::Speed => "speed",
        }
    }

    pub fn parse(s: &str) -> Result<Field, String> {
        ALL.iter().copied().find(|f| f.key() == s).ok_or_else(|| {
            format!(
                "unknown field `{s}`; allowed: {}",
                ALL.iter().map(|f| f.key()).collect::<Vec<_>>().join(", ")
            )
        })
    }

    /// Label with the display unit, e.g. "von Mises stress (MPa)".
    pub fn label(self) -> &'static str {
        match self {
            Field::VonMises => "von Mises stress (MPa)",
            Field::PlasticStrain => "equivalent plastic strain (-)",
            Field::PlasticStrainRate => "plastic strain rate (1/s)",
            Field::Temperature => "temperature (K)",
            Field::Pressure => "pressure (MPa)",
            Field::Damage => "damage (-)",
            Field::Speed => "speed (m/s)",
        }
    }

    /// The display unit (what [`Field::display_scale`] converts to).
    pub fn unit(self) -> &'static str {
        match self {
            Field::VonMises | Field::Pressure => "MPa",
            Field::PlasticStrain | Field::Damage => "",
            Field::PlasticStrainRate => "1/s",
            Field::Temperature => "K",
            Field::Speed => "m/s",
        }
    }

    /// A value of this field (SI) as a colour-bar label: three significant digits in the
    /// display unit, with the unit.
    pub fn format(self, si: f64) -> String {
        let v = crate::units::sig3(si * self.display_scale());
        match self.unit() {
            "" => v,
            u => format!("{v} {u}"),
        }
    }

    /// SI value to display unit.
    pub fn display_scale(self) -> f64 {
        match self {
            Field::VonMises | Field::Pressure => 1e-6,
            _ => 1.0,
        }
    }

    /// The field's SI value for every particle, in the particles' current order.
    pub fn values(self, p: &Particles) -> Vec<f64> {
        (0..p.len())
            .map(|i| match self {
                Field::VonMises => p.von_mises(i),
                Field::PlasticStrain => p.eps_p[i],
                Field::PlasticStrainRate => p.eps_p_rate[i],
                Field::Temperature => p.temp[i],
                Field::Pressure => p.p[i],
                Field::Damage => p.damage[i],
                Field::Speed => p.v[i].length(),
            })
            .collect()
    }

    /// Index of the field in the snapshot store's field list.
    pub fn store_index(self) -> usize {
        match self {
            Field::VonMises => 0,
            Field::PlasticStrain => 1,
            Field::PlasticStrainRate => 2,
            Field::Temperature => 3,
            Field::Pressure => 4,
            Field::Damage => 5,
            Field::Speed => 6,
        }
    }
}

/// The colour-bar range of values: min and max of the finite values (a flat field gets a
/// small symmetric range so that the colour bar stays readable).
pub fn range(values: &[f64]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in values.iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * hi.abs().max(1e-300) {
        let pad = (hi.abs() * 1e-3).max(1e-12);
        return (lo - pad, hi + pad);
    }
    (lo, hi)
}

/// The colour maps the viewport offers: five sRGB stops each, interpolated linearly (the same
/// tables are in `shaders/particles.wgsl`).
pub const COLOUR_MAPS: [(&str, [[f64; 3]; 5]); 3] = [
    (
        "turbo-like (blue to red)",
        [
            [0.19, 0.07, 0.23],
            [0.12, 0.57, 0.85],
            [0.28, 0.82, 0.42],
            [0.96, 0.78, 0.15],
            [0.80, 0.10, 0.07],
        ],
    ),
    (
        "viridis",
        [
            [0.267, 0.005, 0.329],
            [0.231, 0.322, 0.545],
            [0.129, 0.569, 0.549],
            [0.369, 0.788, 0.384],
            [0.992, 0.906, 0.145],
        ],
    ),
    (
        "grey",
        [
            [0.10, 0.10, 0.10],
            [0.31, 0.31, 0.31],
            [0.52, 0.52, 0.52],
            [0.73, 0.73, 0.73],
            [0.95, 0.95, 0.95],
        ],
    ),
];

/// The default colour map (blue → cyan → green → yellow → red) as sRGB bytes.
pub fn colour(t: f64) -> [u8; 3] {
    colour_in(0, t)
}

/// Colour map `map` (an index into [`COLOUR_MAPS`]) at `t` in 0..1, as sRGB bytes.
pub fn colour_in(map: usize, t: f64) -> [u8; 3] {
    let stops = &COLOUR_MAPS[map.min(COLOUR_MAPS.len() - 1)].1;
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (stops.len() - 1) as f64;
    let k = (x.floor() as usize).min(stops.len() - 2);
    let f = x - k as f64;
    let mut out = [0u8; 3];
    for c in 0..3 {
        let v = stops[k][c] + f * (stops[k + 1][c] - stops[k][c]);
        out[c] = (v * 255.0).round() as u8;
    }
    out
}

/// Histogram of the finite values over `range` in `bins` bins.
pub fn histogram(values: &[f64], range: (f64, f64), bins: usize) -> Vec<u32> {
    let mut h = vec![0u32; bins.max(1)];
    let (lo, hi) = range;
    let w = (hi - lo) / h.len() as f64;
    for &v in values.iter().filter(|v| v.is_finite()) {
        if v < lo || v > hi || w <= 0.0 {
            continue;
        }
        let b = (((v - lo) / w) as usize).min(h.len() - 1);
        h[b] += 1;
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_round_trip_and_unknown_is_refused() {
        for f in ALL {
            assert_eq!(Field::parse(f.key()).unwrap(), f);
        }
        let err = Field::parse("stress").unwrap_err();
        assert!(err.contains("von-mises"), "{err}");
    }

    #[test]
    fn histogram_counts_every_value_in_range() {
        let v: Vec<f64> = (0..1000).map(|i| i as f64 / 999.0).collect();
        let h = histogram(&v, range(&v), 10);
        assert_eq!(h.iter().sum::<u32>(), 1000);
        assert!(h.iter().all(|&c| c == 100), "{h:?}");
    }

    #[test]
    fn colour_map_runs_from_dark_blue_to_red() {
        let a = colour(0.0);
        let b = colour(1.0);
        assert!(a[2] > a[0] && b[0] > b[2]);
        assert_eq!(colour(f64::NAN), colour(0.0));
        let (lo, hi) = range(&[5.0, 5.0]);
        assert!(lo < 5.0 && hi > 5.0);
    }
}
