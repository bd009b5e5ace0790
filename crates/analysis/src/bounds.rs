//! Sample-complexity lower bounds of single-choice separated-path MDPs and POMDPs (thesis §3.4,
//! eqs. (3.5)–(3.45), appendix 8.2), as restated and corrected in docs/theory-notes.md §2.
//!
//! Notation: `p[s][a]` = p_sa ∈ (½, 1), the self-transition probability of y₁(s, a); K = number of
//! decision states (rows), L = number of actions (columns), γ = `gamma`, ε = `eps`, δ = `delta`,
//! natural logarithms. Every function checks its domain and returns [`Error::Domain`] naming the
//! violated condition instead of a NaN.

use crate::error::{Result, domain};

/// The constants of Lemma 8 (Azar et al.) in ξ = p(1−p) log(1/(c₂δ)) / (c₁ α²).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Constants {
    /// c₁ = 1, c₂ = 6: what (3.7) gives, consistent with (3.9) and with Azar's 8100 (docs/theory-notes.md §0 item 1).
    #[default]
    Corrected,
    /// c₁ = 256/9, c₂ = 6: eqs. (3.8)/(3.10) verbatim (coefficient 9/1024).
    ThesisPrinted,
}

impl Constants {
    /// c₁.
    #[must_use]
    pub fn c1(self) -> f64 {
        match self {
            Constants::Corrected => 1.0,
            Constants::ThesisPrinted => 256.0 / 9.0,
        }
    }

    /// c₂.
    #[must_use]
    pub fn c2(self) -> f64 {
        6.0
    }
}

/// How ε_pol,s of the policy bound picks among the non-optimal actions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PolicyRule {
    /// ε_pol,s = min_{a ≠ a_s} ε_sa: every term stays inside the thesis's own domain (docs/theory-notes.md §0 item 10).
    #[default]
    Min,
    /// ε_pol,s = ε_{s ā_s} with ā_s = argmax_{a ≠ a_s} p_sa, the thesis's literal reading of (3.33).
    NextBest,
}

/// A total sample size: the real value before rounding and T = ⌈real⌉ (0 for real ≤ 0).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SampleSize {
    /// The bound before the ceiling.
    pub real: f64,
    /// ⌈real⌉, saturating at `u64::MAX`.
    pub t: u64,
}

impl SampleSize {
    fn from_real(real: f64) -> Self {
        let real = if real > 0.0 { real } else { 0.0 };
        let t = if real >= u64::MAX as f64 { u64::MAX } else { real.ceil() as u64 };
        SampleSize { real, t }
    }
}

/// γ₀ of Theorem 3 (Azar et al.): the hard instance p = (4γ−1)/(3γ) needs γ ≥ 0.4.
pub const GAMMA0: f64 = 0.4;

/// Azar's lower bound, thesis eq. (3.5): T = ⌈N log(N/(6δ)) / (8100 (1−γ)³ ε²)⌉.
///
/// Domain: N ≥ 1, γ ∈ [0.4, 1), ε > 0, δ ∈ (0, 1); 0 when log(N/(6δ)) ≤ 0. The unspecified ε₀, δ₀
/// are not enforced. The bound holds for every (ε, δ)-correct algorithm on the class, not for one MDP.
pub fn azar_lower_bound(n: u64, gamma: f64, eps: f64, delta: f64) -> Result<SampleSize> {
    if n < 1 {
        return Err(domain(format!("eq. (3.5) requires N >= 1, got {n}")));
    }
    if !(gamma.is_finite() && gamma < 1.0) {
        return Err(domain(format!("eq. (3.5) requires gamma < 1, got {gamma}")));
    }
    if gamma < GAMMA0 {
        return Err(domain("eq. (3.5) requires gamma >= gamma0 = 0.4"));
    }
    check_eps(eps)?;
    check_delta(delta)?;
    let n = n as f64;
    let log = (n / (6.0 * delta)).ln();
    if log <= 0.0 {
        return Ok(SampleSize::from_real(0.0));
    }
    Ok(SampleSize::from_real(n * log / (8100.0 * (1.0 - gamma).powi(3) * eps * eps)))
}

