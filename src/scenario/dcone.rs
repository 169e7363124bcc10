//! The d-cone: a circular sheet of radius Rp on a rigid circular rim of
//! radius R < Rp (the edge of a cylindrical frame), pushed at its centre
//! by a depth d (ε = d/R) — Cerda & Mahadevan 2005 (seed 001) §4.
//!
//! The rim is a frictionless torus (tube radius a, so no node slips
//! through between two others); the push is a small rigid hub (the nodes
//! within `hub` lattice constants of the push point, default 1) moved down
//! quasi-statically, with an L-BFGS (or FIRE) relaxation after every
//! increment of ε. The sheet starts from an inextensible cone with one
//! lifted sector ([`seed_cone`]), which selects the one-fold branch.
//! Reported per increment: the push force F, the fold width 2s_c (arc
//! length on the unit sphere of generator directions, from a fit of the
//! theory's fold profile to the measured elevation excess along the rim:
//! [`rim_lift`], [`sphere_profile`], [`fit_fold`]), the number of lifted
//! regions (folds) and where the fold is.
//! Theory (small ε, one fold): 2s_c = 2.43 rad (139°) and
//! F R/(B ln(Rp/R*)) = F₀(ε) of eq. 4.29, linear at small ε; the core
//! factor ln(Rp/R*) is fitted as in the paper's figs. 13/15.

use super::{Lattice, ScenarioError, csv, input, positive};
use crate::lattice::{self, Shape};
use crate::theory::conical_elastica as ce;
use crate::tools::{Clamp, Shape as ToolShape, Tool, Tools};
use crate::topology::Topology;
use glam::DVec3;
use std::f64::consts::PI;
use std::fmt::Write as _;

/// The options of `crumple scenario dcone` (the command line's flags are
/// these fields; their defaults are [`Default`]'s, checked by a test).
#[derive(Clone, Debug, serde::Serialize, clap::Args)]
pub struct DconeOptions {
    /// Sheet radius over thickness Rp/h.
    #[arg(long, default_value_t = 200.0, allow_negative_numbers = true)]
    pub rp_over_h: f64,
    /// Rim radius over sheet radius R/Rp.
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub rim: f64,
    /// Lattice constants (with `--disc spiral`: node spacings) along the
    /// sheet radius.
    #[arg(long, default_value_t = 30)]
    pub nodes: usize,
    /// Push depths ε = d/R (increasing), comma separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.1,0.15,0.2",
        allow_negative_numbers = true
    )]
    pub eps: Vec<f64>,
    /// Push point offset from the centre along +x, in units of R.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub offset: f64,
    /// Relaxation force tolerance in units of K/a.
    #[arg(long, default_value_t = 1e-4, allow_negative_numbers = true)]
    pub tolerance: f64,
    /// Azimuths at which the sheet's lift above the rim is measured.
    #[arg(long, default_value_t = 360)]
    pub bins: usize,
    /// Width 2s_c (degrees) of the one-fold cone the sheet starts from: the
    /// inextensible cone of the first push depth with one lifted sector of
    /// this width (the theory's profile, 4.33, stretched to it), which seeds
    /// the one-fold branch (0: the axisymmetric cone with a random perturbation).
    #[arg(long, default_value_t = 139.0, allow_negative_numbers = true)]
    pub seed_width: f64,
    /// Azimuth (degrees, about the push point, from +x) of the seeded fold.
    #[arg(long, default_value_t = 180.0, allow_negative_numbers = true)]
    pub seed_azimuth: f64,
    /// Minimiser of the relaxations: lbfgs, lbfgs-laplacian (preconditioned
    /// by the sheet's graph Laplacian: faster, see the README) or fire.
    #[arg(long, default_value = "lbfgs")]
    pub minimizer: String,
    /// Largest number of force evaluations per increment.
    #[arg(long, default_value_t = 2_000_000)]
    pub max_evals: usize,
    /// Self-contact of the sheet (triangle contacts), so that a steep fold
    /// cannot pass through itself.
    #[arg(long = "no-contacts", action = clap::ArgAction::SetFalse, help = "Switch the sheet's self-contact off")]
    pub contacts: bool,
    /// Radius of the rigid push hub, in lattice constants (the nodes within
    /// it are held flat and moved down together; below 1, at most one node,
    /// and 0 the node at the push point: a point push).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub hub: f64,
    /// The sheet's mesh: `lattice` (the triangular lattice, `nodes`
    /// lattice constants along the radius) or `spiral` (a Vogel spiral of
    /// the same node density inside a ring of boundary nodes, Delaunay
    /// triangulated: no line of edges across the sheet,
    /// [`crate::mesh::disc::spiral_disc`]; needs `--elasticity continuum`).
    #[arg(long, default_value = "lattice")]
    pub disc: String,
    /// The elastic model: `lattice` (Seung springs and hinges, exact on
    /// the equilateral lattice) or `continuum` (constant-strain membrane
    /// and Kirchhoff plate bending, exact on any triangles).
    #[arg(long, default_value = "lattice")]
    pub elasticity: String,
    /// No per-increment progress line on stderr.
    #[serde(skip)]
    #[arg(skip)]
    pub quiet: bool,
    /// A file that holds the relaxed push depths after each one (their
    /// measurements and positions), written atomically. If it exists when
    /// the run starts, the run continues from it (its options must be
    /// these, `max_evals` aside); `crumple scenario dcone -o DIR` keeps it
    /// in DIR ([`STATE_FILE`]) while it runs, `--resume` continues. None:
    /// nothing kept.
    #[serde(skip)]
    #[arg(skip)]
    pub state_file: Option<std::path::PathBuf>,
}

impl Default for DconeOptions {
    fn default() -> Self {
        DconeOptions {
            rp_over_h: 200.0,
            rim: 0.5,
            nodes: 30,
            eps: vec![0.1, 0.15, 0.2],
            offset: 0.0,
            tolerance: 1e-4,
            bins: 360,
            seed_width: 139.0,
            seed_azimuth: 180.0,
            minimizer: "lbfgs".into(),
            max_evals: 2_000_000,
            contacts: true,
            hub: 1.0,
            disc: "lattice".into(),
            elasticity: "lattice".into(),
            quiet: false,
            state_file: None,
        }
    }
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct DconeState {
    pub eps: f64,
    /// Push force F (N).
    pub force: f64,
    /// F R / B.
    pub force_scaled: f64,
    /// Width 2s_c of the fold (rad of arc length on the unit sphere of
    /// generator directions): the theory's one-fold profile of the
    /// elevation excess α − α_c fitted to the sheet's ([`sphere_profile`],
    /// [`fit_fold`]).
    pub free_width: f64,
    /// Rms residual of that fit over its lift amplitude.
    pub fit_residual: f64,
    /// Fitted amplitude of the elevation excess α − α_c (rad).
    pub fit_excess: f64,
    /// Total arc length of the curve of generator directions through the
    /// rim (2π for an inextensible cone).
    pub arc_length: f64,
    /// Arc length (rad on the unit sphere) of the largest region whose
    /// elevation excess is above LIFT_FRACTION of the largest (and h/4 at
    /// the rim); theory: [`theory_width_at`].
    pub width_at_fraction: f64,
    /// Largest lift of the sheet above the rim's contact height on the
    /// measuring circle (m).
    pub max_lift: f64,
    /// Radius of the measuring circle over the rim radius: 1, or less
    /// where the sheet does not cover every rim azimuth.
    pub measure_radius: f64,
    /// 2s_c (rad) fitted the same way on the circles of 0.8 R and 0.6 R
    /// (NaN where the sheet does not cover them): equal to `free_width`
    /// for a cone, so their spread measures how conical the sheet is.
    pub inner_widths: [f64; 2],
    /// Number of regions whose elevation excess is above LIFT_FRACTION of
    /// the largest (and h/4 at the rim): the folds.
    pub folds: usize,
    /// Azimuth of the fitted fold centre (rad, from +x, about the rim centre).
    pub fold_azimuth: f64,
    /// Signed polar angle (rad) of the steepest generator inside the rim
    /// (the fold's centre line, [`steepest_generator`]) and its material
    /// azimuth about the push point; theory: β₀ of the large-deflection
    /// branch ([`theory_at_with_tilt`]).
    pub fold_tilt: f64,
    pub fold_tilt_azimuth: f64,
    pub stretching: f64,
    pub bending: f64,
    /// Pairs of the sheet in self-contact (each pair once) and their
    /// repulsive energy (J): 0 until the fold touches the cone, which the
    /// theory's one-fold branch ends with (seed 001 §4g: beyond ε ≈ 0.97
    /// the cone "collapses on itself with new regions of contact").
    pub self_contacts: u64,
    pub contact_energy: f64,
    /// Force evaluations of the relaxation.
    pub iterations: usize,
    /// Wall-clock time of the relaxation (s).
    pub seconds: f64,
    pub converged: bool,
}

impl DconeState {
    /// Every field as an f64 (counts are exact below 2⁵³), in declaration
    /// order: the state file's row.
    fn to_row(&self) -> [f64; 23] {
        [
            self.eps,
            self.force,
            self.force_scaled,
            self.free_width,
            self.fit_residual,
            self.fit_excess,
            self.arc_length,
            self.width_at_fraction,
            self.max_lift,
            self.measure_radius,
            self.inner_widths[0],
            self.inner_widths[1],
            self.folds as f64,
            self.fold_azimuth,
            self.fold_tilt,
            self.fold_tilt_azimuth,
            self.stretching,
            self.bending,
            self.self_contacts as f64,
            self.contact_energy,
            self.iterations as f64,
            self.seconds,
            f64::from(u8::from(self.converged)),
        ]
    }

