//! Bilaterally confined compressed sheet and the Yin-Yang transition
//! (Deboeuf, Protière & Katzav, Phys. Rev. Research 6, 013100 (2024)).
//!
//! A sheet of length `L0`, width `W`, bending modulus `B` (per unit width,
//! N·m, printed as "J" in the paper), is confined between walls a gap `h`
//! apart and its ends are brought to a distance `L = L0 − Δ`. `T` is the
//! tangential (compressive) force (N). `BW` has units N·m².
//!
//! Re-derived (linearised elastica, eq. 2, `BW y'''' = −T y''`):
//! * free segment between line contacts (`y = 0` to `y = h` over projected
//!   length `H`, `y' = y'' = 0` at both ends):
//!   `y = h[2πx/H − sin(2πx/H)]/(2π)` (5) with `T H² = (2π)² BW`;
//! * length balance — the printed eq. 3 (`Δ ≃ n∫y² dx`) is dimensionally
//!   wrong; the arc-length excess of the `2n` free segments is
//!   `Δ = 2n · ½∫_0^H y′² dx = n ∫_0^H y′² dx = 3 n h²/(2H)`
//!   (per segment `½∫y′² = 3h²/(4H)`), hence `H = 3nh²/(2Δ)` and
//!   `T(Δ) = (BW/h²) (4πΔ/(3hn))²` (6), exact within the linear theory;
//! * geometry `L0 − Δ = Σℓ + 2nH`; the longest contact `ℓ` buckles when
//!   `Tℓ² = (2π)²BW`, i.e. `ℓ = H`. With `L0 − Δ = m H`
//!   (`m = 2n+1` single contact, `4n+1` equal contacts, `4n` symmetric) the
//!   `n → n+1` threshold is **exactly** `Δ (L0 − Δ) = (3/2) n m h²`, i.e.
//!   `(Δ/L0)(1 − Δ/L0)(2/3)(h/L0)^{−2} = n m`, giving `n + 2n²`, `n + 4n²`
//!   (7) and `Δ/L0 = 6n²(h/L0)²` (8) after the paper's approximation
//!   `L0 − Δ ≈ L0` (drop the factor `1 − Δ/L0`). The corrected threshold is
//!   `Δ_n = (L0/2)[1 − sqrt(1 − 6 n m h²/L0²)]` (exists only while
//!   `6 n m h² ≤ L0²`);
//! * eq. 9 `n = ⌊sqrt(Δ L0/(6h²))⌋` counts completed transitions; the number
//!   of motifs is one more;
//! * at the symmetric threshold `H = L0/(4n)` and `T = 64π² n² BW/L0²`;
//!   for `n = 1` with zero-length contacts `T L² = (4π)² BW` (point → line
//!   contacts, text after eq. 4);
//! * energy scalings (11)–(14): `E_n ≈ BW (n²h/L0²)² L0/2`,
//!   `E_YY ≈ BW (L0/(n h²))² h/2`, `E_YY/E_n = (L0/h)⁵/n⁶`;
//!   `n_max = c_n (h/L0)^{−5/6}` (`c_n ≈ 0.3`, fit),
//!   `Δ_max/L0 = c_Δ (h/L0)^{1/3}`, `T_max = c_T BW/(L0^{1/3} h^{5/3})`
//!   (`c_T ≈ 37`, fit). Inserting (12)–(13) into (6) gives
//!   `c_T = (4π c_Δ /(3 c_n))²`, so `c_Δ = 3 c_n sqrt(c_T)/(4π) ≈ 0.436`
//!   (paper: 0.44), whereas eq. 8 would give `c_Δ = 6 c_n² = 0.54`.

use crate::theory::tables::{Row, render};
use std::f64::consts::PI;

/// Free-buckling force scale `T_L0 = BW/L0²` (4) (N; `bw` in N·m², m).
pub fn t_l0(bw: f64, l0: f64) -> f64 {
    bw / (l0 * l0)
}

/// Confined force scale `T_h = BW/h²` (10) (N).
pub fn t_h(bw: f64, h: f64) -> f64 {
    bw / (h * h)
}

/// Yin-Yang force scale `T_YY = BW/(L0^{1/3} h^{5/3})` (14) (N).
pub fn t_yinyang(bw: f64, l0: f64, h: f64) -> f64 {
    bw / (l0.cbrt() * h.powf(5.0 / 3.0))
}

