//! Throughput benchmarks (`crumple bench`): node-steps per second of the
//! full time step (integration, forces, contact-list maintenance) for
//! square Seung sheets, with bonded forces alone and with node-sphere
//! contacts in a crumpled state (Φ ≈ 0.3), on several thread counts; the
//! `beam` case is the beam-element sheet with bonded forces alone, and
//! `beam_crumpled` the beam-element sheet with triangle contacts in a
//! crumpled state (Φ ≈ 0.3) that the beam engine made. The `relax*` cases
//! time the minimisers of quasi-static loading instead: node-evaluations
//! per second of L-BFGS (`relax`: Seung sheet; `relax_beam`: beam sheet,
//! over positions and rotations; `relax_beam_laplacian`: the beam sheet
//! with the Laplacian preconditioner, its factorisation included) from a
//! rough start, each evaluation with its share of the minimiser's own work.
//!
//! The crumpled states are made by the engine itself (a fast compression
//! in a shrinking sphere) and cached under `target/bench-cache/`, so the
//! first call is slower than later ones.

use crate::config::Config;
use crate::setup;
use crate::sim::Simulation;
use glam::DVec3;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchRow {
    pub nodes: usize,
    pub case: String,
    pub threads: usize,
    pub steps_per_repeat: u64,
    pub median_node_steps_per_s: f64,
    pub min_node_steps_per_s: f64,
    pub max_node_steps_per_s: f64,
    pub ns_per_node_step: f64,
    /// CPU time (all threads) per node-step, median (ns): less sensitive
    /// than wall time to other processes on a shared machine.
    pub cpu_ns_per_node_step: f64,
    pub bytes_per_node: f64,
    pub contacts_per_node: f64,
    /// Candidate pairs in the lists per node.
    pub candidates_per_node: f64,
    /// Contact-list rebuilds per 1000 steps during the timing.
    pub rebuilds_per_1000_steps: f64,
    /// Share of the wall time spent in the contact broad phase (list
    /// rebuilds) and narrow phase (pair forces), when the model reports it.
    pub broad_fraction: Option<f64>,
    pub narrow_fraction: Option<f64>,
}

/// A square sheet config of about `nodes` nodes, h = a, with contacts of
/// the given kind ("spheres", "triangles" or "none").
pub fn square_config(nodes: usize, contacts: &str, shrink: Option<f64>, stop_phi: Option<f64>) -> Config {
    let across = ((nodes as f64) * 3f64.sqrt() / 2.0).sqrt().round().max(3.0) as u64;
    let h = 1e-4;
    let side = h * (across - 1) as f64;
    let conf = match shrink {
        Some(v) => format!(
            "kind = \"sphere\"\nshrink_speed = {v:e}\n{}",
            stop_phi
                .map(|p| format!("stop_volume_fraction = {p}\n"))
                .unwrap_or_default()
        ),
        None => "kind = \"none\"\n".into(),
    };
    let text = format!(
        "[material]\nyoungs_modulus = 1e9\nthickness = {h:e}\ndensity = 1000.0\n\
         [sheet]\nshape = \"square\"\nside = {side:e}\nnodes_across = {across}\nperturbation = 1e-6\n\
         [contacts]\nkind = \"{contacts}\"\n[confinement]\n{conf}\n[integrator]\ndamping = 2e5\n[output]\nsnapshots = false\n[run]\nmax_steps = 100000000\n",
    );
    Config::from_toml(&text).expect("bench config")
}

fn cache_path(nodes: usize, kind: &str, beam: bool) -> PathBuf {
    let tag = match (kind, beam) {
        ("spheres", false) => String::new(),
        (_, false) => format!("_{kind}"),
        (_, true) => format!("_beam_{kind}"),
    };
    PathBuf::from("target/bench-cache").join(format!("crumpled_{nodes}{tag}_v4.bin"))
}

/// A crumpled state: positions, (beam model) orientations, the shell centre and radius.
type Crumpled = (Vec<DVec3>, Option<Vec<[f64; 4]>>, DVec3, f64);

