//! Temperature-dependent material properties.

use crate::scenario::Property;

pub struct Props;

/// Properties are evaluated at temperatures clamped to this range (K), so that a
/// fitted formula is never extrapolated into nonsense (negative conductivity).
pub const T_MIN: f64 = 1.0;
pub const T_MAX: f64 = 1700.0;

impl Props {
    /// Value of a property at temperature `t` (K).
    /// The same property with every value multiplied by `f` (each form is linear in its
    /// coefficients).
    pub fn scaled(p: &Property, f: f64) -> Property {
        match p {
            Property::Constant { value } => Property::Constant { value: value * f },
            Property::ExpDecay { a, b, c } => Property::ExpDecay {
                a: a * f,
                b: b * f,
                c: *c,
            },
            Property::Power { a, b, offset } => Property::Power {
                a: a * f,
                b: *b,
                offset: *offset,
            },
            Property::Logarithmic { a, b, offset } => Property::Logarithmic {
                a: a * f,
                b: b * f,
                offset: *offset,
            },
            Property::Table { points } => Property::Table {
                points: points.iter().map(|q| [q[0], q[1] * f]).collect(),
            },
        }
    }

    pub fn eval(p: &Property, t: f64) -> f64 {
        let t = t.clamp(T_MIN, T_MAX);
        match p {
            Property::Constant { value } => *value,
            Property::ExpDecay { a, b, c } => a - b * t * (-c / t).exp(),
            // The fits' argument (T plus the offset: the temperature in deg C for an offset
            // of -273.15 K) is kept >= 1, where the fits stop meaning anything.
            Property::Power { a, b, offset } => a * (t + offset).max(1.0).powf(*b),
            Property::Logarithmic { a, b, offset } => a * (t + offset).max(1.0).ln() + b,
            Property::Table { points } => table(points, t),
        }
    }
}

fn table(points: &[[f64; 2]], t: f64) -> f64 {
    match points {
        [] => f64::NAN,
        [only] => only[1],
        _ => {
            if t <= points[0][0] {
                return points[0][1];
            }
            for w in points.windows(2) {
                if t <= w[1][0] {
                    let s = (t - w[0][0]) / (w[1][0] - w[0][0]);
                    return w[0][1] + s * (w[1][1] - w[0][1]);
                }
            }
            points[points.len() - 1][1]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn silicon_formulas_match_seed_001_table_2() {
        let e = Property::ExpDecay {
            a: 129.09e9,
            b: 0.01413e9,
            c: 709.0,
        };
        let t: f64 = 300.0;
        let expect = 129.09e9 - 0.01413e9 * t * (-709.0 / t).exp();
        assert!((Props::eval(&e, t) - expect).abs() < 1.0);
        let cp = Property::Power {
            a: 498.243,
            b: 0.0978,
            offset: 273.0,
        };
        assert!((Props::eval(&cp, 300.0) - 498.243 * 573f64.powf(0.0978)).abs() < 1e-9);
        let k = Property::Logarithmic {
            a: -32.98,
            b: 251.62,
            offset: 273.0,
        };
        assert!((Props::eval(&k, 300.0) - (-32.98 * 573f64.ln() + 251.62)).abs() < 1e-9);
    }

    /// Seed 001 Table 2's fits against reference data for silicon (assets/data/): read with
    /// their argument in deg C (the built-ins) they follow the measured conductivity within 11 %
    /// up to 1300 K and the specific heat within 5 %; with "+273 K" in kelvin (the
    /// as-printed variant) the conductivity is 45-90 % low everywhere.
    #[test]
    fn silicon_fits_read_in_celsius_follow_the_reference_data() {
        let data = include_str!("../../assets/data/silicon-thermal-reference.csv");
        let rows: Vec<[f64; 3]> = data
            .lines()
            .filter(|l| !l.starts_with('#') && !l.starts_with("temperature"))
            .map(|l| {
                let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
                [v[0], v[1], v[2]]
            })
            .collect();
        assert!(rows.len() >= 10);
        let fits = |offset: f64| {
            (
                Property::Logarithmic {
                    a: -32.98,
                    b: 251.62,
                    offset,
                },
                Property::Power {
                    a: 498.243,
                    b: 0.0978,
                    offset,
                },
            )
        };
        let (k_c, cp_c) = fits(-273.15);
        let (k_lit, _) = fits(273.0);
        for [t, k_ref, cp_ref] in rows {
            let k = Props::eval(&k_c, t);
            if t <= 1300.0 {
                assert!(
                    (k / k_ref - 1.0).abs() < 0.11,
                    "lambda({t} K) = {k:.1} vs {k_ref}"
                );
            }
            let cp = Props::eval(&cp_c, t);
            assert!(
                (cp / cp_ref - 1.0).abs() < 0.05,
                "c_p({t} K) = {cp:.0} vs {cp_ref}"
            );
            let lit = Props::eval(&k_lit, t);
            assert!(
                lit < 0.55 * k_ref,
                "as printed: lambda({t} K) = {lit:.1} vs {k_ref}"
            );
        }
        // Below 0 deg C the argument is held at 1 deg C: finite and positive.
        assert!(Props::eval(&k_c, 200.0).is_finite() && Props::eval(&cp_c, 200.0) > 0.0);
    }

    #[test]
    fn table_interpolates_and_clamps() {
        let p = Property::Table {
            points: vec![[300.0, 1.0], [500.0, 3.0]],
        };
        assert_eq!(Props::eval(&p, 400.0), 2.0);
        assert_eq!(Props::eval(&p, 100.0), 1.0);
        assert_eq!(Props::eval(&p, 900.0), 3.0);
    }
}