/// Bending modulus per unit width `B = E t³/(12(1 − ν²))` (N·m), with `E` (Pa),
/// thickness `t` (m).
pub fn bending_modulus(young: f64, t: f64, nu: f64) -> f64 {
    young * t.powi(3) / (12.0 * (1.0 - nu * nu))
}

/// Free-segment profile `y(x)` (5) (m) for gap `h` and projected length `H`.
pub fn segment_profile(h: f64, big_h: f64, x: f64) -> f64 {
    let z = 2.0 * PI * x / big_h;
    h * (z - z.sin()) / (2.0 * PI)
}

/// Slope `y′(x) = (h/H)(1 − cos(2πx/H))` of the free segment (dimensionless).
pub fn segment_slope(h: f64, big_h: f64, x: f64) -> f64 {
    h / big_h * (1.0 - (2.0 * PI * x / big_h).cos())
}

/// Projected free-segment length `H = 3 n h²/(2Δ)` (m) from the corrected
/// length balance (see module docs).
pub fn segment_length(delta: f64, n: u32, h: f64) -> f64 {
    3.0 * n as f64 * h * h / (2.0 * delta)
}

/// Tangential force between snap-throughs, `T = (BW/h²)(4πΔ/(3hn))²` (6) (N).
pub fn tension(bw: f64, delta: f64, n: u32, h: f64) -> f64 {
    bw / (h * h) * (4.0 * PI * delta / (3.0 * h * n as f64)).powi(2)
}

/// Pattern of line contacts at the `n → n+1` transition (Fig. 4b–d).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactPattern {
    /// One line contact carries all contact length (lower bound of eq. 7).
    Single,
    /// `2n+1` contacts of equal length (upper bound of eq. 7).
    Equal,
    /// Perfectly periodic symmetric pattern (eq. 8).
    Symmetric,
}

impl ContactPattern {
    /// `m` in `L0 − Δ = m H` at the transition (longest contact `ℓ = H`).
    pub fn m(self, n: u32) -> f64 {
        let n = n as f64;
        match self {
            ContactPattern::Single => 2.0 * n + 1.0,
            ContactPattern::Equal => 4.0 * n + 1.0,
            ContactPattern::Symmetric => 4.0 * n,
        }
    }

    /// Paper's dimensionless threshold `(Δ/L0)(2/3)(h/L0)^{−2}`:
    /// `n + 2n²`, `n + 4n²`, or `4n²` (the last is eq. 8 rewritten).
    pub fn paper_bound(self, n: u32) -> f64 {
        n as f64 * self.m(n)
    }
}

/// Paper's approximate threshold `Δ_n` (m), eqs. 7–8 (`L0 − Δ ≈ L0`):
/// `Δ_n = (3/2) n m h²/L0`.
pub fn threshold_approx(n: u32, pattern: ContactPattern, h: f64, l0: f64) -> f64 {
    1.5 * n as f64 * pattern.m(n) * h * h / l0
}

/// Corrected threshold `Δ_n` (m): smaller root of `Δ(L0 − Δ) = (3/2) n m h²`.
/// `None` if no real root (`6 n m h² > L0²`).
pub fn threshold_exact(n: u32, pattern: ContactPattern, h: f64, l0: f64) -> Option<f64> {
    let c = 1.5 * n as f64 * pattern.m(n) * h * h;
    let disc = 1.0 - 4.0 * c / (l0 * l0);
    (disc >= 0.0).then(|| 0.5 * l0 * (1.0 - disc.sqrt()))
}

/// Number of motifs at compression `Δ` for the symmetric pattern: one more
/// than the completed transitions of eq. 9. `exact = false` uses eq. 9 as
/// printed (`L0 − Δ ≈ L0`), `exact = true` the corrected thresholds.
pub fn motif_count(delta: f64, h: f64, l0: f64, exact: bool) -> u32 {
    let done = if exact {
        (1..)
            .take_while(|&n| threshold_exact(n, ContactPattern::Symmetric, h, l0).is_some_and(|d| d <= delta))
            .count() as u32
    } else {
        (delta * l0 / (6.0 * h * h)).sqrt().floor() as u32
    };
    done + 1
}

