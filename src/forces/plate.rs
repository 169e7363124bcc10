//! Kirchhoff plate bending on an irregular mesh, from a curvature tensor
//! per triangle.
//!
//! The lattice's hinges, K (1 − cos(θ − θ₀)) on every interior edge, give
//! the continuum bending modulus κ = √3 K/2 only on the equilateral
//! lattice: on right triangles a cylinder costs 13–17 % more, on triangles
//! stretched 1.6× along one direction between 0.63 and 2.4 times the
//! continuum's depending on the cylinder's direction (see the tests). Here
//! each triangle T with three interior edges gets a curvature tensor II_T
//! from the changes of its three dihedral angles, exact to first order for
//! any uniform curvature on any mesh, and the plate's energy
//!
//! E_T = A_T (κ/2) [(tr II)² − 2(1 − ν) det II].
//!
//! *The linear map.* In the rest shape, T and its three neighbours (each
//! unfolded isometrically about the shared edge into T's plane) are given
//! the out-of-plane displacement w = ½ xᵀ B x for each of the three unit
//! tensors B; the central difference of the three hinges' signed angles
//! gives the 3×3 matrix M_T with Δθ = M_T b (b = (B₁₁, B₁₂, B₂₂)). Then
//! II_T = M_T⁻¹ Δθ, and E_T = ½ Δθᵀ H_T Δθ with H_T = A_T M⁻ᵀ P M⁻¹,
//! P = κ [[1, 0, ν], [0, 2(1 − ν), 0], [ν, 0, 1]]. For large angles the
//! diagonal terms use ψ = 2 sin(Δθ/2) (bounded like the lattice hinge, for
//! which K(1 − cos Δθ) = K ψ²/2) and the cross terms s = sin Δθ: both are
//! Δθ to third order, the energy stays ≥ 0 (|s| ≤ |ψ|) and is smooth for
//! every angle, also through a hinge folded flat (Δθ = ±π, where the
//! cross terms vanish). The forces are −Σ_h (∂E/∂θ_h) ∇θ_h, with ∇θ_h that
//! of [`super::rest_hinges::angle_and_gradient`].
//!
//! *Boundary.* A triangle with an edge on the boundary has too few angles
//! for a tensor: it keeps the lattice's hinges, each of its interior edges
//! contributing half a hinge (K/2 (1 − cos Δθ)), the share the triangle
//! has of a hinge on the lattice ([`boundary_hinge_weights`]).
//!
//! *Limits.* For a curved rest shape II_T is the change of curvature
//! measured in the rest triangle's plane (first order in the rest
//! curvature times the triangle size).

use super::rest_hinges::{angle, angle_gradient};
use super::{EnergyKind, ForceTerm};
use crate::par::{self, SharedMut};
use crate::topology::{Coloring, Topology};
use glam::{DVec2, DVec3};

const NONE: u32 = u32::MAX;

pub struct PlateBending {
    hinges: Vec<[u32; 4]>,
    rest: Vec<f64>,
    colors: Coloring,
    /// Triangles with a tensor: their three hinges (topology order).
    tri_hinges: Vec<[u32; 3]>,
    /// Their corner nodes (for node energies).
    tri_nodes: Vec<[u32; 3]>,
    /// H_T (symmetric 3×3: h11, h12, h13, h22, h23, h33).
    h: Vec<[f64; 6]>,
    /// For each hinge, (triangle with a tensor, local index) pairs.
    hinge_tris: Vec<[(u32, u8); 2]>,
    // Scratch per evaluation: Δθ per hinge, ∂E/∂θ per tensor triangle.
    dtheta: Vec<f64>,
    q: Vec<[f64; 3]>,
    scratch: Vec<f64>,
}

/// The lattice-hinge weights that complete [`PlateBending`] at the
/// boundary: ½ per adjacent triangle without a tensor (topology order).
pub fn boundary_hinge_weights(plate: &PlateBending) -> Vec<f64> {
    plate
        .hinge_tris
        .iter()
        .map(|pairs| 0.5 * pairs.iter().filter(|(t, _)| *t == NONE).count() as f64)
        .collect()
}

/// Local 2D frame of triangle `t` (origin at its centroid).
struct Frame {
    c: DVec3,
    t1: DVec3,
    t2: DVec3,
}

