//! The command line as a user meets it: the default run, `check`, and
//! refusal of bad input with exit status 2 and nothing written.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::bin;

fn tmp(name: &str) -> PathBuf {
    common::tmp("cli", name)
}

const DEFAULT: &str = include_str!("../examples/crumple.toml");

/// Write a config derived from the default by replacing `from` with `to`.
fn variant(name: &str, from: &str, to: &str) -> PathBuf {
    assert!(DEFAULT.contains(from), "default config has no {from:?}");
    write_config(name, &DEFAULT.replacen(from, to, 1))
}

/// Write `text` to a temporary config file named by `name`.
fn write_config(name: &str, text: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("crumple-cli-{}-{name}.toml", std::process::id()));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn check_prints_derived_quantities_of_the_default() {
    let out = bin().arg("check").output().unwrap();
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    for k in [
        "spring constant k",
        "hinge constant K",
        "bending modulus",
        "node mass",
        "time step",
        "steps to the end",
        "estimated memory",
    ] {
        assert!(s.contains(k), "check output lacks {k}:\n{s}");
    }
}

#[test]
fn bad_configs_are_refused_with_the_key_and_exit_status_2() {
    let cases = [
        ("unknown", "[material]\n", "[material]\ncolour = \"red\"\n", "colour"),
        ("type", "thickness = 1.0e-4", "thickness = \"thin\"", "thickness"),
        (
            "negative",
            "thickness = 1.0e-4",
            "thickness = -1.0e-4",
            "material.thickness",
        ),
        (
            "nan",
            "youngs_modulus = 1.0e9",
            "youngs_modulus = nan",
            "material.youngs_modulus",
        ),
        ("few", "nodes_across = 56", "nodes_across = 2", "sheet.nodes_across"),
        // Triangle contacts need a ≥ 0.6 h (here a = h/2).
        (
            "fine",
            "nodes_across = 56",
            "nodes_across = 111",
            "sheet.lattice_constant",
        ),
        ("friction", "# friction = 0.0", "friction = -1.0 #", "contacts.friction"),
        ("adhesion", "# adhesion = 0.0", "adhesion = nan #", "contacts.adhesion"),
        (
            "flush",
            "# flush_seconds = 10",
            "flush_seconds = -1.0 #",
            "output.flush_seconds",
        ),
        (
            "sphere-friction",
            "kind = \"triangles\"",
            "kind = \"spheres\"\nfriction = 0.2",
            "contacts.friction",
        ),
        (
            "poisson",
            "# poisson_ratio = 0.3333333333",
            "poisson_ratio = 0.3",
            "material.poisson_ratio",
        ),
        ("shape", "shape = \"square\"", "shape = \"triangle\"", "sheet.shape"),
        (
            "elasticity-lattice",
            "shape = \"square\"",
            "shape = \"square\"\nelasticity = \"continuum\"",
            "sheet.elasticity",
        ),
        (
            "masses",
            "shape = \"square\"",
            "shape = \"square\"\nmasses = \"heavy\"",
            "sheet.masses",
        ),
        ("model", "kind = \"seung\" ", "kind = \"rods\" ", "model.kind"),
        (
            "section",
            "kind = \"seung\" ",
            "kind = \"beam\"\nsection = \"i_beam\" ",
            "model.section",
        ),
        (
            "yield",
            "kind = \"seung\" ",
            "kind = \"beam\"\nyield_stress = -1.0 ",
            "model.yield_stress",
        ),
        (
            "yield-seung",
            "kind = \"seung\" ",
            "kind = \"seung\"\nyield_stress = 1e6 ",
            "model.yield_stress",
        ),
        (
            "damping-ratio",
            "kind = \"seung\" ",
            "kind = \"beam\"\ndamping_ratio = -0.1 ",
            "model.damping_ratio",
        ),
        (
            "damping-ratio-seung",
            "kind = \"seung\" ",
            "kind = \"seung\"\ndamping_ratio = 0.2 ",
            "model.damping_ratio",
        ),
        (
            "fast",
            "shrink_speed = 1.0",
            "shrink_speed = 1000.0",
            "confinement.shrink_speed",
        ),
        (
            "extra",
            "side = 5.5e-3",
            "side = 5.5e-3\ndiameter = 1.0",
            "sheet.diameter",
        ),
        (
            "phi",
            "stop_volume_fraction = 0.3",
            "stop_volume_fraction = 1.5",
            "confinement.stop_volume_fraction",
        ),
    ];
    for (name, from, to, key) in cases {
        let cfg = variant(name, from, to);
        for cmd in ["check", "run"] {
            let out_dir = tmp(&format!("bad-{name}"));
            let out = bin().args([cmd, cfg.to_str().unwrap(), "-o"]).arg(&out_dir).output();
            let out = if cmd == "check" {
                bin().args([cmd, cfg.to_str().unwrap()]).output().unwrap()
            } else {
                out.unwrap()
            };
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(
                out.status.code(),
                Some(2),
                "{name} ({cmd}): status {:?}, stderr {err}",
                out.status
            );
            assert!(err.contains(key), "{name} ({cmd}): message does not name {key}: {err}");
            assert!(!out_dir.exists(), "{name}: a run folder was created");
        }
    }
}

