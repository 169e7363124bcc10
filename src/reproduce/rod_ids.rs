//! Results of the planar rod model (`src/rod`): the puckered cylinder of
//! seed 001 and the bilateral confinement of seed 002.

use super::page::{Cmp, Page, Tol, printed};
use super::{Ctx, ReproError};
use crate::plot::chart::{AxisScale, Chart, Series};
use crate::rod::bilateral::{self as bi, BilateralResult, ShapeState};
use crate::rod::commands::{BilateralOptions, SweepOptions, branch_path};
use crate::rod::cylinder as cy;
use crate::theory::bilateral as th;
use crate::theory::puckered_cylinder as pc;
use std::rc::Rc;

fn segs(n: f64, scale: f64, min: usize) -> usize {
    ((n * scale).round() as usize).max(min)
}

fn log_slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx).powi(2)).sum();
    sxy / sxx
}

/// `pucker`: seed 001 §3, fig. 5.
pub fn pucker(ctx: &mut Ctx) -> Result<Page, ReproError> {
    let n = segs(1200.0, ctx.scale, 64);
    let small_eps = vec![0.1, 0.07, 0.05, 0.035];
    ctx.say(&format!("rod cylinder, {n} segments, ε = {small_eps:?}"));
    let small = cy::run(&cy::CylinderParams {
        n_seg: n,
        eps_path: small_eps.clone(),
        ..Default::default()
    });
    ctx.say(&format!("rod cylinder, {n} segments, large-ε branch 0.1 … 0.55"));
    let branch = cy::run(&cy::CylinderParams {
        n_seg: n,
        eps_path: branch_path(),
        ..Default::default()
    });
    ctx.write(
        "cylinder_small_eps.csv",
        cy::to_csv(&small).as_bytes(),
        "small-ε states (θ_c, k_c, ξ, Σ vs ε)",
    )?;
    ctx.write("cylinder_branch.csv", cy::to_csv(&branch).as_bytes(), "large-ε branch")?;
    let mut rows = Vec::new();
    let src = "seed 001 §3 elastica solution (fig. 5), recomputed by theory::puckered_cylinder";
    for q in &small.points {
        if let Some(t) = pc::solve_eps(q.eps_eff) {
            rows.push(Cmp::new(
                &format!("θ_c at ε = {:.4}", q.eps_eff),
                q.theta_c,
                t.theta_c,
                Tol::Rel(0.01),
                "1%, our choice (discretisation)",
                src,
            ));
            rows.push(Cmp::new(
                &format!("b³k_c/B at ε = {:.4}", q.eps_eff),
                q.kc,
                t.kc,
                Tol::Rel(0.01),
                "1%, our choice",
                src,
            ));
        }
    }
    let e: Vec<f64> = small.points.iter().map(|q| q.eps_eff).collect();
    let tc: Vec<f64> = small.points.iter().map(|q| q.theta_c).collect();
    let xi: Vec<f64> = small.points.iter().map(|q| q.xi).collect();
    let qs = "seed 001 §3: \"ξ ≈ bε^(4/3), the contact angle θ_c ≈ ε^(2/3)\"";
    rows.push(Cmp::new(
        "d ln θ_c / d ln ε over ε = 0.035–0.1",
        log_slope(&e, &tc),
        2.0 / 3.0,
        Tol::Abs(0.05),
        "asymptotic law; ε not ≪ 1 here",
        qs,
    ));
    rows.push(Cmp::new(
        "d ln ξ / d ln ε over ε = 0.035–0.1",
        log_slope(&e, &xi),
        4.0 / 3.0,
        Tol::Abs(0.05),
        "asymptotic law; ε not ≪ 1 here",
        qs,
    ));
    let th_small: Vec<(f64, f64, f64)> = e
        .iter()
        .filter_map(|&x| pc::solve_eps(x).map(|t| (x, t.theta_c, t.xi)))
        .collect();
    if th_small.len() >= 2 {
        let ex: Vec<f64> = th_small.iter().map(|t| t.0).collect();
        rows.push(Cmp::info(
            "theory's d ln θ_c / d ln ε over the same ε",
            log_slope(&ex, &th_small.iter().map(|t| t.1).collect::<Vec<_>>()),
            "the same elastica, not yet asymptotic",
        ));
        rows.push(Cmp::info(
            "theory's d ln ξ / d ln ε over the same ε",
            log_slope(&ex, &th_small.iter().map(|t| t.2).collect::<Vec<_>>()),
            "",
        ));
    }
    let with_arc: Vec<&cy::CylinderPoint> = branch.points.iter().filter(|q| q.contact_fraction > 0.05).collect();
    let k = with_arc.len();
    let loss = if k >= 2 {
        let (p, q) = (with_arc[k - 2], with_arc[k - 1]);
        p.eps_eff + (q.eps_eff - p.eps_eff) * p.kc / (p.kc - q.kc)
    } else {
        f64::NAN
    };
    let ql = "seed 001 §3e: \"For ε ≳ 0.48, b³k_c/B < 0 … the system with a single symmetric fold is unstable when ε ≳ 0.48\"";
    rows.push(Cmp::new(
        "ε where k_c → 0 (rod, extrapolated)",
        loss,
        0.48,
        printed(2),
        "printed precision",
        ql,
    ));
    rows.push(Cmp::new(
        "ε where k_c = 0 (theory)",
        pc::force_free_point().eps,
        0.48,
        printed(2),
        "printed precision",
        ql,
    ));
    if let Some(q) = branch.points.iter().find(|q| !q.stable) {
        rows.push(Cmp::info(
            "first unstable state (rod), ε",
            q.eps_eff,
            "Hessian indefinite",
        ));
    }
    // fig. 5: θ_c and ε^(4/3) b³k_c/B vs ε
    let be: Vec<f64> = branch.points.iter().map(|q| q.eps_eff).collect();
    let bth: Vec<f64> = branch.points.iter().map(|q| q.theta_c).collect();
    let bk: Vec<f64> = branch.points.iter().map(|q| q.kc * q.eps_eff.powf(4.0 / 3.0)).collect();
    let th_curve: Vec<(f64, f64, f64)> = (1..=48)
        .filter_map(|i| {
            let eps = 0.01 * i as f64;
            pc::solve_eps(eps).map(|t| (eps, t.theta_c, t.kc * eps.powf(4.0 / 3.0)))
        })
        .collect();
    let c = Chart::new("Fig. 5: puckered cylinder")
        .x_label("epsilon")
        .y_label("theta_c (rad), eps^(4/3) b^3 k_c / B")
        .with(Series::markers("theta_c, rod", &be, &bth))
        .with(Series::line(
            "theta_c, theory",
            &th_curve.iter().map(|t| t.0).collect::<Vec<_>>(),
            &th_curve.iter().map(|t| t.1).collect::<Vec<_>>(),
        ))
        .with(Series::markers("eps^(4/3) k_c, rod", &be, &bk))
        .with(Series::line(
            "eps^(4/3) k_c, theory",
            &th_curve.iter().map(|t| t.0).collect::<Vec<_>>(),
            &th_curve.iter().map(|t| t.2).collect::<Vec<_>>(),
        ));
    let f1 = ctx.chart(
        "pucker",
        &c,
        "θ_c and ε^(4/3) b³k_c/B vs ε: rod model (markers) and theory (lines)",
    )?;
    let cfg = format!(
        "# crumple reproduce pucker: rod::cylinder::CylinderParams (defaults) with\nn_seg = {n}\nsmall_eps_path = {small_eps:?}\nbranch_path = {:?}\n",
        branch_path()
    );
    ctx.write("config.txt", cfg.as_bytes(), "rod-ring parameters")?;
    Ok(Page {
        title: "puckered cylinder".into(),
        summary: "A planar elastic ring (the cross-section of a long cylinder) pushed into a rigid cylinder of smaller radius, as `crumple rod cylinder`: θ_c, b³k_c/B and ξ against the elastica solution of seed 001 §3, and the loss of the symmetric fold along the large-ε branch. The sheet is modelled as a planar rod (the 3D cylinder is uniform along its axis).".into(),
        scaling: format!("Rod ring of {n} segments (default 1200, `--scale` multiplies). The paper's solution is continuous; no other scaling."),
        rows,
        figures: vec![(f1, "fig. 5".into())],
        configs: vec![("config.txt".into(), "rod-ring parameters".into())],
        notes: vec!["The small-ε slopes are local slopes over ε = 0.035–0.1, where the asymptotic laws (ε ≪ 1) are not yet reached; the rows 'theory's d ln … / d ln ε' give the exact elastica's own local slopes over the same ε for comparison.".into()],
        ..Default::default()
    })
}

