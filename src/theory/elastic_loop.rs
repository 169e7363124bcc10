//! The elastic loop (Tallinen, thesis §2.3, eqs. 2.15–2.25).
//!
//! A strip of length `l` (width `L`, bending stiffness `κ` per unit width)
//! is bent half a turn until its two ends are parallel and touch. By mirror
//! symmetry about the middle plane only the half `0 < t < l/2` is solved.
//! `Θ(t)` is the tangent angle measured from the middle plane, `C = Θ′`.
//!
//! Re-derived equations (lengths in units of `l`):
//! * energy `E = ½ κ L ∫_0^l C² dt = κ L ∫_0^{l/2} C² dt` (2.15);
//! * boundary conditions `Θ(0) = 0`, `Θ(l/2) = −π/2`, and the symmetry
//!   (closure) constraint `∫_0^{l/2} sin Θ dt = 0` (2.16): end and apex both
//!   lie on the middle plane;
//! * Lagrangian `Θ′² + λ sin Θ`; its first integral (the thesis' eq. 2.19 has
//!   a slip, the correct form is) `Θ′² − λ sin Θ = C0²`;
//!   with `Θ′ = 0` at `Θ = α` one gets `λ = −C0²/sin α` and
//!   `C = ±C0 sqrt(1 − sin Θ / sin α)` (2.20), `+` for `t < b`, `−` for `t > b`;
//!   the shape ODE is `Θ″ = (λ/2) cos Θ = −C0² cos Θ /(2 sin α)`;
//! * with `G(Θ) = sqrt(sin α)/sqrt(sin α − sin Θ)` and `dt = G dΘ / C0`:
//!   - closure: `∫_0^α sin Θ G dΘ + ∫_{−π/2}^α sin Θ G dΘ = 0` → fixes `α`;
//!   - length: `C0 l = 2 [∫_0^α G dΘ + ∫_{−π/2}^α G dΘ]`;
//!   - inflection point: `b = (1/C0) ∫_0^α G dΘ`;
//!   - energy `E = a κ L / l` with `a = C0 l [∫_0^α G⁻¹ dΘ + ∫_{−π/2}^α G⁻¹ dΘ]`
//!     (using `C² dt = |C| |dΘ|`);
//!   - since `G⁻¹ = G − G sinΘ/sin α`, the closure condition makes the two
//!     integrals equal and gives the exact identity `a = (C0 l)²/2`.
//! * Elliptic form (substitution `1 + sin Θ = 2k² sin² ψ`,
//!   `k² = (1 + sin α)/2`, `Θ = 0 ↔ ψ = γ = arcsin sqrt(1/(1 + sin α))`):
//!   - `C0 l = 2 sqrt(2 sin α) [2K(k) − F(γ,k)]` (2.25, confirmed);
//!   - `a = C0 l · sqrt(2/ sin α) {4E(k) − 2E(γ,k) − (1 − sin α)[2K(k) − F(γ,k)]}`
//!     (2.22, confirmed);
//!   - closure (not printed in the thesis, derived here from
//!     `sin Θ = 2k² sin²ψ − 1`): `2K(k) − 4E(k) − F(γ,k) + 2E(γ,k) = 0`.
//!
//! The integrable `1/sqrt` singularity at `Θ = α` is removed by the
//! substitution `Θ = α − v²`.

use crate::theory::numerics::{self, GaussLegendre};
use crate::theory::tables::{Row, render};
use std::f64::consts::PI;

/// Solution of the elastic loop, nondimensionalised by the loop length `l`.
#[derive(Clone, Debug)]
pub struct ElasticLoop {
    /// Angle `α` (rad) at the inflection point `t = b`, where `C` changes sign.
    pub alpha: f64,
    /// Position of the inflection point, `b / l` (dimensionless).
    pub b_over_l: f64,
    /// End curvature times length, `C0 · l` (dimensionless).
    pub c0_l: f64,
    /// Energy prefactor `a` in `E = a κ L / l` (dimensionless).
    pub a: f64,
    /// Lagrange multiplier times `l²`, `λ l² = −(C0 l)²/ sin α`.
    pub lambda_l2: f64,
}

