//! Thermal membranes (thesis ch. 5): the Langevin validation configs of
//! `examples/validation/`, run and analysed as `analyze_langevin.py` does.

use super::crumpling::{Member_, copy_configs, ensemble, mean_se, with_keys};
use super::page::{Cmp, Page, Tol, printed};
use super::{Ctx, ReproError};
use crate::analyze::AnalyzeOptions;
use crate::analyze::input::Table;
use crate::plot::chart::{Chart, Series};
use std::rc::Rc;

const PHANTOM: &str = include_str!("../../examples/validation/phantom_heating.toml");
const SELFAVOIDING: &str = include_str!("../../examples/validation/selfavoiding_heating.toml");
const FOLD: &str = include_str!("../../examples/validation/fold_unbinding.toml");
const COLD: &str = include_str!("../../examples/validation/confined_cold_L40.toml");
const HOLD: &str = include_str!("../../examples/validation/confined_hold_L40.toml");

/// The config at a scale: the sheet's diagonal and the ramp (and hold) lengths × scale.
fn scaled(ctx: &Ctx, text: &str) -> Result<String, ReproError> {
    if ctx.scale == 1.0 {
        return Ok(text.to_string());
    }
    let t: toml::Table = toml::from_str(text).map_err(|e| ReproError::Failed(e.to_string()))?;
    let get = |sec: &str, key: &str| {
        t.get(sec)
            .and_then(|s| s.get(key))
            .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
    };
    let mut keys = Vec::new();
    if let Some(d) = get("sheet", "diagonal") {
        keys.push(("sheet.diagonal", format!("{:e}", d * ctx.scale)));
    }
    if let Some(m) = get("run", "max_steps") {
        keys.push((
            "run.max_steps",
            format!("{}", ((m * ctx.scale).round() as u64).max(100)),
        ));
    }
    if let Some(m) = get("confinement", "hold_steps") {
        keys.push((
            "confinement.hold_steps",
            format!("{}", ((m * ctx.scale).round() as u64).max(100)),
        ));
    }
    for (sec, key) in [("output", "timeseries_interval"), ("output", "snapshot_interval")] {
        if let Some(m) = get(sec, key) {
            let k = if key == "timeseries_interval" {
                "output.timeseries_interval"
            } else {
                "output.snapshot_interval"
            };
            keys.push((k, format!("{}", ((m * ctx.scale).round() as u64).max(1))));
        }
    }
    with_keys(text, &keys)
}

struct Series_ {
    kappa: f64,
    t: Table,
    resolved: toml::Table,
}

fn load(m: &Member_) -> Result<Series_, ReproError> {
    let text = std::fs::read_to_string(m.dir.join("timeseries.csv")).map_err(super::io(&m.dir))?;
    let t = Table::parse(&text).map_err(ReproError::Failed)?;
    let r = std::fs::read_to_string(m.dir.join("config.resolved.toml")).map_err(super::io(&m.dir))?;
    let resolved: toml::Table = toml::from_str(&r).map_err(|e| ReproError::Failed(e.to_string()))?;
    let kappa = resolved["derived"]["bending_modulus"].as_float().unwrap_or(f64::NAN);
    Ok(Series_ { kappa, t, resolved })
}

fn col(s: &Series_, name: &str) -> Result<Vec<f64>, ReproError> {
    s.t.col(name)
        .ok_or_else(|| ReproError::Failed(format!("no column {name} in the time series")))
}

/// Means of `y` in bins of `x` of width `w`: (centre, mean).
fn bins(x: &[f64], y: &[f64], w: f64) -> Vec<(f64, f64)> {
    let mut acc: std::collections::BTreeMap<i64, (f64, usize)> = Default::default();
    for (a, b) in x.iter().zip(y) {
        if a.is_finite() && b.is_finite() {
            let e = acc.entry((a / w).floor() as i64).or_insert((0.0, 0));
            e.0 += b;
            e.1 += 1;
        }
    }
    acc.into_iter()
        .map(|(k, (s, n))| ((k as f64 + 0.5) * w, s / n as f64))
        .collect()
}

fn run(ctx: &mut Ctx, name: &str, members: Vec<(String, String)>) -> Result<Rc<Vec<Member_>>, ReproError> {
    let opts = AnalyzeOptions {
        series: false,
        ..Default::default()
    };
    ensemble(ctx, &format!("{name}-x{}", ctx.scale), members, opts)
}

