//! A sparse Cholesky factorisation of a sheet's graph Laplacian plus a
//! shift, `A = L + c I` (L_ii = degree of node i, L_ij = −1 for every edge),
//! solved for the three components of a vector field at once: the
//! preconditioner of [`crate::minimize::lbfgs_preconditioned`].
//!
//! Ordering: geometric nested dissection on the given positions (split the
//! node set at the median of its longest extent; the nodes of the lower
//! half with a neighbour in the upper half form the separator, numbered
//! last), which keeps the fill of a 2D mesh near N log N. Factorisation:
//! the up-looking algorithm of T. Davis, *Direct Methods for Sparse Linear
//! Systems* (SIAM 2006), `cs_etree`, `cs_ereach` and `cs_chol`, with the
//! column counts from one symbolic pass of the same row patterns.

use crate::par::SharedMut;
use glam::DVec3;
use std::ops::Range;

const NONE: usize = usize::MAX;

/// The factor `P A Pᵀ = L Lᵀ`, columns of L stored with the diagonal first.
#[derive(Clone, Debug)]
pub struct LaplacianCholesky {
    /// `perm[new] = old` node index.
    perm: Vec<u32>,
    lp: Vec<usize>,
    li: Vec<u32>,
    lx: Vec<f64>,
    /// The same factor by rows (off-diagonal entries, columns ascending)
    /// for the forward solve, and its diagonal.
    rp: Vec<usize>,
    rj: Vec<u32>,
    rx: Vec<f64>,
    diag: Vec<f64>,
    /// The dissection tree, whose halves are solved in parallel.
    tree: NdTree,
}

/// The nested-dissection tree over the new numbering: a set's rows are its
/// lower half, its upper half, then its separator. No entry of the factor
/// couples the two halves, so they are solved independently.
#[derive(Clone, Debug)]
enum NdTree {
    Leaf(Range<usize>),
    Split {
        all: Range<usize>,
        lower: Box<NdTree>,
        upper: Box<NdTree>,
        sep: Range<usize>,
    },
}

/// Sets of fewer rows than this are solved on one thread.
const PARALLEL_ROWS: usize = 2048;