/// Q*(s, a) = γ / (1 − γ p), thesis eq. (3.6), for the state reward r(y₁) = 1 collected on every
/// transition out of a Y¹ state (docs/theory-notes.md §0 item 2). Domain p ∈ [0, 1], γ ∈ (0, 1).
pub fn q_star(p: f64, gamma: f64) -> Result<f64> {
    check_gamma(gamma)?;
    if !(0.0..=1.0).contains(&p) {
        return Err(domain(format!("p must lie in [0, 1], got {p}")));
    }
    Ok(gamma / (1.0 - gamma * p))
}

/// α = 2 (1 − γp)² ε / γ², thesis eq. (3.7).
#[must_use]
pub fn alpha(p: f64, gamma: f64, eps: f64) -> f64 {
    2.0 * (1.0 - gamma * p).powi(2) * eps / (gamma * gamma)
}

/// c(γ) = 1024 / (9 γ² (4γ − 1)), the constant of thesis eq. (3.9).
pub fn c_of_gamma(gamma: f64) -> Result<f64> {
    if !(gamma > 0.25 && gamma < 1.0) {
        return Err(domain(format!("c(gamma) requires gamma in (0.25, 1), got {gamma}")));
    }
    Ok(1024.0 / (9.0 * gamma * gamma * (4.0 * gamma - 1.0)))
}

/// Azar's hard instance p = (4γ − 1)/(3γ), thesis eq. (3.9).
pub fn azar_hard_p(gamma: f64) -> Result<f64> {
    check_gamma(gamma)?;
    Ok((4.0 * gamma - 1.0) / (3.0 * gamma))
}

/// ε_max(p, γ) = γ²(1 − p) / (2(1 − γp)²): the largest ε for which the alternative p + α of Lemma 8
/// is still a probability (docs/theory-notes.md §2, (3.7)).
pub fn eps_max_alternative(p: f64, gamma: f64) -> Result<f64> {
    check_gamma(gamma)?;
    check_p(p)?;
    Ok(gamma * gamma * (1.0 - p) / (2.0 * (1.0 - gamma * p).powi(2)))
}

/// ξ_sa(ε, δ) = p(1−p) log(1/(c₂δ)) / (c₁ α²), thesis eq. (3.10) (Lemma 8, eq. (3.7)): fewer samples
/// of (s, a) than this fail with probability > δ. 0 when δ ≥ 1/c₂ (vacuous bound).
///
/// Domain: p ∈ (½, 1), γ ∈ (0, 1), ε > 0, δ ∈ (0, 1).
pub fn xi_sa(p: f64, gamma: f64, eps: f64, delta: f64, consts: Constants) -> Result<f64> {
    check_p(p)?;
    check_gamma(gamma)?;
    check_eps(eps)?;
    check_delta(delta)?;
    Ok(xi_unchecked(p, gamma, eps, delta, consts))
}

fn xi_unchecked(p: f64, gamma: f64, eps: f64, delta: f64, consts: Constants) -> f64 {
    let log = (1.0 / (consts.c2() * delta)).ln();
    if log <= 0.0 {
        return 0.0;
    }
    let a = alpha(p, gamma, eps);
    p * (1.0 - p) * log / (consts.c1() * a * a)
}

/// The per-state breakdown of the Q-function bound (3.12)–(3.13).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct QFunctionBound {
    /// N = 3KL (the thesis's definition for this class).
    pub n: u64,
    /// ξ_M(ε, δ/(12N)) = min over pairs of ξ_sa, eq. (3.12).
    pub xi_m: f64,
    /// T = ⌈N ξ_M⌉, eq. (3.13).
    pub total: SampleSize,
}

/// Q-function bound with per-pair p_sa, thesis eqs. (3.12)–(3.13): T = ⌈N ξ_M(ε, δ/(12N))⌉ with
/// N = 3KL (`n_override` replaces N, for example by KL).
///
/// Deviation (documented, not applied): the derivable Lemma-11 form is (N/6) ξ_M(ε, 12δ/N)
/// (docs/theory-notes.md §0 item 4); the literal form is kept because it is what the thesis states.
pub fn q_function_bound(p: &[Vec<f64>], gamma: f64, eps: f64, delta: f64, consts: Constants, n_override: Option<u64>) -> Result<QFunctionBound> {
    let (k, l) = check_matrix(p)?;
    check_gamma(gamma)?;
    check_eps(eps)?;
    check_delta(delta)?;
    let n = n_override.unwrap_or(3 * (k * l) as u64);
    if n < 1 {
        return Err(domain(format!("N must be >= 1, got {n}")));
    }
    let dprime = delta / (12.0 * n as f64);
    let xi_m = p.iter().flatten().map(|&psa| xi_unchecked(psa, gamma, eps, dprime, consts)).fold(f64::INFINITY, f64::min);
    Ok(QFunctionBound { n, xi_m, total: SampleSize::from_real(n as f64 * xi_m) })
}

