//! The beam-element sheet (`model.kind = "beam"`, thesis §3.1) as a term of
//! the engine: the kernel [`crate::beam::BeamSheet`] plus the rotational
//! state the integrator in [`crate::sim`] advances (orientations q, angular
//! velocities ω, moments M, one scalar inertia I).
//!
//! The kernel's own modal damping is off (ζ = 0): the engine's node damping
//! (and bath) acts on v and ω with exact exponential O steps, so the energy
//! books stay exact; with `model.damping_ratio` those O steps also carry
//! the thesis's per-DOF damping C = 2ζ√(M K_diag) along each node's body
//! axes ([`BeamTerm::set_damping_ratio`]). Plastic work is booked as
//! dissipation and separately.
//!
//! The rest state is the shape x0 given to [`BeamTerm::new`], flat or
//! curved: node frames have body z along the surface normal.

use crate::beam::math::{Quat, Vec3};
use crate::beam::{BeamParams, BeamSheet, Plasticity, Section};
use glam::DVec3;

const _: () = assert!(std::mem::size_of::<DVec3>() == std::mem::size_of::<Vec3>());
const _: () = assert!(std::mem::align_of::<DVec3>() == std::mem::align_of::<Vec3>());

/// View a `DVec3` slice as `[f64; 3]` (same size, alignment and field order).
pub fn as_arrays(v: &[DVec3]) -> &[Vec3] {
    // SAFETY: DVec3 is #[repr(C)] { x, y, z: f64 } (asserted above).
    unsafe { std::slice::from_raw_parts(v.as_ptr() as *const Vec3, v.len()) }
}

/// Mutable view of a `DVec3` slice as `[f64; 3]`.
pub fn as_arrays_mut(v: &mut [DVec3]) -> &mut [Vec3] {
    // SAFETY: as in `as_arrays`.
    unsafe { std::slice::from_raw_parts_mut(v.as_mut_ptr() as *mut Vec3, v.len()) }
}

/// Beam cross-section by its config name.
pub fn section_by_name(name: &str, a: f64, h: f64) -> Option<Section> {
    match name {
        "thesis" => Some(Section::thesis(a, h)),
        "plate_calibrated" => Some(Section::plate_calibrated(a, h)),
        "isotropic_plate" => Some(Section::isotropic_plate(a, h)),
        _ => None,
    }
}

/// Kernel parameters of an engine sheet: node mass `mass` (the engine's),
/// no modal damping.
pub fn params(
    a: f64,
    h: f64,
    young: f64,
    poisson: f64,
    section: Section,
    yield_stress: Option<f64>,
    mass: f64,
) -> BeamParams {
    let mut p = BeamParams::new(a, h, young, 1.0);
    p.density = mass / (0.5 * 3f64.sqrt() * a * a * h);
    p.poisson = poisson;
    p.section = section;
    p.yield_stress = yield_stress;
    p.damping_ratio = 0.0;
    p
}

/// The generalised force conjugate to a rotation vector θ for a moment
/// `m` (world frame): with orientations q = exp(θ) q₀, E(θ) has the
/// gradient −J_l(θ)ᵀ m, where J_l(θ) = I + (1 − cos φ)/φ² [θ]× +
/// (φ − sin φ)/φ³ [θ]×² (φ = |θ|) is the left Jacobian of SO(3),
/// exp(θ + δθ) = exp(J_l δθ) exp(θ) to first order, and m = −∂E/∂φ for a
/// small world-frame turn q ← exp(φ) q (the integrator's drift). Returns
/// J_l(θ)ᵀ m = m − c₁ θ × m + c₂ θ × (θ × m); series for φ < 0.05.
pub fn rotation_vector_force(theta: DVec3, m: DVec3) -> DVec3 {
    let t2 = theta.length_squared();
    let (c1, c2) = if t2 < 0.0025 {
        (
            0.5 - t2 * (1.0 / 24.0 - t2 * (1.0 / 720.0 - t2 / 40320.0)),
            1.0 / 6.0 - t2 * (1.0 / 120.0 - t2 * (1.0 / 5040.0 - t2 / 362880.0)),
        )
    } else {
        let t = t2.sqrt();
        ((1.0 - t.cos()) / t2, (t - t.sin()) / (t2 * t))
    };
    let txm = theta.cross(m);
    m - c1 * txm + c2 * theta.cross(txm)
}

