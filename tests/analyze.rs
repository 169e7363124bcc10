//! `crumple analyze` and `crumple sweep` end to end, on tiny runs: every
//! figure is a valid PNG of the stated size, the CSV behind it parses and
//! holds the plotted numbers, bad input exits with status 2 and writes
//! nothing.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

mod common;
use common::bin;

/// A ~260-node sheet crumpled fast to Φ = 0.2 (about a second).
const TINY: &str = r#"
[material]
youngs_modulus = 1.0e9
thickness = 1.0e-4
density = 1000.0
[sheet]
shape = "square"
side = 2.0e-3
lattice_constant = 1.3333e-4
seed = 1
[contacts]
kind = "triangles"
[confinement]
kind = "sphere"
shrink_speed = 4.0
stop_volume_fraction = 0.2
[integrator]
damping = 1e5
[output]
snapshot_interval = 500
"#;

fn tmp(name: &str) -> PathBuf {
    common::tmp("analyze", name)
}

fn config_file() -> PathBuf {
    let p = std::env::temp_dir().join(format!("crumple-analyze-{}-tiny.toml", std::process::id()));
    std::fs::write(&p, TINY).unwrap();
    p
}

/// The tiny run, made once for all tests of this file.
fn tiny_run() -> &'static Path {
    static RUN: OnceLock<PathBuf> = OnceLock::new();
    RUN.get_or_init(|| {
        let d = tmp("run");
        let out = bin()
            .args(["--threads", "1", "run", "--quiet", "-o"])
            .arg(&d)
            .arg(config_file())
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        d
    })
}

