//! The analysis of one run: time-series figures, the figures of one
//! snapshot (maps in material coordinates, facets, focusing, a 3D
//! picture), the facet size over the snapshots, and `analysis.json`.

use super::fields::{NodeFields, arrays};
use super::input::{RunFolder, interpolate, snapshot_step};
use super::stage::{SUMMARY, Staging};
use super::{AnalyzeError, AnalyzeOptions, Outcome};
use crate::analysis::facets::{
    FacetParams, NO_LABEL, Segmentation, fill_nan_from_neighbors, lattice_columns, lattice_rows, mean_run_length,
    segment_facets,
};
use crate::analysis::fit::{
    GammaFit, Histogram, LineFit, LognormalFit, fit_gamma, fit_lognormal, gamma_pdf, log_spaced, lognormal_pdf,
    power_law_fit,
};
use crate::analysis::focusing::{focusing_curve, focusing_slope};
use crate::analysis::gyration::radius_of_gyration;
use crate::output::vtu_read::{Vtu, read_vtu};
use crate::plot::chart::{AxisScale, Chart, LegendPos, Series, csv_number as n};
use crate::plot::colormap::{Colormap, Field};
use crate::plot::map::{MapOptions, render_map};
use crate::plot::render3d::{RenderOptions, render_mesh};
use crate::sim::Simulation;
use glam::DVec3;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Thesis values printed beside the measured ones.
const THESIS_ENERGY_EXPONENT: f64 = -2.83;
const THESIS_FOCUSING_SLOPE: f64 = -1.25;
const THESIS_ALPHA: f64 = 1.65;

fn input(msg: String) -> AnalyzeError {
    AnalyzeError::Input(msg)
}

/// `NaN` → JSON null, everything else a number.
fn num(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

fn line_fit_json(f: &Result<LineFit, crate::analysis::fit::FitError>) -> Value {
    match f {
        Ok(f) => json!({
            "slope": num(f.slope), "slope_se": num(f.slope_se), "intercept": num(f.intercept),
            "r_squared": num(f.r_squared), "points": f.n
        }),
        Err(e) => json!({ "error": e.to_string() }),
    }
}

/// Sorted finite values; the `q`-quantile (nearest rank).
fn quantile(values: impl Iterator<Item = f64>, q: f64) -> f64 {
    let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)]
}

/// Reference positions rotated so that the lattice rows run along x.
fn lattice_frame(reference: &[DVec3], orientation_deg: f64) -> Vec<[f64; 3]> {
    let (s, c) = orientation_deg.to_radians().sin_cos();
    reference
        .iter()
        .map(|p| [c * p.x + s * p.y, -s * p.x + c * p.y, 0.0])
        .collect()
}

/// What `crumple analyze` leaves out for an imported mesh sheet.
pub const MESH_SKIPPED: &str = "characteristic facet size along lattice rows (run lengths of the curvature sign; \
     an imported mesh has no lattice rows): NaN in analysis.json and the CSVs";

/// Everything measured on one snapshot.
#[derive(Clone, Debug)]
pub struct SnapshotResult {
    /// The per-node fields.
    pub fields: NodeFields,
    /// Mean curvature with the boundary filled from the interior (for the
    /// segmentation and the pictures).
    pub mean_curvature_filled: Vec<f64>,
    /// The facet segmentation.
    pub segmentation: Segmentation,
    /// Relative sizes of the kept facets.
    pub facet_sizes: Vec<f64>,
    /// Lognormal fit of `facet_sizes`.
    pub lognormal: Result<LognormalFit, crate::analysis::fit::FitError>,
    /// Gamma fit of `facet_sizes`.
    pub gamma: Result<GammaFit, crate::analysis::fit::FitError>,
    /// Mean run length of uniform curvature sign along the lattice rows (m).
    pub run_length_rows: f64,
    /// The same, rows and columns pooled (m).
    pub run_length_rows_columns: f64,
    /// Along rows, runs touching the sheet edge excluded (m).
    pub run_length_rows_interior: f64,
    /// Focusing: thresholds ε (J/m²) and φ_A(ε).
    pub focusing: (Vec<f64>, Vec<f64>),
    /// The ε range of the focusing fit.
    pub focusing_range: (f64, f64),
    /// Log–log slope of φ_A(ε) over that range.
    pub focusing_fit: Result<LineFit, crate::analysis::fit::FitError>,
    /// Stretching and bending energies (J).
    pub energies: (f64, f64),
    /// Radius of gyration (m).
    pub radius_of_gyration: f64,
}

/// Per-node (stretching, bending) elastic energies (J) of positions `x` with
/// the force terms of `sim`: the Seung terms, or the beam sheet at its
/// current orientations and plastic rest state (set them first, e.g. from a
/// snapshot with [`set_beam_state`]).
pub fn node_energy_split(sim: &Simulation, x: &[DVec3]) -> (Vec<f64>, Vec<f64>) {
    let (mut s, mut b) = (vec![0.0; x.len()], vec![0.0; x.len()]);
    for term in &sim.elastic {
        term.node_energies_split(x, &mut s, &mut b);
    }
    if let Some(beam) = &sim.beam {
        let (bs, bb) = beam.node_energies(x);
        for (k, (p, q)) in bs.iter().zip(&bb).enumerate() {
            s[k] += p;
            b[k] += q;
        }
    }
    (s, b)
}

/// The beam state a snapshot stores besides the positions.
#[derive(Clone, Debug)]
pub enum BeamSnapshot {
    /// Orientations q = [w, x, y, z] and (plastic sheets) the per-beam plastic rest state.
    State {
        q: Vec<[f64; 4]>,
        plastic: Option<Vec<f64>>,
    },
    /// An older beam snapshot without orientations: its own per-node
    /// energies (stored densities × reference areas, J).
    Stored { stretching: Vec<f64>, bending: Vec<f64> },
}

/// Put a snapshot's orientations and plastic rest state into `sim`'s beam sheet.
pub fn set_beam_state(sim: &mut Simulation, q: &[[f64; 4]], plastic: Option<&[f64]>) {
    if let Some(b) = sim.beam.as_mut() {
        b.q.copy_from_slice(q);
        if let Some(p) = plastic {
            for (k, st) in b.sheet.plastic_state_mut().iter_mut().enumerate() {
                st.copy_from_slice(&p[6 * k..6 * k + 6]);
            }
        }
    }
}

