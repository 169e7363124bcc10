//! The beam-element sheet (`model.kind = "beam"`, thesis §3.1) as a term of
//! the engine: the kernel [`crate::beam::BeamSheet`] plus the rotational
//! state the integrator in [`crate::sim`] advances (orientations q, angular
//! velocities ω, moments M, one scalar inertia I).
//!
//! The kernel's own modal damping is off (ζ = 0): the engine's node damping
//! (and bath) acts on v and ω with exact exponential O steps, so the energy
//! books stay exact. Plastic work is booked as dissipation and separately.

use crate::beam::math::{Quat, Vec3};
use crate::beam::{BeamParams, BeamSheet, Plasticity, Section};
use glam::DVec3;

const _: () = assert!(std::mem::size_of::<DVec3>() == std::mem::size_of::<Vec3>());
const _: () = assert!(std::mem::align_of::<DVec3>() == std::mem::align_of::<Vec3>());

/// View a `DVec3` slice as `[f64; 3]` (same size, alignment and field order).
pub fn as_arrays(v: &[DVec3]) -> &[Vec3] {
    // SAFETY: DVec3 is #[repr(C)] { x, y, z: f64 } (asserted above).
    unsafe { std::slice::from_raw_parts(v.as_ptr() as *const Vec3, v.len()) }
}

/// Mutable view of a `DVec3` slice as `[f64; 3]`.
pub fn as_arrays_mut(v: &mut [DVec3]) -> &mut [Vec3] {
    // SAFETY: as in `as_arrays`.
    unsafe { std::slice::from_raw_parts_mut(v.as_mut_ptr() as *mut Vec3, v.len()) }
}

/// Beam cross-section by its config name.
pub fn section_by_name(name: &str, a: f64, h: f64) -> Option<Section> {
    match name {
        "thesis" => Some(Section::thesis(a, h)),
        "plate_calibrated" => Some(Section::plate_calibrated(a, h)),
        "isotropic_plate" => Some(Section::isotropic_plate(a, h)),
        _ => None,
    }
}

/// Kernel parameters of an engine sheet: node mass `mass` (the engine's),
/// no modal damping.
pub fn params(
    a: f64,
    h: f64,
    young: f64,
    poisson: f64,
    section: Section,
    yield_stress: Option<f64>,
    mass: f64,
) -> BeamParams {
    let mut p = BeamParams::new(a, h, young, 1.0);
    p.density = mass / (0.5 * 3f64.sqrt() * a * a * h);
    p.poisson = poisson;
    p.section = section;
    p.yield_stress = yield_stress;
    p.damping_ratio = 0.0;
    p
}

pub struct BeamTerm {
    pub sheet: BeamSheet,
    /// Orientations `[w, x, y, z]`, body z = sheet normal.
    pub q: Vec<Quat>,
    /// Angular velocities (world frame, rad/s).
    pub w: Vec<DVec3>,
    /// Moments at the last evaluation (N m).
    pub m: Vec<DVec3>,
    /// Scalar rotational inertia I (kg m²).
    pub inertia: f64,
    /// Plastic work so far (J), also included in the dissipation books.
    pub plastic_work: f64,
}

impl BeamTerm {
    /// A sheet with rest positions `x0` (rest orientations: identity, so the
    /// reference sheet must lie in a plane z = const, as crumple's lattices do).
    pub fn new(x0: &[DVec3], edges: &[[u32; 2]], params: BeamParams) -> Self {
        let n = x0.len();
        let q = vec![[1.0, 0.0, 0.0, 0.0]; n];
        let sheet = BeamSheet::new(as_arrays(x0), &q, edges, params);
        let inertia = sheet.inertia();
        BeamTerm {
            sheet,
            q,
            w: vec![DVec3::ZERO; n],
            m: vec![DVec3::ZERO; n],
            inertia,
            plastic_work: 0.0,
        }
    }

    /// Add forces into `f`, set the moments, return (stretching, bending,
    /// plastic work of this evaluation). `update`: run the return mapping
    /// (the time step); otherwise the plastic state is frozen (recomputing
    /// the forces of a stored state).
    pub fn evaluate(&mut self, x: &[DVec3], f: &mut [DVec3], update: bool) -> (f64, f64, f64) {
        self.m.iter_mut().for_each(|m| *m = DVec3::ZERO);
        let mode = if update && self.sheet.is_plastic() {
            Plasticity::Update
        } else {
            Plasticity::Frozen
        };
        let threads = rayon::current_num_threads();
        let rep = self.sheet.add_forces(
            as_arrays(x),
            &self.q,
            None,
            mode,
            threads,
            as_arrays_mut(f),
            as_arrays_mut(&mut self.m),
        );
        self.plastic_work += rep.plastic_work;
        (rep.energy.stretching(), rep.energy.bending(), rep.plastic_work)
    }

    /// Per-node (stretching, bending) energies (J per node).
    pub fn node_energies(&self, x: &[DVec3]) -> (Vec<f64>, Vec<f64>) {
        self.sheet.node_energies(as_arrays(x), &self.q)
    }

    /// Stability limit 2/ω_max of the beams alone (s).
    pub fn stable_time_step(&self) -> f64 {
        self.sheet.stable_time_step(1.0)
    }

    /// Plastic rest state per beam, flattened (for checkpoints).
    pub fn plastic_flat(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.sheet.plastic_state().iter().flatten().copied().collect();
        v.extend(self.sheet.plastic_log().iter().flatten().copied());
        v
    }

    /// Restore what [`BeamTerm::plastic_flat`] wrote; false if the length does not fit.
    pub fn set_plastic_flat(&mut self, v: &[f64]) -> bool {
        let np = self.sheet.plastic_state().len();
        let nl = self.sheet.plastic_log().len();
        if v.len() != 6 * np + 2 * nl {
            return false;
        }
        for (k, p) in self.sheet.plastic_state_mut().iter_mut().enumerate() {
            p.copy_from_slice(&v[6 * k..6 * k + 6]);
        }
        let off = 6 * np;
        for (k, p) in self.sheet.plastic_log_mut().iter_mut().enumerate() {
            p.copy_from_slice(&v[off + 2 * k..off + 2 * k + 2]);
        }
        true
    }
}
