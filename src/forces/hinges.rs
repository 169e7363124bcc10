//! Seung–Nelson bending: E = Σ K (1 − n̂_A · n̂_B) over pairs of triangles
//! sharing an edge. Forces are the exact gradient, written through the
//! gradient of cos θ = n̂_A · n̂_B with respect to the unnormalised normals
//! N_A = (x₂ − x₁) × (x₃ − x₁), N_B = (x₁ − x₂) × (x₄ − x₂):
//! ∂c/∂N_A = (n̂_B − c n̂_A)/|N_A|, and the chain rule through the cross
//! products. This form has no 1/sin θ and is smooth at θ = 0.

use super::{EnergyKind, ForceTerm};
use crate::par::{self, SharedMut};
use crate::topology::{Coloring, Topology};
use glam::DVec3;

pub struct Hinges {
    hinges: Vec<[u32; 4]>,
    colors: Coloring,
    /// Hinge constant K (J).
    pub k_hinge: f64,
    scratch: Vec<f64>,
}

/// cos θ of one hinge and its gradient with respect to the four nodes.
#[inline(always)]
pub fn cos_and_gradient(x1: DVec3, x2: DVec3, x3: DVec3, x4: DVec3) -> (f64, [DVec3; 4]) {
    let e = x2 - x1;
    let w = x3 - x1;
    let q = x4 - x2;
    let na = e.cross(w);
    let nb = q.cross(e); // = (x1 - x2) × (x4 - x2)
    let ia = 1.0 / na.length();
    let ib = 1.0 / nb.length();
    let na = na * ia;
    let nb = nb * ib;
    let c = na.dot(nb);
    let ga = (nb - na * c) * ia;
    let gb = (na - nb * c) * ib;
    let d2a = w.cross(ga);
    let d3 = ga.cross(e);
    let d1b = q.cross(gb);
    let d4 = e.cross(gb);
    let d1 = d1b - d2a - d3;
    let d2 = d2a - d1b - d4;
    (c, [d1, d2, d3, d4])
}

impl Hinges {
    pub fn new(topo: &Topology, k_hinge: f64) -> Self {
        let max_color = (0..topo.hinge_colors.colors())
            .map(|c| topo.hinge_colors.range(c).len())
            .max()
            .unwrap_or(0);
        Hinges {
            hinges: topo.hinges.clone(),
            colors: topo.hinge_colors.clone(),
            k_hinge,
            scratch: vec![0.0; par::chunks_for(max_color)],
        }
    }

    fn cos_of(x: &[DVec3], h: &[u32; 4]) -> f64 {
        let [x1, x2, x3, x4] = h.map(|i| x[i as usize]);
        let e = x2 - x1;
        let na = e.cross(x3 - x1).normalize();
        let nb = (x4 - x2).cross(e).normalize();
        na.dot(nb)
    }
}

impl ForceTerm for Hinges {
    fn name(&self) -> &'static str {
        "hinges"
    }
    fn kind(&self) -> EnergyKind {
        EnergyKind::Bending
    }

    fn add_forces(&mut self, x: &[DVec3], f: &mut [DVec3]) -> f64 {
        let fp = SharedMut::new(f);
        let kh = self.k_hinge;
        let mut total = 0.0;
        for c in 0..self.colors.colors() {
            let hs = &self.hinges[self.colors.range(c)];
            total += par::chunked_sum(hs.len(), &mut self.scratch, |range| {
                let mut e = 0.0;
                for h in &hs[range] {
                    let [i1, i2, i3, i4] = h.map(|i| i as usize);
                    let (cth, g) = cos_and_gradient(x[i1], x[i2], x[i3], x[i4]);
                    // SAFETY: within one colour no two hinges share a node.
                    unsafe {
                        *fp.get(i1) += g[0] * kh;
                        *fp.get(i2) += g[1] * kh;
                        *fp.get(i3) += g[2] * kh;
                        *fp.get(i4) += g[3] * kh;
                    }
                    e += 1.0 - cth;
                }
                kh * e
            });
        }
        total
    }

    fn energy(&self, x: &[DVec3]) -> f64 {
        self.hinges
            .iter()
            .map(|h| self.k_hinge * (1.0 - Self::cos_of(x, h)))
            .sum()
    }

    fn node_energies(&self, x: &[DVec3], out: &mut [f64]) {
        // The energy of a hinge sits on its edge: half to each edge node.
        for h in &self.hinges {
            let e = self.k_hinge * (1.0 - Self::cos_of(x, h));
            out[h[0] as usize] += 0.5 * e;
            out[h[1] as usize] += 0.5 * e;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forces::fd;
    use crate::lattice::{Shape, generate, keyed_uniform};

    #[test]
    fn hinge_forces_are_the_energy_gradient() {
        let m = generate(Shape::Hexagon { diagonal: 1.0 }, 0.1, 0.0);
        let topo = Topology::build(m.node_count(), &m.triangles).unwrap();
        let mut x = m.reference.clone();
        for (i, p) in x.iter_mut().enumerate() {
            let i = i as u64;
            // Strongly non-flat: rough heights plus a dome.
            p.z += 0.05 * keyed_uniform(2, 0, i) + 0.5 * (p.x * p.x - 0.7 * p.y * p.y);
            p.x += 0.01 * keyed_uniform(2, 1, i);
        }
        let mut h = Hinges::new(&topo, 0.7);
        let nodes: Vec<usize> = (0..x.len()).collect();
        let err = fd::max_rel_error(&mut h, &x, &nodes, 1e-6);
        assert!(err < 1e-6, "relative error {err}");
    }

    #[test]
    fn hinge_forces_balance_and_vanish_on_rigid_rotation() {
        let x1 = DVec3::new(0.0, 0.0, 0.0);
        let x2 = DVec3::new(1.0, 0.1, 0.0);
        let x3 = DVec3::new(0.4, 0.9, 0.3);
        let x4 = DVec3::new(0.6, -0.8, 0.5);
        let (_, g) = cos_and_gradient(x1, x2, x3, x4);
        let sum = g.iter().copied().sum::<DVec3>();
        assert!(sum.length() < 1e-14, "net force {sum}");
        let torque: DVec3 = [x1, x2, x3, x4].iter().zip(&g).map(|(p, f)| p.cross(*f)).sum();
        assert!(torque.length() < 1e-14, "net torque {torque}");
    }
}
