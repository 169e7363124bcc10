//! Element kernels: energy, exact gradient and exact Hessian of each energy
//! term of the planar rod, in local (element) coordinates.
//!
//! Every kernel returns the energy (J), the gradient with respect to the
//! element's node positions (N) and the local Hessian (N/m) as a dense
//! row-major array. Nodes are `[x, y]` in metres. The finite-difference tests
//! in [`crate::rod::tests`] check each gradient against the energy and each
//! Hessian against the gradient.

#![allow(clippy::needless_range_loop)]

/// A point / vector in the plane (m).
pub type V2 = [f64; 2];

#[inline]
pub fn sub(a: V2, b: V2) -> V2 {
    [a[0] - b[0], a[1] - b[1]]
}
#[inline]
pub fn add(a: V2, b: V2) -> V2 {
    [a[0] + b[0], a[1] + b[1]]
}
#[inline]
pub fn scale(a: V2, s: f64) -> V2 {
    [a[0] * s, a[1] * s]
}
#[inline]
pub fn dot(a: V2, b: V2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
#[inline]
pub fn cross(a: V2, b: V2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
#[inline]
pub fn norm(a: V2) -> f64 {
    a[0].hypot(a[1])
}
/// Rotation by +90°: `perp(e) = (−e_y, e_x)`.
#[inline]
pub fn perp(a: V2) -> V2 {
    [-a[1], a[0]]
}

/// Signed turning angle from `e1` to `e2` in (−π, π] (rad).
#[inline]
pub fn turning_angle(e1: V2, e2: V2) -> f64 {
    cross(e1, e2).atan2(dot(e1, e2))
}

/// Gradient `∂φ/∂e = perp(e)/|e|²` of the polar angle `φ = atan2(e_y, e_x)`.
#[inline]
fn dphi(e: V2) -> V2 {
    let r2 = dot(e, e);
    [-e[1] / r2, e[0] / r2]
}

/// Hessian of the polar angle: `[[2xy, y²−x²], [y²−x², −2xy]]/|e|⁴`.
#[inline]
fn ddphi(e: V2) -> [[f64; 2]; 2] {
    let r4 = dot(e, e).powi(2);
    let (x, y) = (e[0], e[1]);
    [
        [2.0 * x * y / r4, (y * y - x * x) / r4],
        [(y * y - x * x) / r4, -2.0 * x * y / r4],
    ]
}

/// Stretching spring `E = (k/2)(|x_b − x_a| − l0)²` (k in N/m, l0 in m).
/// Returns `(E, [g_a, g_b], H)` with `H` 4×4 in the order `(a_x, a_y, b_x, b_y)`.
pub fn spring(xa: V2, xb: V2, l0: f64, k: f64) -> (f64, [V2; 2], [f64; 16]) {
    let e = sub(xb, xa);
    let l = norm(e);
    let s = l - l0;
    let en = 0.5 * k * s * s;
    let u = scale(e, 1.0 / l);
    let gb = scale(u, k * s);
    let ga = scale(gb, -1.0);
    // H_ee = k [u uᵀ + (s/l)(I − u uᵀ)]
    let mut he = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            let id = if i == j { 1.0 } else { 0.0 };
            he[i][j] = k * (u[i] * u[j] + s / l * (id - u[i] * u[j]));
        }
    }
    let mut h = [0.0; 16];
    for a in 0..2 {
        for b in 0..2 {
            let sgn = if a == b { 1.0 } else { -1.0 };
            for i in 0..2 {
                for j in 0..2 {
                    h[(2 * a + i) * 4 + 2 * b + j] = sgn * he[i][j];
                }
            }
        }
    }
    (en, [ga, gb], h)
}

