//! The simulation: state arrays, force terms, the integrator and the
//! energy books.
//!
//! Run-loop order (one call to [`Simulation::step`], the "OBABO" splitting):
//! 1. damping over half a step, integrated exactly: `v ← v e^{−γΔt/2}` (a
//!    beam sheet with per-DOF damping: per component along each node's body
//!    axes, with its own rate); the kinetic energy it removes is added to
//!    the dissipated energy;
//! 2. half kick `v += F/m Δt/2`, drift `x += v Δt`;
//! 3. the confinement advances to t + Δt;
//! 4. contact lists are updated if needed; all forces are computed at the
//!    new positions; the confinement books its work (trapezoidal in time);
//! 5. half kick `v += F/m Δt/2`, then damping over half a step as in 1.
//!
//! Steps 2–5 are the symplectic leapfrog of thesis §3.5 (eqs. 3.14, 3.16)
//! with positions and velocities known at the same time. Damping acts at
//! full steps only, where it changes the leapfrog's kinetic energy
//! (see [`Simulation::leapfrog_kinetic_energy`]) by exactly what is booked
//! as dissipated, so work = Δ(energy) + dissipation holds to the bounded
//! O(Δt²) error of the leapfrog, with no drift.

use crate::beam::math as bm;
use crate::confinement::{Confinement, ConfinementObs};
use crate::contact::{ContactModel, ContactStats};
use crate::forces::{EnergyKind, ForceTerm};
use crate::par::{self, SharedMut};
use crate::topology::Topology;
use glam::DVec3;

/// Energies by kind at the last force evaluation (J).
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct Energies {
    pub stretching: f64,
    pub bending: f64,
    /// Sheet–sheet contact energy without the adhesion part.
    pub contact: f64,
    /// Adhesion energy (negative) (J).
    pub adhesion: f64,
    pub wall: f64,
}

impl Energies {
    pub fn potential(&self) -> f64 {
        self.stretching + self.bending + self.contact + self.adhesion + self.wall
    }
    fn add(&mut self, kind: EnergyKind, e: f64) {
        match kind {
            EnergyKind::Stretching => self.stretching += e,
            EnergyKind::Bending => self.bending += e,
            EnergyKind::Contact => self.contact += e,
            EnergyKind::Wall => self.wall += e,
        }
    }
}

/// A numerical failure, with what a user needs to fix it.
#[derive(Debug, thiserror::Error)]
pub enum BlowUp {
    #[error(
        "step {step}: node {node} moved {moved:.3e} m in one step ({frac:.2} of the sheet thickness h); \
         the dynamics is no longer resolved. Likely cause: time step too large for the stiffest term \
         (try a smaller integrator.safety or integrator.time_step), or a compression too fast for the sheet to follow"
    )]
    TooFast {
        step: u64,
        node: usize,
        moved: f64,
        frac: f64,
    },
    #[error(
        "step {step}: {what} is not finite ({value}); the integration has diverged. Likely cause: time step too large"
    )]
    NonFinite { step: u64, what: &'static str, value: f64 },
    #[error(
        "step {step}: the energy grew {excess:.3e} J more than the work done on the sheet ({work:.3e} J); \
         the integration is unstable. Likely cause: time step too large for the stiffest term \
         (contact or wall stiffness too high for the time step)"
    )]
    EnergyJump { step: u64, excess: f64, work: f64 },
    #[error(
        "step {step}: a node is {depth:.3e} m outside the confining shell ({frac:.2} h); it is escaping. \
         Likely cause: the shell shrinks too fast or the wall stiffness (confinement.stiffness) is too low"
    )]
    Escape { step: u64, depth: f64, frac: f64 },
    #[error(
        "step {step}: the Metropolis test trapped the sheet {count} times in {judged} judged steps \
         (each time {ESCAPE_AFTER} steps in a row failed the test, the last one replaced by a step of \
         {ESCAPE_SUBSTEPS} substeps taken unjudged); the time step is far too large for the sheet at this temperature \
         (try a smaller integrator.time_step)"
    )]
    Rejected { step: u64, count: u64, judged: u64 },
}

/// The ESCAPE_AFTER-th rejection in a row is not made: that step is
/// taken unjudged instead, as [`ESCAPE_SUBSTEPS`] velocity-Verlet substeps
/// (a trapped chain, see [`Simulation::judged_step`]).
pub const ESCAPE_AFTER: u64 = 20;

/// Substeps of the unjudged step that frees a trapped chain.
pub const ESCAPE_SUBSTEPS: u32 = 256;

/// A run stops once more than this many steps had to be freed, plus one
/// per [`ESCAPE_RATE`] judged steps: then the time step, not a rare
/// shape, is the cause.
const ESCAPE_FLOOR: u64 = 10;
const ESCAPE_RATE: u64 = 100_000;

/// Substeps of the second (delayed-rejection) proposal of a judged step.
pub const RETRY_SUBSTEPS: u32 = 16;

/// A judged step is retried only if its first proposal lost more than this
/// many k_BT (see [`Simulation::judged_step`]).
pub const RETRY_THRESHOLD: f64 = 1.0;

/// The largest shadow term Δt²|F_i|²/(8m) of one node, in k_BT (see
/// [`Simulation::judged_step`]): about 50× that of a node at a typical
/// thermal force at the default step.
pub const SHADOW_CAP: f64 = 0.5;

/// The end of a judged step's Hamiltonian part (see `Simulation::verlet`).
struct Proposal {
    /// H = V + ½ m v² less the work done by the confinement (J).
    h: f64,
    /// Σ|F|² (N²).
    f2: f64,
    /// The shadow term Σ min(Δt²|F_i|²/(8m), cap) (J).
    shadow: f64,
    /// Largest displacement of a node in one substep (m).
    moved: f64,
}

/// How the Metropolis test of the Langevin steps went
/// (`thermostat.metropolis`).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct MetropolisStats {
    /// Steps judged (heated, nothing moving the sheet from outside).
    pub judged: u64,
    /// Steps whose first proposal was rejected after losing more than
    /// [`Simulation::retry_threshold`] k_BT and that were retried with
    /// [`RETRY_SUBSTEPS`] substeps.
    pub retried: u64,
    /// Retries that were accepted.
    pub retry_accepted: u64,
    /// Steps rejected (positions restored, velocities reversed): at the
    /// first stage where no retry was made, or at both.
    pub rejected: u64,
    /// Σ ΔH of the accepted steps (J, with the leapfrog kinetic energy of
    /// the books, [`Simulation::total_energy`]): the energy the integration made or
    /// lost in judged steps. It has zero mean in equilibrium and wanders as
    /// a random walk of a few k_BT per step's error; the balance check
    /// ([`Simulation::check_health`]) leaves it out.
    pub energy_error: f64,
    /// Steps taken unjudged in place of the [`ESCAPE_AFTER`]-th rejection in a row, as
    /// [`ESCAPE_SUBSTEPS`] substeps (their energy error is booked in
    /// `energy_error`).
    pub escaped: u64,
    /// Rejections in a row just now.
    #[serde(skip)]
    pub consecutive: u64,
}