/// Analyses one sheet state: positions `x` of the mesh of `sim` (its
/// reference, triangles and elastic terms, or its beam sheet in its
/// current state), a sheet of linear size `l`. `orientation_deg` is the
/// lattice rows' angle; NaN for a sheet without lattice rows (an imported
/// mesh, `sheet.mesh`): the run lengths along rows are then NaN.
pub fn analyze_snapshot(
    sim: &Simulation,
    x: &[DVec3],
    l: f64,
    a: f64,
    orientation_deg: f64,
    opts: &AnalyzeOptions,
) -> SnapshotResult {
    let (s, b) = node_energy_split(sim, x);
    analyze_snapshot_with_energies(sim, x, s, b, l, a, orientation_deg, opts)
}

/// [`analyze_snapshot`] with the per-node (stretching, bending) energies given (J).
#[allow(clippy::too_many_arguments)]
pub fn analyze_snapshot_with_energies(
    sim: &Simulation,
    x: &[DVec3],
    stretching: Vec<f64>,
    bending: Vec<f64>,
    l: f64,
    a: f64,
    orientation_deg: f64,
    opts: &AnalyzeOptions,
) -> SnapshotResult {
    let tri = &sim.topo.triangles;
    let fields = NodeFields::from_node_energies(x, &sim.x0, tri, stretching, bending);
    let reference = arrays(&sim.x0);
    let filled = fill_nan_from_neighbors(&fields.mean_curvature, tri, 3);
    let params = FacetParams {
        threshold: opts.threshold,
        min_depth: opts.min_depth * a,
        sheet_size: l,
        min_relative_size: opts.min_relative_size,
    };
    let segmentation = segment_facets(&reference, tri, &filled, &params);
    let facet_sizes = segmentation.kept_sizes();
    let lognormal = fit_lognormal(&facet_sizes);
    let gamma = fit_gamma(&facet_sizes);
    let frame = lattice_frame(&sim.x0, orientation_deg);
    let (rows, cols) = if orientation_deg.is_finite() {
        (lattice_rows(&frame, a / 10.0), lattice_columns(&frame, a / 10.0))
    } else {
        (Vec::new(), Vec::new())
    };
    let h = &fields.mean_curvature;
    let run_rows = mean_run_length(&frame, h, opts.threshold, &rows, false).mean;
    let run_rows_int = mean_run_length(&frame, h, opts.threshold, &rows, true).mean;
    let mut both = rows.clone();
    both.extend(cols);
    let run_both = mean_run_length(&frame, h, opts.threshold, &both, false).mean;
    // Focusing.
    let e = &fields.total;
    let areas = &fields.area;
    let positive: Vec<f64> = e.iter().copied().filter(|v| v.is_finite() && *v > 0.0).collect();
    let (emin, emax) = positive
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let eps = if positive.len() >= 2 && emax > emin {
        log_spaced(emin, emax, 80)
    } else {
        Vec::new()
    };
    let phi = focusing_curve(e, areas, &eps);
    let range = (
        opts.focus_range.0.unwrap_or_else(|| area_quantile(e, areas, 0.5)),
        opts.focus_range.1.unwrap_or_else(|| area_quantile(e, areas, 0.01)),
    );
    let focusing_fit = if range.0 > 0.0 && range.1 > range.0 {
        focusing_slope(e, areas, range.0, range.1, 20)
    } else {
        Err(crate::analysis::fit::FitError::TooFewSamples)
    };
    let energies = fields.energies();
    let rg = radius_of_gyration(&arrays(x));
    SnapshotResult {
        fields,
        mean_curvature_filled: filled,
        segmentation,
        facet_sizes,
        lognormal,
        gamma,
        run_length_rows: run_rows,
        run_length_rows_columns: run_both,
        run_length_rows_interior: run_rows_int,
        focusing: (eps, phi),
        focusing_range: range,
        focusing_fit,
        energies,
        radius_of_gyration: rg,
    }
}

/// The energy density `ε` above which the fraction `q` of the area lies.
fn area_quantile(e: &[f64], areas: &[f64], q: f64) -> f64 {
    let mut pts: Vec<(f64, f64)> = e
        .iter()
        .zip(areas)
        .filter(|(e, a)| e.is_finite() && a.is_finite())
        .map(|(&e, &a)| (e, a))
        .collect();
    pts.sort_by(|p, q| q.0.total_cmp(&p.0));
    let total: f64 = pts.iter().map(|p| p.1).sum();
    let mut acc = 0.0;
    for (e, a) in pts {
        acc += a;
        if acc >= q * total {
            return e;
        }
    }
    f64::NAN
}

/// Reads a snapshot and checks it belongs to the run's mesh; for a beam
/// run also its beam state.
fn load_snapshot(path: &Path, sim: &Simulation) -> Result<(Vtu, Vec<DVec3>, Option<BeamSnapshot>), AnalyzeError> {
    let (v, x) = load_positions(path, sim)?;
    let Some(b) = &sim.beam else {
        return Ok((v, x, None));
    };
    let n = sim.nodes();
    let beam = match v.components("orientation", 4) {
        Some(q) => {
            let q: Vec<[f64; 4]> = q.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
            if q.iter().flatten().any(|c| !c.is_finite()) {
                return Err(input(format!("{}: non-finite orientations", path.display())));
            }
            let plastic = if b.sheet.is_plastic() {
                let nb = b.sheet.beam_count();
                match v.field("beam_plastic_state") {
                    Some((6, p)) if p.len() == 6 * nb => Some(p.to_vec()),
                    _ => {
                        return Err(input(format!(
                            "{}: a plastic beam-model snapshot without its beam_plastic_state ({nb} beams × 6)",
                            path.display()
                        )));
                    }
                }
            } else {
                None
            };
            BeamSnapshot::State { q, plastic }
        }
        None => {
            // Older snapshots: the run's own energy densities (they were
            // computed with the orientations), times the reference areas.
            let area = crate::analysis::mesh::barycentric_areas(&arrays(&sim.x0), &sim.topo.triangles);
            let get = |name: &str| -> Vec<f64> {
                v.scalar(name)
                    .map(|d| d.iter().zip(&area).map(|(e, a)| e * a).collect())
                    .unwrap_or_else(|| vec![0.0; n])
            };
            eprintln!(
                "warning: {}: beam-model snapshot without node orientations (older crumple); \
                 energies taken from its stored densities",
                path.display()
            );
            BeamSnapshot::Stored {
                stretching: get("stretching_energy_density"),
                bending: get("bending_energy_density"),
            }
        }
    };
    Ok((v, x, Some(beam)))
}