/// Bending hinge at node `x1` between segments `x0→x1` and `x1→x2`:
/// `E = (c/2)(θ − θ0)²` with `θ` the signed turning angle (rad) and
/// `c = B W / l_dual` (J). Returns `(E, [g0, g1, g2], H)` with `H` 6×6.
pub fn hinge(x0: V2, x1: V2, x2: V2, c: f64, theta0: f64) -> (f64, [V2; 3], [f64; 36]) {
    let e1 = sub(x1, x0);
    let e2 = sub(x2, x1);
    let th = turning_angle(e1, e2) - theta0;
    let en = 0.5 * c * th * th;
    // θ = φ(e2) − φ(e1); ∂θ/∂x0 = ∇φ(e1), ∂θ/∂x1 = −∇φ(e1) − ∇φ(e2), ∂θ/∂x2 = ∇φ(e2)
    let p1 = dphi(e1);
    let p2 = dphi(e2);
    let dth = [p1, [-p1[0] - p2[0], -p1[1] - p2[1]], p2];
    let g = [scale(dth[0], c * th), scale(dth[1], c * th), scale(dth[2], c * th)];
    // ∇²θ in node coordinates: e1 = x1 − x0 ⇒ −∇²φ(e1) on (x0,x1) with
    // pattern [[1,−1],[−1,1]]; e2 = x2 − x1 ⇒ +∇²φ(e2) on (x1,x2).
    let q1 = ddphi(e1);
    let q2 = ddphi(e2);
    let mut h = [0.0; 36];
    for a in 0..3 {
        for b in 0..3 {
            for i in 0..2 {
                for j in 0..2 {
                    let mut v = c * dth[a][i] * dth[b][j];
                    // contribution of −φ(e1): nodes 0 (sign −1) and 1 (sign +1)
                    let s1 = |n: usize| match n {
                        0 => -1.0,
                        1 => 1.0,
                        _ => 0.0,
                    };
                    let s2 = |n: usize| match n {
                        1 => -1.0,
                        2 => 1.0,
                        _ => 0.0,
                    };
                    v += c * th * (-s1(a) * s1(b) * q1[i][j] + s2(a) * s2(b) * q2[i][j]);
                    h[(2 * a + i) * 6 + 2 * b + j] = v;
                }
            }
        }
    }
    (en, g, h)
}

/// Clamp hinge: segment `x0→x1` against a fixed direction of polar angle
/// `dir` (rad): `E = (c/2) θ²`, `θ = φ(x1 − x0) − dir` wrapped to (−π, π].
/// With `c = 2 B W / l0` this is the half-cell (second-order) clamped end.
pub fn clamp_hinge(x0: V2, x1: V2, dir: f64, c: f64) -> (f64, [V2; 2], [f64; 16]) {
    let e = sub(x1, x0);
    let d = [dir.cos(), dir.sin()];
    let th = turning_angle(d, e);
    let en = 0.5 * c * th * th;
    let p = dphi(e);
    let g1 = scale(p, c * th);
    let g0 = scale(p, -c * th);
    let q = ddphi(e);
    let mut h = [0.0; 16];
    for a in 0..2 {
        for b in 0..2 {
            let sa = if a == 0 { -1.0 } else { 1.0 };
            let sb = if b == 0 { -1.0 } else { 1.0 };
            for i in 0..2 {
                for j in 0..2 {
                    h[(2 * a + i) * 4 + 2 * b + j] = sa * sb * c * (p[i] * p[j] + th * q[i][j]);
                }
            }
        }
    }
    (en, [g0, g1], h)
}

/// Cubic penalty `E = (k/3) δ³` for `δ > 0`, zero otherwise. Returns
/// `(E, dE/dδ, d²E/dδ²)`. It is C² in δ, so the contact stiffness vanishes at
/// first touch (see the module docs of [`crate::rod`]).
#[inline]
pub fn penalty(delta: f64, k: f64) -> (f64, f64, f64) {
    if delta <= 0.0 {
        (0.0, 0.0, 0.0)
    } else {
        (k * delta.powi(3) / 3.0, k * delta * delta, 2.0 * k * delta)
    }
}

