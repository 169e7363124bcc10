//! Constant-strain-triangle membrane (compressible neo-Hookean, plane
//! stress at small strain): the in-plane energy of an imported mesh of any
//! triangle shapes with the continuum's Young modulus and Poisson ratio.
//!
//! Each triangle t, with rest area A₀ and reference edge vectors E₁ = X₂ − X₁,
//! E₂ = X₃ − X₁ written in its own plane as the columns of the 2×2 matrix D,
//! has the right Cauchy–Green tensor C = D⁻ᵀ M D⁻¹, with M the Gram matrix
//! of the deformed edges a = x₂ − x₁, b = x₃ − x₁ (M₁₁ = a·a, M₁₂ = a·b,
//! M₂₂ = b·b), and the energy
//!
//! E_t = h A₀ [ (μ/2)(tr C − 2 − ln det C) + (λ/8)(ln det C)² ],
//! λ = Yν/(1 − ν²),  μ = Y/(2(1 + ν))
//!
//! (stored as λh and μh, N/m). To second order in the Green strain
//! G = (C − I)/2 this is (λ/2)(tr G)² + μ tr(G²): plane-stress linear
//! elasticity with 2D modulus Y h and Poisson ratio ν. Under any affine
//! deformation C is the continuum's, so the energy is exact whatever the
//! triangles' shapes. Unlike St Venant–Kirchhoff (quadratic in G), whose
//! compressive stress peaks at a stretch of 1/√3 and then falls, so that a
//! crumpled sheet's squeezed triangles collapse, the energy grows without
//! bound as a triangle's area goes to zero (det C → 0); an inverted or
//! degenerate triangle gives NaN, which the run's checks stop on.
//! Gradient: with the second Piola–Kirchhoff stress
//! S = 2 ∂W/∂C = μ (I − C⁻¹) + (λ/2) ln(det C) C⁻¹ and
//! Q = (h A₀/2) D⁻¹ S D⁻ᵀ, ∂E/∂a = 2(Q₁₁ a + Q₁₂ b), ∂E/∂b = 2(Q₁₂ a + Q₂₂ b),
//! and node 1 takes minus their sum. A rigid motion leaves M, hence E,
//! unchanged.

use super::{EnergyKind, ForceTerm};
use crate::par::{self, SharedMut};
use crate::topology::{Coloring, Topology, greedy_color};
use glam::DVec3;

pub struct Membrane {
    tris: Vec<[u32; 3]>,
    /// D⁻¹ of each triangle, row-major [[p, q], [0, s]] (D is upper
    /// triangular in the frame whose first axis is E₁).
    dinv: Vec<[f64; 3]>,
    /// Rest area A₀ (m²).
    rest_area: Vec<f64>,
    colors: Coloring,
    /// λh and μh (N/m).
    pub lambda: f64,
    pub mu: f64,
    scratch: Vec<f64>,
}

/// Right Cauchy–Green tensor (C₁₁, C₁₂, C₂₂) of one triangle.
#[inline(always)]
fn cauchy_green(dinv: &[f64; 3], a: DVec3, b: DVec3) -> (f64, f64, f64) {
    let [p, q, s] = *dinv;
    let (m11, m12, m22) = (a.dot(a), a.dot(b), b.dot(b));
    // C = D⁻ᵀ M D⁻¹ with D⁻¹ = [[p, q], [0, s]].
    let c11 = p * p * m11;
    let c12 = p * (q * m11 + s * m12);
    let c22 = q * q * m11 + 2.0 * q * s * m12 + s * s * m22;
    (c11, c12, c22)
}

/// x − ln(1 + x), without cancellation for small x.
#[inline(always)]
fn x_minus_ln1p(x: f64) -> f64 {
    if x.abs() < 1e-2 {
        // x²/2 − x³/3 + … − x⁹/9: truncation below 10⁻¹⁴ relative.
        let mut term = x;
        let mut sum = 0.0;
        for k in 2..10 {
            term *= -x;
            sum -= term / k as f64;
        }
        sum
    } else {
        x - x.ln_1p()
    }
}

