//! In-plane strain (thesis §2.1–2.2, eqs. 2.1, 2.6 and 2.12).
//!
//! # Conventions
//!
//! * Material (reference) coordinates `X = (X, Y)` are the `x, y` of the
//!   flat reference mesh (`z = 0`). All strain tensors are 2×2, expressed in
//!   this material frame (the tangent frame of the undeformed sheet): `xx`
//!   is the strain along the lattice rows.
//! * The deformation gradient of a triangle is the constant 3×2 matrix
//!   `F = ∂r/∂X`, stored row-major as `F[spatial][material]`.
//! * The Green–Lagrange strain is `E = (FᵀF − I)/2` (eq. 2.1:
//!   `g = δ + 2γ`), dimensionless. It is exact for any rigid motion
//!   (`E = 0`) and any finite strain, not only small ones.
//!
//! # Eq. 2.12 (re-derived)
//!
//! For a lattice cell with basis vectors `b1` (along a row in the
//! reference) and `b2` (at 60° to it) and lattice constant `a`, let
//! `g = (2 b2 − b1)/√3`; in the reference `g ⊥ b1` and `|g| = a`. Because
//! `b1 = a F e_x` and `g = a F e_y`,
//!
//! ```text
//!   ε11 = (b1²/a² − 1)/2,   ε22 = (g²/a² − 1)/2,   ε12 = b1·g / (2 a²).
//! ```
//!
//! The extracted thesis text prints `ε12 = b1·g/(2a)²`, i.e. `/(4a²)`, which
//! is half the Green–Lagrange shear; `2a²` follows from eq. 2.6
//! (`ε12 = (∂r/∂x1 · ∂r/∂x2)/2`) and is used in [`lattice_cell_strain`]. On
//! an equilateral lattice [`deformation_gradient`] + [`green_lagrange`]
//! gives exactly the same tensor for any triangle (tested).

use super::vector::{corners, cross, dot, norm, sub};

/// Symmetric 2×2 strain tensor in the material frame (dimensionless).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Strain {
    /// `ε_xx`, strain along the reference `x` axis (lattice rows).
    pub xx: f64,
    /// `ε_xy = ε_yx` (tensor shear component, half the engineering shear).
    pub xy: f64,
    /// `ε_yy`, strain along the reference `y` axis.
    pub yy: f64,
}

impl Strain {
    /// A tensor with all components `NAN` (degenerate reference triangle).
    pub const NAN: Strain = Strain {
        xx: f64::NAN,
        xy: f64::NAN,
        yy: f64::NAN,
    };

    /// Trace `ε_xx + ε_yy` (first invariant; areal strain for small strains).
    pub fn trace(&self) -> f64 {
        self.xx + self.yy
    }

    /// Determinant `ε_xx ε_yy − ε_xy²` (second invariant).
    pub fn det(&self) -> f64 {
        self.xx * self.yy - self.xy * self.xy
    }

    /// `Tr ε² = ε_xx² + 2 ε_xy² + ε_yy²` (enters the energy, eq. 2.7).
    pub fn trace_of_square(&self) -> f64 {
        self.xx * self.xx + 2.0 * self.xy * self.xy + self.yy * self.yy
    }

    /// Principal strains `(ε1, ε2)` with `ε1 ≥ ε2`.
    pub fn principal(&self) -> (f64, f64) {
        let m = 0.5 * (self.xx + self.yy);
        let r = (0.25 * (self.xx - self.yy).powi(2) + self.xy * self.xy).sqrt();
        (m + r, m - r)
    }

    /// Angle (radians, in `(−π/2, π/2]`) from the reference `x` axis to the
    /// principal direction of `ε1`.
    pub fn principal_angle(&self) -> f64 {
        0.5 * (2.0 * self.xy).atan2(self.xx - self.yy)
    }

    /// Von Mises-like equivalent strain
    /// `ε_eq = √(ε1² − ε1 ε2 + ε2²) = √(Tr² − 3 det)`: the plane-stress von
    /// Mises form applied to the strain tensor. Equals `|ε|` for uniaxial
    /// strain, `|ε|` for equibiaxial strain, `√3 |γ|` for pure shear
    /// `ε1 = −ε2 = γ`; zero only for zero strain.
    pub fn equivalent(&self) -> f64 {
        (self.trace().powi(2) - 3.0 * self.det()).max(0.0).sqrt()
    }

    /// Component-wise `self * s`.
    pub fn scaled(&self, s: f64) -> Strain {
        Strain {
            xx: self.xx * s,
            xy: self.xy * s,
            yy: self.yy * s,
        }
    }
}

