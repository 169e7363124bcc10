//! Uniform grid (cell list) over the bounding box of the nodes.
//!
//! Nodes are binned by a counting sort, so the order of nodes within a
//! cell is their index order and every query is deterministic.

use glam::DVec3;

#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    origin: DVec3,
    inv_cell: f64,
    dims: [usize; 3],
    cell_start: Vec<u32>,
    nodes: Vec<u32>,
    /// Positions in cell order (`pos[k]` is the position of `nodes[k]`),
    /// so a neighbour scan reads contiguous memory.
    pos: Vec<DVec3>,
    cell_of: Vec<u32>,
}

impl CellGrid {
    /// Bin `x` into cells no smaller than `min_cell`. The cell size grows if
    /// needed so that the grid has at most `max(8·N, 4096)` cells.
    pub fn build(&mut self, x: &[DVec3], min_cell: f64) {
        let n = x.len();
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for p in x {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let ext = (hi - lo).max(DVec3::splat(min_cell));
        let max_cells = (8 * n).max(4096) as f64;
        let mut cell = min_cell;
        let count = |c: f64| ((ext / c).floor() + DVec3::ONE).element_product();
        if count(cell) > max_cells {
            cell *= (count(cell) / max_cells).cbrt();
            while count(cell) > max_cells {
                cell *= 1.05;
            }
        }
        let d = (ext / cell).floor() + DVec3::ONE;
        self.dims = [d.x as usize, d.y as usize, d.z as usize];
        self.origin = lo;
        self.inv_cell = 1.0 / cell;
        let ncell = self.dims[0] * self.dims[1] * self.dims[2];
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        self.cell_of.resize(n, 0);
        for (i, p) in x.iter().enumerate() {
            let c = self.cell_index(*p);
            self.cell_of[i] = c as u32;
            self.cell_start[c + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.nodes.resize(n, 0);
        self.pos.resize(n, DVec3::ZERO);
        // Fill: reuse a running offset per cell (cell_start shifted).
        let mut fill: Vec<u32> = self.cell_start[..ncell].to_vec();
        for (i, p) in x.iter().enumerate() {
            let c = self.cell_of[i] as usize;
            self.nodes[fill[c] as usize] = i as u32;
            self.pos[fill[c] as usize] = *p;
            fill[c] += 1;
        }
    }

    #[inline]
    fn coords(&self, p: DVec3) -> [usize; 3] {
        let q = (p - self.origin) * self.inv_cell;
        [
            (q.x.max(0.0) as usize).min(self.dims[0] - 1),
            (q.y.max(0.0) as usize).min(self.dims[1] - 1),
            (q.z.max(0.0) as usize).min(self.dims[2] - 1),
        ]
    }

    #[inline]
    fn cell_index(&self, p: DVec3) -> usize {
        let [a, b, c] = self.coords(p);
        (c * self.dims[1] + b) * self.dims[0] + a
    }

    /// Call `f(j, x_j)` for every node in the 27 cells around `p`
    /// (including `p`'s own cell), in a fixed order, with its position at
    /// the time the grid was built.
    #[inline]
    pub fn for_each_near(&self, p: DVec3, mut f: impl FnMut(u32, DVec3)) {
        let [a, b, c] = self.coords(p);
        let [nx, ny, nz] = self.dims;
        for cz in c.saturating_sub(1)..=(c + 1).min(nz - 1) {
            for cy in b.saturating_sub(1)..=(b + 1).min(ny - 1) {
                let row = (cz * ny + cy) * nx;
                let lo = row + a.saturating_sub(1);
                let hi = row + (a + 1).min(nx - 1);
                let s = self.cell_start[lo] as usize;
                let e = self.cell_start[hi + 1] as usize;
                for (&j, &xj) in self.nodes[s..e].iter().zip(&self.pos[s..e]) {
                    f(j, xj);
                }
            }
        }
    }

    /// Call `f(j, x_j)` for every node in the cells that overlap the box
    /// [`lo`, `hi`], in cell order, with its position at the time the grid
    /// was built. Every node inside the box is visited.
    #[inline]
    pub fn for_each_in_box(&self, lo: DVec3, hi: DVec3, mut f: impl FnMut(u32, DVec3)) {
        let [a0, b0, c0] = self.coords(lo);
        let [a1, b1, c1] = self.coords(hi);
        let [nx, ny, _] = self.dims;
        for cz in c0..=c1 {
            for cy in b0..=b1 {
                let row = (cz * ny + cy) * nx;
                let s = self.cell_start[row + a0] as usize;
                let e = self.cell_start[row + a1 + 1] as usize;
                for (&j, &xj) in self.nodes[s..e].iter().zip(&self.pos[s..e]) {
                    f(j, xj);
                }
            }
        }
    }

    pub fn memory_bytes(&self) -> usize {
        4 * (self.cell_start.capacity() + self.nodes.capacity() + self.cell_of.capacity()) + 24 * self.pos.capacity()
    }
}
