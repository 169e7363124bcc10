//! Energy minimisation: FIRE (Bitzek et al., PRL 97, 170201, 2006),
//! damped dynamics that mixes the velocity toward the force direction and
//! adapts its time step, and L-BFGS with a backtracking line search on the
//! energy ([`lbfgs`]), much faster on stiff sheets (stretching ≫ bending).
//! Used by the continuum-constant tests and by quasi-static loading.

use crate::par;
use crate::sim::Simulation;
use glam::DVec3;

/// FIRE parameters (the published defaults).
#[derive(Clone, Copy, Debug)]
pub struct Fire {
    /// Initial time step, in the units of the force closure (unit masses).
    pub dt: f64,
    pub dt_max: f64,
    /// Stop when the largest force component is below this.
    pub f_tol: f64,
    pub max_iter: usize,
}

#[derive(Clone, Copy, Debug)]
pub struct FireResult {
    pub iterations: usize,
    pub max_force: f64,
    pub energy: f64,
    pub converged: bool,
}

/// FIRE's time-step and mixing schedule (Bitzek et al. 2006, their
/// constants): after each step with power P = F·v, either mix the
/// velocities with the returned α (P > 0; after 5 such steps Δt grows
/// ×1.1 up to Δt_max and α shrinks ×0.99) or stop them (P ≤ 0: Δt halves,
/// α back to 0.1).
struct FireSchedule {
    dt: f64,
    dt_max: f64,
    alpha: f64,
    since_neg: usize,
}

impl FireSchedule {
    fn new(dt: f64, dt_max: f64) -> Self {
        FireSchedule {
            dt,
            dt_max,
            alpha: 0.1,
            since_neg: 0,
        }
    }

    /// The mixing α for this step (None: stop all velocities).
    fn after(&mut self, power: f64) -> Option<f64> {
        if power > 0.0 {
            let a = self.alpha;
            self.since_neg += 1;
            if self.since_neg > 5 {
                self.dt = (self.dt * 1.1).min(self.dt_max);
                self.alpha *= 0.99;
            }
            Some(a)
        } else {
            self.since_neg = 0;
            self.dt *= 0.5;
            self.alpha = 0.1;
            None
        }
    }
}

/// Minimise the energy returned by `force(x, f)` (which must *set* `f` to
/// −∇E and return E) over the degrees of freedom where `mask` is 1.
pub fn fire(
    x: &mut [DVec3],
    mask: &[DVec3],
    p: Fire,
    mut force: impl FnMut(&[DVec3], &mut [DVec3]) -> f64,
) -> FireResult {
    let n = x.len();
    let mut v = vec![DVec3::ZERO; n];
    let mut f = vec![DVec3::ZERO; n];
    let mut sched = FireSchedule::new(p.dt, p.dt_max);
    let mut e = force(x, &mut f);
    for (fi, m) in f.iter_mut().zip(mask) {
        *fi *= *m;
    }
    for it in 0..p.max_iter {
        let fmax = f.iter().map(|v| v.abs().max_element()).fold(0.0, f64::max);
        if fmax < p.f_tol {
            return FireResult {
                iterations: it,
                max_force: fmax,
                energy: e,
                converged: true,
            };
        }
        let power: f64 = f.iter().zip(&v).map(|(a, b)| a.dot(*b)).sum();
        if let Some(alpha) = sched.after(power) {
            let vn = v.iter().map(|v| v.length_squared()).sum::<f64>().sqrt();
            let fn_ = f.iter().map(|v| v.length_squared()).sum::<f64>().sqrt();
            for (vi, fi) in v.iter_mut().zip(&f) {
                *vi = *vi * (1.0 - alpha) + *fi * (alpha * vn / fn_.max(1e-300));
            }
        } else {
            v.iter_mut().for_each(|vi| *vi = DVec3::ZERO);
        }
        let dt = sched.dt;
        // Semi-implicit Euler (unit masses).
        for ((xi, vi), fi) in x.iter_mut().zip(v.iter_mut()).zip(&f) {
            *vi += *fi * dt;
            *xi += *vi * dt;
        }
        e = force(x, &mut f);
        for ((fi, m), vi) in f.iter_mut().zip(mask).zip(v.iter_mut()) {
            *fi *= *m;
            *vi *= *m;
        }
    }
    let fmax = f.iter().map(|v| v.abs().max_element()).fold(0.0, f64::max);
    FireResult {
        iterations: p.max_iter,
        max_force: fmax,
        energy: e,
        converged: false,
    }
}

/// Seconds of wall time between the progress lines of a long relaxation
/// ([`Heartbeat`]); the environment variable `CRUMPLE_HEARTBEAT_SECONDS`
/// sets another interval (0: a line per force evaluation).
pub const HEARTBEAT_SECONDS: f64 = 60.0;

