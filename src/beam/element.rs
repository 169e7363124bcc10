//! One co-rotational Timoshenko beam: deformations, energy, forces and
//! moments, damping and the elastic–perfectly plastic return mapping.
//!
//! # Deformation measures
//!
//! Each beam end carries a frame attached to its node: `F = R(q_node) A`,
//! where `A` (fixed at construction) is the beam's rest frame expressed in
//! the node's body frame; columns `f1` (along the beam), `f2` (in-plane
//! normal to the beam), `f3` (sheet normal). Only `f2` and `f3` enter
//! ([`EndAxes`]). With the chord `d = (x_j −
//! x_i)/l` the beam's deformations are
//!
//! * axial extension      `e_a  = l − L`
//! * torsion              `e_t  = ½ (f3_i·f2_j − f2_i·f3_j)`
//! * bending about y      `b_yi = d·f3_i`, `b_yj = d·f3_j`
//! * bending about z      `b_zi = d·f2_i`, `b_zj = d·f2_j`
//!
//! These are the co-rotated nodal rotations of table 2.1 measured from a
//! beam frame whose x axis is the chord (so the co-rotated transverse
//! displacements vanish and shear enters through the chord rotation), with
//! the twist split evenly between the ends. Every measure is a dot product
//! of vectors that turn together under a rigid motion, so the energy is
//! exactly invariant under rigid translations and rotations, and to first
//! order in the deformation it equals ½ uᵀKu with K the matrix of table 2.1
//! (the tests check the Hessian at rest against [`Material::table_2_1`]).
//! Rotations enter as sines (d·f3 = sin of the angle between chord and
//! beam axis), which softens bending by θ²/6 at large *deformations*
//! (1.5 % at 0.3 rad); large *rigid* rotations are exact.
//!
//! # Energy
//!
//! `W = ½ k_a ε_a² + ½ k_t ε_t² + ½ εyᵀ K_y εy + ½ εzᵀ K_z εz`, with the elastic
//! parts ε = e − p of the deformations (p: the plastic rest state) and the
//! 2×2 end-rotation blocks `K_y = Y I_y/(L(1+φ_z)) [[4+φ_z, 2−φ_z],[2−φ_z,
//! 4+φ_z]]`, K_z likewise with I_z, φ_y. Forces and moments are the exact
//! gradient of W (moments with respect to the left perturbation
//! `q ← exp(δθ/2)·q`).
//!
//! # Plasticity
//!
//! Elastic–perfectly plastic per generalized component: axial force and
//! torsion moment are clipped to ±F_s, ±M_xs; the two end moments of each
//! bending plane are projected onto the box |M_i|, |M_j| ≤ M_s in the
//! energy metric (closest-point return mapping). The rest state p moves by
//! the plastic increment Δp = K⁻¹(M_trial − M), and the dissipated plastic
//! work M·Δp ≥ 0 is booked. With forces computed from the returned
//! moments, the potential used by the integrator drops by exactly M·Δp at
//! the update, so work − Δ(elastic + kinetic) − dissipation = plastic work.

use crate::beam::math::*;
use crate::beam::section::{BeamStiffness, Material};

/// Per-beam constants: stiffness blocks, damping coefficients, yield points.
#[derive(Clone, Copy, Debug)]
pub struct BeamConsts {
    pub length: f64,
    pub ka: f64,
    pub kt: f64,
    /// K_y diagonal and off-diagonal.
    pub yd: f64,
    pub yo: f64,
    /// K_z diagonal and off-diagonal.
    pub zd: f64,
    pub zo: f64,
    /// Damping on the deformation rates: `[c_a, c_t, c_yd, c_yo, c_zd, c_zo]`
    /// (axial, torsion, and the diagonal / off-diagonal of the 2×2 blocks
    /// of the two bending planes).
    pub c: [f64; 6],
    /// Yield points [F_s, M_xs, M_ys, M_zs].
    pub yields: [f64; 4],
    /// Weights turning plastic increments into an equivalent plastic strain.
    pub strain_w: [f64; 4],
}

