//! Per-node fields of a sheet state: energy densities (stretching and
//! bending), mean and Gaussian curvature, strain and its invariants. The
//! snapshot writer puts them into every `.vtu`; `crumple analyze` computes
//! them again from a snapshot's positions.
//!
//! Conventions (see also `docs/analysis-numerics.md`):
//! * **Energy density** = the node's share of each force term's energy
//!   ([`ForceTerm::node_energies_split`]: half of every spring and hinge to
//!   each end node of its edge) divided by the node's **reference
//!   barycentric area** (a third of each incident triangle). So
//!   `Σ e_i A_i` is the term's energy exactly, and an interior node of a
//!   uniformly strained lattice has the continuum density.
//! * **Mean curvature** H by the cotangent formula (eq. 2.13, normalised
//!   by the mixed area), **positive where the sheet bends towards its
//!   normal**; the normal is `(p1 − p0) × (p2 − p0)` of the triangles,
//!   which are counter-clockwise in the reference, so it is `+z` on the
//!   flat sheet and the sign is consistent over the whole sheet. A cap
//!   opening towards `+z` (centre of curvature on the `+z` side) has
//!   `H = +1/R`; a cylinder has `|H| = 1/(2R)`.
//! * **Gaussian curvature** K by the angle deficit (eq. 2.14), over the
//!   mixed area.
//! * **Boundary nodes**: H and K are `NaN` there (the one-ring is open, the
//!   cotangent sum and the deficit measure the rim's geodesic curvature,
//!   not the surface), and the `boundary` field is 1. Nothing is
//!   extrapolated silently; pictures that need a value on the rim copy it
//!   from the adjacent interior and say so.
//! * **Strain**: Green–Lagrange `E = (FᵀF − I)/2` per triangle in the
//!   material frame (reference `x, y`), averaged to nodes weighted by
//!   reference area; invariants `tr E`, `det E` and the equivalent strain
//!   `√(tr² − 3 det)` are taken of the node tensor.
//!
//! Everything here is serial and in a fixed order, so the fields are the
//! same bits for any thread count.

use crate::analysis::curvature::curvatures;
use crate::analysis::mesh::barycentric_areas;
use crate::analysis::strain::{Strain, node_strains};
use crate::forces::ForceTerm;
use crate::output::vtk;
use glam::DVec3;

/// Per-node fields of one sheet state (see the module docs for units and
/// conventions).
#[derive(Clone, Debug, Default)]
pub struct NodeFields {
    /// Reference barycentric area per node (m²).
    pub area: Vec<f64>,
    /// Stretching energy density (J/m²).
    pub stretching: Vec<f64>,
    /// Bending energy density (J/m²).
    pub bending: Vec<f64>,
    /// Total elastic energy density (J/m²).
    pub total: Vec<f64>,
    /// Mean curvature H (1/m), `NaN` on boundary nodes.
    pub mean_curvature: Vec<f64>,
    /// Gaussian curvature K (1/m²), `NaN` on boundary nodes.
    pub gaussian_curvature: Vec<f64>,
    /// 1 on boundary nodes, 0 inside.
    pub boundary: Vec<f64>,
    /// Node strain tensors (material frame).
    pub strain: Vec<Strain>,
    /// `tr E` per node.
    pub strain_trace: Vec<f64>,
    /// `det E` per node.
    pub strain_det: Vec<f64>,
    /// Equivalent strain `√(tr² − 3 det)` per node.
    pub strain_equivalent: Vec<f64>,
}

/// Converts glam vectors to the arrays the analysis numerics take.
pub fn arrays(v: &[DVec3]) -> Vec<[f64; 3]> {
    v.iter().map(|p| p.to_array()).collect()
}

impl NodeFields {
    /// Computes every field for positions `x`, reference `x0`, `triangles`
    /// (counter-clockwise in the reference) and the elastic force terms.
    pub fn compute(x: &[DVec3], x0: &[DVec3], triangles: &[[u32; 3]], elastic: &[Box<dyn ForceTerm>]) -> NodeFields {
        let n = x.len();
        let mut stretching = vec![0.0; n];
        let mut bending = vec![0.0; n];
        for t in elastic {
            t.node_energies_split(x, &mut stretching, &mut bending);
        }
        Self::from_node_energies(x, x0, triangles, stretching, bending)
    }