/// The single h/L0 = 0.1 run of `bilateral-t`.
fn bilateral_run(ctx: &mut Ctx) -> BilateralResult {
    let d = BilateralOptions::default();
    let n = segs(d.segments as f64, ctx.scale, 32);
    let mut p = bi::BilateralParams::seed002(0.1 * 0.235, n);
    p.delta_max = 0.45 * p.l0;
    p.d_delta = d.d_delta * p.l0;
    p.d_delta_min = p.d_delta_min.min(0.1 * p.d_delta);
    p.stop_after_yinyang = Some(20);
    p.shapes_at = [0.02, 0.05, 0.1, 0.2, 0.3, 0.4].iter().map(|x| x * p.l0).collect();
    ctx.say(&format!("rod bilateral h/L0 = 0.1, {n} segments, Δ/L0 ≤ 0.45"));
    bi::run(&p)
}

/// `bilateral-t`: seed 002 figs. 2, 5, eq. 6.
pub fn bilateral_t(ctx: &mut Ctx) -> Result<Page, ReproError> {
    let r = bilateral_run(ctx);
    let p = &r.params;
    ctx.write(
        "bilateral_points.csv",
        bi::points_csv(&r).as_bytes(),
        "T(Δ), motifs, state per step",
    )?;
    ctx.write("bilateral_snaps.csv", bi::snaps_csv(&r).as_bytes(), "snap-throughs")?;
    ctx.write(
        "bilateral_shapes.csv",
        bi::shapes_csv(&r).as_bytes(),
        "shapes (delta,node,x,y)",
    )?;
    let mut rows = Vec::new();
    let q6 = "seed 002 eq. 6: T(Δ) ≃ (BW/h²)(4πΔ/(3hn))², \"quantitatively describes the experiments\" (fig. 5)";
    for b in r.branch_fits() {
        if b.n == 2 {
            continue; // mixes a one-wall two-hump state with the regular one (README)
        }
        rows.push(
            Cmp::new(
                &format!("median T / eq. 6 on the n = {} branch ({} states)", b.n, b.count),
                b.ratio_median,
                1.0,
                Tol::Rel(0.15),
                "15%, our reading: eq. 6 is the linear theory, the paper gives no error bar",
                q6,
            )
            .note(&format!("range {:.3}–{:.3}", b.ratio_min, b.ratio_max)),
        );
        rows.push(
            Cmp::new(
                &format!("median T / exact elastica, n = {}", b.n),
                b.exact_median,
                1.0,
                Tol::Rel(0.02),
                "2%, our choice (resolution)",
                "the nonlinear free segment (rod::elastica) that eq. 6 linearises",
            )
            .note(&format!("range {:.3}–{:.3}", b.exact_min, b.exact_max)),
        );
    }
    if let Some(d) = r.first_delta(ShapeState::SShape) {
        rows.push(Cmp::info("first S-shape, Δ/L0", d / p.l0, ""));
    }
    if let Some(d) = r.first_delta(ShapeState::YinYang) {
        rows.push(Cmp::info(
            "first Yin-Yang, Δ/L0",
            d / p.l0,
            "the Yin-Yang appears without friction",
        ));
    }
    rows.push(Cmp::info(
        "largest |dE/dΔ / T − 1| on smooth steps",
        r.work_check(),
        "T is the energy's derivative",
    ));
    let th_ = th::t_h(p.bw, p.h_eff());
    let x: Vec<f64> = r.points.iter().map(|q| q.delta / p.l0).collect();
    let y: Vec<f64> = r.points.iter().map(|q| q.t / th_).collect();
    let mut c = Chart::new("Figs. 2, 5: T(Delta), h/L0 = 0.1")
        .x_label("Delta / L0")
        .y_label("T / (BW/h^2)")
        .with(Series::line("rod model", &x, &y));
    let xmax = x.iter().cloned().fold(0.0, f64::max);
    for n in 1..=4u32 {
        let he = p.h_eff();
        let (bw, l0) = (p.bw, p.l0);
        c = c.with(Series::function(
            &format!("eq. 6, n = {n}"),
            1e-3,
            xmax.min(0.2),
            100,
            AxisScale::Linear,
            move |d| th::tension(bw, d * l0, n, he) / th::t_h(bw, he),
        ));
    }
    let c = c.y_range(0.0, y.iter().cloned().fold(0.0, f64::max) * 1.1);
    let f1 = ctx.chart("tension", &c, "T(Δ)/T_h of the rod model with eq. 6 for n = 1–4")?;
    ctx.write(
        "config.txt",
        format!("# crumple reproduce bilateral-t: rod::bilateral::BilateralParams\n{p:#?}\n").as_bytes(),
        "rod parameters",
    )?;
    Ok(Page {
        title: "T(Δ) under bilateral confinement".into(),
        summary: "The seed-002 sheet (E = 5 GPa, t = 120 µm, W = 20 cm, L0 = 23.5 cm) compressed between walls at h/L0 = 0.1 by quasi-static continuation (`crumple rod bilateral`); T on each regular n-motif branch against eq. 6 and against the exact elastica of the free segments.".into(),
        scaling: format!("Rod of {} segments, step Δ/L0 = 5e-4 (default 120 segments; `--scale` multiplies). The experiments are continuous sheets.", p.n_seg),
        rows,
        figures: vec![(f1, "T(Δ)".into())],
        configs: vec![("config.txt".into(), "rod parameters".into())],
        notes: vec![
            "Eq. 6 is the linear (small-slope) theory: at Δ/h ~ 1 it overestimates T by 10–15%; against the exact nonlinear segment the rod is within 1–2%.".into(),
            "The n = 2 branch is left out: it mixes a two-hump state touching one wall with the regular one (README, Planar elastica).".into(),
        ],
        ..Default::default()
    })
}

