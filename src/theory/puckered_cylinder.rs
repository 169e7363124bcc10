//! The puckered cylinder (Cerda & Mahadevan 2005, §3, eqs. 3.8–3.21).
//!
//! A cylindrical sheet of natural radius `R` (circumference `2πR`), bending
//! stiffness `B` (energy), is pushed into a rigid cylinder of radius
//! `b < R`; control parameter `ε² = (R − b)/b` (3.1). The excess length
//! forms one symmetric inward fold (free region `|s| < s_c`); the rest is in
//! contact with the drum. All lengths below are in units of `b`, forces per
//! unit axial length `k_c` through the dimensionless `b³ k_c / B`.
//!
//! Re-derived formulation (φ = tangent angle to `e1`, `s = 0` at the fold
//! centre, `θ_c` = polar angle of the contact line):
//! * in the free region the force resultant is constant,
//!   `F = −P e1` with `P = b k_c / cos θ_c` (paper, after 3.14); torque balance
//!   gives the pendulum `B φ̈ = −P sin φ`; its first integral
//!   `B κ²/2 − P cos φ = const` turns (3.8) with `k = 0` into
//!   `κ̈ + (a² + κ²/2) κ = 0` with `B a² = P cos φ − B κ²/2`;
//! * conditions: `φ(0) = 0`, `φ(s_c) = θ_c` (3.16), `κ(s_c) = 1/b` (3.17),
//!   closure `∫_0^{s_c} cos φ ds = b sin θ_c` (3.18 after subtracting the
//!   contact arc's `−b sin θ_c`), excess length `s_c − bθ_c = π b ε²` (3.15),
//!   force (3.19) `b³k_c/B = (ab)² + ½ = p cos θ_c` with `p = P b²/B`;
//! * first integral at the contact line fixes the fold-centre curvature:
//!   `κ1² = 1 + 2p(1 − cos θ_c)` (units `1/b`), `κ1 < 0` (inverted pucker);
//! * closed form of the free region (3.9): `κ = κ1 cn(√p s | m)` with
//!   `a² + κ1²/2 = p` and `m = κ1²/(4a² + 2κ1²) = κ1²/(4p)`;
//! * small-ε asymptotics (derived here; the paper gives only the scalings
//!   3.20–3.21): with `φ ≈ A sin(√p s)` and `s_c ≈ θ_c`, the conditions give
//!   `tan U = U` for `U = √p θ_c` (first root `U₁ = 4.4934`), and the
//!   closure at `O(θ_c³)` gives `π ε² = θ_c³/4 − θ_c³/6 = θ_c³/12`, hence
//!   `θ_c ≈ (12π)^{1/3} ε^{2/3} ≈ 3.353 ε^{2/3}`,
//!   `b³k_c/B ≈ U₁² (12π)^{−2/3} ε^{−4/3} ≈ 1.796 ε^{−4/3}`,
//!   fold depth `ξ/b ≈ [½ − (1 − cos U₁)/(U₁ sin U₁)] θ_c² ≈ 8.74 ε^{4/3}`.
//!
//! Loss of stability: `k_c = P cos θ_c` vanishes when `θ_c = π/2`; the paper
//! reports this at `ε ≈ 0.48`.

use crate::theory::numerics;
use crate::theory::tables::{Row, render};
use std::f64::consts::PI;

/// One equilibrium of the puckered cylinder (lengths in units of `b`).
#[derive(Clone, Debug)]
pub struct Pucker {
    /// Packing parameter `ε = sqrt((R − b)/b)` (dimensionless).
    pub eps: f64,
    /// Contact (polar) angle `θ_c` (rad).
    pub theta_c: f64,
    /// Half arc length of the free region, `s_c / b`.
    pub s_c: f64,
    /// Free-region compression `p = P b²/B`, `P = b k_c/cos θ_c`.
    pub p: f64,
    /// Dimensionless confining pressure `b³ k_c / B = p cos θ_c`.
    pub kc: f64,
    /// Fold-centre curvature `κ1 · b` (negative: inverted).
    pub kappa1: f64,
    /// Elastica constant `(a b)² = p cos θ_c − ½` (3.19).
    pub a2: f64,
    /// Fold depth `ξ / b`: inward displacement of the fold centre.
    pub xi: f64,
    /// Total bending integral `Σ = b ∫κ² ds` over the whole circumference
    /// (free region plus contact arcs of length `2(πR − s_c)`); the energy
    /// per unit axial length is `U = B Σ/(2b)`.
    pub energy: f64,
    /// Max-norm residual of the shooting problem.
    pub residual: f64,
}

