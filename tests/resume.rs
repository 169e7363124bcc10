//! Runs that survive: exact resume (also across thread counts), SIGINT,
//! SIGKILL at random moments, unwritable output folders.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

mod common;
use common::bin;

fn tmp(name: &str) -> PathBuf {
    common::tmp("resume", name)
}

/// The default config shrunk to a small crumpling run (~1000 nodes, ~56k
/// steps, a few seconds), its `# snapshot_interval = 5000` line replaced by
/// `output`, written to a temporary file named by `name`.
fn small_config_with(name: &str, friction: bool, output: &str) -> PathBuf {
    let mut text = include_str!("../examples/crumple.toml")
        .replacen("nodes_across = 56", "nodes_across = 30", 1)
        .replacen("side = 5.5e-3", "side = 2.9e-3", 1)
        .replacen("# snapshot_interval = 5000", output, 1);
    if friction {
        text = text.replacen("# friction = 0.0", "friction = 0.3 #", 1);
    }
    let p = std::env::temp_dir().join(format!("crumple-{name}-{}.toml", std::process::id()));
    std::fs::write(&p, text).unwrap();
    p
}

/// A small crumpling run with frequent snapshots and checkpoints, and
/// friction (so that the friction anchors must survive the checkpoints).
fn small_config() -> PathBuf {
    small_config_with("resume", true, "snapshot_interval = 4000\ncheckpoint_interval = 1500 #")
}

/// `crumple run --quiet CFG -o DIR`, started.
fn spawn_run(cfg: &Path, d: &Path) -> std::process::Child {
    bin()
        .args(["run", "--quiet", cfg.to_str().unwrap(), "-o"])
        .arg(d)
        .spawn()
        .unwrap()
}

fn run_full(cfg: &Path, name: &str) -> PathBuf {
    let d = tmp(name);
    let out = bin()
        .args(["run", "--quiet", cfg.to_str().unwrap(), "-o"])
        .arg(&d)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    d
}

/// Time series, snapshots and .pvd of two run folders are byte-identical.
fn assert_same_outputs(a: &Path, b: &Path) {
    assert!(common::assert_same_outputs(a, b) > 5);
}

