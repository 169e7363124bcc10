//! Triangle meshes for thin shells: import and validation ([`import`]),
//! generated closed shells ([`shells`]), a lattice-free disc ([`disc`]) and an exact triangle–triangle
//! intersection test ([`tri_intersect`]). Standard library only, but for
//! the disc's Delaunay triangulation (the `delaunator` crate).
//!
//! A mesh is a list of node positions and a list of triangles, each three
//! node indices. Indices everywhere in this module are 0-based.

pub mod disc;
pub mod import;
pub mod shells;
pub mod tri_intersect;

/// A triangle mesh: node positions and triangles (three node indices each,
/// counter-clockwise seen from the side the normal points to).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

/// Shape measures of a mesh's triangles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quality {
    /// Shortest, longest and mean length over the unique edges.
    pub min_edge: f64,
    pub max_edge: f64,
    pub mean_edge: f64,
    /// Smallest and largest interior angle over all triangles, in degrees.
    pub min_angle_deg: f64,
    pub max_angle_deg: f64,
}

impl Mesh {
    /// The corner positions of triangle `t`.
    pub fn triangle(&self, t: usize) -> [[f64; 3]; 3] {
        let [i, j, k] = self.triangles[t];
        [
            self.positions[i as usize],
            self.positions[j as usize],
            self.positions[k as usize],
        ]
    }

    /// Unique edges `[lo, hi]` (lo < hi), sorted.
    pub fn edges(&self) -> Vec<[u32; 2]> {
        let mut e: Vec<[u32; 2]> = self
            .triangles
            .iter()
            .flat_map(|t| (0..3).map(move |k| [t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3])]))
            .collect();
        e.sort_unstable();
        e.dedup();
        e
    }

    /// V − E + F, counting every node in `positions`.
    pub fn euler_characteristic(&self) -> i64 {
        self.positions.len() as i64 - self.edges().len() as i64 + self.triangles.len() as i64
    }

    /// Total area of the triangles.
    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.triangle(t);
                0.5 * norm(cross(sub(b, a), sub(c, a)))
            })
            .sum()
    }

    /// Signed enclosed volume (divergence theorem, about the centroid of the
    /// nodes). Positive for a closed surface whose normals point outward.
    pub fn signed_volume(&self) -> f64 {
        if self.positions.is_empty() {
            return 0.0;
        }
        let n = self.positions.len() as f64;
        let mut c = [0.0; 3];
        for p in &self.positions {
            for d in 0..3 {
                c[d] += p[d] / n;
            }
        }
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, d] = self.triangle(t);
                dot(sub(a, c), cross(sub(b, c), sub(d, c))) / 6.0
            })
            .sum()
    }

    /// Edge lengths and triangle angles.
    pub fn quality(&self) -> Quality {
        let edges = self.edges();
        let (mut min_edge, mut max_edge, mut sum) = (f64::INFINITY, 0.0f64, 0.0);
        for &[i, j] in &edges {
            let l = norm(sub(self.positions[i as usize], self.positions[j as usize]));
            min_edge = min_edge.min(l);
            max_edge = max_edge.max(l);
            sum += l;
        }
        let (mut min_angle, mut max_angle) = (f64::INFINITY, 0.0f64);
        for t in 0..self.triangles.len() {
            let p = self.triangle(t);
            for k in 0..3 {
                let u = sub(p[(k + 1) % 3], p[k]);
                let v = sub(p[(k + 2) % 3], p[k]);
                let ang = norm(cross(u, v)).atan2(dot(u, v)).to_degrees();
                min_angle = min_angle.min(ang);
                max_angle = max_angle.max(ang);
            }
        }
        Quality {
            min_edge,
            max_edge,
            mean_edge: if edges.is_empty() {
                0.0
            } else {
                sum / edges.len() as f64
            },
            min_angle_deg: min_angle,
            max_angle_deg: max_angle,
        }
    }

    /// Reverse the orientation of every triangle.
    pub fn flip_orientation(&mut self) {
        for t in &mut self.triangles {
            t.swap(1, 2);
        }
    }
}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra() -> Mesh {
        Mesh {
            positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        }
    }

    #[test]
    fn tetrahedron_measures() {
        let mut m = tetra();
        assert_eq!(m.euler_characteristic(), 2);
        assert_eq!(m.edges().len(), 6);
        assert!((m.signed_volume() - 1.0 / 6.0).abs() < 1e-15);
        assert!((m.area() - (1.5 + 3f64.sqrt() / 2.0)).abs() < 1e-14);
        let q = m.quality();
        assert!((q.min_edge - 1.0).abs() < 1e-15 && (q.max_edge - 2f64.sqrt()).abs() < 1e-15);
        assert!((q.min_angle_deg - 45.0).abs() < 1e-9 && (q.max_angle_deg - 90.0).abs() < 1e-9);
        m.flip_orientation();
        assert!((m.signed_volume() + 1.0 / 6.0).abs() < 1e-15);
    }
}
