//! Bilateral confinement (Deboeuf, Protière & Katzav 2024): a sheet of
//! length `L0` between rigid walls at `y = 0` and `y = h`, both ends clamped
//! on the bottom wall with horizontal tangents, the right end pushed by `Δ`.
//!
//! * The centre line keeps `wall_offset` (default `t/2`) from each wall, so
//!   the gap seen by the centre line is `h_eff = h − 2·offset`; all
//!   comparisons with the linear theory use `h_eff`.
//! * Quasi-static continuation in `Δ`: at each step the energy is minimised
//!   (Newton, with the saddle escape of [`crate::rod::solver`]) from a
//!   secant predictor. A step that changes the number of motifs, the shape
//!   class, drops `T` by more than `drop_tol`, or needs a saddle escape is
//!   rejected and retried with a quarter of the step until the step is below
//!   `d_delta_min`; the accepted step then brackets the snap-through, and `T`
//!   just before and just after is recorded as a [`SnapEvent`].
//! * `T` is the reaction at the pushed clamp, `T = −∂E/∂x_N` (N); along a
//!   smooth branch it equals `dE/dΔ` (checked in [`BilateralResult::work_check`]).
//! * Friction (optional, `mu > 0`): quasi-static Coulomb stick–slip. A node
//!   that touches a wall gets an anchor (tangential spring `k_t`); after each
//!   minimisation anchors whose spring force exceeds `μ N` slide back onto the
//!   Coulomb cone and the state is re-minimised, until no anchor slides. The
//!   slid distance times `μ N` is accumulated as dissipation.
//!
//! Motif detection (from the shape only): a node *touches* a wall when its
//! gap is below `contact_tol · h_eff`; runs of consecutive touching nodes are
//! contacts (a *line* contact when longer than `line_min · h_eff` in `x`).
//! Free segments joining contacts on opposite walls are counted; the number of
//! motifs is half that count. The tangent angle `θ(s)` (unwrapped from the
//! left clamp) classifies the shape: the sheet is an S-shape when some
//! `|θ| > π/2` (x(s) no longer monotonic, linear theory invalid) and a
//! Yin-Yang (spiral) when some `|θ| > π`.

#![allow(clippy::needless_range_loop)]

use super::model::{Anchor, End, Rod, SelfContact, Wall};
use super::solver::{self, MinResult, NewtonOptions};
use super::terms::{self, V2};
use crate::theory::bilateral as th;
use crate::theory::tables::{Row, render};
use std::f64::consts::PI;

/// Parameters (SI units).
#[derive(Clone, Debug)]
pub struct BilateralParams {
    /// Sheet length (m).
    pub l0: f64,
    /// Wall gap (m).
    pub h: f64,
    /// Bending stiffness `B·W` (N·m²).
    pub bw: f64,
    /// Sheet thickness (m): `EA = 12 BW/t²` and self-contact distance.
    pub thickness: f64,
    /// Distance kept by the centre line from the walls (m); `None` = `t/2`.
    pub wall_offset: Option<f64>,
    /// Number of segments.
    pub n_seg: usize,
    /// Largest compression (m).
    pub delta_max: f64,
    /// Nominal step (m).
    pub d_delta: f64,
    /// Smallest step when refining a snap-through (m).
    pub d_delta_min: f64,
    /// Relative drop of `T` that counts as a snap-through.
    pub drop_tol: f64,
    /// Wall friction coefficient (0 = frictionless).
    pub mu: f64,
    /// Self-contact on.
    pub self_contact: bool,
    /// Touching tolerance, in units of `h_eff`.
    pub contact_tol: f64,
    /// Shortest line contact, in units of `h_eff`.
    pub line_min: f64,
    /// Lift (from the bottom wall) that makes a hump, in units of `h_eff`.
    pub hump_min: f64,
    /// Largest wall penetration at the force scale `100 BW/h²`, in units of `h`.
    pub penetration: f64,
    /// Stop this many accepted steps after the Yin-Yang state first appears
    /// (`None`: go on to `delta_max`).
    pub stop_after_yinyang: Option<usize>,
    /// Record the shape when `Δ` first reaches each of these values (m).
    pub shapes_at: Vec<f64>,
}

impl BilateralParams {
    /// Seed 002 sheet (`E = 5 GPa`, `t = 120 µm`, `W = 20 cm`, `B = 9e-4 N·m`)
    /// with `L0 = 23.5 cm` and the given gap, `n_seg` segments.
    pub fn seed002(h: f64, n_seg: usize) -> Self {
        let l0 = 0.235;
        let t = 120e-6;
        let b = th::bending_modulus(5e9, t, 0.4);
        Self {
            l0,
            h,
            bw: b * 0.2,
            thickness: t,
            wall_offset: None,
            n_seg,
            delta_max: 0.5 * l0,
            d_delta: 5e-4 * l0,
            d_delta_min: 2e-6 * l0,
            drop_tol: 0.01,
            mu: 0.0,
            self_contact: true,
            contact_tol: 1e-4,
            line_min: 0.2,
            hump_min: 0.1,
            penetration: 1e-4,
            stop_after_yinyang: Some(20),
            shapes_at: Vec::new(),
        }
    }

