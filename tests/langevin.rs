//! Langevin dynamics (thesis §3.4): equipartition, a harmonic system with
//! known stiffness, and determinism of the random forces.

use crumple::config::Config;
use crumple::forces::{EnergyKind, ForceTerm};
use crumple::sim::Simulation;
use crumple::thermostat::Thermostat;
use glam::DVec3;

fn free_sheet(noise: &str, seed: u64, across: u32) -> Config {
    Config::from_toml(&format!(
        r#"
[material]
youngs_modulus = 1e9
thickness = 1e-4
density = 1000.0
[sheet]
shape = "hexagon"
diagonal = {d:e}
nodes_across = {across}
[contacts]
kind = "none"
[confinement]
kind = "none"
[integrator]
damping = 2e5
[thermostat]
temperature = "0.1 kappa"
noise = "{noise}"
seed = {seed}
[output]
snapshots = false
[run]
max_steps = 1000000
"#,
        d = 1e-4 * (across - 1) as f64
    ))
    .unwrap()
}

/// Time averages over `samples` full steps after `burn` steps: (mean
/// kinetic temperature, variance of the velocity components) in units of
/// k_BT and k_BT/m.
fn equipartition(noise: &str) -> (f64, f64) {
    let cfg = free_sheet(noise, 11, 25);
    let d = cfg.derive().unwrap();
    let kt = d.thermostat.unwrap().kt_start;
    let mut sim = crumple::setup::build(&cfg, &d);
    // 2000 samples: over 400 the time average of one seed scattered by
    // 2.4 % (sd over six seeds), over 2000 by 0.6 %.
    let (burn, samples, every) = (4000, 2000, 10);
    for _ in 0..burn {
        sim.step().unwrap();
    }
    let (mut tk, mut var, mut n) = (0.0, 0.0, 0.0);
    for _ in 0..samples {
        for _ in 0..every {
            sim.step().unwrap();
        }
        sim.sync();
        tk += sim.kinetic_temperature();
        let mean = sim.v.iter().copied().sum::<DVec3>() / sim.nodes() as f64;
        var += sim.v.iter().map(|v| (*v - mean).length_squared()).sum::<f64>() / (3.0 * sim.nodes() as f64);
        n += 1.0;
    }
    (tk / n / kt, var / n / (kt / sim.mass))
}

#[test]
fn a_free_sheet_has_the_bath_temperature_gaussian_and_uniform_noise() {
    for noise in ["gaussian", "uniform"] {
        let (t, var) = equipartition(noise);
        eprintln!("{noise}: ⟨T_kin⟩/T = {t:.4}, ⟨v²⟩/(kT/m) = {var:.4}");
        assert!((t - 1.0).abs() < 0.02, "{noise}: kinetic temperature {t} T");
        assert!((var - 1.0).abs() < 0.02, "{noise}: velocity variance {var} kT/m");
    }
}

/// Each node tethered harmonically to its reference position.
struct Tethers {
    x0: Vec<DVec3>,
    k: f64,
}

impl ForceTerm for Tethers {
    fn name(&self) -> &'static str {
        "tethers"
    }
    fn kind(&self) -> EnergyKind {
        EnergyKind::Stretching
    }
    fn add_forces(&mut self, x: &[DVec3], f: &mut [DVec3]) -> f64 {
        let mut e = 0.0;
        for ((xi, x0), fi) in x.iter().zip(&self.x0).zip(f.iter_mut()) {
            let d = *xi - *x0;
            *fi -= d * self.k;
            e += 0.5 * self.k * d.length_squared();
        }
        e
    }
    fn energy(&self, x: &[DVec3]) -> f64 {
        x.iter()
            .zip(&self.x0)
            .map(|(a, b)| 0.5 * self.k * (*a - *b).length_squared())
            .sum()
    }
    fn node_energies(&self, x: &[DVec3], out: &mut [f64]) {
        for ((a, b), o) in x.iter().zip(&self.x0).zip(out.iter_mut()) {
            *o += 0.5 * self.k * (*a - *b).length_squared();
        }
    }
}

/// `n` nodes tethered with stiffness k = 50 and mass 2 at k_BT = 0.3, time
/// step `omega_dt`/ω, friction ω/2.
fn tethers(n: usize, omega_dt: f64) -> (Simulation, f64) {
    let x0: Vec<DVec3> = (0..n).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
    let topo = crumple::topology::Topology::build(n, &[]).unwrap();
    let (m, k, kt): (f64, f64, f64) = (2.0, 50.0, 0.3);
    let omega = (k / m).sqrt();
    let mut sim = Simulation::new(
        topo,
        x0.clone(),
        x0.clone(),
        m,
        omega_dt / omega,
        0.5 * omega,
        10.0, // the blow-up checks' length scale (10σ of a node's position)
        vec![Box::new(Tethers { x0, k })],
        None,
        None,
    );
    sim.thermostat = Some(Thermostat {
        kt_start: kt,
        kt_end: kt,
        ramp_steps: 0,
        seed: 5,
        uniform: false,
    });
    (sim, kt)
}