fn run_ok(args: &[&str], paths: &[&Path]) -> Output {
    let mut c = bin();
    c.args(args);
    for p in paths {
        c.arg(p);
    }
    let out = c.output().unwrap();
    assert!(
        out.status.success(),
        "{args:?} failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Width and height from the IHDR chunk.
fn png_size(p: &Path) -> (u32, u32) {
    let b = std::fs::read(p).unwrap();
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{}", p.display());
    assert_eq!(&b[12..16], b"IHDR");
    (
        u32::from_be_bytes(b[16..20].try_into().unwrap()),
        u32::from_be_bytes(b[20..24].try_into().unwrap()),
    )
}

fn python_checks(p: &Path, w: u32, h: u32) {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/check_png.py");
    match Command::new("python3")
        .arg(script)
        .arg(p)
        .arg(w.to_string())
        .arg(h.to_string())
        .output()
    {
        Ok(o) => assert!(
            o.status.success(),
            "{}: {}",
            p.display(),
            String::from_utf8_lossy(&o.stdout)
        ),
        Err(_) => eprintln!("SKIPPED: python3 not found; {} not checked independently", p.display()),
    }
}

/// Splits a CSV line, honouring double-quoted fields.
fn split_csv(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// Parses a CSV file with a header into (columns, rows of strings).
fn csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let mut lines = text.lines();
    let head: Vec<String> = split_csv(lines.next().unwrap());
    let rows: Vec<Vec<String>> = lines.map(split_csv).collect();
    for r in &rows {
        assert_eq!(r.len(), head.len(), "{}: ragged row {r:?}", p.display());
    }
    (head, rows)
}

fn col(head: &[String], rows: &[Vec<String>], name: &str) -> Vec<f64> {
    let i = head
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    rows.iter().map(|r| r[i].parse::<f64>().unwrap()).collect()
}

/// Rows of one series of a chart CSV (`series,x,y,x_end`).
fn series(p: &Path, name: &str) -> Vec<(f64, f64)> {
    let (_, rows) = csv(p);
    rows.iter()
        .filter(|r| r[0] == name)
        .map(|r| (r[1].parse().unwrap(), r[2].parse().unwrap()))
        .collect()
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

#[test]
fn analyze_writes_every_figure_with_the_numbers_behind_it() {
    let run = tiny_run();
    let out = tmp("out-main");
    let t0 = std::time::Instant::now();
    let o = run_ok(&["analyze", "--size", "640x480", "--out"], &[&out, run]);
    eprintln!("analyze took {:.2} s", t0.elapsed().as_secs_f64());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("focusing slope") && text.contains("lognormal"), "{text}");
    let expected = [
        "analysis.json",
        "curvature_map.png",
        "energy_map.png",
        "curvature_sign.png",
        "facets.png",
        "facets.csv",
        "facet_sizes.png",
        "facet_sizes.csv",
        "focusing.png",
        "focusing.csv",
        "shape.png",
        "nodes.csv",
        "energies_vs_phi.png",
        "energies_vs_phi.csv",
        "energy_vs_radius.png",
        "energy_vs_radius.csv",
        "pressure_vs_volume.png",
        "pressure_vs_volume.csv",
        "bs_ratio.png",
        "bs_ratio.csv",
        "gyration.png",
        "gyration.csv",
        "snapshots.csv",
        "facet_size_vs_radius.png",
        "facet_size_vs_radius.csv",
    ];
    for f in expected {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // Every PNG: valid and of the stated size.
    let mut pngs = 0;
    for e in std::fs::read_dir(&out).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) == Some("png") {
            assert_eq!(png_size(&p), (640, 480), "{}", p.display());
            python_checks(&p, 640, 480);
            pngs += 1;
            // a chart's CSV sits beside it (maps and the picture: nodes.csv)
            let stem = p.file_stem().unwrap().to_str().unwrap();
            let maps = ["curvature_map", "energy_map", "curvature_sign", "facets", "shape"];
            assert!(
                maps.contains(&stem) || p.with_extension("csv").is_file(),
                "{stem}.csv missing"
            );
        }
    }
    assert_eq!(pngs, 13);
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
    let sn = &j["snapshot"];
    for v in [
        &sn["energies"]["bs_ratio"],
        &sn["radius_of_gyration"],
        &sn["focusing"]["fit"]["slope"],
        &sn["characteristic_facet_size"]["rows"],
    ] {
        assert!(v.as_f64().is_some_and(f64::is_finite), "{v} in {sn}");
    }
    // energy_vs_radius.csv holds exactly (R/R0, S + B) of the time series.
    let (th, trows) = csv(&run.join("timeseries.csv"));
    let (rr, s, b) = (
        col(&th, &trows, "radius_ratio"),
        col(&th, &trows, "stretching"),
        col(&th, &trows, "bending"),
    );
    let e = series(&out.join("energy_vs_radius.csv"), "E");
    assert_eq!(e.len(), rr.len());
    for (k, (x, y)) in e.iter().enumerate() {
        assert!(same(*x, rr[k]) && same(*y, s[k] + b[k]), "row {k}");
    }
    // The exponent in analysis.json is the fit of those numbers over its range.
    let ee = &j["timeseries"]["energy_exponent"];
    let (lo, hi) = (
        ee["range_radius_ratio"][0].as_f64().unwrap(),
        ee["range_radius_ratio"][1].as_f64().unwrap(),
    );
    let ev: Vec<f64> = s.iter().zip(&b).map(|(s, b)| s + b).collect();
    match crumple::analysis::fit::power_law_fit(&rr, &ev, Some((lo, hi))) {
        Ok(f) => assert_eq!(ee["fit"]["slope"].as_f64().unwrap(), f.slope),
        Err(_) => assert!(ee["fit"]["error"].is_string()),
    }
    // nodes.csv: H is the cotangent-formula curvature of the last snapshot.
    let pvd = crumple::output::vtu_read::read_pvd(&run.join("sheet.pvd")).unwrap();
    let last = run.join(&pvd.last().unwrap().1);
    let vtu = crumple::output::vtu_read::read_vtu(&last).unwrap();
    let h = crumple::analysis::curvature::mean_curvature(&vtu.points, &vtu.triangles);
    let (nh, nrows) = csv(&out.join("nodes.csv"));
    let hc = col(&nh, &nrows, "mean_curvature");
    assert_eq!(hc.len(), h.len());
    assert!(hc.iter().zip(&h).all(|(a, b)| same(*a, *b)));
    // … and the snapshot carries the same field.
    let hs = vtu.scalar("mean_curvature").unwrap();
    assert!(hs.iter().zip(&h).all(|(a, b)| same(*a, *b)));
    // focusing.csv: φ_A(ε) recomputed from nodes.csv's densities and areas.
    let (dens, area) = (col(&nh, &nrows, "energy_density"), col(&nh, &nrows, "area"));
    let phi = series(&out.join("focusing.csv"), "phi_A");
    assert!(phi.len() > 10);
    let eps: Vec<f64> = phi.iter().map(|p| p.0).collect();
    let want = crumple::analysis::focusing::focusing_curve(&dens, &area, &eps);
    for (p, w) in phi.iter().zip(&want) {
        assert!(same(p.1, *w), "phi_A({}) = {} vs {w}", p.0, p.1);
    }
    // facets.csv → the fits in analysis.json; the histogram integrates to 1.
    let (fh, frows) = csv(&out.join("facets.csv"));
    let sizes: Vec<f64> = col(&fh, &frows, "relative_size")
        .into_iter()
        .zip(col(&fh, &frows, "kept"))
        .filter(|(_, k)| *k == 1.0)
        .map(|(x, _)| x)
        .collect();
    assert_eq!(sn["facets"]["kept"].as_u64().unwrap() as usize, sizes.len());
    if sizes.len() >= 2 {
        let ln = crumple::analysis::fit::fit_lognormal(&sizes).unwrap();
        assert_eq!(sn["facets"]["lognormal"]["mu"].as_f64().unwrap(), ln.mu);
        assert_eq!(sn["facets"]["lognormal"]["sigma"].as_f64().unwrap(), ln.sigma);
    }
    let (_, hrows) = csv(&out.join("facet_sizes.csv"));
    let integral: f64 = hrows
        .iter()
        .filter(|r| r[0] == "facets")
        .map(|r| r[2].parse::<f64>().unwrap() * (r[3].parse::<f64>().unwrap() - r[1].parse::<f64>().unwrap()))
        .sum();
    assert!((integral - 1.0).abs() < 1e-12, "histogram integrates to {integral}");
    // Running it again replaces the earlier analysis.
    run_ok(&["analyze", "--size", "640x480", "--no-series", "--out"], &[&out, run]);
    assert!(!out.join("snapshots.csv").exists());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_snapshot_path_or_a_step_selects_the_snapshot() {
    let run = tiny_run();
    let pvd = crumple::output::vtu_read::read_pvd(&run.join("sheet.pvd")).unwrap();
    assert!(pvd.len() >= 3);
    let (_, mid) = &pvd[pvd.len() / 2];
    let step = crumple::analyze::input::snapshot_step(mid).unwrap();
    let a = tmp("out-vtu");
    let b = tmp("out-step");
    run_ok(
        &[
            "analyze",
            "--size",
            "400x300",
            "--no-series",
            "--field",
            "facets",
            "--out",
        ],
        &[&a, &run.join(mid)],
    );
    run_ok(
        &[
            "analyze",
            "--size",
            "400x300",
            "--no-series",
            "--field",
            "energy_density",
            "--step",
            &step.to_string(),
            "--out",
        ],
        &[&b, run],
    );
    for d in [&a, &b] {
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("analysis.json")).unwrap()).unwrap();
        assert_eq!(j["snapshot"]["step"].as_u64(), Some(step));
        assert_eq!(png_size(&d.join("shape.png")), (400, 300));
    }
    assert_eq!(
        std::fs::read(a.join("nodes.csv")).unwrap(),
        std::fs::read(b.join("nodes.csv")).unwrap()
    );
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

fn expect_input_error(args: &[&str], paths: &[&Path], want: &str) {
    let mut c = bin();
    c.args(args);
    for p in paths {
        c.arg(p);
    }
    let out = c.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(want), "{args:?}: {err:?} lacks {want:?}");
}

