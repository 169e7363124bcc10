//! Seung–Nelson bending about a curved or creased rest shape:
//! E = Σ K (1 − cos(θ − θ₀)) over pairs of triangles sharing an edge, with
//! θ the signed dihedral angle between the unit normals and θ₀ its value in
//! the rest shape. For θ₀ = 0 this is exactly [`Hinges`](super::hinges::Hinges)
//! (K (1 − n̂_A·n̂_B)); for small θ − θ₀ it is K (θ − θ₀)²/2, the same
//! lattice bending modulus κ = √3 K / 2 about any rest curvature.
//!
//! θ = atan2((n̂_A × n̂_B)·ê, n̂_A·n̂_B) with N_A = e × (x₃ − x₁),
//! N_B = (x₄ − x₂) × e, e = x₂ − x₁ (the convention of `Hinges`). Its
//! gradient is the standard one (e.g. Wardetzky et al. 2007): the opposite
//! nodes move along their triangle's normal, ∂θ/∂x₃ = −|e| N_A/|N_A|²,
//! ∂θ/∂x₄ = −|e| N_B/|N_B|², and the edge nodes take the balancing parts by
//! the projections α = (x − x₁)·e/|e|² of x₃ and x₄ on the edge, so that the
//! forces sum to zero and have no torque. No division by sin θ anywhere.

use super::{EnergyKind, ForceTerm};
use crate::par::{self, SharedMut};
use crate::topology::{Coloring, Topology};
use glam::DVec3;

pub struct RestHinges {
    hinges: Vec<[u32; 4]>,
    rest: Vec<f64>,
    /// Each hinge's constant over `k_hinge` (1 for the lattice's hinges).
    weight: Vec<f64>,
    colors: Coloring,
    /// Hinge constant K (J).
    pub k_hinge: f64,
    scratch: Vec<f64>,
}

/// Signed dihedral angle θ of one hinge (x₁x₂ the shared edge, x₃ and x₄
/// the opposite nodes of triangles A and B) and ∂θ/∂x for the four nodes.
#[inline(always)]
pub fn angle_and_gradient(x1: DVec3, x2: DVec3, x3: DVec3, x4: DVec3) -> (f64, [DVec3; 4]) {
    let e = x2 - x1;
    let na = e.cross(x3 - x1);
    let nb = (x4 - x2).cross(e);
    let (la2, lb2) = (na.length_squared(), nb.length_squared());
    let le2 = e.length_squared();
    let le = le2.sqrt();
    let (ua, ub) = (na / la2.sqrt(), nb / lb2.sqrt());
    let theta = ua.cross(ub).dot(e / le).atan2(ua.dot(ub));
    (theta, gradient_of(x1, x3, x4, e, na, nb, le2, la2, lb2))
}

/// ∂θ/∂x from the hinge's edge e = x₂ − x₁ and unnormalised normals.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn gradient_of(
    x1: DVec3,
    x3: DVec3,
    x4: DVec3,
    e: DVec3,
    na: DVec3,
    nb: DVec3,
    le2: f64,
    la2: f64,
    lb2: f64,
) -> [DVec3; 4] {
    let le = le2.sqrt();
    let g3 = na * (-le / la2);
    let g4 = nb * (-le / lb2);
    let a3 = (x3 - x1).dot(e) / le2;
    let a4 = (x4 - x1).dot(e) / le2;
    let g1 = -(g3 * (1.0 - a3) + g4 * (1.0 - a4));
    let g2 = -(g3 * a3 + g4 * a4);
    [g1, g2, g3, g4]
}

/// ∂θ/∂x of one hinge alone (as in [`angle_and_gradient`], without the
/// angle).
#[inline(always)]
pub fn angle_gradient(x1: DVec3, x2: DVec3, x3: DVec3, x4: DVec3) -> [DVec3; 4] {
    let e = x2 - x1;
    let na = e.cross(x3 - x1);
    let nb = (x4 - x2).cross(e);
    gradient_of(
        x1,
        x3,
        x4,
        e,
        na,
        nb,
        e.length_squared(),
        na.length_squared(),
        nb.length_squared(),
    )
}

/// The signed dihedral angle alone (cold path).
pub fn angle(x1: DVec3, x2: DVec3, x3: DVec3, x4: DVec3) -> f64 {
    let e = x2 - x1;
    let ua = e.cross(x3 - x1).normalize();
    let ub = (x4 - x2).cross(e).normalize();
    ua.cross(ub).dot(e.normalize()).atan2(ua.dot(ub))
}

/// A bending element for [`hinge_elements_frequency_bound`]: up to three
/// hinges (indices into the hinge list) and the symmetric matrix H (J) of
/// its rest energy ½ Δθᵀ H Δθ (the upper-left block of their count).
pub type HingeElement = (Vec<u32>, [[f64; 3]; 3]);