fn status_note(ms: &[Member_]) -> Vec<String> {
    super::crumpling::status_notes(ms)
}

/// `heating`: thesis fig. 5.5.
pub fn heating(ctx: &mut Ctx) -> Result<Page, ReproError> {
    let members = vec![
        ("phantom".to_string(), scaled(ctx, PHANTOM)?),
        ("selfavoiding".to_string(), scaled(ctx, SELFAVOIDING)?),
    ];
    let ms = run(ctx, "heating", members)?;
    let cfgs = copy_configs(ctx, &ms)?;
    let mut rows = Vec::new();
    let mut c = Chart::new("Fig. 5.5: Rg/Rg0 vs T")
        .x_label("T / kappa (bath)")
        .y_label("Rg / Rg0");
    for m in ms.iter() {
        let s = load(m)?;
        let rg = col(&s, "radius_of_gyration")?;
        let tb = col(&s, "bath_temperature")?;
        let t: Vec<f64> = tb.iter().map(|v| v / s.kappa).collect();
        let q: Vec<f64> = rg.iter().map(|v| v / rg[0]).collect();
        let b = bins(&t, &q, 0.25);
        c = c.with(Series::line_markers(
            &m.name,
            &b.iter().map(|p| p.0).collect::<Vec<_>>(),
            &b.iter().map(|p| p.1).collect::<Vec<_>>(),
        ));
        let tmax = t.iter().cloned().fold(0.0, f64::max);
        if m.name == "phantom" {
            let drops: Vec<(f64, f64)> = b
                .windows(2)
                .map(|w| (w[1].1 - w[0].1, 0.5 * (w[0].0 + w[1].0)))
                .collect();
            let steep = drops
                .iter()
                .cloned()
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|d| d.1)
                .unwrap_or(f64::NAN);
            let below = b.iter().find(|p| p.1 < 0.8).map(|p| p.0).unwrap_or(f64::NAN);
            // Where the binned Rg/Rg0 first falls through 0.5 (linear
            // interpolation between bin centres).
            let half = b
                .windows(2)
                .find(|w| w[0].1 >= 0.5 && w[1].1 < 0.5)
                .map(|w| w[0].0 + (w[0].1 - 0.5) / (w[0].1 - w[1].1) * (w[1].0 - w[0].0))
                .unwrap_or(f64::NAN);
            let q = "thesis fig. 5.5: \"The crumpling transition temperature agrees with T ≈ 2.6κ\"";
            rows.push(
                Cmp::new(
                    "phantom: T/κ of the steepest drop of Rg",
                    steep,
                    2.6,
                    Tol::Abs(0.125),
                    "half the 0.25 κ spacing of the bins it is read from (the measure's resolution; the thesis' 2.6 lies between two possible values)",
                    q,
                )
                .note(&format!("bath temperature; the run reached T = {tmax:.2} κ")),
            );
            rows.push(Cmp::info("phantom: first T/κ bin with Rg/Rg0 < 0.8", below, ""));
            rows.push(Cmp::info(
                "phantom: T/κ where the binned Rg/Rg0 falls through 0.5",
                half,
                "interpolated between bin centres",
            ));
        } else {
            let upto = |tcut: f64| -> (Vec<f64>, Vec<f64>) {
                t.iter().cloned().zip(q.iter().cloned()).filter(|p| p.0 <= tcut).unzip()
            };
            let (t25, q25) = upto(2.5);
            let (a, sl, se) = super::fit_line_se(&t25, &q25);
            let (sl1, se1) = super::fit_through_se(&t, &q, 1.0);
            let (sl1_25, se1_25) = super::fit_through_se(&t25, &q25, 1.0);
            let q = "thesis fig. 5.5: \"its self-avoiding counterpart displays only linear shrinkage R_g/R_g0 ≈ 1.0 − 0.10 T/κ\"";
            rows.push(
                Cmp::new(
                    "self-avoiding: slope s of Rg/Rg0 = 1 + s T/κ (the thesis' form, through 1 at T = 0), whole ramp",
                    sl1,
                    -0.10,
                    printed(2),
                    "printed precision",
                    q,
                )
                .note(&format!(
                    "± {se1:.3} (fit); up to T = {tmax:.2} κ; the thesis does not give its fit range. The shrinkage is not linear: the same fit up to 2.5 κ gives the row below"
                )),
            );
            rows.push(Cmp::info(
                "self-avoiding: slope through 1 at T = 0, T ≤ 2.5 κ",
                sl1_25,
                &format!("± {se1_25:.3} (fit)"),
            ));
            rows.push(Cmp::info(
                "self-avoiding: slope of a free line a + s T/κ, T ≤ 2.5 κ",
                sl,
                &format!("± {se:.3} (fit), intercept {a:.4}"),
            ));
            rows.push(Cmp::info(
                "self-avoiding: Rg/Rg0 at the last bin",
                b.last().map(|p| p.1).unwrap_or(f64::NAN),
                &format!("at T = {:.2} κ", b.last().map(|p| p.0).unwrap_or(f64::NAN)),
            ));
        }
    }
    let f1 = ctx.chart("rg_vs_t", &c, "Rg/Rg0 vs bath temperature, bins of 0.25 κ")?;
    let mut notes = status_note(&ms);
    notes.push("The bath is ramped linearly (not an equilibrium scan); the kinetic temperature lags the bath by ≈ 0.1 κ. The drop depends on the ramp rate: at L/h = 50 a 4× slower ramp moved Rg/Rg0 = 0.5 from 2.28 to 2.09 κ, and at L/h = 100 this ramp is too fast for a sharp drop at all (README, Validation: thermal membranes, for what these scaled-down runs can and cannot show).".into());
    Ok(Page {
        title: "phantom vs self-avoiding heating (fig. 5.5)".into(),
        summary: "Free hexagonal Seung membranes (a = 2h) heated by a Langevin bath ramped 0 → 4κ: a phantom one (no contacts) and a self-avoiding one (triangle contacts), run in parallel; Rg/Rg0 binned in T/κ.".into(),
        scaling: format!("examples/validation/phantom_heating.toml and selfavoiding_heating.toml, diagonal and ramp × {} (L/h = {:.0}, thesis 1000).", ctx.scale, 50.0 * ctx.scale),
        rows,
        figures: vec![(f1, "Rg/Rg0 vs T".into())],
        configs: cfgs,
        notes,
        ..Default::default()
    })
}