/// Energy density W (per rest area, N/m) and the stress S = 2 ∂W/∂C for
/// the Cauchy–Green tensor C = I + 2G, computed from G so that both vanish
/// to rounding at rest: with x = det C − 1 = 2 tr G + 4 det G,
/// W = (μ/2)(x − ln(1 + x)) − 2μ det G + (λ/8) ln²(1 + x)
/// (= (μ/2)(tr C − 2 − ln det C) + (λ/8) ln² det C), and
/// S = μ (I − C⁻¹) + (λ/2) ln(det C) C⁻¹.
#[inline(always)]
fn neo_hookean(lambda: f64, mu: f64, c: (f64, f64, f64)) -> (f64, (f64, f64, f64)) {
    let (g11, g12, g22) = (0.5 * (c.0 - 1.0), 0.5 * c.1, 0.5 * (c.2 - 1.0));
    let det_g = g11 * g22 - g12 * g12;
    let x = 2.0 * (g11 + g22) + 4.0 * det_g;
    let ln = x.ln_1p();
    let w = 0.5 * mu * x_minus_ln1p(x) - 2.0 * mu * det_g + 0.125 * lambda * ln * ln;
    let det = 1.0 + x;
    let half_l = 0.5 * lambda * ln;
    // det − C₂₂ and det − C₁₁, from G.
    let (d1, d2) = (2.0 * g11 * c.2 - 4.0 * g12 * g12, 2.0 * g22 * c.0 - 4.0 * g12 * g12);
    let s11 = (mu * d1 + half_l * c.2) / det;
    let s22 = (mu * d2 + half_l * c.0) / det;
    let s12 = (mu - half_l) * c.1 / det;
    (w, (s11, s12, s22))
}

impl Membrane {
    /// A membrane on every triangle of `topo`, its rest shape `x0`, of
    /// 2D Young modulus `yh` = Y h (N/m) and Poisson ratio `nu`.
    pub fn new(topo: &Topology, x0: &[DVec3], yh: f64, nu: f64) -> Self {
        let (perm, colors) = greedy_color(&topo.triangles, topo.nodes);
        let tris: Vec<[u32; 3]> = perm.iter().map(|&t| topo.triangles[t]).collect();
        let mut dinv = Vec::with_capacity(tris.len());
        let mut rest_area = Vec::with_capacity(tris.len());
        for t in &tris {
            let [x1, x2, x3] = t.map(|i| x0[i as usize]);
            let (e1, e2) = (x2 - x1, x3 - x1);
            let l1 = e1.length();
            let t1 = e1 / l1;
            let n = e1.cross(e2);
            let area = 0.5 * n.length();
            let t2 = n.cross(e1).normalize();
            let (d12, d22) = (e2.dot(t1), e2.dot(t2));
            // D = [[l1, d12], [0, d22]] → D⁻¹ = [[1/l1, −d12/(l1 d22)], [0, 1/d22]].
            dinv.push([1.0 / l1, -d12 / (l1 * d22), 1.0 / d22]);
            rest_area.push(area);
        }
        let max_color = (0..colors.colors()).map(|c| colors.range(c).len()).max().unwrap_or(0);
        Membrane {
            tris,
            dinv,
            rest_area,
            colors,
            lambda: yh * nu / (1.0 - nu * nu),
            mu: yh / (2.0 * (1.0 + nu)),
            scratch: vec![0.0; par::chunks_for(max_color)],
        }
    }

    fn triangle_energy(&self, x: &[DVec3], t: usize) -> f64 {
        let [x1, x2, x3] = self.tris[t].map(|i| x[i as usize]);
        self.rest_area[t] * neo_hookean(self.lambda, self.mu, cauchy_green(&self.dinv[t], x2 - x1, x3 - x1)).0
    }

    /// A bound on the largest eigenvalue of the term's stiffness at the
    /// rest shape times a node mass (N/m): ω² ≤ this / m. Block Gershgorin
    /// over the nodes: for each node the sum, over its triangles and their
    /// nodes j, of the Frobenius norm of the element's 2×2 in-plane
    /// stiffness block (i, j) (frame-independent), maximised over nodes.
    pub fn max_node_stiffness(&self, nodes: usize) -> f64 {
        self.node_stiffness(nodes).into_iter().fold(0.0, f64::max)
    }