/// The h/L0 sweep shared by `motifs`, `nmax`, `tmax`, `phase`.
fn sweep(ctx: &mut Ctx) -> Result<Rc<Vec<BilateralResult>>, ReproError> {
    let key = format!("bilateral-sweep-{}", ctx.scale);
    ctx.shared(&key, |ctx| {
        let d = BilateralOptions::sweep_default();
        let s = SweepOptions::default();
        let n = segs(d.segments as f64, ctx.scale, 32);
        let mut p = bi::BilateralParams::seed002(d.h_over_l0 * 0.235, n);
        p.delta_max = d.delta_max * p.l0;
        p.d_delta = d.d_delta * p.l0;
        p.d_delta_min = p.d_delta_min.min(0.1 * p.d_delta);
        p.stop_after_yinyang = d.stop_after_yinyang;
        ctx.say(&format!("rod bilateral sweep h/L0 = {:?}", s.ratios));
        // the gaps are independent: run them in parallel
        let ratios = s.ratios.clone();
        let sph = s.segs_per_h * ctx.scale;
        let res: Vec<BilateralResult> = {
            use rayon::prelude::*;
            ratios.par_iter().map(|&q| bi::sweep(&p, &[q], sph).remove(0)).collect()
        };
        Ok(Rc::new(res))
    })
}

