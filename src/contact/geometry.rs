//! Closest points between the primitives of a triangulated sheet: a point
//! and a triangle, two segments. Both routines return where the closest
//! point lies as weights on the primitive's nodes (barycentric coordinates
//! of the triangle, segment parameters), which is what spreads a contact
//! force over the nodes so that forces and torques balance (thesis eq.
//! 3.10). They follow Ericson, *Real-Time Collision Detection* (2005),
//! §5.1.5 and §5.1.9, with explicit handling of the degenerate cases:
//! zero-length segments, parallel and collinear segments, and triangles of
//! (nearly) zero area.

use glam::DVec3;

/// Closest point of triangle (a, b, c) to p, with its barycentric weights
/// (w_a, w_b, w_c), each in [0, 1] and summing to 1.
pub fn point_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, [f64; 3]) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, [1.0, 0.0, 0.0]);
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, [1.0 - v, v, 0.0]);
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, [1.0 - w, 0.0, w]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, [0.0, 1.0 - w, w]);
    }
    let denom = va + vb + vc;
    let area2 = ab.cross(ac).length_squared();
    let tiny = 1e-14 * area2.sqrt() * (ab.length_squared() + ac.length_squared());
    // NaN-safe: a NaN denominator also takes the degenerate path.
    if denom.partial_cmp(&tiny) != Some(std::cmp::Ordering::Greater) || area2 == 0.0 {
        // (Nearly) degenerate triangle: the best of its three edges.
        return degenerate_triangle(p, a, b, c);
    }
    let inv = 1.0 / denom;
    let v = vb * inv;
    let w = vc * inv;
    (a + ab * v + ac * w, [1.0 - v - w, v, w])
}

fn degenerate_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, [f64; 3]) {
    let mut best = (f64::INFINITY, DVec3::ZERO, [0.0; 3]);
    for (u, v, iu, iv) in [(a, b, 0, 1), (b, c, 1, 2), (c, a, 2, 0)] {
        let (t, q) = point_segment(p, u, v);
        let d = (p - q).length_squared();
        if d < best.0 {
            let mut w = [0.0; 3];
            w[iu] = 1.0 - t;
            w[iv] = t;
            best = (d, q, w);
        }
    }
    (best.1, best.2)
}

/// Closest point of segment (a, b) to p: parameter t in [0, 1] and point.
pub fn point_segment(p: DVec3, a: DVec3, b: DVec3) -> (f64, DVec3) {
    let ab = b - a;
    let l2 = ab.length_squared();
    if l2 == 0.0 {
        return (0.0, a);
    }
    let t = ((p - a).dot(ab) / l2).clamp(0.0, 1.0);
    (t, a + ab * t)
}

