//! The discrete planar elastica: nodes, springs, hinges, end conditions,
//! rigid walls, self-contact and (optional) frictional anchors.
//!
//! Total energy (J), see the module docs of [`crate::rod`] for the choices:
//!
//! ```text
//! E = Σ_seg (EA/2 l0)(|e| − l0)²                      stretching
//!   + Σ_hinge (BW/2 l̄)(θ_i − θ0_i)²                    bending, l̄ = dual length
//!   + Σ_clamped ends (BW/l0) θ_end²                     clamp (half-cell hinge)
//!   + Σ_node Σ_wall (k_w/3) ⟨δ⟩³                        wall contact
//!   + Σ_node Σ_seg (k_s/3) ⟨d0 − d(node, seg)⟩³         self-contact
//!   + Σ_anchor (k_t/2)(s − s0)²                         stuck friction contacts
//! ```

#![allow(clippy::needless_range_loop)]

use super::linalg::Hessian;
use super::terms::{self, V2};

/// Boundary condition at one end of an open rod.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum End {
    /// No condition (zero force and moment).
    Free,
    /// End node fixed at a position (m), free rotation (zero moment).
    Pinned(V2),
    /// End node fixed at `pos` (m) and end tangent fixed at polar angle
    /// `angle` (rad), measured for the rod direction of increasing arc length.
    Clamped { pos: V2, angle: f64 },
}

impl End {
    pub fn position(&self) -> Option<V2> {
        match *self {
            End::Free => None,
            End::Pinned(p) => Some(p),
            End::Clamped { pos, .. } => Some(pos),
        }
    }
}

/// A rigid wall (frictionless unless anchors are attached).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Wall {
    /// Straight line through `point` with unit `normal` pointing into the
    /// allowed half-plane.
    Line { point: V2, normal: V2 },
    /// Rigid circle; the rod must stay inside (`|x − c| ≤ R`).
    CircleInside { center: V2, radius: f64 },
    /// Rigid disc; the rod must stay outside (`|x − c| ≥ R`).
    CircleOutside { center: V2, radius: f64 },
}

/// Self-contact between non-adjacent parts of the rod.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelfContact {
    /// Contact distance between centre lines (m), normally the thickness.
    pub distance: f64,
    /// Penalty stiffness `k` in `E = (k/3) δ³` (N/m²).
    pub k: f64,
    /// Node–segment pairs closer than this many segments along the rod are
    /// excluded (≥ 2).
    pub exclude: usize,
}

/// A stuck frictional contact: node `node` tied tangentially to `s0` on
/// wall `wall` by a spring `k_t` (`s` = distance along a line wall, or arc
/// length `R φ` on a circular wall).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anchor {
    pub node: usize,
    pub wall: usize,
    /// Anchor position along the wall tangent (m).
    pub s0: f64,
}

/// Energy breakdown (J).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    pub stretch: f64,
    pub bend: f64,
    pub wall: f64,
    pub self_contact: f64,
    pub friction: f64,
}

impl Energy {
    /// Total energy including the friction springs (J).
    pub fn total(&self) -> f64 {
        self.stretch + self.bend + self.wall + self.self_contact + self.friction
    }
    /// Elastic energy of the rod (stretch + bend) (J).
    pub fn elastic(&self) -> f64 {
        self.stretch + self.bend
    }
}

/// The discrete rod and its environment.
#[derive(Clone, Debug)]
pub struct Rod {
    /// Closed ring (segment `n−1` joins node `n−1` to node 0).
    pub closed: bool,
    /// Rest length of each segment (m).
    pub rest: Vec<f64>,
    /// Bending stiffness `B·W` (N·m²).
    pub bw: f64,
    /// Axial stiffness `E A` (N); spring constant `EA/l0`.
    pub ea: f64,
    /// Natural turning angle at each node (rad); empty means 0.
    pub theta0: Vec<f64>,
    pub start: End,
    pub end: End,
    pub walls: Vec<Wall>,
    /// Wall penalty stiffness `k_w` in `E = (k_w/3) δ³` (N/m²).
    pub k_wall: f64,
    /// Distance the centre line keeps from the walls (m), e.g. half thickness.
    pub wall_offset: f64,
    pub self_contact: Option<SelfContact>,
    pub anchors: Vec<Anchor>,
    /// Tangential stiffness of friction anchors (N/m).
    pub k_fric: f64,
    order: Vec<usize>,
    half_band: usize,
}