/// Per-node (stretching, bending) energies of a loaded snapshot: the
/// force terms of `sim` at `x` (a beam sheet after taking the snapshot's
/// orientations and plastic state), or a beam snapshot's stored energies.
fn snapshot_energies(sim: &mut Simulation, x: &[DVec3], beam: Option<&BeamSnapshot>) -> (Vec<f64>, Vec<f64>) {
    match beam {
        Some(BeamSnapshot::State { q, plastic }) => {
            set_beam_state(sim, q, plastic.as_deref());
            node_energy_split(sim, x)
        }
        Some(BeamSnapshot::Stored { stretching, bending }) => (stretching.clone(), bending.clone()),
        None => node_energy_split(sim, x),
    }
}

/// Reads a snapshot's positions and checks it belongs to the run's mesh.
fn load_positions(path: &Path, sim: &Simulation) -> Result<(Vtu, Vec<DVec3>), AnalyzeError> {
    let v = read_vtu(path).map_err(input)?;
    if v.points.len() != sim.nodes() || v.triangles != sim.topo.triangles {
        return Err(input(format!(
            "{}: {} nodes and {} triangles, but the run's config makes {} and {} (a snapshot of another run?)",
            path.display(),
            v.points.len(),
            v.triangles.len(),
            sim.nodes(),
            sim.topo.triangles.len()
        )));
    }
    if let Some(r) = v.vector("reference") {
        let scale = sim.x0.iter().map(|p| p.abs().max_element()).fold(0.0, f64::max);
        if r.iter()
            .zip(&sim.x0)
            .any(|(a, b)| (DVec3::from_array(*a) - *b).abs().max_element() > 1e-9 * scale)
        {
            return Err(input(format!(
                "{}: its reference positions differ from those of the run's config",
                path.display()
            )));
        }
    }
    if v.points.iter().flatten().any(|c| !c.is_finite()) {
        return Err(input(format!("{}: non-finite node positions", path.display())));
    }
    let x = v.points.iter().map(|p| DVec3::from_array(*p)).collect();
    Ok((v, x))
}

/// Picks the snapshot: the given file, the one of `--step`, or the last one
/// of `sheet.pvd`. Returns its path and time (if listed).
fn choose_snapshot(
    run: &RunFolder,
    file: Option<&Path>,
    opts: &AnalyzeOptions,
) -> Result<Option<(PathBuf, Option<f64>)>, AnalyzeError> {
    let listed_time = |p: &Path| {
        run.snapshots
            .iter()
            .find(|(_, f)| run.dir.join(f) == p || Path::new(f).file_name() == p.file_name())
            .map(|(t, _)| *t)
    };
    if let Some(f) = file.or(opts.snapshot.as_deref()) {
        let p = if f.exists() { f.to_path_buf() } else { run.dir.join(f) };
        if !p.is_file() {
            return Err(input(format!("snapshot {} does not exist", f.display())));
        }
        let t = listed_time(&p);
        return Ok(Some((p, t)));
    }
    if let Some(step) = opts.step {
        let found = run.snapshots.iter().rev().find(|(_, f)| snapshot_step(f) == Some(step));
        return match found {
            Some((t, f)) => Ok(Some((run.dir.join(f), Some(*t)))),
            None => {
                let steps: Vec<String> = run
                    .snapshots
                    .iter()
                    .filter_map(|(_, f)| snapshot_step(f))
                    .map(|s| s.to_string())
                    .collect();
                Err(input(format!(
                    "--step {step}: no snapshot of that step in {}; snapshots are at steps {}",
                    run.dir.join("sheet.pvd").display(),
                    if steps.is_empty() {
                        "(none)".into()
                    } else {
                        steps.join(", ")
                    }
                )))
            }
        };
    }
    Ok(run.snapshots.last().map(|(t, f)| (run.dir.join(f), Some(*t))))
}

/// The run's time series with the columns the figures use.
struct Series1 {
    time: Vec<f64>,
    rr: Vec<f64>,
    phi: Vec<f64>,
    s: Vec<f64>,
    b: Vec<f64>,
    contact: Vec<f64>,
    kinetic: Vec<f64>,
    pressure: Vec<f64>,
    force: Vec<f64>,
    contacts: Vec<f64>,
    rg: Vec<f64>,
}

fn series_of(run: &RunFolder) -> Result<Option<Series1>, AnalyzeError> {
    let Some(t) = &run.timeseries else {
        return Ok(None);
    };
    let f = run.dir.join("timeseries.csv");
    let n = t.rows.len();
    let or_nan = |name: &str| t.col(name).unwrap_or_else(|| vec![f64::NAN; n]);
    Ok(Some(Series1 {
        time: t.need("time", &f)?,
        rr: t.need("radius_ratio", &f)?,
        phi: or_nan("volume_fraction"),
        s: t.need("stretching", &f)?,
        b: t.need("bending", &f)?,
        contact: or_nan("contact"),
        kinetic: or_nan("kinetic"),
        pressure: or_nan("pressure"),
        force: or_nan("force"),
        contacts: or_nan("contacts"),
        rg: or_nan("radius_of_gyration"),
    }))
}

/// The R/R0 range of the power-law fits: the options, else R/R0 ≤ 0.4 and
/// Φ ≤ 0.3 (thesis §4.2).
fn fit_range(ts: &Series1, opts: &AnalyzeOptions) -> (f64, f64) {
    let hi = opts.range.1.unwrap_or(0.4);
    let lo = opts.range.0.unwrap_or_else(|| {
        // Φ (R/R0)³ is constant: R/R0 at Φ = 0.3.
        let c = ts
            .rr
            .iter()
            .zip(&ts.phi)
            .find(|(r, p)| r.is_finite() && p.is_finite() && **p > 0.0)
            .map(|(r, p)| p * r * r * r);
        let at_03 = c.map(|c| (c / 0.3).cbrt()).unwrap_or(0.0);
        let rmin = ts
            .rr
            .iter()
            .copied()
            .filter(|r| r.is_finite())
            .fold(f64::INFINITY, f64::min);
        at_03.max(rmin)
    });
    (lo, hi)
}

