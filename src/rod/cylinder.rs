//! Puckered cylinder (Cerda & Mahadevan 2005 §3): a naturally flat sheet
//! closed into a ring of length `2πR` is pushed into a rigid circle of radius
//! `b < R`, `ε² = (R − b)/b`. The excess length forms one symmetric inward
//! fold; the rest of the ring lies on the drum.
//!
//! Continuation in `ε` (i.e. in `b`) with an energy minimisation at each
//! step, starting from a ring with one smooth inward bump (not from the
//! theoretical shape). Measured at each step, all from the discrete state:
//!
//! * `ε_eff`: `ε` recomputed from the actual (slightly compressed) ring length
//!   and the effective drum radius `b − δ̄` (`δ̄` = mean penalty penetration in
//!   the contact interior), i.e. the excess length of the inextensible theory;
//! * contact pressure `k_c` = mean contact force per unit rest length in the
//!   interior of the contact arcs, reported as `b³ k_c / B` (per unit width);
//! * contact line `s_c` (arc length from the fold centre), sub-node, from the
//!   zeroth and first moments of the contact forces in a window around the
//!   first contact node: with a line force `χ` at `s_c` and the pressure `k_c`
//!   beyond, `M0 = χ + k_c (s_b − s_c)` and
//!   `M1 = M0 s_c + (k_c/2)(s_b − s_c)²`; `θ_c` is then the polar angle of the
//!   point `s_c` of the ring measured from the fold axis (averaged over both
//!   sides), and `χ/(b k_c tan θ_c)` checks eq. 3.13;
//! * fold depth `ξ/b`, bending integral `Σ = 2b E/(BW)`, mirror asymmetry
//!   (largest distance between the ring and its mirror image about the fold
//!   axis, over `b`), and whether the state is a stable minimum.

#![allow(clippy::needless_range_loop)]

use super::model::{Anchor, Rod, SelfContact, Wall};
use super::solver::{self, NewtonOptions};
use super::terms::{self, V2};
use crate::theory::puckered_cylinder as pc;
use crate::theory::tables::{Row, render};
use std::f64::consts::PI;

/// Parameters (SI units).
#[derive(Clone, Debug)]
pub struct CylinderParams {
    /// Natural radius `R` of the ring (m): circumference `2πR`.
    pub r: f64,
    /// Bending stiffness `B·W` (N·m²).
    pub bw: f64,
    /// Sheet thickness (m): sets `EA = 12 BW/t²` and the self-contact distance.
    pub thickness: f64,
    /// Number of segments.
    pub n_seg: usize,
    /// Values of `ε` visited in order (continuation path).
    pub eps_path: Vec<f64>,
    /// Self-contact on.
    pub self_contact: bool,
    /// Target wall penetration at the contact-line force scale (m).
    pub penetration: f64,
}

impl Default for CylinderParams {
    fn default() -> Self {
        Self {
            r: 0.05,
            bw: 1e-4,
            thickness: 5e-5,
            n_seg: 1200,
            eps_path: (1..=10).map(|k| 0.05 * k as f64).collect(),
            self_contact: true,
            penetration: 5e-9,
        }
    }
}

/// One equilibrium.
#[derive(Clone, Debug)]
pub struct CylinderPoint {
    /// Nominal `ε = sqrt((R − b)/b)`.
    pub eps: f64,
    /// `ε` from the actual ring length and effective drum radius.
    pub eps_eff: f64,
    /// Drum radius (m).
    pub b: f64,
    /// Contact angle (rad), mean of the two sides.
    pub theta_c: f64,
    /// Half difference of the two sides' contact angles (rad).
    pub theta_c_spread: f64,
    /// `b³ k_c / B`.
    pub kc: f64,
    /// Line force check `χ / (b k_c tan θ_c)` (theory: 1).
    pub chi_ratio: f64,
    /// Fold depth `ξ / b`.
    pub xi: f64,
    /// Bending integral `Σ = b ∫κ² ds` (energy `U = BΣ/(2b)` per width).
    pub sigma: f64,
    /// Mirror asymmetry / b.
    pub asymmetry: f64,
    /// Fraction of nodes in contact with the drum.
    pub contact_fraction: f64,
    /// Stable minimum (band Hessian positive definite).
    pub stable: bool,
    pub converged: bool,
    /// Node positions (m).
    pub shape: Vec<V2>,
}

/// Results of a continuation.
#[derive(Clone, Debug)]
pub struct CylinderResult {
    pub points: Vec<CylinderPoint>,
}