pub struct BeamTerm {
    pub sheet: BeamSheet,
    /// Orientations `[w, x, y, z]`, body z = sheet normal.
    pub q: Vec<Quat>,
    /// Angular velocities (world frame, rad/s).
    pub w: Vec<DVec3>,
    /// Moments at the last evaluation (N m).
    pub m: Vec<DVec3>,
    /// Scalar rotational inertia I (kg m²).
    pub inertia: f64,
    /// Plastic work so far (J), also included in the dissipation books.
    pub plastic_work: f64,
    /// Damping ratio ζ of the per-DOF damping C = 2ζ √(M K_diag)
    /// (`model.damping_ratio`; 0: off, the engine's uniform damping only).
    pub damping_ratio: f64,
    /// Per node, the per-DOF damping rates γ = C/M = 2ζ √(K_diag/M) (1/s)
    /// along the node's body axes: translations x, y, z (z the normal),
    /// then rotations about x, y, z. Empty when ζ = 0.
    pub damping_rates: Vec<[f64; 6]>,
    /// Per node, the O half-step coefficients of [`BeamTerm::damping_rates`]
    /// plus the uniform rate: decays `e^{−γΔt/2}` and noise factors
    /// `√(1 − decay²)`, translations then rotations; for `o_key`.
    pub(crate) o_coef: Vec<[f64; 12]>,
    o_key: [f64; 2],
}

/// Area-weighted node normals of a triangulated surface (unit vectors; a
/// node in no triangle, or whose normals cancel, gets `None`).
pub fn node_normals(x: &[DVec3], triangles: &[[u32; 3]]) -> Vec<Option<DVec3>> {
    let mut n = vec![DVec3::ZERO; x.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| x[i as usize]);
        let nt = (b - a).cross(c - a);
        for &i in t {
            n[i as usize] += nt;
        }
    }
    n.iter()
        .map(|v| {
            let l = v.length();
            (l > 0.0 && l.is_finite()).then(|| *v / l)
        })
        .collect()
}

/// The rotation (quaternion) that turns e_z into the unit vector `n` by the
/// shortest arc (a half turn about x for n = −e_z); exactly the identity
/// for n = e_z.
pub fn quat_z_to(n: DVec3) -> Quat {
    let w = 1.0 + n.z;
    if n.x == 0.0 && n.y == 0.0 && n.z > 0.0 {
        [1.0, 0.0, 0.0, 0.0]
    } else if w > 1e-12 {
        crate::beam::math::qnormalize([w, -n.y, n.x, 0.0])
    } else {
        [0.0, 1.0, 0.0, 0.0]
    }
}

/// Rest orientations of the nodes of a (possibly curved) reference surface:
/// body z along the area-weighted node normal of `triangles` (counter-
/// clockwise seen from the normal's side), turned from e_z by the shortest
/// arc. Exactly the identity on a flat sheet in a plane z = const with
/// counter-clockwise triangles; nodes in no triangle get the identity.
pub fn rest_orientations(x0: &[DVec3], triangles: &[[u32; 3]]) -> Vec<Quat> {
    node_normals(x0, triangles)
        .into_iter()
        .map(|n| n.map_or([1.0, 0.0, 0.0, 0.0], quat_z_to))
        .collect()
}

impl BeamTerm {
    /// A sheet whose rest shape is the positions `x0` (flat or curved): each
    /// node's rest orientation has body z along its area-weighted normal of
    /// `triangles` ([`rest_orientations`]; pass no triangles for a flat
    /// sheet in a plane z = const: identity orientations), and each beam's
    /// rest frame is built from those normals and its rest chord, so the
    /// sheet is stress-free in the shape `x0`.
    pub fn new(x0: &[DVec3], triangles: &[[u32; 3]], edges: &[[u32; 2]], params: BeamParams) -> Self {
        let n = x0.len();
        let q = if triangles.is_empty() {
            vec![[1.0, 0.0, 0.0, 0.0]; n]
        } else {
            rest_orientations(x0, triangles)
        };
        let sheet = BeamSheet::new(as_arrays(x0), &q, edges, params);
        let inertia = sheet.inertia();
        BeamTerm {
            sheet,
            q,
            w: vec![DVec3::ZERO; n],
            m: vec![DVec3::ZERO; n],
            inertia,
            plastic_work: 0.0,
            damping_ratio: 0.0,
            damping_rates: Vec::new(),
            o_coef: Vec::new(),
            o_key: [f64::NAN; 2],
        }
    }

