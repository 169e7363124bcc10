//! Time integration of the 6-DOF nodes (thesis §3.5, eqs. 3.14–3.16) as a
//! kick–drift–kick velocity Verlet:
//!
//! 1. `v += F/m Δt/2`, `ω += M/I Δt/2`
//! 2. `x += v Δt`, `q ← exp(ω Δt) ⊗ q` (then renormalised)
//! 3. forces and moments at (x, q), damping at the half-step velocities,
//!    return mapping of the plastic beams
//! 4. `v += F/m Δt/2`, `ω += M/I Δt/2`
//!
//! With a scalar (isotropic) node inertia I, a torque-free node keeps its
//! spatial angular velocity, so step 2's exponential map is the exact
//! rotational drift: the scheme is the symplectic leapfrog on
//! R³ × SO(3) with the thesis's ω update (eq. 3.15). The quaternion is
//! renormalised after every update, so its norm stays 1 to rounding with no
//! drift, and the orientation error is that of the integration itself.
//!
//! Books: dissipated energy += damping power × Δt (power at the half-step
//! velocities), plastic work from the return mapping, external work from
//! the caller's external potential. Kinetic energy ½ m v² + ½ I ω² at the
//! full step, and the leapfrog kinetic energy ½ m v₋·v₊ + ½ I ω₋·ω₊ =
//! KE − Δt²/8 (Σ|F|²/m + Σ|M|²/I) (the half-step velocities' product),
//! which the scheme conserves exactly with harmonic forces; the books use
//! the latter, so they do not oscillate with the stiff modes.
//!
//! Damping is explicit (at the half-step velocity): for one mode of
//! frequency ω and damping rate γ the step is stable iff
//! (ωΔt)² + 2γΔt < 4, and the discrete motion is under-damped iff
//! (2 − γΔt − (ωΔt)²)² < 4(1 − γΔt), i.e. roughly ωΔt < (1 − ζ²)/ζ.

use crate::beam::math::*;
use crate::beam::sheet::{BeamEnergy, BeamSheet, Plasticity};

/// Node state of a beam sheet.
#[derive(Clone, Debug)]
pub struct BeamState {
    pub x: Vec<Vec3>,
    pub q: Vec<Quat>,
    pub v: Vec<Vec3>,
    /// Angular velocities (world frame).
    pub w: Vec<Vec3>,
    /// Forces and moments of the last evaluation.
    pub f: Vec<Vec3>,
    pub m: Vec<Vec3>,
}

impl BeamState {
    pub fn at_rest(x: Vec<Vec3>, q: Vec<Quat>) -> Self {
        let n = x.len();
        BeamState {
            x,
            q,
            v: vec![[0.0; 3]; n],
            w: vec![[0.0; 3]; n],
            f: vec![[0.0; 3]; n],
            m: vec![[0.0; 3]; n],
        }
    }
}

/// Energy books of a run (J).
#[derive(Clone, Copy, Debug, Default)]
pub struct Books {
    pub elastic: BeamEnergy,
    /// Kinetic energy at the full step.
    pub kinetic: f64,
    /// Leapfrog kinetic energy ½ m v₋·v₊ + ½ I ω₋·ω₊ (used by [`Books::total`]).
    pub kinetic_leapfrog: f64,
    /// Potential of the external field at the last evaluation.
    pub external: f64,
    pub dissipated: f64,
    pub plastic_work: f64,
}

impl Books {
    /// Elastic + kinetic + external potential + dissipated + plastic: constant
    /// up to the integration error.
    pub fn total(&self) -> f64 {
        self.elastic.total() + self.kinetic_leapfrog + self.external + self.dissipated + self.plastic_work
    }
}

/// External conservative loads: adds forces and moments, returns their potential energy.
pub type External<'a> = &'a mut dyn FnMut(&[Vec3], &[Quat], &mut [Vec3], &mut [Vec3]) -> f64;