    /// Each node's block row sum of the membrane's rest stiffness (N/m):
    /// the Gershgorin bound of its share, [`Self::max_node_stiffness`] per
    /// node (for a time step with per-node masses).
    pub fn node_stiffness(&self, nodes: usize) -> Vec<f64> {
        let mut rows = vec![0.0f64; nodes];
        for (t, tri) in self.tris.iter().enumerate() {
            let kel = self.element_stiffness(t);
            for (i, &node) in tri.iter().enumerate() {
                let mut sum = 0.0;
                for j in 0..3 {
                    let fro = (0..2)
                        .flat_map(|a| (0..2).map(move |bb| (a, bb)))
                        .map(|(a, bb)| kel[2 * i + a][2 * j + bb].powi(2))
                        .sum::<f64>()
                        .sqrt();
                    sum += fro;
                }
                rows[node as usize] += sum;
            }
        }
        rows
    }

    /// Plane-stress C (N/m) in Voigt form (engineering shear).
    fn plane_stress(&self) -> [[f64; 3]; 3] {
        let (l, m) = (self.lambda, self.mu);
        [[l + 2.0 * m, l, 0.0], [l, l + 2.0 * m, 0.0], [0.0, 0.0, m]]
    }

    /// B of triangle t: the map of its six in-plane nodal displacements
    /// (in the frame of D) to (ε₁₁, ε₂₂, 2ε₁₂). Shape-function gradients
    /// from D⁻¹: ∇N₂ = (p, q), ∇N₃ = (0, s), ∇N₁ = −∇N₂ − ∇N₃.
    fn strain_matrix(&self, t: usize) -> [[f64; 6]; 3] {
        let [p, q, s] = self.dinv[t];
        let g = [(-p, -q - s), (p, q), (0.0, s)];
        let mut b = [[0.0f64; 6]; 3];
        for (k, &(gx, gy)) in g.iter().enumerate() {
            b[0][2 * k] = gx;
            b[1][2 * k + 1] = gy;
            b[2][2 * k] = gy;
            b[2][2 * k + 1] = gx;
        }
        b
    }

    /// The in-plane rest stiffness A₀ Bᵀ C B (N/m) of triangle t.
    fn element_stiffness(&self, t: usize) -> [[f64; 6]; 6] {
        let mut k = super::congruence(&self.strain_matrix(t), &self.plane_stress());
        k.iter_mut().flatten().for_each(|v| *v *= self.rest_area[t]);
        k
    }

    /// The element (Irons–Treharne) bound on the largest eigenvalue of
    /// M⁻¹K, K the membrane's rest stiffness, M the node masses `masses`
    /// (kg): ω² ≤ max over triangles of the largest eigenvalue of
    /// M_t⁻¹ K_t, where node i's mass is shared among its triangles in
    /// proportion to their rest areas (m_i A_t / Σ A; a lumped mass
    /// ρ h Σ A/3 gives each triangle ρ h A_t/3). It holds because the
    /// Rayleigh quotient uᵀKu / uᵀMu = Σ_t u_tᵀK_t u_t / Σ_t u_tᵀM_t u_t
    /// is at most the largest of the per-triangle quotients. With
    /// K_t = A_t Bᵀ C B the eigenvalue is A_t times the largest of the
    /// 3×3 symmetric Lᵀ (B M_t⁻¹ Bᵀ) L, C = L Lᵀ. Unlike the row sums it
    /// does not add up the blocks of a node's neighbours (on an
    /// equilateral mesh with ν = 1/3 it is 12 (λ + μ)h/(ρ h a²)).
    pub fn element_frequency_bound(&self, masses: &[f64]) -> f64 {
        // Node k's share of triangle t: the trace of t's diagonal block of
        // k over the sum of those traces.
        let diag: Vec<[f64; 3]> = (0..self.tris.len())
            .map(|t| {
                let k = self.element_stiffness(t);
                [0, 1, 2].map(|i| k[2 * i][2 * i] + k[2 * i + 1][2 * i + 1])
            })
            .collect();
        let mut total = vec![0.0f64; masses.len()];
        for (tri, d) in self.tris.iter().zip(&diag) {
            for (&v, dv) in tri.iter().zip(d) {
                total[v as usize] += dv;
            }
        }
        let c = self.plane_stress();
        // Cholesky of C: [[a, 0, 0], [b, d, 0], [0, 0, e]].
        let a = c[0][0].sqrt();
        let b = c[1][0] / a;
        let d = (c[1][1] - b * b).sqrt();
        let e = c[2][2].sqrt();
        let l = [[a, 0.0, 0.0], [b, d, 0.0], [0.0, 0.0, e]];
        let mut worst = 0.0f64;
        for (t, tri) in self.tris.iter().enumerate() {
            let bm = self.strain_matrix(t);
            let inv_m: [f64; 3] = [0, 1, 2].map(|k| {
                let v = tri[k] as usize;
                total[v] / (masses[v] * diag[t][k])
            });
            // G = B M_t⁻¹ Bᵀ.
            let mut g = [[0.0f64; 3]; 3];
            for (r, gr) in g.iter_mut().enumerate() {
                for (s, v) in gr.iter_mut().enumerate() {
                    *v = (0..6).map(|dof| bm[r][dof] * inv_m[dof / 2] * bm[s][dof]).sum();
                }
            }
            // S = Lᵀ G L.
            let sm = super::congruence(&l, &g);
            worst = worst.max(self.rest_area[t] * symmetric3_largest_eigenvalue(sm));
        }
        worst
    }
}

