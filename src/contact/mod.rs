//! Self-contact: broad phase (uniform grid) and contact laws.
//!
//! A contact model is a force term that also keeps its own candidate
//! lists up to date (`update`), rebuilding them only when the largest node
//! displacement since the last build exceeds half the skin.

pub mod geometry;
pub mod grid;
pub mod spheres;
pub mod triangles;

use crate::forces::ForceTerm;
use glam::DVec3;

/// Counters reported in the time series.
#[derive(Clone, Copy, Debug, Default)]
pub struct ContactStats {
    /// Candidate pairs in the current lists (each pair once).
    pub candidates: u64,
    /// Pairs in contact at the last force evaluation (each pair once).
    pub contacts: u64,
    /// Number of list rebuilds so far.
    pub rebuilds: u64,
    /// Of these, partial updates (only the pairs of the nodes that moved
    /// most; counted since the model was made, not checkpointed).
    pub partial_rebuilds: u64,
}

pub trait ContactModel: ForceTerm {
    /// Rebuild candidate lists if needed. Returns true if rebuilt.
    fn update(&mut self, x: &[DVec3]) -> bool;
    /// Positions at the last list build, if the lists exist (the integrator
    /// measures the displacement since then in its own pass).
    fn build_positions(&self) -> Option<&[DVec3]> {
        None
    }
    /// A buffer for each node's displacement since its list build position,
    /// if the model uses them: the integrator fills it (with
    /// [`displacement_bound`]) in the pass that measures the largest
    /// displacement, just before `update_with_displacement`.
    fn node_displacements_mut(&mut self) -> Option<&mut [f32]> {
        None
    }
    /// Like `update`, with the largest displacement since the last build
    /// already known.
    fn update_with_displacement(&mut self, x: &[DVec3], _max_displacement: f64) -> bool {
        self.update(x)
    }
    fn stats(&self) -> ContactStats;
    /// Bytes held by the contact data structures.
    fn memory_bytes(&self) -> usize;
    /// Positions at the last list build and the rebuild count, for checkpoints.
    fn save_state(&self) -> (Vec<DVec3>, u64);
    /// Rebuild the lists exactly as they were from the saved positions.
    fn restore_state(&mut self, x_build: &[DVec3], rebuilds: u64);
    /// Cumulative wall time in list rebuilds and in pair evaluations (s),
    /// if the model measures them (benchmarks).
    fn timings(&self) -> Option<(f64, f64)> {
        None
    }
    /// Adhesion part of the energy at the last force evaluation (J).
    fn adhesion_energy(&self) -> f64 {
        0.0
    }
    /// Energy dissipated by friction since the last call (J).
    fn take_dissipation(&mut self) -> f64 {
        0.0
    }
    /// Further state for checkpoints (friction anchors), after `save_state`.
    fn save_extra(&self) -> Vec<f64> {
        Vec::new()
    }
    /// Restore what `save_extra` gave, after `restore_state`.
    fn restore_extra(&mut self, extra: &[f64]) -> Result<(), String> {
        if extra.is_empty() {
            Ok(())
        } else {
            Err("this contact model keeps no extra state".into())
        }
    }
}

/// An f32 upper bound of √`d2` (a displacement from its square), for the
/// per-node displacement buffers: rounding can only make it larger.
#[inline(always)]
pub fn displacement_bound(d2: f64) -> f32 {
    (d2 as f32).sqrt() * (1.0 + 4.0 * f32::EPSILON) + 1e-19
}

/// Test fixture shared by the contact models: a 1 × 0.5 sheet (a = 0.1)
/// whose x > 0 half is folded back over the other at height `z`, with small
/// keyed noise. Returns the topology, the flat reference and the positions.
#[cfg(test)]
pub(crate) fn folded_test_sheet(z: f64) -> (crate::topology::Topology, Vec<DVec3>, Vec<DVec3>) {
    use crate::lattice::{Shape, generate, keyed_uniform};
    let m = generate(
        Shape::Rectangle {
            width: 1.0,
            height: 0.5,
        },
        0.1,
        0.0,
    );
    let topo = crate::topology::Topology::build(m.node_count(), &m.triangles).unwrap();
    let x = m
        .reference
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let i = i as u64;
            let q = if p.x > 0.0 {
                DVec3::new(-p.x + 0.03, p.y + 0.02, z)
            } else {
                *p
            };
            q + 0.01 * DVec3::new(keyed_uniform(3, 0, i), keyed_uniform(3, 1, i), keyed_uniform(3, 2, i))
        })
        .collect();
    (topo, m.reference, x)
}
