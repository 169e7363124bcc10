//! Thin-walled boxes and cans compressed between two frictionless rigid
//! plates (thesis appendix A, fig. 6.2).
//!
//! The shell is closed (top and base joined to the walls along all edges)
//! and its generated mesh is its rest shape (rest lengths and rest dihedral
//! angles, so the undeformed shell is force-free). The base rests on a
//! fixed plate; the top plate moves down at a constant speed (dynamic
//! loading) or in equal steps, each relaxed to equilibrium by L-BFGS
//! (quasi-static loading, free of the rate overshoot). Reported: the
//! force on the plates F/(Y h²) against the relative compression ε = δ/H.
//! Theory: a perfect cylinder keeps a uniform axial strain, with stiffness
//! 2πR h Y/H (membrane theory), until the classical critical load
//! F_c = 2π Y h²/√(3(1 − ν²)) = 3.85 Y h² (ν = 1/3), then collapses into
//! diamond buckles; the elastic box of the thesis peaks near 1.7 Y h² at a
//! compression more than ten times larger.
//!
//! A can's ends can instead be held (`ends`): the same wall without its
//! caps with its end rings clamped or hinged, or the closed can with its
//! lids glued to the plates (every lid node held). The lids on
//! frictionless plates bend and lower the peak by about 20 %; held ends
//! carry the classical load (README, Box and can).
//!
//! The shell is a Seung sheet (springs and rest hinges) or, with
//! `model = "beam"`, a beam sheet of the thesis' elements whose rest shape
//! is the generated mesh (`section`: the isotropic plate or the thesis'
//! eq. 3.3 section); its orientations (and angular velocities) are kept in
//! the state files too.

use super::{Lattice, ScenarioError, csv, fit_line, input, positive};
use crate::mesh::shells::{CanPart, can_wall, closed_box, closed_can};
use crate::tools::{Clamp, ForceDrive, Shape, Tool, Tools};
use crate::topology::Topology;
use glam::DVec3;
use std::borrow::Cow;
use std::fmt::Write as _;

#[derive(Clone, Debug, serde::Serialize)]
pub struct ShellOptions {
    /// can | box
    pub kind: String,
    /// Can: R/h; box: side L/h.
    pub size: f64,
    /// Height over R (can) or over L (box).
    pub aspect: f64,
    /// Lattice constant a/h (≥ 1 with contacts: the 90° edges).
    pub a_over_h: f64,
    /// Plate speed in units of the sound speed √(Y/ρ).
    pub speed: f64,
    /// Final relative compression ε.
    pub strain: f64,
    /// Self-contact (triangle contacts) on or off.
    pub contacts: bool,
    /// Rows of the force curve.
    pub samples: usize,
    /// Random perturbation of the node positions, in units of a.
    pub imperfection: f64,
    /// kind = "mesh": the shell's mesh file (OBJ, STL, VTK, VTU), in metres;
    /// its shape is the rest shape and it is compressed along z.
    pub mesh: Option<std::path::PathBuf>,
    /// kind = "mesh": the thickness h (m).
    pub thickness: Option<f64>,
    /// Force control: the top plate is a free rigid body (the shell's mass)
    /// pushed by a load that grows linearly to this value (in Y h²) over
    /// the time the displacement protocol would take (strain H / speed);
    /// the run ends then or when the compression passes `strain`. None:
    /// prescribed plate speed.
    pub load: Option<f64>,
    /// "dynamic" (the top plate moves at `speed`, the shell follows with
    /// damping) or "quasistatic" (the top plate advances in `samples`
    /// equal steps, each followed by a relaxation (`minimizer`) to a largest
    /// force below `tolerance`: equilibrium forces, no rate effects).
    pub loading: String,
    /// Quasi-static loading: force tolerance in units of K/a (K the hinge
    /// constant, a the lattice constant).
    pub tolerance: f64,
    /// Quasi-static loading: largest number of force evaluations per step.
    pub max_evals: usize,
    /// Quasi-static loading: the minimiser, one of
    /// [`super::MINIMIZERS`] (see [`super::relax_with`]).
    pub minimizer: String,
    /// Quasi-static loading: a line per relaxed step on stderr when no
    /// progress bar is shown (a log file, a pipe), so that a long run can
    /// be followed (the command line sets it; off in the library).
    #[serde(skip)]
    pub progress: bool,
    /// A file that holds the state after each relaxed step (quasi-static:
    /// positions, the samples so far, the snapshots' positions) or every
    /// twentieth of the samples (dynamic: also the velocities, the clock,
    /// the tools' drives and the contact lists' state), written
    /// atomically. If it exists when the run starts, the run continues
    /// from it (its options must be these) and gives the uninterrupted
    /// run's bits; `crumple scenario can|box|plates -o DIR` keeps it in DIR
    /// while it runs, `--resume` continues. None: nothing kept.
    #[serde(skip)]
    pub state_file: Option<std::path::PathBuf>,
    /// Cans: how the wall's ends are loaded. "lids" (the closed can between
    /// frictionless plates), "clamped" (an open cylinder whose two end
    /// rings at each end are held: radial and circumferential displacement
    /// and the slope fixed, the top rings moved down rigidly), "hinged"
    /// (one ring held at each end: the slope free) or "glued" (the closed
    /// can with every node of its lids held, as if glued to the plates: no
    /// lift-off, the lids rigid). Boxes and meshes: lids.
    pub ends: String,
    /// Imported meshes: "lattice" (the lattice's constants on every edge
    /// and hinge) or "continuum" (membrane and plate bending per triangle,
    /// [`crate::forces::continuum_terms`]).
    pub elasticity: String,
    /// Generated shells: "seung" (springs and hinges) or "beam" (the
    /// thesis' beam elements, the model of its appendix A: isotropic_plate
    /// section, ν = 1/3, elastic; [`crate::forces::beam::BeamTerm`] with
    /// the generated mesh as rest shape).
    pub model: String,
    /// Beam sheets: the beams' cross-section, "isotropic_plate" (the
    /// Kirchhoff plate of Y, h, ν = 1/3: κ = Y h³/(12(1 − ν²)), bending
    /// Poisson ratio 1/3, Y_2D = Y h), "thesis" (eq. 3.3 literally: κ 1.69×
    /// and Y_2D 1.35× those) or "plate_calibrated"
    /// ([`crate::forces::beam::section_by_name`]).
    pub section: String,
}

impl ShellOptions {
    pub fn can() -> Self {
        ShellOptions {
            kind: "can".into(),
            size: 40.0,
            aspect: 2.0,
            a_over_h: 1.0,
            speed: 2e-3,
            strain: 0.05,
            contacts: true,
            samples: 400,
            imperfection: 1e-3,
            mesh: None,
            thickness: None,
            load: None,
            loading: "dynamic".into(),
            tolerance: 1e-4,
            max_evals: 200_000,
            minimizer: "lbfgs".into(),
            progress: false,
            state_file: None,
            ends: "lids".into(),
            elasticity: "lattice".into(),
            model: "seung".into(),
            section: "isotropic_plate".into(),
        }
    }
    pub fn cube() -> Self {
        ShellOptions {
            kind: "box".into(),
            size: 50.0,
            aspect: 1.0,
            strain: 0.2,
            ..Self::can()
        }
    }
}

/// One sample of the force curve.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct ShellSample {
    pub strain: f64,
    /// Compressive force / (Y h²): the mean of the two plates' forces,
    /// which cancels the viscous drag of the damping on the moving shell
    /// (it adds to the top plate's force and subtracts from the base's).
    pub force: f64,
    /// Force on the moving top plate / (Y h²).
    pub top: f64,
    /// Force on the fixed base plate / (Y h²).
    pub base: f64,
    pub stretching: f64,
    pub bending: f64,
    pub contact: f64,
    pub kinetic: f64,
    pub work: f64,
    pub dissipated: f64,
    pub contacts: u64,
    /// Axial strain of the walls' middle half: 1 − (z̄₊ − z̄₋)/(H/2), with
    /// z̄± the mean height of the wall nodes born at z = ±H/4.
    pub wall_strain: f64,
    /// Force control: the applied load / (Y h²) (NaN under displacement control).
    pub applied: f64,
    /// Quasi-static loading: force evaluations of this step's relaxation,
    /// its largest force residual (in units of K/a) and whether it reached
    /// the tolerance (dynamic loading: 0, NaN, true).
    pub evals: usize,
    pub residual: f64,
    pub converged: bool,
}

