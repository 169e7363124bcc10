//! Analysis of run folders, snapshots and sweeps: what turns a run into
//! the figures of a paper (thesis §2.2, §4.1–4.4). Built on the numerics of
//! [`crate::analysis`] and the figures of [`crate::plot`].
//!
//! * [`analyze`] takes a run folder, a snapshot `.vtu` inside one, or a
//!   sweep folder, and writes an analysis folder (PNG figures, the CSV
//!   behind each, `analysis.json`);
//! * [`fields::NodeFields`] are the per-node fields (energy densities,
//!   curvatures, strain) that snapshots carry;
//! * [`input`] reads what a run wrote; [`stage`] writes the output folder
//!   whole or not at all.

pub mod fields;
pub mod input;
mod report;
pub mod stage;
mod sweep;

pub use report::{
    BeamSnapshot, SnapshotResult, analyze_snapshot, analyze_snapshot_with_energies, node_energy_split, set_beam_state,
};
pub use sweep::{SweepRow, gather_sweep};

use std::path::{Path, PathBuf};

/// Why an analysis could not be made.
#[derive(Debug, thiserror::Error)]
pub enum AnalyzeError {
    /// Bad input: missing or malformed files, bad options (exit status 2).
    #[error("{0}")]
    Input(String),
    /// Writing an output failed (exit status 1).
    #[error("cannot write {path}: {err}")]
    Io { path: PathBuf, err: std::io::Error },
}

/// Fields the 3D picture can be coloured by (`--field`).
pub const RENDER_FIELDS: &[&str] = &[
    "mean_curvature",
    "gaussian_curvature",
    "energy_density",
    "stretching_energy_density",
    "bending_energy_density",
    "strain_equivalent",
    "strain_trace",
    "displacement",
    "height",
    "curvature_sign",
    "facets",
];

/// Options of [`analyze`] (the flags of `crumple analyze`).
#[derive(Clone, Debug)]
pub struct AnalyzeOptions {
    /// Analyse this snapshot instead of the last one.
    pub snapshot: Option<PathBuf>,
    /// Analyse the snapshot of this step instead of the last one.
    pub step: Option<u64>,
    /// Output folder (default: `analysis/` inside the run or sweep folder).
    pub out: Option<PathBuf>,
    /// R/R0 range of the energy (and facet-size) power-law fits; `None`:
    /// the thesis' range, R/R0 ≤ 0.4 and Φ ≤ 0.3.
    pub range: (Option<f64>, Option<f64>),
    /// Field colouring the 3D picture (one of [`RENDER_FIELDS`]).
    pub field: String,
    /// Curvature threshold of the facet segmentation (1/m; thesis: 0).
    pub threshold: f64,
    /// Smallest relative facet size kept (thesis: 0.01).
    pub min_relative_size: f64,
    /// Watershed merge depth, in lattice constants (default 2).
    pub min_depth: f64,
    /// Energy-density range (J/m²) of the focusing fit; `None`: where the
    /// area fraction φ_A runs from 0.5 down to 0.01.
    pub focus_range: (Option<f64>, Option<f64>),
    /// Width and height of every picture (pixels).
    pub image: (usize, usize),
    /// Sweeps: the confining force (N) at which R is read; `None`: half the
    /// largest force that every run reached.
    pub force: Option<f64>,
    /// Also follow the characteristic facet size over every snapshot
    /// (fig. 4.6a).
    pub series: bool,
    /// Sweeps: also analyse each member run (into its own `analysis/`).
    pub members: bool,
}

impl Default for AnalyzeOptions {
    fn default() -> Self {
        AnalyzeOptions {
            snapshot: None,
            step: None,
            out: None,
            range: (None, None),
            field: "mean_curvature".into(),
            threshold: 0.0,
            min_relative_size: 0.01,
            min_depth: 2.0,
            focus_range: (None, None),
            image: (1200, 900),
            force: None,
            series: true,
            members: false,
        }
    }
}

