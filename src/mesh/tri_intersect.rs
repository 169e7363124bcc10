//! Exact triangle–triangle intersection test, written from Guigue &
//! Devillers, "Fast and robust triangle-triangle overlap test using
//! orientation predicates", J. Graphics Tools 8(1), 2003, on top of exact
//! orientation predicates (a floating-point filter with Shewchuk's error
//! bound, and exact expansion arithmetic when the filter cannot decide).
//!
//! Triangles are closed sets: two triangles that only touch (at a point or
//! along a segment) intersect. Every decision is the sign of an orientation
//! determinant of input coordinates, computed exactly, so the answer is the
//! exact answer for the given `f64` coordinates — including coplanar and
//! touching configurations — provided the coordinates are finite, the
//! triangles are non-degenerate (non-zero area), and no intermediate
//! product under- or overflows (|coordinates| between about 1e-90 and 1e90,
//! or exactly 0).
//!
//! Coplanar pairs (all three vertices of one triangle on the other's plane,
//! decided exactly) are projected onto the coordinate plane where the
//! triangles' projection is largest (dropping a coordinate is exact) and
//! tested in 2D with exact `orient2d`: edge–edge intersection, or one
//! triangle's vertex inside the other.
//!
//! [`find_intersecting_pairs`] finds all intersecting pairs of a mesh's
//! triangles that share no node, with a uniform-grid broad phase on
//! bounding boxes.

/// 2^-53, half a unit in the last place of 1.
const EPS: f64 = f64::EPSILON * 0.5;
/// 2^27 + 1, for Dekker's split.
const SPLITTER: f64 = 134_217_729.0;

type P3 = [f64; 3];
type P2 = [f64; 2];

// ----- exact arithmetic (Dekker / Knuth / Shewchuk) --------------------------

#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let x = a + b;
    let bv = x - a;
    let av = x - bv;
    (x, (a - av) + (b - bv))
}

#[inline]
fn two_diff(a: f64, b: f64) -> (f64, f64) {
    let x = a - b;
    let bv = a - x;
    let av = x + bv;
    (x, (a - av) + (bv - b))
}

#[inline]
fn split(a: f64) -> (f64, f64) {
    let c = SPLITTER * a;
    let big = c - a;
    let hi = c - big;
    (hi, a - hi)
}

#[inline]
fn two_product(a: f64, b: f64) -> (f64, f64) {
    let x = a * b;
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    let err = x - ah * bh - al * bh - ah * bl;
    (x, al * bl - err)
}

/// A nonoverlapping floating-point expansion, components in increasing
/// magnitude, without zeros (Shewchuk's Grow-Expansion-Zeroelim).
#[derive(Default)]
struct Expansion(Vec<f64>);

impl Expansion {
    fn add(&mut self, b: f64) {
        if b == 0.0 {
            return;
        }
        let mut q = b;
        let mut out = 0;
        for i in 0..self.0.len() {
            let (s, h) = two_sum(q, self.0[i]);
            q = s;
            if h != 0.0 {
                self.0[out] = h;
                out += 1;
            }
        }
        self.0.truncate(out);
        if q != 0.0 {
            self.0.push(q);
        }
    }

    /// Add the exact product x·y·z.
    fn add_product3(&mut self, x: f64, y: f64, z: f64) {
        if x == 0.0 || y == 0.0 || z == 0.0 {
            return;
        }
        let (p1, p0) = two_product(x, y);
        let (a1, a0) = two_product(p1, z);
        let (b1, b0) = two_product(p0, z);
        self.add(b0);
        self.add(a0);
        self.add(b1);
        self.add(a1);
    }

    /// Add the exact product x·y.
    fn add_product2(&mut self, x: f64, y: f64) {
        if x == 0.0 || y == 0.0 {
            return;
        }
        let (p1, p0) = two_product(x, y);
        self.add(p0);
        self.add(p1);
    }

    /// Sign of the exact sum: that of the largest component.
    fn sign(&self) -> i8 {
        match self.0.last() {
            Some(&x) if x > 0.0 => 1,
            Some(&x) if x < 0.0 => -1,
            _ => 0,
        }
    }
}

/// Sign of ((b − a) × (c − a)) · (d − a): positive when `d` is on the side
/// the normal of the counter-clockwise triangle (a, b, c) points to, zero
/// when the four points are coplanar. Exact.
pub fn orient3d(a: P3, b: P3, c: P3, d: P3) -> i8 {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let w = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
    let (m0, n0) = (v[1] * w[2], v[2] * w[1]);
    let (m1, n1) = (v[2] * w[0], v[0] * w[2]);
    let (m2, n2) = (v[0] * w[1], v[1] * w[0]);
    let det = u[0] * (m0 - n0) + u[1] * (m1 - n1) + u[2] * (m2 - n2);
    let permanent =
        u[0].abs() * (m0.abs() + n0.abs()) + u[1].abs() * (m1.abs() + n1.abs()) + u[2].abs() * (m2.abs() + n2.abs());
    let bound = (7.0 + 56.0 * EPS) * EPS * permanent;
    if det > bound {
        1
    } else if -det > bound {
        -1
    } else {
        orient3d_exact(a, b, c, d)
    }
}