/// ⟨V⟩ / (3N k_BT/2) over `samples` × 5 steps after 2000.
fn tether_energy_ratio(sim: &mut Simulation, kt: f64, samples: usize) -> f64 {
    for _ in 0..2000 {
        sim.step().unwrap();
    }
    let mut pe = 0.0;
    for _ in 0..samples {
        for _ in 0..5 {
            sim.step().unwrap();
        }
        pe += sim.energies.stretching;
    }
    pe / samples as f64 / (1.5 * sim.nodes() as f64 * kt)
}

/// At a step where the plain Langevin step samples a visibly wrong
/// distribution (OBABO: ⟨x²⟩ = k_BT/k / (1 − (ωΔt/2)²), +10 % at
/// ωΔt = 0.6), the Metropolis-judged step with the exact energy samples
/// the right one; with the shadow energy (the default), which velocity
/// Verlet conserves exactly for harmonic forces below its cap, nearly
/// every step is accepted and the chain samples the plain step's bias.
#[test]
fn metropolis_judged_steps_sample_the_canonical_distribution_at_a_large_step() {
    let (mut plain, kt) = tethers(30, 0.6);
    let r_plain = tether_energy_ratio(&mut plain, kt, 12_000);
    let (mut judged, _) = tethers(30, 0.6);
    judged.metropolis = true;
    judged.metropolis_exact = true;
    // Every rejection retried: here the retries' ghost steps matter.
    judged.retry_threshold = 0.0;
    let r_judged = tether_energy_ratio(&mut judged, kt, 12_000);
    let st = judged.metropolis_stats;
    // The default: only rejections that lost more than a k_BT are retried.
    let (mut cheap, _) = tethers(30, 0.6);
    cheap.metropolis = true;
    cheap.metropolis_exact = true;
    let r_cheap = tether_energy_ratio(&mut cheap, kt, 12_000);
    let sc = cheap.metropolis_stats;
    let (mut shadow, _) = tethers(30, 0.6);
    shadow.metropolis = true;
    let r_shadow = tether_energy_ratio(&mut shadow, kt, 12_000);
    let ss = shadow.metropolis_stats;
    let rejected = st.rejected as f64 / st.judged as f64;
    let theory = 1.0 / (1.0 - 0.09);
    eprintln!(
        "tethers at ωΔt = 0.6: ⟨V⟩/(3NkT/2) plain {r_plain:.4} (OBABO theory {theory:.4}), judged (exact) {r_judged:.4}; \
         {:.2} % rejected, {} retried, {} retries accepted; retried above 1 kT only: {r_cheap:.4}, {} retried, {} accepted; \
         judged (shadow) {r_shadow:.4}, {} rejected",
        100.0 * rejected,
        st.retried,
        st.retry_accepted,
        sc.retried,
        sc.retry_accepted,
        ss.rejected
    );
    assert!(r_plain > 1.06, "the plain step's bias is not visible: {r_plain}");
    assert!(
        (r_judged - 1.0).abs() < 0.025,
        "judged steps: potential energy ratio {r_judged}"
    );
    assert!(rejected > 1e-3 && rejected < 0.5, "rejection rate {rejected}");
    assert_eq!(st.judged, 2000 + 5 * 12_000);
    // Every first-stage rejection is retried with substeps; with the ghost
    // factor of the delayed-rejection acceptance left out, the judged ratio
    // here was 1.077 (measured), so this test also checks that factor.
    assert_eq!(st.retried, st.rejected + st.retry_accepted);
    assert!(st.retry_accepted > 0, "no retry was accepted");
    assert!((r_cheap - 1.0).abs() < 0.025, "retries above 1 kT only: {r_cheap}");
    assert!(sc.retried > 0 && sc.retried < st.retried / 2, "{sc:?}");
    // Below the cap of the shadow term the shadow energy of harmonic forces
    // is conserved: only steps with a node force far in the tail (at this
    // large step: beyond 3.3σ) are judged. Measured: 2.9 % rejected.
    assert!(ss.rejected * 20 < ss.judged, "shadow-judged steps: {ss:?}");
    assert!(
        (r_shadow - theory).abs() < 0.025 && (r_shadow - r_plain).abs() < 0.01,
        "shadow-judged steps: potential energy ratio {r_shadow}"
    );
}

