//! Distribution fits, histograms and least-squares line fits (thesis
//! §4.2–4.4).
//!
//! * Lognormal, eq. 4.2: `N(x) = exp(−(ln x − μ)²/(2σ²)) / (x σ √(2π))`;
//!   `μ` and `σ` are the mean and standard deviation of `ln x` (the thesis
//!   calls `μ` "the mean of the distribution"; it is the mean of `ln x`,
//!   consistent with its values `μ ≈ −2.9` for `x ≈ 0.05`). Maximum
//!   likelihood: `μ̂ = mean(ln x)`, `σ̂² = mean((ln x − μ̂)²)` (the MLE, with
//!   `1/n`); standard errors `σ̂/√n` and `σ̂/√(2n)`.
//! * Gamma, eq. 4.4: `N(x) = x^(a−1) e^(−x/b) / (b^a Γ(a))`, shape `a`,
//!   scale `b` (mean `a b`). Maximum likelihood: `b = mean(x)/a` and `a`
//!   solves `ln a − ψ(a) = ln mean(x) − mean(ln x)`, by Newton's method on
//!   the digamma equation from Minka's starting value. Standard errors from
//!   the inverse Fisher information: `Var a = a / (n (a ψ'(a) − 1))`,
//!   `Var b = b² ψ'(a) / (n (a ψ'(a) − 1))`.
//! * Own implementations of `ln Γ`, digamma `ψ` and trigamma `ψ'`
//!   (recurrence + asymptotic series, ~1e-13 relative accuracy).
//! * Line fits: ordinary least squares with standard errors
//!   `se(slope) = s/√Sxx`, `s² = SSR/(n−2)`; [`power_law_fit`] fits
//!   `ln y = ln c + p ln x` (e.g. `E ~ R^(−2.83)`, fig. 4.6b; `φ_A ~ ε^(−5/4)`);
//!   [`fractal_dimension`] turns the exponent of `R ~ L^(2/D)` (§4.4)
//!   into `D`.

use std::f64::consts::PI;
use std::fmt;

/// Why a fit could not be made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FitError {
    /// Not enough (usable) samples or points.
    TooFewSamples,
    /// A sample that must be positive (and finite) is not.
    NonPositiveSample,
    /// All samples (or all abscissae) are equal, the parameters are
    /// undetermined.
    Degenerate,
    /// The Newton iteration did not converge.
    NoConvergence,
}

impl fmt::Display for FitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            FitError::TooFewSamples => "too few samples",
            FitError::NonPositiveSample => "sample not positive and finite",
            FitError::Degenerate => "degenerate samples (all equal)",
            FitError::NoConvergence => "iteration did not converge",
        };
        f.write_str(s)
    }
}

impl std::error::Error for FitError {}

/// `ln |Γ(x)|` for real `x` (poles at non-positive integers give `+∞`).
pub fn ln_gamma(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x <= 0.0 && x == x.floor() {
        return f64::INFINITY;
    }
    if x < 0.5 {
        // reflection: Γ(x) Γ(1 − x) = π / sin(πx)
        return (PI / (PI * x).sin().abs()).ln() - ln_gamma(1.0 - x);
    }
    let mut x = x;
    let mut shift = 0.0;
    while x < 10.0 {
        shift += x.ln();
        x += 1.0;
    }
    let z = 1.0 / (x * x);
    let series = (1.0 / 12.0 + z * (-1.0 / 360.0 + z * (1.0 / 1260.0 + z * (-1.0 / 1680.0 + z * (1.0 / 1188.0))))) / x;
    (x - 0.5) * x.ln() - x + 0.5 * (2.0 * PI).ln() + series - shift
}

