//! `crumple analyze SWEEP_DIR`: the per-run summaries of a sweep in one
//! table, ensemble means over seeds, and the fractal dimension from R at a
//! fixed confining force over sheet sizes (thesis §4.4, fig. 4.11).

use super::input::{RunFolder, at_last_crossing};
use super::stage::{SUMMARY, Staging};
use super::{AnalyzeError, AnalyzeOptions, Outcome};
use crate::analysis::fit::{fractal_dimension, power_law_fit};
use crate::plot::chart::{AxisScale, Chart, LegendPos, Series};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::Path;

/// Keys whose values change the sheet size L.
const SIZE_KEYS: &[&str] = &[
    "sheet.side",
    "sheet.width",
    "sheet.height",
    "sheet.diagonal",
    "sheet.diameter",
];

fn is_seed(key: &str) -> bool {
    key.ends_with(".seed")
}

/// One member of a sweep with the numbers of its run.
#[derive(Clone, Debug)]
pub struct SweepRow {
    /// Member name (its folder).
    pub name: String,
    /// Swept values `(key, value as given)`.
    pub values: Vec<(String, String)>,
    /// Status from `summary.json` (or `missing` / `running`).
    pub status: String,
    /// Named numbers, in [`SweepRow::COLUMNS`] order.
    pub numbers: Vec<f64>,
}

impl SweepRow {
    /// Names of `numbers`.
    pub const COLUMNS: &'static [&'static str] = &[
        "L",
        "thickness",
        "L_over_h",
        "nodes",
        "R0",
        "steps",
        "radius_ratio",
        "volume_fraction",
        "stretching",
        "bending",
        "deformation_energy",
        "bs_ratio",
        "force",
        "pressure",
        "radius_of_gyration",
        "max_force",
        "R_at_force",
        "radius_ratio_at_force",
        "energy_at_force",
    ];

    /// A number by column name.
    pub fn get(&self, col: &str) -> f64 {
        Self::COLUMNS
            .iter()
            .position(|c| *c == col)
            .map(|i| self.numbers[i])
            .unwrap_or(f64::NAN)
    }
}

