//! Mesh topology built once: edges, hinges (pairs of triangles sharing an
//! edge), bonded-neighbour lists, and the colourings that let the force
//! loops scatter in parallel without races and in a fixed summation order.

use std::collections::HashMap;

/// Elements (edges or hinges) grouped so that no two elements of the same
/// colour share a node. Within a colour, elements keep their mesh order.
#[derive(Clone, Debug, Default)]
pub struct Coloring {
    /// `offsets[c]..offsets[c+1]` is the range of colour `c` in the
    /// reordered element array.
    pub offsets: Vec<usize>,
}

impl Coloring {
    pub fn colors(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }
    pub fn range(&self, c: usize) -> std::ops::Range<usize> {
        self.offsets[c]..self.offsets[c + 1]
    }
}

/// Greedy colouring of elements given by their node lists. Returns the
/// permutation (new order of element indices) and the colour offsets.
/// Deterministic: depends only on the element order.
pub fn greedy_color<const K: usize>(elems: &[[u32; K]], nodes: usize) -> (Vec<usize>, Coloring) {
    // Per-node bit set of colours already used by incident elements.
    let mut used: Vec<u128> = vec![0; nodes];
    let mut color = vec![0u8; elems.len()];
    let mut ncolors = 0usize;
    for (e, el) in elems.iter().enumerate() {
        let mask = el.iter().fold(0u128, |m, &n| m | used[n as usize]);
        let c = (!mask).trailing_zeros() as usize;
        assert!(c < 128, "mesh too irregular to colour with 128 colours");
        color[e] = c as u8;
        ncolors = ncolors.max(c + 1);
        for &n in el {
            used[n as usize] |= 1u128 << c;
        }
    }
    let mut counts = vec![0usize; ncolors + 1];
    for &c in &color {
        counts[c as usize + 1] += 1;
    }
    for c in 0..ncolors {
        counts[c + 1] += counts[c];
    }
    let offsets = counts.clone();
    let mut perm = vec![0usize; elems.len()];
    let mut fill = counts;
    for (e, &c) in color.iter().enumerate() {
        perm[fill[c as usize]] = e;
        fill[c as usize] += 1;
    }
    (perm, Coloring { offsets })
}

/// Static connectivity of a triangulated sheet.
#[derive(Clone, Debug)]
pub struct Topology {
    pub nodes: usize,
    pub triangles: Vec<[u32; 3]>,
    /// Unique edges (i < j), ordered by colour (see `edge_colors`).
    pub edges: Vec<[u32; 2]>,
    pub edge_colors: Coloring,
    /// Hinges `[i, j, k, l]`: triangles (i, j, k) and (j, i, l), both in
    /// the mesh's counter-clockwise orientation, share the edge (i, j).
    /// Ordered by colour (see `hinge_colors`).
    pub hinges: Vec<[u32; 4]>,
    pub hinge_colors: Coloring,
    /// Bonded neighbours in CSR form (sorted), for contact exclusion.
    pub nbr_start: Vec<u32>,
    pub nbr: Vec<u32>,
    /// Nodes on the boundary (on an edge that belongs to one triangle).
    pub boundary: Vec<bool>,
}

/// Error for meshes that cannot be simulated as a sheet.
#[derive(Debug, thiserror::Error)]
pub enum TopologyError {
    #[error("edge ({0}, {1}) is shared by more than two triangles (non-manifold mesh)")]
    NonManifold(u32, u32),
    #[error("edge ({0}, {1}) is traversed twice in the same direction: triangle orientation is inconsistent")]
    Orientation(u32, u32),
    #[error("triangle {0} references node {1}, but the mesh has {2} nodes")]
    BadIndex(usize, u32, usize),
    #[error("triangle {0} has a repeated node")]
    Degenerate(usize),
}

impl Topology {
    /// The number of edges at node `i`.
    pub fn degree(&self, i: usize) -> usize {
        (self.nbr_start[i + 1] - self.nbr_start[i]) as usize
    }

