//! Imported triangle meshes as the sheet of `crumple run` (`sheet.mesh`):
//! an end-to-end crumple of a curved cap, the rest shape honoured (no
//! elastic force at rest), refused meshes and keys (exit 2, nothing
//! written), and exact resume; a changed mesh is refused on resume and as
//! `sheet.initial_state`.

use std::path::{Path, PathBuf};

mod common;
use common::bin;

use crumple::config::Config;
use crumple::lattice::{Shape, generate};
use crumple::mesh::Mesh;
use crumple::mesh::import::write_obj;
use glam::DVec3;

const H: f64 = 1e-4;
/// Lattice constant of the generated meshes (1.5 h: every edge ≥ h).
const A: f64 = 1.5e-4;

fn tmp(name: &str) -> PathBuf {
    common::tmp("mesh", name)
}

/// A disk lattice of diameter 20 a (367 nodes) laid isometrically along
/// the meridians onto a sphere of radius `r` (a spherical cap opening to
/// +z; flat for `r` = ∞), or, with `crease`, folded by that angle along x = 0.
fn disk(r: f64, crease: f64) -> Mesh {
    let m = generate(Shape::Disk { diameter: 20.0 * A }, A, 0.0);
    let positions = m
        .reference
        .iter()
        .map(|p| {
            let q = if crease != 0.0 {
                if p.x > 0.0 {
                    DVec3::new(p.x * crease.cos(), p.y, p.x * crease.sin())
                } else {
                    *p
                }
            } else if r.is_finite() {
                let s = p.length();
                let th = s / r;
                let k = if s > 0.0 { r * th.sin() / s } else { 1.0 };
                DVec3::new(p.x * k, p.y * k, r * (1.0 - th.cos()))
            } else {
                *p
            };
            q.to_array()
        })
        .collect();
    Mesh {
        positions,
        triangles: m.triangles,
    }
}

/// The config text of a small crumple of the mesh `mesh` (as written in
/// the `[sheet]` table) with `extra` lines appended to `[sheet]`.
fn config_text(mesh: &str, extra: &str) -> String {
    format!(
        "[material]\nyoungs_modulus = 1.0e9\nthickness = {H:e}\ndensity = 1000.0\n\
         [sheet]\nmesh = \"{mesh}\"\nseed = 3\n{extra}\n\
         [confinement]\nkind = \"sphere\"\nshrink_speed = 5.0\nstop_volume_fraction = 0.2\n\
         [output]\nsnapshot_interval = 1000\ncheckpoint_interval = 700\n"
    )
}

/// A folder with `meshes/cap.obj` and a config `run.toml` referring to it
/// relative to the config's folder.
fn setup(name: &str, extra: &str) -> (PathBuf, PathBuf) {
    let d = tmp(name);
    std::fs::create_dir_all(d.join("meshes")).unwrap();
    std::fs::write(d.join("meshes/cap.obj"), write_obj(&disk(3e-3, 0.0))).unwrap();
    let cfg = d.join("run.toml");
    std::fs::write(&cfg, config_text("meshes/cap.obj", extra)).unwrap();
    (d, cfg)
}

fn run(args: &[&str], cwd: &Path) -> std::process::Output {
    bin().args(args).current_dir(cwd).output().unwrap()
}

