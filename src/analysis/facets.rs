//! Facet segmentation and characteristic facet size (thesis §4.2–4.3).
//!
//! # Procedure (thesis §4.3)
//!
//! 1. **Threshold** the node mean curvature: sign `+1` where `H > t`, `−1`
//!    where `H < −t`, `0` ("ridge / undetermined") where `|H| ≤ t` or `H`
//!    is not finite (boundary nodes carry `NAN` from
//!    [`super::curvature::mean_curvature`]; see [`fill_nan_from_neighbors`]
//!    to include them). The thesis uses `t = 0`.
//! 2. **Connected regions** of equal non-zero sign over mesh edges.
//! 3. **Watershed split** of each region into roughly convex pieces. The
//!    flooded field is the *distance to the region's outline* (Euclidean, in
//!    reference coordinates), the classical way to split a binary image into
//!    convex blobs (distance-map watershed as in ImageJ/Fiji "Watershed",
//!    which is what segmenting a thresholded "binary image", as the thesis
//!    describes, amounts to). `|H|` itself was not used: inside a facet `H`
//!    is close to zero and noisy, so its minima would over-segment facets
//!    and their location carries no shape information; the distance map
//!    depends on the geometry of the thresholded image only. The outline is
//!    made of the midpoints of edges to nodes outside the region and of the
//!    sheet boundary (boundary nodes have distance 0).
//! 4. Over-segmentation control: two basins are kept apart only if the
//!    lower one's peak rises more than `min_depth` (length units) above the
//!    level where they meet (the basin "dynamics", h-maxima criterion);
//!    otherwise they are merged. Every region node belongs to exactly one
//!    facet (no watershed lines), so facet areas add up to the area of the
//!    thresholded region.
//! 5. Facet area = sum of the **reference** barycentric node areas (facets
//!    are measured in material coordinates like the thesis' 2D curvature
//!    maps); relative linear size `x = √area / L`, with `L` the linear size
//!    of the sheet; facets with `x < min_relative_size` (thesis: 1/100) are
//!    dropped from [`Segmentation::kept_sizes`].
//!
//! # Characteristic facet size (§4.2, fig. 4.6a)
//!
//! "Mean path of uniform sign of mean curvature when traversed along the
//! sheet in directions parallel to its edges": [`lattice_rows`] groups the
//! nodes into rows of equal reference `y` (sorted by `x`), [`mean_run_length`]
//! measures maximal runs of equal non-zero sign. A run of `n` nodes has
//! length `n · s` with `s` the mean node spacing of its row (`a` on a
//! lattice row), so a facet crossed over a width `w` gives a run of ≈ `w`.
//! Nodes with sign 0 break runs; non-finite values at the ends of a row are
//! ignored. Runs that touch the (finite) ends of their row are truncated by
//! the sheet edge and can be excluded. [`lattice_columns`] gives the
//! perpendicular lines (nodes of equal `x`, spacing `a√3` on the lattice).

use super::mesh::{Edges, barycentric_areas, boundary_nodes_from_edges, node_neighbors, node_neighbors_from_edges};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Label of nodes that belong to no region / facet.
pub const NO_LABEL: u32 = u32::MAX;

/// Parameters of [`segment_facets`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FacetParams {
    /// Curvature threshold `t` (1/length): nodes with `|H| ≤ t` are ridge /
    /// undetermined and belong to no facet. Thesis: 0.
    pub threshold: f64,
    /// Watershed merge tolerance (length units, reference coordinates): see
    /// module docs, step 4. About two lattice constants is a good default.
    pub min_depth: f64,
    /// Linear size `L` of the sheet (length units) used in `x = √area / L`.
    pub sheet_size: f64,
    /// Smallest relative size kept in [`Segmentation::kept_sizes`]
    /// (thesis: 1/100).
    pub min_relative_size: f64,
}

impl FacetParams {
    /// Thesis defaults for a sheet of linear size `sheet_size` and lattice
    /// constant `a`: `threshold = 0`, `min_depth = 2a`,
    /// `min_relative_size = 0.01`.
    pub fn new(sheet_size: f64, a: f64) -> Self {
        FacetParams {
            threshold: 0.0,
            min_depth: 2.0 * a,
            sheet_size,
            min_relative_size: 0.01,
        }
    }
}