/// Digamma `ψ(x) = d ln Γ(x) / dx`.
pub fn digamma(x: f64) -> f64 {
    if x.is_nan() || (x <= 0.0 && x == x.floor()) {
        return f64::NAN;
    }
    if x < 0.0 {
        // ψ(1 − x) − ψ(x) = π cot(πx)
        return digamma(1.0 - x) - PI / (PI * x).tan();
    }
    let mut x = x;
    let mut acc = 0.0;
    while x < 10.0 {
        acc -= 1.0 / x;
        x += 1.0;
    }
    let z = 1.0 / (x * x);
    let series = z * (1.0 / 12.0 - z * (1.0 / 120.0 - z * (1.0 / 252.0 - z * (1.0 / 240.0 - z * (1.0 / 132.0)))));
    acc + x.ln() - 0.5 / x - series
}

/// Trigamma `ψ'(x) = d² ln Γ(x) / dx²`.
pub fn trigamma(x: f64) -> f64 {
    if x.is_nan() || (x <= 0.0 && x == x.floor()) {
        return f64::NAN;
    }
    if x < 0.0 {
        // ψ'(1 − x) + ψ'(x) = π² / sin²(πx)
        let s = (PI * x).sin();
        return PI * PI / (s * s) - trigamma(1.0 - x);
    }
    let mut x = x;
    let mut acc = 0.0;
    while x < 10.0 {
        acc += 1.0 / (x * x);
        x += 1.0;
    }
    let z = 1.0 / (x * x);
    // 1/x + 1/(2x²) + Σ B_2k / x^(2k+1)
    let series = (1.0 / 6.0 - z * (1.0 / 30.0 - z * (1.0 / 42.0 - z * (1.0 / 30.0 - z * (5.0 / 66.0))))) * z / x;
    acc + 1.0 / x + 0.5 * z + series
}

/// `ln x − ψ(x)` for `x > 0`, computed without the cancellation of the
/// direct difference (it behaves as `1/(2x)` for large `x`).
fn ln_minus_digamma(x: f64) -> f64 {
    let mut x0 = x;
    let mut acc = 0.0;
    while x0 < 10.0 {
        // ψ(x) = ψ(x + 1) − 1/x
        acc += 1.0 / x0;
        x0 += 1.0;
    }
    let z = 1.0 / (x0 * x0);
    let series = z * (1.0 / 12.0 - z * (1.0 / 120.0 - z * (1.0 / 252.0 - z * (1.0 / 240.0 - z * (1.0 / 132.0)))));
    // ln x − ψ(x) = ln(x / x0) + [ln x0 − ψ(x0)] + Σ 1/(x + k)
    (x / x0).ln() + 0.5 / x0 + series + acc
}

/// `ψ'(x) − 1/x` for `x > 0` without cancellation (≈ `1/(2x²)` for large
/// `x`).
fn trigamma_minus_inv(x: f64) -> f64 {
    let mut x0 = x;
    let mut acc = 0.0;
    while x0 < 10.0 {
        acc += 1.0 / (x0 * x0);
        x0 += 1.0;
    }
    let z = 1.0 / (x0 * x0);
    let series = (1.0 / 6.0 - z * (1.0 / 30.0 - z * (1.0 / 42.0 - z * (1.0 / 30.0 - z * (5.0 / 66.0))))) * z / x0;
    // ψ'(x) − 1/x = [ψ'(x0) − 1/x0] + Σ 1/(x + k)² + 1/x0 − 1/x
    0.5 * z + series + acc + (x - x0) / (x * x0)
}

/// Lognormal probability density (eq. 4.2, normalised), `x > 0`.
pub fn lognormal_pdf(x: f64, mu: f64, sigma: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let t = (x.ln() - mu) / sigma;
    (-0.5 * t * t).exp() / (x * sigma * (2.0 * PI).sqrt())
}

/// Gamma probability density (eq. 4.4, normalised), shape `a`, scale `b`.
pub fn gamma_pdf(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    ((a - 1.0) * x.ln() - x / b - a * b.ln() - ln_gamma(a)).exp()
}

fn check_positive(data: &[f64]) -> Result<(), FitError> {
    if data.len() < 2 {
        return Err(FitError::TooFewSamples);
    }
    if data.iter().any(|&x| !(x > 0.0 && x.is_finite())) {
        return Err(FitError::NonPositiveSample);
    }
    Ok(())
}

