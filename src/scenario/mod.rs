//! 3D confinement experiments built from rigid tools and clamps
//! ([`crate::tools`]): the single ridge (thesis §4.1), the d-cone pushed
//! into a cylindrical frame (seed 001 §4), and boxes and cans compressed
//! between plates (thesis appendix A). Each scenario has small defaults, a
//! comparison with its theory, and writes CSV/JSON into an output folder.
//!
//! Two loading protocols share one force evaluation ([`Simulation`]):
//! * dynamic: the tools move at a finite rate and the damped equations of
//!   motion are integrated ([`Simulation::step`]);
//! * quasi-static ([`quasi_static`]): the protocol time is advanced in
//!   increments and the sheet is relaxed to mechanical equilibrium after
//!   each one by FIRE ([`crate::minimize::fire`]) or, for the d-cone, by
//!   L-BFGS ([`relax_with`], [`crate::minimize::lbfgs`]) until the largest
//!   force is below a tolerance, so there is no inertial error; beam sheets
//!   (positions and orientations) by the dynamical FIRE
//!   ([`relax_beam`], [`crate::minimize::fire_simulation`]).

pub mod dcone;
pub mod ridge;
pub mod shells;

use crate::confinement::Confinement;
use crate::forces::ForceTerm;
use crate::forces::rest_hinges::RestHinges;
use crate::forces::springs::Springs;
use crate::minimize::{Fire, FireResult, Lbfgs, PlasticUpdate, fire, fire_simulation, lbfgs_preconditioned};
use crate::sim::Simulation;
use crate::tools::Tools;
use crate::topology::Topology;
use glam::DVec3;
use std::path::PathBuf;

/// Errors of the scenario commands.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// Bad option values (exit status 2).
    #[error("{0}")]
    Input(String),
    /// The run stopped: not resolved, or did not converge (exit status 3).
    #[error("{0}")]
    Failed(String),
    /// The run stopped part way (exit status 3) after writing what it had
    /// measured before the failure: `report` is that part's report (with
    /// the list of files written), `error` why it stopped.
    #[error("{error}")]
    Partial { report: String, error: String },
    #[error("cannot write {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// The end of a run that keeps a state file (`state`, in its output
/// folder): complete (`failure` None), the report, and the state and the
/// temporary of an atomic write a kill interrupted are removed; stopped,
/// the [`stopped_part_way`] error, saying that the state stays and that
/// `--resume` continues (with a larger --max-evals where the limit, not
/// the minimiser, stopped it: see [`why_unconverged`]).
pub(crate) fn finish_with_state(
    report: String,
    failure: Option<String>,
    state: Option<&std::path::Path>,
    done: usize,
    total: usize,
    what: &str,
) -> Result<String, ScenarioError> {
    match failure {
        None => {
            if let Some(p) = state {
                remove_state(p);
            }
            Ok(report)
        }
        Some(why) => {
            let why = match state {
                Some(p) => format!(
                    "{why}; {} keeps the converged ones: the same command with --resume continues (with a larger --max-evals where the limit stopped it)",
                    p.display()
                ),
                None => why,
            };
            Err(stopped_part_way(report, why, done, total, what))
        }
    }
}

/// The end of the error message of a relaxation that did not converge in
/// `evaluations` force evaluations with the limit `max_evals`: at the
/// limit, that `--max-evals` raises it; before it (L-BFGS whose line
/// search found no lower energy even along the steepest-descent
/// direction: the energy no longer resolves what the force asks), that a
/// larger limit will not help.
pub(crate) fn why_unconverged(evaluations: usize, max_evals: usize) -> &'static str {
    if evaluations >= max_evals {
        "--max-evals raises the limit"
    } else {
        "the minimiser stopped before the limit: its line search found no lower energy even along steepest descent, so a larger --max-evals will not help; a looser --tolerance or another --minimizer may"
    }
}

/// Remove a state file and the temporary of an atomic write of it that a
/// kill interrupted.
pub(crate) fn remove_state(p: &std::path::Path) {
    let name = p.file_name().unwrap_or_default().to_string_lossy().into_owned();
    let _ = std::fs::remove_file(p);
    let _ = std::fs::remove_file(p.with_file_name(format!(".{name}.tmp")));
}

/// Open the output of a run that keeps the state file `file` in its
/// output folder: [`check_state_file`] (`what`: the kind of run, for the
/// messages), then the [`Sink`] (an existing folder is allowed with
/// `--overwrite` or `--resume`), and with `--overwrite` the old state is
/// removed (the run starts afresh). Returns the sink and the state's path
/// (None without an output folder).
pub(crate) fn state_sink(
    out: Option<&std::path::Path>,
    file: &str,
    resume: bool,
    overwrite: bool,
    what: &str,
) -> Result<(Sink, Option<PathBuf>), ScenarioError> {
    let state = out.map(|d| d.join(file));
    check_state_file(
        state.as_deref(),
        resume,
        overwrite,
        what,
        &format!("a {what} in its output folder (-o DIR)"),
    )?;
    let sink = Sink::new(out, overwrite || resume)?;
    if let (false, Some(p)) = (resume, &state) {
        remove_state(p);
    }
    Ok((sink, state))
}

/// The error of a run that stopped at `why` after `done` of its `total`
/// `what` (relaxed and written, reported in `report`).
pub(crate) fn stopped_part_way(
    mut report: String,
    why: String,
    done: usize,
    total: usize,
    what: &str,
) -> ScenarioError {
    use std::fmt::Write;
    let _ = writeln!(
        report,
        "STOPPED after {done} of {total} {what}: the rows above are the ones that converged"
    );
    ScenarioError::Partial {
        report,
        error: format!("{why}; the {done} {what} before it are reported and written"),
    }
}

pub(crate) fn input<T>(msg: impl Into<String>) -> Result<T, ScenarioError> {
    Err(ScenarioError::Input(msg.into()))
}

/// Check that `v` is positive and finite, naming the option otherwise.
pub(crate) fn positive(name: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        input(format!("--{name} = {v}: must be positive and finite"))
    }
}

pub use crate::output::Sink;

/// Whether a state file's options (JSON, `saved`) are this run's
/// (`options`): equal as JSON objects once the options in `added` that
/// `saved` lacks (options added after such files were first written) are
/// given the value every earlier run had, and with the keys in `free`
/// (options that do not change what the state holds) left out of both.
pub(crate) fn same_options(saved: &str, options: &str, added: &[(&str, &str)], free: &[&str]) -> bool {
    let (Ok(serde_json::Value::Object(mut saved)), Ok(serde_json::Value::Object(mut options))) =
        (serde_json::from_str(saved), serde_json::from_str(options))
    else {
        return false;
    };
    for (key, value) in added {
        saved.entry(*key).or_insert_with(|| (*value).into());
    }
    for key in free {
        saved.remove(*key);
        options.remove(*key);
    }
    saved == options
}

/// Refuse a state file in the output folder that the command would
/// neither continue nor replace, and `--resume` without one. `state`: the
/// file a run with these options keeps (None: it keeps none; `none_why`
/// says what `--resume` needs then); `what`: the kind of run, for the
/// messages.
pub(crate) fn check_state_file(
    state: Option<&std::path::Path>,
    resume: bool,
    overwrite: bool,
    what: &str,
    none_why: &str,
) -> Result<(), ScenarioError> {
    let name = |p: &std::path::Path| p.file_name().unwrap_or_default().to_string_lossy().into_owned();
    let dir = |p: &std::path::Path| p.parent().map(|d| d.display().to_string()).unwrap_or_default();
    match state {
        None if resume => input(format!("--resume continues {none_why}")),
        Some(p) if resume && !p.exists() => input(format!(
            "--resume: {} holds no state of a stopped run ({})",
            dir(p),
            name(p)
        )),
        Some(p) if p.exists() && !resume && !overwrite => input(format!(
            "{} holds the state of a stopped {what}: --resume continues it, --overwrite starts afresh",
            dir(p)
        )),
        _ => Ok(()),
    }
}