/// One segmented facet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Facet {
    /// Sign of the mean curvature on the facet (`+1` or `−1`).
    pub sign: i8,
    /// Reference area (length²).
    pub area: f64,
    /// Relative linear size `x = √area / L` (dimensionless).
    pub size: f64,
    /// Number of nodes.
    pub nodes: usize,
}

/// Result of [`segment_facets`].
#[derive(Clone, Debug, Default)]
pub struct Segmentation {
    /// Per-node curvature sign after thresholding (`−1`, `0`, `+1`).
    pub signs: Vec<i8>,
    /// Per-node connected-region label (before the watershed), or
    /// [`NO_LABEL`].
    pub regions: Vec<u32>,
    /// Per-node distance to the region outline (length), 0 outside regions.
    pub distance: Vec<f64>,
    /// Per-node facet label (index into `facets`), or [`NO_LABEL`].
    pub labels: Vec<u32>,
    /// All facets, including those smaller than the size cut.
    pub facets: Vec<Facet>,
    /// The cut `min_relative_size` that was used.
    pub min_relative_size: f64,
}

impl Segmentation {
    /// Relative sizes `x` of the facets with `x ≥ min_relative_size`.
    pub fn kept_sizes(&self) -> Vec<f64> {
        self.facets
            .iter()
            .filter(|f| f.size >= self.min_relative_size)
            .map(|f| f.size)
            .collect()
    }

    /// Number of facets with `x ≥ min_relative_size`.
    pub fn kept_count(&self) -> usize {
        self.kept_sizes().len()
    }
}

/// Thresholded curvature signs: `+1` if `h > t`, `−1` if `h < −t`, else 0
/// (also for non-finite values).
pub fn curvature_signs(h: &[f64], threshold: f64) -> Vec<i8> {
    h.iter()
        .map(|&v| {
            if !v.is_finite() {
                0
            } else if v > threshold {
                1
            } else if v < -threshold {
                -1
            } else {
                0
            }
        })
        .collect()
}

