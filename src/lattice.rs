//! Flat triangular-lattice sheets: node positions in material coordinates
//! and counter-clockwise triangles.
//!
//! The lattice has rows along the local x axis, spacing `a` within a row,
//! rows `a·√3/2` apart and every other row shifted by `a/2`. The whole
//! lattice can be rotated in the plane (`orientation`), which is how the
//! tests check that continuum constants do not depend on the direction of
//! the lattice rows. Nodes are numbered row by row, which keeps bonded
//! neighbours close in memory.

use glam::DVec3;

/// The outline of a generated sheet. All sizes in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// `width` along x by `height` along y.
    Rectangle { width: f64, height: f64 },
    /// Regular hexagon; `diagonal` is the corner-to-corner size along x.
    Hexagon { diagonal: f64 },
    /// Disk of the given diameter.
    Disk { diameter: f64 },
}

impl Shape {
    /// Extent of the shape along x (the size that `nodes_across` divides).
    pub fn width(&self) -> f64 {
        match *self {
            Shape::Rectangle { width, .. } => width,
            Shape::Hexagon { diagonal } => diagonal,
            Shape::Disk { diameter } => diameter,
        }
    }

    /// Continuum area of the outline, m².
    pub fn area(&self) -> f64 {
        match *self {
            Shape::Rectangle { width, height } => width * height,
            Shape::Hexagon { diagonal } => 3.0 * 3f64.sqrt() / 8.0 * diagonal * diagonal,
            Shape::Disk { diameter } => std::f64::consts::PI * diameter * diameter / 4.0,
        }
    }

    fn contains(&self, x: f64, y: f64, tol: f64) -> bool {
        match *self {
            Shape::Rectangle { width, height } => x.abs() <= width / 2.0 + tol && y.abs() <= height / 2.0 + tol,
            Shape::Hexagon { diagonal } => {
                // Corners on the x axis at ±d/2; flat sides at y = ±(√3/4)d.
                let r = diagonal / 2.0;
                let s3 = 3f64.sqrt();
                y.abs() <= s3 / 2.0 * r + tol && s3 * x.abs() + y.abs() <= s3 * r + 2.0 * tol
            }
            Shape::Disk { diameter } => x.hypot(y) <= diameter / 2.0 + tol,
        }
    }
}

/// A triangulated sheet in its flat reference state.
#[derive(Clone, Debug)]
pub struct Mesh {
    /// Reference (material) positions, z = 0 for a flat sheet.
    pub reference: Vec<DVec3>,
    /// Triangles, counter-clockwise seen from +z.
    pub triangles: Vec<[u32; 3]>,
    /// Lattice constant a (m).
    pub lattice_constant: f64,
}

impl Mesh {
    pub fn node_count(&self) -> usize {
        self.reference.len()
    }

    /// Sum of the reference triangle areas, m².
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.reference[i as usize]);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }
}

