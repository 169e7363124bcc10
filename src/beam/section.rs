//! Beam cross-sections, material constants, the 12×12 stiffness matrix of
//! thesis table 2.1, and the yield points of eq. 3.4.
//!
//! Local beam axes: x along the beam, y in the sheet plane (across the
//! beam's width), z along the sheet normal (across the thickness). So
//! `I_y = w h³/12` is the out-of-plane bending moment (deflection along z),
//! `I_z = w³ h/12` the in-plane one (deflection along y) and `I_x` the
//! torsion constant.

/// Geometric constants of a beam cross-section (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// Width w (in the sheet plane), m.
    pub width: f64,
    /// Thickness h, m.
    pub thickness: f64,
    /// Cross-section area A (also used as the shear area, as in table 2.1), m².
    pub area: f64,
    /// Torsion constant I_x, m⁴.
    pub ix: f64,
    /// Out-of-plane bending moment I_y, m⁴.
    pub iy: f64,
    /// In-plane bending moment I_z, m⁴.
    pub iz: f64,
}

impl Section {
    /// The thesis section (§3.1, eq. 3.3): width a, thickness h,
    /// `I_x = a h³ (0.33 − 0.19 h/a)`, `I_y = a h³/12`, `I_z = a³ h/12`.
    ///
    /// On a triangular lattice this gives (continuum limit, see
    /// [`Section::lattice_bending_modulus`]) κ_cyl = (√3/4a)(3 Y I_y + G I_x)
    /// ≈ 0.162 Y h³ for a cylinder (h ≪ a), of which 0.108 Y h³ (the
    /// thesis's "κ ≈ 0.1 Y h³") is bending and 0.054 Y h³ torsion.
    pub fn thesis(a: f64, h: f64) -> Self {
        Section {
            width: a,
            thickness: h,
            area: a * h,
            ix: a * h.powi(3) * (0.33 - 0.19 * h / a),
            iy: a * h.powi(3) / 12.0,
            iz: a.powi(3) * h / 12.0,
        }
    }

    /// A section calibrated so that the triangular beam lattice bends like
    /// an isotropic ν = 1/3 plate with κ = Y h³/(12(1−ν²)) = (3/32) Y h³:
    /// width w = (√3/2) a (the same axial stiffness k = (√3/2) Y h per bond
    /// as the Seung model), `I_y = w h³/12`, `I_z = w³ h/12`, and no
    /// torsional stiffness (`I_x = 0`; any torsion stiffens cylinders and
    /// lowers the lattice's bending Poisson ratio below 1/3).
    pub fn plate_calibrated(a: f64, h: f64) -> Self {
        let w = 0.5 * 3f64.sqrt() * a;
        Section {
            width: w,
            thickness: h,
            area: w * h,
            ix: 0.0,
            iy: w * h.powi(3) / 12.0,
            iz: w.powi(3) * h / 12.0,
        }
    }

    /// [`Section::plate_calibrated`] without in-plane bending stiffness
    /// (`I_z = 0` as well): the lattice is then an isotropic ν = 1/3 plate
    /// in stretching too (central bonds k = (√3/2) Y h, 2D Young's modulus
    /// Y h, exactly the Seung model's springs) and in bending (κ = (3/32)
    /// Y h³). A node's spin about its own normal has no stiffness (it is
    /// decoupled: nothing depends on it), which is harmless.
    pub fn isotropic_plate(a: f64, h: f64) -> Self {
        Section {
            iz: 0.0,
            ..Self::plate_calibrated(a, h)
        }
    }