/// `unbinding`: thesis fig. 5.4.
pub fn unbinding(ctx: &mut Ctx) -> Result<Page, ReproError> {
    let ms = run(ctx, "unbinding", vec![("fold".into(), scaled(ctx, FOLD)?)])?;
    let cfgs = copy_configs(ctx, &ms)?;
    let m = &ms[0];
    let s = load(m)?;
    let h = s.resolved["material"]["thickness"].as_float().unwrap_or(f64::NAN);
    let w = s.resolved["contacts"]["adhesion"].as_float().unwrap_or(f64::NAN);
    let area = s.resolved["derived"]["sheet_area"].as_float().unwrap_or(f64::NAN);
    let tstar = 2.0 * (s.kappa * w * h * h).sqrt();
    let t: Vec<f64> = col(&s, "bath_temperature")?.iter().map(|v| v / s.kappa).collect();
    let ea: Vec<f64> = col(&s, "adhesion")?.iter().map(|v| v / (w * area / 2.0)).collect();
    let b = bins(&t, &ea, 0.1);
    let cold: Vec<f64> = t.iter().zip(&ea).filter(|p| *p.0 < 0.1).map(|p| *p.1).collect();
    let e0 = cold.iter().sum::<f64>() / cold.len().max(1) as f64;
    let open = b.iter().find(|p| p.1 > 0.05 * e0).map(|p| p.0).unwrap_or(f64::NAN);
    let half = b.iter().find(|p| p.1 > 0.5 * e0).map(|p| p.0).unwrap_or(f64::NAN);
    let q = "thesis §5.4: \"For our rigid fixed connectivity membranes we found T* ≈ 2√(κWh²)\" (fig. 5.4)";
    let rows = vec![
        Cmp::new(
            "T at which the fold opens / 2√(κWh²)",
            open * s.kappa / tstar,
            1.0,
            Tol::Rel(0.2),
            "20%: the thesis gives T* ≈ 2.0√(κWh²) with no error bar",
            q,
        )
        .note(&format!(
            "fold open (|E_A| < 5% of its T ≈ 0 value) at T = {open:.2} κ; T* = {:.2} κ",
            tstar / s.kappa
        )),
        Cmp::info("T/T* where half the adhesion is lost", half * s.kappa / tstar, ""),
        Cmp::info("E_A/(WA/2) at T ≈ 0", e0, "−1 for a perfect half-over-half fold"),
        Cmp::info("W L²/κ", w * (50.0 * ctx.scale * h).powi(2) / s.kappa, "thesis 10⁵"),
    ];
    let c = Chart::new("Fig. 5.4: adhesion energy of a heated fold")
        .x_label("T / T*")
        .y_label("E_A / (W A / 2)")
        .with(Series::line_markers(
            "ours",
            &b.iter().map(|p| p.0 * s.kappa / tstar).collect::<Vec<_>>(),
            &b.iter().map(|p| p.1).collect::<Vec<_>>(),
        ));
    let f1 = ctx.chart("adhesion_vs_t", &c, "E_A/(WA/2) vs T/T*, bins of 0.1 κ")?;
    let mut notes = status_note(&ms);
    notes.push("W L²/κ = 625 here (10⁵ in the thesis) and L ≈ 2.2 L*: this measures the opening of a small, marginally stable fold, not the renormalised unbinding transition (README, Validation: thermal membranes). The ramp makes the opening temperature an upper estimate: over 2.6 ms this fold opened at 1.25 T*, over the config's 10.4 ms at 1.05 T* (session 10); a still slower ramp was not run.".into());
    notes.push("This run is at one W. Held at fixed T with the whole fold scaled by √(κ/W) (fold_hold_Whalf_L71.toml, fold_hold.toml, fold_hold_W2_L35.toml: L/L* = 2.17 at every W; session 14), the fold opens at 0.95–1.0, 0.90–1.0 and 0.90–1.0 T* for W h²/κ = 0.125, 0.25 and 0.5: T* ∝ √W holds there. At a fixed L/h = 50 instead (session 13) the opening moved with the fold's size L/L* (0.50–0.64 T* at L/L* = 1.5, 1.1–1.3 T* at 3.1), which had looked like a linear law in W. The same fold twice as large (fold_hold_L100.toml, L/L* = 4.33, W h²/κ = 0.25; session 15) stays bound at 1.2 T* for 5 ms and opens at 1.35 T*: the opening keeps rising with the fold's size in 5 ms holds (README, Validation: thermal membranes).".into());
    Ok(Page {
        title: "fold unbinding temperature (fig. 5.4)".into(),
        summary: "A hexagonal membrane started folded once (sheet.fold), adhesive with W = κ/(4h²) so that 2√(κWh²) = κ, heated 0 → 1.6κ; the adhesion energy vs T and the temperature at which the fold opens.".into(),
        scaling: format!("examples/validation/fold_unbinding.toml, diagonal and ramp × {} (L/h = {:.0}, thesis 1000 with W L²/κ = 10⁵).", ctx.scale, 50.0 * ctx.scale),
        rows,
        figures: vec![(f1, "E_A vs T".into())],
        configs: cfgs,
        notes,
        ..Default::default()
    })
}