/// ξ_s(ε, δ) = Σ_a ξ_sa(ε, δ), thesis eq. (3.14).
pub fn xi_s(row: &[f64], gamma: f64, eps: f64, delta: f64, consts: Constants) -> Result<f64> {
    row.iter().map(|&p| xi_sa(p, gamma, eps, delta, consts)).sum()
}

/// t₊ of thesis eq. (3.16): the larger root of 2(tP_s − X)² = t log(1/δ′),
/// t₊ = [4P_sX + Λ + √(Λ² + 8P_sXΛ)] / (4P_s²), Λ = log(1/δ′).
///
/// Meaning: the Hoeffding-*sufficient* number of i.i.d. initial-state draws for Pr(n_s ≤ X) ≤ δ′
/// (eq. (3.15)); the thesis's converse reading "t ≤ t₊ ⇒ Pr > δ′" does not follow (docs/theory-notes.md §0 item 6).
/// X < 0 gives 0 (the event n_s ≤ X is impossible). Domain: P_s ∈ (0, 1], δ′ ∈ (0, 1).
pub fn visit_threshold(p_s: f64, x: f64, delta_prime: f64) -> Result<f64> {
    if !(p_s > 0.0 && p_s <= 1.0) {
        return Err(domain(format!("eq. (3.16) requires P_s in (0, 1], got {p_s}")));
    }
    if !(delta_prime > 0.0 && delta_prime < 1.0) {
        return Err(domain(format!("eq. (3.16) requires delta' in (0, 1), got {delta_prime}")));
    }
    if !x.is_finite() {
        return Err(domain(format!("eq. (3.16) requires a finite X, got {x}")));
    }
    if x < 0.0 {
        return Ok(0.0);
    }
    let lambda = (1.0 / delta_prime).ln();
    Ok((4.0 * p_s * x + lambda + (lambda * (lambda + 8.0 * p_s * x)).sqrt()) / (4.0 * p_s * p_s))
}

/// The per-state breakdown of a known-initial-distribution bound.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct KnownDistributionBound {
    /// Per-state sample requirement ξ_s (3.14), ξ′_s (3.25) or ξ″_s (3.35).
    pub per_state: Vec<f64>,
    /// t₊(P_s, per_state − η, δ/K) per state; `None` for states with P_s = 0 (never sampled).
    pub thresholds: Vec<Option<f64>>,
    /// T = ⌈max_s thresholds⌉.
    pub total: SampleSize,
}

/// Q-function bound for a known initial distribution, thesis eqs. (3.14)–(3.20):
/// T = ⌈max_{s: P_s > 0} t₊(P_s, ξ_s(ε, δ) − η, δ/K)⌉.
pub fn q_function_bound_known_distribution(
    p: &[Vec<f64>],
    init: &[f64],
    gamma: f64,
    eps: f64,
    delta: f64,
    eta: f64,
    consts: Constants,
) -> Result<KnownDistributionBound> {
    check_matrix(p)?;
    check_gamma(gamma)?;
    check_eps(eps)?;
    check_delta(delta)?;
    let per_state = p.iter().map(|row| xi_s(row, gamma, eps, delta, consts)).collect::<Result<Vec<_>>>()?;
    known_distribution(per_state, init, delta, eta)
}

fn known_distribution(per_state: Vec<f64>, init: &[f64], delta: f64, eta: f64) -> Result<KnownDistributionBound> {
    check_distribution(init, per_state.len(), "initial distribution")?;
    if !(eta.is_finite() && eta >= 0.0) {
        return Err(domain(format!("eta must be >= 0, got {eta}")));
    }
    let k = per_state.len() as f64;
    let mut thresholds = Vec::with_capacity(per_state.len());
    let mut max = 0.0f64;
    for (xi, &p_s) in per_state.iter().zip(init) {
        if p_s == 0.0 {
            thresholds.push(None);
            continue;
        }
        let t = visit_threshold(p_s, xi - eta, delta / k)?;
        max = max.max(t);
        thresholds.push(Some(t));
    }
    Ok(KnownDistributionBound { per_state, thresholds, total: SampleSize::from_real(max) })
}

