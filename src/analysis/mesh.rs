//! Mesh topology and per-node areas.
//!
//! Conventions used throughout the analysis code:
//!
//! * a mesh is `positions: &[[f64; 3]]` (current configuration),
//!   `reference: &[[f64; 3]]` (flat material coordinates, `z = 0`) and
//!   `triangles: &[[u32; 3]]`, counter-clockwise in the reference so that
//!   reference normals are `+z`;
//! * the mesh must be an orientable 2-manifold with boundary; an edge shared
//!   by one triangle is a *boundary edge*, its end nodes are *boundary
//!   nodes*. Edges shared by more than two triangles (non-manifold) are also
//!   reported as boundary so that downstream estimators refuse them;
//! * all areas are in squared length units of whatever configuration the
//!   positions passed in describe (current or reference).

use super::vector::{cross, dot, norm, norm2, sub};

/// Undirected edge list with the number of incident triangles of each edge.
#[derive(Clone, Debug, Default)]
pub struct Edges {
    /// Edge end nodes `[i, j]` with `i < j`, sorted lexicographically.
    pub nodes: Vec<[u32; 2]>,
    /// Number of triangles sharing each edge (1 = boundary, 2 = interior,
    /// more = non-manifold).
    pub triangle_count: Vec<u32>,
    /// For each triangle `t`, the edge index of its side `c`, the side from
    /// `t[c]` to `t[(c + 1) % 3]`.
    pub triangle_edges: Vec<[u32; 3]>,
}

impl Edges {
    /// Builds the edge list of `triangles` (at most `u32::MAX / 3`).
    pub fn new(triangles: &[[u32; 3]]) -> Self {
        assert!(triangles.len() <= (u32::MAX / 3) as usize, "too many triangles");
        // (edge key, slot = 3 * triangle + side)
        let mut all: Vec<(u64, u32)> = Vec::with_capacity(3 * triangles.len());
        for (ti, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let key = ((a.min(b) as u64) << 32) | a.max(b) as u64;
                all.push((key, (3 * ti + k) as u32));
            }
        }
        all.sort_unstable();
        let mut nodes: Vec<[u32; 2]> = Vec::with_capacity(all.len() / 2 + 1);
        let mut triangle_count: Vec<u32> = Vec::with_capacity(all.len() / 2 + 1);
        let mut triangle_edges = vec![[0u32; 3]; triangles.len()];
        let mut last = None;
        for (key, slot) in all {
            if last == Some(key) {
                *triangle_count.last_mut().expect("non-empty") += 1;
            } else {
                nodes.push([(key >> 32) as u32, key as u32]);
                triangle_count.push(1);
                last = Some(key);
            }
            triangle_edges[slot as usize / 3][slot as usize % 3] = (nodes.len() - 1) as u32;
        }
        Edges {
            nodes,
            triangle_count,
            triangle_edges,
        }
    }

    /// Number of edges.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// `true` if there are no edges.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Index of edge `{i, j}` (either order) by binary search, if present.
    pub fn find(&self, i: u32, j: u32) -> Option<usize> {
        self.nodes.binary_search(&[i.min(j), i.max(j)]).ok()
    }

    /// `true` for edges that are not shared by exactly two triangles.
    pub fn is_boundary(&self, e: usize) -> bool {
        self.triangle_count[e] != 2
    }
}

/// Edge list `[i, j]`, `i < j`, sorted, of the triangles.
pub fn edge_list(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    Edges::new(triangles).nodes
}

/// Boundary edges (shared by exactly one triangle, or non-manifold).
pub fn boundary_edges(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let e = Edges::new(triangles);
    (0..e.len()).filter(|&k| e.is_boundary(k)).map(|k| e.nodes[k]).collect()
}