/// Progress of a long relaxation: every [`HEARTBEAT_SECONDS`] of wall time
/// a line on stderr with the force evaluations so far, the largest force
/// component of the last one over the tolerance `f_tol`, and its energy; nothing
/// for a relaxation shorter than that. The clock decides only when to
/// print, never what is computed.
pub struct Heartbeat {
    start: std::time::Instant,
    next: f64,
    interval: f64,
    evals: usize,
    f_tol: f64,
    method: String,
}

impl Heartbeat {
    pub fn new(method: &str, f_tol: f64) -> Self {
        let interval = std::env::var("CRUMPLE_HEARTBEAT_SECONDS")
            .ok()
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|v| *v >= 0.0)
            .unwrap_or(HEARTBEAT_SECONDS);
        Heartbeat {
            interval,
            start: std::time::Instant::now(),
            next: interval,
            evals: 0,
            f_tol,
            method: method.to_string(),
        }
    }

    pub fn tick(&mut self, f: &[DVec3], energy: f64) {
        self.evals += 1;
        let t = self.start.elapsed().as_secs_f64();
        if t >= self.next {
            let fmax = f.iter().map(|v| v.abs().max_element()).fold(0.0, f64::max);
            eprintln!(
                "  relaxing ({}): {} force evaluations in {t:.0} s, largest force {:.3e} × the tolerance, energy {energy:.9e} J",
                self.method,
                self.evals,
                fmax / self.f_tol
            );
            self.next = t + self.interval;
        }
    }
}

/// How a relaxation by [`fire_simulation`] treats a plastic beam sheet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlasticUpdate {
    /// Every step runs the return mapping from the state the previous step
    /// left: the sheet yields along the (undamped, FIRE-mixed) relaxation
    /// path, like the dynamics. After a load jump the transient overshoots
    /// the equilibrium and yields where the equilibrium would not.
    Path,
    /// Every step's return mapping starts from the plastic state at the
    /// start of the relaxation and is committed once, at the relaxed state
    /// (backward Euler over the load increment, the incremental problem of
    /// implicit finite elements: the beams' closest-point return makes the
    /// forces the gradient of a convex incremental energy, so the result
    /// does not depend on the relaxation path, only on the increments).
    Increment,
}

/// Dynamical FIRE on a whole simulation: Bitzek et al.'s velocity mixing
/// and restarts wrapped around the simulation's own integrator
/// ([`Simulation::step`], which moves positions and, for a beam sheet, the
/// node orientations, updates contacts and the plastic state), with the
/// protocol held (tools and clamps do not advance, `time` stays) and the
/// damping and heat bath off. This relaxes every degree of freedom the
/// dynamics has, so it works for beam sheets, whose rotations [`fire`] and
/// [`lbfgs`] do not move.
///
/// After each step (velocities at the full step, [`Simulation::sync`]):
/// the power P = Σ F·v + Σ M·ω (forces and moments, node velocities and
/// angular velocities); if P > 0 the velocities are turned towards the
/// force in the kinetic-energy metric, v ← (1−α)v + α|u| F/(m|g|),
/// ω ← (1−α)ω + α|u| M/(I|g|) with |u|² = Σ m v² + I ω² and
/// |g|² = Σ |F|²/m + |M|²/I (for unit masses this is [`fire`]'s rule), and
/// after more than 5 such steps Δt grows by 1.1 (up to `p.dt_max`) and
/// α shrinks by 0.99; if P ≤ 0 all velocities are zeroed, Δt halves and α
/// returns to 0.1. It stops when the largest force component is below
/// `p.f_tol` (N, not divided by the mass as for [`fire`]) and the largest
/// moment component below `m_tol` (N m). `p.dt` is the first time step.
///
/// A plastic beam sheet yields as `plastic` says ([`PlasticUpdate`]); its
/// plastic work is booked in `plastic_work` and as dissipated, as in the
/// dynamics. The kinetic energy FIRE removes (mixing, restarts, the final
/// stop) is booked as dissipated. On return the velocities are zero, the
/// time step, damping, bath and step counter are the caller's again and
/// the forces are recomputed (plastic state then frozen). `iterations`
/// counts the steps (one force evaluation each); a non-finite state stops
/// the run with a non-finite `energy` and `converged = false`.
pub fn fire_simulation(sim: &mut Simulation, p: Fire, m_tol: f64, plastic: PlasticUpdate) -> FireResult {
    sim.sync();
    let (dt0, damping0, step0) = (sim.dt, sim.damping, sim.step);
    let thermostat = sim.thermostat.take();
    let rates = sim.beam.as_mut().map(|b| std::mem::take(&mut b.damping_rates));
    sim.damping = 0.0;
    sim.relaxing = true;
    stop_all(sim);
    // Increment: the committed plastic state (rest state, log, work) that
    // every evaluation's return mapping starts from.
    let committed = sim
        .beam
        .as_ref()
        .filter(|b| plastic == PlasticUpdate::Increment && b.sheet.is_plastic())
        .map(|b| (b.plastic_flat(), b.plastic_work, b.sheet.plastic_work));
    let restore = |sim: &mut Simulation| {
        if let (Some((flat, w, ws)), Some(b)) = (&committed, sim.beam.as_mut()) {
            sim.dissipated -= b.plastic_work - w;
            b.set_plastic_flat(flat);
            b.plastic_work = *w;
            b.sheet.plastic_work = *ws;
        }
    };
    if committed.is_some() {
        sim.compute_forces_updating();
        restore(sim);
    } else {
        sim.compute_forces();
    }
    let n = sim.nodes();
    let mut scratch = vec![[0.0; 3]; par::chunks_for(n)];
    let mut sched = FireSchedule::new(p.dt, p.dt_max);
    let mut out = FireResult {
        iterations: p.max_iter,
        max_force: f64::NAN,
        energy: f64::NAN,
        converged: false,
    };
    let mut finite = true;
    let mut beat = Heartbeat::new("fire", p.f_tol);
    for it in 0..p.max_iter {
        let (fmax, mmax) = largest_components(sim);
        beat.tick(&sim.f, sim.energies.potential());
        if fmax < p.f_tol && mmax < m_tol {
            out.iterations = it;
            out.converged = true;
            break;
        }
        let [power, u2, g2] = power_and_norms(sim, &mut scratch);
        if let Some(alpha) = sched.after(power) {
            let ke = sim.kinetic_energy();
            mix_velocities(sim, alpha, (u2 / g2.max(1e-300)).sqrt());
            sim.dissipated += ke - sim.kinetic_energy();
        } else {
            stop_all(sim);
        }
        sim.dt = sched.dt;
        if sim.step().is_err() {
            finite = false;
            out.iterations = it + 1;
            restore(sim);
            break;
        }
        sim.sync();
        restore(sim);
    }
    sim.relaxing = false;
    sim.dt = dt0;
    sim.damping = damping0;
    sim.thermostat = thermostat;
    sim.step = step0;
    if let (Some(b), Some(r)) = (sim.beam.as_mut(), rates) {
        b.damping_rates = r;
    }
    stop_all(sim);
    if committed.is_some() && finite {
        // Commit the return mapping of the relaxed state (same forces).
        sim.compute_forces_updating();
    } else {
        sim.compute_forces();
    }
    let (fmax, mmax) = largest_components(sim);
    out.converged &= finite;
    out.max_force = fmax;
    out.energy = if finite && mmax.is_finite() {
        sim.energies.potential()
    } else {
        f64::NAN
    };
    out
}

