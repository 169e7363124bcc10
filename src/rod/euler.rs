//! Euler buckling of a clamped–clamped strip: the critical compressive
//! force of the discrete model against `4π² BW / L0²`, plus one
//! post-buckled state (which exercises the saddle escape of the solver).

#![allow(clippy::needless_range_loop)]

use super::linalg::Hessian;
use super::model::{End, Rod};
use super::solver::{self, NewtonOptions};
use super::terms::V2;
use crate::theory::tables::{Row, render};
use std::f64::consts::PI;

/// Parameters (SI units).
#[derive(Clone, Debug)]
pub struct EulerParams {
    /// Strip length (m).
    pub l0: f64,
    /// Bending stiffness `B·W` (N·m²).
    pub bw: f64,
    /// Axial stiffness `E·A` (N).
    pub ea: f64,
    /// Number of segments.
    pub n_seg: usize,
    /// End shortening of the post-buckling check, in units of `L0`.
    pub post_delta_over_l0: f64,
}

impl Default for EulerParams {
    fn default() -> Self {
        // B = 9e-4 N·m, W = 0.2 m, t = 120 µm (seed 002 table I, E = 5 GPa)
        let bw = 9e-4 * 0.2;
        Self {
            l0: 0.235,
            bw,
            ea: 12.0 * bw / (120e-6f64).powi(2),
            n_seg: 100,
            post_delta_over_l0: 1e-3,
        }
    }
}

/// Results.
#[derive(Clone, Debug)]
pub struct EulerResult {
    /// Critical force of the discrete model (N), from the loss of positive
    /// definiteness of the Hessian of the straight compressed strip.
    pub t_crit: f64,
    /// `4π² BW / L0²` (N).
    pub t_theory: f64,
    /// End shortening at the critical point (m).
    pub delta_crit: f64,
    /// Reaction `T` at the post-buckling shortening (N).
    pub t_post: f64,
    /// `dE/dΔ` by central differences at the same shortening (N).
    pub dedelta_post: f64,
    /// Midpoint deflection at the post-buckling shortening (m).
    pub mid_deflection: f64,
    /// Small-deflection theory `A = 2 sqrt(Δ L0)/π` (m).
    pub mid_deflection_theory: f64,
    /// Saddle escapes used to reach the buckled state.
    pub escapes: usize,
}

fn rod_at(p: &EulerParams, delta: f64) -> Rod {
    Rod::open(
        p.l0,
        p.n_seg,
        p.bw,
        p.ea,
        End::Clamped {
            pos: [0.0, 0.0],
            angle: 0.0,
        },
        End::Clamped {
            pos: [p.l0 - delta, 0.0],
            angle: 0.0,
        },
    )
}

fn straight(p: &EulerParams, delta: f64) -> Vec<V2> {
    (0..=p.n_seg)
        .map(|i| [(p.l0 - delta) * i as f64 / p.n_seg as f64, 0.0])
        .collect()
}

/// Compressive reaction at the right end, `T = −∂E/∂x_N` (N).
pub fn reaction(rod: &Rod, x: &[V2]) -> f64 {
    -solver::node_gradient(rod, x, x.len() - 1)[0]
}

/// Run the analysis.
pub fn run(p: &EulerParams) -> EulerResult {
    let t_theory = 4.0 * PI * PI * p.bw / (p.l0 * p.l0);
    let stable = |d: f64| {
        let rod = rod_at(p, d);
        let x = straight(p, d);
        let mut h = Hessian::new(0, 0);
        rod.eval(&x, None, Some(&mut h));
        h.band.cholesky(0.0).is_some()
    };
    // bracket: the straight strip carries T = EA Δ/L0
    let mut hi = 4.0 * t_theory * p.l0 / p.ea;
    while stable(hi) {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if stable(mid) { lo = mid } else { hi = mid }
    }
    let dc = 0.5 * (lo + hi);
    let t_crit = reaction(&rod_at(p, dc), &straight(p, dc));
    // post-buckling: start from the straight (saddle) state and let the
    // stability check find the buckled branch
    let d = p.post_delta_over_l0 * p.l0;
    let opt = NewtonOptions::for_rod(&rod_at(p, 0.0), t_theory, p.l0);
    let solve = |d: f64, x0: &[V2]| {
        let rod = rod_at(p, d);
        let mut x = x0.to_vec();
        let r = solver::minimize(&rod, &mut x, &opt);
        (rod, x, r)
    };
    let (rod, x, r) = solve(d, &straight(p, d));
    let t_post = reaction(&rod, &x);
    let hd = 1e-3 * d;
    let (_, _, rp) = solve(d + hd, &x);
    let (_, _, rm) = solve(d - hd, &x);
    let dedelta_post = (rp.energy.total() - rm.energy.total()) / (2.0 * hd);
    let mid = x[p.n_seg / 2][1].abs();
    EulerResult {
        t_crit,
        t_theory,
        delta_crit: dc,
        t_post,
        dedelta_post,
        mid_deflection: mid,
        mid_deflection_theory: 2.0 * (d * p.l0).sqrt() / PI,
        escapes: r.escapes,
    }
}

/// Text report.
pub fn table(r: &EulerResult) -> String {
    let rows = vec![
        Row::new("T_crit (N), clamped-clamped", r.t_crit, r.t_theory, "4 pi^2 BW/L0^2"),
        Row::new("T post-buckling (N)", r.t_post, r.t_theory, "~T_c (1 + O(Delta/L0))"),
        Row::new("T vs dE/dDelta (N)", r.t_post, r.dedelta_post, "reaction vs energy"),
        Row::new(
            "midpoint deflection (m)",
            r.mid_deflection,
            r.mid_deflection_theory,
            "2 sqrt(Delta L0)/pi",
        ),
    ];
    render("Planar rod: Euler buckling", &rows)
}