/// Deformation gradient `F = ∂r/∂X` (3×2, `F[spatial][material]`) of a
/// triangle with reference corners `reference` (only `x, y` used) and
/// current corners `current`. `None` if the reference triangle is
/// degenerate.
///
/// A reference triangle that is not level (its corners at different `z`,
/// e.g. on a curved imported mesh) is measured in its own tangent frame:
/// `e1` = the global `x` projected onto its plane (`y` where `x` is nearly
/// normal to it), `e2 = n × e1`, so that a level triangle facing `+z` has
/// exactly `(x, y)`; level triangles use `x, y` directly as before.
pub fn deformation_gradient(reference: [[f64; 3]; 3], current: [[f64; 3]; 3]) -> Option<[[f64; 2]; 3]> {
    // D_ref = [X1 − X0, X2 − X0] (2×2), D_cur = [x1 − x0, x2 − x0] (3×2)
    let level = reference[0][2] == reference[1][2] && reference[1][2] == reference[2][2];
    let (u, w) = (sub(reference[1], reference[0]), sub(reference[2], reference[0]));
    let ((a, c), (b, d)) = if level {
        ((u[0], u[1]), (w[0], w[1]))
    } else {
        let n = cross(u, w);
        let nn = norm(n);
        if nn == 0.0 || !nn.is_finite() {
            return None;
        }
        let n = [n[0] / nn, n[1] / nn, n[2] / nn];
        let axis = if n[0].abs() < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let t = dot(axis, n);
        let e1 = [axis[0] - t * n[0], axis[1] - t * n[1], axis[2] - t * n[2]];
        let l1 = norm(e1);
        let e1 = [e1[0] / l1, e1[1] / l1, e1[2] / l1];
        let e2 = cross(n, e1);
        ((dot(u, e1), dot(u, e2)), (dot(w, e1), dot(w, e2)))
    };
    // D_ref = [[a, b], [c, d]]
    let det = a * d - b * c;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = [[d / det, -b / det], [-c / det, a / det]];
    let e1 = sub(current[1], current[0]);
    let e2 = sub(current[2], current[0]);
    let mut f = [[0.0; 2]; 3];
    for r in 0..3 {
        for m in 0..2 {
            f[r][m] = e1[r] * inv[0][m] + e2[r] * inv[1][m];
        }
    }
    Some(f)
}

/// Green–Lagrange strain `E = (FᵀF − I)/2` of a deformation gradient.
pub fn green_lagrange(f: &[[f64; 2]; 3]) -> Strain {
    let col = |m: usize| [f[0][m], f[1][m], f[2][m]];
    let (fx, fy) = (col(0), col(1));
    Strain {
        xx: 0.5 * (dot(fx, fx) - 1.0),
        xy: 0.5 * dot(fx, fy),
        yy: 0.5 * (dot(fy, fy) - 1.0),
    }
}

