//! Radius of gyration and gyration tensor (thesis ch. 5, fig. 5.5).
//!
//! `R_g² = Σ_k |r_k − r_mean|² / N` over the `N` nodes (equal weights, as in
//! the thesis), in length units. The gyration tensor is
//! `S = Σ_k (r_k − r_mean)(r_k − r_mean)ᵀ / N` (length²), `Tr S = R_g²`;
//! its eigenvalues measure the extent along the principal axes (a flat
//! sheet has one zero eigenvalue).

/// Mean position (length units); `[NAN; 3]` for an empty slice.
pub fn centroid(positions: &[[f64; 3]]) -> [f64; 3] {
    let n = positions.len() as f64;
    let mut c = [0.0; 3];
    for p in positions {
        for d in 0..3 {
            c[d] += p[d];
        }
    }
    c.map(|v| v / n)
}

/// Radius of gyration `R_g` (length units); `NAN` for an empty slice.
pub fn radius_of_gyration(positions: &[[f64; 3]]) -> f64 {
    let s = gyration_tensor(positions);
    (s[0][0] + s[1][1] + s[2][2]).sqrt()
}

/// Radius of gyration with per-node weights (e.g. node masses or areas):
/// `R_g² = Σ w_k |r_k − r_w|² / Σ w_k` with `r_w` the weighted mean.
pub fn weighted_radius_of_gyration(positions: &[[f64; 3]], weights: &[f64]) -> f64 {
    let wsum: f64 = weights.iter().sum();
    let mut c = [0.0; 3];
    for (p, &w) in positions.iter().zip(weights) {
        for d in 0..3 {
            c[d] += w * p[d] / wsum;
        }
    }
    let mut s = 0.0;
    for (p, &w) in positions.iter().zip(weights) {
        s += w * ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2));
    }
    (s / wsum).sqrt()
}

/// Gyration tensor `S` (3×3 symmetric, length²).
pub fn gyration_tensor(positions: &[[f64; 3]]) -> [[f64; 3]; 3] {
    let c = centroid(positions);
    let n = positions.len() as f64;
    let mut s = [[0.0; 3]; 3];
    for p in positions {
        let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        for i in 0..3 {
            for j in 0..3 {
                s[i][j] += d[i] * d[j] / n;
            }
        }
    }
    s
}

/// Eigenvalues of a symmetric 3×3 matrix, descending (cyclic Jacobi).
pub fn symmetric_eigenvalues(m: [[f64; 3]; 3]) -> [f64; 3] {
    let mut a = m;
    for _sweep in 0..50 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        let scale = a[0][0].powi(2) + a[1][1].powi(2) + a[2][2].powi(2) + off;
        if off <= 1e-30 * scale || off == 0.0 {
            break;
        }
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A' = Jᵀ A J with the rotation in the (p, q) plane
            for row in a.iter_mut() {
                let (x, y) = (row[p], row[q]);
                row[p] = c * x - s * y;
                row[q] = s * x + c * y;
            }
            let (rp, rq) = (a[p], a[q]);
            a[p] = std::array::from_fn(|k| c * rp[k] - s * rq[k]);
            a[q] = std::array::from_fn(|k| s * rp[k] + c * rq[k]);
        }
    }
    let mut e = [a[0][0], a[1][1], a[2][2]];
    e.sort_by(|x, y| y.total_cmp(x));
    e
}

/// Principal moments of the gyration tensor, descending (length²); their
/// sum is `R_g²`.
pub fn gyration_moments(positions: &[[f64; 3]]) -> [f64; 3] {
    symmetric_eigenvalues(gyration_tensor(positions))
}

#[cfg(test)]
mod tests {
    use super::super::lattice::TriangularLattice;
    use super::*;

    #[test]
    fn octahedron_and_line() {
        let r = 2.5;
        let mut p = Vec::new();
        for d in 0..3 {
            for s in [-1.0, 1.0] {
                let mut v = [1.0, -2.0, 3.0];
                v[d] += s * r;
                p.push(v);
            }
        }
        assert!((radius_of_gyration(&p) - r).abs() < 1e-14);
        let m = gyration_moments(&p);
        for v in m {
            assert!((v - r * r / 3.0).abs() < 1e-12);
        }
        // points on a line along (1,2,2)/3: one non-zero moment
        let line: Vec<[f64; 3]> = (0..11)
            .map(|i| {
                let t = i as f64 - 5.0;
                [t / 3.0, 2.0 * t / 3.0, 2.0 * t / 3.0]
            })
            .collect();
        let m = gyration_moments(&line);
        let var = (0..11).map(|i| (i as f64 - 5.0).powi(2)).sum::<f64>() / 11.0;
        assert!(
            (m[0] - var).abs() < 1e-12 && m[1].abs() < 1e-12 && m[2].abs() < 1e-12,
            "{m:?}"
        );
    }

    #[test]
    fn flat_lattice_and_invariance() {
        let l = TriangularLattice::new(21, 24, 1.0);
        let p = &l.reference;
        let n = p.len() as f64;
        let c = centroid(p);
        let direct = (p
            .iter()
            .map(|q| (q[0] - c[0]).powi(2) + (q[1] - c[1]).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        let rg = radius_of_gyration(p);
        assert!((rg - direct).abs() < 1e-12);
        // continuum estimate for a W x H rectangle: (W² + H²)/12
        let (w, h) = (20.5, 23.0 * l.row_height());
        assert!((rg / ((w * w + h * h) / 12.0).sqrt() - 1.0).abs() < 0.1);
        // flat: smallest moment is zero
        assert!(gyration_moments(p)[2].abs() < 1e-12);
        // rigid motion invariance
        let (cs, sn) = (0.3f64.cos(), 0.3f64.sin());
        let q: Vec<[f64; 3]> = p
            .iter()
            .map(|v| [cs * v[0] - sn * v[2] + 4.0, v[1] - 1.0, sn * v[0] + cs * v[2] + 2.0])
            .collect();
        assert!((radius_of_gyration(&q) - rg).abs() < 1e-12);
        let w = vec![2.0; p.len()];
        assert!((weighted_radius_of_gyration(p, &w) - rg).abs() < 1e-12);
    }
}