    fn from_row(r: &[f64; 23]) -> Self {
        DconeState {
            eps: r[0],
            force: r[1],
            force_scaled: r[2],
            free_width: r[3],
            fit_residual: r[4],
            fit_excess: r[5],
            arc_length: r[6],
            width_at_fraction: r[7],
            max_lift: r[8],
            measure_radius: r[9],
            inner_widths: [r[10], r[11]],
            folds: r[12] as usize,
            fold_azimuth: r[13],
            fold_tilt: r[14],
            fold_tilt_azimuth: r[15],
            stretching: r[16],
            bending: r[17],
            self_contacts: r[18] as u64,
            contact_energy: r[19],
            iterations: r[20] as usize,
            seconds: r[21],
            converged: r[22] != 0.0,
        }
    }
}

/// The file in a d-cone run's output folder that holds its relaxed push
/// depths while it runs ([`DconeOptions::state_file`]).
pub const STATE_FILE: &str = "dcone_state.bin";
const STATE_MAGIC: &[u8; 8] = b"CRDCONE1";
/// Options that do not change the push depths a state holds: a push depth
/// that does not converge ends the run, so a state holds converged ones
/// only, whatever the limit of evaluations was (`--resume --max-evals N`
/// continues a run that stopped at the limit).
const FREE_OPTIONS: [&str; 1] = ["max_evals"];

/// The state file's bytes (little-endian): magic, the options (JSON) with
/// their length, the number of push depths and of nodes, then per push
/// depth its [`DconeState::to_row`] and its positions, every number as f64
/// bits (exact).
fn state_to_bytes(options: &str, kept: &[(DconeState, Vec<DVec3>)]) -> Vec<u8> {
    let mut b = STATE_MAGIC.to_vec();
    let nodes = kept.first().map_or(0, |(_, x)| x.len());
    for v in [options.len(), kept.len(), nodes] {
        b.extend_from_slice(&(v as u64).to_le_bytes());
    }
    b.extend_from_slice(options.as_bytes());
    for (s, x) in kept {
        let row = s.to_row();
        let numbers = row.iter().copied().chain(x.iter().flat_map(|p| p.to_array()));
        numbers.for_each(|v| b.extend_from_slice(&v.to_le_bytes()));
    }
    b
}

/// The push depths a state file holds, or why it cannot continue this run
/// (`options`, `nodes`).
fn state_from_bytes(b: &[u8], options: &str, nodes: usize) -> Result<Vec<(DconeState, Vec<DVec3>)>, String> {
    let bad = || "not a d-cone state file of crumple (or truncated)".to_string();
    let mut at = 0usize;
    let mut take = |n: usize| -> Result<&[u8], String> {
        let s = b.get(at..at + n).ok_or_else(bad)?;
        at += n;
        Ok(s)
    };
    if take(8)? != STATE_MAGIC {
        return Err(bad());
    }
    let mut u = || -> Result<usize, String> { Ok(u64::from_le_bytes(take(8)?.try_into().unwrap()) as usize) };
    let (len, k, n) = (u()?, u()?, u()?);
    let saved = std::str::from_utf8(take(len)?).map_err(|_| bad())?.to_string();
    if !super::same_options(&saved, options, &[], &FREE_OPTIONS) {
        return Err(format!(
            "it was written by a run with other options ({saved}); this run's are {options} (only --max-evals may differ)"
        ));
    }
    if k > 0 && n != nodes {
        return Err(format!("it holds {n} nodes, this sheet has {nodes}"));
    }
    let mut f = || -> Result<f64, String> { Ok(f64::from_le_bytes(take(8)?.try_into().unwrap())) };
    let mut kept = Vec::with_capacity(k);
    for _ in 0..k {
        let mut row = [0.0; 23];
        for v in row.iter_mut() {
            *v = f()?;
        }
        let x = (0..n)
            .map(|_| Ok(DVec3::new(f()?, f()?, f()?)))
            .collect::<Result<Vec<DVec3>, String>>()?;
        kept.push((DconeState::from_row(&row), x));
    }
    if at != b.len() {
        return Err(bad());
    }
    Ok(kept)
}

/// A region of the rim counts as lifted where the sheet is higher above
/// the rim than this fraction of the largest lift.
pub const LIFT_FRACTION: f64 = 0.05;

pub fn check(o: &DconeOptions) -> Result<(), ScenarioError> {
    if !(o.rp_over_h.is_finite() && o.rp_over_h >= 10.0) {
        return input(format!("--rp-over-h {}: must be at least 10", o.rp_over_h));
    }
    if !(o.rim > 0.1 && o.rim < 0.9) {
        return input(format!("--rim {}: R/Rp must be in (0.1, 0.9)", o.rim));
    }
    if o.nodes < 8 || o.nodes > 1000 {
        return input(format!("--nodes {}: must be between 8 and 1000", o.nodes));
    }
    if o.eps.is_empty() || o.eps.iter().any(|e| !(*e > 0.0 && *e < 1.5)) || o.eps.windows(2).any(|w| w[1] <= w[0]) {
        return input(format!("--eps {:?}: give increasing push depths in (0, 1.5)", o.eps));
    }
    if !(o.offset >= 0.0 && o.offset < 0.8) {
        return input(format!("--offset {}: must be in [0, 0.8)", o.offset));
    }
    positive("tolerance", o.tolerance)?;
    if !(o.hub.is_finite() && o.hub >= 0.0 && o.hub * (o.nodes as f64).recip() < 0.5 * o.rim) {
        return input(format!(
            "--hub {}: the hub radius must be at least 0 (below 1: the one node at the push point) and below half the rim radius ({} lattice constants)",
            o.hub,
            0.5 * o.rim * o.nodes as f64
        ));
    }
    if o.contacts && (o.nodes as f64) > o.rp_over_h {
        return input(format!(
            "--nodes {}: with self-contact the lattice constant Rp/nodes must be at least h = Rp/{} (or use --no-contacts)",
            o.nodes, o.rp_over_h
        ));
    }
    if !(12..=720).contains(&o.bins) {
        return input(format!("--bins {}: must be between 12 and 720", o.bins));
    }
    if !(o.seed_width == 0.0 || (o.seed_width >= 20.0 && o.seed_width <= 300.0)) {
        return input(format!(
            "--seed-width {}: 0 (no seed) or 20 to 300 degrees",
            o.seed_width
        ));
    }
    if !o.seed_azimuth.is_finite() {
        return input(format!("--seed-azimuth {}: must be finite", o.seed_azimuth));
    }
    super::check_minimizer(&o.minimizer)?;
    if o.max_evals < 10 {
        return input(format!("--max-evals {}: must be at least 10", o.max_evals));
    }
    if !["lattice", "spiral"].contains(&o.disc.as_str()) {
        return input(format!("--disc {}: allowed are lattice, spiral", o.disc));
    }
    if !["lattice", "continuum"].contains(&o.elasticity.as_str()) {
        return input(format!("--elasticity {}: allowed are lattice, continuum", o.elasticity));
    }
    if o.disc == "spiral" && o.elasticity != "continuum" {
        return input(
            "--disc spiral needs --elasticity continuum: the lattice's springs and hinges give the continuum's moduli only on equilateral triangles".to_string(),
        );
    }
    Ok(())
}

/// Lifted regions of the rim: per angular bin, whether some node is in
/// contact with the rim; returns (largest free width, its centre azimuth,
/// number of free runs).
pub fn free_regions(contact: &[bool]) -> (f64, f64, usize) {
    let n = contact.len();
    let width = 2.0 * PI / n as f64;
    let Some(start) = contact.iter().position(|&c| c) else {
        return (2.0 * PI, 0.0, 1);
    };
    // Walk once round from a contact bin, collecting runs of free bins.
    let (mut runs, mut best, mut centre) = (0, 0usize, 0.0);
    let mut k = 0;
    while k < n {
        let i = (start + k) % n;
        if contact[i] {
            k += 1;
            continue;
        }
        let first = start + k;
        let mut len = 0;
        while k < n && !contact[(start + k) % n] {
            len += 1;
            k += 1;
        }
        runs += 1;
        if len > best {
            best = len;
            centre = (first as f64 + 0.5 * len as f64) * width;
        }
    }
    (best as f64 * width, centre.rem_euclid(2.0 * PI), runs)
}

/// The theory's one-fold shape (small deflection, eqs. 4.33–4.38): the
/// root `x = a s_c` of g(x) = 0, the half width `s_c` and α(0)/ε.
fn theory_fold() -> (f64, f64, f64) {
    static FOLD: std::sync::OnceLock<(f64, f64, f64)> = std::sync::OnceLock::new();
    *FOLD.get_or_init(|| {
        let x = ce::roots(1, 5.0)[0];
        let sc = ce::cone_small(1, x).s_c;
        (x, sc, ce::alpha_profile(x, sc, 0.0).0)
    })
}

/// The theory's lift profile of one fold, (α/ε − 1)/(α(0)/ε − 1) of eq.
/// 4.33 at σ = s/s_c: 1 at the fold centre, falling to 0 with zero slope
/// and curvature at the contact lines σ = ±1, and 0 outside. The lift of
/// the sheet above the rim is R ε (α(0)/ε − 1) times this profile.
pub fn fold_profile(sigma: f64) -> f64 {
    if sigma.abs() >= 1.0 {
        return 0.0;
    }
    let (x, sc, peak) = theory_fold();
    (ce::alpha_profile(x, sc, sigma * sc).0 - 1.0) / (peak - 1.0)
}

/// An inextensible cone with its apex at the push point pushed to depth
/// d = ε R and one lifted sector: the generator at material angle s from
/// the fold centre (azimuth `azimuth`, rad) rises at the elevation that
/// touches the rim (`atan(d/ρ_R)`, ρ_R the horizontal distance from the
/// push point to the rim along the generator) plus `A fold_profile(s/s_c)`
/// with 2s_c = `width` (rad), and the amplitude A is chosen so that the
/// curve of generator directions on the unit sphere, parametrised by
/// arc length s, closes (total azimuth 2π): the cone is isometric to the
/// flat disk except at its apex. Returns the position of each material
/// point of `x0` (flat, z = 0; nodes with `hub` set are moved rigidly down
/// by d) and A.
pub fn seed_cone(
    x0: &[DVec3],
    push: DVec3,
    eps: f64,
    r: f64,
    width: f64,
    azimuth: f64,
    hub: &[bool],
) -> Result<(Vec<DVec3>, f64), String> {
    let d = eps * r;
    let m = 4096;
    let ds = 2.0 * PI / m as f64;
    let s: Vec<f64> = (0..m).map(|j| -PI + (j as f64 + 0.5) * ds).collect();
    let sc = 0.5 * width;
    let prof: Vec<f64> = s.iter().map(|&t| fold_profile(t / sc)).collect();
    let q = DVec3::new(push.x, push.y, 0.0);
    let contact_elevation = |psi: f64| {
        let e = DVec3::new(psi.cos(), psi.sin(), 0.0);
        let b = q.dot(e);
        let rho = -b + (b * b + r * r - q.length_squared()).max(0.0).sqrt();
        (d / rho).atan()
    };
    // Azimuth of each generator relative to the fold centre, refined
    // with the contact elevations (they depend on the azimuth off centre).
    let mut phi = s.clone();
    let mut alpha = vec![0.0; m];
    let mut amp = 0.0;
    let total = |alpha: &[f64], rate: &mut [f64]| -> Option<f64> {
        let mut sum = 0.0;
        for j in 0..m {
            let da = (alpha[(j + 1) % m] - alpha[(j + m - 1) % m]) / (2.0 * ds);
            if da.abs() >= 1.0 {
                return None;
            }
            rate[j] = (1.0 - da * da).sqrt() / alpha[j].cos();
            sum += rate[j] * ds;
        }
        Some(sum)
    };
    let mut rate = vec![0.0; m];
    for _ in 0..30 {
        let base: Vec<f64> = phi.iter().map(|&p| contact_elevation(azimuth + p)).collect();
        let fill = |a: f64, alpha: &mut [f64]| {
            for j in 0..m {
                alpha[j] = base[j] + a * prof[j];
            }
        };
        // Bisection for A: the total azimuth falls from 2π/cos α_c > 2π.
        let (mut lo, mut hi) = (0.0, 0.0);
        let mut step = 0.05;
        loop {
            hi += step;
            fill(hi, &mut alpha);
            match total(&alpha, &mut rate) {
                Some(t) if t > 2.0 * PI => {
                    lo = hi;
                    step *= 1.5;
                }
                Some(_) => break,
                None => {
                    hi -= step;
                    step *= 0.5;
                    if step < 1e-9 {
                        return Err(format!(
                            "no inextensible one-fold cone of width {:.0}° at ε = {eps}: the fold would fold over",
                            width.to_degrees()
                        ));
                    }
                }
            }
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            fill(mid, &mut alpha);
            match total(&alpha, &mut rate) {
                Some(t) if t > 2.0 * PI => lo = mid,
                _ => hi = mid,
            }
        }
        amp = 0.5 * (lo + hi);
        fill(amp, &mut alpha);
        total(&alpha, &mut rate).ok_or("the seed cone's bisection left the admissible range")?;
        // φ(s) by the midpoint rule, φ(0) = 0 (the grid is symmetric about 0).
        let mut acc = 0.0;
        for j in 0..m {
            phi[j] = acc + 0.5 * rate[j] * ds;
            acc += rate[j] * ds;
        }
        let mid = 0.5 * (phi[m / 2 - 1] + phi[m / 2]);
        phi.iter_mut().for_each(|p| *p -= mid);
    }
    let interp = |v: &[f64], t: f64| {
        let u = ((t + PI) / ds - 0.5).rem_euclid(m as f64);
        let j = u.floor() as usize % m;
        let w = u - u.floor();
        // φ jumps by 2π across the seam: unwrap the neighbour.
        let (a, mut b) = (v[j], v[(j + 1) % m]);
        if j == m - 1 && (b - a).abs() > PI {
            b += 2.0 * PI;
        }
        a + w * (b - a)
    };
    let tip = DVec3::new(push.x, push.y, -d);
    let x = x0
        .iter()
        .zip(hub)
        .map(|(p, &held)| {
            if held {
                return *p - DVec3::Z * d;
            }
            let v = (*p - q).truncate();
            let rho = v.length();
            let t = (v.y.atan2(v.x) - azimuth + PI).rem_euclid(2.0 * PI) - PI;
            let (al, ph) = (interp(&alpha, t), azimuth + interp(&phi, t));
            tip + DVec3::new(al.cos() * ph.cos(), al.cos() * ph.sin(), al.sin()) * rho
        })
        .collect();
    Ok((x, amp))
}

/// The sheet's height above the rim's contact height along the rim: at
/// each of `n` azimuths φ (about the rim centre), the height of the
/// triangle whose horizontal projection covers the rim point (R cos φ,
/// R sin φ), linearly interpolated, minus the height at which the sheet's
/// mid-surface touches the top of the rim (`contact_z`).
pub fn rim_lift(x: &[DVec3], triangles: &[[u32; 3]], centre: DVec3, r: f64, contact_z: f64, n: usize) -> Vec<f64> {
    let near: Vec<&[u32; 3]> = triangles
        .iter()
        .filter(|t| {
            t.iter()
                .any(|&i| ((x[i as usize] - centre).truncate().length() - r).abs() < 2.0 * r / 3.0)
        })
        .collect();
    (0..n)
        .map(|k| {
            let phi = (k as f64 + 0.5) * 2.0 * PI / n as f64;
            let p = centre.truncate() + glam::DVec2::new(phi.cos(), phi.sin()) * r;
            let mut best = f64::NEG_INFINITY;
            for t in &near {
                let [a, b, c] = t.map(|i| x[i as usize]);
                let (e1, e2, w) = ((b - a).truncate(), (c - a).truncate(), p - a.truncate());
                let det = e1.perp_dot(e2);
                if det.abs() < 1e-300 {
                    continue;
                }
                let (u, v) = (w.perp_dot(e2) / det, e1.perp_dot(w) / det);
                if u >= -1e-12 && v >= -1e-12 && u + v <= 1.0 + 1e-12 {
                    best = best.max(a.z + u * (b.z - a.z) + v * (c.z - a.z));
                }
            }
            best - contact_z
        })
        .collect()
}

/// Lifted regions of a rim lift profile (`lift` at equal azimuth steps):
/// runs where the lift exceeds `threshold`; returns (largest width, its
/// centre azimuth, number of runs) as [`free_regions`].
pub fn lifted_regions(lift: &[f64], threshold: f64) -> (f64, f64, usize) {
    let contact: Vec<bool> = lift.iter().map(|&l| l <= threshold || l.is_nan()).collect();
    free_regions(&contact)
}

/// Fit the theory's one-fold lift profile L fold_profile((φ − φ₀)/s_c) to a
/// measured rim lift profile (`lift` at equal azimuth steps) by least
/// squares over 2s_c (0.25° steps from 20° to 300°), φ₀ (steps of the
/// profile, within 45° of the highest point) and L (linear): returns
/// (2s_c, φ₀, L, rms residual / L). The samples cover one period
/// `period` (2π for azimuths; the measured total arc length for arc
/// lengths on the unit sphere).
pub fn fit_fold(lift: &[f64], period: f64) -> (f64, f64, f64, f64) {
    let n = lift.len();
    let dphi = period / n as f64;
    // The profile tabulated on σ ∈ [0, 1] (it is even).
    let tab: Vec<f64> = (0..=4000).map(|i| fold_profile(i as f64 / 4000.0)).collect();
    let prof = |sigma: f64| {
        let u = sigma.abs() * 4000.0;
        if u >= 4000.0 {
            return 0.0;
        }
        let i = u as usize;
        tab[i] + (u - i as f64) * (tab[i + 1] - tab[i])
    };
    let top = (0..n).max_by(|&i, &j| lift[i].total_cmp(&lift[j])).unwrap_or(0);
    let span = (PI / 4.0 / dphi).ceil() as isize;
    let l2: f64 = lift.iter().map(|l| l * l).sum();
    let mut best = (f64::INFINITY, 0.0, 0.0, 0.0);
    for iw in 0..=1120 {
        let w = (20.0 + 0.25 * iw as f64).to_radians();
        for di in -span..=span {
            let c0 = ((top as isize + di).rem_euclid(n as isize) as f64 + 0.5) * dphi;
            let (mut pl, mut pp) = (0.0, 0.0);
            for (k, &l) in lift.iter().enumerate() {
                let phi = (k as f64 + 0.5) * dphi;
                let ds = (phi - c0 + 0.5 * period).rem_euclid(period) - 0.5 * period;
                let p = prof(ds / (0.5 * w));
                pl += p * l;
                pp += p * p;
            }
            if pp <= 0.0 || pl <= 0.0 {
                continue;
            }
            let res = l2 - pl * pl / pp;
            if res < best.0 {
                best = (res, w, c0, pl / pp);
            }
        }
    }
    let (res, w, c0, amp) = best;
    (w, c0, amp, (res.max(0.0) / n as f64).sqrt() / amp)
}

/// The fold measured on the unit sphere of generator directions: from the
/// lift profile (`lift` at equal azimuths on the circle of radius `rho`
/// about the rim centre `centre`, heights above the rim's contact height
/// `contact_z`), the rim radius `r` and the cone tip `tip` (the push point
/// at depth d), the generator direction u through each circle point, its
/// elevation excess α − α_c over the generator that touches the rim along
/// the same horizontal ray from the tip, and the arc length s along the
/// curve u. For a cone the result does not depend on `rho`; `rho` < `r`
/// measures folds so steep that their generators no longer reach over the
/// rim. Returns the excess resampled at `n` equal steps of s, the total arc
/// length S (2π for an inextensible cone) and the circle azimuth at each
/// resampled s.
pub fn sphere_profile(
    lift: &[f64],
    centre: DVec3,
    rho: f64,
    r: f64,
    contact_z: f64,
    tip: DVec3,
) -> (Vec<f64>, f64, Vec<f64>) {
    let n = lift.len();
    let mut u = Vec::with_capacity(n);
    let mut excess = Vec::with_capacity(n);
    for (k, &l) in lift.iter().enumerate() {
        let phi = (k as f64 + 0.5) * 2.0 * PI / n as f64;
        let circle_pt = DVec3::new(centre.x + rho * phi.cos(), centre.y + rho * phi.sin(), contact_z);
        let v = circle_pt + DVec3::Z * l - tip;
        // The generator that touches the rim along the same horizontal
        // ray from the tip: its horizontal length to the rim circle.
        let e = v.truncate().normalize();
        let q = (tip - centre).truncate();
        let b = q.dot(e);
        let rho_rim = -b + (b * b + r * r - q.length_squared()).max(0.0).sqrt();
        u.push(v.normalize());
        excess.push((v.z / v.truncate().length()).atan() - ((contact_z - tip.z) / rho_rim).atan());
    }
    let mut s = vec![0.0; n + 1];
    for k in 0..n {
        let (a, b) = (u[k], u[(k + 1) % n]);
        s[k + 1] = s[k] + 2.0 * (0.5 * (a - b).length()).asin();
    }
    let total = s[n];
    let mut out = Vec::with_capacity(n);
    let mut azimuth = Vec::with_capacity(n);
    let mut j = 0;
    for i in 0..n {
        let si = (i as f64 + 0.5) * total / n as f64;
        while j + 1 < n && s[j + 1] < si {
            j += 1;
        }
        let w = ((si - s[j]) / (s[j + 1] - s[j]).max(1e-300)).clamp(0.0, 1.0);
        out.push(excess[j] + w * (excess[(j + 1) % n] - excess[j]));
        azimuth.push((j as f64 + 0.5 + w) * 2.0 * PI / n as f64);
    }
    (out, total, azimuth)
}

/// Width of the theory's fold where its lift exceeds the fraction `q` of
/// the largest lift (rad): 2s_c σ_q with fold_profile(σ_q) = q.
pub fn theory_width_at(q: f64) -> f64 {
    let (_, sc, _) = theory_fold();
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let m = 0.5 * (lo + hi);
        if fold_profile(m) > q { lo = m } else { hi = m }
    }
    2.0 * sc * 0.5 * (lo + hi)
}

