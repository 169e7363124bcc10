//! The beam-element model (`model.kind = "beam"`) in the engine: a sheet
//! crumples in the shell with triangle contacts, the books balance with
//! plastic work, results are bit-identical across thread counts and across
//! a stop/resume, and the energies are compared with the Seung model.

use crumple::config::Config;
use std::path::PathBuf;

mod common;
use common::bin;
use common::run_with_threads;

fn tmpdir(name: &str) -> PathBuf {
    common::tmp("beam", name)
}

/// A ~1000-node square sheet (a = h) crumpled to Φ = 0.2 with triangle contacts.
fn config(model: &str, shrink_speed: f64) -> String {
    format!(
        r#"
[material]
youngs_modulus = 1e9
thickness = 1e-4
density = 1000.0
[sheet]
shape = "square"
side = 3.0e-3
nodes_across = 31
seed = 3
[model]
{model}
[contacts]
kind = "triangles"
[confinement]
kind = "sphere"
shrink_speed = {shrink_speed}
stop_volume_fraction = 0.2
[integrator]
damping = 1e5
[output]
snapshot_interval = 1000
checkpoint_interval = 700
"#
    )
}

fn check(model: &str, tag: &str, plastic: bool) {
    let cfg = Config::from_toml(&config(model, 20.0)).unwrap();
    let (d1, d2) = (tmpdir(&format!("{tag}1")), tmpdir(&format!("{tag}2")));
    let s1 = run_with_threads(&cfg, 1, &d1);
    let s2 = run_with_threads(&cfg, 2, &d2);
    assert_eq!(s1.steps, s2.steps);
    assert!(s1.status.starts_with("completed"), "{}", s1.status);
    assert!(s1.volume_fraction >= 0.2 - 1e-3, "Φ = {}", s1.volume_fraction);
    assert!(s1.contacts > 20, "only {} contacts", s1.contacts);
    eprintln!(
        "{tag}: work {:.4e} J, dissipated {:.4e} J (plastic {:.4e} J), S {:.4e} J, B {:.4e} J, balance error {:.3e}",
        s1.work, s1.dissipated, s1.plastic_work, s1.energies.stretching, s1.energies.bending, s1.relative_balance_error
    );
    // W = ΔE + D + W_p (W_p is booked inside `dissipated`).
    assert!(s1.work > 0.0);
    assert!(s1.relative_balance_error.abs() < 0.01, "{}", s1.relative_balance_error);
    if plastic {
        assert!(s1.plastic_work > 0.01 * s1.work, "plastic work {}", s1.plastic_work);
        assert!(s1.plastic_work <= s1.dissipated);
    } else {
        assert_eq!(s1.plastic_work, 0.0);
    }
    let csv = std::fs::read_to_string(d1.join("timeseries.csv")).unwrap();
    assert!(csv.lines().next().unwrap().ends_with(",bath_temperature,plastic_work"));
    assert!(common::assert_same_outputs(&d1, &d2) >= 2);
    let snap = std::fs::read_dir(d1.join("snapshots"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let text = std::fs::read_to_string(snap).unwrap();
    assert!(text.contains("Name=\"plastic_strain\"") && text.contains("Name=\"plastic_work\""));
    for d in [d1, d2] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn elastic_beam_sheet_crumples_balances_and_is_thread_count_independent() {
    check("kind = \"beam\"", "elastic", false);
}

#[test]
fn plastic_beam_sheet_books_plastic_work_and_is_thread_count_independent() {
    check("kind = \"beam\"\nyield_stress = 2e6", "plastic", true);
}

#[test]
fn plastic_beam_run_resumes_bit_identically_on_other_thread_counts() {
    resumes_bit_identically("kind = \"beam\"\nyield_stress = 2e6", "plastic");
}

#[test]
fn per_dof_damped_plastic_beam_run_resumes_bit_identically_on_other_thread_counts() {
    resumes_bit_identically("kind = \"beam\"\nyield_stress = 2e6\ndamping_ratio = 0.2", "damped");
}

fn resumes_bit_identically(model: &str, tag: &str) {
    let p = std::env::temp_dir().join(format!("crumple-beam-resume-{tag}-{}.toml", std::process::id()));
    std::fs::write(&p, config(model, 20.0)).unwrap();
    let full = tmpdir(&format!("full-{tag}"));
    let out = bin()
        .args(["run", "--quiet", p.to_str().unwrap(), "-o"])
        .arg(&full)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for (t_run, t_resume, stop) in [("2", "1", "900"), ("1", "2", "1777")] {
        let d = tmpdir(&format!("part-{tag}-{stop}"));
        let out = bin()
            .args([
                "--threads",
                t_run,
                "run",
                "--quiet",
                "--stop-at-step",
                stop,
                p.to_str().unwrap(),
                "-o",
            ])
            .arg(&d)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
        let out = bin()
            .args(["--threads", t_resume, "resume", "--quiet"])
            .arg(&d)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert!(common::assert_same_outputs(&full, &d) >= 2);
        let _ = std::fs::remove_dir_all(d);
    }
    let _ = std::fs::remove_dir_all(full);
}

/// Column `name` of a time series.
fn column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = head.iter().position(|h| *h == name).unwrap();
    lines.map(|l| l.split(',').nth(k).unwrap().parse().unwrap()).collect()
}

/// Seung and beam (isotropic_plate section: the same Y h, κ and ν) sheets
/// crumpled by the same protocol: elastic energies at the same volume
/// fractions (shell at 5 m/s, slow enough for the sheet to follow). Prints
/// the ratios; the total elastic energy must agree within 30% (issue 4).
#[test]
fn seung_and_beam_energies_along_a_crumpling_run() {
    let mut series = Vec::new();
    for model in ["kind = \"seung\"", "kind = \"beam\""] {
        let cfg = Config::from_toml(&config(model, 5.0)).unwrap();
        let d = tmpdir(if model.contains("seung") {
            "cmp-seung"
        } else {
            "cmp-beam"
        });
        run_with_threads(&cfg, 2, &d);
        let csv = std::fs::read_to_string(d.join("timeseries.csv")).unwrap();
        let phi = column(&csv, "volume_fraction");
        let s = column(&csv, "stretching");
        let b = column(&csv, "bending");
        series.push((phi, s, b));
        let _ = std::fs::remove_dir_all(d);
    }
    let at = |k: usize, target: f64| {
        let (phi, s, b) = &series[k];
        let i = phi.iter().position(|&p| p >= target).unwrap();
        (s[i], b[i])
    };
    for target in [0.05, 0.1, 0.15, 0.2 - 1e-3] {
        let (ss, bs) = at(0, target);
        let (sb, bb) = at(1, target);
        let ratio = (sb + bb) / (ss + bs);
        eprintln!(
            "Φ = {target:.3}: Seung S {ss:.4e} B {bs:.4e}; beam S {sb:.4e} B {bb:.4e}; \
             beam/Seung S {:.3} B {:.3} total {ratio:.3}",
            sb / ss,
            bb / bs
        );
        assert!(
            (ratio - 1.0).abs() < 0.3,
            "Φ = {target}: total elastic energy ratio {ratio}"
        );
    }
}

/// Langevin bath on the rotations: a free beam sheet at 0.1 κ has
/// ½ I ⟨ω²⟩ = (3/2) k_BT per node, like ½ m ⟨v²⟩ (noise variance k_BT/I).
#[test]
fn free_beam_sheet_has_the_bath_temperature_in_both_translation_and_rotation() {
    let cfg = Config::from_toml(
        r#"
[material]
youngs_modulus = 1e9
thickness = 1e-4
density = 1000.0
[sheet]
shape = "hexagon"
diagonal = 2.4e-3
nodes_across = 25
[model]
kind = "beam"
[contacts]
kind = "none"
[confinement]
kind = "none"
[integrator]
damping = 2e5
[thermostat]
temperature = "0.1 kappa"
seed = 11
[output]
snapshots = false
[run]
max_steps = 1000000
"#,
    )
    .unwrap();
    let d = cfg.derive().unwrap();
    let kt = d.thermostat.unwrap().kt_start;
    let mut sim = crumple::setup::build(&cfg, &d);
    let n = sim.nodes() as f64;
    for _ in 0..4000 {
        sim.step().unwrap();
    }
    let (mut rot, mut tr, mut k) = (0.0, 0.0, 0.0);
    for _ in 0..400 {
        for _ in 0..10 {
            sim.step().unwrap();
        }
        sim.sync();
        rot += sim.rotational_kinetic_energy() / (1.5 * n * kt);
        tr += sim.kinetic_temperature() / kt;
        k += 1.0;
    }
    let (rot, tr) = (rot / k, tr / k);
    eprintln!("beam sheet: ⟨T_kin⟩/T = {tr:.4}, ½I⟨ω²⟩/(3/2 kT) = {rot:.4}");
    assert!((tr - 1.0).abs() < 0.03, "translational temperature {tr} T");
    assert!((rot - 1.0).abs() < 0.03, "rotational temperature {rot} T");
}

/// One free beam (nodes 0–1, along x; node 2 is a spectator with no beam)
/// in the engine with the per-DOF damping C = 2ζ√(M K_diag): returns the
/// simulation, the beam's constants and its node mass.
fn single_beam(section: &str, zeta: f64, uniform: f64) -> (crumple::sim::Simulation, f64, f64) {
    use crumple::forces::beam::{BeamTerm, params, section_by_name};
    let (a, h, y) = (1e-4, 1e-4, 1e9);
    let mass = 1000.0 * 0.5 * 3f64.sqrt() * a * a * h;
    let x0 = vec![
        glam::DVec3::ZERO,
        glam::DVec3::new(a, 0.0, 0.0),
        glam::DVec3::new(0.5 * a, 5.0 * a, 0.0),
    ];
    let topo = crumple::topology::Topology::build(3, &[[0, 1, 2]]).unwrap();
    let p = params(a, h, y, 1.0 / 3.0, section_by_name(section, a, h).unwrap(), None, mass);
    let mut b = BeamTerm::new(&x0, &[], &[[0, 1]], p);
    b.set_damping_ratio(zeta);
    let dt = 0.02 * b.stable_time_step();
    let mut sim = crumple::sim::Simulation::new(topo, x0.clone(), x0, mass, dt, uniform, h, Vec::new(), None, None);
    sim.set_beam(b);
    (sim, dt, mass)
}

/// Log-amplitude decay rate and angular frequency of the oscillation
/// `u(t_k)` (k·dt): peaks of |u| by parabolic interpolation, least-squares
/// line through (t_peak, ln|u_peak|); frequency from the mean peak spacing.
fn decay_and_frequency(u: &[f64], dt: f64) -> (f64, f64, usize) {
    let mut peaks = Vec::new();
    for k in 1..u.len() - 1 {
        let (a, b, c) = (u[k - 1].abs(), u[k].abs(), u[k + 1].abs());
        if b > a && b >= c {
            let den = a - 2.0 * b + c;
            let s = if den != 0.0 { 0.5 * (a - c) / den } else { 0.0 };
            peaks.push(((k as f64 + s) * dt, (b - 0.25 * (a - c) * s).ln()));
        }
    }
    let n = peaks.len() as f64;
    let (mt, ml) = (
        peaks.iter().map(|p| p.0).sum::<f64>() / n,
        peaks.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let num: f64 = peaks.iter().map(|p| (p.0 - mt) * (p.1 - ml)).sum();
    let den: f64 = peaks.iter().map(|p| (p.0 - mt).powi(2)).sum();
    let spacing = (peaks.last().unwrap().0 - peaks[0].0) / (n - 1.0);
    // |u| peaks twice per period.
    (-num / den, std::f64::consts::PI / spacing, peaks.len())
}

/// Thesis §3.1: a single beam with the per-DOF damping oscillates
/// (under-damped) and decays at the expected rate. For the axial mode the
/// nodes' axial rate is γ = 2ζ√(k_a/m) (+ the uniform rate γ_u), so the
/// amplitude decays as e^{−(γ + γ_u) t/2} with ω₀² = 2k_a/m: damping ratio
/// ζ/√2 from the per-DOF part. Likewise the torsion mode with k_t and I.
/// (With leapfrog and exact O steps the discrete decay per step is exactly
/// e^{−(γ+γ_u)Δt/2}.)
#[test]
fn single_beam_per_dof_damping_is_underdamped_at_the_expected_rate() {
    let (zeta, uniform) = (0.1, 2e4);
    // Axial.
    let (mut sim, dt, mass) = single_beam("isotropic_plate", zeta, uniform);
    let ka = sim.beam.as_ref().unwrap().sheet.beam_consts(0).ka;
    let l0 = 1e-4;
    sim.x[1].x += 1e-3 * l0;
    sim.compute_forces();
    let w0 = (2.0 * ka / mass).sqrt();
    let steps = (12.0 * std::f64::consts::TAU / w0 / dt) as usize;
    let mut u = Vec::with_capacity(steps);
    for _ in 0..steps {
        sim.step().unwrap();
        u.push((sim.x[1] - sim.x[0]).length() - l0);
    }
    let (rate, w, peaks) = decay_and_frequency(&u, dt);
    let want = zeta * (ka / mass).sqrt() + 0.5 * uniform;
    let wd = (w0 * w0 - want * want).sqrt();
    eprintln!(
        "axial: decay rate {rate:.6e} 1/s vs expected {want:.6e} (ratio {:.6}); ω {w:.6e} vs {wd:.6e} rad/s; {peaks} peaks",
        rate / want
    );
    assert!(peaks >= 20, "not oscillating: {peaks} peaks");
    assert!((rate / want - 1.0).abs() < 2e-3, "decay rate {rate} vs {want}");
    assert!((w / wd - 1.0).abs() < 2e-3, "frequency {w} vs {wd}");
    // Torsion (the thesis section has torsional stiffness).
    let (mut sim, dt, _) = single_beam("thesis", zeta, 0.0);
    let b = sim.beam.as_ref().unwrap();
    let (kt, inertia) = (b.sheet.beam_consts(0).kt, b.inertia);
    let th = 1e-3;
    sim.beam.as_mut().unwrap().q[1] = crumple::beam::math::qexp([th, 0.0, 0.0]);
    sim.compute_forces();
    let w0 = (2.0 * kt / inertia).sqrt();
    let steps = (12.0 * std::f64::consts::TAU / w0 / dt) as usize;
    let twist = |s: &crumple::sim::Simulation| {
        let q = &s.beam.as_ref().unwrap().q;
        let y = |k: usize| crumple::beam::math::qaxis_y(q[k]);
        let (a, b) = (y(0), y(1));
        b[2].atan2(b[1]) - a[2].atan2(a[1])
    };
    let mut u = Vec::with_capacity(steps);
    for _ in 0..steps {
        sim.step().unwrap();
        u.push(twist(&sim));
    }
    let (rate, w, peaks) = decay_and_frequency(&u, dt);
    let want = zeta * (kt / inertia).sqrt();
    let wd = (w0 * w0 - want * want).sqrt();
    eprintln!(
        "torsion: decay rate {rate:.6e} 1/s vs expected {want:.6e} (ratio {:.6}); ω {w:.6e} vs {wd:.6e} rad/s; {peaks} peaks",
        rate / want
    );
    assert!(peaks >= 20, "not oscillating: {peaks} peaks");
    assert!((rate / want - 1.0).abs() < 2e-3, "decay rate {rate} vs {want}");
    assert!((w / wd - 1.0).abs() < 2e-3, "frequency {w} vs {wd}");
    // ζ = 0 leaves the beam undamped (γ_u = 0): no decay.
    let (mut sim, dt, _) = single_beam("isotropic_plate", 0.0, 0.0);
    sim.x[1].x += 1e-3 * l0;
    sim.compute_forces();
    let mut u = Vec::new();
    for _ in 0..steps {
        sim.step().unwrap();
        u.push((sim.x[1] - sim.x[0]).length() - l0);
    }
    let (rate, _, _) = decay_and_frequency(&u, dt);
    assert!(rate.abs() < 1e-3 * want, "undamped beam decays at {rate}");
}

/// Per-DOF damping with a bath: a free beam sheet keeps the bath
/// temperature in translation and rotation (the noise along each body axis
/// matches its own friction). The thesis section, so that every rotation
/// has stiffness and hence per-DOF friction (the isotropic_plate section's
/// drilling rotation is a free rotor with only the uniform rate).
#[test]
fn per_dof_damped_beam_sheet_in_a_bath_has_the_bath_temperature() {
    let cfg = Config::from_toml(
        r#"
[material]
youngs_modulus = 1e9
thickness = 1e-4
density = 1000.0
[sheet]
shape = "hexagon"
diagonal = 2.4e-3
nodes_across = 25
[model]
kind = "beam"
section = "thesis"
damping_ratio = 0.3
[contacts]
kind = "none"
[confinement]
kind = "none"
[integrator]
damping = 1e3
[thermostat]
temperature = "0.1 kappa"
seed = 11
[output]
snapshots = false
[run]
max_steps = 1000000
"#,
    )
    .unwrap();
    let d = cfg.derive().unwrap();
    let kt = d.thermostat.unwrap().kt_start;
    let mut sim = crumple::setup::build(&cfg, &d);
    let n = sim.nodes() as f64;
    for _ in 0..4000 {
        sim.step().unwrap();
    }
    let (mut rot, mut tr, mut k) = (0.0, 0.0, 0.0);
    for _ in 0..400 {
        for _ in 0..10 {
            sim.step().unwrap();
        }
        sim.sync();
        rot += sim.rotational_kinetic_energy() / (1.5 * n * kt);
        tr += sim.kinetic_temperature() / kt;
        k += 1.0;
    }
    let (rot, tr) = (rot / k, tr / k);
    eprintln!("per-DOF damped beam sheet: ⟨T_kin⟩/T = {tr:.4}, ½I⟨ω²⟩/(3/2 kT) = {rot:.4}");
    assert!((tr - 1.0).abs() < 0.03, "translational temperature {tr} T");
    assert!((rot - 1.0).abs() < 0.05, "rotational temperature {rot} T");
}

#[test]
fn per_dof_damped_beam_sheet_crumples_balances_and_is_thread_count_independent() {
    check("kind = \"beam\"\ndamping_ratio = 0.2", "dofdamped", false);
}

/// A folded start (`sheet.fold`) with the beam model: the node frames follow
/// the folded positions, so the legs (flat, one of them turned over) store
/// no energy and the loop's interior nodes carry the bending energy density
/// κ/(2R²) of the cylinder (the kinks where the loop meets the legs, which
/// relax in the first steps, are left out).
#[test]
fn folded_beam_sheet_starts_with_the_loop_bending_energy() {
    let (h, a): (f64, f64) = (1e-4, 0.5e-4);
    let (across, r) = (61u64, 4.0 * h);
    let side = a * (across - 1) as f64;
    let cfg = Config::from_toml(&format!(
        r#"
[material]
youngs_modulus = 1e9
thickness = {h:e}
density = 1000.0
[sheet]
shape = "square"
side = {side:e}
nodes_across = {across}
perturbation = 0.0
fold = {{ at = 0.5, separation = {h:e}, loop_radius = {r:e} }}
[model]
kind = "beam"
[contacts]
kind = "none"
[confinement]
kind = "none"
[output]
snapshots = false
[run]
max_steps = 10
"#
    ))
    .unwrap();
    let d = cfg.derive().unwrap();
    let sim = crumple::setup::build(&cfg, &d);
    let b = sim.beam.as_ref().unwrap();
    let (es, eb) = b.node_energies(&sim.x);
    let nu = 1.0 / 3.0;
    let kappa = 1e9 * h.powi(3) / (12.0 * (1.0 - nu * nu));
    let beta = (0.5 * h / r).asin();
    let arc = r * (std::f64::consts::TAU - 2.0 * beta);
    let (xlo, xhi) = sim
        .x0
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, u), p| (l.min(p.x), u.max(p.x)));
    let (ylo, yhi) = sim
        .x0
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, u), p| (l.min(p.y), u.max(p.y)));
    let xf = xlo + 0.5 * (xhi - xlo);
    let cell = 0.5 * 3f64.sqrt() * a * a;
    let want = 0.5 * kappa / (r * r) * cell;
    let (mut loop_ratio, mut nl, mut leg_max, mut leg_s) = (0.0, 0, 0.0f64, 0.0f64);
    for (i, p) in sim.x0.iter().enumerate() {
        if p.y < ylo + 3.0 * a || p.y > yhi - 3.0 * a || p.x < xlo + 3.0 * a || p.x > xhi - 3.0 * a {
            continue;
        }
        let s = p.x - xf;
        if s > 3.0 * a && s < arc - 3.0 * a {
            loop_ratio += eb[i] / want;
            leg_s = leg_s.max(es[i] / want);
            nl += 1;
        } else if s < -3.0 * a || s > arc + 3.0 * a {
            leg_max = leg_max.max((es[i] + eb[i]) / want);
        }
    }
    let loop_ratio = loop_ratio / nl as f64;
    eprintln!(
        "folded beam sheet: loop interior ({nl} nodes) bending energy / (κ/(2R²) · cell) = {loop_ratio:.4}, \
         its largest S / that {leg_s:.2e}; legs: largest energy / that {leg_max:.1e}; \
         total B {:.4e} J, S {:.4e} J",
        sim.energies.bending, sim.energies.stretching
    );
    assert!(nl > 50);
    assert!(
        (loop_ratio - 1.0).abs() < 0.03,
        "loop bending energy ratio {loop_ratio}"
    );
    assert!(leg_s < 0.01, "stretching in the loop {leg_s}");
    assert!(leg_max < 1e-9, "energy in the flat legs {leg_max}");
}
