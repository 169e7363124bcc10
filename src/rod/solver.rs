//! Energy minimiser: damped Newton with a Levenberg shift, Armijo
//! backtracking line search, a cap on the node displacement per step, and a
//! stability check that escapes saddle points along the lowest Hessian mode.
//!
//! * Each iteration solves `(H + σI) d = −g` with the banded Cholesky factor
//!   (PCG when self-contact couples distant nodes), `σ = 0` when `H` is
//!   positive definite and otherwise the smallest power-of-4 multiple of
//!   `1e-14·max diag H` that makes the band part positive definite.
//! * The step is scaled so no node moves more than `max_step`, then halved
//!   until the energy decreases (Armijo, `c = 1e-4`). When the energy change
//!   is within round-off the step is accepted if the force norm decreases.
//!   With self-contact on, a step that makes two segments cross is rejected.
//! * After convergence (`max |force| < gtol` on the free dofs) the band
//!   Hessian is factorised without shift. If that fails the state is a saddle
//!   (e.g. a straight strip beyond the Euler load, or a line contact longer
//!   than its buckling length): the lowest eigenvector is found by inverse
//!   iteration, the state is perturbed by `±escape_amplitude` along it (the
//!   sign with the lower energy first) and minimised again. This is what lets
//!   quasi-static continuation follow the loaded branch up to its loss of
//!   stability and then snap to the next branch.

#![allow(clippy::needless_range_loop)]

use super::linalg::{self, Hessian, SolveOutcome};
use super::model::{Energy, Rod};
use super::terms::V2;

/// Options of [`minimize`].
#[derive(Clone, Copy, Debug)]
pub struct NewtonOptions {
    /// Convergence: largest force component on a free dof (N).
    pub gtol: f64,
    /// Maximum Newton iterations per minimisation.
    pub max_iter: usize,
    /// Largest node displacement per iteration (m).
    pub max_step: f64,
    /// Check the Hessian at convergence and escape saddles.
    pub stability: bool,
    /// Size of the perturbation along the unstable mode (m, max node displacement).
    pub escape_amplitude: f64,
    /// How many saddle escapes one call may perform.
    pub max_escapes: usize,
}

impl NewtonOptions {
    /// Reasonable defaults for a problem with force scale `f` (N) and length
    /// scale `l` (m).
    pub fn new(f: f64, l: f64) -> Self {
        Self {
            gtol: 1e-9 * f,
            max_iter: 400,
            max_step: 0.05 * l,
            stability: true,
            escape_amplitude: 0.01 * l,
            max_escapes: 6,
        }
    }
}

impl NewtonOptions {
    /// Defaults for `rod` with force scale `f` (N) and length scale `l` (m);
    /// `gtol` is raised to the round-off floor of the stiffest spring,
    /// `20 · (EA/l0_min) · l · ε_mach`, when that is larger than `1e-9 f`.
    pub fn for_rod(rod: &Rod, f: f64, l: f64) -> Self {
        let mut o = Self::new(f, l);
        let lmin = rod.rest.iter().copied().fold(f64::MAX, f64::min);
        let floor = 20.0 * rod.ea / lmin * l * f64::EPSILON;
        o.gtol = o.gtol.max(floor);
        o
    }
}

/// Result of [`minimize`].
#[derive(Clone, Copy, Debug)]
pub struct MinResult {
    pub converged: bool,
    pub iterations: usize,
    pub energy: Energy,
    /// Final largest free force component (N).
    pub gnorm: f64,
    /// Number of saddle escapes performed.
    pub escapes: usize,
    /// The band Hessian is positive definite at the final state.
    pub stable: bool,
}

fn free_gnorm(rod: &Rod, g: &[f64]) -> f64 {
    let mut m: f64 = 0.0;
    for i in 0..rod.n_nodes() {
        if !rod.is_fixed(i) {
            m = m.max(g[2 * i].abs()).max(g[2 * i + 1].abs());
        }
    }
    m
}

fn to_band(rod: &Rod, g: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; g.len()];
    for i in 0..rod.n_nodes() {
        if !rod.is_fixed(i) {
            let p = rod.pos(i);
            out[2 * p] = g[2 * i];
            out[2 * p + 1] = g[2 * i + 1];
        }
    }
    out
}

fn from_band(rod: &Rod, d: &[f64]) -> Vec<V2> {
    (0..rod.n_nodes())
        .map(|i| {
            if rod.is_fixed(i) {
                [0.0, 0.0]
            } else {
                let p = rod.pos(i);
                [d[2 * p], d[2 * p + 1]]
            }
        })
        .collect()
}