/// Run the push.
pub fn run(o: &DconeOptions) -> Result<(Vec<DconeState>, Lattice, usize), ScenarioError> {
    run_observed(o, |_, _, _| {})
}

/// [`run`], calling `observe(ε, positions, triangles)` with each relaxed state.
pub fn run_observed(
    o: &DconeOptions,
    observe: impl FnMut(f64, &[DVec3], &[[u32; 3]]),
) -> Result<(Vec<DconeState>, Lattice, usize), ScenarioError> {
    let (states, lat, nodes, failure) = run_until_failure(o, observe)?;
    match failure {
        Some(why) => Err(ScenarioError::Failed(why)),
        None => Ok((states, lat, nodes)),
    }
}

/// [`run_observed`], stopping at the first push depth whose relaxation
/// does not converge: the states relaxed before it, and why it stopped
/// (None: every push depth converged).
pub fn run_until_failure(
    o: &DconeOptions,
    mut observe: impl FnMut(f64, &[DVec3], &[[u32; 3]]),
) -> Result<(Vec<DconeState>, Lattice, usize, Option<String>), ScenarioError> {
    check(o)?;
    let rp = 1.0;
    let h = rp / o.rp_over_h;
    let a = rp / o.nodes as f64;
    let r = o.rim * rp;
    let lat = Lattice::new(1e9, h, 1000.0, a);
    let (x0, triangles) = if o.disc == "spiral" {
        let m = crate::mesh::disc::spiral_disc(rp, a).map_err(ScenarioError::Failed)?;
        (
            m.positions.iter().map(|p| DVec3::from_array(*p)).collect::<Vec<_>>(),
            m.triangles,
        )
    } else {
        let m = lattice::generate(Shape::Disk { diameter: 2.0 * rp }, a, 0.0);
        (m.reference, m.triangles)
    };
    let topo = Topology::build(x0.len(), &triangles).expect("disc mesh");
    let tube = a;
    let k = lat.spring_constant;
    let rim = Tool {
        name: "rim".into(),
        shape: ToolShape::Ring {
            axis: DVec3::Z,
            radius: r,
            tube,
        },
        origin: DVec3::new(0.0, 0.0, -(tube + 0.5 * h)),
        velocity: DVec3::ZERO,
        stop_time: f64::INFINITY,
        stiffness: k,
        drive: None,
    };
    let push = DVec3::new(o.offset * r, 0.0, 0.0);
    let hub: Vec<u32> = (0..x0.len() as u32)
        .filter(|&i| (x0[i as usize] - push).length() <= (o.hub + 0.01) * a)
        .collect();
    if hub.is_empty() {
        return input(format!(
            "--hub {}: no sheet node lies within {} node spacings of the push point (offset {} R); use --hub 1 or more, or an offset that puts the push on a node",
            o.hub,
            o.hub + 0.01,
            o.offset
        ));
    }
    // Protocol time t: the hub is at depth d = ε R at t = ε.
    let clamp = Clamp {
        name: "hub".into(),
        anchors: hub.iter().map(|&i| x0[i as usize]).collect(),
        nodes: hub,
        center: DVec3::ZERO,
        axis: DVec3::Z,
        omega: 0.0,
        velocity: DVec3::new(0.0, 0.0, -r),
        stop_time: f64::INFINITY,
        stiffness: 10.0 * k,
    };
    let tools = Tools::new(vec![rim], vec![clamp], h, x0.len());
    // Start from the axisymmetric cone of the first push depth (slope ε
    // down to the hub inside the rim, up outside): the stretching that
    // makes it buckle into a d-cone relaxes fast.
    let eps0 = o.eps[0];
    let x = if o.seed_width > 0.0 {
        let held: Vec<bool> = (0..x0.len())
            .map(|i| (x0[i] - push).length() <= (o.hub + 0.01) * a)
            .collect();
        let (mut x, _) = seed_cone(
            &x0,
            push,
            eps0,
            r,
            o.seed_width.to_radians(),
            o.seed_azimuth.to_radians(),
            &held,
        )
        .map_err(ScenarioError::Failed)?;
        // Keep the sheet clear of the rim tube: nothing starts inside it.
        for p in x.iter_mut() {
            let (l, n) = ToolShape::Ring {
                axis: DVec3::Z,
                radius: r,
                tube,
            }
            .distance(*p - DVec3::new(0.0, 0.0, -(tube + 0.5 * h)));
            if l < tube + 0.5 * h {
                *p += n * (tube + 0.5 * h - l);
            }
        }
        x
    } else {
        // The axisymmetric cone of the first push depth (slope ε down to
        // the hub inside the rim, up outside) with a random perturbation.
        let mut x: Vec<DVec3> = x0
            .iter()
            .map(|p| DVec3::new(p.x, p.y, eps0 * ((*p - push).truncate().length() - r)))
            .collect();
        lattice::perturb_heights(&mut x, 1e-2 * a, 7);
        x
    };
    let contact = o
        .contacts
        .then(|| super::triangle_contacts(&topo, &x0, lat.youngs_modulus, h, a));
    let continuum = (o.elasticity == "continuum").then(|| super::ContinuumSheet::new(&topo, &x0, &lat));
    let dt = match &continuum {
        Some(c) => c.stable_time_step(&lat, 10.0 * k),
        None => 0.5 * lat.stable_time_step(10.0 * k),
    };
    let mut sim = super::simulation(topo, x0, x, &lat, tools, contact, dt, 0.0, continuum.map(|c| c.terms));
    let f_unit = lat.hinge_constant / a;
    let kappa = lat.bending_modulus;
    let mut out = Vec::new();
    let mut failure = None;
    let mut prev_eps = eps0;
    // Continue from a state file, keep one.
    let options = serde_json::to_string(o).expect("options serialise");
    let mut kept: Vec<(DconeState, Vec<DVec3>)> = Vec::new();
    if let Some(path) = o.state_file.as_ref().filter(|p| p.exists()) {
        let cannot =
            |e: String| ScenarioError::Input(format!("the state {} cannot continue this run: {e}", path.display()));
        let bytes = std::fs::read(path).map_err(|e| cannot(e.to_string()))?;
        kept = state_from_bytes(&bytes, &options, sim.nodes()).map_err(cannot)?;
        if kept.len() > o.eps.len() || kept.iter().zip(&o.eps).any(|((s, _), &e)| s.eps != e) {
            return Err(cannot("its push depths are not this run's".into()));
        }
        for (s, x) in &kept {
            observe(s.eps, x, &triangles);
            out.push(s.clone());
        }
        if let Some((s, x)) = kept.last() {
            sim.x.copy_from_slice(x);
            prev_eps = s.eps;
        }
    }
    for &eps in &o.eps[out.len()..] {
        // Predictor: the small-ε d-cone is self-similar in ε, so the last
        // shape with its heights scaled is close to the next equilibrium.
        let scale = eps / prev_eps;
        sim.x.iter_mut().for_each(|p| p.z *= scale);
        prev_eps = eps;
        super::set_protocol_time(&mut sim, eps);
        let clock = std::time::Instant::now();
        let q = super::relax_with(&mut sim, &o.minimizer, o.tolerance * f_unit, o.max_evals, 0.25 * a);
        let seconds = clock.elapsed().as_secs_f64();
        if !q.converged {
            failure = Some(format!(
                "d-cone at ε = {eps}: the relaxation ({}) did not converge in {} force evaluations (residual {:.2e} K/a, tolerance {:e}; {})",
                o.minimizer,
                q.iterations,
                q.max_force / f_unit,
                o.tolerance,
                super::why_unconverged(q.iterations, o.max_evals)
            ));
            break;
        }
        let t = super::tools(&sim);
        let force = t.loads()[1].force.z;
        let centre = t.tools[0].position(t.time);
        // The sheet's mid-surface touches the top of the rim at height
        // centre.z + tube + h/2.
        let contact_z = centre.z + tube + 0.5 * h;
        // Measure on the rim circle, or, where a steep fold's generators
        // no longer reach over the rim (the sheet does not cover every rim
        // azimuth), on the largest circle of 0.95, 0.9, …, 0.3 R it covers.
        let covered = |l: &[f64]| l.iter().all(|v| v.is_finite());
        let on_rim = rim_lift(&sim.x, &triangles, centre, r, contact_z, o.bins);
        let (rho, lift) = if covered(&on_rim) {
            (r, on_rim)
        } else {
            (1..=14)
                .map(|k| r * (1.0 - 0.05 * k as f64))
                .map(|rho| (rho, rim_lift(&sim.x, &triangles, centre, rho, contact_z, o.bins)))
                .find(|(_, l)| covered(l))
                .unwrap_or((r, on_rim))
        };
        let max_lift = lift.iter().copied().fold(0.0, f64::max);
        let tip = DVec3::new(push.x, push.y, contact_z - eps * r);
        let (excess, arc, azimuths) = sphere_profile(&lift, centre, rho, r, contact_z, tip);
        let max_excess = excess.iter().copied().fold(0.0, f64::max);
        // Folds: regions lifted by more than LIFT_FRACTION of the largest
        // excess elevation (and by h/4 at the rim).
        let threshold = (LIFT_FRACTION * max_excess).max(0.25 * h / r);
        let (w_q, _, n) = lifted_regions(&excess, threshold);
        let w_q = w_q * arc / (2.0 * PI);
        let (w, c_s, amp, resid) = fit_fold(&excess, arc);
        let inner_widths = [0.8, 0.6].map(|f| {
            let l = rim_lift(&sim.x, &triangles, centre, f * r, contact_z, o.bins);
            if covered(&l) {
                let (ex, s_arc, _) = sphere_profile(&l, centre, f * r, r, contact_z, tip);
                fit_fold(&ex, s_arc).0
            } else {
                f64::NAN
            }
        });
        let en = sim.energies;
        let c = azimuths[((c_s / arc * o.bins as f64) as usize).min(o.bins - 1)];
        if !o.quiet {
            eprintln!(
                "d-cone ε = {eps}: F R/κ = {:.4}, E = {:.6e} J, 2s_c = {:.1}° (fit, residual {:.3}), {:.1}° above {:.0} % of the largest excess, lift {:.2} h, {n} lifted region(s), fold at {:.0}°, 2s_c on 0.8 R / 0.6 R = {:.1}° / {:.1}°, {} force evaluations ({}) in {seconds:.1} s",
                force * r / kappa,
                en.stretching + en.bending,
                w.to_degrees(),
                resid,
                w_q.to_degrees(),
                100.0 * LIFT_FRACTION,
                max_lift / h,
                c.to_degrees(),
                inner_widths[0].to_degrees(),
                inner_widths[1].to_degrees(),
                q.iterations,
                o.minimizer,
            );
        }
        let (fold_tilt, fold_tilt_azimuth) =
            steepest_generator(&sim.x0, &sim.x, push, tip, a, ((o.hub + 0.5) * a, r), 72);
        observe(eps, &sim.x, &triangles);
        let state = DconeState {
            eps,
            force,
            force_scaled: force * r / kappa,
            free_width: w,
            fit_residual: resid,
            fit_excess: amp,
            arc_length: arc,
            width_at_fraction: w_q,
            max_lift,
            measure_radius: rho / r,
            inner_widths,
            folds: n,
            fold_azimuth: c,
            fold_tilt,
            fold_tilt_azimuth,
            stretching: en.stretching,
            bending: en.bending,
            self_contacts: sim.contact_stats().contacts,
            contact_energy: en.contact,
            iterations: q.iterations,
            seconds,
            converged: q.converged,
        };
        if let Some(path) = &o.state_file {
            kept.push((state.clone(), sim.x.clone()));
            crate::output::write_atomic(path, &state_to_bytes(&options, &kept)).map_err(|source| {
                ScenarioError::Io {
                    path: path.clone(),
                    source,
                }
            })?;
        }
        out.push(state);
    }
    let nodes = sim.nodes();
    Ok((out, lat, nodes, failure))
}