/// The bench config of `nodes` with contacts `kind`, Seung or beam.
fn case_config(nodes: usize, kind: &str, beam: bool, shrink: Option<f64>, stop_phi: Option<f64>) -> Config {
    let mut cfg = square_config(nodes, kind, shrink, stop_phi);
    if beam {
        cfg.model.kind = "beam".into();
    }
    cfg
}

/// A sheet crumpled to Φ ≈ 0.3, from the cache or made now: positions,
/// (beam model) orientations and the shell (centre, radius) holding it.
fn crumpled_state(nodes: usize, kind: &str, beam: bool, quiet: bool) -> Crumpled {
    let path = cache_path(nodes, kind, beam);
    let per_node = if beam { 7 } else { 3 };
    if let Ok(bytes) = std::fs::read(&path) {
        let v: Vec<f64> = bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        let n = case_config(nodes, kind, beam, None, None)
            .derive()
            .map(|d| d.nodes)
            .unwrap_or(0);
        if v.len() == per_node * n + 4 {
            let pos: Vec<DVec3> = v[..3 * n]
                .chunks_exact(3)
                .map(|c| DVec3::new(c[0], c[1], c[2]))
                .collect();
            let q = beam.then(|| {
                v[3 * n..7 * n]
                    .chunks_exact(4)
                    .map(|c| [c[0], c[1], c[2], c[3]])
                    .collect()
            });
            let t = &v[per_node * n..];
            return (pos, q, DVec3::new(t[0], t[1], t[2]), t[3]);
        }
    }
    // Shrink at 40% of the largest allowed speed (faster ones outrun large sheets).
    let probe = case_config(nodes, kind, beam, Some(1.0), Some(0.3))
        .derive()
        .expect("bench config");
    let speed = 0.4 * crate::config::MAX_SHRINK_PER_STEP * 1e-4 / probe.time_step;
    let cfg = case_config(nodes, kind, beam, Some(speed), Some(0.3));
    let d = cfg.derive().expect("bench config");
    if !quiet {
        eprintln!(
            "bench: crumpling a {}-node {} sheet with {kind} contacts to Φ = 0.3 ({} steps, cached for next time)",
            d.nodes,
            if beam { "beam" } else { "Seung" },
            d.steps
        );
    }
    let mut sim = setup::build(&cfg, &d);
    let r_stop = d.final_radius;
    // Slow down for the dense end of the compression (Φ > 0.2), where a fast
    // shell outruns the many layers pressed against it.
    let r_slow = r_stop * 1.5f64.cbrt();
    let mut slowed = false;
    let radius = |s: &Simulation| s.confinement_obs().map(|o| o.radius).unwrap_or(0.0);
    while radius(&sim) > r_stop {
        if !slowed && radius(&sim) < r_slow {
            sim.set_confinement_speed(0.25 * speed);
            slowed = true;
        }
        if let Err(e) = sim.step() {
            panic!("bench preparation blew up: {e}");
        }
    }
    // Let the crumpled sheet settle at fixed radius, so the benchmark sees a
    // crumpled state held at Φ = 0.3 rather than the transient of the fast
    // compression.
    sim.set_confinement_speed(0.0);
    for _ in 0..10_000 {
        if let Err(e) = sim.step() {
            panic!("bench preparation blew up while settling: {e}");
        }
    }
    let shell = sim.confinement.as_ref().map(|c| c.save_state()).unwrap_or_default();
    let (center, radius) = (DVec3::new(shell[0], shell[1], shell[2]), shell[3]);
    let mut vals: Vec<f64> = sim.x.iter().flat_map(|p| p.to_array()).collect();
    let q = sim.beam.as_ref().map(|b| b.q.clone());
    if let Some(q) = &q {
        vals.extend(q.iter().flatten());
    }
    vals.extend_from_slice(&[center.x, center.y, center.z, radius]);
    let bytes: Vec<u8> = vals.iter().flat_map(|x| x.to_le_bytes()).collect();
    let _ = std::fs::create_dir_all(path.parent().unwrap());
    let _ = std::fs::write(&path, bytes);
    (sim.x, q, center, radius)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// User + system CPU time of this process (s).
fn cpu_seconds() -> f64 {
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: getrusage writes into the struct we own.
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut ru) };
    let tv = |t: libc::timeval| t.tv_sec as f64 + 1e-6 * t.tv_usec as f64;
    tv(ru.ru_utime) + tv(ru.ru_stime)
}