impl BeamConsts {
    /// Constants for a beam of reference length `l`.
    ///
    /// Damping, C ~ √(M K) (thesis §3.1): modal damping of the free beam,
    /// `C = 2ζ M_e^{1/2} (M_e^{-1/2} K M_e^{-1/2})^{1/2} M_e^{1/2}` in the
    /// deformation coordinates, with M_e⁻¹ = J M⁻¹ Jᵀ the inverse mass of the
    /// deformations (node mass m, inertia I). Every one of the six
    /// deformation modes of a single free beam then has damping ratio exactly
    /// ζ, so ζ < 1 is under-damped. The blocks decouple: axial
    /// (μ = 2/m), torsion (μ = 2/I), and per bending plane the modes
    /// b_i = ±b_j with K = a ± b, μ₊ = 1/I + 4/(m L²), μ₋ = 1/I.
    /// In a lattice a node has ~6 beams, so node-level modes are more damped
    /// than ζ (up to ≈ √6 ζ for a node's own rotation).
    pub fn new(mat: &Material, l: f64, mass: f64, inertia: f64, zeta: f64) -> Self {
        let k: BeamStiffness = mat.stiffness(l);
        let (yd, yo) = k.bend_y();
        let (zd, zo) = k.bend_z();
        let mu_p = 1.0 / inertia + 4.0 / (mass * l * l);
        let mu_m = 1.0 / inertia;
        let plane = |d: f64, o: f64| {
            let cp = 2.0 * zeta * ((d + o) / mu_p).sqrt();
            let cm = 2.0 * zeta * ((d - o) / mu_m).sqrt();
            (0.5 * (cp + cm), 0.5 * (cp - cm))
        };
        let (cyd, cyo) = plane(yd, yo);
        let (czd, czo) = plane(zd, zo);
        let c = [
            2.0 * zeta * (k.axial * 0.5 * mass).sqrt(),
            2.0 * zeta * (k.torsion * 0.5 * inertia).sqrt(),
            cyd,
            cyo,
            czd,
            czo,
        ];
        let s = &mat.section;
        BeamConsts {
            length: l,
            ka: k.axial,
            kt: k.torsion,
            yd,
            yo,
            zd,
            zo,
            c,
            yields: mat.yield_points(),
            strain_w: [
                1.0 / l,
                s.thickness / (3f64.sqrt() * l),
                s.thickness / (2.0 * l),
                s.width / (2.0 * l),
            ],
        }
    }
}

/// The current axes `[f2_i, f3_i, f2_j, f3_j]` of a beam's two end frames.
pub type EndAxes = [Vec3; 4];

/// The six deformations `[e_a, e_t, b_yi, b_yj, b_zi, b_zj]` of a beam and
/// the geometric quantities their gradients need.
#[derive(Clone, Copy, Debug)]
pub struct Deformation {
    pub e: [f64; 6],
    pub d: Vec3,
    pub inv_l: f64,
    pub f2: [Vec3; 2],
    pub f3: [Vec3; 2],
}

/// Deformations of a beam with reference length `l0` (plastic rest state not
/// subtracted).
#[inline(always)]
pub fn deformation(xi: Vec3, xj: Vec3, ax: &EndAxes, l0: f64) -> Deformation {
    let [f2i, f3i, f2j, f3j] = *ax;
    let r = sub(xj, xi);
    let l = norm(r);
    let inv_l = 1.0 / l;
    let d = scale(r, inv_l);
    let e = [
        l - l0,
        0.5 * (dot(f3i, f2j) - dot(f2i, f3j)),
        dot(d, f3i),
        dot(d, f3j),
        dot(d, f2i),
        dot(d, f2j),
    ];
    Deformation {
        e,
        d,
        inv_l,
        f2: [f2i, f2j],
        f3: [f3i, f3j],
    }
}

/// Generalized forces `[N, T, M_yi, M_yj, M_zi, M_zj]` of elastic deformations.
#[inline(always)]
pub fn generalized_forces(c: &BeamConsts, e: &[f64; 6]) -> [f64; 6] {
    [
        c.ka * e[0],
        c.kt * e[1],
        c.yd * e[2] + c.yo * e[3],
        c.yo * e[2] + c.yd * e[3],
        c.zd * e[4] + c.zo * e[5],
        c.zo * e[4] + c.zd * e[5],
    ]
}