fn fit_label(prefix: &str, f: &Result<LineFit, crate::analysis::fit::FitError>) -> String {
    match f {
        Ok(f) => format!("{prefix} = {:.3} +/- {:.3}", f.slope, f.slope_se),
        Err(e) => format!("{prefix}: no fit ({e})"),
    }
}

fn power_line(name: &str, f: &LineFit, lo: f64, hi: f64) -> Series {
    let (c, p) = (f.intercept.exp(), f.slope);
    Series::function(name, lo, hi, 40, AxisScale::Log10, move |x| c * x.powf(p))
}

/// Time-series figures and fits; returns the JSON part.
fn timeseries_figures(
    run: &RunFolder,
    ts: &Series1,
    opts: &AnalyzeOptions,
    st: &mut Staging,
) -> Result<Value, AnalyzeError> {
    let size = opts.image;
    let e: Vec<f64> = ts.s.iter().zip(&ts.b).map(|(s, b)| s + b).collect();
    let has_shell = ts.rr.iter().any(|r| r.is_finite());
    let mut j = serde_json::Map::new();
    // Fig. 4.3: energies vs Φ, with the first sheet–sheet contact.
    if has_shell {
        let first_contact = ts
            .contacts
            .iter()
            .position(|c| c.is_finite() && *c > 0.0)
            .map(|k| ts.phi[k]);
        let mut c = Chart::new("Energies during crumpling (thesis fig. 4.3)")
            .x_label("volume fraction Phi")
            .y_label("energy (J)")
            .log_y()
            .legend(LegendPos::BottomRight)
            .with(Series::line("deformation S+B", &ts.phi, &e))
            .with(Series::line("stretching S", &ts.phi, &ts.s))
            .with(Series::line("bending B", &ts.phi, &ts.b))
            .with(Series::line("contact", &ts.phi, &ts.contact))
            .with(Series::line("kinetic", &ts.phi, &ts.kinetic));
        if let Some(p) = first_contact {
            let all: Vec<f64> = [&e, &ts.s, &ts.b, &ts.contact, &ts.kinetic]
                .iter()
                .flat_map(|v| v.iter().copied())
                .filter(|v| v.is_finite() && *v > 0.0)
                .collect();
            let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = all.iter().copied().fold(0.0, f64::max);
            if lo < hi {
                c = c.with(Series::line("first contact", &[p, p], &[lo, hi]).color([90, 90, 90]));
            }
        }
        st.chart(
            "energies_vs_phi",
            &c,
            size,
            "energies (deformation, stretching, bending, contact, kinetic) vs volume fraction, first sheet-sheet contact marked",
        )?;
        j.insert(
            "first_contact_volume_fraction".into(),
            num(first_contact.unwrap_or(f64::NAN)),
        );
        // Fig. 4.6b: E vs R/R0 with the fitted exponent.
        let (lo, hi) = fit_range(ts, opts);
        let fit = power_law_fit(&ts.rr, &e, Some((lo, hi)));
        let mut c = Chart::new("Deformation energy vs shell radius (thesis fig. 4.6b)")
            .x_label("R/R0")
            .y_label("E = S + B (J)")
            .log_x()
            .log_y()
            .legend(LegendPos::TopRight)
            .with(Series::line_markers("E", &ts.rr, &e).marker(crate::plot::canvas::Marker::Circle, 3.0));
        if let Ok(f) = &fit {
            c = c.with(power_line(&fit_label("fit exponent", &fit), f, lo, hi).color([214, 39, 40]));
        }
        st.chart(
            "energy_vs_radius",
            &c,
            size,
            "total deformation energy vs R/R0 (log-log) with the power-law fit over the fit range",
        )?;
        let note = if fit.is_err() {
            "no fit: fewer than 2 rows in the range (the run did not reach it?); choose one with --range-lo/--range-hi"
        } else {
            ""
        };
        j.insert(
            "energy_exponent".into(),
            json!({
                "note": note,
                "range_radius_ratio": [num(lo), num(hi)],
                "fit": line_fit_json(&fit),
                "thesis": THESIS_ENERGY_EXPONENT,
                "thesis_se": 0.11,
            }),
        );
        // Pressure vs volume.
        let v: Vec<f64> = ts.rr.iter().map(|r| r * r * r).collect();
        let c = Chart::new("Pressure on the shell vs enclosed volume")
            .x_label("V/V0 = (R/R0)^3")
            .y_label("pressure (Pa)")
            .log_x()
            .log_y()
            .legend(LegendPos::None)
            .with(Series::line("pressure", &v, &ts.pressure));
        st.chart("pressure_vs_volume", &c, size, "shell pressure vs V/V0 (log-log)")?;
        // B/S and Rg vs R/R0.
        let bs: Vec<f64> = ts.b.iter().zip(&ts.s).map(|(b, s)| b / s).collect();
        let c = Chart::new("Bending to stretching energy ratio")
            .x_label("R/R0")
            .y_label("B/S")
            .log_y()
            .legend(LegendPos::None)
            .with(Series::line("B/S", &ts.rr, &bs));
        st.chart("bs_ratio", &c, size, "bending/stretching energy ratio B/S vs R/R0")?;
        let l = run.sheet_size();
        let rgl: Vec<f64> = ts.rg.iter().map(|r| r / l).collect();
        let c = Chart::new("Radius of gyration")
            .x_label("R/R0")
            .y_label("Rg/L")
            .legend(LegendPos::None)
            .with(Series::line("Rg/L", &ts.rr, &rgl));
        st.chart(
            "gyration",
            &c,
            size,
            "radius of gyration over the sheet size, Rg/L, vs R/R0",
        )?;
        let last = ts.rr.len().saturating_sub(1);
        j.insert(
            "final".into(),
            json!({
                "radius_ratio": num(*ts.rr.get(last).unwrap_or(&f64::NAN)),
                "volume_fraction": num(*ts.phi.get(last).unwrap_or(&f64::NAN)),
                "stretching": num(*ts.s.get(last).unwrap_or(&f64::NAN)),
                "bending": num(*ts.b.get(last).unwrap_or(&f64::NAN)),
                "bs_ratio": num(*bs.get(last).unwrap_or(&f64::NAN)),
                "pressure": num(*ts.pressure.get(last).unwrap_or(&f64::NAN)),
                "force": num(*ts.force.get(last).unwrap_or(&f64::NAN)),
                "radius_of_gyration": num(*ts.rg.get(last).unwrap_or(&f64::NAN)),
            }),
        );
    } else {
        // No shell: energies against time.
        let c = Chart::new("Energies")
            .x_label("time (s)")
            .y_label("energy (J)")
            .log_y()
            .with(Series::line("deformation S+B", &ts.time, &e))
            .with(Series::line("stretching S", &ts.time, &ts.s))
            .with(Series::line("bending B", &ts.time, &ts.b))
            .with(Series::line("kinetic", &ts.time, &ts.kinetic));
        st.chart("energies_vs_time", &c, size, "energies vs time (the run has no shell)")?;
    }
    Ok(Value::Object(j))
}