#[test]
fn an_existing_run_folder_is_not_overwritten() {
    let d = tmp("exists");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("precious.txt"), "keep").unwrap();
    let out = bin().args(["run", "--quiet", "-o"]).arg(&d).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--overwrite"));
    assert_eq!(std::fs::read_to_string(d.join("precious.txt")).unwrap(), "keep");
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn a_time_step_ten_times_too_large_stops_with_a_diagnosis() {
    let check = bin().arg("check").output().unwrap();
    let s = String::from_utf8_lossy(&check.stdout).to_string();
    let line = s.lines().find(|l| l.starts_with("stability limit")).unwrap();
    let limit: f64 = line.split_whitespace().rev().nth(1).unwrap().parse().unwrap();
    let cfg = variant(
        "blowup",
        "# time_step = 2.0e-8",
        &format!("time_step = {:e}", 10.0 * limit),
    );
    let (d, err) = run_expecting_blowup(&cfg, "blowup");
    assert!(err.contains("time step"), "no diagnosis: {err}");
    let summary = std::fs::read_to_string(d.join("summary.json")).unwrap();
    assert!(summary.contains("blown_up"));
    let last_good = std::fs::read_dir(d.join("snapshots"))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with("last_good_")
        })
        .count();
    assert_eq!(last_good, 1, "no snapshot of the last good state");
    let _ = std::fs::remove_dir_all(d);
}

/// Run `cfg` and expect exit status 3 (blow-up); returns the run folder
/// and the standard error.
fn run_expecting_blowup(cfg: &Path, name: &str) -> (PathBuf, String) {
    let d = tmp(name);
    let out = bin()
        .args(["run", "--quiet", cfg.to_str().unwrap(), "-o"])
        .arg(&d)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(3), "stderr: {err}");
    (d, err)
}