/// Closest points of segments (p1, q1) and (p2, q2): parameters s, t in
/// [0, 1] and the points c1 = p1 + s (q1 − p1), c2 = p2 + t (q2 − p2).
/// Parallel and collinear segments get one of the (equally close) pairs;
/// zero-length segments are points.
pub fn segment_segment(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> (f64, f64, DVec3, DVec3) {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.length_squared();
    let e = d2.length_squared();
    let f = d2.dot(r);
    let eps = 1e-300;
    let (s, t);
    if a <= eps && e <= eps {
        return (0.0, 0.0, p1, p2);
    }
    if a <= eps {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(r);
        if e <= eps {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            // Parallel (denom ≈ 0, relative to a e): pick s = 0, then t.
            let mut s0 = if denom > 1e-12 * a * e {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    (s, t, p1 + d1 * s, p2 + d2 * t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::keyed_uniform;

    fn rv(seed: u64, i: u64) -> DVec3 {
        DVec3::new(
            keyed_uniform(seed, 3 * i, 0),
            keyed_uniform(seed, 3 * i + 1, 0),
            keyed_uniform(seed, 3 * i + 2, 0),
        )
    }

    /// Brute-force minimum distance from p to the triangle by a fine grid
    /// of barycentric coordinates.
    fn brute_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
        let n = 300;
        let mut best = f64::INFINITY;
        for i in 0..=n {
            for j in 0..=(n - i) {
                let (v, w) = (i as f64 / n as f64, j as f64 / n as f64);
                best = best.min((p - (a + (b - a) * v + (c - a) * w)).length());
            }
        }
        best
    }

    #[test]
    fn point_triangle_matches_brute_force_in_every_region() {
        for k in 0..200u64 {
            let (a, b, c) = (rv(k, 0), rv(k, 1), rv(k, 2));
            let p = rv(k, 3) * 2.0;
            let (q, w) = point_triangle(p, a, b, c);
            assert!(w.iter().all(|&x| (-1e-12..=1.0 + 1e-12).contains(&x)));
            assert!((w[0] + w[1] + w[2] - 1.0).abs() < 1e-12);
            assert!((a * w[0] + b * w[1] + c * w[2] - q).length() < 1e-12);
            let d = (p - q).length();
            let bf = brute_triangle(p, a, b, c);
            assert!(d <= bf + 1e-12 && d > bf - 1e-2, "case {k}: {d} vs brute force {bf}");
        }
    }

    #[test]
    fn degenerate_triangles_fall_back_to_their_edges() {
        let (a, b) = (DVec3::ZERO, DVec3::X);
        for c in [DVec3::new(0.5, 0.0, 0.0), DVec3::new(2.0, 1e-17, 0.0), b, a] {
            let p = DVec3::new(0.3, 0.4, 0.2);
            let (q, w) = point_triangle(p, a, b, c);
            assert!(q.is_finite() && w.iter().all(|x| x.is_finite()));
            let d = (p - q).length();
            assert!((d - (0.4f64.hypot(0.2))).abs() < 1e-9 || c.x > 1.0, "c = {c}: {d}");
        }
    }

    fn brute_segments(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> f64 {
        let n = 400;
        let mut best = f64::INFINITY;
        for i in 0..=n {
            let x = p1 + (q1 - p1) * (i as f64 / n as f64);
            let (_, y) = point_segment(x, p2, q2);
            best = best.min((x - y).length());
        }
        best
    }

    #[test]
    fn segment_segment_matches_brute_force_including_parallel_and_degenerate() {
        let mut cases = Vec::new();
        for k in 0..150u64 {
            cases.push((rv(k, 0), rv(k, 1), rv(k, 2), rv(k, 3)));
        }
        let (o, x) = (DVec3::ZERO, DVec3::X);
        let up = DVec3::new(0.0, 0.3, 0.1);
        cases.push((o, x, o + up, x + up)); // parallel
        cases.push((o, x, o + up + x * 0.5, x * 2.0 + up)); // parallel, overlapping
        cases.push((o, x, x * 2.0, x * 3.0)); // collinear, disjoint
        cases.push((o, x, x * 0.25, x * 0.75)); // collinear, overlapping
        cases.push((o, o, up, x)); // point vs segment
        cases.push((o, x, up, up)); // segment vs point
        cases.push((up, up, o, o)); // point vs point
        cases.push((o, x, up, up + x * 1e-13)); // nearly degenerate
        for (k, (p1, q1, p2, q2)) in cases.into_iter().enumerate() {
            let (s, t, c1, c2) = segment_segment(p1, q1, p2, q2);
            assert!((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t), "case {k}");
            assert!((p1 + (q1 - p1) * s - c1).length() < 1e-12 && (p2 + (q2 - p2) * t - c2).length() < 1e-12);
            let d = (c1 - c2).length();
            let bf = brute_segments(p1, q1, p2, q2);
            assert!(d <= bf + 1e-9 && d > bf - 5e-3, "case {k}: {d} vs brute force {bf}");
        }
    }
}

/// Repulsive contact of a point with a triangle: E = k (σ − r)²/2 when the
/// distance r from p to its closest point on the triangle is below σ.
/// Returns E and the forces on (p, a, b, c): F_p = k (σ − r) n̂ with n̂ from
/// the closest point to p, and −w_i F_p on the corners (eq. 3.10). These
/// are the exact gradient: the closest point minimises the distance, so its
/// own variation does not enter at first order.
pub fn point_triangle_repulsion(p: DVec3, a: DVec3, b: DVec3, c: DVec3, sigma: f64, k: f64) -> (f64, [DVec3; 4]) {
    let (q, w) = point_triangle(p, a, b, c);
    let d = p - q;
    let r = d.length();
    if r >= sigma || r == 0.0 {
        return (0.0, [DVec3::ZERO; 4]);
    }
    let depth = sigma - r;
    let fp = d * (k * depth / r);
    (0.5 * k * depth * depth, [fp, -fp * w[0], -fp * w[1], -fp * w[2]])
}

/// Repulsive contact of two edges, E = k (σ − r)²/2 for the distance r of
/// their closest points below σ; forces on (p1, q1, p2, q2) spread by the
/// segment parameters.
pub fn edge_edge_repulsion(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3, sigma: f64, k: f64) -> (f64, [DVec3; 4]) {
    let (s, t, c1, c2) = segment_segment(p1, q1, p2, q2);
    let d = c1 - c2;
    let r = d.length();
    if r >= sigma || r == 0.0 {
        return (0.0, [DVec3::ZERO; 4]);
    }
    let depth = sigma - r;
    let f = d * (k * depth / r);
    (0.5 * k * depth * depth, [f * (1.0 - s), f * s, -f * (1.0 - t), -f * t])
}

#[cfg(test)]
mod pair_tests {
    use super::*;
    use crate::lattice::keyed_uniform;

    type Pair = fn(DVec3, DVec3, DVec3, DVec3, f64, f64) -> (f64, [DVec3; 4]);

    fn fd_check(f: Pair, x: [DVec3; 4], sigma: f64) -> Option<f64> {
        let k = 3.0;
        let (e, g) = f(x[0], x[1], x[2], x[3], sigma, k);
        if e == 0.0 {
            return None;
        }
        let fsum: DVec3 = g.iter().copied().sum();
        let torque: DVec3 = x.iter().zip(&g).map(|(p, f)| p.cross(*f)).sum();
        let scale = g.iter().map(|v| v.length()).fold(0.0, f64::max);
        assert!(
            fsum.length() < 1e-12 * scale && torque.length() < 1e-10 * scale,
            "forces or torques do not balance"
        );
        let h = 1e-7;
        let mut worst: f64 = 0.0;
        for n in 0..4 {
            for c in 0..3 {
                let mut xp = x;
                xp[n][c] += h;
                let mut xm = x;
                xm[n][c] -= h;
                let ep = f(xp[0], xp[1], xp[2], xp[3], sigma, k).0;
                let em = f(xm[0], xm[1], xm[2], xm[3], sigma, k).0;
                worst = worst.max((-(ep - em) / (2.0 * h) - g[n][c]).abs() / scale);
            }
        }
        Some(worst)
    }

    fn rv(seed: u64, i: u64) -> DVec3 {
        DVec3::new(
            keyed_uniform(seed, 3 * i, 7),
            keyed_uniform(seed, 3 * i + 1, 7),
            keyed_uniform(seed, 3 * i + 2, 7),
        )
    }

    #[test]
    fn point_triangle_and_edge_edge_forces_are_exact_gradients() {
        for (name, f) in [
            ("point-triangle", point_triangle_repulsion as Pair),
            ("edge-edge", edge_edge_repulsion as Pair),
        ] {
            let mut checked = 0;
            for k in 0..400u64 {
                let x = [rv(k, 0), rv(k, 1), rv(k, 2), rv(k, 3)];
                if let Some(err) = fd_check(f, x, 0.8) {
                    assert!(err < 1e-5, "{name} case {k}: relative error {err}");
                    checked += 1;
                }
            }
            assert!(checked > 50, "{name}: only {checked} configurations in contact");
        }
        // Degenerate neighbourhoods: point near a triangle edge and vertex,
        // parallel edges.
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        for p in [
            DVec3::new(0.5, -0.1, 0.2),
            DVec3::new(-0.1, -0.1, 0.1),
            DVec3::new(0.3, 0.3, 0.05),
        ] {
            let err = fd_check(point_triangle_repulsion, [p, a, b, c], 0.5).unwrap();
            assert!(err < 1e-5, "point at {p}: {err}");
        }
        let up = DVec3::new(0.0, 0.2, 0.1);
        let err = fd_check(
            edge_edge_repulsion,
            [a, b, up + DVec3::X * 0.3, up + DVec3::X * 1.7],
            0.5,
        )
        .unwrap();
        assert!(err < 1e-4, "parallel edges: {err}");
    }
}