/// The CSV columns of a sample (`sample_row`).
const SAMPLE_COLUMNS: [&str; 16] = [
    "strain",
    "force_over_yh2",
    "force_top_over_yh2",
    "force_base_over_yh2",
    "stretching_J",
    "bending_J",
    "contact_J",
    "kinetic_J",
    "work_J",
    "dissipated_J",
    "contacts",
    "wall_strain",
    "applied_load_over_yh2",
    "evals",
    "residual_k_over_a",
    "converged",
];

/// A sample as its CSV row (and as it is kept in a quasi-static state file).
fn sample_row(s: &ShellSample) -> [f64; 16] {
    [
        s.strain,
        s.force,
        s.top,
        s.base,
        s.stretching,
        s.bending,
        s.contact,
        s.kinetic,
        s.work,
        s.dissipated,
        s.contacts as f64,
        s.wall_strain,
        s.applied,
        s.evals as f64,
        s.residual,
        f64::from(u8::from(s.converged)),
    ]
}

fn sample_from_row(r: &[f64]) -> ShellSample {
    ShellSample {
        strain: r[0],
        force: r[1],
        top: r[2],
        base: r[3],
        stretching: r[4],
        bending: r[5],
        contact: r[6],
        kinetic: r[7],
        work: r[8],
        dissipated: r[9],
        contacts: r[10] as u64,
        wall_strain: r[11],
        applied: r[12],
        evals: r[13] as usize,
        residual: r[14],
        converged: r[15] != 0.0,
    }
}

/// What a quasi-static run keeps after each relaxed step (`state_file`):
/// borrowed from the run to be written, owned when read back.
struct QuasiStaticState<'a> {
    step: u64,
    evals_total: u64,
    /// The simulation's work and dissipation books.
    work: f64,
    dissipated: f64,
    /// The plates' (or clamps') work books ([`crate::tools::Tools::books`]).
    tool_books: [f64; 3],
    x: Cow<'a, [DVec3]>,
    /// Beam sheets: the node orientations (after `x` in the file).
    rotations: Option<Cow<'a, [crate::beam::math::Quat]>>,
    samples: Cow<'a, [ShellSample]>,
    /// The snapshots so far: strain and positions.
    snapshots: Cow<'a, [(f64, Vec<DVec3>)]>,
    /// Dynamic loading: what the integrator carries besides.
    dynamic: Option<DynamicTail<'a>>,
}

/// The rest of a dynamic run's state: velocities, the clock, the tools'
/// drives ([`crate::confinement::Confinement::save_state`]) and the
/// contact lists' build positions, rebuild count and extra state.
struct DynamicTail<'a> {
    v: Cow<'a, [DVec3]>,
    /// Beam sheets: the angular velocities (after `v` in the file).
    spin: Option<Cow<'a, [DVec3]>>,
    time: f64,
    tools: Vec<f64>,
    contact_x_build: Vec<DVec3>,
    contact_rebuilds: u64,
    contact_extra: Vec<f64>,
}

const STATE_MAGIC: &[u8; 8] = b"CRQSTAT1";

/// Options added after state files were first written, with the value
/// every earlier run had: a state file without the key was written with it.
const ADDED_OPTIONS: [(&str, &str); 3] = [
    ("minimizer", "lbfgs"),
    ("model", "seung"),
    ("section", "isotropic_plate"),
];

/// Whether a state file's options are this run's ([`super::same_options`]).
fn same_options(saved: &str, options: &str) -> bool {
    super::same_options(saved, options, &ADDED_OPTIONS, &[])
}

impl QuasiStaticState<'_> {
    /// Little-endian: magic, the options (JSON) with their length, the
    /// counts, then every number as f64 bits (exact).
    fn to_bytes(&self, options: &str) -> Vec<u8> {
        let mut b = STATE_MAGIC.to_vec();
        let u = |v: u64, b: &mut Vec<u8>| b.extend_from_slice(&v.to_le_bytes());
        u(options.len() as u64, &mut b);
        b.extend_from_slice(options.as_bytes());
        for v in [
            self.step,
            self.evals_total,
            self.x.len() as u64,
            self.samples.len() as u64,
            self.snapshots.len() as u64,
        ] {
            u(v, &mut b);
        }
        let mut f = |v: f64| b.extend_from_slice(&v.to_le_bytes());
        f(self.work);
        f(self.dissipated);
        self.tool_books.iter().for_each(|&v| f(v));
        self.x.iter().flat_map(|p| p.to_array()).for_each(&mut f);
        self.rotations
            .iter()
            .flat_map(|q| q.iter())
            .flatten()
            .for_each(|&v| f(v));
        self.samples.iter().flat_map(sample_row).for_each(&mut f);
        for (strain, x) in self.snapshots.iter() {
            f(*strain);
            x.iter().flat_map(|p| p.to_array()).for_each(&mut f);
        }
        // A dynamic run's tail (a quasi-static state ends here).
        if let Some(d) = &self.dynamic {
            for v in [
                d.tools.len() as u64,
                d.contact_x_build.len() as u64,
                d.contact_extra.len() as u64,
                d.contact_rebuilds,
            ] {
                u(v, &mut b);
            }
            let mut f = |v: f64| b.extend_from_slice(&v.to_le_bytes());
            f(d.time);
            d.v.iter().flat_map(|p| p.to_array()).for_each(&mut f);
            d.spin
                .iter()
                .flat_map(|w| w.iter())
                .flat_map(|p| p.to_array())
                .for_each(&mut f);
            d.tools.iter().for_each(|&v| f(v));
            d.contact_x_build.iter().flat_map(|p| p.to_array()).for_each(&mut f);
            d.contact_extra.iter().for_each(|&v| f(v));
        }
        b
    }

    /// The state, or why it cannot continue this run (`options`, `nodes`;
    /// `beam`: a beam sheet's, with orientations and angular velocities).
    fn from_bytes(b: &[u8], options: &str, nodes: usize, beam: bool) -> Result<Self, String> {
        let bad = || "not a quasi-static state file of crumple (or truncated)".to_string();
        let at = std::cell::Cell::new(0usize);
        let take = |n: usize| -> Result<&[u8], String> {
            let s = b.get(at.get()..at.get() + n).ok_or_else(bad)?;
            at.set(at.get() + n);
            Ok(s)
        };
        if take(8)? != STATE_MAGIC {
            return Err(bad());
        }
        let u = |s: &[u8]| u64::from_le_bytes(s.try_into().unwrap());
        let len = u(take(8)?) as usize;
        let saved = std::str::from_utf8(take(len)?).map_err(|_| bad())?.to_string();
        if !same_options(&saved, options) {
            return Err(format!(
                "it was written by a run with other options ({saved}); this run's are {options}"
            ));
        }
        let mut counts = [0u64; 5];
        for c in counts.iter_mut() {
            *c = u(take(8)?);
        }
        let [step, evals_total, n, ns, nsnap] = counts;
        if n as usize != nodes {
            return Err(format!("it holds {n} nodes, this shell has {nodes}"));
        }
        let mut f = || -> Result<f64, String> { Ok(f64::from_le_bytes(take(8)?.try_into().unwrap())) };
        let points = |f: &mut dyn FnMut() -> Result<f64, String>| -> Result<Vec<DVec3>, String> {
            (0..n).map(|_| Ok(DVec3::new(f()?, f()?, f()?))).collect()
        };
        let (work, dissipated) = (f()?, f()?);
        let tool_books = [f()?, f()?, f()?];
        let x = points(&mut f)?;
        let rotations = if beam {
            let q = (0..n)
                .map(|_| Ok([f()?, f()?, f()?, f()?]))
                .collect::<Result<Vec<crate::beam::math::Quat>, String>>()?;
            Some(Cow::Owned(q))
        } else {
            None
        };
        let mut samples = Vec::with_capacity(ns as usize);
        for _ in 0..ns {
            let r = (0..16).map(|_| f()).collect::<Result<Vec<f64>, String>>()?;
            samples.push(sample_from_row(&r));
        }
        let mut snapshots = Vec::with_capacity(nsnap as usize);
        for _ in 0..nsnap {
            let strain = f()?;
            snapshots.push((strain, points(&mut f)?));
        }
        let dynamic = if at.get() < b.len() {
            let mut counts = [0u64; 4];
            for c in counts.iter_mut() {
                *c = u(take(8)?);
            }
            let [nt, nb, ne, contact_rebuilds] = counts;
            let mut f = || -> Result<f64, String> { Ok(f64::from_le_bytes(take(8)?.try_into().unwrap())) };
            let time = f()?;
            let v = points(&mut f)?;
            let spin = if beam { Some(Cow::Owned(points(&mut f)?)) } else { None };
            let tools = (0..nt).map(|_| f()).collect::<Result<Vec<f64>, String>>()?;
            let contact_x_build = (0..nb)
                .map(|_| Ok(DVec3::new(f()?, f()?, f()?)))
                .collect::<Result<Vec<DVec3>, String>>()?;
            let contact_extra = (0..ne).map(|_| f()).collect::<Result<Vec<f64>, String>>()?;
            Some(DynamicTail {
                v: Cow::Owned(v),
                spin,
                time,
                tools,
                contact_x_build,
                contact_rebuilds,
                contact_extra,
            })
        } else {
            None
        };
        if at.get() != b.len() {
            return Err(bad());
        }
        Ok(QuasiStaticState {
            step,
            evals_total,
            work,
            dissipated,
            tool_books,
            x: Cow::Owned(x),
            rotations,
            samples: Cow::Owned(samples),
            snapshots: Cow::Owned(snapshots),
            dynamic,
        })
    }
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct ShellResult {
    pub kind: String,
    pub nodes: usize,
    pub size: f64,
    /// Largest compressive force / (Y h²), and the compression where it was.
    pub peak_force: f64,
    pub peak_strain: f64,
    /// Theory peak / (Y h²): 3.85 (can, classical), 1.7 (box, thesis fig. 6.2).
    pub reference_peak: f64,
    /// Initial slope dF/dε_wall (N), against the walls' own strain, and the
    /// membrane value 2πRhY (can) or 4LhY (box).
    pub stiffness: f64,
    pub membrane_stiffness: f64,
    /// |work − (ΔE + dissipated)| / work at the end (dynamic loading;
    /// NaN quasi-statically, where the energy released in a jump between
    /// equilibria is not followed).
    pub balance_error: f64,
    /// Time steps (dynamic) or force evaluations (quasi-static).
    pub steps: u64,
    /// Quasi-static steps whose relaxation did not reach the tolerance.
    pub unconverged: usize,
    /// Cans: the wall's buckling pattern at each snapshot (¼, ½, ¾ and all
    /// of the compression): (strain, PNG map, pattern).
    #[serde(skip)]
    pub wall_maps: Vec<(f64, Vec<u8>, WallPattern)>,
    pub samples: Vec<ShellSample>,
}