/// ε_sa = γ²(p_{sa_s} − p_sa) / (2(1 − γp_sa)²), thesis eq. (3.23) solved for ε_sa: the error at
/// which Q_T(s, a) could overtake Q*(s, a_s). 0 on ties.
#[must_use]
pub fn eps_gap(p_star: f64, p: f64, gamma: f64) -> f64 {
    gamma * gamma * (p_star - p) / (2.0 * (1.0 - gamma * p).powi(2))
}

/// a_s = argmax_a p_sa (thesis eq. (3.21); Q is increasing in p); ties go to the lowest index.
#[must_use]
pub fn optimal_action(row: &[f64]) -> usize {
    let mut best = 0;
    for (a, &p) in row.iter().enumerate() {
        if p > row[best] {
            best = a;
        }
    }
    best
}

/// ε_sa for every action of every state (`None` at a = a_s), thesis eq. (3.23).
#[must_use]
pub fn eps_gaps(p: &[Vec<f64>], gamma: f64) -> Vec<Vec<Option<f64>>> {
    p.iter()
        .map(|row| {
            let a_s = optimal_action(row);
            row.iter().enumerate().map(|(a, &psa)| (a != a_s).then(|| eps_gap(row[a_s], psa, gamma))).collect()
        })
        .collect()
}

/// ξ′_s(ε, δ) = ξ_{sa_s}(ε, δ) + Σ_{a ≠ a_s} ξ_sa(max(ε, ε_sa), δ), thesis eq. (3.25).
///
/// Deviation: the thesis writes ξ_sa(ε_sa, δ), assuming ε ≤ ε_sa; max(ε, ε_sa) extends it
/// continuously where that fails (docs/theory-notes.md §2, (3.25)).
pub fn xi_prime_s(row: &[f64], gamma: f64, eps: f64, delta: f64, consts: Constants) -> Result<f64> {
    if row.is_empty() {
        return Err(domain("a state needs at least one action"));
    }
    for &p in row {
        check_p(p)?;
    }
    check_gamma(gamma)?;
    check_eps(eps)?;
    check_delta(delta)?;
    let a_s = optimal_action(row);
    let mut sum = xi_unchecked(row[a_s], gamma, eps, delta, consts);
    for (a, &p) in row.iter().enumerate() {
        if a != a_s {
            sum += xi_unchecked(p, gamma, eps.max(eps_gap(row[a_s], p, gamma)), delta, consts);
        }
    }
    Ok(sum)
}

/// The breakdown of the value-function bound (3.25)–(3.27).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ValueFunctionBound {
    /// ε_sa per state and action (`None` at a_s), eq. (3.23).
    pub eps_gaps: Vec<Vec<Option<f64>>>,
    /// ξ′_s(ε, δ/(4K)) per state, eq. (3.25).
    pub xi_prime_s: Vec<f64>,
    /// ξ′_M = min_s ξ′_s, eq. (3.27).
    pub xi_prime_m: f64,
    /// T = ⌈K ξ′_M⌉, eq. (3.26).
    pub total: SampleSize,
}

/// Value-function bound, thesis eqs. (3.25)–(3.27), read as T = ⌈K ξ′_M(ε, δ/(4K))⌉.
///
/// Deviation: (3.26) prints ξ_M where ξ′_M (3.27) is meant (docs/theory-notes.md §0 item 8); the literal δ/(4K)
/// is kept.
pub fn value_function_bound(p: &[Vec<f64>], gamma: f64, eps: f64, delta: f64, consts: Constants) -> Result<ValueFunctionBound> {
    let (k, _) = check_matrix(p)?;
    check_delta(delta)?;
    let dprime = delta / (4.0 * k as f64);
    let xi_prime_s = p.iter().map(|row| xi_prime_s(row, gamma, eps, dprime, consts)).collect::<Result<Vec<_>>>()?;
    let xi_prime_m = xi_prime_s.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(ValueFunctionBound { eps_gaps: eps_gaps(p, gamma), xi_prime_s, xi_prime_m, total: SampleSize::from_real(k as f64 * xi_prime_m) })
}