impl From<crate::output::SinkError> for ScenarioError {
    fn from(e: crate::output::SinkError) -> Self {
        match e {
            crate::output::SinkError::Write { path, source } => ScenarioError::Io { path, source },
            other => ScenarioError::Input(other.to_string()),
        }
    }
}

/// An isotropic elastic material and its Seung-lattice constants at
/// lattice constant a (ν = 1/3): k = √3 Y h/2, κ = Y h³/(12(1 − ν²)),
/// K = 2κ/√3, node mass ρ h (√3/2) a².
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Lattice {
    pub youngs_modulus: f64,
    pub thickness: f64,
    pub density: f64,
    pub lattice_constant: f64,
    pub spring_constant: f64,
    pub hinge_constant: f64,
    pub bending_modulus: f64,
    pub node_mass: f64,
}

impl Lattice {
    pub fn new(y: f64, h: f64, rho: f64, a: f64) -> Self {
        let kappa = y * h.powi(3) / (12.0 * (1.0 - 1.0 / 9.0));
        Lattice {
            youngs_modulus: y,
            thickness: h,
            density: rho,
            lattice_constant: a,
            spring_constant: 3f64.sqrt() / 2.0 * y * h,
            hinge_constant: 2.0 * kappa / 3f64.sqrt(),
            bending_modulus: kappa,
            node_mass: rho * h * 3f64.sqrt() / 2.0 * a * a,
        }
    }

    /// Stability limit 2/ω_max with `extra` stiffness per node (N/m) from
    /// tools, clamps and contacts (the bound of [`crate::config`]).
    pub fn stable_time_step(&self, extra: f64) -> f64 {
        let (k, kh, a) = (self.spring_constant, self.hinge_constant, self.lattice_constant);
        2.0 / ((6.0 * k + crate::setup::hinge_stiffness_bound(kh, 1.0, a) + extra) / self.node_mass).sqrt()
    }

    /// Sound speed √(Y/ρ) (m/s).
    pub fn sound_speed(&self) -> f64 {
        (self.youngs_modulus / self.density).sqrt()
    }
}

/// The elastic terms of a Seung sheet with rest shape `x0`: the fused
/// kernel when the rest shape is flat, otherwise springs with the rest
/// lengths and hinges with the rest dihedral angles of `x0`.
pub fn elastic_terms(topo: &Topology, x0: &[DVec3], lat: &Lattice) -> Vec<Box<dyn ForceTerm>> {
    crate::forces::rest_shape_terms(topo, x0, lat.spring_constant, lat.hinge_constant)
}

/// The largest node degree of a mesh over 6 (at least 1) and its shortest
/// edge at rest: the mesh's factors in the time-step bounds.
pub fn degree_and_shortest_edge(topo: &Topology, x0: &[DVec3]) -> (f64, f64) {
    let mut degree = vec![0usize; x0.len()];
    let mut shortest = f64::INFINITY;
    for &[i, j] in &topo.edges {
        degree[i as usize] += 1;
        degree[j as usize] += 1;
        shortest = shortest.min((x0[i as usize] - x0[j as usize]).length());
    }
    (degree.into_iter().max().unwrap_or(6).max(6) as f64 / 6.0, shortest)
}

/// The continuum elastic terms of a scenario's sheet on any mesh
/// ([`crate::forces::continuum_terms`], with the lattice's moduli:
/// Y h = 2k/√3, κ = √3 K/2, ν = 1/3) and the stiffness bound of its time
/// step: the membrane's block-Gershgorin bound plus the bending bound
/// 64 K' d/a_min², with K' the larger of K and the plate's largest
/// effective hinge constant, d the largest node degree over 6 and a_min
/// the shortest edge (`crumple run`'s bound on a mesh sheet).
pub struct ContinuumSheet {
    pub terms: Vec<Box<dyn ForceTerm>>,
    /// Largest node stiffness (N/m) of the terms, bounded as above.
    pub stiffness: f64,
}

impl ContinuumSheet {
    /// The lattice's moduli as the continuum's: (Y h, ν, κ).
    fn moduli(lat: &Lattice) -> (f64, f64, f64) {
        (
            2.0 * lat.spring_constant / 3f64.sqrt(),
            1.0 / 3.0,
            3f64.sqrt() / 2.0 * lat.hinge_constant,
        )
    }

    /// The terms alone (no time-step bound), e.g. for energies.
    pub fn terms_only(topo: &Topology, x0: &[DVec3], lat: &Lattice) -> Vec<Box<dyn ForceTerm>> {
        let (yh, nu, kappa) = Self::moduli(lat);
        crate::forces::continuum_terms(topo, x0, yh, nu, kappa, lat.hinge_constant)
    }

    pub fn new(topo: &Topology, x0: &[DVec3], lat: &Lattice) -> Self {
        let (yh, nu, kappa) = Self::moduli(lat);
        let membrane = crate::forces::membrane::Membrane::new(topo, x0, yh, nu);
        let plate = crate::forces::plate::PlateBending::new(topo, x0, kappa, nu);
        let kh = lat.hinge_constant.max(plate.max_hinge_constant());
        let (deg, shortest) = degree_and_shortest_edge(topo, x0);
        // Each part the smaller of its row bound and its element bound
        // (as `setup::parts_frequency_bound`), as a stiffness over the
        // node mass.
        let m = lat.node_mass;
        let masses = vec![m; x0.len()];
        let stretch = membrane
            .max_node_stiffness(x0.len())
            .min(m * membrane.element_frequency_bound(&masses));
        let hinge_rows = crate::setup::hinge_stiffness_bound(kh, deg, shortest);
        let bend = plate
            .element_frequency_bound(x0, lat.hinge_constant, &masses)
            .map_or(hinge_rows, |b| hinge_rows.min(m * b));
        let stiffness = stretch + bend;
        let terms = crate::forces::continuum_terms_of(topo, x0, membrane, plate, lat.hinge_constant);
        ContinuumSheet { terms, stiffness }
    }

    /// Half the stability limit 2/ω of the sheet's nodes with `extra`
    /// (N/m) more stiffness (tools, clamps, contacts).
    pub fn stable_time_step(&self, lat: &Lattice, extra: f64) -> f64 {
        0.5 * 2.0 / ((self.stiffness + extra) / lat.node_mass).sqrt()
    }
}

/// A simulation of a Seung sheet (rest shape `x0`, start `x`) acted on by
/// `tools`, with an optional contact model and the time step `dt`; its
/// elastic terms are `elastic` (e.g. [`ContinuumSheet::terms`]) or, for
/// None, the lattice's ([`elastic_terms`]).
#[allow(clippy::too_many_arguments)]
pub fn simulation(
    topo: Topology,
    x0: Vec<DVec3>,
    x: Vec<DVec3>,
    lat: &Lattice,
    tools: Tools,
    contact: Option<Box<dyn crate::contact::ContactModel>>,
    dt: f64,
    damping: f64,
    elastic: Option<Vec<Box<dyn ForceTerm>>>,
) -> Simulation {
    let elastic = elastic.unwrap_or_else(|| elastic_terms(&topo, &x0, lat));
    Simulation::new(
        topo,
        x0,
        x,
        lat.node_mass,
        dt,
        damping,
        lat.thickness,
        elastic,
        contact,
        Some(Box::new(tools) as Box<dyn Confinement>),
    )
}