/// Ring of length `len` inside radius `b` with one smooth inward bump at
/// polar angle −π/2, resampled uniformly in arc length.
fn seed(n: usize, len: f64, b: f64) -> Vec<V2> {
    let w = 0.5;
    let shape = |amp: f64, psi: f64| {
        let d = (psi + PI / 2.0 + PI).rem_euclid(2.0 * PI) - PI;
        b * (1.0 - amp * (-(d / w).powi(2)).exp())
    };
    let m = 20000;
    let curve = |amp: f64| -> Vec<V2> {
        (0..=m)
            .map(|k| {
                let psi = 2.0 * PI * k as f64 / m as f64 - PI / 2.0;
                let r = shape(amp, psi);
                [r * psi.cos(), r * psi.sin()]
            })
            .collect()
    };
    let length = |c: &[V2]| c.windows(2).map(|p| terms::norm(terms::sub(p[1], p[0]))).sum::<f64>();
    let (mut lo, mut hi) = (0.0, 1.9);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if length(&curve(mid)) < len { lo = mid } else { hi = mid }
    }
    let c = curve(0.5 * (lo + hi));
    // resample
    let mut cum = vec![0.0];
    for p in c.windows(2) {
        cum.push(cum.last().unwrap() + terms::norm(terms::sub(p[1], p[0])));
    }
    let total = *cum.last().unwrap();
    let mut out = Vec::with_capacity(n);
    let mut j = 0;
    for i in 0..n {
        let s = total * i as f64 / n as f64;
        while cum[j + 1] < s {
            j += 1;
        }
        let t = (s - cum[j]) / (cum[j + 1] - cum[j]);
        out.push([
            c[j][0] + t * (c[j + 1][0] - c[j][0]),
            c[j][1] + t * (c[j + 1][1] - c[j][1]),
        ]);
    }
    out
}

fn rod_for(p: &CylinderParams, b: f64) -> Rod {
    let len = 2.0 * PI * p.r;
    let ea = 12.0 * p.bw / (p.thickness * p.thickness);
    let mut rod = Rod::ring(len, p.n_seg, p.bw, ea);
    rod.walls = vec![Wall::CircleInside {
        center: [0.0, 0.0],
        radius: b,
    }];
    // force scale: line force at moderate ε, χ ~ 10 BW/b² per unit width
    let f_ref = 10.0 * p.bw / (b * b);
    rod.k_wall = f_ref / (p.penetration * p.penetration);
    if p.self_contact {
        rod.self_contact = Some(SelfContact {
            distance: p.thickness,
            k: f_ref / (0.1 * p.thickness).powi(2),
            exclude: (PI * p.thickness / (len / p.n_seg as f64)).ceil() as usize + 2,
        });
    }
    rod
}