fn orient3d_exact(a: P3, b: P3, c: P3, d: P3) -> i8 {
    let u: [(f64, f64); 3] = std::array::from_fn(|i| two_diff(b[i], a[i]));
    let v: [(f64, f64); 3] = std::array::from_fn(|i| two_diff(c[i], a[i]));
    let w: [(f64, f64); 3] = std::array::from_fn(|i| two_diff(d[i], a[i]));
    // Leibniz expansion of det[u; v; w], each difference a two-term sum.
    const PERMS: [([usize; 3], f64); 6] = [
        ([0, 1, 2], 1.0),
        ([1, 2, 0], 1.0),
        ([2, 0, 1], 1.0),
        ([0, 2, 1], -1.0),
        ([1, 0, 2], -1.0),
        ([2, 1, 0], -1.0),
    ];
    let mut e = Expansion::default();
    for (p, s) in PERMS {
        let (ui, vj, wk) = (u[p[0]], v[p[1]], w[p[2]]);
        for x in [ui.0, ui.1] {
            for y in [vj.0, vj.1] {
                for z in [wk.0, wk.1] {
                    e.add_product3(s * x, y, z);
                }
            }
        }
    }
    e.sign()
}

/// Sign of (b − a) × (c − a): positive when (a, b, c) turn counter-clockwise.
/// Exact.
pub fn orient2d(a: P2, b: P2, c: P2) -> i8 {
    let (l, r) = ((b[0] - a[0]) * (c[1] - a[1]), (b[1] - a[1]) * (c[0] - a[0]));
    let det = l - r;
    let bound = (3.0 + 16.0 * EPS) * EPS * (l.abs() + r.abs());
    if det > bound {
        1
    } else if -det > bound {
        -1
    } else {
        let u: [(f64, f64); 2] = std::array::from_fn(|i| two_diff(b[i], a[i]));
        let v: [(f64, f64); 2] = std::array::from_fn(|i| two_diff(c[i], a[i]));
        let mut e = Expansion::default();
        for x in [u[0].0, u[0].1] {
            for y in [v[1].0, v[1].1] {
                e.add_product2(x, y);
            }
        }
        for x in [u[1].0, u[1].1] {
            for y in [v[0].0, v[0].1] {
                e.add_product2(-x, y);
            }
        }
        e.sign()
    }
}

// ----- triangle–triangle ------------------------------------------------------

fn boxes_overlap(a: &[P3; 3], b: &[P3; 3]) -> bool {
    (0..3).all(|d| {
        let (alo, ahi) = (a[0][d].min(a[1][d]).min(a[2][d]), a[0][d].max(a[1][d]).max(a[2][d]));
        let (blo, bhi) = (b[0][d].min(b[1][d]).min(b[2][d]), b[0][d].max(b[1][d]).max(b[2][d]));
        alo <= bhi && blo <= ahi
    })
}

/// The vertex that is alone on its side of the other triangle's plane, and
/// that side (+1 or −1): the vertex `i` and side `s` with s·d[i] ≥ 0 and
/// s·d[k] ≤ 0 for the two others. Requires that the signs are neither all
/// zero nor all equal and non-zero.
fn lone(d: [i8; 3]) -> (usize, i8) {
    let pos = d.iter().filter(|&&x| x > 0).count();
    let neg = d.iter().filter(|&&x| x < 0).count();
    if pos == 1 {
        (d.iter().position(|&x| x > 0).unwrap(), 1)
    } else if neg == 1 {
        (d.iter().position(|&x| x < 0).unwrap(), -1)
    } else if pos == 2 {
        // Two strictly positive, one on the plane: the one on the plane is
        // alone, counted on the negative side.
        (d.iter().position(|&x| x == 0).unwrap(), -1)
    } else {
        (d.iter().position(|&x| x == 0).unwrap(), 1)
    }
}