/// Minimise the energy of `rod` starting from `x` (overwritten).
pub fn minimize(rod: &Rod, x: &mut [V2], opt: &NewtonOptions) -> MinResult {
    rod.apply_ends(x);
    let mut res = newton(rod, x, opt);
    if !opt.stability || !res.converged {
        return res;
    }
    let mut escapes_left = opt.max_escapes;
    loop {
        let mut h = Hessian::new(0, 0);
        let mut g = vec![0.0; 2 * x.len()];
        rod.eval(x, Some(&mut g), Some(&mut h));
        let (shift, l) = linalg::pd_shift(&h);
        if shift == 0.0 {
            res.stable = true;
            return res;
        }
        res.stable = false;
        if escapes_left == 0 {
            return res;
        }
        escapes_left -= 1;
        // deterministic, non-symmetric start vector
        let n = g.len();
        let start: Vec<f64> = (0..n)
            .map(|i| ((i as f64 + 0.5) * 0.7548776662).fract() - 0.5)
            .collect();
        let (_lam, v) = linalg::lowest_eigenpair(&h, shift, &l, &start, 60);
        let mut dv = from_band(rod, &v);
        let m = dv.iter().map(|d| d[0].hypot(d[1])).fold(0.0, f64::max);
        if m == 0.0 {
            return res;
        }
        dv.iter_mut().for_each(|d| {
            d[0] /= m;
            d[1] /= m;
        });
        let e0 = res.energy.total();
        let a = opt.escape_amplitude;
        let trial = |s: f64| -> Vec<V2> {
            x.iter()
                .zip(&dv)
                .map(|(p, d)| [p[0] + s * a * d[0], p[1] + s * a * d[1]])
                .collect()
        };
        let (xp, xm) = (trial(1.0), trial(-1.0));
        let ep = rod.eval(&xp, None, None).total();
        let em = rod.eval(&xm, None, None).total();
        let order = if ep <= em { [xp, xm] } else { [xm, xp] };
        let mut accepted = false;
        for mut xt in order {
            if rod.self_intersects(&xt) {
                continue;
            }
            let r = newton(rod, &mut xt, opt);
            if r.converged && r.energy.total() < e0 - 1e-14 * e0.abs().max(1e-300) {
                x.copy_from_slice(&xt);
                let it = res.iterations + r.iterations;
                res = r;
                res.iterations = it;
                res.escapes += 1;
                accepted = true;
                break;
            }
        }
        if !accepted {
            return res;
        }
    }
}

/// Plain damped Newton (no stability check).
pub fn newton(rod: &Rod, x: &mut [V2], opt: &NewtonOptions) -> MinResult {
    let n = x.len();
    let mut g = vec![0.0; 2 * n];
    let mut h = Hessian::new(0, 0);
    let mut en = rod.eval(x, Some(&mut g), Some(&mut h));
    let mut gn = free_gnorm(rod, &g);
    let mut it = 0;
    let mut gnew = vec![0.0; 2 * n];
    while gn > opt.gtol && it < opt.max_iter {
        it += 1;
        let rhs: Vec<f64> = to_band(rod, &g).iter().map(|v| -v).collect();
        let maxd = h.band.max_diag().max(1e-300);
        let mut shift = 0.0;
        let d = loop {
            match linalg::solve(&h, shift, &rhs) {
                SolveOutcome::Ok(d) => {
                    let gd: f64 = d.iter().zip(&rhs).map(|(a, b)| -a * b).sum();
                    if gd < 0.0 && d.iter().all(|v| v.is_finite()) {
                        break d;
                    }
                }
                SolveOutcome::BandIndefinite | SolveOutcome::NegativeCurvature => {}
            }
            shift = if shift == 0.0 { 1e-14 * maxd } else { shift * 4.0 };
            if shift > 1e3 * maxd {
                // give up: steepest descent
                break rhs.iter().map(|v| v / maxd).collect();
            }
        };
        let mut dx = from_band(rod, &d);
        let m = dx.iter().map(|d| d[0].hypot(d[1])).fold(0.0, f64::max);
        if m > opt.max_step {
            let s = opt.max_step / m;
            dx.iter_mut().for_each(|d| {
                d[0] *= s;
                d[1] *= s;
            });
        }
        let slope: f64 = dx
            .iter()
            .enumerate()
            .map(|(i, d)| d[0] * g[2 * i] + d[1] * g[2 * i + 1])
            .sum();
        let e0 = en.total();
        let mut alpha = 1.0;
        let mut accepted = false;
        let mut xt = x.to_vec();
        for _ in 0..40 {
            for i in 0..n {
                xt[i] = [x[i][0] + alpha * dx[i][0], x[i][1] + alpha * dx[i][1]];
            }
            if !rod.self_intersects(&xt) {
                let et = rod.eval(&xt, None, None).total();
                if et <= e0 + 1e-4 * alpha * slope {
                    accepted = true;
                    break;
                }
                // round-off regime: accept if the force decreases
                if (et - e0).abs() <= 1e-12 * e0.abs().max(1e-300) {
                    rod.eval(&xt, Some(&mut gnew), None);
                    if free_gnorm(rod, &gnew) < gn {
                        accepted = true;
                        break;
                    }
                }
            }
            alpha *= 0.5;
        }
        if !accepted {
            break;
        }
        x.copy_from_slice(&xt);
        en = rod.eval(x, Some(&mut g), Some(&mut h));
        gn = free_gnorm(rod, &g);
    }
    MinResult {
        converged: gn <= opt.gtol,
        iterations: it,
        energy: en,
        gnorm: gn,
        escapes: 0,
        stable: false,
    }
}

/// `∂E/∂x` at one node (N). At a fixed node this is the force the rod exerts
/// on its support (the support's reaction on the rod is its negative).
pub fn node_gradient(rod: &Rod, x: &[V2], node: usize) -> V2 {
    let mut g = vec![0.0; 2 * x.len()];
    rod.eval(x, Some(&mut g), None);
    [g[2 * node], g[2 * node + 1]]
}
