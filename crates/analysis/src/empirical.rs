//! Empirical checks of the sample-complexity lower bounds (docs/theory-notes.md §4): the failure probability
//! Pr(|Q* − Q_T| > ε) of the maximum-likelihood (certainty-equivalence) estimate after T samples,
//! exactly from binomial tails and by seeded Monte Carlo with explicit transitions.
//!
//! For one pair (s, a): T i.i.d. draws of the y₁ transition, k self-loops, p̂ = k/T,
//! Q_T = γ/(1 − γp̂) (eq. (3.6) with p̂); k ~ Bin(T, p), so the failure probability F(T) is a sum
//! of binomial probabilities over the k with |γ/(1 − γk/T) − Q*| > ε.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rayon::prelude::*;

use gomdp_core::derive_seed;

use crate::error::{Result, domain};

/// Exact failure probability F(T) = Pr(|Q_T − Q*| > ε) of the MLE from `t` samples of one pair.
pub fn failure_probability(p: f64, gamma: f64, eps: f64, t: u64) -> Result<f64> {
    check(p, gamma, eps)?;
    Ok(failure_exact(p, gamma, eps, t))
}

fn failure_exact(p: f64, gamma: f64, eps: f64, t: u64) -> f64 {
    if t == 0 {
        return 1.0;
    }
    let q_star = gamma / (1.0 - gamma * p);
    let fails = |k: u64| {
        let q = gamma / (1.0 - gamma * k as f64 / t as f64);
        (q - q_star).abs() > eps
    };
    // Failures form a lower run k <= k_lo and an upper run k >= k_hi (Q_T is increasing in k).
    let tf = t as f64;
    let guess_lo = if q_star - eps > 0.0 { ((1.0 / gamma - 1.0 / (q_star - eps)) * tf).floor() } else { -1.0 };
    let guess_hi = ((1.0 / gamma - 1.0 / (q_star + eps)) * tf).ceil();
    let mut k_lo = guess_lo.clamp(-1.0, tf) as i64;
    while k_lo >= 0 && !fails(k_lo as u64) {
        k_lo -= 1;
    }
    while k_lo < t as i64 && fails((k_lo + 1) as u64) && ((k_lo + 1) as f64) < p * tf {
        k_lo += 1;
    }
    let mut k_hi = guess_hi.clamp(0.0, tf + 1.0) as i64;
    while k_hi <= t as i64 && !fails(k_hi as u64) {
        k_hi += 1;
    }
    while k_hi > 0 && fails((k_hi - 1) as u64) && ((k_hi - 1) as f64) > p * tf {
        k_hi -= 1;
    }
    let lower = if k_lo >= 0 { binomial_cdf(k_lo as u64, t, p) } else { 0.0 };
    let upper = if k_hi <= t as i64 { 1.0 - binomial_cdf((k_hi - 1).max(-1) as u64, t, p) * f64::from(u8::from(k_hi > 0)) } else { 0.0 };
    (lower + upper).clamp(0.0, 1.0)
}

/// T_emp = min{T : F(T′) ≤ δ for all T′ ∈ [T, t_max]} (F is not monotone because of lattice
/// effects); `None` if F(t_max) > δ.
pub fn empirical_sample_size(p: f64, gamma: f64, eps: f64, delta: f64, t_max: u64) -> Result<Option<u64>> {
    check(p, gamma, eps)?;
    if !(delta > 0.0 && delta < 1.0) {
        return Err(domain(format!("delta must lie in (0, 1), got {delta}")));
    }
    let mut best = None;
    for t in (1..=t_max).rev() {
        if failure_exact(p, gamma, eps, t) > delta {
            break;
        }
        best = Some(t);
    }
    Ok(best)
}

/// Whether the lower bound `xi` is violated: some 1 ≤ T < ξ has F(T) ≤ δ. Returns the smallest such T.
pub fn first_violation(p: f64, gamma: f64, eps: f64, delta: f64, xi: f64) -> Result<Option<u64>> {
    check(p, gamma, eps)?;
    let upto = if xi > 1.0 { xi.ceil() as u64 - 1 } else { 0 };
    Ok((1..=upto).find(|&t| failure_exact(p, gamma, eps, t) <= delta))
}