/// Whether the closed triangles `t1` and `t2` intersect (see the module
/// documentation for the exactness guarantee).
pub fn triangles_intersect(t1: [[f64; 3]; 3], t2: [[f64; 3]; 3]) -> bool {
    if !boxes_overlap(&t1, &t2) {
        return false;
    }
    // Sides of T1's vertices with respect to the plane of T2.
    let d1 = [
        orient3d(t2[0], t2[1], t2[2], t1[0]),
        orient3d(t2[0], t2[1], t2[2], t1[1]),
        orient3d(t2[0], t2[1], t2[2], t1[2]),
    ];
    if d1[0] != 0 && d1[0] == d1[1] && d1[0] == d1[2] {
        return false;
    }
    let d2 = [
        orient3d(t1[0], t1[1], t1[2], t2[0]),
        orient3d(t1[0], t1[1], t1[2], t2[1]),
        orient3d(t1[0], t1[1], t1[2], t2[2]),
    ];
    if d2[0] != 0 && d2[0] == d2[1] && d2[0] == d2[2] {
        return false;
    }
    if d1 == [0, 0, 0] || d2 == [0, 0, 0] {
        return coplanar(&t1, &t2);
    }
    // Canonical form: p1 alone on the positive side of π2 (orienting T2 so),
    // p2 alone on the positive side of π1 (orienting T1 so). Then the line
    // π1 ∩ π2 meets T1 in a segment between the edges p1q1 and p1r1 and T2
    // in one between p2q2 and p2r2, and the two segments overlap exactly
    // when p2q2 does not pass beyond p1q1 and p2r2 does not pass beyond
    // p1r1, which are the two orientation tests below.
    let (i, s1) = lone(d1);
    let (j, s2) = lone(d2);
    let (p1, mut q1, mut r1) = (t1[i], t1[(i + 1) % 3], t1[(i + 2) % 3]);
    let (p2, mut q2, mut r2) = (t2[j], t2[(j + 1) % 3], t2[(j + 2) % 3]);
    if s1 < 0 {
        std::mem::swap(&mut q2, &mut r2);
    }
    if s2 < 0 {
        std::mem::swap(&mut q1, &mut r1);
    }
    orient3d(p1, q1, p2, q2) <= 0 && orient3d(p1, r1, r2, p2) <= 0
}

fn coplanar(t1: &[P3; 3], t2: &[P3; 3]) -> bool {
    // Drop the coordinate along which the normal is largest; projected
    // coordinates are exact, and the projection keeps the configuration.
    let n = super::cross(super::sub(t1[1], t1[0]), super::sub(t1[2], t1[0]));
    let n = if n.iter().all(|&x| x == 0.0) {
        super::cross(super::sub(t2[1], t2[0]), super::sub(t2[2], t2[0]))
    } else {
        n
    };
    let drop = if n[0].abs() >= n[1].abs() && n[0].abs() >= n[2].abs() {
        0
    } else if n[1].abs() >= n[2].abs() {
        1
    } else {
        2
    };
    let (x, y) = match drop {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    };
    let a: [P2; 3] = std::array::from_fn(|k| [t1[k][x], t1[k][y]]);
    let b: [P2; 3] = std::array::from_fn(|k| [t2[k][x], t2[k][y]]);
    triangles_intersect_2d(a, b)
}

/// Whether two closed triangles in the plane intersect. Exact.
pub fn triangles_intersect_2d(a: [[f64; 2]; 3], b: [[f64; 2]; 3]) -> bool {
    for i in 0..3 {
        for j in 0..3 {
            if segments_intersect_2d(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3]) {
                return true;
            }
        }
    }
    // No boundary crossings: intersecting only if one contains the other.
    point_in_triangle_2d(a[0], &b) || point_in_triangle_2d(b[0], &a)
}

fn point_in_triangle_2d(p: P2, t: &[P2; 3]) -> bool {
    let o = [
        orient2d(t[0], t[1], p),
        orient2d(t[1], t[2], p),
        orient2d(t[2], t[0], p),
    ];
    o.iter().all(|&s| s >= 0) || o.iter().all(|&s| s <= 0)
}

/// Whether `p`, known to be on the line through `a` and `b`, lies on the
/// closed segment ab.
fn on_segment(a: P2, b: P2, p: P2) -> bool {
    (0..2).all(|d| a[d].min(b[d]) <= p[d] && p[d] <= a[d].max(b[d]))
}

fn segments_intersect_2d(p1: P2, p2: P2, q1: P2, q2: P2) -> bool {
    let d1 = orient2d(q1, q2, p1);
    let d2 = orient2d(q1, q2, p2);
    let d3 = orient2d(p1, p2, q1);
    let d4 = orient2d(p1, p2, q2);
    if d1 * d2 < 0 && d3 * d4 < 0 {
        return true;
    }
    (d1 == 0 && on_segment(q1, q2, p1))
        || (d2 == 0 && on_segment(q1, q2, p2))
        || (d3 == 0 && on_segment(p1, p2, q1))
        || (d4 == 0 && on_segment(p1, p2, q2))
}

// ----- all pairs in a mesh ----------------------------------------------------

