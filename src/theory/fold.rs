//! Adhesive fold and scroll (Tallinen, thesis §5.1, eqs. 5.1–5.2).
//!
//! A square sheet of side `L`, bending stiffness `κ` (energy), adhesion
//! energy `W` per unit contact area (energy/length²). Energies are in units
//! of energy, lengths in units of length; the natural length is
//! `sqrt(κ/W)`.
//!
//! Re-derived equations:
//! * fold = elastic loop of length `l` plus an adhered double layer of
//!   area `L (L − l)/2`:
//!   `E_f(l) = a κ L / l − W L (L − l)/2` (5.1), `a` = elastic-loop constant;
//!   `dE_f/dl = 0` → `l* = sqrt(2 a κ / W)`;
//!   `E_f(l*) = L sqrt(2 a κ W) − W L²/2`, negative iff
//!   `L > L_f* = 2 sqrt(2 a κ / W) = 2 l*`.
//! * scroll of uniform radius `R`: `E_r(R) = κ L²/(2R²) − W L (L − 2πR)` (5.2);
//!   `dE_r/dR = 0` → `R* = (κ L/(2π W))^{1/3}`;
//!   `E_r(R*) = (3/2) κ L²/R*² − W L²`, negative iff `R*² > 3κ/(2W)`, i.e.
//!   `L > L_r* = 3π sqrt(3κ/(2W))`.
//! * ratio `L_r*/L_f* = 3π sqrt(3/2) / (2 sqrt(2a)) ≈ 0.953` for `a = 18.33`.
//! * fold and scroll energies are equal where
//!   `L sqrt(2aκW) − WL²/2 = (3/2)κL²/R*² − WL²`.

use crate::theory::elastic_loop;
use crate::theory::numerics;
use crate::theory::tables::{Row, render};
use std::f64::consts::PI;

/// Optimal fold of a sheet of side `L`.
#[derive(Clone, Debug)]
pub struct FoldMinimum {
    /// Optimal loop length `l* = sqrt(2aκ/W)` (length).
    pub loop_length: f64,
    /// Minimal fold energy `E_f(l*)` (energy).
    pub energy: f64,
}

/// Optimal scroll of a sheet of side `L`.
#[derive(Clone, Debug)]
pub struct ScrollMinimum {
    /// Optimal radius `R* = (κL/(2πW))^{1/3}` (length).
    pub radius: f64,
    /// Minimal scroll energy `E_r(R*)` (energy).
    pub energy: f64,
}

/// Fold energy `E_f(l) = aκL/l − WL(L−l)/2` (energy).
/// `a`: loop constant (dimensionless), `kappa`: bending stiffness (energy),
/// `w`: adhesion energy per area, `side`: sheet side `L`, `l`: loop length.
pub fn fold_energy(a: f64, kappa: f64, w: f64, side: f64, l: f64) -> f64 {
    a * kappa * side / l - w * side * (side - l) / 2.0
}

/// Analytic fold minimum (see module docs).
pub fn fold_minimum(a: f64, kappa: f64, w: f64, side: f64) -> FoldMinimum {
    let l = (2.0 * a * kappa / w).sqrt();
    FoldMinimum {
        loop_length: l,
        energy: fold_energy(a, kappa, w, side, l),
    }
}

/// Critical fold size `L_f* = 2 sqrt(2aκ/W)` (length).
pub fn fold_critical_size(a: f64, kappa: f64, w: f64) -> f64 {
    2.0 * (2.0 * a * kappa / w).sqrt()
}

/// Scroll energy `E_r(R) = κL²/(2R²) − WL(L − 2πR)` (energy).
pub fn scroll_energy(kappa: f64, w: f64, side: f64, r: f64) -> f64 {
    kappa * side * side / (2.0 * r * r) - w * side * (side - 2.0 * PI * r)
}

/// Analytic scroll minimum (see module docs).
pub fn scroll_minimum(kappa: f64, w: f64, side: f64) -> ScrollMinimum {
    let r = (kappa * side / (2.0 * PI * w)).cbrt();
    ScrollMinimum {
        radius: r,
        energy: scroll_energy(kappa, w, side, r),
    }
}