pub fn check(o: &ShellOptions) -> Result<(), ScenarioError> {
    if !["can", "box", "mesh"].contains(&o.kind.as_str()) {
        return input(format!("shell kind {}: allowed are can, box, mesh", o.kind));
    }
    if !["lattice", "continuum"].contains(&o.elasticity.as_str()) {
        return input(format!(
            "--elasticity {}: allowed are lattice and continuum",
            o.elasticity
        ));
    }
    if o.elasticity == "continuum" && o.kind != "mesh" {
        return input(format!(
            "--elasticity continuum: only for an imported mesh (scenario plates); the generated {} is built of near-equilateral triangles and uses the lattice's constants",
            o.kind
        ));
    }
    match o.model.as_str() {
        "seung" => {
            if o.section != "isotropic_plate" {
                return input(format!(
                    "--section {}: for --model beam (a Seung sheet has springs and hinges)",
                    o.section
                ));
            }
        }
        "beam" => {
            if crate::forces::beam::section_by_name(&o.section, 1.0, 0.1).is_none() {
                return input(format!(
                    "--section {}: allowed are isotropic_plate, thesis, plate_calibrated",
                    o.section
                ));
            }
            if o.kind == "mesh" {
                return input(
                    "--model beam: for the generated can and box (an imported mesh's sheet is a Seung sheet)",
                );
            }
        }
        m => return input(format!("--model {m}: allowed are seung, beam")),
    }
    if o.kind == "mesh" {
        if o.mesh.is_none() {
            return input("--mesh: a mesh file is required");
        }
        positive("thickness", o.thickness.unwrap_or(f64::NAN))?;
    }
    if !(o.size.is_finite() && o.size >= 4.0) {
        return input(format!("--size {}: R/h or L/h must be at least 4", o.size));
    }
    positive("aspect", o.aspect)?;
    positive("a-over-h", o.a_over_h)?;
    if o.contacts && o.a_over_h < 1.0 {
        return input(format!(
            "--a-over-h {}: with contacts the lattice constant must be at least h (the shell's 90° edges would otherwise touch themselves at rest)",
            o.a_over_h
        ));
    }
    if !(o.speed > 0.0 && o.speed <= 0.05) {
        return input(format!(
            "--speed {}: the plate speed must be in (0, 0.05] sound speeds",
            o.speed
        ));
    }
    if !(o.strain > 0.0 && o.strain < 0.9) {
        return input(format!("--strain {}: must be in (0, 0.9)", o.strain));
    }
    if o.samples < 2 {
        return input("--samples: at least 2");
    }
    if !(o.imperfection.is_finite() && o.imperfection >= 0.0) {
        return input(format!("--imperfection {}: must be ≥ 0", o.imperfection));
    }
    if let Some(l) = o.load
        && !(l.is_finite() && l > 0.0)
    {
        return input(format!("--load {l}: the final load must be a positive number of Y h²"));
    }
    match o.loading.as_str() {
        "dynamic" => {}
        "quasistatic" => {
            if o.load.is_some() {
                return input(
                    "--load with --loading quasistatic: force control is dynamic only (quasi-static loading prescribes the plate position)",
                );
            }
            positive("tolerance", o.tolerance)?;
            if o.max_evals == 0 {
                return input("--max-evals 0: must be at least 1");
            }
            super::check_minimizer(&o.minimizer)?;
        }
        l => return input(format!("--loading {l}: allowed are dynamic, quasistatic")),
    }
    match o.ends.as_str() {
        "lids" => {}
        "clamped" | "hinged" | "glued" => {
            if o.kind != "can" {
                return input(format!(
                    "--ends {}: held ends are for cans only (a {} is closed by its lids)",
                    o.ends, o.kind
                ));
            }
            if o.load.is_some() {
                return input(format!(
                    "--load with --ends {}: force control drives a plate; held ends are displacement controlled",
                    o.ends
                ));
            }
        }
        e => return input(format!("--ends {e}: allowed are lids, clamped, hinged, glued")),
    }
    Ok(())
}