    /// In-plane moduli `(Y_2D, ν)` of a triangular lattice (spacing a = L)
    /// of these beams under uniform strain (node spins stay zero by
    /// symmetry): per cell the bonds store ½ Y A a (t·εt)² axially and
    /// 6 c_z (n·εt)² in in-plane shear (c_z = Y I_z/(a(1+φ_y))), giving
    /// μ = (3/4)(½YAa + 6c_z)/A_c, ½λ + μ = (3/8)(3/2 YAa + 6c_z)/A_c,
    /// A_c = (√3/2)a²; Y_2D = 4μ(λ+μ)/(λ+2μ), ν = λ/(λ+2μ).
    pub fn lattice_inplane_moduli(&self, a: f64, young: f64, poisson: f64) -> (f64, f64) {
        let g = young / (2.0 * (1.0 + poisson));
        let phi = 12.0 * young * self.iz / (self.area * g * a * a);
        let cz = young * self.iz / (a * (1.0 + phi));
        let ac = 0.5 * 3f64.sqrt() * a * a;
        let sa = 0.5 * young * self.area * a;
        let mu = 0.75 * (sa + 6.0 * cz) / ac;
        let lam = 2.0 * (0.375 * (3.0 * sa + 6.0 * cz) / ac - mu);
        (4.0 * mu * (lam + mu) / (lam + 2.0 * mu), lam / (lam + 2.0 * mu))
    }

    /// Bending Poisson ratio of the lattice, ν_b = 1 − 2(Y I_y + G I_x)/(3 Y I_y + G I_x).
    pub fn lattice_bending_poisson(&self, young: f64, poisson: f64) -> f64 {
        let g = young / (2.0 * (1.0 + poisson));
        1.0 - 2.0 * (young * self.iy + g * self.ix) / (3.0 * young * self.iy + g * self.ix)
    }

    /// Bending modulus of a triangular lattice of these beams (spacing a)
    /// for cylindrical bending, continuum limit with node frames following
    /// the surface: κ = (√3/(4a)) (3 Y I_y + G I_x). Its bending Poisson
    /// ratio is ν_b = 1 − 2(Y I_y + G I_x)/(3 Y I_y + G I_x).
    pub fn lattice_bending_modulus(&self, a: f64, young: f64, poisson: f64) -> f64 {
        let g = young / (2.0 * (1.0 + poisson));
        3f64.sqrt() / (4.0 * a) * (3.0 * young * self.iy + g * self.ix)
    }
}

/// Material and section constants of the beams, precomputed for the kernel.
#[derive(Clone, Copy, Debug)]
pub struct Material {
    pub young: f64,
    pub poisson: f64,
    /// Shear modulus G = Y/(2(1+ν)).
    pub shear: f64,
    pub section: Section,
    /// Yield stress σ_s, None for an elastic sheet.
    pub yield_stress: Option<f64>,
}

/// Stiffness scalars of one beam of length L (table 2.1 in closed form).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamStiffness {
    /// Axial Y A/L.
    pub axial: f64,
    /// Torsional G I_x/L.
    pub torsion: f64,
    /// Shear factor φ_z = 12 Y I_y/(A G L²) (out-of-plane bending).
    pub phi_z: f64,
    /// Shear factor φ_y = 12 Y I_z/(A G L²) (in-plane bending).
    pub phi_y: f64,
    /// Y I_y/(L (1+φ_z)).
    pub cy: f64,
    /// Y I_z/(L (1+φ_y)).
    pub cz: f64,
}

impl BeamStiffness {
    /// 2×2 end-rotation stiffness about y: cy [[4+φz, 2−φz], [2−φz, 4+φz]],
    /// returned as (diagonal, off-diagonal).
    pub fn bend_y(&self) -> (f64, f64) {
        (self.cy * (4.0 + self.phi_z), self.cy * (2.0 - self.phi_z))
    }
    /// 2×2 end-rotation stiffness about z, (diagonal, off-diagonal).
    pub fn bend_z(&self) -> (f64, f64) {
        (self.cz * (4.0 + self.phi_y), self.cz * (2.0 - self.phi_y))
    }
}

impl Material {
    pub fn new(young: f64, poisson: f64, section: Section, yield_stress: Option<f64>) -> Self {
        Material {
            young,
            poisson,
            shear: young / (2.0 * (1.0 + poisson)),
            section,
            yield_stress,
        }
    }

