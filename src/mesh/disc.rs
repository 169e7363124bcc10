//! A flat circular sheet meshed without a lattice: the nodes of a Vogel
//! (sunflower) spiral inside a ring of equally spaced boundary nodes,
//! joined by their Delaunay triangulation. No line of edges runs across
//! the sheet, so a fold or a ridge finds no preferred direction (on the
//! triangular lattice it finds six). The triangles are not equilateral:
//! use the continuum elasticity on it (`sheet.elasticity = "continuum"`,
//! `scenario dcone --disc spiral`).

use super::Mesh;

/// The golden angle π(3 − √5) (rad): the turn between two successive
/// spiral nodes.
const GOLDEN_ANGLE: f64 = 2.399_963_229_728_653;

/// A disc of radius `radius` in the plane z = 0, centred on the origin,
/// with node spacing about `a` (each node's share of the area is that of
/// the triangular lattice of constant `a`, √3/2 a²). The boundary is
/// round(2π R / a) nodes on the circle r = R; inside it, spiral nodes
/// k = 0, 1, … at r = ρ √((k + ½)/n), θ = k × golden angle, with
/// ρ = R − 0.7 a and n the count that fills the disc of radius ρ
/// (measured on R/a = 2.5–200: angles 29–117°, edges 0.70–1.8 a).
/// Triangles are counter-clockwise seen from +z. Needs R ≥ 2a.
pub fn spiral_disc(radius: f64, a: f64) -> Result<Mesh, String> {
    if !(radius.is_finite() && a.is_finite() && a > 0.0 && radius >= 2.0 * a) {
        return Err(format!(
            "spiral disc: the radius {radius} must be finite and at least twice the spacing {a}"
        ));
    }
    let boundary = (2.0 * std::f64::consts::PI * radius / a).round() as usize;
    let rho = radius - 0.7 * a;
    let n = (std::f64::consts::PI * rho * rho / (3f64.sqrt() / 2.0 * a * a)).round() as usize;
    let mut positions: Vec<[f64; 3]> = (0..n)
        .map(|k| {
            let r = rho * ((k as f64 + 0.5) / n as f64).sqrt();
            let t = k as f64 * GOLDEN_ANGLE;
            [r * t.cos(), r * t.sin(), 0.0]
        })
        .collect();
    positions.extend((0..boundary).map(|k| {
        let t = 2.0 * std::f64::consts::PI * k as f64 / boundary as f64;
        [radius * t.cos(), radius * t.sin(), 0.0]
    }));
    let points: Vec<delaunator::Point> = positions
        .iter()
        .map(|p| delaunator::Point { x: p[0], y: p[1] })
        .collect();
    let tri = delaunator::triangulate(&points);
    let mut triangles = Vec::with_capacity(tri.triangles.len() / 3);
    for t in tri.triangles.chunks_exact(3) {
        let [i, j, k] = [t[0], t[1], t[2]];
        let (p, q, r) = (positions[i], positions[j], positions[k]);
        let area2 = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]);
        // The boundary nodes lie on a circle, so the convex hull is the
        // disc; a (near) zero-area triangle could only join three of them.
        if area2.abs() < 1e-9 * a * a {
            return Err(format!("spiral disc: degenerate triangle {i} {j} {k}"));
        }
        triangles.push(if area2 > 0.0 {
            [i as u32, j as u32, k as u32]
        } else {
            [i as u32, k as u32, j as u32]
        });
    }
    Ok(Mesh { positions, triangles })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spiral_disc_is_a_well_shaped_flat_disc_with_the_lattice_density() {
        for &(r, a) in &[(1.0, 0.1), (1.0, 1.0 / 30.0), (3.0, 0.13)] {
            let m = spiral_disc(r, a).unwrap();
            // A disc: Euler characteristic 1, every triangle counter-clockwise.
            assert_eq!(m.euler_characteristic(), 1, "R {r}, a {a}");
            let area = m.area();
            assert!(
                (area / (std::f64::consts::PI * r * r) - 1.0).abs() < 0.01,
                "area {area}"
            );
            let rep = super::super::import::validate(&m).expect("a valid manifold mesh");
            assert_eq!(rep.boundary_loops, 1);
            for t in 0..m.triangles.len() {
                let [p, q, s] = m.triangle(t);
                let z = (q[0] - p[0]) * (s[1] - p[1]) - (q[1] - p[1]) * (s[0] - p[0]);
                assert!(z > 0.0, "triangle {t} is clockwise");
            }
            // The lattice's node density, and triangles of good shape.
            let per_node = area / m.positions.len() as f64;
            let lattice = 3f64.sqrt() / 2.0 * a * a;
            assert!(
                (per_node / lattice - 1.0).abs() < 0.1,
                "area per node {per_node} vs {lattice}"
            );
            let q = m.quality();
            assert!(q.min_angle_deg > 28.0 && q.max_angle_deg < 118.0, "angles {q:?}");
            assert!(q.min_edge > 0.6 * a && q.max_edge < 1.9 * a, "edges {q:?}");
            assert!((q.mean_edge / a - 1.0).abs() < 0.1, "mean edge {}", q.mean_edge);
        }
    }

    #[test]
    fn the_spiral_discs_edges_point_every_way() {
        // On the lattice every edge lies along one of three directions; on
        // the spiral disc no 10° window of directions holds more than
        // twice its share (10/180) of the edges.
        let m = spiral_disc(1.0, 1.0 / 30.0).unwrap();
        let angles: Vec<f64> = m
            .edges()
            .iter()
            .map(|&[i, j]| {
                let (p, q) = (m.positions[i as usize], m.positions[j as usize]);
                (q[1] - p[1]).atan2(q[0] - p[0]).to_degrees().rem_euclid(180.0)
            })
            .collect();
        let share = |c: f64| {
            angles
                .iter()
                .filter(|&&t| ((t - c + 90.0).rem_euclid(180.0) - 90.0).abs() < 5.0)
                .count() as f64
                / angles.len() as f64
        };
        let worst = (0..180).map(|c| share(c as f64)).fold(0.0, f64::max);
        assert!(worst < 2.0 * 10.0 / 180.0, "largest share in a 10° window {worst}");
    }

    #[test]
    fn a_disc_smaller_than_two_spacings_is_refused() {
        assert!(spiral_disc(1.0, 0.6).unwrap_err().contains("twice the spacing"));
        assert!(spiral_disc(f64::NAN, 0.1).is_err());
        assert!(spiral_disc(1.0, 0.0).is_err());
    }
}
