//! Results recomputed from the theory baselines (and the rod model for the
//! loop): `loop`, `fold-scroll`, `dcone-theory`.

use super::page::{Cmp, Page, Tol, printed};
use super::{Ctx, ReproError};
use crate::plot::chart::{AxisScale, Chart, Series};
use crate::rod::elastic_loop as rl;
use crate::theory::{conical_elastica as ce, elastic_loop as tl, fold};

/// Segment counts of the rod loop at a scale factor.
fn loop_segments(scale: f64) -> Vec<usize> {
    [50.0, 100.0, 200.0, 400.0]
        .iter()
        .map(|n| ((n * scale).round() as usize).max(16))
        .collect()
}

/// `loop`: thesis §2.3.
pub fn elastic_loop(ctx: &mut Ctx) -> Result<Page, ReproError> {
    let th = tl::solve();
    let segs = loop_segments(ctx.scale);
    let mut runs = Vec::new();
    for &n in &segs {
        ctx.say(&format!("rod loop, {n} segments"));
        let r = rl::run(&rl::LoopParams {
            n_seg: n,
            ..Default::default()
        });
        ctx.write(
            &format!("loop_shape_n{n}.csv"),
            crate::rod::cylinder::shape_csv(&r.shape).as_bytes(),
            &format!("rod loop shape at {n} segments (x,y per node)"),
        )?;
        runs.push((n, r));
    }
    ctx.write(
        "loop.csv",
        crate::rod::commands::loop_csv(&runs).as_bytes(),
        "rod loop per resolution",
    )?;
    let q = "thesis eq. 2.21: \"E_el = aκL/l, a ≈ 18.33\"";
    let qa = "thesis §2.3: \"α ≈ 27.54° is the angle at the point b ≈ 0.163 l … C0 ≈ 6.05/l\"";
    let mut rows = vec![
        Cmp::new(
            "a, theory (shooting on eq. 2.19)",
            th.a,
            18.33,
            printed(2),
            "printed precision",
            q,
        ),
        Cmp::new(
            "α (deg), theory",
            th.alpha.to_degrees(),
            27.54,
            printed(2),
            "printed precision",
            qa,
        ),
        Cmp::new("b/l, theory", th.b_over_l, 0.163, printed(3), "printed precision", qa),
        Cmp::new("C0 l, theory", th.c0_l, 6.05, printed(2), "printed precision", qa)
            .note("6.0553 rounds to 6.06: the thesis truncates (a 0.09% difference)"),
    ];
    let (n_fine, fine) = runs
        .last()
        .map(|(n, r)| (*n, r.clone()))
        .expect("at least one resolution");
    rows.push(
        Cmp::new(
            &format!("a, rod model at {n_fine} segments"),
            fine.a,
            18.33,
            printed(2),
            "printed precision",
            q,
        )
        .note(if fine.converged && fine.stable {
            "converged, stable"
        } else {
            "NOT converged/stable"
        }),
    );
    rows.push(Cmp::new(
        &format!("α (deg), rod model at {n_fine} segments"),
        fine.alpha_deg,
        27.54,
        Tol::Abs(0.05),
        "printed precision + discretisation",
        qa,
    ));
    rows.push(Cmp::new(
        &format!("b/l, rod model at {n_fine} segments"),
        fine.b_over_l,
        0.163,
        printed(3),
        "printed precision",
        qa,
    ));
    for (n, r) in &runs[..runs.len() - 1] {
        rows.push(Cmp::info(
            &format!("a, rod model at {n} segments"),
            r.a,
            "convergence (second order in 1/n)",
        ));
    }
    let ns: Vec<f64> = runs.iter().map(|(n, _)| *n as f64).collect();
    let errs: Vec<f64> = runs.iter().map(|(_, r)| (r.a - th.a).abs().max(1e-12)).collect();
    let c = Chart::new("Elastic loop: |a_rod − a_theory| vs segments")
        .x_label("segments")
        .y_label("|a − 18.3331|")
        .log_x()
        .log_y()
        .with(Series::line_markers("rod model", &ns, &errs))
        .with(Series::function(
            "∝ n^-2",
            ns[0],
            ns[ns.len() - 1],
            20,
            AxisScale::Log10,
            |n| errs[0] * (ns[0] / n).powi(2),
        ));
    let f1 = ctx.chart(
        "loop_convergence",
        &c,
        "convergence of the rod loop constant to the theory",
    )?;
    let (xs, ys): (Vec<f64>, Vec<f64>) = fine.shape.iter().map(|p| (p[0], p[1])).unzip();
    let c2 = Chart::new("Elastic loop shape (rod model)")
        .x_label("x (m)")
        .y_label("y (m)")
        .with(Series::line(&format!("rod, {n_fine} segments"), &xs, &ys));
    let f2 = ctx.chart("loop_shape", &c2, "shape of the loop (rod model)")?;
    let cfg = format!(
        "# crumple reproduce loop: rod::elastic_loop::LoopParams (defaults) at these resolutions\nsegments = {segs:?}\n{:#?}\n",
        rl::LoopParams::default()
    );
    ctx.write("config.txt", cfg.as_bytes(), "the rod-loop parameters used")?;
    Ok(Page {
        title: "elastic loop constant".into(),
        summary: "The racket-shaped loop of a strip whose ends are clamped together (thesis fig. 2.3): the theory solves the elastica eq. 2.19 (with the known slip: Θ′² − λ sin Θ = C0²) by shooting, the rod model minimises the discrete elastica of `crumple rod loop`.".into(),
        scaling: format!("No scaling down: the rod runs at {segs:?} segments (`--scale` multiplies them)."),
        rows,
        figures: vec![(f1, "|a − a_theory| vs segments".into()), (f2, "loop shape".into())],
        configs: vec![("config.txt".into(), "rod-loop parameters".into())],
        notes: vec!["Both the theory (18.3331) and the rod model agree with the thesis' a ≈ 18.33 to its printed precision; the rod converges at second order.".into()],
        ..Default::default()
    })
}

