//! The covariance matrix adaptation evolution strategy (CMA-ES) in a box: a derivative-free
//! minimiser for a few to a few tens of parameters whose evaluations are costly and noisy
//! (Hansen 2016, "The CMA Evolution Strategy: A Tutorial", arXiv:1604.00772; equation
//! numbers below are the tutorial's).
//!
//! Each generation samples λ candidates from N(m, σ² C), and the minimiser is told their
//! values; only their ranks matter, so a value's scale, an added constant and any monotone
//! transform leave the search unchanged, and a failed evaluation can be ranked last (+∞).
//! The mean moves to the weighted mean of the best μ = λ/2; the step size σ follows the
//! length of the evolution path (cumulative step-size adaptation); C learns the landscape's
//! shape from the path (rank one) and from the selected steps (rank μ).
//!
//! The search is deterministic for a seed: [`Cmaes::ask`] draws from the minimiser's own
//! generator, and [`Cmaes::tell`] uses nothing but the values. A caller that records every
//! value can therefore replay a run exactly, which is how an optimisation resumes.
//!
//! Bounds: candidates must lie in the box `[lower, upper]`. A sample outside is projected
//! onto the box (each coordinate clamped), and the step the update learns from is the
//! projected one, so the distribution sees where it actually evaluated. Projection rather
//! than redrawing: a design optimum often lies on a bound (a monotone trend cut by the
//! range), and redrawn samples avoid the bounds, so that a corner optimum is approached only
//! slowly (measured on Table 1's L_m × B, docs/studies.md); projected ones land on it.

use super::random::SplitMix64;
use nalgebra::{DMatrix, DVector, SymmetricEigen};

/// Why a minimiser cannot start.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CmaesError {
    #[error("the search needs at least one parameter")]
    NoParameters,
    #[error(
        "parameter {index}: the bounds must be finite with lower < upper, got [{lower}, {upper}]"
    )]
    Bounds {
        index: usize,
        lower: f64,
        upper: f64,
    },
    #[error("parameter {index}: the start {value} lies outside its bounds [{lower}, {upper}]")]
    StartOutside {
        index: usize,
        value: f64,
        lower: f64,
        upper: f64,
    },
    #[error("{parameters} parameters need as many bounds, got {lower} lower and {upper} upper")]
    BoundsCount {
        parameters: usize,
        lower: usize,
        upper: usize,
    },
    #[error("the initial step size must be finite and > 0, got {0}")]
    StepSize(f64),
    #[error("the population must be at least 2, got {0}")]
    Population(usize),
}

/// The strategy's constants for `n` parameters and population `lambda` (tutorial, Table 1).
#[derive(Clone, Debug, PartialEq)]
struct Constants {
    lambda: usize,
    mu: usize,
    /// Positive recombination weights of the best μ, summing to one (Eq. 49).
    weights: Vec<f64>,
    /// Variance effective selection mass μ_eff = 1 / Σ w_i².
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    /// E‖N(0, I)‖ ≈ √n (1 − 1/(4n) + 1/(21 n²)).
    chi_n: f64,
}

impl Constants {
    fn new(n: usize, lambda: usize) -> Constants {
        let nf = n as f64;
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu =
            (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        Constants {
            lambda,
            mu,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n: nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf)),
        }
    }
}

/// The default population λ = 4 + ⌊3 ln n⌋ (tutorial, Table 1).
pub fn default_population(n: usize) -> usize {
    4 + (3.0 * (n.max(1) as f64).ln()).floor() as usize
}

/// A CMA-ES minimiser over a box.
#[derive(Clone, Debug)]
pub struct Cmaes {
    k: Constants,
    lower: DVector<f64>,
    upper: DVector<f64>,
    mean: DVector<f64>,
    sigma: f64,
    cov: DMatrix<f64>,
    /// C = B D² Bᵀ: the eigenvectors and the square roots of the eigenvalues.
    basis: DMatrix<f64>,
    scales: DVector<f64>,
    p_sigma: DVector<f64>,
    p_c: DVector<f64>,
    generation: usize,
    rng: SplitMix64,
}