/// First positive root of `tan U = U` (≈ 4.4934).
pub fn tan_root() -> f64 {
    numerics::brent(&|u: f64| u.sin() - u * u.cos(), 4.0, 4.7, 1e-15).unwrap()
}

/// Integrate the free region for trial `(p, s_c)` at given `θ_c`.
/// Returns `[φ(s_c), ∫cos φ, ∫sin φ, κ(s_c), ∫κ²]`.
fn shoot(theta_c: f64, p: f64, s_c: f64) -> [f64; 5] {
    let k1 = -(1.0 + 2.0 * p * (1.0 - theta_c.cos())).sqrt();
    let f = |_s: f64, y: &[f64; 5]| [y[1], -p * y[0].sin(), y[0].cos(), y[0].sin(), y[1] * y[1]];
    let steps = 1000;
    let y = numerics::rk4(&f, 0.0, [0.0, k1, 0.0, 0.0, 0.0], s_c, steps);
    [y[0], y[2], y[3], y[1], y[4]]
}

/// Solve for a given contact angle `θ_c ∈ (0, π/2]` from an initial guess
/// `(p, s_c)`; `None` if the Newton shooting fails.
pub fn solve_theta_with_guess(theta_c: f64, guess: (f64, f64)) -> Option<Pucker> {
    let res = |x: &[f64; 2]| {
        let y = shoot(theta_c, x[0], x[1]);
        [y[0] - theta_c, (y[1] - theta_c.sin()) / theta_c.powi(2)]
    };
    let sol = numerics::newton(&res, [guess.0, guess.1], [1.0, 1e-3], 1e-12, 60);
    if !sol.converged {
        return None;
    }
    let [p, s_c] = sol.x;
    let y = shoot(theta_c, p, s_c);
    if (y[3] - 1.0).abs() > 1e-6 || s_c <= theta_c {
        return None;
    }
    let kc = p * theta_c.cos();
    Some(Pucker {
        eps: ((s_c - theta_c) / PI).sqrt(),
        theta_c,
        s_c,
        p,
        kc,
        kappa1: -(1.0 + 2.0 * p * (1.0 - theta_c.cos())).sqrt(),
        a2: kc - 0.5,
        xi: 1.0 - theta_c.cos() - y[2],
        // contact arcs: πR − s_c = b(π − θ_c) per half
        energy: 2.0 * y[4] + 2.0 * (PI - theta_c),
        residual: sol.residual,
    })
}

/// Asymptotic `(p, s_c)` guess for small `θ_c` (see module docs).
fn asymptotic_guess(theta_c: f64) -> (f64, f64) {
    let u = tan_root();
    (u * u / (theta_c * theta_c), theta_c + theta_c.powi(3) / 12.0)
}

/// Guess `(p, s_c)` at `θ` by linear inter/extrapolation of the smooth
/// scaled variables `p θ²` and `s_c/θ` between two solutions.
fn scaled_guess(a: &Pucker, b: &Pucker, th: f64) -> (f64, f64) {
    let w = (th - a.theta_c) / (b.theta_c - a.theta_c);
    let qa = a.p * a.theta_c.powi(2);
    let qb = b.p * b.theta_c.powi(2);
    let ra = a.s_c / a.theta_c;
    let rb = b.s_c / b.theta_c;
    ((qa + w * (qb - qa)) / (th * th), (ra + w * (rb - ra)) * th)
}

/// Branch of solutions for contact angles from `theta_lo` to `theta_hi`
/// (rad) in `n` steps, by continuation from the small-angle asymptotics.
pub fn branch(theta_lo: f64, theta_hi: f64, n: usize) -> Vec<Pucker> {
    let mut out: Vec<Pucker> = Vec::with_capacity(n + 1);
    for i in 0..=n {
        let th = theta_lo + (theta_hi - theta_lo) * i as f64 / n as f64;
        let guess = match out.len() {
            0 => asymptotic_guess(th),
            1 => (
                out[0].p * (out[0].theta_c / th).powi(2),
                out[0].s_c * th / out[0].theta_c,
            ),
            k => scaled_guess(&out[k - 2], &out[k - 1], th),
        };
        match solve_theta_with_guess(th, guess) {
            Some(s) => out.push(s),
            None => break,
        }
    }
    out
}

/// Solution at `θ_c = π/2`, where the confining force vanishes.
pub fn force_free_point() -> Pucker {
    branch(0.1, PI / 2.0, 60)
        .pop()
        .filter(|s| (s.theta_c - PI / 2.0).abs() < 1e-12)
        .expect("continuation to θ_c = π/2 failed")
}