    /// [`NodeFields::compute`] from per-node energies (J) that are already
    /// known (summed over the terms).
    pub fn from_node_energies(
        x: &[DVec3],
        x0: &[DVec3],
        triangles: &[[u32; 3]],
        mut stretching: Vec<f64>,
        mut bending: Vec<f64>,
    ) -> NodeFields {
        let pos = arrays(x);
        let reference = arrays(x0);
        let area = barycentric_areas(&reference, triangles);
        for ((s, b), &a) in stretching.iter_mut().zip(bending.iter_mut()).zip(&area) {
            // A node in no triangle has no area: its density is undefined.
            *s /= a;
            *b /= a;
        }
        let total = stretching.iter().zip(&bending).map(|(s, b)| s + b).collect();
        let c = curvatures(&pos, triangles);
        let strain = node_strains(&pos, &reference, triangles);
        NodeFields {
            area,
            stretching,
            bending,
            total,
            mean_curvature: c.mean,
            gaussian_curvature: c.gaussian,
            boundary: c.boundary.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect(),
            strain_trace: strain.iter().map(|s| s.trace()).collect(),
            strain_det: strain.iter().map(|s| s.det()).collect(),
            strain_equivalent: strain.iter().map(|s| s.equivalent()).collect(),
            strain,
        }
    }

    /// The scalar fields as snapshot arrays, in the order they are written.
    pub fn vtk_fields(&self) -> Vec<vtk::Field<'_>> {
        vec![
            vtk::Field::Scalar("energy_density", &self.total),
            vtk::Field::Scalar("stretching_energy_density", &self.stretching),
            vtk::Field::Scalar("bending_energy_density", &self.bending),
            vtk::Field::Scalar("mean_curvature", &self.mean_curvature),
            vtk::Field::Scalar("gaussian_curvature", &self.gaussian_curvature),
            vtk::Field::Scalar("boundary", &self.boundary),
            vtk::Field::Scalar("strain_trace", &self.strain_trace),
            vtk::Field::Scalar("strain_det", &self.strain_det),
            vtk::Field::Scalar("strain_equivalent", &self.strain_equivalent),
        ]
    }

    /// Total stretching and bending energies `Σ e_i A_i` (J).
    pub fn energies(&self) -> (f64, f64) {
        let s = self.stretching.iter().zip(&self.area).map(|(e, a)| e * a).sum();
        let b = self.bending.iter().zip(&self.area).map(|(e, a)| e * a).sum();
        (s, b)
    }
}

#[cfg(test)]
mod tests {
    //! The fields on the engine's own lattice (`crate::lattice::generate`,
    //! also rotated) for synthetic surfaces with known curvature and
    //! strain, and for energy densities with a continuum value.
    use super::*;
    use crate::forces::seung::SeungSheet;
    use crate::lattice::{Mesh, Shape, generate};
    use crate::topology::Topology;

    fn sheet(size: f64, a: f64, orientation_deg: f64) -> Mesh {
        generate(
            Shape::Rectangle {
                width: size,
                height: size,
            },
            a,
            orientation_deg.to_radians(),
        )
    }

    fn fields_of(m: &Mesh, x: &[DVec3], k: f64, kh: f64) -> NodeFields {
        let topo = Topology::build(m.node_count(), &m.triangles).unwrap();
        let terms: Vec<Box<dyn ForceTerm>> = vec![Box::new(SeungSheet::new(&topo, &m.reference, k, kh))];
        NodeFields::compute(x, &m.reference, &m.triangles, &terms)
    }

    /// Nodes at least `margin` from the outline of a square of side `size`
    /// centred on the origin.
    fn interior(m: &Mesh, size: f64, margin: f64) -> Vec<usize> {
        (0..m.node_count())
            .filter(|&i| {
                let p = m.reference[i];
                p.x.abs() <= size / 2.0 - margin && p.y.abs() <= size / 2.0 - margin
            })
            .collect()
    }