/// Reads `sweep.json` and every member; `force`: the confining force at
/// which R is read (default: half the largest force all runs reached).
/// Returns the rows, the force used and the manifest.
pub fn gather_sweep(dir: &Path, force: Option<f64>) -> Result<(Vec<SweepRow>, f64, Value), AnalyzeError> {
    let mp = dir.join("sweep.json");
    let text =
        std::fs::read_to_string(&mp).map_err(|e| AnalyzeError::Input(format!("cannot read {}: {e}", mp.display())))?;
    let manifest: Value =
        serde_json::from_str(&text).map_err(|e| AnalyzeError::Input(format!("{}: {e}", mp.display())))?;
    let members = manifest
        .get("members")
        .and_then(|m| m.as_array())
        .ok_or_else(|| AnalyzeError::Input(format!("{}: no members list", mp.display())))?;
    // Swept keys in the order they were given.
    let order: Vec<String> = manifest
        .get("params")
        .and_then(|p| p.as_array())
        .map(|a| {
            a.iter()
                .filter_map(|p| p.get("key")?.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    let rank = |k: &str| order.iter().position(|o| o == k).unwrap_or(usize::MAX);
    // First pass: read every member's run.
    struct Raw {
        name: String,
        values: Vec<(String, String)>,
        status: String,
        run: Option<RunFolder>,
    }
    let mut raws = Vec::new();
    for m in members {
        let name = m
            .get("name")
            .and_then(|v| v.as_str())
            .ok_or_else(|| AnalyzeError::Input(format!("{}: a member without a name", mp.display())))?
            .to_string();
        let mut values: Vec<(String, String)> = m
            .get("values")
            .and_then(|v| v.as_object())
            .map(|o| {
                o.iter()
                    .map(|(k, v)| (k.clone(), v.as_str().map(|s| s.to_string()).unwrap_or(v.to_string())))
                    .collect()
            })
            .unwrap_or_default();
        values.sort_by_key(|(k, _)| rank(k));
        let md = dir.join(m.get("dir").and_then(|v| v.as_str()).unwrap_or(&name));
        let run = if super::input::is_run_folder(&md) {
            Some(RunFolder::open(&md)?)
        } else {
            None
        };
        let status = match &run {
            None => "missing".to_string(),
            Some(r) => r
                .summary
                .as_ref()
                .and_then(|s| s.get("status"))
                .and_then(|s| s.as_str())
                .unwrap_or("running")
                .to_string(),
        };
        raws.push(Raw {
            name,
            values,
            status,
            run,
        });
    }
    // Largest force of each run, then the common force.
    let col = |r: &RunFolder, c: &str| r.timeseries.as_ref().and_then(|t| t.col(c)).unwrap_or_default();
    let max_force = |r: &RunFolder| {
        col(r, "force")
            .into_iter()
            .filter(|f| f.is_finite())
            .fold(0.0, f64::max)
    };
    let f_used = match force {
        Some(f) => f,
        None => {
            let m = raws
                .iter()
                .filter_map(|r| r.run.as_ref())
                .map(max_force)
                .fold(f64::INFINITY, f64::min);
            if m.is_finite() { m / 2.0 } else { f64::NAN }
        }
    };
    let mut rows = Vec::new();
    for raw in raws {
        let mut numbers = vec![f64::NAN; SweepRow::COLUMNS.len()];
        if let Some(r) = &raw.run {
            let l = r.sheet_size();
            let h = r.cfg.material.thickness;
            let r0 = r.initial_radius();
            let (rr, phi, s, b, fo, p, rg) = (
                col(r, "radius_ratio"),
                col(r, "volume_fraction"),
                col(r, "stretching"),
                col(r, "bending"),
                col(r, "force"),
                col(r, "pressure"),
                col(r, "radius_of_gyration"),
            );
            let steps = col(r, "step");
            let last = |v: &[f64]| v.last().copied().unwrap_or(f64::NAN);
            let e: Vec<f64> = s.iter().zip(&b).map(|(a, b)| a + b).collect();
            let rr_f = at_last_crossing(&fo, &rr, f_used);
            numbers = vec![
                l,
                h,
                l / h,
                r.derived.nodes as f64,
                r0,
                last(&steps),
                last(&rr),
                last(&phi),
                last(&s),
                last(&b),
                last(&e),
                last(&b) / last(&s),
                last(&fo),
                last(&p),
                last(&rg),
                max_force(r),
                rr_f * r0,
                rr_f,
                at_last_crossing(&fo, &e, f_used),
            ];
        }
        rows.push(SweepRow {
            name: raw.name,
            values: raw.values,
            status: raw.status,
            numbers,
        });
    }
    Ok((rows, f_used, manifest))
}

fn csv_num(x: f64) -> String {
    crate::plot::chart::csv_number(x)
}

fn num(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

/// Swept values shared by a group, and its members.
type Group<'a> = (Vec<(String, String)>, Vec<&'a SweepRow>);

/// Groups rows by the values of the keys not in `drop`; keeps first-seen order.
fn groups<'a>(rows: &'a [SweepRow], drop: &dyn Fn(&str) -> bool) -> Vec<Group<'a>> {
    let mut out: Vec<Group<'a>> = Vec::new();
    for r in rows {
        let key: Vec<(String, String)> = r.values.iter().filter(|(k, _)| !drop(k)).cloned().collect();
        match out.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) => v.push(r),
            None => out.push((key, vec![r])),
        }
    }
    out
}

