//! The `crumple rod` commands: each scenario with small defaults, its
//! comparison table against [`crate::theory`] (returned as text) and its CSV
//! files (written atomically into an output folder, when one is given).
//!
//! * [`euler`]: buckling load at several resolutions → `euler.csv`;
//! * [`elastic_loop`]: loop constant `a` at several resolutions →
//!   `loop.csv`, `loop_shape_n{N}.csv`;
//! * [`cylinder`]: puckered cylinder along an `ε` path → `cylinder.csv`
//!   (`θ_c`, `b³k_c/B`, … vs `ε` with the baseline), `cylinder_shape_eps{ε}.csv`;
//! * [`bilateral`]: one compression → `bilateral_points.csv` (`T(Δ)`),
//!   `bilateral_snaps.csv`, `bilateral_shapes.csv`; with a sweep over `h/L0`
//!   → `phase_diagram.csv`, `sweep.csv` and `sweep_h{h/L0}_points.csv`;
//! * [`validate`]: the longer validation runs (the helper's `examples/validate.rs`).

use super::{bilateral as bi, cylinder as cy, elastic_loop as el, euler as eu};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Errors of the rod commands.
#[derive(Debug, thiserror::Error)]
pub enum RodError {
    /// Bad option values (exit status 2).
    #[error("{0}")]
    Input(String),
    /// A file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

fn input<T>(msg: String) -> Result<T, RodError> {
    Err(RodError::Input(msg))
}

use crate::output::Sink;

impl From<crate::output::SinkError> for RodError {
    fn from(e: crate::output::SinkError) -> Self {
        match e {
            crate::output::SinkError::Write { path, source } => RodError::Io { path, source },
            other => RodError::Input(other.to_string()),
        }
    }
}

fn check_segments(segments: &[usize], min: usize) -> Result<(), RodError> {
    if segments.is_empty() {
        return input("--segments: give at least one segment count".into());
    }
    if let Some(n) = segments.iter().find(|&&n| n < min) {
        return input(format!("--segments {n}: at least {min} segments are needed"));
    }
    if let Some(n) = segments.iter().find(|&&n| n > 100_000) {
        return input(format!("--segments {n}: at most 100000 segments"));
    }
    Ok(())
}

fn finite_in(name: &str, v: f64, lo: f64, hi: f64) -> Result<(), RodError> {
    if !(v.is_finite() && v > lo && v < hi) {
        return input(format!("{name} {v}: must lie strictly between {lo} and {hi}"));
    }
    Ok(())
}

/// Options of `crumple rod euler`.
#[derive(Clone, Debug)]
pub struct EulerOptions {
    /// Resolutions (segments).
    pub segments: Vec<usize>,
    /// End shortening of the post-buckled check, `Δ/L0`.
    pub post_delta: f64,
}

impl Default for EulerOptions {
    fn default() -> Self {
        Self {
            segments: vec![50, 100, 200],
            post_delta: 1e-3,
        }
    }
}

/// CSV of Euler runs: one line per resolution.
pub fn euler_csv(runs: &[(usize, eu::EulerResult)]) -> String {
    let mut s = String::from(
        "n_seg,t_crit,t_theory,t_crit_over_theory,delta_crit,t_post,dedelta_post,mid_deflection,mid_deflection_theory,escapes\n",
    );
    for (n, r) in runs {
        let _ = writeln!(
            s,
            "{n},{},{},{},{},{},{},{},{},{}",
            r.t_crit,
            r.t_theory,
            r.t_crit / r.t_theory,
            r.delta_crit,
            r.t_post,
            r.dedelta_post,
            r.mid_deflection,
            r.mid_deflection_theory,
            r.escapes
        );
    }
    s
}

/// `crumple rod euler`.
pub fn euler(o: &EulerOptions, out: Option<&Path>, overwrite: bool) -> Result<String, RodError> {
    check_segments(&o.segments, 4)?;
    finite_in("--post-delta", o.post_delta, 0.0, 0.05)?;
    let mut sink = Sink::new(out, overwrite)?;
    let clock = Instant::now();
    let mut text = String::new();
    let mut runs = Vec::new();
    for &n in &o.segments {
        let r = eu::run(&eu::EulerParams {
            n_seg: n,
            post_delta_over_l0: o.post_delta,
            ..Default::default()
        });
        let _ = writeln!(text, "n_seg = {n}");
        text.push_str(&eu::table(&r));
        runs.push((n, r));
    }
    text.push_str("Euler load ratio T_crit / (4 pi^2 BW/L0^2) (target: within 1 %):\n");
    for (n, r) in &runs {
        let _ = writeln!(text, "  n_seg {n:>6}: {:.5}", r.t_crit / r.t_theory);
    }
    let _ = writeln!(text, "[euler: {:.1} s]", clock.elapsed().as_secs_f64());
    sink.write("euler.csv", euler_csv(&runs))?;
    text.push_str(&sink.footer());
    Ok(text)
}

/// Options of `crumple rod loop`.
#[derive(Clone, Debug)]
pub struct LoopOptions {
    /// Resolutions (segments).
    pub segments: Vec<usize>,
}

impl Default for LoopOptions {
    fn default() -> Self {
        Self {
            segments: vec![50, 100, 200],
        }
    }
}

/// CSV of elastic-loop runs: one line per resolution.
pub fn loop_csv(runs: &[(usize, el::LoopResult)]) -> String {
    let mut s =
        String::from("n_seg,energy,a,a_theory,alpha_deg,b_over_l,depth_over_l,stretch_fraction,converged,stable\n");
    for (n, r) in runs {
        let _ = writeln!(
            s,
            "{n},{},{},{},{},{},{},{},{},{}",
            r.energy,
            r.a,
            r.a_theory,
            r.alpha_deg,
            r.b_over_l,
            r.depth_over_l,
            r.stretch_fraction,
            r.converged,
            r.stable
        );
    }
    s
}

/// `crumple rod loop`.
pub fn elastic_loop(o: &LoopOptions, out: Option<&Path>, overwrite: bool) -> Result<String, RodError> {
    check_segments(&o.segments, 16)?;
    let mut sink = Sink::new(out, overwrite)?;
    let clock = Instant::now();
    let mut text = String::new();
    let mut runs = Vec::new();
    for &n in &o.segments {
        let r = el::run(&el::LoopParams {
            n_seg: n,
            ..Default::default()
        });
        let _ = writeln!(text, "n_seg = {n}");
        text.push_str(&el::table(&r));
        sink.write(&format!("loop_shape_n{n}.csv"), cy::shape_csv(&r.shape))?;
        runs.push((n, r));
    }
    text.push_str("loop constant a = E l / BW (theory ");
    let _ = writeln!(text, "{:.4}):", crate::theory::elastic_loop::solve().a);
    for (n, r) in &runs {
        let _ = writeln!(
            text,
            "  n_seg {n:>6}: a = {:.4}  converged {} stable {}",
            r.a, r.converged, r.stable
        );
    }
    let _ = writeln!(text, "[loop: {:.1} s]", clock.elapsed().as_secs_f64());
    sink.write("loop.csv", loop_csv(&runs))?;
    text.push_str(&sink.footer());
    Ok(text)
}

/// Options of `crumple rod cylinder`.
#[derive(Clone, Debug)]
pub struct CylinderOptions {
    /// Segments of the ring.
    pub segments: usize,
    /// `ε` path, visited in order.
    pub eps: Vec<f64>,
    /// Follow the large-`ε` branch (0.1 … 0.55) to the loss of the symmetric fold.
    pub branch: bool,
}

impl Default for CylinderOptions {
    fn default() -> Self {
        Self {
            segments: 1200,
            eps: vec![0.1, 0.07, 0.05, 0.035],
            branch: false,
        }
    }
}

/// The `ε` path of the large-`ε` branch: coarse to 0.45, fine to 0.49, then to 0.55.
pub fn branch_path() -> Vec<f64> {
    let mut path: Vec<f64> = (2..=9).map(|k| 0.05 * k as f64).collect();
    path.extend((1..=40).map(|k| 0.45 + 0.001 * k as f64));
    path.extend((1..=6).map(|k| 0.49 + 0.01 * k as f64));
    path
}

/// Compact table of a branch, and where the symmetric fold is lost.
pub fn branch_table(r: &cy::CylinderResult) -> String {
    use crate::theory::puckered_cylinder as pc;
    let mut s = String::from("eps_eff  theta_c  theory   b3kc/B   theory   contact  asym      stable\n");
    for q in &r.points {
        let th = pc::solve_eps(q.eps_eff);
        let g = |f: fn(&pc::Pucker) -> f64| th.as_ref().map(f).unwrap_or(f64::NAN);
        let _ = writeln!(
            s,
            "{:.4}  {:.5}  {:.5}  {:8.4}  {:8.4}  {:.3}  {:.2e}  {}",
            q.eps_eff,
            q.theta_c,
            g(|t| t.theta_c),
            q.kc,
            g(|t| t.kc),
            q.contact_fraction,
            q.asymmetry,
            q.stable
        );
    }
    let with_arc: Vec<&cy::CylinderPoint> = r.points.iter().filter(|q| q.contact_fraction > 0.05).collect();
    let lost = r.points.iter().find(|q| q.contact_fraction <= 0.05);
    if let (Some(a), Some(b)) = (with_arc.last(), lost) {
        let n = with_arc.len();
        let ext = if n >= 2 {
            let (p, q) = (with_arc[n - 2], with_arc[n - 1]);
            p.eps_eff + (q.eps_eff - p.eps_eff) * p.kc / (p.kc - q.kc)
        } else {
            f64::NAN
        };
        let _ = writeln!(
            s,
            "symmetric fold with a contact arc: last at eps = {:.4}, lost at eps = {:.4}; \
             k_c extrapolated to 0 at eps = {ext:.4} (theory 0.4776, paper ~0.48)",
            a.eps_eff, b.eps_eff
        );
    }
    if let Some(q) = r.points.iter().find(|q| !q.stable) {
        let _ = writeln!(s, "first unstable (Hessian indefinite) state at eps = {:.4}", q.eps_eff);
    }
    s
}

/// `crumple rod cylinder`.
pub fn cylinder(o: &CylinderOptions, out: Option<&Path>, overwrite: bool) -> Result<String, RodError> {
    check_segments(&[o.segments], 64)?;
    let eps = if o.branch { branch_path() } else { o.eps.clone() };
    if eps.is_empty() {
        return input("--eps: give at least one value".into());
    }
    for &e in &eps {
        finite_in("--eps", e, 0.0, 1.0)?;
    }
    let mut sink = Sink::new(out, overwrite)?;
    let clock = Instant::now();
    let r = cy::run(&cy::CylinderParams {
        n_seg: o.segments,
        eps_path: eps,
        ..Default::default()
    });
    let mut text = if o.branch { branch_table(&r) } else { cy::table(&r) };
    let _ = writeln!(
        text,
        "[cylinder: {:.1} s, {} states]",
        clock.elapsed().as_secs_f64(),
        r.points.len()
    );
    sink.write(
        if o.branch {
            "cylinder_branch.csv"
        } else {
            "cylinder.csv"
        },
        cy::to_csv(&r),
    )?;
    for q in &r.points {
        if !o.branch || [0.3, 0.47, 0.5, 0.55].iter().any(|e| (q.eps - e).abs() < 1e-9) {
            sink.write(&format!("cylinder_shape_eps{}.csv", q.eps), cy::shape_csv(&q.shape))?;
        }
    }
    text.push_str(&sink.footer());
    Ok(text)
}

/// Options of `crumple rod bilateral` (seed-002 sheet, `L0 = 23.5 cm`).
#[derive(Clone, Debug)]
pub struct BilateralOptions {
    /// Wall gap `h/L0` (seed-002 figures 2b/3b: `h = 10 mm`, 0.04255).
    pub h_over_l0: f64,
    /// Segments.
    pub segments: usize,
    /// Largest compression `Δ/L0`.
    pub delta_max: f64,
    /// Nominal step `Δ/L0`.
    pub d_delta: f64,
    /// Wall friction coefficient.
    pub mu: f64,
    /// Stop this many steps after the Yin-Yang appears (`None`: go on).
    pub stop_after_yinyang: Option<usize>,
    /// Record shapes at these `Δ/L0`.
    pub shapes_at: Vec<f64>,
}

impl Default for BilateralOptions {
    fn default() -> Self {
        Self {
            h_over_l0: 0.1,
            segments: 120,
            delta_max: 0.12,
            d_delta: 5e-4,
            mu: 0.0,
            stop_after_yinyang: Some(20),
            shapes_at: vec![0.02, 0.04, 0.06, 0.08, 0.1],
        }
    }
}

impl BilateralOptions {
    /// Defaults of the base run of a sweep: coarse steps, on to `Δ/L0 = 0.6`,
    /// stop 3 steps after the Yin-Yang.
    pub fn sweep_default() -> Self {
        Self {
            h_over_l0: 0.01 / 0.235,
            segments: 120,
            delta_max: 0.6,
            d_delta: 2e-3,
            mu: 0.0,
            stop_after_yinyang: Some(3),
            shapes_at: Vec::new(),
        }
    }
}

/// Options of `crumple rod bilateral --sweep`.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Gaps `h/L0`.
    pub ratios: Vec<f64>,
    /// Segments per gap: `n_seg = max(segments, segs_per_h · L0/h)`.
    pub segs_per_h: f64,
}