/// The friction (and, with a bath, noise) of one O half step, the same
/// for every node: decay c = e^{−γΔt/2}, noise amplitude √((1 − c²)k_BT/m)
/// and the noise stream key. `offset` shifts the node index of the noise
/// stream (0 for translations, N for rotations).
#[derive(Clone, Copy)]
struct HalfStepBath {
    decay: f64,
    noise: Option<(crate::thermostat::Thermostat, u64, f64)>,
    offset: usize,
    /// Per-node factor √(m̄/m_i) on the noise amplitude (lumped masses;
    /// None: uniform masses).
    scale: Option<SharedMut<f64>>,
}

/// One O half step (friction and noise) on the velocity of a node.
trait OStep: Sync {
    /// The O half step on velocity `v` of node `i`.
    fn apply(&self, v: DVec3, i: usize) -> DVec3;
}

impl OStep for HalfStepBath {
    #[inline(always)]
    fn apply(&self, v: DVec3, i: usize) -> DVec3 {
        let mut out = v * self.decay;
        if let Some((t, key, sigma)) = &self.noise {
            // SAFETY: read only; i < N, the length of the scale array.
            let s = self.scale.map_or(*sigma, |p| *sigma * unsafe { *p.0.add(i) });
            out += DVec3::from_array(t.xi(*key, self.offset + i)) * s;
        }
        out
    }
}

/// The O half step of a beam sheet with per-DOF damping (`model.damping_ratio`):
/// per node, the velocity's components along the node's body axes (from its
/// orientation q) decay with their own rates, `c_d = e^{−(γ_u + γ_d)Δt/2}`,
/// and receive noise `√(1 − c_d²) √(k_BT/M) ξ_d` (ξ along the body axes).
/// Exact for each component, so the kinetic energy it removes is booked
/// exactly, as for the uniform step.
struct DofBath<'a> {
    /// The orientations (read only here; a raw pointer because the
    /// rotational pass writes q[i] after its O steps on node i).
    q: SharedMut<bm::Quat>,
    coef: &'a [[f64; 12]],
    /// 0: translations, 6: rotations.
    block: usize,
    offset: usize,
    /// Thermostat, key and √(k_BT/M).
    noise: Option<(crate::thermostat::Thermostat, u64, f64)>,
}

impl OStep for DofBath<'_> {
    #[inline(always)]
    fn apply(&self, v: DVec3, i: usize) -> DVec3 {
        // SAFETY: i < N = the length of q (asserted in `dof_bath`); q[i] is
        // written only by the thread that handles node i, after this read.
        let qi = unsafe { *self.q.0.add(i) };
        let r = bm::qmatrix(qi).map(DVec3::from_array);
        let c = &self.coef[i][self.block..self.block + 6];
        let mut b = [r[0].dot(v) * c[0], r[1].dot(v) * c[1], r[2].dot(v) * c[2]];
        if let Some((t, key, s)) = &self.noise {
            let xi = t.xi(*key, self.offset + i);
            for d in 0..3 {
                b[d] += c[3 + d] * *s * xi[d];
            }
        }
        r[0] * b[0] + r[1] * b[1] + r[2] * b[2]
    }
}

/// The per-DOF O half step `half` of the step that starts at `step`, on the
/// translations (`rot = false`, mass `mass`) or rotations (inertia
/// `inertia`) of a beam sheet with orientations `q` (N of them) and
/// prepared coefficients `coef`.
#[allow(clippy::too_many_arguments)]
fn dof_bath(
    q: SharedMut<bm::Quat>,
    coef: &[[f64; 12]],
    n: usize,
    thermostat: Option<crate::thermostat::Thermostat>,
    step: u64,
    half: u64,
    rot: bool,
    inertia: f64,
) -> DofBath<'_> {
    assert_eq!(coef.len(), n);
    DofBath {
        q,
        coef,
        block: if rot { 6 } else { 0 },
        offset: if rot { n } else { 0 },
        noise: thermostat.map(|t| (t, t.key(step, half), (t.kt(step) / inertia).sqrt())),
    }
}

/// The closing B(Δt/2) O(Δt/2) of a step on one node; returns the drop of
/// |v|² (for the dissipation books). One function for the fused and the
/// separate (`sync`) path, so both give the same bits.
/// With lumped masses `w` = m̄/m_i of the node: the kick is F Δt/(2 m_i)
/// and the drop is weighted by m_i/m̄ (w = 1: uniform masses, the same
/// bits as without weights).
#[inline(always)]
fn close_half_step<B: OStep>(v: &mut DVec3, f: DVec3, kick: f64, bath: &B, node: usize, (w, inv): (f64, f64)) -> f64 {
    let vv = *v + f * (kick * w);
    let v2 = vv.length_squared();
    *v = bath.apply(vv, node);
    (v2 - v.length_squared()) * inv
}

/// The nodes' mass weights w_i = m̄/m_i and their inverses m_i/m̄: the
/// passes are monomorphised for [`Uniform`] (w = 1, folded away: the
/// same code and bits as without weights) and for [`Lumped`].
trait Weights: Copy + Sync {
    fn w(&self, i: usize) -> f64;
    fn inv(&self, i: usize) -> f64;
}

#[derive(Clone, Copy)]
struct Uniform;

impl Weights for Uniform {
    #[inline(always)]
    fn w(&self, _: usize) -> f64 {
        1.0
    }
    #[inline(always)]
    fn inv(&self, _: usize) -> f64 {
        1.0
    }
}

#[derive(Clone, Copy)]
struct Lumped<'a>(&'a [f64], &'a [f64]);

impl Weights for Lumped<'_> {
    #[inline(always)]
    fn w(&self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline(always)]
    fn inv(&self, i: usize) -> f64 {
        self.1[i]
    }
}

/// `$body` with `$w` bound to the mass weights `$mw` (an
/// `Option<(&[f64], &[f64])>`): [`Uniform`] or [`Lumped`].
macro_rules! with_weights {
    ($mw:expr, $w:ident => $body:expr) => {
        match $mw {
            None => {
                let $w = Uniform;
                $body
            }
            Some((a, b)) => {
                let $w = Lumped(a, b);
                $body
            }
        }
    };
}