/// Bending energy a one-fold cone of width `width` (rad) costs over the
/// theory's 139° fold, relative (small deflection, the contact lines held
/// at ±width/2: [`ce::fold_energy_at_width`]); NaN where no such fold
/// exists or it would pass below the rim (wider than 139°).
pub fn width_cost(width: f64) -> f64 {
    static BEST: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
    let best = *BEST.get_or_init(|| ce::fold_energy_at_width(0.5 * theory_free_width()).map_or(f64::NAN, |e| e.0));
    match ce::fold_energy_at_width(0.5 * width) {
        Some((e, _, low)) if low >= 1.0 - 1e-6 => e / best - 1.0,
        _ => f64::NAN,
    }
}

/// Theory: one-fold small-deflection 2s_c (rad) and F₀ on the large-deflection branch.
pub fn theory_free_width() -> f64 {
    let x = ce::roots(1, 5.0)[0];
    2.0 * ce::cone_small(1, x).s_c
}

/// F₀(ε) and 2s_c(ε) (rad) of the theory's large-deflection one-fold
/// branch (`ce::cone_branch`), interpolated linearly at ε.
pub fn theory_at(branch: &[ce::ConeLarge], eps: f64) -> (f64, f64) {
    let (f0, w, _) = theory_at_with_tilt(branch, eps);
    (f0, w)
}