/// Check of the transition geometry at a given threshold: returns
/// `(ℓ/H, Σℓ)` where `Σℓ = L0 − Δ − 2nH` and `ℓ` is the longest contact.
pub fn transition_geometry(n: u32, pattern: ContactPattern, delta: f64, h: f64, l0: f64) -> (f64, f64) {
    let big_h = segment_length(delta, n, h);
    let sum_l = l0 - delta - 2.0 * n as f64 * big_h;
    let longest = match pattern {
        ContactPattern::Single => sum_l,
        ContactPattern::Equal => sum_l / (2.0 * n as f64 + 1.0),
        ContactPattern::Symmetric => sum_l / (2.0 * n as f64),
    };
    (longest / big_h, sum_l)
}

/// Largest `n` (real) for which the corrected symmetric threshold exists:
/// `6 n (4n) h² ≤ L0²` ⇔ `n ≤ L0/(h sqrt 24)`. Beyond it the linear theory
/// (with the exact length balance) cannot host another motif at any `Δ`.
pub fn symmetric_n_limit(h: f64, l0: f64) -> f64 {
    l0 / (h * 24f64.sqrt())
}

/// `n_max = c_n (h/L0)^{−5/6}` (12), `c_n` fitted (paper: 0.3).
pub fn n_max(h_over_l0: f64, c_n: f64) -> f64 {
    c_n * h_over_l0.powf(-5.0 / 6.0)
}

/// `Δ_max/L0 = c_Δ (h/L0)^{1/3}` (13).
pub fn delta_max_over_l0(h_over_l0: f64, c_delta: f64) -> f64 {
    c_delta * h_over_l0.cbrt()
}

/// Prefactor `c_Δ` implied by `c_n` and `c_T` through eq. 6:
/// `c_Δ = 3 c_n sqrt(c_T)/(4π)`.
pub fn c_delta_from_force(c_n: f64, c_t: f64) -> f64 {
    3.0 * c_n * c_t.sqrt() / (4.0 * PI)
}

/// Prefactor `c_Δ = 6 c_n²` implied by `c_n` through the symmetric
/// threshold eq. 8.
pub fn c_delta_from_eq8(c_n: f64) -> f64 {
    6.0 * c_n * c_n
}

/// Energy ratio scaling `E_YY/E_n = (L0/h)⁵ / n⁶` (11), from
/// `E_n = BW(n²h/L0²)² L0/2` and `E_YY = BW(L0/(nh²))² h/2`.
pub fn energy_ratio(n: f64, h: f64, l0: f64) -> f64 {
    let e_n = (n * n * h / (l0 * l0)).powi(2) * l0 / 2.0;
    let e_yy = (l0 / (n * h * h)).powi(2) * h / 2.0;
    e_yy / e_n
}

/// Table I of the paper: `(E [GPa], t [µm], printed B [J])`.
pub const TABLE_I: [(f64, f64, f64); 7] = [
    (2.5, 60.0, 5e-5),
    (4.0, 75.0, 2e-4),
    (2.5, 90.0, 2e-4),
    (4.0, 100.0, 4e-4),
    (5.0, 120.0, 9e-4),
    (4.0, 125.0, 8e-4),
    (2.5, 340.0, 1e-2),
];

