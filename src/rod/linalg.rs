//! Linear algebra for the Newton solver: a symmetric band matrix with an
//! in-place Cholesky factorisation, plus "far" dense blocks (self-contact
//! couplings outside the band) handled by preconditioned conjugate gradients
//! with the banded Cholesky factor as preconditioner.

#![allow(clippy::needless_range_loop)]

/// Symmetric band matrix, lower band stored row by row:
/// entry `(i, j)`, `i − p ≤ j ≤ i`, is at `i·(p+1) + (j + p − i)`.
#[derive(Clone, Debug)]
pub struct Band {
    pub n: usize,
    pub p: usize,
    pub a: Vec<f64>,
}

impl Band {
    pub fn new(n: usize, p: usize) -> Self {
        Self {
            n,
            p,
            a: vec![0.0; n * (p + 1)],
        }
    }

    #[inline]
    fn idx(&self, i: usize, j: usize) -> usize {
        i * (self.p + 1) + (j + self.p - i)
    }

    /// Add `v` to entry `(i, j)` (and implicitly `(j, i)`); only the lower
    /// triangle is stored, so call it once per unordered pair with `i ≥ j`,
    /// or use [`Band::add_sym`] for full local blocks.
    #[inline]
    pub fn add_lower(&mut self, i: usize, j: usize, v: f64) {
        debug_assert!(i >= j && i - j <= self.p, "({i},{j}) outside band {}", self.p);
        let k = self.idx(i, j);
        self.a[k] += v;
    }

    /// Does the pair of dofs fit in the band?
    #[inline]
    pub fn fits(&self, i: usize, j: usize) -> bool {
        i.abs_diff(j) <= self.p
    }

    /// Add a full dense symmetric local block `h` (row-major, `dofs.len()²`).
    pub fn add_block(&mut self, dofs: &[usize], h: &[f64]) {
        let m = dofs.len();
        for r in 0..m {
            for c in 0..m {
                let (i, j) = (dofs[r], dofs[c]);
                if i >= j {
                    self.add_lower(i, j, h[r * m + c]);
                }
            }
        }
    }

    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        if i - j > self.p { 0.0 } else { self.a[self.idx(i, j)] }
    }

    pub fn max_diag(&self) -> f64 {
        (0..self.n).map(|i| self.a[self.idx(i, i)].abs()).fold(0.0, f64::max)
    }

    /// `y = A x`.
    pub fn matvec(&self, x: &[f64], y: &mut [f64]) {
        for v in y.iter_mut() {
            *v = 0.0;
        }
        for i in 0..self.n {
            let j0 = i.saturating_sub(self.p);
            for j in j0..=i {
                let v = self.a[self.idx(i, j)];
                y[i] += v * x[j];
                if j != i {
                    y[j] += v * x[i];
                }
            }
        }
    }

    /// Cholesky factor of `A + shift·I` (returns `None` if not positive
    /// definite). The factor `L` is stored in the same band layout.
    pub fn cholesky(&self, shift: f64) -> Option<Band> {
        let mut l = self.clone();
        let p = self.p;
        for i in 0..self.n {
            let j0 = i.saturating_sub(p);
            for j in j0..=i {
                let mut s = l.a[l.idx(i, j)];
                if i == j {
                    s += shift;
                }
                let k0 = j0.max(j.saturating_sub(p));
                for k in k0..j {
                    s -= l.a[l.idx(i, k)] * l.a[l.idx(j, k)];
                }
                if i == j {
                    if s <= 0.0 || !s.is_finite() {
                        return None;
                    }
                    let ii = l.idx(i, i);
                    l.a[ii] = s.sqrt();
                } else {
                    let ij = l.idx(i, j);
                    l.a[ij] = s / l.a[l.idx(j, j)];
                }
            }
        }
        Some(l)
    }

    /// Solve `L Lᵀ x = b` in place, `self` being a Cholesky factor.
    pub fn chol_solve(&self, b: &mut [f64]) {
        let p = self.p;
        for i in 0..self.n {
            let mut s = b[i];
            for k in i.saturating_sub(p)..i {
                s -= self.a[self.idx(i, k)] * b[k];
            }
            b[i] = s / self.a[self.idx(i, i)];
        }
        for i in (0..self.n).rev() {
            let mut s = b[i];
            for k in (i + 1)..(i + p + 1).min(self.n) {
                s -= self.a[self.idx(k, i)] * b[k];
            }
            b[i] = s / self.a[self.idx(i, i)];
        }
    }
}

/// A dense symmetric block coupling arbitrary dofs (outside the band).
#[derive(Clone, Debug)]
pub struct FarBlock {
    pub dofs: Vec<usize>,
    pub h: Vec<f64>,
}

/// Hessian = band part + far blocks.
#[derive(Clone, Debug)]
pub struct Hessian {
    pub band: Band,
    pub far: Vec<FarBlock>,
}