/// Per-node boundary flag for a mesh with `n_nodes` nodes: `true` for the end
/// nodes of boundary (or non-manifold) edges and for nodes that belong to no
/// triangle at all. (A vertex where two otherwise closed fans touch is only
/// detected by [`Topology`]; it cannot occur on a fixed-connectivity lattice.)
pub fn boundary_nodes(n_nodes: usize, triangles: &[[u32; 3]]) -> Vec<bool> {
    boundary_nodes_from_edges(n_nodes, triangles, &Edges::new(triangles))
}

/// [`boundary_nodes`] reusing an [`Edges`] built from the same triangles.
pub fn boundary_nodes_from_edges(n_nodes: usize, triangles: &[[u32; 3]], edges: &Edges) -> Vec<bool> {
    let mut flag = vec![false; n_nodes];
    let mut used = vec![false; n_nodes];
    for t in triangles {
        for &k in t {
            used[k as usize] = true;
        }
    }
    for k in 0..edges.len() {
        if edges.is_boundary(k) {
            flag[edges.nodes[k][0] as usize] = true;
            flag[edges.nodes[k][1] as usize] = true;
        }
    }
    for (f, u) in flag.iter_mut().zip(used) {
        if !u {
            *f = true;
        }
    }
    flag
}

/// Unordered neighbour lists (nodes sharing an edge), each sorted
/// ascending, for a mesh with `n_nodes` nodes.
pub fn node_neighbors(n_nodes: usize, triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    node_neighbors_from_edges(n_nodes, &Edges::new(triangles))
}

/// [`node_neighbors`] from an existing [`Edges`].
pub fn node_neighbors_from_edges(n_nodes: usize, edges: &Edges) -> Vec<Vec<u32>> {
    let mut nb = vec![Vec::new(); n_nodes];
    for &[i, j] in &edges.nodes {
        nb[i as usize].push(j);
        nb[j as usize].push(i);
    }
    for v in &mut nb {
        v.sort_unstable();
    }
    nb
}

/// Ordered one-ring of a node.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OneRing {
    /// Neighbour nodes in counter-clockwise order around the node (as seen
    /// from the side the triangle normals point to, i.e. `+z` in the
    /// reference). For an open ring (boundary node) the first and last
    /// entries are the neighbours along the boundary edges.
    pub neighbors: Vec<u32>,
    /// `true` if the fan of triangles closes around the node (interior node).
    pub closed: bool,
}

/// Connectivity of a triangle mesh: edges, boundary flags, node–triangle
/// incidence and ordered one-rings.
#[derive(Clone, Debug, Default)]
pub struct Topology {
    /// Edge list.
    pub edges: Edges,
    /// Per-node boundary flag (see [`boundary_nodes`]).
    pub boundary: Vec<bool>,
    /// Triangles incident to each node.
    pub node_triangles: Vec<Vec<u32>>,
    /// Ordered one-ring of each node (see [`OneRing`]).
    pub rings: Vec<OneRing>,
}

impl Topology {
    /// Builds the topology for `n_nodes` nodes.
    pub fn new(n_nodes: usize, triangles: &[[u32; 3]]) -> Self {
        let edges = Edges::new(triangles);
        let mut boundary = boundary_nodes_from_edges(n_nodes, triangles, &edges);
        let mut node_triangles = vec![Vec::new(); n_nodes];
        for (ti, t) in triangles.iter().enumerate() {
            for &k in t {
                node_triangles[k as usize].push(ti as u32);
            }
        }
        let mut rings = Vec::with_capacity(n_nodes);
        for (node, tris) in node_triangles.iter().enumerate() {
            let ring = order_ring(node as u32, tris, triangles);
            // A fan that does not cover all incident triangles is
            // non-manifold: flag it so curvature estimators refuse it.
            if !ring.closed {
                boundary[node] = true;
            }
            rings.push(ring);
        }
        Topology {
            edges,
            boundary,
            node_triangles,
            rings,
        }
    }
}