/// A free phantom hexagon (a = 2h) at 3 κ: corner-to-corner `diagonal`
/// (m), friction `damping` (1/s), `time_step` (s), bath `seed`, `steps`.
fn hot_phantom(diagonal: f64, damping: f64, time_step: f64, seed: u64, steps: u64) -> Config {
    Config::from_toml(&format!(
        r#"
[material]
youngs_modulus = 1e9
thickness = 1e-4
density = 1000.0
[sheet]
shape = "hexagon"
diagonal = {diagonal:e}
lattice_constant = 2e-4
[contacts]
kind = "none"
[confinement]
kind = "none"
[integrator]
damping = {damping:e}
time_step = {time_step:e}
[thermostat]
temperature = "3 kappa"
seed = {seed}
[run]
max_steps = {steps}
"#
    ))
    .unwrap()
}

/// A phantom sheet at 3 κ (a = 2h): triangles pass through zero-area
/// shapes, where the hinge energy jumps by O(κ). The plain Langevin step
/// turns each such passage into heat until the balance check stops the
/// run; the judged step rejects those steps, keeps the energy books
/// closed and runs on at the bath temperature.
#[test]
fn a_hot_phantom_sheet_runs_through_triangle_inversions_with_closed_books() {
    let cfg = hot_phantom(3e-3, 2e5, 3.6e-9, 11, 70_000);
    let d = cfg.derive().unwrap();
    assert!(d.metropolis, "judged steps are the default for a heated Seung sheet");
    let kt = d.thermostat.unwrap().kt_start;
    let run = |metropolis: bool| {
        let mut sim = crumple::setup::build(&cfg, &d);
        sim.metropolis = metropolis;
        let e0 = sim.total_energy();
        let (mut tk, mut n) = (0.0, 0.0);
        while sim.step < d.steps {
            if let Err(e) = sim.step() {
                return (sim, Err(e.to_string()), 0.0, e0);
            }
            if sim.step.is_multiple_of(1000) {
                sim.sync();
                if sim.step > 20_000 {
                    tk += sim.kinetic_temperature();
                    n += 1.0;
                }
                if let Err(e) = sim.check_health(1.0, e0) {
                    return (sim, Err(e.to_string()), 0.0, e0);
                }
            }
        }
        (sim, Ok(()), tk / n / kt, e0)
    };
    let (plain, r, _, _) = run(false);
    eprintln!("plain Langevin: {r:?} at step {}", plain.step);
    assert!(
        r.is_err(),
        "the plain step was expected to make energy at the inversions"
    );
    let (mut sim, r, t_kin, e0) = run(true);
    r.unwrap();
    sim.sync();
    let st = sim.metropolis_stats;
    let books = (sim.total_energy() - e0) - (sim.work - sim.dissipated) - st.energy_error;
    eprintln!(
        "judged: {} of {} rejected ({} retried, {} of them accepted), accepted ΔH {:.3e} J, books {books:.3e} J, ⟨T_kin⟩/T = {t_kin:.4}",
        st.rejected, st.judged, st.retried, st.retry_accepted, st.energy_error
    );
    assert!(st.retried <= st.rejected + st.retry_accepted);
    assert!(
        st.rejected > 0 && st.rejected * 100 < st.judged,
        "rejections {} of {}",
        st.rejected,
        st.judged
    );
    assert!(
        books.abs() < 1e-9 * sim.balance_scale(e0),
        "the books are not closed: {books} J"
    );
    assert!((t_kin - 1.0).abs() < 0.03, "kinetic temperature {t_kin} T");
}

/// Folds the middle triangle almost flat onto an edge: its third node at
/// 10⁻⁵ a from the line through the other two, lifted out of the plane, so
/// that its normal turns by O(1) over distances far below a thermal step.
fn trap_a_triangle(sim: &mut Simulation) {
    let t = sim.topo.triangles[sim.topo.triangles.len() / 2];
    let [i, j, k] = t.map(|n| n as usize);
    let a = (sim.x[j] - sim.x[i]).length();
    let mid = 0.5 * (sim.x[i] + sim.x[j]);
    let perp = (sim.x[k] - mid).normalize();
    sim.x[k] = mid + perp * 1e-5 * a + DVec3::Z * 3e-5 * a;
    sim.compute_forces();
}