/// Build and compress the shell.
pub fn run(
    o: &ShellOptions,
    mut snapshot: impl FnMut(f64, &[DVec3], &[[u32; 3]]),
) -> Result<ShellResult, ScenarioError> {
    check(o)?;
    let h = o.thickness.unwrap_or(1e-3);
    let mut a = o.a_over_h * h;
    // A can's wall: its nodes and triangles (for the buckling pattern).
    let mut wall: Option<(Vec<u32>, Vec<u32>)> = None;
    // Held ends: the top and the base nodes held by clamps (the end rings
    // of an open wall, or every node of the glued lids).
    let mut held: Option<(Vec<u32>, Vec<u32>)> = None;
    let (mesh, height, membrane) = if let Some(path) = &o.mesh {
        let imp = crate::mesh::import::read_path(path, &Default::default())
            .map_err(|e| ScenarioError::Input(format!("--mesh {}: {e}", path.display())))?;
        let q = imp.mesh.quality();
        a = q.mean_edge;
        if o.contacts && q.min_edge < h {
            return input(format!(
                "--mesh {}: shortest edge {:.3e} m is below the thickness {h:.3e} m; with contacts every edge must be at least h (or use --no-contacts)",
                path.display(),
                q.min_edge
            ));
        }
        let (lo, hi) = imp
            .mesh
            .positions
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, u), p| {
                (l.min(p[2]), u.max(p[2]))
            });
        // Centre the mesh on z = 0 so the plates sit at ±H/2.
        let mut m = imp.mesh;
        let mid = 0.5 * (lo + hi);
        m.positions.iter_mut().for_each(|p| p[2] -= mid);
        (m, hi - lo, f64::NAN)
    } else if o.kind == "can" && (o.ends == "clamped" || o.ends == "hinged") {
        let r = o.size * h;
        let c = can_wall(r, o.aspect * r, a).map_err(|e| ScenarioError::Input(e.to_string()))?;
        let rows = if o.ends == "clamped" { 2 } else { 1 };
        let n = c.rings.len();
        held = Some((c.rings[n - rows..].concat(), c.rings[..rows].concat()));
        wall = Some((
            (0..c.mesh.positions.len() as u32).collect(),
            (0..c.mesh.triangles.len() as u32).collect(),
        ));
        (c.mesh, o.aspect * r, 2.0 * std::f64::consts::PI * r * h)
    } else if o.kind == "can" {
        let r = o.size * h;
        let s = closed_can(r, o.aspect * r, a).map_err(|e| ScenarioError::Input(e.to_string()))?;
        wall = Some((
            s.nodes_on(CanPart::Wall).to_vec(),
            s.triangles_on(CanPart::Wall).to_vec(),
        ));
        if o.ends == "glued" {
            held = Some((s.nodes_on(CanPart::Top).to_vec(), s.nodes_on(CanPart::Bottom).to_vec()));
        }
        (s.mesh, o.aspect * r, 2.0 * std::f64::consts::PI * r * h)
    } else {
        let l = o.size * h;
        let s = closed_box([l, l, o.aspect * l], a).map_err(|e| ScenarioError::Input(e.to_string()))?;
        (s.mesh, o.aspect * l, 4.0 * l * h)
    };
    let y = 1e9;
    let lat = Lattice::new(y, h, 1000.0, a);
    let x0: Vec<DVec3> = mesh.positions.iter().map(|p| DVec3::from_array(*p)).collect();
    let topo = Topology::build(x0.len(), &mesh.triangles).map_err(|e| ScenarioError::Input(e.to_string()))?;
    let mut x = x0.clone();
    for (i, p) in x.iter_mut().enumerate() {
        let i = i as u64;
        use crate::lattice::keyed_uniform as u;
        *p += DVec3::new(u(11, 0, i), u(11, 1, i), u(11, 2, i)) * (o.imperfection * a);
    }
    let v = o.speed * lat.sound_speed();
    let travel = o.strain * height;
    let k_plate = lat.spring_constant;
    let plate = |name: &str, z: f64, normal: DVec3, vel: DVec3| Tool {
        name: name.into(),
        shape: Shape::Plane { normal },
        origin: DVec3::new(0.0, 0.0, z),
        velocity: vel,
        stop_time: travel / v,
        stiffness: k_plate,
        drive: None,
    };
    let yh2 = y * h * h;
    let z_top = 0.5 * (height + h);
    let top = match o.load {
        // Force control: a free plate of the shell's mass under a ramped load.
        Some(load) => Tool {
            velocity: DVec3::ZERO,
            stop_time: f64::INFINITY,
            drive: Some(ForceDrive {
                mass: lat.node_mass * x0.len() as f64,
                force: DVec3::new(0.0, 0.0, -load * yh2),
                position: DVec3::new(0.0, 0.0, z_top),
                velocity: DVec3::ZERO,
                ramp: travel / v,
            }),
            ..plate("top", z_top, DVec3::NEG_Z, DVec3::ZERO)
        },
        None => plate("top", z_top, DVec3::NEG_Z, DVec3::new(0.0, 0.0, -v)),
    };
    // Held ends: clamps as stiff as ten bonds, the top one moving down as
    // the top plate would; loads are listed top first, as for the plates.
    let k_clamp = 10.0 * lat.spring_constant;
    let tools = match &held {
        None => Tools::new(
            vec![top, plate("base", -0.5 * (height + h), DVec3::Z, DVec3::ZERO)],
            vec![],
            h,
            x0.len(),
        ),
        Some((top_nodes, base_nodes)) => {
            let clamp = |name: &str, nodes: &[u32], velocity: DVec3| Clamp {
                name: name.into(),
                nodes: nodes.to_vec(),
                anchors: nodes.iter().map(|&i| x0[i as usize]).collect(),
                center: DVec3::ZERO,
                axis: DVec3::Z,
                omega: 0.0,
                velocity,
                stop_time: travel / v,
                stiffness: k_clamp,
            };
            Tools::new(
                vec![],
                vec![
                    clamp("top", top_nodes, DVec3::new(0.0, 0.0, -v)),
                    clamp("base", base_nodes, DVec3::ZERO),
                ],
                h,
                x0.len(),
            )
        }
    };
    // The two ends' heights (m): the plates' or the held rings' mean target.
    let ends_z = |t: &Tools| -> (f64, f64) {
        if t.clamps.is_empty() {
            (t.tools[0].position(t.time).z, t.tools[1].position(t.time).z)
        } else {
            let mean =
                |c: &Clamp| (0..c.nodes.len()).map(|k| c.target(k, t.time).z).sum::<f64>() / c.nodes.len() as f64;
            (mean(&t.clamps[0]), mean(&t.clamps[1]))
        }
    };
    let contact = o.contacts.then(|| super::triangle_contacts(&topo, &x0, y, h, a));
    let k_contact = if o.contacts {
        super::triangle_contact_stiffness(y, h, a)
    } else {
        0.0
    };
    let k_hold = if held.is_some() { k_clamp } else { k_plate };
    // The continuum terms carry their own bound (from the mesh's largest
    // degree and shortest edge); an imported mesh with the lattice's
    // terms: `crumple run`'s bound on a mesh sheet, likewise.
    let continuum = (o.elasticity == "continuum").then(|| super::ContinuumSheet::new(&topo, &x0, &lat));
    // The beam sheet: its own stability bound plus the plates (or clamps)
    // and the contacts, at half of it as for the Seung shells.
    let beam = (o.model == "beam").then(|| {
        use crate::forces::beam::{BeamTerm, params, section_by_name};
        let sec = section_by_name(&o.section, a, h).expect("checked section");
        BeamTerm::new(
            &x0,
            &topo.triangles,
            &topo.edges,
            params(a, h, y, 1.0 / 3.0, sec, None, lat.node_mass),
        )
    });
    let dt = if let Some(b) = &beam {
        let wb = 2.0 / b.stable_time_step();
        0.5 * 2.0 / (wb * wb + (k_hold + k_contact) / lat.node_mass).sqrt()
    } else if let Some(c) = &continuum {
        c.stable_time_step(&lat, k_hold + k_contact)
    } else if o.kind == "mesh" {
        let (deg, shortest) = super::degree_and_shortest_edge(&topo, &x0);
        let (k, kh) = (lat.spring_constant, lat.hinge_constant);
        let w2 = (6.0 * k * deg + crate::setup::hinge_stiffness_bound(kh, deg, shortest) + k_hold + k_contact)
            / lat.node_mass;
        0.5 * 2.0 / w2.sqrt()
    } else {
        0.5 * lat.stable_time_step(k_hold + k_contact)
    };
    // Damping at the lowest axial frequency π c/H: the force curve is read
    // close to equilibrium without overdamping the collapse.
    let gamma = std::f64::consts::PI * lat.sound_speed() / height;
    let triangles = topo.triangles.clone();
    // Wall nodes born at z = ±H/4 (within a/2), away from the caps' edges.
    let band = |sign: f64| -> Vec<usize> {
        (0..x0.len())
            .filter(|&i| {
                let p = x0[i];
                let on_wall = p.z.abs() < 0.5 * height - 0.5 * a;
                on_wall && (p.z - sign * 0.25 * height).abs() <= 0.5 * a
            })
            .collect()
    };
    let (upper, lower) = (band(1.0), band(-1.0));
    let mean_z = |x: &[DVec3], s: &[usize]| s.iter().map(|&i| x[i].z).sum::<f64>() / s.len() as f64;
    let gauge0 = mean_z(&x0, &upper) - mean_z(&x0, &lower);
    let elastic = if beam.is_some() {
        Some(Vec::new())
    } else {
        continuum.map(|c| c.terms)
    };
    let mut sim = super::simulation(topo, x0, x, &lat, tools, contact, dt, gamma, elastic);
    if let Some(b) = beam {
        sim.set_beam(b);
    }
    let f_unit = lat.hinge_constant / a;
    let quasi_static = o.loading == "quasistatic";
    let total_steps = if quasi_static {
        o.samples as u64
    } else {
        (travel / v / dt).ceil() as u64
    };
    let every = if quasi_static {
        1
    } else {
        (total_steps / o.samples as u64).max(1)
    };
    let snap_at = [0.25, 0.5, 0.75, 1.0];
    let mut next_snap = 0;
    let e0 = sim.energies.potential();
    let mut samples = Vec::new();
    let mut steps = 0;
    let mut evals_total = 0u64;
    let mut wall_maps = Vec::new();
    // A snapshot: the caller's, and a can's wall map.
    let rest = sim.x0.clone();
    let mut record = |strain: f64, xs: &[DVec3]| {
        snapshot(strain, xs, &triangles);
        if let Some((nodes, tris)) = &wall {
            let w = WallPattern::measure(&rest, xs, nodes, o.size * h, height, h);
            wall_maps.push((strain, wall_map(&rest, &triangles, tris, &w, strain), w));
        }
    };
    // Quasi-static: continue from a state file, keep one.
    let options = serde_json::to_string(o).expect("options serialise");
    let mut snap_x: Vec<(f64, Vec<DVec3>)> = Vec::new();
    let mut first = 1;
    if let Some(path) = o.state_file.as_ref().filter(|p| p.exists()) {
        let bytes = std::fs::read(path)
            .map_err(|e| ScenarioError::Input(format!("cannot read the state {}: {e}", path.display())))?;
        let st = QuasiStaticState::from_bytes(&bytes, &options, sim.nodes(), sim.beam.is_some())
            .map_err(|e| ScenarioError::Input(format!("the state {} cannot continue this run: {e}", path.display())))?;
        sim.x.copy_from_slice(&st.x);
        if let (Some(b), Some(q)) = (sim.beam.as_mut(), &st.rotations) {
            b.q.copy_from_slice(q);
        }
        match (&st.dynamic, quasi_static) {
            (None, true) => super::set_protocol_time(&mut sim, travel / v * st.step as f64 / total_steps as f64),
            (Some(d), false) => {
                // As `crumple resume` restores a run: the integrator's
                // state, the tools' drives, the contact lists; then the
                // forces of the restored positions.
                let bad = |e: String| {
                    ScenarioError::Input(format!("the state {} cannot continue this run: {e}", path.display()))
                };
                // Its clock is its steps of this run's time step (a state
                // of an older crumple, whose shells stepped 7× shorter
                // until session 23, is not).
                let expected = st.step as f64 * dt;
                if (d.time - expected).abs() > 1e-6 * expected.max(dt) {
                    return Err(bad(format!(
                        "it was written with another time step ({} steps in {:e} s, this run's step {dt:e} s): --overwrite starts afresh",
                        st.step, d.time
                    )));
                }
                sim.v.copy_from_slice(&d.v);
                if let (Some(b), Some(w)) = (sim.beam.as_mut(), &d.spin) {
                    b.w.copy_from_slice(w);
                }
                (sim.step, sim.time) = (st.step, d.time);
                if let Some(c) = sim.confinement.as_mut() {
                    c.restore_state(&d.tools).map_err(bad)?;
                }
                if let Some(c) = sim.contact.as_mut() {
                    c.restore_state(&d.contact_x_build, d.contact_rebuilds);
                    c.restore_extra(&d.contact_extra).map_err(bad)?;
                }
                sim.compute_forces();
            }
            _ => {
                return Err(ScenarioError::Input(format!(
                    "the state {} is not of a {} run",
                    path.display(),
                    o.loading
                )));
            }
        }
        (sim.work, sim.dissipated) = (st.work, st.dissipated);
        super::tools_mut(&mut sim).set_books(st.tool_books);
        (samples, evals_total, first, steps) = (st.samples.into_owned(), st.evals_total, st.step + 1, st.step);
        for (strain, xs) in st.snapshots.into_owned() {
            record(strain, &xs);
            snap_x.push((strain, xs));
            next_snap += 1;
        }
    }
    // A progress bar on an interactive terminal only (nothing in pipes,
    // logs or tests).
    let bar = crate::run::terminal_bar(total_steps, first - 1);
    for step in first..=total_steps {
        steps = step;
        let (mut evals, mut residual, mut converged) = (0, f64::NAN, true);
        if quasi_static {
            // The top plate at its position after `step` of `samples`
            // equal strides; predictor: the shell's heights scaled with
            // the plate gap (the uniform compression of the walls).
            let t_new = travel / v * step as f64 / total_steps as f64;
            let gap = |t: &Tools| {
                let (top, base) = ends_z(t);
                top - base
            };
            let (z_base, gap_old) = {
                let t = super::tools(&sim);
                (ends_z(t).1, gap(t))
            };
            super::set_protocol_time(&mut sim, t_new);
            let scale = gap(super::tools(&sim)) / gap_old;
            sim.x.iter_mut().for_each(|p| p.z = z_base + (p.z - z_base) * scale);
            let r = super::relax_with(&mut sim, &o.minimizer, o.tolerance * f_unit, o.max_evals, 0.25 * a);
            if !r.energy.is_finite() {
                return Err(ScenarioError::Failed(format!(
                    "{} compression, quasi-static step {step}: the energy is not finite",
                    o.kind
                )));
            }
            (evals, residual, converged) = (r.iterations, r.max_force / f_unit, r.converged);
            evals_total += r.iterations as u64;
            if o.progress && bar.is_none() {
                sim.sync();
                let loads = super::tools(&sim).loads();
                let force = 0.5 * (loads[0].force.z - loads[1].force.z) / yh2;
                eprintln!(
                    "{} quasi-static step {step}/{total_steps}: ε = {:.5}, F/(Y h²) = {force:.4}, {evals} force evaluations, residual {residual:.2e} K/a{}",
                    o.kind,
                    travel * step as f64 / total_steps as f64 / height,
                    if converged { "" } else { " (not converged)" }
                );
            }
        } else {
            sim.step()
                .map_err(|e| ScenarioError::Failed(format!("{} compression: {e}", o.kind)))?;
        }
        if step % every == 0 || step == total_steps {
            if let Some(b) = &bar {
                b.set_position(step);
            }
            sim.sync();
            let t = super::tools(&sim);
            let loads = t.loads();
            let en = sim.energies;
            let (strain, applied) = match t.tools.first().and_then(|p| p.drive.as_ref()) {
                Some(d) => ((z_top - d.position.z) / height, -d.applied(sim.time).z / yh2),
                None => ((v * sim.time).min(travel) / height, f64::NAN),
            };
            let (top, base) = (loads[0].force.z / yh2, -loads[1].force.z / yh2);
            samples.push(ShellSample {
                strain,
                force: 0.5 * (top + base),
                top,
                base,
                stretching: en.stretching,
                bending: en.bending,
                contact: en.contact,
                kinetic: sim.kinetic_energy(),
                work: sim.work,
                dissipated: sim.dissipated,
                contacts: sim.contact_stats().contacts,
                wall_strain: 1.0 - (mean_z(&sim.x, &upper) - mean_z(&sim.x, &lower)) / gauge0,
                applied,
                evals,
                residual,
                converged,
            });
            if let Some(b) = &bar {
                b.set_message(format!("ε {strain:.4}  F/(Yh²) {:.3}", 0.5 * (top + base)));
            }
            if !sim.energies.potential().is_finite() {
                return Err(ScenarioError::Failed(format!(
                    "{} compression: energy not finite",
                    o.kind
                )));
            }
            if next_snap < snap_at.len() && strain >= snap_at[next_snap] * o.strain - 1e-12 {
                record(strain, &sim.x);
                if o.state_file.is_some() {
                    snap_x.push((strain, sim.x.clone()));
                }
                next_snap += 1;
            }
            // Quasi-static: after every step; dynamic: every twentieth of
            // the samples (each holds the velocities and the snapshots).
            let keep = quasi_static || samples.len() % (o.samples / 20).max(1) == 0;
            if let Some(path) = o.state_file.as_ref().filter(|_| keep && step < total_steps) {
                let dynamic = (!quasi_static).then(|| {
                    let (contact_x_build, contact_rebuilds) =
                        sim.contact.as_ref().map(|c| c.save_state()).unwrap_or_default();
                    DynamicTail {
                        v: Cow::Borrowed(&sim.v),
                        spin: sim.beam.as_ref().map(|b| Cow::Borrowed(&b.w[..])),
                        time: sim.time,
                        tools: sim.confinement.as_ref().map(|c| c.save_state()).unwrap_or_default(),
                        contact_x_build,
                        contact_rebuilds,
                        contact_extra: sim.contact.as_ref().map(|c| c.save_extra()).unwrap_or_default(),
                    }
                });
                let st = QuasiStaticState {
                    step,
                    evals_total,
                    work: sim.work,
                    dissipated: sim.dissipated,
                    tool_books: super::tools(&sim).books(),
                    x: Cow::Borrowed(&sim.x),
                    rotations: sim.beam.as_ref().map(|b| Cow::Borrowed(&b.q[..])),
                    samples: Cow::Borrowed(&samples),
                    snapshots: Cow::Borrowed(&snap_x),
                    dynamic,
                };
                crate::output::write_atomic(path, &st.to_bytes(&options))
                    .map_err(|e| ScenarioError::Failed(format!("cannot write the state {}: {e}", path.display())))?;
            }
            // Force control: a collapse carries the plate past the window.
            if o.load.is_some() && strain > o.strain {
                break;
            }
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let (peak_i, peak) = samples
        .iter()
        .enumerate()
        .map(|(i, s)| (i, s.force))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    // Initial stiffness (dynamic): fit over the first third of the rise to
    // the peak, after the plate has settled on the shell (F > 5 % of it).
    let rise: Vec<&ShellSample> = samples[..=peak_i]
        .iter()
        .filter(|s| s.force > 0.05 * peak && s.force < 0.35 * peak)
        .collect();
    let stiffness = if quasi_static {
        // Quasi-static states start from the exact rest state: the slope
        // through the origin over the states below 35 % of the peak (at
        // least the first).
        let n = samples.iter().take_while(|s| s.force < 0.35 * peak).count().max(1);
        let (sxy, sxx) = samples[..n].iter().fold((0.0, 0.0), |(xy, xx), s| {
            (xy + s.wall_strain * s.force * yh2, xx + s.wall_strain * s.wall_strain)
        });
        sxy / sxx
    } else if rise.len() >= 3 {
        let xs: Vec<f64> = rise.iter().map(|s| s.wall_strain).collect();
        let ys: Vec<f64> = rise.iter().map(|s| s.force * yh2).collect();
        fit_line(&xs, &ys).0
    } else {
        f64::NAN
    };
    let last = samples.last().unwrap();
    let de = last.stretching
        + last.bending
        + last.contact
        + last.kinetic
        + super::tools(&sim).loads()[0].energy
        + super::tools(&sim).loads()[1].energy
        - e0;
    let balance_error = if quasi_static {
        f64::NAN
    } else {
        (last.work - de - last.dissipated).abs() / last.work.abs().max(1e-300)
    };
    let unconverged = samples.iter().filter(|s| !s.converged).count();
    Ok(ShellResult {
        kind: o.kind.clone(),
        nodes: sim.nodes(),
        size: o.size,
        peak_force: peak,
        peak_strain: samples[peak_i].strain,
        reference_peak: match o.kind.as_str() {
            "can" => 2.0 * std::f64::consts::PI / (3.0f64 * (1.0 - 1.0 / 9.0)).sqrt(),
            "box" => 1.7,
            _ => f64::NAN,
        },
        stiffness,
        membrane_stiffness: membrane * y,
        balance_error,
        steps: if quasi_static { evals_total } else { steps },
        unconverged,
        samples,
        wall_maps,
    })
}

/// The buckling pattern of a can's wall: the radial displacement w of the
/// wall nodes (current radius − R), in `bands` equal height bands of the
/// rest shape, Fourier analysed in the rest azimuth θ₀.
#[derive(Clone, Debug, serde::Serialize)]
pub struct WallPattern {
    /// Dominant circumferential wave number n ≥ 1 (largest amplitude in any band).
    pub n: usize,
    /// Its largest amplitude over the bands, in units of h.
    pub amplitude: f64,
    /// Largest |mean w| over the bands (the axisymmetric part), in units of h.
    pub axisymmetric: f64,
    /// Per band (bottom to top): rest height z₀/H, mean w/h, the amplitude
    /// of mode n (in h) and its phase (rad). A diamond pattern (two tiers
    /// of dimples, one turned by half a wave, π/n, against the other)
    /// shows as phases that differ by π between the tiers.
    pub bands: Vec<[f64; 4]>,
    /// Per-node w/h (NaN off the wall), for the map.
    #[serde(skip)]
    pub w: Vec<f64>,
}

impl WallPattern {
    pub fn measure(x0: &[DVec3], x: &[DVec3], wall: &[u32], r: f64, height: f64, h: f64) -> Self {
        const BANDS: usize = 10;
        let n_max = 40;
        let mut w = vec![f64::NAN; x.len()];
        // Per band: count, Σ w, Σ w e^{−i n θ₀} for n = 1..n_max.
        let mut count = [0usize; BANDS];
        let mut mean = [0.0; BANDS];
        let mut c = vec![[(0.0f64, 0.0f64); BANDS]; n_max + 1];
        for &i in wall {
            let i = i as usize;
            let (p0, p) = (x0[i], x[i]);
            let z = (p0.z / height + 0.5).clamp(0.0, 1.0 - 1e-12);
            let b = (z * BANDS as f64) as usize;
            let wi = p.truncate().length() - r;
            w[i] = wi / h;
            let th = p0.y.atan2(p0.x);
            count[b] += 1;
            mean[b] += wi;
            for (n, cn) in c.iter_mut().enumerate().skip(1) {
                let (s, co) = (n as f64 * th).sin_cos();
                cn[b].0 += wi * co;
                cn[b].1 -= wi * s;
            }
        }
        let amp = |n: usize, b: usize| {
            let k = count[b].max(1) as f64;
            2.0 * (c[n][b].0.powi(2) + c[n][b].1.powi(2)).sqrt() / k / h
        };
        let (n, amplitude) = (1..=n_max)
            .map(|n| (n, (0..BANDS).map(|b| amp(n, b)).fold(0.0, f64::max)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((1, 0.0));
        let bands: Vec<[f64; 4]> = (0..BANDS)
            .map(|b| {
                let k = count[b].max(1) as f64;
                [
                    (b as f64 + 0.5) / BANDS as f64 - 0.5,
                    mean[b] / k / h,
                    amp(n, b),
                    c[n][b].1.atan2(c[n][b].0),
                ]
            })
            .collect();
        let axisymmetric = bands.iter().map(|b| b[1].abs()).fold(0.0, f64::max);
        WallPattern {
            n,
            amplitude,
            axisymmetric,
            bands,
            w,
        }
    }
}

/// PNG of a can's wall unrolled in its rest coordinates (R θ₀ across, z₀
/// up), coloured by the radial displacement w/h (blue inwards, red
/// outwards); the triangles that straddle the seam θ₀ = ±π are left out.
fn wall_map(x0: &[DVec3], triangles: &[[u32; 3]], wall_tris: &[u32], w: &WallPattern, strain: f64) -> Vec<u8> {
    use crate::plot::colormap::Field;
    use crate::plot::map::{MapOptions, render_map};
    let r = x0
        .iter()
        .zip(&w.w)
        .filter(|(_, v)| v.is_finite())
        .map(|(p, _)| p.truncate().length())
        .fold(0.0, f64::max);
    let pos: Vec<[f64; 3]> = x0.iter().map(|p| [r * p.y.atan2(p.x), p.z, 0.0]).collect();
    let tris: Vec<[u32; 3]> = wall_tris
        .iter()
        .map(|&t| triangles[t as usize])
        .filter(|t| {
            let xs = t.map(|i| pos[i as usize][0]);
            xs.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v)) - xs.iter().fold(f64::INFINITY, |m, &v| m.min(v)) < r
        })
        .collect();
    let field: Vec<f64> = w.w.iter().map(|v| if v.is_finite() { *v } else { 0.0 }).collect();
    let opts = MapOptions::new(
        &format!(
            "can wall at eps = {strain:.4}: n = {} ({:.2} h), axisymmetric {:.2} h",
            w.n, w.amplitude, w.axisymmetric
        ),
        "w/h (unrolled wall)",
    )
    .diverging();
    // (The map font is ASCII.) Height for the wall's aspect H/(2πR).
    let (z_lo, z_hi) = pos
        .iter()
        .zip(&w.w)
        .filter(|(_, v)| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, u), (p, _)| {
            (l.min(p[1]), u.max(p[1]))
        });
    let height = ((1100.0 * (z_hi - z_lo) / (2.0 * std::f64::consts::PI * r)) as usize + 180).clamp(300, 1400);
    render_map(&pos, &tris, &Field::Nodes(&field), &opts, 1200, height).to_png()
}