/// Measure an equilibrium (see module docs).
pub fn measure(rod: &Rod, x: &[V2], b: f64, eps: f64) -> CylinderPoint {
    let n = x.len();
    let l0 = rod.rest[0];
    // fold centre: most negative turning angle (the ring runs counter-clockwise,
    // the drum curvature is positive and the inverted fold centre negative)
    let ang: Vec<f64> = (0..n)
        .map(|i| {
            let [a, c, d] = rod.hinge_nodes(i).unwrap();
            terms::turning_angle(terms::sub(x[c], x[a]), terms::sub(x[d], x[c]))
        })
        .collect();
    let i_f = (0..n).min_by(|&a, &c| ang[a].total_cmp(&ang[c])).unwrap();
    // contact forces
    let mut f = vec![0.0; n];
    let mut pen = vec![0.0; n];
    for (i, _w, fi, d) in rod.wall_forces(x) {
        f[i] = fi;
        pen[i] = d;
    }
    let in_contact = f.iter().filter(|v| **v > 0.0).count();
    // walk from the fold centre to both sides: first contact node
    let idx = |k: isize| ((i_f as isize + k).rem_euclid(n as isize)) as usize;
    let half = (n / 2) as isize;
    let first_contact = |dir: isize| -> Option<isize> { (1..half).find(|&k| f[idx(dir * k)] > 0.0) };
    let (kp, km) = (first_contact(1), first_contact(-1));
    let mut kc = f64::NAN;
    let mut psi = [f64::NAN; 2];
    let mut chi = [f64::NAN; 2];
    let mut pen_int = f64::NAN;
    if let (Some(kp), Some(km)) = (kp, km) {
        let margin = 30.max(n as isize / 100);
        // interior pressure: both contact arcs, away from the edges, up to the opposite point
        let mut sum = 0.0;
        let mut sp = 0.0;
        let mut cnt = 0.0;
        for (k0, dir) in [(kp, 1isize), (km, -1isize)] {
            for k in (k0 + margin)..half {
                let i = idx(dir * k);
                sum += f[i] / l0;
                sp += pen[i];
                cnt += 1.0;
            }
        }
        if cnt > 0.0 {
            kc = sum / cnt;
            pen_int = sp / cnt;
        }
        for (side, (k0, dir)) in [(kp, 1isize), (km, -1isize)].into_iter().enumerate() {
            let ka = k0 - 3;
            let kb = k0 + margin / 2;
            let mut m0 = 0.0;
            let mut m1 = 0.0;
            for k in ka..=kb {
                let s = k as f64 * l0;
                m0 += f[idx(dir * k)];
                m1 += f[idx(dir * k)] * s;
            }
            let sb = (kb as f64 + 0.5) * l0;
            // (k/2) s² + (M0 − k s_b) s + (k/2) s_b² − M1 = 0
            let (qa, qb, qc) = (0.5 * kc, m0 - kc * sb, 0.5 * kc * sb * sb - m1);
            let disc = (qb * qb - 4.0 * qa * qc).max(0.0).sqrt();
            let roots = [(-qb + disc) / (2.0 * qa), (-qb - disc) / (2.0 * qa)];
            let sa = (ka as f64 - 0.5) * l0;
            let s_c = roots
                .into_iter()
                .filter(|r| *r >= sa && *r <= sb)
                .min_by(|a, c| (a - k0 as f64 * l0).abs().total_cmp(&(c - k0 as f64 * l0).abs()))
                .unwrap_or(k0 as f64 * l0);
            chi[side] = m0 - kc * (sb - s_c);
            // interpolate the position at arc s_c
            let kf = (s_c / l0).floor() as isize;
            let t = s_c / l0 - kf as f64;
            let (pa, pb) = (x[idx(dir * kf)], x[idx(dir * (kf + 1))]);
            let q = [pa[0] + t * (pb[0] - pa[0]), pa[1] + t * (pb[1] - pa[1])];
            psi[side] = q[1].atan2(q[0]);
        }
    }
    // the contact arcs run counter-clockwise from the + contact line to the − one
    let span = (psi[1] - psi[0]).rem_euclid(2.0 * PI);
    let theta_c = PI - 0.5 * span;
    let psi_axis = psi[0] + 0.5 * span + PI;
    let u = [psi_axis.cos(), psi_axis.sin()];
    let xi = (b - terms::dot(x[i_f], u)) / b;
    let chi_m = 0.5 * (chi[0] + chi[1]);
    // half-angle difference of the two sides about the axis through the fold centre
    let psi_f = x[i_f][1].atan2(x[i_f][0]);
    let d0 = (psi[0] - psi_f).rem_euclid(2.0 * PI);
    let d1 = (psi_f - psi[1]).rem_euclid(2.0 * PI);
    let theta_spread = 0.5 * (d0 - d1).abs();
    let en = rod.eval(x, None, None);
    // mirror asymmetry: distance of each reflected node to the ring polyline
    let mut asym: f64 = 0.0;
    if u[0].is_finite() {
        for c in x {
            let cu = terms::dot(*c, u);
            let refl = [2.0 * cu * u[0] - c[0], 2.0 * cu * u[1] - c[1]];
            let mut dmin = f64::MAX;
            for i in 0..n {
                let (a, bq) = (x[i], x[(i + 1) % n]);
                let v = terms::sub(bq, a);
                let t = (terms::dot(terms::sub(refl, a), v) / terms::dot(v, v)).clamp(0.0, 1.0);
                dmin = dmin.min(terms::norm(terms::sub(refl, terms::add(a, terms::scale(v, t)))));
            }
            asym = asym.max(dmin);
        }
    }
    let length: f64 = (0..n).map(|i| terms::norm(terms::sub(x[(i + 1) % n], x[i]))).sum();
    let b_eff = b - if pen_int.is_finite() { pen_int } else { 0.0 };
    let eps_eff = ((length / (2.0 * PI) - b_eff) / b_eff).max(0.0).sqrt();
    CylinderPoint {
        eps,
        eps_eff,
        b,
        theta_c,
        theta_c_spread: theta_spread,
        kc: kc * b.powi(3) / rod.bw,
        chi_ratio: chi_m / (b * kc * theta_c.tan()),
        xi,
        sigma: 2.0 * b * en.bend / rod.bw,
        asymmetry: asym / b,
        contact_fraction: in_contact as f64 / n as f64,
        stable: false,
        converged: false,
        shape: x.to_vec(),
    }
}