/// `fold-scroll`: thesis §5.1, fig. 5.2, §5.3.
pub fn fold_scroll(ctx: &mut Ctx) -> Result<Page, ReproError> {
    let a = tl::solve().a;
    let lf = fold::fold_critical_size(a, 1.0, 1.0);
    let lr = fold::scroll_critical_size(1.0, 1.0);
    let (_, lf_num) = fold::fold_numeric(a, 1.0, 1.0, 50.0);
    let (_, lr_num) = fold::scroll_numeric(1.0, 1.0, 50.0);
    let ex = fold::thesis_examples(a);
    let q51 = "thesis §5.1: \"If L > L_f* = 2√(2aκ/W) the fold is stable\" (with a ≈ 18.33: 12.11)";
    let qr = "thesis §5.1: \"L > L_r* = 3π√(3κ/2W)\" (= 11.54)";
    let q53 = "thesis §5.3: \"These values of κ and W yield L* ≈ 8 nm, and a loop length l of only ≈ 4 nm\"";
    let rows = vec![
        Cmp::new(
            "L_f*/√(κ/W), numerical root of min E_f",
            lf_num,
            2.0 * (2.0f64 * 18.33).sqrt(),
            Tol::Rel(1e-3),
            "formula with the printed a",
            q51,
        ),
        Cmp::new(
            "L_r*/√(κ/W), numerical root of min E_r",
            lr_num,
            3.0 * std::f64::consts::PI * 1.5f64.sqrt(),
            Tol::Rel(1e-6),
            "closed form",
            qr,
        ),
        Cmp::new(
            "L_r*/L_f*",
            lr / lf,
            1.0,
            Tol::Rel(0.1),
            "\"almost equal\" read as within 10%",
            "thesis §5.1: \"L_r* ≈ L_f* = L*\"",
        ),
        Cmp::new(
            "graphene L* (nm), κ = 1 eV, W = 0.3 J/m²",
            ex.graphene_l_star * 1e9,
            8.0,
            Tol::Abs(0.5),
            "one significant figure",
            q53,
        )
        .note("the thesis' own formula gives 8.85 nm; its 8 nm is rounded down"),
        Cmp::new(
            "graphene loop l* (nm)",
            ex.graphene_loop * 1e9,
            4.0,
            Tol::Abs(0.5),
            "one significant figure",
            q53,
        )
        .note("the formula gives 4.43 nm"),
        Cmp::new(
            "graphene W (J/m²) from 52 meV/atom",
            ex.graphene_w,
            0.3,
            Tol::Abs(0.05),
            "one significant figure",
            "thesis §5.3: \"The exfoliation energy 52 meV/atom … results in W ≈ 0.3 J/m²\"",
        ),
        Cmp::new(
            "L/L* at WL²/κ = 10⁴",
            ex.ratio_l_over_lstar_1e4,
            8.0,
            Tol::Abs(0.5),
            "one significant figure",
            "thesis §5.2: \"(WL²/κ = 10⁴, L ≈ 8L*)\"",
        ),
        Cmp::new(
            "biomembrane L* (µm), κ = 0.3 eV, W = 1e-6",
            ex.bio_l_star_low * 1e6,
            3.0,
            Tol::Abs(0.5),
            "one significant figure",
            "thesis §5.3: \"W = 10⁻⁶ J/m² would have L* ≈ 3–4 µm\"",
        ),
        Cmp::new(
            "biomembrane L* (µm), κ = 0.6 eV, W = 1e-6",
            ex.bio_l_star_high * 1e6,
            4.0,
            Tol::Abs(0.5),
            "one significant figure",
            "thesis §5.3: \"L* ≈ 3–4 µm\"",
        ),
        Cmp::info(
            "fold–scroll crossover L/√(κ/W)",
            fold::fold_scroll_crossover(a, 1.0, 1.0) / 1.0,
            "scroll lower above",
        ),
    ];
    // fig. 5.2: energy per area over W vs L/sqrt(κ/W)
    let lo = 4.0;
    let hi = 60.0;
    let ef = |l: f64| fold::fold_minimum(a, 1.0, 1.0, l).energy / (l * l);
    let er = |l: f64| fold::scroll_minimum(1.0, 1.0, l).energy / (l * l);
    let c = Chart::new("Fig. 5.2: fold and scroll energy per area")
        .x_label("L / sqrt(kappa/W)")
        .y_label("E / (W L^2)")
        .log_x()
        .y_range(-0.6, 0.6)
        .with(Series::function(
            "once folded, min over l",
            lo,
            hi,
            200,
            AxisScale::Log10,
            ef,
        ))
        .with(Series::function(
            "scrolled, min over R",
            lo,
            hi,
            200,
            AxisScale::Log10,
            er,
        ))
        .with(Series::line("L_f*", &[lf, lf], &[-0.6, 0.6]))
        .with(Series::line("-W A/2 (fold limit)", &[lo, hi], &[-0.5, -0.5]));
    let f1 = ctx.chart(
        "fold_scroll_energy",
        &c,
        "fig. 5.2: minimal fold and scroll energies per area vs L",
    )?;
    ctx.write(
        "config.txt",
        format!("# crumple reproduce fold-scroll: theory::fold with the loop constant a = {a} from theory::elastic_loop; lengths in sqrt(kappa/W)\n").as_bytes(),
        "parameters",
    )?;
    Ok(Page {
        title: "fold and scroll energies, L*".into(),
        summary: "Eqs. 5.1–5.2 minimised over the loop length l and the scroll radius R (closed forms and Brent's method), with a from the elastic loop (18.3331). Physical examples of §5.3 recomputed from the formulas.".into(),
        scaling: "Theory: no size.".into(),
        rows,
        figures: vec![(f1, "fold and scroll energies (fig. 5.2)".into())],
        configs: vec![("config.txt".into(), "parameters".into())],
        notes: vec![
            "Not simulated here: an engine check of L* exists in the test suite (an adhesive strip of 1.5 L* stays folded, 0.4 L* opens: tests/contacts.rs), not as a reproduce result.".into(),
            "The §5.3 numbers are quoted to one figure; the graphene L* and l from the thesis' own formula are 8.85 nm and 4.43 nm, so the row 'graphene L*' differs by 11% through the thesis' rounding, not through the physics.".into(),
        ],
        ..Default::default()
    })
}