impl AnalyzeOptions {
    /// Refuses impossible option values before anything is read.
    pub fn validate(&self) -> Result<(), AnalyzeError> {
        let bad = |m: String| Err(AnalyzeError::Input(m));
        if !RENDER_FIELDS.contains(&self.field.as_str()) {
            return bad(format!(
                "--field {}: unknown field; one of {}",
                self.field,
                RENDER_FIELDS.join(", ")
            ));
        }
        if self.snapshot.is_some() && self.step.is_some() {
            return bad("give --snapshot or --step, not both".into());
        }
        if !(self.threshold.is_finite() && self.threshold >= 0.0) {
            return bad(format!(
                "--threshold {}: must be a finite number ≥ 0 (1/m)",
                self.threshold
            ));
        }
        if !(self.min_relative_size.is_finite() && (0.0..1.0).contains(&self.min_relative_size)) {
            return bad(format!("--min-size {}: must be in [0, 1)", self.min_relative_size));
        }
        if !(self.min_depth.is_finite() && self.min_depth >= 0.0) {
            return bad(format!(
                "--min-depth {}: must be ≥ 0 (lattice constants)",
                self.min_depth
            ));
        }
        for (name, v) in [
            ("--range-lo", self.range.0),
            ("--range-hi", self.range.1),
            ("--focus-lo", self.focus_range.0),
            ("--focus-hi", self.focus_range.1),
            ("--force", self.force),
        ] {
            if let Some(x) = v
                && !(x.is_finite() && x > 0.0)
            {
                return bad(format!("{name} {x}: must be a finite number > 0"));
            }
        }
        for (lo, hi, what) in [
            (self.range.0, self.range.1, "--range-lo must be below --range-hi"),
            (
                self.focus_range.0,
                self.focus_range.1,
                "--focus-lo must be below --focus-hi",
            ),
        ] {
            if let (Some(a), Some(b)) = (lo, hi)
                && a >= b
            {
                return bad(what.into());
            }
        }
        let (w, h) = self.image;
        if !(200..=8000).contains(&w) || !(200..=8000).contains(&h) {
            return bad(format!("--size {w}x{h}: each side must be 200 to 8000 pixels"));
        }
        Ok(())
    }
}

/// What [`analyze`] did.
#[derive(Debug)]
pub struct Outcome {
    /// The analysis folder written.
    pub out_dir: PathBuf,
    /// The content of its `analysis.json`.
    pub summary: serde_json::Value,
    /// Files written, with a description each.
    pub files: Vec<(String, String)>,
}

/// What a path given to `crumple analyze` is.
enum Input {
    Run(PathBuf),
    Snapshot { run: PathBuf, file: PathBuf },
    Sweep(PathBuf),
}

fn classify(path: &Path) -> Result<Input, AnalyzeError> {
    if !path.exists() {
        return Err(AnalyzeError::Input(format!("{} does not exist", path.display())));
    }
    if path.is_dir() {
        if path.join("sweep.json").is_file() {
            return Ok(Input::Sweep(path.to_path_buf()));
        }
        if input::is_run_folder(path) {
            return Ok(Input::Run(path.to_path_buf()));
        }
        return Err(AnalyzeError::Input(format!(
            "{} is neither a run folder (no config.resolved.toml) nor a sweep folder (no sweep.json)",
            path.display()
        )));
    }
    if path.extension().and_then(|e| e.to_str()) == Some("vtu") {
        // The run folder is the snapshot's folder or, for snapshots/…, its parent.
        let parent = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        for cand in [Some(parent), parent.parent()].into_iter().flatten() {
            let cand = if cand.as_os_str().is_empty() {
                Path::new(".")
            } else {
                cand
            };
            if input::is_run_folder(cand) {
                return Ok(Input::Snapshot {
                    run: cand.to_path_buf(),
                    file: path.to_path_buf(),
                });
            }
        }
        return Err(AnalyzeError::Input(format!(
            "{}: a snapshot is analysed with the config of its run, but there is no config.resolved.toml in {} or its parent folder",
            path.display(),
            parent.display()
        )));
    }
    Err(AnalyzeError::Input(format!(
        "{} is not a run folder, a sweep folder or a .vtu snapshot",
        path.display()
    )))
}

/// Analyses a run folder, a snapshot (`.vtu`, analysed with the config of
/// the run folder that holds it: its own folder or, for `snapshots/…`, the
/// parent) or a sweep folder (holding `sweep.json`), and writes the
/// analysis folder whole (see [`stage`]).
pub fn analyze(path: &Path, opts: &AnalyzeOptions) -> Result<Outcome, AnalyzeError> {
    opts.validate()?;
    let (kind, default_out) = match classify(path)? {
        Input::Sweep(d) => {
            let out = d.join("analysis");
            (Input::Sweep(d), out)
        }
        Input::Run(d) => {
            let out = d.join("analysis");
            (Input::Run(d), out)
        }
        Input::Snapshot { run, file } => {
            if opts.snapshot.is_some() || opts.step.is_some() {
                return Err(AnalyzeError::Input(
                    "a .vtu path already names the snapshot: drop --snapshot/--step".into(),
                ));
            }
            let out = run.join("analysis");
            (Input::Snapshot { run, file }, out)
        }
    };
    let out = opts.out.clone().unwrap_or(default_out);
    match kind {
        Input::Sweep(d) => sweep::analyze_sweep(&d, &out, opts),
        Input::Run(d) => report::analyze_run_folder(&d, None, &out, opts),
        Input::Snapshot { run, file } => report::analyze_run_folder(&run, Some(&file), &out, opts),
    }
}

