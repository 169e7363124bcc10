//! Small std-only vector and quaternion helpers on plain arrays.
//!
//! Quaternions are `[w, x, y, z]` with `w` the scalar part; a unit
//! quaternion `q` rotates a vector `v` as `q v q*`. Node orientations map
//! the node's body frame to the world frame.

pub type Vec3 = [f64; 3];
pub type Quat = [f64; 4];

pub const QUAT_IDENTITY: Quat = [1.0, 0.0, 0.0, 0.0];

#[inline(always)]
pub fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline(always)]
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline(always)]
pub fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
/// `a + s b`.
#[inline(always)]
pub fn axpy(a: Vec3, s: f64, b: Vec3) -> Vec3 {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}
#[inline(always)]
pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline(always)]
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline(always)]
pub fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}
#[inline(always)]
pub fn normalize(a: Vec3) -> Vec3 {
    scale(a, 1.0 / norm(a))
}
#[inline(always)]
pub fn add_assign(a: &mut Vec3, b: Vec3) {
    a[0] += b[0];
    a[1] += b[1];
    a[2] += b[2];
}
#[inline(always)]
pub fn sub_assign(a: &mut Vec3, b: Vec3) {
    a[0] -= b[0];
    a[1] -= b[1];
    a[2] -= b[2];
}

/// Hamilton product `a ⊗ b` (apply `b` first, then `a`).
#[inline(always)]
pub fn qmul(a: Quat, b: Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}
#[inline(always)]
pub fn qconj(q: Quat) -> Quat {
    [q[0], -q[1], -q[2], -q[3]]
}
#[inline(always)]
pub fn qnormalize(q: Quat) -> Quat {
    let s = 1.0 / (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    [q[0] * s, q[1] * s, q[2] * s, q[3] * s]
}
/// Rotate `v` by the unit quaternion `q`.
#[inline(always)]
pub fn qrotate(q: Quat, v: Vec3) -> Vec3 {
    // v + 2 u × (u × v + w v), u the vector part.
    let u = [q[1], q[2], q[3]];
    let t = axpy(cross(u, v), q[0], v);
    axpy(v, 2.0, cross(u, t))
}
/// Second column of the rotation matrix of `q` (the image of e_y).
#[inline(always)]
pub fn qaxis_y(q: Quat) -> Vec3 {
    let [w, x, y, z] = q;
    [
        2.0 * (x * y - w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z + w * x),
    ]
}
/// Third column of the rotation matrix of `q` (the image of e_z).
#[inline(always)]
pub fn qaxis_z(q: Quat) -> Vec3 {
    let [w, x, y, z] = q;
    [
        2.0 * (x * z + w * y),
        2.0 * (y * z - w * x),
        1.0 - 2.0 * (x * x + y * y),
    ]
}
/// First column of the rotation matrix of `q` (the image of e_x).
#[inline(always)]
pub fn qaxis_x(q: Quat) -> Vec3 {
    let [w, x, y, z] = q;
    [
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y + w * z),
        2.0 * (x * z - w * y),
    ]
}
/// Rotation matrix of a unit quaternion, as its three columns.
#[inline(always)]
pub fn qmatrix(q: Quat) -> [Vec3; 3] {
    let [w, x, y, z] = q;
    let (xx, yy, zz) = (x * x, y * y, z * z);
    let (xy, xz, yz) = (x * y, x * z, y * z);
    let (wx, wy, wz) = (w * x, w * y, w * z);
    [
        [1.0 - 2.0 * (yy + zz), 2.0 * (xy + wz), 2.0 * (xz - wy)],
        [2.0 * (xy - wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz + wx)],
        [2.0 * (xz + wy), 2.0 * (yz - wx), 1.0 - 2.0 * (xx + yy)],
    ]
}
/// `R a` for a matrix given by its columns.
#[inline(always)]
pub fn mat_vec(r: &[Vec3; 3], a: Vec3) -> Vec3 {
    axpy(axpy(scale(r[0], a[0]), a[1], r[1]), a[2], r[2])
}

