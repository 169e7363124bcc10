//! Energy focusing (thesis §4.1, fig. 4.2).
//!
//! `φ_A(ε)` is the fraction of the sheet area in which the deformation
//! energy density exceeds `ε`:
//!
//! ```text
//!   φ_A(ε) = Σ_{i : e_i > ε} A_i / Σ_i A_i
//! ```
//!
//! with `e_i` the energy density of node `i` (energy per area, any unit)
//! and `A_i` its area (normally the reference barycentric area from
//! [`super::mesh::barycentric_areas`]). For a single elastic ridge the
//! prediction is `φ_A ∝ ε^(−5/4)`; [`focusing_slope`] fits the log–log slope
//! over a chosen `ε` range. Nodes whose density or area is not finite are
//! ignored in numerator and denominator alike. The comparison is strict
//! (`e_i > ε`).

use super::fit::{FitError, LineFit, log_spaced, power_law_fit};

/// Area fraction with energy density strictly above `eps` (dimensionless,
/// in `[0, 1]`; `NAN` if the total area is zero).
pub fn area_fraction_above(densities: &[f64], areas: &[f64], eps: f64) -> f64 {
    let (mut above, mut total) = (0.0, 0.0);
    for (&e, &a) in densities.iter().zip(areas) {
        if e.is_finite() && a.is_finite() {
            total += a;
            if e > eps {
                above += a;
            }
        }
    }
    if total > 0.0 { above / total } else { f64::NAN }
}

/// `φ_A` at each of `thresholds` (any order), in `O((n + m) log n)`.
pub fn focusing_curve(densities: &[f64], areas: &[f64], thresholds: &[f64]) -> Vec<f64> {
    let mut pts: Vec<(f64, f64)> = densities
        .iter()
        .zip(areas)
        .filter(|(e, a)| e.is_finite() && a.is_finite())
        .map(|(&e, &a)| (e, a))
        .collect();
    pts.sort_by(|p, q| p.0.total_cmp(&q.0));
    // suffix[i] = area of pts[i..]
    let mut suffix = vec![0.0; pts.len() + 1];
    for i in (0..pts.len()).rev() {
        suffix[i] = suffix[i + 1] + pts[i].1;
    }
    let total = suffix[0];
    thresholds
        .iter()
        .map(|&eps| {
            if total <= 0.0 {
                return f64::NAN;
            }
            let i = pts.partition_point(|p| p.0 <= eps);
            suffix[i] / total
        })
        .collect()
}

/// Log–log slope of `φ_A(ε)` over `n_points ≥ 2` logarithmically spaced
/// thresholds from `eps_min` to `eps_max` (both > 0). Thresholds where
/// `φ_A = 0` are skipped. The expected slope for a ridge is `−5/4`.
/// The reported standard error is that of the line fit; points of a
/// cumulative curve are correlated, so it understates the true
/// uncertainty.
pub fn focusing_slope(
    densities: &[f64],
    areas: &[f64],
    eps_min: f64,
    eps_max: f64,
    n_points: usize,
) -> Result<LineFit, FitError> {
    let eps = log_spaced(eps_min, eps_max, n_points);
    let phi = focusing_curve(densities, areas, &eps);
    power_law_fit(&eps, &phi, None)
}

#[cfg(test)]
mod tests {
    use super::super::lattice::TriangularLattice;
    use super::super::mesh::barycentric_areas;
    use super::super::testrng::Rng;
    use super::*;

    #[test]
    fn fraction_basics() {
        let e = [1.0, 2.0, 3.0, f64::NAN];
        let a = [1.0, 1.0, 2.0, 5.0];
        assert_eq!(area_fraction_above(&e, &a, 1.5), 0.75);
        assert_eq!(area_fraction_above(&e, &a, 3.0), 0.0);
        assert_eq!(area_fraction_above(&e, &a, 0.0), 1.0);
        let c = focusing_curve(&e, &a, &[0.0, 1.0, 1.5, 3.0]);
        assert_eq!(c, vec![1.0, 0.75, 0.75, 0.0]);
    }

    #[test]
    fn pareto_samples_give_minus_five_quarters() {
        // P(e > ε) = ε^(−5/4) for ε ≥ 1
        let mut r = Rng::new(42);
        let e: Vec<f64> = (0..100_000).map(|_| r.uniform().powf(-0.8)).collect();
        let a = vec![0.7; e.len()];
        let f = focusing_slope(&e, &a, 2.0, 50.0, 20).unwrap();
        eprintln!("pareto: slope {:.4} ± {:.4}", f.slope, f.slope_se);
        assert!((f.slope + 1.25).abs() < 0.03, "{f:?}");
        // the curve itself, not only its slope: φ_A(ε) = ε^(−5/4) within
        // 4 binomial standard errors
        for eps in [1.5, 4.0, 10.0] {
            let want = f64::powf(eps, -1.25);
            let got = area_fraction_above(&e, &a, eps);
            let se = (want * (1.0 - want) / e.len() as f64).sqrt();
            assert!((got - want).abs() < 4.0 * se, "eps {eps}: {got} vs {want}");
            let curve = focusing_curve(&e, &a, &[eps])[0];
            assert!((curve - got).abs() < 1e-12);
        }
    }

    #[test]
    fn ridge_like_field_on_lattice() {
        // e = d^(−4/5), d = distance to a line: φ_A ∝ ε^(−5/4)
        let l = TriangularLattice::new(60, 160, 1.0);
        let y0 = 80.3 * l.row_height();
        let e: Vec<f64> = l.reference.iter().map(|p| (p[1] - y0).abs().powf(-0.8)).collect();
        let a = barycentric_areas(&l.reference, &l.triangles);
        let (dmin, dmax) = (4.0f64, 60.0f64);
        let f = focusing_slope(&e, &a, dmax.powf(-0.8), dmin.powf(-0.8), 20).unwrap();
        eprintln!("ridge field: slope {:.4} ± {:.4}", f.slope, f.slope_se);
        assert!((f.slope + 1.25).abs() < 0.04, "{f:?}");
        // a steeper field gives a different slope (the test can fail)
        let e2: Vec<f64> = l.reference.iter().map(|p| (p[1] - y0).abs().powf(-2.0)).collect();
        let f2 = focusing_slope(&e2, &a, dmax.powf(-2.0), dmin.powf(-2.0), 20).unwrap();
        assert!((f2.slope + 0.5).abs() < 0.04, "{f2:?}");
    }
}