impl Cmaes {
    /// A minimiser starting at `start` with step size `sigma` (in the parameters' units) and
    /// population `lambda` (`None`: [`default_population`]), drawing from `seed`.
    pub fn new(
        start: &[f64],
        lower: &[f64],
        upper: &[f64],
        sigma: f64,
        lambda: Option<usize>,
        seed: u64,
    ) -> Result<Cmaes, CmaesError> {
        let n = start.len();
        if n == 0 {
            return Err(CmaesError::NoParameters);
        }
        if lower.len() != n || upper.len() != n {
            return Err(CmaesError::BoundsCount {
                parameters: n,
                lower: lower.len(),
                upper: upper.len(),
            });
        }
        for (index, ((&x, &lo), &hi)) in start.iter().zip(lower).zip(upper).enumerate() {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(CmaesError::Bounds {
                    index,
                    lower: lo,
                    upper: hi,
                });
            }
            if !(lo..=hi).contains(&x) {
                return Err(CmaesError::StartOutside {
                    index,
                    value: x,
                    lower: lo,
                    upper: hi,
                });
            }
        }
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(CmaesError::StepSize(sigma));
        }
        let lambda = lambda.unwrap_or_else(|| default_population(n));
        if lambda < 2 {
            return Err(CmaesError::Population(lambda));
        }
        Ok(Cmaes {
            k: Constants::new(n, lambda),
            lower: DVector::from_column_slice(lower),
            upper: DVector::from_column_slice(upper),
            mean: DVector::from_column_slice(start),
            sigma,
            cov: DMatrix::identity(n, n),
            basis: DMatrix::identity(n, n),
            scales: DVector::from_element(n, 1.0),
            p_sigma: DVector::zeros(n),
            p_c: DVector::zeros(n),
            generation: 0,
            rng: SplitMix64::new(seed),
        })
    }

    /// The population λ.
    pub fn population(&self) -> usize {
        self.k.lambda
    }

    /// Generations told so far.
    pub fn generation(&self) -> usize {
        self.generation
    }

    /// The distribution's mean: the current estimate of the minimiser.
    pub fn mean(&self) -> Vec<f64> {
        self.mean.iter().copied().collect()
    }

    /// The overall step size σ.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The standard deviation of the search along each parameter, σ √C_ii.
    pub fn spread(&self) -> Vec<f64> {
        (0..self.mean.len())
            .map(|i| self.sigma * self.cov[(i, i)].sqrt())
            .collect()
    }

    /// The next generation's λ candidates, each in the box.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        (0..self.k.lambda).map(|_| self.sample()).collect()
    }

    /// One candidate m + σ B D z with z ~ N(0, I) (Eq. 38), projected onto the box.
    fn sample(&mut self) -> Vec<f64> {
        let n = self.mean.len();
        let z = DVector::from_fn(n, |_, _| self.rng.normal());
        let x = &self.mean + self.sigma * (&self.basis * self.scales.component_mul(&z));
        x.iter()
            .enumerate()
            .map(|(i, &v)| v.clamp(self.lower[i], self.upper[i]))
            .collect()
    }

    /// Learns from a generation: `candidates` (as [`ask`](Self::ask) gave them) and their
    /// values, lower being better; NaN ranks last, ties by order.
    pub fn tell(&mut self, candidates: &[Vec<f64>], values: &[f64]) {
        let k = self.k.clone();
        let n = self.mean.len();
        let mut order: Vec<usize> = (0..candidates.len().min(values.len())).collect();
        let key = |i: usize| {
            if values[i].is_nan() {
                f64::INFINITY
            } else {
                values[i]
            }
        };
        order.sort_by(|&a, &b| key(a).total_cmp(&key(b)).then(a.cmp(&b)));
        let steps: Vec<DVector<f64>> = order
            .iter()
            .take(k.mu)
            .map(|&i| (DVector::from_column_slice(&candidates[i]) - &self.mean) / self.sigma)
            .collect();
        // ⟨y⟩_w and the mean's move (Eqs. 39-41, c_m = 1)
        let mut y_w = DVector::zeros(n);
        for (w, y) in k.weights.iter().zip(&steps) {
            y_w += *w * y;
        }
        self.mean += self.sigma * &y_w;
        // the conjugate evolution path and σ (Eqs. 43-44): C^{-1/2} = B D⁻¹ Bᵀ
        let inv_sqrt_c = &self.basis
            * DMatrix::from_diagonal(&self.scales.map(|d| 1.0 / d))
            * self.basis.transpose();
        let cs = k.c_sigma;
        self.p_sigma =
            (1.0 - cs) * &self.p_sigma + (cs * (2.0 - cs) * k.mu_eff).sqrt() * (inv_sqrt_c * &y_w);
        let ps_norm = self.p_sigma.norm();
        self.sigma *= ((cs / k.d_sigma) * (ps_norm / k.chi_n - 1.0)).exp();
        // the path of C, stalled while ‖p_σ‖ is large (h_σ, Eq. 45)
        let g = (self.generation + 1) as f64;
        let h_sigma = ps_norm / (1.0 - (1.0 - cs).powf(2.0 * g)).sqrt()
            < (1.4 + 2.0 / (n as f64 + 1.0)) * k.chi_n;
        let cc = k.c_c;
        let h = if h_sigma { 1.0 } else { 0.0 };
        self.p_c = (1.0 - cc) * &self.p_c + h * (cc * (2.0 - cc) * k.mu_eff).sqrt() * &y_w;
        // rank-one and rank-μ update of C (Eq. 47, positive weights only)
        let delta = (1.0 - h) * cc * (2.0 - cc);
        let mut rank_mu = DMatrix::zeros(n, n);
        for (w, y) in k.weights.iter().zip(&steps) {
            rank_mu += *w * (y * y.transpose());
        }
        self.cov = (1.0 - k.c_1 - k.c_mu) * &self.cov
            + k.c_1 * (&self.p_c * self.p_c.transpose() + delta * &self.cov)
            + k.c_mu * rank_mu;
        self.generation += 1;
        self.decompose();
    }

    /// B and D from C, symmetrised first (round-off); eigenvalues kept ≥ 1e-20 of the largest.
    fn decompose(&mut self) {
        let sym = 0.5 * (&self.cov + self.cov.transpose());
        let eig = SymmetricEigen::new(sym);
        let largest = eig.eigenvalues.max().max(f64::MIN_POSITIVE);
        self.scales = eig.eigenvalues.map(|l| l.max(1e-20 * largest).sqrt());
        self.basis = eig.eigenvectors;
        self.cov = &self.basis
            * DMatrix::from_diagonal(&self.scales.map(|d| d * d))
            * self.basis.transpose();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs the minimiser on `f` for at most `budget` evaluations; returns the mean's value
    /// and the evaluations used, stopping when `f(mean) < target`.
    fn minimise(
        f: &mut dyn FnMut(&[f64]) -> f64,
        exact: &dyn Fn(&[f64]) -> f64,
        es: &mut Cmaes,
        budget: usize,
        target: f64,
    ) -> (f64, usize) {
        let mut used = 0;
        while used < budget {
            let xs = es.ask();
            let values: Vec<f64> = xs.iter().map(|x| f(x)).collect();
            used += xs.len();
            es.tell(&xs, &values);
            if exact(&es.mean()) < target {
                break;
            }
        }
        (exact(&es.mean()), used)
    }

    fn rosenbrock(x: &[f64]) -> f64 {
        x.windows(2)
            .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
            .sum()
    }

    fn sphere(x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum()
    }

    fn cube(n: usize, half: f64) -> (Vec<f64>, Vec<f64>) {
        (vec![-half; n], vec![half; n])
    }

    #[test]
    fn rosenbrock_is_solved_to_its_known_minimum() {
        // the minimum is f(1, …, 1) = 0 (Rosenbrock 1960); the budgets are generous for
        // CMA-ES, which needs a few thousand evaluations at these sizes (Hansen &
        // Ostermeier 2001, Evol. Comput. 9(2))
        for (n, budget) in [(2, 2_000), (6, 8_000)] {
            let (lo, hi) = cube(n, 5.0);
            let mut es = Cmaes::new(&vec![0.0; n], &lo, &hi, 0.5, None, 7).unwrap();
            let (f, used) = minimise(&mut rosenbrock, &rosenbrock, &mut es, budget, 1e-10);
            assert!(
                f < 1e-10,
                "n = {n}: f(mean) = {f:e} after {used} evaluations"
            );
            let x = es.mean();
            assert!(x.iter().all(|v| (v - 1.0).abs() < 1e-4), "{x:?}");
        }
    }

    #[test]
    fn the_sphere_converges_to_its_minimum() {
        // on the sphere CMA-ES converges linearly, by a constant factor per generation
        // (the tutorial's Fig. 4 shows the 10-D run); the minimum is f(0) = 0
        let n = 10;
        let (lo, hi) = cube(n, 10.0);
        let mut es = Cmaes::new(&vec![1.0; n], &lo, &hi, 0.5, None, 3).unwrap();
        let (f, used) = minimise(&mut sphere, &sphere, &mut es, 4_000, 1e-10);
        assert!(f < 1e-10, "f(mean) = {f:e} after {used} evaluations");
    }

    #[test]
    fn a_noisy_sphere_brings_the_mean_to_the_noise_level() {
        // f = |x|² + 0.01 N(0, 1) in 5-D: below f ≈ 0.01 the ranks are mostly noise, so the
        // mean should get to |x|² of about that (within 3×) and stay there, not diverge
        let n = 5;
        let mut noise = SplitMix64::new(99);
        let mut noisy = |x: &[f64]| sphere(x) + 0.01 * noise.normal();
        let (lo, hi) = cube(n, 5.0);
        let mut es = Cmaes::new(&vec![2.0; n], &lo, &hi, 1.0, None, 11).unwrap();
        let (f, _) = minimise(&mut noisy, &sphere, &mut es, 3_000, 0.0);
        assert!(f < 0.03, "|mean|² = {f}");
        assert!(es.sigma() < 1.0, "σ = {}", es.sigma());
    }

    #[test]
    fn a_minimum_on_the_bound_is_found_and_no_candidate_leaves_the_box() {
        // the sphere about (3, 3, 3) searched in [0, 1]³: the minimiser is the corner (1, 1, 1)
        let shifted = |x: &[f64]| x.iter().map(|v| (v - 3.0) * (v - 3.0)).sum::<f64>();
        let mut es = Cmaes::new(&[0.5; 3], &[0.0; 3], &[1.0; 3], 0.3, None, 5).unwrap();
        for _ in 0..60 {
            let xs = es.ask();
            assert!(xs.iter().flatten().all(|v| (0.0..=1.0).contains(v)));
            let f: Vec<f64> = xs.iter().map(|x| shifted(x)).collect();
            es.tell(&xs, &f);
        }
        let m = es.mean();
        assert!(m.iter().all(|v| (v - 1.0).abs() < 1e-2), "{m:?}");
    }

    #[test]
    fn failed_evaluations_rank_last_and_the_same_seed_repeats_the_search() {
        // half the plane fails (NaN): the search still finds the sphere's minimum at its
        // edge, and two runs from the same seed agree to the last bit
        let run = |seed: u64| {
            let mut es = Cmaes::new(&[2.0, 2.0], &[-5.0; 2], &[5.0; 2], 1.0, None, seed).unwrap();
            for _ in 0..80 {
                let xs = es.ask();
                let f: Vec<f64> = xs
                    .iter()
                    .map(|x| if x[0] < 0.0 { f64::NAN } else { sphere(x) })
                    .collect();
                es.tell(&xs, &f);
            }
            es.mean()
        };
        let (a, b) = (run(1), run(1));
        assert_eq!(a, b);
        assert!(sphere(&a) < 1e-4, "{a:?}");
        assert_ne!(run(2), a, "another seed, another path");
    }

    #[test]
    fn a_bad_start_is_refused_naming_the_parameter() {
        let e = Cmaes::new(&[0.0, 9.0], &[0.0; 2], &[1.0; 2], 0.1, None, 0).unwrap_err();
        assert_eq!(
            e,
            CmaesError::StartOutside {
                index: 1,
                value: 9.0,
                lower: 0.0,
                upper: 1.0
            }
        );
        assert!(Cmaes::new(&[0.0], &[1.0], &[0.0], 0.1, None, 0).is_err());
        assert!(Cmaes::new(&[0.5], &[0.0], &[1.0], 0.0, None, 0).is_err());
        assert!(Cmaes::new(&[], &[], &[], 0.1, None, 0).is_err());
        assert_eq!(default_population(3), 7);
        assert_eq!(default_population(10), 10);
    }
}