    /// Stiffness scalars for a beam of length `l`.
    #[inline(always)]
    pub fn stiffness(&self, l: f64) -> BeamStiffness {
        let s = &self.section;
        let il = 1.0 / l;
        let ag = s.area * self.shear;
        let phi_z = 12.0 * self.young * s.iy * il * il / ag;
        let phi_y = 12.0 * self.young * s.iz * il * il / ag;
        BeamStiffness {
            axial: self.young * s.area * il,
            torsion: self.shear * s.ix * il,
            phi_z,
            phi_y,
            cy: self.young * s.iy * il / (1.0 + phi_z),
            cz: self.young * s.iz * il / (1.0 + phi_y),
        }
    }

    /// Yield points of eq. 3.4 for the generalized forces
    /// `[axial force, torsion moment, bending moment about y, about z]`:
    /// F_s = σ_s A (= h a σ_s for the thesis section), M_xs = 0.58 σ_s I_x/h,
    /// M_ys = 2 σ_s I_y/h, M_zs = 2 σ_s I_z/w (w = a for the thesis section).
    /// Infinite for an elastic material.
    pub fn yield_points(&self) -> [f64; 4] {
        match self.yield_stress {
            None => [f64::INFINITY; 4],
            Some(sig) => {
                let s = &self.section;
                [
                    sig * s.area,
                    0.58 * sig * s.ix / s.thickness,
                    2.0 * sig * s.iy / s.thickness,
                    2.0 * sig * s.iz / s.width,
                ]
            }
        }
    }

    /// The 12×12 stiffness matrix of table 2.1 (Przemieniecki's 3D beam with
    /// shear deformation) for a beam of length `l`, DOF order
    /// `[u_x1 u_y1 u_z1 Θ_x1 Θ_y1 Θ_z1 u_x2 u_y2 u_z2 Θ_x2 Θ_y2 Θ_z2]`.
    /// The kernel does not multiply by this matrix (it uses the equivalent
    /// closed form on the co-rotated deformations); the tests check that the
    /// kernel's Hessian at rest equals it.
    pub fn table_2_1(&self, l: f64) -> [[f64; 12]; 12] {
        let s = &self.section;
        let (y, g) = (self.young, self.shear);
        let phy = 12.0 * y * s.iz / (s.area * g * l * l);
        let phz = 12.0 * y * s.iy / (s.area * g * l * l);
        let mut k = [[0.0; 12]; 12];
        let ea = y * s.area / l;
        let gj = g * s.ix / l;
        let z12 = 12.0 * y * s.iz / (l.powi(3) * (1.0 + phy));
        let z6 = 6.0 * y * s.iz / (l * l * (1.0 + phy));
        let z4 = (4.0 + phy) * y * s.iz / (l * (1.0 + phy));
        let z2 = (2.0 - phy) * y * s.iz / (l * (1.0 + phy));
        let y12 = 12.0 * y * s.iy / (l.powi(3) * (1.0 + phz));
        let y6 = 6.0 * y * s.iy / (l * l * (1.0 + phz));
        let y4 = (4.0 + phz) * y * s.iy / (l * (1.0 + phz));
        let y2 = (2.0 - phz) * y * s.iy / (l * (1.0 + phz));
        let mut set = |i: usize, j: usize, v: f64| {
            k[i][j] = v;
            k[j][i] = v;
        };
        set(0, 0, ea);
        set(0, 6, -ea);
        set(6, 6, ea);
        set(3, 3, gj);
        set(3, 9, -gj);
        set(9, 9, gj);
        // Bending in the x–y plane (about z).
        set(1, 1, z12);
        set(1, 5, z6);
        set(1, 7, -z12);
        set(1, 11, z6);
        set(5, 5, z4);
        set(5, 7, -z6);
        set(5, 11, z2);
        set(7, 7, z12);
        set(7, 11, -z6);
        set(11, 11, z4);
        // Bending in the x–z plane (about y).
        set(2, 2, y12);
        set(2, 4, -y6);
        set(2, 8, -y12);
        set(2, 10, -y6);
        set(4, 4, y4);
        set(4, 8, y6);
        set(4, 10, y2);
        set(8, 8, y12);
        set(8, 10, y6);
        set(10, 10, y4);
        k
    }
}