#[test]
fn bad_analyze_input_exits_2_and_writes_nothing() {
    let run = tiny_run();
    let out = tmp("out-bad");
    let none = tmp("does-not-exist");
    expect_input_error(&["analyze"], &[&none], "does not exist");
    let empty = tmp("empty");
    std::fs::create_dir_all(&empty).unwrap();
    expect_input_error(&["analyze"], &[&empty], "neither a run folder");
    // A snapshot away from its run folder has no config.
    let lone = empty.join("lonely.vtu");
    let pvd = crumple::output::vtu_read::read_pvd(&run.join("sheet.pvd")).unwrap();
    std::fs::copy(run.join(&pvd[0].1), &lone).unwrap();
    expect_input_error(&["analyze"], &[&lone], "config.resolved.toml");
    let o = out.to_str().unwrap();
    for (args, want) in [
        (vec!["analyze", "--field", "colour", "--out", o], "--field colour"),
        (vec!["analyze", "--step", "7", "--out", o], "--step 7"),
        (
            vec!["analyze", "--range-lo", "0.5", "--range-hi", "0.3", "--out", o],
            "--range-lo",
        ),
        (vec!["analyze", "--size", "big", "--out", o], "--size"),
        (vec!["analyze", "--size", "20x20", "--out", o], "--size"),
        (vec!["analyze", "--threshold=-1", "--out", o], "--threshold"),
        (vec!["analyze", "--snapshot", "nope.vtu", "--out", o], "nope.vtu"),
    ] {
        expect_input_error(&args, &[run], want);
    }
    // A snapshot of another run (another mesh) is refused.
    let other = tmp("other-run");
    let cfg = std::env::temp_dir().join(format!("crumple-analyze-{}-other.toml", std::process::id()));
    std::fs::write(&cfg, TINY.replace("side = 2.0e-3", "side = 1.6e-3")).unwrap();
    let r = bin()
        .args(["run", "--quiet", "-o"])
        .arg(&other)
        .arg(&cfg)
        .output()
        .unwrap();
    assert!(r.status.success());
    let foreign = crumple::output::vtu_read::read_pvd(&other.join("sheet.pvd")).unwrap();
    expect_input_error(
        &["analyze", "--out", o, "--snapshot"],
        &[&other.join(&foreign[0].1), run],
        "another run",
    );
    // A folder of other files is never replaced.
    std::fs::write(empty.join("mine.txt"), "keep").unwrap();
    expect_input_error(&["analyze", "--out"], &[&empty, run], "refusing to replace");
    assert!(empty.join("mine.txt").is_file());
    // Nothing was written: no output folder, no leftover staging folder.
    assert!(!out.exists());
    let parent = out.parent().unwrap();
    let stray: Vec<String> = std::fs::read_dir(parent)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with(".crumple-analyze-") && n.contains("out-bad"))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
    for d in [&empty, &other] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn a_two_by_one_sweep_runs_in_parallel_and_is_gathered() {
    let cfg = config_file();
    let d = tmp("sweep");
    run_ok(
        &[
            "--threads",
            "2",
            "sweep",
            "--quiet",
            "--param",
            "sheet.side=2e-3,2.6e-3",
            "--param",
            "sheet.seed=1",
            "--jobs",
            "2",
            "--out",
        ],
        &[&d, &cfg],
    );
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("sweep.json")).unwrap()).unwrap();
    let members = m["members"].as_array().unwrap();
    assert_eq!(members.len(), 2);
    assert_eq!(m["jobs"], 2);
    for mem in members {
        assert!(mem["status"].as_str().unwrap().starts_with("completed"), "{mem}");
        let name = mem["name"].as_str().unwrap();
        assert!(d.join(name).join("summary.json").is_file());
        assert!(d.join("configs").join(format!("{name}.toml")).is_file());
    }
    // The member run equals a plain run of its config (threads do not matter).
    let name0 = members[0]["name"].as_str().unwrap();
    let plain = tmp("sweep-plain");
    run_ok(
        &["--threads", "1", "run", "--quiet", "-o"],
        &[&plain, &d.join("configs").join(format!("{name0}.toml"))],
    );
    common::assert_same_outputs(&plain, &d.join(name0));
    let _ = std::fs::remove_dir_all(&plain);
    // Gathered: a table row per member, D from the table's numbers.
    let o = run_ok(&["analyze", "--size", "400x300"], &[&d]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("fractal dimension D"));
    let a = d.join("analysis");
    let (h, rows) = csv(&a.join("sweep_table.csv"));
    assert_eq!(rows.len(), 2);
    assert_eq!(&h[..4], &["name", "sheet.side", "sheet.seed", "status"]);
    let (l, r) = (col(&h, &rows, "L"), col(&h, &rows, "R_at_force"));
    assert_eq!(l, vec![2e-3, 2.6e-3]);
    let (dv, _) = crumple::analysis::fit::fractal_dimension(&l, &r).unwrap();
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("analysis.json")).unwrap()).unwrap();
    assert_eq!(j["fractal_dimension"][0]["D"].as_f64().unwrap(), dv);
    let pts = series(&a.join("fractal_dimension.csv"), "runs all");
    assert_eq!(pts, vec![(l[0], r[0]), (l[1], r[1])]);
    assert_eq!(png_size(&a.join("fractal_dimension.png")), (400, 300));
    python_checks(&a.join("fractal_dimension.png"), 400, 300);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_sweep_input_exits_2_and_writes_nothing() {
    let cfg = config_file();
    let d = tmp("sweep-bad");
    for (param, want) in [
        ("sheet.side", "no '='"),
        ("side=1e-3", "dotted config key"),
        ("sheet.side=", "empty value"),
        ("sheet.sid=1e-3", "sid"),
        ("sheet.lattice_constant=1.3333e-4,2", "sheet.lattice_constant"),
    ] {
        expect_input_error(&["sweep", "--param", param, "--out"], &[&d, &cfg], want);
        assert!(!d.exists(), "{param}: {} was created", d.display());
    }
    // A non-empty output folder is refused without --overwrite.
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("x"), "").unwrap();
    expect_input_error(&["sweep", "--param", "sheet.seed=1", "--out"], &[&d, &cfg], "not empty");
    let _ = std::fs::remove_dir_all(&d);
}