/// Failure probability of the whole MDP, Pr(max_{s,a} |Q_T(s,a) − Q*(s,a)| > ε), when every pair
/// gets `t_per_pair` samples (uniform allocation; pairs independent): 1 − Π(1 − F_sa).
pub fn mdp_failure_probability(p: &[Vec<f64>], gamma: f64, eps: f64, t_per_pair: u64) -> Result<f64> {
    let mut ok = 1.0;
    for &psa in p.iter().flatten() {
        ok *= 1.0 - failure_probability(psa, gamma, eps, t_per_pair)?;
    }
    Ok(1.0 - ok)
}

/// Monte Carlo estimate of [`mdp_failure_probability`] with explicit Bernoulli transitions:
/// `trials` seeded trials (trial `i` uses stream `derive_seed(seed, i)`, so the result does not
/// depend on the number of threads).
pub fn mdp_failure_monte_carlo(p: &[Vec<f64>], gamma: f64, eps: f64, t_per_pair: u64, trials: u64, seed: u64) -> Result<f64> {
    for &psa in p.iter().flatten() {
        check(psa, gamma, eps)?;
    }
    let failures: u64 = (0..trials)
        .into_par_iter()
        .map(|trial| {
            let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, trial));
            let failed = p.iter().flatten().any(|&psa| {
                let k = (0..t_per_pair).filter(|_| rng.random::<f64>() < psa).count();
                let q_t = gamma / (1.0 - gamma * k as f64 / t_per_pair.max(1) as f64);
                (q_t - gamma / (1.0 - gamma * psa)).abs() > eps
            });
            u64::from(failed)
        })
        .sum();
    Ok(failures as f64 / trials.max(1) as f64)
}

/// Monte Carlo failure probability of the belief-weighted estimate of Q*(ρ, a) (thesis eq. (3.37)):
/// each of the `t` samples draws a state s ~ ρ, revealed in hindsight, and one y₁(s, a)
/// transition; ρ̂_s = n_s/T, p̂_sa = k_s/n_s, Q_T(ρ, a) = Σ_s ρ̂_s γ/(1 − γp̂_sa). Both error
/// sources of eq. (3.43) (belief and model) are present.
pub fn pomdp_failure_monte_carlo(rho: &[f64], p_col: &[f64], gamma: f64, eps: f64, t: u64, trials: u64, seed: u64) -> Result<f64> {
    if rho.len() != p_col.len() || rho.is_empty() {
        return Err(domain(format!("belief has {} entries for {} states", rho.len(), p_col.len())));
    }
    for &p in p_col {
        check(p, gamma, eps)?;
    }
    let q_star: f64 = rho.iter().zip(p_col).map(|(r, p)| r * gamma / (1.0 - gamma * p)).sum();
    let cumulative: Vec<f64> = rho.iter().scan(0.0, |acc, r| {
        *acc += r;
        Some(*acc)
    }).collect();
    let failures: u64 = (0..trials)
        .into_par_iter()
        .map(|trial| {
            let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, trial));
            let mut n = vec![0u64; rho.len()];
            let mut k = vec![0u64; rho.len()];
            for _ in 0..t {
                let u: f64 = rng.random();
                let s = cumulative.iter().position(|c| u < *c).unwrap_or(rho.len() - 1);
                n[s] += 1;
                if rng.random::<f64>() < p_col[s] {
                    k[s] += 1;
                }
            }
            let q_t: f64 = (0..rho.len())
                .filter(|&s| n[s] > 0)
                .map(|s| (n[s] as f64 / t as f64) * gamma / (1.0 - gamma * k[s] as f64 / n[s] as f64))
                .sum();
            u64::from((q_t - q_star).abs() > eps)
        })
        .sum();
    Ok(failures as f64 / trials.max(1) as f64)
}

