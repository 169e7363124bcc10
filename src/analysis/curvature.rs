//! Discrete mean and Gaussian curvature (thesis §2.2, eqs. 2.13–2.14).
//!
//! # Sign convention
//!
//! The unit normal of a triangle `(p0, p1, p2)` is
//! `n = (p1 − p0) × (p2 − p0) / |…|`. Triangles are counter-clockwise in the
//! flat reference, so in the reference every normal is `+z`, and the normal
//! field stays consistently oriented however the sheet is deformed. A node
//! normal is the area-weighted mean of the incident triangle normals.
//!
//! The mean curvature `H = (k1 + k2)/2` is **positive when the sheet bends
//! towards its normal** (the centre of curvature lies on the `+n` side). A
//! flat sheet bent into a sphere cap of radius `R` that opens towards `+z`
//! has `H = +1/R`, into a cylinder of radius `R` has `|H| = 1/(2R)`. `K` does
//! not depend on the orientation. Units: `H` in 1/length, `K` in 1/length².
//!
//! # Re-derived equations
//!
//! Eq. 2.13 of the thesis reads `−H n = (1/4A) Σ_i (cot α_i + cot β_i)(q_i − p)`
//! with `A` the total area of the triangles around `P`. The standard
//! derivation (Meyer et al. 2003; the cotangent formula is the discrete
//! Laplace–Beltrami operator, `Δ_S p = 2 H n`) gives
//!
//! ```text
//!   H n = 1/(4 A_M) Σ_j (cot α_ij + cot β_ij) (q_j − p)
//! ```
//!
//! where `A_M` is the mixed Voronoi area of `P` ([`mixed_areas`]), about one
//! third of `Σ_i A_i`. With the thesis' `A = Σ_i A_i` the result would be
//! three times too small (and the thesis' `H = ∇·n` would be `k1 + k2`,
//! twice the `H = (k1 + k2)/2` of its §2.1, which is the definition used
//! here); the thesis only used the sign and a colour map of `H`, which a
//! constant factor does not change. Its overall minus sign reflects an
//! outward-normal convention. Here `H` is the projection of the
//! mean-curvature vector on the node normal, `H = (H n) · n̂`, which keeps
//! the sign and is insensitive to small tangential components.
//!
//! Eq. 2.14, `K = 3 ΔΘ / Σ_i A_i` with `ΔΘ = 2π − Σ_i Θ_i`, is the angle
//! deficit over the barycentric area. The mixed area is used here instead
//! (identical on the undeformed lattice, better on irregular triangles); pass
//! barycentric areas to [`gaussian_curvature_with_areas`] to reproduce the
//! thesis exactly.
//!
//! # Boundary
//!
//! On boundary nodes (see [`super::mesh::boundary_nodes`]) the one-ring is
//! incomplete, the cotangent sum and the angle deficit measure boundary
//! (geodesic) curvature rather than surface curvature, so **boundary nodes
//! get `f64::NAN`** for `H` and `K`. Triangles having a boundary edge get
//! `NAN` in [`triangle_mean_curvature`]. Degenerate (zero-area) triangles
//! produce non-finite values at their nodes.

use super::mesh::{Edges, boundary_nodes, mixed_areas};
use super::vector::{add, corners, cross, dot, norm, normalize, scale, sub};
use std::f64::consts::PI;

/// Curvature fields of a mesh, as returned by [`curvatures`].
#[derive(Clone, Debug, Default)]
pub struct Curvatures {
    /// Mean curvature per node, 1/length, `NAN` on boundary nodes.
    pub mean: Vec<f64>,
    /// Gaussian curvature per node, 1/length², `NAN` on boundary nodes.
    pub gaussian: Vec<f64>,
    /// Unit node normals (area-weighted triangle normals).
    pub normals: Vec<[f64; 3]>,
    /// Mixed Voronoi area per node (current configuration), length².
    pub area: Vec<f64>,
    /// Boundary flag per node.
    pub boundary: Vec<bool>,
}