/// Value-function bound for a known initial distribution, thesis eqs. (3.28)–(3.31):
/// T = ⌈max_{s: P_s > 0} t₊(P_s, ξ′_s(ε, δ) − η, δ/K)⌉.
pub fn value_function_bound_known_distribution(
    p: &[Vec<f64>],
    init: &[f64],
    gamma: f64,
    eps: f64,
    delta: f64,
    eta: f64,
    consts: Constants,
) -> Result<KnownDistributionBound> {
    check_matrix(p)?;
    let per_state = p.iter().map(|row| xi_prime_s(row, gamma, eps, delta, consts)).collect::<Result<Vec<_>>>()?;
    known_distribution(per_state, init, delta, eta)
}

/// ε_pol,s of thesis eq. (3.33) for one state: `None` when L = 1 (no policy to get wrong).
/// Errors when the optimal action is not unique (π* not unique, ε_pol = 0).
pub fn eps_policy_s(row: &[f64], gamma: f64, rule: PolicyRule) -> Result<Option<f64>> {
    let a_s = optimal_action(row);
    if row.iter().enumerate().any(|(a, &p)| a != a_s && p == row[a_s]) {
        return Err(domain("policy bound undefined: optimal action not unique (tied p_sa)"));
    }
    if row.len() < 2 {
        return Ok(None);
    }
    let others = row.iter().enumerate().filter(|(a, _)| *a != a_s);
    Ok(Some(match rule {
        PolicyRule::Min => others.map(|(_, &p)| eps_gap(row[a_s], p, gamma)).fold(f64::INFINITY, f64::min),
        PolicyRule::NextBest => {
            let mut next = None::<usize>;
            for (a, &p) in row.iter().enumerate() {
                if a != a_s && next.is_none_or(|b| p > row[b]) {
                    next = Some(a);
                }
            }
            next.map_or(f64::INFINITY, |b| eps_gap(row[a_s], row[b], gamma))
        }
    }))
}

/// The breakdown of the optimal-policy bound (3.33)–(3.35).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PolicyBound {
    /// ε_pol,s per state (0 for L = 1).
    pub eps_policy_s: Vec<f64>,
    /// ξ″_s = ξ′_s(ε_pol,s, δ/(4K)) per state (0 for L = 1).
    pub xi_pp_s: Vec<f64>,
    /// ξ″_M = min_s ξ″_s, eq. (3.35).
    pub xi_pp_m: f64,
    /// T = ⌈K ξ″_M⌉, eq. (3.34).
    pub total: SampleSize,
}

fn xi_pp(row: &[f64], gamma: f64, delta: f64, rule: PolicyRule, consts: Constants) -> Result<(f64, f64)> {
    match eps_policy_s(row, gamma, rule)? {
        None => Ok((0.0, 0.0)),
        Some(e) => Ok((e, xi_prime_s(row, gamma, e, delta, consts)?)),
    }
}

/// Optimal-policy bound, thesis eqs. (3.32)–(3.35): T = ⌈K ξ″_M(δ/(4K))⌉,
/// ξ″_M(δ) = min_s ξ′_s(ε_pol,s, δ).
///
/// Deviation: (3.33) must read Pr(π*(s) ≠ π_T(s)) > δ; with rule [`PolicyRule::Min`] (default)
/// ε_pol,s = min_{a ≠ a_s} ε_sa because ε_sa is not monotone in p_sa (docs/theory-notes.md §0 items 9–10).
pub fn policy_bound(p: &[Vec<f64>], gamma: f64, delta: f64, rule: PolicyRule, consts: Constants) -> Result<PolicyBound> {
    let (k, _) = check_matrix(p)?;
    check_gamma(gamma)?;
    check_delta(delta)?;
    let dprime = delta / (4.0 * k as f64);
    let mut eps_policy_s = Vec::with_capacity(k);
    let mut xi_pp_s = Vec::with_capacity(k);
    for row in p {
        let (e, x) = xi_pp(row, gamma, dprime, rule, consts)?;
        eps_policy_s.push(e);
        xi_pp_s.push(x);
    }
    let xi_pp_m = xi_pp_s.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(PolicyBound { eps_policy_s, xi_pp_s, xi_pp_m, total: SampleSize::from_real(k as f64 * xi_pp_m) })
}