    /// Distance of the centre line from each wall (m).
    pub fn offset(&self) -> f64 {
        self.wall_offset.unwrap_or(0.5 * self.thickness)
    }

    /// Gap seen by the centre line (m).
    pub fn h_eff(&self) -> f64 {
        self.h - 2.0 * self.offset()
    }
}

/// Shape class.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShapeState {
    /// Straight on the bottom wall.
    Flat,
    /// Buckled, not touching the top wall.
    Free,
    /// Touching the top wall, all `|θ| < π/2`.
    Motifs,
    /// Some `|θ| > π/2` (x(s) not monotonic).
    SShape,
    /// Some `|θ| > π` (the sheet has spiralled).
    YinYang,
}

impl ShapeState {
    pub fn name(&self) -> &'static str {
        match self {
            ShapeState::Flat => "flat",
            ShapeState::Free => "free",
            ShapeState::Motifs => "motifs",
            ShapeState::SShape => "s-shape",
            ShapeState::YinYang => "yin-yang",
        }
    }
}

/// One contact (run of touching nodes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactRun {
    /// 0 = bottom, 1 = top.
    pub wall: usize,
    pub first: usize,
    pub last: usize,
    /// Extent in x (m).
    pub length: f64,
    pub line: bool,
}

/// Shape analysis of one state.
#[derive(Clone, Debug, PartialEq)]
pub struct MotifInfo {
    /// Number of humps: maximal runs of nodes lifted from the bottom wall
    /// by more than `hump_min · h_eff`. A hump that has not yet reached the
    /// top wall (a buckled contact) counts.
    pub n_motifs: u32,
    /// Paper's count: half the number of free segments joining contacts on
    /// opposite walls.
    pub n_contact_motifs: u32,
    /// Free segments joining opposite walls.
    pub n_free: usize,
    pub contacts: Vec<ContactRun>,
    /// Largest `|θ|` (rad) of the unwrapped tangent angle.
    pub max_angle: f64,
    pub state: ShapeState,
    /// Total length of line contacts (m), and the longest one.
    pub sum_line: f64,
    pub longest_line: f64,
}

/// Analyse a shape (see the module docs).
pub fn analyse(p: &BilateralParams, x: &[V2]) -> MotifInfo {
    let off = p.offset();
    let he = p.h_eff();
    let tol = p.contact_tol * he;
    let touch = |w: usize, q: V2| {
        if w == 0 {
            q[1] - off < tol
        } else {
            (p.h - off) - q[1] < tol
        }
    };
    let mut contacts = Vec::new();
    for w in 0..2 {
        let mut i = 0;
        while i < x.len() {
            if touch(w, x[i]) {
                let first = i;
                while i + 1 < x.len() && touch(w, x[i + 1]) {
                    i += 1;
                }
                let (lo, hi) = (first..=i).fold((f64::MAX, f64::MIN), |(a, b), k| (a.min(x[k][0]), b.max(x[k][0])));
                let length = hi - lo;
                contacts.push(ContactRun {
                    wall: w,
                    first,
                    last: i,
                    length,
                    line: length > p.line_min * he,
                });
            }
            i += 1;
        }
    }
    contacts.sort_by_key(|c| c.first);
    let n_free = contacts.windows(2).filter(|c| c[0].wall != c[1].wall).count();
    // unwrapped tangent angle
    let mut th = 0.0f64;
    let mut max_angle = 0.0f64;
    let mut prev = [1.0, 0.0];
    for k in 0..x.len() - 1 {
        let e = terms::sub(x[k + 1], x[k]);
        th += terms::turning_angle(prev, e);
        prev = e;
        max_angle = max_angle.max(th.abs());
    }
    let top = contacts.iter().any(|c| c.wall == 1);
    let ymax = x.iter().map(|q| q[1] - off).fold(0.0, f64::max);
    let state = if max_angle > PI {
        ShapeState::YinYang
    } else if max_angle > 0.5 * PI {
        ShapeState::SShape
    } else if top {
        ShapeState::Motifs
    } else if ymax < 1e-6 * he {
        ShapeState::Flat
    } else {
        ShapeState::Free
    };
    let lines: Vec<f64> = contacts.iter().filter(|c| c.line).map(|c| c.length).collect();
    let mut n_humps = 0;
    let mut up = false;
    for q in x {
        let lifted = q[1] - off > p.hump_min * he;
        if lifted && !up {
            n_humps += 1;
        }
        up = lifted;
    }
    MotifInfo {
        n_motifs: n_humps,
        n_contact_motifs: (n_free / 2) as u32,
        n_free,
        contacts,
        max_angle,
        state,
        sum_line: lines.iter().sum(),
        longest_line: lines.iter().copied().fold(0.0, f64::max),
    }
}