/// The unit quaternion of the rotation vector `theta` (angle |θ| about θ/|θ|),
/// exact for any angle. Below |θ| = 0.05 a series is used (truncation
/// error < 1e-23, i.e. exact to rounding) to avoid sin/cos.
#[inline]
pub fn qexp(theta: Vec3) -> Quat {
    let t2 = dot(theta, theta);
    let (c, s_over_t) = if t2 < 0.0025 {
        // h = t/2: cos h and sin(h)/t = ½ sin(h)/h as series in h².
        let h2 = 0.25 * t2;
        let c = 1.0 + h2 * (-0.5 + h2 * (1.0 / 24.0 + h2 * (-1.0 / 720.0 + h2 * (1.0 / 40320.0))));
        let s = 0.5 * (1.0 + h2 * (-1.0 / 6.0 + h2 * (1.0 / 120.0 + h2 * (-1.0 / 5040.0 + h2 * (1.0 / 362880.0)))));
        (c, s)
    } else {
        let t = t2.sqrt();
        let half = 0.5 * t;
        (half.cos(), half.sin() / t)
    };
    [c, theta[0] * s_over_t, theta[1] * s_over_t, theta[2] * s_over_t]
}
/// Rotation vector of a unit quaternion (inverse of [`qexp`], angle in [0, π]).
pub fn qlog(q: Quat) -> Vec3 {
    let q = if q[0] < 0.0 { [-q[0], -q[1], -q[2], -q[3]] } else { q };
    let v = [q[1], q[2], q[3]];
    let s = norm(v);
    if s < 1e-12 {
        return scale(v, 2.0);
    }
    let angle = 2.0 * s.atan2(q[0]);
    scale(v, angle / s)
}
/// Rotation matrix (columns) to unit quaternion (Shepperd's method).
pub fn quat_from_columns(c0: Vec3, c1: Vec3, c2: Vec3) -> Quat {
    let (m00, m11, m22) = (c0[0], c1[1], c2[2]);
    let (m21, m12) = (c1[2], c2[1]);
    let (m02, m20) = (c2[0], c0[2]);
    let (m10, m01) = (c0[1], c1[0]);
    let tr = m00 + m11 + m22;
    let q = if tr > 0.0 {
        let s = 2.0 * (tr + 1.0).sqrt();
        [0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s]
    } else if m00 > m11 && m00 > m22 {
        let s = 2.0 * (1.0 + m00 - m11 - m22).sqrt();
        [(m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s]
    } else if m11 > m22 {
        let s = 2.0 * (1.0 + m11 - m00 - m22).sqrt();
        [(m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s]
    } else {
        let s = 2.0 * (1.0 + m22 - m00 - m11).sqrt();
        [(m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s]
    };
    qnormalize(q)
}

/// SplitMix64, for reproducible test and benchmark inputs.
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Uniform number in [-1, 1) keyed by (seed, index): independent of the
/// order of evaluation.
pub fn keyed_uniform(seed: u64, index: u64) -> f64 {
    let h = splitmix64(splitmix64(seed) ^ index.wrapping_mul(0x9E37_79B9));
    (h >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_helpers_agree() {
        let th = [0.3, -1.1, 0.7];
        let q = qexp(th);
        let v = [0.2, 0.5, -0.9];
        // Rotation by q equals the matrix columns applied to v.
        let m = [qaxis_x(q), qaxis_y(q), qaxis_z(q)];
        let mv = add(add(scale(m[0], v[0]), scale(m[1], v[1])), scale(m[2], v[2]));
        let rv = qrotate(q, v);
        for k in 0..3 {
            assert!((mv[k] - rv[k]).abs() < 1e-15);
        }
        let back = qlog(q);
        for k in 0..3 {
            assert!((back[k] - th[k]).abs() < 1e-14);
        }
        let q2 = quat_from_columns(m[0], m[1], m[2]);
        let d = qmul(q2, qconj(q));
        assert!((d[0].abs() - 1.0).abs() < 1e-15);
        // The series branch agrees with sin/cos to rounding.
        for t in [1e-8, 1e-4, 0.01, 0.0499] {
            let a = qexp([0.0, t, 0.0]);
            assert!((a[2] - (t / 2.0).sin()).abs() < 1e-17 && (a[0] - (t / 2.0).cos()).abs() < 2e-16);
        }
    }
}
