//! The Python analysis scripts of `examples/validation/` on synthetic run
//! folders whose answers are known (they need python3 ≥ 3.11, for tomllib).

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

fn python() -> Option<&'static str> {
    common::python(
        "import tomllib",
        "python3 with tomllib not found; the validation scripts were not run",
    )
}

/// A run folder of a fold held at `t_over_kappa`, with the adhesion energy
/// per (W A/2) given as a function of the time fraction of the hold.
fn fold_run(root: &Path, name: &str, w: f64, t_over_kappa: f64, ea: impl Fn(f64) -> f64) -> PathBuf {
    fold_run_sized(root, name, w, 1.5e-5, t_over_kappa, ea)
}

/// [`fold_run`] of a sheet of `area` (m²; 469 nodes, no `sheet.diagonal`,
/// so the script takes L from the area).
fn fold_run_sized(root: &Path, name: &str, w: f64, area: f64, t_over_kappa: f64, ea: impl Fn(f64) -> f64) -> PathBuf {
    let (kappa, h) = (9.375e-5, 1e-4);
    let d = root.join(name);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(
        d.join("config.resolved.toml"),
        format!(
            "[material]\nthickness = {h:e}\n[contacts]\nadhesion = {w}\n[derived]\nbending_modulus = {kappa:e}\nsheet_area = {area:e}\nnodes = 469\n"
        ),
    )
    .unwrap();
    let mut csv = String::from("step,time,adhesion,bath_temperature\n");
    let end = 5e-3;
    for k in 0..=100 {
        let f = k as f64 / 100.0;
        csv += &format!(
            "{},{:e},{:e},{:e}\n",
            k * 100,
            f * end,
            ea(f) * w * area / 2.0,
            t_over_kappa * kappa
        );
    }
    std::fs::write(d.join("timeseries.csv"), csv).unwrap();
    d
}

#[test]
fn fold_holds_are_told_bound_or_open_by_their_last_tenth() {
    let Some(py) = python() else { return };
    let root = std::env::temp_dir().join(format!("fold_holds_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    // Bound at half its adhesion; opening linearly over the first 30 %.
    let bound = fold_run(&root, "bound", 2343.75, 0.8, |_| -0.5);
    let open = fold_run(&root, "open", 2343.75, 1.1, |f| -(1.0 - f / 0.3).max(0.0));
    // Four times the adhesion (T* = 2κ): bound at 1.8 and 2.2 κ, open at 2.6
    // (from −0.9, gone after a fifth of the hold).
    let strong = [(1.8, "strong_a", 0.0), (2.2, "strong_b", 0.0), (2.6, "strong_c", 0.2)].map(|(t, name, gone)| {
        fold_run(&root, name, 9375.0, t, move |f| {
            if gone > 0.0 {
                -0.9 * (1.0 - f / gone).max(0.0)
            } else {
                -0.9 + t / 4.0
            }
        })
    });
    // The weak adhesion on a sheet of 4× the area (L/L* doubled): its own
    // series, bound at 1.1 κ where the smaller fold opens.
    let big = fold_run_sized(&root, "big", 2343.75, 6e-5, 1.1, |_| -0.6);
    // Open with a few per cent left in passing self-contacts (−0.04 of
    // W A/2), from a first row of −0.7: open by the W A/2 rule (a rule
    // relative to the first row, −5 % of −0.7 = −0.035, would call it bound).
    let residual = fold_run(
        &root,
        "residual",
        2343.75,
        0.95,
        |f| if f == 0.0 { -0.7 } else { -0.04 },
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/validation/analyze_langevin.py");
    let out = Command::new(py)
        .arg(&script)
        .arg("--fold-holds")
        .arg(&open)
        .arg(&big)
        .arg(&residual)
        .arg(&bound)
        .args(&strong)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    let lines: Vec<&str> = text.lines().collect();
    // Header, seven holds, one bracket line per series (W, L/L*, nodes).
    assert_eq!(lines.len(), 11, "{text}");
    // L/L* = L/(3π√(3κ/2W)), L the diagonal of a hexagon of the area:
    // 2.08 for the small sheet at W = κ/(4h²), 4.16 for the big one and for
    // the small sheet at 4W.
    // Sorted by W, L/L*, then T; T* = 2√(κWh²) = κ here, so T/T* = T/κ.
    assert!(
        lines[1].contains("bound") && lines[1].contains(" 2.08   469  0.80  0.80 "),
        "{text}"
    );
    assert!(lines[1].contains("-0.50"), "{text}");
    assert!(
        lines[2].contains("/residual ") && lines[2].contains(" 0.95  0.95 ") && lines[2].ends_with("open"),
        "{text}"
    );
    assert!(
        lines[3].trim_end().ends_with("open") && lines[3].contains(" 2.08   469  1.10  1.10 "),
        "{text}"
    );
    // The first tenth of the opening run: mean of −(1 − f/0.3) over f = 0 … 0.09.
    let first: f64 = (0..10).map(|k| -(1.0 - k as f64 / 100.0 / 0.3)).sum::<f64>() / 10.0;
    assert!(lines[3].contains(&format!("{first:5.2}")), "{first:.2}: {text}");
    assert!(
        lines[4].contains("/big ") && lines[4].contains(" 4.16   469  1.10 ") && lines[4].ends_with("bound"),
        "{text}"
    );
    // The strong holds come after the weak ones (sorted by W, then T).
    assert!(lines[5].contains("strong_a") && lines[7].contains("strong_c"), "{text}");
    assert!(lines[5].contains(" 1.000 ") && lines[5].contains(" 0.90 "), "{text}");
    // Brackets: W h²/κ = 0.25 bound to 0.8 κ, open from 0.95 κ (√(κWh²) = κ/2);
    // the big sheet bound to 1.1 κ; W h²/κ = 1 bound to 2.2 κ, open from
    // 2.6 κ (√(κWh²) = κ).
    assert_eq!(
        lines[8],
        "Wh²/κ = 0.250, L/L* = 2.08, 469 nodes: bound up to 0.800 κ (1.60 √(κWh²)), open from 0.950 κ (1.90 √(κWh²))   [T* = 2√(κWh²) = 1.000 κ]",
        "{text}"
    );
    assert_eq!(
        lines[9],
        "Wh²/κ = 0.250, L/L* = 4.16, 469 nodes: bound up to 1.100 κ (2.20 √(κWh²)), open from –   [T* = 2√(κWh²) = 1.000 κ]",
        "{text}"
    );
    assert_eq!(
        lines[10],
        "Wh²/κ = 1.000, L/L* = 4.16, 469 nodes: bound up to 2.200 κ (2.20 √(κWh²)), open from 2.600 κ (2.60 √(κWh²))   [T* = 2√(κWh²) = 2.000 κ]",
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&root);
}