/// One accepted continuation step.
#[derive(Clone, Debug)]
pub struct BilateralPoint {
    /// Compression (m).
    pub delta: f64,
    /// Tangential force at the pushed clamp (N).
    pub t: f64,
    /// Humps (see [`MotifInfo::n_motifs`]).
    pub n_motifs: u32,
    /// Contact-based count (see [`MotifInfo::n_contact_motifs`]).
    pub n_contact_motifs: u32,
    /// Elastic energy (stretch + bend) (J).
    pub energy: f64,
    pub state: ShapeState,
    pub max_angle: f64,
    pub n_line_contacts: usize,
    pub sum_line: f64,
    pub longest_line: f64,
    pub converged: bool,
    pub stable: bool,
    /// Cumulative friction dissipation (J).
    pub dissipation: f64,
}

/// A snap-through (or any discontinuous change) between two accepted steps.
#[derive(Clone, Debug)]
pub struct SnapEvent {
    pub delta_before: f64,
    pub delta_after: f64,
    pub t_before: f64,
    pub t_after: f64,
    pub n_before: u32,
    pub n_after: u32,
    pub nc_before: u32,
    pub nc_after: u32,
    pub state_before: ShapeState,
    pub state_after: ShapeState,
    /// Longest line contact just before (m).
    pub longest_before: f64,
    pub shape_before: Vec<V2>,
    pub shape_after: Vec<V2>,
}

/// Results of one compression run.
#[derive(Clone, Debug)]
pub struct BilateralResult {
    pub params: BilateralParams,
    pub points: Vec<BilateralPoint>,
    pub snaps: Vec<SnapEvent>,
    /// `(Δ, shape)` recorded at `shapes_at`, plus the final shape.
    pub shapes: Vec<(f64, Vec<V2>)>,
    /// Wall-clock time (s).
    pub seconds: f64,
}

fn build_rod(p: &BilateralParams) -> Rod {
    let off = p.offset();
    let ea = 12.0 * p.bw / (p.thickness * p.thickness);
    let mut rod = Rod::open(
        p.l0,
        p.n_seg,
        p.bw,
        ea,
        End::Clamped {
            pos: [0.0, off],
            angle: 0.0,
        },
        End::Clamped {
            pos: [p.l0, off],
            angle: 0.0,
        },
    );
    rod.walls = vec![
        Wall::Line {
            point: [0.0, 0.0],
            normal: [0.0, 1.0],
        },
        Wall::Line {
            point: [0.0, p.h],
            normal: [0.0, -1.0],
        },
    ];
    let f_ref = 100.0 * p.bw / (p.h * p.h);
    rod.wall_offset = off;
    rod.k_wall = f_ref / (p.penetration * p.h).powi(2);
    rod.k_fric = f_ref / (p.penetration * p.h);
    if p.self_contact {
        let ds = p.l0 / p.n_seg as f64;
        rod.self_contact = Some(SelfContact {
            distance: p.thickness,
            k: f_ref / (0.1 * p.thickness).powi(2),
            exclude: (0.5 * PI * p.thickness / ds).ceil() as usize + 2,
        });
    }
    rod
}

fn set_push(rod: &mut Rod, p: &BilateralParams, delta: f64) {
    rod.end = End::Clamped {
        pos: [p.l0 - delta, p.offset()],
        angle: 0.0,
    };
}

/// Tangential force at the pushed clamp (N).
pub fn reaction(rod: &Rod, x: &[V2]) -> f64 {
    -solver::node_gradient(rod, x, x.len() - 1)[0]
}

/// Minimise with quasi-static Coulomb friction (see module docs). Returns the
/// last minimisation result and the dissipation of this call (J).
fn minimize_with_friction(p: &BilateralParams, rod: &mut Rod, x: &mut [V2], opt: &NewtonOptions) -> (MinResult, f64) {
    let mut r = solver::minimize(rod, x, opt);
    if p.mu <= 0.0 {
        return (r, 0.0);
    }
    let mut diss = 0.0;
    for _ in 0..50 {
        // normal forces
        let mut fnorm = vec![[0.0f64; 2]; x.len()];
        for (i, w, f, _) in rod.wall_forces(x) {
            fnorm[i][w] = f;
        }
        let mut changed = false;
        let mut anchors = Vec::new();
        for (i, fn2) in fnorm.iter().enumerate() {
            if rod.is_fixed(i) {
                continue;
            }
            for (w, &fnw) in fn2.iter().enumerate() {
                if fnw <= 0.0 {
                    continue;
                }
                let (pt, t) = rod.wall_tangent(w).unwrap();
                let s = terms::dot(terms::sub(x[i], pt), t);
                let prev = rod.anchors.iter().find(|a| a.node == i && a.wall == w).copied();
                let mut a = prev.unwrap_or(Anchor {
                    node: i,
                    wall: w,
                    s0: s,
                });
                let ft = rod.k_fric * (s - a.s0);
                let lim = p.mu * fnw;
                if ft.abs() > lim * (1.0 + 1e-9) {
                    let s0 = s - ft.signum() * lim / rod.k_fric;
                    diss += lim * (s0 - a.s0).abs();
                    a.s0 = s0;
                    changed = true;
                }
                anchors.push(a);
            }
        }
        if anchors.len() != rod.anchors.len() {
            changed = true;
        }
        rod.anchors = anchors;
        if !changed {
            break;
        }
        r = solver::minimize(rod, x, opt);
    }
    (r, diss)
}