/// Solution at a prescribed packing parameter `ε` (must be below the
/// force-free point), by Brent root finding on `θ_c`.
pub fn solve_eps(eps: f64) -> Option<Pucker> {
    // θ_c grows like 3.353 ε^{2/3}; start the continuation well below.
    let th0 = (0.3 * (12.0 * PI).cbrt() * eps.powf(2.0 / 3.0)).min(0.05);
    let br = branch(th0, PI / 2.0, 80);
    let i = br.iter().position(|s| s.eps >= eps)?;
    if i == 0 {
        return None;
    }
    let (a, b) = (&br[i - 1], &br[i]);
    let f = |t: f64| {
        solve_theta_with_guess(t, scaled_guess(a, b, t))
            .map(|s| s.eps - eps)
            .unwrap_or(f64::NAN)
    };
    let t = numerics::brent(&f, a.theta_c, b.theta_c, 1e-13)?;
    solve_theta_with_guess(t, scaled_guess(a, b, t))
}

/// Small-ε asymptotics `(θ_c, b³k_c/B, ξ/b)` (see module docs).
pub fn asymptotics(eps: f64) -> (f64, f64, f64) {
    let u = tan_root();
    let th = (12.0 * PI).cbrt() * eps.powf(2.0 / 3.0);
    let kc = u * u / (th * th);
    let xi = (0.5 - (1.0 - u.cos()) / (u * u.sin())) * th * th;
    (th, kc, xi)
}