/// Optimal-policy bound for a known initial distribution, thesis eq. (3.36) with η restored:
/// T = ⌈max_{s: P_s > 0} t₊(P_s, ξ′_s(ε_pol,s, δ) − η, δ/K)⌉.
pub fn policy_bound_known_distribution(
    p: &[Vec<f64>],
    init: &[f64],
    gamma: f64,
    delta: f64,
    eta: f64,
    rule: PolicyRule,
    consts: Constants,
) -> Result<KnownDistributionBound> {
    check_matrix(p)?;
    check_gamma(gamma)?;
    check_delta(delta)?;
    let per_state = p.iter().map(|row| xi_pp(row, gamma, delta, rule, consts).map(|(_, x)| x)).collect::<Result<Vec<_>>>()?;
    known_distribution(per_state, init, delta, eta)
}

/// ζ_ρa(ε, δ) = 2K² max_s[ρ_s³(1 − ρ_s)] log(2/δ) / ε², thesis eq. (3.40) as printed, K = len(ρ).
pub fn zeta(rho: &[f64], eps: f64, delta: f64) -> Result<f64> {
    check_distribution(rho, rho.len(), "belief")?;
    check_eps(eps)?;
    check_delta(delta)?;
    let k = rho.len() as f64;
    Ok(2.0 * k * k * belief_moment(rho) * (2.0 / delta).ln() / (eps * eps))
}

/// m = max_s ρ_s³(1 − ρ_s), the belief statistic of eqs. (3.40) and (3.45); at most 27/256.
#[must_use]
pub fn belief_moment(rho: &[f64]) -> f64 {
    rho.iter().map(|&r| r.powi(3) * (1.0 - r)).fold(0.0, f64::max)
}

/// Which term of eq. (3.43) is the larger.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DominantTerm {
    /// The model term ξ_{s′a} (uncertainty in p).
    Model,
    /// The belief term ζ_ρa (uncertainty in ρ).
    Belief,
}

/// The breakdown of the POMDP bound (3.37)–(3.45).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PomdpBound {
    /// p_ρa = Σ_s ρ_s p_sa, the effective state of eq. (3.42).
    pub p_rho: f64,
    /// ξ_{s′a}(ε, δ) = ξ_sa(p_ρa), eq. (3.42).
    pub xi_model: f64,
    /// ζ_ρa(ε, δ), eq. (3.40).
    pub zeta: f64,
    /// ξ′_ρa = max(ξ_{s′a}, ζ_ρa), eq. (3.43) (real value, no ceiling).
    pub xi_prime: f64,
    /// Which term is the larger (model on ties).
    pub dominant: DominantTerm,
    /// m = max_s ρ_s³(1 − ρ_s).
    pub m: f64,
    /// m* of the exact form of eq. (3.45): the model term dominates iff m ≤ m*.
    pub m_star: f64,
    /// Q*(ρ, a) = Σ_s ρ_s γ/(1 − γp_sa), eq. (3.37).
    pub q_star_belief: f64,
    /// Q*(s′, a) = γ/(1 − γp_ρa) ≤ Q*(ρ, a) (Jensen; docs/theory-notes.md §0 item 13).
    pub q_star_effective: f64,
}

/// m* = p(1−p)γ⁴ log(1/(c₂δ)) / (8c₁K²(1−γp)⁴ log(2/δ)), the exact form of thesis eq. (3.45)
/// (ε cancels): the model term of (3.43) dominates iff max_s ρ_s³(1−ρ_s) ≤ m*.
pub fn pomdp_threshold_m_star(p: f64, gamma: f64, delta: f64, k: usize, consts: Constants) -> Result<f64> {
    check_p(p)?;
    check_gamma(gamma)?;
    check_delta(delta)?;
    if k == 0 {
        return Err(domain("K must be >= 1"));
    }
    let log1 = (1.0 / (consts.c2() * delta)).ln().max(0.0);
    let k = k as f64;
    Ok(p * (1.0 - p) * gamma.powi(4) * log1 / (8.0 * consts.c1() * k * k * (1.0 - gamma * p).powi(4) * (2.0 / delta).ln()))
}

