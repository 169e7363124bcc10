//! The `crumple` command line.

use clap::{Parser, Subcommand};
use crumple::config::{Config, DEFAULT_CONFIG};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "crumple", version, about = "Thin elastic sheets under confinement")]
struct Cli {
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a config (the embedded default crumpling run if none is given).
    Run {
        /// TOML config file.
        config: Option<PathBuf>,
        /// Output folder.
        #[arg(short, long, default_value = "crumple-run")]
        out: PathBuf,
        /// Replace an existing output folder.
        #[arg(long)]
        overwrite: bool,
        /// No progress output.
        #[arg(short, long)]
        quiet: bool,
        /// Stop cleanly after this step (checkpoint written, as if interrupted).
        #[arg(long)]
        stop_at_step: Option<u64>,
    },
    /// Continue a stopped run from its checkpoint (bit-identical to an
    /// uninterrupted run, whatever the thread count).
    Resume {
        /// The run folder.
        dir: PathBuf,
        /// No progress output.
        #[arg(short, long)]
        quiet: bool,
        /// Stop cleanly after this step (checkpoint written, as if interrupted).
        #[arg(long)]
        stop_at_step: Option<u64>,
    },
    /// Analyse a run folder, a snapshot (.vtu) or a sweep folder: figures
    /// (PNG), the numbers behind each (CSV) and analysis.json, written into
    /// RUN_DIR/analysis/ (or --out).
    Analyze {
        /// Run folder, snapshot .vtu inside one, or sweep folder.
        path: PathBuf,
        /// Analyse this snapshot instead of the last one.
        #[arg(long)]
        snapshot: Option<PathBuf>,
        /// Analyse the snapshot of this step instead of the last one.
        #[arg(long)]
        step: Option<u64>,
        /// Output folder (default: analysis/ inside the run or sweep folder).
        #[arg(short, long)]
        out: Option<PathBuf>,
        /// Lower end of the R/R0 range of the energy fit (default: R/R0 at Φ = 0.3, or the smallest reached).
        #[arg(long)]
        range_lo: Option<f64>,
        /// Upper end of the R/R0 range of the energy fit (default 0.4).
        #[arg(long)]
        range_hi: Option<f64>,
        /// Field colouring the 3D picture: mean_curvature, gaussian_curvature,
        /// energy_density, stretching_energy_density, bending_energy_density,
        /// strain_equivalent, strain_trace, displacement, height, curvature_sign, facets.
        #[arg(long, default_value = "mean_curvature")]
        field: String,
        /// Curvature threshold of the facet segmentation, 1/m (thesis: 0).
        #[arg(long, default_value_t = 0.0)]
        threshold: f64,
        /// Smallest relative facet size x = √area/L kept (thesis: 0.01).
        #[arg(long, default_value_t = 0.01)]
        min_size: f64,
        /// Watershed merge depth, in lattice constants.
        #[arg(long, default_value_t = 2.0)]
        min_depth: f64,
        /// Lower energy density (J/m²) of the focusing fit (default: where φ_A = 0.5).
        #[arg(long)]
        focus_lo: Option<f64>,
        /// Upper energy density (J/m²) of the focusing fit (default: where φ_A = 0.01).
        #[arg(long)]
        focus_hi: Option<f64>,
        /// Picture size WIDTHxHEIGHT in pixels.
        #[arg(long, default_value = "1200x900")]
        size: String,
        /// Sweeps: confining force (N) at which R is read (default: half the
        /// largest force every run reached).
        #[arg(long)]
        force: Option<f64>,
        /// Skip the facet size over all snapshots (fig. 4.6a).
        #[arg(long)]
        no_series: bool,
        /// Sweeps: also analyse every member run.
        #[arg(long)]
        members: bool,
    },
    /// Run one config over the cartesian product of parameter values, each
    /// member in its own run folder, several at once.
    Sweep {
        /// Base TOML config (the embedded default if none is given).
        config: Option<PathBuf>,
        /// KEY=V1,V2,… (a dotted config key); repeat for a product.
        #[arg(long = "param", required = true)]
        params: Vec<String>,
        /// Output folder.
        #[arg(short, long)]
        out: PathBuf,
        /// Members run at once (default: as many as threads).
        #[arg(long)]
        jobs: Option<usize>,
        /// Replace an existing sweep folder.
        #[arg(long)]
        overwrite: bool,
        /// No per-member lines.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Validate a config and print the derived quantities; runs nothing.
    Check {
        /// TOML config file (the embedded default if none is given).
        config: Option<PathBuf>,
    },
    /// Print the embedded default config (a documented example).
    DefaultConfig,
    /// Print the theory baselines (elastic loop, fold, puckered cylinder,
    /// d-cone, bilateral confinement) beside the published values.
    Theory,
    /// Planar rod model (discrete elastica): scenarios compared with the
    /// theory baselines (see README, Planar elastica).
    Rod {
        /// Replace the files of a non-empty output folder (-o/--out).
        #[arg(long, global = true)]
        overwrite: bool,
        #[command(subcommand)]
        case: RodCmd,
    },
    /// 3D confinement experiments with rigid tools and clamps: single
    /// ridge, d-cone, box and can between plates (see README, Scenarios).
    Scenario {
        #[command(subcommand)]
        case: ScenarioCmd,
    },
    /// Regenerate the results of the source papers into a report folder
    /// (a Markdown and an HTML page per result; see README, Reproducing the papers).
    Reproduce {
        /// Result IDs (see --list), or `all`.
        ids: Vec<String>,
        /// List every result ID with what it compares, and exit.
        #[arg(long)]
        list: bool,
        /// Report folder.
        #[arg(short, long, default_value = "crumple-reproduce")]
        out: PathBuf,
        /// Size factor on each result's default size, or `paper` for the papers' sizes.
        #[arg(long, default_value = "1")]
        scale: String,
        /// Replace an existing report folder.
        #[arg(long)]
        overwrite: bool,
        /// No progress output.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Generate a sheet mesh for `sheet.mesh` (see README, Imported meshes).
    Mesh {
        #[command(subcommand)]
        case: MeshCmd,
    },
    /// Measure node-steps per second (see README, Performance).
    Bench {
        /// Sheet sizes in nodes (about), comma separated.
        #[arg(long, value_delimiter = ',', default_value = "10000,40000,160000")]
        nodes: Vec<usize>,
        /// Thread counts to measure, comma separated.
        #[arg(long = "thread-counts", value_delimiter = ',', default_value = "1,2")]
        thread_counts: Vec<usize>,
        /// Timed repetitions per case (the median is reported).
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        /// Cases to measure: bonded, beam, contacts, triangles, beam_crumpled, heated, heated_plain, mesh_lattice, continuum (comma separated).
        #[arg(long, value_delimiter = ',', default_value = "bonded,contacts,triangles")]
        cases: Vec<String>,
        /// Write the table as JSON to this file too.
        #[arg(long)]
        json: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum MeshCmd {
    /// A flat disc without a lattice: a Vogel spiral of nodes inside a ring
    /// of boundary nodes, Delaunay triangulated (no line of edges across the
    /// sheet). Its triangles are not equilateral: use it with
    /// `sheet.elasticity = "continuum"`.
    Disc {
        /// Disc radius (m).
        #[arg(long, allow_negative_numbers = true)]
        radius: f64,
        /// Node spacing (m): each node's share of the area is that of the
        /// triangular lattice of this constant (√3/2 a²).
        #[arg(long, allow_negative_numbers = true)]
        spacing: f64,
        /// Output file: .obj or .stl (ASCII).
        #[arg(short, long)]
        out: PathBuf,
        /// Replace an existing file.
        #[arg(long)]
        overwrite: bool,
    },
}

#[derive(Subcommand)]
enum ScenarioCmd {
    /// Single ridge (thesis §4.1): energy vs X/h, B/S, energy focusing; quasi-static and/or dynamic.
    Ridge {
        #[command(flatten)]
        opts: crumple::scenario::ridge::RidgeOptions,
        /// Output folder (none: print only).
        #[arg(short, long)]
        out: Option<PathBuf>,
        /// Replace the files of a non-empty output folder.
        #[arg(long)]
        overwrite: bool,
        /// Continue the stopped or killed run whose state (ridge_state.toml) the output folder holds.
        #[arg(long)]
        resume: bool,
    },
    /// D-cone (seed 001 §4): sheet on a rim pushed at its centre; force, free region 2s_c, folds.
    Dcone {
        #[command(flatten)]
        opts: crumple::scenario::dcone::DconeOptions,
        /// Output folder (none: print only).
        #[arg(short, long)]
        out: Option<PathBuf>,
        /// Replace the files of a non-empty output folder.
        #[arg(long)]
        overwrite: bool,
        /// Continue the stopped or killed run whose state (dcone_state.bin) the output folder holds.
        #[arg(long)]
        resume: bool,
    },
    /// Any closed or open shell from a mesh file (OBJ, STL, VTK, VTU; its shape is the rest shape)
    /// compressed along z between plates: F/(Yh²) vs ε.
    Plates {
        /// The mesh file (metres).
        #[arg(long)]
        mesh: PathBuf,
        /// Thickness h (m).
        #[arg(long, allow_negative_numbers = true)]
        thickness: f64,
        /// Plate speed in sound speeds √(Y/ρ).
        #[arg(long, default_value_t = 2e-3, allow_negative_numbers = true)]
        speed: f64,
        /// Final relative compression ε.
        #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
        strain: f64,
        /// Switch self-contact off.
        #[arg(long)]
        no_contacts: bool,
        /// Rows of the force curve.
        #[arg(long, default_value_t = 400)]
        samples: usize,
        /// Random perturbation of the nodes, in units of the mean edge.
        #[arg(long, default_value_t = 1e-3, allow_negative_numbers = true)]
        imperfection: f64,
        /// lattice (the lattice's spring and hinge constants on every edge and hinge) or continuum (neo-Hookean membrane and plate bending per triangle: the material's moduli on any triangle shapes).
        #[arg(long, default_value = "lattice")]
        elasticity: String,
        /// Output folder (none: print only).
        #[arg(short, long)]
        out: Option<PathBuf>,
        /// Replace the files of a non-empty output folder.
        #[arg(long)]
        overwrite: bool,
        /// Continue the stopped or killed run whose state (dynamic_state.bin) the output folder holds.
        #[arg(long)]
        resume: bool,
    },
    /// Closed can between plates (thesis appendix A): F/(Yh²) vs ε, peak vs 3.85 (classical).
    Can {
        #[command(flatten)]
        args: ShellArgs,
    },
    /// Closed box between plates (thesis appendix A): F/(Yh²) vs ε, peak vs 1.7 (fig. 6.2).
    Box {
        #[command(flatten)]
        args: ShellArgs,
    },
}

/// Options of `scenario can` and `scenario box`.
#[derive(clap::Args)]
struct ShellArgs {
    /// Can: R/h (default 40); box: side L/h (default 50).
    #[arg(long, allow_negative_numbers = true)]
    size: Option<f64>,
    /// Height over R (can, default 2) or over L (box, default 1).
    #[arg(long, allow_negative_numbers = true)]
    aspect: Option<f64>,
    /// Lattice constant a/h (at least 1 with contacts).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    a_over_h: f64,
    /// Plate speed in sound speeds √(Y/ρ).
    #[arg(long, default_value_t = 2e-3, allow_negative_numbers = true)]
    speed: f64,
    /// Final relative compression ε (default 0.05 can, 0.2 box).
    #[arg(long, allow_negative_numbers = true)]
    strain: Option<f64>,
    /// Switch self-contact off.
    #[arg(long)]
    no_contacts: bool,
    /// Rows of the force curve.
    #[arg(long, default_value_t = 400)]
    samples: usize,
    /// Random perturbation of the nodes, in units of a.
    #[arg(long, default_value_t = 1e-3, allow_negative_numbers = true)]
    imperfection: f64,
    /// Force control: a free top plate under a load ramped to this many Y h² (instead of a prescribed plate speed).
    #[arg(long, allow_negative_numbers = true)]
    load: Option<f64>,
    /// dynamic (plate at --speed) or quasistatic (--samples plate steps, each relaxed to equilibrium by --minimizer).
    #[arg(long, default_value = "dynamic")]
    loading: String,
    /// Quasi-static: force tolerance of the relaxations, in units of K/a.
    #[arg(long, default_value_t = 1e-4, allow_negative_numbers = true)]
    tolerance: f64,
    /// Quasi-static: largest number of force evaluations per step.
    #[arg(long, default_value_t = 200_000)]
    max_evals: usize,
    /// Quasi-static: the minimiser of the relaxations, lbfgs, lbfgs-laplacian (preconditioned by the sheet's graph Laplacian: faster, see the README) or fire (beam sheets: the dynamical FIRE over positions and rotations).
    #[arg(long, default_value = "lbfgs")]
    minimizer: String,
    /// Cans: lids (closed can between plates), clamped (open wall, two end rings held at each end), hinged (one ring held) or glued (the lids' nodes held).
    #[arg(long, default_value = "lids")]
    ends: String,
    /// Sheet model: seung (springs and hinges) or beam (the thesis' beam elements, isotropic_plate section, ν = 1/3, elastic; quasi-static steps are relaxed over positions and rotations).
    #[arg(long, default_value = "seung")]
    model: String,
    /// Beam sheets: the beams' section, isotropic_plate (the Kirchhoff plate of Y, h, ν = 1/3), thesis (eq. 3.3 literally: bending stiffness 1.69×, in-plane 1.35× the plate's) or plate_calibrated.
    #[arg(long, default_value = "isotropic_plate")]
    section: String,
    /// Output folder (none: print only).
    #[arg(short, long)]
    out: Option<PathBuf>,
    /// Replace the files of a non-empty output folder.
    #[arg(long)]
    overwrite: bool,
    /// Continue the stopped or killed run whose state the output folder holds (quasistatic_state.bin or dynamic_state.bin).
    #[arg(long)]
    resume: bool,
}

#[derive(Subcommand)]
enum RodCmd {
    /// Clamped–clamped Euler buckling load vs 4π²BW/L0² at several resolutions.
    Euler {
        /// Segment counts, comma separated.
        #[arg(long, value_delimiter = ',', default_value = "50,100,200")]
        segments: Vec<usize>,
        /// End shortening Δ/L0 of the post-buckled check.
        #[arg(long, allow_negative_numbers = true, default_value_t = 1e-3)]
        post_delta: f64,
        /// Output folder for the CSV files (none: print only).
        #[arg(short, long)]
        out: Option<PathBuf>,
    },
    /// Elastic loop (thesis §2.3): E = a BW/l vs a = 18.33 at several resolutions.
    Loop {
        /// Segment counts, comma separated.
        #[arg(long, value_delimiter = ',', default_value = "50,100,200")]
        segments: Vec<usize>,
        /// Output folder for the CSV files (none: print only).
        #[arg(short, long)]
        out: Option<PathBuf>,
    },
    /// Puckered cylinder (Cerda & Mahadevan 2005 §3): θ_c, b³k_c/B, ξ/b vs ε.
    Cylinder {
        /// Segments of the ring.
        #[arg(long, default_value_t = 1200)]
        segments: usize,
        /// ε path (visited in order), comma separated.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "0.1,0.07,0.05,0.035",
            allow_negative_numbers = true
        )]
        eps: Vec<f64>,
        /// Follow the large-ε branch (0.1 … 0.55) to the loss of the symmetric fold instead (≈ 10 min).
        #[arg(long, conflicts_with = "eps")]
        branch: bool,
        /// Output folder for the CSV files (none: print only).
        #[arg(short, long)]
        out: Option<PathBuf>,
    },
    /// Bilateral confinement (Deboeuf et al. 2024, seed-002 sheet, L0 = 23.5 cm):
    /// T(Δ), motifs, snap-throughs, S-shape / Yin-Yang; --sweep for the phase diagram.
    Bilateral {
        /// Wall gap h/L0 (default 0.1; seed-002 fig. 2b/3b: h = 10 mm → 0.04255).
        #[arg(long, allow_negative_numbers = true, conflicts_with = "sweep")]
        h_over_l0: Option<f64>,
        /// Segments (sweep: the least per run).
        #[arg(long)]
        segments: Option<usize>,
        /// Largest compression Δ/L0 (default 0.12; sweep 0.6).
        #[arg(long, allow_negative_numbers = true)]
        delta_max: Option<f64>,
        /// Nominal step Δ/L0 (default 5e-4; sweep 2e-3).
        #[arg(long, allow_negative_numbers = true)]
        d_delta: Option<f64>,
        /// Wall friction coefficient (quasi-static Coulomb; not validated).
        #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
        mu: f64,
        /// Stop this many steps after the Yin-Yang first appears (0: go on to --delta-max).
        #[arg(long)]
        stop_after_yinyang: Option<usize>,
        /// Record shapes at these Δ/L0, comma separated.
        #[arg(long, value_delimiter = ',', default_value = "0.02,0.04,0.06,0.08,0.1")]
        shapes_at: Vec<f64>,
        /// Sweep over h/L0 (n_max fit, phase-diagram CSV) instead of one run.
        #[arg(long)]
        sweep: bool,
        /// Sweep gaps h/L0, comma separated.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "0.05,0.07,0.1,0.15,0.2,0.25",
            requires = "sweep"
        )]
        ratios: Vec<f64>,
        /// Sweep: segments per gap, n_seg = max(--segments, this · L0/h).
        #[arg(long, default_value_t = 10.0, requires = "sweep")]
        segs_per_h: f64,
        /// Output folder for the CSV files (none: print only).
        #[arg(short, long)]
        out: Option<PathBuf>,
    },
    /// The long validation runs (minutes to hours per section; measured times in the README).
    Validate {
        /// Sections: euler loop cylinder bilateral friction sweep (default: all).
        sections: Vec<String>,
        /// Fine sweep (more gaps, finer steps; hours).
        #[arg(long)]
        fine: bool,
        /// Output folder for the CSV files (none: print only).
        #[arg(short, long)]
        out: Option<PathBuf>,
    },
}

