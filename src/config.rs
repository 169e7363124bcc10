//! Run configuration (TOML, SI units), validation and derived quantities.
//!
//! Every key is documented in `examples/crumple.toml`. Validation refuses
//! unknown keys, wrong types and impossible values with the key, the value
//! and what is allowed, before anything is created on disk.

use crate::lattice::Shape;
use crate::setup::hinge_stiffness_bound;
use serde::{Deserialize, Serialize};

/// The embedded default run (`crumple run` with no file).
pub const DEFAULT_CONFIG: &str = include_str!("../examples/crumple.toml");

#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot parse the config: {0}")]
    Parse(String),
    #[error("`{key}` = {value}: {allowed}")]
    Invalid {
        key: String,
        value: String,
        allowed: String,
    },
    #[error("cannot read {path}: {err}")]
    Io { path: String, err: std::io::Error },
}

fn invalid(key: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> ConfigError {
    ConfigError::Invalid {
        key: key.to_string(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    #[serde(default)]
    pub title: Option<String>,
    pub material: Material,
    pub sheet: Sheet,
    #[serde(default)]
    pub model: Model,
    #[serde(default)]
    pub contacts: Contacts,
    #[serde(default)]
    pub confinement: ConfinementCfg,
    #[serde(default)]
    pub integrator: Integrator,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thermostat: Option<ThermostatCfg>,
    #[serde(default)]
    pub output: Output,
    #[serde(default)]
    pub run: RunCfg,
    /// Folder that relative paths in the config (`sheet.mesh`) are taken
    /// from: the config file's folder ([`Config::from_file`]); `None`: the
    /// working directory.
    #[serde(skip)]
    pub base_dir: Option<std::path::PathBuf>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Young's modulus Y (Pa).
    pub youngs_modulus: f64,
    /// Thickness h (m).
    pub thickness: f64,
    /// Mass density ρ (kg/m³).
    pub density: f64,
    /// Poisson ratio; the Seung lattice has exactly 1/3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Sheet {
    /// rectangle | square | hexagon | disk (empty: not given; needed unless `mesh`)
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub shape: String,
    /// An imported triangle mesh (OBJ, STL, VTK, VTU; metres) as the sheet
    /// instead of a generated lattice, relative to the config file's folder
    /// (or absolute). Its shape is the rest shape. Excludes `shape`, the
    /// size keys, `nodes_across`, `lattice_constant`, `orientation` and `fold`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<String>,
    /// With `mesh` and the Seung model: "lattice" (the default: the
    /// lattice's k on every edge and K on every hinge) or "continuum" (a
    /// neo-Hookean constant-strain-triangle membrane with the material's
    /// Y h and ν = 1/3, and Kirchhoff plate bending from a curvature tensor
    /// per triangle: the material's moduli on any triangle shapes; see
    /// [`crate::forces::continuum_terms`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elasticity: Option<String>,
    /// Node masses (Seung model): "uniform" (every node ρ h A/N; the
    /// default on a generated lattice) or "lumped" (each node ρ h × a third
    /// of its triangles' areas: boundary nodes lighter; the default on an
    /// imported mesh, where triangles may differ in size).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub masses: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub side: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diagonal: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter: Option<f64>,
    /// Nodes along the x extent of the sheet (≥ 3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nodes_across: Option<u64>,
    /// Lattice constant a (m); alternative to `nodes_across`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lattice_constant: Option<f64>,
    /// Angle of the lattice rows from the x axis (degrees).
    #[serde(default)]
    pub orientation: f64,
    /// Amplitude of the random initial height perturbation (m); default a/100.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perturbation: Option<f64>,
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Start folded once (thesis fig. 5.1C, 5.4): see [`Fold`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fold: Option<Fold>,
    /// Start from the state saved by another run of the same sheet: a
    /// `checkpoint.bin` or the run folder holding one (relative to the
    /// working directory). Positions, velocities and the shell's centre and
    /// radius are taken from it; steps, time and the rest start afresh.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_state: Option<String>,
}

/// A once-folded initial state: the part of the sheet beyond the fold line
/// x = x_min + `at` × width (parallel to y) is laid back over the rest at
/// midplane separation `separation`, joined by a circular loop of radius
/// `loop_radius` through both leg ends (the loop bulges beyond the line).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Fold {
    /// Fold line as a fraction of the sheet's x extent, in (0, 1).
    pub at: f64,
    /// Leg separation (m); default h (the bottom of the adhesion well).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub separation: Option<f64>,
    /// Loop radius (m), more than separation/2; default 2 h.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loop_radius: Option<f64>,
}

fn default_seed() -> u64 {
    1
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    /// seung | beam
    #[serde(default = "default_model")]
    pub kind: String,
    /// beam: cross-section, "isotropic_plate" (default), "plate_calibrated" or "thesis".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub section: Option<String>,
    /// beam: yield stress σ_s (Pa); default: elastic.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yield_stress: Option<f64>,
    /// beam: damping ratio ζ of the per-DOF damping C = 2ζ √(M K_diag)
    /// (thesis §3.1); default 0 (only integrator.damping).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_ratio: Option<f64>,
    /// Expert override of the spring constant k (N/m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spring_constant: Option<f64>,
    /// Expert override of the hinge constant K (J).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hinge_constant: Option<f64>,
}
fn default_model() -> String {
    "seung".into()
}
impl Default for Model {
    fn default() -> Self {
        Model {
            kind: default_model(),
            section: None,
            yield_stress: None,
            damping_ratio: None,
            spring_constant: None,
            hinge_constant: None,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Contacts {
    /// triangles | spheres | none
    #[serde(default = "default_contacts")]
    pub kind: String,
    /// spheres: contact stiffness k_c (N/m), default Y·h; triangles: the
    /// edge–edge barrier stiffness k_e (N/m), default Y a²/h.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// triangles: contact modulus (Pa): pressure = modulus × depth / h; default Y.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modulus: Option<f64>,
    /// Skin of the candidate lists (m); default 0.5 a (spheres), 0.5 h (triangles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skin: Option<f64>,
    /// triangles: adhesion energy per unit area W (J/m²); default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adhesion: Option<f64>,
    /// triangles: Coulomb friction coefficient μ; default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
}
fn default_contacts() -> String {
    "triangles".into()
}
impl Default for Contacts {
    fn default() -> Self {
        Contacts {
            kind: default_contacts(),
            stiffness: None,
            modulus: None,
            skin: None,
            adhesion: None,
            friction: None,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ConfinementCfg {
    /// sphere | none
    #[serde(default = "default_confinement")]
    pub kind: String,
    /// Initial shell radius R0 (m); default: just enclosing the sheet.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_radius: Option<f64>,
    /// Shrink speed −dR/dt (m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shrink_speed: Option<f64>,
    /// Wall stiffness k_w (N/m per node); default Y·h, raised for a heated
    /// run to 100 k_B T_max/h² (thermal penetration √(k_B T/k_w) ≤ 0.1 h).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// Stop when R/R0 reaches this value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_radius_ratio: Option<f64>,
    /// Stop when the volume fraction Φ = A h / (4πR³/3) reaches this value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_volume_fraction: Option<f64>,
    /// Stop when the total confining force reaches this value (N).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_force: Option<f64>,
    /// After stop_radius_ratio / stop_volume_fraction is reached, hold the
    /// shell at that radius for this many more steps (then stop).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hold_steps: Option<u64>,
}
fn default_confinement() -> String {
    "sphere".into()
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Integrator {
    /// Time step (s); default: safety × the stability limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_step: Option<f64>,
    /// Fraction of the stability limit 2/ω_max used as the time step.
    #[serde(default = "default_safety")]
    pub safety: f64,
    /// Viscous damping rate γ (1/s); default 10⁻³ √(k/m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
}
fn default_safety() -> f64 {
    0.5
}
impl Default for Integrator {
    fn default() -> Self {
        Integrator {
            time_step: None,
            safety: default_safety(),
            damping: None,
        }
    }
}

/// A temperature: a number is k_B T in joules; a string is a number and a
/// unit: "0.5 kappa" (units of the bending modulus κ), "4e-21 J", "300 K".
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(untagged)]
pub enum Temperature {
    Joules(f64),
    Text(String),
}

/// Boltzmann constant (J/K).
pub const BOLTZMANN: f64 = 1.380_649e-23;

impl Temperature {
    /// k_B T in joules, given the bending modulus κ (J).
    pub fn joules(&self, key: &str, kappa: f64) -> Result<f64, ConfigError> {
        let allowed = "a number (k_B T in J) or a string \"<number> kappa\", \"<number> J\" or \"<number> K\", ≥ 0";
        let v = match self {
            Temperature::Joules(v) => *v,
            Temperature::Text(s) => {
                let mut it = s.split_whitespace();
                let num: f64 = it
                    .next()
                    .and_then(|n| n.parse().ok())
                    .ok_or_else(|| invalid(key, format!("\"{s}\""), allowed))?;
                let unit = it.next().unwrap_or("");
                if it.next().is_some() {
                    return Err(invalid(key, format!("\"{s}\""), allowed));
                }
                match unit {
                    "kappa" | "κ" => num * kappa,
                    "J" | "" => num,
                    "K" => num * BOLTZMANN,
                    _ => return Err(invalid(key, format!("\"{s}\""), allowed)),
                }
            }
        };
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(invalid(key, v, allowed))
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ThermostatCfg {
    /// Temperature of the bath at the start.
    pub temperature: Temperature,
    /// Temperature at the end of the run (linear ramp in steps); default: constant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature_end: Option<Temperature>,
    /// Seed of the random forces; default: sheet.seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// gaussian | uniform (same variance; thesis §3.4)
    #[serde(default = "default_noise")]
    pub noise: String,
    /// Viscosity η of the implicit solvent (Pa·s): sets γ = 3πηa/m (eq. 3.13)
    /// instead of integrator.damping.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity: Option<f64>,
    /// Judge each heated step by a Metropolis test of its energy error
    /// (generalised hybrid Monte Carlo); default: on for Seung sheets
    /// without contact friction, off otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metropolis: Option<bool>,
    /// The energy the Metropolis test judges: "shadow" (default), the
    /// leapfrog energy V + ½ m v² − Δt²/(8m) Σ|F|² that velocity Verlet
    /// conserves exactly for harmonic forces, or "exact", H = V + ½ m v²
    /// (exact canonical sampling; its acceptance falls with the node count
    /// and while the sheet heats up or cools).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metropolis_energy: Option<String>,
}
fn default_noise() -> String {
    "gaussian".into()
}

#[derive(Clone, Debug, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Steps between time-series rows; default: about 1000 rows per run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timeseries_interval: Option<u64>,
    /// Steps between snapshots; default: about 20 snapshots per run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub snapshot_interval: Option<u64>,
    /// Write VTK snapshots at all.
    #[serde(default = "yes")]
    pub snapshots: bool,
    /// Steps between checkpoints; default: the snapshot interval.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_interval: Option<u64>,
    /// Wall-clock seconds between rewrites of `timeseries.csv` on disk
    /// (default 10; 0: at every row). The file is also rewritten at every
    /// snapshot, checkpoint and at the end. Changes when the file is
    /// written, never what it holds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flush_seconds: Option<f64>,
}

/// Default of `output.flush_seconds`.
pub const DEFAULT_FLUSH_SECONDS: f64 = 10.0;
fn yes() -> bool {
    true
}

#[derive(Clone, Debug, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RunCfg {
    /// Hard cap on the number of steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steps: Option<u64>,
}

/// Everything derived from a validated config.
#[derive(Clone, Debug, Serialize)]
pub struct Derived {
    pub shape: ShapeOut,
    pub lattice_constant: f64,
    pub nodes: usize,
    pub edges: usize,
    pub triangles: usize,
    pub hinges: usize,
    pub sheet_area: f64,
    /// Seung spring constant k (N/m).
    pub spring_constant: f64,
    /// Seung hinge constant K (J).
    pub hinge_constant: f64,
    /// Continuum bending modulus κ = √3 K / 2 (J).
    pub bending_modulus: f64,
    /// Continuum 2D Young's modulus Y h = 2k/√3 (N/m).
    pub stretching_modulus: f64,
    /// Model thickness h = 2√2 √(K/k) (m).
    pub model_thickness: f64,
    /// Mean node mass ρ h A/N (kg).
    pub node_mass: f64,
    /// The smallest node mass (kg): with lumped masses (a Seung sheet on an
    /// imported mesh: each node ρ h × a third of its triangles' areas) the
    /// lightest node's, which bounds the time step; else `node_mass`.
    pub min_node_mass: f64,
    /// Lumped node masses (a Seung sheet on an imported mesh).
    pub lumped_masses: bool,
    /// seung | beam
    pub model: String,
    /// Beam model: the cross-section name (None for Seung).
    pub beam_section: Option<String>,
    /// Beam model: yield stress σ_s (Pa); None: elastic.
    pub yield_stress: Option<f64>,
    /// Beam model: damping ratio ζ of the per-DOF damping (0: off).
    pub beam_damping_ratio: f64,
    /// Beam model: the largest per-DOF damping rate 2ζ√(K_dd/M) of an
    /// interior node (1/s; 0 when off).
    pub beam_damping_max_rate: f64,
    /// Poisson ratio ν (1/3 for Seung).
    pub poisson_ratio: f64,
    /// An imported mesh with `sheet.elasticity = "continuum"`: the
    /// membrane and plate bending instead of the springs and hinges.
    pub continuum_membrane: bool,
    /// Beam model: scalar rotational inertia I of a node (kg m²); 0 for Seung.
    pub rotational_inertia: f64,
    /// Node spheres: k_c; triangles: edge–edge barrier k_e (N/m).
    pub contact_stiffness: f64,
    pub contact_diameter: f64,
    pub contact_skin: f64,
    /// Triangles: contact modulus (Pa); pressure = modulus × depth / h.
    pub contact_modulus: f64,
    /// Triangles: adhesion W (J/m²).
    pub contact_adhesion: f64,
    /// Triangles: friction coefficient μ.
    pub contact_friction: f64,
    /// Stiffness per node the contacts add, for the time step (N/m).
    pub contact_node_stiffness: f64,
    pub wall_stiffness: f64,
    /// Stability limit 2/ω_max (s).
    pub stable_time_step: f64,
    /// Thermal resolution rule at the hottest bath temperature: the step in
    /// which an 8σ thermal speed moves a node 0.1 h (s; infinite when cold).
    pub thermal_time_step: f64,
    pub time_step: f64,
    pub damping: f64,
    /// Langevin bath, if any (k_B T in J).
    pub thermostat: Option<crate::thermostat::Thermostat>,
    /// Metropolis-judged heated steps (`thermostat.metropolis`).
    pub metropolis: bool,
    /// The test judges H = V + ½ m v² (`thermostat.metropolis_energy =
    /// "exact"`) instead of the shadow energy.
    pub metropolis_exact: bool,
    pub initial_radius: f64,
    pub final_radius: f64,
    pub shrink_speed: f64,
    /// Shell displacement per step in units of h.
    pub shrink_per_step_over_h: f64,
    /// Shell speed / sound speed √(Y/ρ).
    pub mach: f64,
    pub steps: u64,
    pub timeseries_interval: u64,
    pub snapshot_interval: u64,
    pub perturbation: f64,
    /// Folded initial state (sheet.fold), lengths resolved.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fold: Option<FoldOut>,
    /// Steps the shell holds its final radius (confinement.hold_steps).
    pub hold_steps: u64,
    /// sheet.initial_state: the checkpoint read (absolute path).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_state_path: Option<String>,
    /// The shell radius the run starts at: the initial state's, else R0.
    pub start_radius: f64,
    /// The state itself (not written to the resolved config).
    #[serde(skip)]
    pub initial_state: Option<std::sync::Arc<crate::checkpoint::Checkpoint>>,
    pub estimated_memory_bytes: u64,
    /// sheet.mesh: what was imported (None for a lattice sheet).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh: Option<MeshOut>,
    /// sheet.mesh: the mesh itself (not written to the resolved config).
    #[serde(skip)]
    pub sheet_mesh: Option<std::sync::Arc<SheetMesh>>,
    pub warnings: Vec<String>,
}

/// An imported sheet mesh (`sheet.mesh`): the file's bytes (copied into the
/// run folder), its rest positions and triangles.
#[derive(Debug)]
pub struct SheetMesh {
    /// The file read (absolute when it could be resolved).
    pub source: std::path::PathBuf,
    pub format: crate::mesh::import::Format,
    pub bytes: Vec<u8>,
    /// Rest (reference) positions, m.
    pub x0: Vec<glam::DVec3>,
    pub triangles: Vec<[u32; 3]>,
}

impl SheetMesh {
    /// The file name of the copy in a run folder: `sheet_mesh.<ext>`.
    pub fn run_file_name(&self) -> &'static str {
        use crate::mesh::import::Format;
        match self.format {
            Format::Obj => "sheet_mesh.obj",
            Format::Stl => "sheet_mesh.stl",
            Format::Vtk => "sheet_mesh.vtk",
            Format::Vtu => "sheet_mesh.vtu",
        }
    }
}

/// What the resolved config records about an imported sheet mesh.
#[derive(Clone, Debug, Serialize)]
pub struct MeshOut {
    /// The file as given (`sheet.mesh`) and as read (absolute).
    pub file: String,
    pub source: String,
    pub format: String,
    /// FNV-1a digest of the file's bytes (hex).
    pub file_digest: String,
    pub min_edge: f64,
    pub mean_edge: f64,
    pub max_edge: f64,
    /// Largest number of edges at a node (for the time step).
    pub max_degree: usize,
    /// Smallest and largest node area at rest (a third of the areas of the
    /// node's triangles; m²): the lumped masses are ρ h times these.
    pub min_node_area: f64,
    pub max_node_area: f64,
    pub boundary_loops: usize,
    pub components: usize,
    /// Largest rest dihedral angle (rad): 0 for a flat mesh.
    pub max_rest_angle: f64,
}

#[derive(Clone, Copy, Debug, Serialize)]
#[serde(tag = "shape", rename_all = "lowercase")]
pub enum ShapeOut {
    Rectangle {
        width: f64,
        height: f64,
    },
    Hexagon {
        diagonal: f64,
    },
    Disk {
        diameter: f64,
    },
    /// An imported mesh (`sheet.mesh`): its bounding-box extents (m).
    Mesh {
        width: f64,
        height: f64,
        depth: f64,
    },
}

impl ShapeOut {
    /// The lattice outline; `None` for an imported mesh.
    pub fn shape(&self) -> Option<Shape> {
        match *self {
            ShapeOut::Rectangle { width, height } => Some(Shape::Rectangle { width, height }),
            ShapeOut::Hexagon { diagonal } => Some(Shape::Hexagon { diagonal }),
            ShapeOut::Disk { diameter } => Some(Shape::Disk { diameter }),
            ShapeOut::Mesh { .. } => None,
        }
    }

    /// The x extent (m): of the lattice outline, or the mesh's bounding box.
    pub fn width(&self) -> f64 {
        match *self {
            ShapeOut::Mesh { width, .. } => width,
            _ => self.shape().map(|s| s.width()).unwrap_or(f64::NAN),
        }
    }
}

/// Keys of `[sheet]` that describe a generated lattice and so exclude `sheet.mesh`.
fn lattice_keys(s: &Sheet) -> Vec<&'static str> {
    let mut v = Vec::new();
    for (k, set) in [
        ("sheet.shape", !s.shape.is_empty()),
        ("sheet.width", s.width.is_some()),
        ("sheet.height", s.height.is_some()),
        ("sheet.side", s.side.is_some()),
        ("sheet.diagonal", s.diagonal.is_some()),
        ("sheet.diameter", s.diameter.is_some()),
        ("sheet.nodes_across", s.nodes_across.is_some()),
        ("sheet.lattice_constant", s.lattice_constant.is_some()),
        ("sheet.orientation", s.orientation != 0.0),
        ("sheet.fold", s.fold.is_some()),
    ] {
        if set {
            v.push(k);
        }
    }
    v
}

/// Read and check `sheet.mesh` (`p` as given, relative to `base`): the
/// importer's checks (manifold, consistent orientation, no duplicate or
/// degenerate triangles), then a simulable topology.
fn read_sheet_mesh(p: &str, base: Option<&std::path::Path>) -> Result<(SheetMesh, MeshOut), ConfigError> {
    let key = "sheet.mesh";
    let shown = format!("\"{p}\"");
    if p.trim().is_empty() {
        return Err(invalid(key, shown, "a path to an OBJ, STL, VTK or VTU triangle mesh"));
    }
    let given = std::path::PathBuf::from(p);
    let path = match base {
        Some(b) if given.is_relative() => b.join(&given),
        _ => given,
    };
    let Some(format) = crate::mesh::import::Format::from_path(&path) else {
        return Err(invalid(
            key,
            shown,
            "the file name must end in .obj, .stl, .vtk or .vtu (the format is taken from it)",
        ));
    };
    let bytes = std::fs::read(&path).map_err(|e| {
        invalid(
            key,
            &shown,
            format!(
                "cannot read {} (relative paths are from the config file's folder): {e}",
                path.display()
            ),
        )
    })?;
    let imp = crate::mesh::import::parse(&bytes, format, &Default::default())
        .map_err(|e| invalid(key, &shown, format!("{} refused: {e}", path.display())))?;
    let x0: Vec<glam::DVec3> = imp.mesh.positions.iter().map(|q| glam::DVec3::from_array(*q)).collect();
    let triangles = imp.mesh.triangles.clone();
    let topo = crate::topology::Topology::build(x0.len(), &triangles).map_err(|e| {
        invalid(
            key,
            &shown,
            format!("{} cannot be simulated as a sheet: {e}", path.display()),
        )
    })?;
    let q = imp.mesh.quality();
    let max_degree = (0..topo.nodes).map(|i| topo.degree(i)).max().unwrap_or(0);
    let max_rest_angle = crate::forces::rest_hinges::RestHinges::new(&topo, &x0, 1.0).max_rest_angle();
    let node_areas = crate::setup::node_areas(&x0, &triangles);
    let (min_node_area, max_node_area) = node_areas
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, u), &a| (l.min(a), u.max(a)));
    let source = std::fs::canonicalize(&path).unwrap_or(path);
    let out = MeshOut {
        file: p.to_string(),
        source: source.display().to_string(),
        format: format.to_string(),
        file_digest: format!("{:016x}", crate::checkpoint::fnv1a(&bytes)),
        min_edge: q.min_edge,
        mean_edge: q.mean_edge,
        max_edge: q.max_edge,
        max_degree,
        min_node_area,
        max_node_area,
        boundary_loops: imp.report.boundary_loops,
        components: imp.report.components,
        max_rest_angle,
    };
    Ok((
        SheetMesh {
            source,
            format,
            bytes,
            x0,
            triangles,
        },
        out,
    ))
}

/// A validated [`Fold`] with its defaults filled in.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct FoldOut {
    pub at: f64,
    pub separation: f64,
    pub loop_radius: f64,
}

/// Read `sheet.initial_state`: a checkpoint file, or a run folder holding
/// `checkpoint.bin`. Returns the absolute path and the checkpoint.
fn read_initial_state(p: &str) -> Result<(String, crate::checkpoint::Checkpoint), ConfigError> {
    let key = "sheet.initial_state";
    let shown = format!("\"{p}\"");
    if p.trim().is_empty() {
        return Err(invalid(
            key,
            shown,
            "a path to a checkpoint.bin or to the run folder holding one",
        ));
    }
    let mut path = std::path::PathBuf::from(p);
    if path.is_dir() {
        path = path.join("checkpoint.bin");
    }
    if !path.is_file() {
        return Err(invalid(
            key,
            shown,
            format!(
                "no such file {}: give a run's checkpoint.bin or the run folder holding it",
                path.display()
            ),
        ));
    }
    let ck = crate::checkpoint::Checkpoint::read(&path).map_err(|e| invalid(key, &shown, e.to_string()))?;
    if ck.v.len() != ck.x.len() || ck.x.iter().chain(&ck.v).any(|p| !p.is_finite()) {
        return Err(invalid(
            key,
            shown,
            "the state's positions or velocities are not finite",
        ));
    }
    let abs = std::fs::canonicalize(&path).unwrap_or(path);
    Ok((abs.display().to_string(), ck))
}

fn validate_fold(f: &Fold, h: f64) -> Result<FoldOut, ConfigError> {
    if !(f.at.is_finite() && f.at > 0.0 && f.at < 1.0) {
        return Err(invalid(
            "sheet.fold.at",
            f.at,
            "must be a fraction of the sheet's x extent in (0, 1)",
        ));
    }
    let separation = opt_positive("sheet.fold.separation", f.separation)?.unwrap_or(h);
    let loop_radius = opt_positive("sheet.fold.loop_radius", f.loop_radius)?.unwrap_or(2.0 * h);
    if loop_radius <= 0.5 * separation {
        return Err(invalid(
            "sheet.fold.loop_radius",
            loop_radius,
            format!("must exceed separation/2 = {:.4e} m", 0.5 * separation),
        ));
    }
    Ok(FoldOut {
        at: f.at,
        separation,
        loop_radius,
    })
}

/// Largest shell displacement per step allowed, in units of h.
pub const MAX_SHRINK_PER_STEP: f64 = 0.01;

fn positive(key: &str, v: f64) -> Result<f64, ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(key, v, "must be a finite number > 0"))
    }
}

fn opt_positive(key: &str, v: Option<f64>) -> Result<Option<f64>, ConfigError> {
    v.map(|x| positive(key, x)).transpose()
}

impl Config {
    pub fn from_toml(text: &str) -> Result<Config, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))
    }

    pub fn from_file(path: &std::path::Path) -> Result<Config, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|err| ConfigError::Io {
            path: path.display().to_string(),
            err,
        })?;
        let mut cfg = Config::from_toml(&text)?;
        cfg.base_dir = Some(match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => std::path::PathBuf::from("."),
        });
        Ok(cfg)
    }

    /// Validate and compute every derived quantity. Nothing is written.
    pub fn derive(&self) -> Result<Derived, ConfigError> {
        let mut warnings = Vec::new();
        let m = &self.material;
        let y = positive("material.youngs_modulus", m.youngs_modulus)?;
        let h = positive("material.thickness", m.thickness)?;
        let rho = positive("material.density", m.density)?;
        let is_beam = self.model.kind == "beam";
        if is_beam
            && let Some(nu) = m.poisson_ratio
            && !(nu.is_finite() && nu > -1.0 && nu < 0.5)
        {
            return Err(invalid(
                "material.poisson_ratio",
                nu,
                "the beam model takes a Poisson ratio in (−1, 0.5)",
            ));
        }
        let poisson = m.poisson_ratio.unwrap_or(1.0 / 3.0);
        if !is_beam
            && let Some(nu) = m.poisson_ratio
            && (nu - 1.0 / 3.0).abs() > 1e-6
        {
            return Err(invalid(
                "material.poisson_ratio",
                nu,
                "the Seung lattice model has Poisson ratio exactly 1/3; remove the key or set 0.3333333333",
            ));
        }
        // Sheet: a generated lattice, or an imported mesh (sheet.mesh).
        let s = &self.sheet;
        let continuum = match s.elasticity.as_deref() {
            None | Some("lattice") => false,
            Some("continuum") => {
                if s.mesh.is_none() {
                    return Err(invalid(
                        "sheet.elasticity",
                        "continuum",
                        "\"continuum\" is for an imported mesh (sheet.mesh); a generated lattice is equilateral and \
                         uses the lattice's constants (remove the key or set \"lattice\")",
                    ));
                }
                if is_beam {
                    return Err(invalid(
                        "sheet.elasticity",
                        "continuum",
                        "the beam model has its own elements; \"continuum\" is for the Seung model (model.kind = \
                         \"seung\")",
                    ));
                }
                true
            }
            Some(other) => {
                return Err(invalid(
                    "sheet.elasticity",
                    other,
                    "\"lattice\" (the default) or \"continuum\"",
                ));
            }
        };
        let lumped = match s.masses.as_deref() {
            None => s.mesh.is_some() && !is_beam,
            Some("uniform") => false,
            Some("lumped") if is_beam => {
                return Err(invalid(
                    "sheet.masses",
                    "lumped",
                    "the beam model keeps one mass and inertia per node; \"lumped\" is for the Seung model (remove the key or set \"uniform\")",
                ));
            }
            Some("lumped") => true,
            Some(other) => return Err(invalid("sheet.masses", other, "\"uniform\" or \"lumped\"")),
        };
        let mut sheet_mesh = None;
        let mut mesh_out = None;
        // A generated lattice with lumped masses: its nodes, topology and
        // node areas, for the lightest node and the per-node time-step bound.
        let mut lattice_sheet: Option<(Vec<glam::DVec3>, crate::topology::Topology, Vec<f64>)> = None;
        let (shape, a, width, nodes, ntri, nedges, nhinges, area, enclosing_r, exact_count) = if let Some(mp) = &s.mesh
        {
            if let Some(k) = lattice_keys(s).first() {
                return Err(invalid(
                    k,
                    format!("set with sheet.mesh = \"{mp}\""),
                    "an imported mesh is the whole sheet: with sheet.mesh only sheet.perturbation, sheet.seed, \
                     sheet.initial_state, sheet.elasticity and sheet.masses are allowed (remove the lattice keys shape, its sizes, nodes_across, \
                     lattice_constant, orientation and fold)",
                ));
            }
            let (m, out) = read_sheet_mesh(mp, self.base_dir.as_deref())?;
            let topo = crate::topology::Topology::build(m.x0.len(), &m.triangles).expect("checked");
            let (lo, hi) = m.x0.iter().fold(
                (glam::DVec3::splat(f64::INFINITY), glam::DVec3::splat(f64::NEG_INFINITY)),
                |(l, u), p| (l.min(*p), u.max(*p)),
            );
            let ext = hi - lo;
            let centroid = m.x0.iter().copied().sum::<glam::DVec3>() / m.x0.len() as f64;
            let r = m.x0.iter().map(|p| (*p - centroid).length()).fold(0.0, f64::max);
            let area = crate::mesh::Mesh {
                positions: m.x0.iter().map(|p| p.to_array()).collect(),
                triangles: m.triangles.clone(),
            }
            .area();
            let counts = (m.x0.len(), m.triangles.len(), topo.edges.len(), topo.hinges.len());
            let a = out.mean_edge;
            sheet_mesh = Some(std::sync::Arc::new(m));
            mesh_out = Some(out);
            (
                ShapeOut::Mesh {
                    width: ext.x,
                    height: ext.y,
                    depth: ext.z,
                },
                a,
                ext.x.max(ext.y).max(ext.z),
                counts.0,
                counts.1,
                counts.2,
                counts.3,
                area,
                r,
                true,
            )
        } else {
            if s.shape.is_empty() {
                return Err(invalid(
                    "sheet.shape",
                    "(missing)",
                    "give sheet.shape (\"rectangle\", \"square\", \"hexagon\", \"disk\") with its size, or sheet.mesh (an imported triangle mesh)",
                ));
            }
            let given: Vec<(&str, Option<f64>)> = vec![
                ("width", s.width),
                ("height", s.height),
                ("side", s.side),
                ("diagonal", s.diagonal),
                ("diameter", s.diameter),
            ];
            let (needs, shape): (&[&str], Option<ShapeOut>) = match s.shape.as_str() {
                "rectangle" => (&["width", "height"], None),
                "square" => (&["side"], None),
                "hexagon" => (&["diagonal"], None),
                "disk" => (&["diameter"], None),
                other => {
                    return Err(invalid(
                        "sheet.shape",
                        format!("\"{other}\""),
                        "one of \"rectangle\", \"square\", \"hexagon\", \"disk\"",
                    ));
                }
            };
            for (k, v) in &given {
                let key = format!("sheet.{k}");
                if needs.contains(k) {
                    match v {
                        None => {
                            return Err(invalid(
                                &key,
                                "(missing)",
                                format!("shape \"{}\" needs sheet.{}", s.shape, needs.join(" and sheet.")),
                            ));
                        }
                        Some(x) => {
                            positive(&key, *x)?;
                        }
                    }
                } else if let Some(x) = v {
                    return Err(invalid(
                        &key,
                        x,
                        format!(
                            "not used by shape \"{}\", which takes sheet.{}",
                            s.shape,
                            needs.join(" and sheet.")
                        ),
                    ));
                }
            }
            let shape = shape.unwrap_or(match s.shape.as_str() {
                "rectangle" => ShapeOut::Rectangle {
                    width: s.width.unwrap(),
                    height: s.height.unwrap(),
                },
                "square" => ShapeOut::Rectangle {
                    width: s.side.unwrap(),
                    height: s.side.unwrap(),
                },
                "hexagon" => ShapeOut::Hexagon {
                    diagonal: s.diagonal.unwrap(),
                },
                _ => ShapeOut::Disk {
                    diameter: s.diameter.unwrap(),
                },
            });
            let width = shape.width();
            let a = match (s.nodes_across, s.lattice_constant) {
                (Some(_), Some(_)) => {
                    return Err(invalid(
                        "sheet.lattice_constant",
                        s.lattice_constant.unwrap(),
                        "give either sheet.nodes_across or sheet.lattice_constant, not both",
                    ));
                }
                (None, None) => {
                    return Err(invalid(
                        "sheet.nodes_across",
                        "(missing)",
                        "give sheet.nodes_across (≥ 3) or sheet.lattice_constant (m)",
                    ));
                }
                (Some(n), None) => {
                    if n < 3 {
                        return Err(invalid(
                            "sheet.nodes_across",
                            n,
                            "must be at least 3 nodes across the sheet",
                        ));
                    }
                    if n > 100_000 {
                        return Err(invalid(
                            "sheet.nodes_across",
                            n,
                            "at most 100000 (that is already ~10¹⁰ nodes)",
                        ));
                    }
                    width / (n - 1) as f64
                }
                (None, Some(a)) => {
                    let a = positive("sheet.lattice_constant", a)?;
                    if width / a < 2.0 {
                        return Err(invalid(
                            "sheet.lattice_constant",
                            a,
                            format!(
                                "must give at least 3 nodes across the sheet: at most {:.4e} m",
                                width / 2.0
                            ),
                        ));
                    }
                    if width / a > 1e5 {
                        return Err(invalid(
                            "sheet.lattice_constant",
                            a,
                            "too small: more than 100000 nodes across",
                        ));
                    }
                    a
                }
            };
            if !s.orientation.is_finite() {
                return Err(invalid(
                    "sheet.orientation",
                    s.orientation,
                    "must be a finite angle in degrees",
                ));
            }
            // Node count without building the mesh: area over area per node.
            let est_nodes = (shape.shape().unwrap().area() / (3f64.sqrt() / 2.0 * a * a)).ceil();
            if est_nodes > 2e8 {
                return Err(invalid(
                    "sheet.nodes_across",
                    format!("{est_nodes:.3e} nodes"),
                    "at most 2·10⁸ nodes",
                ));
            }
            // Build the mesh to count exactly, unless it is very large (then
            // estimate from the area: N ≈ A / (√3a²/2), 2N triangles, 3N edges).
            let (nodes, ntri, nedges, nhinges, area, enclosing_r) = if est_nodes <= 4e6 {
                let mesh = crate::lattice::generate(shape.shape().unwrap(), a, s.orientation.to_radians());
                if mesh.triangles.is_empty() {
                    return Err(invalid(
                        "sheet.nodes_across",
                        "",
                        "the sheet has no triangles at this resolution",
                    ));
                }
                let topo = crate::topology::Topology::build(mesh.node_count(), &mesh.triangles)
                    .map_err(|e| invalid("sheet", "", e.to_string()))?;
                let r = mesh.reference.iter().map(|p| p.length()).fold(0.0, f64::max);
                // Lumped masses: the time step is bounded node by node.
                let counts = (
                    mesh.node_count(),
                    mesh.triangles.len(),
                    topo.edges.len(),
                    topo.hinges.len(),
                    mesh.area(),
                    r,
                );
                if lumped {
                    let areas = crate::setup::node_areas(&mesh.reference, &topo.triangles);
                    lattice_sheet = Some((mesh.reference, topo, areas));
                }
                counts
            } else {
                warnings.push(format!(
                    "{est_nodes:.3e} nodes: node, edge and triangle counts are estimates"
                ));
                let n = est_nodes as usize;
                let r = match shape {
                    ShapeOut::Rectangle { width, height } => 0.5 * width.hypot(height),
                    ShapeOut::Hexagon { diagonal } => 0.5 * diagonal,
                    ShapeOut::Disk { diameter } => 0.5 * diameter,
                    ShapeOut::Mesh { .. } => unreachable!("a lattice outline"),
                };
                (n, 2 * n, 3 * n, 3 * n, shape.shape().unwrap().area(), r)
            };
            let exact_count = est_nodes <= 4e6;
            (
                shape,
                a,
                width,
                nodes,
                ntri,
                nedges,
                nhinges,
                area,
                enclosing_r,
                exact_count,
            )
        };
        let perturbation = match s.perturbation {
            None => 0.01 * a,
            Some(p) if p.is_finite() && p >= 0.0 && p <= width => p,
            Some(p) => {
                return Err(invalid(
                    "sheet.perturbation",
                    p,
                    "must be ≥ 0 and smaller than the sheet (m)",
                ));
            }
        };
        let fold = match &s.fold {
            None => None,
            Some(f) => Some(validate_fold(f, h)?),
        };
        // Initial state (sheet.initial_state): read and checked against this
        // sheet now, so that a bad path or another sheet's state is refused
        // before anything is written.
        let (initial_state_path, initial_state) = match &s.initial_state {
            None => (None, None),
            Some(p) => {
                let (path, ck) = read_initial_state(p)?;
                if fold.is_some() {
                    return Err(invalid(
                        "sheet.initial_state",
                        format!("\"{p}\""),
                        "sheet.fold and sheet.initial_state exclude each other (the state sets the positions)",
                    ));
                }
                if exact_count && ck.x.len() != nodes {
                    return Err(invalid(
                        "sheet.initial_state",
                        format!("\"{p}\""),
                        format!(
                            "the state has {} nodes, the sheet of this config {nodes}: it must come from a run of the same sheet (shape, size, lattice constant, orientation; or the same sheet.mesh)",
                            ck.x.len()
                        ),
                    ));
                }
                if ck.beam_q.is_empty() == is_beam {
                    return Err(invalid(
                        "sheet.initial_state",
                        format!("\"{p}\""),
                        format!(
                            "the state is of a {} sheet, this config's model.kind is \"{}\"",
                            if is_beam { "Seung" } else { "beam" },
                            self.model.kind
                        ),
                    ));
                }
                (Some(path), Some(std::sync::Arc::new(ck)))
            }
        };
        // Model constants.
        if self.model.kind != "seung" && !is_beam {
            return Err(invalid(
                "model.kind",
                format!("\"{}\"", self.model.kind),
                "one of \"seung\", \"beam\"",
            ));
        }
        let beam_only = [
            ("model.section", self.model.section.is_some()),
            ("model.yield_stress", self.model.yield_stress.is_some()),
            ("model.damping_ratio", self.model.damping_ratio.is_some()),
        ];
        let seung_only = [
            ("model.spring_constant", self.model.spring_constant.is_some()),
            ("model.hinge_constant", self.model.hinge_constant.is_some()),
        ];
        if !is_beam && let Some((key, _)) = beam_only.iter().find(|(_, set)| *set) {
            return Err(invalid(
                key,
                format!("set with model.kind = \"{}\"", self.model.kind),
                "model.section, model.yield_stress and model.damping_ratio need model.kind = \"beam\"",
            ));
        }
        if is_beam && let Some((key, _)) = seung_only.iter().find(|(_, set)| *set) {
            return Err(invalid(
                key,
                "set with model.kind = \"beam\"",
                "model.spring_constant and model.hinge_constant are Seung-model overrides (model.kind = \"seung\")",
            ));
        }
        let section_name = if is_beam {
            let name = self.model.section.clone().unwrap_or_else(|| "isotropic_plate".into());
            if crate::forces::beam::section_by_name(&name, a, h).is_none() {
                return Err(invalid(
                    "model.section",
                    format!("\"{name}\""),
                    "one of \"isotropic_plate\" (default), \"plate_calibrated\", \"thesis\"",
                ));
            }
            Some(name)
        } else {
            None
        };
        let yield_stress = opt_positive("model.yield_stress", self.model.yield_stress)?;
        let beam_zeta = match self.model.damping_ratio {
            None => 0.0,
            Some(z) if z.is_finite() && z >= 0.0 => z,
            Some(z) => return Err(invalid("model.damping_ratio", z, "must be a finite ratio ≥ 0")),
        };
        let k = opt_positive("model.spring_constant", self.model.spring_constant)?.unwrap_or(3f64.sqrt() / 2.0 * y * h);
        let kappa_mat = y * h * h * h / (12.0 * (1.0 - 1.0 / 9.0));
        let kh =
            opt_positive("model.hinge_constant", self.model.hinge_constant)?.unwrap_or(2.0 * kappa_mat / 3f64.sqrt());
        let kappa = 3f64.sqrt() / 2.0 * kh;
        let h_model = 2.0 * 2f64.sqrt() * (kh / k).sqrt();
        if self.model.spring_constant.is_some() || self.model.hinge_constant.is_some() {
            warnings.push(format!(
                "model constants overridden: the lattice now represents Y h = {:.4e} N/m, h = {:.4e} m, κ = {:.4e} J",
                2.0 * k / 3f64.sqrt(),
                h_model,
                kappa
            ));
        }
        let mass = rho * h * area / nodes as f64;
        // Lumped masses (`sheet.masses`): the lightest node bounds the
        // time step.
        let min_mass = match &mesh_out {
            Some(m) if lumped => rho * h * m.min_node_area,
            // A generated lattice: its lightest node; beyond 4·10⁶ nodes
            // (not generated here) a corner node of a single triangle, a
            // third of √3/4 a² (a sixth of an interior node's).
            None if lumped => match &lattice_sheet {
                Some((_, _, areas)) => rho * h * areas.iter().copied().fold(f64::INFINITY, f64::min),
                None => rho * h * 3f64.sqrt() / 12.0 * a * a,
            },
            _ => mass,
        };
        // Contacts.
        let ct = &self.contacts;
        let triangle_only = [
            ("contacts.modulus", ct.modulus.is_some()),
            ("contacts.adhesion", ct.adhesion.is_some()),
            ("contacts.friction", ct.friction.is_some()),
        ];
        if ct.kind != "triangles"
            && let Some((key, _)) = triangle_only.iter().find(|(_, set)| *set)
        {
            return Err(invalid(
                key,
                format!("set with contacts.kind = \"{}\"", ct.kind),
                "contacts.modulus, contacts.adhesion and contacts.friction need kind = \"triangles\"",
            ));
        }
        let (mut c_modulus, mut c_adhesion, mut c_friction) = (0.0, 0.0, 0.0);
        let (kc, skin, kc_node) = match ct.kind.as_str() {
            "triangles" => {
                c_modulus = opt_positive("contacts.modulus", ct.modulus)?.unwrap_or(y);
                let ke = opt_positive("contacts.stiffness", ct.stiffness)?.unwrap_or(y * a * a / h);
                let skin = opt_positive("contacts.skin", ct.skin)?.unwrap_or(h / 3.0);
                if skin > 5.0 * h {
                    return Err(invalid(
                        "contacts.skin",
                        skin,
                        format!("at most 5 h = {:.4e} m", 5.0 * h),
                    ));
                }
                if let Some(w) = ct.adhesion {
                    if !(w.is_finite() && w >= 0.0) {
                        return Err(invalid("contacts.adhesion", w, "must be a finite number ≥ 0 (J/m²)"));
                    }
                    c_adhesion = w;
                }
                if let Some(mu) = ct.friction {
                    if !(mu.is_finite() && (0.0..=10.0).contains(&mu)) {
                        return Err(invalid("contacts.friction", mu, "must be a number in [0, 10]"));
                    }
                    c_friction = mu;
                }
                if let Some(m) = &mesh_out
                    && m.min_edge < h
                {
                    return Err(invalid(
                        "sheet.mesh",
                        format!("\"{}\"", m.file),
                        format!(
                            "the shortest edge of the mesh, {:.4e} m, is below the thickness h = {h:.4e} m: with \
                             triangle contacts every edge must be at least h (a finer mesh's own neighbouring \
                             triangles lie within h and would repel); coarsen the mesh or use contacts.kind = \
                             \"spheres\" or \"none\"",
                            m.min_edge
                        ),
                    ));
                }
                if mesh_out.is_none() && a < 0.6 * h {
                    return Err(invalid(
                        "sheet.lattice_constant",
                        format!("{a:.4e} m (a/h = {:.3})", a / h),
                        format!(
                            "with triangle contacts, a ≥ 0.6 h = {:.4e} m: on a finer lattice a flat sheet's own \
                             next-nearest triangles lie closer than h and would repel (use fewer nodes or kind = \"spheres\")",
                            0.6 * h
                        ),
                    ));
                }
                if a > 4.0 * h {
                    warnings.push(format!(
                        "lattice constant a = {a:.4e} m is more than 4 h = {:.4e} m: with triangle contacts \
                         a sharp fold can be thinner than the lattice resolves",
                        4.0 * h
                    ));
                }
                // A node pressed between two layers: two faces of weight A/2
                // and its share as a triangle corner; plus a few barriers.
                let area_node = 3f64.sqrt() / 2.0 * a * a;
                (ke, skin, 2.0 * area_node * c_modulus / h + 2.0 * ke)
            }
            "spheres" => {
                let kc = opt_positive("contacts.stiffness", ct.stiffness)?.unwrap_or(y * h);
                let skin = opt_positive("contacts.skin", ct.skin)?.unwrap_or(0.5 * a);
                if skin > 5.0 * a {
                    return Err(invalid(
                        "contacts.skin",
                        skin,
                        format!("at most 5 a = {:.4e} m", 5.0 * a),
                    ));
                }
                if (a - h).abs() > 0.05 * h {
                    warnings.push(format!(
                        "node-sphere contacts make the sheet effectively a = {a:.4e} m thick, but h = {h:.4e} m; \
                         with spheres, a lattice constant equal to h is consistent (thesis §3.3)"
                    ));
                }
                (kc, skin, 6.0 * kc)
            }
            "none" => {
                if ct.stiffness.is_some() || ct.skin.is_some() {
                    return Err(invalid(
                        "contacts.kind",
                        "\"none\"",
                        "contacts.stiffness and contacts.skin need kind = \"triangles\" or \"spheres\"",
                    ));
                }
                (0.0, 0.0, 0.0)
            }
            other => {
                return Err(invalid(
                    "contacts.kind",
                    format!("\"{other}\""),
                    "one of \"triangles\", \"spheres\", \"none\"",
                ));
            }
        };
        // Confinement.
        let c = &self.confinement;
        let enclosing = enclosing_r + perturbation + 0.5 * h;
        let (kw, r0, speed) = match c.kind.as_str() {
            "sphere" => {
                let kw = opt_positive("confinement.stiffness", c.stiffness)?.unwrap_or(y * h);
                let r0 = opt_positive("confinement.initial_radius", c.initial_radius)?.unwrap_or(enclosing);
                let speed = match c.shrink_speed {
                    None => {
                        return Err(invalid(
                            "confinement.shrink_speed",
                            "(missing)",
                            "the sphere needs a shrink speed −dR/dt in m/s",
                        ));
                    }
                    Some(v) => positive("confinement.shrink_speed", v)?,
                };
                if c.stop_radius_ratio.is_none()
                    && c.stop_volume_fraction.is_none()
                    && c.stop_force.is_none()
                    && self.run.max_steps.is_none()
                {
                    return Err(invalid(
                        "confinement.stop_radius_ratio",
                        "(missing)",
                        "give at least one of confinement.stop_radius_ratio, stop_volume_fraction, stop_force or run.max_steps",
                    ));
                }
                (kw, r0, speed)
            }
            "none" => {
                if self.run.max_steps.is_none() {
                    return Err(invalid(
                        "run.max_steps",
                        "(missing)",
                        "without a confinement the run needs run.max_steps",
                    ));
                }
                (0.0, enclosing, 0.0)
            }
            other => {
                return Err(invalid(
                    "confinement.kind",
                    format!("\"{other}\""),
                    "one of \"sphere\", \"none\"",
                ));
            }
        };
        // A sphere starts at the initial state's shell, if it had one.
        let start_radius = match (&initial_state, c.kind.as_str()) {
            (Some(ck), "sphere") if !ck.confinement.is_empty() => {
                let r = if ck.confinement.len() == 5 {
                    ck.confinement[3]
                } else {
                    f64::NAN
                };
                if !(r.is_finite() && r > 0.0) {
                    return Err(invalid(
                        "sheet.initial_state",
                        format!("\"{}\"", s.initial_state.as_deref().unwrap_or("")),
                        "the state's confinement is not a spherical shell",
                    ));
                }
                r
            }
            _ => r0,
        };
        if let Some(rr) = c.stop_radius_ratio
            && !(rr.is_finite() && rr > 0.0 && rr < 1.0)
        {
            return Err(invalid(
                "confinement.stop_radius_ratio",
                rr,
                "must be between 0 and 1 (exclusive)",
            ));
        }
        if let Some(phi) = c.stop_volume_fraction
            && !(phi.is_finite() && phi > 0.0 && phi < 1.0)
        {
            return Err(invalid(
                "confinement.stop_volume_fraction",
                phi,
                "must be between 0 and 1 (exclusive)",
            ));
        }
        opt_positive("confinement.stop_force", c.stop_force)?;
        // Bath temperatures (J), parsed once: (start, end); "… kappa" is in
        // units of the sheet's bending modulus (a beam sheet's lattice one).
        let kappa_t = match &section_name {
            Some(name) => crate::forces::beam::section_by_name(name, a, h)
                .unwrap()
                .lattice_bending_modulus(a, y, poisson),
            None => kappa,
        };
        let bath = match &self.thermostat {
            Some(t) => {
                let a = t.temperature.joules("thermostat.temperature", kappa_t)?;
                let b = match &t.temperature_end {
                    Some(e) => e.joules("thermostat.temperature_end", kappa_t)?,
                    None => a,
                };
                Some((a, b))
            }
            None => None,
        };
        let kt_max = bath.map(|(a, b)| a.max(b)).unwrap_or(0.0);
        // A heated sheet against the default wall: a node's thermal
        // penetration √(k_B T/k_w) is kept at 0.1 h or less (k_w ≥ 100 k_B T/h²);
        // at Y h alone it is 0.31 h at T = κ, and 1 h excursions (the escape
        // check) happen in long holds of a thousand nodes.
        let kw = if c.kind == "sphere" && c.stiffness.is_none() {
            kw.max(100.0 * kt_max / (h * h))
        } else {
            kw
        };
        // Time step from the stiffest terms: ω² ≤ (6k + 64K/a² + 6k_c + k_w)/m
        // (springs: exact maximum of the triangular lattice; hinges: bound
        // from an alternating out-of-plane mode; contacts: six neighbours).
        // Beams: the kernel's Gershgorin bound on an interior node (a small
        // hexagonal patch has the same interior rows as any sheet).
        let mut beam_rate = 0.0;
        // An imported mesh: the beams' bound on the mesh itself (every node),
        // the Seung bound with its largest node degree and shortest edge.
        let (omega, inertia, kappa) = if let Some(name) = &section_name {
            let sec = crate::forces::beam::section_by_name(name, a, h).unwrap();
            let p = crate::forces::beam::params(a, h, y, poisson, sec, yield_stress, mass);
            let mut term = match &sheet_mesh {
                Some(m) => {
                    let topo = crate::topology::Topology::build(m.x0.len(), &m.triangles).expect("checked");
                    crate::forces::beam::BeamTerm::new(&m.x0, &topo.triangles, &topo.edges, p)
                }
                None => {
                    let patch = crate::beam::lattice::hexagon(3, a);
                    let x: Vec<glam::DVec3> = patch.x.iter().map(|p| glam::DVec3::from_array(*p)).collect();
                    crate::forces::beam::BeamTerm::new(&x, &[], &patch.edges, p)
                }
            };
            term.set_damping_ratio(beam_zeta);
            beam_rate = term.max_damping_rate();
            let wb = 2.0 / term.stable_time_step();
            let kappa_b = sec.lattice_bending_modulus(a, y, poisson);
            ((wb * wb + (kc_node + kw) / mass).sqrt(), term.inertia, kappa_b)
        } else if lumped {
            // Lumped masses: the bound node by node
            // (`setup::node_frequency_bound`), on the mesh or the generated
            // lattice; beyond 4·10⁶ nodes (not generated here) a lattice's
            // worst node, a corner of one triangle (d = 2, m/6).
            let bound = |topo: &crate::topology::Topology, x0: &[glam::DVec3], areas: &[f64]| {
                let masses: Vec<f64> = areas.iter().map(|&area| rho * h * area).collect();
                // With the element bounds of the membrane and of the
                // bending where they are tighter (`setup::parts_frequency_bound`).
                let (stretch, stretch_elem, hinge, hinge_elem) = if continuum {
                    let membrane = crate::forces::membrane::Membrane::new(topo, x0, 2.0 * k / 3f64.sqrt(), poisson);
                    let plate = crate::forces::plate::PlateBending::new(topo, x0, kappa, poisson);
                    let kh_plate = plate.node_hinge_constants(topo.nodes);
                    (
                        membrane.node_stiffness(topo.nodes),
                        Some(membrane.element_frequency_bound(&masses)),
                        kh_plate.iter().map(|&p| kh.max(p)).collect(),
                        plate.element_frequency_bound(x0, kh, &masses),
                    )
                } else {
                    let hinges: Vec<_> = (0..topo.hinges.len())
                        .map(|h| crate::forces::rest_hinges::single_hinge(h, kh))
                        .collect();
                    (
                        (0..topo.nodes).map(|i| k * topo.degree(i) as f64).collect(),
                        None,
                        vec![kh; topo.nodes],
                        crate::forces::rest_hinges::hinge_elements_frequency_bound(&topo.hinges, x0, &hinges, &masses),
                    )
                };
                crate::setup::parts_frequency_bound(
                    topo,
                    x0,
                    &masses,
                    (&stretch, stretch_elem),
                    (&hinge, hinge_elem),
                    kc_node + kw,
                )
            };
            let w2 = match (&sheet_mesh, &lattice_sheet) {
                (Some(sm), _) => bound(
                    &crate::topology::Topology::build(sm.x0.len(), &sm.triangles).expect("checked"),
                    &sm.x0,
                    &crate::setup::node_areas(&sm.x0, &sm.triangles),
                ),
                (None, Some((x0, topo, areas))) => bound(topo, x0, areas),
                (None, None) => (2.0 * (6.0 * k + hinge_stiffness_bound(kh, 1.0, a)) + 6.0 * (kc_node + kw)) / mass,
            };
            (w2.sqrt(), 0.0, kappa)
        } else if let Some(m) = &mesh_out {
            let deg = m.max_degree.max(6) as f64 / 6.0;
            // Springs: 6k per six neighbours; the continuum membrane: its
            // block-Gershgorin bound on the mesh itself.
            // Plate bending: its largest effective hinge constant in
            // place of K (the hinge bound's form).
            // Each part the smaller of its row bound and its element bound
            // (every node at min_mass), plus the contacts and walls (as in
            // `setup::parts_frequency_bound`).
            let (stretch, kh_eff, mem_elem, bend_elem) = match &sheet_mesh {
                Some(sm) => {
                    let topo = crate::topology::Topology::build(sm.x0.len(), &sm.triangles).expect("checked");
                    let masses = vec![min_mass; sm.x0.len()];
                    if continuum {
                        let membrane =
                            crate::forces::membrane::Membrane::new(&topo, &sm.x0, 2.0 * k / 3f64.sqrt(), poisson);
                        let plate = crate::forces::plate::PlateBending::new(&topo, &sm.x0, kappa, poisson);
                        (
                            membrane.max_node_stiffness(sm.x0.len()),
                            kh.max(plate.max_hinge_constant()),
                            Some(membrane.element_frequency_bound(&masses)),
                            plate.element_frequency_bound(&sm.x0, kh, &masses),
                        )
                    } else {
                        let hinges: Vec<_> = (0..topo.hinges.len())
                            .map(|h| crate::forces::rest_hinges::single_hinge(h, kh))
                            .collect();
                        let bend = crate::forces::rest_hinges::hinge_elements_frequency_bound(
                            &topo.hinges,
                            &sm.x0,
                            &hinges,
                            &masses,
                        );
                        (6.0 * k * deg, kh, None, bend)
                    }
                }
                None => (6.0 * k * deg, kh, None, None),
            };
            let min_some = |a: f64, b: Option<f64>| b.map_or(a, |b| a.min(b));
            let w2 = min_some(stretch / min_mass, mem_elem)
                + min_some(hinge_stiffness_bound(kh_eff, deg, m.min_edge) / min_mass, bend_elem)
                + (kc_node + kw) / min_mass;
            (w2.sqrt(), 0.0, kappa)
        } else {
            (
                ((6.0 * k + hinge_stiffness_bound(kh, 1.0, a) + kc_node + kw) / min_mass).sqrt(),
                0.0,
                kappa,
            )
        };
        let dt_stable = 2.0 / omega;
        let i = &self.integrator;
        if !(i.safety.is_finite() && i.safety > 0.0 && i.safety <= 1.0) {
            return Err(invalid("integrator.safety", i.safety, "must be in (0, 1]"));
        }
        // Thermal motion must stay resolved too: an 8σ thermal speed (never seen
        // in 10¹³ node-steps) may move a
        // node at most 0.1 h per step (thesis §3.5: hot runs need shorter steps).
        let dt_thermal = if kt_max > 0.0 {
            0.1 * h / (8.0 * (kt_max / min_mass).sqrt())
        } else {
            f64::INFINITY
        };
        let dt = opt_positive("integrator.time_step", i.time_step)?.unwrap_or((i.safety * dt_stable).min(dt_thermal));
        if dt > dt_stable {
            warnings.push(format!(
                "integrator.time_step = {dt:.3e} s exceeds the stability limit {dt_stable:.3e} s: the run will blow up"
            ));
        } else if dt > dt_thermal {
            warnings.push(format!(
                "integrator.time_step = {dt:.3e} s exceeds the thermal rule {dt_thermal:.3e} s (an 8σ thermal speed at the hottest bath temperature moves a node 0.1 h per step): expect rejected judged steps, the trap limit or the blow-up checks"
            ));
        }
        let viscosity = self.thermostat.as_ref().and_then(|t| t.viscosity);
        if let (Some(eta), Some(_)) = (viscosity, i.damping) {
            return Err(invalid(
                "thermostat.viscosity",
                eta,
                "give either thermostat.viscosity or integrator.damping, not both",
            ));
        }
        let damping = match (i.damping, viscosity) {
            (_, Some(eta)) => 3.0 * std::f64::consts::PI * positive("thermostat.viscosity", eta)? * a / mass,
            (None, None) => 1e-3 * (k / mass).sqrt(),
            (Some(g), None) if g.is_finite() && g >= 0.0 => g,
            (Some(g), None) => return Err(invalid("integrator.damping", g, "must be a finite rate ≥ 0 (1/s)")),
        };
        if damping * dt > 0.5 {
            return Err(invalid(
                "integrator.damping",
                damping,
                format!(
                    "γΔt must be below 0.5; at Δt = {dt:.3e} s that is γ < {:.3e} 1/s",
                    0.5 / dt
                ),
            ));
        }
        let per_step = speed * dt / h;
        if per_step > MAX_SHRINK_PER_STEP {
            return Err(invalid(
                "confinement.shrink_speed",
                speed,
                format!(
                    "the shell would move {per_step:.3e} h per step; at most {MAX_SHRINK_PER_STEP} h per step is allowed, i.e. shrink_speed ≤ {:.4e} m/s at Δt = {dt:.4e} s",
                    MAX_SHRINK_PER_STEP * h / dt
                ),
            ));
        }
        // Final radius and steps.
        let mut r_final: f64 = 0.0;
        if let Some(rr) = c.stop_radius_ratio {
            r_final = r_final.max(rr * r0);
        }
        if let Some(phi) = c.stop_volume_fraction {
            r_final = r_final.max((3.0 * area * h / (4.0 * std::f64::consts::PI * phi)).cbrt());
        }
        if r_final >= r0 && c.kind == "sphere" {
            return Err(invalid(
                "confinement.stop_volume_fraction",
                format!("R_final = {r_final:.4e} m"),
                format!("the stop is reached before the start: R0 = {r0:.4e} m"),
            ));
        }
        let mut steps = if speed > 0.0 {
            let r_end = if r_final > 0.0 {
                r_final
            } else {
                (3.0 * area * h / (4.0 * std::f64::consts::PI)).cbrt()
            };
            ((start_radius - r_end).max(0.0) / (speed * dt)).ceil() as u64
        } else {
            u64::MAX
        };
        let hold_steps = c.hold_steps.unwrap_or(0);
        if initial_state.is_some() && c.kind == "sphere" && hold_steps == 0 && start_radius <= r_final {
            return Err(invalid(
                "confinement.hold_steps",
                "(missing)",
                format!(
                    "the initial state's shell (R = {start_radius:.4e} m) is already at the final radius {r_final:.4e} m: give confinement.hold_steps to hold it"
                ),
            ));
        }
        if hold_steps > 0 {
            if c.kind != "sphere" || r_final <= 0.0 {
                return Err(invalid(
                    "confinement.hold_steps",
                    hold_steps,
                    "needs confinement.kind = \"sphere\" with stop_radius_ratio or stop_volume_fraction (the radius to hold)",
                ));
            }
            steps = steps.saturating_add(hold_steps);
        }
        if let Some(ms) = self.run.max_steps {
            if ms == 0 {
                return Err(invalid("run.max_steps", 0, "must be ≥ 1"));
            }
            steps = steps.min(ms);
        }
        let ts = match self.output.timeseries_interval {
            Some(0) => return Err(invalid("output.timeseries_interval", 0, "must be ≥ 1 step")),
            Some(n) => n,
            None => (steps / 1000).max(1),
        };
        let snap = match self.output.snapshot_interval {
            Some(0) => return Err(invalid("output.snapshot_interval", 0, "must be ≥ 1 step")),
            Some(n) => n,
            None => (steps / 20).max(1),
        };
        if self.output.checkpoint_interval == Some(0) {
            return Err(invalid("output.checkpoint_interval", 0, "must be ≥ 1 step"));
        }
        if let Some(f) = self.output.flush_seconds
            && !(f.is_finite() && f >= 0.0)
        {
            return Err(invalid(
                "output.flush_seconds",
                f,
                "must be a finite number of seconds ≥ 0 (0: at every time-series row)",
            ));
        }
        // Why heated steps could not be Metropolis-judged here, if so.
        let unjudgeable = if self.model.kind == "beam" {
            Some("the Metropolis test needs model.kind = \"seung\" (the beam sheet's rotations are not judged)")
        } else if c_friction > 0.0 {
            Some("the Metropolis test needs contacts.friction = 0 (friction is not conservative)")
        } else {
            None
        };
        let thermostat = match (&self.thermostat, bath) {
            (Some(t), Some((kt_start, kt_end))) => {
                let uniform = match t.noise.as_str() {
                    "gaussian" => false,
                    "uniform" => true,
                    other => {
                        return Err(invalid(
                            "thermostat.noise",
                            format!("\"{other}\""),
                            "\"gaussian\" or \"uniform\"",
                        ));
                    }
                };
                if damping <= 0.0 {
                    return Err(invalid(
                        "integrator.damping",
                        damping,
                        "a thermostat needs a friction γ > 0",
                    ));
                }
                if t.metropolis == Some(true)
                    && let Some(why) = unjudgeable
                {
                    return Err(invalid("thermostat.metropolis", true, why));
                }
                if let Some(e) = &t.metropolis_energy
                    && e != "shadow"
                    && e != "exact"
                {
                    return Err(invalid(
                        "thermostat.metropolis_energy",
                        format!("\"{e}\""),
                        "\"shadow\" or \"exact\"",
                    ));
                }
                Some(crate::thermostat::Thermostat {
                    kt_start,
                    kt_end,
                    ramp_steps: if kt_end != kt_start { steps } else { 0 },
                    seed: t.seed.unwrap_or(s.seed),
                    uniform,
                })
            }
            _ => None,
        };
        let metropolis = thermostat.is_some()
            && unjudgeable.is_none()
            && self.thermostat.as_ref().and_then(|t| t.metropolis) != Some(false);
        let metropolis_energy = self.thermostat.as_ref().and_then(|t| t.metropolis_energy.as_deref());
        if metropolis_energy.is_some() && !metropolis {
            warnings.push(
                "thermostat.metropolis_energy is set but the heated steps are not judged: it has no effect".into(),
            );
        }
        let metropolis_exact = metropolis && metropolis_energy == Some("exact");
        // Memory: state + topology + contact lists (about 12 candidates per node when crumpled)
        // + the judged steps' two saved states.
        let per_node = 4 * 24
            + 3 * 16
            + 3 * 32
            + 6 * 4
            + if kc > 0.0 { 24 + 8 + 12 * 4 + 40 } else { 0 }
            + if metropolis { 4 * 24 } else { 0 };
        let estimated_memory_bytes = (per_node * nodes) as u64;
        Ok(Derived {
            shape,
            lattice_constant: a,
            nodes,
            edges: nedges,
            triangles: ntri,
            hinges: nhinges,
            sheet_area: area,
            spring_constant: k,
            hinge_constant: kh,
            bending_modulus: kappa,
            stretching_modulus: 2.0 * k / 3f64.sqrt(),
            model_thickness: h_model,
            node_mass: mass,
            min_node_mass: min_mass,
            lumped_masses: lumped,
            model: self.model.kind.clone(),
            beam_section: section_name,
            yield_stress,
            beam_damping_ratio: beam_zeta,
            beam_damping_max_rate: beam_rate,
            poisson_ratio: poisson,
            continuum_membrane: continuum,
            rotational_inertia: inertia,
            contact_stiffness: kc,
            contact_diameter: a,
            contact_skin: skin,
            contact_modulus: c_modulus,
            contact_adhesion: c_adhesion,
            contact_friction: c_friction,
            contact_node_stiffness: kc_node,
            wall_stiffness: kw,
            stable_time_step: dt_stable,
            thermal_time_step: dt_thermal,
            time_step: dt,
            damping,
            metropolis,
            metropolis_exact,
            thermostat,
            initial_radius: r0,
            final_radius: r_final,
            shrink_speed: speed,
            shrink_per_step_over_h: per_step,
            mach: speed / (y / rho).sqrt(),
            steps,
            timeseries_interval: ts,
            snapshot_interval: snap,
            perturbation,
            fold,
            hold_steps,
            initial_state_path,
            start_radius,
            initial_state,
            estimated_memory_bytes,
            mesh: mesh_out,
            sheet_mesh,
            warnings,
        })
    }
}