/// How the 3D picture is coloured: node values or labels, colour-bar label,
/// map, symmetric range, explicit range.
type Coloring = (
    Vec<f64>,
    Option<Vec<u32>>,
    &'static str,
    Colormap,
    bool,
    Option<(f64, f64)>,
);

/// Writes the figures of one snapshot; returns the JSON part.
#[allow(clippy::too_many_arguments)]
fn snapshot_figures(
    run: &RunFolder,
    sim: &Simulation,
    x: &[DVec3],
    r: &SnapshotResult,
    path: &Path,
    time: Option<f64>,
    radius_ratio: f64,
    opts: &AnalyzeOptions,
    st: &mut Staging,
) -> Result<Value, AnalyzeError> {
    let size = opts.image;
    let (w, h) = size;
    let l = run.sheet_size();
    let tri = &sim.topo.triangles;
    let reference = arrays(&sim.x0);
    let f = &r.fields;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("snapshot");
    let step = snapshot_step(name);
    let when = match (step, radius_ratio.is_finite()) {
        (Some(k), true) => format!("step {k}, R/R0 {radius_ratio:.3}"),
        (Some(k), false) => format!("step {k}"),
        (None, true) => format!("R/R0 {radius_ratio:.3}"),
        (None, false) => name.to_string(),
    };
    // Fig. 4.5: mean curvature map (rim filled from the interior).
    let hmax = quantile(r.mean_curvature_filled.iter().map(|v| v.abs()), 0.98);
    let hmax = if hmax > 0.0 { hmax } else { 1.0 / l };
    let mut o = MapOptions::new(&format!("Mean curvature H ({when})"), "H (1/m), clipped at p98 of |H|").diverging();
    o.range = Some((-hmax, hmax));
    let c = render_map(&reference, tri, &Field::Nodes(&r.mean_curvature_filled), &o, w, h);
    st.write(
        "curvature_map.png",
        &c.to_png(),
        "mean curvature H in material coordinates (thesis fig. 4.5); numbers in nodes.csv",
    )?;
    // Fig. 4.8: log energy density.
    let loge: Vec<f64> = f
        .total
        .iter()
        .map(|&v| if v > 0.0 { v.log10() } else { f64::NAN })
        .collect();
    let lo = quantile(loge.iter().copied(), 0.01);
    let hi = quantile(loge.iter().copied(), 1.0);
    let mut o = MapOptions::new(&format!("Energy density ({when})"), "log10 energy density (J/m^2)");
    if lo < hi {
        o.range = Some((lo, hi));
    }
    let c = render_map(&reference, tri, &Field::Nodes(&loge), &o, w, h);
    st.write(
        "energy_map.png",
        &c.to_png(),
        "log10 of the elastic energy density in material coordinates (thesis fig. 4.8); numbers in nodes.csv",
    )?;
    // Fig. 4.9b: thresholded sign (+ white, − black, 0 grey).
    let sign: Vec<f64> = r.segmentation.signs.iter().map(|&s| s as f64).collect();
    let mut o = MapOptions::new(
        &format!("Sign of H, threshold {} 1/m ({when})", opts.threshold),
        "sign of H: -1 black, +1 white",
    );
    o.colormap = Colormap::Greys;
    o.range = Some((-1.0, 1.0));
    let c = render_map(&reference, tri, &Field::Nodes(&sign), &o, w, h);
    st.write(
        "curvature_sign.png",
        &c.to_png(),
        "thresholded sign of the mean curvature (thesis fig. 4.9b); numbers in nodes.csv",
    )?;
    // Fig. 4.9c: facets (facets below the size cut in grey).
    let kept: Vec<bool> = r
        .segmentation
        .facets
        .iter()
        .map(|fc| fc.size >= opts.min_relative_size)
        .collect();
    let labels: Vec<u32> = r
        .segmentation
        .labels
        .iter()
        .map(|&k| if k != NO_LABEL && kept[k as usize] { k } else { NO_LABEL })
        .collect();
    let mut o = MapOptions::new(&format!("Facets ({when})"), "facets");
    o.font_scale = None;
    let c = render_map(&reference, tri, &Field::NodeLabels(&labels), &o, w, h);
    st.write(
        "facets.png",
        &c.to_png(),
        "facet segmentation (thesis fig. 4.9c), facets below the size cut in grey; facets.csv lists them",
    )?;
    // Facet table.
    let mut csv = String::from("facet,sign,area_m2,relative_size,nodes,kept\n");
    for (k, fc) in r.segmentation.facets.iter().enumerate() {
        let _ = writeln!(
            csv,
            "{k},{},{},{},{},{}",
            fc.sign,
            n(fc.area),
            n(fc.size),
            fc.nodes,
            kept[k] as u8
        );
    }
    st.write(
        "facets.csv",
        csv.as_bytes(),
        "every facet: sign, reference area, relative size x = sqrt(area)/L, nodes, kept (x >= cut)",
    )?;
    // Facet size histogram with the fits (fig. 4.10).
    if !r.facet_sizes.is_empty() {
        let xmax = r.facet_sizes.iter().copied().fold(0.0, f64::max) * 1.05;
        let nb = ((r.facet_sizes.len() as f64).sqrt().round() as usize).clamp(4, 30);
        let hist = Histogram::linear(&r.facet_sizes, 0.0, xmax, nb);
        let mut c = Chart::new(&format!("Facet sizes: {} facets ({when})", r.facet_sizes.len()))
            .x_label(&format!(
                "relative facet size x = sqrt(area)/L (x >= {})",
                opts.min_relative_size
            ))
            .y_label("probability density")
            .legend(LegendPos::TopRight)
            .with(Series::histogram("facets", &hist.edges, &hist.density()));
        let lo = xmax / 400.0;
        if let Ok(ln) = &r.lognormal {
            let (m, s) = (ln.mu, ln.sigma);
            c = c.with(
                Series::function(
                    &format!("lognormal mu = {m:.3} sigma = {s:.3}"),
                    lo,
                    xmax,
                    120,
                    AxisScale::Linear,
                    move |x| lognormal_pdf(x, m, s),
                )
                .color([214, 39, 40]),
            );
        }
        if let Ok(g) = &r.gamma {
            let (a, b) = (g.shape, g.scale);
            c = c.with(
                Series::function(
                    &format!("gamma a = {a:.3} b = {b:.4}"),
                    lo,
                    xmax,
                    120,
                    AxisScale::Linear,
                    move |x| gamma_pdf(x, a, b),
                )
                .color([44, 160, 44]),
            );
        }
        st.chart(
            "facet_sizes",
            &c,
            size,
            "histogram of relative facet sizes with the maximum-likelihood lognormal and gamma densities (thesis fig. 4.10)",
        )?;
    }
    // Fig. 4.2: energy focusing.
    let (eps, phi) = &r.focusing;
    if !eps.is_empty() {
        let mut c = Chart::new(&format!("Energy focusing ({when})"))
            .x_label("energy density eps (J/m^2)")
            .y_label("area fraction phi_A(eps)")
            .log_x()
            .log_y()
            .legend(LegendPos::BottomLeft)
            .with(Series::line("phi_A", eps, phi));
        if let Ok(fit) = &r.focusing_fit {
            let (a, b) = r.focusing_range;
            c = c.with(power_line(&fit_label("fit slope", &r.focusing_fit), fit, a, b).color([214, 39, 40]));
            // The ridge prediction through the middle of the fit range.
            let xm = (a * b).sqrt();
            let ym = (fit.intercept + fit.slope * xm.ln()).exp();
            c = c.with(
                Series::function("ridge theory -5/4", a, b, 20, AxisScale::Log10, move |x| {
                    ym * (x / xm).powf(THESIS_FOCUSING_SLOPE)
                })
                .color([120, 120, 120]),
            );
        }
        st.chart(
            "focusing",
            &c,
            size,
            "area fraction phi_A(eps) whose energy density exceeds eps (log-log) with the fitted slope (thesis fig. 4.2)",
        )?;
    }
    // 3D picture.
    let (values, labels3, label, cmap, symmetric, range): Coloring = match opts.field.as_str() {
        "mean_curvature" => (
            r.mean_curvature_filled.clone(),
            None,
            "H (1/m)",
            Colormap::BlueWhiteRed,
            true,
            Some((-hmax, hmax)),
        ),
        "gaussian_curvature" => {
            let k = fill_nan_from_neighbors(&f.gaussian_curvature, tri, 3);
            let m = quantile(k.iter().map(|v| v.abs()), 0.98);
            let m = if m > 0.0 { m } else { 1.0 };
            (k, None, "K (1/m^2)", Colormap::BlueWhiteRed, true, Some((-m, m)))
        }
        "energy_density" => (
            loge.clone(),
            None,
            "log10 energy density (J/m^2)",
            Colormap::Viridis,
            false,
            None,
        ),
        "stretching_energy_density" => (
            f.stretching
                .iter()
                .map(|&v| if v > 0.0 { v.log10() } else { f64::NAN })
                .collect(),
            None,
            "log10 stretching energy density (J/m^2)",
            Colormap::Viridis,
            false,
            None,
        ),
        "bending_energy_density" => (
            f.bending
                .iter()
                .map(|&v| if v > 0.0 { v.log10() } else { f64::NAN })
                .collect(),
            None,
            "log10 bending energy density (J/m^2)",
            Colormap::Viridis,
            false,
            None,
        ),
        "strain_equivalent" => (
            f.strain_equivalent.clone(),
            None,
            "equivalent strain",
            Colormap::Viridis,
            false,
            None,
        ),
        "strain_trace" => (
            f.strain_trace.clone(),
            None,
            "strain trace",
            Colormap::BlueWhiteRed,
            true,
            None,
        ),
        "displacement" => (
            x.iter().zip(&sim.x0).map(|(p, q)| (*p - *q).length()).collect(),
            None,
            "|displacement| (m)",
            Colormap::Viridis,
            false,
            None,
        ),
        "height" => (
            x.iter().map(|p| p.z).collect(),
            None,
            "z (m)",
            Colormap::Viridis,
            false,
            None,
        ),
        "curvature_sign" => (
            sign.clone(),
            None,
            "sign of H",
            Colormap::Greys,
            false,
            Some((-1.0, 1.0)),
        ),
        _ => (
            Vec::new(),
            Some(labels.clone()),
            "facets",
            Colormap::Viridis,
            false,
            None,
        ),
    };
    let ropts = RenderOptions {
        title: format!("{} ({when})", opts.field),
        label: label.to_string(),
        colormap: cmap,
        symmetric,
        range,
        ..Default::default()
    };
    let pos = arrays(x);
    let field = match &labels3 {
        Some(l) => Field::NodeLabels(l),
        None => Field::Nodes(&values),
    };
    let c = render_mesh(&pos, tri, &field, &ropts, w, h);
    st.write(
        "shape.png",
        &c.to_png(),
        &format!(
            "3D picture of the sheet coloured by {}; numbers in nodes.csv",
            opts.field
        ),
    )?;
    // Per-node numbers behind the maps and the picture.
    let mut csv = String::from(
        "node,x_ref,y_ref,x,y,z,boundary,mean_curvature,gaussian_curvature,stretching_energy_density,bending_energy_density,energy_density,strain_xx,strain_xy,strain_yy,strain_trace,strain_det,strain_equivalent,curvature_sign,facet,area\n",
    );
    for k in 0..x.len() {
        let s = f.strain[k];
        let lab = labels[k];
        let nums = [
            sim.x0[k].x,
            sim.x0[k].y,
            x[k].x,
            x[k].y,
            x[k].z,
            f.boundary[k],
            f.mean_curvature[k],
            f.gaussian_curvature[k],
            f.stretching[k],
            f.bending[k],
            f.total[k],
            s.xx,
            s.xy,
            s.yy,
            f.strain_trace[k],
            f.strain_det[k],
            f.strain_equivalent[k],
        ];
        let _ = write!(csv, "{k}");
        for v in nums {
            let _ = write!(csv, ",{}", n(v));
        }
        let _ = writeln!(
            csv,
            ",{},{},{}",
            r.segmentation.signs[k],
            if lab == NO_LABEL { -1 } else { lab as i64 },
            n(f.area[k])
        );
    }
    st.write(
        "nodes.csv",
        csv.as_bytes(),
        "per node: reference and current position, boundary flag, H and K (NaN on the boundary), energy densities, strain, curvature sign, facet (-1: none), reference area",
    )?;
    // JSON part.
    let (es, eb) = r.energies;
    let n_boundary = f.boundary.iter().filter(|&&b| b == 1.0).count();
    let lognormal = match &r.lognormal {
        Ok(v) => json!({"mu": num(v.mu), "sigma": num(v.sigma), "mu_se": num(v.mu_se), "sigma_se": num(v.sigma_se),
                        "log_likelihood": num(v.log_likelihood), "n": v.n, "thesis_elastic": {"mu": -2.90, "sigma": 0.52}}),
        Err(e) => json!({"error": e.to_string()}),
    };
    let gamma = match &r.gamma {
        Ok(v) => json!({"a": num(v.shape), "b": num(v.scale), "a_se": num(v.shape_se), "b_se": num(v.scale_se),
                        "log_likelihood": num(v.log_likelihood), "n": v.n, "thesis_elastic": {"a": 4.0, "b": 0.015}}),
        Err(e) => json!({"error": e.to_string()}),
    };
    let mean_x = if r.facet_sizes.is_empty() {
        f64::NAN
    } else {
        r.facet_sizes.iter().sum::<f64>() / r.facet_sizes.len() as f64
    };
    Ok(json!({
        "file": path.display().to_string(),
        "step": step,
        "time": time.map(num).unwrap_or(Value::Null),
        "radius_ratio": num(radius_ratio),
        "energies": {
            "stretching": num(es), "bending": num(eb), "total": num(es + eb), "bs_ratio": num(eb / es),
        },
        "radius_of_gyration": num(r.radius_of_gyration),
        "radius_of_gyration_over_L": num(r.radius_of_gyration / l),
        "curvature": {
            "boundary_nodes": n_boundary,
            "abs_mean_curvature_p98": num(hmax),
            "positive_area_fraction": num(area_fraction(&r.segmentation.signs, &f.area, 1)),
            "negative_area_fraction": num(area_fraction(&r.segmentation.signs, &f.area, -1)),
        },
        "strain": {
            "equivalent_max": num(f.strain_equivalent.iter().copied().fold(0.0, f64::max)),
            "equivalent_mean": num(weighted_mean(&f.strain_equivalent, &f.area)),
            "trace_mean": num(weighted_mean(&f.strain_trace, &f.area)),
        },
        "facets": {
            "threshold": opts.threshold,
            "min_depth_lattice_constants": opts.min_depth,
            "min_relative_size": opts.min_relative_size,
            "segments": r.segmentation.facets.len(),
            "kept": r.facet_sizes.len(),
            "mean_relative_size": num(mean_x),
            "lognormal": lognormal,
            "gamma": gamma,
        },
        "characteristic_facet_size": {
            "rows": num(r.run_length_rows),
            "rows_over_L": num(r.run_length_rows / l),
            "rows_and_columns": num(r.run_length_rows_columns),
            "rows_excluding_edge_runs": num(r.run_length_rows_interior),
        },
        "focusing": {
            "range_energy_density": [num(r.focusing_range.0), num(r.focusing_range.1)],
            "fit": line_fit_json(&r.focusing_fit),
            "ridge_theory": THESIS_FOCUSING_SLOPE,
        },
    }))
}