/// Velocity-Verlet integrator for a [`BeamSheet`].
pub struct Integrator {
    pub dt: f64,
    pub threads: usize,
    /// Return mapping at every force evaluation (if the sheet is plastic).
    pub plasticity: bool,
    /// Nodes whose position (bit 0) or orientation (bit 1) is held fixed.
    pub fixed: Vec<u8>,
    pub books: Books,
    pub step: u64,
}

impl Integrator {
    pub fn new(sheet: &BeamSheet, dt: f64, threads: usize) -> Self {
        Integrator {
            dt,
            threads,
            plasticity: true,
            fixed: vec![0; sheet.nodes()],
            books: Books::default(),
            step: 0,
        }
    }

    fn evaluate(&mut self, sheet: &mut BeamSheet, s: &mut BeamState, ext: Option<External>, zero: bool) -> f64 {
        if zero {
            s.f.iter_mut().for_each(|v| *v = [0.0; 3]);
            s.m.iter_mut().for_each(|v| *v = [0.0; 3]);
        }
        let mode = if self.plasticity {
            Plasticity::Update
        } else {
            Plasticity::Frozen
        };
        let rep = sheet.add_forces(&s.x, &s.q, Some((&s.v, &s.w)), mode, self.threads, &mut s.f, &mut s.m);
        self.books.elastic = rep.energy;
        self.books.plastic_work += rep.plastic_work;
        self.books.external = match ext {
            Some(e) => e(&s.x, &s.q, &mut s.f, &mut s.m),
            None => 0.0,
        };
        rep.dissipation_power
    }

    /// Compute the forces of the initial state (call once before stepping).
    pub fn init(&mut self, sheet: &mut BeamSheet, s: &mut BeamState, ext: Option<External>) {
        self.evaluate(sheet, s, ext, true);
        self.update_kinetic(sheet, s);
    }

    fn update_kinetic(&mut self, sheet: &BeamSheet, s: &BeamState) {
        let ke = kinetic_energy(sheet, s);
        let f2: f64 = s.f.iter().map(|v| dot(*v, *v)).sum();
        let m2: f64 = s.m.iter().map(|v| dot(*v, *v)).sum();
        self.books.kinetic = ke;
        self.books.kinetic_leapfrog = ke - self.dt * self.dt / 8.0 * (f2 / sheet.mass() + m2 / sheet.inertia());
    }

    /// One time step.
    pub fn advance(&mut self, sheet: &mut BeamSheet, s: &mut BeamState, ext: Option<External>) {
        let (dt, hdt) = (self.dt, 0.5 * self.dt);
        let (km, ki) = (hdt / sheet.mass(), hdt / sheet.inertia());
        // Kick, drift, rotate; zero the force arrays for the evaluation.
        node_loop(self.threads, s, &self.fixed, |c| {
            for k in 0..c.x.len() {
                let fx = c.fixed[k];
                if fx & 1 == 0 {
                    c.v[k] = axpy(c.v[k], km, c.f[k]);
                    c.x[k] = axpy(c.x[k], dt, c.v[k]);
                } else {
                    c.v[k] = [0.0; 3];
                }
                if fx & 2 == 0 {
                    c.w[k] = axpy(c.w[k], ki, c.m[k]);
                    c.q[k] = qnormalize(qmul(qexp(scale(c.w[k], dt)), c.q[k]));
                } else {
                    c.w[k] = [0.0; 3];
                }
                c.f[k] = [0.0; 3];
                c.m[k] = [0.0; 3];
            }
            [0.0; 4]
        });
        let power = self.evaluate(sheet, s, ext, false);
        self.books.dissipated += power * dt;
        // Closing kick, with the kinetic-energy sums.
        let [v2, w2, f2, m2] = node_loop(self.threads, s, &self.fixed, |c| {
            let mut acc = [0.0; 4];
            for k in 0..c.x.len() {
                let fx = c.fixed[k];
                if fx & 1 == 0 {
                    c.v[k] = axpy(c.v[k], km, c.f[k]);
                    acc[0] += dot(c.v[k], c.v[k]);
                    acc[2] += dot(c.f[k], c.f[k]);
                }
                if fx & 2 == 0 {
                    c.w[k] = axpy(c.w[k], ki, c.m[k]);
                    acc[1] += dot(c.w[k], c.w[k]);
                    acc[3] += dot(c.m[k], c.m[k]);
                }
            }
            acc
        });
        let ke = 0.5 * sheet.mass() * v2 + 0.5 * sheet.inertia() * w2;
        self.books.kinetic = ke;
        self.books.kinetic_leapfrog = ke - dt * dt / 8.0 * (f2 / sheet.mass() + m2 / sheet.inertia());
        self.step += 1;
    }
}