/// Run one compression.
pub fn run(p: &BilateralParams) -> BilateralResult {
    let clock = std::time::Instant::now();
    let mut rod = build_rod(p);
    let off = p.offset();
    let ds = p.l0 / p.n_seg as f64;
    let mut x: Vec<V2> = (0..=p.n_seg).map(|i| [i as f64 * ds, off]).collect();
    let t_scale = th::t_h(p.bw, p.h_eff());
    let mut opt = NewtonOptions::for_rod(&rod, t_scale, p.h_eff());
    opt.max_step = 0.05 * p.h_eff();
    opt.escape_amplitude = 0.01 * p.h_eff();
    opt.max_iter = 1000;
    let mut points = vec![BilateralPoint {
        delta: 0.0,
        t: 0.0,
        n_motifs: 0,
        n_contact_motifs: 0,
        energy: 0.0,
        state: ShapeState::Flat,
        max_angle: 0.0,
        n_line_contacts: 0,
        sum_line: 0.0,
        longest_line: 0.0,
        converged: true,
        stable: true,
        dissipation: 0.0,
    }];
    let mut snaps = Vec::new();
    let mut shapes = Vec::new();
    let mut shape_idx = 0;
    let mut delta = 0.0;
    // the straight strip buckles at T = 4π²BW/L0², i.e. Δ = T L0/EA
    let d_euler = 4.0 * PI * PI * p.bw / (p.l0 * p.l0) * p.l0 / rod.ea;
    let mut step = (2.0 * d_euler).min(p.d_delta);
    let mut x_prev: Option<(Vec<V2>, f64)> = None;
    let mut dissipation = 0.0;
    let mut yy_steps: Option<usize> = None;
    let mut info_prev = analyse(p, &x);
    let mut e_all_prev = 0.0;
    while delta < p.delta_max - 1e-15 {
        let d_try = (delta + step).min(p.delta_max);
        // predictor
        let mut xt: Vec<V2> = match &x_prev {
            Some((xp, sp)) => x
                .iter()
                .zip(xp)
                .map(|(a, b)| {
                    let r = (d_try - delta) / sp;
                    [a[0] + r * (a[0] - b[0]), a[1] + r * (a[1] - b[1])]
                })
                .collect(),
            None => {
                let f = (p.l0 - d_try) / (p.l0 - delta);
                x.iter().map(|q| [q[0] * f, q[1]]).collect()
            }
        };
        if rod.self_intersects(&xt) {
            let f = (p.l0 - d_try) / (p.l0 - delta);
            xt = x.iter().map(|q| [q[0] * f, q[1]]).collect();
        }
        let mut rod_t = rod.clone();
        set_push(&mut rod_t, p, d_try);
        let (r, diss) = minimize_with_friction(p, &mut rod_t, &mut xt, &opt);
        let info = analyse(p, &xt);
        let t = reaction(&rod_t, &xt);
        let prev = points.last().unwrap();
        // energy released at fixed Δ (a snap that hardly changes T): the
        // energy change departs from the work T dΔ
        // (all stored energy, including penalties and friction springs, plus
        // the friction dissipation of this step)
        let work = 0.5 * (t + prev.t) * (d_try - delta);
        let de = r.energy.total() - e_all_prev + diss;
        // (not used with friction: the stick–slip dissipation is approximate)
        let e_jump = p.mu == 0.0
            && prev.state != ShapeState::Flat
            && (de - work).abs() > 0.05 * work.abs() + 1e-9 * e_all_prev.abs() + 1e-6 * t_scale * (d_try - delta);
        let event = e_jump
            || info.n_motifs != prev.n_motifs
            || info.n_contact_motifs != prev.n_contact_motifs
            || info.state != prev.state
            || t < prev.t * (1.0 - p.drop_tol)
            || r.escapes > 0
            || !r.converged;
        if event && step > p.d_delta_min {
            step = (0.25 * step).max(p.d_delta_min);
            continue;
        }
        // accept
        dissipation += diss;
        let point = BilateralPoint {
            delta: d_try,
            t,
            n_motifs: info.n_motifs,
            n_contact_motifs: info.n_contact_motifs,
            energy: r.energy.elastic(),
            state: info.state,
            max_angle: info.max_angle,
            n_line_contacts: info.contacts.iter().filter(|c| c.line).count(),
            sum_line: info.sum_line,
            longest_line: info.longest_line,
            converged: r.converged,
            stable: r.stable,
            dissipation,
        };
        let discontinuous = (e_jump && info.state != ShapeState::YinYang)
            || info.n_motifs != prev.n_motifs
            || info.n_contact_motifs != prev.n_contact_motifs
            || info.state != prev.state
            || t < prev.t * (1.0 - p.drop_tol);
        if discontinuous {
            snaps.push(SnapEvent {
                delta_before: prev.delta,
                delta_after: d_try,
                t_before: prev.t,
                t_after: t,
                n_before: prev.n_motifs,
                n_after: info.n_motifs,
                nc_before: prev.n_contact_motifs,
                nc_after: info.n_contact_motifs,
                state_before: prev.state,
                state_after: info.state,
                longest_before: info_prev.longest_line,
                shape_before: x.clone(),
                shape_after: xt.clone(),
            });
        }
        while shape_idx < p.shapes_at.len() && p.shapes_at[shape_idx] <= d_try + 1e-15 {
            shapes.push((d_try, xt.clone()));
            shape_idx += 1;
        }
        points.push(point);
        e_all_prev = r.energy.total();
        x_prev = if event || discontinuous {
            None
        } else {
            Some((x.clone(), d_try - delta))
        };
        x = xt;
        rod = rod_t;
        delta = d_try;
        info_prev = info;
        step = if event {
            p.d_delta_min
        } else {
            (2.0 * step).min(p.d_delta)
        };
        if info_prev.state == ShapeState::YinYang && yy_steps.is_none() {
            yy_steps = Some(0);
        }
        if let Some(k) = yy_steps.as_mut() {
            *k += 1;
            if p.stop_after_yinyang.is_some_and(|m| *k > m) {
                break;
            }
        }
    }
    shapes.push((delta, x));
    BilateralResult {
        params: p.clone(),
        points,
        snaps,
        shapes,
        seconds: clock.elapsed().as_secs_f64(),
    }
}