/// Comparison table.
pub fn table() -> String {
    let ff = force_free_point();
    let small = solve_eps(0.02).expect("small-ε solution");
    let (th_a, kc_a, xi_a) = asymptotics(0.02);
    let mid = solve_eps(0.3).expect("ε = 0.3 solution");
    let rows = vec![
        Row::new("eps where k_c = 0 (theta_c = pi/2)", ff.eps, 0.48, "§3e / fig. 5"),
        Row::ours_only("p = P b^2/B at theta_c = pi/2", ff.p, "free-region thrust"),
        Row::ours_only("s_c/b at theta_c = pi/2", ff.s_c, ""),
        Row::ours_only("xi/b at theta_c = pi/2", ff.xi, "fold depth"),
        Row::new(
            "theta_c at eps=0.02",
            small.theta_c,
            th_a,
            "vs asymptotic 3.353 eps^(2/3)",
        ),
        Row::new(
            "b^3 k_c/B at eps=0.02",
            small.kc,
            kc_a,
            "vs asymptotic 1.796 eps^(-4/3)",
        ),
        Row::new("xi/b at eps=0.02", small.xi, xi_a, "vs asymptotic 8.74 eps^(4/3)"),
        Row::ours_only(
            "eps^(4/3) b^3 k_c/B at eps=0.3",
            mid.kc * 0.3f64.powf(4.0 / 3.0),
            "fig. 5 ordinate",
        ),
        Row::ours_only("theta_c at eps=0.3", mid.theta_c, "fig. 5"),
    ];
    render("Puckered cylinder (Cerda & Mahadevan 2005 §3)", &rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_vanishes_near_published_eps() {
        let ff = force_free_point();
        assert!(ff.kc.abs() < 1e-9);
        // paper: ε ≈ 0.48 (read from fig. 5 / text, 2 digits)
        assert!((ff.eps - 0.48).abs() < 0.01, "{ff:?}");
    }

    #[test]
    fn small_eps_matches_asymptotics() {
        for &eps in &[0.005, 0.01] {
            let s = solve_eps(eps).unwrap();
            let (th, kc, xi) = asymptotics(eps);
            assert!((s.eps - eps).abs() < 1e-9);
            // relative corrections are O(θ_c²) ~ O(ε^{4/3})
            let tol = 3.0 * th * th;
            assert!((s.theta_c / th - 1.0).abs() < tol, "{s:?} {th}");
            assert!((s.kc / kc - 1.0).abs() < tol, "{s:?} {kc}");
            assert!((s.xi / xi - 1.0).abs() < tol, "{s:?} {xi}");
        }
    }

    #[test]
    fn free_region_is_the_cnoidal_elastica() {
        // κ(s) from the ODE equals κ1 cn(√p s | κ1²/(4p)) (3.9) and obeys
        // κ̈ + (a² + κ²/2)κ = 0 with a² = b³k_c/B − ½ (3.8, 3.19).
        let s = solve_eps(0.3).unwrap();
        let m = s.kappa1 * s.kappa1 / (4.0 * s.p);
        assert!(m < 1.0);
        let p = s.p;
        let f = |_t: f64, y: &[f64; 2]| [y[1], -p * y[0].sin()];
        for i in 1..=5 {
            let si = s.s_c * i as f64 / 5.0;
            let y = numerics::rk4(&f, 0.0, [0.0, s.kappa1], si, 2000);
            let cn = s.kappa1 * numerics::jacobi_cn(p.sqrt() * si, m);
            assert!((y[1] - cn).abs() < 1e-8, "s={si}: {} vs {cn}", y[1]);
            // elastica residual via the pendulum: κ̈ = −p cos φ κ
            let kdd = -p * y[0].cos() * y[1];
            let res = kdd + (s.a2 + 0.5 * y[1] * y[1]) * y[1];
            assert!(res.abs() < 1e-8 * p, "elastica residual {res}");
        }
    }

    #[test]
    fn geometry_closes_on_the_drum() {
        // Rebuild the free curve with RK45 and check that it lands on the
        // drum point b(sin θ_c, −cos θ_c) tangentially with κ = 1/b.
        let s = solve_eps(0.4).unwrap();
        let p = s.p;
        let f = |_t: f64, y: &[f64; 4]| [y[1], -p * y[0].sin(), y[0].cos(), y[0].sin()];
        let y0 = -1.0 + s.xi;
        let r = numerics::rk45(&f, 0.0, [0.0, s.kappa1, 0.0, y0], s.s_c, 1e-12, 1e-14, |_, _| {});
        assert!((r.y[2] - s.theta_c.sin()).abs() < 1e-8);
        assert!((r.y[3] + s.theta_c.cos()).abs() < 1e-8);
        assert!((r.y[0] - s.theta_c).abs() < 1e-8);
        assert!((r.y[1] - 1.0).abs() < 1e-7);
        // excess length equals π ε² (3.15)
        assert!((s.s_c - s.theta_c - PI * s.eps * s.eps).abs() < 1e-12);
    }

    #[test]
    fn free_curve_stays_inside_the_drum() {
        // Even at the force-free point (fold depth ≈ 1.83 b) the free region
        // stays strictly inside the drum and away from the opposite wall.
        let s = force_free_point();
        let p = s.p;
        let f = |_t: f64, y: &[f64; 4]| [y[1], -p * y[0].sin(), y[0].cos(), y[0].sin()];
        let mut rmax: f64 = 0.0;
        let mut inside = true;
        numerics::rk45(
            &f,
            0.0,
            [0.0, s.kappa1, 0.0, -1.0 + s.xi],
            s.s_c,
            1e-12,
            1e-14,
            |t, y| {
                let r = (y[2] * y[2] + y[3] * y[3]).sqrt();
                if t < s.s_c * (1.0 - 1e-9) {
                    inside &= r < 1.0;
                    rmax = rmax.max(r);
                }
            },
        );
        assert!(inside, "free curve leaves the drum (r_max = {rmax})");
        assert!(s.xi < 2.0);
    }

    #[test]
    fn pressure_agrees_with_virtual_work() {
        // U = (B/b) Σ(ε)/2 at fixed R. Shrinking the drum by δb, the pressure
        // k_c on the contact arcs and the line forces χ = b k_c tan θ_c do
        // work, so −dU/db = 2 k_c (πR − s_c + b tan θ_c), i.e.
        // Σ/2 + (1+ε²)/(2ε) · dΣ/dε /2 = 2 K (π(1+ε²) − s_c + tan θ_c).
        for eps in [0.1, 0.3, 0.45] {
            let s = solve_eps(eps).unwrap();
            let h = 1e-4;
            let (p, m) = (solve_eps(eps + h).unwrap(), solve_eps(eps - h).unwrap());
            let du = 0.5 * (p.energy - m.energy) / (2.0 * h);
            let lhs = 0.5 * s.energy + du * (1.0 + eps * eps) / (2.0 * eps);
            let rhs = 2.0 * s.kc * (PI * (1.0 + eps * eps) - s.s_c + s.theta_c.tan());
            assert!((lhs / rhs - 1.0).abs() < 1e-5, "eps={eps}: {lhs} vs {rhs}");
        }
    }

    #[test]
    fn force_decreases_and_theta_increases_along_branch() {
        let br = branch(0.05, PI / 2.0, 40);
        assert_eq!(br.len(), 41);
        for w in br.windows(2) {
            assert!(w[1].eps > w[0].eps);
            assert!(w[1].kc < w[0].kc);
        }
    }
}
