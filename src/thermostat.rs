//! Langevin heat bath (thesis §3.4, eqs. 3.11–3.12).
//!
//! The friction −γ m v of the integrator's O-substeps is complemented by a
//! random force of variance 2γ k_BT m/Δt, integrated exactly over each
//! half step: v ← c v + √((1 − c²) k_BT/m) ξ with c = e^{−γΔt/2}
//! (the Ornstein–Uhlenbeck step of the OBABO splitting). ξ has zero mean
//! and unit variance: Gaussian (Box–Muller) or, as the thesis allows,
//! uniform on [−√3, √3].
//!
//! Random numbers are counter-based: ξ for (seed, step, half step, node,
//! component) is a hash of those numbers, so the noise does not depend on
//! the thread count or the evaluation order, and a resumed run continues
//! the same stream without storing any generator state.

use crate::lattice::splitmix64;

#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Thermostat {
    /// k_B T at step 0 (J).
    pub kt_start: f64,
    /// k_B T at `ramp_steps` and after (J); linear in between.
    pub kt_end: f64,
    pub ramp_steps: u64,
    pub seed: u64,
    /// Uniform instead of Gaussian noise.
    pub uniform: bool,
}

impl Thermostat {
    /// k_B T (J) during the step that starts at `step`.
    pub fn kt(&self, step: u64) -> f64 {
        if self.ramp_steps == 0 || step >= self.ramp_steps {
            return if step >= self.ramp_steps {
                self.kt_end
            } else {
                self.kt_start
            };
        }
        let s = step as f64 / self.ramp_steps as f64;
        self.kt_start + (self.kt_end - self.kt_start) * s
    }

    /// Stream key of the O-substep `half` (0: opening, 1: closing) of the
    /// step that starts at `step`.
    #[inline]
    pub fn key(&self, step: u64, half: u64) -> u64 {
        splitmix64(splitmix64(self.seed ^ 0x7EED_5EED) ^ (step.wrapping_mul(2).wrapping_add(half)))
    }

    /// Three unit-variance random numbers for `node` under stream `key`.
    #[inline]
    pub fn xi(&self, key: u64, node: usize) -> [f64; 3] {
        let h0 = splitmix64(key ^ (node as u64).wrapping_mul(0xA24B_AED4_963E_E407));
        let h1 = splitmix64(h0);
        let h2 = splitmix64(h1);
        let u = |h: u64| (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        if self.uniform {
            let s = 3f64.sqrt();
            [
                (2.0 * u(h0) - 1.0) * s,
                (2.0 * u(h1) - 1.0) * s,
                (2.0 * u(h2) - 1.0) * s,
            ]
        } else {
            let h3 = splitmix64(h2);
            // Box–Muller on (h0, h1) and (h2, h3); u in (0, 1] for the log.
            let r1 = (-2.0 * (1.0 - u(h0)).ln()).sqrt();
            let r2 = (-2.0 * (1.0 - u(h2)).ln()).sqrt();
            let (s1, c1) = (std::f64::consts::TAU * u(h1)).sin_cos();
            let c2 = (std::f64::consts::TAU * u(h3)).cos();
            [r1 * c1, r1 * s1, r2 * c2]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moments(t: &Thermostat) -> (f64, f64, f64) {
        let n = 200_000;
        let (mut m1, mut m2, mut m4) = (0.0, 0.0, 0.0);
        let key = t.key(17, 1);
        for i in 0..n {
            for x in t.xi(key, i) {
                m1 += x;
                m2 += x * x;
                m4 += x * x * x * x;
            }
        }
        let k = 3.0 * n as f64;
        (m1 / k, m2 / k, m4 / k)
    }

    #[test]
    fn noise_has_zero_mean_unit_variance_and_the_right_shape() {
        let g = Thermostat {
            kt_start: 1.0,
            kt_end: 1.0,
            ramp_steps: 0,
            seed: 3,
            uniform: false,
        };
        let (m1, m2, m4) = moments(&g);
        assert!(
            m1.abs() < 0.01 && (m2 - 1.0).abs() < 0.01,
            "gaussian: mean {m1}, variance {m2}"
        );
        assert!((m4 - 3.0).abs() < 0.06, "gaussian kurtosis {m4}");
        let u = Thermostat { uniform: true, ..g };
        let (m1, m2, m4) = moments(&u);
        assert!(
            m1.abs() < 0.01 && (m2 - 1.0).abs() < 0.01,
            "uniform: mean {m1}, variance {m2}"
        );
        assert!((m4 - 1.8).abs() < 0.03, "uniform kurtosis {m4}");
    }

    #[test]
    fn streams_differ_by_seed_step_half_and_node_and_ramps_are_linear() {
        let t = Thermostat {
            kt_start: 1.0,
            kt_end: 3.0,
            ramp_steps: 100,
            seed: 1,
            uniform: false,
        };
        let a = t.xi(t.key(5, 0), 9);
        assert_ne!(a, t.xi(t.key(5, 1), 9));
        assert_ne!(a, t.xi(t.key(6, 0), 9));
        assert_ne!(a, t.xi(t.key(5, 0), 10));
        assert_ne!(
            a,
            Thermostat { seed: 2, ..t }.xi(Thermostat { seed: 2, ..t }.key(5, 0), 9)
        );
        assert_eq!(a, t.xi(t.key(5, 0), 9));
        assert_eq!(t.kt(0), 1.0);
        assert!((t.kt(50) - 2.0).abs() < 1e-15);
        assert_eq!(t.kt(100), 3.0);
        assert_eq!(t.kt(1000), 3.0);
    }
}