/// A thread pool of `threads` threads for one bench case.
fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}

/// Steps per repeat, wall-clock rates (node-steps/s) and CPU time per
/// node-step (ns, all threads together) of each repeat.
fn time_case(sim: &mut Simulation, threads: usize, repeats: usize) -> (u64, Vec<f64>, Vec<f64>) {
    pool(threads).install(|| {
        let n = sim.nodes() as f64;
        // About 0.5 s per repeat at 2·10⁷ node-steps/s.
        let steps = ((1e7 / n) as u64).clamp(10, 20_000);
        let step = |sim: &mut Simulation| {
            if let Err(e) = sim.step() {
                eprintln!("error: bench case of {} nodes: {e}", sim.nodes());
                std::process::exit(1);
            }
        };
        for _ in 0..steps.min(50) {
            step(sim);
        }
        let (mut rates, mut cpu) = (Vec::new(), Vec::new());
        for _ in 0..repeats {
            let (t, c) = (Instant::now(), cpu_seconds());
            for _ in 0..steps {
                step(sim);
            }
            rates.push(steps as f64 * n / t.elapsed().as_secs_f64());
            cpu.push(1e9 * (cpu_seconds() - c) / (steps as f64 * n));
        }
        (steps, rates, cpu)
    })
}

/// The benchmark cases, in the order they run.
pub const CASES: &[&str] = &[
    "bonded",
    "beam",
    "contacts",
    "triangles",
    "beam_crumpled",
    "heated",
    "heated_plain",
    "mesh_lattice",
    "continuum",
    "relax",
    "relax_beam",
    "relax_beam_laplacian",
];

/// The minimiser behind each `relax*` case ([`crate::scenario::relax_with`]).
fn relax_method(case: &str) -> Option<&'static str> {
    match case {
        "relax" | "relax_beam" => Some("lbfgs"),
        "relax_beam_laplacian" => Some("lbfgs-laplacian"),
        _ => None,
    }
}

/// Force evaluations per repeat of a `relax*` case.
const RELAX_EVALUATIONS: usize = 300;