impl LaplacianCholesky {
    /// Factor `L + shift I` of the graph with `n` nodes and `edges`, ordered
    /// by nested dissection on `positions`. `shift` must be positive (the
    /// Laplacian alone is singular).
    pub fn new(n: usize, edges: &[[u32; 2]], positions: &[DVec3], shift: f64) -> Self {
        assert!(shift > 0.0 && shift.is_finite(), "the shift must be positive");
        assert_eq!(positions.len(), n);
        // Adjacency (CSR).
        let mut deg = vec![0usize; n];
        for &[i, j] in edges {
            deg[i as usize] += 1;
            deg[j as usize] += 1;
        }
        let mut start = vec![0usize; n + 1];
        for i in 0..n {
            start[i + 1] = start[i] + deg[i];
        }
        let mut fill = start.clone();
        let mut adj = vec![0u32; start[n]];
        for &[i, j] in edges {
            adj[fill[i as usize]] = j;
            fill[i as usize] += 1;
            adj[fill[j as usize]] = i;
            fill[j as usize] += 1;
        }
        let (perm, tree) = nested_dissection(n, &start, &adj, positions);
        let mut inv = vec![0u32; n];
        for (new, &old) in perm.iter().enumerate() {
            inv[old as usize] = new as u32;
        }
        // Upper triangle of the permuted matrix by columns: rows < k of
        // column k (off-diagonal −1), the diagonal kept apart.
        let mut ap = vec![0usize; n + 1];
        for &[i, j] in edges {
            let (a, b) = (inv[i as usize], inv[j as usize]);
            ap[a.max(b) as usize + 1] += 1;
        }
        for k in 0..n {
            ap[k + 1] += ap[k];
        }
        let mut ai = vec![0u32; ap[n]];
        let mut next = ap.clone();
        for &[i, j] in edges {
            let (a, b) = (inv[i as usize], inv[j as usize]);
            let (lo, hi) = (a.min(b), a.max(b) as usize);
            ai[next[hi]] = lo;
            next[hi] += 1;
        }
        let diag: Vec<f64> = perm.iter().map(|&old| deg[old as usize] as f64 + shift).collect();
        // Elimination tree.
        let mut parent = vec![NONE; n];
        let mut ancestor = vec![NONE; n];
        for k in 0..n {
            for &i in &ai[ap[k]..ap[k + 1]] {
                let mut i = i as usize;
                while i != NONE && i < k {
                    let up = ancestor[i];
                    ancestor[i] = k;
                    if up == NONE {
                        parent[i] = k;
                    }
                    i = up;
                }
            }
        }
        // Row patterns of L (ereach), first to count the columns.
        let mut mark = vec![NONE; n];
        let mut stack = vec![0usize; n];
        let mut pattern = vec![0usize; n];
        let mut ereach = |k: usize, pattern: &mut [usize]| -> usize {
            let mut top = n;
            mark[k] = k;
            for &i in &ai[ap[k]..ap[k + 1]] {
                let mut i = i as usize;
                let mut len = 0;
                while mark[i] != k {
                    stack[len] = i;
                    len += 1;
                    mark[i] = k;
                    i = parent[i];
                }
                while len > 0 {
                    len -= 1;
                    top -= 1;
                    pattern[top] = stack[len];
                }
            }
            top
        };
        let mut count = vec![1usize; n];
        for k in 0..n {
            let top = ereach(k, &mut pattern);
            for &j in &pattern[top..] {
                count[j] += 1;
            }
        }
        let mut lp = vec![0usize; n + 1];
        for k in 0..n {
            lp[k + 1] = lp[k] + count[k];
        }
        let mut li = vec![0u32; lp[n]];
        let mut lx = vec![0.0; lp[n]];
        let mut c: Vec<usize> = lp[..n].to_vec();
        let mut x = vec![0.0; n];
        // The diagonal entry of column k is written when row k is done;
        // the off-diagonal entries of a column are appended after it.
        for k in 0..n {
            let top = ereach(k, &mut pattern);
            for &i in &ai[ap[k]..ap[k + 1]] {
                x[i as usize] = -1.0;
            }
            let mut d = diag[k];
            for &i in &pattern[top..] {
                let lki = x[i] / lx[lp[i]];
                x[i] = 0.0;
                for p in lp[i] + 1..c[i] {
                    x[li[p] as usize] -= lx[p] * lki;
                }
                d -= lki * lki;
                li[c[i]] = k as u32;
                lx[c[i]] = lki;
                c[i] += 1;
            }
            assert!(d > 0.0, "L + cI is positive definite");
            li[c[k]] = k as u32;
            lx[c[k]] = d.sqrt();
            c[k] += 1;
        }
        // Rows of the factor: entry (k, j) of column j appended to row k,
        // columns in ascending order.
        let mut rp = vec![0usize; n + 1];
        for &k in &li {
            rp[k as usize + 1] += 1;
        }
        for j in 0..n {
            rp[j + 1] -= 1; // the diagonal
            rp[j + 1] += rp[j];
        }
        let (mut rj, mut rx) = (vec![0u32; rp[n]], vec![0.0; rp[n]]);
        let mut next = rp.clone();
        let mut diag = vec![0.0; n];
        for j in 0..n {
            diag[j] = lx[lp[j]];
            for p in lp[j] + 1..lp[j + 1] {
                let k = li[p] as usize;
                rj[next[k]] = j as u32;
                rx[next[k]] = lx[p];
                next[k] += 1;
            }
        }
        LaplacianCholesky {
            perm,
            lp,
            li,
            lx,
            rp,
            rj,
            rx,
            diag,
            tree,
        }
    }

    /// Entries of the factor (its diagonal included).
    pub fn factor_entries(&self) -> usize {
        self.lx.len()
    }

    /// Replace `b` by `(L + c I)⁻¹ b`, each component on its own. `b` may
    /// hold several fields of n nodes one after another (a beam sheet's
    /// forces and moments); each is solved as if alone, to the same bits,
    /// in one pass over the factor.
    pub fn solve(&self, b: &mut [DVec3]) {
        let n = self.perm.len();
        assert!(
            n > 0 && b.len().is_multiple_of(n),
            "solve: {} values for {n} nodes",
            b.len()
        );
        match b.len() / n {
            1 => self.solve_blocks::<1>(b),
            2 => self.solve_blocks::<2>(b),
            _ => b.chunks_mut(n).for_each(|part| self.solve_blocks::<1>(part)),
        }
    }

    /// [`Self::solve`] of `K` fields of n nodes together: L y = b by rows,
    /// Lᵀ x = y by columns, the two halves of each dissection in parallel
    /// (each row and each column is summed in a fixed order, so the bits
    /// do not depend on the schedule).
    fn solve_blocks<const K: usize>(&self, b: &mut [DVec3]) {
        let n = self.perm.len();
        let mut y: Vec<[DVec3; K]> = self
            .perm
            .iter()
            .map(|&old| std::array::from_fn(|c| b[c * n + old as usize]))
            .collect();
        let ys = SharedMut::new(&mut y);
        self.forward(&self.tree, ys);
        self.backward(&self.tree, ys);
        for (new, &old) in self.perm.iter().enumerate() {
            for c in 0..K {
                b[c * n + old as usize] = y[new][c];
            }
        }
    }