/// Summary of a branch with `n` motifs (line contacts, Motifs state).
#[derive(Clone, Debug)]
pub struct BranchFit {
    pub n: u32,
    pub delta_lo: f64,
    pub delta_hi: f64,
    /// Median and extremes of `T / T_eq6(Δ, n, h_eff)` over the branch.
    pub ratio_median: f64,
    pub ratio_min: f64,
    pub ratio_max: f64,
    /// Same for `T / T_exact` (nonlinear elastica of the free segments).
    pub exact_median: f64,
    pub exact_min: f64,
    pub exact_max: f64,
    pub count: usize,
}

/// A motif transition `n → n+1` compared with eq. 7.
#[derive(Clone, Debug)]
pub struct Transition {
    pub n: u32,
    /// Compression at the transition (m): the last Δ on the `n` branch.
    pub delta: f64,
    /// `(Δ/L0)(2/3)(h_eff/L0)^(−2)` (paper's variable in eq. 7).
    pub x_paper: f64,
    /// Same times `(1 − Δ/L0)` (exact length balance).
    pub x_exact: f64,
    /// Eq. 7 bounds `n + 2n²`, `n + 4n²`, and eq. 8 `4n²`.
    pub lo: f64,
    pub hi: f64,
    pub sym: f64,
    pub t_before: f64,
    pub t_after: f64,
    /// Longest line contact before, over the free-segment length `H` of eq. 6.
    pub longest_over_h: f64,
}

impl BilateralResult {
    /// Fits of eq. 6 (and of the exact elastica, [`crate::rod::elastica`]) on
    /// each regular `n` branch: state `Motifs`, humps = contact motifs = `n`,
    /// past the point → line contact threshold `T (L0 − Δ)² ≥ (4π)² BW`, and
    /// excluding the first and last 10 % of the branch.
    pub fn branch_fits(&self) -> Vec<BranchFit> {
        let p = &self.params;
        let he = p.h_eff();
        let mut out = Vec::new();
        let nmax = self.points.iter().map(|q| q.n_motifs).max().unwrap_or(0);
        for n in 1..=nmax {
            let pts: Vec<&BilateralPoint> = self
                .points
                .iter()
                .filter(|q| {
                    q.n_motifs == n
                        && q.n_contact_motifs == n
                        && q.state == ShapeState::Motifs
                        && q.t * (p.l0 - q.delta).powi(2) >= 16.0 * PI * PI * p.bw
                })
                .collect();
            if pts.len() < 5 {
                continue;
            }
            let (lo, hi) = (pts[0].delta, pts[pts.len() - 1].delta);
            let sel: Vec<&&BilateralPoint> = pts
                .iter()
                .filter(|q| q.delta >= lo + 0.1 * (hi - lo) && q.delta <= hi - 0.1 * (hi - lo))
                .collect();
            let mut r: Vec<f64> = sel.iter().map(|q| q.t / th::tension(p.bw, q.delta, n, he)).collect();
            let mut re: Vec<f64> = sel
                .iter()
                .filter_map(|q| super::elastica::tension_exact(p.bw, q.delta, n, he).map(|t| q.t / t))
                .collect();
            if r.is_empty() || re.is_empty() {
                continue;
            }
            r.sort_by(f64::total_cmp);
            re.sort_by(f64::total_cmp);
            out.push(BranchFit {
                n,
                delta_lo: lo,
                delta_hi: hi,
                ratio_median: r[r.len() / 2],
                ratio_min: r[0],
                ratio_max: r[r.len() - 1],
                exact_median: re[re.len() / 2],
                exact_min: re[0],
                exact_max: re[re.len() - 1],
                count: r.len(),
            });
        }
        out
    }