/// A run's summary: completed at Φ = 0.2 (within 0.01) with a balance
/// error below 10⁻².
fn assert_completed_to_phi_0_2(summary: &serde_json::Value) {
    assert!(
        summary["status"].as_str().unwrap().starts_with("completed"),
        "{summary}"
    );
    assert!(
        (0.2..0.21).contains(&summary["volume_fraction"].as_f64().unwrap()),
        "{summary}"
    );
    assert!(
        summary["relative_balance_error"].as_f64().unwrap().abs() < 1e-2,
        "{summary}"
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn a_curved_mesh_sheet_crumples_end_to_end_from_a_self_contained_run_folder() {
    let (d, cfg) = setup("e2e", "");
    // Run from another working directory: the mesh path is the config's.
    let elsewhere = std::env::temp_dir();
    let mut outs = Vec::new();
    for threads in ["1", "2"] {
        let out = d.join(format!("out{threads}"));
        let r = run(
            &["--threads", threads, "run", "--quiet", s(&cfg), "-o", s(&out)],
            &elsewhere,
        );
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        outs.push(out);
    }
    assert!(common::assert_same_outputs(&outs[0], &outs[1]) >= 3);
    let out = &outs[0];
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let mesh = disk(3e-3, 0.0);
    assert_eq!(summary["nodes"], mesh.positions.len());
    assert!(
        summary["status"].as_str().unwrap().starts_with("completed"),
        "{summary}"
    );
    let phi = summary["volume_fraction"].as_f64().unwrap();
    assert!((0.2..0.21).contains(&phi), "{phi}");
    assert!(
        summary["relative_balance_error"].as_f64().unwrap().abs() < 1e-2,
        "{summary}"
    );
    // The run folder holds the mesh as read and refers to that copy.
    assert_eq!(
        std::fs::read(out.join("sheet_mesh.obj")).unwrap(),
        std::fs::read(d.join("meshes/cap.obj")).unwrap()
    );
    let resolved = std::fs::read_to_string(out.join("config.resolved.toml")).unwrap();
    assert!(resolved.contains("mesh = \"sheet_mesh.obj\""), "{resolved}");
    let config_part = resolved.split("# Derived").next().unwrap();
    assert!(!config_part.contains("lattice_constant ="), "{resolved}");
    assert!(resolved.contains("file = \"meshes/cap.obj\""), "{resolved}");
    // The snapshots' reference is the imported rest shape.
    let vtu = crumple::output::vtu_read::read_vtu(&out.join("snapshots/snap_000000000.vtu")).unwrap();
    let reference = vtu.vector("reference").unwrap();
    assert_eq!(reference.len(), mesh.positions.len());
    for (p, q) in reference.iter().zip(&mesh.positions) {
        assert!(
            (DVec3::from_array(*p) - DVec3::from_array(*q)).length() < 1e-15,
            "{p:?} {q:?}"
        );
    }
    assert_eq!(vtu.triangles.len(), mesh.triangles.len());
    // Without the original mesh, the folder is still analysed; the measure
    // along lattice rows is skipped with its reason.
    std::fs::remove_file(d.join("meshes/cap.obj")).unwrap();
    let r = run(&["analyze", s(out)], &elsewhere);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(stdout.contains("not measured on a mesh sheet"), "{stdout}");
    let a: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis/analysis.json")).unwrap()).unwrap();
    assert_eq!(a["sheet"]["mesh"], "sheet_mesh.obj");
    assert!(a["sheet"]["skipped"].as_str().unwrap().contains("lattice rows"));
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn a_beam_sheet_from_a_curved_mesh_runs_and_resumes_bit_identically() {
    let (d, cfg) = setup("beam", "");
    let text = std::fs::read_to_string(&cfg).unwrap().replace(
        "[confinement]",
        "[model]\nkind = \"beam\"\n[run]\nmax_steps = 3000\n[confinement]",
    );
    std::fs::write(&cfg, text).unwrap();
    let out = d.join("out");
    let r = run(&["run", "--quiet", s(&cfg), "-o", s(&out)], &d);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["steps"], 3000);
    assert!(summary["energies"]["bending"].as_f64().unwrap() > 0.0);
    // Stopped on 2 threads and resumed on 1: the same bits.
    let part = d.join("part");
    let r = run(
        &[
            "--threads",
            "2",
            "run",
            "--quiet",
            "--stop-at-step",
            "1400",
            s(&cfg),
            "-o",
            s(&part),
        ],
        &d,
    );
    assert_eq!(r.status.code(), Some(130), "{}", String::from_utf8_lossy(&r.stderr));
    let r = run(&["--threads", "1", "resume", "--quiet", s(&part)], &d);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(common::assert_same_outputs(&out, &part) >= 3);
    let _ = std::fs::remove_dir_all(d);
}

/// The largest elastic force of the sheet of `text` (base folder `dir`) at
/// its rest shape, and after moving one interior node by 10⁻³ a along z.
fn rest_and_probe_forces(text: &str, dir: &Path) -> (f64, f64, f64) {
    let mut cfg = Config::from_toml(text).unwrap();
    cfg.base_dir = Some(dir.to_path_buf());
    let d = cfg.derive().unwrap();
    let mut sim = crumple::setup::build(&cfg, &d);
    assert_eq!(sim.x, sim.x0, "no perturbation asked");
    sim.compute_forces();
    let fmax = |f: &[DVec3]| f.iter().map(|v| v.length()).fold(0.0, f64::max);
    let rest = fmax(&sim.f);
    let e_rest = sim.energies.stretching + sim.energies.bending;
    let centre = (0..sim.nodes())
        .min_by(|&i, &j| sim.x0[i].truncate().length().total_cmp(&sim.x0[j].truncate().length()))
        .unwrap();
    sim.x[centre].z += 1e-3 * A;
    sim.compute_forces();
    (rest, fmax(&sim.f), e_rest)
}

#[test]
fn a_curved_or_creased_mesh_sheet_is_stress_free_at_rest() {
    let d = tmp("rest");
    std::fs::create_dir_all(&d).unwrap();
    for (name, mesh) in [("cap", disk(2e-3, 0.0)), ("crease", disk(f64::INFINITY, 0.5))] {
        let file = format!("{name}.obj");
        std::fs::write(d.join(&file), write_obj(&mesh)).unwrap();
        for (model, elasticity) in [("seung", "lattice"), ("seung", "continuum"), ("beam", "lattice")] {
            let text = format!(
                "[material]\nyoungs_modulus = 1.0e9\nthickness = {H:e}\ndensity = 1000.0\n\
                 [sheet]\nmesh = \"{file}\"\nperturbation = 0.0\nelasticity = \"{elasticity}\"\n\
                 [model]\nkind = \"{model}\"\n\
                 [contacts]\nkind = \"none\"\n[confinement]\nkind = \"none\"\n[run]\nmax_steps = 1\n"
            );
            let (rest, probe, e_rest) = rest_and_probe_forces(&text, &d);
            // 10⁻³ a of displacement gives forces of order 10⁻³ k a; at rest
            // only rounding remains.
            assert!(
                probe > 1e-4 * 8.66e4 * A,
                "{name} {model} {elasticity}: probe {probe:e}"
            );
            assert!(
                rest < 1e-9 * probe,
                "{name} {model} {elasticity}: rest {rest:e} vs probe {probe:e}"
            );
            assert!(
                e_rest.abs() < 1e-20,
                "{name} {model} {elasticity}: rest energy {e_rest:e}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn bad_meshes_and_conflicting_keys_exit_2_naming_what_is_wrong_and_write_nothing() {
    let d = tmp("bad");
    std::fs::create_dir_all(&d).unwrap();
    let good = write_obj(&disk(3e-3, 0.0));
    // A fourth triangle on the edge of two others: non-manifold.
    let nonmanifold = "v 0 0 0\nv 1e-3 0 0\nv 0 1e-3 0\nv 0 -1e-3 0\nv 0 0 1e-3\nf 1 2 3\nf 2 1 4\nf 1 2 5\n";
    let flipped = "v 0 0 0\nv 1e-3 0 0\nv 0 1e-3 0\nv 1e-3 1e-3 0\nf 1 2 3\nf 2 3 4\n";
    let duplicate = "v 0 0 0\nv 1e-3 0 0\nv 0 1e-3 0\nv 1e-3 1e-3 0\nf 1 2 3\nf 2 4 3\nf 3 2 1\n";
    let fine = write_obj(&Mesh {
        positions: generate(Shape::Disk { diameter: 20.0 * A }, 0.8 * H, 0.0)
            .reference
            .iter()
            .map(|p| p.to_array())
            .collect(),
        triangles: generate(Shape::Disk { diameter: 20.0 * A }, 0.8 * H, 0.0).triangles,
    });
    for (f, text) in [
        ("good.obj", good.as_str()),
        ("nonmanifold.obj", nonmanifold),
        ("flipped.obj", flipped),
        ("duplicate.obj", duplicate),
        ("fine.obj", fine.as_str()),
        ("sheet.ply", good.as_str()),
    ] {
        std::fs::write(d.join(f), text).unwrap();
    }
    let cases: &[(&str, &str, &[&str])] = &[
        ("missing.obj", "", &["sheet.mesh", "missing.obj", "cannot read"]),
        (
            "nonmanifold.obj",
            "",
            &["sheet.mesh", "edge (0, 1) is non-manifold", "3 triangles"],
        ),
        (
            "flipped.obj",
            "",
            &["sheet.mesh", "inconsistent orientation", "edge 1 → 2", "triangles 0"],
        ),
        ("duplicate.obj", "", &["sheet.mesh", "duplicates", "triangles 0"]),
        ("sheet.ply", "", &["sheet.mesh", ".obj, .stl, .vtk or .vtu"]),
        ("fine.obj", "", &["sheet.mesh", "shortest edge", "below the thickness"]),
        (
            "good.obj",
            "shape = \"square\"",
            &["sheet.shape", "sheet.mesh", "only sheet.perturbation"],
        ),
        (
            "good.obj",
            "lattice_constant = 1e-4",
            &["sheet.lattice_constant", "sheet.mesh"],
        ),
        ("good.obj", "fold = { at = 0.5 }", &["sheet.fold", "sheet.mesh"]),
        ("good.obj", "orientation = 10.0", &["sheet.orientation", "sheet.mesh"]),
        (
            "good.obj",
            "elasticity = \"fem\"",
            &["sheet.elasticity", "fem", "\"continuum\""],
        ),
        (
            "good.obj",
            "elasticity = \"continuum\"\n[model]\nkind = \"beam\"",
            &["sheet.elasticity", "beam model", "seung"],
        ),
    ];
    for (mesh, extra, want) in cases {
        let cfg = d.join("c.toml");
        std::fs::write(&cfg, config_text(mesh, extra)).unwrap();
        let out = d.join("out");
        for cmd in ["check", "run"] {
            let args: Vec<&str> = if cmd == "run" {
                vec!["run", "--quiet", s(&cfg), "-o", s(&out)]
            } else {
                vec!["check", s(&cfg)]
            };
            let r = run(&args, &d);
            let err = String::from_utf8_lossy(&r.stderr);
            assert_eq!(r.status.code(), Some(2), "{mesh} {extra} {cmd}: {err}");
            for w in *want {
                assert!(err.contains(w), "{mesh} {extra} {cmd}: `{w}` not in {err}");
            }
            assert!(!out.exists(), "{mesh} {extra}: {} was created", out.display());
        }
    }
    // The good mesh itself passes, and without contacts the fine one too.
    let cfg = d.join("c.toml");
    std::fs::write(&cfg, config_text("good.obj", "")).unwrap();
    assert!(run(&["check", s(&cfg)], &d).status.success());
    std::fs::write(
        &cfg,
        config_text("fine.obj", "").replace("[confinement]", "[contacts]\nkind = \"none\"\n[confinement]"),
    )
    .unwrap();
    let r = run(&["check", s(&cfg)], &d);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let _ = std::fs::remove_dir_all(d);
}

/// A square of n × n cells of side `a`, each cut by one diagonal
/// (alternating): right isosceles triangles, the mesh a user's mesher most
/// often gives.
fn right_triangle_square(n: usize, a: f64) -> Mesh {
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let positions = (0..=n)
        .flat_map(|j| (0..=n).map(move |i| [i as f64 * a, j as f64 * a, 0.0]))
        .collect();
    let mut triangles = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (p, q, r, s) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                triangles.extend([[p, q, r], [p, r, s]]);
            } else {
                triangles.extend([[p, q, s], [q, r, s]]);
            }
        }
    }
    Mesh { positions, triangles }
}

#[test]
fn a_continuum_mesh_sheet_of_right_triangles_has_the_material_s_moduli_in_stretching_and_bending() {
    // On a mesh of right triangles the lattice's springs (k on every edge)
    // are an anisotropic solid; `sheet.elasticity = "continuum"` stores
    // the plane-stress energy of the material (Y h, ν = 1/3) for any
    // strain, in any direction.
    let d = tmp("continuum");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("sq.obj"), write_obj(&right_triangle_square(12, A))).unwrap();
    let build = |elasticity: &str| {
        let text = format!(
            "[material]\nyoungs_modulus = 1.0e9\nthickness = {H:e}\ndensity = 1000.0\n\
             [sheet]\nmesh = \"sq.obj\"\nperturbation = 0.0\nelasticity = \"{elasticity}\"\n\
             [contacts]\nkind = \"none\"\n[confinement]\nkind = \"none\"\n[run]\nmax_steps = 1\n"
        );
        let mut cfg = Config::from_toml(&text).unwrap();
        cfg.base_dir = Some(d.clone());
        let der = cfg.derive().unwrap();
        (crumple::setup::build(&cfg, &der), der)
    };
    let energy = |elasticity: &str, strain: [[f64; 2]; 2]| -> (f64, f64) {
        let (mut sim, der) = build(elasticity);
        for (x, x0) in sim.x.iter_mut().zip(&sim.x0) {
            x.x = x0.x + strain[0][0] * x0.x + strain[0][1] * x0.y;
            x.y = x0.y + strain[1][0] * x0.x + strain[1][1] * x0.y;
        }
        sim.compute_forces();
        // Plane stress, small strain: w = Y h/(2(1 − ν²)) [(tr ε)² − 2(1 − ν) det ε].
        let nu = 1.0 / 3.0;
        let e = [
            [strain[0][0], 0.5 * (strain[0][1] + strain[1][0])],
            [0.5 * (strain[0][1] + strain[1][0]), strain[1][1]],
        ];
        let tr = e[0][0] + e[1][1];
        let det = e[0][0] * e[1][1] - e[0][1] * e[1][0];
        let area = (12.0 * A) * (12.0 * A);
        let w = der.stretching_modulus / (2.0 * (1.0 - nu * nu)) * (tr * tr - 2.0 * (1.0 - nu) * det);
        (sim.energies.stretching, w * area)
    };
    let eps = 1e-5;
    let (c, s) = (std::f64::consts::FRAC_1_SQRT_2, std::f64::consts::FRAC_1_SQRT_2);
    // Uniaxial strains along x, along y and along the diagonal, a shear.
    let cases = [
        ("along x", [[eps, 0.0], [0.0, 0.0]]),
        ("along y", [[0.0, 0.0], [0.0, eps]]),
        (
            "along the diagonal",
            [[eps * c * c, eps * c * s], [eps * c * s, eps * s * s]],
        ),
        ("shear", [[0.0, eps], [eps, 0.0]]),
    ];
    let mut lattice_errors = Vec::new();
    for (name, strain) in cases {
        let (got, want) = energy("continuum", strain);
        assert!(
            (got - want).abs() < 1e-4 * want,
            "continuum {name}: {got:e} vs {want:e}"
        );
        let (lat, _) = energy("lattice", strain);
        lattice_errors.push(lat / want - 1.0);
    }
    // The springs (k on every edge, lattice boundary included) make this
    // mesh 15–22 % too stiff, and anisotropic (+22 % along x, +19 % along
    // the diagonal, +15 % in shear).
    // Bending: rolled onto a cylinder of radius 20 L (axis along y, and
    // along the diagonal): κ/(2R²) per area, measured on the nodes at
    // least two cells from the edge (each with a third of its triangles'
    // area). The continuum's plate bending: within 0.1 % (measured
    // −1.4·10⁻⁶ and −2.2·10⁻⁶); the lattice hinges: +14.7 % and +15.9 %.
    let side = 12.0 * A;
    let r = 20.0 * side;
    let inner = |p: &DVec3| p.x.min(p.y).min(side - p.x).min(side - p.y) > 2.5 * A;
    for deg in [0.0f64, 45.0] {
        let (sn, cs) = deg.to_radians().sin_cos();
        let mut bend = Vec::new();
        for elasticity in ["continuum", "lattice"] {
            let (mut sim, der) = build(elasticity);
            for (x, x0) in sim.x.iter_mut().zip(&sim.x0) {
                let (u, v) = (cs * x0.x + sn * x0.y, -sn * x0.x + cs * x0.y);
                let (uu, z) = (r * (u / r).sin(), r * (1.0 - (u / r).cos()));
                *x = DVec3::new(cs * uu - sn * v, sn * uu + cs * v, z);
            }
            let n = sim.x.len();
            let (mut st, mut be) = (vec![0.0; n], vec![0.0; n]);
            for t in &sim.elastic {
                t.node_energies_split(&sim.x, &mut st, &mut be);
            }
            let mut node_area = vec![0.0; n];
            for t in &sim.topo.triangles {
                for &i in t {
                    node_area[i as usize] += A * A / 6.0;
                }
            }
            let (e, a): (f64, f64) = (0..n)
                .filter(|&i| inner(&sim.x0[i]))
                .map(|i| (be[i], node_area[i]))
                .fold((0.0, 0.0), |(e, a), (x, y)| (e + x, a + y));
            bend.push(e / (a * der.bending_modulus / (2.0 * r * r)) - 1.0);
        }
        assert!(bend[0].abs() < 1e-3, "continuum bending at {deg}°: {:+.5}", bend[0]);
        assert!(bend[1] > 0.1, "lattice hinges at {deg}°: {:+.4}", bend[1]);
    }
    let lo = lattice_errors.iter().cloned().fold(f64::MAX, f64::min);
    let hi = lattice_errors.iter().cloned().fold(f64::MIN, f64::max);
    assert!(
        lo > 0.1 && hi - lo > 0.03,
        "lattice springs on right triangles: {lattice_errors:?}"
    );
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn a_continuum_mesh_sheet_crumples_with_the_same_bits_on_one_and_two_threads() {
    let (d, cfg) = setup("e2e-continuum", "elasticity = \"continuum\"");
    let mut outs = Vec::new();
    for threads in ["1", "2"] {
        let out = d.join(format!("out{threads}"));
        let r = run(&["--threads", threads, "run", "--quiet", s(&cfg), "-o", s(&out)], &d);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        outs.push(out);
    }
    assert!(common::assert_same_outputs(&outs[0], &outs[1]) >= 3);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(outs[0].join("summary.json")).unwrap()).unwrap();
    assert_completed_to_phi_0_2(&summary);
    let resolved = std::fs::read_to_string(outs[0].join("config.resolved.toml")).unwrap();
    assert!(resolved.contains("elasticity = \"continuum\""), "{resolved}");
    assert!(resolved.contains("continuum_membrane = true"), "{resolved}");
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn a_mesh_run_resumes_bit_identically_and_refuses_another_mesh() {
    let (d, cfg) = setup("resume", "");
    let full = d.join("full");
    let r = run(&["run", "--quiet", s(&cfg), "-o", s(&full)], &d);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let part = d.join("part");
    let r = run(
        &[
            "--threads",
            "2",
            "run",
            "--quiet",
            "--stop-at-step",
            "1500",
            s(&cfg),
            "-o",
            s(&part),
        ],
        &d,
    );
    assert_eq!(r.status.code(), Some(130), "{}", String::from_utf8_lossy(&r.stderr));
    // The resume reads the run folder's copy, not the original.
    std::fs::remove_file(d.join("meshes/cap.obj")).unwrap();
    let copy = part.join("sheet_mesh.obj");
    let original = std::fs::read_to_string(&copy).unwrap();
    // A changed copy (one coordinate) is refused.
    let i = original.find("\nv ").unwrap() + 1;
    let end = i + original[i..].find('\n').unwrap();
    let xyz: Vec<f64> = original[i + 2..end]
        .split_whitespace()
        .map(|c| c.parse().unwrap())
        .collect();
    let moved = format!("v {:e} {:e} {:e}", xyz[0], xyz[1], xyz[2] + 1e-3 * A);
    let changed = format!("{}{moved}{}", &original[..i], &original[end..]);
    std::fs::write(&copy, &changed).unwrap();
    let r = run(&["resume", "--quiet", s(&part)], &d);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains("not the checkpoint's") && err.contains("sheet_mesh.obj"),
        "{err}"
    );
    std::fs::write(&copy, &original).unwrap();
    let r = run(&["--threads", "1", "resume", "--quiet", s(&part)], &d);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(common::assert_same_outputs(&full, &part) >= 3);
    assert_eq!(
        std::fs::read(full.join("checkpoint.bin")).unwrap(),
        std::fs::read(part.join("checkpoint.bin")).unwrap()
    );
    // sheet.initial_state from the cap run on a flat mesh of the same
    // lattice (same nodes and triangles, other rest shape) is refused.
    std::fs::write(d.join("meshes/flat.obj"), write_obj(&disk(f64::INFINITY, 0.0))).unwrap();
    let text = config_text("meshes/flat.obj", &format!("initial_state = \"{}\"", s(&full)))
        .replace("stop_volume_fraction = 0.2", "stop_volume_fraction = 0.3");
    std::fs::write(&cfg, text).unwrap();
    let out = d.join("from-state");
    let r = run(&["run", "--quiet", s(&cfg), "-o", s(&out)], &d);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("another sheet"), "{err}");
    assert!(!out.exists());
    // From the same mesh (given by its absolute path: the run's copy) it starts.
    let copy = full.join("sheet_mesh.obj");
    let text = config_text(s(&copy), &format!("initial_state = \"{}\"", s(&full)))
        .replace("stop_volume_fraction = 0.2", "stop_volume_fraction = 0.3")
        .replace("[output]", "[run]\nmax_steps = 300\n[output]");
    std::fs::write(&cfg, text).unwrap();
    let r = run(&["run", "--quiet", s(&cfg), "-o", s(&out)], &d);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn a_sweep_over_a_mesh_sheet_writes_member_configs_that_stand_alone() {
    let (d, cfg) = setup("sweep", "");
    let text = std::fs::read_to_string(&cfg)
        .unwrap()
        .replace("[output]", "[run]\nmax_steps = 100\n[output]");
    std::fs::write(&cfg, text).unwrap();
    let out = d.join("sw");
    let r = run(
        &[
            "sweep",
            s(&cfg),
            "--param",
            "sheet.seed=1,2",
            "--out",
            s(&out),
            "--quiet",
        ],
        &std::env::temp_dir(),
    );
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let mut n = 0;
    for e in std::fs::read_dir(out.join("configs")).unwrap() {
        let p = e.unwrap().path();
        let member: Config = Config::from_file(&p).unwrap();
        let mesh = member.sheet.mesh.clone().unwrap();
        assert!(Path::new(&mesh).is_absolute(), "{mesh}");
        // It derives from the sweep folder, away from the base config.
        assert_eq!(member.derive().unwrap().nodes, disk(3e-3, 0.0).positions.len());
        n += 1;
    }
    assert_eq!(n, 2);
    for m in ["000_seed=1", "001_seed=2"] {
        assert!(out.join(m).join("sheet_mesh.obj").is_file(), "{m}");
    }
    let _ = std::fs::remove_dir_all(d);
}

/// The last row of a run folder's time series, as numbers.
fn last_row(dir: &Path) -> Vec<f64> {
    let t = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    t.lines()
        .last()
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect()
}

#[test]
fn a_flat_mesh_written_from_the_lattice_crumples_like_the_lattice() {
    // Same nodes, triangles, perturbation (along the +z normals) and, with
    // the constants that depend on a or on the node degree pinned, the same
    // dynamics: only the node masses (A summed by another routine) can
    // differ in the last bits.
    let d = tmp("flat");
    std::fs::create_dir_all(&d).unwrap();
    let m = generate(Shape::Disk { diameter: 20.0 * A }, A, 0.0);
    let mesh = Mesh {
        positions: m.reference.iter().map(|p| p.to_array()).collect(),
        triangles: m.triangles.clone(),
    };
    std::fs::write(d.join("flat.obj"), write_obj(&mesh)).unwrap();
    let pinned = "[integrator]\ntime_step = 3.0e-8\ndamping = 7.0e3\n\
                  [contacts]\nkind = \"triangles\"\nstiffness = 2.25e5\nskin = 3.3e-5\n\
                  [confinement]\nkind = \"sphere\"\ninitial_radius = 1.6e-3\nshrink_speed = 5.0\n\
                  stop_volume_fraction = 0.3\n[output]\nsnapshots = false\n";
    let head = format!("[material]\nyoungs_modulus = 1.0e9\nthickness = {H:e}\ndensity = 1000.0\n");
    // The lattice and the mesh with uniform masses (the lattice's
    // default), then both with lumped masses (the mesh's default).
    let lattice = format!(
        "[sheet]\nshape = \"disk\"\ndiameter = {:e}\nlattice_constant = {A:e}\nperturbation = 1.5e-6\n",
        20.0 * A
    );
    let mesh = "[sheet]\nmesh = \"flat.obj\"\nperturbation = 1.5e-6\n";
    let sheets = [
        lattice.clone(),
        format!("{mesh}masses = \"uniform\"\n"),
        format!("{lattice}masses = \"lumped\"\n"),
        mesh.to_string(),
    ];
    let mut rows = Vec::new();
    for (k, sheet) in sheets.iter().enumerate() {
        let cfg = d.join(format!("c{k}.toml"));
        std::fs::write(&cfg, format!("{head}{sheet}{pinned}")).unwrap();
        let out = d.join(format!("out{k}"));
        let r = run(&["run", "--quiet", s(&cfg), "-o", s(&out)], &d);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        rows.push(last_row(&out));
    }
    for (l, m) in [(0, 1), (2, 3)] {
        assert_eq!(rows[l][0], rows[m][0], "steps");
        // stretching, bending, wall, total, work, contacts (pairs)
        for c in [4, 5, 7, 9, 10, 16] {
            let (a, b) = (rows[l][c], rows[m][c]);
            assert!(
                a > 0.0 && ((a - b) / a).abs() < 1e-7,
                "column {c}: lattice {a:e}, mesh {b:e} (runs {l}, {m})"
            );
        }
    }
    // Lumped masses (boundary nodes lighter) change the dynamics.
    let (u, l) = (rows[0][9], rows[2][9]);
    assert!(((u - l) / u).abs() > 1e-4, "total energy: uniform {u:e}, lumped {l:e}");
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn crumple_mesh_disc_writes_a_lattice_free_disc_that_crumples_with_the_continuum_elasticity() {
    let d = tmp("spiral-disc");
    std::fs::create_dir_all(&d).unwrap();
    let obj = d.join("disc.obj");
    // R = 10 spacings of 1.5 h.
    let args = ["mesh", "disc", "--radius", "1.5e-3", "--spacing", "1.5e-4", "-o"];
    let r = run(&[&args[..], &[s(&obj)]].concat(), &d);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(
        String::from_utf8_lossy(&r.stdout).contains("377 nodes"),
        "{}",
        String::from_utf8_lossy(&r.stdout)
    );
    let written = std::fs::read(&obj).unwrap();
    // Refused, exit 2, the file left as it was: it exists, a wrong
    // extension, a radius below two spacings.
    for (extra, out, needle) in [
        (vec![], s(&obj).to_string(), "exists"),
        (vec![], d.join("disc.ply").display().to_string(), ".obj or .stl"),
        (vec!["--overwrite"], s(&obj).to_string(), "twice the spacing"),
    ] {
        let mut a: Vec<&str> = vec!["mesh", "disc", "--radius"];
        a.push(if needle == "twice the spacing" {
            "2e-4"
        } else {
            "1.5e-3"
        });
        a.extend(["--spacing", "1.5e-4", "-o", &out]);
        a.extend(extra);
        let r = run(&a, &d);
        assert_eq!(r.status.code(), Some(2), "{a:?}");
        assert!(
            String::from_utf8_lossy(&r.stderr).contains(needle),
            "{}",
            String::from_utf8_lossy(&r.stderr)
        );
        assert_eq!(std::fs::read(&obj).unwrap(), written);
    }
    assert!(!d.join("disc.ply").exists());
    // The disc as the sheet of a crumple, with the continuum elasticity.
    let cfg = d.join("run.toml");
    std::fs::write(&cfg, config_text("disc.obj", "elasticity = \"continuum\"")).unwrap();
    let out = d.join("out");
    let r = run(&["--threads", "1", "run", "--quiet", s(&cfg), "-o", s(&out)], &d);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_completed_to_phi_0_2(&summary);
    let _ = std::fs::remove_dir_all(d);
}

/// The largest eigenvalue (1/s²) of M⁻¹H at the rest state of a free,
/// contact-free sheet: power iteration on M^-½ H M^-½, with H u from
/// central differences of the forces; returns the Rayleigh quotient
/// (a lower bound that converges to the eigenvalue).
fn largest_frequency_squared(sim: &mut crumple::sim::Simulation, iterations: usize) -> f64 {
    let n = sim.nodes();
    let root_inv: Vec<f64> = (0..n).map(|i| 1.0 / sim.node_mass(i).sqrt()).collect();
    let scale = sim.x0.iter().map(|p| p.length()).fold(0.0, f64::max) * 1e-7;
    let x0 = sim.x0.clone();
    // A start with every kind of motion in it.
    let mut v: Vec<DVec3> = (0..n)
        .map(|i| {
            let t = i as f64;
            DVec3::new((1.3 * t).sin(), (2.1 * t).cos(), (0.7 * t).sin() + 0.3)
        })
        .collect();
    let mut lambda = 0.0;
    for _ in 0..iterations {
        let norm = v.iter().map(|w| w.length_squared()).sum::<f64>().sqrt();
        v.iter_mut().for_each(|w| *w /= norm);
        // u = M^-½ v, moved by at most `scale`.
        let u: Vec<DVec3> = (0..n).map(|i| v[i] * root_inv[i]).collect();
        let eps = scale / u.iter().map(|w| w.length()).fold(0.0, f64::max);
        let mut force = |sign: f64| {
            for i in 0..n {
                sim.x[i] = x0[i] + u[i] * (sign * eps);
            }
            sim.compute_forces();
            sim.f.clone()
        };
        let (fp, fm) = (force(1.0), force(-1.0));
        let hv: Vec<DVec3> = (0..n).map(|i| -(fp[i] - fm[i]) / (2.0 * eps) * root_inv[i]).collect();
        lambda = hv.iter().zip(&v).map(|(a, b)| a.dot(*b)).sum::<f64>();
        v = hv;
    }
    sim.x.copy_from_slice(&x0);
    lambda
}

#[test]
fn the_time_step_bound_of_lumped_masses_covers_the_sheet_s_fastest_mode_node_by_node() {
    // The per-node bound max S_i/m_i (`setup::node_frequency_bound`)
    // against the largest eigenvalue of the mass-weighted rest Hessian, on
    // a lattice disc and on the spiral disc (springs and hinges, and the
    // continuum elements). It must lie above it (a stable step) and within
    // a factor of it (not the one-mass bound over the lightest node).
    let d = tmp("lumped-step");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(
        d.join("spiral.obj"),
        write_obj(&crumple::mesh::disc::spiral_disc(10.0 * A, A).unwrap()),
    )
    .unwrap();
    let head = format!(
        "[material]\nyoungs_modulus = 1.0e9\nthickness = {H:e}\ndensity = 1000.0\n\
         [contacts]\nkind = \"none\"\n[confinement]\nkind = \"none\"\n[run]\nmax_steps = 10\n"
    );
    let lattice = format!(
        "[sheet]\nshape = \"disk\"\ndiameter = {:e}\nlattice_constant = {A:e}\nperturbation = 0.0\n",
        20.0 * A
    );
    let spiral = "[sheet]\nmesh = \"spiral.obj\"\nperturbation = 0.0\n";
    let cases = [
        ("lattice, uniform", lattice.clone()),
        ("lattice, lumped", format!("{lattice}masses = \"lumped\"\n")),
        ("spiral, springs and hinges", spiral.to_string()),
        ("spiral, continuum", format!("{spiral}elasticity = \"continuum\"\n")),
    ];
    let mut uniform_bound = 0.0;
    for (name, sheet) in cases {
        let mut cfg = Config::from_toml(&format!("{head}{sheet}")).unwrap();
        cfg.base_dir = Some(d.clone());
        let der = cfg.derive().unwrap();
        let mut sim = crumple::setup::build(&cfg, &der);
        let bound = (2.0 / der.stable_time_step).powi(2);
        let exact = largest_frequency_squared(&mut sim, 3000);
        // The one-mass bound over the lightest node (before session 19).
        let lightest = (0..sim.nodes()).map(|i| sim.node_mass(i)).fold(f64::INFINITY, f64::min);
        let mean = (0..sim.nodes()).map(|i| sim.node_mass(i)).sum::<f64>() / sim.nodes() as f64;
        println!(
            "{name}: stable step {:.4e} s, bound / largest eigenvalue = {:.3}, mean / lightest mass = {:.2}",
            der.stable_time_step,
            bound / exact,
            mean / lightest
        );
        assert!(
            bound >= exact,
            "{name}: ω² bound {bound:e} below the fastest mode {exact:e}"
        );
        if name == "lattice, uniform" {
            uniform_bound = bound;
            assert!(bound / exact < 1.7, "{name}: {bound:e} vs {exact:e}");
        } else if name == "lattice, lumped" {
            // A corner of one triangle (m/6, two edges): 2× the uniform
            // lattice's ω², where the lightest mass alone gave 6×.
            assert!(
                bound / uniform_bound < 2.0 + 1e-9,
                "{bound:e} vs uniform {uniform_bound:e}"
            );
            // The hinges' element bound (`setup::parts_frequency_bound`):
            // 1.39 where the node rows alone gave 1.59.
            assert!(bound / exact < 1.5, "{name}: {bound:e} vs {exact:e}");
        } else if name == "spiral, springs and hinges" {
            // 1.62 (the node rows alone: 2.44).
            assert!(bound / exact < 1.8, "{name}: {bound:e} vs {exact:e}");
        } else {
            // The membrane's and the plate's element bounds: 1.95 (the
            // Gershgorin row sums and the largest hinge constant over the
            // shortest edge: 5.10).
            assert!(bound / exact < 2.2, "{name}: {bound:e} vs {exact:e}");
        }
    }
    let _ = std::fs::remove_dir_all(d);
}
