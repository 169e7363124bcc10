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
        /// Cases to measure: bonded, contacts (comma separated).
        #[arg(long, value_delimiter = ',', default_value = "bonded,contacts")]
        cases: Vec<String>,
        /// Write the table as JSON to this file too.
        #[arg(long)]
        json: Option<PathBuf>,
    },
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
        Cmd::Bench {
            nodes,
            thread_counts,
            repeats,
            cases,
            json,
        } => {
            let table = crumple::bench::run_benchmarks(&nodes, &thread_counts, repeats.max(1), &cases);
            print!("{}", crumple::bench::format_table(&table));
            if let Some(p) = json {
                let _ = std::fs::write(p, serde_json::to_string_pretty(&table).unwrap_or_default());
            }
            ExitCode::SUCCESS
        }
    }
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
                eprintln!(
                    "{} after {} steps: R/R0 = {:.3}, Φ = {:.3}, E = {:.4e} J, balance error {:.2e}, {:.3e} node-steps/s on {} threads",
                    s.status,
                    s.steps,
                    s.radius_ratio,
                    s.volume_fraction,
                    s.energies.stretching + s.energies.bending,
                    s.relative_balance_error,
                    s.node_steps_per_s,
                    s.threads
                );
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
        Err(e @ (RunError::NotWritable { .. } | RunError::Resume(_))) => {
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

fn input_error(e: crumple::config::ConfigError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(EXIT_INPUT)
}