#[test]
fn a_wall_too_soft_to_hold_the_sheet_stops_with_an_escape_diagnosis() {
    let cfg = variant(
        "escape",
        "# stiffness = 1.0e5         # wall stiffness",
        "stiffness = 1.0e-2 # wall stiffness",
    );
    let (d, err) = run_expecting_blowup(&cfg, "escape");
    assert!(
        err.contains("outside the confining shell") && err.contains("confinement.stiffness"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(d);
}

fn read_back(dir: &Path, nodes: usize) {
    let out = Command::new("python3")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/read_vtk.py"))
        .arg(dir)
        .arg(nodes.to_string())
        .output()
        .expect("python3 is needed for the independent VTK reader");
    assert!(
        out.status.success(),
        "independent reader failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    eprintln!("{}", String::from_utf8_lossy(&out.stdout));
}

#[test]
fn the_default_run_completes_and_its_files_are_read_back_independently() {
    let d = tmp("default");
    let out = bin().args(["run", "--quiet", "-o"]).arg(&d).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    assert!(summary["status"].as_str().unwrap().starts_with("completed"));
    let phi = summary["volume_fraction"].as_f64().unwrap();
    assert!(phi >= 0.299, "default run ended at Φ = {phi}");
    assert!(summary["relative_balance_error"].as_f64().unwrap().abs() < 0.01);
    let nodes = summary["nodes"].as_u64().unwrap() as usize;
    // Time series: header and numeric rows with the documented columns.
    let ts = std::fs::read_to_string(d.join("timeseries.csv")).unwrap();
    let mut lines = ts.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "step",
        "time",
        "radius_ratio",
        "volume_fraction",
        "stretching",
        "bending",
        "contact",
        "wall",
        "kinetic",
        "work",
        "dissipated",
        "pressure",
        "force",
        "contacts",
    ] {
        assert!(header.contains(&col), "time series lacks {col}");
    }
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 500);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let resolved = std::fs::read_to_string(d.join("config.resolved.toml")).unwrap();
    assert!(resolved.contains(crumple::VERSION) && resolved.contains("time_step") && resolved.contains("[derived]"));
    // The resolved config is itself a valid config.
    let again = crumple::config::Config::from_toml(resolved.split("\n# Derived quantities").next().unwrap());
    assert!(again.is_ok(), "{:?}", again.err());
    read_back(&d, nodes);
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn check_warns_when_the_planned_outputs_exceed_the_free_disk() {
    let cfg = variant("disk", "# snapshot_interval = 5000", "snapshot_interval = 1 #");
    let text = std::fs::read_to_string(&cfg)
        .unwrap()
        .replacen("# max_steps = 1000000", "max_steps = 1000000000", 1);
    std::fs::write(&cfg, text).unwrap();
    let out = bin().arg("check").arg(&cfg).output().unwrap();
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(
        s.contains("planned output size") && s.contains("warning: the planned outputs need"),
        "{s}"
    );
}

#[test]
fn check_reports_the_thermal_rule_and_warns_past_it() {
    // The default heated at 1 κ: `check` prints the thermal rule (an 8σ
    // thermal speed moves a node 0.1 h per step). A step at 0.9 of the rule
    // has no warning; at 1.5 of it the report warns, naming the key.
    let heated = DEFAULT.replacen("# [thermostat]", "[thermostat]\ntemperature = \"1 kappa\"\n# ", 1);
    let check = |p: &Path| {
        let out = bin().arg("check").arg(p).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).to_string()
    };
    let s = check(&write_config("thermal", &heated));
    // Its value from the report's own numbers: 0.1 h / (8 √(k_BT/m)), k_BT = κ.
    let num = |key: &str| -> f64 {
        let l = s.lines().find(|l| l.starts_with(key)).unwrap();
        l[key.len()..].split_whitespace().next().unwrap().parse().unwrap()
    };
    assert!(
        s.contains("thermal rule (8σ speed: 0.1 h/step)"),
        "no thermal rule line:\n{s}"
    );
    let rule = num("thermal rule (8σ speed: 0.1 h/step)");
    let (m, kappa) = (num("node mass"), num("bending modulus κ = √3K/2"));
    let h = 1.0e-4;
    let expect = 0.1 * h / (8.0 * (kappa / m).sqrt());
    assert!((rule / expect - 1.0).abs() < 1e-5, "rule {rule:e} vs {expect:e}");
    for (factor, warned) in [(0.9, false), (1.5, true)] {
        let text = heated.replacen("# time_step = 2.0e-8", &format!("time_step = {:e}", factor * rule), 1);
        let s = check(&write_config(&format!("thermal{factor}"), &text));
        let w = s
            .lines()
            .any(|l| l.starts_with("warning: integrator.time_step") && l.contains("thermal rule"));
        assert_eq!(w, warned, "Δt = {factor} × rule:\n{s}");
    }
    // A cold run has no thermal rule.
    let cold = check(&write_config("thermal_cold", DEFAULT));
    assert!(!cold.contains("thermal rule"), "{cold}");
}

#[test]
fn an_unknown_bench_case_exits_2_naming_it_and_the_allowed_ones() {
    let r = bin().args(["bench", "--cases", "bonded,fem"]).output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains("\"fem\"") && err.contains("continuum") && err.contains("bonded"),
        "{err}"
    );
    assert!(r.stdout.is_empty());
}