/// Frictionless, non-adhesive self-contact by triangle contacts for a
/// shell of Young's modulus `y`, thickness `h` and lattice constant `a`
/// (pressure modulus Y/h, edge stiffness Y a²/h, skin h/2): the contact
/// model of the shell and d-cone scenarios.
pub fn triangle_contacts(
    topo: &Topology,
    x0: &[DVec3],
    y: f64,
    h: f64,
    a: f64,
) -> Box<dyn crate::contact::ContactModel> {
    use crate::contact::triangles::{TriangleContacts, TriangleParams};
    Box::new(TriangleContacts::new(
        topo,
        x0,
        TriangleParams {
            thickness: h,
            pressure_modulus: y / h,
            edge_stiffness: y * a * a / h,
            adhesion: 0.0,
            friction: 0.0,
            skin: 0.5 * h,
        },
    ))
}

/// The stiffness a node can feel from [`triangle_contacts`] (N/m), for
/// the time-step bound: pressed between two layers, two faces of weight
/// A/2 and its share as a triangle corner at the pressure modulus Y/h
/// (A = √3 a²/2 the node's area), plus two edge barriers Y a²/h, as
/// `crumple run`'s bound for its triangle contacts. (Until session 23 the
/// shells used Y A/h², a unit slip: with h = 1 mm about 230× this at
/// a = h, which made their dynamic time step about 7× smaller than
/// needed.)
pub fn triangle_contact_stiffness(y: f64, h: f64, a: f64) -> f64 {
    let area_node = 3f64.sqrt() / 2.0 * a * a;
    2.0 * area_node * y / h + 2.0 * y * a * a / h
}

/// The tools of a scenario simulation.
pub fn tools(sim: &Simulation) -> &Tools {
    sim.confinement
        .as_ref()
        .and_then(|c| c.as_tools())
        .expect("a scenario simulation has tools")
}

/// The tools of a scenario simulation, mutably.
pub fn tools_mut(sim: &mut Simulation) -> &mut Tools {
    sim.confinement
        .as_mut()
        .and_then(|c| c.as_tools_mut())
        .expect("a scenario simulation has tools")
}

/// Relax the sheet at the current protocol time to mechanical equilibrium
/// by FIRE: stop when the largest force component is below `f_tol` (N).
/// Velocities are zeroed; returns the FIRE result (iterations = force
/// evaluations). A beam sheet is relaxed by [`relax_beam`] (positions and
/// rotations); a Seung sheet by [`crate::minimize::fire`] on the positions.
pub fn relax(sim: &mut Simulation, f_tol: f64, max_iter: usize) -> FireResult {
    if sim.beam.is_some() {
        return relax_beam(sim, f_tol, max_iter);
    }
    let m = sim.mass;
    let mut x = sim.x.clone();
    let mask = vec![DVec3::ONE; x.len()];
    // FIRE runs in units of unit mass: pass accelerations; its time step
    // starts at the MD step and may grow to the stability limit's 0.9.
    let p = Fire {
        dt: sim.dt,
        dt_max: 1.8 * sim.dt,
        f_tol: f_tol / m,
        max_iter,
    };
    let mut beat = crate::minimize::Heartbeat::new("fire", f_tol);
    let r = fire(&mut x, &mask, p, |xs, f| {
        sim.x.copy_from_slice(xs);
        sim.compute_forces();
        for (fi, si) in f.iter_mut().zip(&sim.f) {
            *fi = *si / m;
        }
        let e = sim.energies.potential();
        beat.tick(&sim.f, e);
        e
    });
    sim.x = x;
    sim.v.iter_mut().for_each(|v| *v = DVec3::ZERO);
    sim.compute_forces();
    FireResult {
        max_force: r.max_force * m,
        ..r
    }
}

/// Relax a beam sheet at the current protocol time by the dynamical FIRE
/// ([`fire_simulation`]: the simulation's own integrator moves positions
/// and orientations, FIRE mixes velocities and angular velocities). Stop
/// when the largest force component is below `f_tol` (N) and the largest
/// moment component below `f_tol · a` (N m, a the lattice constant: the
/// moment of a couple of forces `f_tol` one lattice constant apart), or
/// after `max_iter` steps. The time step starts at the simulation's and may
/// grow to 1.8 times it (0.9 of the stability limit for the scenarios,
/// which run at half of it), as in [`relax`]. Velocities are zeroed;
/// `iterations` = force evaluations. Without a beam sheet the same
/// algorithm relaxes the positions alone.
pub fn relax_beam(sim: &mut Simulation, f_tol: f64, max_iter: usize) -> FireResult {
    let a = sim.beam.as_ref().map_or(1.0, |b| b.sheet.params.lattice_constant);
    let p = Fire {
        dt: sim.dt,
        dt_max: 1.8 * sim.dt,
        f_tol,
        max_iter,
    };
    fire_simulation(sim, p, f_tol * a, PlasticUpdate::Increment)
}

/// The shift c of the preconditioner `L + c I` of [`relax_with`]'s
/// "lbfgs-laplacian" (L the sheet's graph Laplacian, unit weight per edge):
/// the preconditioning reaches wavelengths up to about 2π/√c ≈ 60 lattice
/// constants. Chosen on the d-cone at Rp/h = 2000 (lattice disc, 30
/// spacings, ε = 0.1: c = 0.1, 0.01, 10⁻³, 10⁻⁴ took 1.54, 0.89, 1.24,
/// 3.0 ·10⁵ force evaluations; unpreconditioned 6.7·10⁵).
pub const PRECONDITIONER_SHIFT: f64 = 1e-2;

/// The minimisers of [`relax_with`].
pub const MINIMIZERS: [&str; 3] = ["lbfgs", "lbfgs-laplacian", "fire"];

/// `--minimizer NAME`: one of [`MINIMIZERS`] (bad input otherwise).
pub(crate) fn check_minimizer(name: &str) -> Result<(), ScenarioError> {
    if MINIMIZERS.contains(&name) {
        Ok(())
    } else {
        input(format!("--minimizer {name}: allowed are {}", MINIMIZERS.join(", ")))
    }
}