/// `output.flush_seconds = 0`: the time series on disk grows row by row
/// while the run is still going, with no snapshot or checkpoint due before
/// the end (before, it was written only at snapshots).
#[test]
fn the_time_series_is_flushed_on_wall_time_between_snapshots() {
    let cfg = small_config_with(
        "flush",
        false,
        "snapshot_interval = 1000000000\ncheckpoint_interval = 1000000000\ntimeseries_interval = 20\nflush_seconds = 0 #",
    );
    let d = tmp("flush");
    let mut child = spawn_run(&cfg, &d);
    // 53 052 steps: 2654 rows at the end. A file with more than the
    // initial row but fewer than half the final rows was written mid-run
    // (the final flush comes a moment before the process exits, so "still
    // running" alone would not tell).
    let t0 = Instant::now();
    let mut partial = Vec::new();
    while t0.elapsed() < Duration::from_secs(120) && child.try_wait().unwrap().is_none() {
        let lines = std::fs::read_to_string(d.join("timeseries.csv")).map_or(0, |t| t.lines().count());
        if lines > 2 && lines < 1300 {
            partial.push(lines);
        }
        if partial.len() >= 3 {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    assert!(
        partial.len() >= 3 && partial.windows(2).all(|w| w[0] <= w[1]),
        "partial time series seen while the run went (lines): {partial:?}"
    );
}

#[test]
fn stop_and_resume_with_other_thread_counts_is_bit_identical() {
    let cfg = small_config();
    let full = run_full(&cfg, "full-a");
    for (threads_run, threads_resume, stop) in [("2", "1", "20000"), ("1", "2", "33333")] {
        let d = tmp(&format!("part-{stop}"));
        let out = bin()
            .args([
                "--threads",
                threads_run,
                "run",
                "--quiet",
                "--stop-at-step",
                stop,
                cfg.to_str().unwrap(),
                "-o",
            ])
            .arg(&d)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
        let s = std::fs::read_to_string(d.join("summary.json")).unwrap();
        assert!(s.contains("\"interrupted\""));
        let out = bin()
            .args(["--threads", threads_resume, "resume", "--quiet"])
            .arg(&d)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert_same_outputs(&full, &d);
        let _ = std::fs::remove_dir_all(d);
    }
    let _ = std::fs::remove_dir_all(full);
}

#[test]
fn sigint_and_sigterm_write_a_checkpoint_and_exit_130_then_resume_exactly() {
    let cfg = small_config();
    let full = run_full(&cfg, "full-b");
    for (name, sig) in [("sigint", libc::SIGINT), ("sigterm", libc::SIGTERM)] {
        let d = tmp(name);
        let mut child = spawn_run(&cfg, &d);
        // Wait until the run is under way.
        let t0 = Instant::now();
        while !d.join("snapshots").join("snap_000004000.vtu").exists() {
            assert!(t0.elapsed() < Duration::from_secs(60), "run did not start");
            std::thread::sleep(Duration::from_millis(20));
        }
        unsafe { libc::kill(child.id() as i32, sig) };
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(130), "{name}");
        let s = std::fs::read_to_string(d.join("summary.json")).unwrap();
        assert!(s.contains("\"interrupted\""), "{name}: {s}");
        assert!(d.join("checkpoint.bin").exists());
        let out = bin().args(["resume", "--quiet"]).arg(&d).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert_same_outputs(&full, &d);
        let _ = std::fs::remove_dir_all(d);
    }
    let _ = std::fs::remove_dir_all(full);
}

/// Every output file present parses completely.
fn check_files_parse(d: &Path) {
    let ts = std::fs::read_to_string(d.join("timeseries.csv")).unwrap();
    let mut lines = ts.lines();
    let ncol = lines.next().unwrap().split(',').count();
    for l in lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(v.len(), ncol, "incomplete row {l:?}");
    }
    assert!(ts.ends_with('\n'));
    if let Ok(s) = std::fs::read_to_string(d.join("summary.json")) {
        serde_json::from_str::<serde_json::Value>(&s).unwrap();
    }
    crumple::checkpoint::Checkpoint::read(&d.join("checkpoint.bin")).unwrap();
    let out = Command::new("python3")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/read_vtk.py"))
        .arg(d)
        .arg("0")
        .arg("--any-nodes")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
// `try_wait` reaps the child when it has finished; clippy cannot see that.
#[allow(clippy::zombie_processes)]
fn sigkill_at_random_moments_leaves_parseable_files_and_a_resumable_run() {
    let cfg = small_config();
    let full = run_full(&cfg, "full-c");
    let d = tmp("kill");
    let mut rng = 0x1234_5678_u64;
    let mut kills = 0;
    let mut first = true;
    let mut completed = false;
    // Kill, check, resume; until a resumed attempt runs to completion.
    for attempt in 0..12 {
        let mut cmd = bin();
        if first {
            cmd.args(["run", "--quiet", cfg.to_str().unwrap(), "-o"]).arg(&d);
        } else {
            cmd.args(["resume", "--quiet"]).arg(&d);
        }
        let mut child = cmd.spawn().unwrap();
        rng = crumple::lattice::splitmix64(rng);
        let wait = Duration::from_millis(150 + rng % 900);
        let t0 = Instant::now();
        let mut finished = None;
        while t0.elapsed() < wait {
            if let Some(s) = child.try_wait().unwrap() {
                finished = Some(s);
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        if let Some(s) = finished {
            assert!(s.success() || attempt > 0, "attempt {attempt} failed: {s:?}");
            if s.success() {
                completed = true;
                break;
            }
        } else {
            child.kill().unwrap(); // SIGKILL
            // The run may have finished between the last poll and the kill
            // (seen on a loaded machine): then it exited normally.
            if child.wait().unwrap().success() {
                completed = true;
                break;
            }
            kills += 1;
        }
        if d.join("checkpoint.bin").exists() {
            check_files_parse(&d);
            first = false;
        }
    }
    assert!(kills >= 3, "only {kills} kills happened");
    // Finish whatever is left and compare with the uninterrupted run.
    let out = bin().args(["resume", "--quiet"]).arg(&d).output().unwrap();
    if completed {
        assert_eq!(out.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&out.stderr).contains("already complete"));
    } else {
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    assert_same_outputs(&full, &d);
    let _ = std::fs::remove_dir_all(d);
    let _ = std::fs::remove_dir_all(full);
}

#[test]
fn unwritable_output_folder_and_bad_resumes_are_refused_with_status_2() {
    let file = std::env::temp_dir().join(format!("crumple-resume-{}-file", std::process::id()));
    std::fs::write(&file, "not a folder").unwrap();
    let out = bin()
        .args(["run", "--quiet", "-o"])
        .arg(file.join("sub"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not writable"));
    let out = bin().args(["resume", "--quiet"]).arg(&file).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let _ = std::fs::remove_file(file);
    // A checkpoint from another format version is refused with a message.
    let cfg = small_config();
    let d = tmp("version");
    let out = bin()
        .args(["run", "--quiet", "--stop-at-step", "100", cfg.to_str().unwrap(), "-o"])
        .arg(&d)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(130));
    let mut ck = std::fs::read(d.join("checkpoint.bin")).unwrap();
    ck[8..12].copy_from_slice(&99u32.to_le_bytes());
    std::fs::write(d.join("checkpoint.bin"), &ck).unwrap();
    let out = bin().args(["resume", "--quiet"]).arg(&d).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("version 99"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn a_signal_stops_a_scenario_at_once_with_status_130() {
    // A scenario has no checkpointing time loop: SIGTERM/SIGINT must end it
    // at once (it used to be swallowed by the run loop's handler).
    for sig in [libc::SIGTERM, libc::SIGINT] {
        let d = tmp("scenario-signal");
        let mut child = bin()
            .args([
                "scenario",
                "dcone",
                "--eps",
                "0.1,0.15,0.2,0.25",
                "--threads",
                "1",
                "-o",
            ])
            .arg(&d)
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(800));
        unsafe { libc::kill(child.id() as i32, sig) };
        let t0 = Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if t0.elapsed() > Duration::from_secs(10) {
                let _ = child.kill();
                panic!("the scenario did not stop within 10 s of signal {sig}");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        assert_eq!(status.code(), Some(130), "signal {sig}");
        // Nothing half-written: the folder holds no files yet (they are
        // written at the end).
        let left: Vec<_> = std::fs::read_dir(&d).map(|r| r.flatten().collect()).unwrap_or_default();
        assert!(left.is_empty(), "{left:?}");
        let _ = std::fs::remove_dir_all(d);
    }
}