/// Maximum-likelihood lognormal fit (eq. 4.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LognormalFit {
    /// Mean of `ln x`.
    pub mu: f64,
    /// Standard deviation of `ln x` (MLE, `1/n`).
    pub sigma: f64,
    /// Standard error of `mu`, `σ/√n`.
    pub mu_se: f64,
    /// Standard error of `sigma`, `σ/√(2n)`.
    pub sigma_se: f64,
    /// Number of samples.
    pub n: usize,
    /// Maximised log-likelihood (compare with [`GammaFit::log_likelihood`]:
    /// both have two parameters).
    pub log_likelihood: f64,
}

/// Fits a lognormal distribution to positive samples by maximum likelihood.
pub fn fit_lognormal(data: &[f64]) -> Result<LognormalFit, FitError> {
    check_positive(data)?;
    let n = data.len() as f64;
    let mu = data.iter().map(|x| x.ln()).sum::<f64>() / n;
    let var = data.iter().map(|x| (x.ln() - mu).powi(2)).sum::<f64>() / n;
    if var <= 0.0 {
        return Err(FitError::Degenerate);
    }
    let sigma = var.sqrt();
    let sum_ln = data.iter().map(|x| x.ln()).sum::<f64>();
    let log_likelihood = -sum_ln - n * sigma.ln() - 0.5 * n * (2.0 * PI).ln() - 0.5 * n;
    Ok(LognormalFit {
        mu,
        sigma,
        mu_se: sigma / n.sqrt(),
        sigma_se: sigma / (2.0 * n).sqrt(),
        n: data.len(),
        log_likelihood,
    })
}

/// Maximum-likelihood gamma fit (eq. 4.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GammaFit {
    /// Shape `a` (dimensionless).
    pub shape: f64,
    /// Scale `b` (units of the samples).
    pub scale: f64,
    /// Standard error of `shape`.
    pub shape_se: f64,
    /// Standard error of `scale`.
    pub scale_se: f64,
    /// Number of samples.
    pub n: usize,
    /// Maximised log-likelihood.
    pub log_likelihood: f64,
    /// Newton iterations used.
    pub iterations: usize,
}