/// The four branch integrals for a trial `α` (rad).
/// Returns `(∫G, ∫ sinΘ G, ∫G⁻¹)` summed over both branches, and `∫_0^α G`.
fn branch_integrals(alpha: f64) -> ([f64; 3], f64) {
    let gl = GaussLegendre::new(24);
    let sa = alpha.sin();
    // ∫_{lo}^{α} h(Θ) G(Θ) dΘ with Θ = α − v², dΘ = −2v dv
    let integrate = |lo: f64, h: &dyn Fn(f64) -> f64| -> f64 {
        let vmax = (alpha - lo).sqrt();
        gl.integrate_composite(0.0, vmax, 8, |v| {
            let th = alpha - v * v;
            // sin α − sin Θ = 2 cos((α+Θ)/2) sin((α−Θ)/2), accurate near v = 0
            let d = 2.0 * (0.5 * (alpha + th)).cos() * (0.5 * v * v).sin();
            h(th) * sa.sqrt() * 2.0 * v / d.sqrt()
        })
    };
    let one = |_t: f64| 1.0;
    let sin = |t: f64| t.sin();
    // G⁻¹ = G (1 − sinΘ/sinα)
    let ginv = |t: f64| 1.0 - t.sin() / sa;
    let g1 = integrate(0.0, &one);
    let g2 = integrate(-PI / 2.0, &one);
    let s1 = integrate(0.0, &sin);
    let s2 = integrate(-PI / 2.0, &sin);
    let q1 = integrate(0.0, &ginv);
    let q2 = integrate(-PI / 2.0, &ginv);
    ([g1 + g2, s1 + s2, q1 + q2], g1)
}

/// Closure residual `∫_0^{l/2} sin Θ dt · C0` as a function of `α` (rad).
pub fn closure_residual(alpha: f64) -> f64 {
    branch_integrals(alpha).0[1]
}

/// Closure residual in elliptic-integral form,
/// `2K(k) − 4E(k) − F(γ,k) + 2E(γ,k)` (dimensionless), `α` in rad.
pub fn closure_residual_elliptic(alpha: f64) -> f64 {
    let sa = alpha.sin();
    let k = ((1.0 + sa) / 2.0).sqrt();
    let gamma = (1.0 / (1.0 + sa)).sqrt().asin();
    2.0 * numerics::ellip_k(k) - 4.0 * numerics::ellip_e_complete(k) - numerics::ellip_f(gamma, k)
        + 2.0 * numerics::ellip_e(gamma, k)
}

/// Solve the loop: find `α` from the closure condition, then `C0 l`, `b/l`, `a`.
pub fn solve() -> ElasticLoop {
    let alpha = numerics::brent(&closure_residual, 0.2, 1.2, 1e-14)
        .expect("closure residual must change sign on [0.2, 1.2] rad");
    let ([g, _, q], g1) = branch_integrals(alpha);
    let c0_l = 2.0 * g;
    ElasticLoop {
        alpha,
        b_over_l: g1 / c0_l,
        c0_l,
        a: c0_l * q,
        lambda_l2: -c0_l * c0_l / alpha.sin(),
    }
}

/// `(C0 l, a)` from the elliptic-integral closed forms (2.25) and (2.22),
/// evaluated at a given `α` (rad).
pub fn elliptic_forms(alpha: f64) -> (f64, f64) {
    let sa = alpha.sin();
    let k = ((1.0 + sa) / 2.0).sqrt();
    let gamma = (1.0 / (1.0 + sa)).sqrt().asin();
    let kk = numerics::ellip_k(k);
    let ee = numerics::ellip_e_complete(k);
    let fg = numerics::ellip_f(gamma, k);
    let eg = numerics::ellip_e(gamma, k);
    let c0_l = 2.0 * (2.0 * sa).sqrt() * (2.0 * kk - fg);
    let a = c0_l * (2.0 / sa).sqrt() * (4.0 * ee - 2.0 * eg - (1.0 - sa) * (2.0 * kk - fg));
    (c0_l, a)
}

/// Shape of the half loop from direct integration of the shape ODE.
#[derive(Clone, Debug)]
pub struct LoopShape {
    /// `Θ(l/2)` (rad); should be `−π/2`.
    pub theta_end: f64,
    /// `x(l/2)/l`, position of the apex along the middle plane.
    pub x_apex: f64,
    /// `y(l/2)/l`, apex distance from the middle plane; should be 0.
    pub y_apex: f64,
    /// `l ∫_0^{l/2} C² dt`, i.e. the energy prefactor `a` by direct quadrature.
    pub a_quadrature: f64,
    /// First `t/l` at which `C` changes sign (the inflection `b/l`).
    pub b_over_l: f64,
    /// Largest distance `y/l` of the strip from the middle plane.
    pub y_max: f64,
    /// Sampled half-loop points `(x/l, y/l)` from the end to the apex.
    pub points: Vec<(f64, f64)>,
}