/// Green–Lagrange strain of every triangle (material frame).
/// [`Strain::NAN`] for triangles that are degenerate in the reference.
pub fn triangle_strains(positions: &[[f64; 3]], reference: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<Strain> {
    triangles
        .iter()
        .map(|t| {
            deformation_gradient(corners(reference, *t), corners(positions, *t))
                .map(|f| green_lagrange(&f))
                .unwrap_or(Strain::NAN)
        })
        .collect()
}

/// Strain of one lattice cell from its basis vectors, eq. 2.12 with the
/// corrected shear term `ε12 = b1·g/(2a²)` (see module docs). `b1` must be
/// the image of a reference row edge (along `+x`) and `b2` the image of
/// the edge at +60° from it, both starting at the same node; `a` is the
/// reference lattice constant. The result is in the material frame.
pub fn lattice_cell_strain(b1: [f64; 3], b2: [f64; 3], a: f64) -> Strain {
    let s3 = 3f64.sqrt();
    let g = [
        (2.0 * b2[0] - b1[0]) / s3,
        (2.0 * b2[1] - b1[1]) / s3,
        (2.0 * b2[2] - b1[2]) / s3,
    ];
    let a2 = a * a;
    Strain {
        xx: 0.5 * (dot(b1, b1) / a2 - 1.0),
        xy: dot(b1, g) / (2.0 * a2),
        yy: 0.5 * (dot(g, g) / a2 - 1.0),
    }
}

/// Area ratio `J = A_current / A_reference` of every triangle
/// (`NAN` for degenerate reference triangles).
pub fn area_ratios(positions: &[[f64; 3]], reference: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<f64> {
    triangles
        .iter()
        .map(|t| {
            let p = corners(positions, *t);
            let q = corners(reference, *t);
            let a = norm(cross(sub(p[1], p[0]), sub(p[2], p[0])));
            let b = norm(cross(sub(q[1], q[0]), sub(q[2], q[0])));
            if b > 0.0 { a / b } else { f64::NAN }
        })
        .collect()
}

/// Averages per-triangle scalars to nodes, weighting each triangle by its
/// reference area (so a uniform field is reproduced exactly). Non-finite
/// triangle values are skipped; nodes with no finite incident value get
/// `NAN`.
pub fn triangle_to_node_scalar(reference: &[[f64; 3]], triangles: &[[u32; 3]], values: &[f64]) -> Vec<f64> {
    let areas = super::mesh::triangle_areas(reference, triangles);
    let mut sum = vec![0.0; reference.len()];
    let mut w = vec![0.0; reference.len()];
    for ((t, &v), &a) in triangles.iter().zip(values).zip(&areas) {
        if v.is_finite() {
            for &k in t {
                sum[k as usize] += a * v;
                w[k as usize] += a;
            }
        }
    }
    sum.iter()
        .zip(&w)
        .map(|(&s, &w)| if w > 0.0 { s / w } else { f64::NAN })
        .collect()
}

/// Averages per-triangle strain tensors to nodes (component-wise,
/// reference-area weighted, see [`triangle_to_node_scalar`]). Invariants
/// of the node tensors should be computed from the averaged tensor.
pub fn triangle_to_node_strain(reference: &[[f64; 3]], triangles: &[[u32; 3]], strains: &[Strain]) -> Vec<Strain> {
    let comp = |g: fn(&Strain) -> f64| -> Vec<f64> {
        let v: Vec<f64> = strains.iter().map(g).collect();
        triangle_to_node_scalar(reference, triangles, &v)
    };
    let xx = comp(|s| s.xx);
    let xy = comp(|s| s.xy);
    let yy = comp(|s| s.yy);
    (0..reference.len())
        .map(|k| Strain {
            xx: xx[k],
            xy: xy[k],
            yy: yy[k],
        })
        .collect()
}

/// Per-node strain: [`triangle_strains`] averaged with
/// [`triangle_to_node_strain`].
pub fn node_strains(positions: &[[f64; 3]], reference: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<Strain> {
    let t = triangle_strains(positions, reference, triangles);
    triangle_to_node_strain(reference, triangles, &t)
}

#[cfg(test)]
mod tests {
    use super::super::lattice::TriangularLattice;
    use super::*;

    fn close(a: Strain, b: Strain, tol: f64) -> bool {
        (a.xx - b.xx).abs() < tol && (a.xy - b.xy).abs() < tol && (a.yy - b.yy).abs() < tol
    }

    /// Applies r = R · F2 · X (+ shift), with F2 a 3×2 map and R a rotation.
    fn affine(l: &TriangularLattice, f: [[f64; 2]; 3]) -> Vec<[f64; 3]> {
        l.map(|p| {
            [
                f[0][0] * p[0] + f[0][1] * p[1] + 1.0,
                f[1][0] * p[0] + f[1][1] * p[1] - 2.0,
                f[2][0] * p[0] + f[2][1] * p[1] + 0.5,
            ]
        })
    }

    fn exact(f: [[f64; 2]; 3]) -> Strain {
        green_lagrange(&f)
    }

    #[test]
    fn a_tilted_reference_is_measured_in_its_own_plane() {
        // The reference turned 30° about x (not level): a stretch along x and
        // along the tilted in-plane direction gives the same strain as flat,
        // and the unstretched sheet none.
        let l = TriangularLattice::new(6, 5, 1.0);
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let tilt = |p: [f64; 3]| [p[0], c * p[1], s * p[1]];
        let reference: Vec<[f64; 3]> = l.reference.iter().map(|p| tilt(*p)).collect();
        let (lx, ly) = (1.1, 0.95);
        let pos: Vec<[f64; 3]> = l.reference.iter().map(|p| tilt([lx * p[0], ly * p[1], 0.0])).collect();
        let want = Strain {
            xx: 0.5 * (lx * lx - 1.0),
            xy: 0.0,
            yy: 0.5 * (ly * ly - 1.0),
        };
        for st in triangle_strains(&pos, &reference, &l.triangles) {
            assert!(close(st, want, 1e-13), "{st:?}");
        }
        for st in triangle_strains(&reference, &reference, &l.triangles) {
            assert!(
                close(
                    st,
                    Strain {
                        xx: 0.0,
                        xy: 0.0,
                        yy: 0.0
                    },
                    1e-14
                ),
                "{st:?}"
            );
        }
    }

    #[test]
    fn uniform_stretch() {
        let l = TriangularLattice::new(6, 5, 1.0);
        let (lx, ly) = (1.1, 0.95);
        let pos = affine(&l, [[lx, 0.0], [0.0, ly], [0.0, 0.0]]);
        let want = Strain {
            xx: 0.5 * (lx * lx - 1.0),
            xy: 0.0,
            yy: 0.5 * (ly * ly - 1.0),
        };
        for s in triangle_strains(&pos, &l.reference, &l.triangles) {
            assert!(close(s, want, 1e-13), "{s:?}");
        }
        let (e1, e2) = want.principal();
        assert!((e1 - want.xx).abs() < 1e-14 && (e2 - want.yy).abs() < 1e-14);
        for s in node_strains(&pos, &l.reference, &l.triangles) {
            assert!(close(s, want, 1e-13));
        }
    }

    #[test]
    fn simple_shear_rotated_into_3d() {
        let l = TriangularLattice::new(6, 5, 0.8);
        let g = 0.3;
        // shear x' = x + g y, then rotate about the axis (1,1,1)/√3 by 0.7 rad
        let (c, s) = (0.7f64.cos(), 0.7f64.sin());
        let u = [1.0 / 3f64.sqrt(); 3];
        // Rodrigues: R = c I + s [u]x + (1 − c) u uᵀ
        let ux = [[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]];
        let r: [[f64; 3]; 3] = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let id = if i == j { 1.0 } else { 0.0 };
                c * id + s * ux[i][j] + (1.0 - c) * u[i] * u[j]
            })
        });
        let shear = [[1.0, g], [0.0, 1.0], [0.0, 0.0]];
        let mut f = [[0.0; 2]; 3];
        for i in 0..3 {
            for m in 0..2 {
                f[i][m] = (0..3).map(|k| r[i][k] * shear[k][m]).sum();
            }
        }
        let pos = affine(&l, f);
        let want = Strain {
            xx: 0.0,
            xy: g / 2.0,
            yy: g * g / 2.0,
        };
        assert!(close(exact(f), want, 1e-14));
        for s in triangle_strains(&pos, &l.reference, &l.triangles) {
            assert!(close(s, want, 1e-13), "{s:?}");
        }
        // invariants
        assert!((want.trace() - g * g / 2.0).abs() < 1e-15);
        assert!((want.det() + g * g / 4.0).abs() < 1e-15);
        let (e1, e2) = want.principal();
        assert!((e1 + e2 - want.trace()).abs() < 1e-14);
        assert!((e1 * e2 - want.det()).abs() < 1e-14);
        let eq = (e1 * e1 - e1 * e2 + e2 * e2).sqrt();
        assert!((want.equivalent() - eq).abs() < 1e-14);
    }

    #[test]
    fn eq_2_12_matches_deformation_gradient() {
        let l = TriangularLattice::new(4, 4, 1.3);
        // a general affine map 2D -> 3D
        let f = [[1.05, 0.2], [-0.1, 0.9], [0.3, -0.25]];
        let pos = affine(&l, f);
        let want = exact(f);
        // cell at node (1,1): b1 to (2,1); row 1 is odd so +60° is (2,2)
        let o = pos[l.index(1, 1)];
        let b1 = sub(pos[l.index(2, 1)], o);
        let b2 = sub(pos[l.index(2, 2)], o);
        let s = lattice_cell_strain(b1, b2, 1.3);
        assert!(close(s, want, 1e-13), "{s:?} vs {want:?}");
        // the printed (2a)^2 variant would halve the shear: make sure it differs
        assert!((want.xy).abs() > 1e-3);
    }

    #[test]
    fn rigid_motion_is_strain_free_and_equivalent_strain() {
        let l = TriangularLattice::new(5, 5, 1.0);
        let (c, s) = (0.4f64.cos(), 0.4f64.sin());
        let pos = affine(&l, [[c, -s], [s, c], [0.0, 0.0]]);
        for e in triangle_strains(&pos, &l.reference, &l.triangles) {
            assert!(close(e, Strain::default(), 1e-14));
        }
        let uni = Strain {
            xx: 0.01,
            xy: 0.0,
            yy: 0.0,
        };
        assert!((uni.equivalent() - 0.01).abs() < 1e-15);
        let shear = Strain {
            xx: 0.0,
            xy: 0.01,
            yy: 0.0,
        };
        assert!((shear.equivalent() - 0.01 * 3f64.sqrt()).abs() < 1e-15);
        assert!((shear.principal_angle() - std::f64::consts::FRAC_PI_4).abs() < 1e-14);
        let ar = area_ratios(
            &affine(&l, [[2.0, 0.0], [0.0, 1.5], [0.0, 0.0]]),
            &l.reference,
            &l.triangles,
        );
        assert!(ar.iter().all(|&x| (x - 3.0).abs() < 1e-12));
    }

    #[test]
    fn degenerate_reference_is_nan() {
        let r = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        assert!(deformation_gradient(r, r).is_none());
        let s = triangle_strains(&r, &r, &[[0, 1, 2]]);
        assert!(s[0].xx.is_nan());
    }
}