/// Penetration `δ` of a node into a rigid wall, with its gradient and
/// Hessian (2×2) with respect to the node position.
pub fn wall_penetration(wall: &super::model::Wall, x: V2, offset: f64) -> (f64, V2, [f64; 4]) {
    use super::model::Wall;
    match *wall {
        Wall::Line { point, normal } => {
            // allowed side: (x − p)·n ≥ offset
            let d = dot(sub(x, point), normal);
            (offset - d, scale(normal, -1.0), [0.0; 4])
        }
        Wall::CircleInside { center, radius } => {
            let r = sub(x, center);
            let rn = norm(r);
            let u = scale(r, 1.0 / rn);
            let h = [
                (1.0 - u[0] * u[0]) / rn,
                -u[0] * u[1] / rn,
                -u[0] * u[1] / rn,
                (1.0 - u[1] * u[1]) / rn,
            ];
            (rn - (radius - offset), u, h)
        }
        Wall::CircleOutside { center, radius } => {
            let r = sub(x, center);
            let rn = norm(r);
            let u = scale(r, 1.0 / rn);
            let h = [
                -(1.0 - u[0] * u[0]) / rn,
                u[0] * u[1] / rn,
                u[0] * u[1] / rn,
                -(1.0 - u[1] * u[1]) / rn,
            ];
            (radius + offset - rn, scale(u, -1.0), h)
        }
    }
}

/// Wall contact energy of one node: `(E, g, H 2×2, δ)`.
pub fn wall_contact(wall: &super::model::Wall, x: V2, offset: f64, k: f64) -> (f64, V2, [f64; 4], f64) {
    let (delta, gd, hd) = wall_penetration(wall, x, offset);
    let (e, de, dde) = penalty(delta, k);
    if e == 0.0 && de == 0.0 {
        return (0.0, [0.0; 2], [0.0; 4], delta);
    }
    let g = scale(gd, de);
    let mut h = [0.0; 4];
    for i in 0..2 {
        for j in 0..2 {
            h[2 * i + j] = dde * gd[i] * gd[j] + de * hd[2 * i + j];
        }
    }
    (e, g, h, delta)
}

/// Distance from node `p` to segment `a–b`, with its gradient with respect to
/// `(p, a, b)` and the 6×6 Hessian. `t ∈ [0,1]` is the foot parameter.
/// Returns `(d, [g_p, g_a, g_b], H, t)`.
pub fn point_segment_distance(p: V2, a: V2, b: V2) -> (f64, [V2; 3], [f64; 36], f64) {
    let v = sub(b, a);
    let w = sub(p, a);
    let l2 = dot(v, v);
    let t = dot(w, v) / l2;
    let mut h = [0.0; 36];
    if t <= 0.0 || t >= 1.0 {
        // point–point distance to the nearer end q (a if t ≤ 0, b if t ≥ 1)
        let (q, qi) = if t <= 0.0 { (a, 1usize) } else { (b, 2usize) };
        let r = sub(p, q);
        let d = norm(r);
        let n = scale(r, 1.0 / d);
        let mut g = [[0.0; 2]; 3];
        g[0] = n;
        g[qi] = scale(n, -1.0);
        let idx = [0usize, qi];
        for (ai, &na) in idx.iter().enumerate() {
            for (bi, &nb) in idx.iter().enumerate() {
                let s = if ai == bi { 1.0 } else { -1.0 };
                for i in 0..2 {
                    for j in 0..2 {
                        let id = if i == j { 1.0 } else { 0.0 };
                        h[(2 * na + i) * 6 + 2 * nb + j] = s * (id - n[i] * n[j]) / d;
                    }
                }
            }
        }
        return (d, g, h, t.clamp(0.0, 1.0));
    }
    // interior foot: d = σ A / L with A = cross(v, w), L = |v|
    let area = cross(v, w);
    let sg = if area >= 0.0 { 1.0 } else { -1.0 };
    let l = l2.sqrt();
    let u = scale(v, 1.0 / l);
    let d = sg * area / l;
    // ∂A/∂v = (w_y, −w_x) = −perp(w); ∂A/∂w = perp(v)
    let ga = [w[1], -w[0]];
    let dv = [sg * (ga[0] / l - area * u[0] / l2), sg * (ga[1] / l - area * u[1] / l2)];
    let pv = perp(v);
    let dw = [sg * pv[0] / l, sg * pv[1] / l];
    // second derivatives
    // d²d/dv² = σ[−(g ûᵀ + û gᵀ)/L² − A(I − 3ûûᵀ)/L³]
    let mut hvv = [[0.0; 2]; 2];
    let mut hwv = [[0.0; 2]; 2]; // ∂²d/∂w_i∂v_j = σ (R − R û ûᵀ)_ij / L
    let rm = [[0.0, -1.0], [1.0, 0.0]];
    let ru = [rm[0][0] * u[0] + rm[0][1] * u[1], rm[1][0] * u[0] + rm[1][1] * u[1]];
    for i in 0..2 {
        for j in 0..2 {
            let id = if i == j { 1.0 } else { 0.0 };
            hvv[i][j] = sg * (-(ga[i] * u[j] + u[i] * ga[j]) / l2 - area * (id - 3.0 * u[i] * u[j]) / (l2 * l));
            hwv[i][j] = sg * (rm[i][j] - ru[i] * u[j]) / l;
        }
    }
    // ∂²A/∂v∂w: A = v_x w_y − v_y w_x ⇒ ∂²A/∂v_i∂w_j = M_ij, M = [[0,1],[−1,0]].
    // d = σA/L ⇒ ∂²d/∂v_i∂w_j = σ M_ij/L − σ (∂A/∂w_j) û_i / L²
    //   = (hwv)_ji by symmetry; we use hwv (derived from ∂/∂v of ∂d/∂w).
    // node map: v = b − a, w = p − a. Rows: p: (v:0, w:+1); a: (v:−1, w:−1); b: (v:+1, w:0)
    let cv = [0.0, -1.0, 1.0];
    let cw = [1.0, -1.0, 0.0];
    let g = [
        [cv[0] * dv[0] + cw[0] * dw[0], cv[0] * dv[1] + cw[0] * dw[1]],
        [cv[1] * dv[0] + cw[1] * dw[0], cv[1] * dv[1] + cw[1] * dw[1]],
        [cv[2] * dv[0] + cw[2] * dw[0], cv[2] * dv[1] + cw[2] * dw[1]],
    ];
    for na in 0..3 {
        for nb in 0..3 {
            for i in 0..2 {
                for j in 0..2 {
                    // H = cv_a cv_b hvv + cw_a cv_b hwv + cv_a cw_b hwvᵀ (hww = 0)
                    h[(2 * na + i) * 6 + 2 * nb + j] =
                        cv[na] * cv[nb] * hvv[i][j] + cw[na] * cv[nb] * hwv[i][j] + cv[na] * cw[nb] * hwv[j][i];
                }
            }
        }
    }
    (d, g, h, t)
}