    /// Motif transitions `n → n+1` (snaps with `n_after = n_before + 1`,
    /// `n_before ≥ 1`, both in the `Motifs` state).
    pub fn transitions(&self) -> Vec<Transition> {
        let p = &self.params;
        let he = p.h_eff();
        self.snaps
            .iter()
            .filter(|s| s.n_before >= 1 && s.n_after > s.n_before && s.state_after == ShapeState::Motifs)
            .map(|s| {
                let n = s.n_before;
                let nf = n as f64;
                let d = s.delta_before;
                let xp = d / p.l0 * (2.0 / 3.0) * (he / p.l0).powi(-2);
                let big_h = th::segment_length(d, n, he);
                Transition {
                    n,
                    delta: d,
                    x_paper: xp,
                    x_exact: xp * (1.0 - d / p.l0),
                    lo: nf + 2.0 * nf * nf,
                    hi: nf + 4.0 * nf * nf,
                    sym: 4.0 * nf * nf,
                    t_before: s.t_before,
                    t_after: s.t_after,
                    longest_over_h: s.longest_before / big_h,
                }
            })
            .collect()
    }

    /// Largest number of motifs reached before the S-shape / Yin-Yang.
    pub fn n_max(&self) -> u32 {
        self.points
            .iter()
            .take_while(|q| !matches!(q.state, ShapeState::SShape | ShapeState::YinYang))
            .map(|q| q.n_motifs)
            .max()
            .unwrap_or(0)
    }

    /// `(Δ, T)` at the largest `T` (N) before the Yin-Yang state.
    pub fn t_max(&self) -> (f64, f64) {
        self.points
            .iter()
            .take_while(|q| q.state != ShapeState::YinYang)
            .map(|q| (q.delta, q.t))
            .fold((0.0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a })
    }

    /// First `Δ` with the given state.
    pub fn first_delta(&self, s: ShapeState) -> Option<f64> {
        self.points.iter().find(|q| q.state == s).map(|q| q.delta)
    }

    /// Check `T = dE/dΔ` along smooth parts: largest relative difference
    /// between `(E_{k+1} − E_k)/(Δ_{k+1} − Δ_k)` and `(T_k + T_{k+1})/2`
    /// over consecutive steps without an event, for Motifs states.
    pub fn work_check(&self) -> f64 {
        let mut worst: f64 = 0.0;
        for w in self.points.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            if a.n_motifs != b.n_motifs || a.state != b.state || a.state != ShapeState::Motifs {
                continue;
            }
            if self.snaps.iter().any(|s| s.delta_after == b.delta) {
                continue;
            }
            let de = (b.energy - a.energy) / (b.delta - a.delta);
            let tm = 0.5 * (a.t + b.t);
            worst = worst.max((de / tm - 1.0).abs());
        }
        worst
    }
}

/// CSV of the continuation: `delta,t,n_motifs,energy,state,...`.
pub fn points_csv(r: &BilateralResult) -> String {
    let he = r.params.h_eff();
    let mut s = String::from(
        "delta,delta_over_l0,t,t_over_th,t_eq6,n_motifs,n_contact_motifs,energy,state,max_angle,n_line,sum_line,longest_line,converged,stable,dissipation\n",
    );
    for q in &r.points {
        let t6 = if q.n_motifs > 0 {
            th::tension(r.params.bw, q.delta, q.n_motifs, he)
        } else {
            f64::NAN
        };
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            q.delta,
            q.delta / r.params.l0,
            q.t,
            q.t / th::t_h(r.params.bw, he),
            t6,
            q.n_motifs,
            q.n_contact_motifs,
            q.energy,
            q.state.name(),
            q.max_angle,
            q.n_line_contacts,
            q.sum_line,
            q.longest_line,
            q.converged,
            q.stable,
            q.dissipation
        ));
    }
    s
}

/// CSV of the snap-throughs.
pub fn snaps_csv(r: &BilateralResult) -> String {
    let mut s = String::from(
        "delta_before,delta_after,t_before,t_after,n_before,n_after,nc_before,nc_after,state_before,state_after\n",
    );
    for e in &r.snaps {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            e.delta_before,
            e.delta_after,
            e.t_before,
            e.t_after,
            e.n_before,
            e.n_after,
            e.nc_before,
            e.nc_after,
            e.state_before.name(),
            e.state_after.name()
        ));
    }
    s
}

/// CSV of the recorded shapes: `delta,node,x,y`.
pub fn shapes_csv(r: &BilateralResult) -> String {
    let mut s = String::from("delta,node,x,y\n");
    for (d, x) in &r.shapes {
        for (i, q) in x.iter().enumerate() {
            s.push_str(&format!("{d},{i},{},{}\n", q[0], q[1]));
        }
    }
    s
}