/// Critical scroll size `L_r* = 3π sqrt(3κ/(2W))` (length).
pub fn scroll_critical_size(kappa: f64, w: f64) -> f64 {
    3.0 * PI * (1.5 * kappa / w).sqrt()
}

/// Numerical cross-check: minimise `E_f(l)` over `0 < l < L` by Brent's
/// method and find the size where the minimum crosses zero by Brent root
/// finding. Returns `(l*, L_f*)` for the given `a, κ, W` (side used for
/// the `l*` search: `side`).
pub fn fold_numeric(a: f64, kappa: f64, w: f64, side: f64) -> (f64, f64) {
    let lmin = |s: f64| numerics::minimize_brent(&|l| fold_energy(a, kappa, w, s, l), 1e-6 * s, s, 1e-12 * s);
    let l_star = lmin(side).0;
    let scale = (kappa / w).sqrt();
    // min over l of E_f(l; L): for very small L the minimiser sits at l → L.
    let crit = numerics::brent(&|s: f64| lmin(s).1, 3.0 * scale, 100.0 * scale, 1e-12 * scale)
        .expect("fold energy minimum changes sign");
    (l_star, crit)
}

/// Numerical cross-check for the scroll: `(R*, L_r*)` by Brent minimisation
/// over `0 < R < L/(2π)` and root finding in `L`.
pub fn scroll_numeric(kappa: f64, w: f64, side: f64) -> (f64, f64) {
    let rmin =
        |s: f64| numerics::minimize_brent(&|r| scroll_energy(kappa, w, s, r), 1e-6 * s, s / (2.0 * PI), 1e-12 * s);
    let r_star = rmin(side).0;
    let scale = (kappa / w).sqrt();
    let crit = numerics::brent(&|s: f64| rmin(s).1, 3.0 * scale, 100.0 * scale, 1e-12 * scale)
        .expect("scroll energy minimum changes sign");
    (r_star, crit)
}

/// Size `L` (length) above which the optimal scroll has lower energy than
/// the optimal fold. With `L̃ = L/sqrt(κ/W)`,
/// `(E_f(l*) − E_r(R*))/(W L sqrt(κ/W)) = sqrt(2a) + L̃/2 − (3/2)(2π)^{2/3} L̃^{1/3}`;
/// this has two positive roots and the larger one is returned (≈ 9.6 for
/// `a = 18.33`, below both `L_r*` and `L_f*`, so wherever either state is
/// stable the scroll is the lower one).
pub fn fold_scroll_crossover(a: f64, kappa: f64, w: f64) -> f64 {
    let scale = (kappa / w).sqrt();
    let f = |lt: f64| (2.0 * a).sqrt() + lt / 2.0 - 1.5 * (2.0 * PI).powf(2.0 / 3.0) * lt.cbrt();
    let roots: Vec<f64> = numerics::scan_brackets(&f, 0.5, 400.0, 4000)
        .into_iter()
        .filter_map(|(x0, x1)| numerics::brent(&f, x0, x1, 1e-13))
        .collect();
    roots.last().copied().unwrap_or(f64::NAN) * scale
}

/// Physical examples quoted in thesis §5.3, in SI units.
#[derive(Clone, Debug)]
pub struct ThesisExamples {
    /// Graphene adhesion from 52 meV/atom and 1/(area per atom) (J/m²).
    pub graphene_w: f64,
    /// Graphene `L_f*` (m) with κ = 1 eV, W = 0.3 J/m².
    pub graphene_l_star: f64,
    /// Graphene optimal loop length `l*` (m).
    pub graphene_loop: f64,
    /// Graphene sheet size (m) with `W L²/κ = 10⁴`.
    pub graphene_l_1e4: f64,
    /// `L/L_f*` at `W L²/κ = 10⁴` (thesis: "L ≈ 8 L*").
    pub ratio_l_over_lstar_1e4: f64,
    /// Biomembrane `L_f*` (m) for κ = 0.3 eV and W = 1e-6 J/m².
    pub bio_l_star_low: f64,
    /// Biomembrane `L_f*` (m) for κ = 0.6 eV and W = 1e-6 J/m².
    pub bio_l_star_high: f64,
}