/// A chain trapped next to a triangle's zero-area shape (every proposal
/// loses many k_BT, so the whole sheet would wait on that one triangle) is
/// freed by an unjudged step of ESCAPE_SUBSTEPS substeps in place of the
/// ESCAPE_AFTER-th rejection in a row, its energy error booked; a time step far too large
/// for the sheet (every step trapped) still stops the run, naming the cause.
#[test]
fn a_trapped_judged_step_is_freed_and_a_far_too_large_step_stops_the_run() {
    use crumple::sim::{BlowUp, ESCAPE_AFTER};
    let cfg = hot_phantom(3e-3, 2e5, 3.6e-9, 5, 2000);
    let d = cfg.derive().unwrap();
    let mut sim = crumple::setup::build(&cfg, &d);
    trap_a_triangle(&mut sim);
    let e0 = sim.total_energy();
    let mut first_escape = None;
    while sim.step < 2000 {
        sim.step().unwrap();
        if first_escape.is_none() && sim.metropolis_stats.escaped > 0 {
            first_escape = Some(sim.step);
        }
    }
    sim.sync();
    let st = sim.metropolis_stats;
    let books = (sim.total_energy() - e0) - (sim.work - sim.dissipated) - st.energy_error;
    eprintln!(
        "trapped start: first escape at step {first_escape:?}, {} escapes, {} of {} rejected, books {books:.3e} J",
        st.escaped, st.rejected, st.judged
    );
    assert!(
        st.escaped >= 1 && first_escape.unwrap() >= ESCAPE_AFTER,
        "the trap was not freed: {st:?}"
    );
    assert!(
        st.rejected < st.judged / 10,
        "the chain stayed stuck after the escape: {st:?}"
    );
    assert!(books.abs() < 1e-9 * sim.balance_scale(e0), "books {books} J");
    // 64× the stability limit of the springs (4× for the retry's substeps)
    // at 0.001 κ (slow nodes, so that no step moves one too far): every
    // proposal is rejected, every ESCAPE_AFTER-th step escapes, and after
    // ESCAPE_FLOOR + 1 = 11 escapes the run stops.
    let mut big = free_sheet("gaussian", 5, 9);
    big.thermostat.as_mut().unwrap().temperature = crumple::config::Temperature::Text("0.001 kappa".into());
    let stable = big.derive().unwrap().stable_time_step;
    big.integrator.time_step = Some(64.0 * stable);
    big.integrator.damping = Some(1e4);
    let db = big.derive().unwrap();
    let mut sim = crumple::setup::build(&big, &db);
    let err = loop {
        if let Err(e) = sim.step() {
            break e;
        }
        assert!(
            sim.step < 2000,
            "a far too large step ran on: {:?}",
            sim.metropolis_stats
        );
    };
    eprintln!("{err}");
    assert!(matches!(err, BlowUp::Rejected { count: 11, .. }), "{err:?}");
    assert!(err.to_string().contains("integrator.time_step"));
}

/// The retried (delayed-rejection) and escaped steps are as reproducible as
/// the rest: a hot sheet of more than two reduction chunks, 1 and 2 threads.
#[test]
fn judged_and_retried_steps_do_not_depend_on_the_thread_count() {
    let cfg = hot_phantom(8e-3, 2e6, 5e-9, 3, 4000);
    let d = cfg.derive().unwrap();
    assert!(d.nodes > 2 * crumple::par::CHUNK);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut sim = crumple::setup::build(&cfg, &d);
            // An escape (an unjudged step of substeps) too.
            trap_a_triangle(&mut sim);
            while sim.step < d.steps {
                sim.step().unwrap();
            }
            sim.sync();
            let bits: Vec<[u64; 3]> = sim
                .x
                .iter()
                .chain(&sim.v)
                .map(|p| p.to_array().map(f64::to_bits))
                .collect();
            (bits, sim.metropolis_stats)
        })
    };
    let (a, sa) = run(1);
    let (b, sb) = run(2);
    eprintln!("{} nodes: {sa:?}", d.nodes);
    assert!(
        sa.retried > 0 && sa.escaped > 0,
        "no step was retried or escaped: {sa:?}"
    );
    assert_eq!(sa, sb);
    assert!(a == b, "1 and 2 threads differ");
}

