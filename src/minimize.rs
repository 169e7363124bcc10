//! Energy minimisation by FIRE (Bitzek et al., PRL 97, 170201, 2006):
//! damped dynamics that mixes the velocity toward the force direction and
//! adapts its time step. Used by the continuum-constant tests and, later,
//! by quasi-static loading.

use glam::DVec3;

/// FIRE parameters (the published defaults).
#[derive(Clone, Copy, Debug)]
pub struct Fire {
    /// Initial time step, in the units of the force closure (unit masses).
    pub dt: f64,
    pub dt_max: f64,
    /// Stop when the largest force component is below this.
    pub f_tol: f64,
    pub max_iter: usize,
}

#[derive(Clone, Copy, Debug)]
pub struct FireResult {
    pub iterations: usize,
    pub max_force: f64,
    pub energy: f64,
    pub converged: bool,
}

/// Minimise the energy returned by `force(x, f)` (which must *set* `f` to
/// −∇E and return E) over the degrees of freedom where `mask` is 1.
pub fn fire(
    x: &mut [DVec3],
    mask: &[DVec3],
    p: Fire,
    mut force: impl FnMut(&[DVec3], &mut [DVec3]) -> f64,
) -> FireResult {
    let n = x.len();
    let mut v = vec![DVec3::ZERO; n];
    let mut f = vec![DVec3::ZERO; n];
    let (n_min, f_inc, f_dec, a_start, f_a) = (5, 1.1, 0.5, 0.1, 0.99);
    let mut dt = p.dt;
    let mut alpha = a_start;
    let mut since_neg = 0;
    let mut e = force(x, &mut f);
    for (fi, m) in f.iter_mut().zip(mask) {
        *fi *= *m;
    }
    for it in 0..p.max_iter {
        let fmax = f.iter().map(|v| v.abs().max_element()).fold(0.0, f64::max);
        if fmax < p.f_tol {
            return FireResult {
                iterations: it,
                max_force: fmax,
                energy: e,
                converged: true,
            };
        }
        let power: f64 = f.iter().zip(&v).map(|(a, b)| a.dot(*b)).sum();
        if power > 0.0 {
            let vn = v.iter().map(|v| v.length_squared()).sum::<f64>().sqrt();
            let fn_ = f.iter().map(|v| v.length_squared()).sum::<f64>().sqrt();
            for (vi, fi) in v.iter_mut().zip(&f) {
                *vi = *vi * (1.0 - alpha) + *fi * (alpha * vn / fn_.max(1e-300));
            }
            since_neg += 1;
            if since_neg > n_min {
                dt = (dt * f_inc).min(p.dt_max);
                alpha *= f_a;
            }
        } else {
            since_neg = 0;
            dt *= f_dec;
            alpha = a_start;
            v.iter_mut().for_each(|vi| *vi = DVec3::ZERO);
        }
        // Semi-implicit Euler (unit masses).
        for ((xi, vi), fi) in x.iter_mut().zip(v.iter_mut()).zip(&f) {
            *vi += *fi * dt;
            *xi += *vi * dt;
        }
        e = force(x, &mut f);
        for ((fi, m), vi) in f.iter_mut().zip(mask).zip(v.iter_mut()) {
            *fi *= *m;
            *vi *= *m;
        }
    }
    let fmax = f.iter().map(|v| v.abs().max_element()).fold(0.0, f64::max);
    FireResult {
        iterations: p.max_iter,
        max_force: fmax,
        energy: e,
        converged: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn fire_finds_the_minimum_of_a_quadratic_bowl() {
        let c = DVec3::new(1.0, -2.0, 0.5);
        let mut x = vec![DVec3::ZERO; 3];
        let mask = vec![DVec3::ONE, DVec3::ONE, DVec3::new(1.0, 0.0, 1.0)];
        let r = fire(
            &mut x,
            &mask,
            Fire {
                dt: 0.05,
                dt_max: 0.5,
                f_tol: 1e-10,
                max_iter: 10_000,
            },
            |x, f| {
                let mut e = 0.0;
                for (i, (xi, fi)) in x.iter().zip(f.iter_mut()).enumerate() {
                    let k = 1.0 + i as f64;
                    *fi = -(*xi - c) * k;
                    e += 0.5 * k * (*xi - c).length_squared();
                }
                e
            },
        );
        assert!(r.converged);
        assert!((x[0] - c).length() < 1e-9);
        assert_eq!(x[2].y, 0.0, "masked degree of freedom moved");
    }
}
