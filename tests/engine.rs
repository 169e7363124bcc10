//! End-to-end properties of the engine: the energy books balance over a
//! crumpling run, and results are bit-identical for any thread count.

use crumple::config::Config;
use std::path::PathBuf;

mod common;
use common::run_with_threads;

fn tmpdir(name: &str) -> PathBuf {
    common::tmp("engine", name)
}

/// An ~8000-node square sheet crumpled fast (0.009 h per step) to Φ = 0.3,
/// so that contacts, list rebuilds and every parallel loop (more than one
/// chunk per colour) are exercised.
fn fast_crumple(contacts: &str) -> Config {
    let text = r#"
[material]
youngs_modulus = 1e9
thickness = 1e-4
density = 1000.0
[sheet]
shape = "square"
side = 9.4e-3
nodes_across = 95
seed = 3
CONTACTS
[confinement]
kind = "sphere"
shrink_speed = 40.0
stop_volume_fraction = 0.3
[integrator]
damping = 1e5
[output]
snapshot_interval = 2000
"#;
    Config::from_toml(&text.replace("CONTACTS", contacts)).unwrap()
}

#[test]
fn crumpling_with_triangle_contacts_and_friction_balances_and_is_thread_count_independent() {
    check_crumpling(fast_crumple("[contacts]\nkind = \"triangles\"\nfriction = 0.3"));
}

#[test]
fn crumpling_with_node_spheres_balances_and_is_thread_count_independent() {
    check_crumpling(fast_crumple("[contacts]\nkind = \"spheres\""));
}

fn check_crumpling(cfg: Config) {
    let d = cfg.derive().unwrap();
    assert!(d.nodes > 8000, "{} nodes", d.nodes);
    let tag = cfg.contacts.kind.clone();
    let (d1, d2) = (tmpdir(&format!("{tag}1")), tmpdir(&format!("{tag}2")));
    let s1 = run_with_threads(&cfg, 1, &d1);
    let s2 = run_with_threads(&cfg, 2, &d2);
    assert_eq!(s1.steps, s2.steps);
    // The run really crumpled the sheet with self-contacts.
    assert!(s1.volume_fraction >= 0.3 - 1e-3, "Φ = {}", s1.volume_fraction);
    assert!(s1.contacts > 100, "only {} contacts", s1.contacts);
    assert!(s1.rebuilds > 10);
    // Energy books: W = ΔE + D within 1% of W.
    eprintln!(
        "work {:.4e} J, dissipated {:.4e} J, relative balance error {:.3e}",
        s1.work, s1.dissipated, s1.relative_balance_error
    );
    assert!(s1.work > 0.0);
    assert!(
        s1.relative_balance_error.abs() < 0.01,
        "balance error {}",
        s1.relative_balance_error
    );
    // Determinism: identical files, bit for bit.
    assert!(std::fs::read(d1.join("timeseries.csv")).unwrap().len() > 1000);
    let snaps = common::assert_same_outputs(&d1, &d2);
    assert!(snaps >= 3);
    if tag == "triangles" {
        // No pass-through: at every snapshot (the last at Φ = 0.3), an exact
        // triangle–triangle intersection test independent of the contact
        // code finds no intersecting pair of triangles sharing no node.
        let mut checked = 0;
        for e in std::fs::read_dir(d1.join("snapshots")).unwrap() {
            let p = e.unwrap().path();
            let bytes = std::fs::read(&p).unwrap();
            let m = crumple::mesh::import::parse_vtu(&bytes, &Default::default())
                .unwrap()
                .mesh;
            let bad = crumple::mesh::tri_intersect::find_intersecting_pairs(&m.positions, &m.triangles);
            assert!(
                bad.is_empty(),
                "{}: {} intersecting triangle pairs, e.g. {:?}",
                p.display(),
                bad.len(),
                &bad[..bad.len().min(3)]
            );
            checked += 1;
        }
        assert!(checked >= 3);
    }
    // A different seed gives a different trajectory.
    let mut cfg3 = cfg.clone();
    cfg3.sheet.seed = 4;
    cfg3.run.max_steps = Some(2000);
    let mut cfg1 = cfg.clone();
    cfg1.run.max_steps = Some(2000);
    let (d3, d4) = (tmpdir(&format!("{tag}3")), tmpdir(&format!("{tag}4")));
    run_with_threads(&cfg3, 2, &d3);
    run_with_threads(&cfg1, 2, &d4);
    assert!(std::fs::read(d3.join("timeseries.csv")).unwrap() != std::fs::read(d4.join("timeseries.csv")).unwrap());
    for d in [d1, d2, d3, d4] {
        let _ = std::fs::remove_dir_all(d);
    }
}