#[test]
fn metropolis_is_refused_where_it_cannot_judge() {
    let cfg = |model: &str, contacts: &str, metropolis: &str| {
        format!(
            "[material]\nyoungs_modulus = 1e9\nthickness = 1e-4\ndensity = 1000.0\n\
             [sheet]\nshape = \"hexagon\"\ndiagonal = 1e-3\nlattice_constant = 2e-4\n\
             [model]\nkind = \"{model}\"\n[contacts]\n{contacts}\n[confinement]\nkind = \"none\"\n\
             [integrator]\ndamping = 2e5\n[run]\nmax_steps = 100\n[thermostat]\ntemperature = \"0.5 kappa\"\n{metropolis}\n"
        )
    };
    let derive = |t: String| Config::from_toml(&t).and_then(|c| c.derive());
    for (model, contacts, key_part) in [
        ("beam", "kind = \"none\"", "model.kind"),
        ("seung", "kind = \"triangles\"\nfriction = 0.3", "contacts.friction"),
    ] {
        let e = derive(cfg(model, contacts, "metropolis = true"))
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(e.contains("thermostat.metropolis") && e.contains(key_part), "{e}");
        // Left to its default, the test is off there.
        assert!(!derive(cfg(model, contacts, "")).unwrap().metropolis);
    }
    assert!(derive(cfg("seung", "kind = \"triangles\"", "")).unwrap().metropolis);
    assert!(
        !derive(cfg("seung", "kind = \"none\"", "metropolis = false"))
            .unwrap()
            .metropolis
    );
    // The judged energy: shadow by default, exact on request, nothing else.
    let d = derive(cfg("seung", "kind = \"none\"", "")).unwrap();
    assert!(d.metropolis && !d.metropolis_exact);
    let d = derive(cfg("seung", "kind = \"none\"", "metropolis_energy = \"exact\"")).unwrap();
    assert!(d.metropolis && d.metropolis_exact);
    let e = derive(cfg("seung", "kind = \"none\"", "metropolis_energy = \"leapfrog\""))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("thermostat.metropolis_energy") && e.contains("\"shadow\" or \"exact\""),
        "{e}"
    );
}

/// A sheet of 11 000 nodes heated from cold at 0.5 κ: while the potential
/// energy fills up, a judged step made with H = V + ½ m v² carries a
/// systematic energy error (Verlet conserves H − Δt²/(8m) Σ|F|², and
/// Σ|F|² grows), which grows with the node count; the exact test then
/// rejects a fifth of the steps, the reversals stall the sheet, and after
/// 2000 steps it holds a third of its equipartition potential energy. The
/// shadow test (the default) lets it heat up as a plain step does.
#[test]
fn a_large_sheet_heats_up_under_the_shadow_test_and_stalls_under_the_exact_one() {
    let cfg = |energy: &str| {
        Config::from_toml(&format!(
            "[material]\nyoungs_modulus = 1e9\nthickness = 1e-4\ndensity = 1000.0\n\
             [sheet]\nshape = \"hexagon\"\ndiagonal = 2.4e-2\nlattice_constant = 2e-4\nseed = 1\n\
             [contacts]\nkind = \"none\"\n[confinement]\nkind = \"none\"\n\
             [integrator]\ndamping = 2e5\n[run]\nmax_steps = 2000\n\
             [thermostat]\ntemperature = \"0.5 kappa\"\nseed = 11\nmetropolis_energy = \"{energy}\"\n"
        ))
        .unwrap()
    };
    let heat = |energy: &str| {
        let c = cfg(energy);
        let d = c.derive().unwrap();
        let mut sim = crumple::setup::build(&c, &d);
        while sim.step < d.steps {
            sim.step().unwrap();
        }
        sim.sync();
        let st = sim.metropolis_stats;
        let ratio = sim.energies.potential() / sim.kinetic_energy();
        (ratio, st.rejected as f64 / st.judged as f64, d.nodes)
    };
    let (shadow, rs, nodes) = heat("shadow");
    let (exact, re, _) = heat("exact");
    eprintln!(
        "{nodes} nodes after 2000 steps: V/K = {shadow:.3} (shadow, {:.2} % rejected), {exact:.3} (exact, {:.1} % rejected)",
        100.0 * rs,
        100.0 * re
    );
    assert!(shadow > 0.85 && rs < 0.01, "shadow: V/K = {shadow}, rejected {rs}");
    assert!(exact < 0.6 && re > 0.05, "exact: V/K = {exact}, rejected {re}");
}

#[test]
fn harmonic_tethers_have_the_equipartition_potential_energy() {
    // ωΔt = 0.05: the OBABO sampling error is O((ωΔt)²).
    let (mut sim, kt) = tethers(600, 0.05);
    let ratio = tether_energy_ratio(&mut sim, kt, 3000);
    eprintln!("tethers: ⟨V⟩ / (3N kT/2) = {ratio:.4}");
    assert!((ratio - 1.0).abs() < 0.03, "potential energy ratio {ratio}");
}

