//! Force terms. Each term adds its forces (minus the exact gradient of its
//! energy) into the force array and returns its energy. Terms that depend
//! on time (confinement) get the time through their own protocol state.

pub mod beam;
pub mod hinges;
pub mod membrane;
pub mod plate;
pub mod rest_hinges;
pub mod seung;
pub mod springs;

use glam::DVec3;

/// Which column of the energy books a term's energy belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EnergyKind {
    /// In-plane (stretching) elastic energy S.
    Stretching,
    /// Out-of-plane (bending) elastic energy B.
    Bending,
    /// Sheet–sheet contact (repulsion).
    Contact,
    /// Confinement (wall, shell, tool) energy.
    Wall,
}

/// The elastic terms of a Seung sheet whose rest shape is `x0` (spring
/// constant `k`, hinge constant `kh`): springs at their rest lengths and
/// hinges at their rest dihedral angles, or the fused flat kernel
/// ([`seung::SeungSheet`]) when `x0` is flat.
pub fn rest_shape_terms(topo: &crate::topology::Topology, x0: &[DVec3], k: f64, kh: f64) -> Vec<Box<dyn ForceTerm>> {
    let hinges = rest_hinges::RestHinges::new(topo, x0, kh);
    if hinges.max_rest_angle() < 1e-12 {
        vec![Box::new(seung::SeungSheet::new(topo, x0, k, kh))]
    } else {
        vec![Box::new(springs::Springs::new(topo, x0, k)), Box::new(hinges)]
    }
}

/// The elastic terms of a sheet on an irregular mesh whose rest shape is
/// `x0`, with the continuum's constants whatever the triangles' shapes:
/// the constant-strain-triangle membrane ([`membrane::Membrane`], 2D
/// modulus `yh` = Y h, Poisson ratio `nu`), plate bending from a curvature
/// tensor per triangle ([`plate::PlateBending`], modulus `kappa`), and at
/// the boundary the lattice's hinges (constant `kh`), half a hinge per
/// boundary triangle.
pub fn continuum_terms(
    topo: &crate::topology::Topology,
    x0: &[DVec3],
    yh: f64,
    nu: f64,
    kappa: f64,
    kh: f64,
) -> Vec<Box<dyn ForceTerm>> {
    let plate = plate::PlateBending::new(topo, x0, kappa, nu);
    continuum_terms_of(topo, x0, membrane::Membrane::new(topo, x0, yh, nu), plate, kh)
}

/// [`continuum_terms`] from a membrane and a plate already built (on
/// `topo`, `x0`), e.g. after their time-step bounds were read.
pub fn continuum_terms_of(
    topo: &crate::topology::Topology,
    x0: &[DVec3],
    membrane: membrane::Membrane,
    plate: plate::PlateBending,
    kh: f64,
) -> Vec<Box<dyn ForceTerm>> {
    let weights = plate::boundary_hinge_weights(&plate);
    vec![
        Box::new(membrane),
        Box::new(plate),
        Box::new(rest_hinges::RestHinges::with_weights(topo, x0, kh, weights)),
    ]
}

/// Aᵀ M A for a 3×N matrix A and a 3×3 M (row-major): the element
/// stiffness Bᵀ C B, a congruence Lᵀ G L.
pub(crate) fn congruence<const N: usize>(a: &[[f64; N]; 3], m: &[[f64; 3]; 3]) -> [[f64; N]; N] {
    let mut out = [[0.0f64; N]; N];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            let mut sum = 0.0;
            for (i, mi) in m.iter().enumerate() {
                for (j, mij) in mi.iter().enumerate() {
                    sum += a[i][r] * mij * a[j][c];
                }
            }
            *v = sum;
        }
    }
    out
}

/// A conservative force term.
pub trait ForceTerm: Send + Sync {
    fn name(&self) -> &'static str;
    fn kind(&self) -> EnergyKind;
    /// Add `-∇E(x)` into `f` and return `E(x)`.
    fn add_forces(&mut self, x: &[DVec3], f: &mut [DVec3]) -> f64;
    /// Energy only (cold path).
    fn energy(&self, x: &[DVec3]) -> f64;
    /// Attribute the energy to nodes (cold path, for snapshots and maps):
    /// adds each node's share into `out` (J). The shares sum to `energy`.
    fn node_energies(&self, x: &[DVec3], out: &mut [f64]);

    /// Like `add_forces`, with the energy split into stretching and
    /// bending (terms of a single kind put all of it in their own column).
    fn add_forces_split(&mut self, x: &[DVec3], f: &mut [DVec3]) -> SplitEnergy {
        let e = self.add_forces(x, f);
        match self.kind() {
            EnergyKind::Stretching => SplitEnergy {
                stretching: e,
                bending: 0.0,
            },
            _ => SplitEnergy {
                stretching: 0.0,
                bending: e,
            },
        }
    }

    /// Per-node energies split into stretching and bending (J per node).
    fn node_energies_split(&self, x: &[DVec3], stretching: &mut [f64], bending: &mut [f64]) {
        match self.kind() {
            EnergyKind::Stretching => self.node_energies(x, stretching),
            _ => self.node_energies(x, bending),
        }
    }
}

/// Elastic energy of a term split into in-plane and out-of-plane parts (J).
#[derive(Clone, Copy, Debug, Default)]
pub struct SplitEnergy {
    pub stretching: f64,
    pub bending: f64,
}

#[cfg(test)]
pub(crate) mod fd {
    //! Finite-difference gradient checks shared by the force-term tests.
    use super::*;

    /// Compare the forces of `term` at `x` with the central finite
    /// difference of its energy, on every coordinate of every node in
    /// `nodes`. Returns the largest error relative to the largest force.
    pub fn max_rel_error(term: &mut dyn ForceTerm, x: &[DVec3], nodes: &[usize], step: f64) -> f64 {
        let mut f = vec![DVec3::ZERO; x.len()];
        let e0 = term.add_forces(x, &mut f);
        let e_cold = term.energy(x);
        assert!(
            (e0 - e_cold).abs() <= 1e-12 * e0.abs().max(1e-300),
            "hot and cold energies differ"
        );
        let mut parts = vec![0.0; x.len()];
        term.node_energies(x, &mut parts);
        let sum: f64 = parts.iter().sum();
        assert!(
            (sum - e0).abs() <= 1e-9 * e0.abs().max(1e-300),
            "node energies do not sum to the energy"
        );
        let fmax = f.iter().map(|v| v.abs().max_element()).fold(0.0, f64::max);
        assert!(fmax > 0.0, "test configuration has no force at all");
        let mut worst: f64 = 0.0;
        let mut y = x.to_vec();
        for &i in nodes {
            for c in 0..3 {
                let orig = y[i][c];
                y[i][c] = orig + step;
                let ep = term.energy(&y);
                y[i][c] = orig - step;
                let em = term.energy(&y);
                y[i][c] = orig;
                let num = -(ep - em) / (2.0 * step);
                worst = worst.max((num - f[i][c]).abs() / fmax);
            }
        }
        worst
    }
}