/// Stretching and bending of the time-series row at `step`.
fn timeseries_at(run: &Path, step: u64) -> (f64, f64) {
    let (h, rows) = csv(&run.join("timeseries.csv"));
    let steps = col(&h, &rows, "step");
    let k = steps
        .iter()
        .position(|&s| s == step as f64)
        .unwrap_or_else(|| panic!("no time-series row at step {step}"));
    (col(&h, &rows, "stretching")[k], col(&h, &rows, "bending")[k])
}

/// `crumple analyze` of every snapshot of `run` (by `--step`): Σ eᵢAᵢ of
/// the recomputed stretching and bending densities equals the time
/// series' energies at that step. Returns the largest relative difference.
fn analyzed_energies_match_the_time_series(run: &Path, tag: &str) -> f64 {
    let pvd = crumple::output::vtu_read::read_pvd(&run.join("sheet.pvd")).unwrap();
    assert!(pvd.len() >= 2);
    let mut worst = 0.0f64;
    for (_, f) in pvd.iter().skip(1) {
        let step = crumple::analyze::input::snapshot_step(f).unwrap();
        let out = tmp(&format!("{tag}-{step}"));
        run_ok(
            &[
                "analyze",
                "--size",
                "200x200",
                "--no-series",
                "--step",
                &step.to_string(),
                "--out",
            ],
            &[&out, run],
        );
        let (h, rows) = csv(&out.join("nodes.csv"));
        let area = col(&h, &rows, "area");
        let sum = |name: &str| col(&h, &rows, name).iter().zip(&area).map(|(e, a)| e * a).sum::<f64>();
        let (s, b) = (sum("stretching_energy_density"), sum("bending_energy_density"));
        let (ts, tb) = timeseries_at(run, step);
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
        let e = &j["snapshot"]["energies"];
        let (js, jb) = (e["stretching"].as_f64().unwrap(), e["bending"].as_f64().unwrap());
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        let w = rel(s, ts).max(rel(b, tb)).max(rel(js, ts)).max(rel(jb, tb));
        eprintln!("{tag} step {step}: S {s:.10e} vs {ts:.10e}, B {b:.10e} vs {tb:.10e} J (rel {w:.1e})");
        assert!(
            ts > 0.0 && tb > 0.0,
            "no elastic energy in the time series at step {step}"
        );
        worst = worst.max(w);
        let _ = std::fs::remove_dir_all(&out);
    }
    worst
}