impl Frame {
    fn of(p: [DVec3; 3]) -> Self {
        let c = (p[0] + p[1] + p[2]) / 3.0;
        let t1 = (p[1] - p[0]).normalize();
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        Frame { c, t1, t2: n.cross(t1) }
    }
    fn local(&self, p: DVec3) -> DVec2 {
        DVec2::new((p - self.c).dot(self.t1), (p - self.c).dot(self.t2))
    }
}

impl PlateBending {
    /// Plate bending of modulus `kappa` (J) and Poisson ratio `nu` on the
    /// mesh `topo` with rest shape `x0`.
    pub fn new(topo: &Topology, x0: &[DVec3], kappa: f64, nu: f64) -> Self {
        let nh = topo.hinges.len();
        let rest = super::rest_hinges::rest_angles(topo, x0);
        let mut by_edge = std::collections::HashMap::with_capacity(nh);
        for (k, h) in topo.hinges.iter().enumerate() {
            by_edge.insert((h[0].min(h[1]), h[0].max(h[1])), k as u32);
        }
        let p = [
            [kappa, 0.0, kappa * nu],
            [0.0, 2.0 * kappa * (1.0 - nu), 0.0],
            [kappa * nu, 0.0, kappa],
        ];
        let mut tri_hinges = Vec::new();
        let mut tri_nodes = Vec::new();
        let mut hm = Vec::new();
        let mut hinge_tris = vec![[(NONE, 0u8); 2]; nh];
        let mut fill = vec![0usize; nh];
        for tri in &topo.triangles {
            let edges = [(tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])];
            let hs: Vec<Option<u32>> = edges
                .iter()
                .map(|&(i, j)| by_edge.get(&(i.min(j), i.max(j))).copied())
                .collect();
            let m = hs
                .iter()
                .all(|h| h.is_some())
                .then(|| Self::linear_map(x0, tri, &hs.iter().map(|h| h.unwrap()).collect::<Vec<_>>(), topo))
                .flatten();
            match m {
                Some(minv) => {
                    let pts = tri.map(|i| x0[i as usize]);
                    let area = 0.5 * (pts[1] - pts[0]).cross(pts[2] - pts[0]).length();
                    // H = A M⁻ᵀ P M⁻¹.
                    let mut hfull = super::congruence(&minv, &p);
                    hfull.iter_mut().flatten().for_each(|v| *v *= area);
                    let t = tri_hinges.len() as u32;
                    let ids = [hs[0].unwrap(), hs[1].unwrap(), hs[2].unwrap()];
                    for (local, &h) in ids.iter().enumerate() {
                        hinge_tris[h as usize][fill[h as usize]] = (t, local as u8);
                        fill[h as usize] += 1;
                    }
                    tri_hinges.push(ids);
                    tri_nodes.push(*tri);
                    let s = |i: usize, j: usize| 0.5 * (hfull[i][j] + hfull[j][i]);
                    hm.push([s(0, 0), s(0, 1), s(0, 2), s(1, 1), s(1, 2), s(2, 2)]);
                }
                None => {
                    for h in hs.into_iter().flatten() {
                        let h = h as usize;
                        hinge_tris[h][fill[h]] = (NONE, 0);
                        fill[h] += 1;
                    }
                }
            }
        }
        let n = tri_hinges.len();
        PlateBending {
            hinges: topo.hinges.clone(),
            rest,
            colors: topo.hinge_colors.clone(),
            tri_hinges,
            tri_nodes,
            h: hm,
            hinge_tris,
            dtheta: vec![0.0; nh],
            q: vec![[0.0; 3]; n],
            scratch: vec![0.0; par::chunks_for(n.max(nh))],
        }
    }

    /// M_T⁻¹ for triangle `tri` with hinges `hs` (None if M_T is singular).
    fn linear_map(x0: &[DVec3], tri: &[u32; 3], hs: &[u32], topo: &Topology) -> Option<[[f64; 3]; 3]> {
        let pts = tri.map(|i| x0[i as usize]);
        let fr = Frame::of(pts);
        let size = ((pts[1] - pts[0]).cross(pts[2] - pts[0]).length() * 0.5).sqrt();
        // Each hinge's four nodes in T's plane, the neighbour unfolded.
        let hinge_pts: Vec<[DVec2; 4]> = hs
            .iter()
            .map(|&h| {
                let nodes = topo.hinges[h as usize];
                nodes.map(|v| {
                    if tri.contains(&v) {
                        fr.local(x0[v as usize])
                    } else {
                        let (a, b) = (fr.local(x0[nodes[0] as usize]), fr.local(x0[nodes[1] as usize]));
                        let pa = x0[nodes[0] as usize];
                        let e3 = (x0[nodes[1] as usize] - pa).normalize();
                        let p = x0[v as usize];
                        let along = (p - pa).dot(e3);
                        let dist = ((p - pa) - e3 * along).length();
                        let e = (b - a).normalize();
                        let mut u = DVec2::new(-e.y, e.x);
                        // Away from T's own third corner.
                        let third = tri.iter().find(|&&w| w != nodes[0] && w != nodes[1]).unwrap();
                        if (fr.local(x0[*third as usize]) - a).dot(u) > 0.0 {
                            u = -u;
                        }
                        a + e * along + u * dist
                    }
                })
            })
            .collect();
        let eps = 1e-4 / size;
        let basis = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut m = [[0.0; 3]; 3];
        for (k, b) in basis.iter().enumerate() {
            for (i, q) in hinge_pts.iter().enumerate() {
                let th = |s: f64| {
                    let p3 = q.map(|p| {
                        let w = 0.5 * s * (b[0] * p.x * p.x + 2.0 * b[1] * p.x * p.y + b[2] * p.y * p.y);
                        DVec3::new(p.x, p.y, w)
                    });
                    angle(p3[0], p3[1], p3[2], p3[3])
                };
                m[i][k] = (th(eps) - th(-eps)) / (2.0 * eps);
            }
        }
        invert3(&m)
    }

    /// The largest effective hinge constant (J): for each hinge the sum,
    /// over its tensor triangles, of the absolute row of H_T that belongs
    /// to it (a Gershgorin bound of its stiffness in ψ, coupling
    /// included). The time step uses it in place of the lattice's K.
    pub fn max_hinge_constant(&self) -> f64 {
        self.hinge_constants().fold(0.0, f64::max)
    }

    /// Per node, the largest effective hinge constant of the hinges whose
    /// four-node stencil holds it ([`Self::max_hinge_constant`] per node,
    /// for a time step with per-node masses).
    pub fn node_hinge_constants(&self, nodes: usize) -> Vec<f64> {
        let mut out = vec![0.0f64; nodes];
        for (h, k) in self.hinges.iter().zip(self.hinge_constants()) {
            for &n in h {
                out[n as usize] = out[n as usize].max(k);
            }
        }
        out
    }

    fn hinge_constants(&self) -> impl Iterator<Item = f64> + '_ {
        self.hinge_tris.iter().map(|pairs| {
            pairs
                .iter()
                .filter(|(t, _)| *t != NONE)
                .map(|&(t, i)| {
                    let [h11, h12, h13, h22, h23, h33] = self.h[t as usize];
                    let rows = [[h11, h12, h13], [h12, h22, h23], [h13, h23, h33]];
                    rows[i as usize].iter().map(|v| v.abs()).sum::<f64>()
                })
                .sum::<f64>()
        })
    }

    /// The element (Irons–Treharne) bound on the largest eigenvalue of
    /// M⁻¹K (1/s²), K the rest stiffness of this plate together with its
    /// boundary hinges (constant `kh` times [`boundary_hinge_weights`], as
    /// [`super::continuum_terms_of`] builds them), M the node masses
    /// `masses` (kg), at the rest shape `x0`. At rest each tensor triangle
    /// stiffens as Jᵀ H_T J (J: the rest gradients of its three hinge
    /// angles) and each boundary hinge as w K ∇θ∇θᵀ; node k's mass is
    /// shared among these elements in proportion to the trace of their
    /// diagonal block of k, and the bound is the largest element
    /// eigenvalue, that of the 3×3 Lᵀ G L (H = L Lᵀ, G = J M_e⁻¹ Jᵀ). None
    /// if an H_T is not positive definite.
    pub fn element_frequency_bound(&self, x0: &[DVec3], kh: f64, masses: &[f64]) -> Option<f64> {
        let mut elements: Vec<super::rest_hinges::HingeElement> = self
            .tri_hinges
            .iter()
            .zip(&self.h)
            .map(|(hs, &[h11, h12, h13, h22, h23, h33])| {
                (hs.to_vec(), [[h11, h12, h13], [h12, h22, h23], [h13, h23, h33]])
            })
            .collect();
        for (h, w) in boundary_hinge_weights(self).into_iter().enumerate() {
            if w > 0.0 {
                elements.push(super::rest_hinges::single_hinge(h, w * kh));
            }
        }
        super::rest_hinges::hinge_elements_frequency_bound(&self.hinges, x0, &elements, masses)
    }

    /// Number of triangles with a curvature tensor.
    pub fn tensor_triangles(&self) -> usize {
        self.tri_hinges.len()
    }

    /// Δθ_h = θ_h − θ₀_h of every hinge into `dtheta`.
    fn fill_dtheta(&self, x: &[DVec3], dtheta: &mut [f64]) {
        let out = SharedMut::new(dtheta);
        let (hinges, rest) = (&self.hinges, &self.rest);
        par::chunked_for(hinges.len(), |r| {
            for h in r {
                let [a, b, c, d] = hinges[h].map(|i| x[i as usize]);
                // SAFETY: each index is written by one chunk only.
                unsafe { *out.get(h) = angle(a, b, c, d) - rest[h] };
            }
        });
    }

    /// Energy of tensor triangle `t` and ∂E/∂θ of its three hinges, from
    /// their Δθ: E = ½ [Σᵢ Hᵢᵢ ψᵢ² + Σ_{i≠j} Hᵢⱼ sᵢ sⱼ] with ψ = 2 sin(Δθ/2)
    /// and s = sin Δθ (both Δθ + O(Δθ³)), continuous and ≥ 0 for all
    /// angles (H is positive definite and |s| ≤ |ψ|).
    #[inline(always)]
    fn tri_energy_and_q(&self, dtheta: &[f64], t: usize) -> (f64, [f64; 3]) {
        let d = self.tri_hinges[t].map(|h| dtheta[h as usize]);
        let [h11, h12, h13, h22, h23, h33] = self.h[t];
        let (mut psi, mut dpsi, mut s, mut ds) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
        for i in 0..3 {
            let (sh, ch) = (0.5 * d[i]).sin_cos();
            psi[i] = 2.0 * sh;
            dpsi[i] = ch;
            s[i] = 2.0 * sh * ch;
            ds[i] = ch * ch - sh * sh;
        }
        let e = 0.5 * (h11 * psi[0] * psi[0] + h22 * psi[1] * psi[1] + h33 * psi[2] * psi[2])
            + h12 * s[0] * s[1]
            + h13 * s[0] * s[2]
            + h23 * s[1] * s[2];
        let q = [
            h11 * psi[0] * dpsi[0] + ds[0] * (h12 * s[1] + h13 * s[2]),
            h22 * psi[1] * dpsi[1] + ds[1] * (h12 * s[0] + h23 * s[2]),
            h33 * psi[2] * dpsi[2] + ds[2] * (h13 * s[0] + h23 * s[1]),
        ];
        (e, q)
    }

    /// Energy of every tensor triangle (cold path).
    fn triangle_energies(&self, x: &[DVec3]) -> Vec<f64> {
        let mut dtheta = vec![0.0; self.hinges.len()];
        self.fill_dtheta(x, &mut dtheta);
        (0..self.tri_hinges.len())
            .map(|t| self.tri_energy_and_q(&dtheta, t).0)
            .collect()
    }
}