/// Orders the fan of triangles `tris` around `node`.
fn order_ring(node: u32, tris: &[u32], triangles: &[[u32; 3]]) -> OneRing {
    if tris.is_empty() {
        return OneRing::default();
    }
    // For each incident triangle (node, j, k) in CCW order: successor j -> k.
    let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(tris.len());
    for &ti in tris {
        let t = triangles[ti as usize];
        let p = t.iter().position(|&v| v == node).expect("incident");
        pairs.push((t[(p + 1) % 3], t[(p + 2) % 3]));
    }
    let next = |j: u32| pairs.iter().find(|&&(a, _)| a == j).map(|&(_, b)| b);
    // Start at a neighbour that is nobody's successor (open fan), if any.
    let start = pairs
        .iter()
        .map(|&(a, _)| a)
        .find(|&a| !pairs.iter().any(|&(_, b)| b == a));
    let open = start.is_some();
    let first = start.unwrap_or(pairs[0].0);
    let mut neighbors = vec![first];
    let mut cur = first;
    let mut steps = 0;
    while let Some(n) = next(cur) {
        steps += 1;
        if n == first || steps > pairs.len() {
            break;
        }
        neighbors.push(n);
        cur = n;
    }
    let closed = !open && steps == pairs.len() && neighbors.len() == pairs.len();
    let manifold = if open {
        neighbors.len() == pairs.len() + 1
    } else {
        closed
    };
    OneRing {
        neighbors,
        closed: closed && manifold,
    }
}