/// Fits a gamma distribution to positive samples by maximum likelihood
/// (Newton on `ln a − ψ(a) = ln mean − mean ln`).
pub fn fit_gamma(data: &[f64]) -> Result<GammaFit, FitError> {
    check_positive(data)?;
    let n = data.len() as f64;
    let mean = data.iter().sum::<f64>() / n;
    let mean_ln = data.iter().map(|x| x.ln()).sum::<f64>() / n;
    // s = ln mean − mean ln = −mean(ln(x/mean)) ≥ 0, computed with ln_1p to
    // keep precision for nearly equal samples
    let s = -data.iter().map(|&x| ((x - mean) / mean).ln_1p()).sum::<f64>() / n;
    if s <= 1e-15 {
        return Err(FitError::Degenerate);
    }
    // Minka (2002) starting value
    let mut a = (3.0 - s + ((s - 3.0).powi(2) + 24.0 * s).sqrt()) / (12.0 * s);
    let mut iterations = 0;
    let mut converged = false;
    while iterations < 100 {
        iterations += 1;
        let f = ln_minus_digamma(a) - s;
        // d/da (ln a − ψ(a)) = 1/a − ψ'(a)
        let df = -trigamma_minus_inv(a);
        let mut next = a - f / df;
        if next <= 0.0 || !next.is_finite() {
            next = a / 2.0;
        }
        let done = (next - a).abs() <= 1e-12 * a;
        a = next;
        if done {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(FitError::NoConvergence);
    }
    let b = mean / a;
    let t = trigamma(a);
    // a ψ'(a) − 1 without cancellation
    let denom = n * a * trigamma_minus_inv(a);
    let log_likelihood = (a - 1.0) * n * mean_ln - n * mean / b - n * a * b.ln() - n * ln_gamma(a);
    Ok(GammaFit {
        shape: a,
        scale: b,
        shape_se: (a / denom).sqrt(),
        scale_se: (b * b * t / denom).sqrt(),
        n: data.len(),
        log_likelihood,
        iterations,
    })
}

/// Histogram with explicit bin edges.
#[derive(Clone, Debug, PartialEq)]
pub struct Histogram {
    /// Bin edges, `counts.len() + 1` increasing values.
    pub edges: Vec<f64>,
    /// Samples per bin (`edges[i] ≤ x < edges[i+1]`; the last bin includes
    /// its upper edge).
    pub counts: Vec<u64>,
    /// Finite samples below the first edge.
    pub below: u64,
    /// Finite samples above the last edge.
    pub above: u64,
}

impl Histogram {
    /// `nbins` equal-width bins on `[lo, hi]`. Non-finite samples are ignored.
    pub fn linear(data: &[f64], lo: f64, hi: f64, nbins: usize) -> Histogram {
        assert!(nbins > 0 && hi > lo, "need nbins > 0 and hi > lo");
        let edges = (0..=nbins).map(|i| lo + (hi - lo) * i as f64 / nbins as f64).collect();
        Self::with_edges(data, edges)
    }

    /// `nbins` bins of equal width in `ln x` on `[lo, hi]`, `lo > 0`
    /// (the natural choice for facet sizes and energy densities).
    pub fn logarithmic(data: &[f64], lo: f64, hi: f64, nbins: usize) -> Histogram {
        assert!(nbins > 0 && hi > lo && lo > 0.0, "need nbins > 0 and 0 < lo < hi");
        Self::with_edges(data, log_spaced(lo, hi, nbins + 1))
    }

    /// Histogram on given increasing `edges` (at least two).
    pub fn with_edges(data: &[f64], edges: Vec<f64>) -> Histogram {
        assert!(edges.len() >= 2, "need at least two edges");
        let nb = edges.len() - 1;
        let mut counts = vec![0u64; nb];
        let (mut below, mut above) = (0, 0);
        for &x in data.iter().filter(|x| x.is_finite()) {
            if x < edges[0] {
                below += 1;
            } else if x > edges[nb] {
                above += 1;
            } else {
                // first edge strictly greater than x
                let i = edges.partition_point(|&e| e <= x);
                counts[(i.max(1) - 1).min(nb - 1)] += 1;
            }
        }
        Histogram {
            edges,
            counts,
            below,
            above,
        }
    }

    /// Number of finite samples, in range or not.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum::<u64>() + self.below + self.above
    }

    /// Arithmetic bin centres.
    pub fn centers(&self) -> Vec<f64> {
        self.edges.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect()
    }

    /// Geometric bin centres `√(lo·hi)` (for logarithmic bins).
    pub fn geometric_centers(&self) -> Vec<f64> {
        self.edges.windows(2).map(|w| (w[0] * w[1]).sqrt()).collect()
    }

    /// Probability density estimate `count / (total · width)`, comparable to
    /// [`lognormal_pdf`] and [`gamma_pdf`].
    pub fn density(&self) -> Vec<f64> {
        let t = self.total() as f64;
        self.counts
            .iter()
            .zip(self.edges.windows(2))
            .map(|(&c, w)| c as f64 / (t * (w[1] - w[0])))
            .collect()
    }
}

/// `n ≥ 2` logarithmically spaced values from `lo` to `hi` (both > 0).
pub fn log_spaced(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    assert!(n >= 2 && lo > 0.0 && hi > 0.0, "need n >= 2 and positive bounds");
    let (a, b) = (lo.ln(), hi.ln());
    (0..n)
        .map(|i| {
            if i == n - 1 {
                hi
            } else {
                (a + (b - a) * i as f64 / (n - 1) as f64).exp()
            }
        })
        .collect()
}