/// The largest eigenvalue of a symmetric 3×3 matrix (the trigonometric
/// solution of its characteristic cubic).
pub fn symmetric3_largest_eigenvalue(a: [[f64; 3]; 3]) -> f64 {
    let p1 = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
    let q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    let p2 = (a[0][0] - q).powi(2) + (a[1][1] - q).powi(2) + (a[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    if p == 0.0 {
        return q;
    }
    let bm = |i: usize, j: usize| (a[i][j] - if i == j { q } else { 0.0 }) / p;
    let det = bm(0, 0) * (bm(1, 1) * bm(2, 2) - bm(1, 2) * bm(2, 1))
        - bm(0, 1) * (bm(1, 0) * bm(2, 2) - bm(1, 2) * bm(2, 0))
        + bm(0, 2) * (bm(1, 0) * bm(2, 1) - bm(1, 1) * bm(2, 0));
    let phi = (0.5 * det).clamp(-1.0, 1.0).acos() / 3.0;
    q + 2.0 * p * phi.cos()
}

impl ForceTerm for Membrane {
    fn name(&self) -> &'static str {
        "membrane"
    }
    fn kind(&self) -> EnergyKind {
        EnergyKind::Stretching
    }

    fn add_forces(&mut self, x: &[DVec3], f: &mut [DVec3]) -> f64 {
        let fp = SharedMut::new(f);
        let (lambda, mu) = (self.lambda, self.mu);
        let mut total = 0.0;
        for c in 0..self.colors.colors() {
            let r = self.colors.range(c);
            let tris = &self.tris[r.clone()];
            let dinv = &self.dinv[r.clone()];
            let vol = &self.rest_area[r];
            total += par::chunked_sum(tris.len(), &mut self.scratch, |range| {
                let mut e = 0.0;
                for ((t, di), &v) in tris[range.clone()].iter().zip(&dinv[range.clone()]).zip(&vol[range]) {
                    let [i1, i2, i3] = t.map(|i| i as usize);
                    let (a, b) = (x[i2] - x[i1], x[i3] - x[i1]);
                    let (w, (s11, s12, s22)) = neo_hookean(lambda, mu, cauchy_green(di, a, b));
                    e += v * w;
                    // Q = (v/2) D⁻¹ S D⁻ᵀ.
                    let [p, q, s] = *di;
                    // D⁻¹ S = [[p s11 + q s12, p s12 + q s22], [s s12, s s22]];
                    // (D⁻¹ S) D⁻ᵀ with D⁻ᵀ = [[p, 0], [q, s]] (symmetric).
                    let (r11, r12, r22) = (p * s11 + q * s12, p * s12 + q * s22, s * s22);
                    let q11 = 0.5 * v * (r11 * p + r12 * q);
                    let q12 = 0.5 * v * (r12 * s);
                    let q22 = 0.5 * v * (r22 * s);
                    let fa = -2.0 * (a * q11 + b * q12);
                    let fb = -2.0 * (a * q12 + b * q22);
                    // SAFETY: within one colour no two triangles share a node.
                    unsafe {
                        *fp.get(i2) += fa;
                        *fp.get(i3) += fb;
                        *fp.get(i1) -= fa + fb;
                    }
                }
                e
            });
        }
        total
    }

    fn energy(&self, x: &[DVec3]) -> f64 {
        (0..self.tris.len()).map(|t| self.triangle_energy(x, t)).sum()
    }

    fn node_energies(&self, x: &[DVec3], out: &mut [f64]) {
        for (t, tri) in self.tris.iter().enumerate() {
            let e = self.triangle_energy(x, t) / 3.0;
            for &i in tri {
                out[i as usize] += e;
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::forces::fd;
    use crate::forces::springs::Springs;
    use crate::lattice::{Shape, generate, keyed_uniform};

    /// A square grid of n × n cells of side `a`, each cell cut by one
    /// diagonal (alternating): a mesh of right isosceles triangles, the
    /// commonest irregular (non-equilateral) mesh.
    pub(crate) fn right_triangle_grid(n: usize, a: f64) -> (Topology, Vec<DVec3>) {
        let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
        let x: Vec<DVec3> = (0..=n)
            .flat_map(|j| (0..=n).map(move |i| DVec3::new(i as f64 * a, j as f64 * a, 0.0)))
            .collect();
        let mut t = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let (p, q, r, s) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                if (i + j) % 2 == 0 {
                    t.push([p, q, r]);
                    t.push([p, r, s]);
                } else {
                    t.push([p, q, s]);
                    t.push([q, r, s]);
                }
            }
        }
        (Topology::build(x.len(), &t).unwrap(), x)
    }

    /// The hexagonal lattice patch with every node moved in the plane by up
    /// to `jitter` × a (a random, non-equilateral mesh), optionally
    /// stretched along x by `stretch`.
    pub(crate) fn jittered_lattice(jitter: f64, stretch: f64) -> (Topology, Vec<DVec3>) {
        let a = 0.1;
        let m = generate(Shape::Hexagon { diagonal: 1.6 }, a, 0.0);
        let x = m
            .reference
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let i = i as u64;
                let d = DVec3::new(keyed_uniform(9, 0, i), keyed_uniform(9, 1, i), 0.0) * (jitter * a);
                let q = *p + d;
                DVec3::new(q.x * stretch, q.y, 0.0)
            })
            .collect();
        (Topology::build(m.node_count(), &m.triangles).unwrap(), x)
    }

    /// Rolled about an axis along x (radius r) after turning the mesh by
    /// `turn` in its plane, and creased.
    fn curved(x: &[DVec3], r: f64) -> Vec<DVec3> {
        x.iter()
            .map(|p| {
                let phi = p.y / r;
                let q = DVec3::new(p.x, r * phi.sin(), r * (1.0 - phi.cos()));
                if q.x > 0.3 {
                    DVec3::new(0.3 + (q.x - 0.3) * 0.8, q.y, q.z + (q.x - 0.3) * 0.6)
                } else {
                    q
                }
            })
            .collect()
    }

    /// Total area of the triangles `tris` at positions `x`.
    pub(crate) fn area_of(tris: &[[u32; 3]], x: &[DVec3]) -> f64 {
        tris.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| x[i as usize]);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// Neo-Hookean energy density of the continuum for the Cauchy–Green
    /// tensor (c11, c12, c22), written out again from the formula.
    fn continuum_density(yh: f64, nu: f64, c: (f64, f64, f64)) -> f64 {
        let (l, m) = (yh * nu / (1.0 - nu * nu), yh / (2.0 * (1.0 + nu)));
        let j = (c.0 * c.2 - c.1 * c.1).sqrt();
        0.5 * m * (c.0 + c.2 - 2.0 - 2.0 * j.ln()) + 0.5 * l * j.ln() * j.ln()
    }

    #[test]
    fn membrane_forces_are_the_energy_gradient_on_irregular_curved_meshes() {
        for (topo, flat) in [right_triangle_grid(6, 0.1), jittered_lattice(0.25, 1.4)] {
            let rest = curved(&flat, 0.5);
            let mut x = rest.clone();
            for (i, p) in x.iter_mut().enumerate() {
                let i = i as u64;
                *p += DVec3::new(keyed_uniform(5, 0, i), keyed_uniform(5, 1, i), keyed_uniform(5, 2, i)) * 0.02;
            }
            let mut m = Membrane::new(&topo, &rest, 2.0e3, 0.3);
            let nodes: Vec<usize> = (0..x.len()).collect();
            let err = fd::max_rel_error(&mut m, &x, &nodes, 1e-7);
            assert!(err < 1e-6, "relative error {err}");
            // The forces sum to zero and have no torque (rigid invariance).
            let mut f = vec![DVec3::ZERO; x.len()];
            m.add_forces(&x, &mut f);
            let fmax = f.iter().map(|v| v.length()).fold(0.0, f64::max);
            let sum: DVec3 = f.iter().copied().sum();
            let torque: DVec3 = x.iter().zip(&f).map(|(p, v)| p.cross(*v)).sum();
            assert!(
                sum.length() < 1e-10 * fmax && torque.length() < 1e-10 * fmax,
                "{sum} {torque}"
            );
            // At rest: no energy, no force.
            let mut f0 = vec![DVec3::ZERO; x.len()];
            let e0 = m.add_forces(&rest, &mut f0);
            let f0max = f0.iter().map(|v| v.length()).fold(0.0, f64::max);
            assert!(e0.abs() < 1e-20 && f0max < 1e-12 * fmax, "E = {e0}, |F| = {f0max}");
        }
    }

    #[test]
    fn membrane_energy_of_any_affine_strain_is_the_continuum_s_on_any_mesh() {
        let (yh, nu) = (1.5e3, 1.0 / 3.0);
        for (topo, x0) in [
            right_triangle_grid(5, 0.2),
            jittered_lattice(0.3, 1.0),
            jittered_lattice(0.1, 2.0),
        ] {
            let area = area_of(&topo.triangles, &x0);
            let mut m = Membrane::new(&topo, &x0, yh, nu);
            // Deformation gradients F (3 × 2, columns F e_x, F e_y): strains
            // along and across x, shear, and a large stretch, each then
            // turned by a rotation in space (no effect on G).
            let rot = glam::DQuat::from_euler(glam::EulerRot::XYZ, 0.4, -0.7, 1.1);
            for (fx, fy) in [
                (DVec3::new(1.01, 0.0, 0.0), DVec3::new(0.0, 1.0, 0.0)),
                (DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 0.98, 0.0)),
                (DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.02, 1.0, 0.0)),
                (DVec3::new(1.3, 0.1, 0.2), DVec3::new(-0.2, 0.9, 0.3)),
            ] {
                let x: Vec<DVec3> = x0.iter().map(|p| rot * (fx * p.x + fy * p.y)).collect();
                let c = (fx.dot(fx), fx.dot(fy), fy.dot(fy));
                let want = area * continuum_density(yh, nu, c);
                let got = m.energy(&x);
                let mut f = vec![DVec3::ZERO; x.len()];
                let hot = m.add_forces(&x, &mut f);
                assert!(
                    (got - want).abs() < 1e-10 * want && (hot - want).abs() < 1e-10 * want,
                    "{got} {hot} vs {want}"
                );
            }
        }
        // The continuum constants: a uniaxial strain ε along x with no
        // lateral strain stores Y h ε²/(2(1 − ν²)) per area; the same
        // strain with the lateral contraction −ν ε (uniaxial stress)
        // stores Y h ε²/2; an equibiaxial one Y h ε²/(1 − ν); a simple
        // shear γ stores μ h γ²/2 = Y h γ²/(4(1 + ν)).
        let eps: f64 = 1e-5;
        let w = |c| continuum_density(yh, nu, c);
        let rel = |a: f64, b: f64| (a - b).abs() / b;
        let sq = |e: f64| (1.0 + e) * (1.0 + e);
        assert!(rel(w((sq(eps), 0.0, 1.0)), yh * eps * eps / (2.0 * (1.0 - nu * nu))) < 1e-4);
        assert!(rel(w((sq(eps), 0.0, sq(-nu * eps))), yh * eps * eps / 2.0) < 1e-4);
        assert!(rel(w((sq(eps), 0.0, sq(eps))), yh * eps * eps / (1.0 - nu)) < 1e-4);
        assert!(rel(w((1.0, eps, 1.0 + eps * eps)), yh * eps * eps / (4.0 * (1.0 + nu))) < 1e-4);
        // Squeezed to a tenth of its area the energy keeps growing (St
        // Venant–Kirchhoff's would have passed its maximum and fallen).
        let squeeze = |s: f64| w((s * s, 0.0, s * s));
        assert!(squeeze(0.3) > squeeze(0.5) && squeeze(0.1) > 3.0 * squeeze(0.3));
    }

    #[test]
    fn on_the_equilateral_lattice_the_membrane_is_the_seung_springs_to_first_order() {
        // Y h = 2k/√3, ν = 1/3: each interior edge's spring (shared by two
        // triangles) and the two triangles' membranes have the same
        // small-strain energy; a boundary edge's spring has twice its one
        // triangle's share, so compare with the boundary springs halved.
        let m = generate(Shape::Hexagon { diagonal: 1.2 }, 0.1, 0.0);
        let topo = Topology::build(m.node_count(), &m.triangles).unwrap();
        let k = 3.0;
        let mut mem = Membrane::new(&topo, &m.reference, 2.0 * k / 3f64.sqrt(), 1.0 / 3.0);
        let springs = Springs::new(&topo, &m.reference, k);
        let mut count = std::collections::HashMap::new();
        for t in &topo.triangles {
            for (i, j) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *count.entry((i.min(j), i.max(j))).or_insert(0) += 1;
            }
        }
        let amp = 1e-6;
        let x: Vec<DVec3> = m
            .reference
            .iter()
            .enumerate()
            .map(|(i, p)| *p + DVec3::new(keyed_uniform(2, 0, i as u64), keyed_uniform(2, 1, i as u64), 0.0) * amp)
            .collect();
        let want: f64 = springs
            .edge_energies(&x)
            .map(|([i, j], e)| if count[&(i.min(j), i.max(j))] == 1 { 0.5 * e } else { e })
            .sum();
        let got = mem.energy(&x);
        assert!(want > 0.0 && (got - want).abs() < 1e-4 * want, "{got} vs {want}");
        // A membrane of another Poisson ratio is 100 tolerances away.
        let other = Membrane::new(&topo, &m.reference, 2.0 * k / 3f64.sqrt(), 0.0).energy(&x);
        assert!((other - want).abs() > 0.01 * want, "ν = 0: {other} vs {want}");
        let mut f = vec![DVec3::ZERO; x.len()];
        assert!((mem.add_forces(&x, &mut f) - got).abs() < 1e-12 * got);
    }

    /// The largest eigenvalue of M⁻¹K at the rest shape `x0` (masses
    /// `masses`): power iteration on M^-½ K M^-½, K v from central
    /// differences of the forces; the Rayleigh quotient.
    pub(crate) fn largest_eigenvalue(
        terms: &mut [&mut dyn ForceTerm],
        x0: &[DVec3],
        masses: &[f64],
        iterations: usize,
    ) -> f64 {
        let n = x0.len();
        let root_inv: Vec<f64> = masses.iter().map(|m| 1.0 / m.sqrt()).collect();
        let mut v: Vec<DVec3> = (0..n)
            .map(|i| {
                DVec3::new(
                    keyed_uniform(7, 0, i as u64),
                    keyed_uniform(7, 1, i as u64),
                    keyed_uniform(7, 2, i as u64),
                )
            })
            .collect();
        let mut lam = 0.0;
        for _ in 0..iterations {
            let norm = v.iter().map(|p| p.length_squared()).sum::<f64>().sqrt();
            v.iter_mut().for_each(|p| *p /= norm);
            let u: Vec<DVec3> = v.iter().zip(&root_inv).map(|(p, r)| *p * *r).collect();
            let d = 1e-7 / u.iter().map(|p| p.length()).fold(0.0, f64::max);
            let (mut fp, mut fm) = (vec![DVec3::ZERO; n], vec![DVec3::ZERO; n]);
            let xp: Vec<DVec3> = x0.iter().zip(&u).map(|(a, b)| *a + *b * d).collect();
            let xm: Vec<DVec3> = x0.iter().zip(&u).map(|(a, b)| *a - *b * d).collect();
            for t in terms.iter_mut() {
                t.add_forces(&xp, &mut fp);
                t.add_forces(&xm, &mut fm);
            }
            let kv: Vec<DVec3> = (0..n).map(|i| -(fp[i] - fm[i]) / (2.0 * d) * root_inv[i]).collect();
            lam = kv.iter().zip(&v).map(|(a, b)| a.dot(*b)).sum::<f64>();
            v = kv;
        }
        lam
    }

    #[test]
    fn the_largest_eigenvalue_of_a_symmetric_3x3_is_the_characteristic_cubic_s_root() {
        // diag(1, 4, 2) turned by a rotation: 4; a double root; a multiple
        // of the identity.
        let r = glam::DMat3::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 0.7);
        let a = r * glam::DMat3::from_diagonal(DVec3::new(1.0, 4.0, 2.0)) * r.transpose();
        let rows = |m: glam::DMat3| [0, 1, 2].map(|i| [0, 1, 2].map(|j| m.col(j)[i]));
        assert!((symmetric3_largest_eigenvalue(rows(a)) - 4.0).abs() < 1e-12);
        let b = r * glam::DMat3::from_diagonal(DVec3::new(3.0, 3.0, -2.0)) * r.transpose();
        assert!((symmetric3_largest_eigenvalue(rows(b)) - 3.0).abs() < 1e-12);
        assert_eq!(symmetric3_largest_eigenvalue(rows(glam::DMat3::IDENTITY * 2.5)), 2.5);
    }

    #[test]
    fn the_element_bound_of_one_triangle_is_its_largest_eigenvalue() {
        // One element: the Irons bound is exact. An equilateral triangle
        // of side a with masses m: 4 A (λ + μ)/(a² m); an obtuse one with
        // unequal masses against power iteration.
        let (yh, nu, a) = (1.0e3, 1.0 / 3.0, 0.1);
        let eq = vec![
            DVec3::ZERO,
            DVec3::new(a, 0.0, 0.0),
            DVec3::new(0.5 * a, 0.5 * 3f64.sqrt() * a, 0.0),
        ];
        let topo = Topology::build(3, &[[0, 1, 2]]).unwrap();
        let mut m = Membrane::new(&topo, &eq, yh, nu);
        let want = 4.0 * (3f64.sqrt() / 4.0 * a * a) * (m.lambda + m.mu) / (a * a * 2.0);
        let got = m.element_frequency_bound(&[2.0; 3]);
        assert!((got / want - 1.0).abs() < 1e-12, "{got} vs {want}");
        let exact = largest_eigenvalue(&mut [&mut m], &eq, &[2.0; 3], 400);
        assert!((got / exact - 1.0).abs() < 1e-5, "{got} vs {exact}");
        let obtuse = vec![
            DVec3::ZERO,
            DVec3::new(a, 0.0, 0.0),
            DVec3::new(1.4 * a, 0.3 * a, 0.1 * a),
        ];
        let mut m = Membrane::new(&topo, &obtuse, yh, nu);
        let masses = [1.0, 3.0, 0.5];
        let got = m.element_frequency_bound(&masses);
        let exact = largest_eigenvalue(&mut [&mut m], &obtuse, &masses, 2000);
        assert!((got / exact - 1.0).abs() < 1e-5, "{got} vs {exact}");
    }

    #[test]
    fn the_stiffness_bound_is_above_the_largest_eigenvalue_and_within_a_few_times_of_it() {
        for (topo, x0) in [right_triangle_grid(6, 0.1), jittered_lattice(0.3, 1.5)] {
            let x0 = curved(&x0, 0.7);
            let mut m = Membrane::new(&topo, &x0, 1.0e3, 1.0 / 3.0);
            let bound = m.max_node_stiffness(x0.len());
            // The largest eigenvalue of the stiffness (unit masses).
            let n = x0.len();
            let ones = vec![1.0; n];
            let lam = largest_eigenvalue(&mut [&mut m], &x0, &ones, 300);
            assert!(
                lam > 0.0 && bound >= lam && bound < 4.0 * lam,
                "bound {bound} vs λ_max {lam}"
            );
            // The element bound: above the largest eigenvalue and within 2×
            // of it, with unit masses and with masses ∝ the nodes' areas
            // (lumped). (The time step takes the smaller of it and the row
            // sums: on the jittered lattice with unit masses the row sums
            // are the tighter.)
            let elem = m.element_frequency_bound(&ones);
            assert!(elem >= lam && elem < 2.0 * lam, "element bound {elem} vs λ_max {lam}");
            let areas = crate::setup::node_areas(&x0, &topo.triangles);
            let lumped = m.element_frequency_bound(&areas);
            let exact = largest_eigenvalue(&mut [&mut m], &x0, &areas, 1000);
            let rows = m
                .node_stiffness(n)
                .iter()
                .zip(&areas)
                .map(|(s, a)| s / a)
                .fold(0.0, f64::max);
            assert!(
                lumped >= exact && lumped < 2.0 * exact && rows >= exact,
                "lumped: element bound {lumped} vs λ_max {exact}, rows {rows}"
            );
            println!(
                "element bound / λ_max = {:.3} (unit masses), {:.3} (lumped); row sums {:.3}, {:.3}",
                elem / lam,
                lumped / exact,
                bound / lam,
                rows / exact
            );
        }
    }
}