    /// Start from positions `x` other than the rest shape `x0` (e.g. a folded
    /// sheet): each node's orientation is turned by the rotation that takes
    /// its rest frame (normal of `triangles` at `x0`, tangent towards its
    /// first triangle neighbour) to the same frame at `x`. Nodes whose
    /// one-ring did not move are left unchanged (bitwise).
    pub fn orient_to(&mut self, x0: &[DVec3], x: &[DVec3], triangles: &[[u32; 3]]) {
        use crate::beam::math::{qmul, quat_from_columns};
        let (n0, n1) = (node_normals(x0, triangles), node_normals(x, triangles));
        let mut nb = vec![u32::MAX; x.len()];
        for t in triangles {
            for k in 0..3 {
                let i = t[k] as usize;
                if nb[i] == u32::MAX {
                    nb[i] = t[(k + 1) % 3];
                }
            }
        }
        let frame = |n: DVec3, d: DVec3| -> Option<[DVec3; 3]> {
            let t = d - n * n.dot(d);
            let l = t.length();
            (l > 1e-12 * d.length()).then(|| {
                let t = t / l;
                [t, n.cross(t), n]
            })
        };
        for i in 0..x.len() {
            let (Some(a), Some(b)) = (n0[i], n1[i]) else { continue };
            if nb[i] == u32::MAX {
                continue;
            }
            let j = nb[i] as usize;
            let (Some(f0), Some(f1)) = (frame(a, x0[j] - x0[i]), frame(b, x[j] - x[i])) else {
                continue;
            };
            if f0 == f1 {
                continue;
            }
            // R = F1 F0ᵀ: columns R e_k = Σ_c F1_c (F0_c)_k.
            let col = |k: usize| (f1[0] * f0[0][k] + f1[1] * f0[1][k] + f1[2] * f0[2][k]).to_array();
            let r = quat_from_columns(col(0), col(1), col(2));
            self.q[i] = crate::beam::math::qnormalize(qmul(r, self.q[i]));
        }
    }

    /// Switch on the per-DOF damping `C = 2ζ √(M K_diag)` (thesis §3.1):
    /// each node degree of freedom (translations along, rotations about its
    /// body axes) gets the rate γ = 2ζ √(K_dd / M) from the diagonal K_dd of
    /// the assembled rest stiffness ([`BeamSheet::node_stiffness_diagonal`])
    /// and its mass m or inertia I. For a single free beam the axial and
    /// torsion modes then have damping ratio ζ/√2. ζ = 0 switches it off.
    pub fn set_damping_ratio(&mut self, zeta: f64) {
        assert!(zeta.is_finite() && zeta >= 0.0, "damping ratio {zeta}");
        self.damping_ratio = zeta;
        self.o_key = [f64::NAN; 2];
        self.o_coef.clear();
        if zeta == 0.0 {
            self.damping_rates.clear();
            return;
        }
        let (m, i) = (self.sheet.mass(), self.inertia);
        self.damping_rates = self
            .sheet
            .node_stiffness_diagonal()
            .iter()
            .map(|k| {
                let mut g = [0.0; 6];
                for d in 0..6 {
                    let mass = if d < 3 { m } else { i };
                    g[d] = 2.0 * zeta * (k[d].max(0.0) / mass).sqrt();
                }
                g
            })
            .collect();
    }

    /// Whether the per-DOF damping is on.
    pub fn has_dof_damping(&self) -> bool {
        !self.damping_rates.is_empty()
    }

    /// Largest per-DOF damping rate (1/s; 0 when off).
    pub fn max_damping_rate(&self) -> f64 {
        self.damping_rates.iter().flatten().copied().fold(0.0, f64::max)
    }

