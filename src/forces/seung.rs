//! The Seung–Nelson sheet as one fused force term: springs on every edge
//! and hinges on every interior edge, computed in a single colour-ordered
//! pass over the hinges (each hinge owns the spring of its shared edge),
//! with the unit triangle normals computed once per triangle rather than
//! twice per hinge. Boundary edges (no hinge) are a small second pass.
//!
//! Energies and forces are identical, up to rounding, to [`Springs`] plus
//! [`Hinges`]; those simpler terms are the reference the tests compare to.
//!
//! [`Springs`]: super::springs::Springs
//! [`Hinges`]: super::hinges::Hinges

use super::hinges::Hinges;
use super::springs::Springs;
use super::{EnergyKind, ForceTerm, SplitEnergy};
use crate::par::{self, SharedMut};
use crate::topology::{BlockColoring, Topology, bandwidth, block_color};
use glam::DVec3;
use std::collections::HashMap;

pub struct SeungSheet {
    /// Triangles each block needs, block after block (a triangle shared by
    /// two blocks appears in both), and where each block's list starts.
    block_tris: Vec<[u32; 3]>,
    block_tri_start: Vec<usize>,
    /// Unit normal and 1/|N| of each entry of `block_tris`, refreshed by
    /// its block just before the block's hinges use them (in cache).
    normals: Vec<DVec3>,
    inv_area2: Vec<f64>,
    /// Hinge nodes, its two triangles, and the rest length of its edge.
    hinges: Vec<[u32; 4]>,
    hinge_tris: Vec<[u32; 2]>,
    hinge_rest: Vec<f64>,
    blocks: BlockColoring,
    boundary: Vec<[u32; 2]>,
    boundary_rest: Vec<f64>,
    pub k: f64,
    pub k_hinge: f64,
    nodes: usize,
    springs: Springs,
    bends: Hinges,
    scratch: Vec<[f64; 2]>,
}

impl SeungSheet {
    pub fn new(topo: &Topology, x0: &[DVec3], k: f64, k_hinge: f64) -> Self {
        let mut tri_of: HashMap<(u32, u32), u32> = HashMap::with_capacity(3 * topo.triangles.len());
        for (t, tri) in topo.triangles.iter().enumerate() {
            for c in 0..3 {
                tri_of.insert((tri[c], tri[(c + 1) % 3]), t as u32);
            }
        }
        // Blocks of nearby nodes, two colours for a lattice numbered row by row.
        let block_nodes = (2 * bandwidth(&topo.hinges) + 2).max(256);
        let (perm, blocks) = block_color(&topo.hinges, block_nodes);
        let hinges: Vec<[u32; 4]> = perm.iter().map(|&e| topo.hinges[e]).collect();
        let global_tris: Vec<[u32; 2]> = hinges
            .iter()
            .map(|h| [tri_of[&(h[0], h[1])], tri_of[&(h[1], h[0])]])
            .collect();
        // Per-block triangle lists; hinges refer to their block's entries.
        let mut block_tris = Vec::new();
        let mut block_tri_start = vec![0];
        let mut hinge_tris = vec![[0u32; 2]; hinges.len()];
        for range in &blocks.blocks {
            let mut ids: Vec<u32> = global_tris[range.clone()].iter().flatten().copied().collect();
            ids.sort_unstable();
            ids.dedup();
            let base = block_tris.len();
            for h in range.clone() {
                hinge_tris[h] = global_tris[h].map(|t| (base + ids.binary_search(&t).unwrap()) as u32);
            }
            block_tris.extend(ids.iter().map(|&t| topo.triangles[t as usize]));
            block_tri_start.push(block_tris.len());
        }
        let rest = |i: u32, j: u32| (x0[j as usize] - x0[i as usize]).length();
        let hinge_rest = hinges.iter().map(|h| rest(h[0], h[1])).collect();
        let interior: std::collections::HashSet<(u32, u32)> =
            topo.hinges.iter().map(|h| (h[0].min(h[1]), h[0].max(h[1]))).collect();
        let mut boundary: Vec<[u32; 2]> = topo
            .edges
            .iter()
            .copied()
            .filter(|e| !interior.contains(&(e[0], e[1])))
            .collect();
        boundary.sort_unstable();
        let boundary_rest = boundary.iter().map(|e| rest(e[0], e[1])).collect();
        let max_color = (0..topo.hinge_colors.colors())
            .map(|c| topo.hinge_colors.range(c).len())
            .max()
            .unwrap_or(0);
        let nt = block_tris.len();
        // The kernel reads without bounds checks: verify every index once.
        assert!(
            hinges.iter().flatten().all(|&i| (i as usize) < x0.len()),
            "hinge node out of range"
        );
        assert!(
            hinge_tris.iter().flatten().all(|&t| (t as usize) < nt),
            "hinge triangle out of range"
        );
        assert!(
            block_tris.iter().flatten().all(|&i| (i as usize) < x0.len()),
            "triangle node out of range"
        );
        SeungSheet {
            block_tris,
            block_tri_start,
            normals: vec![DVec3::ZERO; nt],
            inv_area2: vec![0.0; nt],
            hinges,
            hinge_tris,
            hinge_rest,
            blocks,
            boundary,
            boundary_rest,
            k,
            k_hinge,
            nodes: x0.len(),
            springs: Springs::new(topo, x0, k),
            bends: Hinges::new(topo, k_hinge),
            scratch: vec![[0.0; 2]; max_color.max(1)],
        }
    }
}

