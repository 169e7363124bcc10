//! Generator of flat triangular lattices in the engine's conventions.
//!
//! Used by the tests of every module and handy for building synthetic
//! inputs. Conventions (the same as the engine's sheets):
//!
//! * node `(i, j)` — column `i ∈ 0..nx`, row `j ∈ 0..ny` — has index
//!   `j * nx + i` and reference position
//!   `(i·a + (j mod 2)·a/2, j·a·√3/2, 0)`: rows run along `x`, odd rows are
//!   shifted by `a/2`, the row height is `a√3/2`;
//! * all triangles are equilateral with side `a` and listed counter-clockwise
//!   seen from `+z`, so their reference normals are `+z`;
//! * the sheet is `(nx − 1)·a` (+ `a/2` for the offset rows) wide along `x`
//!   and `(ny − 1)·a√3/2` high along `y`.

/// A flat triangular lattice: reference positions (`z = 0`) and CCW triangles.
#[derive(Clone, Debug)]
pub struct TriangularLattice {
    /// Nodes per row.
    pub nx: usize,
    /// Number of rows.
    pub ny: usize,
    /// Lattice constant (nearest-neighbour distance), length units.
    pub a: f64,
    /// Reference (material) positions, `z = 0`, length units.
    pub reference: Vec<[f64; 3]>,
    /// Triangles as node indices, counter-clockwise seen from `+z`.
    pub triangles: Vec<[u32; 3]>,
}

impl TriangularLattice {
    /// Builds an `nx × ny` lattice with spacing `a` whose node `(0, 0)` is at
    /// the origin. Panics if `nx < 2`, `ny < 2` or `a` is not positive.
    pub fn new(nx: usize, ny: usize, a: f64) -> Self {
        assert!(nx >= 2 && ny >= 2, "lattice needs at least 2 x 2 nodes");
        assert!(a > 0.0, "lattice constant must be positive");
        let h = a * 3f64.sqrt() / 2.0;
        let mut reference = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            let off = if j % 2 == 1 { a / 2.0 } else { 0.0 };
            for i in 0..nx {
                reference.push([i as f64 * a + off, j as f64 * h, 0.0]);
            }
        }
        let id = |i: usize, j: usize| (j * nx + i) as u32;
        let mut triangles = Vec::with_capacity(2 * (nx - 1) * (ny - 1));
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                if j % 2 == 0 {
                    // Row j unshifted, row j+1 shifted right by a/2.
                    triangles.push([id(i, j), id(i + 1, j), id(i, j + 1)]);
                    triangles.push([id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
                } else {
                    // Row j shifted, row j+1 unshifted.
                    triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
                    triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                }
            }
        }
        TriangularLattice {
            nx,
            ny,
            a,
            reference,
            triangles,
        }
    }

    /// Index of node `(i, j)` (column `i`, row `j`).
    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.nx + i
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.reference.len()
    }

    /// `true` if the lattice has no nodes (never for a constructed lattice).
    pub fn is_empty(&self) -> bool {
        self.reference.is_empty()
    }

    /// Row-height `a√3/2`, length units.
    pub fn row_height(&self) -> f64 {
        self.a * 3f64.sqrt() / 2.0
    }

    /// Reference positions translated so that node `(i, j)` is at the origin.
    pub fn centered_on(&self, i: usize, j: usize) -> Vec<[f64; 3]> {
        let c = self.reference[self.index(i, j)];
        self.reference
            .iter()
            .map(|p| [p[0] - c[0], p[1] - c[1], p[2] - c[2]])
            .collect()
    }

    /// Applies `map` to every reference position (e.g. to bend the sheet).
    pub fn map<F: Fn([f64; 3]) -> [f64; 3]>(&self, map: F) -> Vec<[f64; 3]> {
        self.reference.iter().map(|&p| map(p)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangles_are_ccw_equilateral() {
        let l = TriangularLattice::new(7, 6, 1.5);
        assert_eq!(l.triangles.len(), 2 * 6 * 5);
        for t in &l.triangles {
            let p: Vec<[f64; 3]> = t.iter().map(|&k| l.reference[k as usize]).collect();
            let e1 = [p[1][0] - p[0][0], p[1][1] - p[0][1]];
            let e2 = [p[2][0] - p[0][0], p[2][1] - p[0][1]];
            let cz = e1[0] * e2[1] - e1[1] * e2[0];
            let area = 0.5 * cz;
            let expected = 3f64.sqrt() / 4.0 * 1.5 * 1.5;
            assert!(cz > 0.0, "triangle {t:?} not CCW");
            assert!((area - expected).abs() < 1e-12);
            for k in 0..3 {
                let a = p[k];
                let b = p[(k + 1) % 3];
                let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
                assert!((d - 1.5).abs() < 1e-12);
            }
        }
    }
}
