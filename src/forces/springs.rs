//! Harmonic springs on the lattice edges: E = Σ k (|x_j − x_i| − L)² / 2.

use super::{EnergyKind, ForceTerm};
use crate::par::{self, SharedMut};
use crate::topology::{Coloring, Topology};
use glam::DVec3;

pub struct Springs {
    edges: Vec<[u32; 2]>,
    rest: Vec<f64>,
    colors: Coloring,
    /// Spring constant k (N/m).
    pub k: f64,
    scratch: Vec<f64>,
}

impl Springs {
    /// Springs on every edge of `topo` with rest lengths taken from the
    /// reference positions `x0` (so any rest shape is force-free).
    pub fn new(topo: &Topology, x0: &[DVec3], k: f64) -> Self {
        let rest = topo
            .edges
            .iter()
            .map(|&[i, j]| (x0[j as usize] - x0[i as usize]).length())
            .collect();
        let max_color = (0..topo.edge_colors.colors())
            .map(|c| topo.edge_colors.range(c).len())
            .max()
            .unwrap_or(0);
        Springs {
            edges: topo.edges.clone(),
            rest,
            colors: topo.edge_colors.clone(),
            k,
            scratch: vec![0.0; par::chunks_for(max_color)],
        }
    }

    /// Energy of each edge (J), in the term's edge order.
    pub fn edge_energies<'a>(&'a self, x: &'a [DVec3]) -> impl Iterator<Item = ([u32; 2], f64)> + 'a {
        self.edges.iter().zip(&self.rest).map(move |(&[i, j], &l)| {
            let r = (x[j as usize] - x[i as usize]).length();
            ([i, j], 0.5 * self.k * (r - l) * (r - l))
        })
    }
}

impl ForceTerm for Springs {
    fn name(&self) -> &'static str {
        "springs"
    }
    fn kind(&self) -> EnergyKind {
        EnergyKind::Stretching
    }

    fn add_forces(&mut self, x: &[DVec3], f: &mut [DVec3]) -> f64 {
        let fp = SharedMut::new(f);
        let k = self.k;
        let mut total = 0.0;
        for c in 0..self.colors.colors() {
            let r = self.colors.range(c);
            let edges = &self.edges[r.clone()];
            let rest = &self.rest[r];
            total += par::chunked_sum(edges.len(), &mut self.scratch, |range| {
                let mut e = 0.0;
                for (&[i, j], &l) in edges[range.clone()].iter().zip(&rest[range]) {
                    let (i, j) = (i as usize, j as usize);
                    let d = x[j] - x[i];
                    let len = d.length();
                    let stretch = len - l;
                    let fv = d * (k * stretch / len);
                    // SAFETY: within one colour no two edges share a node.
                    unsafe {
                        *fp.get(i) += fv;
                        *fp.get(j) -= fv;
                    }
                    e += stretch * stretch;
                }
                0.5 * k * e
            });
        }
        total
    }

    fn energy(&self, x: &[DVec3]) -> f64 {
        self.edge_energies(x).map(|(_, e)| e).sum()
    }

    fn node_energies(&self, x: &[DVec3], out: &mut [f64]) {
        for ([i, j], e) in self.edge_energies(x) {
            out[i as usize] += 0.5 * e;
            out[j as usize] += 0.5 * e;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forces::fd;
    use crate::lattice::{Shape, generate, keyed_uniform};

    #[test]
    fn spring_forces_are_the_energy_gradient() {
        let m = generate(
            Shape::Rectangle {
                width: 1.0,
                height: 1.0,
            },
            0.1,
            0.2,
        );
        let topo = Topology::build(m.node_count(), &m.triangles).unwrap();
        let mut x = m.reference.clone();
        for (i, p) in x.iter_mut().enumerate() {
            let i = i as u64;
            *p += 0.03 * DVec3::new(keyed_uniform(1, 0, i), keyed_uniform(1, 1, i), keyed_uniform(1, 2, i));
        }
        let mut s = Springs::new(&topo, &m.reference, 3.0);
        let nodes: Vec<usize> = (0..x.len()).step_by(3).collect();
        let err = fd::max_rel_error(&mut s, &x, &nodes, 1e-6);
        assert!(err < 1e-6, "relative error {err}");
    }

    #[test]
    fn reference_state_is_force_free() {
        let m = generate(Shape::Hexagon { diagonal: 1.0 }, 0.1, 0.0);
        let topo = Topology::build(m.node_count(), &m.triangles).unwrap();
        let mut s = Springs::new(&topo, &m.reference, 3.0);
        let mut f = vec![DVec3::ZERO; m.node_count()];
        let e = s.add_forces(&m.reference, &mut f);
        assert!(e < 1e-25);
        assert!(f.iter().all(|v| v.length() < 1e-12));
    }
}