/// A single hinge of constant `k` (J) as a [`HingeElement`].
pub fn single_hinge(h: usize, k: f64) -> HingeElement {
    let mut m = [[0.0; 3]; 3];
    m[0][0] = k;
    (vec![h as u32], m)
}

/// The element (Irons–Treharne) bound on the largest eigenvalue of M⁻¹K
/// (1/s²) of bending elements at the rest shape `x0`, M the node masses
/// `masses` (kg). At rest an element stiffens as Jᵀ H J, J the rest
/// gradients of its hinge angles. Node k's mass is shared among the
/// elements in proportion to the trace of their diagonal block of k;
/// the Rayleigh quotient of the whole is then at most the largest of the
/// elements', each the largest eigenvalue of the (at most 3×3) Lᵀ G L,
/// H = L Lᵀ, G = J M_e⁻¹ Jᵀ. None if an element's H is not positive
/// definite. On the equilateral lattice of hinges K with equal masses m
/// it is 64 K/(a² m), the hinge bound of [`crate::setup::hinge_stiffness_bound`].
pub fn hinge_elements_frequency_bound(
    hinges: &[[u32; 4]],
    x0: &[DVec3],
    elements: &[HingeElement],
    masses: &[f64],
) -> Option<f64> {
    let grad: Vec<[DVec3; 4]> = hinges
        .iter()
        .map(|h| {
            let [a, b, c, d] = h.map(|i| x0[i as usize]);
            angle_gradient(a, b, c, d)
        })
        .collect();
    // Each element's nodes with the gradients of its hinges there.
    let stencil = |hs: &[u32]| -> Vec<(u32, [DVec3; 3])> {
        let mut out: Vec<(u32, [DVec3; 3])> = Vec::new();
        for (a, &h) in hs.iter().enumerate() {
            for (slot, &node) in hinges[h as usize].iter().enumerate() {
                let g = grad[h as usize][slot];
                match out.iter_mut().find(|(n, _)| *n == node) {
                    Some((_, gs)) => gs[a] += g,
                    None => {
                        let mut gs = [DVec3::ZERO; 3];
                        gs[a] = g;
                        out.push((node, gs));
                    }
                }
            }
        }
        out
    };
    let block_trace = |gs: &[DVec3; 3], hm: &[[f64; 3]; 3], n: usize| -> f64 {
        let mut t = 0.0;
        for a in 0..n {
            for b in 0..n {
                t += hm[a][b] * gs[a].dot(gs[b]);
            }
        }
        t
    };
    let stencils: Vec<Vec<(u32, [DVec3; 3])>> = elements.iter().map(|(hs, _)| stencil(hs)).collect();
    let mut total = vec![0.0f64; masses.len()];
    for ((hs, hm), st) in elements.iter().zip(&stencils) {
        for (node, gs) in st {
            total[*node as usize] += block_trace(gs, hm, hs.len());
        }
    }
    let mut worst = 0.0f64;
    for ((hs, hm), st) in elements.iter().zip(&stencils) {
        let n = hs.len();
        // G = J M_e⁻¹ Jᵀ with 1/m_k^e = total_k / (m_k d_k^e).
        let mut g = [[0.0f64; 3]; 3];
        for (node, gs) in st {
            let d = block_trace(gs, hm, n);
            if d <= 0.0 {
                continue;
            }
            let inv = total[*node as usize] / (masses[*node as usize] * d);
            for a in 0..n {
                for b in 0..n {
                    g[a][b] += gs[a].dot(gs[b]) * inv;
                }
            }
        }
        let lam = if n == 1 {
            hm[0][0] * g[0][0]
        } else {
            // Pad to 3×3 (an element of two hinges gets a unit third row).
            let mut hp = *hm;
            for (i, row) in hp.iter_mut().enumerate().skip(n) {
                row[i] = 1.0;
            }
            let l = cholesky3(&hp)?;
            let sm = super::congruence(&l, &g);
            super::membrane::symmetric3_largest_eigenvalue(sm)
        };
        worst = worst.max(lam);
    }
    Some(worst)
}