fn area_fraction(signs: &[i8], area: &[f64], s: i8) -> f64 {
    let tot: f64 = area.iter().sum();
    signs
        .iter()
        .zip(area)
        .filter(|(g, _)| **g == s)
        .map(|(_, a)| a)
        .sum::<f64>()
        / tot
}

fn weighted_mean(v: &[f64], w: &[f64]) -> f64 {
    let (mut s, mut t) = (0.0, 0.0);
    for (x, a) in v.iter().zip(w) {
        if x.is_finite() {
            s += x * a;
            t += a;
        }
    }
    s / t
}

/// The characteristic facet size over every snapshot (fig. 4.6a).
fn snapshot_series(
    run: &RunFolder,
    sim: &mut Simulation,
    ts: Option<&Series1>,
    opts: &AnalyzeOptions,
    st: &mut Staging,
) -> Result<Value, AnalyzeError> {
    let l = run.sheet_size();
    let a = run.derived.lattice_constant;
    let orientation = run.row_orientation();
    let frame = lattice_frame(&sim.x0, orientation);
    let rows = if orientation.is_finite() {
        lattice_rows(&frame, a / 10.0)
    } else {
        Vec::new()
    };
    let mut table = String::from(
        "file,step,time,radius_ratio,facet_size_rows,facet_size_rows_over_L,bs_ratio,radius_of_gyration\n",
    );
    let (mut rr, mut xs) = (Vec::new(), Vec::new());
    for (t, f) in &run.snapshots {
        let p = run.dir.join(f);
        let (_, x, beam) = load_snapshot(&p, sim)?;
        let h = crate::analysis::curvature::mean_curvature(&arrays(&x), &sim.topo.triangles);
        let run_len = mean_run_length(&frame, &h, opts.threshold, &rows, false).mean;
        let (s, b) = snapshot_energies(sim, &x, beam.as_ref());
        let bs = b.iter().sum::<f64>() / s.iter().sum::<f64>();
        let rg = radius_of_gyration(&arrays(&x));
        let r = ts.map(|ts| interpolate(&ts.time, &ts.rr, *t)).unwrap_or(f64::NAN);
        let _ = writeln!(
            table,
            "{f},{},{},{},{},{},{},{}",
            snapshot_step(f).map(|s| s.to_string()).unwrap_or_default(),
            n(*t),
            n(r),
            n(run_len),
            n(run_len / l),
            n(bs),
            n(rg)
        );
        rr.push(r);
        xs.push(run_len / l);
    }
    st.write(
        "snapshots.csv",
        table.as_bytes(),
        "per snapshot: R/R0, characteristic facet size (mean run length of uniform sign of H along lattice rows), B/S, Rg",
    )?;
    let mut out = serde_json::Map::new();
    if rr.iter().any(|r| r.is_finite()) {
        let (lo, hi) = ts.map(|ts| fit_range(ts, opts)).unwrap_or((0.0, 0.4));
        let fit = power_law_fit(&rr, &xs, Some((lo, hi)));
        let mut c = Chart::new("Characteristic facet size (thesis fig. 4.6a)")
            .x_label("R/R0")
            .y_label("mean run length of uniform sign of H / L")
            .log_x()
            .log_y()
            .legend(LegendPos::BottomRight)
            .with(Series::markers("snapshots", &rr, &xs));
        if let Ok(f) = &fit {
            c = c.with(power_line(&fit_label("fit alpha", &fit), f, lo, hi).color([214, 39, 40]));
        }
        st.chart(
            "facet_size_vs_radius",
            &c,
            opts.image,
            "characteristic facet size over L vs R/R0 at every snapshot (log-log) with the fitted alpha",
        )?;
        out.insert(
            "alpha".into(),
            json!({"range_radius_ratio": [num(lo), num(hi)], "fit": line_fit_json(&fit), "thesis": THESIS_ALPHA}),
        );
    }
    out.insert("snapshots".into(), json!(run.snapshots.len()));
    Ok(Value::Object(out))
}