impl Default for SweepOptions {
    fn default() -> Self {
        Self {
            ratios: vec![0.05, 0.07, 0.1, 0.15, 0.2, 0.25],
            segs_per_h: 10.0,
        }
    }
}

fn bilateral_params(o: &BilateralOptions) -> Result<bi::BilateralParams, RodError> {
    check_segments(&[o.segments], 16)?;
    finite_in("--h-over-l0", o.h_over_l0, 0.0, 0.5)?;
    finite_in("--delta-max", o.delta_max, 0.0, 0.9)?;
    finite_in("--d-delta", o.d_delta, 0.0, o.delta_max.max(1e-300))?;
    if !(o.mu.is_finite() && o.mu >= 0.0) {
        return input(format!("--mu {}: must be ≥ 0", o.mu));
    }
    for &d in &o.shapes_at {
        finite_in("--shapes-at", d, 0.0, 1.0)?;
    }
    let mut p = bi::BilateralParams::seed002(o.h_over_l0 * 0.235, o.segments);
    if p.h_eff() <= 0.0 {
        return input(format!(
            "--h-over-l0 {}: the gap is not wider than the sheet",
            o.h_over_l0
        ));
    }
    p.delta_max = o.delta_max * p.l0;
    p.d_delta = o.d_delta * p.l0;
    p.d_delta_min = p.d_delta_min.min(0.1 * p.d_delta);
    p.mu = o.mu;
    p.stop_after_yinyang = o.stop_after_yinyang;
    p.shapes_at = o.shapes_at.iter().map(|d| d * p.l0).collect();
    Ok(p)
}