impl Hessian {
    pub fn new(n: usize, p: usize) -> Self {
        Self {
            band: Band::new(n, p),
            far: Vec::new(),
        }
    }

    /// Add a local block: into the band if all its dofs fit, else as a far block.
    pub fn add_block(&mut self, dofs: &[usize], h: &[f64]) {
        let lo = *dofs.iter().min().unwrap();
        let hi = *dofs.iter().max().unwrap();
        if hi - lo <= self.band.p {
            self.band.add_block(dofs, h);
        } else {
            self.far.push(FarBlock {
                dofs: dofs.to_vec(),
                h: h.to_vec(),
            });
        }
    }

    /// `y = (H + shift I) x`.
    pub fn matvec(&self, x: &[f64], y: &mut [f64], shift: f64) {
        self.band.matvec(x, y);
        for (yi, xi) in y.iter_mut().zip(x) {
            *yi += shift * xi;
        }
        for fb in &self.far {
            let m = fb.dofs.len();
            for r in 0..m {
                let mut s = 0.0;
                for c in 0..m {
                    s += fb.h[r * m + c] * x[fb.dofs[c]];
                }
                y[fb.dofs[r]] += s;
            }
        }
    }
}

/// Outcome of [`solve`].
#[derive(Debug)]
pub enum SolveOutcome {
    /// Solution found.
    Ok(Vec<f64>),
    /// The (shifted) band part is not positive definite.
    BandIndefinite,
    /// Negative curvature met in CG (far blocks make the matrix indefinite).
    NegativeCurvature,
}

/// Solve `(H + shift I) x = b`. Direct when there are no far blocks; else PCG
/// preconditioned by the Cholesky factor of the shifted band part.
pub fn solve(h: &Hessian, shift: f64, b: &[f64]) -> SolveOutcome {
    let Some(l) = h.band.cholesky(shift) else {
        return SolveOutcome::BandIndefinite;
    };
    let mut x = b.to_vec();
    l.chol_solve(&mut x);
    if h.far.is_empty() {
        return SolveOutcome::Ok(x);
    }
    // PCG from x0 = M⁻¹ b
    let n = b.len();
    let bnorm = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut ax = vec![0.0; n];
    h.matvec(&x, &mut ax, shift);
    let mut r: Vec<f64> = b.iter().zip(&ax).map(|(bi, ai)| bi - ai).collect();
    let mut z = r.clone();
    l.chol_solve(&mut z);
    let mut p = z.clone();
    let mut rz: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
    let mut ap = vec![0.0; n];
    for _ in 0..400 {
        let rn = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        if rn <= 1e-12 * bnorm {
            break;
        }
        h.matvec(&p, &mut ap, shift);
        let pap: f64 = p.iter().zip(&ap).map(|(a, b)| a * b).sum();
        if pap <= 0.0 {
            return SolveOutcome::NegativeCurvature;
        }
        let alpha = rz / pap;
        for i in 0..n {
            x[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
        }
        z.copy_from_slice(&r);
        l.chol_solve(&mut z);
        let rz_new: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        let beta = rz_new / rz;
        rz = rz_new;
        for i in 0..n {
            p[i] = z[i] + beta * p[i];
        }
    }
    SolveOutcome::Ok(x)
}

/// Smallest shift `σ ≥ 0` (within a factor 2) such that the band part of
/// `H + σI` is positive definite, and its factor. `σ = 0` if already PD.
pub fn pd_shift(h: &Hessian) -> (f64, Band) {
    if let Some(l) = h.band.cholesky(0.0) {
        return (0.0, l);
    }
    let scale = h.band.max_diag().max(1e-300);
    let mut s = 1e-15 * scale;
    loop {
        if let Some(l) = h.band.cholesky(s) {
            return (s, l);
        }
        s *= 2.0;
        assert!(s.is_finite() && s < 1e6 * scale, "no PD shift found");
    }
}

/// Eigenvector of the lowest eigenvalue of the band part by inverse
/// iteration with the factor `l` of `A + σI` (PD). Returns `(λ_min(A), v)`.
pub fn lowest_eigenpair(h: &Hessian, shift: f64, l: &Band, start: &[f64], iters: usize) -> (f64, Vec<f64>) {
    let n = start.len();
    let mut v = start.to_vec();
    let nv = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    v.iter_mut().for_each(|x| *x /= nv);
    let mut av = vec![0.0; n];
    let mut lam = 0.0;
    for _ in 0..iters {
        l.chol_solve(&mut v);
        let nv = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        v.iter_mut().for_each(|x| *x /= nv);
        h.band.matvec(&v, &mut av);
        lam = v.iter().zip(&av).map(|(a, b)| a * b).sum::<f64>();
    }
    let _ = shift;
    (lam, v)
}