/// The translational pass of a step: [closing B O of the previous step if
/// `pending`], O(Δt/2) B(Δt/2) A(Δt), forces zeroed. Returns [dissipated
/// (pending half), dissipated, max squared displacement, max squared
/// displacement since the contact-list build].
#[allow(clippy::too_many_arguments)]
fn drift_pass<B: OStep, W: Weights>(
    n: usize,
    scratch: &mut [[f64; 4]],
    (x, v, f): (SharedMut<DVec3>, SharedMut<DVec3>, SharedMut<DVec3>),
    xb: Option<SharedMut<DVec3>>,
    dbuf: Option<SharedMut<f32>>,
    pending: bool,
    bath_b: &B,
    bath_a: &B,
    kick: f64,
    dt: f64,
    half_m: f64,
    w: W,
) -> [f64; 4] {
    par::chunked_reduce(
        n,
        scratch,
        [0.0, 0.0, 0.0, 0.0],
        |a, b| [a[0] + b[0], a[1] + b[1], a[2].max(b[2]), a[3].max(b[3])],
        |r| {
            let (mut db, mut d, mut m, mut mb) = (0.0, 0.0, 0.0f64, 0.0f64);
            for i in r {
                // SAFETY: node i belongs to this chunk only.
                let (xi, vi, fi) = unsafe { (x.get(i), v.get(i), f.get(i)) };
                let (wi, inv) = (w.w(i), w.inv(i));
                if pending {
                    db += close_half_step(vi, *fi, kick, bath_b, i, (wi, inv));
                }
                let v2 = vi.length_squared();
                let mut vv = bath_a.apply(*vi, i);
                d += (v2 - vv.length_squared()) * inv;
                vv += *fi * (kick * wi);
                *fi = DVec3::ZERO;
                let dx = vv * dt;
                m = m.max(dx.length_squared());
                *xi += dx;
                *vi = vv;
                if let Some(xb) = &xb {
                    // SAFETY: read-only; the build positions are not
                    // written during this pass.
                    let d2 = (*xi - unsafe { *xb.get(i) }).length_squared();
                    mb = mb.max(d2);
                    if let Some(dbuf) = &dbuf {
                        // SAFETY: node i belongs to this chunk only.
                        unsafe { *dbuf.get(i) = crate::contact::displacement_bound(d2) };
                    }
                }
            }
            [db * half_m, d * half_m, m, mb]
        },
    )
}

/// The rotational pass: [closing B O if `pending`], O(Δt/2) B(Δt/2) on ω
/// and the drift q ← normalize(exp(ωΔt) q); zeroes the moments. The
/// orientations are read by the O steps (per-DOF damping) before they are
/// updated, node by node.
#[allow(clippy::too_many_arguments)]
fn rotate_pass<B: OStep>(
    n: usize,
    scratch: &mut [[f64; 4]],
    (w, m, q): (SharedMut<DVec3>, SharedMut<DVec3>, SharedMut<bm::Quat>),
    pending: bool,
    bath_b: &B,
    bath_a: &B,
    kick: f64,
    dt: f64,
    half_i: f64,
) -> [f64; 4] {
    par::chunked_reduce(
        n,
        scratch,
        [0.0; 4],
        |a, b| [a[0] + b[0], a[1] + b[1], 0.0, 0.0],
        |r| {
            let (mut db, mut d) = (0.0, 0.0);
            for i in r {
                // SAFETY: node i belongs to this chunk only (the baths read
                // q[i] only, before it is written below).
                let (wi, mi) = unsafe { (w.get(i), m.get(i)) };
                if pending {
                    db += close_half_step(wi, *mi, kick, bath_b, i, (1.0, 1.0));
                }
                let w2 = wi.length_squared();
                let mut ww = bath_a.apply(*wi, i);
                d += w2 - ww.length_squared();
                ww += *mi * kick;
                *mi = DVec3::ZERO;
                let th = ww * dt;
                let qi = unsafe { q.get(i) };
                *qi = bm::qnormalize(bm::qmul(bm::qexp(th.to_array()), *qi));
                *wi = ww;
            }
            [db * half_i, d * half_i, 0.0, 0.0]
        },
    )
}

/// One pass of a Metropolis-judged step: [the O half step `bath`, booked],
/// then the kick v += F·`kick`, and, with `save`, a copy of the positions
/// and the new velocities. Returns [the energy the O step removed
/// (½ M Σ(|v_before|² − |v_after|²)), Σ|v|² after, Σ|F|², the shadow term
/// Σ min(lf |F_i|², cap) of `shadow` = (lf, cap)].
#[allow(clippy::too_many_arguments)]
fn judged_pass<B: OStep, W: Weights>(
    n: usize,
    scratch: &mut [[f64; 4]],
    (v, f): (SharedMut<DVec3>, &[DVec3]),
    kick: f64,
    bath: Option<&B>,
    save: Option<(&[DVec3], SharedMut<DVec3>, SharedMut<DVec3>)>,
    (lf, cap): (f64, f64),
    w: W,
) -> [f64; 4] {
    par::chunked_reduce(
        n,
        scratch,
        [0.0; 4],
        |a, b| [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]],
        |r| {
            let (mut d, mut v2, mut f2, mut sh) = (0.0, 0.0, 0.0, 0.0);
            for i in r {
                // SAFETY: node i belongs to this chunk only.
                let vi = unsafe { v.get(i) };
                let (wi, inv) = (w.w(i), w.inv(i));
                if let Some(b) = bath {
                    let before = vi.length_squared();
                    *vi = b.apply(*vi, i);
                    d += (before - vi.length_squared()) * inv;
                }
                if kick != 0.0 {
                    *vi += f[i] * (kick * wi);
                }
                v2 += vi.length_squared() * inv;
                let fi2 = f[i].length_squared() * wi;
                f2 += fi2;
                sh += (lf * fi2).min(cap);
                if let Some((x, sx, sv)) = &save {
                    // SAFETY: node i belongs to this chunk only.
                    unsafe {
                        *sx.get(i) = x[i];
                        *sv.get(i) = *vi;
                    }
                }
            }
            [d, v2, f2, sh]
        },
    )
}

/// The closing B(Δt/2) O(Δt/2) on every node (the `sync` of a step);
/// returns the energy removed, ½ M Σ (|v_before|² − |v_after|²).
#[allow(clippy::too_many_arguments)]
fn close_pass<B: OStep, W: Weights>(
    n: usize,
    scratch: &mut [f64],
    v: SharedMut<DVec3>,
    f: &[DVec3],
    kick: f64,
    bath: &B,
    half_m: f64,
    w: W,
) -> f64 {
    par::chunked_sum(n, scratch, |r| {
        let mut d = 0.0;
        for i in r {
            // SAFETY: disjoint chunks.
            d += close_half_step(unsafe { v.get(i) }, f[i], kick, bath, i, (w.w(i), w.inv(i)));
        }
        d * half_m
    })
}