/// Zero the (full-step) velocities and angular velocities, booking their
/// kinetic energy as dissipated.
fn stop_all(sim: &mut Simulation) {
    sim.dissipated += sim.kinetic_energy();
    sim.v.iter_mut().for_each(|v| *v = DVec3::ZERO);
    if let Some(b) = sim.beam.as_mut() {
        b.w.iter_mut().for_each(|w| *w = DVec3::ZERO);
    }
}

/// Largest force component and largest moment component (0 without rotations).
pub(crate) fn largest_components(sim: &Simulation) -> (f64, f64) {
    let m = sim.beam.as_ref().map_or(0.0, |b| largest_component(&b.m));
    (largest_component(&sim.f), m)
}

/// [Σ F·v + M·ω, Σ m v² + I ω², Σ |F|²/m + |M|²/I], summed over fixed
/// chunks (the same bits for any thread count).
pub(crate) fn power_and_norms(sim: &Simulation, scratch: &mut [[f64; 3]]) -> [f64; 3] {
    let (m, v, f) = (sim.mass, &sim.v, &sim.f);
    let w = sim.mass_weights.as_deref();
    let rot = sim.beam.as_ref().map(|b| (b.inertia, &b.w, &b.m));
    par::chunked_reduce(
        v.len(),
        scratch,
        [0.0; 3],
        |a, b| [a[0] + b[0], a[1] + b[1], a[2] + b[2]],
        |r| {
            let mut s = [0.0; 3];
            for i in r {
                s[0] += f[i].dot(v[i]);
                match w {
                    // Lumped masses m_i = m̄/w_i.
                    Some(w) => {
                        s[1] += m / w[i] * v[i].length_squared();
                        s[2] += f[i].length_squared() * w[i] / m;
                    }
                    None => {
                        s[1] += m * v[i].length_squared();
                        s[2] += f[i].length_squared() / m;
                    }
                }
                if let Some((inertia, w, mo)) = rot {
                    s[0] += mo[i].dot(w[i]);
                    s[1] += inertia * w[i].length_squared();
                    s[2] += mo[i].length_squared() / inertia;
                }
            }
            s
        },
    )
}

/// FIRE's mixing v ← (1−α)v + α c F/m, ω ← (1−α)ω + α c M/I with
/// c = |u|/|g| (see [`fire_simulation`]).
pub(crate) fn mix_velocities(sim: &mut Simulation, alpha: f64, c: f64) {
    let ct = alpha * c / sim.mass;
    match sim.mass_weights.as_deref() {
        None => {
            for (v, f) in sim.v.iter_mut().zip(&sim.f) {
                *v = *v * (1.0 - alpha) + *f * ct;
            }
        }
        Some(w) => {
            for ((v, f), w) in sim.v.iter_mut().zip(&sim.f).zip(w) {
                *v = *v * (1.0 - alpha) + *f * (ct * w);
            }
        }
    }
    if let Some(b) = sim.beam.as_mut() {
        let cr = alpha * c / b.inertia;
        for (w, m) in b.w.iter_mut().zip(&b.m) {
            *w = *w * (1.0 - alpha) + *m * cr;
        }
    }
}

