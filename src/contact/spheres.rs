//! Node-sphere self-avoidance: spheres of diameter σ at the nodes repel
//! when closer than σ, E = Σ_pairs k_c (σ − r)² / 2, for every pair of
//! nodes that are not bonded neighbours.
//!
//! Candidate lists are full (each pair appears in both nodes' lists) so the
//! force on node i is gathered by node i alone: no scatter, no races, and a
//! fixed summation order. Lists hold the pairs closer than σ + skin and are
//! rebuilt when a node has moved more than skin/2 since the last build.

use super::grid::CellGrid;
use super::{ContactModel, ContactStats};
use crate::forces::{EnergyKind, ForceTerm};
use crate::par::{self, SharedMut};
use crate::topology::Topology;
use glam::DVec3;

#[inline]
fn bonded(start: &[u32], list: &[u32], i: usize, j: u32) -> bool {
    list[start[i] as usize..start[i + 1] as usize].contains(&j)
}

pub struct NodeSpheres {
    /// Sphere diameter σ (m).
    pub diameter: f64,
    /// Contact stiffness k_c (N/m).
    pub stiffness: f64,
    /// Skin added to σ for the candidate lists (m).
    pub skin: f64,
    bonded_start: Vec<u32>,
    bonded: Vec<u32>,
    grid: CellGrid,
    x_build: Vec<DVec3>,
    start: Vec<u32>,
    list: Vec<u32>,
    counts: Vec<u32>,
    chunk_lists: Vec<Vec<u32>>,
    scratch: Vec<[f64; 2]>,
    stats: ContactStats,
    built: bool,
}

impl NodeSpheres {
    pub fn new(topo: &Topology, diameter: f64, stiffness: f64, skin: f64) -> Self {
        let n = topo.nodes;
        NodeSpheres {
            diameter,
            stiffness,
            skin,
            bonded_start: topo.nbr_start.clone(),
            bonded: topo.nbr.clone(),
            grid: CellGrid::default(),
            x_build: vec![DVec3::ZERO; n],
            start: vec![0; n + 1],
            list: Vec::new(),
            counts: vec![0; n],
            chunk_lists: Vec::new(),
            scratch: vec![[0.0; 2]; par::chunks_for(n)],
            stats: ContactStats::default(),
            built: false,
        }
    }

    fn is_bonded(&self, i: usize, j: u32) -> bool {
        bonded(&self.bonded_start, &self.bonded, i, j)
    }

    /// Rebuild the candidate lists from scratch: one neighbour search per
    /// node into per-chunk buffers (fixed chunks, so the result does not
    /// depend on the thread count), then a copy into the CSR arrays.
    pub fn rebuild(&mut self, x: &[DVec3]) {
        let n = x.len();
        let cut = self.diameter + self.skin;
        let cut2 = cut * cut;
        self.grid.build(x, cut);
        let (grid, bs, bl) = (&self.grid, &self.bonded_start, &self.bonded);
        let nc = par::chunks_for(n);
        self.chunk_lists.resize_with(nc, Vec::new);
        let counts = SharedMut::new(&mut self.counts);
        let lists = SharedMut::new(&mut self.chunk_lists);
        par::chunked_for(n, |r| {
            // SAFETY: chunk r.start / CHUNK is owned by this call only, and so
            // are the counts of its nodes.
            let buf = unsafe { lists.get(r.start / par::CHUNK) };
            buf.clear();
            for i in r {
                let before = buf.len();
                let xi = x[i];
                grid.for_each_near(xi, |j, xj| {
                    if (xj - xi).length_squared() < cut2 && j as usize != i && !bonded(bs, bl, i, j) {
                        buf.push(j);
                    }
                });
                unsafe { *counts.get(i) = (buf.len() - before) as u32 };
            }
        });
        self.start[0] = 0;
        for i in 0..n {
            self.start[i + 1] = self.start[i] + self.counts[i];
        }
        self.list.clear();
        for buf in &self.chunk_lists {
            self.list.extend_from_slice(buf);
        }
        self.x_build.copy_from_slice(x);
        self.stats.candidates = self.list.len() as u64 / 2;
        self.stats.rebuilds += 1;
        self.built = true;
    }

    /// Largest displacement of any node since the last rebuild.
    pub fn max_displacement(&self, x: &[DVec3]) -> f64 {
        let xb = &self.x_build;
        par::chunked_max(x.len(), |r| {
            let mut m: f64 = 0.0;
            for i in r {
                m = m.max((x[i] - xb[i]).length_squared());
            }
            m
        })
        .sqrt()
    }

    fn pair_energy(&self, r2: f64) -> f64 {
        let s = self.diameter;
        if r2 < s * s {
            let d = s - r2.sqrt();
            0.5 * self.stiffness * d * d
        } else {
            0.0
        }
    }

    fn neighbors(&self, i: usize) -> &[u32] {
        &self.list[self.start[i] as usize..self.start[i + 1] as usize]
    }

    /// Exact energy by brute force over all non-bonded pairs (test oracle
    /// and cold path independent of the lists).
    pub fn energy_brute_force(&self, x: &[DVec3]) -> f64 {
        let mut e = 0.0;
        for i in 0..x.len() {
            for j in (i + 1)..x.len() {
                if !self.is_bonded(i, j as u32) {
                    e += self.pair_energy((x[i] - x[j]).length_squared());
                }
            }
        }
        e
    }
}