/// Relax the sheet at the current protocol time to mechanical equilibrium
/// by `method`: "fire" ([`relax`]), "lbfgs" ([`crate::minimize::lbfgs`])
/// or "lbfgs-laplacian" (L-BFGS preconditioned by the sheet's shifted
/// graph Laplacian, [`crate::minimize::lbfgs_preconditioned`] with
/// [`crate::sparse::LaplacianCholesky`] of the rest mesh's edges and
/// [`PRECONDITIONER_SHIFT`], factored once per call); both L-BFGS on the
/// total potential energy, elastic + tools + contacts, 20 correction
/// pairs, steps capped at `max_step` per node. Stop when the largest force
/// component is below `f_tol` (N) or after `max_iter` force evaluations;
/// velocities are zeroed; `iterations` = force evaluations.
///
/// An elastic beam sheet is minimised over positions and rotations: each
/// node's orientation is q = exp(θ) q₀ from its orientation q₀ at the
/// start, and L-BFGS moves a·θ (a the lattice constant, so a rotation is a
/// length) with the exact conjugate force J_l(θ)ᵀ M / a
/// ([`crate::forces::beam::rotation_vector_force`]); the preconditioner
/// acts on both halves alike. It stops when, besides the forces, the
/// largest moment component is below `f_tol · a` (as [`relax_beam`]):
/// where the minimiser's test in θ passes but the moments' does not, it
/// starts again from the orientations reached (θ = 0, where the two
/// agree). `max_force` is the larger of the largest force and moment / a.
/// A plastic beam sheet is always relaxed by [`relax_beam`] (its return
/// mapping follows the path).
pub fn relax_with(sim: &mut Simulation, method: &str, f_tol: f64, max_iter: usize, max_step: f64) -> FireResult {
    let plastic = sim.beam.as_ref().is_some_and(|b| b.sheet.is_plastic());
    if !method.starts_with("lbfgs") || plastic {
        return relax(sim, f_tol, max_iter);
    }
    use rayon::prelude::*;
    let n = sim.nodes();
    let chol = (method == "lbfgs-laplacian")
        .then(|| crate::sparse::LaplacianCholesky::new(n, &sim.topo.edges, &sim.x0, PRECONDITIONER_SHIFT));
    let apply = |r: &mut [DVec3]| {
        if let Some(c) = &chol {
            // Positions and (beam sheets) rotations in one pass.
            c.solve(r)
        }
    };
    let pc: Option<crate::minimize::Preconditioner> = if chol.is_some() { Some(&apply) } else { None };
    let a = sim.beam.as_ref().map_or(1.0, |b| b.sheet.params.lattice_constant);
    let mut beat = crate::minimize::Heartbeat::new(method, f_tol);
    let mut total = 0;
    loop {
        // Positions, then (beam sheets) a·θ from the orientations now.
        let q0 = sim.beam.as_ref().map(|b| b.q.clone()).unwrap_or_default();
        let mut z = sim.x.clone();
        z.resize(n + q0.len(), DVec3::ZERO);
        let mask = vec![DVec3::ONE; z.len()];
        let p = Lbfgs {
            memory: 20,
            max_step,
            f_tol,
            max_iter: max_iter - total,
        };
        let set = |sim: &mut Simulation, zs: &[DVec3]| {
            sim.x.copy_from_slice(&zs[..n]);
            if let Some(b) = sim.beam.as_mut() {
                use crate::beam::math::{qexp, qmul, qnormalize};
                b.q.par_iter_mut()
                    .zip(q0.par_iter())
                    .zip(zs[n..].par_iter())
                    .with_min_len(crate::par::CHUNK)
                    .for_each(|((q, q0), u)| *q = qnormalize(qmul(qexp((*u / a).to_array()), *q0)));
            }
        };
        let r = lbfgs_preconditioned(&mut z, &mask, p, pc, |zs, f| {
            set(sim, zs);
            sim.compute_forces();
            f[..n].copy_from_slice(&sim.f);
            if let Some(b) = &sim.beam {
                f[n..]
                    .par_iter_mut()
                    .zip(zs[n..].par_iter())
                    .zip(b.m.par_iter())
                    .with_min_len(crate::par::CHUNK)
                    .for_each(|((g, u), m)| *g = crate::forces::beam::rotation_vector_force(*u / a, *m) / a);
            }
            let e = sim.energies.potential();
            beat.tick(f, e);
            e
        });
        set(sim, &z);
        sim.v.iter_mut().for_each(|v| *v = DVec3::ZERO);
        sim.compute_forces();
        total += r.iterations;
        let Some(b) = sim.beam.as_mut() else {
            return r;
        };
        b.w.iter_mut().for_each(|w| *w = DVec3::ZERO);
        let (fmax, mmax) = crate::minimize::largest_components(sim);
        let residual = fmax.max(mmax / a);
        let converged = r.converged && residual < f_tol;
        if converged || !r.converged || !r.energy.is_finite() || total >= max_iter {
            return FireResult {
                iterations: total,
                max_force: residual,
                converged,
                ..r
            };
        }
    }
}

/// Move the protocol time of the simulation and of its tools together to
/// `t` (the tools' positions follow; nothing is integrated).
pub fn set_protocol_time(sim: &mut Simulation, t: f64) {
    tools_mut(sim).set_time(t);
    sim.time = t;
}

/// One equilibrium state of a quasi-static protocol.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct QsState {
    pub time: f64,
    pub stretching: f64,
    pub bending: f64,
    pub wall: f64,
    pub iterations: usize,
    pub max_force: f64,
    pub converged: bool,
}

/// Quasi-static loading: set the protocol time to each of `times` in turn
/// and relax by `method` ([`relax_with`]; "fire": [`relax`], FIRE on the
/// positions of a Seung sheet, by the dynamical FIRE on positions and
/// rotations for a beam sheet; a plastic beam sheet always by the
/// dynamical FIRE, its plastic state committed once per increment; L-BFGS
/// steps capped at `max_step`); `observe` sees the
/// relaxed simulation after each increment.
pub fn quasi_static(
    sim: &mut Simulation,
    times: &[f64],
    f_tol: f64,
    max_iter: usize,
    (method, max_step): (&str, f64),
    mut observe: impl FnMut(&Simulation, &QsState),
) -> Result<Vec<QsState>, ScenarioError> {
    let mut out = Vec::with_capacity(times.len());
    for &t in times {
        set_protocol_time(sim, t);
        let r = relax_with(sim, method, f_tol, max_iter, max_step);
        if !r.energy.is_finite() {
            return Err(ScenarioError::Failed(format!(
                "quasi-static step at t = {t:e} s: the energy is not finite"
            )));
        }
        let e = sim.energies;
        let s = QsState {
            time: t,
            stretching: e.stretching,
            bending: e.bending,
            wall: e.wall,
            iterations: r.iterations,
            max_force: r.max_force,
            converged: r.converged,
        };
        observe(sim, &s);
        out.push(s);
    }
    Ok(out)
}

/// The topology of the triangles whose three nodes are all in `held`
/// (None if there are none), on the full node numbering.
pub fn held_topology(topo: &Topology, held: &[bool]) -> Option<Topology> {
    let tris: Vec<[u32; 3]> = topo
        .triangles
        .iter()
        .copied()
        .filter(|t| t.iter().all(|&i| held[i as usize]))
        .collect();
    (!tris.is_empty()).then(|| Topology::build(topo.nodes, &tris).expect("a subset of a valid mesh"))
}

/// Energy of the elastic elements whose nodes are all in `held` (they are
/// carried rigidly by clamps, so their energy is a constant of the set-up,
/// not a response of the sheet).
pub fn held_element_energy(topo: &Topology, x0: &[DVec3], x: &[DVec3], held: &[bool], lat: &Lattice) -> f64 {
    let Some(sub) = held_topology(topo, held) else {
        return 0.0;
    };
    // Edges of held triangles with both nodes held; an edge of the full
    // mesh between two held nodes that belongs to no held triangle is not
    // counted (it deforms with the free sheet).
    Springs::new(&sub, x0, lat.spring_constant).energy(x) + RestHinges::new(&sub, x0, lat.hinge_constant).energy(x)
}

/// Plain CSV: header and rows.
pub fn csv(header: &[&str], rows: &[Vec<f64>]) -> String {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        let line: Vec<String> = r.iter().map(|v| crate::output::fmt_f64(*v)).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s
}