/// Evaluate the §5.3 examples with our loop constant `a`.
pub fn thesis_examples(a: f64) -> ThesisExamples {
    let ev = 1.602_176_634e-19;
    // graphene: C–C bond 0.142 nm, area per atom = 3√3 d²/4
    let d = 0.142e-9;
    let area_per_atom = 3.0 * 3f64.sqrt() * d * d / 4.0;
    let graphene_w = 52e-3 * ev / area_per_atom;
    let kappa = ev;
    let w = 0.3;
    ThesisExamples {
        graphene_w,
        graphene_l_star: fold_critical_size(a, kappa, w),
        graphene_loop: fold_minimum(a, kappa, w, 1.0).loop_length,
        graphene_l_1e4: (1e4 * kappa / w).sqrt(),
        ratio_l_over_lstar_1e4: 100.0 / fold_critical_size(a, 1.0, 1.0),
        bio_l_star_low: fold_critical_size(a, 0.3 * ev, 1e-6),
        bio_l_star_high: fold_critical_size(a, 0.6 * ev, 1e-6),
    }
}

/// Comparison table (lengths in units of `sqrt(κ/W)` unless SI is stated).
pub fn table() -> String {
    let a = elastic_loop::solve().a;
    let lf = fold_critical_size(a, 1.0, 1.0);
    let lr = scroll_critical_size(1.0, 1.0);
    let (l_num, lf_num) = fold_numeric(a, 1.0, 1.0, 50.0);
    let (r_num, lr_num) = scroll_numeric(1.0, 1.0, 50.0);
    let ex = thesis_examples(a);
    let rows = vec![
        Row::new("loop constant a (from elastic_loop)", a, 18.33, "eq. 2.21"),
        Row::ours_only("l* / sqrt(k/W)  = sqrt(2a)", (2.0 * a).sqrt(), "optimal loop"),
        Row::ours_only("l*, numeric minimisation (L = 50)", l_num, "check"),
        Row::ours_only("L_f* / sqrt(k/W) = 2 sqrt(2a)", lf, "fold threshold"),
        Row::ours_only("L_f*, numeric (root of min E_f)", lf_num, "check"),
        Row::ours_only("L_r* / sqrt(k/W) = 3 pi sqrt(3/2)", lr, "scroll threshold"),
        Row::ours_only("L_r*, numeric", lr_num, "check"),
        Row::ours_only("R*(L=50) / sqrt(k/W), numeric", r_num, "check"),
        Row::ours_only("L_r* / L_f*", lr / lf, "thesis: 'almost equal'"),
        Row::ours_only(
            "L where E_r(R*) = E_f(l*)",
            fold_scroll_crossover(a, 1.0, 1.0),
            "scroll lower above",
        ),
        Row::ours_only(
            "E_f(l*)/k at WL^2/k = 1e4",
            fold_minimum(a, 1.0, 1.0, 100.0).energy,
            "fig 5.3D segment",
        ),
        Row::ours_only(
            "E_r(R*)/k at WL^2/k = 1e4",
            scroll_minimum(1.0, 1.0, 100.0).energy,
            "fig 5.3D segment",
        ),
        Row::new("graphene W from 52 meV/atom (J/m^2)", ex.graphene_w, 0.3, "§5.3"),
        Row::new(
            "graphene L* (nm), k=1 eV, W=0.3",
            ex.graphene_l_star * 1e9,
            8.0,
            "§5.3 'L* ≈ 8 nm'",
        ),
        Row::new("graphene loop l* (nm)", ex.graphene_loop * 1e9, 4.0, "§5.3 'l ≈ 4 nm'"),
        Row::new(
            "graphene L at WL^2/k=1e4 (nm)",
            ex.graphene_l_1e4 * 1e9,
            100.0,
            "§5.3 'L ≈ 100 nm'",
        ),
        Row::new(
            "L/L* at WL^2/k = 1e4",
            ex.ratio_l_over_lstar_1e4,
            8.0,
            "§5.1 'L ≈ 8 L*'",
        ),
        Row::new(
            "bio L* (um), k=0.3 eV, W=1e-6",
            ex.bio_l_star_low * 1e6,
            3.0,
            "§5.3 '3-4 um'",
        ),
        Row::new(
            "bio L* (um), k=0.6 eV, W=1e-6",
            ex.bio_l_star_high * 1e6,
            4.0,
            "§5.3 '3-4 um'",
        ),
    ];
    render("Adhesive fold / scroll (thesis §5.1, §5.3)", &rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_thresholds() {
        let a = elastic_loop::solve().a;
        let lf = fold_critical_size(a, 1.0, 1.0);
        assert!((lf - 2.0 * (2.0 * 18.33f64).sqrt()).abs() < 2e-3);
        // at L = L_f* the minimal fold energy vanishes; below it is positive
        assert!(fold_minimum(a, 1.0, 1.0, lf).energy.abs() < 1e-10);
        assert!(fold_minimum(a, 1.0, 1.0, 0.9 * lf).energy > 0.0);
        assert!(fold_minimum(a, 1.0, 1.0, 1.1 * lf).energy < 0.0);
        let lr = scroll_critical_size(1.0, 1.0);
        assert!(scroll_minimum(1.0, 1.0, lr).energy.abs() < 1e-10);
        // 'almost equal' thresholds
        assert!((lr / lf - 0.953).abs() < 2e-3, "{}", lr / lf);
    }

    #[test]
    fn numeric_minimisation_agrees() {
        let a = elastic_loop::solve().a;
        let (l, lf) = fold_numeric(a, 2.0, 0.5, 300.0);
        assert!((l - (2.0 * a * 2.0 / 0.5).sqrt()).abs() < 1e-6 * l);
        assert!((lf - fold_critical_size(a, 2.0, 0.5)).abs() < 1e-6 * lf);
        let (r, lr) = scroll_numeric(2.0, 0.5, 300.0);
        assert!((r - scroll_minimum(2.0, 0.5, 300.0).radius).abs() < 1e-6 * r);
        assert!((lr - scroll_critical_size(2.0, 0.5)).abs() < 1e-6 * lr);
    }

    #[test]
    fn thesis_physical_examples() {
        let a = elastic_loop::solve().a;
        let ex = thesis_examples(a);
        assert!((ex.graphene_w - 0.3).abs() < 0.03, "{}", ex.graphene_w);
        // "L* ≈ 8 nm", "l ≈ 4 nm": we get 8.9 nm and 4.4 nm (rounded text)
        assert!((ex.graphene_l_star * 1e9 - 8.0).abs() < 1.0);
        assert!((ex.graphene_loop * 1e9 - 4.0).abs() < 0.5);
        assert!((ex.ratio_l_over_lstar_1e4 - 8.0).abs() < 0.5);
        // "L* ≈ 3–4 µm"
        assert!(ex.bio_l_star_low > 2.5e-6 && ex.bio_l_star_high < 4.0e-6);
    }

    #[test]
    fn scroll_beats_fold_wherever_either_is_stable() {
        let a = elastic_loop::solve().a;
        let lc = fold_scroll_crossover(a, 1.0, 1.0);
        assert!(lc < scroll_critical_size(1.0, 1.0));
        // brute-force check of the sign on both sides of the crossover
        for lt in [lc * 1.01, 12.0, 30.0, 100.0, 1000.0] {
            let ef = fold_minimum(a, 1.0, 1.0, lt).energy;
            let er = scroll_minimum(1.0, 1.0, lt).energy;
            assert!(er < ef, "L={lt}: E_r={er} E_f={ef}");
        }
        let lt = lc * 0.99;
        assert!(scroll_minimum(1.0, 1.0, lt).energy > fold_minimum(a, 1.0, 1.0, lt).energy);
    }

    #[test]
    fn dimensional_scaling() {
        // E_f is homogeneous: scaling κ→μκ, W→μW leaves lengths unchanged;
        // scaling lengths by s with κ fixed requires W → W/s².
        let a = 18.33;
        let e1 = fold_minimum(a, 1.0, 1.0, 30.0).energy;
        let e2 = fold_minimum(a, 3.0, 3.0, 30.0).energy;
        assert!((e2 - 3.0 * e1).abs() < 1e-9 * e1.abs());
        let e3 = fold_minimum(a, 1.0, 1.0 / 4.0, 60.0).energy;
        assert!((e3 - e1).abs() < 1e-9 * e1.abs());
    }
}