/// Energy parts `[axial, in-plane bending (about z, with in-plane shear),
/// torsion, out-of-plane bending (about y, with transverse shear)]` of
/// elastic deformations `e` with generalized forces `g`.
#[inline(always)]
pub fn energy_parts(e: &[f64; 6], g: &[f64; 6]) -> [f64; 4] {
    [
        0.5 * g[0] * e[0],
        0.5 * (g[4] * e[4] + g[5] * e[5]),
        0.5 * g[1] * e[1],
        0.5 * (g[2] * e[2] + g[3] * e[3]),
    ]
}

/// Return mapping for one component with stiffness `k` and yield `ys`:
/// returns (returned force, plastic strain increment).
#[inline]
fn return_1d(m: f64, k: f64, ys: f64) -> (f64, f64) {
    if m.abs() <= ys || k == 0.0 {
        (m, 0.0)
    } else {
        let mr = ys.copysign(m);
        (mr, (m - mr) / k)
    }
}

/// Closest-point projection of the end moments `(m1, m2)` of a bending
/// plane with stiffness [[a, b], [b, a]] onto the box |M| ≤ s, in the metric
/// K⁻¹ (complementary energy). Returns the returned moments and the plastic
/// increments of the two end rotations.
#[inline(never)]
pub fn return_box(m1: f64, m2: f64, a: f64, b: f64, s: f64) -> ([f64; 2], [f64; 2]) {
    if (m1.abs() <= s && m2.abs() <= s) || a == 0.0 {
        return ([m1, m2], [0.0, 0.0]);
    }
    let det = a * a - b * b;
    let (c11, c12) = (a / det, -b / det);
    let obj = |p: f64, q: f64| {
        let (x, y) = (p - m1, q - m2);
        c11 * (x * x + y * y) + 2.0 * c12 * x * y
    };
    let tol = s * (1.0 + 1e-12);
    let mut best = (f64::INFINITY, 0.0, 0.0);
    let mut consider = |p: f64, q: f64| {
        if p.abs() <= tol && q.abs() <= tol {
            let o = obj(p, q);
            if o < best.0 {
                best = (o, p, q);
            }
        }
    };
    for sg in [-1.0, 1.0] {
        // Face M1 = ±s: minimise over M2, then face M2 = ±s.
        let p = sg * s;
        consider(p, m2 + (b / a) * (p - m1));
        consider(m1 + (b / a) * (p - m2), p);
        consider(p, s);
        consider(p, -s);
    }
    let (p, q) = (best.1, best.2);
    let (x, y) = (m1 - p, m2 - q);
    ([p, q], [c11 * x + c12 * y, c12 * x + c11 * y])
}

/// Return mapping of all components of a beam found beyond yield: clips
/// the generalized forces `g`, moves the rest state `p` and the elastic
/// deformations `e` by the plastic increment; returns (plastic work M·Δp,
/// equivalent plastic strain increment).
#[cold]
#[inline(never)]
fn return_map(c: &BeamConsts, g: &mut [f64; 6], e: &mut [f64; 6], p: &mut [f64; 6]) -> (f64, f64) {
    let y = &c.yields;
    let mut dp = [0.0; 6];
    (g[0], dp[0]) = return_1d(g[0], c.ka, y[0]);
    (g[1], dp[1]) = return_1d(g[1], c.kt, y[1]);
    let (my, dy) = return_box(g[2], g[3], c.yd, c.yo, y[2]);
    let (mz, dz) = return_box(g[4], g[5], c.zd, c.zo, y[3]);
    g[2..4].copy_from_slice(&my);
    g[4..6].copy_from_slice(&mz);
    dp[2..4].copy_from_slice(&dy);
    dp[4..6].copy_from_slice(&dz);
    let mut w = 0.0;
    for k in 0..6 {
        p[k] += dp[k];
        e[k] -= dp[k];
        w += g[k] * dp[k];
    }
    let sw = &c.strain_w;
    let strain = sw[0] * dp[0].abs()
        + sw[1] * dp[1].abs()
        + sw[2] * (dp[2].abs() + dp[3].abs())
        + sw[3] * (dp[4].abs() + dp[5].abs());
    (w, strain)
}

/// Result of one beam evaluation.
#[derive(Clone, Copy, Debug, Default)]
pub struct BeamEval {
    /// Force on node i (node j receives the opposite).
    pub fi: Vec3,
    pub mi: Vec3,
    pub mj: Vec3,
    /// Energy parts, see [`energy_parts`].
    pub energy: [f64; 4],
    /// Damping power Σ c ė² (W).
    pub power: f64,
    /// Plastic work of this evaluation's return mapping (J).
    pub plastic_work: f64,
    /// Equivalent plastic strain increment.
    pub plastic_strain: f64,
}