/// Least-squares slope and intercept of y against x.
pub fn fit_line(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let slope = sxy / sxx;
    (slope, my - slope * mx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_contact_stiffness_of_the_time_step_is_a_stiffness() {
        // N/m: at a fixed a/h it scales with h as the spring constant
        // √3 Y h/2 does (the slip Y A/h² did not scale at all), and at
        // a = h it is (√3 + 2) Y h, 4.3 spring constants.
        let (y, h) = (1e9, 1e-3);
        for lambda in [0.1, 10.0] {
            let r =
                triangle_contact_stiffness(y, lambda * h, lambda * 2.0 * h) / triangle_contact_stiffness(y, h, 2.0 * h);
            assert!((r - lambda).abs() < 1e-12 * lambda, "{r}");
        }
        let k = Lattice::new(y, h, 1000.0, h).spring_constant;
        let ratio = triangle_contact_stiffness(y, h, h) / k;
        assert!(
            (ratio - (3f64.sqrt() + 2.0) * 2.0 / 3f64.sqrt()).abs() < 1e-12,
            "{ratio}"
        );
    }

    #[test]
    fn an_unconverged_relaxation_says_whether_a_larger_limit_would_help() {
        assert_eq!(why_unconverged(2000, 2000), "--max-evals raises the limit");
        let early = why_unconverged(1999, 2000);
        assert!(
            early.contains("stopped before the limit") && early.contains("will not help"),
            "{early}"
        );
    }
    use crate::forces::fd;
    use crate::lattice::keyed_uniform;
    use crate::mesh::shells::{closed_box, closed_can};
    use crate::tools::Clamp;

    fn shell_topology(m: &crate::mesh::Mesh) -> (Topology, Vec<DVec3>) {
        let x0: Vec<DVec3> = m.positions.iter().map(|p| DVec3::from_array(*p)).collect();
        (Topology::build(x0.len(), &m.triangles).unwrap(), x0)
    }

    #[test]
    fn generated_box_and_can_are_force_free_in_their_rest_shape_and_forces_are_gradients() {
        let h = 0.01;
        let lat = Lattice::new(1e9, h, 1000.0, 0.02);
        for mesh in [
            closed_box([0.2, 0.16, 0.12], 0.02).unwrap().mesh,
            closed_can(0.1, 0.15, 0.02).unwrap().mesh,
        ] {
            let (topo, x0) = shell_topology(&mesh);
            let mut terms = elastic_terms(&topo, &x0, &lat);
            assert_eq!(terms.len(), 2, "a curved rest shape uses springs + rest hinges");
            let mut f = vec![DVec3::ZERO; x0.len()];
            let e: f64 = terms.iter_mut().map(|t| t.add_forces(&x0, &mut f)).sum();
            // Reference: the force of a 1 %-of-a random displacement.
            let mut x = x0.clone();
            for (i, p) in x.iter_mut().enumerate() {
                let i = i as u64;
                *p += DVec3::new(keyed_uniform(1, 0, i), keyed_uniform(1, 1, i), keyed_uniform(1, 2, i)) * 2e-4;
            }
            let mut fr = vec![DVec3::ZERO; x0.len()];
            terms.iter_mut().for_each(|t| {
                t.add_forces(&x, &mut fr);
            });
            let fmax = f.iter().map(|v| v.length()).fold(0.0, f64::max);
            let fref = fr.iter().map(|v| v.length()).fold(0.0, f64::max);
            assert!(e.abs() < 1e-15 && fmax < 1e-9 * fref, "E = {e}, |F| = {fmax} vs {fref}");
            let nodes: Vec<usize> = (0..x.len()).step_by(7).collect();
            for t in terms.iter_mut() {
                let err = fd::max_rel_error(t.as_mut(), &x, &nodes, 1e-8);
                assert!(err < 1e-5, "{}: relative error {err}", t.name());
            }
        }
    }

    /// The beam sheet of the generated box and can (`--model beam`) is
    /// stress-free in its rest shape (forces and moments at rest ≪ those of
    /// a small deformation), and a rigid turn of positions and
    /// orientations together costs no energy.
    #[test]
    fn generated_box_and_can_as_beam_sheets_are_stress_free_at_rest_and_under_a_rigid_turn() {
        use crate::beam::math::{qexp, qmul};
        use crate::forces::beam::{BeamTerm, params, section_by_name};
        let (h, a) = (0.01, 0.02);
        let lat = Lattice::new(1e9, h, 1000.0, a);
        for mesh in [
            closed_box([0.2, 0.16, 0.12], a).unwrap().mesh,
            closed_can(0.1, 0.15, a).unwrap().mesh,
        ] {
            let (topo, x0) = shell_topology(&mesh);
            let sec = section_by_name("isotropic_plate", a, h).unwrap();
            let p = params(a, h, 1e9, 1.0 / 3.0, sec, None, lat.node_mass);
            let mut b = BeamTerm::new(&x0, &topo.triangles, &topo.edges, p);
            let eval = |b: &mut BeamTerm, x: &[DVec3]| {
                let mut f = vec![DVec3::ZERO; x.len()];
                let (st, be, _) = b.evaluate(x, &mut f, false);
                (st + be, largest(&f), largest(&b.m))
            };
            let (e0, f0, m0) = eval(&mut b, &x0);
            let q_rest = b.q.clone();
            let x: Vec<DVec3> = x0
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let i = i as u64;
                    *p + DVec3::new(keyed_uniform(1, 0, i), keyed_uniform(1, 1, i), keyed_uniform(1, 2, i)) * 2e-4
                })
                .collect();
            let (e1, f1, m1) = eval(&mut b, &x);
            // A rigid turn by 0.7 rad about (1, 2, 3).
            let th = DVec3::new(1.0, 2.0, 3.0).normalize() * 0.7;
            let r = glam::DQuat::from_scaled_axis(th);
            let turned: Vec<DVec3> = x0.iter().map(|p| r * *p).collect();
            b.q = q_rest.iter().map(|q| qmul(qexp(th.to_array()), *q)).collect();
            let (e2, f2, m2) = eval(&mut b, &turned);
            eprintln!(
                "{} nodes: rest E {e0:.1e} J |F| {f0:.1e} |M| {m0:.1e}; deformed {e1:.2e}, {f1:.2e}, {m1:.2e}; turned {e2:.1e}, {f2:.1e}, {m2:.1e}",
                x0.len()
            );
            assert!(
                e0.abs() < 1e-12 * e1 && f0 < 1e-9 * f1 && m0 < 1e-9 * m1,
                "rest: {e0} {f0} {m0}"
            );
            assert!(
                e2.abs() < 1e-9 * e1 && f2 < 1e-6 * f1 && m2 < 1e-6 * m1,
                "turned: {e2} {f2} {m2}"
            );
        }
    }

    #[test]
    fn a_flat_sheet_uses_the_fused_kernel_and_relax_finds_the_flat_state() {
        let m = crate::lattice::generate(crate::lattice::Shape::Hexagon { diagonal: 1.0 }, 0.1, 0.0);
        let topo = Topology::build(m.node_count(), &m.triangles).unwrap();
        let lat = Lattice::new(1e9, 0.05, 1000.0, 0.1);
        assert_eq!(elastic_terms(&topo, &m.reference, &lat).len(), 1);
        let mut x = m.reference.clone();
        crate::lattice::perturb_heights(&mut x, 0.01, 3);
        let tools = Tools::new(vec![], vec![], 0.05, x.len());
        let dt = 0.5 * lat.stable_time_step(0.0);
        let mut sim = simulation(topo, m.reference.clone(), x, &lat, tools, None, dt, 0.0, None);
        let e0 = sim.energies.potential();
        let tol = 1e-6 * lat.hinge_constant / lat.lattice_constant;
        let r = relax(&mut sim, tol, 100_000);
        assert!(r.converged && r.max_force < tol, "{r:?}");
        assert!(
            sim.energies.potential() < 1e-6 * e0,
            "{} vs {e0}",
            sim.energies.potential()
        );
    }

    #[test]
    fn lbfgs_and_fire_relax_a_pushed_sheet_on_a_rim_to_the_same_equilibrium() {
        use crate::tools::{Clamp, Shape as ToolShape, Tool};
        // A small disk on a ring, its centre pushed down by a hub clamp.
        let a = 0.1;
        let m = crate::lattice::generate(crate::lattice::Shape::Disk { diameter: 1.6 }, a, 0.0);
        let lat = Lattice::new(1e9, 0.02, 1000.0, a);
        let k = lat.spring_constant;
        let x0 = m.reference.clone();
        let hub: Vec<u32> = (0..x0.len() as u32)
            .filter(|&i| x0[i as usize].length() <= 1.01 * a)
            .collect();
        let make = || {
            let topo = Topology::build(m.node_count(), &m.triangles).unwrap();
            let rim = Tool {
                name: "rim".into(),
                shape: ToolShape::Ring {
                    axis: DVec3::Z,
                    radius: 0.5,
                    tube: a,
                },
                origin: DVec3::new(0.0, 0.0, -(a + 0.01)),
                velocity: DVec3::ZERO,
                stop_time: f64::INFINITY,
                stiffness: k,
                drive: None,
            };
            let clamp = Clamp {
                name: "hub".into(),
                anchors: hub.iter().map(|&i| x0[i as usize]).collect(),
                nodes: hub.clone(),
                center: DVec3::ZERO,
                axis: DVec3::Z,
                omega: 0.0,
                velocity: DVec3::new(0.0, 0.0, -0.5),
                stop_time: f64::INFINITY,
                stiffness: 10.0 * k,
            };
            let tools = Tools::new(vec![rim], vec![clamp], 0.02, x0.len());
            let mut x = x0.clone();
            crate::lattice::perturb_heights(&mut x, 1e-3, 5);
            let dt = 0.5 * lat.stable_time_step(10.0 * k);
            let mut sim = simulation(topo, x0.clone(), x, &lat, tools, None, dt, 0.0, None);
            tools_mut(&mut sim).set_time(0.1);
            sim.time = 0.1;
            sim
        };
        let tol = 1e-7 * lat.hinge_constant / a;
        let (mut s1, mut s2, mut s3) = (make(), make(), make());
        let r1 = relax(&mut s1, tol, 2_000_000);
        let r2 = relax_with(&mut s2, "lbfgs", tol, 2_000_000, 0.1 * a);
        assert!(r1.converged && r2.converged, "{r1:?} {r2:?}");
        // The preconditioned L-BFGS: the same state in fewer evaluations.
        let r3 = relax_with(&mut s3, "lbfgs-laplacian", tol, 2_000_000, 0.1 * a);
        assert!(r3.converged, "{r3:?}");
        let e3 = s3.energies.potential();
        assert!(
            (e3 - s2.energies.potential()).abs() < 1e-6 * e3,
            "energies {e3} vs plain"
        );
        // The largest distance between the two states' nodes.
        let max_dx = |a: &Simulation, b: &Simulation| {
            a.x.iter()
                .zip(&b.x)
                .map(|(p, q)| (*p - *q).length())
                .fold(0.0, f64::max)
        };
        let dx3 = max_dx(&s2, &s3);
        assert!(dx3 < 1e-4 * a, "positions differ by {dx3}");
        assert!(
            r3.iterations < r2.iterations,
            "preconditioned {} vs plain {} force evaluations",
            r3.iterations,
            r2.iterations
        );
        eprintln!("force evaluations: preconditioned L-BFGS {}", r3.iterations);
        let (e1, e2) = (s1.energies.potential(), s2.energies.potential());
        assert!((e1 - e2).abs() < 1e-6 * e1, "energies {e1} vs {e2}");
        let dx = max_dx(&s1, &s2);
        assert!(dx < 1e-4 * a, "positions differ by {dx}");
        let f1 = tools(&s1).loads()[1].force.z;
        let f2 = tools(&s2).loads()[1].force.z;
        assert!((f1 - f2).abs() < 1e-5 * f1.abs(), "hub forces {f1} vs {f2}");
        assert!(
            r2.iterations * 3 < r1.iterations,
            "L-BFGS {} vs FIRE {} force evaluations",
            r2.iterations,
            r1.iterations
        );
        eprintln!("force evaluations: FIRE {}, L-BFGS {}", r1.iterations, r2.iterations);
    }

    /// A beam-element sheet (isotropic_plate section, ν = 1/3) with rest
    /// shape `x0`, start `x` and optional tools, at half its stability limit.
    fn beam_sim(topo: Topology, x0: Vec<DVec3>, x: Vec<DVec3>, lat: &Lattice, tools: Option<Tools>) -> Simulation {
        plastic_beam_sim(topo, x0, x, lat, tools, None)
    }

    /// [`beam_sim`] with yield stress σ_y/Y = `yield_stress` (None: elastic).
    fn plastic_beam_sim(
        topo: Topology,
        x0: Vec<DVec3>,
        x: Vec<DVec3>,
        lat: &Lattice,
        tools: Option<Tools>,
        yield_stress: Option<f64>,
    ) -> Simulation {
        use crate::forces::beam::{BeamTerm, params, section_by_name};
        let (a, h) = (lat.lattice_constant, lat.thickness);
        let sec = section_by_name("isotropic_plate", a, h).unwrap();
        let ys = yield_stress.map(|s| s * lat.youngs_modulus);
        let p = params(a, h, lat.youngs_modulus, 1.0 / 3.0, sec, ys, lat.node_mass);
        let beam = BeamTerm::new(&x0, &topo.triangles, &topo.edges, p);
        let extra = tools
            .as_ref()
            .map_or(0.0, |t| t.clamps.iter().map(|c| c.stiffness).fold(0.0, f64::max));
        let wb = 2.0 / beam.stable_time_step();
        let dt = 0.5 * 2.0 / (wb * wb + extra / lat.node_mass).sqrt();
        let conf = tools.map(|t| Box::new(t) as Box<dyn Confinement>);
        let mut sim = Simulation::new(topo, x0, x, lat.node_mass, dt, 0.0, h, Vec::new(), None, conf);
        sim.set_beam(beam);
        sim
    }

    fn largest(v: &[DVec3]) -> f64 {
        v.iter().map(|a| a.abs().max_element()).fold(0.0, f64::max)
    }

    /// A 37-node hexagonal beam-test patch (a = 0.2, h = 0.05): its
    /// topology, material, rest positions and the rest positions moved by
    /// keyed random numbers (stream `key`) of amplitude 0.03 a along the
    /// components where `along` is 1.
    fn jittered_patch(key: u64, along: DVec3) -> (Topology, Lattice, Vec<DVec3>, Vec<DVec3>) {
        let (a, h) = (0.2, 0.05);
        let m = crate::lattice::generate(crate::lattice::Shape::Hexagon { diagonal: 1.2 }, a, 0.0);
        let topo = Topology::build(m.node_count(), &m.triangles).unwrap();
        let lat = Lattice::new(1e9, h, 1000.0, a);
        let x0 = m.reference.clone();
        let x = x0
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let i = i as u64;
                let r = DVec3::new(
                    keyed_uniform(key, 0, i),
                    keyed_uniform(key, 1, i),
                    keyed_uniform(key, 2, i),
                );
                *p + r * along * (0.03 * a)
            })
            .collect();
        (topo, lat, x0, x)
    }

    #[test]
    fn relax_beam_returns_a_randomly_deformed_beam_sheet_to_rest() {
        // 37 nodes; positions and orientations perturbed at random.
        let (topo, lat, x0, x) = jittered_patch(4, DVec3::ONE);
        let a = lat.lattice_constant;
        let mut sim = beam_sim(topo, x0.clone(), x, &lat, None);
        let b = sim.beam.as_mut().unwrap();
        for (i, q) in b.q.iter_mut().enumerate() {
            let i = i as u64;
            let th = [keyed_uniform(5, 0, i), keyed_uniform(5, 1, i), keyed_uniform(5, 2, i)].map(|c| 0.05 * c);
            *q = crate::beam::math::qmul(crate::beam::math::qexp(th), *q);
        }
        sim.compute_forces();
        let e0 = sim.energies.potential();
        let m0 = largest(&sim.beam.as_ref().unwrap().m);
        let tol = 1e-9 * lat.hinge_constant / a;
        let r = relax(&mut sim, tol, 200_000);
        let (f, mo) = (largest(&sim.f), largest(&sim.beam.as_ref().unwrap().m));
        let e = sim.energies.potential();
        eprintln!(
            "{} nodes: E {e0:.3e} -> {e:.3e} J, largest moment {m0:.3e} -> {mo:.3e} N m, force {f:.3e} N, {} force evaluations",
            sim.nodes(),
            r.iterations
        );
        assert!(sim.nodes() > 30 && sim.nodes() < 60, "{}", sim.nodes());
        assert!(r.converged, "{r:?}");
        assert!(f < tol && mo < tol * a, "force {f:e}, moment {mo:e}");
        assert!(e < 1e-12 * e0, "E = {e:e} of {e0:e}");
        // The rest state up to a rigid motion: every edge has its rest length.
        let stretch = sim
            .topo
            .edges
            .iter()
            .map(|&[i, j]| {
                let (i, j) = (i as usize, j as usize);
                ((sim.x[i] - sim.x[j]).length() / (x0[i] - x0[j]).length() - 1.0).abs()
            })
            .fold(0.0, f64::max);
        assert!(stretch < 1e-9, "edge strain {stretch:e}");
        assert!(sim.v.iter().all(|v| *v == DVec3::ZERO));
        assert!(sim.beam.as_ref().unwrap().w.iter().all(|w| *w == DVec3::ZERO));
        assert_eq!(sim.time, 0.0);
    }

    #[test]
    fn fire_mixing_turns_velocities_and_angular_velocities_towards_forces_and_moments() {
        // FIRE's mixing with α = 1 in the kinetic-energy metric: v ∥ F and
        // ω ∥ M at every node, with the kinetic energy kept.
        let (topo, lat, x0, x) = jittered_patch(6, DVec3::new(1.0, 0.0, 1.0));
        let mut sim = beam_sim(topo, x0, x, &lat, None);
        let rnd = |s: u64, i: usize| {
            let i = i as u64;
            DVec3::new(keyed_uniform(s, 0, i), keyed_uniform(s, 1, i), keyed_uniform(s, 2, i))
        };
        for i in 0..sim.nodes() {
            sim.v[i] = rnd(7, i);
            sim.beam.as_mut().unwrap().w[i] = rnd(8, i) * 10.0;
        }
        let ke = sim.kinetic_energy();
        let mut scratch = vec![[0.0; 3]; crate::par::chunks_for(sim.nodes())];
        let [_, u2, g2] = crate::minimize::power_and_norms(&sim, &mut scratch);
        assert!((u2 - 2.0 * ke).abs() < 1e-12 * u2);
        crate::minimize::mix_velocities(&mut sim, 1.0, (u2 / g2).sqrt());
        assert!(
            (sim.kinetic_energy() - ke).abs() < 1e-12 * ke,
            "{} vs {ke}",
            sim.kinetic_energy()
        );
        let b = sim.beam.as_ref().unwrap();
        for i in 0..sim.nodes() {
            let (v, f, w, mo) = (sim.v[i], sim.f[i], b.w[i], b.m[i]);
            assert!(
                v.cross(f).length() <= 1e-12 * v.length() * f.length(),
                "node {i}: v {v} F {f}"
            );
            assert!(
                w.cross(mo).length() <= 1e-12 * w.length() * mo.length(),
                "node {i}: ω {w} M {mo}"
            );
            assert!(v.dot(f) >= 0.0 && w.dot(mo) >= 0.0);
        }
    }

    /// A strip 8a × 3.5a (about 40 nodes) of beams: the left side held in
    /// place, the right side lifted by 0.4a and turned by 0.2 rad about x
    /// (protocol time 1 s, set).
    fn held_strip(yield_stress: Option<f64>) -> (Simulation, Lattice) {
        let (a, h) = (0.1, 0.02);
        let m = crate::lattice::generate(
            crate::lattice::Shape::Rectangle {
                width: 8.0 * a,
                height: 3.5 * a,
            },
            a,
            0.0,
        );
        let topo = Topology::build(m.node_count(), &m.triangles).unwrap();
        let lat = Lattice::new(1e9, h, 1000.0, a);
        let x0 = m.reference.clone();
        let (lo, hi) = x0
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.x), h.max(p.x)));
        let k = 10.0 * lat.spring_constant;
        let clamp = |name: &str, nodes: Vec<u32>, velocity: DVec3, omega: f64| Clamp {
            name: name.into(),
            anchors: nodes.iter().map(|&i| x0[i as usize]).collect(),
            nodes,
            center: DVec3::new(hi, 0.0, 0.0),
            axis: DVec3::X,
            omega,
            velocity,
            stop_time: 1.0,
            stiffness: k,
        };
        let side = |left: bool| -> Vec<u32> {
            (0..x0.len() as u32)
                .filter(|&i| {
                    let x = x0[i as usize].x;
                    if left { x < lo + 0.6 * a } else { x > hi - 0.6 * a }
                })
                .collect()
        };
        let held = Tools::new(
            vec![],
            vec![
                clamp("left", side(true), DVec3::ZERO, 0.0),
                clamp("right", side(false), DVec3::new(0.0, 0.0, 0.4 * a), 0.2),
            ],
            h,
            x0.len(),
        );
        let mut sim = plastic_beam_sim(topo, x0.clone(), x0.clone(), &lat, Some(held), yield_stress);
        assert!(sim.nodes() > 30 && sim.nodes() < 60, "{}", sim.nodes());
        tools_mut(&mut sim).set_time(1.0);
        sim.time = 1.0;
        (sim, lat)
    }

    #[test]
    fn relax_beam_finds_the_equilibrium_of_a_held_and_lifted_beam_strip() {
        let (mut sim, lat) = held_strip(None);
        let a = lat.lattice_constant;
        let tol = 1e-8 * lat.hinge_constant / a;
        let r = relax(&mut sim, tol, 200_000);
        let (f, mo) = (largest(&sim.f), largest(&sim.beam.as_ref().unwrap().m));
        let e = sim.energies.stretching + sim.energies.bending;
        let loads = tools(&sim).loads();
        let (fl, fr) = (loads[0].force, loads[1].force);
        eprintln!(
            "held strip: E {e:.4e} J, residual force {f:.2e} N, moment {mo:.2e} N m, clamp forces {fl} / {fr} N, {} force evaluations",
            r.iterations
        );
        assert!(r.converged, "{r:?}");
        assert!(f < tol && mo < tol * a, "force {f:e}, moment {mo:e}");
        // Deformed, and in equilibrium: the two clamps carry opposite loads.
        assert!(e > 0.0 && fr.z.abs() > 1e3 * tol, "E {e}, lift force {}", fr.z);
        assert!((fl + fr).length() < 1e-6 * fr.length(), "{fl} + {fr}");
        assert_eq!(tools(&sim).time, 1.0, "the protocol must not advance");
        // A local minimum: a small random kick of positions and rotations
        // only raises the energy.
        let e_all = sim.energies.potential();
        let mut kicked = sim.x.clone();
        for (i, p) in kicked.iter_mut().enumerate() {
            p.z += 1e-4 * a * keyed_uniform(9, 0, i as u64);
        }
        sim.x = kicked;
        sim.compute_forces();
        assert!(
            sim.energies.potential() > e_all,
            "{} vs {e_all}",
            sim.energies.potential()
        );
    }

    /// L-BFGS on positions and rotation vectors (plain and preconditioned)
    /// finds the held strip's equilibrium that FIRE finds, in fewer force
    /// evaluations, with forces and moments below the tolerance; a
    /// randomly turned and moved patch returns to rest.
    #[test]
    fn lbfgs_relaxes_a_beam_sheet_over_its_rotations_to_the_fire_equilibrium() {
        let (mut fire, lat) = held_strip(None);
        let a = lat.lattice_constant;
        let tol = 1e-8 * lat.hinge_constant / a;
        let rf = relax(&mut fire, tol, 200_000);
        assert!(rf.converged, "{rf:?}");
        let e_fire = fire.energies.potential();
        for method in ["lbfgs", "lbfgs-laplacian"] {
            let (mut sim, _) = held_strip(None);
            let r = relax_with(&mut sim, method, tol, 200_000, 0.25 * a);
            let b = sim.beam.as_ref().unwrap();
            let (f, mo) = (largest(&sim.f), largest(&b.m));
            let dx = sim
                .x
                .iter()
                .zip(&fire.x)
                .map(|(p, q)| (*p - *q).length())
                .fold(0.0, f64::max);
            // The body normals (a node's spin about its normal is a zero
            // mode of the isotropic_plate section: not compared).
            use crate::beam::math::qaxis_z;
            let dq =
                b.q.iter()
                    .zip(&fire.beam.as_ref().unwrap().q)
                    .map(|(p, q)| DVec3::from_array(qaxis_z(*p)).angle_between(DVec3::from_array(qaxis_z(*q))))
                    .fold(0.0, f64::max);
            let e = sim.energies.potential();
            eprintln!(
                "{method}: {} force evaluations (FIRE {}), E {e:.6e} (FIRE {e_fire:.6e}) J, |Δx| {dx:.1e} m, normals {dq:.1e} rad",
                r.iterations, rf.iterations
            );
            assert!(r.converged, "{method}: {r:?}");
            assert!(f < tol && mo < tol * a, "{method}: force {f:e}, moment {mo:e}");
            assert!((r.max_force - f.max(mo / a)).abs() <= 1e-12 * r.max_force, "{r:?}");
            assert!((e - e_fire).abs() < 1e-9 * e_fire, "{method}: {e} vs {e_fire}");
            assert!(dx < 1e-6 * a && dq < 1e-6, "{method}: {dx:e} {dq:e}");
            assert!(sim.v.iter().chain(&b.w).all(|v| *v == DVec3::ZERO));
        }
        // Turned by up to 0.5 rad per node and moved: back to rest.
        let (topo, lat, x0, x) = jittered_patch(4, DVec3::ONE);
        let mut sim = beam_sim(topo, x0.clone(), x, &lat, None);
        for (i, q) in sim.beam.as_mut().unwrap().q.iter_mut().enumerate() {
            let i = i as u64;
            let th = [keyed_uniform(5, 0, i), keyed_uniform(5, 1, i), keyed_uniform(5, 2, i)].map(|c| 0.5 * c);
            *q = crate::beam::math::qmul(crate::beam::math::qexp(th), *q);
        }
        sim.compute_forces();
        let e0 = sim.energies.potential();
        let tol = 1e-9 * lat.hinge_constant / lat.lattice_constant;
        let r = relax_with(&mut sim, "lbfgs-laplacian", tol, 200_000, 0.25 * lat.lattice_constant);
        let e = sim.energies.potential();
        eprintln!("patch: E {e0:.3e} -> {e:.3e} J in {} force evaluations", r.iterations);
        assert!(r.converged && e < 1e-12 * e0, "{r:?}, E {e:e} of {e0:e}");
    }

    #[test]
    fn a_plastic_increment_relaxed_by_two_fire_paths_commits_the_same_plastic_state() {
        // The held strip with σ_y/Y = 0.002 yields. PlasticUpdate::Increment
        // returns from the committed state, so two relaxations that take
        // different paths (first time steps 1 and 0.2 of the MD step) end in
        // the same plastic state; yielding along the path (Path) does not.
        use crate::minimize::{Fire, PlasticUpdate, fire_simulation};
        let run = |mode: PlasticUpdate, dt_factor: f64| {
            let (mut sim, lat) = held_strip(Some(0.002));
            let tol = 1e-8 * lat.hinge_constant / lat.lattice_constant;
            let p = Fire {
                dt: dt_factor * sim.dt,
                dt_max: 1.8 * sim.dt,
                f_tol: tol,
                max_iter: 200_000,
            };
            let r = fire_simulation(&mut sim, p, tol * lat.lattice_constant, mode);
            assert!(r.converged, "{mode:?} {dt_factor}: {r:?}");
            let b = sim.beam.as_ref().unwrap();
            // The relaxed state's forces (frozen plastic state) are balanced.
            assert!(largest(&sim.f) < tol && largest(&b.m) < tol * lat.lattice_constant);
            (
                b.plastic_work,
                sim.energies.stretching + sim.energies.bending,
                sim.dissipated,
            )
        };
        let (w1, e1, d1) = run(PlasticUpdate::Increment, 1.0);
        let (w2, e2, _) = run(PlasticUpdate::Increment, 0.2);
        let (p1, _, _) = run(PlasticUpdate::Path, 1.0);
        let (p2, _, _) = run(PlasticUpdate::Path, 0.2);
        eprintln!(
            "plastic work: increment {w1:.6e} / {w2:.6e} J, path {p1:.6e} / {p2:.6e} J; stored {e1:.6e} / {e2:.6e} J"
        );
        assert!(w1 > 1e-3 * e1, "the strip must yield: W_pl {w1:e}, E {e1:e}");
        assert!(
            (w1 - w2).abs() < 1e-6 * w1 && (e1 - e2).abs() < 1e-6 * e1,
            "{w1} {w2} {e1} {e2}"
        );
        // The plastic work is booked as dissipated (with the kinetic energy
        // FIRE removed).
        assert!(d1 >= w1, "dissipated {d1} vs W_pl {w1}");
        assert!((p1 - p2).abs() > 1e-3 * p1, "path mode: {p1} vs {p2}");
        assert!(p1 > w1 && p2 > w1, "overshoot yields more: {p1} {p2} vs {w1}");
    }
}