pub struct Simulation {
    pub topo: Topology,
    /// Reference (material) positions.
    pub x0: Vec<DVec3>,
    pub x: Vec<DVec3>,
    pub v: Vec<DVec3>,
    pub f: Vec<DVec3>,
    /// Node mass (kg): the mean node mass m̄; each node's with
    /// [`Simulation::set_node_masses`] (lumped masses), else uniform.
    pub mass: f64,
    /// Lumped masses: w_i = m̄/m_i per node (None: every node m̄).
    pub(crate) mass_weights: Option<Vec<f64>>,
    /// Their inverses m_i/m̄.
    mass_inv: Option<Vec<f64>>,
    /// √w_i, the factor on each node's noise amplitude.
    noise_scale: Option<Vec<f64>>,
    /// Time step (s).
    pub dt: f64,
    /// Viscous damping rate γ (1/s): force −γ m v.
    pub damping: f64,
    /// Sheet thickness h (m), for the blow-up criteria.
    pub thickness: f64,
    pub elastic: Vec<Box<dyn ForceTerm>>,
    pub contact: Option<Box<dyn ContactModel>>,
    pub confinement: Option<Box<dyn Confinement>>,
    pub step: u64,
    pub time: f64,
    /// Work done on the sheet by the confinement, integrated (J).
    pub work: f64,
    /// Energy removed by damping, integrated (J); with a thermostat, the net
    /// energy given to the heat bath (friction minus random kicks).
    pub dissipated: f64,
    pub energies: Energies,
    /// Langevin heat bath acting in the damping substeps (None: plain
    /// viscous damping, i.e. zero temperature).
    pub thermostat: Option<crate::thermostat::Thermostat>,
    /// Beam-element sheet with its rotational state (`model.kind = "beam"`);
    /// None for the Seung model (no rotational degrees of freedom).
    pub beam: Option<crate::forces::beam::BeamTerm>,
    /// Judge each heated step by a Metropolis test on its energy error
    /// (generalised hybrid Monte Carlo); see [`Simulation::step`].
    pub metropolis: bool,
    /// The test judges H = V + ½ m v² instead of the shadow energy
    /// H − Δt²/(8m) Σ|F|² (see [`Simulation::judged_step`]).
    pub metropolis_exact: bool,
    /// A rejected first proposal is retried only if it lost more than this
    /// many k_BT (default [`RETRY_THRESHOLD`]; 0 retries every rejection).
    pub retry_threshold: f64,
    pub metropolis_stats: MetropolisStats,
    /// Positions and velocities at the start of a judged step, and at the
    /// end of its second proposal.
    saved: (Vec<DVec3>, Vec<DVec3>),
    saved2: (Vec<DVec3>, Vec<DVec3>),
    scratch: Vec<[f64; 4]>,
    scratch1: Vec<f64>,
    /// The closing half kick and damping of the last step are not done yet.
    pending: bool,
    /// Relaxation mode ([`crate::minimize::fire_simulation`]): a step
    /// neither advances the protocol (the confinement and `time` stay put)
    /// nor stops at a large displacement (a relaxation need not resolve
    /// the dynamics; FIRE's restarts handle overshoot).
    pub(crate) relaxing: bool,
}