/// All pairs `(i, j)`, `i < j`, of triangles that share no node and
/// intersect (closed triangles: touching counts), sorted. Broad phase: a
/// uniform grid with the mean bounding-box size as cell size; each pair of
/// overlapping boxes is tested once, in the cell holding the lower corner of
/// the boxes' overlap. Triangles must reference valid nodes.
pub fn find_intersecting_pairs(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<(usize, usize)> {
    let n = triangles.len();
    if n < 2 {
        return Vec::new();
    }
    let tri = |t: usize| -> [P3; 3] { triangles[t].map(|i| positions[i as usize]) };
    let boxes: Vec<(P3, P3)> = (0..n)
        .map(|t| {
            let p = tri(t);
            (
                std::array::from_fn(|d| p[0][d].min(p[1][d]).min(p[2][d])),
                std::array::from_fn(|d| p[0][d].max(p[1][d]).max(p[2][d])),
            )
        })
        .collect();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut mean_extent = 0.0;
    for (a, b) in &boxes {
        for d in 0..3 {
            lo[d] = lo[d].min(a[d]);
            hi[d] = hi[d].max(b[d]);
        }
        mean_extent += (0..3).map(|d| b[d] - a[d]).fold(0.0, f64::max) / n as f64;
    }
    let diag = super::norm(super::sub(hi, lo));
    // At most 2^20 cells along an axis, so that keys fit 21 bits each.
    let cell = mean_extent.max(diag / (1u64 << 20) as f64);
    let inv = if cell > 0.0 && cell.is_finite() {
        1.0 / cell
    } else {
        0.0
    };
    let coord = |x: f64, d: usize| -> u64 { (((x - lo[d]) * inv).floor().max(0.0) as u64).min((1 << 21) - 1) };
    let key = |c: [u64; 3]| (c[0] << 42) | (c[1] << 21) | c[2];
    let mut entries: Vec<(u64, u32)> = Vec::with_capacity(2 * n);
    for (t, (a, b)) in boxes.iter().enumerate() {
        let c0: [u64; 3] = std::array::from_fn(|d| coord(a[d], d));
        let c1: [u64; 3] = std::array::from_fn(|d| coord(b[d], d));
        for x in c0[0]..=c1[0] {
            for y in c0[1]..=c1[1] {
                for z in c0[2]..=c1[2] {
                    entries.push((key([x, y, z]), t as u32));
                }
            }
        }
    }
    entries.sort_unstable();
    let mut pairs = Vec::new();
    let mut start = 0;
    while start < entries.len() {
        let k = entries[start].0;
        let mut end = start + 1;
        while end < entries.len() && entries[end].0 == k {
            end += 1;
        }
        let group = &entries[start..end];
        for (ia, &(_, ta)) in group.iter().enumerate() {
            let (alo, ahi) = &boxes[ta as usize];
            for &(_, tb) in &group[ia + 1..] {
                let (blo, bhi) = &boxes[tb as usize];
                if !(0..3).all(|d| alo[d] <= bhi[d] && blo[d] <= ahi[d]) {
                    continue;
                }
                // Test each pair once: in the cell of the overlap's corner.
                let corner: [u64; 3] = std::array::from_fn(|d| coord(alo[d].max(blo[d]), d));
                if key(corner) != k {
                    continue;
                }
                let (ta, tb) = (ta as usize, tb as usize);
                let (na, nb) = (triangles[ta], triangles[tb]);
                if na.iter().any(|v| nb.contains(v)) {
                    continue;
                }
                if triangles_intersect(tri(ta), tri(tb)) {
                    pairs.push((ta.min(tb), ta.max(tb)));
                }
            }
        }
        start = end;
    }
    pairs.sort_unstable();
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random numbers (SplitMix64).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        fn int(&mut self, lo: i64, hi: i64) -> i64 {
            lo + (self.next() % (hi - lo + 1) as u64) as i64
        }
        fn unit(&mut self) -> f64 {
            (self.next() >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    // ----- independent reference: exact integer arithmetic, edges vs triangles

    type I3 = [i64; 3];

    fn isub(a: I3, b: I3) -> [i128; 3] {
        [(a[0] - b[0]) as i128, (a[1] - b[1]) as i128, (a[2] - b[2]) as i128]
    }
    fn icross(a: [i128; 3], b: [i128; 3]) -> [i128; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }
    fn idot(a: [i128; 3], b: [i128; 3]) -> i128 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }
    fn iorient(a: I3, b: I3, c: I3, d: I3) -> i128 {
        idot(icross(isub(b, a), isub(c, a)), isub(d, a)).signum()
    }
    fn iorient2(a: [i64; 2], b: [i64; 2], c: [i64; 2]) -> i128 {
        (((b[0] - a[0]) as i128) * ((c[1] - a[1]) as i128) - ((b[1] - a[1]) as i128) * ((c[0] - a[0]) as i128)).signum()
    }
    /// Closed segment ab meets closed segment cd (2D), by parametric
    /// intersection with rationals rather than orientation case analysis.
    fn iseg_seg(a: [i64; 2], b: [i64; 2], c: [i64; 2], d: [i64; 2]) -> bool {
        let r = [(b[0] - a[0]) as i128, (b[1] - a[1]) as i128];
        let s = [(d[0] - c[0]) as i128, (d[1] - c[1]) as i128];
        let ca = [(c[0] - a[0]) as i128, (c[1] - a[1]) as i128];
        let den = r[0] * s[1] - r[1] * s[0];
        if den != 0 {
            // a + t r = c + u s, t = (ca × s)/den, u = (ca × r)/den.
            let (mut t, mut u, mut den) = (ca[0] * s[1] - ca[1] * s[0], ca[0] * r[1] - ca[1] * r[0], den);
            if den < 0 {
                (t, u, den) = (-t, -u, -den);
            }
            return 0 <= t && t <= den && 0 <= u && u <= den;
        }
        if ca[0] * r[1] - ca[1] * r[0] != 0 {
            return false; // parallel, not collinear
        }
        // Collinear: project on r (a point if r = 0).
        let rr = r[0] * r[0] + r[1] * r[1];
        if rr == 0 {
            let ss = s[0] * s[0] + s[1] * s[1];
            let t = ca[0] * s[0] + ca[1] * s[1];
            return (-t) >= 0 && -t <= ss && (ca[0] * s[1] - ca[1] * s[0]) == 0;
        }
        let t0 = ca[0] * r[0] + ca[1] * r[1];
        let t1 = t0 + s[0] * r[0] + s[1] * r[1];
        t0.min(t1) <= rr && t0.max(t1) >= 0
    }
    fn iseg_tri(a: I3, b: I3, t: [I3; 3]) -> bool {
        let oa = iorient(t[0], t[1], t[2], a);
        let ob = iorient(t[0], t[1], t[2], b);
        if oa * ob > 0 {
            return false;
        }
        if oa == 0 && ob == 0 {
            // Coplanar: project away the largest normal component.
            let n = icross(isub(t[1], t[0]), isub(t[2], t[0]));
            let k = (0..3).max_by_key(|&k| n[k].abs()).unwrap();
            let (x, y) = ((k + 1) % 3, (k + 2) % 3);
            let p = |q: I3| [q[x], q[y]];
            let tp = t.map(p);
            let inside = |q: [i64; 2]| {
                let o = [
                    iorient2(tp[0], tp[1], q),
                    iorient2(tp[1], tp[2], q),
                    iorient2(tp[2], tp[0], q),
                ];
                o.iter().all(|&s| s >= 0) || o.iter().all(|&s| s <= 0)
            };
            return inside(p(a)) || inside(p(b)) || (0..3).any(|e| iseg_seg(p(a), p(b), tp[e], tp[(e + 1) % 3]));
        }
        // The segment crosses the plane; the crossing is in the triangle iff
        // the line ab passes on the same side of all three edges.
        let s = [
            iorient(a, b, t[0], t[1]),
            iorient(a, b, t[1], t[2]),
            iorient(a, b, t[2], t[0]),
        ];
        s.iter().all(|&x| x >= 0) || s.iter().all(|&x| x <= 0)
    }
    fn reference(t1: [I3; 3], t2: [I3; 3]) -> bool {
        (0..3).any(|e| iseg_tri(t1[e], t1[(e + 1) % 3], t2)) || (0..3).any(|e| iseg_tri(t2[e], t2[(e + 1) % 3], t1))
    }
    fn to_f(t: [I3; 3]) -> [P3; 3] {
        t.map(|p| p.map(|x| x as f64))
    }
    fn degenerate(t: [I3; 3]) -> bool {
        icross(isub(t[1], t[0]), isub(t[2], t[0])) == [0, 0, 0]
    }

    fn both_orders(a: [P3; 3], b: [P3; 3]) -> bool {
        let r = triangles_intersect(a, b);
        // Symmetric and invariant under vertex permutations and orientation.
        assert_eq!(r, triangles_intersect(b, a));
        assert_eq!(r, triangles_intersect([a[1], a[2], a[0]], [b[0], b[2], b[1]]));
        assert_eq!(r, triangles_intersect([a[0], a[2], a[1]], [b[2], b[0], b[1]]));
        r
    }

    const T0: [P3; 3] = [[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 4.0, 0.0]];

    #[test]
    fn predicates_are_exact_near_degeneracy() {
        // Points on a tilted plane through non-representable values: the
        // naive formula is wrong, the filtered one matches exact expansion.
        let a = [0.1, 0.2, 0.3];
        let b = [1.1, 0.7, 0.3 + 1e-17];
        let c = [0.4, 1.9, 0.5];
        let mut rng = Rng(5);
        for _ in 0..2000 {
            let (s, t) = (rng.unit(), rng.unit());
            let d: P3 = std::array::from_fn(|k| a[k] + s * (b[k] - a[k]) + t * (c[k] - a[k]));
            assert_eq!(orient3d(a, b, c, d), orient3d_exact(a, b, c, d));
            assert_eq!(orient3d(a, b, c, d), -orient3d(a, c, b, d));
        }
        // Exactly coplanar with huge cancellation.
        let big = 1e15;
        assert_eq!(
            orient3d(
                [big, 0.0, 0.0],
                [big + 1.0, 1.0, 0.0],
                [big, 1.0, 0.0],
                [big + 7.0, -3.0, 0.0]
            ),
            0
        );
        assert_eq!(
            orient3d(
                [big, 0.0, 0.0],
                [big + 1.0, 1.0, 0.0],
                [big, 1.0, 0.0],
                [big + 7.0, -3.0, 1e-300]
            ),
            1
        );
        assert_eq!(orient2d([0.5, 0.5], [12.0, 12.0], [24.0, 24.0 + 1e-14]), 1);
        assert_eq!(orient2d([0.1, 0.1], [0.3, 0.3], [0.7, 0.7]), 0);
    }

    #[test]
    fn crossing_triangles_intersect() {
        let t = [[1.0, 1.0, -1.0], [1.0, 1.0, 1.0], [2.0, 1.5, 1.0]];
        assert!(both_orders(T0, t));
        // Pierces with an edge through the interior.
        let t = [[1.0, 1.0, -1.0], [1.0, 1.0, 1.0], [9.0, 9.0, 0.5]];
        assert!(both_orders(T0, t));
    }

    #[test]
    fn separated_triangles_do_not_intersect() {
        let t = [[1.0, 1.0, 1e-12], [1.0, 2.0, 1.0], [2.0, 1.5, 1.0]];
        assert!(!both_orders(T0, t));
        // Crosses the plane but outside the triangle, by 2^-40.
        let e = 2f64.powi(-40);
        let t = [[2.0 + e, 2.0, -1.0], [2.0 + e, 2.0, 1.0], [5.0, 5.0, 0.0]];
        assert!(!both_orders(T0, t));
        let t = [[2.0 - e, 2.0, -1.0], [2.0 - e, 2.0, 1.0], [5.0, 5.0, 0.0]];
        assert!(both_orders(T0, t));
        // Planes cross, segments on the line do not overlap.
        let t = [[5.0, -1.0, -1.0], [5.0, -1.0, 1.0], [6.0, 3.0, 0.0]];
        assert!(!both_orders(T0, t));
    }

    #[test]
    fn touching_counts_as_intersecting() {
        // A vertex on the interior.
        let t = [[1.0, 1.0, 0.0], [1.0, 2.0, 1.0], [2.0, 1.0, 1.0]];
        assert!(both_orders(T0, t));
        // Vertex on vertex (different nodes, same point).
        let t = [[4.0, 0.0, 0.0], [5.0, 1.0, 1.0], [5.0, -1.0, 1.0]];
        assert!(both_orders(T0, t));
        // An edge crossing an edge at a single point, out of plane.
        let t = [[2.0, -1.0, -1.0], [2.0, 1.0, 1.0], [2.0, -1.0, 1.0]];
        assert!(both_orders(T0, t));
        // Same, a hair away.
        let e = 2f64.powi(-40);
        let t = [[2.0, -1.0, -1.0 + e], [2.0, 1.0, 1.0 + e], [2.0, -1.0, 1.0 + e]];
        assert!(!both_orders(T0, t));
        // An edge lying in the other's plane, crossing its boundary.
        let t = [[2.0, -1.0, 0.0], [2.0, 1.0, 0.0], [2.0, 0.0, 3.0]];
        assert!(both_orders(T0, t));
    }

    #[test]
    fn coplanar_cases() {
        let sq = |x: f64, y: f64| -> [P3; 3] { [[x, y, 0.0], [x + 1.0, y, 0.0], [x, y + 1.0, 0.0]] };
        assert!(both_orders(T0, sq(1.0, 1.0))); // inside
        assert!(both_orders(sq(-0.5, -0.5), T0)); // overlapping corner
        assert!(both_orders(T0, [[-1.0, 1.0, 0.0], [5.0, 1.0, 0.0], [-1.0, 2.0, 0.0]])); // edges cross
        assert!(!both_orders(T0, sq(3.0, 3.0))); // disjoint, boxes overlap
        assert!(!both_orders(T0, sq(10.0, 0.0)));
        assert!(both_orders(T0, [[4.0, 0.0, 0.0], [5.0, 0.0, 0.0], [5.0, 1.0, 0.0]])); // vertex touch
        assert!(both_orders(T0, [[2.0, 2.0, 0.0], [3.0, 3.0, 0.0], [2.0, 4.0, 0.0]])); // vertex on edge
        // Coplanar in a tilted plane with exactly representable coordinates.
        let tilt = |p: [f64; 2]| [p[0], p[1], 0.5 * p[0] + 0.25 * p[1] + 1.0];
        let a = [[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]].map(tilt);
        assert!(both_orders(a, [[1.0, 1.0], [2.0, 1.0], [1.0, 2.0]].map(tilt)));
        assert!(!both_orders(a, [[3.0, 3.0], [4.0, 3.0], [3.0, 4.0]].map(tilt)));
        // Parallel planes a tiny distance apart.
        let mut b = sq(1.0, 1.0);
        for p in &mut b {
            p[2] = 1e-200;
        }
        assert!(!both_orders(T0, b));
    }

    #[test]
    fn random_against_integer_reference() {
        let mut rng = Rng(1);
        let mut counts = [0usize; 2];
        for (range, trials) in [(2i64, 200_000usize), (6, 100_000), (1000, 50_000)] {
            for _ in 0..trials {
                let mut g = || -> [I3; 3] { std::array::from_fn(|_| std::array::from_fn(|_| rng.int(-range, range))) };
                let (a, b) = (g(), g());
                if degenerate(a) || degenerate(b) {
                    continue;
                }
                let want = reference(a, b);
                let got = triangles_intersect(to_f(a), to_f(b));
                assert_eq!(got, want, "{a:?} {b:?}");
                counts[want as usize] += 1;
            }
        }
        // Both outcomes well represented.
        assert!(counts[0] > 10_000 && counts[1] > 10_000, "{counts:?}");
    }

    #[test]
    fn random_coplanar_against_integer_reference() {
        // Both triangles in one random plane through integer points: build
        // them as integer combinations of two in-plane integer vectors.
        let mut rng = Rng(2);
        let mut counts = [0usize; 2];
        for _ in 0..50_000 {
            let u: I3 = std::array::from_fn(|_| rng.int(-3, 3));
            let v: I3 = std::array::from_fn(|_| rng.int(-3, 3));
            let o: I3 = std::array::from_fn(|_| rng.int(-3, 3));
            let mut g = || -> [I3; 3] {
                std::array::from_fn(|_| {
                    let (s, t) = (rng.int(-3, 3), rng.int(-3, 3));
                    std::array::from_fn(|k| o[k] + s * u[k] + t * v[k])
                })
            };
            let (a, b) = (g(), g());
            if degenerate(a) || degenerate(b) {
                continue;
            }
            let want = reference(a, b);
            assert_eq!(triangles_intersect(to_f(a), to_f(b)), want, "{a:?} {b:?}");
            counts[want as usize] += 1;
        }
        assert!(counts[0] > 2_000 && counts[1] > 2_000, "{counts:?}");
    }

    #[test]
    fn random_float_triangles_match_segment_test() {
        // Generic floating-point triangles: compare with the six
        // edge-against-triangle tests computed with the same exact
        // predicates (a different algorithm).
        fn seg_tri(a: P3, b: P3, t: [P3; 3]) -> bool {
            let (oa, ob) = (orient3d(t[0], t[1], t[2], a), orient3d(t[0], t[1], t[2], b));
            if oa * ob > 0 || (oa == 0 && ob == 0) {
                return false; // coplanar does not occur for generic data
            }
            let s = [
                orient3d(a, b, t[0], t[1]),
                orient3d(a, b, t[1], t[2]),
                orient3d(a, b, t[2], t[0]),
            ];
            s.iter().all(|&x| x >= 0) || s.iter().all(|&x| x <= 0)
        }
        let mut rng = Rng(3);
        let mut hits = 0;
        for _ in 0..200_000 {
            let mut g = || -> [P3; 3] { std::array::from_fn(|_| std::array::from_fn(|_| rng.unit())) };
            let (a, b) = (g(), g());
            let want =
                (0..3).any(|e| seg_tri(a[e], a[(e + 1) % 3], b)) || (0..3).any(|e| seg_tri(b[e], b[(e + 1) % 3], a));
            assert_eq!(triangles_intersect(a, b), want);
            hits += want as usize;
        }
        assert!(hits > 10_000 && hits < 190_000, "{hits}");
    }

    fn brute_force_pairs(pos: &[P3], tris: &[[u32; 3]]) -> Vec<(usize, usize)> {
        let mut v = Vec::new();
        for i in 0..tris.len() {
            for j in i + 1..tris.len() {
                if tris[i].iter().any(|x| tris[j].contains(x)) {
                    continue;
                }
                if triangles_intersect(tris[i].map(|k| pos[k as usize]), tris[j].map(|k| pos[k as usize])) {
                    v.push((i, j));
                }
            }
        }
        v
    }

    #[test]
    fn broad_phase_matches_brute_force() {
        let mut rng = Rng(4);
        // A soup of small triangles of varied size, sharing some nodes.
        let npts = 600;
        let pos: Vec<P3> = (0..npts).map(|_| std::array::from_fn(|_| rng.unit() * 10.0)).collect();
        let mut tris = Vec::new();
        for _ in 0..500 {
            let a = rng.int(0, npts as i64 - 1) as usize;
            // Neighbours within a radius, so triangles are small.
            let r = 0.7 + 2.0 * rng.unit();
            let near: Vec<usize> = (0..npts)
                .filter(|&k| k != a && super::super::norm(super::super::sub(pos[k], pos[a])) < r)
                .collect();
            if near.len() < 2 {
                continue;
            }
            let b = near[rng.int(0, near.len() as i64 - 1) as usize];
            let c = near[rng.int(0, near.len() as i64 - 1) as usize];
            if b != c {
                tris.push([a as u32, b as u32, c as u32]);
            }
        }
        let want = brute_force_pairs(&pos, &tris);
        let got = find_intersecting_pairs(&pos, &tris);
        assert!(want.len() > 50, "{}", want.len());
        assert_eq!(got, want);
    }

    #[test]
    fn flat_grid_sheet_has_no_intersections_and_a_pushed_node_is_found() {
        // A flat sheet (every pair coplanar, the exact path) with ~100k
        // triangles; then one node pushed through a far part of the sheet
        // by folding a strip over.
        let (nx, ny) = (224usize, 224usize);
        let mut pos = Vec::new();
        for j in 0..=ny {
            for i in 0..=nx {
                let x = i as f64 + if j % 2 == 1 { 0.5 } else { 0.0 };
                pos.push([x * 0.1, j as f64 * 0.1 * 0.866, 0.0]);
            }
        }
        let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
        let mut tris = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                if j % 2 == 0 {
                    tris.push([id(i, j), id(i + 1, j), id(i, j + 1)]);
                    tris.push([id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
                } else {
                    tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
                    tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                }
            }
        }
        assert!(tris.len() > 100_000);
        let t = std::time::Instant::now();
        let pairs = find_intersecting_pairs(&pos, &tris);
        let dt = t.elapsed().as_secs_f64();
        println!("flat sheet: {} triangles, all coplanar: {dt:.3} s", tris.len());
        assert!(pairs.is_empty(), "{:?}", &pairs[..pairs.len().min(5)]);
        assert!(dt < 5.0);
        // A triangle piercing the sheet: found against exactly the sheet
        // triangles it crosses (brute force over the whole sheet).
        let base = pos.len() as u32;
        pos.extend([[5.01, 5.02, -0.1], [6.03, 5.5, 0.1], [5.0, 6.3, 0.07]]);
        tris.push([base, base + 1, base + 2]);
        let pierce = tris.len() - 1;
        let want: Vec<(usize, usize)> = (0..pierce)
            .filter(|&t| triangles_intersect(tris[t].map(|q| pos[q as usize]), tris[pierce].map(|q| pos[q as usize])))
            .map(|t| (t, pierce))
            .collect();
        assert!(want.len() > 5, "{}", want.len());
        assert_eq!(find_intersecting_pairs(&pos, &tris), want);
    }

    #[test]
    fn timing_on_100k_triangles() {
        // A closed can (convex: no pair intersects) and a steeply pleated
        // sheet (a height field: none either, but many close, tall,
        // non-coplanar layers), each with ~100k triangles.
        let can = crate::mesh::shells::closed_can(1.0, 2.0, 0.0205).unwrap().mesh;
        let (nx, ny) = (250usize, 200usize);
        let mut pos = Vec::new();
        for j in 0..=ny {
            for i in 0..=nx {
                let x = 0.1 * (i as f64 + if j % 2 == 1 { 0.5 } else { 0.0 });
                let y = 0.1 * 0.866 * j as f64;
                pos.push([
                    x,
                    y,
                    0.5 * (x * 2.0 * std::f64::consts::PI / 0.8).sin() + 0.05 * (y * 3.0).sin(),
                ]);
            }
        }
        let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
        let mut tris = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                if j % 2 == 0 {
                    tris.extend([
                        [id(i, j), id(i + 1, j), id(i, j + 1)],
                        [id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)],
                    ]);
                } else {
                    tris.extend([
                        [id(i, j), id(i + 1, j + 1), id(i, j + 1)],
                        [id(i, j), id(i + 1, j), id(i + 1, j + 1)],
                    ]);
                }
            }
        }
        for (name, p, t) in [
            ("closed can", &can.positions, &can.triangles),
            ("pleated sheet", &pos, &tris),
        ] {
            let start = std::time::Instant::now();
            let pairs = find_intersecting_pairs(p, t);
            let dt = start.elapsed().as_secs_f64();
            println!(
                "{name}: {} triangles, {} intersecting pairs, {dt:.3} s",
                t.len(),
                pairs.len()
            );
            assert!(t.len() >= 99_000);
            assert!(pairs.is_empty());
            assert!(dt < 5.0, "{dt}");
        }
    }
}