/// A few lines for the terminal: where the analysis went and its main
/// numbers beside the thesis values.
pub fn summary_text(o: &Outcome) -> String {
    use std::fmt::Write as _;
    let j = &o.summary;
    let f = |v: &serde_json::Value| v.as_f64().map(|x| format!("{x:.4}")).unwrap_or_else(|| "n/a".into());
    let g = |v: &serde_json::Value| v.as_f64().map(|x| format!("{x:.4e}")).unwrap_or_else(|| "n/a".into());
    let mut s = String::new();
    let _ = writeln!(
        s,
        "analysis written to {} ({} files)",
        o.out_dir.display(),
        o.files.len()
    );
    if j.get("sweep").is_some() {
        let _ = writeln!(
            s,
            "members {} (completed {}), R read at the confining force {} N",
            j["members"],
            j["completed"],
            g(&j["force"])
        );
        for d in j["fractal_dimension"].as_array().into_iter().flatten() {
            let _ = writeln!(
                s,
                "fractal dimension D = {} +/- {} over {} sizes, {} runs [{}] (thesis: elastic 2.50 +/- 0.03, plastic 2.20)",
                f(&d["D"]),
                f(&d["D_se"]),
                d["sizes"],
                d["runs"],
                d["group"].as_str().unwrap_or("")
            );
        }
        return s;
    }
    let sn = &j["snapshot"];
    if !sn.is_null() {
        let _ = writeln!(
            s,
            "snapshot {} (step {}, R/R0 {})",
            sn["file"].as_str().unwrap_or(""),
            sn["step"],
            f(&sn["radius_ratio"])
        );
        let _ = writeln!(
            s,
            "B/S = {} (ridge theory 5), Rg/L = {}",
            f(&sn["energies"]["bs_ratio"]),
            f(&sn["radius_of_gyration_over_L"])
        );
        let fa = &sn["facets"];
        let _ = writeln!(
            s,
            "facets: {} kept of {}; lognormal mu = {} +/- {}, sigma = {} +/- {} (thesis elastic -2.90, 0.52); gamma a = {} +/- {}, b = {} +/- {} (thesis 4.0, 0.015)",
            fa["kept"],
            fa["segments"],
            f(&fa["lognormal"]["mu"]),
            f(&fa["lognormal"]["mu_se"]),
            f(&fa["lognormal"]["sigma"]),
            f(&fa["lognormal"]["sigma_se"]),
            f(&fa["gamma"]["a"]),
            f(&fa["gamma"]["a_se"]),
            f(&fa["gamma"]["b"]),
            f(&fa["gamma"]["b_se"])
        );
        let c = &sn["characteristic_facet_size"];
        if j["sheet"]["mesh"].is_string() {
            let _ = writeln!(s, "characteristic facet size (rows): not measured on a mesh sheet");
        } else {
            let _ = writeln!(
                s,
                "characteristic facet size (rows) {} m = {} L",
                g(&c["rows"]),
                f(&c["rows_over_L"])
            );
        }
        let fo = &sn["focusing"];
        let _ = writeln!(
            s,
            "focusing slope {} +/- {} over eps {}..{} J/m^2 (ridge theory -1.25)",
            f(&fo["fit"]["slope"]),
            f(&fo["fit"]["slope_se"]),
            g(&fo["range_energy_density"][0]),
            g(&fo["range_energy_density"][1])
        );
    }
    let ee = &j["timeseries"]["energy_exponent"];
    if let Some(e) = ee["fit"]["error"].as_str() {
        let _ = writeln!(
            s,
            "energy exponent: no fit over R/R0 {}..{} ({e}); choose a range with --range-lo/--range-hi",
            f(&ee["range_radius_ratio"][0]),
            f(&ee["range_radius_ratio"][1])
        );
    } else if !ee.is_null() {
        let _ = writeln!(
            s,
            "energy exponent E ~ (R/R0)^p: p = {} +/- {} over R/R0 {}..{} (thesis -2.83 +/- 0.11)",
            f(&ee["fit"]["slope"]),
            f(&ee["fit"]["slope_se"]),
            f(&ee["range_radius_ratio"][0]),
            f(&ee["range_radius_ratio"][1])
        );
    }
    let al = &j["facet_size_series"]["alpha"];
    if let Some(e) = al["fit"]["error"].as_str() {
        let _ = writeln!(s, "facet size exponent alpha: no fit ({e})");
    } else if !al.is_null() {
        let _ = writeln!(
            s,
            "facet size exponent alpha = {} +/- {} (thesis 1.65)",
            f(&al["fit"]["slope"]),
            f(&al["fit"]["slope_se"])
        );
    }
    let _ = writeln!(s, "took {} s", f(&j["timing_s"]["total"]));
    s
}