impl Simulation {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        topo: Topology,
        x0: Vec<DVec3>,
        x: Vec<DVec3>,
        mass: f64,
        dt: f64,
        damping: f64,
        thickness: f64,
        elastic: Vec<Box<dyn ForceTerm>>,
        contact: Option<Box<dyn ContactModel>>,
        confinement: Option<Box<dyn Confinement>>,
    ) -> Self {
        let n = x.len();
        let mut s = Simulation {
            topo,
            x0,
            x,
            v: vec![DVec3::ZERO; n],
            f: vec![DVec3::ZERO; n],
            mass,
            mass_weights: None,
            mass_inv: None,
            noise_scale: None,
            dt,
            damping,
            thickness,
            elastic,
            contact,
            confinement,
            step: 0,
            time: 0.0,
            work: 0.0,
            dissipated: 0.0,
            energies: Energies::default(),
            thermostat: None,
            beam: None,
            metropolis: false,
            metropolis_exact: false,
            retry_threshold: RETRY_THRESHOLD,
            metropolis_stats: MetropolisStats::default(),
            saved: (Vec::new(), Vec::new()),
            saved2: (Vec::new(), Vec::new()),
            scratch: vec![[0.0; 4]; par::chunks_for(n)],
            scratch1: vec![0.0; par::chunks_for(n)],
            pending: false,
            relaxing: false,
        };
        s.compute_forces();
        s
    }

    pub fn nodes(&self) -> usize {
        self.x.len()
    }

    /// Give each node its own mass (kg; lumped masses of a mesh sheet):
    /// `self.mass` becomes their mean m̄, and the integrator, the noise
    /// (√(k_BT/m_i)), the kinetic energies and the books use m_i. The
    /// damping rate γ stays one rate for all nodes (friction −γ m_i v).
    /// Seung sheets only (a beam sheet's rotational inertia is per node
    /// uniform). Panics on a length other than the node count, a mass that
    /// is not finite and positive, or a beam sheet.
    pub fn set_node_masses(&mut self, masses: &[f64]) {
        assert_eq!(masses.len(), self.nodes(), "one mass per node");
        assert!(
            masses.iter().all(|m| m.is_finite() && *m > 0.0),
            "masses must be finite and positive"
        );
        assert!(self.beam.is_none(), "lumped masses are for Seung sheets");
        let mean = masses.iter().sum::<f64>() / masses.len() as f64;
        self.mass = mean;
        let w: Vec<f64> = masses.iter().map(|m| mean / m).collect();
        self.noise_scale = Some(w.iter().map(|w| w.sqrt()).collect());
        self.mass_inv = Some(masses.iter().map(|m| m / mean).collect());
        self.mass_weights = Some(w);
    }

    /// The mass of node `i` (kg).
    pub fn node_mass(&self, i: usize) -> f64 {
        self.mass / self.mass_weights.as_ref().map_or(1.0, |w| w[i])
    }

    /// Zero and recompute all forces at the current positions (a beam
    /// sheet's plastic state is not changed).
    pub fn compute_forces(&mut self) {
        self.f.iter_mut().for_each(|v| *v = DVec3::ZERO);
        self.accumulate_forces_with(None, false);
    }

    /// Zero and recompute all forces at the current positions, running a
    /// plastic beam sheet's return mapping as a time step does (its plastic
    /// state moves and the plastic work is booked).
    pub(crate) fn compute_forces_updating(&mut self) {
        self.f.iter_mut().for_each(|v| *v = DVec3::ZERO);
        self.accumulate_forces_with(None, true);
    }

    /// Attach a beam sheet (rotational state at rest) and recompute the forces.
    pub fn set_beam(&mut self, beam: crate::forces::beam::BeamTerm) {
        assert!(self.mass_weights.is_none(), "lumped masses are for Seung sheets");
        assert_eq!(beam.q.len(), self.nodes());
        self.beam = Some(beam);
        self.compute_forces();
    }

    /// Plastic work so far (J; 0 without a plastic beam sheet). It is
    /// included in `dissipated`.
    pub fn plastic_work(&self) -> f64 {
        self.beam.as_ref().map_or(0.0, |b| b.plastic_work)
    }

    /// Add all forces at the current positions into `f` (already zeroed).
    /// `max_disp`: the largest displacement since the last contact-list
    /// build, if the caller measured it.
    fn accumulate_forces_with(&mut self, max_disp: Option<f64>, plastic_update: bool) {
        let x = &self.x;
        let f = &mut self.f;
        let mut en = Energies::default();
        for t in &mut self.elastic {
            let e = t.add_forces_split(x, f);
            en.stretching += e.stretching;
            en.bending += e.bending;
        }
        if let Some(b) = &mut self.beam {
            let (s, bend, wp) = b.evaluate(x, f, plastic_update);
            en.stretching += s;
            en.bending += bend;
            self.dissipated += wp;
        }
        if let Some(c) = &mut self.contact {
            match max_disp {
                Some(d) => c.update_with_displacement(x, d),
                None => c.update(x),
            };
            let e = c.add_forces(x, f);
            let adh = c.adhesion_energy();
            en.add(c.kind(), e - adh);
            en.adhesion += adh;
            self.dissipated += c.take_dissipation();
        }
        if let Some(c) = &mut self.confinement {
            en.add(c.kind(), c.add_forces(x, f));
            self.work += c.take_work();
        }
        self.energies = en;
    }

    /// Advance one time step. Returns a diagnosis if the dynamics is no
    /// longer resolved.
    ///
    /// With [`Simulation::metropolis`] set, a heated step of a Seung sheet
    /// whose confinement (if any) stands still is a generalised hybrid Monte
    /// Carlo step (Horowitz 1991): O(Δt/2), then the Hamiltonian part
    /// B(Δt/2) A(Δt) B(Δt/2), accepted with probability min(1, e^{−ΔH/k_BT})
    /// of its energy error ΔH, else undone with the velocities reversed, then
    /// O(Δt/2). This samples the canonical distribution exactly even where
    /// the energy is not smooth: a triangle passing through a zero-area
    /// shape flips its normal and changes the hinge energy by O(κ) over a
    /// vanishing distance, which no finite step resolves and a plain
    /// Langevin step turns into heat.
    pub fn step(&mut self) -> Result<(), BlowUp> {
        if self.metropolis
            && !self.relaxing
            && self.beam.is_none()
            && let Some(t) = self.thermostat
        {
            let kt = t.kt(self.step);
            if kt > 0.0 && self.confinement.as_ref().is_none_or(|c| c.is_static()) {
                return self.judged_step(t, kt);
            }
        }
        self.single_step()
    }

    /// A Metropolis-judged Langevin step (see [`Simulation::step`]).
    fn judged_step(&mut self, bath: crate::thermostat::Thermostat, kt: f64) -> Result<(), BlowUp> {
        self.sync();
        let n = self.nodes();
        let half_m = 0.5 * self.mass;
        let dt = self.dt;
        // O(Δt/2), booked as in the plain step, with the energy and a copy
        // of the state z the Hamiltonian part starts from.
        let open = self.half_step_bath(self.step, 0);
        for s in [&mut self.saved.0, &mut self.saved.1] {
            s.resize(n, DVec3::ZERO);
        }
        let lf = dt * dt / (8.0 * self.mass);
        let cap = (lf, SHADOW_CAP * kt);
        let [d_open, v2_0, f2_0, shadow_0] = with_weights!(self.mass_weights.as_deref().zip(self.mass_inv.as_deref()), w => judged_pass(
            n,
            &mut self.scratch,
            (SharedMut::new(&mut self.v), &self.f),
            0.0,
            Some(&open),
            Some((
                &self.x,
                SharedMut::new(&mut self.saved.0),
                SharedMut::new(&mut self.saved.1),
            )),
            cap,
            w,
        ));
        // The energy the test judges: with `metropolis_exact`, H = V + ½ m v²
        // (exact canonical sampling); otherwise the shadow energy
        // H̃ = H − Σ min(Δt²|F_i|²/(8m), SHADOW_CAP k_BT). Velocity Verlet
        // conserves H − Δt²/(8m) Σ|F|² exactly for harmonic forces, so only
        // the anharmonic part of the error is judged, and there is no
        // systematic ΔH while potential and kinetic energy exchange (a sheet
        // heating up), which with H grows with the node count and stalls
        // large sheets. The cap keeps the chain's density
        // e^{−H̃/k_BT} from favouring the huge forces of a nearly flat
        // triangle: the shadow term of a node is at most SHADOW_CAP k_BT.
        // The chain samples e^{−H̃/k_BT} exactly: the configurational bias of
        // the plain step, O(Δt²).
        let exact = self.metropolis_exact;
        let judged = |p: &Proposal| if exact { p.h } else { p.h - p.shadow };
        let h0 = self.energies.potential() + half_m * v2_0;
        let start = Proposal {
            h: h0,
            f2: f2_0,
            shadow: shadow_0,
            moved: 0.0,
        };
        let h0_judged = judged(&start);
        // The books use the leapfrog kinetic energy ½ m v² − Δt²/(8m) Σ|F|²,
        // so the error booked for an accepted step is ΔH less the change
        // of that term.
        let book = |p: &Proposal| p.h - h0 - lf * (p.f2 - f2_0);
        let step = self.step;
        let draw = |salt: u64| {
            let key = crate::lattice::splitmix64(bath.key(step, 0) ^ salt);
            (key >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
        };
        let p = |dh: f64| if dh <= 0.0 { 1.0 } else { (-dh / kt).exp() };
        // Stage 1: one step Φ_Δt.
        let one = self.verlet(dt, 1, cap)?;
        let dh1 = judged(&one) - h0_judged;
        self.metropolis_stats.judged += 1;
        let a1 = p(dh1);
        let mut accepted = if draw(0xACCE_9700_D1CE) < a1 {
            self.metropolis_stats.energy_error += book(&one);
            Some(one.moved)
        } else {
            None
        };
        // Stage 2 (delayed rejection, Tierney & Mira 1999), only after a
        // first proposal that lost more than `retry_threshold` k_BT (a jump
        // of the energy, not the integration noise: a retry of the same
        // time span ends near the first proposal, and its ghost step back
        // is then accepted, so the retry never could be): from z again,
        // RETRY_SUBSTEPS steps of Δt/k. Accepted with
        // min(1, e^{−ΔH₂/kT} (1 − α₁(z₂′)) c(z₂′)/(1 − α₁(z))), where α₁(z₂′) is
        // the stage-1 acceptance of one step Φ_Δt from the reversed z₂ and
        // c(z₂′) = 1 if that ghost step too would have been retried, else 0
        // (the reverse move must take the same route).
        if accepted.is_none() && dh1 > self.retry_threshold * kt {
            self.metropolis_stats.retried += 1;
            self.restore_saved(false);
            let k = RETRY_SUBSTEPS;
            let two = self.verlet(dt / k as f64, k, cap)?;
            let dh2 = judged(&two) - h0_judged;
            if dh2.is_finite() {
                for s in [&mut self.saved2.0, &mut self.saved2.1] {
                    s.resize(n, DVec3::ZERO);
                }
                self.saved2.0.copy_from_slice(&self.x);
                self.saved2.1.copy_from_slice(&self.v);
                self.v.iter_mut().for_each(|v| *v = -*v);
                let ghost = self.verlet(dt, 1, cap)?;
                let dh_ghost = judged(&ghost) - judged(&two);
                let a2 = if dh_ghost > self.retry_threshold * kt {
                    p(dh2) * (1.0 - p(dh_ghost)) / (1.0 - a1)
                } else {
                    0.0
                };
                if draw(0xDE1A_7ED0_2E3C) < a2 {
                    std::mem::swap(&mut self.x, &mut self.saved2.0);
                    std::mem::swap(&mut self.v, &mut self.saved2.1);
                    self.compute_forces();
                    self.metropolis_stats.retry_accepted += 1;
                    self.metropolis_stats.energy_error += book(&two);
                    accepted = Some(two.moved);
                }
            }
        }
        let stats = &mut self.metropolis_stats;
        match accepted {
            Some(moved) => {
                stats.consecutive = 0;
                if moved > 0.1 * self.thickness {
                    return Err(self.too_fast(moved));
                }
            }
            None if stats.consecutive + 1 >= ESCAPE_AFTER => {
                // Trapped: every proposal from here loses many k_BT (seen at
                // 2.3 κ: a retry had brought a triangle to 2×10⁻⁴ of its
                // area, next to the flip of its normal, with 100× the usual
                // largest force; the whole sheet then waits on that one
                // triangle, since one rejection holds every node). The step
                // is integrated with ESCAPE_SUBSTEPS substeps, which resolve
                // the passage, and taken without the test, its energy
                // error booked.
                stats.escaped += 1;
                stats.consecutive = 0;
                if stats.escaped > ESCAPE_FLOOR + stats.judged / ESCAPE_RATE {
                    return Err(BlowUp::Rejected {
                        step: self.step,
                        count: stats.escaped,
                        judged: stats.judged,
                    });
                }
                self.restore_saved(false);
                let esc = self.verlet(dt / ESCAPE_SUBSTEPS as f64, ESCAPE_SUBSTEPS, cap)?;
                self.metropolis_stats.energy_error += book(&esc);
                if esc.moved > 0.1 * self.thickness {
                    return Err(self.too_fast(esc.moved));
                }
            }
            None => {
                stats.rejected += 1;
                stats.consecutive += 1;
                self.restore_saved(true);
            }
        }
        // O(Δt/2).
        let close = self.half_step_bath(self.step, 1);
        let f = std::mem::take(&mut self.f);
        let d_close = with_weights!(self.mass_weights.as_deref().zip(self.mass_inv.as_deref()), w => close_pass(
            n,
            &mut self.scratch1,
            SharedMut::new(&mut self.v),
            &f,
            0.0,
            &close,
            half_m,
            w,
        ));
        self.f = f;
        self.dissipated += half_m * d_open + d_close;
        self.step += 1;
        self.time += dt;
        Ok(())
    }

    /// The contact lists' build positions (the drift pass measures the
    /// displacement since then) and, for models that gate pairs with them,
    /// the per-node displacement buffer the pass fills.
    fn contact_buffers(&mut self) -> (Option<SharedMut<DVec3>>, Option<SharedMut<f32>>) {
        let n = self.nodes();
        let xb = self
            .contact
            .as_ref()
            .and_then(|c| c.build_positions())
            .map(|s| SharedMut::new_ptr(s.as_ptr()));
        let dbuf = if xb.is_some() {
            self.contact
                .as_mut()
                .and_then(|c| c.node_displacements_mut())
                .filter(|s| s.len() == n)
                .map(SharedMut::new)
        } else {
            None
        };
        (xb, dbuf)
    }

    /// The diagnosis of a step that moved a node by `moved` (> 0.1 h),
    /// naming the fastest node.
    fn too_fast(&self, moved: f64) -> BlowUp {
        let node = (0..self.nodes())
            .max_by(|&a, &b| self.v[a].length_squared().total_cmp(&self.v[b].length_squared()))
            .unwrap_or(0);
        BlowUp::TooFast {
            step: self.step,
            node,
            moved,
            frac: moved / self.thickness,
        }
    }

    /// Back to the state saved at the start of a judged step (velocities
    /// reversed if `reverse`), with its forces.
    fn restore_saved(&mut self, reverse: bool) {
        self.x.copy_from_slice(&self.saved.0);
        self.v.copy_from_slice(&self.saved.1);
        if reverse {
            self.v.iter_mut().for_each(|v| *v = -*v);
        }
        self.compute_forces();
    }

    /// `k` velocity-Verlet steps B(h/2) A(h) B(h/2) of `h` from the current
    /// state (forces current), no friction, no noise: the Hamiltonian part
    /// of a judged step. Returns the end's H = V + ½ m v² less the work the
    /// confinement did, Σ|F|² and the largest displacement in one substep.
    fn verlet(&mut self, h: f64, k: u32, cap: (f64, f64)) -> Result<Proposal, BlowUp> {
        let n = self.nodes();
        let kick = (1.0 / self.mass) * (0.5 * h);
        let half_m = 0.5 * self.mass;
        let still = HalfStepBath {
            decay: 1.0,
            noise: None,
            offset: 0,
            scale: None,
        };
        let work0 = self.work;
        let (mut moved, mut v2, mut f2, mut shadow) = (0.0f64, 0.0, 0.0, 0.0);
        for _ in 0..k {
            let (xb, dbuf) = self.contact_buffers();
            let (x, v, fp) = (
                SharedMut::new(&mut self.x),
                SharedMut::new(&mut self.v),
                SharedMut::new(&mut self.f),
            );
            let [_, _, max_d2, max_b2] = with_weights!(self.mass_weights.as_deref().zip(self.mass_inv.as_deref()), w => drift_pass(
                n,
                &mut self.scratch,
                (x, v, fp),
                xb,
                dbuf,
                false,
                &still,
                &still,
                kick,
                h,
                half_m,
                w,
            ));
            let d = max_d2.sqrt();
            if !d.is_finite() {
                return Err(BlowUp::NonFinite {
                    step: self.step,
                    what: "node displacement",
                    value: d,
                });
            }
            moved = moved.max(d);
            if let Some(c) = &mut self.confinement {
                c.advance(h);
            }
            self.accumulate_forces_with(Some(max_b2.sqrt()), true);
            [_, v2, f2, shadow] = with_weights!(self.mass_weights.as_deref().zip(self.mass_inv.as_deref()), w => judged_pass::<HalfStepBath, _>(
                n,
                &mut self.scratch,
                (SharedMut::new(&mut self.v), &self.f),
                kick,
                None,
                None,
                cap,
                w,
            ));
        }
        Ok(Proposal {
            h: self.energies.potential() + half_m * v2 - (self.work - work0),
            f2,
            shadow,
            moved,
        })
    }

    fn single_step(&mut self) -> Result<(), BlowUp> {
        let dt = self.dt;
        let hdt = 0.5 * dt;
        let inv_m = 1.0 / self.mass;
        let half_m = 0.5 * self.mass;
        let n = self.f.len();
        let (x, v, f) = (
            SharedMut::new(&mut self.x),
            SharedMut::new(&mut self.v),
            SharedMut::new(&mut self.f),
        );
        // [B(Δt/2) O(Δt/2) of the previous step if still pending]
        // O(Δt/2) B(Δt/2) A(Δt), and zero the forces for the next
        // evaluation: [dissipated (pending half), dissipated, max squared
        // displacement]. The arithmetic is the same as with a separate
        // `sync`, so results do not depend on when observers sync.
        let pending = std::mem::take(&mut self.pending);
        // The pending closing half step belongs to step − 1; the opening one
        // to this step.
        let kick = inv_m * hdt;
        // Positions at the last contact-list build: the displacement since
        // then is measured here instead of in a separate pass.
        let (xb, dbuf) = self.contact_buffers();
        let dof = self.prepare_dof_damping();
        let [diss_b, diss, max_d2, max_b2] = if dof {
            let b = self.beam.as_ref().unwrap();
            let q = SharedMut::new_ptr(b.q.as_ptr());
            let bath = |st: u64, half| dof_bath(q, &b.o_coef, n, self.thermostat, st, half, false, self.mass);
            let (bath_b, bath_a) = (bath(self.step.wrapping_sub(1), 1), bath(self.step, 0));
            with_weights!(self.mass_weights.as_deref().zip(self.mass_inv.as_deref()), w => drift_pass(
                n,
                &mut self.scratch,
                (x, v, f),
                xb,
                dbuf,
                pending,
                &bath_b,
                &bath_a,
                kick,
                dt,
                half_m,
                w,
            ))
        } else {
            let bath_b = self.half_step_bath(self.step.wrapping_sub(1), 1);
            let bath_a = self.half_step_bath(self.step, 0);
            with_weights!(self.mass_weights.as_deref().zip(self.mass_inv.as_deref()), w => drift_pass(
                n,
                &mut self.scratch,
                (x, v, f),
                xb,
                dbuf,
                pending,
                &bath_b,
                &bath_a,
                kick,
                dt,
                half_m,
                w,
            ))
        };
        if pending {
            self.dissipated += diss_b;
        }
        self.dissipated += diss;
        let moved = max_d2.sqrt();
        if !moved.is_finite() || !self.dissipated.is_finite() {
            return Err(BlowUp::NonFinite {
                step: self.step,
                what: "node displacement",
                value: moved,
            });
        }
        if moved > 0.1 * self.thickness && !self.relaxing {
            self.compute_forces();
            return Err(self.too_fast(moved));
        }
        if !self.relaxing
            && let Some(c) = &mut self.confinement
        {
            c.advance(dt);
        }
        self.rotate(pending);
        self.accumulate_forces_with(xb.map(|_| max_b2.sqrt()), true);
        // The closing B(Δt/2) O(Δt/2) is left pending: it is fused into the
        // next step's first pass, or done by `sync` when an observer needs
        // the velocities at the full step.
        self.pending = true;
        self.step += 1;
        if !self.relaxing {
            self.time += dt;
        }
        Ok(())
    }

    /// Set the confinement's protocol speed (m/s), e.g. 0 to hold a state.
    pub fn set_confinement_speed(&mut self, speed: f64) {
        if let Some(c) = self.confinement.as_mut() {
            c.set_speed(speed);
        }
    }

    /// Complete the pending half kick and damping of the last step, so that
    /// `v` holds the velocities at the full step. Observers call this.
    pub fn sync(&mut self) {
        if !std::mem::take(&mut self.pending) {
            return;
        }
        // The same rounding as in `step` (inv_m · Δt/2), so that a synced
        // and a fused closing half step give the same bits.
        let kick = (1.0 / self.mass) * (0.5 * self.dt);
        let half_m = 0.5 * self.mass;
        let n = self.v.len();
        let dof = self.prepare_dof_damping();
        let (v, f) = (SharedMut::new(&mut self.v), &self.f);
        let diss = if dof {
            let b = self.beam.as_ref().unwrap();
            let q = SharedMut::new_ptr(b.q.as_ptr());
            let st = self.step.wrapping_sub(1);
            let bath = dof_bath(q, &b.o_coef, n, self.thermostat, st, 1, false, self.mass);
            with_weights!(self.mass_weights.as_deref().zip(self.mass_inv.as_deref()), w => close_pass(
                n,
                &mut self.scratch1,
                v,
                f,
                kick,
                &bath,
                half_m,
                w,
            ))
        } else {
            let bath = self.half_step_bath(self.step.wrapping_sub(1), 1);
            with_weights!(self.mass_weights.as_deref().zip(self.mass_inv.as_deref()), w => close_pass(
                n,
                &mut self.scratch1,
                v,
                f,
                kick,
                &bath,
                half_m,
                w,
            ))
        };
        self.dissipated += diss;
        self.close_rotation();
    }

    /// Rotational noise streams are keyed like the translational ones, with
    /// node indices shifted by the node count (independent numbers).
    fn rot_bath(&self, step: u64, half: u64, inertia: f64) -> HalfStepBath {
        let decay = (-0.5 * self.damping * self.dt).exp();
        let noise = self.thermostat.map(|t| {
            let sigma = ((1.0 - decay * decay) * t.kt(step) / inertia).sqrt();
            (t, t.key(step, half), sigma)
        });
        HalfStepBath {
            decay,
            noise,
            offset: self.nodes(),
            scale: None,
        }
    }

    /// With a beam sheet with per-DOF damping: make its O coefficients
    /// current for this Δt and uniform rate, and return true.
    fn prepare_dof_damping(&mut self) -> bool {
        let (dt, g) = (self.dt, self.damping);
        match self.beam.as_mut() {
            Some(b) if b.has_dof_damping() => {
                b.prepare_o_coef(dt, g);
                true
            }
            _ => false,
        }
    }

    /// The rotational part of a step: [closing B O of the previous step if
    /// `pending`], O(Δt/2) B(Δt/2) on ω and the drift
    /// q ← normalize(exp(ωΔt) q); zeroes the moments. Same arithmetic as
    /// the translational pass and `close_rotation`.
    fn rotate(&mut self, pending: bool) {
        let Some(inertia) = self.beam.as_ref().map(|b| b.inertia) else {
            return;
        };
        let n = self.nodes();
        let dt = self.dt;
        let kick = (1.0 / inertia) * (0.5 * dt);
        let half_i = 0.5 * inertia;
        let dof = self.prepare_dof_damping();
        let bath_b = self.rot_bath(self.step.wrapping_sub(1), 1, inertia);
        let bath_a = self.rot_bath(self.step, 0, inertia);
        let (step, therm) = (self.step, self.thermostat);
        let b = self.beam.as_mut().unwrap();
        let (w, m, q) = (
            SharedMut::new(&mut b.w),
            SharedMut::new(&mut b.m),
            SharedMut::new(&mut b.q),
        );
        let [diss_b, diss, _, _] = if dof {
            let bath = |st: u64, half| dof_bath(q, &b.o_coef, n, therm, st, half, true, inertia);
            let (db, da) = (bath(step.wrapping_sub(1), 1), bath(step, 0));
            rotate_pass(n, &mut self.scratch, (w, m, q), pending, &db, &da, kick, dt, half_i)
        } else {
            rotate_pass(
                n,
                &mut self.scratch,
                (w, m, q),
                pending,
                &bath_b,
                &bath_a,
                kick,
                dt,
                half_i,
            )
        };
        if pending {
            self.dissipated += diss_b;
        }
        self.dissipated += diss;
    }

    /// The closing B(Δt/2) O(Δt/2) on ω (the rotational part of `sync`).
    fn close_rotation(&mut self) {
        let Some(inertia) = self.beam.as_ref().map(|b| b.inertia) else {
            return;
        };
        let n = self.nodes();
        let kick = (1.0 / inertia) * (0.5 * self.dt);
        let half_i = 0.5 * inertia;
        let dof = self.prepare_dof_damping();
        let bath = self.rot_bath(self.step.wrapping_sub(1), 1, inertia);
        let (step, therm) = (self.step.wrapping_sub(1), self.thermostat);
        let b = self.beam.as_mut().unwrap();
        let q = SharedMut::new_ptr(b.q.as_ptr());
        let (w, m) = (SharedMut::new(&mut b.w), &b.m);
        let diss = if dof {
            let bath = dof_bath(q, &b.o_coef, n, therm, step, 1, true, inertia);
            close_pass(n, &mut self.scratch1, w, m, kick, &bath, half_i, Uniform)
        } else {
            close_pass(n, &mut self.scratch1, w, m, kick, &bath, half_i, Uniform)
        };
        self.dissipated += diss;
    }

    /// The O half step `half` (0: opening, 1: closing) of the step that
    /// starts at `step`.
    fn half_step_bath(&self, step: u64, half: u64) -> HalfStepBath {
        let decay = (-0.5 * self.damping * self.dt).exp();
        let noise = self.thermostat.map(|t| {
            let sigma = ((1.0 - decay * decay) * t.kt(step) / self.mass).sqrt();
            (t, t.key(step, half), sigma)
        });
        HalfStepBath {
            decay,
            noise,
            offset: 0,
            scale: self.noise_scale.as_ref().map(|s| SharedMut::new_ptr(s.as_ptr())),
        }
    }

    /// Whether `v` is at the full step (see [`Simulation::sync`]).
    pub fn is_synced(&self) -> bool {
        !self.pending
    }

    /// Kinetic energy ½ m Σ v² at the full step (J).
    pub fn kinetic_energy(&self) -> f64 {
        assert!(!self.pending, "kinetic energy asked before Simulation::sync");
        let v2: f64 = match &self.mass_weights {
            None => self.v.iter().map(|v| v.length_squared()).sum(),
            Some(w) => self.v.iter().zip(w).map(|(v, w)| v.length_squared() / w).sum(),
        };
        0.5 * self.mass * v2 + self.rotational_kinetic_energy()
    }

    /// Rotational kinetic energy ½ I Σ ω² at the full step (J; 0 without rotations).
    pub fn rotational_kinetic_energy(&self) -> f64 {
        self.beam.as_ref().map_or(0.0, |b| {
            0.5 * b.inertia * b.w.iter().map(|w| w.length_squared()).sum::<f64>()
        })
    }

    /// Kinetic energy of the energy books: ½ m Σ v₋·v₊, the product of the
    /// half-step velocities v± = v ± F Δt/(2m) of the leapfrog, which equals
    /// ½ m Σ v² − Δt²/(8m) Σ |F|². This is the kinetic energy the scheme
    /// conserves exactly for harmonic forces (½ m v₋·v₊ + V is invariant),
    /// so the books do not pick up the O((ωΔt)²) oscillation that ½ m v²
    /// has in the stiff lattice modes.
    pub fn leapfrog_kinetic_energy(&self) -> f64 {
        let f2: f64 = match &self.mass_weights {
            None => self.f.iter().map(|f| f.length_squared()).sum(),
            Some(w) => self.f.iter().zip(w).map(|(f, w)| f.length_squared() * w).sum(),
        };
        let rot = self.beam.as_ref().map_or(0.0, |b| {
            self.dt * self.dt / (8.0 * b.inertia) * b.m.iter().map(|m| m.length_squared()).sum::<f64>()
        });
        self.kinetic_energy() - self.dt * self.dt / (8.0 * self.mass) * f2 - rot
    }

    /// Total mechanical energy of the books: potential + leapfrog kinetic (J).
    pub fn total_energy(&self) -> f64 {
        self.energies.potential() + self.leapfrog_kinetic_energy()
    }

    pub fn contact_stats(&self) -> ContactStats {
        self.contact.as_ref().map(|c| c.stats()).unwrap_or_default()
    }

    pub fn confinement_obs(&self) -> Option<ConfinementObs> {
        self.confinement.as_ref().map(|c| c.observables())
    }

    /// Kinetic temperature k_B T_kin = m Σ|v|² / (3N) (J).
    pub fn kinetic_temperature(&self) -> f64 {
        let trans = self.kinetic_energy() - self.rotational_kinetic_energy();
        2.0 * trans / (3.0 * self.nodes() as f64)
    }

    /// Radius of gyration, Rg² = Σ|r − r̄|²/N (m).
    pub fn radius_of_gyration(&self) -> f64 {
        let n = self.x.len() as f64;
        let mean = self.x.iter().copied().sum::<DVec3>() / n;
        (self.x.iter().map(|p| (*p - mean).length_squared()).sum::<f64>() / n).sqrt()
    }

    /// The energy scale the balance error is measured against (J): the
    /// largest of |work|, |E(0)| and |potential energy|.
    pub fn balance_scale(&self, e0: f64) -> f64 {
        self.work
            .abs()
            .max(e0.abs())
            .max(self.energies.potential().abs())
            .max(f64::MIN_POSITIVE)
    }

    /// Check the state for non-finite values, energy created from nothing
    /// and escaped nodes. `e0` is the total energy at step 0.
    pub fn check_health(&self, max_escape: f64, e0: f64) -> Result<(), BlowUp> {
        let e = self.total_energy();
        if !e.is_finite() {
            return Err(BlowUp::NonFinite {
                step: self.step,
                what: "total energy",
                value: e,
            });
        }
        // Energy may only come from the work done on the sheet: ΔE ≤ W − D
        // (less the accepted energy errors of Metropolis-judged steps).
        let excess = (e - e0) - (self.work - self.dissipated) - self.metropolis_stats.energy_error;
        if excess > 0.1 * self.balance_scale(e0) {
            return Err(BlowUp::EnergyJump {
                step: self.step,
                excess,
                work: self.work,
            });
        }
        if let Some(c) = &self.confinement {
            let depth = c.escape_depth(&self.x);
            if depth > max_escape {
                return Err(BlowUp::Escape {
                    step: self.step,
                    depth,
                    frac: depth / self.thickness,
                });
            }
        }
        Ok(())
    }

    /// Per-node elastic energy (stretching + bending), J per node.
    pub fn node_elastic_energies(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.nodes()];
        for t in &self.elastic {
            t.node_energies(&self.x, &mut out);
        }
        if let Some(b) = &self.beam {
            let (s, bend) = b.node_energies(&self.x);
            for (o, (s, bend)) in out.iter_mut().zip(s.iter().zip(&bend)) {
                *o += s + bend;
            }
        }
        out
    }

    /// Approximate bytes held by the simulation's arrays.
    pub fn memory_bytes(&self) -> usize {
        let v3 = std::mem::size_of::<DVec3>();
        let n = self.nodes();
        // x0, x, v, f and the judged steps' saved states (allocated at the
        // first judged step).
        let saved =
            self.saved.0.capacity() + self.saved.1.capacity() + self.saved2.0.capacity() + self.saved2.1.capacity();
        let state = 4 * n * v3 + saved * v3;
        let topo = 8 * self.topo.edges.len()
            + 16 * self.topo.hinges.len()
            + 12 * self.topo.triangles.len()
            + 4 * (self.topo.nbr.len() + self.topo.nbr_start.len())
            + n;
        // Force terms keep their own copy of the connectivity and rest data.
        let terms = 16 * self.topo.edges.len() + 16 * self.topo.hinges.len();
        // Beam sheet: q, ω, M and the kernel's node rotation matrices (with
        // per-DOF damping its rates and O coefficients); per beam its nodes,
        // rest frame and (plastic) rest state and history.
        let beam = self.beam.as_ref().map_or(0, |b| {
            let per_beam = 8 + 16 + if b.sheet.is_plastic() { 64 } else { 0 };
            let damping = if b.has_dof_damping() { 48 + 96 } else { 0 };
            n * (32 + 24 + 24 + 72 + damping) + b.sheet.beam_count() * per_beam
        });
        state + topo + terms + beam + self.contact.as_ref().map(|c| c.memory_bytes()).unwrap_or(0)
    }
}