    fn max_rel(values: &[f64], nodes: &[usize], want: f64) -> f64 {
        nodes
            .iter()
            .map(|&i| (values[i] / want - 1.0).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn sphere_cap_cylinder_and_saddle_on_the_engine_lattice() {
        let a = 1.0;
        let size = 24.0;
        for orient in [0.0, 17.0] {
            let m = sheet(size, a, orient);
            let inner = interior(&m, size, 2.0 * a);
            assert!(inner.len() > 200);
            let r = 20.0;
            // Sphere cap opening towards +z: geodesic polar map.
            let cap: Vec<DVec3> = m
                .reference
                .iter()
                .map(|p| {
                    let s = p.x.hypot(p.y);
                    let th = s / r;
                    let f = if s > 0.0 { r * th.sin() / s } else { 1.0 };
                    DVec3::new(p.x * f, p.y * f, r * (1.0 - th.cos()))
                })
                .collect();
            let f = fields_of(&m, &cap, 1.0, 1.0);
            let eh = max_rel(&f.mean_curvature, &inner, 1.0 / r);
            let ek = max_rel(&f.gaussian_curvature, &inner, 1.0 / (r * r));
            eprintln!("orientation {orient}: sphere H err {eh:.2e}, K err {ek:.2e}");
            assert!(eh < 0.02 && ek < 0.02, "sphere: H {eh}, K {ek}");
            // Flipped cap: H changes sign, K does not.
            let flipped: Vec<DVec3> = cap.iter().map(|p| DVec3::new(p.x, p.y, -p.z)).collect();
            let f = fields_of(&m, &flipped, 1.0, 1.0);
            assert!(max_rel(&f.mean_curvature, &inner, -1.0 / r) < 0.02);
            assert!(max_rel(&f.gaussian_curvature, &inner, 1.0 / (r * r)) < 0.02);
            // Cylinder bent about the y axis, opening towards +z: H = 1/(2R), K = 0.
            let cyl: Vec<DVec3> = m
                .reference
                .iter()
                .map(|p| {
                    let th = p.x / r;
                    DVec3::new(r * th.sin(), p.y, r * (1.0 - th.cos()))
                })
                .collect();
            let f = fields_of(&m, &cyl, 1.0, 1.0);
            let eh = max_rel(&f.mean_curvature, &inner, 1.0 / (2.0 * r));
            let kmax = inner.iter().map(|&i| f.gaussian_curvature[i].abs()).fold(0.0, f64::max);
            eprintln!(
                "orientation {orient}: cylinder H err {eh:.2e}, |K| R^2 {:.1e}",
                kmax * r * r
            );
            assert!(eh < 0.02 && kmax * r * r < 0.02, "cylinder: H {eh}, K {kmax}");
            // Saddle z = (x² − y²)/(2R): at the centre H = 0, K = −1/R².
            let sad: Vec<DVec3> = m
                .reference
                .iter()
                .map(|p| DVec3::new(p.x, p.y, (p.x * p.x - p.y * p.y) / (2.0 * r)))
                .collect();
            let f = fields_of(&m, &sad, 1.0, 1.0);
            let centre: Vec<usize> = (0..m.node_count())
                .filter(|&i| m.reference[i].length() < 1.5 * a)
                .collect();
            assert!(!centre.is_empty());
            for &i in &centre {
                let p = m.reference[i];
                // exact values of the graph surface at (x, y)
                let (fx, fy) = (p.x / r, -p.y / r);
                let w = 1.0 + fx * fx + fy * fy;
                let k_exact = -1.0 / (r * r) / (w * w);
                let h_exact = ((1.0 + fy * fy) / r - (1.0 + fx * fx) / r) / (2.0 * w.powf(1.5));
                let k = f.gaussian_curvature[i];
                let h = f.mean_curvature[i];
                eprintln!("orientation {orient}: saddle K R^2 {:.4}, H R {:.1e}", k * r * r, h * r);
                assert!((k / k_exact - 1.0).abs() < 0.02, "saddle K {k} vs {k_exact}");
                assert!((h - h_exact).abs() * r < 0.02, "saddle H {h} vs {h_exact}");
            }
            // Boundary: NaN exactly on the flagged nodes, flagged = the rim.
            let topo = crate::analysis::mesh::boundary_nodes(m.node_count(), &m.triangles);
            for (i, &b) in topo.iter().enumerate() {
                assert_eq!(f.boundary[i] == 1.0, b);
                assert_eq!(f.mean_curvature[i].is_nan(), b);
                assert_eq!(f.gaussian_curvature[i].is_nan(), b);
            }
        }
    }

    #[test]
    fn strain_of_uniform_stretch_and_shear_is_exact() {
        let size = 10.0;
        for orient in [0.0, 23.0] {
            let m = sheet(size, 1.0, orient);
            // Stretch (1.1, 0.95), then simple shear γ = 0.3, then a rotation.
            let (lx, ly, g) = (1.1, 0.95, 0.3);
            let rot = glam::DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 0.5).normalize(), 0.7);
            let x: Vec<DVec3> = m
                .reference
                .iter()
                .map(|p| rot * DVec3::new(lx * p.x + g * ly * p.y, ly * p.y, 0.0) + DVec3::new(1.0, -2.0, 3.0))
                .collect();
            let f = fields_of(&m, &x, 1.0, 1.0);
            // F = [[lx, g ly], [0, ly]]: E = (FᵀF − I)/2
            let want = Strain {
                xx: 0.5 * (lx * lx - 1.0),
                xy: 0.5 * lx * g * ly,
                yy: 0.5 * (g * g * ly * ly + ly * ly - 1.0),
            };
            for s in &f.strain {
                assert!((s.xx - want.xx).abs() < 1e-12, "{s:?} vs {want:?}");
                assert!((s.xy - want.xy).abs() < 1e-12, "{s:?} vs {want:?}");
                assert!((s.yy - want.yy).abs() < 1e-12, "{s:?} vs {want:?}");
            }
            let (tr, det) = (want.xx + want.yy, want.xx * want.yy - want.xy * want.xy);
            for i in 0..m.node_count() {
                assert!((f.strain_trace[i] - tr).abs() < 1e-12);
                assert!((f.strain_det[i] - det).abs() < 1e-12);
                assert!((f.strain_equivalent[i] - (tr * tr - 3.0 * det).sqrt()).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn energy_densities_match_the_continuum_and_sum_to_the_energy() {
        let size = 20.0;
        let (k, kh) = (3.0, 0.7);
        let m = sheet(size, 1.0, 0.0);
        let inner = interior(&m, size, 2.0);
        // Equibiaxial stretch λ: each interior node has 3 springs of
        // k(λ−1)²a²/2 per area √3a²/2, so e = √3 k (λ−1)²; no bending.
        let lam = 1.01;
        let x: Vec<DVec3> = m.reference.iter().map(|p| *p * lam).collect();
        let f = fields_of(&m, &x, k, kh);
        let want = 3f64.sqrt() * k * (lam - 1.0) * (lam - 1.0);
        assert!(max_rel(&f.stretching, &inner, want) < 1e-9);
        assert!(inner.iter().all(|&i| f.bending[i].abs() < 1e-9 * want));
        // Cylinder of radius R: bending density κ/(2R²) with κ = √3K/2.
        let r = 15.0;
        let cyl: Vec<DVec3> = m
            .reference
            .iter()
            .map(|p| DVec3::new(r * (p.x / r).sin(), p.y, r * (1.0 - (p.x / r).cos())))
            .collect();
        let f = fields_of(&m, &cyl, k, kh);
        let kappa = 3f64.sqrt() / 2.0 * kh;
        let eb = max_rel(&f.bending, &inner, kappa / (2.0 * r * r));
        eprintln!("cylinder bending density error {eb:.2e}");
        assert!(eb < 0.02, "bending density off by {eb}");
        // Σ e A equals the energies of the term.
        let topo = Topology::build(m.node_count(), &m.triangles).unwrap();
        let mut term = SeungSheet::new(&topo, &m.reference, k, kh);
        let mut forces = vec![DVec3::ZERO; m.node_count()];
        let e = term.add_forces_split(&cyl, &mut forces);
        let (s, b) = f.energies();
        assert!((s - e.stretching).abs() <= 1e-12 * e.stretching.abs().max(1e-300));
        assert!((b - e.bending).abs() <= 1e-12 * e.bending);
        for i in 0..m.node_count() {
            assert_eq!(f.total[i], f.stretching[i] + f.bending[i]);
        }
    }
}
