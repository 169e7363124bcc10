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
    let p = std::env::temp_dir().join(format!("crumple-beam-resume-{}.toml", std::process::id()));
    std::fs::write(&p, config("kind = \"beam\"\nyield_stress = 2e6", 20.0)).unwrap();
    let full = tmpdir("full");
    let out = bin()
        .args(["run", "--quiet", p.to_str().unwrap(), "-o"])
        .arg(&full)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for (t_run, t_resume, stop) in [("2", "1", "900"), ("1", "2", "1777")] {
        let d = tmpdir(&format!("part-{stop}"));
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