    /// Forward solve of the rows of `t`: its halves first, then its separator.
    fn forward<const K: usize>(&self, t: &NdTree, y: SharedMut<[DVec3; K]>) {
        match t {
            NdTree::Leaf(r) => self.forward_rows(r.clone(), y),
            NdTree::Split { all, lower, upper, sep } => {
                if all.len() >= PARALLEL_ROWS {
                    rayon::join(|| self.forward(lower, y), || self.forward(upper, y));
                } else {
                    self.forward(lower, y);
                    self.forward(upper, y);
                }
                self.forward_rows(sep.clone(), y);
            }
        }
    }

    /// Backward solve of the columns of `t`: its separator first, then its halves.
    fn backward<const K: usize>(&self, t: &NdTree, y: SharedMut<[DVec3; K]>) {
        match t {
            NdTree::Leaf(r) => self.backward_columns(r.clone(), y),
            NdTree::Split { all, lower, upper, sep } => {
                self.backward_columns(sep.clone(), y);
                if all.len() >= PARALLEL_ROWS {
                    rayon::join(|| self.backward(lower, y), || self.backward(upper, y));
                } else {
                    self.backward(upper, y);
                    self.backward(lower, y);
                }
            }
        }
    }

    /// y_i ← (y_i − Σ_j L_ij y_j) / L_ii for the rows i of `r` in order.
    fn forward_rows<const K: usize>(&self, r: Range<usize>, y: SharedMut<[DVec3; K]>) {
        for i in r {
            // SAFETY: row i is written only here; the rows j < i it reads
            // are earlier rows of the same set or rows of its halves, all
            // finished (see `forward`), and no thread writes them.
            unsafe {
                let mut acc = y.0.add(i).read();
                for p in self.rp[i]..self.rp[i + 1] {
                    let (yj, l) = (y.0.add(self.rj[p] as usize).read(), self.rx[p]);
                    for c in 0..K {
                        acc[c] -= yj[c] * l;
                    }
                }
                let d = self.diag[i];
                y.0.add(i).write(acc.map(|v| v / d));
            }
        }
    }

    /// x_j ← (y_j − Σ_k L_kj x_k) / L_jj for the columns j of `r`, last first.
    fn backward_columns<const K: usize>(&self, r: Range<usize>, y: SharedMut<[DVec3; K]>) {
        for j in r.rev() {
            let (s, e) = (self.lp[j], self.lp[j + 1]);
            // SAFETY: x_j is written only here; the rows k > j it reads are
            // later columns of the same set or of the separators above it,
            // all finished (see `backward`), and no thread writes them.
            unsafe {
                let mut xj = y.0.add(j).read();
                for p in s + 1..e {
                    let (xk, l) = (y.0.add(self.li[p] as usize).read(), self.lx[p]);
                    for c in 0..K {
                        xj[c] -= xk[c] * l;
                    }
                }
                let d = self.lx[s];
                y.0.add(j).write(xj.map(|v| v / d));
            }
        }
    }
}

/// Nested-dissection order (`order[new] = old`) of the graph (CSR
/// `start`, `adj`) by coordinate bisection of `positions`, and its tree.
fn nested_dissection(n: usize, start: &[usize], adj: &[u32], positions: &[DVec3]) -> (Vec<u32>, NdTree) {
    let mut order = Vec::with_capacity(n);
    let mut stamp = vec![0u32; n];
    let mut id = 0u32;
    let graph = (start, adj, positions);
    let tree = dissect((0..n as u32).collect(), &mut order, &mut stamp, &mut id, graph);
    (order, tree)
}