impl Rod {
    /// Open rod of `n_seg` equal segments of total rest length `length`.
    pub fn open(length: f64, n_seg: usize, bw: f64, ea: f64, start: End, end: End) -> Self {
        assert!(n_seg >= 2);
        let mut r = Self {
            closed: false,
            rest: vec![length / n_seg as f64; n_seg],
            bw,
            ea,
            theta0: Vec::new(),
            start,
            end,
            walls: Vec::new(),
            k_wall: 0.0,
            wall_offset: 0.0,
            self_contact: None,
            anchors: Vec::new(),
            k_fric: 0.0,
            order: Vec::new(),
            half_band: 0,
        };
        r.build_order();
        r
    }

    /// Closed ring of `n_seg` equal segments of total rest length `length`.
    pub fn ring(length: f64, n_seg: usize, bw: f64, ea: f64) -> Self {
        assert!(n_seg >= 4);
        let mut r = Self::open(length, n_seg, bw, ea, End::Free, End::Free);
        r.closed = true;
        r.build_order();
        r
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        if self.closed {
            self.rest.len()
        } else {
            self.rest.len() + 1
        }
    }

    /// Total rest length (m).
    pub fn length(&self) -> f64 {
        self.rest.iter().sum()
    }

    /// Node ordering used by the band solver (zig-zag for rings so that the
    /// cyclic coupling stays inside a band) and the resulting half-bandwidth.
    fn build_order(&mut self) {
        let n = self.n_nodes();
        self.order = vec![0; n];
        if self.closed {
            // band positions: 0, n−1, 1, n−2, 2, ... (node k/2 or n−1−k/2)
            for k in 0..n {
                let node = if k % 2 == 0 { k / 2 } else { n - 1 - k / 2 };
                self.order[node] = k;
            }
        } else {
            for i in 0..n {
                self.order[i] = i;
            }
        }
        let mut maxd = 0;
        for i in 0..n {
            for k in self.hinge_nodes(i).into_iter().flatten() {
                maxd = maxd.max(self.order[i].abs_diff(self.order[k]));
            }
        }
        for s in 0..self.rest.len() {
            let (a, b) = self.seg_nodes(s);
            maxd = maxd.max(self.order[a].abs_diff(self.order[b]));
        }
        // a hinge spans its two outer nodes too
        let mut span = 0;
        for i in 0..n {
            if let Some([a, _, c]) = self.hinge_nodes(i) {
                let ps = [self.order[a], self.order[i], self.order[c]];
                span = span.max(ps.iter().max().unwrap() - ps.iter().min().unwrap());
            }
        }
        self.half_band = 2 * maxd.max(span) + 1;
    }

    /// Band position of a node.
    #[inline]
    pub fn pos(&self, node: usize) -> usize {
        self.order[node]
    }

    /// Half bandwidth (in dofs) of the banded Hessian.
    pub fn half_band(&self) -> usize {
        self.half_band
    }

    /// Nodes of segment `s`.
    #[inline]
    pub fn seg_nodes(&self, s: usize) -> (usize, usize) {
        (s, (s + 1) % self.n_nodes())
    }

    /// `[prev, node, next]` of the hinge at `node`, if it has one.
    pub fn hinge_nodes(&self, i: usize) -> Option<[usize; 3]> {
        let n = self.n_nodes();
        if self.closed {
            Some([(i + n - 1) % n, i, (i + 1) % n])
        } else if i == 0 || i + 1 >= n {
            None
        } else {
            Some([i - 1, i, i + 1])
        }
    }

    /// Dual (Voronoi) length of the hinge at `node` (m).
    pub fn dual_length(&self, i: usize) -> f64 {
        let ns = self.rest.len();
        if self.closed {
            0.5 * (self.rest[(i + ns - 1) % ns] + self.rest[i])
        } else {
            0.5 * (self.rest[i - 1] + self.rest[i])
        }
    }

