//! Planar rod model: a discrete elastica in the plane (issue 8).
//!
//! Nodes `x_i ∈ ℝ²` (m) joined by stretching springs, with bending hinges,
//! clamped / pinned / free ends, rigid walls (lines, circles inside or
//! outside), self-contact, and optional Coulomb wall friction. SI units
//! throughout: m, N, J; `BW` is the bending stiffness per unit width times the
//! width (N·m²), `EA` the axial stiffness (N).
//!
//! # Energy (see [`model`] for the full list)
//!
//! * **Bending**: `E_b = Σ_i (BW / 2 l̄_i) (θ_i − θ0_i)²`, `θ_i` the signed
//!   turning angle at node `i` (`atan2(e1 × e2, e1 · e2)`), `l̄_i` the dual
//!   (Voronoi) length. We chose the *θ² form*: with `κ ≈ θ/l̄` it is the
//!   midpoint quadrature of `(BW/2)∫κ² ds`, its Hessian is simple and
//!   exact (the polar angle has closed-form first and second derivatives),
//!   and it does not soften at large turning angles like `1 − cos θ`. The
//!   `2 tan(θ/2)` form has the same continuum limit; the difference is
//!   `O(θ⁴)` per hinge, i.e. `O(ds²)` for a smooth curve. Continuum limit
//!   checked: Euler load error 1.3e-3, 3.3e-4, 8e-5 at 50, 100, 200
//!   segments (second order), elastic-loop constant error 1e-4 at 200.
//! * **Clamped end**: end node fixed, plus a half-cell hinge
//!   `(BW/l0) θ_end²` between the first segment and the clamp direction.
//!   This is the mirror-ghost-node clamp (dual length `l0/2`): the clamp is
//!   at the node itself and the end condition is second-order accurate
//!   (a fixed second node would shift the clamp by `l0/2`, a first-order error).
//!   *Pinned*: node fixed, no hinge. *Free*: nothing.
//! * **Stretching**: `(EA/2 l0)(|e| − l0)²`. Scenarios take `EA = 12 BW/t²`
//!   (a plate of thickness `t`), so strains are `T/EA ~ (t/h)² T/T_h`, far
//!   below the `h/L0` effects: the inextensible limit. The cylinder uses
//!   `t/R = 1e-3`; its `ε` is also recomputed from the actual ring length.
//! * **Walls**: `(k_w/3) ⟨δ⟩³` with `δ` the penetration past `offset` (C², so
//!   C¹ as asked). The cubic (rather than quadratic) penalty has zero
//!   stiffness at first touch: a straight line contact carrying no force
//!   adds nothing to the Hessian, so the buckling of a contact shows up as a
//!   negative eigenvalue and the solver can escape the saddle (below).
//! * **Self-contact**: node–segment penalties `(k_s/3)⟨d0 − d⟩³` with `d`
//!   the point–segment distance and `d0` the thickness, for all pairs more
//!   than `exclude` segments apart along the rod (`exclude ≥ πt/(2 l0) + 2`,
//!   the arc length of the tightest physical fold). In 2-D the distance of
//!   two disjoint segments is the least of their four endpoint–segment
//!   distances, so this is the segment–segment contact written as a sum of
//!   C¹ terms. Uniform-grid broad phase; steps that make segments cross are
//!   rejected by the line search.
//! * **Friction** (bilateral walls): stuck contacts are tied to anchors by
//!   tangential springs; anchors slide back to the Coulomb cone after each
//!   minimisation (quasi-static stick–slip, see [`bilateral`]).
//!
//! Every force is the exact gradient of this energy and every Hessian block
//! the exact Hessian: [`tests`] checks each term by central differences on
//! random configurations.
//!
//! # Solver ([`solver`])
//!
//! Damped Newton with a Levenberg shift and Armijo line search on a banded
//! Hessian (rings use a zig-zag node order so the cyclic coupling stays in
//! the band; far self-contact blocks go through PCG). At convergence the
//! Hessian is factorised: if it is indefinite the state is a saddle and is
//! perturbed along the lowest eigenvector and re-minimised. Quasi-static
//! continuation in the control parameter (`Δ` or `b`) then follows the
//! loaded branch until it loses stability and snaps (drops of `T` are
//! bracketed by step refinement in [`bilateral`]).
//!
//! # Scenarios
//!
//! * [`euler`]: clamped–clamped buckling load `4π²BW/L0²` and a post-buckled state;
//! * [`elastic_loop`]: thesis §2.3 loop, `E = a BW/l`;
//! * [`cylinder`]: puckered cylinder (Cerda & Mahadevan 2005 §3);
//! * [`bilateral`]: compression between two walls (Deboeuf et al. 2024),
//!   motifs, snap-throughs, S-shape and Yin-Yang, phase diagram sweep;
//! * [`elastica`]: exact nonlinear free segment, the large-slope version of
//!   seed 002 eq. 6 used as a second baseline.
//!
//! [`commands`] wraps them as the `crumple rod` subcommands (tables and CSV files).

pub mod bilateral;
pub mod commands;
pub mod cylinder;
pub mod elastic_loop;
pub mod elastica;
pub mod euler;
pub mod linalg;
pub mod model;
pub mod solver;
pub mod terms;

#[cfg(test)]
mod tests;