/// The state file a quasi-static run keeps in its output folder while it
/// runs (removed when the outputs are written).
pub const STATE_FILE: &str = "quasistatic_state.bin";

/// The state file of a dynamic run (the same format, with the integrator's
/// state after the snapshots).
pub const DYNAMIC_STATE_FILE: &str = "dynamic_state.bin";

/// `crumple scenario can|box|plates`: run, write the outputs into `out`
/// (refused if it holds files, unless `overwrite`), report. Runs with
/// `out` keep their state there (quasi-static: after each step; dynamic:
/// every twentieth of the samples); `resume` continues a stopped one from
/// it.
pub fn command(
    o: &ShellOptions,
    out: Option<&std::path::Path>,
    overwrite: bool,
    resume: bool,
) -> Result<String, ScenarioError> {
    check(o)?;
    let name = if o.loading == "quasistatic" {
        STATE_FILE
    } else {
        DYNAMIC_STATE_FILE
    };
    let what = if o.loading == "quasistatic" {
        "quasi-static run"
    } else {
        "dynamic run"
    };
    let (mut sink, state) = super::state_sink(out, name, resume, overwrite, what)?;
    let o = &ShellOptions {
        state_file: state.clone(),
        ..o.clone()
    };
    let mut snaps: Vec<(f64, String)> = Vec::new();
    let mut files: Vec<(String, String)> = Vec::new();
    let r = run(o, |strain, x, tris| {
        let name = format!("{}_{:04}.vtu", o.kind, snaps.len());
        files.push((name.clone(), crate::output::vtk::vtu(x, tris, &[])));
        snaps.push((strain, name));
    })?;
    for (name, text) in &files {
        sink.write(name, text.as_bytes())?;
    }
    for (k, (_, png, _)) in r.wall_maps.iter().enumerate() {
        sink.write(&format!("can_wall_{k:04}.png"), png)?;
    }
    sink.write(&format!("{}.pvd", o.kind), crate::output::vtk::pvd(&snaps).as_bytes())?;
    let rows: Vec<Vec<f64>> = r.samples.iter().map(|s| sample_row(s).to_vec()).collect();
    sink.write(&format!("{}.csv", o.kind), csv(&SAMPLE_COLUMNS, &rows).as_bytes())?;
    let summary = serde_json::json!({ "options": o, "result": {
        "kind": r.kind, "nodes": r.nodes, "peak_force_over_yh2": r.peak_force, "peak_strain": r.peak_strain,
        "reference_peak_over_yh2": r.reference_peak, "stiffness_N": r.stiffness,
        "membrane_stiffness_N": r.membrane_stiffness, "balance_error": r.balance_error, "steps": r.steps,
        "unconverged_steps": r.unconverged,
        "wall_patterns": r.wall_maps.iter().map(|(e, _, w)| serde_json::json!({ "strain": e, "pattern": w })).collect::<Vec<_>>() } });
    sink.write(
        &format!("{}.json", o.kind),
        serde_json::to_string_pretty(&summary).unwrap().as_bytes(),
    )?;
    if let Some(p) = &state {
        super::remove_state(p);
    }
    let mut t = String::new();
    let steps = if o.loading == "quasistatic" {
        format!("quasi-static, {} steps, {} force evaluations", r.samples.len(), r.steps)
    } else {
        format!("{} steps", r.steps)
    };
    match o.kind.as_str() {
        "mesh" => {
            let _ = writeln!(
                t,
                "{} between plates: {} nodes, h = {:e} m, {steps}",
                o.mesh.as_ref().map(|p| p.display().to_string()).unwrap_or_default(),
                r.nodes,
                o.thickness.unwrap_or(f64::NAN),
            );
        }
        k => {
            let what = if k == "can" { "R/h" } else { "L/h" };
            let sheet = if o.model == "beam" {
                format!(", beam sheet ({} section)", o.section)
            } else {
                String::new()
            };
            let _ = writeln!(
                t,
                "{k} between plates (thesis appendix A, fig. 6.2): {what} = {}, {} nodes{sheet}, {steps}",
                o.size, r.nodes
            );
        }
    }
    if r.unconverged > 0 {
        let _ = writeln!(
            t,
            "warning: {} of {} quasi-static steps did not reach the tolerance {:e} K/a in {} force evaluations (CSV column converged = 0)",
            r.unconverged,
            r.samples.len(),
            o.tolerance,
            o.max_evals
        );
    }
    let _ = writeln!(
        t,
        "peak force F/(Y h²) = {:.3} at ε = {:.4}   (reference {:.2}{})",
        r.peak_force,
        r.peak_strain,
        r.reference_peak,
        match o.kind.as_str() {
            "can" => ": classical 2π/√(3(1−ν²))",
            "box" => ": thesis fig. 6.2 at L/h = 1000",
            _ => ": none for an imported shape",
        }
    );
    let _ = writeln!(
        t,
        "initial stiffness dF/dε = {:.4e} N vs membrane {:.4e} N (ratio {:.3})",
        r.stiffness,
        r.membrane_stiffness,
        r.stiffness / r.membrane_stiffness
    );
    if o.loading != "quasistatic" {
        let _ = writeln!(t, "energy balance error {:.2e}", r.balance_error);
    }
    if let Some((e, _, w)) = r.wall_maps.last() {
        let phases: Vec<String> = w.bands.iter().map(|b| format!("{:.0}°", b[3].to_degrees())).collect();
        let _ = writeln!(
            t,
            "wall at ε = {e:.4}: dominant n = {} (amplitude up to {:.2} h), axisymmetric part up to {:.2} h; phase of n = {} by height band (bottom to top): {}",
            w.n,
            w.amplitude,
            w.axisymmetric,
            w.n,
            phases.join(" ")
        );
    }
    t.push_str(&sink.footer());
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn a_state_file_from_before_an_option_existed_continues_with_its_earlier_value() {
        let mut o = ShellOptions::can();
        o.loading = "quasistatic".into();
        let now = serde_json::to_string(&o).unwrap();
        // The same options as written before `minimizer` existed.
        let mut old: serde_json::Value = serde_json::from_str(&now).unwrap();
        old.as_object_mut().unwrap().remove("minimizer");
        let old = old.to_string();
        assert!(same_options(&now, &now));
        assert!(
            same_options(&old, &now),
            "an old state of a plain L-BFGS run is this run's"
        );
        o.minimizer = "lbfgs-laplacian".into();
        let laplacian = serde_json::to_string(&o).unwrap();
        assert!(
            !same_options(&old, &laplacian),
            "an old state was not written by the preconditioned minimiser"
        );
        o.minimizer = "lbfgs".into();
        o.tolerance = 1e-5;
        assert!(
            !same_options(&old, &serde_json::to_string(&o).unwrap()),
            "another option differs"
        );
        assert!(!same_options("not json", &now));
        // Through the state file itself: written with the old options, read by this run.
        let st = QuasiStaticState {
            step: 3,
            evals_total: 77,
            work: 1.5,
            dissipated: 0.25,
            tool_books: [1.0, 2.0, 3.0],
            x: Cow::Owned(vec![DVec3::new(1.0, 2.0, 3.0); 4]),
            rotations: None,
            samples: Cow::Owned(Vec::new()),
            snapshots: Cow::Owned(Vec::new()),
            dynamic: None,
        };
        let bytes = st.to_bytes(&old);
        let back = QuasiStaticState::from_bytes(&bytes, &now, 4, false).unwrap();
        assert_eq!(
            (back.step, back.evals_total, back.x[3]),
            (3, 77, DVec3::new(1.0, 2.0, 3.0))
        );
        assert!(back.dynamic.is_none());
        let err = QuasiStaticState::from_bytes(&bytes, &laplacian, 4, false)
            .err()
            .unwrap();
        assert!(err.contains("other options"), "{err}");
        // A dynamic state's tail comes back to the bit; a truncated or
        // padded file is refused.
        let st = QuasiStaticState {
            dynamic: Some(DynamicTail {
                v: Cow::Owned(vec![DVec3::new(0.1, -0.2, 1e-300); 4]),
                spin: None,
                time: 0.1 + 0.2,
                tools: vec![0.5, f64::MIN_POSITIVE, -3.0],
                contact_x_build: vec![DVec3::new(7.0, 8.0, 9.0); 2],
                contact_rebuilds: 12,
                contact_extra: vec![4.25],
            }),
            ..st
        };
        let bytes = st.to_bytes(&now);
        let back = QuasiStaticState::from_bytes(&bytes, &now, 4, false).unwrap();
        let (a, b) = (st.dynamic.as_ref().unwrap(), back.dynamic.as_ref().unwrap());
        assert_eq!(
            (
                &a.v[..],
                a.time,
                &a.tools,
                &a.contact_x_build,
                a.contact_rebuilds,
                &a.contact_extra
            ),
            (
                &b.v[..],
                b.time,
                &b.tools,
                &b.contact_x_build,
                b.contact_rebuilds,
                &b.contact_extra
            )
        );
        assert!(QuasiStaticState::from_bytes(&bytes[..bytes.len() - 4], &now, 4, false).is_err());
        assert!(QuasiStaticState::from_bytes(&[&bytes[..], &[0u8; 3]].concat(), &now, 4, false).is_err());
        // A beam sheet's state keeps the orientations and angular
        // velocities too; read as a Seung sheet's it does not fit.
        let q: Vec<crate::beam::math::Quat> = (0..4).map(|i| [0.5, -0.5, 0.5, 0.1 * i as f64]).collect();
        let w: Vec<DVec3> = (0..4).map(|i| DVec3::new(1.0, 1e-200, -(i as f64))).collect();
        let (v0, t0) = (a.v.to_vec(), a.time);
        let st = QuasiStaticState {
            rotations: Some(Cow::Owned(q.clone())),
            dynamic: Some(DynamicTail {
                spin: Some(Cow::Owned(w.clone())),
                ..st.dynamic.unwrap()
            }),
            ..st
        };
        let bytes = st.to_bytes(&now);
        let back = QuasiStaticState::from_bytes(&bytes, &now, 4, true).unwrap();
        assert_eq!(back.rotations.as_deref(), Some(&q[..]));
        let d = back.dynamic.unwrap();
        assert_eq!((d.spin.as_deref(), &d.v[..], d.time), (Some(&w[..]), &v0[..], t0));
        assert!(QuasiStaticState::from_bytes(&bytes, &now, 4, false).is_err());
    }

    #[test]
    fn a_beam_sheet_is_refused_on_an_imported_mesh_and_a_section_on_a_seung_sheet() {
        let mesh = ShellOptions {
            kind: "mesh".into(),
            mesh: Some("shell.obj".into()),
            thickness: Some(1e-3),
            model: "beam".into(),
            ..ShellOptions::can()
        };
        let e = check(&mesh).unwrap_err().to_string();
        assert!(e.contains("generated can and box"), "{e}");
        let seung = ShellOptions {
            section: "thesis".into(),
            ..ShellOptions::cube()
        };
        assert!(check(&seung).unwrap_err().to_string().contains("for --model beam"));
        let beam = ShellOptions {
            model: "beam".into(),
            section: "thesis".into(),
            ..ShellOptions::cube()
        };
        assert!(check(&beam).is_ok());
    }

    #[test]
    fn the_wall_pattern_finds_a_staggered_two_tier_mode_and_its_amplitude() {
        // A can R = 20h, H = 2R; the wall displaced by a diamond-like
        // pattern: w = −B + A cos(5θ₀) in the upper half, A cos(5θ₀ + π)
        // in the lower half (the tiers turned by half a wave).
        let h = 1e-3;
        let (r, height) = (20.0 * h, 40.0 * h);
        let c = closed_can(r, height, h).unwrap();
        let x0: Vec<DVec3> = c.mesh.positions.iter().map(|p| DVec3::from_array(*p)).collect();
        let wall = c.nodes_on(CanPart::Wall);
        let (amp, base) = (3.0 * h, 1.0 * h);
        let mut x = x0.clone();
        for &i in wall {
            let p = x0[i as usize];
            let th = p.y.atan2(p.x);
            let phase = if p.z > 0.0 { 0.0 } else { PI };
            let w = -base + amp * (5.0 * th + phase).cos();
            let radial = DVec3::new(p.x, p.y, 0.0).normalize();
            x[i as usize] = p + radial * w;
        }
        let r_nodes = x0[wall[0] as usize].truncate().length();
        let pat = WallPattern::measure(&x0, &x, wall, r_nodes, height, h);
        assert_eq!(pat.n, 5);
        assert!((pat.amplitude - 3.0).abs() < 0.1, "{}", pat.amplitude);
        assert!((pat.axisymmetric - 1.0).abs() < 0.05, "{}", pat.axisymmetric);
        let (lo, hi) = (pat.bands[1], pat.bands[8]);
        let dphi = (hi[3] - lo[3]).rem_euclid(2.0 * PI);
        assert!((dphi - PI).abs() < 0.1, "phase difference {dphi}");
        assert!((lo[2] - 3.0).abs() < 0.1 && (hi[2] - 3.0).abs() < 0.1);
        // Off the wall the map field is empty, on it w/h.
        assert!(pat.w.iter().filter(|v| v.is_finite()).count() == wall.len());
        let png = wall_map(&x0, &c.mesh.triangles, c.triangles_on(CanPart::Wall), &pat, 0.01);
        assert_eq!(&png[1..4], b"PNG");
    }
}