/// Integrate `Θ″ = −C0² cos Θ/(2 sin α)`, `Θ(0) = 0`, `Θ′(0) = C0`,
/// `x′ = cos Θ`, `y′ = sin Θ`, `E′ = Θ′²` from `t = 0` to `l/2`
/// (lengths in units of `l`) with adaptive RK45.
pub fn integrate_shape(sol: &ElasticLoop) -> LoopShape {
    let c0 = sol.c0_l;
    let sa = sol.alpha.sin();
    let f = |_t: f64, y: &[f64; 5]| {
        [
            y[1],
            -c0 * c0 * y[0].cos() / (2.0 * sa),
            y[0].cos(),
            y[0].sin(),
            y[1] * y[1],
        ]
    };
    let mut points = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    let mut b = f64::NAN;
    let mut ymax: f64 = 0.0;
    let res = numerics::rk45(&f, 0.0, [0.0, c0, 0.0, 0.0, 0.0], 0.5, 1e-12, 1e-14, |t, y| {
        points.push((y[2], y[3]));
        ymax = ymax.max(y[3]);
        if let Some((tp, cp)) = prev
            && b.is_nan()
            && cp > 0.0
            && y[1] <= 0.0
        {
            b = tp + (t - tp) * cp / (cp - y[1]);
        }
        prev = Some((t, y[1]));
    });
    LoopShape {
        theta_end: res.y[0],
        x_apex: res.y[2],
        y_apex: res.y[3],
        a_quadrature: res.y[4],
        b_over_l: b,
        y_max: ymax,
        points,
    }
}

/// Comparison table: our loop constants vs the thesis (eq. 2.20–2.21).
pub fn table() -> String {
    let s = solve();
    let shape = integrate_shape(&s);
    let (c0e, ae) = elliptic_forms(s.alpha);
    let rows = vec![
        Row::new(
            "alpha (deg)",
            s.alpha.to_degrees(),
            27.54,
            "inflection angle, closure of eq. 2.16",
        ),
        Row::new("b / l", s.b_over_l, 0.163, "inflection position"),
        Row::new("C0 * l", s.c0_l, 6.05, "end curvature"),
        Row::new("a  (E = a kappa L / l)", s.a, 18.33, "eq. 2.21"),
        Row::ours_only("lambda * l^2", s.lambda_l2, "multiplier, = -(C0 l)^2/sin a"),
        Row::ours_only("C0 * l, elliptic form (2.25)", c0e, "independent check"),
        Row::ours_only("a, elliptic form (2.22)", ae, "independent check"),
        Row::ours_only("a, quadrature of int C^2 on ODE shape", shape.a_quadrature, "check"),
        Row::ours_only("Theta(l/2) + pi/2 (rad)", shape.theta_end + PI / 2.0, "should be 0"),
        Row::ours_only("y(l/2)/l (apex off mid-plane)", shape.y_apex, "should be 0"),
        Row::ours_only("x(l/2)/l (apex distance)", shape.x_apex, "loop depth"),
        Row::ours_only("max y / l (half-height)", shape.y_max, "loop half-height"),
    ];
    render("Elastic loop (thesis §2.3)", &rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_published_constants() {
        let s = solve();
        // thesis: α ≈ 27.54°, b ≈ 0.163 l, C0 ≈ 6.05/l, a ≈ 18.33
        assert!((s.alpha.to_degrees() - 27.54).abs() < 0.01, "{s:?}");
        assert!((s.b_over_l - 0.163).abs() < 5e-4, "{s:?}");
        // 6.0553 is printed as "6.05" (truncated, not rounded): allow 6e-3
        assert!((s.c0_l - 6.05).abs() < 6e-3, "{s:?}");
        assert!((s.a - 18.33).abs() < 5e-3, "{s:?}");
    }

    #[test]
    fn ode_shape_closes_and_reproduces_energy() {
        let s = solve();
        let sh = integrate_shape(&s);
        assert!((sh.theta_end + PI / 2.0).abs() < 1e-7, "{}", sh.theta_end);
        assert!(sh.y_apex.abs() < 1e-7, "{}", sh.y_apex);
        assert!((sh.a_quadrature - s.a).abs() < 1e-6 * s.a);
        assert!((sh.b_over_l - s.b_over_l).abs() < 1e-6);
        // the strip never crosses the middle plane before the apex
        assert!(sh.points.iter().skip(1).all(|&(_, y)| y > -1e-9));
    }

    #[test]
    fn energy_identity_a_equals_half_c0l_squared() {
        // a − (C0 l)²/2 = −(C0 l/ sin α)·∫ sinΘ G dΘ, i.e. zero exactly when
        // the closure condition holds (derived in REPORT.md).
        let s = solve();
        assert!((s.a - 0.5 * s.c0_l * s.c0_l).abs() < 1e-9);
        let off = s.alpha + 0.05;
        let ([g, _, q], _) = branch_integrals(off);
        assert!((2.0 * g * q - 0.5 * (2.0 * g).powi(2)).abs() > 1e-3);
    }

    #[test]
    fn elliptic_forms_agree() {
        let s = solve();
        let (c0, a) = elliptic_forms(s.alpha);
        assert!((c0 - s.c0_l).abs() < 1e-9, "{c0} vs {}", s.c0_l);
        assert!((a - s.a).abs() < 1e-8, "{a} vs {}", s.a);
        assert!(closure_residual_elliptic(s.alpha).abs() < 1e-10);
        // and the elliptic closure has its root at the same α
        let a2 = numerics::brent(&closure_residual_elliptic, 0.2, 1.2, 1e-14).unwrap();
        assert!((a2 - s.alpha).abs() < 1e-10);
    }
}
