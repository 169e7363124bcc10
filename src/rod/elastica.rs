//! Exact (nonlinear) elastica of one free segment between the walls, the
//! large-slope version of seed 002 eqs. 5–6.
//!
//! A free segment leaves one wall tangentially with zero curvature
//! (`θ = 0`, `θ′ = 0`) and lands on the other wall the same way, a height
//! `h` higher. Eq. 1 with constant `T`, `N`: `BW θ″ = −T sin θ + N cos θ`,
//! first integral `BW θ′²/2 = T(cos θ − 1) + N sin θ`. The segment is
//! point-symmetric about its midpoint, where `θ = θ_m`, `θ′ = 0`, so
//! `N = T tan(θ_m/2)`. With `λ = T/BW` and lengths scaled by `1/√λ`,
//! `θ′² = 2[(cos θ − 1) + tan(θ_m/2) sin θ]`; the half segment has
//! `X = ∫cos θ ds`, `Y = ∫sin θ ds`, `S = ∫ds` over `θ ∈ (0, θ_m)`.
//! Matching `Y = h/2` gives `√λ = 2Y/h`, the segment's excess length is
//! `e = 2(S − X)/√λ`, and `2n` segments give `Δ = 2n e` (all contacts
//! straight). Then `T = BW (2Y/h)²`. As `θ_m → 0` this reduces to eq. 6.

#![allow(clippy::needless_range_loop)]

use crate::theory::numerics::GaussLegendre;

/// Half-segment integrals `(X, Y, S)` at `λ = 1` for midpoint angle `θ_m`.
pub fn half_segment(theta_m: f64) -> (f64, f64, f64) {
    // θ = θ_m (1 − cos u)/2 removes the square-root singularities at both ends
    let gl = GaussLegendre::new(24);
    let k = (0.5 * theta_m).tan();
    let f = |u: f64, w: usize| {
        let t = 0.5 * theta_m * (1.0 - u.cos());
        let dt = 0.5 * theta_m * u.sin();
        // (cos t − 1) + k sin t, written to avoid cancellation near t = 0
        let g = 2.0 * (-2.0 * (0.5 * t).sin().powi(2) + k * t.sin());
        let ds = dt / g.max(1e-300).sqrt();
        match w {
            0 => t.cos() * ds,
            1 => t.sin() * ds,
            _ => ds,
        }
    };
    let pi = std::f64::consts::PI;
    (
        gl.integrate_composite(0.0, pi, 16, |u| f(u, 0)),
        gl.integrate_composite(0.0, pi, 16, |u| f(u, 1)),
        gl.integrate_composite(0.0, pi, 16, |u| f(u, 2)),
    )
}

/// Exact tangential force (N) for `n` motifs (2n identical free segments) at
/// compression `delta` (m) in a gap `h` (m), `bw` in N·m². `None` if the
/// compression is beyond θ_m = 0.95π/2 (no such segment).
pub fn tension_exact(bw: f64, delta: f64, n: u32, h: f64) -> Option<f64> {
    let e = delta / (2.0 * n as f64);
    let ratio = |tm: f64| {
        let (x, y, s) = half_segment(tm);
        (s - x) / y // = e/h
    };
    let target = e / h;
    let (mut lo, mut hi) = (1e-6, 0.95 * std::f64::consts::FRAC_PI_2);
    if ratio(hi) < target {
        return None;
    }
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if ratio(mid) < target { lo = mid } else { hi = mid }
    }
    let (_, y, _) = half_segment(0.5 * (lo + hi));
    Some(bw * (2.0 * y / h).powi(2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reduces_to_eq6_and_softens() {
        let (bw, h) = (1e-4, 0.01);
        // small compression: within 0.1 % of eq. 6
        let d = 0.02 * h;
        let t = tension_exact(bw, d, 1, h).unwrap();
        let t6 = crate::theory::bilateral::tension(bw, d, 1, h);
        assert!((t / t6 - 1.0).abs() < 1e-3, "{t} vs {t6}");
        // the independent midpoint-rule value at θ_m = 0.4: T/T6 = 0.9392, Δ/h = 0.3021
        let d = 0.3021 * h;
        let r = tension_exact(bw, d, 1, h).unwrap() / crate::theory::bilateral::tension(bw, d, 1, h);
        assert!((r - 0.9392).abs() < 1e-3, "{r}");
        // n enters only through Δ/n
        let a = tension_exact(bw, 0.004, 2, h).unwrap();
        let b = tension_exact(bw, 0.002, 1, h).unwrap();
        assert!((a / b - 1.0).abs() < 1e-12);
    }
}