fn snaps_text(r: &bi::BilateralResult) -> String {
    let l0 = r.params.l0;
    let mut s = String::from("snap-throughs (Delta/L0, T before -> after (N), humps, contact motifs, state):\n");
    for e in &r.snaps {
        let _ = writeln!(
            s,
            "  {:.5} -> {:.5}  T {:.4} -> {:.4}  n {} -> {}  nc {} -> {}  {} -> {}",
            e.delta_before / l0,
            e.delta_after / l0,
            e.t_before,
            e.t_after,
            e.n_before,
            e.n_after,
            e.nc_before,
            e.nc_after,
            e.state_before.name(),
            e.state_after.name()
        );
    }
    s
}

/// Run one compression and write `{prefix}_points.csv`, `_snaps.csv`, `_shapes.csv`.
fn bilateral_one(p: &bi::BilateralParams, prefix: &str, sink: &mut Sink) -> Result<String, RodError> {
    let r = bi::run(p);
    let mut text = bi::table(&r);
    text.push_str(&snaps_text(&r));
    let _ = writeln!(
        text,
        "[bilateral: {:.1} s, {} steps, n_seg {}]",
        r.seconds,
        r.points.len(),
        p.n_seg
    );
    sink.write(&format!("{prefix}_points.csv"), bi::points_csv(&r))?;
    sink.write(&format!("{prefix}_snaps.csv"), bi::snaps_csv(&r))?;
    sink.write(&format!("{prefix}_shapes.csv"), bi::shapes_csv(&r))?;
    Ok(text)
}