/// Ordinary least-squares line `y = intercept + slope · x`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineFit {
    /// Slope (for [`power_law_fit`]: the exponent).
    pub slope: f64,
    /// Intercept (for [`power_law_fit`]: `ln` of the prefactor).
    pub intercept: f64,
    /// Standard error of the slope (`NAN` for two points).
    pub slope_se: f64,
    /// Standard error of the intercept (`NAN` for two points).
    pub intercept_se: f64,
    /// Coefficient of determination `R²`.
    pub r_squared: f64,
    /// Number of points used.
    pub n: usize,
}

/// Least-squares line through `(x[i], y[i])`; non-finite pairs are skipped.
pub fn linear_fit(x: &[f64], y: &[f64]) -> Result<LineFit, FitError> {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(&a, &b)| (a, b))
        .collect();
    let n = pts.len();
    if n < 2 {
        return Err(FitError::TooFewSamples);
    }
    let nf = n as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / nf;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / nf;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    if sxx <= 0.0 {
        return Err(FitError::Degenerate);
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let ssr: f64 = pts.iter().map(|p| (p.1 - intercept - slope * p.0).powi(2)).sum();
    let (slope_se, intercept_se) = if n > 2 {
        let s2 = ssr / (nf - 2.0);
        ((s2 / sxx).sqrt(), (s2 * (1.0 / nf + mx * mx / sxx)).sqrt())
    } else {
        (f64::NAN, f64::NAN)
    };
    let r_squared = if syy > 0.0 { 1.0 - ssr / syy } else { 1.0 };
    Ok(LineFit {
        slope,
        intercept,
        slope_se,
        intercept_se,
        r_squared,
        n,
    })
}

/// Power law `y = c x^p` fitted as a line in `ln y` vs `ln x`, using only
/// points with `x, y > 0` and, if given, `range.0 ≤ x ≤ range.1`.
/// `slope` is `p`, `intercept` is `ln c`.
pub fn power_law_fit(x: &[f64], y: &[f64], range: Option<(f64, f64)>) -> Result<LineFit, FitError> {
    let (lo, hi) = range.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
    let (lx, ly): (Vec<f64>, Vec<f64>) = x
        .iter()
        .zip(y)
        .filter(|&(&a, &b)| a > 0.0 && b > 0.0 && a >= lo && a <= hi)
        .map(|(a, b)| (a.ln(), b.ln()))
        .unzip();
    linear_fit(&lx, &ly)
}

/// Fractal dimension from sheet sizes `l` and crumpled radii `r`
/// (`R ~ L^(2/D)`, §4.4): `D = 2/p` with `p` the fitted exponent.
/// Returns `(D, standard error of D)` with `se_D = 2 se_p / p²`.
pub fn fractal_dimension(l: &[f64], r: &[f64]) -> Result<(f64, f64), FitError> {
    let f = power_law_fit(l, r, None)?;
    if f.slope == 0.0 {
        return Err(FitError::Degenerate);
    }
    Ok((2.0 / f.slope, 2.0 * f.slope_se / (f.slope * f.slope)))
}

#[cfg(test)]
mod tests {
    use super::super::testrng::Rng;
    use super::*;