fn sweep_files(ctx: &mut Ctx, res: &[BilateralResult]) -> Result<Vec<bi::SweepRow>, ReproError> {
    let rows = bi::sweep_rows(res);
    ctx.write(
        "sweep.csv",
        crate::rod::commands::sweep_csv(&rows).as_bytes(),
        "one line per gap",
    )?;
    let base = &res[0].params;
    ctx.write(
        "config.txt",
        format!(
            "# crumple reproduce rod sweep: rod::bilateral::sweep over h/L0 = {:?}, n_seg = max(base, segs_per_h·L0/h) per gap\n# base parameters (h of the first gap):\n{base:#?}\n",
            rows.iter().map(|r| r.h_over_l0).collect::<Vec<_>>()
        )
        .as_bytes(),
        "rod sweep parameters",
    )?;
    Ok(rows)
}

const SWEEP_SCALING: &str = "Rod of max(120, 10·L0/h) segments per gap, continuation step Δ/L0 = 2e-3 (the README's coarse sweep; `--scale` multiplies the resolution), six gaps h/L0 = 0.05 … 0.25. The experiments used sheets of L0 = 10–23.5 cm with friction; the rod is frictionless.";

/// `motifs`: seed 002 eq. 7.
pub fn motifs(ctx: &mut Ctx) -> Result<Page, ReproError> {
    let res = sweep(ctx)?;
    let _ = sweep_files(ctx, &res)?;
    let mut rows = Vec::new();
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for r in res.iter() {
        let q = r.params.h / r.params.l0;
        for t in r.transitions() {
            rows.push(Cmp::new(
                &format!("h/L0 = {q}: transition {}→{}, (Δ/L0)(2/3)(h/L0)^-2", t.n, t.n + 1),
                t.x_paper,
                0.5 * (t.lo + t.hi),
                Tol::Abs(0.5 * (t.hi - t.lo)),
                &format!("inside the eq. 7 bounds [{}, {}]", t.lo, t.hi),
                "seed 002 eq. 7: n + 2n² ≤ (Δ/L0)(2/3)(h/L0)^(−2) ≤ n + 4n²",
            ));
            xs.push(t.n as f64);
            ys.push(t.x_paper);
        }
    }
    let nmax = xs.iter().cloned().fold(1.0, f64::max);
    let c = Chart::new("Eq. 7: motif transitions")
        .x_label("n (transition n -> n+1)")
        .y_label("(Delta/L0)(2/3)(h/L0)^-2")
        .log_y()
        .with(Series::markers("rod model, all gaps", &xs, &ys))
        .with(Series::function("n + 2n^2", 1.0, nmax, 50, AxisScale::Linear, |n| {
            n + 2.0 * n * n
        }))
        .with(Series::function("n + 4n^2", 1.0, nmax, 50, AxisScale::Linear, |n| {
            n + 4.0 * n * n
        }));
    let f1 = ctx.chart("transitions", &c, "transitions against the eq. 7 bounds")?;
    Ok(Page {
        title: "motif thresholds (eq. 7)".into(),
        summary: "Every n → n+1 snap-through of the h/L0 sweep, in the paper's variable, against the bounds of eq. 7 (single line contact: n + 2n²; 2n + 1 equal contacts: n + 4n²).".into(),
        scaling: SWEEP_SCALING.into(),
        rows,
        figures: vec![(f1, "transitions".into())],
        configs: vec![("config.txt".into(), "rod sweep parameters".into())],
        notes: vec!["Eq. 7 drops Δ against L0 (SPEC slip); the paper's variable is used as printed. The 1→2 point is metastable and scatters with step and resolution (3.2–4.6 at h/L0 = 0.1, README).".into()],
        ..Default::default()
    })
}

