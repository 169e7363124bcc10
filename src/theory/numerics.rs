//! Small, dependency-free numerical toolbox used by the theory baselines.
//!
//! Everything here is dimension-agnostic: the callers decide the units.
//! Contents:
//! * quadrature: Gauss–Legendre (nodes computed by Newton iteration on
//!   the Legendre polynomials, any order), composite Gauss–Legendre and
//!   adaptive Simpson;
//! * ODE integration: classical fixed-step RK4 and adaptive Dormand–Prince
//!   RK45 on fixed-size state vectors `[f64; N]`;
//! * scalar root finding: bisection and Brent's method, plus a bracket scanner;
//! * scalar minimisation: Brent's parabolic/golden-section method;
//! * nonlinear systems: damped Newton with a finite-difference Jacobian and
//!   Gaussian elimination with partial pivoting (used for shooting);
//! * special functions: incomplete/complete elliptic integrals of the first
//!   and second kind, and the Jacobi amplitude / `cn` function.

use std::f64::consts::PI;

// ---------------------------------------------------------------------------
// Quadrature
// ---------------------------------------------------------------------------

/// Gauss–Legendre nodes and weights on `[-1, 1]` for `n` points
/// (dimensionless). Nodes are computed by Newton iteration on `P_n`.
pub fn gauss_legendre_nodes(n: usize) -> (Vec<f64>, Vec<f64>) {
    assert!(n >= 1, "need at least one node");
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    let m = n.div_ceil(2);
    for i in 0..m {
        // Tricomi initial guess.
        let mut z = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let mut p0 = 1.0;
            let mut p1 = 0.0;
            for j in 0..n {
                let p2 = p1;
                p1 = p0;
                p0 = ((2.0 * j as f64 + 1.0) * z * p1 - j as f64 * p2) / (j as f64 + 1.0);
            }
            // p0 = P_n(z), p1 = P_{n-1}(z)
            dp = n as f64 * (z * p0 - p1) / (z * z - 1.0);
            let dz = p0 / dp;
            z -= dz;
            if dz.abs() < 1e-15 {
                break;
            }
        }
        x[i] = -z;
        x[n - 1 - i] = z;
        let wi = 2.0 / ((1.0 - z * z) * dp * dp);
        w[i] = wi;
        w[n - 1 - i] = wi;
    }
    (x, w)
}

/// Reusable Gauss–Legendre rule of fixed order.
#[derive(Clone, Debug)]
pub struct GaussLegendre {
    nodes: Vec<f64>,
    weights: Vec<f64>,
}

impl GaussLegendre {
    /// Rule with `n` nodes (exact for polynomials of degree `2n-1`).
    pub fn new(n: usize) -> Self {
        let (nodes, weights) = gauss_legendre_nodes(n);
        Self { nodes, weights }
    }

    /// `∫_a^b f(x) dx` with one application of the rule.
    pub fn integrate<F: FnMut(f64) -> f64>(&self, a: f64, b: f64, mut f: F) -> f64 {
        let h = 0.5 * (b - a);
        let c = 0.5 * (b + a);
        let mut s = 0.0;
        for (xi, wi) in self.nodes.iter().zip(&self.weights) {
            s += wi * f(c + h * xi);
        }
        s * h
    }

    /// `∫_a^b f(x) dx` with the rule applied on `panels` equal sub-intervals.
    pub fn integrate_composite<F: FnMut(f64) -> f64>(&self, a: f64, b: f64, panels: usize, mut f: F) -> f64 {
        let panels = panels.max(1);
        let h = (b - a) / panels as f64;
        (0..panels)
            .map(|k| {
                let lo = a + k as f64 * h;
                self.integrate(lo, lo + h, &mut f)
            })
            .sum()
    }
}