#[test]
fn langevin_runs_are_thread_count_independent_and_seed_dependent() {
    let run = |seed: u64, threads: usize| -> Vec<DVec3> {
        let cfg = free_sheet("gaussian", seed, 60);
        let d = cfg.derive().unwrap();
        assert!(d.nodes > 2 * crumple::par::CHUNK);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut sim = crumple::setup::build(&cfg, &d);
            for _ in 0..300 {
                sim.step().unwrap();
            }
            sim.sync();
            let mut out = sim.x.clone();
            out.extend_from_slice(&sim.v);
            out
        })
    };
    let a = run(1, 1);
    let b = run(1, 2);
    assert!(
        a.iter()
            .zip(&b)
            .all(|(p, q)| p.to_array().map(f64::to_bits) == q.to_array().map(f64::to_bits))
    );
    assert!(a != run(2, 2), "different seeds gave the same trajectory");
}

/// confinement.hold_steps: the shell stops at the final radius and stays
/// there, heated, for exactly the held steps; a resumed run holds too.
#[test]
fn confinement_holds_the_final_radius_for_hold_steps() {
    let text = r#"
[material]
youngs_modulus = 1e9
thickness = 1e-4
density = 1000.0
[sheet]
shape = "hexagon"
diagonal = 1.4e-3
lattice_constant = 2e-4
[contacts]
kind = "triangles"
[confinement]
kind = "sphere"
shrink_speed = 30.0
stop_radius_ratio = 0.8
hold_steps = 3000
[thermostat]
temperature = "0 kappa"
temperature_end = "0.5 kappa"
[output]
snapshots = false
timeseries_interval = 100
"#;
    let cfg = Config::from_toml(text).unwrap();
    let d = cfg.derive().unwrap();
    assert_eq!(d.hold_steps, 3000);
    let shrink = d.steps - 3000;
    let dir = std::env::temp_dir().join(format!("crumple-hold-{}", std::process::id()));
    let opts = |stop| crumple::run::RunOptions {
        quiet: true,
        overwrite: true,
        stop_at_step: stop,
    };
    // Stop in the middle of the hold and resume.
    let e = crumple::run::run(&cfg, &d, &dir, &opts(Some(shrink + 1500)));
    assert!(matches!(e, Err(crumple::run::RunError::Interrupted(_))));
    let s = crumple::run::resume(&dir, &opts(None)).unwrap();
    assert_eq!(s.steps, d.steps);
    assert!(s.status.contains("step limit"), "{}", s.status);
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let rr: Vec<(u64, f64)> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (c[0].parse().unwrap(), c[2].parse().unwrap())
        })
        .collect();
    let held: Vec<f64> = rr.iter().filter(|(st, _)| *st >= shrink + 100).map(|r| r.1).collect();
    assert!(held.len() >= 25, "{} held rows", held.len());
    assert!(held.iter().all(|&r| r == held[0] && (r - 0.8).abs() < 1e-3), "{held:?}");
    // Validation: nothing to hold without a final radius.
    let bad = Config::from_toml(&text.replace("stop_radius_ratio = 0.8", "stop_force = 1e9")).unwrap();
    assert!(bad.derive().unwrap_err().to_string().contains("confinement.hold_steps"));
    std::fs::remove_dir_all(&dir).ok();
}