/// Unit normal of each triangle, `(p1 − p0) × (p2 − p0)` normalised.
pub fn triangle_normals(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<[f64; 3]> {
    triangles
        .iter()
        .map(|t| {
            let p = corners(positions, *t);
            normalize(cross(sub(p[1], p[0]), sub(p[2], p[0])))
        })
        .collect()
}

/// Unit node normals: normalised sum of the (area-weighted) triangle
/// normals of the incident triangles. Oriented like the triangles.
pub fn node_normals(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<[f64; 3]> {
    let mut n = vec![[0.0; 3]; positions.len()];
    for t in triangles {
        let p = corners(positions, *t);
        // twice the area times the unit normal
        let w = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        for &k in t {
            n[k as usize] = add(n[k as usize], w);
        }
    }
    n.into_iter().map(normalize).collect()
}

/// Mean-curvature vectors `H n = 1/(4 A) Σ_j (cot α_ij + cot β_ij)(q_j − p)`
/// for every node, with `areas` the per-node normalising areas (normally the
/// mixed areas). Computed for all nodes; on boundary nodes the value is the
/// one-sided sum and is **not** a curvature (it contains the boundary's
/// geodesic curvature). Units: 1/length.
pub fn mean_curvature_vectors(positions: &[[f64; 3]], triangles: &[[u32; 3]], areas: &[f64]) -> Vec<[f64; 3]> {
    let mut lap = vec![[0.0; 3]; positions.len()];
    for t in triangles {
        let p = corners(positions, *t);
        let twice_area = norm(cross(sub(p[1], p[0]), sub(p[2], p[0])));
        for c in 0..3 {
            // corner c is opposite edge (i, j)
            let i = (c + 1) % 3;
            let j = (c + 2) % 3;
            let cot = dot(sub(p[i], p[c]), sub(p[j], p[c])) / twice_area;
            let eij = sub(p[j], p[i]);
            let (ti, tj) = (t[i] as usize, t[j] as usize);
            lap[ti] = add(lap[ti], scale(eij, cot));
            lap[tj] = add(lap[tj], scale(eij, -cot));
        }
    }
    lap.iter()
        .zip(areas)
        .map(|(l, &a)| scale(*l, 1.0 / (4.0 * a)))
        .collect()
}

/// Signed mean curvature per node with the given normalising `areas`
/// (see module docs for the sign). `NAN` on boundary nodes.
pub fn mean_curvature_with_areas(positions: &[[f64; 3]], triangles: &[[u32; 3]], areas: &[f64]) -> Vec<f64> {
    let hn = mean_curvature_vectors(positions, triangles, areas);
    let normals = node_normals(positions, triangles);
    let boundary = boundary_nodes(positions.len(), triangles);
    (0..positions.len())
        .map(|k| if boundary[k] { f64::NAN } else { dot(hn[k], normals[k]) })
        .collect()
}

/// Signed mean curvature per node by the cotangent formula normalised by the
/// mixed area. `H > 0` where the sheet bends towards its normal. 1/length;
/// `NAN` on boundary nodes.
pub fn mean_curvature(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<f64> {
    let areas = mixed_areas(positions, triangles);
    mean_curvature_with_areas(positions, triangles, &areas)
}

/// Angle deficit `ΔΘ = 2π − Σ_i Θ_i` per node (radians), for every node.
/// On boundary nodes the value `2π − Σ Θ` is returned as well but it is not
/// a Gaussian curvature (use `π − Σ Θ` there for the geodesic turning angle).
pub fn angle_deficits(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<f64> {
    let mut sum = vec![0.0; positions.len()];
    for t in triangles {
        let p = corners(positions, *t);
        for c in 0..3 {
            let u = sub(p[(c + 1) % 3], p[c]);
            let v = sub(p[(c + 2) % 3], p[c]);
            sum[t[c] as usize] += norm(cross(u, v)).atan2(dot(u, v));
        }
    }
    sum.into_iter().map(|s| 2.0 * PI - s).collect()
}

/// Gaussian curvature `K = ΔΘ / A` per node with the given normalising
/// `areas` (eq. 2.14 uses barycentric areas). 1/length²; `NAN` on boundary
/// nodes.
pub fn gaussian_curvature_with_areas(positions: &[[f64; 3]], triangles: &[[u32; 3]], areas: &[f64]) -> Vec<f64> {
    let deficit = angle_deficits(positions, triangles);
    let boundary = boundary_nodes(positions.len(), triangles);
    (0..positions.len())
        .map(|k| if boundary[k] { f64::NAN } else { deficit[k] / areas[k] })
        .collect()
}

/// Gaussian curvature per node, angle deficit over mixed area. 1/length²;
/// `NAN` on boundary nodes.
pub fn gaussian_curvature(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<f64> {
    let areas = mixed_areas(positions, triangles);
    gaussian_curvature_with_areas(positions, triangles, &areas)
}

/// Mean and Gaussian curvature, normals, mixed areas and boundary flags in
/// one pass over the mesh.
pub fn curvatures(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Curvatures {
    let area = mixed_areas(positions, triangles);
    let boundary = boundary_nodes(positions.len(), triangles);
    let normals = node_normals(positions, triangles);
    let hn = mean_curvature_vectors(positions, triangles, &area);
    let deficit = angle_deficits(positions, triangles);
    let n = positions.len();
    let mut mean = vec![f64::NAN; n];
    let mut gaussian = vec![f64::NAN; n];
    for k in 0..n {
        if !boundary[k] {
            mean[k] = dot(hn[k], normals[k]);
            gaussian[k] = deficit[k] / area[k];
        }
    }
    Curvatures {
        mean,
        gaussian,
        normals,
        area,
        boundary,
    }
}

/// Signed dihedral angle of every edge of `edges` (radians), positive when
/// the two triangles fold towards their normals (same sign convention as
/// `H`). Boundary and non-manifold edges get `NAN`. `edges` must have been
/// built from the same `triangles`.
pub fn dihedral_angles(positions: &[[f64; 3]], triangles: &[[u32; 3]], edges: &Edges) -> Vec<f64> {
    // For each edge, the triangle that traverses it as (lo -> hi) and the one
    // that traverses it as (hi -> lo).
    let mut fwd = vec![u32::MAX; edges.len()];
    let mut bwd = vec![u32::MAX; edges.len()];
    for (ti, (t, te)) in triangles.iter().zip(&edges.triangle_edges).enumerate() {
        for c in 0..3 {
            let e = te[c] as usize;
            if t[c] < t[(c + 1) % 3] {
                fwd[e] = ti as u32;
            } else {
                bwd[e] = ti as u32;
            }
        }
    }
    let normals = triangle_normals(positions, triangles);
    (0..edges.len())
        .map(|e| {
            if edges.is_boundary(e) || fwd[e] == u32::MAX || bwd[e] == u32::MAX {
                return f64::NAN;
            }
            let [lo, hi] = edges.nodes[e];
            let axis = normalize(sub(positions[hi as usize], positions[lo as usize]));
            let n1 = normals[fwd[e] as usize];
            let n2 = normals[bwd[e] as usize];
            // (n2 × n1)·ê > 0 when folding towards the normals, with ê
            // oriented along the edge as traversed by triangle 1.
            dot(cross(n2, n1), axis).atan2(dot(n1, n2))
        })
        .collect()
}

/// Mean curvature per triangle from the dihedral angles of its edges:
/// `H_T = Σ_{e ∈ T} θ_e |e| / (4 A_T)` (the integrated mean curvature of an
/// edge, `θ_e |e| / 2`, is split equally between its two triangles). Same
/// sign convention as [`mean_curvature`]; 1/length; `NAN` for triangles
/// with a boundary edge. Measured accuracy on lattices with spacing `a`:
/// relative error ≤ 4·10⁻⁴ on cylinders of radius `R ≥ 10a` (both lattice
/// orientations), ≤ 4·10⁻³ on a sphere of radius `10a`.
pub fn triangle_mean_curvature(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<f64> {
    let edges = Edges::new(triangles);
    let theta = dihedral_angles(positions, triangles, &edges);
    triangles
        .iter()
        .zip(&edges.triangle_edges)
        .map(|(t, te)| {
            let p = corners(positions, *t);
            let area = 0.5 * norm(cross(sub(p[1], p[0]), sub(p[2], p[0])));
            let mut s = 0.0;
            for c in 0..3 {
                let e = te[c] as usize;
                s += theta[e] * norm(sub(p[(c + 1) % 3], p[c]));
            }
            s / (4.0 * area)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::lattice::TriangularLattice;
    use super::*;

    /// Nodes at least `margin` hops (rows/columns) away from the boundary.
    fn inner(l: &TriangularLattice, margin: usize) -> Vec<usize> {
        let mut v = Vec::new();
        for j in margin..l.ny - margin {
            for i in margin..l.nx - margin {
                v.push(l.index(i, j));
            }
        }
        v
    }

    fn max_rel_err(values: &[f64], nodes: &[usize], exact: f64) -> f64 {
        nodes
            .iter()
            .map(|&k| ((values[k] - exact) / exact).abs())
            .fold(0.0, f64::max)
    }

    /// Sphere cap of radius r opening towards `dir·z` (geodesic polar map
    /// around node (ci, cj)).
    fn sphere_cap(l: &TriangularLattice, ci: usize, cj: usize, r: f64, dir: f64) -> Vec<[f64; 3]> {
        l.centered_on(ci, cj)
            .into_iter()
            .map(|p| {
                let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
                if rho == 0.0 {
                    return [0.0, 0.0, 0.0];
                }
                let th = rho / r;
                let s = r * th.sin() / rho;
                [p[0] * s, p[1] * s, dir * r * (1.0 - th.cos())]
            })
            .collect()
    }

    #[test]
    fn sphere_cap_mean_and_gaussian() {
        let l = TriangularLattice::new(25, 25, 1.0);
        for &r in &[10.0, 20.0] {
            let pos = sphere_cap(&l, 12, 12, r, 1.0);
            let c = curvatures(&pos, &l.triangles);
            let nodes = inner(&l, 2);
            let eh = max_rel_err(&c.mean, &nodes, 1.0 / r);
            let ek = max_rel_err(&c.gaussian, &nodes, 1.0 / (r * r));
            eprintln!("sphere R={r}: max rel err H {eh:.2e}, K {ek:.2e}");
            assert!(eh < 0.02, "H error {eh}");
            assert!(ek < 0.02, "K error {ek}");
            // bending the other way flips H but not K
            let pos = sphere_cap(&l, 12, 12, r, -1.0);
            let c2 = curvatures(&pos, &l.triangles);
            assert!(max_rel_err(&c2.mean, &nodes, -1.0 / r) < 0.02);
            assert!(max_rel_err(&c2.gaussian, &nodes, 1.0 / (r * r)) < 0.02);
        }
    }

    #[test]
    fn boundary_nodes_are_nan() {
        let l = TriangularLattice::new(9, 9, 1.0);
        let pos = sphere_cap(&l, 4, 4, 10.0, 1.0);
        let c = curvatures(&pos, &l.triangles);
        for k in 0..l.len() {
            assert_eq!(c.boundary[k], c.mean[k].is_nan());
            assert_eq!(c.boundary[k], c.gaussian[k].is_nan());
        }
        assert_eq!(c.mean.iter().filter(|h| h.is_nan()).count(), 32);
        let th = triangle_mean_curvature(&pos, &l.triangles);
        let n_nan = th.iter().filter(|h| h.is_nan()).count();
        assert_eq!(n_nan, 2 * 8 + 2 * 8 - 2); // triangles touching the rim edges
    }

    fn cylinder(l: &TriangularLattice, r: f64, along_x: bool) -> Vec<[f64; 3]> {
        // along_x = true: bend along x (axis parallel to y)
        l.centered_on(l.nx / 2, l.ny / 2)
            .into_iter()
            .map(|p| {
                if along_x {
                    let t = p[0] / r;
                    [r * t.sin(), p[1], r * (1.0 - t.cos())]
                } else {
                    let t = p[1] / r;
                    [p[0], r * t.sin(), r * (1.0 - t.cos())]
                }
            })
            .collect()
    }

    #[test]
    fn cylinder_both_orientations() {
        let l = TriangularLattice::new(31, 31, 1.0);
        let nodes = inner(&l, 2);
        for &r in &[10.0, 25.0] {
            for along_x in [true, false] {
                let pos = cylinder(&l, r, along_x);
                let c = curvatures(&pos, &l.triangles);
                let eh = max_rel_err(&c.mean, &nodes, 0.5 / r);
                let kmax = nodes.iter().map(|&k| c.gaussian[k].abs()).fold(0.0, f64::max);
                eprintln!(
                    "cylinder R={r} along_x={along_x}: H err {eh:.2e}, |K| R^2 {:.2e}",
                    kmax * r * r
                );
                assert!(eh < 0.02, "H error {eh}");
                assert!(kmax * r * r < 0.02, "K {kmax}");
                // per-triangle estimate, interior triangles
                let th = triangle_mean_curvature(&pos, &l.triangles);
                let mut worst: f64 = 0.0;
                for (t, h) in l.triangles.iter().zip(&th) {
                    if t.iter().all(|&k| nodes.contains(&(k as usize))) {
                        worst = worst.max(((h - 0.5 / r) * 2.0 * r).abs());
                    }
                }
                eprintln!("  triangle H err {worst:.2e}");
                assert!(worst < 0.02, "triangle H error {worst}");
            }
        }
    }

    #[test]
    fn saddle_centre() {
        let l = TriangularLattice::new(41, 41, 1.0);
        let (ci, cj) = (20, 20);
        for &r in &[10.0, 20.0] {
            let pos: Vec<[f64; 3]> = l
                .centered_on(ci, cj)
                .into_iter()
                .map(|p| [p[0], p[1], (p[0] * p[0] - p[1] * p[1]) / (2.0 * r)])
                .collect();
            let c = curvatures(&pos, &l.triangles);
            let k0 = l.index(ci, cj);
            eprintln!(
                "saddle R={r}: H R = {:.2e}, K R^2 = {:.5}",
                c.mean[k0] * r,
                c.gaussian[k0] * r * r
            );
            assert!((c.mean[k0] * r).abs() < 0.02);
            assert!((c.gaussian[k0] * r * r + 1.0).abs() < 0.02);
        }
    }

    #[test]
    fn general_quadric_centre() {
        // z = (k1 u² + k2 v²)/2 with (u, v) rotated by 0.4 rad from (x, y):
        // at the centre H = (k1 + k2)/2, K = k1 k2
        let l = TriangularLattice::new(41, 41, 1.0);
        let (k1, k2) = (1.0 / 10.0, 1.0 / 30.0);
        let (c, s) = (0.4f64.cos(), 0.4f64.sin());
        let pos: Vec<[f64; 3]> = l
            .centered_on(20, 20)
            .into_iter()
            .map(|p| {
                let u = c * p[0] + s * p[1];
                let v = -s * p[0] + c * p[1];
                [p[0], p[1], 0.5 * (k1 * u * u + k2 * v * v)]
            })
            .collect();
        let cv = curvatures(&pos, &l.triangles);
        let k0 = l.index(20, 20);
        let (h, k) = (cv.mean[k0], cv.gaussian[k0]);
        let (hw, kw) = ((k1 + k2) / 2.0, k1 * k2);
        eprintln!(
            "quadric: H rel err {:.2e}, K rel err {:.2e}",
            h / hw - 1.0,
            k / kw - 1.0
        );
        assert!((h / hw - 1.0).abs() < 0.02);
        assert!((k / kw - 1.0).abs() < 0.02);
    }

    #[test]
    fn triangle_mean_curvature_on_sphere() {
        let l = TriangularLattice::new(25, 25, 1.0);
        let r = 10.0;
        let pos = sphere_cap(&l, 12, 12, r, 1.0);
        let th = triangle_mean_curvature(&pos, &l.triangles);
        let nodes = inner(&l, 2);
        let mut worst: f64 = 0.0;
        for (t, h) in l.triangles.iter().zip(&th) {
            if t.iter().all(|&k| nodes.contains(&(k as usize))) {
                worst = worst.max((h * r - 1.0).abs());
            }
        }
        eprintln!("sphere R={r}: triangle H max rel err {worst:.2e}");
        assert!(worst < 0.02);
    }

    #[test]
    fn flat_sheet_has_zero_curvature() {
        let l = TriangularLattice::new(8, 8, 1.0);
        let c = curvatures(&l.reference, &l.triangles);
        for k in 0..l.len() {
            if !c.boundary[k] {
                assert!(c.mean[k].abs() < 1e-12 && c.gaussian[k].abs() < 1e-12);
            }
            assert!((c.normals[k][2] - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn dihedral_sign_follows_normals() {
        // two triangles sharing edge (0,1) folded into a valley (towards +z)
        let pos = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.5, 0.3], [1.0, 0.5, 0.3]];
        let tris = [[0u32, 1, 2], [1, 0, 3]];
        let e = Edges::new(&tris);
        let th = dihedral_angles(&pos, &tris, &e);
        let k = e.find(0, 1).unwrap();
        assert!(th[k] > 0.0);
        let expected = 2.0 * (0.3f64).atan2(1.0);
        assert!((th[k] - expected).abs() < 1e-12);
    }
}