/// Text report of one run against the baselines.
pub fn table(r: &BilateralResult) -> String {
    let p = &r.params;
    let he = p.h_eff();
    let mut rows = Vec::new();
    for f in r.branch_fits() {
        rows.push(Row::new(
            &format!("T/T_eq6 median, n={} ({} pts)", f.n, f.count),
            f.ratio_median,
            1.0,
            &format!("range {:.3}..{:.3}", f.ratio_min, f.ratio_max),
        ));
        rows.push(Row::new(
            &format!("T/T_elastica median, n={}", f.n),
            f.exact_median,
            1.0,
            &format!("range {:.4}..{:.4}", f.exact_min, f.exact_max),
        ));
    }
    for t in r.transitions() {
        rows.push(Row::new(
            &format!("transition {}->{}: (D/L0)(2/3)(h/L0)^-2", t.n, t.n + 1),
            t.x_paper,
            t.sym,
            &format!("eq7 [{}, {}]; exact form {:.3}", t.lo, t.hi, t.x_exact),
        ));
        rows.push(Row::new(
            &format!("transition {}->{}: longest contact / H", t.n, t.n + 1),
            t.longest_over_h,
            1.0,
            "buckling of longest contact",
        ));
    }
    let hl = he / p.l0;
    rows.push(Row::new(
        "n_max",
        r.n_max() as f64,
        th::n_max(hl, 0.3),
        "0.3 (h/L0)^(-5/6) (experiments)",
    ));
    rows.push(Row::ours_only(
        "n limit L0/(h sqrt 24) (linear theory)",
        th::symmetric_n_limit(he, p.l0),
        "",
    ));
    let (dm, tm) = r.t_max();
    rows.push(Row::new(
        "Delta_max/L0 (at T_max)",
        dm / p.l0,
        th::delta_max_over_l0(hl, 0.44),
        "0.44 (h/L0)^(1/3)",
    ));
    rows.push(Row::new(
        "T_max / T_YY",
        tm / th::t_yinyang(p.bw, p.l0, he),
        37.0,
        "fit constant of fig 8",
    ));
    if let Some(d) = r.first_delta(ShapeState::SShape) {
        rows.push(Row::ours_only("Delta/L0 at first S-shape", d / p.l0, ""));
    }
    match r.first_delta(ShapeState::YinYang) {
        Some(d) => rows.push(Row::ours_only("Delta/L0 at Yin-Yang", d / p.l0, "appears")),
        None => rows.push(Row::ours_only("Yin-Yang reached", 0.0, "no")),
    }
    rows.push(Row::ours_only(
        "max |dE/dDelta / T - 1| on branches",
        r.work_check(),
        "",
    ));
    rows.push(Row::ours_only(
        "friction dissipation (J)",
        r.points.last().unwrap().dissipation,
        "",
    ));
    render(
        &format!(
            "Planar rod: bilateral confinement h/L0={:.4} (h_eff/L0={hl:.4}), mu={}",
            p.h / p.l0,
            p.mu
        ),
        &rows,
    )
}

/// One row of an `h/L0` sweep.
#[derive(Clone, Debug)]
pub struct SweepRow {
    pub h_over_l0: f64,
    pub h_eff_over_l0: f64,
    pub n_seg: usize,
    /// Largest number of motifs (humps) before the S-shape / Yin-Yang.
    pub n_max: u32,
    /// Same with the contact-based count.
    pub n_max_contact: u32,
    /// `0.3 (h_eff/L0)^(−5/6)` (seed 002 eq. 12 with the experimental prefactor).
    pub n_max_paper: f64,
    /// `L0/(h_eff √24)`: largest `n` of the linear theory with exact length balance.
    pub n_limit_linear: f64,
    /// `Δ/L0` at the first S-shape and first Yin-Yang state.
    pub delta_sshape: Option<f64>,
    pub delta_yinyang: Option<f64>,
    /// `Δ/L0` and `T` (N) at the force maximum before the Yin-Yang.
    pub delta_tmax: f64,
    pub t_max: f64,
    /// `T_max / T_YY` (paper: ≈ 37).
    pub t_max_over_tyy: f64,
    /// Eq. 7 variable at each transition `n → n+1`: `(n, x_paper, inside bounds)`.
    pub transitions: Vec<(u32, f64, bool)>,
    pub seconds: f64,
}

/// Compress sheets of gaps `h = ratio · L0` (other parameters from `base`;
/// `n_seg = max(base.n_seg, segs_per_h · L0/h)`).
pub fn sweep(base: &BilateralParams, ratios: &[f64], segs_per_h: f64) -> Vec<BilateralResult> {
    ratios
        .iter()
        .map(|&q| {
            let mut p = base.clone();
            p.h = q * p.l0;
            p.n_seg = base.n_seg.max((segs_per_h / q).ceil() as usize);
            run(&p)
        })
        .collect()
}

