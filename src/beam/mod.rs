//! Beam-element thin-sheet model (Tallinen thesis §3.1).
//!
//! * [`math`]: `[f64; 3]` vectors and `[w, x, y, z]` quaternions.
//! * [`section`]: cross-sections (eq. 3.3), table 2.1, yield points (eq. 3.4).
//! * [`element`]: one co-rotational Timoshenko beam (energy, exact forces
//!   and moments, damping, return mapping).
//! * [`sheet`]: [`BeamSheet`], the lattice of beams with a deterministic
//!   parallel force loop, energy split S/B (§4.1) and plastic fields.
//! * [`dynamics`]: translational + rotational velocity Verlet (eqs.
//!   3.14–3.16) with drift-free quaternion updates.
//! * [`lattice`]: triangular lattices for tests and benchmarks.

pub mod dynamics;
pub mod element;
pub mod lattice;
pub mod math;
pub mod section;
pub mod sheet;

#[cfg(test)]
mod tests;

pub use section::Section;
pub use sheet::{BeamEnergy, BeamParams, BeamSheet, EvalReport, Plasticity};