/// Replaces non-finite entries by the mean of their finite neighbours,
/// repeatedly (at most `max_passes` sweeps), e.g. to give the `NAN`
/// boundary nodes of a curvature field the value of the adjacent interior.
/// Entries with no finite value within `max_passes` hops stay non-finite.
pub fn fill_nan_from_neighbors(values: &[f64], triangles: &[[u32; 3]], max_passes: usize) -> Vec<f64> {
    let nb = node_neighbors(values.len(), triangles);
    let mut v = values.to_vec();
    for _ in 0..max_passes {
        let prev = v.clone();
        let mut changed = false;
        for k in 0..v.len() {
            if prev[k].is_finite() {
                continue;
            }
            let (mut s, mut c) = (0.0, 0usize);
            for &m in &nb[k] {
                if prev[m as usize].is_finite() {
                    s += prev[m as usize];
                    c += 1;
                }
            }
            if c > 0 {
                v[k] = s / c as f64;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    v
}

/// Connected regions of equal non-zero sign. Returns per-node labels
/// (`NO_LABEL` for sign 0) and the number of regions.
pub fn sign_regions(signs: &[i8], neighbors: &[Vec<u32>]) -> (Vec<u32>, usize) {
    let mut label = vec![NO_LABEL; signs.len()];
    let mut count = 0u32;
    let mut stack = Vec::new();
    for start in 0..signs.len() {
        if signs[start] == 0 || label[start] != NO_LABEL {
            continue;
        }
        label[start] = count;
        stack.push(start);
        while let Some(u) = stack.pop() {
            for &m in &neighbors[u] {
                let m = m as usize;
                if label[m] == NO_LABEL && signs[m] == signs[start] {
                    label[m] = count;
                    stack.push(m);
                }
            }
        }
        count += 1;
    }
    (label, count as usize)
}

#[derive(PartialEq)]
struct Item(f64, usize);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Item {
    // min-heap on distance
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

fn dist2d(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Distance (reference `x, y`, length units) of every region node to the
/// outline of its region: the midpoints of edges leaving the region and the
/// sheet boundary (`boundary[k]` nodes are at distance 0). Computed by
/// Dijkstra-like propagation of the nearest outline point (vector distance
/// transform; exact up to rare lattice-scale errors). Nodes outside any
/// region, or not reachable from an outline, get 0.
pub fn outline_distance(
    reference: &[[f64; 3]],
    neighbors: &[Vec<u32>],
    regions: &[u32],
    boundary: &[bool],
) -> Vec<f64> {
    let n = reference.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut src = vec![[0.0; 3]; n];
    let mut heap = BinaryHeap::new();
    for k in 0..n {
        if regions[k] == NO_LABEL {
            continue;
        }
        if boundary[k] {
            dist[k] = 0.0;
            src[k] = reference[k];
        }
        for &m in &neighbors[k] {
            let m = m as usize;
            if regions[m] != regions[k] {
                let p = reference[k];
                let q = reference[m];
                let mid = [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0, 0.0];
                let d = dist2d(p, mid);
                if d < dist[k] {
                    dist[k] = d;
                    src[k] = mid;
                }
            }
        }
        if dist[k].is_finite() {
            heap.push(Item(dist[k], k));
        }
    }
    while let Some(Item(d, u)) = heap.pop() {
        if d > dist[u] {
            continue;
        }
        for &m in &neighbors[u] {
            let m = m as usize;
            if regions[m] != regions[u] {
                continue;
            }
            let dm = dist2d(reference[m], src[u]);
            if dm < dist[m] - 1e-12 {
                dist[m] = dm;
                src[m] = src[u];
                heap.push(Item(dm, m));
            }
        }
    }
    dist.iter()
        .zip(regions)
        .map(|(&d, &r)| if r == NO_LABEL || !d.is_finite() { 0.0 } else { d })
        .collect()
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[x as usize];
        parent[x as usize] = parent[p as usize];
        x = p;
    }
    x
}

/// Watershed of `field` (flooded from its maxima downwards) inside each
/// region of `regions`, with basin merging by dynamics `< min_depth`.
/// Returns per-node basin labels `0..count` (`NO_LABEL` outside regions)
/// and `count`. Ties are broken by node index, so the result is
/// deterministic. Every region node is assigned (no watershed lines): a
/// node where separate basins meet joins the basin of its highest
/// already-flooded neighbour.
pub fn watershed(field: &[f64], neighbors: &[Vec<u32>], regions: &[u32], min_depth: f64) -> (Vec<u32>, usize) {
    let n = field.len();
    let mut order: Vec<usize> = (0..n).filter(|&k| regions[k] != NO_LABEL).collect();
    order.sort_by(|&a, &b| field[b].total_cmp(&field[a]).then(a.cmp(&b)));
    let mut basin = vec![NO_LABEL; n];
    let mut parent: Vec<u32> = Vec::new();
    let mut peak: Vec<f64> = Vec::new();
    let mut roots: Vec<u32> = Vec::new();
    for &u in &order {
        roots.clear();
        let mut best: Option<usize> = None;
        for &m in &neighbors[u] {
            let m = m as usize;
            if regions[m] != regions[u] || basin[m] == NO_LABEL {
                continue;
            }
            let r = find(&mut parent, basin[m]);
            if !roots.contains(&r) {
                roots.push(r);
            }
            if best.is_none_or(|b| field[m] > field[b]) {
                best = Some(m);
            }
        }
        match best {
            None => {
                let b = parent.len() as u32;
                parent.push(b);
                peak.push(field[u]);
                basin[u] = b;
            }
            Some(bm) => {
                if roots.len() > 1 {
                    roots.sort_by(|&a, &b| peak[b as usize].total_cmp(&peak[a as usize]).then(a.cmp(&b)));
                    let top = roots[0];
                    for &r in &roots[1..] {
                        if peak[r as usize] - field[u] < min_depth {
                            parent[r as usize] = top;
                        }
                    }
                }
                basin[u] = find(&mut parent, basin[bm]);
            }
        }
    }
    // compact labels
    let mut map = vec![NO_LABEL; parent.len()];
    let mut count = 0u32;
    let mut out = vec![NO_LABEL; n];
    for &u in &order {
        let r = find(&mut parent, basin[u]) as usize;
        if map[r] == NO_LABEL {
            map[r] = count;
            count += 1;
        }
        out[u] = map[r];
    }
    (out, count as usize)
}

/// Full facet segmentation of a node mean-curvature field `h` on the mesh
/// (`reference` positions, `triangles`); see the module docs for the steps.
pub fn segment_facets(reference: &[[f64; 3]], triangles: &[[u32; 3]], h: &[f64], params: &FacetParams) -> Segmentation {
    let n = reference.len();
    let edges = Edges::new(triangles);
    let neighbors = node_neighbors_from_edges(n, &edges);
    let boundary = boundary_nodes_from_edges(n, triangles, &edges);
    let signs = curvature_signs(h, params.threshold);
    let (regions, _) = sign_regions(&signs, &neighbors);
    let distance = outline_distance(reference, &neighbors, &regions, &boundary);
    let (labels, count) = watershed(&distance, &neighbors, &regions, params.min_depth);
    let area = barycentric_areas(reference, triangles);
    let mut facets = vec![
        Facet {
            sign: 0,
            area: 0.0,
            size: 0.0,
            nodes: 0,
        };
        count
    ];
    for k in 0..n {
        if labels[k] != NO_LABEL {
            let f = &mut facets[labels[k] as usize];
            f.sign = signs[k];
            f.area += area[k];
            f.nodes += 1;
        }
    }
    for f in &mut facets {
        f.size = f.area.sqrt() / params.sheet_size;
    }
    Segmentation {
        signs,
        regions,
        distance,
        labels,
        facets,
        min_relative_size: params.min_relative_size,
    }
}

/// Groups nodes into lines of equal reference `y` (within `tol`, length
/// units), ordered by `y`; each line is sorted by `x`. On the engine's
/// lattice these are the lattice rows (use e.g. `tol = a/10`).
pub fn lattice_rows(reference: &[[f64; 3]], tol: f64) -> Vec<Vec<usize>> {
    group_lines(reference, tol, 1, 0)
}

/// Groups nodes into lines of equal reference `x` (within `tol`), ordered by
/// `x`, each sorted by `y`: the lines perpendicular to the rows (on the
/// triangular lattice every other row contributes, spacing `a√3`).
pub fn lattice_columns(reference: &[[f64; 3]], tol: f64) -> Vec<Vec<usize>> {
    group_lines(reference, tol, 0, 1)
}

fn group_lines(reference: &[[f64; 3]], tol: f64, key: usize, along: usize) -> Vec<Vec<usize>> {
    let mut idx: Vec<usize> = (0..reference.len()).collect();
    idx.sort_by(|&a, &b| reference[a][key].total_cmp(&reference[b][key]).then(a.cmp(&b)));
    let mut lines: Vec<Vec<usize>> = Vec::new();
    let mut last = f64::NEG_INFINITY;
    for k in idx {
        let v = reference[k][key];
        if lines.is_empty() || v - last > tol {
            lines.push(Vec::new());
        }
        last = v;
        lines.last_mut().expect("non-empty").push(k);
    }
    for l in &mut lines {
        l.sort_by(|&a, &b| reference[a][along].total_cmp(&reference[b][along]));
    }
    lines
}

/// Run-length statistics of [`mean_run_length`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunLengths {
    /// Length of every counted run (length units).
    pub lengths: Vec<f64>,
    /// Arithmetic mean of `lengths` (`NAN` if there is no run).
    pub mean: f64,
}

/// Runs of uniform curvature sign along `lines` (node index sequences
/// ordered along the line, e.g. from [`lattice_rows`]); see the module docs.
/// `h` is the node mean curvature, `threshold` as in [`FacetParams`].
/// With `exclude_truncated`, runs touching the first or last finite node of
/// their line are not counted.
pub fn mean_run_length(
    reference: &[[f64; 3]],
    h: &[f64],
    threshold: f64,
    lines: &[Vec<usize>],
    exclude_truncated: bool,
) -> RunLengths {
    let signs = curvature_signs(h, threshold);
    let mut lengths = Vec::new();
    for line in lines {
        // strip non-finite ends
        let first = line.iter().position(|&k| h[k].is_finite());
        let last = line.iter().rposition(|&k| h[k].is_finite());
        let (Some(first), Some(last)) = (first, last) else {
            continue;
        };
        let seg = &line[first..=last];
        if seg.len() < 2 {
            continue;
        }
        let span = dist2d(reference[seg[0]], reference[seg[seg.len() - 1]]);
        let spacing = span / (seg.len() - 1) as f64;
        let mut i = 0;
        while i < seg.len() {
            let s = signs[seg[i]];
            let mut j = i;
            while j + 1 < seg.len() && signs[seg[j + 1]] == s {
                j += 1;
            }
            if s != 0 {
                let truncated = i == 0 || j == seg.len() - 1;
                if !(exclude_truncated && truncated) {
                    lengths.push((j - i + 1) as f64 * spacing);
                }
            }
            i = j + 1;
        }
    }
    let mean = if lengths.is_empty() {
        f64::NAN
    } else {
        lengths.iter().sum::<f64>() / lengths.len() as f64
    };
    RunLengths { lengths, mean }
}

/// Characteristic facet size (fig. 4.6a): mean run length of uniform
/// curvature sign along the lattice rows (`x` direction) and, if
/// `both_directions`, also along the columns ([`lattice_columns`], `y`
/// direction), all runs pooled. `tol` groups nodes into lines (e.g. `a/10`);
/// truncated runs at the sheet edges are excluded if `exclude_truncated`.
/// Length units; `NAN` if there is no run.
pub fn characteristic_facet_size(
    reference: &[[f64; 3]],
    h: &[f64],
    threshold: f64,
    tol: f64,
    both_directions: bool,
    exclude_truncated: bool,
) -> f64 {
    let mut lines = lattice_rows(reference, tol);
    if both_directions {
        lines.extend(lattice_columns(reference, tol));
    }
    mean_run_length(reference, h, threshold, &lines, exclude_truncated).mean
}

#[cfg(test)]
mod tests {
    use super::super::lattice::TriangularLattice;
    use super::*;
    use std::f64::consts::PI;

    fn field<F: Fn(f64, f64) -> f64>(l: &TriangularLattice, f: F) -> Vec<f64> {
        l.reference.iter().map(|p| f(p[0], p[1])).collect()
    }

    #[test]
    fn stripes_count_area_and_run_length() {
        // 6 vertical stripes of width 10 (boundaries between nodes)
        let l = TriangularLattice::new(60, 70, 1.0);
        let w = 10.0;
        let h = field(&l, |x, _| (PI * (x + 0.25) / w).sin());
        let height = (l.ny - 1) as f64 * l.row_height();
        let params = FacetParams::new(60.0, 1.0);
        let seg = segment_facets(&l.reference, &l.triangles, &h, &params);
        assert_eq!(seg.kept_count(), 6, "{:?}", seg.facets);
        // interior stripes: area w x sheet height
        let mut areas: Vec<f64> = seg.facets.iter().map(|f| f.area).collect();
        areas.sort_by(f64::total_cmp);
        let want = w * height;
        eprintln!("stripes: areas {areas:.1?} (interior want {want:.1})");
        for a in &areas[2..] {
            assert!((a / want - 1.0).abs() < 0.01, "area {a} vs {want}");
        }
        // signs alternate, all non-zero
        assert!(seg.facets.iter().all(|f| f.sign.abs() == 1));
        let rows = lattice_rows(&l.reference, 0.1);
        assert_eq!(rows.len(), l.ny);
        let runs = mean_run_length(&l.reference, &h, 0.0, &rows, true);
        assert_eq!(runs.lengths.len(), 4 * l.ny);
        assert!((runs.mean / w - 1.0).abs() < 0.01, "mean run {}", runs.mean);
        // horizontal stripes, measured along columns
        let hy = field(&l, |_, y| (PI * (y + 0.2) / 12.0).sin());
        let cols = lattice_columns(&l.reference, 0.1);
        let runs = mean_run_length(&l.reference, &hy, 0.0, &cols, true);
        assert!((runs.mean / 12.0 - 1.0).abs() < 0.08, "column run {}", runs.mean);
    }

    #[test]
    fn dumbbell_is_split_in_two() {
        let l = TriangularLattice::new(61, 53, 1.0);
        let (cx, cy, r, d) = (30.25, 22.6, 9.0, 7.0);
        let inside = |x: f64, y: f64| {
            ((x - cx - d).powi(2) + (y - cy).powi(2)).sqrt() < r || ((x - cx + d).powi(2) + (y - cy).powi(2)).sqrt() < r
        };
        let h = field(&l, |x, y| if inside(x, y) { 0.1 } else { -0.1 });
        let seg = segment_facets(&l.reference, &l.triangles, &h, &FacetParams::new(60.0, 1.0));
        // one connected positive region ...
        let pos_regions: std::collections::HashSet<u32> = (0..l.len())
            .filter(|&k| seg.signs[k] > 0)
            .map(|k| seg.regions[k])
            .collect();
        assert_eq!(pos_regions.len(), 1);
        // ... split into two facets of half the union area each
        let pos: Vec<&Facet> = seg.facets.iter().filter(|f| f.sign > 0).collect();
        assert_eq!(pos.len(), 2, "{pos:?}");
        // union of two discs at distance 2d: 2πr² − lens area
        let union = 2.0 * PI * r * r - (2.0 * r * r * (d / r).acos() - 2.0 * d * (r * r - d * d).sqrt());
        eprintln!(
            "dumbbell: areas {:.1}, {:.1} vs {:.1}",
            pos[0].area,
            pos[1].area,
            union / 2.0
        );
        for f in &pos {
            assert!(
                (f.area / (union / 2.0) - 1.0).abs() < 0.05,
                "{} vs {}",
                f.area,
                union / 2.0
            );
        }
        // without the watershed (huge min_depth) it stays one facet
        let mut p = FacetParams::new(60.0, 1.0);
        p.min_depth = 1e9;
        let seg = segment_facets(&l.reference, &l.triangles, &h, &p);
        assert_eq!(seg.facets.iter().filter(|f| f.sign > 0).count(), 1);
        assert_eq!(seg.facets.len(), 2);
    }

    #[test]
    fn checkerboard_and_size_cut() {
        // 4 x 4 checkerboard of cells sx x sy; same-colour cells touch at
        // corners, so each colour is one connected region that the
        // watershed must cut at the corners.
        let l = TriangularLattice::new(48, 56, 1.0);
        let sx = 12.0;
        let sy = 56.0 * l.row_height() / 4.0;
        let mut h = field(&l, |x, y| {
            (PI * (x + 0.25) / sx).sin() * (PI * (y + 0.25 * l.row_height()) / sy).sin()
        });
        let (_, n_regions) = sign_regions(&curvature_signs(&h, 0.0), &node_neighbors(l.len(), &l.triangles));
        assert!(n_regions < 16, "cells should touch: {n_regions} regions");
        // isolated one-node specks near cell edges (x = 0.0047 < 0.01)
        for &(i, j) in &[(2usize, 5usize), (26, 2), (40, 30), (14, 50)] {
            let k = l.index(i, j);
            h[k] = -h[k];
        }
        let params = FacetParams::new(200.0, 1.0);
        let seg = segment_facets(&l.reference, &l.triangles, &h, &params);
        assert_eq!(seg.facets.len(), 20, "{:?}", seg.facets);
        assert_eq!(seg.facets.iter().filter(|f| f.nodes == 1).count(), 4);
        // specks are dropped by the 1/100 cut, cells kept
        assert_eq!(seg.kept_count(), 16);
        let mut interior = 0;
        for (fi, f) in seg.facets.iter().enumerate() {
            if f.nodes == 1 {
                continue;
            }
            let members: Vec<usize> = (0..l.len()).filter(|&k| seg.labels[k] == fi as u32).collect();
            let cx = members.iter().map(|&k| l.reference[k][0]).sum::<f64>() / members.len() as f64;
            let cy = members.iter().map(|&k| l.reference[k][1]).sum::<f64>() / members.len() as f64;
            let rel = f.area / (sx * sy) - 1.0;
            // edge cells are cut by the sheet outline by up to ~1 spacing
            assert!(rel.abs() < 0.15, "area {} vs {}", f.area, sx * sy);
            if cx > sx && cx < 3.0 * sx && cy > sy && cy < 3.0 * sy {
                interior += 1;
                eprintln!("checkerboard interior cell area {:.2} vs {:.2}", f.area, sx * sy);
                assert!(rel.abs() < 0.03, "interior area {} vs {}", f.area, sx * sy);
            }
        }
        assert_eq!(interior, 4);
        // run lengths: cells are sx wide along rows and sy high along columns
        let hc = field(&l, |x, y| {
            (PI * (x + 0.25) / sx).sin() * (PI * (y + 0.25 * l.row_height()) / sy).sin()
        });
        let rows = characteristic_facet_size(&l.reference, &hc, 0.0, 0.1, false, true);
        let cols = mean_run_length(&l.reference, &hc, 0.0, &lattice_columns(&l.reference, 0.1), true);
        let both = characteristic_facet_size(&l.reference, &hc, 0.0, 0.1, true, true);
        eprintln!(
            "checkerboard runs: rows {rows:.3} (sx {sx}), columns {:.3} (sy {sy:.3}), pooled {both:.3}",
            cols.mean
        );
        assert!((rows / sx - 1.0).abs() < 0.01);
        assert!((cols.mean / sy - 1.0).abs() < 0.1);
        assert!(both > rows.min(cols.mean) && both < rows.max(cols.mean));
    }

    #[test]
    fn threshold_makes_ridges() {
        let l = TriangularLattice::new(41, 20, 1.0);
        // two facets separated by a band |H| < 0.05 of width ~4
        let h = field(&l, |x, _| 0.05 * (x - 20.1) / 2.0);
        let mut p = FacetParams::new(40.0, 1.0);
        p.threshold = 0.05;
        let seg = segment_facets(&l.reference, &l.triangles, &h, &p);
        assert_eq!(seg.facets.len(), 2);
        let ridge = seg.signs.iter().filter(|&&s| s == 0).count();
        assert!((3 * 20..=5 * 20).contains(&ridge), "{ridge}");
        assert!(
            seg.labels
                .iter()
                .zip(&seg.signs)
                .all(|(&lab, &s)| (lab == NO_LABEL) == (s == 0))
        );
        let runs = mean_run_length(&l.reference, &h, 0.05, &lattice_rows(&l.reference, 0.1), false);
        assert_eq!(runs.lengths.len(), 40);
    }

    #[test]
    fn nan_fill_and_distance() {
        let l = TriangularLattice::new(7, 7, 1.0);
        let mut v = vec![1.0; l.len()];
        v[0] = f64::NAN;
        v[1] = f64::NAN;
        let f = fill_nan_from_neighbors(&v, &l.triangles, 3);
        assert!(f.iter().all(|x| (x - 1.0).abs() < 1e-15));
        // distance of a single region to the sheet boundary
        let nb = node_neighbors(l.len(), &l.triangles);
        let regions = vec![0u32; l.len()];
        let b = super::super::mesh::boundary_nodes(l.len(), &l.triangles);
        let d = outline_distance(&l.reference, &nb, &regions, &b);
        let c = l.index(3, 3);
        let exact = (0..l.len())
            .filter(|&k| b[k])
            .map(|k| dist2d(l.reference[k], l.reference[c]))
            .fold(f64::INFINITY, f64::min);
        assert!((d[c] - exact).abs() < 1e-12, "{} vs {exact}", d[c]);
    }
}