/// [`theory_at`] and the polar angle β₀ (rad, from the vertical) of the
/// fold's central generator on the large-deflection branch: π/2 − ε-ish at
/// small ε, 0 where the fold stands vertical (ε ≈ 0.47), negative where it
/// has tipped over towards the axis.
pub fn theory_at_with_tilt(branch: &[ce::ConeLarge], eps: f64) -> (f64, f64, f64) {
    let i = branch
        .iter()
        .position(|c| c.eps >= eps)
        .unwrap_or(branch.len() - 1)
        .max(1);
    let (p, q) = (&branch[i - 1], &branch[i]);
    let s = ((eps - p.eps) / (q.eps - p.eps)).clamp(0.0, 1.0);
    (
        p.f0 + s * (q.f0 - p.f0),
        2.0 * (p.s_c + s * (q.s_c - p.s_c)),
        p.beta0 + s * (q.beta0 - p.beta0),
    )
}

/// The steepest generator of the sheet: for each of `rays` material
/// directions from the push point `push` (reference positions `x0`, flat),
/// the line through the tip `tip` fitted (least squares) to the current
/// positions `x` of the nodes born within a/2 of that ray between `inner`
/// (outside the push hub) and `reach` from the push point; its signed polar angle β = atan2(u·e, u_z)
/// (e the ray's outward direction: π/2 horizontal, 0 vertical, negative
/// tipped over towards the axis). Returns (smallest β, its ray azimuth).
pub fn steepest_generator(
    x0: &[DVec3],
    x: &[DVec3],
    push: DVec3,
    tip: DVec3,
    a: f64,
    (inner, reach): (f64, f64),
    rays: usize,
) -> (f64, f64) {
    let mut best = (f64::INFINITY, f64::NAN);
    for k in 0..rays {
        let psi = 2.0 * PI * k as f64 / rays as f64;
        let e = DVec3::new(psi.cos(), psi.sin(), 0.0);
        // Scatter matrix of the tip-relative positions of the ray's nodes.
        let mut m = [[0.0f64; 3]; 3];
        let mut mean = DVec3::ZERO;
        let mut count = 0;
        for (p0, p) in x0.iter().zip(x) {
            let d = (*p0 - push).truncate();
            let along = d.dot(e.truncate());
            if along < inner || along > reach || (d - along * e.truncate()).length() > 0.5 * a {
                continue;
            }
            let v = (*p - tip).to_array();
            for i in 0..3 {
                for j in 0..3 {
                    m[i][j] += v[i] * v[j];
                }
            }
            mean += *p - tip;
            count += 1;
        }
        if count < 2 {
            continue;
        }
        // Its leading eigenvector by power iteration, oriented away from the tip.
        let mut u = mean.normalize();
        for _ in 0..100 {
            let w = DVec3::new(
                m[0][0] * u.x + m[0][1] * u.y + m[0][2] * u.z,
                m[1][0] * u.x + m[1][1] * u.y + m[1][2] * u.z,
                m[2][0] * u.x + m[2][1] * u.y + m[2][2] * u.z,
            );
            u = w.normalize();
        }
        if u.dot(mean) < 0.0 {
            u = -u;
        }
        let beta = u.dot(e).atan2(u.z);
        if beta < best.0 {
            best = (beta, psi);
        }
    }
    best
}

