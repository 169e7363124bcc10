//! The elastic loop (Tallinen thesis §2.3): a strip of length `l` bent half
//! round until its two ends are parallel and touch. Both ends are clamped at
//! the origin, the first with tangent `+x`, the last with tangent `−x`; the
//! energy is compared with `E = a BW / l`, `a = 18.33`
//! ([`crate::theory::elastic_loop`]).
//!
//! The minimisation starts from a teardrop `Θ(s) = −πs/l + c sin(2πs/l)`
//! (with `c` fixed by closure), not from the theoretical shape.

#![allow(clippy::needless_range_loop)]

use super::model::{End, Rod};
use super::solver::{self, NewtonOptions};
use super::terms::{self, V2};
use crate::theory::tables::{Row, render};
use std::f64::consts::PI;

/// Parameters (SI units).
#[derive(Clone, Debug)]
pub struct LoopParams {
    /// Strip length `l` (m).
    pub l: f64,
    /// Bending stiffness `B·W` (N·m²).
    pub bw: f64,
    /// Axial stiffness `E·A` (N).
    pub ea: f64,
    /// Number of segments.
    pub n_seg: usize,
}

impl Default for LoopParams {
    fn default() -> Self {
        let bw = 1e-4;
        Self {
            l: 0.1,
            bw,
            ea: 12.0 * bw / (1e-4f64).powi(2),
            n_seg: 200,
        }
    }
}

/// Results.
#[derive(Clone, Debug)]
pub struct LoopResult {
    /// Elastic energy (J).
    pub energy: f64,
    /// `a = E l / BW`.
    pub a: f64,
    /// Baseline `a` from [`crate::theory::elastic_loop::solve`].
    pub a_theory: f64,
    /// Tangent angle at the inflection point of the first half (deg).
    pub alpha_deg: f64,
    /// Arc position of that inflection point over `l`.
    pub b_over_l: f64,
    /// Loop depth (largest x) over `l`.
    pub depth_over_l: f64,
    /// Relative stretching energy (inextensibility check).
    pub stretch_fraction: f64,
    /// Node positions (m).
    pub shape: Vec<V2>,
    pub converged: bool,
    pub stable: bool,
}

fn teardrop(n_seg: usize, l: f64) -> Vec<V2> {
    let theta = |s: f64, c: f64| -PI * s + c * (2.0 * PI * s).sin();
    let closure = |c: f64| {
        let m = 2000;
        (0..m).map(|k| theta((k as f64 + 0.5) / m as f64, c).sin()).sum::<f64>() / m as f64
    };
    let (mut lo, mut hi) = (0.0, 2.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if closure(mid) < 0.0 { lo = mid } else { hi = mid }
    }
    let c = 0.5 * (lo + hi);
    let ds = l / n_seg as f64;
    let mut x = vec![[0.0, 0.0]];
    for i in 0..n_seg {
        let t = theta((i as f64 + 0.5) / n_seg as f64, c);
        let p = x[i];
        x.push([p[0] + ds * t.cos(), p[1] + ds * t.sin()]);
    }
    x
}

/// Minimise the loop.
pub fn run(p: &LoopParams) -> LoopResult {
    let rod = Rod::open(
        p.l,
        p.n_seg,
        p.bw,
        p.ea,
        End::Clamped {
            pos: [0.0, 0.0],
            angle: 0.0,
        },
        End::Clamped {
            pos: [0.0, 0.0],
            angle: PI,
        },
    );
    let mut x = teardrop(p.n_seg, p.l);
    let f = p.bw / (p.l * p.l);
    let opt = NewtonOptions::for_rod(&rod, f, p.l);
    let r = solver::minimize(&rod, &mut x, &opt);
    let e = r.energy.elastic();
    // inflection: first sign change of the hinge angle in the first half
    let n = x.len();
    let mut ang = Vec::new();
    for i in 1..n - 1 {
        ang.push(terms::turning_angle(
            terms::sub(x[i], x[i - 1]),
            terms::sub(x[i + 1], x[i]),
        ));
    }
    let ds = p.l / p.n_seg as f64;
    let mut b = f64::NAN;
    let mut alpha = f64::NAN;
    for k in 0..ang.len() / 2 {
        if ang[k] > 0.0 && ang[k + 1] <= 0.0 {
            // hinge k sits at node k+1, arc (k+1) ds
            let w = ang[k] / (ang[k] - ang[k + 1]);
            b = (k as f64 + 1.0 + w) * ds;
            // tangent angle of segment k+1 (between hinges k and k+1)
            let e = terms::sub(x[k + 2], x[k + 1]);
            alpha = e[1].atan2(e[0]);
            break;
        }
    }
    let depth = x.iter().map(|q| q[0]).fold(f64::MIN, f64::max);
    LoopResult {
        energy: e,
        a: e * p.l / p.bw,
        a_theory: crate::theory::elastic_loop::solve().a,
        alpha_deg: alpha.to_degrees(),
        b_over_l: b / p.l,
        depth_over_l: depth / p.l,
        stretch_fraction: r.energy.stretch / e,
        shape: x,
        converged: r.converged,
        stable: r.stable,
    }
}

/// Text report.
pub fn table(r: &LoopResult) -> String {
    let th = crate::theory::elastic_loop::solve();
    let sh = crate::theory::elastic_loop::integrate_shape(&th);
    let rows = vec![
        Row::new("a = E l / BW", r.a, r.a_theory, "theory::elastic_loop (18.33)"),
        Row::new("alpha (deg) at inflection", r.alpha_deg, th.alpha.to_degrees(), "27.54"),
        Row::new("b / l (inflection)", r.b_over_l, th.b_over_l, "0.163"),
        Row::new("loop depth / l", r.depth_over_l, sh.x_apex, "apex x"),
        Row::ours_only("stretch / bend energy", r.stretch_fraction, "inextensibility"),
    ];
    render("Planar rod: elastic loop (thesis 2.3)", &rows)
}