/// POMDP bound for action `a` under belief ρ, thesis eqs. (3.37)–(3.43):
/// ξ′_ρa = max(ξ_{s′a}(ε, δ), ζ_ρa(ε, δ)) with the effective state p_ρa = Σ_s ρ_s p_sa.
pub fn pomdp_bound(rho: &[f64], p: &[Vec<f64>], a: usize, gamma: f64, eps: f64, delta: f64, consts: Constants) -> Result<PomdpBound> {
    let (k, l) = check_matrix(p)?;
    check_distribution(rho, k, "belief")?;
    if a >= l {
        return Err(domain(format!("action {a} out of range 0..{l}")));
    }
    check_gamma(gamma)?;
    check_eps(eps)?;
    check_delta(delta)?;
    let p_rho: f64 = rho.iter().zip(p).map(|(r, row)| r * row[a]).sum();
    let xi_model = xi_unchecked(p_rho, gamma, eps, delta, consts);
    let zeta = zeta(rho, eps, delta)?;
    let (xi_prime, dominant) = if xi_model >= zeta { (xi_model, DominantTerm::Model) } else { (zeta, DominantTerm::Belief) };
    let q_star_belief = rho.iter().zip(p).map(|(r, row)| r * gamma / (1.0 - gamma * row[a])).sum();
    Ok(PomdpBound {
        p_rho,
        xi_model,
        zeta,
        xi_prime,
        dominant,
        m: belief_moment(rho),
        m_star: pomdp_threshold_m_star(p_rho.clamp(0.5 + f64::EPSILON, 1.0 - f64::EPSILON), gamma, delta, k, consts)?,
        q_star_belief,
        q_star_effective: gamma / (1.0 - gamma * p_rho),
    })
}

/// Shannon entropy of a belief in nats, H(ρ) = −Σ ρ_s log ρ_s.
#[must_use]
pub fn belief_entropy(rho: &[f64]) -> f64 {
    -rho.iter().filter(|&&r| r > 0.0).map(|&r| r * r.ln()).sum::<f64>()
}

fn check_p(p: f64) -> Result<()> {
    check_open_interval("p", p, 0.5, 1.0)
}

fn check_gamma(gamma: f64) -> Result<()> {
    check_open_interval("gamma", gamma, 0.0, 1.0)
}

/// `Error::Domain` naming `name` unless `lo < value < hi` (NaN fails too).
fn check_open_interval(name: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if !(value > lo && value < hi) {
        return Err(domain(format!("{name} must lie in ({lo}, {hi}), got {value}")));
    }
    Ok(())
}

fn check_eps(eps: f64) -> Result<()> {
    if !(eps > 0.0 && eps.is_finite()) {
        return Err(domain(format!("eps must be > 0, got {eps}")));
    }
    Ok(())
}

fn check_delta(delta: f64) -> Result<()> {
    check_open_interval("delta", delta, 0.0, 1.0)
}

fn check_matrix(p: &[Vec<f64>]) -> Result<(usize, usize)> {
    let k = p.len();
    let l = p.first().map_or(0, Vec::len);
    if k == 0 || l == 0 {
        return Err(domain("the transition matrix P must have at least one state and one action"));
    }
    for (s, row) in p.iter().enumerate() {
        if row.len() != l {
            return Err(domain(format!("P is ragged: state {s} has {} actions, state 0 has {l}", row.len())));
        }
        for (a, &psa) in row.iter().enumerate() {
            if !(psa > 0.5 && psa < 1.0) {
                return Err(domain(format!("p must lie in (0.5, 1), got {psa} at (s, a) = ({s}, {a})")));
            }
        }
    }
    Ok((k, l))
}

fn check_distribution(v: &[f64], len: usize, what: &str) -> Result<()> {
    if v.len() != len {
        return Err(domain(format!("{what} has {} entries, expected {len}", v.len())));
    }
    if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
        return Err(domain(format!("{what} has a negative or non-finite entry {x}")));
    }
    let sum: f64 = v.iter().sum();
    if (sum - 1.0).abs() > 1e-9 {
        return Err(domain(format!("{what} must sum to 1 (within 1e-9), sums to {sum}")));
    }
    Ok(())
}