fn scenario(case: ScenarioCmd) -> ExitCode {
    use crumple::scenario::{self as sc, ScenarioError};
    let is_can = matches!(case, ScenarioCmd::Can { .. });
    let result = match case {
        ScenarioCmd::Dcone {
            opts,
            out,
            overwrite,
            resume,
        } => sc::dcone::command(&opts, out.as_deref(), overwrite, resume),
        ScenarioCmd::Plates {
            mesh,
            thickness,
            speed,
            strain,
            no_contacts,
            samples,
            imperfection,
            elasticity,
            out,
            overwrite,
            resume,
        } => sc::shells::command(
            &sc::shells::ShellOptions {
                kind: "mesh".into(),
                elasticity,
                speed,
                strain,
                contacts: !no_contacts,
                samples,
                imperfection,
                mesh: Some(mesh),
                thickness: Some(thickness),
                progress: true,
                ..sc::shells::ShellOptions::can()
            },
            out.as_deref(),
            overwrite,
            resume,
        ),
        ScenarioCmd::Can { args: a } | ScenarioCmd::Box { args: a } => {
            let d = if is_can {
                sc::shells::ShellOptions::can()
            } else {
                sc::shells::ShellOptions::cube()
            };
            let o = sc::shells::ShellOptions {
                size: a.size.unwrap_or(d.size),
                aspect: a.aspect.unwrap_or(d.aspect),
                a_over_h: a.a_over_h,
                speed: a.speed,
                strain: a.strain.unwrap_or(d.strain),
                contacts: !a.no_contacts,
                samples: a.samples,
                imperfection: a.imperfection,
                load: a.load,
                loading: a.loading,
                tolerance: a.tolerance,
                max_evals: a.max_evals,
                minimizer: a.minimizer,
                ends: a.ends,
                model: a.model,
                section: a.section,
                progress: true,
                ..d
            };
            sc::shells::command(&o, a.out.as_deref(), a.overwrite, a.resume)
        }

        ScenarioCmd::Ridge {
            opts,
            out,
            overwrite,
            resume,
        } => sc::ridge::command(&opts, out.as_deref(), overwrite, resume),
    };
    match result {
        Ok(text) => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        Err(e @ ScenarioError::Input(_)) => {
            eprintln!("error: {e}");
            ExitCode::from(EXIT_INPUT)
        }
        Err(e @ ScenarioError::Failed(_)) => {
            eprintln!("error: {e}");
            ExitCode::from(3)
        }
        Err(ScenarioError::Partial { report, error }) => {
            print!("{report}");
            eprintln!("error: {error}");
            ExitCode::from(3)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn rod(case: RodCmd, overwrite: bool) -> ExitCode {
    use crumple::rod::commands as rc;
    let result = match case {
        RodCmd::Euler {
            segments,
            post_delta,
            out,
        } => rc::euler(&rc::EulerOptions { segments, post_delta }, out.as_deref(), overwrite),
        RodCmd::Loop { segments, out } => rc::elastic_loop(&rc::LoopOptions { segments }, out.as_deref(), overwrite),
        RodCmd::Cylinder {
            segments,
            eps,
            branch,
            out,
        } => rc::cylinder(
            &rc::CylinderOptions { segments, eps, branch },
            out.as_deref(),
            overwrite,
        ),
        RodCmd::Bilateral {
            h_over_l0,
            segments,
            delta_max,
            d_delta,
            mu,
            stop_after_yinyang,
            shapes_at,
            sweep,
            ratios,
            segs_per_h,
            out,
        } => {
            let d = if sweep {
                rc::BilateralOptions::sweep_default()
            } else {
                rc::BilateralOptions::default()
            };
            let o = rc::BilateralOptions {
                h_over_l0: h_over_l0.unwrap_or(d.h_over_l0),
                segments: segments.unwrap_or(d.segments),
                delta_max: delta_max.unwrap_or(d.delta_max),
                d_delta: d_delta.unwrap_or(d.d_delta),
                mu,
                stop_after_yinyang: match stop_after_yinyang {
                    Some(0) => None,
                    Some(k) => Some(k),
                    None => d.stop_after_yinyang,
                },
                shapes_at: if sweep { Vec::new() } else { shapes_at },
            };
            let s = sweep.then_some(rc::SweepOptions { ratios, segs_per_h });
            rc::bilateral(&o, s.as_ref(), out.as_deref(), overwrite)
        }
        RodCmd::Validate { sections, fine, out } => rc::validate(&sections, fine, out.as_deref(), overwrite),
    };
    match result {
        Ok(text) => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        Err(e @ rc::RodError::Input(_)) => {
            eprintln!("error: {e}");
            ExitCode::from(EXIT_INPUT)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn load(path: &Option<PathBuf>) -> Result<Config, crumple::config::ConfigError> {
    match path {
        Some(p) => Config::from_file(p),
        None => Config::from_toml(DEFAULT_CONFIG),
    }
}

/// Exit status for bad input (config, arguments, existing folder).
const EXIT_INPUT: u8 = 2;
/// Exit status for a run stopped by a numerical blow-up.
const EXIT_BLOWUP: u8 = 3;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let threads = match cli.threads {
        Some(0) => {
            eprintln!("error: --threads must be ≥ 1");
            return ExitCode::from(EXIT_INPUT);
        }
        Some(t) => t,
        None => std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
    };
    // SIGINT/SIGTERM: finish the step, checkpoint, flush, exit 130.
    let _ = ctrlc::set_handler(crumple::run::request_stop);
    let pool = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: cannot start {threads} threads: {e}");
            return ExitCode::FAILURE;
        }
    };
    // Everything runs inside the pool so parallel loops are cheap to start.
    pool.install(|| dispatch(cli.cmd))
}

fn dispatch(cmd: Cmd) -> ExitCode {
    match cmd {
        Cmd::Analyze {
            path,
            snapshot,
            step,
            out,
            range_lo,
            range_hi,
            field,
            threshold,
            min_size,
            min_depth,
            focus_lo,
            focus_hi,
            size,
            force,
            no_series,
            members,
        } => {
            let Some(image) = size
                .split_once('x')
                .and_then(|(w, h)| Some((w.trim().parse().ok()?, h.trim().parse().ok()?)))
            else {
                eprintln!("error: --size {size}: expected WIDTHxHEIGHT, e.g. 1200x900");
                return ExitCode::from(EXIT_INPUT);
            };
            let opts = crumple::analyze::AnalyzeOptions {
                snapshot,
                step,
                out,
                range: (range_lo, range_hi),
                field,
                threshold,
                min_relative_size: min_size,
                min_depth,
                focus_range: (focus_lo, focus_hi),
                image,
                force,
                series: !no_series,
                members,
            };
            match crumple::analyze::analyze(&path, &opts) {
                Ok(o) => {
                    print!("{}", crumple::analyze::summary_text(&o));
                    ExitCode::SUCCESS
                }
                Err(e @ crumple::analyze::AnalyzeError::Input(_)) => {
                    eprintln!("error: {e}");
                    ExitCode::from(EXIT_INPUT)
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Cmd::Sweep {
            config,
            params,
            out,
            jobs,
            overwrite,
            quiet,
        } => sweep(config, params, out, jobs, overwrite, quiet),
        Cmd::DefaultConfig => {
            print!("{DEFAULT_CONFIG}");
            ExitCode::SUCCESS
        }
        Cmd::Theory => {
            print!("{}", crumple::theory::all_tables());
            ExitCode::SUCCESS
        }
        Cmd::Check { config } => {
            let cfg = match load(&config) {
                Ok(c) => c,
                Err(e) => return input_error(e),
            };
            match cfg.derive() {
                Ok(d) => {
                    print!("{}", crumple::run::check_report(&cfg, &d));
                    ExitCode::SUCCESS
                }
                Err(e) => input_error(e),
            }
        }
        Cmd::Run {
            config,
            out,
            overwrite,
            quiet,
            stop_at_step,
        } => {
            let cfg = match load(&config) {
                Ok(c) => c,
                Err(e) => return input_error(e),
            };
            let d = match cfg.derive() {
                Ok(d) => d,
                Err(e) => return input_error(e),
            };
            for w in &d.warnings {
                eprintln!("warning: {w}");
            }
            if let Some(w) = crumple::run::disk_warning(&cfg, &d, &out) {
                eprintln!("warning: {w}");
            }
            if !quiet {
                eprintln!(
                    "crumple {}: {} nodes, {} steps of {:.3e} s, into {}",
                    crumple::VERSION,
                    d.nodes,
                    d.steps,
                    d.time_step,
                    out.display()
                );
            }
            let opts = crumple::run::RunOptions {
                quiet,
                overwrite,
                stop_at_step,
            };
            report(crumple::run::run(&cfg, &d, &out, &opts), &out, quiet)
        }
        Cmd::Resume {
            dir,
            quiet,
            stop_at_step,
        } => {
            let opts = crumple::run::RunOptions {
                quiet,
                overwrite: false,
                stop_at_step,
            };
            report(crumple::run::resume(&dir, &opts), &dir, quiet)
        }
        Cmd::Rod { case, overwrite } => rod(case, overwrite),
        Cmd::Scenario { case } => scenario(case),
        Cmd::Reproduce {
            ids,
            list,
            out,
            scale,
            overwrite,
            quiet,
        } => reproduce(ids, list, out, &scale, overwrite, quiet),
        Cmd::Mesh { case } => mesh(case),
        Cmd::Bench {
            nodes,
            thread_counts,
            repeats,
            cases,
            json,
        } => {
            if let Some(bad) = cases.iter().find(|c| !crumple::bench::CASES.contains(&c.as_str())) {
                eprintln!(
                    "error: --cases: unknown case {bad:?}; allowed are {}",
                    crumple::bench::CASES.join(", ")
                );
                return ExitCode::from(EXIT_INPUT);
            }
            let table = crumple::bench::run_benchmarks(&nodes, &thread_counts, repeats.max(1), &cases);
            print!("{}", crumple::bench::format_table(&table));
            if let Some(p) = json {
                let _ = std::fs::write(p, serde_json::to_string_pretty(&table).unwrap_or_default());
            }
            ExitCode::SUCCESS
        }
    }
}

fn mesh(case: MeshCmd) -> ExitCode {
    let MeshCmd::Disc {
        radius,
        spacing,
        out,
        overwrite,
    } = case;
    let ext = out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("obj") | Some("stl")) {
        eprintln!("error: --out {}: the file must end in .obj or .stl", out.display());
        return ExitCode::from(EXIT_INPUT);
    }
    if out.exists() && !overwrite {
        eprintln!(
            "error: --out {}: the file exists (use --overwrite to replace it)",
            out.display()
        );
        return ExitCode::from(EXIT_INPUT);
    }
    let m = match crumple::mesh::disc::spiral_disc(radius, spacing) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: --radius {radius}, --spacing {spacing}: {e}");
            return ExitCode::from(EXIT_INPUT);
        }
    };
    use crumple::mesh::import::{write_obj, write_stl_ascii};
    let bytes = if ext.as_deref() == Some("obj") {
        write_obj(&m)
    } else {
        write_stl_ascii(&m, "crumple spiral disc")
    };
    if let Err(e) = crumple::output::write_atomic(&out, bytes.as_bytes()) {
        eprintln!("error: writing {}: {e}", out.display());
        return ExitCode::from(1);
    }
    let q = m.quality();
    println!(
        "wrote {}: {} nodes, {} triangles; edges {:.3}–{:.3} of the spacing (mean {:.3}), angles {:.1}–{:.1}°",
        out.display(),
        m.positions.len(),
        m.triangles.len(),
        q.min_edge / spacing,
        q.max_edge / spacing,
        q.mean_edge / spacing,
        q.min_angle_deg,
        q.max_angle_deg
    );
    ExitCode::SUCCESS
}

/// Exit status of a run stopped by SIGINT/SIGTERM or `--stop-at-step`
/// (a checkpoint was written).
const EXIT_INTERRUPTED: u8 = 130;

fn report(
    result: Result<crumple::run::Summary, crumple::run::RunError>,
    out: &std::path::Path,
    quiet: bool,
) -> ExitCode {
    use crumple::run::RunError;
    match result {
        Ok(s) => {
            if !quiet {
                let shape = if s.volume_fraction.is_finite() {
                    format!("R/R0 = {:.3}, Φ = {:.3}", s.radius_ratio, s.volume_fraction)
                } else {
                    format!("Rg = {:.4e} m", s.radius_of_gyration)
                };
                eprintln!(
                    "{} after {} steps: {shape}, E = {:.4e} J, balance error {:.2e}, {:.3e} node-steps/s on {} threads",
                    s.status,
                    s.steps,
                    s.energies.stretching + s.energies.bending,
                    s.relative_balance_error,
                    s.node_steps_per_s,
                    s.threads
                );
                if let Some(m) = s.metropolis {
                    eprintln!(
                        "Metropolis test ({} energy): {} heated steps, {} retried with {} substeps ({} of them accepted), {} rejected ({:.3} %), {} trapped and freed by an unjudged step of {} substeps, accepted energy error {:.2e} J (part of the balance error above)",
                        s.metropolis_energy.as_deref().unwrap_or("shadow"),
                        m.judged,
                        m.retried,
                        crumple::sim::RETRY_SUBSTEPS,
                        m.retry_accepted,
                        m.rejected,
                        100.0 * m.rejected as f64 / (m.judged.max(1)) as f64,
                        m.escaped,
                        crumple::sim::ESCAPE_SUBSTEPS,
                        m.energy_error
                    );
                }
            }
            ExitCode::SUCCESS
        }
        Err(RunError::Exists(p)) => {
            eprintln!(
                "error: output folder {} already exists and is not empty; use --overwrite to replace it, choose another with -o, or continue it with `crumple resume {}`",
                p.display(),
                p.display()
            );
            ExitCode::from(EXIT_INPUT)
        }
        Err(e @ (RunError::NotWritable { .. } | RunError::Resume(_) | RunError::InitialState(_))) => {
            eprintln!("error: {e}");
            ExitCode::from(EXIT_INPUT)
        }
        Err(e @ RunError::BlowUp(_)) => {
            eprintln!("error: {e}");
            eprintln!(
                "the time series, the snapshots and summary.json in {} hold the state up to the failure; the last snapshot before it is the last good state",
                out.display()
            );
            ExitCode::from(EXIT_BLOWUP)
        }
        Err(e @ RunError::Interrupted(_)) => {
            eprintln!("{e}: crumple resume {}", out.display());
            ExitCode::from(EXIT_INTERRUPTED)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn sweep(
    config: Option<PathBuf>,
    params: Vec<String>,
    out: PathBuf,
    jobs: Option<usize>,
    overwrite: bool,
    quiet: bool,
) -> ExitCode {
    use crumple::sweep::{SweepError, SweepOptions, expand_in, parse_param, run_sweep};
    let fail = |e: SweepError| {
        eprintln!("error: {e}");
        ExitCode::from(match e {
            SweepError::Input(_) => EXIT_INPUT,
            SweepError::Io { .. } => 1,
        })
    };
    let base = match &config {
        Some(p) => match std::fs::read_to_string(p) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("error: cannot read {}: {e}", p.display());
                return ExitCode::from(EXIT_INPUT);
            }
        },
        None => DEFAULT_CONFIG.to_string(),
    };
    let params = match params.iter().map(|p| parse_param(p)).collect::<Result<Vec<_>, _>>() {
        Ok(p) => p,
        Err(e) => return fail(e),
    };
    if jobs == Some(0) {
        eprintln!("error: --jobs must be ≥ 1");
        return ExitCode::from(EXIT_INPUT);
    }
    let base_dir = config.as_deref().map(|p| match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    });
    let members = match expand_in(&base, &params, base_dir.as_deref()) {
        Ok(m) => m,
        Err(e) => return fail(e),
    };
    let threads = rayon::current_num_threads();
    let opts = SweepOptions {
        jobs: jobs.unwrap_or(threads).min(members.len()),
        threads,
        overwrite,
        quiet,
    };
    if !quiet {
        eprintln!(
            "crumple sweep: {} members, {} at a time, {} thread(s) each, into {}",
            members.len(),
            opts.jobs.max(1),
            (threads / opts.jobs.max(1)).max(1),
            out.display()
        );
    }
    let label = config
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "(embedded default)".into());
    match run_sweep(&label, &params, &members, &out, &opts) {
        Ok(r) => {
            for (name, status) in &r.statuses {
                println!("{name}: {status}");
            }
            if r.interrupted {
                eprintln!("the sweep was interrupted; interrupted members continue with `crumple resume DIR/NAME`");
                ExitCode::from(EXIT_INTERRUPTED)
            } else if r.blown_up {
                ExitCode::from(EXIT_BLOWUP)
            } else {
                ExitCode::SUCCESS
            }
        }
        Err(e) => fail(e),
    }
}

fn reproduce(ids: Vec<String>, list: bool, out: PathBuf, scale: &str, overwrite: bool, quiet: bool) -> ExitCode {
    use crumple::reproduce as rp;
    if list {
        if !ids.is_empty() {
            eprintln!("error: --list takes no IDs");
            return ExitCode::from(EXIT_INPUT);
        }
        print!("{}", rp::list_text());
        return ExitCode::SUCCESS;
    }
    let fail = |e: rp::ReproError| {
        eprintln!("error: {e}");
        ExitCode::from(match e {
            rp::ReproError::Input(_) => EXIT_INPUT,
            _ => 1,
        })
    };
    let scale = match rp::Scale::parse(scale) {
        Ok(s) => s,
        Err(e) => return fail(e),
    };
    let opts = rp::Options {
        out,
        scale,
        overwrite,
        quiet,
    };
    match rp::reproduce(&ids, &opts) {
        Ok(o) => {
            for (id, verdict, secs) in &o.results {
                println!("{id}: {verdict} ({secs:.1} s)");
            }
            println!("report: {}", o.out.join("index.html").display());
            if o.interrupted {
                eprintln!("interrupted: the finished results are in the report; rerun the others");
                ExitCode::from(EXIT_INTERRUPTED)
            } else if o.failed {
                ExitCode::FAILURE
            } else {
                ExitCode::SUCCESS
            }
        }
        Err(e) => fail(e),
    }
}

fn input_error(e: crumple::config::ConfigError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(EXIT_INPUT)
}