/// `nmax`: seed 002 fig. 6.
pub fn nmax(ctx: &mut Ctx) -> Result<Page, ReproError> {
    let res = sweep(ctx)?;
    let srows = sweep_files(ctx, &res)?;
    let q = "seed 002 eq. 12 / fig. 6: n_max ∝ (h/L0)^(−5/6) \"with a prefactor 0.3\"";
    let mut rows = Vec::new();
    for r in &srows {
        rows.push(Cmp::new(
            &format!("n_max at h/L0 = {}", r.h_over_l0),
            r.n_max as f64,
            r.n_max_paper,
            Tol::Abs(1.0),
            "±1 motif (an integer count against a fit to experiments)",
            q,
        ));
    }
    let (c, c2, beta) = bi::fit_n_max(&srows);
    rows.push(Cmp::new(
        "prefactor c of n_max = c (h/L0)^(−5/6)",
        c,
        0.3,
        printed(1),
        "printed precision",
        q,
    ));
    rows.push(
        Cmp::new(
            "free power-law exponent",
            beta,
            -5.0 / 6.0,
            Tol::Abs(0.1),
            "0.1, our choice (6 gaps)",
            q,
        )
        .note(&format!("prefactor {c2:.3}")),
    );
    rows.push(Cmp::new(
        "n_max at h/L0 = 0.2 (the text's statement)",
        srows
            .iter()
            .find(|r| (r.h_over_l0 - 0.2).abs() < 1e-9)
            .map(|r| r.n_max as f64)
            .unwrap_or(f64::NAN),
        1.0,
        Tol::Abs(0.0),
        "exact",
        "seed 002: \"n_max reaches 1 for h/L0 ≥ 0.2\"",
    ));
    let hx: Vec<f64> = srows.iter().map(|r| r.h_eff_over_l0).collect();
    let ny: Vec<f64> = srows.iter().map(|r| r.n_max as f64).collect();
    let ch = Chart::new("Fig. 6: n_max vs h/L0")
        .x_label("h_eff / L0")
        .y_label("n_max")
        .log_x()
        .log_y()
        .with(Series::markers("rod model", &hx, &ny))
        .with(Series::function(
            "0.3 (h/L0)^-5/6",
            0.04,
            0.3,
            50,
            AxisScale::Log10,
            |x| 0.3 * x.powf(-5.0 / 6.0),
        ));
    let f1 = ctx.chart("n_max", &ch, "largest motif count vs the gap")?;
    Ok(Page {
        title: "n_max vs h/L0 (fig. 6)".into(),
        summary: "The largest number of motifs before the S-shape/Yin-Yang in the frictionless rod model, against the experimental law n_max = 0.3 (h/L0)^(−5/6).".into(),
        scaling: SWEEP_SCALING.into(),
        rows,
        figures: vec![(f1, "n_max".into())],
        configs: vec![("config.txt".into(), "rod sweep parameters".into())],
        notes: vec!["The frictionless rod makes more motifs than the experiments at small gaps (prefactor ≈ 0.35 against 0.3, exponent ≈ −1): the experiments have wall friction and finite-width sheets; the rod's friction is implemented but not validated.".into()],
        ..Default::default()
    })
}