    /// Is the dof `(node, component)` fixed by an end condition?
    pub fn is_fixed(&self, node: usize) -> bool {
        if self.closed {
            return false;
        }
        (node == 0 && self.start.position().is_some()) || (node + 1 == self.n_nodes() && self.end.position().is_some())
    }

    /// Put the end nodes at their prescribed positions.
    pub fn apply_ends(&self, x: &mut [V2]) {
        if self.closed {
            return;
        }
        if let Some(p) = self.start.position() {
            x[0] = p;
        }
        if let Some(p) = self.end.position() {
            let n = x.len();
            x[n - 1] = p;
        }
    }

    /// Tangential coordinate along a line wall (m): `s = (x − p)·t`, `t = −perp(n)`.
    pub fn wall_tangent(&self, wall: usize) -> Option<(V2, V2)> {
        match self.walls[wall] {
            Wall::Line { point, normal } => Some((point, [normal[1], -normal[0]])),
            _ => None,
        }
    }

    /// Candidate self-contact pairs `(node, segment)` with centre-line
    /// distance possibly below the contact distance (uniform-grid broad phase).
    pub fn self_contact_pairs(&self, x: &[V2]) -> Vec<(usize, usize)> {
        let Some(sc) = self.self_contact else {
            return Vec::new();
        };
        let n = self.n_nodes();
        let ns = self.rest.len();
        let lmax = (0..ns)
            .map(|s| {
                let (a, b) = self.seg_nodes(s);
                terms::norm(terms::sub(x[b], x[a]))
            })
            .fold(0.0, f64::max);
        let cell = lmax + sc.distance;
        let key = |p: V2| ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64);
        let mut segs: Vec<((i64, i64), usize)> = (0..ns)
            .map(|s| {
                let (a, b) = self.seg_nodes(s);
                (key(terms::scale(terms::add(x[a], x[b]), 0.5)), s)
            })
            .collect();
        segs.sort_unstable();
        let mut out = Vec::new();
        for i in 0..n {
            let (kx, ky) = key(x[i]);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    let k = (kx + dx, ky + dy);
                    let start = segs.partition_point(|e| e.0 < k);
                    for e in &segs[start..] {
                        if e.0 != k {
                            break;
                        }
                        let s = e.1;
                        if self.excluded(i, s, sc.exclude) {
                            continue;
                        }
                        out.push((i, s));
                    }
                }
            }
        }
        out
    }

    /// Is the pair (node `i`, segment `s`) too close along the rod?
    fn excluded(&self, i: usize, s: usize, k: usize) -> bool {
        let n = self.n_nodes();
        let (a, b) = self.seg_nodes(s);
        let dist = |p: usize, q: usize| {
            let d = p.abs_diff(q);
            if self.closed { d.min(n - d) } else { d }
        };
        dist(i, a).min(dist(i, b)) < k
    }

    /// Does any pair of non-adjacent segments cross? (used to reject steps
    /// that would tunnel through the rod; only when self-contact is on).
    pub fn self_intersects(&self, x: &[V2]) -> bool {
        if self.self_contact.is_none() {
            return false;
        }
        let ns = self.rest.len();
        let lmax = (0..ns)
            .map(|s| {
                let (a, b) = self.seg_nodes(s);
                terms::norm(terms::sub(x[b], x[a]))
            })
            .fold(0.0, f64::max);
        let cell = 2.0 * lmax;
        let key = |p: V2| ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64);
        let mut segs: Vec<((i64, i64), usize)> = (0..ns)
            .map(|s| {
                let (a, b) = self.seg_nodes(s);
                (key(terms::scale(terms::add(x[a], x[b]), 0.5)), s)
            })
            .collect();
        segs.sort_unstable();
        for &(k0, s) in &segs {
            let (a, b) = self.seg_nodes(s);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    let k = (k0.0 + dx, k0.1 + dy);
                    let start = segs.partition_point(|e| e.0 < k);
                    for e in &segs[start..] {
                        if e.0 != k {
                            break;
                        }
                        let t = e.1;
                        if t <= s {
                            continue;
                        }
                        let (c, d) = self.seg_nodes(t);
                        if c == a || c == b || d == a || d == b {
                            continue;
                        }
                        if terms::segments_intersect(x[a], x[b], x[c], x[d]) {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }

    /// Energy, and optionally its gradient (natural dof order `2·node + c`,
    /// fixed dofs included: there it is minus the reaction force) and Hessian
    /// (band order, fixed dofs eliminated with a unit diagonal).
    pub fn eval(&self, x: &[V2], mut grad: Option<&mut [f64]>, mut hess: Option<&mut Hessian>) -> Energy {
        let n = self.n_nodes();
        debug_assert_eq!(x.len(), n);
        let mut en = Energy::default();
        if let Some(g) = grad.as_deref_mut() {
            g.iter_mut().for_each(|v| *v = 0.0);
        }
        if let Some(h) = hess.as_deref_mut() {
            *h = Hessian::new(2 * n, self.half_band);
        }
        let add_g = |g: &mut Option<&mut [f64]>, node: usize, v: V2| {
            if let Some(g) = g.as_deref_mut() {
                g[2 * node] += v[0];
                g[2 * node + 1] += v[1];
            }
        };
        let add_h = |h: &mut Option<&mut Hessian>, nodes: &[usize], loc: &[f64]| {
            if let Some(h) = h.as_deref_mut() {
                let m = 2 * nodes.len();
                let mut dofs = Vec::with_capacity(m);
                let mut blk = loc.to_vec();
                for (k, &nd) in nodes.iter().enumerate() {
                    for c in 0..2 {
                        dofs.push(2 * self.order[nd] + c);
                        if self.is_fixed(nd) {
                            let r = 2 * k + c;
                            for q in 0..m {
                                blk[r * m + q] = 0.0;
                                blk[q * m + r] = 0.0;
                            }
                        }
                    }
                }
                h.add_block(&dofs, &blk);
            }
        };
        // stretching
        for s in 0..self.rest.len() {
            let (a, b) = self.seg_nodes(s);
            let k = self.ea / self.rest[s];
            let (e, g, h) = terms::spring(x[a], x[b], self.rest[s], k);
            en.stretch += e;
            add_g(&mut grad, a, g[0]);
            add_g(&mut grad, b, g[1]);
            add_h(&mut hess, &[a, b], &h);
        }
        // bending
        for i in 0..n {
            if let Some([p, c, q]) = self.hinge_nodes(i) {
                let th0 = self.theta0.get(i).copied().unwrap_or(0.0);
                let cst = self.bw / self.dual_length(i);
                let (e, g, h) = terms::hinge(x[p], x[c], x[q], cst, th0);
                en.bend += e;
                add_g(&mut grad, p, g[0]);
                add_g(&mut grad, c, g[1]);
                add_g(&mut grad, q, g[2]);
                add_h(&mut hess, &[p, c, q], &h);
            }
        }
        // clamped ends: half-cell hinge against the fixed direction
        if !self.closed {
            if let End::Clamped { angle, .. } = self.start {
                let cst = 2.0 * self.bw / self.rest[0];
                let (e, g, h) = terms::clamp_hinge(x[0], x[1], angle, cst);
                en.bend += e;
                add_g(&mut grad, 0, g[0]);
                add_g(&mut grad, 1, g[1]);
                add_h(&mut hess, &[0, 1], &h);
            }
            if let End::Clamped { angle, .. } = self.end {
                let ns = self.rest.len();
                let cst = 2.0 * self.bw / self.rest[ns - 1];
                let (e, g, h) = terms::clamp_hinge(x[n - 2], x[n - 1], angle, cst);
                en.bend += e;
                add_g(&mut grad, n - 2, g[0]);
                add_g(&mut grad, n - 1, g[1]);
                add_h(&mut hess, &[n - 2, n - 1], &h);
            }
        }
        // walls
        if self.k_wall > 0.0 {
            for (i, xi) in x.iter().enumerate() {
                for w in &self.walls {
                    let (e, g, h, _) = terms::wall_contact(w, *xi, self.wall_offset, self.k_wall);
                    if e > 0.0 {
                        en.wall += e;
                        add_g(&mut grad, i, g);
                        add_h(&mut hess, &[i], &h);
                    }
                }
            }
        }
        // self-contact
        if let Some(sc) = self.self_contact {
            for (i, s) in self.self_contact_pairs(x) {
                let (a, b) = self.seg_nodes(s);
                let (e, g, h, _) = terms::node_segment_contact(x[i], x[a], x[b], sc.distance, sc.k);
                if e > 0.0 {
                    en.self_contact += e;
                    add_g(&mut grad, i, g[0]);
                    add_g(&mut grad, a, g[1]);
                    add_g(&mut grad, b, g[2]);
                    add_h(&mut hess, &[i, a, b], &h);
                }
            }
        }
        // friction anchors (tangential springs along a wall)
        for an in &self.anchors {
            match self.walls[an.wall] {
                Wall::Line { point, normal } => {
                    let t = [normal[1], -normal[0]];
                    let s = terms::dot(terms::sub(x[an.node], point), t);
                    let ds = s - an.s0;
                    en.friction += 0.5 * self.k_fric * ds * ds;
                    add_g(&mut grad, an.node, terms::scale(t, self.k_fric * ds));
                    let h = [
                        self.k_fric * t[0] * t[0],
                        self.k_fric * t[0] * t[1],
                        self.k_fric * t[1] * t[0],
                        self.k_fric * t[1] * t[1],
                    ];
                    add_h(&mut hess, &[an.node], &h);
                }
                Wall::CircleInside { center, radius } | Wall::CircleOutside { center, radius } => {
                    // arc coordinate s = R φ, φ the polar angle about the centre
                    let e = terms::sub(x[an.node], center);
                    let phi0 = an.s0 / radius;
                    let (c0, s0) = (phi0.cos(), phi0.sin());
                    let dphi = (c0 * e[1] - s0 * e[0]).atan2(c0 * e[0] + s0 * e[1]);
                    let ds = radius * dphi;
                    let k = self.k_fric;
                    en.friction += 0.5 * k * ds * ds;
                    let r2 = terms::dot(e, e);
                    let gphi = [-e[1] / r2, e[0] / r2];
                    add_g(&mut grad, an.node, terms::scale(gphi, k * radius * ds));
                    let r4 = r2 * r2;
                    let hphi = [2.0 * e[0] * e[1] / r4, (e[1] * e[1] - e[0] * e[0]) / r4];
                    let hp = [[hphi[0], hphi[1]], [hphi[1], -hphi[0]]];
                    let mut h = [0.0; 4];
                    for i in 0..2 {
                        for j in 0..2 {
                            h[2 * i + j] = k * radius * radius * gphi[i] * gphi[j] + k * radius * ds * hp[i][j];
                        }
                    }
                    add_h(&mut hess, &[an.node], &h);
                }
            }
        }
        // fixed dofs: unit diagonal
        if let Some(h) = hess {
            for i in 0..n {
                if self.is_fixed(i) {
                    for c in 0..2 {
                        let d = 2 * self.order[i] + c;
                        h.band.add_lower(d, d, 1.0);
                    }
                }
            }
        }
        en
    }

    /// Contact force on each node from each wall (N), as `(node, wall, |f|, δ)`
    /// for nodes with positive penetration.
    pub fn wall_forces(&self, x: &[V2]) -> Vec<(usize, usize, f64, f64)> {
        let mut out = Vec::new();
        for (i, xi) in x.iter().enumerate() {
            for (wi, w) in self.walls.iter().enumerate() {
                let (delta, _, _) = terms::wall_penetration(w, *xi, self.wall_offset);
                if delta > 0.0 {
                    out.push((i, wi, self.k_wall * delta * delta, delta));
                }
            }
        }
        out
    }

    /// Signed gap of each node to a wall (m): distance minus the offset
    /// (negative means penetration).
    pub fn wall_gap(&self, wall: usize, x: V2) -> f64 {
        let (delta, _, _) = terms::wall_penetration(&self.walls[wall], x, self.wall_offset);
        -delta
    }
}