    #[test]
    fn special_functions() {
        let euler = 0.577_215_664_901_532_9;
        let cases_lg = [
            (0.5, 0.572_364_942_924_700_1),
            (1.0, 0.0),
            (2.0, 0.0),
            (10.0, 12.801_827_480_081_469),
            (3.7, 1.428_072_326_665_388_3),
            (0.1, 2.252_712_651_734_206),
            (-0.5, 1.265_512_123_484_645_4),
            (150.0, 600.009_470_555_327_4),
        ];
        for (x, want) in cases_lg {
            let got = ln_gamma(x);
            assert!(
                (got - want).abs() < 1e-12 * want.abs().max(1.0),
                "lgamma({x}) = {got} vs {want}"
            );
        }
        assert!((digamma(1.0) + euler).abs() < 1e-13);
        assert!((digamma(0.5) + euler + 2.0 * 2f64.ln()).abs() < 1e-13);
        assert!((digamma(4.0) - (1.0 + 0.5 + 1.0 / 3.0 - euler)).abs() < 1e-13);
        // ψ(1 − x) − ψ(x) = π cot(πx) at x = −0.5: ψ(1.5) − ψ(−0.5) = 0
        assert!((digamma(-0.5) - digamma(1.5)).abs() < 1e-12);
        assert!((trigamma(1.0) - PI * PI / 6.0).abs() < 1e-13);
        assert!((trigamma(0.5) - PI * PI / 2.0).abs() < 1e-12);
        assert!((trigamma(3.0) - (PI * PI / 6.0 - 1.0 - 0.25)).abs() < 1e-13);
        // derivative consistency
        for &x in &[0.3, 1.7, 6.2, 25.0] {
            let h = 1e-5;
            let d = (ln_gamma(x + h) - ln_gamma(x - h)) / (2.0 * h);
            assert!((d - digamma(x)).abs() < 1e-8, "psi({x})");
            let d2 = (digamma(x + h) - digamma(x - h)) / (2.0 * h);
            assert!((d2 - trigamma(x)).abs() < 1e-7 * trigamma(x).max(1.0), "psi'({x})");
        }
    }

    #[test]
    fn stable_differences() {
        for &x in &[0.3, 2.5, 9.99, 50.0] {
            assert!((ln_minus_digamma(x) - (x.ln() - digamma(x))).abs() < 1e-12, "{x}");
            assert!((trigamma_minus_inv(x) - (trigamma(x) - 1.0 / x)).abs() < 1e-12, "{x}");
        }
        let x = 1e6;
        let want = 0.5 / x + 1.0 / (12.0 * x * x);
        assert!((ln_minus_digamma(x) / want - 1.0).abs() < 1e-12);
        let want = 0.5 / (x * x) + 1.0 / (6.0 * x * x * x);
        assert!((trigamma_minus_inv(x) / want - 1.0).abs() < 1e-12);
    }

    #[test]
    fn gamma_fit_of_nearly_equal_samples() {
        // huge shape: ln a − ψ(a) ≈ 1/(2a) must not cancel
        let mut r = Rng::new(8);
        let data: Vec<f64> = (0..1000).map(|_| r.gamma(2.0e4, 1e-3)).collect();
        let f = fit_gamma(&data).unwrap();
        eprintln!(
            "gamma a=2e4: a {:.0}±{:.0}, {} Newton steps",
            f.shape, f.shape_se, f.iterations
        );
        assert!((f.shape - 2.0e4).abs() < 4.0 * f.shape_se, "{f:?}");
        assert!((f.scale - 1e-3).abs() < 4.0 * f.scale_se, "{f:?}");
    }

    #[test]
    fn pdfs_are_normalised() {
        let n = 200_000;
        let (lo, hi) = (1e-6, 2.0);
        let dx = (hi - lo) / n as f64;
        let (mut s1, mut s2) = (0.0, 0.0);
        for i in 0..n {
            let x = lo + (i as f64 + 0.5) * dx;
            s1 += lognormal_pdf(x, -2.9, 0.52) * dx;
            s2 += gamma_pdf(x, 4.0, 0.015) * dx;
        }
        assert!((s1 - 1.0).abs() < 1e-6, "{s1}");
        assert!((s2 - 1.0).abs() < 1e-6, "{s2}");
    }

    #[test]
    fn lognormal_recovers_thesis_parameters() {
        for seed in [1u64, 2, 3] {
            let mut r = Rng::new(seed);
            let (mu, sigma) = (-2.90, 0.52);
            let data: Vec<f64> = (0..2000).map(|_| (mu + sigma * r.normal()).exp()).collect();
            let f = fit_lognormal(&data).unwrap();
            eprintln!(
                "lognormal seed {seed}: mu {:.4}±{:.4} sigma {:.4}±{:.4}",
                f.mu, f.mu_se, f.sigma, f.sigma_se
            );
            assert!((f.mu - mu).abs() < 4.0 * f.mu_se);
            assert!((f.sigma - sigma).abs() < 4.0 * f.sigma_se);
        }
    }