/// Generate a triangular-lattice sheet of the given outline, centred on the
/// origin, with lattice constant `a` and lattice rows rotated by
/// `orientation` (radians) from the x axis. The outline itself is not
/// rotated. Only triangles whose three corners lie inside the outline are
/// kept; nodes belonging to no triangle are dropped.
pub fn generate(shape: Shape, a: f64, orientation: f64) -> Mesh {
    let (s, c) = orientation.sin_cos();
    let row_h = a * 3f64.sqrt() / 2.0;
    // Half-extent of a box that contains the outline in any rotation.
    let half = match shape {
        Shape::Rectangle { width, height } => 0.5 * width.hypot(height),
        Shape::Hexagon { diagonal } => 0.5 * diagonal,
        Shape::Disk { diameter } => 0.5 * diameter,
    } + 2.0 * a;
    let ni = (half / a).ceil() as i64 + 1;
    let nj = (half / row_h).ceil() as i64 + 1;
    let tol = 1e-9 * a;
    // Lattice index (i, j) -> node position in the plane (rotated lattice).
    let pos = |i: i64, j: i64| -> (f64, f64) {
        let lx = a * (i as f64 + 0.5 * (j.rem_euclid(2)) as f64);
        let ly = row_h * j as f64;
        (c * lx - s * ly, s * lx + c * ly)
    };
    let wi = (2 * ni + 1) as usize;
    let wj = (2 * nj + 1) as usize;
    let id = |i: i64, j: i64| ((j + nj) as usize) * wi + (i + ni) as usize;
    let mut inside = vec![false; wi * wj];
    // Order nodes by their rotated row so memory order follows the lattice
    // rows of the outline as closely as possible.
    for j in -nj..=nj {
        for i in -ni..=ni {
            let (x, y) = pos(i, j);
            inside[id(i, j)] = shape.contains(x, y, tol);
        }
    }
    let mut tris_lattice: Vec<[(i64, i64); 3]> = Vec::new();
    for j in -nj..nj {
        let odd = j.rem_euclid(2) == 1;
        for i in -ni..ni {
            // Row j nodes i, i+1; row j+1 nodes depend on the offset.
            let (up_l, up_r) = if odd { (i + 1, i + 2) } else { (i, i + 1) };
            let t1 = [(i, j), (i + 1, j), (up_l, j + 1)];
            let t2 = [(i + 1, j), (up_r, j + 1), (up_l, j + 1)];
            for t in [t1, t2] {
                if t.iter()
                    .all(|&(p, q)| p >= -ni && p <= ni && q >= -nj && q <= nj && inside[id(p, q)])
                {
                    tris_lattice.push(t);
                }
            }
        }
    }
    let mut index = vec![u32::MAX; wi * wj];
    let mut used = vec![false; wi * wj];
    for t in &tris_lattice {
        for &(p, q) in t {
            used[id(p, q)] = true;
        }
    }
    let mut reference = Vec::new();
    for j in -nj..=nj {
        for i in -ni..=ni {
            if used[id(i, j)] {
                index[id(i, j)] = reference.len() as u32;
                let (x, y) = pos(i, j);
                reference.push(DVec3::new(x, y, 0.0));
            }
        }
    }
    let triangles = tris_lattice.iter().map(|t| t.map(|(p, q)| index[id(p, q)])).collect();
    Mesh {
        reference,
        triangles,
        lattice_constant: a,
    }
}

/// SplitMix64: a counter-based generator, so the value for node `i` depends
/// only on (seed, stream, i), never on the order of evaluation.
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Uniform number in [-1, 1) keyed by (seed, stream, index).
pub fn keyed_uniform(seed: u64, stream: u64, index: u64) -> f64 {
    let h = splitmix64(splitmix64(splitmix64(seed) ^ stream.wrapping_mul(0x9E37)) ^ index);
    (h >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

/// Random height perturbation of amplitude `amp` (uniform in [-amp, amp]).
pub fn perturb_heights(x: &mut [DVec3], amp: f64, seed: u64) {
    for (i, p) in x.iter_mut().enumerate() {
        p.z += amp * keyed_uniform(seed, 1, i as u64);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_ccw_and_edges(m: &Mesh) {
        let a = m.lattice_constant;
        for t in &m.triangles {
            let [p, q, r] = t.map(|i| m.reference[i as usize]);
            let n = (q - p).cross(r - p);
            assert!(n.z > 0.0, "triangle not counter-clockwise");
            for (u, v) in [(p, q), (q, r), (r, p)] {
                assert!(((u - v).length() - a).abs() < 1e-9 * a);
            }
        }
    }

    #[test]
    fn shapes_have_expected_area_and_orientation() {
        let a = 0.01;
        for (shape, orient) in [
            (
                Shape::Rectangle {
                    width: 1.0,
                    height: 0.6,
                },
                0.0,
            ),
            (
                Shape::Rectangle {
                    width: 1.0,
                    height: 0.6,
                },
                std::f64::consts::FRAC_PI_2,
            ),
            (Shape::Hexagon { diagonal: 1.0 }, 0.0),
            (Shape::Disk { diameter: 1.0 }, 0.3),
        ] {
            let m = generate(shape, a, orient);
            check_ccw_and_edges(&m);
            let rel = (m.area() - shape.area()).abs() / shape.area();
            // Boundary loss is O(a / size).
            assert!(rel < 0.05, "{shape:?}: area {} vs {}", m.area(), shape.area());
            let tri_area = 3f64.sqrt() / 4.0 * a * a;
            assert!((m.area() / tri_area - m.triangles.len() as f64).abs() < 1e-6);
        }
    }

    #[test]
    fn keyed_uniform_is_in_range_and_seed_dependent() {
        let v: Vec<f64> = (0..1000).map(|i| keyed_uniform(7, 1, i)).collect();
        assert!(v.iter().all(|&x| (-1.0..1.0).contains(&x)));
        let mean = v.iter().sum::<f64>() / 1000.0;
        assert!(mean.abs() < 0.1);
        assert_ne!(keyed_uniform(7, 1, 3), keyed_uniform(8, 1, 3));
    }
}