/// Adaptive Simpson quadrature of `f` on `[a, b]` to absolute tolerance `tol`.
pub fn adaptive_simpson<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64, tol: f64) -> f64 {
    /// `(a, b)` interval and `[f(a), f(m), f(b)]` samples.
    fn rec<F: Fn(f64) -> f64>(f: &F, ab: (f64, f64), fs: [f64; 3], whole: f64, tol: f64, depth: u32) -> f64 {
        let (a, b) = ab;
        let [fa, fm, fb] = fs;
        let m = 0.5 * (a + b);
        let flm = f(0.5 * (a + m));
        let frm = f(0.5 * (m + b));
        let left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
        let right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
        let delta = left + right - whole;
        if depth == 0 || delta.abs() <= 15.0 * tol {
            left + right + delta / 15.0
        } else {
            rec(f, (a, m), [fa, flm, fm], left, 0.5 * tol, depth - 1)
                + rec(f, (m, b), [fm, frm, fb], right, 0.5 * tol, depth - 1)
        }
    }
    let fa = f(a);
    let fb = f(b);
    let fm = f(0.5 * (a + b));
    let whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
    rec(f, (a, b), [fa, fm, fb], whole, tol, 40)
}

// ---------------------------------------------------------------------------
// ODE integration
// ---------------------------------------------------------------------------

fn axpy<const N: usize>(y: &[f64; N], a: f64, k: &[f64; N]) -> [f64; N] {
    let mut r = *y;
    for i in 0..N {
        r[i] += a * k[i];
    }
    r
}

