//! crumple: thin elastic sheets under confinement.
//!
//! The crate is organised by stage:
//! * [`lattice`], [`topology`]: the sheet and its connectivity (built once);
//! * [`forces`], [`contact`], [`confinement`]: force terms, each adding the
//!   exact gradient of its own energy into the force array;
//! * [`sim`]: state arrays, the integrator and the energy books;
//! * [`config`], [`setup`]: TOML configuration, validation, construction;
//! * [`run`], [`output`]: the run loop with its observers and files;
//! * [`analysis`]: curvature, strain, facets, fits, focusing (numerics);
//!   [`plot`]: PNG figures (charts, material maps, 3D renders), std only;
//! * [`bench`]: throughput measurements;
//! * [`rod`]: the planar rod model (discrete elastica, issue 8), validated
//!   against [`theory`].
//!
//! Parallel loops go through [`par`], which makes every result independent
//! of the number of threads.

pub mod analysis;
pub mod analyze;
pub mod beam;
pub mod bench;
pub mod checkpoint;
pub mod config;
pub mod confinement;
pub mod contact;
pub mod forces;
pub mod lattice;
pub mod mesh;
pub mod minimize;
pub mod output;
pub mod par;
pub mod plot;
pub mod reproduce;
pub mod rod;
pub mod run;
pub mod scenario;
pub mod setup;
pub mod sim;
pub mod sparse;
pub mod sweep;
pub mod theory;
pub mod thermostat;
pub mod tools;
pub mod topology;

/// Version string recorded in every run folder.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