/// `dcone-theory`: seed 001 tables 1–2, fig. 13.
pub fn dcone_theory(ctx: &mut Ctx) -> Result<Page, ReproError> {
    let t1 = "seed 001 table 1";
    let t2 = "seed 001 table 2";
    let r1 = ce::roots(1, 12.0);
    let pub1 = [(4.61, 2, 2.43, 133.0), (7.80, 2, 2.44, 380.0), (11.0, 1, 2.44, 751.0)];
    let mut rows = Vec::new();
    for (i, (&x, &(px, pd, psc, pe))) in r1.iter().zip(pub1.iter()).enumerate() {
        let c = ce::cone_small(1, x);
        rows.push(Cmp::new(
            &format!("N = 1, root x_{}", i + 1),
            x,
            px,
            printed(pd),
            "printed precision",
            t1,
        ));
        rows.push(Cmp::new(
            &format!("N = 1, 2s_c (rad), i = {}", i + 1),
            2.0 * c.s_c,
            psc,
            printed(2),
            "printed precision",
            t1,
        ));
        rows.push(Cmp::new(
            &format!("N = 1, 2U_b/(B ε² ln(R/R*)), i = {}", i + 1),
            c.energy_441,
            pe,
            printed(0),
            "printed precision",
            t1,
        ));
    }
    let r2 = ce::roots(2, 5.0);
    let x2 = *r2
        .first()
        .ok_or_else(|| ReproError::Failed("no two-fold root found".into()))?;
    let c2 = ce::cone_small(2, x2);
    let c1 = ce::cone_small(1, r1[0]);
    rows.push(Cmp::new("N = 2, root x", x2, 4.60, printed(2), "printed precision", t2));
    rows.push(Cmp::new(
        "N = 2, 2s_c (rad)",
        2.0 * c2.s_c,
        2.24,
        printed(2),
        "printed precision",
        t2,
    ));
    rows.push(
        Cmp::new(
            "N = 2, 2U_b/(B ε² ln(R/R*)) (eq. 4.41)",
            c2.energy_441,
            169.0,
            printed(0),
            "printed precision",
            t2,
        )
        .note("eq. 4.42 is the one-fold case only (SPEC slip); eq. 4.41 used"),
    );
    rows.push(Cmp::new(
        "(U_2 − U_1)/U_1",
        c2.energy_441 / c1.energy_441 - 1.0,
        0.27,
        Tol::Abs(0.005),
        "≈ 27% (169/133 − 1 = 0.271)",
        "seed 001 §4: two folds cost ≈ 27% more (table 2)",
    ));
    ctx.say("d-cone large-deflection branch");
    let curve = ce::cone_curve();
    let q = "seed 001 §4g: \"has a maximum when ε ≈ 0.32 … F ≈ F0(ε ≈ 0.32) ≈ 24.65\"";
    rows.push(Cmp::new(
        "ε at the F0 maximum",
        curve.eps_fmax,
        0.32,
        printed(2),
        "printed precision",
        q,
    ));
    rows.push(Cmp::new(
        "F0 maximum (eq. 4.29)",
        curve.f0_max,
        24.65,
        printed(2),
        "printed precision",
        q,
    ));
    rows.push(Cmp::new(
        "ε at collapse (θ_c = π/2)",
        curve.eps_collapse,
        0.97,
        printed(2),
        "printed precision",
        "seed 001 §4g: \"the validity of our analysis to situations where ε ≈ 0.97 or β_c ≈ 46°\"",
    ));
    rows.push(Cmp::new(
        "β_c at collapse (deg)",
        curve.beta_c_collapse_deg,
        46.0,
        printed(0),
        "printed precision",
        "seed 001 §4g: \"β_c ≈ 46°\"",
    ));
    let eps: Vec<f64> = curve.branch.iter().map(|c| c.eps).collect();
    let f0: Vec<f64> = curve.branch.iter().map(|c| c.f0).collect();
    let a2: Vec<f64> = curve.branch.iter().map(|c| c.a2).collect();
    let ch = Chart::new("Fig. 13: d-cone force F0 and a^2 vs epsilon")
        .x_label("epsilon = d/R")
        .y_label("F0 (eq. 4.29), a^2")
        .with(Series::line("F0", &eps, &f0))
        .with(Series::line("a^2", &eps, &a2))
        .with(Series::markers("paper: max 24.65 at 0.32", &[0.32], &[24.65]));
    let f1 = ctx.chart("dcone_force", &ch, "fig. 13: force F0(ε) and a² on the one-fold branch")?;
    let mut csv = String::from("eps,f0,a2,s_c,theta_c\n");
    for c in &curve.branch {
        csv.push_str(&format!("{},{},{},{},{}\n", c.eps, c.f0, c.a2, c.s_c, c.theta_c));
    }
    ctx.write("dcone_branch.csv", csv.as_bytes(), "the large-deflection branch")?;
    ctx.write(
        "config.txt",
        b"# crumple reproduce dcone-theory: theory::conical_elastica (roots of g(x) for N = 1 in (pi, 12), N = 2 in (pi, 5); large-deflection branch eps 0.01..1.2, 119 steps, Brent refinement)\n",
        "parameters",
    )?;
    Ok(Page {
        title: "d-cone tables 1–2 and force curve (theory)".into(),
        summary: "The conical elastica of Cerda & Mahadevan 2005 §4 recomputed: roots of g(x) for one and two folds (tables 1, 2) and the large-deflection continuation of the one-fold d-cone (fig. 13, §4g). This reproduces the paper's own calculations; a simulated sheet in a frame is the separate result `dcone` (not yet validated).".into(),
        scaling: "Theory: no size.".into(),
        rows,
        figures: vec![(f1, "F0(ε) and a² (fig. 13)".into())],
        configs: vec![("config.txt".into(), "parameters".into())],
        notes: vec!["Table 2's two-fold energy uses eq. 4.41; the printed eq. 4.42 (one fold only) gives 137.6 for N = 2.".into()],
        ..Default::default()
    })
}
