//! `crumple rod` end to end: the Euler and elastic-loop scenarios run, print
//! their tables, and write CSV files whose numbers match the baselines; bad
//! options are refused with exit status 2 and nothing written.

use std::path::Path;

mod common;
use common::bin;

/// Parse a CSV into its header and rows of fields.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().expect("header").split(',').map(String::from).collect();
    let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(String::from).collect()).collect();
    for r in &rows {
        assert_eq!(r.len(), head.len(), "{}: ragged row {r:?}", path.display());
    }
    (head, rows)
}

fn col(head: &[String], rows: &[Vec<String>], name: &str) -> Vec<f64> {
    let k = head
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    rows.iter().map(|r| r[k].parse().unwrap()).collect()
}

#[test]
fn rod_euler_end_to_end() {
    let out = common::tmp("rod", "euler");
    let o = bin()
        .args(["rod", "euler", "--segments", "40,80", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("Euler buckling") && s.contains("T_crit"), "{s}");
    let (h, rows) = read_csv(&out.join("euler.csv"));
    assert_eq!(rows.len(), 2);
    let n = col(&h, &rows, "n_seg");
    let ratio = col(&h, &rows, "t_crit_over_theory");
    let post = col(&h, &rows, "t_post");
    let dedd = col(&h, &rows, "dedelta_post");
    assert_eq!(n, vec![40.0, 80.0]);
    for k in 0..2 {
        assert!((ratio[k] - 1.0).abs() < 0.01, "load ratio {}", ratio[k]);
        assert!((post[k] / dedd[k] - 1.0).abs() < 1e-3);
    }
    // second-order convergence: doubling the resolution divides the error by ~4
    let (e1, e2) = ((ratio[0] - 1.0).abs(), (ratio[1] - 1.0).abs());
    assert!(e2 < 0.35 * e1, "{e1} -> {e2}");
    // The folder now holds files: a second run is refused (exit 2, the
    // files untouched) unless --overwrite is given.
    let before = std::fs::read(out.join("euler.csv")).unwrap();
    let again = bin()
        .args(["rod", "euler", "--segments", "40", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--overwrite"));
    assert_eq!(std::fs::read(out.join("euler.csv")).unwrap(), before);
    let over = bin()
        .args(["rod", "--overwrite", "euler", "--segments", "40", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(over.status.success(), "{}", String::from_utf8_lossy(&over.stderr));
    assert_ne!(std::fs::read(out.join("euler.csv")).unwrap(), before);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn rod_loop_end_to_end() {
    let out = common::tmp("rod", "loop");
    let o = bin()
        .args(["rod", "loop", "--segments", "60,120", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (h, rows) = read_csv(&out.join("loop.csv"));
    assert_eq!(rows.len(), 2);
    let a = col(&h, &rows, "a");
    let a_th = col(&h, &rows, "a_theory");
    let alpha = col(&h, &rows, "alpha_deg");
    for k in 0..2 {
        assert!((a_th[k] - 18.333).abs() < 1e-2, "{}", a_th[k]);
        assert!((a[k] / a_th[k] - 1.0).abs() < 0.01, "a = {}", a[k]);
        assert!((alpha[k] - 27.54).abs() < 0.5, "alpha = {}", alpha[k]);
        assert_eq!(rows[k][h.iter().position(|c| c == "stable").unwrap()], "true");
    }
    assert!(a[1] > a[0] && a[1] < a_th[1], "converges from below: {a:?}");
    // the shape: a closed loop of length l = 0.1 m starting and ending at the origin
    let (hs, shape) = read_csv(&out.join("loop_shape_n120.csv"));
    assert_eq!(shape.len(), 121);
    let (x, y) = (col(&hs, &shape, "x"), col(&hs, &shape, "y"));
    let len: f64 = (1..x.len()).map(|i| (x[i] - x[i - 1]).hypot(y[i] - y[i - 1])).sum();
    assert!((len / 0.1 - 1.0).abs() < 1e-3, "length {len}");
    assert!(x[120].hypot(y[120]) < 1e-6);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn rod_bad_options_exit_2_and_write_nothing() {
    for args in [
        vec!["rod", "euler", "--segments", "2"],
        vec!["rod", "bilateral", "--mu", "-1"],
        vec!["rod", "bilateral", "--h-over-l0", "0.9"],
        vec!["rod", "cylinder", "--eps", "0"],
        vec!["rod", "validate", "nonsense"],
    ] {
        let out = common::tmp("rod", "bad");
        let o = bin().args(&args).arg("--out").arg(&out).output().unwrap();
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("error"), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} created {}", out.display());
    }
}