/// `tmax`: seed 002 fig. 8.
pub fn tmax(ctx: &mut Ctx) -> Result<Page, ReproError> {
    let res = sweep(ctx)?;
    let srows = sweep_files(ctx, &res)?;
    let mut rows = Vec::new();
    for r in &srows {
        let small = r.h_over_l0 < 0.2;
        let row = Cmp::new(
            &format!("T_max / T_YY at h/L0 = {}", r.h_over_l0),
            r.t_max_over_tyy,
            37.0,
            Tol::Rel(0.2),
            "20%: no error bar is given; our reading",
            "seed 002 fig. 8: T_max ∝ T_YY = BW/(L0^(1/3) h^(5/3)) \"with a multiplicative constant 37\" (small h/L0)",
        );
        rows.push(if small {
            row
        } else {
            row.not_comparable("h/L0 ≥ 0.2: T_max saturates (∝ T_L0), the law is for small h/L0")
        });
        let drow = Cmp::new(
            &format!("Δ/L0 at T_max, h/L0 = {}", r.h_over_l0),
            r.delta_tmax,
            0.44 * r.h_eff_over_l0.cbrt(),
            Tol::Rel(0.2),
            "20%: no error bar is given",
            "seed 002 eq. 13 / fig. 9: Δ_max/L0 = 0.44 (h/L0)^(1/3)",
        );
        rows.push(if small {
            drow
        } else {
            drow.not_comparable("eq. 13 is for small h/L0")
        });
    }
    let hx: Vec<f64> = srows.iter().map(|r| r.h_eff_over_l0).collect();
    let ty: Vec<f64> = srows.iter().map(|r| r.t_max_over_tyy).collect();
    let ch = Chart::new("Fig. 8: T_max / T_YY vs h/L0")
        .x_label("h_eff / L0")
        .y_label("T_max / T_YY")
        .log_x()
        .with(Series::markers("rod model", &hx, &ty))
        .with(Series::line("paper: 37", &[0.04, 0.3], &[37.0, 37.0]));
    let f1 = ctx.chart("t_max", &ch, "largest force before the Yin-Yang, over T_YY")?;
    Ok(Page {
        title: "T_max (fig. 8)".into(),
        summary: "The force maximum before the Yin-Yang snap in the rod sweep, over the Yin-Yang force scale of eq. 14, and where it occurs against eq. 13.".into(),
        scaling: SWEEP_SCALING.into(),
        rows,
        figures: vec![(f1, "T_max/T_YY".into())],
        configs: vec![("config.txt".into(), "rod sweep parameters".into())],
        notes: vec!["The frictionless rod reaches the S-shape and Yin-Yang at larger Δ than the experiments (more motifs first), so T_max/T_YY and Δ_max differ; friction, which the experiments have, is not in these runs.".into()],
        ..Default::default()
    })
}

