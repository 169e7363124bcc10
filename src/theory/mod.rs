//! Theory baselines for the `crumple` thin-sheet simulator (issue 8).
//!
//! Each submodule re-derives one published analytical/semi-analytical
//! result and exposes plain functions returning structs of numbers plus a
//! `table()` function printing our value beside the published one:
//!
//! * [`elastic_loop`] — the racket-shaped elastic loop (Tallinen thesis §2.3);
//! * [`fold`] — adhesive fold and scroll energies and the critical size `L*`
//!   (thesis §5.1);
//! * [`puckered_cylinder`] — cylindrical sheet pushed into a smaller
//!   cylinder (Cerda & Mahadevan 2005 §3);
//! * [`conical_elastica`] — the d-cone as a conical elastica, small and large
//!   deflection (Cerda & Mahadevan 2005 §4);
//! * [`bilateral`] — sheet compressed between two walls, snap-throughs and the
//!   Yin-Yang transition (Deboeuf, Protière & Katzav 2024);
//! * [`numerics`] — quadrature, ODE, root-finding and Newton tools;
//! * [`tables`] — formatting helpers for the comparison tables.

pub mod bilateral;
pub mod conical_elastica;
pub mod elastic_loop;
pub mod fold;
pub mod numerics;
pub mod puckered_cylinder;
pub mod tables;

pub use bilateral::ContactPattern;
pub use conical_elastica::{ConeLarge, ConeSmall};
pub use elastic_loop::ElasticLoop;
pub use fold::{FoldMinimum, ScrollMinimum};
pub use puckered_cylinder::Pucker;
pub use tables::all_tables;