/// One classical RK4 step of `y' = f(t, y)` with step `h`.
pub fn rk4_step<const N: usize, F: Fn(f64, &[f64; N]) -> [f64; N]>(f: &F, t: f64, y: &[f64; N], h: f64) -> [f64; N] {
    let k1 = f(t, y);
    let k2 = f(t + 0.5 * h, &axpy(y, 0.5 * h, &k1));
    let k3 = f(t + 0.5 * h, &axpy(y, 0.5 * h, &k2));
    let k4 = f(t + h, &axpy(y, h, &k3));
    let mut r = *y;
    for i in 0..N {
        r[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    r
}

/// Integrate `y' = f(t, y)` from `t0` to `t1` with `steps` RK4 steps.
pub fn rk4<const N: usize, F: Fn(f64, &[f64; N]) -> [f64; N]>(
    f: &F,
    t0: f64,
    y0: [f64; N],
    t1: f64,
    steps: usize,
) -> [f64; N] {
    let steps = steps.max(1);
    let h = (t1 - t0) / steps as f64;
    let mut y = y0;
    for i in 0..steps {
        y = rk4_step(f, t0 + i as f64 * h, &y, h);
    }
    y
}

/// Result of an adaptive integration.
#[derive(Clone, Debug)]
pub struct OdeResult<const N: usize> {
    /// State at the final time.
    pub y: [f64; N],
    /// Number of accepted steps.
    pub accepted: usize,
    /// Number of rejected steps.
    pub rejected: usize,
}

/// Adaptive Dormand–Prince 5(4) integration of `y' = f(t, y)` from `t0` to
/// `t1` (either direction) with mixed tolerance `atol + rtol·|y|`.
/// `observer(t, y)` is called after every accepted step (and at `t0`).
/// Panics if more than 1 000 000 steps are needed.
pub fn rk45<const N: usize, F, O>(
    f: &F,
    t0: f64,
    y0: [f64; N],
    t1: f64,
    rtol: f64,
    atol: f64,
    mut observer: O,
) -> OdeResult<N>
where
    F: Fn(f64, &[f64; N]) -> [f64; N],
    O: FnMut(f64, &[f64; N]),
{
    const C2: f64 = 1.0 / 5.0;
    const C3: f64 = 3.0 / 10.0;
    const C4: f64 = 4.0 / 5.0;
    const C5: f64 = 8.0 / 9.0;
    const A21: f64 = 1.0 / 5.0;
    const A31: f64 = 3.0 / 40.0;
    const A32: f64 = 9.0 / 40.0;
    const A41: f64 = 44.0 / 45.0;
    const A42: f64 = -56.0 / 15.0;
    const A43: f64 = 32.0 / 9.0;
    const A51: f64 = 19372.0 / 6561.0;
    const A52: f64 = -25360.0 / 2187.0;
    const A53: f64 = 64448.0 / 6561.0;
    const A54: f64 = -212.0 / 729.0;
    const A61: f64 = 9017.0 / 3168.0;
    const A62: f64 = -355.0 / 33.0;
    const A63: f64 = 46732.0 / 5247.0;
    const A64: f64 = 49.0 / 176.0;
    const A65: f64 = -5103.0 / 18656.0;
    const B1: f64 = 35.0 / 384.0;
    const B3: f64 = 500.0 / 1113.0;
    const B4: f64 = 125.0 / 192.0;
    const B5: f64 = -2187.0 / 6784.0;
    const B6: f64 = 11.0 / 84.0;
    // error coefficients b - b*
    const E1: f64 = 71.0 / 57600.0;
    const E3: f64 = -71.0 / 16695.0;
    const E4: f64 = 71.0 / 1920.0;
    const E5: f64 = -17253.0 / 339200.0;
    const E6: f64 = 22.0 / 525.0;
    const E7: f64 = -1.0 / 40.0;

    let span = t1 - t0;
    let dir = if span >= 0.0 { 1.0 } else { -1.0 };
    let mut t = t0;
    let mut y = y0;
    observer(t, &y);
    let mut res = OdeResult {
        y,
        accepted: 0,
        rejected: 0,
    };
    if span == 0.0 {
        return res;
    }
    let mut h = dir * (span.abs() * 1e-3).max(1e-12);
    let mut k1 = f(t, &y);
    loop {
        if (t1 - t) * dir <= 0.0 {
            break;
        }
        assert!(res.accepted + res.rejected < 1_000_000, "rk45: too many steps");
        let last = (t + h - t1) * dir >= 0.0;
        if last {
            h = t1 - t;
        }
        let mut tmp = [0.0; N];
        for i in 0..N {
            tmp[i] = y[i] + h * A21 * k1[i];
        }
        let k2 = f(t + C2 * h, &tmp);
        for i in 0..N {
            tmp[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        let k3 = f(t + C3 * h, &tmp);
        for i in 0..N {
            tmp[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        let k4 = f(t + C4 * h, &tmp);
        for i in 0..N {
            tmp[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        let k5 = f(t + C5 * h, &tmp);
        for i in 0..N {
            tmp[i] = y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        let k6 = f(t + h, &tmp);
        let mut ynew = [0.0; N];
        for i in 0..N {
            ynew[i] = y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
        }
        let k7 = f(t + h, &ynew);
        let mut err: f64 = 0.0;
        for i in 0..N {
            let e = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sc = atol + rtol * y[i].abs().max(ynew[i].abs());
            err = err.max((e / sc).abs());
        }
        if err <= 1.0 || h.abs() < 1e-14 * span.abs() {
            t = if last { t1 } else { t + h };
            y = ynew;
            k1 = k7;
            res.accepted += 1;
            observer(t, &y);
            if last {
                break;
            }
            let fac = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            h *= fac;
        } else {
            res.rejected += 1;
            h *= (0.9 * err.powf(-0.2)).clamp(0.1, 0.9);
        }
    }
    res.y = y;
    res
}

// ---------------------------------------------------------------------------
// Root finding and minimisation
// ---------------------------------------------------------------------------

/// Bisection for `f(x) = 0` on a sign-changing bracket `[a, b]`.
/// Returns `None` if `f(a)` and `f(b)` have the same sign.
pub fn bisect<F: Fn(f64) -> f64>(f: &F, mut a: f64, mut b: f64, xtol: f64) -> Option<f64> {
    let mut fa = f(a);
    let fb = f(b);
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if fa.signum() == fb.signum() {
        return None;
    }
    for _ in 0..300 {
        let m = 0.5 * (a + b);
        let fm = f(m);
        if fm == 0.0 || (b - a).abs() < xtol {
            return Some(m);
        }
        if fm.signum() == fa.signum() {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
    Some(0.5 * (a + b))
}

/// Brent's method for `f(x) = 0` on a sign-changing bracket `[a, b]`.
/// Returns `None` if the bracket does not change sign.
pub fn brent<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64, xtol: f64) -> Option<f64> {
    let (mut a, mut b) = (a, b);
    let mut fa = f(a);
    let mut fb = f(b);
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if fa.signum() == fb.signum() {
        return None;
    }
    let mut c = a;
    let mut fc = fa;
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if fb.signum() == fc.signum() {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * xtol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            return Some(b);
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            let min1 = 3.0 * xm * q - (tol1 * q).abs();
            let min2 = (e * q).abs();
            if 2.0 * p < min1.min(min2) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        if d.abs() > tol1 {
            b += d;
        } else {
            b += tol1 * xm.signum();
        }
        fb = f(b);
    }
    Some(b)
}

/// Scan `[a, b]` with `n` equal cells and return every cell `[x_i, x_{i+1}]`
/// on which `f` changes sign (finite values only). Poles also show up as
/// sign changes; callers must verify `|f(root)|` afterwards.
pub fn scan_brackets<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64, n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let h = (b - a) / n as f64;
    let mut x0 = a;
    let mut f0 = f(a);
    for i in 1..=n {
        let x1 = a + i as f64 * h;
        let f1 = f(x1);
        if f0.is_finite() && f1.is_finite() && f0.signum() != f1.signum() {
            out.push((x0, x1));
        }
        x0 = x1;
        f0 = f1;
    }
    out
}

/// Brent minimisation (golden section + parabolic steps) of `f` on `[a, b]`.
/// Returns `(x_min, f(x_min))`.
pub fn minimize_brent<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64, xtol: f64) -> (f64, f64) {
    let golden = 0.5 * (3.0 - 5f64.sqrt());
    let (mut a, mut b) = (a.min(b), a.max(b));
    let mut x = a + golden * (b - a);
    let (mut w, mut v) = (x, x);
    let mut fx = f(x);
    let (mut fw, mut fv) = (fx, fx);
    let mut d: f64 = 0.0;
    let mut e: f64 = 0.0;
    for _ in 0..500 {
        let xm = 0.5 * (a + b);
        let tol1 = xtol * 0.5 + 1e-14 * x.abs();
        let tol2 = 2.0 * tol1;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut use_golden = true;
        if e.abs() > tol1 {
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let etemp = e;
            e = d;
            if p.abs() < (0.5 * q * etemp).abs() && p > q * (a - x) && p < q * (b - x) {
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1 * (xm - x).signum();
                }
                use_golden = false;
            }
        }
        if use_golden {
            e = if x >= xm { a - x } else { b - x };
            d = golden * e;
        }
        let u = if d.abs() >= tol1 { x + d } else { x + tol1 * d.signum() };
        let fu = f(u);
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            v = w;
            fv = fw;
            w = x;
            fw = fx;
            x = u;
            fx = fu;
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                v = w;
                fv = fw;
                w = u;
                fw = fu;
            } else if fu <= fv || v == x || v == w {
                v = u;
                fv = fu;
            }
        }
    }
    (x, fx)
}

// ---------------------------------------------------------------------------
// Nonlinear systems (shooting)
// ---------------------------------------------------------------------------

/// Solve the dense linear system `A x = b` (Gaussian elimination with
/// partial pivoting). Returns `None` if `A` is numerically singular.
pub fn solve_linear<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    for col in 0..N {
        let piv = (col..N).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..N {
            let m = a[row][col] / a[col][col];
            if m != 0.0 {
                let pivot_row = a[col];
                for (v, p) in a[row].iter_mut().zip(pivot_row.iter()).skip(col) {
                    *v -= m * p;
                }
                b[row] -= m * b[col];
            }
        }
    }
    let mut x = [0.0; N];
    for i in (0..N).rev() {
        let mut s = b[i];
        for k in i + 1..N {
            s -= a[i][k] * x[k];
        }
        x[i] = s / a[i][i];
    }
    if x.iter().all(|v| v.is_finite()) { Some(x) } else { None }
}

/// Outcome of a Newton solve.
#[derive(Clone, Debug)]
pub struct NewtonResult<const N: usize> {
    /// Final iterate.
    pub x: [f64; N],
    /// Max-norm of the residual at `x`.
    pub residual: f64,
    /// Iterations used.
    pub iterations: usize,
    /// Whether `residual <= ftol` was reached.
    pub converged: bool,
}

fn max_norm<const N: usize>(v: &[f64; N]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

/// Damped Newton iteration for `F(x) = 0`, `F: R^N → R^N`, with a
/// forward-difference Jacobian (relative step `1e-7`, floored by `scale`)
/// and backtracking on the residual max-norm. A residual containing
/// non-finite values is treated as infinitely bad, so the line search also
/// backs away from regions where the residual is undefined.
pub fn newton<const N: usize, F: Fn(&[f64; N]) -> [f64; N]>(
    f: &F,
    x0: [f64; N],
    scale: [f64; N],
    ftol: f64,
    max_iter: usize,
) -> NewtonResult<N> {
    let norm = |r: &[f64; N]| {
        if r.iter().all(|v| v.is_finite()) {
            max_norm(r)
        } else {
            f64::INFINITY
        }
    };
    let mut x = x0;
    let mut r = f(&x);
    let mut rn = norm(&r);
    let mut it = 0;
    while it < max_iter && rn > ftol && rn.is_finite() {
        it += 1;
        let mut jac = [[0.0; N]; N];
        for j in 0..N {
            let hj = 1e-7 * x[j].abs().max(scale[j]);
            let mut xp = x;
            xp[j] += hj;
            let rp = f(&xp);
            for i in 0..N {
                jac[i][j] = (rp[i] - r[i]) / hj;
            }
        }
        let mut rhs = r;
        for v in rhs.iter_mut() {
            *v = -*v;
        }
        let Some(dx) = solve_linear(jac, rhs) else {
            break;
        };
        let mut lam = 1.0;
        let mut improved = false;
        for _ in 0..30 {
            let mut xt = x;
            for i in 0..N {
                xt[i] += lam * dx[i];
            }
            let rt = f(&xt);
            let rtn = norm(&rt);
            if rtn < rn {
                x = xt;
                r = rt;
                rn = rtn;
                improved = true;
                break;
            }
            lam *= 0.5;
        }
        if !improved {
            break;
        }
    }
    NewtonResult {
        x,
        residual: rn,
        iterations: it,
        converged: rn <= ftol,
    }
}

// ---------------------------------------------------------------------------
// Special functions
// ---------------------------------------------------------------------------

fn gl32() -> GaussLegendre {
    // Recomputed per call (cheap: 16 Newton solves) to avoid any global state.
    GaussLegendre::new(32)
}

/// Incomplete elliptic integral of the first kind
/// `F(φ, k) = ∫_0^φ dθ / sqrt(1 − k² sin²θ)`, for `0 ≤ k < 1`
/// (composite 32-point Gauss–Legendre; accurate to ~1e-14 for `k ≤ 0.99`).
pub fn ellip_f(phi: f64, k: f64) -> f64 {
    let k2 = k * k;
    let panels = 4 + (phi.abs() * 4.0) as usize;
    gl32().integrate_composite(0.0, phi, panels, |t| 1.0 / (1.0 - k2 * t.sin().powi(2)).sqrt())
}

/// Incomplete elliptic integral of the second kind
/// `E(φ, k) = ∫_0^φ sqrt(1 − k² sin²θ) dθ`, for `0 ≤ k ≤ 1`.
pub fn ellip_e(phi: f64, k: f64) -> f64 {
    let k2 = k * k;
    let panels = 4 + (phi.abs() * 4.0) as usize;
    gl32().integrate_composite(0.0, phi, panels, |t| (1.0 - k2 * t.sin().powi(2)).max(0.0).sqrt())
}

/// Complete elliptic integral of the first kind `K(k) = F(π/2, k)`,
/// by the arithmetic–geometric mean (`0 ≤ k < 1`).
pub fn ellip_k(k: f64) -> f64 {
    let mut a = 1.0;
    let mut g = (1.0 - k * k).sqrt();
    for _ in 0..60 {
        let an = 0.5 * (a + g);
        g = (a * g).sqrt();
        a = an;
        if (a - g).abs() < 1e-16 * a {
            break;
        }
    }
    PI / (2.0 * a)
}

/// Complete elliptic integral of the second kind `E(k) = E(π/2, k)`.
pub fn ellip_e_complete(k: f64) -> f64 {
    ellip_e(PI / 2.0, k)
}

/// Jacobi amplitude `am(u | m)` (parameter `m = k²`, `0 ≤ m < 1`):
/// the `φ` with `F(φ, sqrt m) = u`, found by Brent's method.
pub fn jacobi_am(u: f64, m: f64) -> f64 {
    let k = m.sqrt();
    let kq = ellip_k(k);
    // reduce u to [0, 2K) periods of φ ∈ [0, π)
    let periods = (u / (2.0 * kq)).floor();
    let ur = u - periods * 2.0 * kq;
    let phi = brent(&|p: f64| ellip_f(p, k) - ur, 0.0, PI, 1e-15).unwrap_or(0.0);
    phi + periods * PI
}

/// Jacobi elliptic function `cn(u | m) = cos am(u | m)` (`0 ≤ m < 1`).
pub fn jacobi_cn(u: f64, m: f64) -> f64 {
    jacobi_am(u, m).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_polynomial_exactness() {
        let gl = GaussLegendre::new(5);
        // exact for degree 9
        let v = gl.integrate(-1.0, 2.0, |x| x.powi(9) - 3.0 * x.powi(4));
        let exact = (2f64.powi(10) - 1.0) / 10.0 - 3.0 * (2f64.powi(5) + 1.0) / 5.0;
        assert!((v - exact).abs() < 1e-11, "{v} vs {exact}");
    }

    #[test]
    fn simpson_and_gl_agree_on_smooth_integral() {
        let a = adaptive_simpson(&|x: f64| x.sin().exp(), 0.0, 3.0, 1e-12);
        let b = GaussLegendre::new(20).integrate_composite(0.0, 3.0, 4, |x| x.sin().exp());
        assert!((a - b).abs() < 1e-10, "{a} vs {b}");
    }

    #[test]
    fn rk4_and_rk45_harmonic_oscillator() {
        let f = |_t: f64, y: &[f64; 2]| [y[1], -y[0]];
        let y = rk4(&f, 0.0, [1.0, 0.0], 10.0, 2000);
        assert!((y[0] - 10f64.cos()).abs() < 1e-9);
        let r = rk45(&f, 0.0, [1.0, 0.0], 10.0, 1e-11, 1e-13, |_, _| {});
        assert!((r.y[0] - 10f64.cos()).abs() < 1e-9, "{:?}", r.y);
        let back = rk45(&f, 10.0, r.y, 0.0, 1e-11, 1e-13, |_, _| {});
        assert!((back.y[0] - 1.0).abs() < 1e-8);
    }

    #[test]
    fn roots_and_minimum() {
        let f = |x: f64| x * x * x - 2.0 * x - 5.0;
        let r1 = brent(&f, 2.0, 3.0, 1e-14).unwrap();
        let r2 = bisect(&f, 2.0, 3.0, 1e-13).unwrap();
        assert!((r1 - 2.094_551_481_542_326_5).abs() < 1e-12);
        assert!((r1 - r2).abs() < 1e-11);
        assert!(brent(&f, 3.0, 4.0, 1e-12).is_none());
        let (xm, _) = minimize_brent(&|x: f64| (x - 1.3).powi(2) + 0.5, -4.0, 7.0, 1e-10);
        assert!((xm - 1.3).abs() < 1e-7);
    }

    #[test]
    fn newton_two_unknowns() {
        let f = |x: &[f64; 2]| [x[0] * x[0] + x[1] * x[1] - 4.0, x[0] * x[1] - 1.0];
        let r = newton(&f, [2.0, 0.3], [1.0, 1.0], 1e-13, 50);
        assert!(r.converged);
        assert!((r.x[0] * r.x[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn elliptic_integrals_known_values() {
        // K(1/sqrt2) = Γ(1/4)²/(4 sqrt(π)) = 1.854074677301372
        let k = std::f64::consts::FRAC_1_SQRT_2;
        assert!((ellip_k(k) - 1.854_074_677_301_372).abs() < 1e-13);
        assert!((ellip_f(PI / 2.0, k) - ellip_k(k)).abs() < 1e-13);
        // E(1/sqrt2) = 1.350643881047675
        assert!((ellip_e_complete(k) - 1.350_643_881_047_675).abs() < 1e-13);
        // Legendre relation E K' + E' K − K K' = π/2 at k = k' = 1/sqrt2
        let (kk, ee) = (ellip_k(k), ellip_e_complete(k));
        assert!((2.0 * ee * kk - kk * kk - PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn jacobi_cn_satisfies_pendulum() {
        // cn(u|0) = cos u; cn(K|m) = 0
        assert!((jacobi_cn(1.1, 0.0) - 1.1f64.cos()).abs() < 1e-12);
        let m: f64 = 0.6;
        assert!(jacobi_cn(ellip_k(m.sqrt()), m).abs() < 1e-10);
        // small-u expansion cn ≈ 1 − u²/2
        let u: f64 = 1e-3;
        assert!((jacobi_cn(u, m) - (1.0 - u * u / 2.0)).abs() < 1e-10);
    }
}