/// Half the 8σ thermal rule at T (run_confined.sh): Δt = 3.6169 ns √(κ/T).
fn hold_time_step(t_over_kappa: f64) -> f64 {
    3.6169e-9 / t_over_kappa.sqrt()
}

/// Mean of `xs`, the standard error from `nb` equal block means, and the
/// block means.
fn block_mean_se(xs: &[f64], nb: usize) -> (f64, f64, Vec<f64>) {
    let nb = nb.min(xs.len()).max(1);
    let size = xs.len() / nb;
    let blocks: Vec<f64> = (0..nb)
        .map(|i| xs[i * size..(i + 1) * size].iter().sum::<f64>() / size as f64)
        .collect();
    let (_, se) = mean_se(&blocks);
    (xs.iter().sum::<f64>() / xs.len() as f64, se, blocks)
}

/// A fixed-temperature hold: T/κ, mean pressure after equilibration and
/// its block error, the mean of the last 3 blocks, and the static pressure
/// of its quench (NaN if the quench did not complete).
struct HoldPoint {
    t: f64,
    p: f64,
    se: f64,
    p_end: f64,
    p0q: f64,
}

/// α and its standard error from the weighted least-squares line
/// P = P₀(1 + α t) through a fixed P₀, points (t = T/κ, P, s.e. of P):
/// α = Σ w t (P − P₀) / (P₀ Σ w t²), w = 1/s.e.².
fn alpha_through(p0: f64, pts: &[(f64, f64, f64)]) -> (f64, f64) {
    let (num, den) = pts.iter().fold((0.0, 0.0), |(n, d), &(t, p, se)| {
        let w = 1.0 / (se * se);
        (n + w * t * (p - p0), d + w * t * t)
    });
    (num / den / p0, 1.0 / den.sqrt() / p0)
}