/// Binomial CDF Pr(X ≤ k), X ~ Bin(n, p), by the regularised incomplete beta function
/// Pr(X ≤ k) = I_{1−p}(n − k, k + 1).
#[must_use]
pub fn binomial_cdf(k: u64, n: u64, p: f64) -> f64 {
    if k >= n {
        return 1.0;
    }
    if p <= 0.0 {
        return 1.0;
    }
    if p >= 1.0 {
        return 0.0;
    }
    regularized_beta((n - k) as f64, (k + 1) as f64, 1.0 - p)
}

/// ln Γ(x) for x > 0 (Lanczos approximation, g = 7, 9 terms; relative error ≈ 1e-15).
#[must_use]
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularised incomplete beta I_x(a, b) by Lentz's continued fraction.
#[must_use]
pub fn regularized_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    if x < (a + 1.0) / (a + b + 2.0) {
        (ln_front.exp() * beta_cf(a, b, x) / a).clamp(0.0, 1.0)
    } else {
        (1.0 - ln_front.exp() * beta_cf(b, a, 1.0 - x) / b).clamp(0.0, 1.0)
    }
}

fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..10_000 {
        let m = f64::from(m);
        let m2 = 2.0 * m;
        h *= lentz_step(m * (b - m) * x / ((qam + m2) * (a + m2)), &mut c, &mut d);
        let del = lentz_step(-(a + m) * (qab + m) * x / ((a + m2) * (qap + m2)), &mut c, &mut d);
        h *= del;
        if (del - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// One step of the modified Lentz method for the partial numerator `aa`: updates `c` and `d` and
/// returns the factor d·c of the next convergent.
fn lentz_step(aa: f64, c: &mut f64, d: &mut f64) -> f64 {
    const TINY: f64 = 1e-300;
    *d = 1.0 + aa * *d;
    if d.abs() < TINY {
        *d = TINY;
    }
    *c = 1.0 + aa / *c;
    if c.abs() < TINY {
        *c = TINY;
    }
    *d = 1.0 / *d;
    *d * *c
}

fn check(p: f64, gamma: f64, eps: f64) -> Result<()> {
    if !(0.0..1.0).contains(&p) {
        return Err(domain(format!("p must lie in [0, 1), got {p}")));
    }
    if !(gamma > 0.0 && gamma < 1.0) {
        return Err(domain(format!("gamma must lie in (0, 1), got {gamma}")));
    }
    if !(eps > 0.0 && eps.is_finite()) {
        return Err(domain(format!("eps must be > 0, got {eps}")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bounds::{Constants, eps_max_alternative, q_star, xi_sa};

    /// Direct summation of the binomial pmf, the definition F(T) is checked against.
    fn failure_by_summation(p: f64, gamma: f64, eps: f64, t: u64) -> f64 {
        let qs = q_star(p, gamma).unwrap();
        let mut total = 0.0;
        for k in 0..=t {
            let ln_pmf = ln_gamma(t as f64 + 1.0) - ln_gamma(k as f64 + 1.0) - ln_gamma((t - k) as f64 + 1.0)
                + k as f64 * p.ln()
                + (t - k) as f64 * (1.0 - p).ln();
            let q = gamma / (1.0 - gamma * k as f64 / t as f64);
            if (q - qs).abs() > eps {
                total += ln_pmf.exp();
            }
        }
        total
    }

    #[test]
    fn exact_failure_matches_direct_summation() {
        for (p, gamma, eps) in [(0.75, 0.9, 0.3), (0.55, 0.5, 0.05), (0.95, 0.99, 5.0), (0.9, 0.9, 0.47)] {
            for t in [1u64, 2, 7, 50, 333, 1000] {
                let a = failure_probability(p, gamma, eps, t).unwrap();
                let b = failure_by_summation(p, gamma, eps, t);
                assert!((a - b).abs() < 1e-9, "p {p} gamma {gamma} eps {eps} t {t}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn binomial_cdf_closed_forms() {
        // Bin(10, 1/2): Pr(X <= 5) = 638/1024.
        assert!((binomial_cdf(5, 10, 0.5) - 638.0 / 1024.0).abs() < 1e-13);
        // Pr(X <= 0) = (1-p)^n.
        assert!((binomial_cdf(0, 20, 0.3) - 0.7f64.powi(20)).abs() < 1e-14);
        assert!((ln_gamma(10.0) - 362_880f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn monte_carlo_agrees_with_exact() {
        // docs/theory-notes.md §4: MC with explicit transitions agrees with the exact F(T) to ±0.002 at 1e5
        // trials; here 20 000 trials, 4 sigma.
        let (p, gamma, eps, t) = (0.75, 0.9, 0.3, 100);
        let exact = mdp_failure_probability(&[vec![p]], gamma, eps, t).unwrap();
        let mc = mdp_failure_monte_carlo(&[vec![p]], gamma, eps, t, 20_000, 7).unwrap();
        let sigma = (exact * (1.0 - exact) / 20_000.0).sqrt();
        assert!((mc - exact).abs() < 4.0 * sigma, "{mc} vs {exact}");
    }

    #[test]
    fn lower_bound_holds_in_domain_with_spec_slack() {
        // docs/theory-notes.md §4: no violation for in-domain configurations; slack T_emp/ξ ≈ 9.4–10.4 at δ = 0.01.
        for (p, gamma, f) in [(0.55, 0.9, 0.1), (0.75, 0.5, 0.05), (0.75, 0.9, 0.1), (0.95, 0.99, 0.05)] {
            let eps = f * q_star(p, gamma).unwrap();
            assert!(eps <= eps_max_alternative(p, gamma).unwrap());
            let delta = 0.01;
            let xi = xi_sa(p, gamma, eps, delta, Constants::Corrected).unwrap();
            assert_eq!(first_violation(p, gamma, eps, delta, xi).unwrap(), None);
            let t_emp = empirical_sample_size(p, gamma, eps, delta, (40.0 * xi) as u64 + 100).unwrap().unwrap();
            let slack = t_emp as f64 / xi;
            assert!((9.0..11.0).contains(&slack), "p {p} gamma {gamma}: slack {slack}");
        }
    }

    #[test]
    fn the_out_of_domain_violation_of_the_spec() {
        // p = 0.95, γ = 0.5, ε = 0.0476 > ε_max = 0.0227, δ = 0.1: ξ = 2.2 but F(T) <= δ below it
        // (docs/theory-notes.md §4 quotes 0.0975 = Pr(k <= 1 | T = 2); at T = 1, k = 1 sits exactly on the
        // boundary |Q_T − Q*| = ε, so F(1) is 0.05 and the violation already happens at T = 1).
        let (p, gamma, delta) = (0.95, 0.5, 0.1);
        // ε = 0.0477, just above 0.05 Q* = 0.047619 (= Q_T(p̂ = 1) − Q*), so that p̂ = 1 does not fail.
        let eps = 0.0477;
        assert!(eps > eps_max_alternative(p, gamma).unwrap());
        let xi = xi_sa(p, gamma, eps, delta, Constants::Corrected).unwrap();
        assert!((xi - 2.2).abs() < 0.05, "{xi}");
        let f1 = failure_probability(p, gamma, eps, 1).unwrap();
        let f2 = failure_probability(p, gamma, eps, 2).unwrap();
        assert!((f1 - 0.05).abs() < 1e-12 && (f2 - 0.0975).abs() < 1e-12, "F(1) = {f1}, F(2) = {f2}");
        assert!(first_violation(p, gamma, eps, delta, xi).unwrap().is_some_and(|t| (t as f64) < xi));
    }

    #[test]
    fn pomdp_monte_carlo_is_seeded_and_sane() {
        let rho = [0.5, 0.3, 0.2];
        let col = [0.62, 0.58, 0.66];
        let a = pomdp_failure_monte_carlo(&rho, &col, 0.9, 0.1, 200, 500, 3).unwrap();
        let b = pomdp_failure_monte_carlo(&rho, &col, 0.9, 0.1, 200, 500, 3).unwrap();
        assert_eq!(a, b);
        let many = pomdp_failure_monte_carlo(&rho, &col, 0.9, 0.1, 20_000, 200, 3).unwrap();
        assert!(many < a);
    }
}