/// Inverse of a 3×3 matrix, None if it is (nearly) singular.
fn invert3(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let c = |i: usize, j: usize| {
        let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
        let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
        m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]
    };
    let det = m[0][0] * c(0, 0) + m[0][1] * c(0, 1) + m[0][2] * c(0, 2);
    let scale = m.iter().flatten().fold(0.0f64, |s, v| s.max(v.abs()));
    if !det.is_finite() || det.abs() <= 1e-9 * scale.powi(3) {
        return None;
    }
    let mut inv = [[0.0; 3]; 3];
    for (i, row) in inv.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = c(j, i) / det;
        }
    }
    Some(inv)
}

impl ForceTerm for PlateBending {
    fn name(&self) -> &'static str {
        "plate_bending"
    }
    fn kind(&self) -> EnergyKind {
        EnergyKind::Bending
    }

    fn add_forces(&mut self, x: &[DVec3], f: &mut [DVec3]) -> f64 {
        let mut dtheta = std::mem::take(&mut self.dtheta);
        self.fill_dtheta(x, &mut dtheta);
        // ∂E/∂ψ per triangle, and the energy.
        let n = self.tri_hinges.len();
        let mut q = std::mem::take(&mut self.q);
        let mut scratch = std::mem::take(&mut self.scratch);
        let qp = SharedMut::new(&mut q);
        let total = par::chunked_sum(n, &mut scratch, |r| {
            let mut e = 0.0;
            for t in r {
                let (et, qt) = self.tri_energy_and_q(&dtheta, t);
                // SAFETY: each index is written by one chunk only.
                unsafe { *qp.get(t) = qt };
                e += et;
            }
            e
        });
        // Scatter per hinge colour: −(Σ_T ∂E_T/∂θ) ∇θ.
        let fp = SharedMut::new(f);
        for c in 0..self.colors.colors() {
            let range = self.colors.range(c);
            let (hinges, ht, q) = (&self.hinges, &self.hinge_tris, &q);
            par::chunked_for(range.len(), |r| {
                for h in r.start + range.start..r.end + range.start {
                    let coef: f64 = ht[h]
                        .iter()
                        .filter(|(t, _)| *t != NONE)
                        .map(|&(t, i)| q[t as usize][i as usize])
                        .sum();
                    if coef == 0.0 {
                        continue;
                    }
                    let [i1, i2, i3, i4] = hinges[h].map(|i| i as usize);
                    let g = angle_gradient(x[i1], x[i2], x[i3], x[i4]);
                    let w = -coef;
                    // SAFETY: within one colour no two hinges share a node.
                    unsafe {
                        *fp.get(i1) += g[0] * w;
                        *fp.get(i2) += g[1] * w;
                        *fp.get(i3) += g[2] * w;
                        *fp.get(i4) += g[3] * w;
                    }
                }
            });
        }
        self.q = q;
        self.dtheta = dtheta;
        self.scratch = scratch;
        total
    }

    fn energy(&self, x: &[DVec3]) -> f64 {
        self.triangle_energies(x).iter().sum()
    }

    fn node_energies(&self, x: &[DVec3], out: &mut [f64]) {
        for (e, nodes) in self.triangle_energies(x).into_iter().zip(&self.tri_nodes) {
            for &i in nodes {
                out[i as usize] += e / 3.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forces::fd;
    use crate::forces::membrane::tests::{area_of, jittered_lattice, right_triangle_grid};
    use crate::forces::rest_hinges::RestHinges;
    use crate::lattice::{Shape, generate, keyed_uniform};

    fn lattice() -> (Topology, Vec<DVec3>) {
        let m = generate(Shape::Hexagon { diagonal: 1.6 }, 0.1, 0.0);
        (Topology::build(m.node_count(), &m.triangles).unwrap(), m.reference)
    }

    fn meshes() -> Vec<(&'static str, (Topology, Vec<DVec3>))> {
        vec![
            ("equilateral", lattice()),
            ("right triangles", right_triangle_grid(16, 0.1)),
            ("jittered 0.3 a", jittered_lattice(0.3, 1.0)),
            ("stretched 1.6", jittered_lattice(0.0, 1.6)),
            ("stretched 1.6, jittered 0.2 a", jittered_lattice(0.2, 1.6)),
        ]
    }

    /// Rolled onto a cylinder of radius r whose axis lies in the plane at
    /// `deg` degrees from y (the curvature along the direction `deg` from x).
    fn rolled(x: &[DVec3], r: f64, deg: f64) -> Vec<DVec3> {
        let (s, c) = deg.to_radians().sin_cos();
        x.iter()
            .map(|p| {
                let (u, v) = (c * p.x + s * p.y, -s * p.x + c * p.y);
                let phi = u / r;
                let (uu, z) = (r * phi.sin(), r * (1.0 - phi.cos()));
                DVec3::new(c * uu - s * v, s * uu + c * v, z)
            })
            .collect()
    }

    fn tensor_area(p: &PlateBending, x0: &[DVec3]) -> f64 {
        area_of(&p.tri_nodes, x0)
    }

    #[test]
    fn plate_bending_forces_are_the_energy_gradient_on_irregular_and_curved_meshes() {
        for (name, (topo, flat)) in meshes().into_iter().skip(1).take(3) {
            for rest in [flat.clone(), rolled(&flat, 0.8, 20.0)] {
                let mut x = rest.clone();
                for (i, p) in x.iter_mut().enumerate() {
                    let i = i as u64;
                    *p += DVec3::new(keyed_uniform(6, 0, i), keyed_uniform(6, 1, i), keyed_uniform(6, 2, i)) * 0.02;
                }
                let mut p = PlateBending::new(&topo, &rest, 0.7, 1.0 / 3.0);
                assert!(p.tensor_triangles() > topo.triangles.len() / 2, "{name}");
                let nodes: Vec<usize> = (0..x.len()).step_by(2).collect();
                let err = fd::max_rel_error(&mut p, &x, &nodes, 1e-7);
                assert!(err < 1e-6, "{name}: relative error {err}");
                let mut f0 = vec![DVec3::ZERO; x.len()];
                let e0 = p.add_forces(&rest, &mut f0);
                let f0max = f0.iter().map(|v| v.length()).fold(0.0, f64::max);
                assert!(
                    e0.abs() < 1e-24 && f0max < 1e-12,
                    "{name}: rest E = {e0}, |F| = {f0max}"
                );
            }
        }
    }

    #[test]
    fn plate_bending_is_smooth_and_its_gradient_exact_through_a_hinge_folded_flat() {
        // The grid folded about the line x = 0.2 by φ (a row of hinges at
        // Δθ = ±φ); through φ = π the energy is continuous and smooth.
        let (topo, flat) = right_triangle_grid(4, 0.1);
        let fold = |phi: f64| -> Vec<DVec3> {
            flat.iter()
                .map(|p| {
                    if p.x > 0.2 + 1e-9 {
                        let u = p.x - 0.2;
                        DVec3::new(0.2 + u * phi.cos(), p.y, u * phi.sin())
                    } else {
                        *p
                    }
                })
                .collect()
        };
        let mut p = PlateBending::new(&topo, &flat, 1.0, 1.0 / 3.0);
        let pi = std::f64::consts::PI;
        let (e_lo, e_hi, e_mid) = (
            p.energy(&fold(pi - 1e-4)),
            p.energy(&fold(pi + 1e-4)),
            p.energy(&fold(pi)),
        );
        assert!(
            e_mid > 0.0 && (e_lo - e_hi).abs() < 1e-6 * e_mid,
            "{e_lo} {e_mid} {e_hi}"
        );
        // A triangle whose first hinge passes through ±π while the other two
        // are bent: Δθ jumps from π to −π, the energy must not (ψ-only
        // cross terms would flip sign there).
        let t = 0;
        let mut d = vec![0.0; topo.hinges.len()];
        let [ha, hb, hc] = p.tri_hinges[t].map(|h| h as usize);
        (d[hb], d[hc]) = (1.0, -0.7);
        d[ha] = pi - 1e-6;
        let (e1, _) = p.tri_energy_and_q(&d, t);
        d[ha] = -pi + 1e-6;
        let (e2, _) = p.tri_energy_and_q(&d, t);
        assert!(e1 > 0.0 && (e1 - e2).abs() < 1e-5 * e1, "{e1} vs {e2}");
        for phi in [2.0, 3.0, pi - 0.02, 3.3] {
            let mut x = fold(phi);
            for (i, q) in x.iter_mut().enumerate() {
                let i = i as u64;
                *q += DVec3::new(keyed_uniform(8, 0, i), keyed_uniform(8, 1, i), keyed_uniform(8, 2, i)) * 0.003;
            }
            let nodes: Vec<usize> = (0..x.len()).collect();
            let err = fd::max_rel_error(&mut p, &x, &nodes, 1e-7);
            assert!(err < 1e-6, "fold {phi}: relative error {err}");
        }
    }

    #[test]
    fn a_uniform_curvature_costs_the_plate_s_energy_on_any_mesh_where_the_lattice_hinges_miss_it() {
        // κ = √3 K/2, ν = 1/3. Cylinder of radius R: κ/(2R²) per area;
        // sphere: (κ/2)(4 − 2(1 − ν))/R² per area.
        let (kh, nu) = (1.0, 1.0 / 3.0);
        let kappa = 3f64.sqrt() * kh / 2.0;
        let r = 5.0;
        let mut hinge_spread = Vec::new();
        for (name, (topo, x0)) in meshes() {
            let plate = PlateBending::new(&topo, &x0, kappa, nu);
            let area = tensor_area(&plate, &x0);
            let hinges = RestHinges::new(&topo, &x0, kh);
            let hinge_area: f64 = topo
                .hinges
                .iter()
                .map(|h| {
                    let [x1, x2, x3, x4] = h.map(|i| x0[i as usize]);
                    let e = x2 - x1;
                    0.5 * (e.cross(x3 - x1).length() + (x4 - x2).cross(e).length()) / 3.0
                })
                .sum();
            let mut lat = Vec::new();
            for deg in [0.0, 30.0, 45.0, 60.0, 90.0, 135.0] {
                let x = rolled(&x0, r, deg);
                let ratio = plate.energy(&x) / (area * kappa / (2.0 * r * r));
                // Measured: 1 − 10⁻⁴ … 1 − 10⁻⁵ (the third-order terms).
                assert!((ratio - 1.0).abs() < 3e-4, "{name}, cylinder at {deg}°: {ratio}");
                lat.push(hinges.energy(&x) / (hinge_area * kappa / (2.0 * r * r)));
            }
            // A sphere of radius 50 (slopes ≤ 0.02: first order holds).
            let rs = 50.0;
            let xs: Vec<DVec3> = x0
                .iter()
                .map(|p| {
                    let s = p.length();
                    let k = if s > 0.0 { rs * (s / rs).sin() / s } else { 1.0 };
                    DVec3::new(p.x * k, p.y * k, rs * (1.0 - (s / rs).cos()))
                })
                .collect();
            let want = area * kappa / 2.0 * (4.0 - 2.0 * (1.0 - nu)) / (rs * rs);
            let ratio = plate.energy(&xs) / want;
            assert!((ratio - 1.0).abs() < 3e-4, "{name}, sphere: {ratio}");
            let (lo, hi) = lat
                .iter()
                .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
            hinge_spread.push((name, lo, hi));
        }
        // The lattice hinges: exact on the equilateral lattice only (measured
        // 1.130–1.167 on right triangles, 1.134–1.174 jittered, 0.625–2.43
        // stretched).
        assert!(
            hinge_spread[0].1 > 0.999 && hinge_spread[0].2 < 1.001,
            "{hinge_spread:?}"
        );
        for &(name, lo, hi) in &hinge_spread[1..] {
            assert!(hi > 1.1 || lo < 0.9, "{name}: lattice hinges {lo}–{hi}");
        }
    }

    #[test]
    fn the_boundary_triangles_keep_half_lattice_hinges_and_the_whole_is_stable() {
        let (topo, x0) = right_triangle_grid(8, 0.1);
        let plate = PlateBending::new(&topo, &x0, 1.0, 1.0 / 3.0);
        let w = boundary_hinge_weights(&plate);
        // Every hinge is held: by a tensor triangle or by half a hinge.
        for (h, pairs) in plate.hinge_tris.iter().enumerate() {
            let tensors = pairs.iter().filter(|(t, _)| *t != NONE).count();
            assert_eq!(w[h], 0.5 * (2 - tensors) as f64);
        }
        let boundary_tris = topo.triangles.len() - plate.tensor_triangles();
        assert!(boundary_tris > 0 && w.iter().filter(|&&v| v > 0.0).count() > 0);
        // No zero modes but the three rigid ones: the out-of-plane
        // stiffness (central differences of the forces) has exactly three
        // eigenvalues at zero.
        let (topo, x0) = right_triangle_grid(4, 0.1);
        let mut plate = PlateBending::new(&topo, &x0, 1.0, 1.0 / 3.0);
        let mut hinges = RestHinges::with_weights(&topo, &x0, 1.0, boundary_hinge_weights(&plate));
        let n = x0.len();
        let d = 1e-6;
        let mut k = vec![vec![0.0; n]; n];
        for j in 0..n {
            let mut fz = [vec![DVec3::ZERO; n], vec![DVec3::ZERO; n]];
            for (s, f) in [1.0, -1.0].iter().zip(fz.iter_mut()) {
                let mut x = x0.clone();
                x[j].z += s * d;
                plate.add_forces(&x, f);
                hinges.add_forces(&x, f);
            }
            for i in 0..n {
                k[i][j] = -(fz[0][i].z - fz[1][i].z) / (2.0 * d);
            }
        }
        let mut ev = jacobi_eigenvalues(k);
        ev.sort_by(f64::total_cmp);
        let top = ev[n - 1];
        assert!(ev[..3].iter().all(|v| v.abs() < 1e-6 * top), "{ev:?}");
        assert!(ev[3] > 1e-3 * top, "a soft mode: {ev:?}");
    }

    #[test]
    fn the_bending_element_bound_covers_the_fastest_bending_mode_and_is_the_lattice_s_64k_over_a_squared() {
        use crate::forces::membrane::tests::largest_eigenvalue;
        use crate::forces::rest_hinges::{hinge_elements_frequency_bound, single_hinge};
        // The lattice's hinges with equal masses: 64 K/(a² m), the bound
        // of setup::hinge_stiffness_bound, at the interior.
        let (topo, x0) = lattice();
        let (k, m) = (2.0, 3.0);
        let elements: Vec<_> = (0..topo.hinges.len()).map(|h| single_hinge(h, k)).collect();
        let b = hinge_elements_frequency_bound(&topo.hinges, &x0, &elements, &vec![m; x0.len()]).unwrap();
        let want = crate::setup::hinge_stiffness_bound(k, 1.0, 0.1) / m;
        assert!((b / want - 1.0).abs() < 1e-9, "{b} vs {want}");
        // The plate and its boundary hinges on irregular meshes, with
        // masses ∝ the nodes' areas: above the largest eigenvalue of the
        // mass-weighted rest stiffness, and within 2× of it where the
        // largest hinge constant over the shortest edge gives up to 9×.
        for (name, (topo, x0)) in meshes() {
            let (kappa, kh) = (1.0, 2.0 / 3f64.sqrt());
            let mut plate = PlateBending::new(&topo, &x0, kappa, 1.0 / 3.0);
            let mut hinges = RestHinges::with_weights(&topo, &x0, kh, boundary_hinge_weights(&plate));
            let masses = crate::setup::node_areas(&x0, &topo.triangles);
            let bound = plate.element_frequency_bound(&x0, kh, &masses).unwrap();
            let exact = largest_eigenvalue(&mut [&mut plate, &mut hinges], &x0, &masses, 3000);
            let constants = plate.node_hinge_constants(x0.len());
            let old = crate::setup::node_frequency_bound(
                &topo,
                &x0,
                &masses,
                &vec![0.0; x0.len()],
                &constants.iter().map(|c| c.max(kh)).collect::<Vec<_>>(),
                0.0,
            );
            println!(
                "{name}: element bound / λ_max = {:.3}, the hinge bound's {:.3}",
                bound / exact,
                old / exact
            );
            assert!(bound >= exact && bound < 2.0 * exact, "{name}: {bound} vs {exact}");
        }
    }

    /// Eigenvalues of a symmetric matrix (cyclic Jacobi rotations).
    fn jacobi_eigenvalues(mut a: Vec<Vec<f64>>) -> Vec<f64> {
        let n = a.len();
        for _ in 0..100 {
            let off: f64 = (0..n)
                .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
                .map(|(i, j)| a[i][j] * a[i][j])
                .sum();
            if off < 1e-24 * (0..n).map(|i| a[i][i] * a[i][i]).sum::<f64>() {
                break;
            }
            for p in 0..n {
                for q in p + 1..n {
                    if a[p][q].abs() < 1e-300 {
                        continue;
                    }
                    let theta = 0.5 * (a[q][q] - a[p][p]) / a[p][q];
                    let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                    let t = if theta == 0.0 { 1.0 } else { t };
                    let c = 1.0 / (t * t + 1.0).sqrt();
                    let s = t * c;
                    for row in a.iter_mut() {
                        let (akp, akq) = (row[p], row[q]);
                        row[p] = c * akp - s * akq;
                        row[q] = s * akp + c * akq;
                    }
                    let (rp, rq) = (a[p].clone(), a[q].clone());
                    for (k, (apk, aqk)) in rp.into_iter().zip(rq).enumerate() {
                        a[p][k] = c * apk - s * aqk;
                        a[q][k] = s * apk + c * aqk;
                    }
                }
            }
        }
        (0..n).map(|i| a[i][i]).collect()
    }
}