impl ForceTerm for NodeSpheres {
    fn name(&self) -> &'static str {
        "node_spheres"
    }
    fn kind(&self) -> EnergyKind {
        EnergyKind::Contact
    }

    fn add_forces(&mut self, x: &[DVec3], f: &mut [DVec3]) -> f64 {
        if !self.built {
            self.rebuild(x);
        }
        let s = self.diameter;
        let s2 = s * s;
        let kc = self.stiffness;
        let fp = SharedMut::new(f);
        let n = x.len();
        let mut scratch = std::mem::take(&mut self.scratch);
        let (start, list) = (&self.start, &self.list);
        let [e, c] = par::chunked_reduce(
            n,
            &mut scratch,
            [0.0, 0.0],
            |a, b| [a[0] + b[0], a[1] + b[1]],
            |r| {
                let (mut e, mut cnt) = (0.0, 0.0);
                for i in r {
                    let xi = x[i];
                    let mut fi = DVec3::ZERO;
                    for &j in &list[start[i] as usize..start[i + 1] as usize] {
                        let d = xi - x[j as usize];
                        let r2 = d.length_squared();
                        if r2 < s2 {
                            let r = r2.sqrt();
                            let depth = s - r;
                            fi += d * (kc * depth / r);
                            e += depth * depth;
                            cnt += 1.0;
                        }
                    }
                    if fi != DVec3::ZERO {
                        // SAFETY: node i is written by its own chunk only.
                        unsafe { *fp.get(i) += fi };
                    }
                }
                [e, cnt]
            },
        );
        self.scratch = scratch;
        self.stats.contacts = (c / 2.0) as u64;
        // Each pair counted twice: E = Σ_i Σ_j k (σ−r)²/2 / 2.
        0.25 * kc * e
    }

    fn energy(&self, x: &[DVec3]) -> f64 {
        let mut e = 0.0;
        for i in 0..x.len() {
            for &j in self.neighbors(i) {
                e += self.pair_energy((x[i] - x[j as usize]).length_squared());
            }
        }
        0.5 * e
    }

    fn node_energies(&self, x: &[DVec3], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(x.len()) {
            for &j in self.neighbors(i) {
                *o += 0.5 * self.pair_energy((x[i] - x[j as usize]).length_squared());
            }
        }
    }
}

impl ContactModel for NodeSpheres {
    fn save_state(&self) -> (Vec<DVec3>, u64) {
        (self.x_build.clone(), self.stats.rebuilds)
    }
    fn restore_state(&mut self, x_build: &[DVec3], rebuilds: u64) {
        self.rebuild(x_build);
        self.stats.rebuilds = rebuilds;
    }
    fn update(&mut self, x: &[DVec3]) -> bool {
        if !self.built || self.max_displacement(x) > 0.5 * self.skin {
            self.rebuild(x);
            true
        } else {
            false
        }
    }
    fn stats(&self) -> ContactStats {
        self.stats
    }
    fn build_positions(&self) -> Option<&[DVec3]> {
        self.built.then_some(&self.x_build[..])
    }
    fn update_with_displacement(&mut self, x: &[DVec3], max_displacement: f64) -> bool {
        if !self.built || max_displacement > 0.5 * self.skin {
            self.rebuild(x);
            true
        } else {
            false
        }
    }
    fn memory_bytes(&self) -> usize {
        self.grid.memory_bytes()
            + 24 * self.x_build.capacity()
            + 4 * (self.start.capacity() + self.list.capacity() + self.counts.capacity())
            + 4 * (self.bonded.capacity() + self.bonded_start.capacity())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forces::fd;
    use crate::lattice::keyed_uniform;

    /// A sheet folded over itself so that many non-bonded nodes overlap.
    fn folded() -> (Topology, Vec<DVec3>) {
        let (topo, _, x) = crate::contact::folded_test_sheet(0.07);
        (topo, x)
    }

    #[test]
    fn sphere_forces_are_the_energy_gradient() {
        let (topo, x) = folded();
        let mut c = NodeSpheres::new(&topo, 0.1, 5.0, 0.03);
        c.rebuild(&x);
        let nodes: Vec<usize> = (0..x.len()).collect();
        let err = fd::max_rel_error(&mut c, &x, &nodes, 1e-7);
        assert!(err < 1e-5, "relative error {err}");
        assert!(c.stats().contacts > 10);
    }

    #[test]
    fn lists_find_every_contact_and_rebuild_on_displacement() {
        let (topo, mut x) = folded();
        let mut c = NodeSpheres::new(&topo, 0.1, 5.0, 0.04);
        c.update(&x);
        let e_list = c.energy(&x);
        let e_brute = c.energy_brute_force(&x);
        assert!(e_brute > 0.0);
        assert!((e_list - e_brute).abs() < 1e-12 * e_brute);
        // Move within half the skin: no rebuild, lists still exact.
        for (i, p) in x.iter_mut().enumerate() {
            p.z += 0.015 * keyed_uniform(4, 0, i as u64);
        }
        assert!(!c.update(&x));
        assert!((c.energy(&x) - c.energy_brute_force(&x)).abs() < 1e-12 * e_brute);
        // Move more: rebuild.
        x[0].z += 0.05;
        assert!(c.update(&x));
        assert_eq!(c.stats().rebuilds, 2);
    }
}