    #[test]
    fn gamma_recovers_thesis_parameters() {
        for seed in [11u64, 12, 13] {
            let mut r = Rng::new(seed);
            let (a, b) = (4.0, 0.015);
            let data: Vec<f64> = (0..2000).map(|_| r.gamma(a, b)).collect();
            let f = fit_gamma(&data).unwrap();
            eprintln!(
                "gamma seed {seed}: a {:.4}±{:.4} b {:.5}±{:.5} ({} Newton steps)",
                f.shape, f.shape_se, f.scale, f.scale_se, f.iterations
            );
            assert!((f.shape - a).abs() < 4.0 * f.shape_se);
            assert!((f.scale - b).abs() < 4.0 * f.scale_se);
            assert!(f.iterations < 10);
            // the MLE condition holds and gamma beats lognormal on gamma data
            let n = data.len() as f64;
            let s = (data.iter().sum::<f64>() / n).ln() - data.iter().map(|x| x.ln()).sum::<f64>() / n;
            assert!((f.shape.ln() - digamma(f.shape) - s).abs() < 1e-12);
            assert!(f.log_likelihood > fit_lognormal(&data).unwrap().log_likelihood);
        }
        // small shape, too
        let mut r = Rng::new(5);
        let data: Vec<f64> = (0..3000).map(|_| r.gamma(0.4, 2.0)).collect();
        let f = fit_gamma(&data).unwrap();
        assert!((f.shape - 0.4).abs() < 4.0 * f.shape_se, "{f:?}");
        assert!((f.scale - 2.0).abs() < 4.0 * f.scale_se, "{f:?}");
    }