/// Comparison table.
pub fn table() -> String {
    let mut rows = Vec::new();
    for &(e, t, b) in TABLE_I.iter() {
        rows.push(Row::new(
            &format!("B (J) for E={e} GPa, t={t} um, nu=0.4"),
            bending_modulus(e * 1e9, t * 1e-6, 0.4),
            b,
            "table I (1 sig. fig.)",
        ));
    }
    rows.push(Row::new(
        "n_max at h/L0 = 10/100 (fig 3a)",
        n_max(0.1, 0.3),
        2.0,
        "eq 12, c=0.3",
    ));
    rows.push(Row::new(
        "n_max at h/L0 = 10/235 (fig 3b)",
        n_max(10.0 / 235.0, 0.3),
        4.0,
        "eq 12, c=0.3",
    ));
    rows.push(Row::new("n_max at h/L0 = 0.2", n_max(0.2, 0.3), 1.0, "text: reaches 1"));
    rows.push(Row::new(
        "c_Delta from c_n=0.3, c_T=37 via eq 6",
        c_delta_from_force(0.3, 37.0),
        0.44,
        "text",
    ));
    rows.push(Row::new(
        "c_Delta from c_n=0.3 via eq 8",
        c_delta_from_eq8(0.3),
        0.44,
        "inconsistent",
    ));
    let (h, l0) = (0.01, 0.235);
    rows.push(Row::ours_only(
        "n limit of exact eq 8, h/L0=10/235",
        symmetric_n_limit(h, l0),
        "L0/(h sqrt24)",
    ));
    for n in 1..=4 {
        let da = threshold_approx(n, ContactPattern::Symmetric, h, l0);
        let de = threshold_exact(n, ContactPattern::Symmetric, h, l0).unwrap_or(f64::NAN);
        rows.push(Row::new(
            &format!("Delta_{n} (mm), h=10mm L0=235mm exact vs eq 8"),
            de * 1e3,
            da * 1e3,
            "corrected vs paper",
        ));
    }
    render("Bilateral confinement / Yin-Yang (Deboeuf et al. 2024)", &rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::numerics::GaussLegendre;

    #[test]
    fn table_i_bending_moduli() {
        for &(e, t, b) in TABLE_I.iter() {
            let ours = bending_modulus(e * 1e9, t * 1e-6, 0.4);
            // table values are rounded to one significant figure
            assert!((ours / b - 1.0).abs() < 0.2, "E={e} t={t}: {ours} vs {b}");
        }
    }

    #[test]
    fn profile_satisfies_boundary_conditions_and_length_balance() {
        let (h, big_h) = (0.01, 0.03);
        assert!(segment_profile(h, big_h, 0.0).abs() < 1e-15);
        assert!((segment_profile(h, big_h, big_h) - h).abs() < 1e-15);
        assert!(segment_slope(h, big_h, 0.0).abs() < 1e-15);
        assert!(segment_slope(h, big_h, big_h).abs() < 1e-15);
        // linearised equation BW y'''' = −T y'' with T H² = (2π)² BW:
        // y'' = (2π h/H²) sin(2πx/H) ⇒ y'''' = −(2π/H)² y''
        // length excess per segment ½∫y′² = 3h²/(4H)
        let gl = GaussLegendre::new(30);
        let ex = gl.integrate(0.0, big_h, |x| 0.5 * segment_slope(h, big_h, x).powi(2));
        assert!((ex - 3.0 * h * h / (4.0 * big_h)).abs() < 1e-15);
        // Δ = 2n × excess reproduces H = 3nh²/(2Δ)
        let n = 3;
        let delta = 2.0 * n as f64 * ex;
        assert!((segment_length(delta, n, h) - big_h).abs() < 1e-14);
    }

    #[test]
    fn tension_consistent_with_segment_buckling() {
        let (bw, h, n, delta) = (8e-5, 0.01, 2, 0.004);
        let big_h = segment_length(delta, n, h);
        let t = tension(bw, delta, n, h);
        assert!((t * big_h * big_h / bw - 4.0 * PI * PI).abs() < 1e-10);
        // dimensional consistency: lengths ×λ, BW ×μ ⇒ T × μ/λ²
        let (lam, mu) = (3.7, 0.2);
        let t2 = tension(bw * mu, delta * lam, n, h * lam);
        assert!((t2 / t - mu / (lam * lam)).abs() < 1e-12);
        assert_eq!(
            motif_count(delta, h, 0.235, false),
            motif_count(delta * lam, h * lam, 0.235 * lam, false)
        );
    }

    #[test]
    fn thresholds_bounds_and_geometry() {
        let (h, l0): (f64, f64) = (0.01, 0.235);
        for n in 1..=4 {
            let f = 2.0 / 3.0 * (h / l0).powi(-2) / l0;
            let lo = threshold_approx(n, ContactPattern::Single, h, l0) * f;
            let hi = threshold_approx(n, ContactPattern::Equal, h, l0) * f;
            let sy = threshold_approx(n, ContactPattern::Symmetric, h, l0);
            let nf = n as f64;
            assert!((lo - (nf + 2.0 * nf * nf)).abs() < 1e-9);
            assert!((hi - (nf + 4.0 * nf * nf)).abs() < 1e-9);
            assert!((sy / l0 - 6.0 * nf * nf * (h / l0).powi(2)).abs() < 1e-12);
            assert!(lo <= sy * f && sy * f <= hi);
            // at the exact threshold the longest contact equals H
            for p in [ContactPattern::Single, ContactPattern::Equal, ContactPattern::Symmetric] {
                let d = threshold_exact(n, p, h, l0).unwrap();
                let (ratio, sum_l) = transition_geometry(n, p, d, h, l0);
                assert!((ratio - 1.0).abs() < 1e-9, "{p:?} n={n}: {ratio}");
                assert!(sum_l > 0.0);
                // approximate form is always below the exact one
                assert!(threshold_approx(n, p, h, l0) < d);
            }
            // symmetric threshold: H = L0/(4n) only in the approximate form,
            // T = 64π²n² BW/L0² there
            let da = threshold_approx(n, ContactPattern::Symmetric, h, l0);
            let t = tension(1.0, da, n, h);
            assert!((t * l0 * l0 / (64.0 * PI * PI * nf * nf) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn eq9_counts_transitions_not_motifs() {
        let (h, l0) = (0.01, 0.235);
        let d1 = threshold_approx(1, ContactPattern::Symmetric, h, l0);
        assert_eq!(motif_count(0.5 * d1, h, l0, false), 1);
        assert_eq!(motif_count(1.01 * d1, h, l0, false), 2);
        // exact thresholds come later, so the exact count can only be lower
        for k in 1..200 {
            let d = 0.3 * l0 * k as f64 / 200.0;
            assert!(motif_count(d, h, l0, true) <= motif_count(d, h, l0, false));
        }
        // large-n difference: for n = 4 the exact threshold is 29 % later
        let da = threshold_approx(4, ContactPattern::Symmetric, h, l0);
        let de = threshold_exact(4, ContactPattern::Symmetric, h, l0).unwrap();
        assert!(de / da > 1.25);
        // and beyond n = L0/(h sqrt 24) ≈ 4.8 no symmetric threshold exists
        assert!((symmetric_n_limit(h, l0) - l0 / (h * 24f64.sqrt())).abs() < 1e-12);
        assert!(threshold_exact(5, ContactPattern::Symmetric, h, l0).is_none());
        assert!(threshold_exact(4, ContactPattern::Symmetric, h, l0).is_some());
    }

    #[test]
    fn yin_yang_scalings_and_paper_numbers() {
        // E_YY/E_n = (L0/h)^5 / n^6 and n_max ∝ (h/L0)^(−5/6)
        let r = energy_ratio(2.0, 0.01, 0.1);
        assert!((r - 1e5 / 64.0).abs() < 1e-6 * r);
        // fig. 3: n_max = 2 (h/L0 = 0.1) and 4 (h/L0 = 10/235) with c = 0.3
        assert_eq!(n_max(0.1, 0.3).round(), 2.0);
        assert_eq!(n_max(10.0 / 235.0, 0.3).round(), 4.0);
        // "n_max reaches 1 for h/L0 ≥ 0.2"
        assert_eq!(n_max(0.2, 0.3).floor(), 1.0);
        // prefactor 0.44 follows from 0.3 and 37 via eq. 6
        assert!((c_delta_from_force(0.3, 37.0) - 0.44).abs() < 0.01);
        assert!((c_delta_from_eq8(0.3) - 0.44).abs() > 0.05);
        // T_max = c_T T_YY reproduced by eq. 6 at (n_max, Δ_max)
        let (bw, l0, h) = (1.6e-4, 0.235, 0.01);
        let cn = 0.3;
        let cd = c_delta_from_force(cn, 37.0);
        let n = n_max(h / l0, cn);
        let dmax = delta_max_over_l0(h / l0, cd) * l0;
        let t = bw / (h * h) * (4.0 * PI * dmax / (3.0 * h * n)).powi(2);
        assert!((t / t_yinyang(bw, l0, h) - 37.0).abs() < 1e-9);
        // ordering of force scales for small h/L0: T_L0 ≪ T_YY ≪ T_h
        assert!(t_l0(bw, l0) < t_yinyang(bw, l0, h) && t_yinyang(bw, l0, h) < t_h(bw, h));
    }
}