    /// Make [`BeamTerm::o_coef`] current for time step `dt` and the uniform
    /// rate `uniform` (1/s), which adds to every per-DOF rate.
    pub(crate) fn prepare_o_coef(&mut self, dt: f64, uniform: f64) {
        if self.o_key == [dt, uniform] && self.o_coef.len() == self.q.len() {
            return;
        }
        self.o_key = [dt, uniform];
        self.o_coef = self
            .damping_rates
            .iter()
            .map(|g| {
                let mut c = [0.0; 12];
                for (d, gd) in g.iter().enumerate() {
                    let decay = (-0.5 * (uniform + gd) * dt).exp();
                    let (blk, k) = (d / 3, d % 3);
                    c[6 * blk + k] = decay;
                    c[6 * blk + 3 + k] = (1.0 - decay * decay).sqrt();
                }
                c
            })
            .collect();
    }

    /// Add forces into `f`, set the moments, return (stretching, bending,
    /// plastic work of this evaluation). `update`: run the return mapping
    /// (the time step); otherwise the plastic state is frozen (recomputing
    /// the forces of a stored state).
    pub fn evaluate(&mut self, x: &[DVec3], f: &mut [DVec3], update: bool) -> (f64, f64, f64) {
        self.m.iter_mut().for_each(|m| *m = DVec3::ZERO);
        let mode = if update && self.sheet.is_plastic() {
            Plasticity::Update
        } else {
            Plasticity::Frozen
        };
        let threads = rayon::current_num_threads();
        let rep = self.sheet.add_forces(
            as_arrays(x),
            &self.q,
            None,
            mode,
            threads,
            as_arrays_mut(f),
            as_arrays_mut(&mut self.m),
        );
        self.plastic_work += rep.plastic_work;
        (rep.energy.stretching(), rep.energy.bending(), rep.plastic_work)
    }

    /// Per-node (stretching, bending) energies (J per node).
    pub fn node_energies(&self, x: &[DVec3]) -> (Vec<f64>, Vec<f64>) {
        self.sheet.node_energies(as_arrays(x), &self.q)
    }

    /// Stability limit 2/ω_max of the beams alone (s).
    pub fn stable_time_step(&self) -> f64 {
        self.sheet.stable_time_step(1.0)
    }

    /// Plastic rest state per beam, flattened (for checkpoints).
    pub fn plastic_flat(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.sheet.plastic_state().iter().flatten().copied().collect();
        v.extend(self.sheet.plastic_log().iter().flatten().copied());
        v
    }