/// Node velocities of a beam's ends: `[v_i, v_j, ω_i, ω_j]`.
pub type EndVelocities = [Vec3; 4];

/// Evaluate one beam. `OFFS`: subtract the plastic rest state `p`; `RET`:
/// run the return mapping and move `p` (needs `OFFS`); `DAMP`: add the
/// damping forces of the end velocities `vel`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn eval_beam<const OFFS: bool, const RET: bool, const DAMP: bool>(
    c: &BeamConsts,
    xi: Vec3,
    xj: Vec3,
    ax: &EndAxes,
    p: &mut [f64; 6],
    vel: &EndVelocities,
) -> BeamEval {
    let def = deformation(xi, xj, ax, c.length);
    let mut e = def.e;
    if OFFS {
        for k in 0..6 {
            e[k] -= p[k];
        }
    }
    let mut g = generalized_forces(c, &e);
    let mut out = BeamEval::default();
    if RET {
        // A beam left exactly on the yield surface by the last return must
        // not re-enter the return mapping through rounding: 1e-10 slack.
        let y = &c.yields;
        let tol = 1.0 + 1e-10;
        let outside = g[0].abs() > y[0] * tol
            || g[1].abs() > y[1] * tol
            || g[2].abs().max(g[3].abs()) > y[2] * tol
            || g[4].abs().max(g[5].abs()) > y[3] * tol;
        if outside {
            (out.plastic_work, out.plastic_strain) = return_map(c, &mut g, &mut e, p);
            // Recompute from the moved rest state, so that a later frozen
            // evaluation of this state (a resumed checkpoint) gives the same bits.
            for k in 0..6 {
                e[k] = def.e[k] - p[k];
            }
            g = generalized_forces(c, &e);
        }
    }
    out.energy = energy_parts(&e, &g);
    let Deformation { d, inv_l, f2, f3, .. } = def;
    // Gradient of the twist with respect to node i's rotation (−it for j).
    let need_s = DAMP || c.kt != 0.0;
    let s = if need_s {
        scale(sub(cross(f3[0], f2[1]), cross(f2[0], f3[1])), 0.5)
    } else {
        [0.0; 3]
    };
    if DAMP {
        let [vi, vj, wi, wj] = *vel;
        let dv = sub(vj, vi);
        let ld = dot(d, dv);
        // ḃ = f·(Δv/l + d × ω_end) − b l̇/l, b the total (not elastic) measure.
        let be = &def.e;
        let lr = ld * inv_l;
        let ui = axpy(cross(d, wi), inv_l, dv);
        let uj = axpy(cross(d, wj), inv_l, dv);
        let rates = [
            ld,
            dot(s, sub(wi, wj)),
            dot(f3[0], ui) - be[2] * lr,
            dot(f3[1], uj) - be[3] * lr,
            dot(f2[0], ui) - be[4] * lr,
            dot(f2[1], uj) - be[5] * lr,
        ];
        let cc = &c.c;
        let fd = [
            cc[0] * rates[0],
            cc[1] * rates[1],
            cc[2] * rates[2] + cc[3] * rates[3],
            cc[3] * rates[2] + cc[2] * rates[3],
            cc[4] * rates[4] + cc[5] * rates[5],
            cc[5] * rates[4] + cc[4] * rates[5],
        ];
        let mut pw = 0.0;
        for k in 0..6 {
            g[k] += fd[k];
            pw += fd[k] * rates[k];
        }
        out.power = pw;
    }
    let [n, t, myi, myj, mzi, mzj] = g;
    let wi = axpy(scale(f3[0], myi), mzi, f2[0]);
    let wj = axpy(scale(f3[1], myj), mzj, f2[1]);
    let w = add(wi, wj);
    out.fi = axpy(scale(d, n), inv_l, axpy(w, -dot(d, w), d));
    if need_s {
        let ts = scale(s, t);
        out.mi = sub(cross(d, wi), ts);
        out.mj = add(cross(d, wj), ts);
    } else {
        out.mi = cross(d, wi);
        out.mj = cross(d, wj);
    }
    out
}