    pub fn build(nodes: usize, triangles: &[[u32; 3]]) -> Result<Self, TopologyError> {
        // Directed half-edge -> (triangle, opposite node).
        let mut half: HashMap<(u32, u32), (usize, u32)> = HashMap::with_capacity(triangles.len() * 3);
        for (t, tri) in triangles.iter().enumerate() {
            for &n in tri {
                if n as usize >= nodes {
                    return Err(TopologyError::BadIndex(t, n, nodes));
                }
            }
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                return Err(TopologyError::Degenerate(t));
            }
            for k in 0..3 {
                let (i, j, o) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
                if half.insert((i, j), (t, o)).is_some() {
                    return Err(TopologyError::Orientation(i.min(j), i.max(j)));
                }
            }
        }
        // Deterministic edge order: by triangle, then corner.
        let mut edges = Vec::new();
        let mut hinges = Vec::new();
        let mut boundary = vec![false; nodes];
        for tri in triangles {
            for k in 0..3 {
                let (i, j, o) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
                match half.get(&(j, i)) {
                    Some(&(_, o2)) => {
                        if i < j {
                            edges.push([i, j]);
                            hinges.push([i, j, o, o2]);
                        }
                    }
                    None => {
                        edges.push([i.min(j), i.max(j)]);
                        boundary[i as usize] = true;
                        boundary[j as usize] = true;
                    }
                }
            }
        }
        // An edge with more than two triangles would have shown up as a
        // repeated directed half-edge above, except for the case of three
        // triangles with alternating orientation; catch duplicates here.
        let mut seen = std::collections::HashSet::with_capacity(edges.len());
        for e in &edges {
            if !seen.insert((e[0], e[1])) {
                return Err(TopologyError::NonManifold(e[0], e[1]));
            }
        }
        // Sort edges by their nodes for locality, then colour.
        edges.sort_unstable();
        hinges.sort_unstable_by_key(|h| (h[0].min(h[1]), h[0].max(h[1])));
        let (perm, edge_colors) = greedy_color(&edges, nodes);
        let edges: Vec<[u32; 2]> = perm.iter().map(|&e| edges[e]).collect();
        let (perm, hinge_colors) = greedy_color(&hinges, nodes);
        let hinges: Vec<[u32; 4]> = perm.iter().map(|&e| hinges[e]).collect();
        // Bonded neighbours.
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); nodes];
        for &[i, j] in &edges {
            lists[i as usize].push(j);
            lists[j as usize].push(i);
        }
        let mut nbr_start = Vec::with_capacity(nodes + 1);
        let mut nbr = Vec::with_capacity(edges.len() * 2);
        nbr_start.push(0);
        for l in &mut lists {
            l.sort_unstable();
            nbr.extend_from_slice(l);
            nbr_start.push(nbr.len() as u32);
        }
        Ok(Topology {
            nodes,
            triangles: triangles.to_vec(),
            edges,
            edge_colors,
            hinges,
            hinge_colors,
            nbr_start,
            nbr,
            boundary,
        })
    }

    /// Bonded neighbours of node `i`, sorted.
    pub fn neighbors(&self, i: usize) -> &[u32] {
        &self.nbr[self.nbr_start[i] as usize..self.nbr_start[i + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::{Shape, generate};
    use std::collections::HashSet;

    fn check_coloring<const K: usize>(elems: &[[u32; K]], c: &Coloring) {
        for col in 0..c.colors() {
            let mut seen = HashSet::new();
            for e in &elems[c.range(col)] {
                for &n in e {
                    assert!(seen.insert(n), "two elements of colour {col} share node {n}");
                }
            }
        }
        assert_eq!(*c.offsets.last().unwrap(), elems.len());
    }

    #[test]
    fn lattice_topology_counts_and_colourings() {
        let m = generate(
            Shape::Rectangle {
                width: 1.0,
                height: 0.8,
            },
            0.05,
            0.0,
        );
        let t = Topology::build(m.node_count(), &m.triangles).unwrap();
        // Euler: V - E + F = 1 for a disk-like sheet.
        assert_eq!(t.nodes as i64 - t.edges.len() as i64 + m.triangles.len() as i64, 1);
        let interior_edges = t.hinges.len();
        assert_eq!(
            2 * interior_edges + (t.edges.len() - interior_edges),
            3 * m.triangles.len()
        );
        check_coloring(&t.edges, &t.edge_colors);
        check_coloring(&t.hinges, &t.hinge_colors);
        assert!(t.edge_colors.colors() <= 8, "{}", t.edge_colors.colors());
        assert!(t.hinge_colors.colors() <= 24, "{}", t.hinge_colors.colors());
        // Interior nodes have 6 bonded neighbours.
        for i in 0..t.nodes {
            if !t.boundary[i] {
                assert_eq!(t.neighbors(i).len(), 6);
            }
        }
        // Hinge wings are on opposite sides, triangles CCW.
        for h in &t.hinges {
            let p = h.map(|i| m.reference[i as usize]);
            let n1 = (p[1] - p[0]).cross(p[2] - p[0]);
            let n2 = (p[0] - p[1]).cross(p[3] - p[1]);
            assert!(n1.z > 0.0 && n2.z > 0.0);
        }
    }

    #[test]
    fn inconsistent_orientation_is_refused() {
        let tris = [[0, 1, 2], [0, 1, 3]];
        assert!(matches!(
            Topology::build(4, &tris),
            Err(TopologyError::Orientation(0, 1))
        ));
        assert!(matches!(
            Topology::build(3, &[[0, 1, 5]]),
            Err(TopologyError::BadIndex(0, 5, 3))
        ));
    }
}

/// Elements grouped into blocks of nearby node indices, and blocks grouped
/// into colours such that blocks of one colour touch disjoint node ranges.
///
/// A block is processed sequentially by one thread (its nodes stay in
/// cache); blocks of one colour run in parallel. Every node therefore
/// receives its contributions in a fixed order: by colour, then by the
/// element order inside its block, whatever the number of threads.
#[derive(Clone, Debug, Default)]
pub struct BlockColoring {
    /// Element range of each block (in the reordered element array).
    pub blocks: Vec<std::ops::Range<usize>>,
    /// Block indices of each colour.
    pub colors: Vec<Vec<usize>>,
}

/// Partition elements into blocks by the block of their smallest node
/// (`block_nodes` consecutive node indices per block), keeping the element
/// order within a block, and colour the blocks greedily by the overlap of
/// their node spans. Returns the permutation of the elements.
pub fn block_color<const K: usize>(elems: &[[u32; K]], block_nodes: usize) -> (Vec<usize>, BlockColoring) {
    let key = |e: &[u32; K]| *e.iter().min().unwrap() as usize / block_nodes;
    let mut perm: Vec<usize> = (0..elems.len()).collect();
    perm.sort_by_key(|&e| (key(&elems[e]), e));
    let mut blocks = Vec::new();
    let mut spans: Vec<(u32, u32)> = Vec::new();
    let mut start = 0;
    while start < perm.len() {
        let k = key(&elems[perm[start]]);
        let mut end = start;
        let (mut lo, mut hi) = (u32::MAX, 0);
        while end < perm.len() && key(&elems[perm[end]]) == k {
            for &n in &elems[perm[end]] {
                lo = lo.min(n);
                hi = hi.max(n);
            }
            end += 1;
        }
        blocks.push(start..end);
        spans.push((lo, hi));
        start = end;
    }
    let mut color_of: Vec<usize> = Vec::with_capacity(blocks.len());
    let mut colors: Vec<Vec<usize>> = Vec::new();
    for b in 0..blocks.len() {
        let (lo, hi) = spans[b];
        let mut used = vec![false; colors.len() + 1];
        for p in 0..b {
            let (plo, phi) = spans[p];
            if plo <= hi && lo <= phi {
                used[color_of[p]] = true;
            }
        }
        let c = used.iter().position(|u| !u).unwrap();
        if c == colors.len() {
            colors.push(Vec::new());
        }
        colors[c].push(b);
        color_of.push(c);
    }
    (perm, BlockColoring { blocks, colors })
}

/// Largest index difference between two nodes of one element (the mesh
/// bandwidth), which sets the block size needed for two colours.
pub fn bandwidth<const K: usize>(elems: &[[u32; K]]) -> usize {
    elems
        .iter()
        .map(|e| (e.iter().max().unwrap() - e.iter().min().unwrap()) as usize)
        .max()
        .unwrap_or(0)
}

#[cfg(test)]
mod block_tests {
    use super::*;
    use crate::lattice::{Shape, generate};

    #[test]
    fn block_colours_touch_disjoint_nodes_and_cover_every_element() {
        let m = generate(
            Shape::Rectangle {
                width: 3.0,
                height: 2.0,
            },
            0.05,
            0.0,
        );
        let t = Topology::build(m.node_count(), &m.triangles).unwrap();
        let bw = bandwidth(&t.hinges);
        let (perm, bc) = block_color(&t.hinges, (2 * bw).max(64));
        let mut sorted = perm.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..t.hinges.len()).collect::<Vec<_>>());
        assert!(bc.colors.len() <= 2, "{} colours", bc.colors.len());
        for col in &bc.colors {
            let mut owner = vec![usize::MAX; t.nodes];
            for &b in col {
                for &e in &perm[bc.blocks[b].clone()] {
                    for &n in &t.hinges[e] {
                        assert!(
                            owner[n as usize] == usize::MAX || owner[n as usize] == b,
                            "node {n} in two blocks of a colour"
                        );
                        owner[n as usize] = b;
                    }
                }
            }
        }
    }
}