fn label(values: &[(String, String)]) -> String {
    if values.is_empty() {
        "all".into()
    } else {
        values
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

pub(super) fn analyze_sweep(dir: &Path, out: &Path, opts: &AnalyzeOptions) -> Result<Outcome, AnalyzeError> {
    let (rows, f_used, manifest) = gather_sweep(dir, opts.force)?;
    if opts.members {
        for r in &rows {
            let md = dir.join(&r.name);
            if super::input::is_run_folder(&md) {
                let mut o = opts.clone();
                o.out = None;
                super::report::analyze_run_folder(&md, None, &md.join("analysis"), &o)?;
            }
        }
    }
    let mut st = Staging::new(out)?;
    let keys: Vec<String> = rows
        .first()
        .map(|r| r.values.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    // The table.
    let mut csv = String::from("name");
    for k in &keys {
        let _ = write!(csv, ",{k}");
    }
    csv.push_str(",status");
    for c in SweepRow::COLUMNS {
        let _ = write!(csv, ",{c}");
    }
    csv.push('\n');
    for r in &rows {
        csv.push_str(&r.name);
        for (_, v) in &r.values {
            let _ = write!(csv, ",{v}");
        }
        let _ = write!(csv, ",{}", r.status.replace(',', ";"));
        for x in &r.numbers {
            let _ = write!(csv, ",{}", csv_num(*x));
        }
        csv.push('\n');
    }
    st.write(
        "sweep_table.csv",
        csv.as_bytes(),
        "one row per member: swept values, status, final state, largest force, R and E at the common force",
    )?;
    // Ensemble means over seeds.
    let ens = groups(&rows, &|k: &str| is_seed(k));
    let has_seeds = keys.iter().any(|k| is_seed(k));
    let mut ens_json = Vec::new();
    if has_seeds {
        let mut csv = String::from("group,members");
        for c in SweepRow::COLUMNS {
            let _ = write!(csv, ",{c}_mean,{c}_se");
        }
        csv.push('\n');
        for (g, members) in &ens {
            let _ = write!(csv, "{},{}", label(g), members.len());
            let mut stats = serde_json::Map::new();
            for c in SweepRow::COLUMNS {
                let v: Vec<f64> = members.iter().map(|r| r.get(c)).filter(|x| x.is_finite()).collect();
                let (m, se) = mean_se(&v);
                let _ = write!(csv, ",{},{}", csv_num(m), csv_num(se));
                stats.insert(c.to_string(), json!({"mean": num(m), "se": num(se), "n": v.len()}));
            }
            csv.push('\n');
            ens_json.push(json!({"group": label(g), "members": members.len(), "stats": stats}));
        }
        st.write(
            "sweep_ensemble.csv",
            csv.as_bytes(),
            "mean and standard error over the seeds of each group of otherwise equal members",
        )?;
    }
    // Fractal dimension over sheet sizes, per group of the other values.
    let mut fd_json = Vec::new();
    let fgroups = groups(&rows, &|k: &str| is_seed(k) || SIZE_KEYS.contains(&k));
    let mut chart = Chart::new(&format!(
        "Radius at a confining force of {f_used:.4} N vs sheet size (thesis fig. 4.11)"
    ))
    .x_label("sheet size L (m)")
    .y_label("shell radius R at the force (m)")
    .log_x()
    .log_y()
    .legend(LegendPos::TopLeft);
    let mut plotted = false;
    for (gi, (g, members)) in fgroups.iter().enumerate() {
        let pts: Vec<(f64, f64)> = members
            .iter()
            .map(|r| (r.get("L"), r.get("R_at_force")))
            .filter(|(l, r)| l.is_finite() && r.is_finite())
            .collect();
        let mut ls: Vec<f64> = pts.iter().map(|p| p.0).collect();
        ls.sort_by(f64::total_cmp);
        ls.dedup();
        if ls.len() < 2 {
            continue;
        }
        let (l, r): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
        let fit = power_law_fit(&l, &r, None);
        let d = fractal_dimension(&l, &r);
        let color = crate::plot::colormap::series_color(gi);
        chart = chart.with(Series::markers(&format!("runs {}", label(g)), &l, &r).color(color));
        if let (Ok(f), Ok((dv, dse))) = (&fit, &d) {
            let (c, p) = (f.intercept.exp(), f.slope);
            chart = chart.with(
                Series::function(
                    &format!("D = {dv:.3} +/- {dse:.3}"),
                    ls[0],
                    ls[ls.len() - 1],
                    20,
                    AxisScale::Log10,
                    move |x| c * x.powf(p),
                )
                .color(color),
            );
        }
        plotted = true;
        fd_json.push(json!({
            "group": label(g),
            "runs": pts.len(),
            "sizes": ls.len(),
            "D": d.as_ref().map(|v| num(v.0)).unwrap_or(Value::Null),
            "D_se": d.as_ref().map(|v| num(v.1)).unwrap_or(Value::Null),
            "exponent_R_vs_L": fit.as_ref().map(|f| num(f.slope)).unwrap_or(Value::Null),
            "exponent_se": fit.as_ref().map(|f| num(f.slope_se)).unwrap_or(Value::Null),
            "thesis": {"elastic": 2.50, "elastic_se": 0.03, "plastic_0.01": 2.20},
        }));
    }
    if plotted {
        st.chart(
            "fractal_dimension",
            &chart,
            opts.image,
            "R at the common confining force vs sheet size L (log-log), with the fit R ~ L^(2/D)",
        )?;
    }
    let summary = json!({
        "version": crate::VERSION,
        "sweep": dir.display().to_string(),
        "params": manifest.get("params").cloned().unwrap_or(Value::Null),
        "members": rows.len(),
        "completed": rows.iter().filter(|r| r.status.starts_with("completed")).count(),
        "force": num(f_used),
        "force_rule": if opts.force.is_some() { "given (--force)" } else { "half the largest force that every run reached" },
        "fractal_dimension": fd_json,
        "ensembles": ens_json,
        "files": st.files.iter().map(|(n, d)| json!({"file": n, "description": d})).collect::<Vec<_>>(),
    });
    st.write(
        SUMMARY,
        serde_json::to_string_pretty(&summary).unwrap_or_default().as_bytes(),
        "force used, fractal dimension with its standard error, ensemble statistics (this file)",
    )?;
    let files = st.files.clone();
    let out_dir = st.commit()?;
    Ok(Outcome {
        out_dir,
        summary,
        files,
    })
}

/// Mean and standard error of the mean (`NaN` se for fewer than 2 values).
fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (m, f64::NAN);
    }
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Config, DEFAULT_CONFIG};

    /// A fake sweep folder: sizes × seeds, each member's time series made
    /// so that the shell radius at the force `f` is `c L^(2/D)` times a
    /// seeded scatter of ±`noise`.
    fn fake_sweep(dir: &Path, sizes: &[f64], seeds: &[u64], d: f64, noise: f64, f: f64) -> Vec<(f64, f64)> {
        let _ = std::fs::remove_dir_all(dir);
        std::fs::create_dir_all(dir).unwrap();
        let mut members = Vec::new();
        let mut truth = Vec::new();
        for (i, &l) in sizes.iter().enumerate() {
            for (k, &seed) in seeds.iter().enumerate() {
                let name = format!("{:03}_side={l}_seed={seed}", i * seeds.len() + k);
                let text = DEFAULT_CONFIG
                    .replacen("side = 5.5e-3", &format!("side = {l}"), 1)
                    .replacen("seed = 1 ", &format!("seed = {seed} "), 1);
                let cfg = Config::from_toml(&text).unwrap();
                let r0 = cfg.derive().unwrap().initial_radius;
                let md = dir.join(&name);
                std::fs::create_dir_all(&md).unwrap();
                std::fs::write(md.join("config.resolved.toml"), &text).unwrap();
                let scatter = 1.0 + noise * crate::lattice::keyed_uniform(7, seed, i as u64);
                let r = 0.01 * l.powf(2.0 / d) * scatter;
                truth.push((l, r));
                // Force rises 0 → 2f while R/R0 falls linearly through r/R0 at f;
                // an early buckling peak above f must not count.
                let mut csv = String::from(
                    "step,time,radius_ratio,volume_fraction,stretching,bending,force,pressure,radius_of_gyration\n",
                );
                let rows = [
                    (0.0, 1.0),
                    (1.5 * f, 0.9),
                    (0.2 * f, 0.8),
                    (0.5 * f, 0.0),
                    (1.5 * f, 0.0),
                ];
                let rr_at = r / r0;
                for (s, (force, frac)) in rows.iter().enumerate() {
                    // rows 3 and 4 straddle f at their midpoint: R/R0 there is rr_at
                    let rr = match s {
                        3 => rr_at + 0.01,
                        4 => rr_at - 0.01,
                        _ => *frac,
                    };
                    csv.push_str(&format!("{s},{s},{rr},0.1,1e-3,4e-3,{force},1.0,1e-3\n"));
                }
                std::fs::write(md.join("timeseries.csv"), csv).unwrap();
                std::fs::write(md.join("summary.json"), "{\"status\": \"completed: test\"}").unwrap();
                members.push(json!({"name": name, "dir": name,
                    "values": {"sheet.side": l.to_string(), "sheet.seed": seed.to_string()}}));
            }
        }
        let manifest = json!({"params": [{"key": "sheet.side"}, {"key": "sheet.seed"}], "members": members});
        std::fs::write(dir.join("sweep.json"), manifest.to_string()).unwrap();
        truth
    }

    #[test]
    fn fractal_dimension_and_ensembles_from_a_known_sweep() {
        let dir = std::env::temp_dir().join(format!("crumple-fake-sweep-{}", std::process::id()));
        let sizes = [4e-3, 5.5e-3, 8e-3, 11e-3];
        // Exact power law: D comes back exactly, R at the force too.
        let truth = fake_sweep(&dir, &sizes, &[1], 2.5, 0.0, 10.0);
        let (rows, f, _) = gather_sweep(&dir, Some(10.0)).unwrap();
        assert_eq!(f, 10.0);
        assert_eq!(rows.len(), 4);
        for (r, (l, want)) in rows.iter().zip(&truth) {
            assert_eq!(r.get("L"), *l);
            assert!(
                (r.get("R_at_force") / want - 1.0).abs() < 1e-12,
                "{} vs {want}",
                r.get("R_at_force")
            );
            assert_eq!(r.values[0].0, "sheet.side", "parameter order kept");
        }
        let opts = AnalyzeOptions {
            force: Some(10.0),
            image: (400, 300),
            ..Default::default()
        };
        let out = analyze_sweep(&dir, &dir.join("analysis"), &opts).unwrap();
        let d = &out.summary["fractal_dimension"][0];
        assert!((d["D"].as_f64().unwrap() - 2.5).abs() < 1e-9, "{d}");
        // With scatter over 3 seeds: D within 3 standard errors, se > 0.
        let truth = fake_sweep(&dir, &sizes, &[1, 2, 3], 2.5, 0.03, 10.0);
        let out = analyze_sweep(&dir, &dir.join("analysis"), &opts).unwrap();
        let d = &out.summary["fractal_dimension"][0];
        let (dv, se) = (d["D"].as_f64().unwrap(), d["D_se"].as_f64().unwrap());
        eprintln!("fake sweep: D = {dv:.4} ± {se:.4}");
        assert!(se > 0.0 && (dv - 2.5).abs() < 3.0 * se, "D = {dv} ± {se}");
        assert_eq!(d["runs"], 12);
        // The estimate equals a direct fit of the true points.
        let (l, r): (Vec<f64>, Vec<f64>) = truth.iter().copied().unzip();
        let (d2, se2) = fractal_dimension(&l, &r).unwrap();
        assert!((dv - d2).abs() < 1e-9 && (se - se2).abs() < 1e-9);
        // Ensemble means over the seeds of each size.
        let ens = out.summary["ensembles"].as_array().unwrap();
        assert_eq!(ens.len(), 4);
        for (g, l) in ens.iter().zip(sizes) {
            let want: Vec<f64> = truth.iter().filter(|p| p.0 == l).map(|p| p.1).collect();
            let (m, s) = mean_se(&want);
            let got = &g["stats"]["R_at_force"];
            assert!((got["mean"].as_f64().unwrap() / m - 1.0).abs() < 1e-12);
            assert!((got["se"].as_f64().unwrap() / s - 1.0).abs() < 1e-9);
            assert_eq!(got["n"], 3);
        }
        // The default force is half the smallest of the largest forces (15/2).
        let (_, f, _) = gather_sweep(&dir, None).unwrap();
        assert_eq!(f, 7.5);
        let csv = std::fs::read_to_string(dir.join("analysis/sweep_table.csv")).unwrap();
        assert_eq!(csv.lines().count(), 13);
        assert!(csv.starts_with("name,sheet.side,sheet.seed,status,L,"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