/// L-BFGS parameters.
#[derive(Clone, Copy, Debug)]
pub struct Lbfgs {
    /// Number of correction pairs kept.
    pub memory: usize,
    /// Largest displacement of a node in one step (length units); the
    /// quasi-Newton step is scaled down to it.
    pub max_step: f64,
    /// Stop when the largest force component is below this.
    pub f_tol: f64,
    /// Largest number of force evaluations.
    pub max_iter: usize,
}

/// Minimise the energy returned by `force(x, f)` (which must *set* `f` to
/// −∇E and return E) by limited-memory BFGS (Nocedal & Wright, algorithm
/// 7.4, two-loop recursion with the initial scaling sᵀy/yᵀy) over the
/// degrees of freedom where `mask` is 1. Each step is capped at
/// `max_step` per node and accepted by a backtracking (Armijo) line search
/// on E, c₁ = 10⁻⁴, halving the step; an energy rise within the round-off
/// of E (≈ 10⁻¹³ |E|, where the force is tiny but not yet below the
/// tolerance) is accepted when the force along the step has not turned
/// against it. A non-descent direction or a failed line search resets the
/// history (the next step is steepest descent, capped). `iterations` in the
/// result counts force evaluations.
pub fn lbfgs(
    x: &mut [DVec3],
    mask: &[DVec3],
    p: Lbfgs,
    force: impl FnMut(&[DVec3], &mut [DVec3]) -> f64,
) -> FireResult {
    lbfgs_preconditioned(x, mask, p, None, force)
}

/// A preconditioner: replaces its argument r by P⁻¹ r.
pub type Preconditioner<'a> = &'a dyn Fn(&mut [DVec3]);