/// Summaries of a sweep.
pub fn sweep_rows(results: &[BilateralResult]) -> Vec<SweepRow> {
    results
        .iter()
        .map(|r| {
            let p = &r.params;
            let he = p.h_eff();
            let (dm, tm) = r.t_max();
            let nmc = r
                .points
                .iter()
                .take_while(|q| !matches!(q.state, ShapeState::SShape | ShapeState::YinYang))
                .map(|q| q.n_contact_motifs)
                .max()
                .unwrap_or(0);
            SweepRow {
                h_over_l0: p.h / p.l0,
                h_eff_over_l0: he / p.l0,
                n_seg: p.n_seg,
                n_max: r.n_max(),
                n_max_contact: nmc,
                n_max_paper: th::n_max(he / p.l0, 0.3),
                n_limit_linear: th::symmetric_n_limit(he, p.l0),
                delta_sshape: r.first_delta(ShapeState::SShape).map(|d| d / p.l0),
                delta_yinyang: r.first_delta(ShapeState::YinYang).map(|d| d / p.l0),
                delta_tmax: dm / p.l0,
                t_max: tm,
                t_max_over_tyy: tm / th::t_yinyang(p.bw, p.l0, he),
                transitions: r
                    .transitions()
                    .iter()
                    .map(|t| (t.n, t.x_paper, t.x_paper >= t.lo && t.x_paper <= t.hi))
                    .collect(),
                seconds: r.seconds,
            }
        })
        .collect()
}

/// Least-squares fit of `n_max = c (h/L0)^(−5/6)` (returns `c`) and of a free
/// power law `n_max = c' (h/L0)^β` (returns `(c', β)`), on rows with `n_max ≥ 1`.
pub fn fit_n_max(rows: &[SweepRow]) -> (f64, f64, f64) {
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.n_max >= 1)
        .map(|r| (r.h_eff_over_l0.ln(), (r.n_max as f64).ln()))
        .collect();
    let m = pts.len() as f64;
    let c = (pts.iter().map(|(x, y)| y + 5.0 / 6.0 * x).sum::<f64>() / m).exp();
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (sx / m, sy / m);
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let beta = if sxx > 0.0 { sxy / sxx } else { f64::NAN };
    (c, (my - beta * mx).exp(), beta)
}

/// Phase-diagram CSV (fig. 9): every accepted state of every run,
/// `h_over_l0,delta_over_l0,n_motifs,n_contact_motifs,state`.
pub fn phase_csv(results: &[BilateralResult]) -> String {
    let mut s = String::from("h_over_l0,h_eff_over_l0,delta_over_l0,n_motifs,n_contact_motifs,state,t_over_th\n");
    for r in results {
        let p = &r.params;
        for q in &r.points {
            s.push_str(&format!(
                "{},{},{},{},{},{},{}\n",
                p.h / p.l0,
                p.h_eff() / p.l0,
                q.delta / p.l0,
                q.n_motifs,
                q.n_contact_motifs,
                q.state.name(),
                q.t / th::t_h(p.bw, p.h_eff())
            ));
        }
    }
    s
}

/// Text report of a sweep: `n_max` vs eq. 12, transitions vs eq. 7, `Δ_max`, `T_max`.
pub fn sweep_table(rows: &[SweepRow]) -> String {
    let mut s = String::from("== Planar rod: bilateral sweep over h/L0 (phase diagram, fig. 9) ==\n");
    s.push_str(&format!(
        "{:>7} {:>7} {:>5} {:>5} {:>5} {:>7} {:>7} {:>8} {:>8} {:>8} {:>8} {:>8} {:>7}  {}\n",
        "h/L0",
        "heff/L0",
        "nseg",
        "n_max",
        "n_c",
        "0.3x^-5/6",
        "L0/h√24",
        "D_S/L0",
        "D_YY/L0",
        "D_Tmax",
        "0.44x^1/3",
        "Tmax/TYY",
        "sec",
        "transitions (n: x_eq7, inside [n+2n², n+4n²])"
    ));
    for r in rows {
        let tr: Vec<String> = r
            .transitions
            .iter()
            .map(|(n, x, ok)| format!("{n}:{x:.2}{}", if *ok { "" } else { "(out)" }))
            .collect();
        let f = |v: Option<f64>| v.map(|d| format!("{:.4}", d)).unwrap_or_else(|| "-".into());
        s.push_str(&format!(
            "{:>7.4} {:>7.4} {:>5} {:>5} {:>5} {:>7.2} {:>7.2} {:>8} {:>8} {:>8.4} {:>8.4} {:>8.2} {:>7.1}  {}\n",
            r.h_over_l0,
            r.h_eff_over_l0,
            r.n_seg,
            r.n_max,
            r.n_max_contact,
            r.n_max_paper,
            r.n_limit_linear,
            f(r.delta_sshape),
            f(r.delta_yinyang),
            r.delta_tmax,
            th::delta_max_over_l0(r.h_eff_over_l0, 0.44),
            r.t_max_over_tyy,
            r.seconds,
            tr.join(" ")
        ));
    }
    let (c, c2, beta) = fit_n_max(rows);
    s.push_str(&format!(
        "fit n_max = c (h/L0)^(-5/6): c = {c:.3} (experiments 0.3); free fit: {c2:.3} (h/L0)^{beta:.3}\n"
    ));
    s
}