/// A deterministic rough start for the `relax*` cases: every node moved by
/// up to 0.3 lattice constants out of the plane and 0.05 in it.
fn roughen(sim: &mut Simulation, a: f64) {
    let hash = |i: usize, k: u64| {
        let mut z = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ k;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for (i, x) in sim.x.iter_mut().enumerate() {
        *x += DVec3::new(0.1 * hash(i, 1), 0.1 * hash(i, 2), 0.6 * hash(i, 3)) * a;
    }
    sim.compute_forces();
}

/// Force evaluations per repeat and wall-clock rates (node-evaluations/s)
/// and CPU time per node-evaluation (ns) of each repeat of a minimiser
/// case: [`RELAX_EVALUATIONS`] evaluations of `method` from the same
/// rough start, with a tolerance it does not reach, steps capped at a/4 (as the scenarios).
fn time_relax(sim: &mut Simulation, method: &str, a: f64, threads: usize, repeats: usize) -> (u64, Vec<f64>, Vec<f64>) {
    pool(threads).install(|| {
        let n = sim.nodes() as f64;
        let (x0, q0) = (sim.x.clone(), sim.beam.as_ref().map(|b| b.q.clone()));
        let (mut rates, mut cpu, mut evals) = (Vec::new(), Vec::new(), 0);
        for _ in 0..repeats {
            sim.x.clone_from(&x0);
            if let (Some(b), Some(q)) = (sim.beam.as_mut(), &q0) {
                b.q.clone_from(q);
            }
            let (t, c) = (Instant::now(), cpu_seconds());
            let r = crate::scenario::relax_with(sim, method, 1e-300, RELAX_EVALUATIONS, 0.25 * a);
            evals = r.iterations as u64;
            rates.push(evals as f64 * n / t.elapsed().as_secs_f64());
            cpu.push(1e9 * (cpu_seconds() - c) / (evals as f64 * n));
        }
        (evals, rates, cpu)
    })
}

pub fn run_benchmarks(sizes: &[usize], threads: &[usize], repeats: usize, cases: &[String]) -> Vec<BenchRow> {
    let mut rows = Vec::new();
    for &nodes in sizes {
        for &case in CASES {
            if !cases.iter().any(|c| c == case) {
                continue;
            }
            // "contacts": node spheres; "triangles", "beam_crumpled":
            // point–triangle and edge–edge.
            let kind = match case {
                "contacts" => "spheres",
                "triangles" | "beam_crumpled" => "triangles",
                _ => "none",
            };
            let contacts = kind != "none";
            // "beam": the beam-element sheet (isotropic_plate section),
            // bonded forces only, flat, beside Seung's "bonded";
            // "beam_crumpled": the beam sheet crumpled, beside "triangles".
            let beam = case.starts_with("beam") || case.starts_with("relax_beam");
            let mut cfg = case_config(nodes, kind, beam, contacts.then_some(0.0), None);
            // "heated": the flat Seung sheet at 0.5 κ with Metropolis-judged
            // steps; "heated_plain": the same with plain Langevin steps. Both
            // at a = 2h (thesis ch. 5): at a = h and 0.5 κ plain steps blow
            // up within a few thousand steps (triangles pass through
            // zero-area shapes).
            if case.starts_with("heated") {
                cfg.sheet.side = cfg.sheet.side.map(|s| 2.0 * s);
                cfg.thermostat = Some(crate::config::ThermostatCfg {
                    temperature: crate::config::Temperature::Text("0.5 kappa".into()),
                    temperature_end: None,
                    seed: None,
                    noise: "gaussian".into(),
                    viscosity: None,
                    metropolis: Some(case == "heated"),
                    metropolis_energy: None,
                });
            }
            // A shell that does not move keeps the crumpled state confined.
            let cfg = if contacts {
                let mut c = cfg;
                c.confinement.shrink_speed = Some(1e-30);
                c.run.max_steps = Some(u64::MAX / 4);
                c
            } else {
                cfg
            };
            let d = cfg.derive().expect("bench config");
            let start = if contacts {
                Some(crumpled_state(nodes, kind, beam, false))
            } else {
                None
            };
            for &t in threads {
                let mut sim = setup::build(&cfg, &d);
                // The elastic terms of an imported mesh on the same flat
                // sheet: "mesh_lattice" the springs and rest hinges of a
                // curved mesh sheet (`sheet.elasticity = "lattice"`),
                // "continuum" the membrane and plate bending.
                match case {
                    "mesh_lattice" => {
                        sim.elastic = vec![
                            Box::new(crate::forces::springs::Springs::new(
                                &sim.topo,
                                &sim.x0,
                                d.spring_constant,
                            )),
                            Box::new(crate::forces::rest_hinges::RestHinges::new(
                                &sim.topo,
                                &sim.x0,
                                d.hinge_constant,
                            )),
                        ];
                        sim.compute_forces();
                    }
                    "continuum" => {
                        sim.elastic = crate::forces::continuum_terms(
                            &sim.topo,
                            &sim.x0,
                            d.stretching_modulus,
                            d.poisson_ratio,
                            d.bending_modulus,
                            d.hinge_constant,
                        );
                        sim.compute_forces();
                    }
                    _ => {}
                }
                if let Some((x, q, center, radius)) = &start {
                    sim.x.clone_from(x);
                    if let (Some(b), Some(q)) = (sim.beam.as_mut(), q) {
                        b.q.clone_from(q);
                    }
                    if let Some(c) = sim.confinement.as_mut() {
                        // The shell that holds the crumpled sheet at Φ = 0.3.
                        c.reset_sphere(*center, *radius);
                    }
                    sim.compute_forces();
                }
                let rebuilds0 = sim.contact_stats().rebuilds;
                let split0 = sim.contact.as_ref().and_then(|c| c.timings());
                let wall0 = Instant::now();
                let (steps, mut rates, mut cpu) = match relax_method(case) {
                    Some(method) => {
                        let a = d.lattice_constant;
                        roughen(&mut sim, a);
                        time_relax(&mut sim, method, a, t, repeats)
                    }
                    None => time_case(&mut sim, t, repeats),
                };
                let wall = wall0.elapsed().as_secs_f64();
                let split = sim.contact.as_ref().and_then(|c| c.timings()).zip(split0);
                let (broad_fraction, narrow_fraction) = match split {
                    Some(((b1, n1), (b0, n0))) => (Some((b1 - b0) / wall), Some((n1 - n0) / wall)),
                    None => (None, None),
                };
                let rebuilds = sim.contact_stats().rebuilds - rebuilds0;
                let med = median(&mut rates);
                let cs = sim.contact_stats();
                rows.push(BenchRow {
                    nodes: sim.nodes(),
                    case: case.into(),
                    threads: t,
                    steps_per_repeat: steps,
                    median_node_steps_per_s: med,
                    min_node_steps_per_s: rates[0],
                    max_node_steps_per_s: *rates.last().unwrap(),
                    ns_per_node_step: 1e9 / med,
                    cpu_ns_per_node_step: median(&mut cpu),
                    bytes_per_node: sim.memory_bytes() as f64 / sim.nodes() as f64,
                    contacts_per_node: 2.0 * cs.contacts as f64 / sim.nodes() as f64,
                    candidates_per_node: cs.candidates as f64 / sim.nodes() as f64,
                    rebuilds_per_1000_steps: 1000.0 * rebuilds as f64
                        / (steps as f64 * repeats as f64 + steps.min(50) as f64),
                    broad_fraction,
                    narrow_fraction,
                });
                eprintln!("{}", format_row(rows.last().unwrap()));
            }
        }
    }
    rows
}

fn format_row(r: &BenchRow) -> String {
    let pct = |x: Option<f64>| x.map(|v| format!("{:.0}%", 100.0 * v)).unwrap_or_else(|| "–".into());
    format!(
        "| {:>7} | {:<13} | {:>7} | {:>9.3e} | {:>9.3e} – {:>9.3e} | {:>8.1} | {:>8.1} | {:>6.0} | {:>8.2} | {:>8.2} | {:>8.1} | {:>5} | {:>5} |",
        r.nodes,
        r.case,
        r.threads,
        r.median_node_steps_per_s,
        r.min_node_steps_per_s,
        r.max_node_steps_per_s,
        r.ns_per_node_step,
        r.cpu_ns_per_node_step,
        r.bytes_per_node,
        r.contacts_per_node,
        r.candidates_per_node,
        r.rebuilds_per_1000_steps,
        pct(r.broad_fraction),
        pct(r.narrow_fraction)
    )
}

pub fn format_table(rows: &[BenchRow]) -> String {
    let mut s = String::from(
        "| nodes   | case          | threads | median node-steps/s | range (min – max)     | ns/node-step | CPU ns/node-step | B/node | contacts/node | candidates/node | rebuilds/1000 steps | broad | narrow |\n\
         |---------|---------------|---------|-----------|-------------------------|----------|----------|--------|----------|----------|----------|-------|-------|\n",
    );
    for r in rows {
        s.push_str(&format_row(r));
        s.push('\n');
    }
    s
}