/// Node–segment contact `E = (k/3) δ³`, `δ = d0 − d` (d0 = contact distance,
/// i.e. the sheet thickness). Returns `(E, [g_p, g_a, g_b], H 6×6, δ)`.
pub fn node_segment_contact(p: V2, a: V2, b: V2, d0: f64, k: f64) -> (f64, [V2; 3], [f64; 36], f64) {
    // cheap rejection
    let v = sub(b, a);
    let w = sub(p, a);
    let t = (dot(w, v) / dot(v, v)).clamp(0.0, 1.0);
    let q = add(a, scale(v, t));
    let d_est = norm(sub(p, q));
    if d_est >= d0 {
        return (0.0, [[0.0; 2]; 3], [0.0; 36], d0 - d_est);
    }
    let (d, gd, hd, _) = point_segment_distance(p, a, b);
    let delta = d0 - d;
    let (e, de, dde) = penalty(delta, k);
    // dδ/dx = −dd/dx, d²δ = −d²d
    let mut g = [[0.0; 2]; 3];
    for n in 0..3 {
        g[n] = scale(gd[n], -de);
    }
    let mut h = [0.0; 36];
    for r in 0..6 {
        for c in 0..6 {
            let (gr, gc) = (gd[r / 2][r % 2], gd[c / 2][c % 2]);
            h[r * 6 + c] = dde * gr * gc - de * hd[r * 6 + c];
        }
    }
    (e, g, h, delta)
}

/// Do the closed segments `p1–p2` and `q1–q2` intersect (proper or touching)?
pub fn segments_intersect(p1: V2, p2: V2, q1: V2, q2: V2) -> bool {
    let d1 = cross(sub(p2, p1), sub(q1, p1));
    let d2 = cross(sub(p2, p1), sub(q2, p1));
    let d3 = cross(sub(q2, q1), sub(p1, q1));
    let d4 = cross(sub(q2, q1), sub(p2, q1));
    (d1 * d2 < 0.0) && (d3 * d4 < 0.0)
}