/// Run the continuation along `p.eps_path`.
pub fn run(p: &CylinderParams) -> CylinderResult {
    let len = 2.0 * PI * p.r;
    let mut points = Vec::new();
    let mut x: Option<Vec<V2>> = None;
    let mut b_prev = f64::NAN;
    for &eps in &p.eps_path {
        let b = p.r / (1.0 + eps * eps);
        let mut rod = rod_for(p, b);
        let xs0: Vec<V2> = match x.take() {
            None => seed(p.n_seg, len, b),
            Some(prev) => prev.iter().map(|q| terms::scale(*q, b / b_prev)).collect(),
        };
        // remove the rigid rotation (an exact zero mode) with a weak tangential
        // pin on the node opposite the fold: it carries no force at a symmetric
        // equilibrium and makes the stability check meaningful
        let i_pin = (0..p.n_seg)
            .max_by(|&a, &c| terms::norm(xs0[a]).total_cmp(&terms::norm(xs0[c])))
            .unwrap();
        let q = xs0[i_pin];
        rod.anchors = vec![Anchor {
            node: i_pin,
            wall: 0,
            s0: b * q[1].atan2(q[0]),
        }];
        rod.k_fric = 1e-8 * rod.ea / rod.rest[0] * p.n_seg as f64;
        let mut xs = xs0;
        let opt = NewtonOptions {
            max_step: 0.01 * b,
            escape_amplitude: 0.01 * b,
            max_iter: 2000,
            ..NewtonOptions::for_rod(&rod, p.bw / (b * b) * (len / p.n_seg as f64), b)
        };
        let r = solver::minimize(&rod, &mut xs, &opt);
        let mut pt = measure(&rod, &xs, b, eps);
        pt.stable = r.stable;
        pt.converged = r.converged;
        points.push(pt);
        x = Some(xs);
        b_prev = b;
    }
    CylinderResult { points }
}

/// CSV: one line per equilibrium, with the baseline at `ε_eff`.
pub fn to_csv(r: &CylinderResult) -> String {
    let mut s = String::from(
        "eps,eps_eff,b,theta_c,theta_c_theory,theta_c_spread,kc,kc_theory,chi_ratio,xi,xi_theory,sigma,sigma_theory,asymmetry,contact_fraction,stable,converged\n",
    );
    for p in &r.points {
        let th = pc::solve_eps(p.eps_eff);
        let g = |f: fn(&pc::Pucker) -> f64| th.as_ref().map(f).unwrap_or(f64::NAN);
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            p.eps,
            p.eps_eff,
            p.b,
            p.theta_c,
            g(|t| t.theta_c),
            p.theta_c_spread,
            p.kc,
            g(|t| t.kc),
            p.chi_ratio,
            p.xi,
            g(|t| t.xi),
            p.sigma,
            g(|t| t.energy),
            p.asymmetry,
            p.contact_fraction,
            p.stable,
            p.converged
        ));
    }
    s
}

/// CSV of one shape: `x,y` per node (m).
pub fn shape_csv(x: &[V2]) -> String {
    let mut s = String::from("x,y\n");
    for q in x {
        s.push_str(&format!("{},{}\n", q[0], q[1]));
    }
    s
}

/// Text report against [`crate::theory::puckered_cylinder`].
pub fn table(r: &CylinderResult) -> String {
    let mut rows = Vec::new();
    for p in &r.points {
        if let Some(th) = pc::solve_eps(p.eps_eff) {
            rows.push(Row::new(
                &format!("theta_c at eps_eff={:.4}", p.eps_eff),
                p.theta_c,
                th.theta_c,
                "C&M 3.8-3.19",
            ));
            rows.push(Row::new(
                &format!("b^3 k_c/B at eps_eff={:.4}", p.eps_eff),
                p.kc,
                th.kc,
                "contact pressure",
            ));
            rows.push(Row::new(
                &format!("xi/b at eps_eff={:.4}", p.eps_eff),
                p.xi,
                th.xi,
                "fold depth",
            ));
            rows.push(Row::new(
                &format!("Sigma at eps_eff={:.4}", p.eps_eff),
                p.sigma,
                th.energy,
                "bending integral",
            ));
            rows.push(Row::new(
                &format!("chi/(b k_c tan th_c) at {:.4}", p.eps_eff),
                p.chi_ratio,
                1.0,
                "eq 3.13",
            ));
        } else {
            rows.push(Row::ours_only(
                &format!("b^3 k_c/B at eps_eff={:.4} (no sym. theory)", p.eps_eff),
                p.kc,
                &format!("asym {:.3}, contact {:.2}", p.asymmetry, p.contact_fraction),
            ));
        }
    }
    render("Planar rod: puckered cylinder (C&M 2005 3)", &rows)
}