/// [`lbfgs`] with a preconditioner: `precon(r)` replaces r by P⁻¹ r for a
/// fixed symmetric positive definite P (e.g. a sheet's shifted graph
/// Laplacian, [`crate::sparse::LaplacianCholesky`]). It is the initial
/// inverse Hessian of the two-loop recursion, scaled by sᵀy/yᵀP⁻¹y, and the
/// metric of the first and of every restarted step (Nocedal & Wright
/// §7.2; the preconditioned L-BFGS of materials codes, e.g. Packwood et
/// al., J. Chem. Phys. 144, 164109, 2016). None: plain [`lbfgs`], the
/// same bits.
pub fn lbfgs_preconditioned(
    x: &mut [DVec3],
    mask: &[DVec3],
    p: Lbfgs,
    precon: Option<Preconditioner>,
    mut force: impl FnMut(&[DVec3], &mut [DVec3]) -> f64,
) -> FireResult {
    // The vector work is done in fused passes over fixed chunks
    // ([`zip_reduce`]), so that it runs on all threads and gives the same
    // bits on any number of them. A correction s = step·d is kept as the
    // direction d and its step, the step folded into the coefficients.
    let n = x.len();
    let masked = mask.iter().any(|m| *m != DVec3::ONE);
    let apply_mask = |v: &mut [DVec3]| {
        if masked {
            v.iter_mut().zip(mask).for_each(|(vi, m)| *vi *= *m);
        }
    };
    let mut sc1: Vec<f64> = Vec::new();
    let mut sc4: Vec<[f64; 4]> = Vec::new();
    let mut f = vec![DVec3::ZERO; n];
    let mut e = force(x, &mut f);
    apply_mask(&mut f);
    let mut fmax = largest_component(&f);
    let mut evals = 1;
    let mut pairs: std::collections::VecDeque<Pair> = std::collections::VecDeque::new();
    let mut spare: Vec<Vec<DVec3>> = Vec::new();
    let mut d = vec![DVec3::ZERO; n];
    let mut xt = vec![DVec3::ZERO; n];
    let mut ft = vec![DVec3::ZERO; n];
    let mut z = if precon.is_some() {
        vec![DVec3::ZERO; n]
    } else {
        Vec::new()
    };
    let mut alpha_k = vec![0.0; p.memory.max(1)];
    let done = |evals, fmax: f64, e| FireResult {
        iterations: evals,
        max_force: fmax,
        energy: e,
        converged: fmax < p.f_tol,
    };
    loop {
        if fmax < p.f_tol || evals >= p.max_iter || !e.is_finite() {
            return done(evals, fmax, e);
        }
        // Two-loop recursion: d = H f (f = −∇E), a descent direction.
        d.copy_from_slice(&f);
        let k = pairs.len();
        if k > 0 {
            // First loop, newest pair first: α_i = ρ_i s_i·d, d −= α_i y_i,
            // each update fused with the next pair's s·d.
            let mut sd = dot(&pairs[k - 1].d, &d, &mut sc1);
            for i in (0..k).rev() {
                let a = pairs[i].rho * pairs[i].step * sd;
                alpha_k[i] = a;
                let next = &pairs[i.saturating_sub(1)].d;
                sd = zip_sum(&mut d, [&pairs[i].y, next], &mut sc1, |dc, [yc, sc]| {
                    let mut acc = 0.0;
                    for ((di, yi), si) in dc.iter_mut().zip(yc).zip(sc) {
                        *di -= *yi * a;
                        acc += si.dot(*di);
                    }
                    acc
                });
            }
        }
        if let Some(pc) = precon {
            pc(&mut d);
        }
        // Initial inverse Hessian γ P⁻¹, γ = sᵀy/yᵀP⁻¹y of the newest pair
        // (P = 1 without a preconditioner).
        let gamma = match pairs.back() {
            Some(q) if precon.is_some() => q.sy / q.ypy,
            Some(q) => q.sy / q.yy,
            None => 1.0,
        };
        // Second loop, oldest pair first: β_i = ρ_i y_i·d, d += (α_i − β_i)
        // s_i; the scaling by γ fused with the first y·d, the mask and the
        // slope f·d with the last update.
        let mut slope;
        if k == 0 {
            slope = zip_sum(&mut d, [&f, mask], &mut sc1, |dc, [fc, mc]| {
                let mut acc = 0.0;
                for ((di, fi), mi) in dc.iter_mut().zip(fc).zip(mc) {
                    *di *= *mi;
                    acc += fi.dot(*di);
                }
                acc
            });
        } else {
            let mut yd = zip_sum(&mut d, [&pairs[0].y], &mut sc1, |dc, [yc]| {
                let mut acc = 0.0;
                for (di, yi) in dc.iter_mut().zip(yc) {
                    *di *= gamma;
                    acc += yi.dot(*di);
                }
                acc
            });
            slope = 0.0;
            for i in 0..k {
                let c = (alpha_k[i] - pairs[i].rho * yd) * pairs[i].step;
                if i + 1 < k {
                    yd = zip_sum(&mut d, [&pairs[i].d, &pairs[i + 1].y], &mut sc1, |dc, [sc, yc]| {
                        let mut acc = 0.0;
                        for ((di, si), yi) in dc.iter_mut().zip(sc).zip(yc) {
                            *di += *si * c;
                            acc += yi.dot(*di);
                        }
                        acc
                    });
                } else {
                    slope = zip_sum(&mut d, [&pairs[i].d, &f, mask], &mut sc1, |dc, [sc, fc, mc]| {
                        let mut acc = 0.0;
                        for (((di, si), fi), mi) in dc.iter_mut().zip(sc).zip(fc).zip(mc) {
                            *di = (*di + *si * c) * *mi;
                            acc += fi.dot(*di);
                        }
                        acc
                    });
                }
            }
        }
        // −∇E·d, positive for descent.
        if slope <= 0.0 || slope.is_nan() {
            // Not a descent direction: restart from steepest descent.
            spare.extend(pairs.drain(..).flat_map(|q| [q.d, q.y]));
            d.copy_from_slice(&f);
            if let Some(pc) = precon {
                pc(&mut d);
                apply_mask(&mut d);
            }
            slope = dot(&f, &d, &mut sc1);
        }
        let dmax = par::chunked_max(n, |r| d[r].iter().map(|v| v.length()).fold(0.0, f64::max));
        if k == 0 || dmax > p.max_step {
            // The first step (no curvature yet) goes the full cap.
            let c = p.max_step / dmax.max(1e-300);
            let c = if k == 0 { c } else { c.min(1.0) };
            zip_sum(&mut d, [], &mut sc1, |dc, []| {
                dc.iter_mut().for_each(|di| *di *= c);
                0.0
            });
            slope *= c;
        }
        // Backtracking line search.
        let mut step = 1.0;
        let mut accepted = false;
        let mut et = e;
        for _ in 0..40 {
            zip_sum(&mut xt, [x, &d], &mut sc1, |xc, [x0, dc]| {
                for ((xti, xi), di) in xc.iter_mut().zip(x0).zip(dc) {
                    *xti = *xi + *di * step;
                }
                0.0
            });
            et = force(&xt, &mut ft);
            evals += 1;
            apply_mask(&mut ft);
            let armijo = et <= e - 1e-4 * step * slope;
            let noise = et <= e + 1e-13 * e.abs() && dot(&ft, &d, &mut sc1) >= 0.0;
            if et.is_finite() && (armijo || noise) {
                accepted = true;
                break;
            }
            if evals >= p.max_iter {
                break;
            }
            step *= 0.5;
        }
        if !accepted {
            // Line search failed: drop the history and try steepest descent.
            if pairs.is_empty() || evals >= p.max_iter {
                return done(evals, fmax, e);
            }
            spare.extend(pairs.drain(..).flat_map(|q| [q.d, q.y]));
            continue;
        }
        // Curvature pair s = Δx = step·d, y = Δ∇E = f_old − f_new, made in
        // f's buffer with sᵀy, sᵀs, yᵀy and the new largest force.
        let [sy, ss, yy, fmax_new] = zip_reduce(
            &mut f,
            [&ft, &d],
            &mut sc4,
            [0.0, 0.0, 0.0, 0.0],
            |u, v| [u[0] + v[0], u[1] + v[1], u[2] + v[2], u[3].max(v[3])],
            |yc, [fc, dc]| {
                let mut acc = [0.0, 0.0, 0.0, 0.0];
                for ((yi, fi), di) in yc.iter_mut().zip(fc).zip(dc) {
                    *yi -= *fi;
                    let si = *di * step;
                    acc[0] += si.dot(*yi);
                    acc[1] += si.dot(si);
                    acc[2] += yi.dot(*yi);
                    acc[3] = acc[3].max(fi.abs().max_element());
                }
                acc
            },
        );
        x.copy_from_slice(&xt);
        let y = std::mem::replace(&mut f, std::mem::take(&mut ft));
        let dir = std::mem::take(&mut d);
        ft = spare.pop().unwrap_or_else(|| vec![DVec3::ZERO; n]);
        d = spare.pop().unwrap_or_else(|| vec![DVec3::ZERO; n]);
        e = et;
        fmax = fmax_new;
        if sy > 1e-12 * ss.sqrt() * yy.sqrt() && p.memory > 0 {
            if pairs.len() == p.memory {
                let old = pairs.pop_front().expect("a full history");
                spare.extend([old.d, old.y]);
            }
            let ypy = match precon {
                Some(pc) => {
                    z.copy_from_slice(&y);
                    pc(&mut z);
                    dot(&y, &z, &mut sc1)
                }
                None => 0.0,
            };
            pairs.push_back(Pair {
                d: dir,
                step,
                y,
                rho: 1.0 / sy,
                sy,
                yy,
                ypy,
            });
        } else {
            spare.extend([dir, y]);
        }
    }
}