/// `crumple scenario dcone`.
pub fn command(
    o: &DconeOptions,
    out: Option<&std::path::Path>,
    overwrite: bool,
    resume: bool,
) -> Result<String, ScenarioError> {
    check(o)?;
    let (mut sink, state) = super::state_sink(out, STATE_FILE, resume, overwrite, "d-cone run")?;
    let o = &DconeOptions {
        state_file: state.clone(),
        ..o.clone()
    };
    // One snapshot per push depth (ParaView: dcone.pvd, "time" = ε).
    let mut snaps: Vec<(f64, String, String)> = Vec::new();
    let (states, _lat, nodes, failure) = run_until_failure(o, |eps, x, tris| {
        if out.is_some() {
            let name = format!("dcone_{:04}.vtu", snaps.len());
            snaps.push((eps, name, crate::output::vtk::vtu(x, tris, &[])));
        }
    })?;
    // A push depth that does not converge ends the run; the ones before it
    // are written and reported all the same (exit status 3).
    if states.is_empty() {
        return Err(ScenarioError::Failed(failure.unwrap_or_default()));
    }
    for (_, name, text) in &snaps {
        sink.write(name, text.as_bytes())?;
    }
    if out.is_some() {
        let entries: Vec<(f64, String)> = snaps.iter().map(|(e, n, _)| (*e, n.clone())).collect();
        sink.write("dcone.pvd", crate::output::vtk::pvd(&entries).as_bytes())?;
    }
    let w_th = theory_free_width();
    let branch = ce::cone_branch(0.01, 1.2, 119);
    let at = |eps: f64| theory_at(&branch, eps);
    let f0 = |eps: f64| at(eps).0;
    let tilt = |eps: f64| theory_at_with_tilt(&branch, eps).2;
    // Core factor ln(Rp/R*) from the smallest push: F R/B = ln(Rp/R*) F₀(ε).
    let ln_core = states[0].force_scaled / f0(states[0].eps);
    let mut t = String::new();
    let _ = writeln!(
        t,
        "d-cone (seed 001 §4): Rp/h = {}, R/Rp = {}, {} nodes ({} disc, {} elasticity), push offset {} R",
        o.rp_over_h, o.rim, nodes, o.disc, o.elasticity, o.offset
    );
    let w_q_th = theory_width_at(LIFT_FRACTION);
    let _ = writeln!(
        t,
        "2s_c: fold width (arc length on the unit sphere of generators; th(ε): large-deflection theory), fitted with the theory's profile; S: total arc length; ρ/R: measuring circle (1: the rim)"
    );
    let _ = writeln!(
        t,
        "{:>6} {:>10} {:>8} {:>9} {:>7} {:>8} {:>6} {:>6} {:>4} {:>5} {:>5} {:>8} {:>6} {:>6} {:>6} {:>5} {:>8} {:>11} {:>7}",
        "ε",
        "F R/κ",
        "2s_c°",
        "th(ε)°",
        "fit res",
        "2s_c5%°",
        "S/2π",
        "lift/h",
        "ρ/R",
        "folds",
        "at°",
        "F/F₀fit",
        "β°",
        "β₀th°",
        "cost%",
        "str%",
        "contacts",
        "force evals",
        "s"
    );
    let mut rows = Vec::new();
    for s in &states {
        let fit = s.force_scaled / (ln_core * f0(s.eps));
        let (cost, tilt_th) = (width_cost(s.free_width), tilt(s.eps));
        let _ = writeln!(
            t,
            "{:>6.3} {:>10.4} {:>8.1} {:>9.1} {:>7.3} {:>8.1} {:>6.4} {:>6.2} {:>4.2} {:>5} {:>5.0} {:>8.3} {:>6.1} {:>6.1} {:>6.1} {:>5.1} {:>8} {:>11} {:>7.1}",
            s.eps,
            s.force_scaled,
            s.free_width.to_degrees(),
            at(s.eps).1.to_degrees(),
            s.fit_residual,
            s.width_at_fraction.to_degrees(),
            s.arc_length / (2.0 * PI),
            s.max_lift * o.rp_over_h,
            s.measure_radius,
            s.folds,
            s.fold_azimuth.to_degrees(),
            fit,
            s.fold_tilt.to_degrees(),
            tilt_th.to_degrees(),
            100.0 * cost,
            100.0 * s.stretching / (s.stretching + s.bending),
            s.self_contacts,
            s.iterations,
            s.seconds
        );
        rows.push(vec![
            s.eps,
            s.force,
            s.force_scaled,
            s.free_width,
            s.fit_residual,
            s.width_at_fraction,
            s.arc_length,
            s.max_lift,
            s.measure_radius,
            s.inner_widths[0],
            s.inner_widths[1],
            s.folds as f64,
            s.fold_azimuth,
            s.stretching,
            s.bending,
            f0(s.eps),
            cost,
            s.fold_tilt,
            tilt_th,
            s.fold_tilt_azimuth,
            s.iterations as f64,
            s.seconds,
            s.self_contacts as f64,
            s.contact_energy,
        ]);
    }
    let _ = writeln!(
        t,
        "theory (one fold, small ε): 2s_c = {:.1}°, {:.1}° above {:.0} % of the largest elevation excess",
        w_th.to_degrees(),
        w_q_th.to_degrees(),
        100.0 * LIFT_FRACTION
    );
    let _ = writeln!(
        t,
        "cost%: bending energy of a fold of the measured width over the 139° fold's (small deflection, contact lines held; 120°: {:.1} %, 110°: {:.1} %; wider than 139° would pass below the rim); str%: stretching share of the elastic energy; β: signed polar angle of the steepest generator inside the rim (90° flat, 0 vertical, < 0 tipped over towards the axis), β₀th: the theory's fold centre",
        100.0 * width_cost(120f64.to_radians()),
        100.0 * width_cost(110f64.to_radians())
    );
    let _ = writeln!(
        t,
        "fitted core factor ln(Rp/R*) = {ln_core:.3} (from ε = {})",
        states[0].eps
    );
    if states.len() >= 3 {
        // The paper's fig. 13/15 collapse: F R/κ = ln(Rp/R*) F₀(ε), with
        // ln(Rp/R*) from a line through all the points (its intercept is
        // the departure from the pure d-cone at small push depths).
        // A line through (x, y): slope, intercept, rms deviation.
        let line = |x: &[f64], y: &[f64]| {
            let (slope, icpt) = super::fit_line(x, y);
            let ss: f64 = x.iter().zip(y).map(|(u, v)| (v - slope * u - icpt).powi(2)).sum();
            (slope, icpt, (ss / x.len() as f64).sqrt())
        };
        let (g, f): (Vec<f64>, Vec<f64>) = states.iter().map(|s| (f0(s.eps), s.force_scaled)).unzip();
        let (slope, icpt, rms) = line(&g, &f);
        let _ = writeln!(
            t,
            "F R/κ vs F₀(ε): ln(Rp/R*) = {slope:.3}, intercept {icpt:.3} ({:.1} % of F at the largest ε), rms deviation {:.2} %",
            100.0 * icpt / f[f.len() - 1],
            100.0 * rms / f[f.len() - 1]
        );
        let (e, f): (Vec<f64>, Vec<f64>) = states.iter().map(|s| (s.eps, s.force_scaled)).unzip();
        let (slope, icpt, rms) = line(&e, &f);
        let _ = writeln!(
            t,
            "F R/κ vs ε: slope {slope:.2}, intercept {icpt:.3} ({:.1} % of F at the largest ε), rms deviation from the line {:.2} %",
            100.0 * icpt / f[f.len() - 1],
            100.0 * rms / f[f.len() - 1]
        );
    }
    sink.write(
        "dcone.csv",
        csv(
            &[
                "eps",
                "force_N",
                "force_R_over_kappa",
                "free_width_rad",
                "fit_residual",
                "width_above_5pc_rad",
                "arc_length_rad",
                "max_lift_m",
                "measure_radius_over_r",
                "free_width_at_0.8r_rad",
                "free_width_at_0.6r_rad",
                "folds",
                "fold_azimuth_rad",
                "stretching_J",
                "bending_J",
                "theory_f0",
                "width_bending_cost",
                "fold_tilt_rad",
                "theory_fold_tilt_rad",
                "fold_tilt_azimuth_rad",
                "force_evaluations",
                "seconds",
                "self_contacts",
                "contact_energy_J",
            ],
            &rows,
        )
        .as_bytes(),
    )?;
    sink.write(
        "dcone.json",
        serde_json::to_string_pretty(&serde_json::json!({
            "options": o, "nodes": nodes, "states": states, "theory_free_width_rad": w_th,
            "theory_width_above_5pc_rad": w_q_th,
            "theory_free_width_at_eps_rad": states.iter().map(|s| at(s.eps).1).collect::<Vec<_>>(),
            "fitted_ln_rp_over_rcore": ln_core, "stopped": failure }))
        .unwrap()
        .as_bytes(),
    )?;
    t.push_str(&sink.footer());
    super::finish_with_state(t, failure, state.as_deref(), states.len(), o.eps.len(), "push depths")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_d_cone_state_file_round_trips_and_refuses_what_is_not_this_run() {
        let o = DconeOptions::default();
        let options = serde_json::to_string(&o).unwrap();
        // The counts (folds, contacts, evaluations) are whole, `converged` 1.
        let row: [f64; 23] = std::array::from_fn(|i| match i {
            12 | 18 | 20 => (i * 1000) as f64,
            22 => 1.0,
            _ => 0.1 * i as f64 + 1e-17,
        });
        let mut row_nan = row;
        row_nan[10] = f64::NAN;
        let x = vec![DVec3::new(1.0, -2.0, 1e-300); 3];
        let kept = vec![
            (DconeState::from_row(&row), x.clone()),
            (DconeState::from_row(&row_nan), x.clone()),
        ];
        let b = state_to_bytes(&options, &kept);
        let back = state_from_bytes(&b, &options, 3).unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!(back[0].0.to_row().map(f64::to_bits), row.map(f64::to_bits));
        assert_eq!(back[1].0.to_row().map(f64::to_bits), row_nan.map(f64::to_bits));
        assert_eq!(back[1].1, x);
        // A larger limit of evaluations continues; another option does not.
        let more = serde_json::to_string(&DconeOptions {
            max_evals: 10,
            ..o.clone()
        })
        .unwrap();
        assert!(state_from_bytes(&b, &more, 3).is_ok());
        let other = serde_json::to_string(&DconeOptions { tolerance: 1e-3, ..o }).unwrap();
        assert!(state_from_bytes(&b, &other, 3).unwrap_err().contains("other options"));
        assert!(state_from_bytes(&b, &options, 4).unwrap_err().contains("3 nodes"));
        for cut in [0, 7, 20, b.len() - 1] {
            assert!(
                state_from_bytes(&b[..cut], &options, 3)
                    .unwrap_err()
                    .contains("truncated")
            );
        }
        let mut longer = b.clone();
        longer.push(0);
        assert!(state_from_bytes(&longer, &options, 3).is_err());
    }

    #[test]
    fn the_command_line_defaults_are_the_options_defaults() {
        use clap::Parser;
        #[derive(Parser)]
        struct D {
            #[command(flatten)]
            o: DconeOptions,
        }
        #[derive(Parser)]
        struct R {
            #[command(flatten)]
            o: crate::scenario::ridge::RidgeOptions,
        }
        let d = D::try_parse_from(["dcone"]).unwrap().o;
        assert_eq!(format!("{d:?}"), format!("{:?}", DconeOptions::default()));
        let r = R::try_parse_from(["ridge"]).unwrap().o;
        assert_eq!(
            format!("{r:?}"),
            format!("{:?}", crate::scenario::ridge::RidgeOptions::default())
        );
        // A flag that differs is seen, and --no-contacts switches contacts off.
        let d = D::try_parse_from(["dcone", "--no-contacts", "--eps", "0.2,0.3"])
            .unwrap()
            .o;
        assert!(!d.contacts && d.eps == [0.2, 0.3]);
        assert_ne!(format!("{d:?}"), format!("{:?}", DconeOptions::default()));
    }

    #[test]
    fn free_regions_are_found_round_the_circle() {
        let mut c = vec![true; 36];
        for i in [34, 35, 0, 1, 2] {
            c[i] = false;
        }
        c[10] = false;
        let (w, centre, n) = free_regions(&c);
        assert_eq!(n, 2);
        assert!((w - 5.0 * 10f64.to_radians()).abs() < 1e-12);
        // The run 34..=2 is centred on bin boundary 0.5 bins past 0: 5°.
        assert!((centre.to_degrees() - 5.0).abs() < 1e-9, "{}", centre.to_degrees());
        assert_eq!(free_regions(&[false; 8]).2, 1);
        assert_eq!(free_regions(&[true; 8]), (0.0, 0.0, 0));
    }

    #[test]
    fn the_seed_cone_is_inextensible_and_its_fold_is_found_by_the_fit() {
        let (a, r) = (0.05, 0.5);
        let mesh = lattice::generate(Shape::Disk { diameter: 2.0 }, a, 0.0);
        let x0 = mesh.reference.clone();
        let held: Vec<bool> = x0.iter().map(|p| p.length() <= 1.01 * a).collect();
        for (width, eps) in [(139f64, 0.1), (100.0, 0.2), (180.0, 0.1)] {
            let (x, amp) = seed_cone(&x0, DVec3::ZERO, eps, r, width.to_radians(), PI, &held).unwrap();
            // Edges away from the apex keep their length (the cone is isometric).
            let mut worst: f64 = 0.0;
            for t in &mesh.triangles {
                for (i, j) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                    let (i, j) = (i as usize, j as usize);
                    if x0[i].length() > 0.3 && x0[j].length() > 0.3 {
                        let l0 = (x0[i] - x0[j]).length();
                        worst = worst.max(((x[i] - x[j]).length() - l0).abs() / l0);
                    }
                }
            }
            assert!(worst < 0.02, "{width}°: edge strain {worst}");
            // The contact generators pass through the rim (z = 0 at radius R),
            // the fold is lifted, centred at 180°.
            let lift = rim_lift(&x, &mesh.triangles, DVec3::ZERO, r, 0.0, 360);
            assert!(
                lift[0].abs() < 0.02 * eps * r && lift[90].abs() < 0.02 * eps * r,
                "{} {}",
                lift[0],
                lift[90]
            );
            assert!(lift[180] > 0.5 * amp * r, "{} vs {amp}", lift[180]);
            // The steepest generator is the fold's centre line, at the
            // elevation atan ε + A (1°, 2.5° rays).
            let tip = DVec3::new(0.0, 0.0, -eps * r);
            let (beta, psi) = steepest_generator(&x0, &x, DVec3::ZERO, tip, a, (1.5 * a, r), 144);
            let expect = 0.5 * PI - (eps.atan() + amp);
            assert!(
                (beta - expect).abs() < 1f64.to_radians() && (psi - PI).abs() < 0.03,
                "{width}°: β = {}° at {}° vs {}°",
                beta.to_degrees(),
                psi.to_degrees(),
                expect.to_degrees()
            );
            // On the rim and on a smaller circle (a cone: the same fold).
            for rho in [r, 0.6 * r] {
                let lift = rim_lift(&x, &mesh.triangles, DVec3::ZERO, rho, 0.0, 360);
                let (ex, arc, az) = sphere_profile(&lift, DVec3::ZERO, rho, r, 0.0, DVec3::new(0.0, 0.0, -eps * r));
                assert!((arc - 2.0 * PI).abs() < 0.01, "arc length {arc}");
                let (w, c, fa, res) = fit_fold(&ex, arc);
                assert!(
                    (w.to_degrees() - width).abs() < 2.0,
                    "fit {}° vs {width}°",
                    w.to_degrees()
                );
                assert!((fa - amp).abs() < 0.03 * amp, "{fa} vs {amp}");
                let c = az[(c / arc * 360.0) as usize];
                assert!(
                    (c.to_degrees() - 180.0).abs() < 1.5 && res < 0.02,
                    "{} {res}",
                    c.to_degrees()
                );
                let (wq, _, n) = lifted_regions(&ex, LIFT_FRACTION * fa);
                assert_eq!(n, 1);
                let expect = theory_width_at(LIFT_FRACTION) * width / 139.0;
                // (2° on the rim; the inner circle crosses fewer triangles.)
                assert!(
                    (wq - expect).abs() < (2.0 * r / rho).to_radians(),
                    "{} vs {}",
                    wq.to_degrees(),
                    expect.to_degrees()
                );
            }
        }
        assert!((theory_free_width().to_degrees() - 139.0).abs() < 0.1);
    }
}