impl ForceTerm for SeungSheet {
    fn name(&self) -> &'static str {
        "seung_sheet"
    }
    /// Mixed term; use [`ForceTerm::add_forces_split`] for the split.
    fn kind(&self) -> EnergyKind {
        EnergyKind::Bending
    }

    fn add_forces(&mut self, x: &[DVec3], f: &mut [DVec3]) -> f64 {
        let e = self.add_forces_split(x, f);
        e.stretching + e.bending
    }

    fn add_forces_split(&mut self, x: &[DVec3], f: &mut [DVec3]) -> SplitEnergy {
        // The kernel's unchecked reads rely on this.
        assert!(
            x.len() == self.nodes && f.len() == self.nodes,
            "position/force arrays do not match the sheet"
        );
        let fp = SharedMut::new(f);
        let (k, kh) = (self.k, self.k_hinge);
        let (np, ip) = (SharedMut::new(&mut self.normals), SharedMut::new(&mut self.inv_area2));
        let (btris, bstart) = (&self.block_tris, &self.block_tri_start);
        let mut scratch = std::mem::take(&mut self.scratch);
        let (mut es, mut eb) = (0.0, 0.0);
        let (hs, ts, rl) = (&self.hinges, &self.hinge_tris, &self.hinge_rest);
        let ranges = &self.blocks.blocks;
        for color in &self.blocks.colors {
            let [s, b] = par::ordered_map_reduce(
                color,
                &mut scratch,
                [0.0, 0.0],
                |a, b| [a[0] + b[0], a[1] + b[1]],
                |block| {
                    // Normals of this block's triangles, written to the
                    // block's own entries (no other block touches them).
                    for (t, tri) in btris.iter().enumerate().take(bstart[block + 1]).skip(bstart[block]) {
                        let [a, b, c] = tri.map(|i| x[i as usize]);
                        let n = (b - a).cross(c - a);
                        let il = 1.0 / n.length();
                        // SAFETY: entry t belongs to this block only.
                        unsafe {
                            *np.get(t) = n * il;
                            *ip.get(t) = il;
                        }
                    }
                    // SAFETY: the entries were written above by this thread.
                    let (nrm, ia2) = unsafe {
                        (
                            std::slice::from_raw_parts(np.0, btris.len()),
                            std::slice::from_raw_parts(ip.0, btris.len()),
                        )
                    };
                    let (mut es, mut eb) = (0.0, 0.0);
                    let r = ranges[block].clone();
                    for ((hh, tt), &rest) in hs[r.clone()].iter().zip(&ts[r.clone()]).zip(&rl[r]) {
                        let [i1, i2, i3, i4] = hh.map(|i| i as usize);
                        let [ta, tb] = tt.map(|t| t as usize);
                        // SAFETY: node indices were checked against the node
                        // count and triangle entries against the block lists
                        // when the term was built (`new`).
                        let (x1, x2, x3, x4, na, nb, ia, ib) = unsafe {
                            (
                                *x.get_unchecked(i1),
                                *x.get_unchecked(i2),
                                *x.get_unchecked(i3),
                                *x.get_unchecked(i4),
                                *nrm.get_unchecked(ta),
                                *nrm.get_unchecked(tb),
                                *ia2.get_unchecked(ta),
                                *ia2.get_unchecked(tb),
                            )
                        };
                        let e = x2 - x1;
                        let w = x3 - x1;
                        let q = x4 - x2;
                        let cth = na.dot(nb);
                        let ga = (nb - na * cth) * (ia * kh);
                        let gb = (na - nb * cth) * (ib * kh);
                        let d2a = w.cross(ga);
                        let d3 = ga.cross(e);
                        let d1b = q.cross(gb);
                        let d4 = e.cross(gb);
                        // Spring of the shared edge.
                        let len = e.length();
                        let st = len - rest;
                        let fs = e * (k * st / len);
                        // SAFETY: blocks of one colour touch disjoint nodes,
                        // and a block is processed by one thread.
                        unsafe {
                            *fp.get(i1) += d1b - d2a - d3 + fs;
                            *fp.get(i2) += d2a - d1b - d4 - fs;
                            *fp.get(i3) += d3;
                            *fp.get(i4) += d4;
                        }
                        es += st * st;
                        eb += 1.0 - cth;
                    }
                    [0.5 * k * es, kh * eb]
                },
            );
            es += s;
            eb += b;
        }
        self.scratch = scratch;
        // Boundary springs: few, sequential.
        for (&[i, j], &l) in self.boundary.iter().zip(&self.boundary_rest) {
            let d = x[j as usize] - x[i as usize];
            let len = d.length();
            let st = len - l;
            let fv = d * (k * st / len);
            f[i as usize] += fv;
            f[j as usize] -= fv;
            es += 0.5 * k * st * st;
        }
        SplitEnergy {
            stretching: es,
            bending: eb,
        }
    }

    fn energy(&self, x: &[DVec3]) -> f64 {
        self.springs.energy(x) + self.bends.energy(x)
    }

    fn node_energies(&self, x: &[DVec3], out: &mut [f64]) {
        self.springs.node_energies(x, out);
        self.bends.node_energies(x, out);
    }

    fn node_energies_split(&self, x: &[DVec3], stretching: &mut [f64], bending: &mut [f64]) {
        self.springs.node_energies(x, stretching);
        self.bends.node_energies(x, bending);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forces::fd;
    use crate::lattice::{Shape, generate, keyed_uniform};

    fn rough_sheet() -> (Topology, Vec<DVec3>, Vec<DVec3>) {
        let m = generate(Shape::Disk { diameter: 2.0 }, 0.1, 0.1);
        let topo = Topology::build(m.node_count(), &m.triangles).unwrap();
        let mut x = m.reference.clone();
        for (i, p) in x.iter_mut().enumerate() {
            let i = i as u64;
            p.z += 0.04 * keyed_uniform(9, 0, i) + 0.3 * (p.x * p.y);
            p.x += 0.01 * keyed_uniform(9, 1, i);
            p.y += 0.01 * keyed_uniform(9, 2, i);
        }
        (topo, m.reference, x)
    }

    #[test]
    fn fused_term_equals_springs_plus_hinges_and_is_the_gradient() {
        let (topo, x0, x) = rough_sheet();
        let mut fused = SeungSheet::new(&topo, &x0, 3.0, 0.4);
        let mut s = Springs::new(&topo, &x0, 3.0);
        let mut h = Hinges::new(&topo, 0.4);
        let mut f1 = vec![DVec3::ZERO; x.len()];
        let mut f2 = vec![DVec3::ZERO; x.len()];
        let e = fused.add_forces_split(&x, &mut f1);
        let es = s.add_forces(&x, &mut f2);
        let eb = h.add_forces(&x, &mut f2);
        assert!((e.stretching - es).abs() < 1e-12 * es && (e.bending - eb).abs() < 1e-12 * eb);
        let fmax = f2.iter().map(|v| v.length()).fold(0.0, f64::max);
        for (a, b) in f1.iter().zip(&f2) {
            assert!((*a - *b).length() < 1e-12 * fmax);
        }
        let nodes: Vec<usize> = (0..x.len()).step_by(2).collect();
        let err = fd::max_rel_error(&mut fused, &x, &nodes, 1e-6);
        assert!(err < 1e-6, "relative error {err}");
    }
}