/// CSV of the sweep summaries (one line per gap).
pub fn sweep_csv(rows: &[bi::SweepRow]) -> String {
    let mut s = String::from(
        "h_over_l0,h_eff_over_l0,n_seg,n_max,n_max_contact,n_max_paper,n_limit_linear,delta_sshape,delta_yinyang,delta_tmax,t_max,t_max_over_tyy,seconds\n",
    );
    let f = |v: Option<f64>| v.map(|d| d.to_string()).unwrap_or_default();
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.h_over_l0,
            r.h_eff_over_l0,
            r.n_seg,
            r.n_max,
            r.n_max_contact,
            r.n_max_paper,
            r.n_limit_linear,
            f(r.delta_sshape),
            f(r.delta_yinyang),
            r.delta_tmax,
            r.t_max,
            r.t_max_over_tyy,
            r.seconds
        );
    }
    s
}

fn sweep_run(base: &bi::BilateralParams, s: &SweepOptions, sink: &mut Sink) -> Result<String, RodError> {
    if s.ratios.is_empty() {
        return input("--ratios: give at least one h/L0".into());
    }
    for &q in &s.ratios {
        finite_in("--ratios", q, 0.0, 0.5)?;
    }
    finite_in("--segs-per-h", s.segs_per_h, 0.0, 1e4)?;
    let clock = Instant::now();
    let res = bi::sweep(base, &s.ratios, s.segs_per_h);
    let rows = bi::sweep_rows(&res);
    let mut text = bi::sweep_table(&rows);
    let _ = writeln!(text, "[sweep: {:.1} s]", clock.elapsed().as_secs_f64());
    sink.write("phase_diagram.csv", bi::phase_csv(&res))?;
    sink.write("sweep.csv", sweep_csv(&rows))?;
    for r in &res {
        sink.write(
            &format!("sweep_h{:.4}_points.csv", r.params.h / r.params.l0),
            bi::points_csv(r),
        )?;
    }
    Ok(text)
}