    #[test]
    fn standard_errors_are_calibrated() {
        // spread of estimates over repeated samples vs the reported errors
        let mut r = Rng::new(99);
        let reps = 300;
        let n = 200;
        let (mut mus, mut sigs, mut shapes, mut scales) = (vec![], vec![], vec![], vec![]);
        let (mut se_mu, mut se_sig, mut se_a, mut se_b) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..reps {
            let d: Vec<f64> = (0..n).map(|_| (0.3 + 0.7 * r.normal()).exp()).collect();
            let f = fit_lognormal(&d).unwrap();
            mus.push(f.mu);
            sigs.push(f.sigma);
            se_mu += f.mu_se / reps as f64;
            se_sig += f.sigma_se / reps as f64;
            let d: Vec<f64> = (0..n).map(|_| r.gamma(3.0, 0.5)).collect();
            let g = fit_gamma(&d).unwrap();
            shapes.push(g.shape);
            scales.push(g.scale);
            se_a += g.shape_se / reps as f64;
            se_b += g.scale_se / reps as f64;
        }
        let sd = |v: &[f64]| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
        };
        for (name, s, se) in [
            ("mu", sd(&mus), se_mu),
            ("sigma", sd(&sigs), se_sig),
            ("shape", sd(&shapes), se_a),
            ("scale", sd(&scales), se_b),
        ] {
            eprintln!("{name}: empirical sd {s:.4}, mean se {se:.4}");
            assert!((s / se - 1.0).abs() < 0.2, "{name}: sd {s} vs se {se}");
        }
    }

    #[test]
    fn fit_errors() {
        assert_eq!(fit_gamma(&[1.0]), Err(FitError::TooFewSamples));
        assert_eq!(fit_gamma(&[1.0, -1.0]), Err(FitError::NonPositiveSample));
        assert_eq!(fit_lognormal(&[2.0, 2.0, 2.0]), Err(FitError::Degenerate));
        assert_eq!(fit_gamma(&[2.0, 2.0, 2.0]), Err(FitError::Degenerate));
        assert_eq!(linear_fit(&[1.0, 1.0], &[0.0, 1.0]), Err(FitError::Degenerate));
    }

    #[test]
    fn histogram_counts_and_density() {
        let data = [0.0, 0.1, 0.5, 0.99, 1.0, 1.5, -0.2, f64::NAN];
        let h = Histogram::linear(&data, 0.0, 1.0, 2);
        assert_eq!(h.counts, vec![2, 3]);
        assert_eq!((h.below, h.above, h.total()), (1, 1, 7));
        let d = h.density();
        assert!((d[0] - 2.0 / (7.0 * 0.5)).abs() < 1e-15);
        assert_eq!(h.centers(), vec![0.25, 0.75]);
        let mut r = Rng::new(3);
        let data: Vec<f64> = (0..20000).map(|_| (-2.9 + 0.52 * r.normal()).exp()).collect();
        let h = Histogram::logarithmic(&data, 0.005, 0.5, 30);
        assert_eq!(h.total(), 20000);
        // density follows the pdf near the mode
        for (c, d) in h.geometric_centers().iter().zip(h.density()) {
            let p = lognormal_pdf(*c, -2.9, 0.52);
            if p > 5.0 {
                assert!((d / p - 1.0).abs() < 0.15, "x={c}: {d} vs {p}");
            }
        }
        let e = log_spaced(1.0, 100.0, 3);
        assert!((e[1] - 10.0).abs() < 1e-12 && e[2] == 100.0);
    }

    #[test]
    fn line_and_power_law_fits() {
        let x: Vec<f64> = (0..10).map(|i| i as f64).collect();
        let y: Vec<f64> = x.iter().map(|&v| 2.0 - 0.5 * v).collect();
        let f = linear_fit(&x, &y).unwrap();
        assert!((f.slope + 0.5).abs() < 1e-14 && (f.intercept - 2.0).abs() < 1e-13);
        assert!(f.slope_se < 1e-12 && (f.r_squared - 1.0).abs() < 1e-14);
        // E ~ R^(-2.83) with 5% multiplicative noise; slope within 4 se,
        // and the se calibrated over repeats
        let mut r = Rng::new(17);
        let rr: Vec<f64> = log_spaced(0.2, 0.8, 12);
        let mut slopes = vec![];
        let mut se = 0.0;
        for _ in 0..400 {
            let e: Vec<f64> = rr
                .iter()
                .map(|&v| 7.0 * v.powf(-2.83) * (0.05 * r.normal()).exp())
                .collect();
            let f = power_law_fit(&rr, &e, None).unwrap();
            assert!((f.slope + 2.83).abs() < 5.0 * f.slope_se);
            slopes.push(f.slope);
            se += f.slope_se / 400.0;
        }
        let m = slopes.iter().sum::<f64>() / 400.0;
        let sd = (slopes.iter().map(|s| (s - m).powi(2)).sum::<f64>() / 399.0).sqrt();
        eprintln!("power law: mean slope {m:.4}, sd {sd:.4}, mean se {se:.4}");
        assert!((m + 2.83).abs() < 4.0 * sd / 20.0);
        assert!((sd / se - 1.0).abs() < 0.15);
        // range selection
        let x = [1.0, 2.0, 4.0, 8.0, 16.0];
        let y = [1.0, 4.0, 16.0, 64.0, 1.0];
        let f = power_law_fit(&x, &y, Some((1.0, 8.0))).unwrap();
        assert!((f.slope - 2.0).abs() < 1e-12 && f.n == 4);
        // fractal dimension: R ~ L^(2/2.5)
        let l = [1.0, 2.0, 5.0, 10.0];
        let rad: Vec<f64> = l.iter().map(|&v: &f64| 0.3 * v.powf(0.8)).collect();
        let (d, dse) = fractal_dimension(&l, &rad).unwrap();
        assert!((d - 2.5).abs() < 1e-12 && dse < 1e-9);
    }
}