/// The lower-triangular L with L Lᵀ = m, None unless m is positive
/// definite.
fn cholesky3(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let mut l = [[0.0f64; 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let s = m[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            if i == j {
                if s.is_nan() || s <= 0.0 {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    Some(l)
}

/// The signed dihedral angle of every hinge of `topo` at `x0`, in topology
/// order.
pub fn rest_angles(topo: &Topology, x0: &[DVec3]) -> Vec<f64> {
    topo.hinges
        .iter()
        .map(|h| {
            let [a, b, c, d] = h.map(|i| x0[i as usize]);
            angle(a, b, c, d)
        })
        .collect()
}

impl RestHinges {
    /// Hinges on every interior edge of `topo`, with rest angles taken from
    /// the positions `x0` (so the rest shape is force-free).
    pub fn new(topo: &Topology, x0: &[DVec3], k_hinge: f64) -> Self {
        let rest = rest_angles(topo, x0);
        let max_color = (0..topo.hinge_colors.colors())
            .map(|c| topo.hinge_colors.range(c).len())
            .max()
            .unwrap_or(0);
        RestHinges {
            hinges: topo.hinges.clone(),
            weight: vec![1.0; rest.len()],
            rest,
            colors: topo.hinge_colors.clone(),
            k_hinge,
            scratch: vec![0.0; par::chunks_for(max_color)],
        }
    }

    /// Hinges with constants `k_hinge × weights[h]` (`weights` in topology
    /// order). Hinges of weight 0 are left out, so that they cost nothing
    /// per step; the term then holds only the others (in topology order
    /// within each colour, as the colouring's ranges require).
    pub fn with_weights(topo: &Topology, x0: &[DVec3], k_hinge: f64, weights: Vec<f64>) -> Self {
        assert_eq!(weights.len(), topo.hinges.len(), "one weight per hinge");
        let all = Self::new(topo, x0, k_hinge);
        let (mut hinges, mut rest, mut weight) = (Vec::new(), Vec::new(), Vec::new());
        let mut offsets = vec![0];
        for c in 0..all.colors.colors() {
            for h in all.colors.range(c).filter(|&h| weights[h] != 0.0) {
                hinges.push(all.hinges[h]);
                rest.push(all.rest[h]);
                weight.push(weights[h]);
            }
            offsets.push(hinges.len());
        }
        let max_color = offsets.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0);
        RestHinges {
            hinges,
            rest,
            weight,
            colors: Coloring { offsets },
            k_hinge,
            scratch: vec![0.0; par::chunks_for(max_color)],
        }
    }

    /// Rest angle θ₀ of every hinge of the term (radians), in topology
    /// order.
    pub fn rest_angles(&self) -> &[f64] {
        &self.rest
    }

    /// Largest |θ₀| over the hinges (0 for a flat rest shape).
    pub fn max_rest_angle(&self) -> f64 {
        self.rest.iter().fold(0.0f64, |m, t| m.max(t.abs()))
    }

    fn hinge_energy(&self, x: &[DVec3], h: usize) -> f64 {
        let [a, b, c, d] = self.hinges[h].map(|i| x[i as usize]);
        self.k_hinge * self.weight[h] * (1.0 - (angle(a, b, c, d) - self.rest[h]).cos())
    }
}

impl ForceTerm for RestHinges {
    fn name(&self) -> &'static str {
        "rest_hinges"
    }
    fn kind(&self) -> EnergyKind {
        EnergyKind::Bending
    }

    fn add_forces(&mut self, x: &[DVec3], f: &mut [DVec3]) -> f64 {
        let fp = SharedMut::new(f);
        let kh = self.k_hinge;
        let mut total = 0.0;
        for c in 0..self.colors.colors() {
            let range = self.colors.range(c);
            let hs = &self.hinges[range.clone()];
            let rest = &self.rest[range.clone()];
            let weight = &self.weight[range];
            total += par::chunked_sum(hs.len(), &mut self.scratch, |r| {
                let mut e = 0.0;
                for ((h, &t0), &wt) in hs[r.clone()].iter().zip(&rest[r.clone()]).zip(&weight[r]) {
                    let [i1, i2, i3, i4] = h.map(|i| i as usize);
                    let (theta, g) = angle_and_gradient(x[i1], x[i2], x[i3], x[i4]);
                    let (s, cth) = (theta - t0).sin_cos();
                    let w = -kh * wt * s;
                    // SAFETY: within one colour no two hinges share a node.
                    unsafe {
                        *fp.get(i1) += g[0] * w;
                        *fp.get(i2) += g[1] * w;
                        *fp.get(i3) += g[2] * w;
                        *fp.get(i4) += g[3] * w;
                    }
                    e += wt * (1.0 - cth);
                }
                kh * e
            });
        }
        total
    }

    fn energy(&self, x: &[DVec3]) -> f64 {
        (0..self.hinges.len()).map(|h| self.hinge_energy(x, h)).sum()
    }

    fn node_energies(&self, x: &[DVec3], out: &mut [f64]) {
        // As in `Hinges`: half of a hinge's energy to each edge node.
        for (h, nodes) in self.hinges.iter().enumerate() {
            let e = self.hinge_energy(x, h);
            out[nodes[0] as usize] += 0.5 * e;
            out[nodes[1] as usize] += 0.5 * e;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forces::fd;
    use crate::forces::hinges::Hinges;
    use crate::lattice::{Shape, generate, keyed_uniform};

    fn patch() -> (Topology, Vec<DVec3>) {
        let m = generate(Shape::Hexagon { diagonal: 1.0 }, 0.1, 0.0);
        let topo = Topology::build(m.node_count(), &m.triangles).unwrap();
        (topo, m.reference)
    }

    /// A rolled (cylinder of radius r about the y axis) and creased (folded
    /// by `fold` radians along x = 0) copy of the flat patch.
    fn curved(x: &[DVec3], r: f64, fold: f64) -> Vec<DVec3> {
        x.iter()
            .map(|p| {
                let q = if p.x > 0.0 {
                    DVec3::new(p.x * fold.cos(), p.y, p.x * fold.sin())
                } else {
                    *p
                };
                let phi = q.y / r;
                DVec3::new(q.x, r * phi.sin(), q.z + r * (1.0 - phi.cos()))
            })
            .collect()
    }

    #[test]
    fn forces_are_the_energy_gradient_about_a_curved_rest_shape() {
        let (topo, flat) = patch();
        let rest = curved(&flat, 0.6, 0.9);
        let mut x = rest.clone();
        for (i, p) in x.iter_mut().enumerate() {
            let i = i as u64;
            *p += DVec3::new(keyed_uniform(3, 0, i), keyed_uniform(3, 1, i), keyed_uniform(3, 2, i)) * 0.03;
        }
        let mut h = RestHinges::new(&topo, &rest, 0.7);
        assert!(h.max_rest_angle() > 0.4, "{}", h.max_rest_angle());
        let nodes: Vec<usize> = (0..x.len()).collect();
        let err = fd::max_rel_error(&mut h, &x, &nodes, 1e-6);
        assert!(err < 1e-6, "relative error {err}");
    }

    #[test]
    fn a_curved_and_creased_rest_shape_is_force_free_and_a_flat_one_is_the_seung_hinge() {
        let (topo, flat) = patch();
        let rest = curved(&flat, 0.6, 1.2);
        let mut h = RestHinges::new(&topo, &rest, 0.7);
        let mut f = vec![DVec3::ZERO; rest.len()];
        let e = h.add_forces(&rest, &mut f);
        let fmax = f.iter().map(|v| v.length()).fold(0.0, f64::max);
        // Scale: the force of a 1 % perturbation of the same sheet.
        let mut xp = rest.clone();
        for (i, p) in xp.iter_mut().enumerate() {
            p.z += 0.001 * keyed_uniform(4, 0, i as u64);
        }
        let mut fp = vec![DVec3::ZERO; rest.len()];
        h.add_forces(&xp, &mut fp);
        let fref = fp.iter().map(|v| v.length()).fold(0.0, f64::max);
        assert!(e.abs() < 1e-12 && fmax < 1e-9 * fref, "E = {e}, |F| = {fmax} vs {fref}");
        // The same sheet with Hinges (flat rest) would not be force-free.
        let mut plain = Hinges::new(&topo, 0.7);
        assert!(plain.energy(&rest) > 1.0);
        // Flat rest shape: identical to K (1 − n̂_A·n̂_B).
        let mut flat_rest = RestHinges::new(&topo, &flat, 0.7);
        let (mut f1, mut f2) = (vec![DVec3::ZERO; rest.len()], vec![DVec3::ZERO; rest.len()]);
        let e1 = flat_rest.add_forces(&xp, &mut f1);
        let e2 = plain.add_forces(&xp, &mut f2);
        assert!((e1 - e2).abs() < 1e-12 * e2.abs().max(1e-300), "{e1} {e2}");
        let df = f1.iter().zip(&f2).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
        assert!(df < 1e-9 * fref, "{df}");
    }

    #[test]
    fn the_signed_angle_follows_the_fold_and_the_gradient_balances() {
        for fold in [-2.5, -1.0, 0.3, 2.0, 3.0] {
            // Edge along y, triangle A in the plane, B folded up by `fold`.
            let x1 = DVec3::new(0.0, 0.0, 0.0);
            let x2 = DVec3::new(0.0, 1.0, 0.0);
            let x3 = DVec3::new(-0.8, 0.4, 0.0);
            let x4 = DVec3::new(0.7 * f64::cos(fold), 0.6, 0.7 * f64::sin(fold));
            let (t, g) = angle_and_gradient(x1, x2, x3, x4);
            assert!((t.abs() - fold.abs()).abs() < 1e-12, "{t} vs {fold}");
            let sum: DVec3 = g.iter().copied().sum();
            let torque: DVec3 = [x1, x2, x3, x4].iter().zip(&g).map(|(p, f)| p.cross(*f)).sum();
            assert!(sum.length() < 1e-12 && torque.length() < 1e-12, "{sum} {torque}");
        }
    }
}
