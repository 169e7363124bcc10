//! Analysis of run folders, snapshots and sweeps: what turns a run into
//! the figures of a paper (thesis §2.2, §4.1–4.4). Built on the numerics of
//! [`crate::analysis`] and the figures of [`crate::plot`].

pub mod fields;