/// Nodes per chunk of the integrator's node loops. Fixed (not derived from
/// the thread count) so that the kinetic-energy sums, added chunk by chunk
/// in order, do not depend on the number of threads.
pub const NODE_CHUNK: usize = 4096;

/// One chunk of the node arrays.
struct NodeChunk<'a> {
    x: &'a mut [Vec3],
    q: &'a mut [Quat],
    v: &'a mut [Vec3],
    w: &'a mut [Vec3],
    f: &'a mut [Vec3],
    m: &'a mut [Vec3],
    fixed: &'a [u8],
}

/// Run `body` on fixed chunks of the node arrays on `threads` threads and
/// return the sum of its results, added in chunk order.
fn node_loop<F>(threads: usize, s: &mut BeamState, fixed: &[u8], body: F) -> [f64; 4]
where
    F: Fn(NodeChunk) -> [f64; 4] + Sync,
{
    let ch = NODE_CHUNK;
    let mut chunks: Vec<NodeChunk> =
        s.x.chunks_mut(ch)
            .zip(s.q.chunks_mut(ch))
            .zip(s.v.chunks_mut(ch))
            .zip(s.w.chunks_mut(ch))
            .zip(s.f.chunks_mut(ch))
            .zip(s.m.chunks_mut(ch))
            .zip(fixed.chunks(ch))
            .map(|((((((x, q), v), w), f), m), fixed)| NodeChunk {
                x,
                q,
                v,
                w,
                f,
                m,
                fixed,
            })
            .collect();
    let nc = chunks.len();
    let mut parts = vec![[0.0; 4]; nc];
    if threads <= 1 || nc < 2 {
        for (c, p) in chunks.drain(..).zip(parts.iter_mut()) {
            *p = body(c);
        }
    } else {
        let per = nc.div_ceil(threads);
        let body = &body;
        std::thread::scope(|sc| {
            let mut rest: &mut [[f64; 4]] = &mut parts;
            let mut it = chunks.drain(..);
            let mut groups = Vec::new();
            loop {
                let g: Vec<NodeChunk> = it.by_ref().take(per).collect();
                if g.is_empty() {
                    break;
                }
                let (pg, pr) = std::mem::take(&mut rest).split_at_mut(g.len());
                rest = pr;
                groups.push((g, pg));
            }
            let mut groups = groups.into_iter();
            let first = groups.next();
            for (g, pg) in groups {
                sc.spawn(move || {
                    for (c, p) in g.into_iter().zip(pg.iter_mut()) {
                        *p = body(c);
                    }
                });
            }
            if let Some((g, pg)) = first {
                for (c, p) in g.into_iter().zip(pg.iter_mut()) {
                    *p = body(c);
                }
            }
        });
    }
    let mut tot = [0.0; 4];
    for p in &parts {
        for k in 0..4 {
            tot[k] += p[k];
        }
    }
    tot
}

/// ½ m Σ v² + ½ I Σ ω² (J).
pub fn kinetic_energy(sheet: &BeamSheet, s: &BeamState) -> f64 {
    let t: f64 = s.v.iter().map(|v| dot(*v, *v)).sum();
    let r: f64 = s.w.iter().map(|v| dot(*v, *v)).sum();
    0.5 * sheet.mass() * t + 0.5 * sheet.inertia() * r
}