/// `phase`: seed 002 fig. 9.
pub fn phase(ctx: &mut Ctx) -> Result<Page, ReproError> {
    let res = sweep(ctx)?;
    let srows = sweep_files(ctx, &res)?;
    ctx.write(
        "phase_diagram.csv",
        bi::phase_csv(&res).as_bytes(),
        "every accepted state: h/L0, Δ/L0, n, state",
    )?;
    let mut rows = Vec::new();
    for r in &srows {
        if let Some(d) = r.delta_sshape {
            let row = Cmp::new(
                &format!("first S-shape Δ/L0 at h/L0 = {}", r.h_over_l0),
                d,
                0.44 * r.h_eff_over_l0.cbrt(),
                Tol::Rel(0.2),
                "20%: no error bar is given",
                "seed 002 fig. 9: solid line, eq. 13 with prefactor 0.44",
            );
            rows.push(if r.h_over_l0 < 0.2 {
                row
            } else {
                row.not_comparable("eq. 13 is for small h/L0")
            });
        }
    }
    let mut c = Chart::new("Fig. 9: phase diagram")
        .x_label("h / L0")
        .y_label("Delta / L0");
    for n in 1..=6u32 {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for r in res.iter() {
            for q in r
                .points
                .iter()
                .filter(|q| q.state == ShapeState::Motifs && q.n_motifs == n)
            {
                x.push(r.params.h / r.params.l0);
                y.push(q.delta / r.params.l0);
            }
        }
        if !x.is_empty() {
            c = c.with(Series::markers(&format!("n = {n}"), &x, &y));
        }
    }
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for r in res.iter() {
        for q in r
            .points
            .iter()
            .filter(|q| matches!(q.state, ShapeState::SShape | ShapeState::YinYang))
        {
            x.push(r.params.h / r.params.l0);
            y.push(q.delta / r.params.l0);
        }
    }
    c = c
        .with(Series::markers("S-shape / Yin-Yang", &x, &y))
        .with(Series::function(
            "eq. 13: 0.44 (h/L0)^1/3",
            0.04,
            0.26,
            50,
            AxisScale::Linear,
            |q| 0.44 * q.cbrt(),
        ));
    for n in 1..=3 {
        let nf = n as f64;
        c = c.with(Series::function(
            &format!("eq. 8, n = {n}"),
            0.04,
            0.26,
            50,
            AxisScale::Linear,
            move |q| 6.0 * nf * nf * q * q,
        ));
    }
    let c = c.y_range(0.0, 0.65);
    let f1 = ctx.chart(
        "phase_diagram",
        &c,
        "states of the rod sweep in the (h/L0, Δ/L0) plane with eqs. 8 and 13",
    )?;
    Ok(Page {
        title: "phase diagram (fig. 9)".into(),
        summary: "Every accepted state of the sweep placed in the (h/L0, Δ/L0) plane by its motif count or S-shape/Yin-Yang state, with the paper's lines (eq. 8 for the symmetric patterns, eq. 13 for the nonlinear threshold).".into(),
        scaling: SWEEP_SCALING.into(),
        rows,
        figures: vec![(f1, "phase diagram".into())],
        configs: vec![("config.txt".into(), "rod sweep parameters".into())],
        notes: vec!["The frictionless rod enters the S-shape later than eq. 13 (fitted to experiments with friction) at small gaps.".into()],
        ..Default::default()
    })
}