/// sheet.initial_state: a cold crumple held at its final radius is the
/// start of a separate heated hold: the shell keeps the state's centre and
/// radius, the positions are the state's, the hold runs exactly hold_steps
/// (also when interrupted and resumed) and the bath heats it. A bad path,
/// another sheet's state or a state already at the final radius without a
/// hold are refused before anything is written (exit 2 from the CLI).
#[test]
fn a_new_run_starts_from_a_saved_state_at_another_temperature() {
    let cold = r#"
[material]
youngs_modulus = 1e9
thickness = 1e-4
density = 1000.0
[sheet]
shape = "hexagon"
diagonal = 1.4e-3
lattice_constant = 2e-4
[contacts]
kind = "triangles"
[confinement]
kind = "sphere"
shrink_speed = 30.0
stop_radius_ratio = 0.8
hold_steps = 500
[integrator]
damping = 2e4
[output]
snapshots = false
timeseries_interval = 100
"#;
    let tmp = std::env::temp_dir().join(format!("crumple-initial-state-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let opts = |stop| crumple::run::RunOptions {
        quiet: true,
        overwrite: true,
        stop_at_step: stop,
    };
    let cfg = Config::from_toml(cold).unwrap();
    let d = cfg.derive().unwrap();
    let a = tmp.join("cold");
    let sa = crumple::run::run(&cfg, &d, &a, &opts(None)).unwrap();
    let rows = |dir: &std::path::Path| -> Vec<Vec<f64>> {
        std::fs::read_to_string(dir.join("timeseries.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
            .collect()
    };
    let last = rows(&a).last().unwrap().clone();

    let state = a.display().to_string().replace('\\', "/");
    let hot = cold
        .replace("hold_steps = 500", "hold_steps = 1000")
        .replace("damping = 2e4", "damping = 2e6")
        .replace("[sheet]\n", &format!("[sheet]\ninitial_state = \"{state}\"\n"))
        + "[thermostat]\ntemperature = \"0.5 kappa\"\n";
    let cfg = Config::from_toml(&hot).unwrap();
    let d = cfg.derive().unwrap();
    let r_state = sa.radius_ratio * d.initial_radius;
    assert_eq!(d.steps, 1000, "only the hold: the shell starts at the final radius");
    assert!((d.start_radius - r_state).abs() < 1e-12 * r_state);
    assert!(d.initial_state_path.as_deref().unwrap().ends_with("checkpoint.bin"));
    let b = tmp.join("hot");
    let e = crumple::run::run(&cfg, &d, &b, &opts(Some(400)));
    assert!(matches!(e, Err(crumple::run::RunError::Interrupted(400))));
    let sb = crumple::run::resume(&b, &opts(None)).unwrap();
    assert_eq!(sb.steps, 1000);
    let rb = rows(&b);
    // Step 0 is the saved state: same energies and radius.
    for col in [2, 4, 5, 6] {
        assert!((rb[0][col] - last[col]).abs() <= 1e-9 * last[col].abs(), "column {col}");
    }
    assert!(rb.iter().all(|r| r[2] == last[2]), "the shell moved");
    // The bath heats it: mean kinetic temperature of the second half ≈ 0.5 κ.
    let kappa = d.bending_modulus;
    let half: Vec<f64> = rb.iter().filter(|r| r[0] >= 500.0).map(|r| r[21] / kappa).collect();
    let tk = half.iter().sum::<f64>() / half.len() as f64;
    assert!((0.3..0.7).contains(&tk), "T_kin = {tk} κ");

    // Refusals: they name the key and write nothing (CLI: exit 2).
    let bin = env!("CARGO_BIN_EXE_crumple");
    let cases = [
        (
            hot.replace(&state, &tmp.join("nowhere").display().to_string()),
            "no such file",
        ),
        (hot.replace("diagonal = 1.4e-3", "diagonal = 1.8e-3"), "nodes"),
        (
            hot.replace(&state, &tmp.join("cold/timeseries.csv").display().to_string()),
            "not a crumple checkpoint",
        ),
        (hot.replace("hold_steps = 1000\n", ""), "confinement.hold_steps"),
    ];
    for (i, (text, why)) in cases.iter().enumerate() {
        let e = Config::from_toml(text).unwrap().derive().unwrap_err().to_string();
        assert!(e.contains(why), "case {i}: {e}");
        let p = tmp.join(format!("bad{i}.toml"));
        std::fs::write(&p, text).unwrap();
        let out_dir = tmp.join(format!("bad{i}"));
        let out = std::process::Command::new(bin)
            .args(["--threads", "1", "run", "--quiet"])
            .arg(&p)
            .arg("-o")
            .arg(&out_dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "case {i}: {err}");
        assert!(
            err.contains("sheet.initial_state") || err.contains("confinement.hold_steps"),
            "{err}"
        );
        assert!(!out_dir.exists(), "case {i}: a run folder was written");
    }
    std::fs::remove_dir_all(&tmp).ok();
}

/// The default wall of a heated confined run is stiff enough that a node's
/// thermal penetration √(k_B T/k_w) is at most 0.1 h (at Y h alone it is
/// 0.31 h at T = κ); a cold run keeps Y h, and a given stiffness is kept.
#[test]
fn the_default_wall_of_a_heated_run_holds_thermal_nodes_within_a_tenth_of_h() {
    let text = |thermostat: &str, stiffness: &str| {
        format!(
            r#"
[material]
youngs_modulus = 1e9
thickness = 1e-4
density = 1000.0
[sheet]
shape = "hexagon"
diagonal = 2e-3
lattice_constant = 2e-4
[confinement]
kind = "sphere"
shrink_speed = 0.5
stop_volume_fraction = 0.3
{stiffness}
{thermostat}
"#
        )
    };
    let (y, h) = (1e9, 1e-4);
    let derive = |t: &str, s: &str| Config::from_toml(&text(t, s)).unwrap().derive().unwrap();
    let cold = derive("", "");
    assert_eq!(cold.wall_stiffness, y * h);
    let hot = derive("[thermostat]\ntemperature = \"1 kappa\"", "");
    let kt = hot.thermostat.as_ref().unwrap().kt_start;
    assert!((kt / hot.bending_modulus - 1.0).abs() < 1e-12);
    assert!((hot.wall_stiffness - 100.0 * kt / (h * h)).abs() < 1e-9 * hot.wall_stiffness);
    assert!((kt / hot.wall_stiffness).sqrt() <= 0.1 * h * (1.0 + 1e-12));
    // A ramp: the largest temperature sets it; a cool bath keeps Y h.
    let ramp = derive(
        "[thermostat]\ntemperature = \"0 kappa\"\ntemperature_end = \"2 kappa\"",
        "",
    );
    assert!((ramp.wall_stiffness / hot.wall_stiffness - 2.0).abs() < 1e-12);
    let cool = derive("[thermostat]\ntemperature = \"0.05 kappa\"", "");
    assert_eq!(cool.wall_stiffness, y * h);
    // Given explicitly: kept.
    let given = derive("[thermostat]\ntemperature = \"1 kappa\"", "stiffness = 2.0e4");
    assert_eq!(given.wall_stiffness, 2.0e4);
}

/// Tethered nodes with lumped masses 1, 2 and 4 in turn (mean 7/3): each
/// mass class has ⟨v²⟩ = 3k_BT/m_i, the kinetic temperature is the bath's
/// and the potential energy its equipartition value, with the plain and
/// with the Metropolis-judged (exact energy) step; at zero temperature
/// and no friction a displaced node crosses its rest position after a
/// quarter period (π/2)√(m_i/k).
#[test]
fn lumped_masses_give_each_node_its_own_equipartition_and_frequency() {
    let masses: Vec<f64> = (0..600).map(|i| [1.0, 2.0, 4.0][i % 3]).collect();
    for judged in [false, true] {
        // ωΔt = 0.05 for the mean mass, 0.076 for the lightest node.
        let (mut sim, kt) = tethers(600, 0.05);
        sim.set_node_masses(&masses);
        assert!((sim.mass - 7.0 / 3.0).abs() < 1e-12 && (sim.node_mass(0) - 1.0).abs() < 1e-12);
        sim.metropolis = judged;
        sim.metropolis_exact = judged;
        for _ in 0..2000 {
            sim.step().unwrap();
        }
        let (mut v2, mut tk, mut pe, n) = ([0.0; 3], 0.0, 0.0, 3000);
        for _ in 0..n {
            for _ in 0..5 {
                sim.step().unwrap();
            }
            pe += sim.energies.stretching;
            sim.sync();
            tk += sim.kinetic_temperature();
            for (i, v) in sim.v.iter().enumerate() {
                v2[i % 3] += v.length_squared() / (200.0 * n as f64);
            }
        }
        let pe = pe / n as f64 / (1.5 * 600.0 * kt);
        let tk = tk / n as f64 / kt;
        let classes: Vec<f64> = (0..3).map(|c| v2[c] / (3.0 * kt / masses[c])).collect();
        eprintln!(
            "lumped masses (judged {judged}): ⟨v²⟩/(3kT/m) = {classes:?}, T_kin/T = {tk:.4}, ⟨V⟩/(3NkT/2) = {pe:.4}"
        );
        for c in &classes {
            assert!((c - 1.0).abs() < 0.03, "velocity variance per mass class {classes:?}");
        }
        assert!((tk - 1.0).abs() < 0.02, "kinetic temperature {tk}");
        assert!((pe - 1.0).abs() < 0.03, "potential energy ratio {pe}");
    }
    // Zero temperature, no friction: quarter periods.
    let (mut sim, _) = tethers(3, 0.01);
    sim.thermostat = None;
    sim.damping = 0.0;
    sim.set_node_masses(&masses[..3]);
    for p in sim.x.iter_mut() {
        p.y = 0.1;
    }
    sim.compute_forces();
    let mut crossed = [f64::NAN; 3];
    while crossed.iter().any(|c| c.is_nan()) {
        sim.step().unwrap();
        for (c, p) in crossed.iter_mut().zip(&sim.x) {
            if c.is_nan() && p.y <= 0.0 {
                *c = sim.time;
            }
        }
    }
    for i in 0..3 {
        let quarter = std::f64::consts::FRAC_PI_2 * (masses[i] / 50.0).sqrt();
        assert!(
            (crossed[i] / quarter - 1.0).abs() < 0.01,
            "node {i}: {} vs {quarter}",
            crossed[i]
        );
    }
}