    /// Restore what [`BeamTerm::plastic_flat`] wrote; false if the length does not fit.
    pub fn set_plastic_flat(&mut self, v: &[f64]) -> bool {
        let np = self.sheet.plastic_state().len();
        let nl = self.sheet.plastic_log().len();
        if v.len() != 6 * np + 2 * nl {
            return false;
        }
        for (k, p) in self.sheet.plastic_state_mut().iter_mut().enumerate() {
            p.copy_from_slice(&v[6 * k..6 * k + 6]);
        }
        let off = 6 * np;
        for (k, p) in self.sheet.plastic_log_mut().iter_mut().enumerate() {
            p.copy_from_slice(&v[off + 2 * k..off + 2 * k + 2]);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    //! Curved and creased rest shapes, rest frames and orientations.
    use super::*;
    use crate::beam::math::{keyed_uniform, qexp, qmul};
    use crate::lattice::{Shape, generate};
    use crate::topology::Topology;

    const A: f64 = 1e-4;

    /// A square flat sheet (about 9 × 9 nodes): positions, triangles, edges.
    fn flat() -> (Vec<DVec3>, Vec<[u32; 3]>, Vec<[u32; 2]>) {
        let m = generate(
            Shape::Rectangle {
                width: 8.0 * A,
                height: 8.0 * A,
            },
            A,
            0.0,
        );
        let t = Topology::build(m.node_count(), &m.triangles).unwrap();
        (m.reference, m.triangles, t.edges)
    }

    fn params(section: Section) -> BeamParams {
        let m = 1000.0 * 0.5 * 3f64.sqrt() * A * A * A;
        super::params(A, A, 1e9, 1.0 / 3.0, section, None, m)
    }

    fn rnd(seed: u64, i: usize) -> DVec3 {
        let k = 3 * i as u64;
        DVec3::new(
            keyed_uniform(seed, k),
            keyed_uniform(seed, k + 1),
            keyed_uniform(seed, k + 2),
        )
    }

    /// Forces and moments of the term at `x` and its orientations.
    fn fm(t: &mut BeamTerm, x: &[DVec3]) -> (Vec<DVec3>, Vec<DVec3>) {
        let mut f = vec![DVec3::ZERO; x.len()];
        t.evaluate(x, &mut f, false);
        (f, t.m.clone())
    }

    fn max_len(v: &[DVec3]) -> f64 {
        v.iter().map(|a| a.length()).fold(0.0, f64::max)
    }

    /// Largest finite-difference error of forces and of moments (relative
    /// to the largest force, moment) at `x` and the term's orientations.
    fn fd_errors(t: &mut BeamTerm, x: &[DVec3]) -> (f64, f64) {
        let (f, m) = fm(t, x);
        let energy = |t: &BeamTerm, x: &[DVec3], q: &[Quat]| t.sheet.energy(as_arrays(x), q).total();
        let (hx, hr) = (1e-7 * A, 1e-7);
        let (mut ef, mut em) = (0.0f64, 0.0f64);
        let q0 = t.q.clone();
        for i in 0..x.len() {
            for c in 0..3 {
                let mut y = x.to_vec();
                y[i][c] += hx;
                let ep = energy(t, &y, &q0);
                y[i][c] -= 2.0 * hx;
                let em_ = energy(t, &y, &q0);
                ef = ef.max((-(ep - em_) / (2.0 * hx) - f[i][c]).abs());
                let mut e = [0.0; 3];
                e[c] = hr;
                let mut q = q0.clone();
                q[i] = qmul(qexp(e), q0[i]);
                let rp = energy(t, x, &q);
                e[c] = -hr;
                q[i] = qmul(qexp(e), q0[i]);
                let rm = energy(t, x, &q);
                em = em.max((-(rp - rm) / (2.0 * hr) - m[i][c]).abs());
            }
        }
        (ef / max_len(&f), em / max_len(&m))
    }

    /// The rest residual |F|, |M| at x0 relative to the forces and moments
    /// of a small deformation (1e-3 a, 1e-3 rad), and the FD errors there.
    fn rest_and_fd(x0: &[DVec3], tri: &[[u32; 3]], edges: &[[u32; 2]], section: Section) -> [f64; 4] {
        let mut t = BeamTerm::new(x0, tri, edges, params(section));
        let (f0, m0) = fm(&mut t, x0);
        let q_rest = t.q.clone();
        let x: Vec<DVec3> = x0
            .iter()
            .enumerate()
            .map(|(i, p)| *p + rnd(7, i) * (1e-3 * A))
            .collect();
        for (i, q) in t.q.iter_mut().enumerate() {
            *q = qmul(qexp((rnd(8, i) * 1e-3).to_array()), q_rest[i]);
        }
        let (f1, m1) = fm(&mut t, &x);
        let (ef, em) = fd_errors(&mut t, &x);
        [max_len(&f0) / max_len(&f1), max_len(&m0) / max_len(&m1), ef, em]
    }

    /// E(θ) = E(exp(θ) q₀) of a deformed sheet has the gradient
    /// −J_l(θ)ᵀ M ([`rotation_vector_force`]) at rotation vectors of up to
    /// about 1.5 rad, and also near θ = 0 (the series branch); a wrong
    /// Jacobian (the moment alone) is caught by the same check.
    #[test]
    fn the_rotation_vector_force_is_the_gradient_in_exponential_coordinates() {
        let (x0, tri, edges) = flat();
        let mut t = BeamTerm::new(&x0, &tri, &edges, params(Section::isotropic_plate(A, A)));
        let x: Vec<DVec3> = x0
            .iter()
            .enumerate()
            .map(|(i, p)| *p + rnd(3, i) * (0.05 * A))
            .collect();
        let q0: Vec<Quat> = (0..x.len()).map(|i| qexp((rnd(4, i) * 0.3).to_array())).collect();
        let energy = |t: &BeamTerm, th: &[DVec3]| {
            let q: Vec<Quat> = th.iter().zip(&q0).map(|(a, q)| qmul(qexp(a.to_array()), *q)).collect();
            t.sheet.energy(as_arrays(&x), &q).total()
        };
        for (scale, nodes) in [(1.5, [3usize, 40, 70]), (0.02, [5, 41, 60]), (1e-5, [7, 8, 9])] {
            let th: Vec<DVec3> = (0..x.len()).map(|i| rnd(5, i) * scale).collect();
            for (q, (a, r)) in t.q.iter_mut().zip(th.iter().zip(&q0)) {
                *q = qmul(qexp(a.to_array()), *r);
            }
            let (_, m) = fm(&mut t, &x);
            let (mut err, mut err_plain, mut big) = (0.0f64, 0.0f64, 0.0f64);
            for &i in &nodes {
                let g = rotation_vector_force(th[i], m[i]);
                for c in 0..3 {
                    let hs = 1e-6;
                    let mut p = th.clone();
                    p[i][c] += hs;
                    let ep = energy(&t, &p);
                    p[i][c] -= 2.0 * hs;
                    let fd = -(ep - energy(&t, &p)) / (2.0 * hs);
                    err = err.max((fd - g[c]).abs());
                    err_plain = err_plain.max((fd - m[i][c]).abs());
                    big = big.max(g[c].abs());
                }
            }
            println!(
                "|θ| ≲ {scale}: FD error {:.1e}, moment alone {:.1e} (of {big:.2e})",
                err / big,
                err_plain / big
            );
            assert!(err < 1e-6 * big, "scale {scale}: {err:e} of {big:e}");
            if scale > 1.0 {
                assert!(err_plain > 0.05 * big, "the plain moment should be wrong at |θ| ~ 1");
            }
        }
    }

    #[test]
    fn flat_sheets_get_exactly_identity_frames_and_the_planar_path() {
        let (x0, tri, edges) = flat();
        let t = BeamTerm::new(&x0, &tri, &edges, params(Section::isotropic_plate(A, A)));
        assert!(t.q.iter().all(|q| *q == [1.0, 0.0, 0.0, 0.0]));
        assert!(t.sheet.is_planar());
        // A flat sheet at another height too.
        let up: Vec<DVec3> = x0.iter().map(|p| *p + DVec3::new(0.0, 0.0, 3.7e-3)).collect();
        let t = BeamTerm::new(&up, &tri, &edges, params(Section::isotropic_plate(A, A)));
        assert!(t.q.iter().all(|q| *q == [1.0, 0.0, 0.0, 0.0]) && t.sheet.is_planar());
    }

    /// A rolled half-cylinder and a creased sheet, given as rest shapes,
    /// feel no force there; a small deformation gives forces and moments
    /// that are the gradient of the energy.
    #[test]
    fn curved_and_creased_rest_shapes_are_stress_free_and_forces_are_exact_gradients() {
        let (x0, tri, edges) = flat();
        let xmin = x0.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
        let xmax = x0.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
        // Half a turn: the middle of the roll is vertical.
        let r = (xmax - xmin) / std::f64::consts::PI;
        let cylinder: Vec<DVec3> = x0
            .iter()
            .map(|p| {
                let phi = (p.x - xmin) / r;
                DVec3::new(r * phi.sin(), p.y, r * (1.0 - phi.cos()))
            })
            .collect();
        // Creased by 90° along the lattice column nearest x = 0.
        let xc = x0
            .iter()
            .map(|p| p.x)
            .min_by(|a, b| a.abs().total_cmp(&b.abs()))
            .unwrap();
        let crease: Vec<DVec3> = x0
            .iter()
            .map(|p| {
                let s = p.x - xc;
                if s > 0.0 { DVec3::new(xc, p.y, s) } else { *p }
            })
            .collect();
        for (name, x) in [("cylinder", &cylinder), ("crease", &crease)] {
            for (sec_name, sec) in [
                ("isotropic_plate", Section::isotropic_plate(A, A)),
                ("thesis", Section::thesis(A, A)),
            ] {
                let [rf, rm, ef, em] = rest_and_fd(x, &tri, &edges, sec);
                println!(
                    "{name} ({sec_name}): rest |F|/|F_deformed| = {rf:.2e}, |M|/|M_deformed| = {rm:.2e}; \
                     FD errors forces {ef:.2e}, moments {em:.2e}"
                );
                assert!(rf < 1e-9 && rm < 1e-9, "{name} {sec_name}: rest residual {rf:e} {rm:e}");
                assert!(ef < 1e-6 && em < 1e-6, "{name} {sec_name}: FD errors {ef:e} {em:e}");
            }
        }
        // Without the surface normals (identity frames, the old behaviour)
        // the roll's vertical chords have no normal axis.
        let mut old = BeamTerm::new(&cylinder, &[], &edges, params(Section::isotropic_plate(A, A)));
        let (f, _) = fm(&mut old, &cylinder);
        let bad = f.iter().filter(|v| !v.is_finite()).count();
        println!("cylinder with identity frames: {bad} nodes with non-finite forces");
        assert!(bad > 0);
    }

    /// The same material deformation of a flat sheet and of that sheet
    /// turned upright (rest shape in the x–z plane) costs the same energy,
    /// split the same way into S and B: the rest frames follow the surface.
    #[test]
    fn a_turned_rest_sheet_behaves_like_the_flat_one() {
        let (x0, tri, edges) = flat();
        let rot = glam::DQuat::from_axis_angle(DVec3::new(1.0, 0.3, 0.0).normalize(), 1.2);
        let turned: Vec<DVec3> = x0.iter().map(|p| rot * *p).collect();
        // A bump normal to the sheet plus an in-plane shear.
        let u = |p: DVec3| {
            DVec3::new(
                0.01 * p.y,
                0.0,
                0.05 * A * (-(p.length_squared()) / (9.0 * A * A)).exp(),
            )
        };
        let x1: Vec<DVec3> = x0.iter().map(|p| *p + u(*p)).collect();
        let x2: Vec<DVec3> = x0.iter().map(|p| rot * (*p + u(*p))).collect();
        let sec = Section::thesis(A, A);
        let mut t1 = BeamTerm::new(&x0, &tri, &edges, params(sec));
        let mut t2 = BeamTerm::new(&turned, &tri, &edges, params(sec));
        for q in &t2.q {
            let z = crate::beam::math::qaxis_z(*q);
            assert!((DVec3::from_array(z) - rot * DVec3::Z).length() < 1e-12);
        }
        // Positions only are deformed: both sheets keep their rest frames.
        let mut f = vec![DVec3::ZERO; x0.len()];
        let (s1, b1, _) = t1.evaluate(&x1, &mut f, false);
        let (s2, b2, _) = t2.evaluate(&x2, &mut f, false);
        let e2_rest = t2.sheet.energy(as_arrays(&turned), &t2.q).total();
        println!("turned sheet: S {s2:.9e} vs {s1:.9e} J, B {b2:.9e} vs {b1:.9e} J; rest energy {e2_rest:.1e} J");
        assert!(s1 > 0.0 && b1 > 0.0);
        assert!(e2_rest < 1e-12 * (s1 + b1));
        assert!((s2 - s1).abs() < 1e-9 * s1 && (b2 - b1).abs() < 1e-9 * b1);
        // Identity frames (the old behaviour) get the upright sheet wrong.
        let mut old = BeamTerm::new(&turned, &[], &edges, params(sec));
        let (so, bo, _) = old.evaluate(&x2, &mut f, false);
        println!("turned sheet with identity frames: S {so:.6e}, B {bo:.6e} J");
        assert!(!((so - s1).abs() < 1e-3 * s1 && (bo - b1).abs() < 1e-3 * b1));
        // Frames are left alone where the shape did not move …
        let q2 = t2.q.clone();
        t2.orient_to(&turned, &turned, &tri);
        assert_eq!(q2, t2.q);
        // … and follow a rigid turn of the flat sheet: no energy, no force.
        t1.orient_to(&x0, &turned, &tri);
        let (s, b, _) = t1.evaluate(&turned, &mut f, false);
        println!("flat sheet turned rigidly, frames from orient_to: S {s:.1e}, B {b:.1e} J");
        assert!(s + b < 1e-12 * (s1 + b1));
    }
}