/// `crumple rod bilateral` (one compression, or the `h/L0` sweep when `sweep` is given).
pub fn bilateral(
    o: &BilateralOptions,
    sweep: Option<&SweepOptions>,
    out: Option<&Path>,
    overwrite: bool,
) -> Result<String, RodError> {
    let p = bilateral_params(o)?;
    let mut sink = Sink::new(out, overwrite)?;
    let mut text = match sweep {
        None => bilateral_one(&p, "bilateral", &mut sink)?,
        Some(s) => sweep_run(&p, s, &mut sink)?,
    };
    text.push_str(&sink.footer());
    Ok(text)
}

/// Sections of `crumple rod validate`.
pub const VALIDATE_SECTIONS: [&str; 6] = ["euler", "loop", "cylinder", "bilateral", "friction", "sweep"];

/// `crumple rod validate`: the long validation runs (helper's
/// `examples/validate.rs`). `fine` selects the fine sweep.
pub fn validate(sections: &[String], fine: bool, out: Option<&Path>, overwrite: bool) -> Result<String, RodError> {
    if let Some(s) = sections.iter().find(|s| !VALIDATE_SECTIONS.contains(&s.as_str())) {
        return input(format!(
            "unknown validation section {s:?} (expected one of {})",
            VALIDATE_SECTIONS.join(", ")
        ));
    }
    let want = |s: &str| sections.is_empty() || sections.iter().any(|x| x == s);
    let mut sink = Sink::new(out, overwrite)?;
    let mut text = String::new();
    if want("euler") {
        let o = EulerOptions::default();
        let clock = Instant::now();
        let runs: Vec<(usize, eu::EulerResult)> = o
            .segments
            .iter()
            .map(|&n| {
                (
                    n,
                    eu::run(&eu::EulerParams {
                        n_seg: n,
                        ..Default::default()
                    }),
                )
            })
            .collect();
        for (n, r) in &runs {
            let _ = writeln!(text, "n_seg = {n}");
            text.push_str(&eu::table(r));
        }
        sink.write("euler.csv", euler_csv(&runs))?;
        let _ = writeln!(text, "[euler: {:.1} s]\n", clock.elapsed().as_secs_f64());
    }
    if want("loop") {
        let clock = Instant::now();
        let mut runs = Vec::new();
        for n in [50, 100, 200, 400] {
            let r = el::run(&el::LoopParams {
                n_seg: n,
                ..Default::default()
            });
            let _ = writeln!(text, "n_seg = {n}");
            text.push_str(&el::table(&r));
            if n == 200 {
                sink.write("loop_shape.csv", cy::shape_csv(&r.shape))?;
            }
            runs.push((n, r));
        }
        sink.write("loop.csv", loop_csv(&runs))?;
        let _ = writeln!(text, "[loop: {:.1} s]\n", clock.elapsed().as_secs_f64());
    }
    if want("cylinder") {
        let clock = Instant::now();
        let r_small = cy::run(&cy::CylinderParams {
            eps_path: vec![0.1, 0.07, 0.05, 0.035, 0.025, 0.02],
            ..Default::default()
        });
        let r_big = cy::run(&cy::CylinderParams {
            eps_path: branch_path(),
            ..Default::default()
        });
        text.push_str(&cy::table(&r_small));
        text.push_str(&branch_table(&r_big));
        sink.write("cylinder_small.csv", cy::to_csv(&r_small))?;
        sink.write("cylinder_branch.csv", cy::to_csv(&r_big))?;
        for q in &r_big.points {
            for e in [0.3, 0.47, 0.5, 0.55] {
                if (q.eps - e).abs() < 1e-9 {
                    sink.write(&format!("cylinder_shape_eps{e}.csv"), cy::shape_csv(&q.shape))?;
                }
            }
        }
        let _ = writeln!(text, "[cylinder: {:.1} s]\n", clock.elapsed().as_secs_f64());
    }
    if want("bilateral") {
        // the seed-002 configuration of fig. 2b / 3b: h = 10 mm, L0 = 23.5 cm
        let mut p = bi::BilateralParams::seed002(0.010, 400);
        p.delta_max = 0.5 * p.l0;
        p.shapes_at = [0.01, 0.02, 0.04, 0.06, 0.08, 0.1, 0.12, 0.15, 0.2, 0.25, 0.3]
            .iter()
            .map(|d| d * p.l0)
            .collect();
        text.push_str(&bilateral_one(&p, "bilateral_h10", &mut sink)?);
        text.push('\n');
    }
    if want("friction") {
        let mut p = bi::BilateralParams::seed002(0.0235, 200);
        p.delta_max = 0.12 * p.l0;
        let r0 = bi::run(&p);
        p.mu = 0.3;
        let r1 = bi::run(&p);
        text.push_str(&bi::table(&r1));
        text.push_str("Delta/L0   T(mu=0)   T(mu=0.3)   n(mu=0) n(mu=0.3)\n");
        for d in [0.03, 0.045, 0.06, 0.08, 0.1, 0.12] {
            let a = r0.points.iter().find(|q| q.delta >= d * p.l0 - 1e-12);
            let b = r1.points.iter().find(|q| q.delta >= d * p.l0 - 1e-12);
            if let (Some(a), Some(b)) = (a, b) {
                let _ = writeln!(
                    text,
                    "{d:.3}    {:.4}    {:.4}    {}  {}",
                    a.t, b.t, a.n_motifs, b.n_motifs
                );
            }
        }
        sink.write("bilateral_friction_points.csv", bi::points_csv(&r1))?;
        let _ = writeln!(text, "[friction: {:.1} + {:.1} s]\n", r0.seconds, r1.seconds);
    }
    if want("sweep") {
        let mut base = bi::BilateralParams::seed002(0.01, if fine { 160 } else { 120 });
        base.delta_max = 0.6 * base.l0;
        base.d_delta = if fine { 1e-3 } else { 2e-3 } * base.l0;
        base.stop_after_yinyang = Some(3);
        let s = SweepOptions {
            ratios: if fine {
                vec![0.03, 0.04, 10.0 / 235.0, 0.05, 0.07, 0.1, 0.15, 0.2, 0.25]
            } else {
                SweepOptions::default().ratios
            },
            segs_per_h: if fine { 12.0 } else { 10.0 },
        };
        text.push_str(&sweep_run(&base, &s, &mut sink)?);
    }
    text.push_str(&sink.footer());
    Ok(text)
}