/// `crumple analyze` on a run folder (optionally at a given snapshot).
pub(super) fn analyze_run_folder(
    dir: &Path,
    file: Option<&Path>,
    out: &Path,
    opts: &AnalyzeOptions,
) -> Result<Outcome, AnalyzeError> {
    let t0 = Instant::now();
    let run = RunFolder::open(dir)?;
    let snap = choose_snapshot(&run, file, opts)?;
    let ts = series_of(&run)?;
    let mut sim = crate::setup::build(&run.cfg, &run.derived);
    // Read the snapshot before anything is staged (bad input writes nothing).
    let loaded = match &snap {
        Some((p, t)) => {
            let (_, x, beam) = load_snapshot(p, &sim)?;
            Some((p.clone(), *t, x, beam))
        }
        None => None,
    };
    let mut st = Staging::new(out)?;
    let l = run.sheet_size();
    let h = run.cfg.material.thickness;
    let a = run.derived.lattice_constant;
    let mut summary = serde_json::Map::new();
    summary.insert("version".into(), json!(crate::VERSION));
    summary.insert("run".into(), json!(dir.display().to_string()));
    summary.insert(
        "sheet".into(),
        json!({
            "size_L": l, "thickness": h, "L_over_h": l / h, "lattice_constant": a,
            "nodes": run.derived.nodes, "orientation_deg": run.cfg.sheet.orientation,
            "initial_radius": run.initial_radius(),
        }),
    );
    if let (Some(m), Some(Value::Object(sh))) = (&run.derived.mesh, summary.get_mut("sheet")) {
        sh.insert("mesh".into(), json!(m.file));
        sh.insert(
            "size_L_is".into(),
            json!("the x extent of the mesh's rest bounding box"),
        );
        sh.insert("skipped".into(), json!(MESH_SKIPPED));
    }
    if let Some(s) = &run.summary {
        summary.insert("run_status".into(), s.get("status").cloned().unwrap_or(Value::Null));
    }
    let series_json = match &ts {
        Some(ts) => timeseries_figures(&run, ts, opts, &mut st)?,
        None => Value::Null,
    };
    summary.insert("timeseries".into(), series_json);
    let t_snap = Instant::now();
    match loaded {
        Some((p, t, x, beam)) => {
            let (es, eb) = snapshot_energies(&mut sim, &x, beam.as_ref());
            let r = analyze_snapshot_with_energies(&sim, &x, es, eb, l, a, run.row_orientation(), opts);
            let rr = match (&ts, t) {
                (Some(ts), Some(t)) => interpolate(&ts.time, &ts.rr, t),
                _ => f64::NAN,
            };
            let j = snapshot_figures(&run, &sim, &x, &r, &p, t, rr, opts, &mut st)?;
            summary.insert("snapshot".into(), j);
        }
        None => {
            summary.insert("snapshot".into(), Value::Null);
            summary.insert(
                "note".into(),
                json!("the run has no snapshots: time-series figures only"),
            );
        }
    }
    let snap_s = t_snap.elapsed().as_secs_f64();
    if opts.series && run.snapshots.len() > 1 {
        let j = snapshot_series(&run, &mut sim, ts.as_ref(), opts, &mut st)?;
        summary.insert("facet_size_series".into(), j);
    }
    summary.insert(
        "options".into(),
        json!({
            "field": opts.field, "threshold": opts.threshold, "min_relative_size": opts.min_relative_size,
            "min_depth": opts.min_depth, "image": [opts.image.0, opts.image.1],
        }),
    );
    summary.insert(
        "timing_s".into(),
        json!({"snapshot": snap_s, "total": t0.elapsed().as_secs_f64()}),
    );
    let mut files: Vec<Value> = st
        .files
        .iter()
        .map(|(n, d)| json!({"file": n, "description": d}))
        .collect();
    files.push(json!({"file": SUMMARY, "description": "this summary"}));
    summary.insert("files".into(), Value::Array(files));
    let summary = Value::Object(summary);
    let text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    st.write(
        SUMMARY,
        text.as_bytes(),
        "fitted exponents, facet statistics, energies (this file)",
    )?;
    let files = st.files.clone();
    let out_dir = st.commit()?;
    Ok(Outcome {
        out_dir,
        summary,
        files,
    })
}