/// One L-BFGS correction pair: s = step·d and y, with ρ = 1/sᵀy and the
/// products the initial scaling needs.
struct Pair {
    d: Vec<DVec3>,
    step: f64,
    y: Vec<DVec3>,
    rho: f64,
    sy: f64,
    yy: f64,
    /// yᵀ P⁻¹ y (preconditioned only).
    ypy: f64,
}

/// Largest component of a vector field, over fixed chunks.
fn largest_component(f: &[DVec3]) -> f64 {
    par::chunked_max(f.len(), |r| {
        f[r].iter().map(|v| v.abs().max_element()).fold(0.0, f64::max)
    })
}

/// a·b over fixed chunks (the same bits for any thread count).
fn dot(a: &[DVec3], b: &[DVec3], scratch: &mut Vec<f64>) -> f64 {
    scratch.resize(par::chunks_for(a.len()), 0.0);
    par::chunked_sum(a.len(), scratch, |r| {
        a[r.clone()].iter().zip(&b[r]).map(|(u, v)| u.dot(*v)).sum()
    })
}

/// [`zip_reduce`] summing the chunks' f64 results.
fn zip_sum<const K: usize>(
    out: &mut [DVec3],
    reads: [&[DVec3]; K],
    scratch: &mut Vec<f64>,
    f: impl Fn(&mut [DVec3], [&[DVec3]; K]) -> f64 + Sync + Send,
) -> f64 {
    zip_reduce(out, reads, scratch, 0.0, |u, v| u + v, f)
}