/// Mean pressure of the last 20 % of a run's rows (a static, relaxed state).
fn static_pressure(s: &Series_) -> Result<f64, ReproError> {
    let p = col(s, "pressure")?;
    let tail = &p[(p.len() * 4 / 5).min(p.len().saturating_sub(1))..];
    Ok(tail.iter().sum::<f64>() / tail.len() as f64)
}

/// `pressure`: thesis fig. 5.6, measured as `examples/validation/run_confined.sh`
/// does: a cold crumple to Φ = 0.3 relaxed until static (P₀ exact), holds
/// at fixed temperatures from that state, and quenches of the holds' end
/// states (the packing the heated sheet ended in).
pub fn pressure(ctx: &mut Ctx) -> Result<Page, ReproError> {
    const TEMPS: [f64; 3] = [0.25, 0.5, 1.0];
    const BLOCKS: usize = 10;
    let hold_time = 1.5e-3 * ctx.scale;
    let skip = 0.3e-3 * ctx.scale;
    // Steps of a hold (and of its quench) at T, at its Δt.
    let hold_steps = |t: f64| format!("{}", (hold_time / hold_time_step(t)).round() as u64);
    let cold_text = scaled(ctx, COLD)?;
    let cold = run(ctx, "pressure-cold", vec![("cold".into(), cold_text.clone())])?;
    let abs = |d: &std::path::Path| {
        std::path::absolute(d)
            .map(|p| format!("{:?}", p.display().to_string()))
            .map_err(super::io(d))
    };
    if !cold[0].status.starts_with("completed") {
        // The holds would start from a state that is not the relaxed packing.
        return Err(ReproError::Failed(format!(
            "the cold crumple {} did not complete ({}); the holds need its relaxed state",
            cold[0].dir.display(),
            cold[0].status
        )));
    }
    let cold_dir = abs(&cold[0].dir)?;
    let hold_text = scaled(ctx, HOLD)?;
    let holds: Vec<(String, String)> = TEMPS
        .iter()
        .map(|&t| {
            let text = with_keys(
                &hold_text,
                &[
                    ("sheet.initial_state", cold_dir.clone()),
                    ("thermostat.temperature", format!("\"{t} kappa\"")),
                    ("integrator.time_step", format!("{:e}", hold_time_step(t))),
                    ("confinement.hold_steps", hold_steps(t)),
                ],
            )?;
            Ok((format!("hold_T{t}"), text))
        })
        .collect::<Result<_, ReproError>>()?;
    let hs = run(ctx, "pressure-holds", holds)?;
    let mut quenches = Vec::new();
    for (&t, h) in TEMPS.iter().zip(hs.iter()) {
        let text = with_keys(
            &cold_text,
            &[
                ("sheet.initial_state", abs(&h.dir)?),
                ("integrator.time_step", format!("{:e}", hold_time_step(t))),
                ("confinement.hold_steps", hold_steps(t)),
            ],
        )?;
        quenches.push((format!("quench_T{t}"), text));
    }
    let qs = run(ctx, "pressure-quenches", quenches)?;
    let all: Vec<Member_> = cold.iter().chain(hs.iter()).chain(qs.iter()).cloned().collect();
    let cfgs = copy_configs(ctx, &all)?;

    let c = load(&cold[0])?;
    let p0 = static_pressure(&c)?;
    let rr = col(&c, "radius_ratio")?;
    let phi = col(&c, "volume_fraction")?;
    let (v_v0, phi) = (rr[rr.len() - 1].powi(3), phi[phi.len() - 1]);
    let mut pts: Vec<HoldPoint> = Vec::new();
    let mut notes = status_note(&all);
    for ((&t, h), q) in TEMPS.iter().zip(hs.iter()).zip(qs.iter()) {
        let s = load(h)?;
        let time = col(&s, "time")?;
        let p = col(&s, "pressure")?;
        let mut sel: Vec<f64> = time.iter().zip(&p).filter(|r| *r.0 >= skip).map(|r| *r.1).collect();
        if h.status.starts_with("blown") {
            sel.pop(); // the failing row
        }
        if sel.len() < 2 * BLOCKS {
            notes.push(format!(
                "Hold at {t} κ: only {} rows after {:.2} ms; left out.",
                sel.len(),
                skip * 1e3
            ));
            continue;
        }
        let (m, se, blocks) = block_mean_se(&sel, BLOCKS);
        let p_end = blocks[blocks.len() - 3..].iter().sum::<f64>() / 3.0;
        let p0q = if q.status.starts_with("completed") {
            static_pressure(&load(q)?)?
        } else {
            f64::NAN
        };
        pts.push(HoldPoint {
            t,
            p: m,
            se,
            p_end,
            p0q,
        });
    }
    if pts.is_empty() {
        return Err(ReproError::Failed("no hold gave a pressure".into()));
    }
    let (alpha, alpha_se) = alpha_through(p0, &pts.iter().map(|p| (p.t, p.p, p.se)).collect::<Vec<_>>());
    let alpha_q: Vec<f64> = pts.iter().map(|p| (p.p_end / p.p0q - 1.0) / p.t).collect();
    let good_q: Vec<f64> = alpha_q.iter().cloned().filter(|a| a.is_finite()).collect();
    let alpha_q_mean = good_q.iter().sum::<f64>() / good_q.len().max(1) as f64;
    let q = "thesis §5.5: \"the pressure is approximately P ≈ P_{T=0}(1 + αT/κ) with α ≈ 2\" (V/V0 = 0.004)";
    let list = |f: &dyn Fn(&HoldPoint) -> String| pts.iter().map(f).collect::<Vec<_>>().join(", ");
    let rows = vec![
        Cmp::new(
            "α in P = P0(1 + αT/κ), through the cold P0",
            alpha,
            2.0,
            Tol::Abs(0.5),
            "one significant figure",
            q,
        )
        .note(&format!(
            "± {alpha_se:.2} (block errors only; the spread between crumples is larger, README); P/P0 = {} at T/κ = {}",
            list(&|p| format!("{:.3} ± {:.3}", p.p / p0, p.se / p0)),
            list(&|p| format!("{}", p.t)),
        )),
        Cmp::info(
            "α′ = (P_end/P0′ − 1)/(T/κ), mean over the holds",
            alpha_q_mean,
            &format!(
                "the thermal excess over the packing the heated sheet ended in (P0′: its quench, static); per hold {}; P0′/P0 = {}",
                alpha_q.iter().map(|a| format!("{a:.2}")).collect::<Vec<_>>().join(", "),
                list(&|p| format!("{:.3}", p.p0q / p0)),
            ),
        ),
        Cmp::info("P0 (MPa), the static cold pressure", p0 / 1e6, &format!("Φ = {phi:.3}")),
        Cmp::info("V/V0 of the hold", v_v0, "thesis 0.004 (Φ > 1 at this size)"),
    ];
    let mut xs = vec![0.0];
    let mut ys = vec![1.0];
    xs.extend(pts.iter().map(|p| p.t));
    ys.extend(pts.iter().map(|p| p.p / p0));
    let ch = Chart::new("Fig. 5.6: pressure vs temperature (fixed-T holds)")
        .x_label("T / kappa")
        .y_label("P / P0")
        .with(Series::line_markers("ours (cold P0, then holds)", &xs, &ys))
        .with(Series::line(
            "ours: 1 + alpha T/kappa",
            &[0.0, 1.0],
            &[1.0, 1.0 + alpha],
        ))
        .with(Series::line("thesis: 1 + 2T/kappa", &[0.0, 1.0], &[1.0, 3.0]));
    let f1 = ctx.chart(
        "pressure_vs_t",
        &ch,
        "P/P0 of the holds (mean after the first 0.3 ms) vs T",
    )?;
    notes.push(format!(
        "Held at Φ = {phi:.2} (V/V0 = {v_v0:.3}), not the thesis' V/V0 = 0.004, which is beyond Φ = 1 at L/h = 40. Each hold: {:.2} ms at Δt = 3.62 ns √(κ/T), the first {:.2} ms discarded, the rest in {BLOCKS} blocks.",
        hold_time * 1e3,
        skip * 1e3
    ));
    notes.push("Heating rearranges the packing (P0′ ≠ P0), and that term is as large as the thermal one at this size; one crumple here, two crumples and three sizes in the README (Validation: thermal membranes, confined membrane at fixed temperatures).".into());
    Ok(Page {
        title: "pressure vs temperature (fig. 5.6)".into(),
        summary: "A non-adhesive hexagonal membrane crumpled cold to Φ = 0.3 and relaxed until static (P0), then held at that radius at T = 0.25, 0.5, 1 κ (Langevin, γ = 2×10⁴ 1/s) from that state, and each hold's end relaxed cold again (P0′); α fitted through the cold P0.".into(),
        scaling: format!(
            "examples/validation/confined_cold_L40.toml and confined_hold_L40.toml, diagonal and run lengths × {} (L/h = {:.0}, thesis 1000).",
            ctx.scale,
            40.0 * ctx.scale
        ),
        rows,
        figures: vec![(f1, "P vs T".into())],
        configs: cfgs,
        notes,
        ..Default::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alpha_through_the_cold_pressure_recovers_a_line_and_weights_by_the_errors() {
        // Exactly on P = P₀(1 + 2t): α = 2 whatever the errors.
        let p0 = 3.0e6;
        let on: Vec<_> = [0.25, 0.5, 1.0]
            .iter()
            .map(|&t| (t, p0 * (1.0 + 2.0 * t), 1e4 * (1.0 + t)))
            .collect();
        let (a, se) = alpha_through(p0, &on);
        assert!((a - 2.0).abs() < 1e-12, "α = {a}");
        // se = 1/(P₀ √Σ t²/σ²)
        let want = 1.0 / (p0 * on.iter().map(|p| p.0 * p.0 / (p.2 * p.2)).sum::<f64>().sqrt());
        assert!((se / want - 1.0).abs() < 1e-12);
        // A precise point at α = 1 and a vague one at α = 3: α near 1.
        let mixed = [(0.5, p0 * 1.5, 1e3), (1.0, p0 * 4.0, 1e6)];
        let (a, _) = alpha_through(p0, &mixed);
        assert!((a - 1.0).abs() < 0.01, "α = {a}");
    }

    #[test]
    fn block_errors_are_the_spread_of_the_block_means() {
        // Two blocks of means 1 and 3: mean 2, s.e. = sd/√2 = √2/√2 = 1.
        let xs = [1.0, 1.0, 3.0, 3.0];
        let (m, se, b) = block_mean_se(&xs, 2);
        assert_eq!((m, b.clone()), (2.0, vec![1.0, 3.0]));
        assert!((se - 1.0).abs() < 1e-15, "s.e. = {se}");
        // Constant data: no error.
        assert_eq!(block_mean_se(&[5.0; 40], 10).1, 0.0);
        assert!(
            (hold_time_step(1.0) - 3.6169e-9).abs() < 1e-20
                && (hold_time_step(0.25) / hold_time_step(1.0) - 2.0).abs() < 1e-12
        );
    }

    #[test]
    fn the_line_through_one_recovers_its_slope_and_differs_from_a_free_line() {
        // On y = 1 − 0.1 x exactly: slope −0.1, no error.
        let x = [0.5, 1.0, 2.0, 3.0];
        let y: Vec<f64> = x.iter().map(|v| 1.0 - 0.1 * v).collect();
        let (b, se) = crate::reproduce::fit_through_se(&x, &y, 1.0);
        assert!((b + 0.1).abs() < 1e-15 && se < 1e-15, "{b} ± {se}");
        // Offset data y = 1.05 − 0.1 x: the free line finds −0.1, the line
        // through 1 is pulled flatter (its slope Σx(y−1)/Σx² = −0.1 + 0.05 Σx/Σx²).
        let y: Vec<f64> = x.iter().map(|v| 1.05 - 0.1 * v).collect();
        let (b, se) = crate::reproduce::fit_through_se(&x, &y, 1.0);
        let want = -0.1 + 0.05 * x.iter().sum::<f64>() / x.iter().map(|v| v * v).sum::<f64>();
        assert!((b - want).abs() < 1e-14 && se > 0.0, "{b} vs {want}");
        let (a, bf, _) = crate::reproduce::fit_line_se(&x, &y);
        assert!((a - 1.05).abs() < 1e-12 && (bf + 0.1).abs() < 1e-12);
    }
}
