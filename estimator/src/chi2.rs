//! Chi-square quantiles for the innovation gates, for 1 to 3 degrees of freedom (the sizes of
//! the filter's measurements).
//!
//! The distribution functions have closed forms for these degrees of freedom (Abramowitz and
//! Stegun 26.4.4–26.4.5): `F₁(x) = erf(√(x/2))`, `F₂(x) = 1 − e^(−x/2)`,
//! `F₃(x) = erf(√(x/2)) − √(2x/π)·e^(−x/2)`; the quantile is found by bisection, once, when a
//! filter is configured.

use std::f64::consts::PI;

/// The chi-square distribution function with `dof` degrees of freedom at `x`, or `None` for
/// a `dof` outside 1..=3.
pub fn cdf(dof: usize, x: f64) -> Option<f64> {
    if x <= 0.0 {
        return Some(0.0);
    }
    let half = x / 2.0;
    Some(match dof {
        1 => libm::erf(half.sqrt()),
        2 => -(-half).exp_m1(),
        3 => libm::erf(half.sqrt()) - (2.0 * x / PI).sqrt() * (-half).exp(),
        _ => return None,
    })
}

/// The `probability` quantile of the chi-square distribution with `dof` degrees of freedom:
/// `None` for a `dof` outside 1..=3 or a probability outside (0, 1).
pub fn quantile(dof: usize, probability: f64) -> Option<f64> {
    if !(probability > 0.0 && probability < 1.0) {
        return None;
    }
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    while cdf(dof, hi)? < probability {
        hi *= 2.0;
        if hi > 1e6 {
            return None;
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if cdf(dof, mid)? < probability {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_the_tables() {
        // NIST/SEMATECH e-Handbook, table of the chi-square distribution's upper critical
        // values.
        let table = [
            (1, 0.95, 3.841),
            (2, 0.95, 5.991),
            (3, 0.95, 7.815),
            (1, 0.999, 10.828),
            (2, 0.999, 13.816),
            (3, 0.999, 16.266),
            (3, 0.99, 11.345),
        ];
        for (dof, p, expected) in table {
            let q = quantile(dof, p).unwrap();
            assert!((q - expected).abs() < 1e-3, "dof {dof} p {p}: {q}");
        }
    }

    #[test]
    fn out_of_range_is_refused() {
        assert_eq!(quantile(4, 0.9), None);
        assert_eq!(quantile(2, 1.0), None);
        assert_eq!(quantile(2, f64::NAN), None);
        assert_eq!(cdf(0, 1.0), None);
    }
}