/// Order `set` as (lower half without the separator, upper half,
/// separator), each half dissected in turn, appending to `order`.
fn dissect(
    mut set: Vec<u32>,
    order: &mut Vec<u32>,
    stamp: &mut [u32],
    id: &mut u32,
    graph: (&[usize], &[u32], &[DVec3]),
) -> NdTree {
    let (start, adj, positions) = graph;
    let first = order.len();
    if set.len() <= 16 {
        order.extend(set);
        return NdTree::Leaf(first..order.len());
    }
    let (lo, hi) = set.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(-f64::INFINITY)),
        |(lo, hi), &i| {
            let p = positions[i as usize];
            (lo.min(p), hi.max(p))
        },
    );
    let ext = hi - lo;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let mid = set.len() / 2;
    set.select_nth_unstable_by(mid, |&a, &b| {
        positions[a as usize][axis]
            .total_cmp(&positions[b as usize][axis])
            .then(a.cmp(&b))
    });
    let upper = set.split_off(mid);
    *id += 1;
    for &i in &upper {
        stamp[i as usize] = *id;
    }
    let here = *id;
    let (sep, lower): (Vec<u32>, Vec<u32>) = set.into_iter().partition(|&i| {
        adj[start[i as usize]..start[i as usize + 1]]
            .iter()
            .any(|&j| stamp[j as usize] == here)
    });
    let lower = dissect(lower, order, stamp, id, graph);
    let upper = dissect(upper, order, stamp, id, graph);
    let s = order.len();
    order.extend(sep);
    NdTree::Split {
        all: first..order.len(),
        lower: Box::new(lower),
        upper: Box::new(upper),
        sep: s..order.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `(L + c I) u` on the graph, each component.
    fn apply(n: usize, edges: &[[u32; 2]], c: f64, u: &[DVec3]) -> Vec<DVec3> {
        let mut out: Vec<DVec3> = u.iter().map(|v| *v * c).collect();
        for &[i, j] in edges {
            let d = u[i as usize] - u[j as usize];
            out[i as usize] += d;
            out[j as usize] -= d;
        }
        assert_eq!(out.len(), n);
        out
    }

    #[test]
    fn the_factor_solves_the_shifted_laplacian_of_a_lattice_and_a_closed_shell() {
        let disc = crate::lattice::generate(crate::lattice::Shape::Disk { diameter: 2.0 }, 0.05, 0.0);
        let disc_topo = crate::topology::Topology::build(disc.reference.len(), &disc.triangles).unwrap();
        let cube = crate::mesh::shells::closed_box([1.0, 1.0, 1.0], 0.05).unwrap().mesh;
        let cube_topo = crate::topology::Topology::build(cube.positions.len(), &cube.triangles).unwrap();
        let cube_x: Vec<DVec3> = cube.positions.iter().map(|p| DVec3::from_array(*p)).collect();
        for (topo, x) in [(&disc_topo, &disc.reference), (&cube_topo, &cube_x)] {
            let n = topo.nodes;
            for shift in [1e-4, 0.1] {
                let f = LaplacianCholesky::new(n, &topo.edges, x, shift);
                // A smooth field and a rough one.
                let b: Vec<DVec3> = x
                    .iter()
                    .enumerate()
                    .map(|(i, p)| DVec3::new(p.x.sin(), (3.0 * p.y).cos() + p.z, ((i * 7919) % 13) as f64 - 6.0))
                    .collect();
                let mut u = b.clone();
                f.solve(&mut u);
                // Two fields at once (a beam sheet's forces and moments):
                // each to the same bits as alone.
                let mut two: Vec<DVec3> = b.iter().chain(b.iter().rev()).copied().collect();
                f.solve(&mut two);
                let mut rev: Vec<DVec3> = b.iter().rev().copied().collect();
                f.solve(&mut rev);
                assert!(
                    two[..n] == u[..] && two[n..] == rev[..],
                    "n = {n}: a two-field solve differs"
                );
                let r = apply(n, &topo.edges, shift, &u);
                let err = r.iter().zip(&b).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
                let scale = b.iter().map(|v| v.length()).fold(0.0, f64::max);
                assert!(err < 1e-9 * scale, "n = {n}, shift {shift}: residual {err:e}");
            }
            // Nested dissection keeps the fill far below the dense triangle.
            let f = LaplacianCholesky::new(n, &topo.edges, x, 0.1);
            let nl = (n as f64).ln();
            assert!(
                (f.factor_entries() as f64) < 8.0 * n as f64 * nl,
                "n = {n}: {} entries",
                f.factor_entries()
            );
        }
    }

    #[test]
    fn the_parallel_solve_gives_the_same_bits_on_one_and_two_threads() {
        // About 4000 nodes: the top dissections are solved in parallel.
        let disc = crate::lattice::generate(crate::lattice::Shape::Disk { diameter: 2.0 }, 0.03, 0.0);
        let topo = crate::topology::Topology::build(disc.reference.len(), &disc.triangles).unwrap();
        let n = topo.nodes;
        assert!(n > PARALLEL_ROWS, "{n} nodes");
        let f = LaplacianCholesky::new(n, &topo.edges, &disc.reference, 1e-2);
        let b: Vec<DVec3> = (0..2 * n)
            .map(|i| DVec3::new((i as f64 * 0.37).sin(), ((i * 7919) % 13) as f64 - 6.0, 1.0))
            .collect();
        let solve_on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut u = b.clone();
            pool.install(|| f.solve(&mut u));
            u
        };
        let (one, two) = (solve_on(1), solve_on(2));
        assert!(one == two, "the solve depends on the thread count");
        let r = apply(n, &topo.edges, 1e-2, &one[..n]);
        let err = r.iter().zip(&b).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
        assert!(err < 1e-9 * 7.0, "residual {err:e}");
    }
}