/// Area of each triangle, `|(p1 − p0) × (p2 − p0)| / 2`.
pub fn triangle_areas(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<f64> {
    triangles
        .iter()
        .map(|t| {
            let p = super::vector::corners(positions, *t);
            0.5 * norm(cross(sub(p[1], p[0]), sub(p[2], p[0])))
        })
        .collect()
}

/// Barycentric node area: one third of the area of every incident triangle.
/// Sums exactly to the total mesh area.
pub fn barycentric_areas(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<f64> {
    let mut area = vec![0.0; positions.len()];
    for (t, a) in triangles.iter().zip(triangle_areas(positions, triangles)) {
        for &k in t {
            area[k as usize] += a / 3.0;
        }
    }
    area
}

/// Mixed Voronoi area of Meyer, Desbrun, Schröder & Barr (2003), the area
/// used to normalise the cotangent Laplacian and the angle deficit.
///
/// For each triangle: if it is non-obtuse, node `i` receives its Voronoi
/// share `(|e_ij|² cot γ_k + |e_ik|² cot γ_j) / 8` (`γ_v` is the angle at
/// corner `v`); if it is obtuse, the obtuse corner receives `A_T/2` and the
/// two others `A_T/4`. Sums exactly to the total mesh area.
pub fn mixed_areas(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<f64> {
    let mut area = vec![0.0; positions.len()];
    for t in triangles {
        let p = super::vector::corners(positions, *t);
        let at = 0.5 * norm(cross(sub(p[1], p[0]), sub(p[2], p[0])));
        // dot products of the two edges at each corner
        let d: [f64; 3] = std::array::from_fn(|c| dot(sub(p[(c + 1) % 3], p[c]), sub(p[(c + 2) % 3], p[c])));
        let obtuse = (0..3).find(|&c| d[c] < 0.0);
        match obtuse {
            Some(o) => {
                for c in 0..3 {
                    area[t[c] as usize] += if c == o { at / 2.0 } else { at / 4.0 };
                }
            }
            None => {
                if at <= 0.0 {
                    continue;
                }
                // cot of corner c = d[c] / (2 A_T)
                for c in 0..3 {
                    let j = (c + 1) % 3;
                    let k = (c + 2) % 3;
                    let e_cj = norm2(sub(p[j], p[c]));
                    let e_ck = norm2(sub(p[k], p[c]));
                    let cot_k = d[k] / (2.0 * at);
                    let cot_j = d[j] / (2.0 * at);
                    area[t[c] as usize] += (e_cj * cot_k + e_ck * cot_j) / 8.0;
                }
            }
        }
    }
    area
}

#[cfg(test)]
mod tests {
    use super::super::lattice::TriangularLattice;
    use super::*;

    #[test]
    fn lattice_edges_and_boundary() {
        let (nx, ny) = (6, 5);
        let l = TriangularLattice::new(nx, ny, 1.0);
        let e = Edges::new(&l.triangles);
        // V - E + F = 1 for a disc
        let v = nx * ny;
        let f = l.triangles.len();
        assert_eq!(v + f - e.len(), 1);
        let b = boundary_edges(&l.triangles);
        assert_eq!(b.len(), 2 * (nx - 1) + 2 * (ny - 1));
        let flags = boundary_nodes(v, &l.triangles);
        assert_eq!(flags.iter().filter(|&&x| x).count(), 2 * (nx + ny) - 4);
        assert!(!flags[l.index(2, 2)]);
        assert!(flags[l.index(0, 2)] && flags[l.index(3, 0)]);
        assert_eq!(e.find(1, 0), Some(0));
        for (t, te) in l.triangles.iter().zip(&e.triangle_edges) {
            for c in 0..3 {
                let (a, b) = (t[c], t[(c + 1) % 3]);
                assert_eq!(e.nodes[te[c] as usize], [a.min(b), a.max(b)]);
            }
        }
    }

    #[test]
    fn one_rings_are_ccw() {
        let l = TriangularLattice::new(6, 6, 1.0);
        let topo = Topology::new(l.len(), &l.triangles);
        for (n, ring) in topo.rings.iter().enumerate() {
            let interior = !topo.boundary[n];
            assert_eq!(ring.closed, interior);
            if interior {
                assert_eq!(ring.neighbors.len(), 6);
            }
            // consecutive neighbours turn counter-clockwise by 60 degrees
            let c = l.reference[n];
            let ang: Vec<f64> = ring
                .neighbors
                .iter()
                .map(|&k| {
                    let p = l.reference[k as usize];
                    (p[1] - c[1]).atan2(p[0] - c[0])
                })
                .collect();
            for w in ang.windows(2) {
                let mut d = w[1] - w[0];
                if d < 0.0 {
                    d += 2.0 * std::f64::consts::PI;
                }
                assert!((d - std::f64::consts::PI / 3.0).abs() < 1e-9, "node {n}");
            }
        }
        // a corner node with a single triangle has an open ring of 2
        let corner = topo.rings[l.index(0, 0)].clone();
        assert!(!corner.closed);
        assert!(corner.neighbors.len() >= 2);
    }

    #[test]
    fn areas_sum_to_total() {
        let l = TriangularLattice::new(8, 7, 0.7);
        let total: f64 = triangle_areas(&l.reference, &l.triangles).iter().sum();
        let bary: f64 = barycentric_areas(&l.reference, &l.triangles).iter().sum();
        let mixed = mixed_areas(&l.reference, &l.triangles);
        assert!((bary - total).abs() < 1e-10 * total);
        assert!((mixed.iter().sum::<f64>() - total).abs() < 1e-10 * total);
        // interior node of an equilateral lattice: hexagonal Voronoi cell
        let cell = 3f64.sqrt() / 2.0 * 0.7 * 0.7;
        assert!((mixed[l.index(3, 3)] - cell).abs() < 1e-12);
    }

    #[test]
    fn mixed_area_of_obtuse_triangle() {
        let p = [[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [2.0, 0.5, 0.0]];
        let t = [[0u32, 1, 2]];
        let a = mixed_areas(&p, &t);
        let at = 0.5 * 4.0 * 0.5;
        assert!((a[2] - at / 2.0).abs() < 1e-12);
        assert!((a[0] - at / 4.0).abs() < 1e-12);
    }
}