/// Run `f(chunk of out, [chunks of reads])` on the fixed chunks
/// ([`par::CHUNK`]) of `out` in parallel, `out` written chunk by chunk and
/// each of `reads` (of the same length) read, and combine the chunk results
/// in chunk order: the same bits for any number of threads.
fn zip_reduce<T, const K: usize>(
    out: &mut [DVec3],
    reads: [&[DVec3]; K],
    scratch: &mut Vec<T>,
    identity: T,
    combine: impl Fn(T, T) -> T,
    f: impl Fn(&mut [DVec3], [&[DVec3]; K]) -> T + Sync + Send,
) -> T
where
    T: Copy + Send + Sync,
{
    use rayon::prelude::*;
    let n = out.len();
    debug_assert!(reads.iter().all(|r| r.len() == n));
    let nc = par::chunks_for(n);
    if nc == 1 {
        return combine(identity, f(out, reads));
    }
    scratch.clear();
    scratch.resize(nc, identity);
    let chunk = |c: usize, o: &mut [DVec3]| {
        let r = c * par::CHUNK..((c + 1) * par::CHUNK).min(n);
        f(o, reads.map(|a| &a[r.clone()]))
    };
    scratch
        .par_iter_mut()
        .zip(out.par_chunks_mut(par::CHUNK))
        .enumerate()
        .for_each(|(c, (s, o))| *s = chunk(c, o));
    scratch.iter().fold(identity, |u, &v| combine(u, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lbfgs_stops_before_its_limit_when_no_step_lowers_the_energy() {
        // A force that is not −∇E (it points uphill, +∇E of E = ½|x|²):
        // every step raises E, the line search fails along steepest
        // descent too, and L-BFGS returns unconverged well before its
        // limit (the scenarios then say that a larger limit will not help).
        let mut x = vec![DVec3::new(1.0, -2.0, 0.5); 4];
        let mask = vec![DVec3::ONE; 4];
        let p = Lbfgs {
            memory: 5,
            max_step: 0.1,
            f_tol: 1e-8,
            max_iter: 10_000,
        };
        let r = lbfgs(&mut x, &mask, p, |xs, f| {
            f.copy_from_slice(xs);
            0.5 * xs.iter().map(|v| v.length_squared()).sum::<f64>()
        });
        assert!(!r.converged && r.iterations < 100, "{r:?}");
        let e = 0.5 * x.iter().map(|v| v.length_squared()).sum::<f64>();
        assert!((e - 0.5 * 4.0 * 5.25).abs() < 1e-12, "no step was taken: E = {e}");
    }

    #[test]
    fn lbfgs_preconditioned_by_the_exact_hessian_solves_a_stiff_chain_in_a_few_steps() {
        // E = ½ uᵀ(L + cI)u − bᵀu on a chain of 400 nodes: condition number
        // 4/c = 4·10⁴; with P = L + cI every direction is the Newton step's
        // (the first one stretched to the step cap, the line search and the
        // scaling sᵀy/yᵀP⁻¹y = 1 take it back).
        let n = 400;
        let c = 1e-4;
        let edges: Vec<[u32; 2]> = (0..n as u32 - 1).map(|i| [i, i + 1]).collect();
        let pos: Vec<DVec3> = (0..n).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
        let b: Vec<DVec3> = (0..n)
            .map(|i| DVec3::new((i as f64 * 0.1).sin(), 1.0, if i % 2 == 0 { 1.0 } else { -1.0 }) * 1e-3)
            .collect();
        let energy = |u: &[DVec3], f: &mut [DVec3]| {
            let mut e = 0.0;
            for (i, fi) in f.iter_mut().enumerate() {
                *fi = b[i] - u[i] * c;
                e += 0.5 * c * u[i].length_squared() - b[i].dot(u[i]);
            }
            for &[i, j] in &edges {
                let d = u[i as usize] - u[j as usize];
                f[i as usize] -= d;
                f[j as usize] += d;
                e += 0.5 * d.length_squared();
            }
            e
        };
        let chol = crate::sparse::LaplacianCholesky::new(n, &edges, &pos, c);
        let apply = |r: &mut [DVec3]| chol.solve(r);
        let mask = vec![DVec3::ONE; n];
        let p = Lbfgs {
            memory: 10,
            max_step: 1e3,
            f_tol: 1e-10,
            max_iter: 100_000,
        };
        let mut u = vec![DVec3::ZERO; n];
        let pre = lbfgs_preconditioned(&mut u, &mask, p, Some(&apply), energy);
        assert!(pre.converged && pre.iterations <= 12, "{pre:?}");
        // The exact solution.
        let mut exact = b.clone();
        chol.solve(&mut exact);
        let err = u
            .iter()
            .zip(&exact)
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f64::max);
        assert!(
            err < 1e-6 * exact.iter().map(|v| v.length()).fold(0.0, f64::max),
            "{err:e}"
        );
        let mut v = vec![DVec3::ZERO; n];
        let plain = lbfgs(&mut v, &mask, p, energy);
        assert!(
            plain.converged && plain.iterations > 10 * pre.iterations,
            "{plain:?} vs {pre:?}"
        );
        eprintln!(
            "force evaluations: preconditioned {}, plain {}",
            pre.iterations, plain.iterations
        );
    }
    #[test]
    fn fire_finds_the_minimum_of_a_quadratic_bowl() {
        let c = DVec3::new(1.0, -2.0, 0.5);
        let mut x = vec![DVec3::ZERO; 3];
        let mask = vec![DVec3::ONE, DVec3::ONE, DVec3::new(1.0, 0.0, 1.0)];
        let r = fire(
            &mut x,
            &mask,
            Fire {
                dt: 0.05,
                dt_max: 0.5,
                f_tol: 1e-10,
                max_iter: 10_000,
            },
            |x, f| {
                let mut e = 0.0;
                for (i, (xi, fi)) in x.iter().zip(f.iter_mut()).enumerate() {
                    let k = 1.0 + i as f64;
                    *fi = -(*xi - c) * k;
                    e += 0.5 * k * (*xi - c).length_squared();
                }
                e
            },
        );
        assert!(r.converged);
        assert!((x[0] - c).length() < 1e-9);
        assert_eq!(x[2].y, 0.0, "masked degree of freedom moved");
    }

    #[test]
    fn lbfgs_on_many_chunks_converges_to_the_same_bits_on_one_and_two_threads() {
        // 3000 nodes (6 chunks of the fused passes), a chain of springs to
        // ground and to neighbours with stiffnesses 1 … 10³, some nodes masked.
        let n = 3000;
        let k = |i: usize| 10f64.powf(3.0 * ((i * 37) % n) as f64 / n as f64);
        let energy = |x: &[DVec3], f: &mut [DVec3]| {
            let mut e = 0.0;
            f.iter_mut().for_each(|v| *v = DVec3::ZERO);
            for i in 0..n {
                let g = x[i] - DVec3::new(1.0, (i as f64).sin(), 0.5);
                e += 0.5 * k(i) * g.length_squared();
                f[i] -= g * k(i);
                if i + 1 < n {
                    let d = x[i + 1] - x[i];
                    e += 0.5 * d.length_squared() + 0.25 * d.length_squared().powi(2);
                    let t = d * (1.0 + d.length_squared());
                    f[i] += t;
                    f[i + 1] -= t;
                }
            }
            e
        };
        let mask: Vec<DVec3> = (0..n)
            .map(|i| {
                if i % 97 == 0 {
                    DVec3::new(1.0, 0.0, 1.0)
                } else {
                    DVec3::ONE
                }
            })
            .collect();
        let p = Lbfgs {
            memory: 20,
            max_step: 0.5,
            f_tol: 1e-10,
            max_iter: 20_000,
        };
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut x = vec![DVec3::ZERO; n];
            let r = pool.install(|| lbfgs(&mut x, &mask, p, energy));
            (x, r)
        };
        let ((x1, r1), (x2, r2)) = (run(1), run(2));
        assert!(r1.converged && r1.iterations > 20, "{r1:?}");
        assert_eq!(r1.iterations, r2.iterations);
        assert_eq!(r1.energy.to_bits(), r2.energy.to_bits());
        assert!(x1 == x2, "the minimiser's path depends on the thread count");
        assert!(x1.iter().step_by(97).all(|v| v.y == 0.0), "a masked component moved");
    }

    #[test]
    fn lbfgs_finds_the_minimum_of_an_ill_conditioned_quadratic_and_of_rosenbrock() {
        // Stiffnesses 1 … 10⁴ along rotated axes (condition number 10⁴).
        let c = DVec3::new(1.0, -2.0, 0.5);
        let n = 20;
        let k = |i: usize| 10f64.powf(4.0 * i as f64 / (n - 1) as f64);
        let quad = |x: &[DVec3], f: &mut [DVec3]| {
            let mut e = 0.0;
            for (i, (xi, fi)) in x.iter().zip(f.iter_mut()).enumerate() {
                let d = *xi - c;
                // coupled pair: E = ½k (d.x + d.y)² + ½ (d.x − d.y)² + ½ k d.z²
                let (u, w) = (d.x + d.y, d.x - d.y);
                e += 0.5 * k(i) * u * u + 0.5 * w * w + 0.5 * k(i) * d.z * d.z;
                *fi = -DVec3::new(k(i) * u + w, k(i) * u - w, k(i) * d.z);
            }
            e
        };
        let mut x = vec![DVec3::ZERO; n];
        let mut mask = vec![DVec3::ONE; n];
        mask[3] = DVec3::new(1.0, 1.0, 0.0);
        let p = Lbfgs {
            memory: 10,
            max_step: 1.0,
            f_tol: 1e-9,
            max_iter: 10_000,
        };
        let r = lbfgs(&mut x, &mask, p, quad);
        assert!(r.converged, "{r:?}");
        for (i, xi) in x.iter().enumerate() {
            if i == 3 {
                assert_eq!(xi.z, 0.0, "masked degree of freedom moved");
                assert!((xi.truncate() - c.truncate()).length() < 1e-8);
            } else {
                assert!((*xi - c).length() < 1e-8, "{i}: {xi}");
            }
        }
        // FIRE needs many more force evaluations on the same problem.
        let mut xf = vec![DVec3::ZERO; n];
        let rf = fire(
            &mut xf,
            &mask,
            Fire {
                dt: 0.01,
                dt_max: 0.015,
                f_tol: 1e-9,
                max_iter: 1_000_000,
            },
            quad,
        );
        assert!(rf.converged && rf.iterations > 3 * r.iterations, "{rf:?} vs {r:?}");
        // Rosenbrock valley in (x, y) of one node: minimum at (1, 1).
        let mut x = vec![DVec3::new(-1.2, 1.0, 0.0)];
        let r = lbfgs(
            &mut x,
            &[DVec3::new(1.0, 1.0, 0.0)],
            Lbfgs { max_step: 0.5, ..p },
            |x, f| {
                let (a, b) = (x[0].x, x[0].y);
                f[0] = DVec3::new(2.0 * (1.0 - a) + 400.0 * a * (b - a * a), -200.0 * (b - a * a), 0.0);
                (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2)
            },
        );
        assert!(
            r.converged && (x[0] - DVec3::new(1.0, 1.0, 0.0)).length() < 1e-8,
            "{r:?} {}",
            x[0]
        );
    }
}