/// Beam-model snapshots carry the orientations (and, plastic, the per-beam
/// plastic rest state), so `crumple analyze` recomputes the beam energies:
/// they sum to the run's own stretching and bending at the snapshot's step;
/// and the Seung run's are unchanged (also equal to its time series).
#[test]
fn analyze_recomputes_beam_and_seung_energies_that_sum_to_the_time_series() {
    let d = tmp("beam-run");
    let cfg = std::env::temp_dir().join(format!("crumple-analyze-{}-beam.toml", std::process::id()));
    std::fs::write(&cfg, format!("{TINY}[model]\nkind = \"beam\"\nyield_stress = 2e6\n")).unwrap();
    run_ok(&["--threads", "1", "run", "--quiet", "-o"], &[&d, &cfg]);
    let pvd = crumple::output::vtu_read::read_pvd(&d.join("sheet.pvd")).unwrap();
    let v = crumple::output::vtu_read::read_vtu(&d.join(&pvd.last().unwrap().1)).unwrap();
    let q = v
        .components("orientation", 4)
        .expect("beam snapshot without orientations");
    assert_eq!(q.len(), 4 * v.points.len());
    assert!(q.chunks_exact(4).any(|c| c[0] != 1.0), "orientations never moved");
    let (comps, p) = v
        .field("beam_plastic_state")
        .expect("plastic beam snapshot without its plastic state");
    assert!(
        comps == 6 && p.iter().any(|x| *x != 0.0),
        "no plastic deformation in the test run"
    );
    let beam = analyzed_energies_match_the_time_series(&d, "beam");
    let seung = analyzed_energies_match_the_time_series(tiny_run(), "seung");
    eprintln!("largest relative difference: beam {beam:.1e}, Seung {seung:.1e}");
    assert!(beam < 1e-9 && seung < 1e-9, "beam {beam}, Seung {seung}");
    // A Seung snapshot stores no orientations.
    let pvd = crumple::output::vtu_read::read_pvd(&tiny_run().join("sheet.pvd")).unwrap();
    let v = crumple::output::vtu_read::read_vtu(&tiny_run().join(&pvd.last().unwrap().1)).unwrap();
    assert!(v.components("orientation", 4).is_none() && v.field_data.is_empty());
    let _ = std::fs::remove_dir_all(&d);
}
