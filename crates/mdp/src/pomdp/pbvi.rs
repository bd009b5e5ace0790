//! Point-based value iteration (PBVI; Pineau, Gordon and Thrun 2003) for POMDPs too large for
//! exact backups.
//!
//! The backup of thesis eq. (2.52) is evaluated only at a finite belief set `B`: at each `b ∈ B`,
//! `α_b = argmax_a [r(a) + γ Σ_o argmax_{g ∈ Γ^{a,o}} g·b]`, which costs `|A| |O| |Γ|` back-projections
//! per backup instead of an exponential cross-sum. Starting from the blind lower bound
//! `α_0 = min r / (1 − γ)`, every vector is a lower bound on the value of a concrete plan, so
//! `V_n(ρ) ≤ V*(ρ)` everywhere; paired with the QMDP upper bound this gives the certified gap at the
//! initial belief reported as the solution's bound.
//!
//! Deviation: the a-posteriori bound of thesis eq. (2.54) holds for exact backups only; for PBVI
//! the stopping rule (2.53) is applied to the largest change over `B`. The reported bound is the
//! smaller of two certified ones: the gap `V_QMDP(ρ_0) − V_n(ρ_0) ≥ V*(ρ_0) − V_n(ρ_0)` at the initial
//! belief, and, when one exact backup `HV_n` fits in `exact_bound_max_vectors`, the sup-norm bound
//! `sup_ρ |V_n − V*| ≤ sup_ρ |HV_n − V_n| / (1 − γ)` over the whole simplex.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::pomdp::alpha::{AlphaSet, AlphaVector};
use crate::pomdp::belief::{Belief, dot};
use crate::pomdp::exact::{BoundKind, DiscountedSolution, FiniteHorizonSolution, ValueIterationConfig, exact_backup};
use crate::pomdp::model::{DiscountedPomdp, FiniteHorizonPomdp, PomdpStage};
use crate::pomdp::qmdp::qmdp_upper_bound;

/// Options of discounted point-based value iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct PbviConfig {
    /// Stop backing up a belief set once `max_{b ∈ B} |V_n(b) − V_{n−1}(b)| ≤ epsilon`; positive.
    pub epsilon: f64,
    /// Most backups per belief set.
    pub max_iterations: usize,
    /// Number of belief-set expansions after the first set `{ρ_0}`; each at most doubles the set.
    pub n_expansions: usize,
    /// After convergence, try one exact backup `HV` with at most this many alpha-vectors to certify
    /// `sup_ρ |V − V*| ≤ sup_ρ |HV − V| / (1 − γ)` over the whole simplex; 0 skips the check.
    pub exact_bound_max_vectors: usize,
    /// Largest belief set.
    pub max_beliefs: usize,
}

/// Discounted PBVI from `B = {ρ_0}`, expanding `B` after each convergence: for every `b ∈ B` the
/// successor `τ(b, o, a)` (over all actions and possible observations) farthest in L1 from `B` is
/// added.
///
/// Deviation: Pineau et al. sample one successor per action (stochastic simulation); we take all
/// of them, which is deterministic and on small models such as Tiger does not stall on unlucky
/// samples.
///
/// `progress(expansion, n_expansions + 1)` is called after each belief set converges.
pub fn solve_discounted_pbvi(
    model: &DiscountedPomdp,
    config: &PbviConfig,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<DiscountedSolution> {
    if !(config.epsilon > 0.0 && config.epsilon.is_finite()) {
        return Err(Error::PomdpSolver(format!("epsilon {} must be positive and finite", config.epsilon)));
    }
    if config.max_iterations == 0 || config.max_beliefs == 0 {
        return Err(Error::PomdpSolver("max_iterations and max_beliefs must be at least 1".into()));
    }
    let gamma = model.discount();
    let stage = model.stage();
    let (r_min, _) = stage.reward_range();
    let mut gamma_set = vec![AlphaVector { action: 0, values: vec![r_min / (1.0 - gamma); model.n_states()] }];
    let mut beliefs = vec![Belief::new(model.initial_belief().to_vec())?];
    let mut iterations = 0;
    let mut residual = f64::INFINITY;
    let mut converged = false;
    for round in 0..=config.n_expansions {
        let points: Vec<Vec<f64>> = beliefs.iter().map(|b| b.as_slice().to_vec()).collect();
        converged = false;
        for _ in 0..config.max_iterations {
            let next = improving_backup(stage, &gamma_set, gamma, &points);
            residual = points
                .iter()
                .map(|b| (max_value(&next, b) - max_value(&gamma_set, b)).abs())
                .fold(0.0, f64::max);
            gamma_set = next;
            iterations += 1;
            if residual <= config.epsilon {
                converged = true;
                break;
            }
        }
        progress(round + 1, config.n_expansions + 1);
        if round < config.n_expansions {
            let grown = expand(stage, &beliefs, config.max_beliefs)?;
            if grown.len() == beliefs.len() {
                break;
            }
            beliefs = grown;
        }
    }
    let value_function = AlphaSet::new(gamma_set)?;
    let upper = qmdp_upper_bound(
        model,
        &ValueIterationConfig { epsilon: config.epsilon, max_iterations: 100_000, max_vectors: 0 },
    )?;
    let b0 = model.initial_belief();
    let mut bound = (upper.value(b0) - value_function.value(b0)).max(0.0);
    let mut bound_kind = BoundKind::InitialBeliefGap;
    if config.exact_bound_max_vectors > 0
        && let Ok(backed) = exact_backup(stage, value_function.vectors(), gamma, config.exact_bound_max_vectors)
    {
        // sup |V − V*| ≤ sup |HV − V| / (1 − γ) for any bounded V (the contraction argument behind
        // thesis eq. (2.54)); both sides are alpha-vector sets, so the sup is exact.
        let sup_norm = AlphaSet::new(backed)?.sup_distance(&value_function)? / (1.0 - gamma);
        if sup_norm < bound {
            bound = sup_norm;
            bound_kind = BoundKind::SupNorm;
        }
    }
    Ok(DiscountedSolution { value_function, iterations, residual, bound, bound_kind, converged })
}

/// Finite-horizon point-based DP: at each epoch `t = T−1, ..., 0` one point-based backup at every
/// belief of `beliefs`.
///
/// `V_t` is a lower bound on the exact value everywhere, and equals it at a belief `b` whenever
/// `beliefs` contains every belief reachable from `b` in fewer than `T − t` steps (see
/// [`reachable_beliefs`]).
pub fn solve_finite_horizon_pbvi(model: &FiniteHorizonPomdp, beliefs: &[Belief]) -> Result<FiniteHorizonSolution> {
    if beliefs.is_empty() {
        return Err(Error::PomdpSolver("point-based DP needs at least one belief".into()));
    }
    for b in beliefs {
        if b.as_slice().len() != model.n_states() {
            return Err(Error::InvalidBelief(format!(
                "belief has {} entries, the model has {} states",
                b.as_slice().len(),
                model.n_states()
            )));
        }
    }
    let points: Vec<Vec<f64>> = beliefs.iter().map(|b| b.as_slice().to_vec()).collect();
    let mut next = vec![AlphaVector { action: 0, values: model.terminal_reward().to_vec() }];
    let mut value_functions = Vec::with_capacity(model.horizon());
    for t in (0..model.horizon()).rev() {
        let current = point_backup(model.stage(t), &next, 1.0, &points);
        value_functions.push(AlphaSet::new(current.clone())?);
        next = current;
    }
    value_functions.reverse();
    Ok(FiniteHorizonSolution { value_functions, terminal_reward: model.terminal_reward().to_vec() })
}

/// Every belief reachable from `roots` in at most `depth` steps (epoch `d` uses `model.stage(d)`),
/// roots included, duplicates removed, at most `max_beliefs` of them (breadth first).
pub fn reachable_beliefs(
    model: &FiniteHorizonPomdp,
    roots: &[Belief],
    depth: usize,
    max_beliefs: usize,
) -> Result<Vec<Belief>> {
    let mut all: Vec<Belief> = Vec::new();
    let mut frontier: Vec<Belief> = Vec::new();
    for r in roots {
        if all.len() < max_beliefs && push_new(&mut all, r.clone()) {
            frontier.push(r.clone());
        }
    }
    for d in 0..depth.min(model.horizon()) {
        let stage = model.stage(d);
        let mut next_frontier = Vec::new();
        for b in &frontier {
            for succ in successors(stage, b)? {
                if all.len() >= max_beliefs {
                    return Ok(all);
                }
                if push_new(&mut all, succ.clone()) {
                    next_frontier.push(succ);
                }
            }
        }
        frontier = next_frontier;
    }
    Ok(all)
}

/// The beliefs one step from `b`: τ(b, a, o) of thesis eq. (2.41) for every action `a` and every
/// observation `o` of positive probability, action-major.
fn successors(stage: &PomdpStage, b: &Belief) -> Result<Vec<Belief>> {
    let mut out = Vec::new();
    for a in 0..stage.n_actions() {
        let dist = b.observation_distribution(stage, a)?;
        for (o, p) in dist.iter().enumerate() {
            if *p > 0.0 {
                out.push(b.update(stage, a, o)?.0);
            }
        }
    }
    Ok(out)
}

fn push_new(all: &mut Vec<Belief>, b: Belief) -> bool {
    if all.iter().any(|x| x.l1_distance(&b) < 1e-12) {
        return false;
    }
    all.push(b);
    true
}

/// One point-based backup of `next` at every point, duplicates removed.
pub(crate) fn point_backup(stage: &PomdpStage, next: &[AlphaVector], gamma: f64, points: &[Vec<f64>]) -> Vec<AlphaVector> {
    let n_states = stage.n_states();
    let n_obs = stage.n_observations();
    // projections[(a * O + o) * |Γ| + k] = γ Σ_s' P(s, s'|a) B(s', o|a) α_k(s')
    let projections: Vec<Vec<f64>> = (0..stage.n_actions() * n_obs)
        .into_par_iter()
        .flat_map_iter(|ao| {
            let (a, o) = (ao / n_obs, ao % n_obs);
            next.iter().map(move |alpha| {
                let mut values = vec![0.0; n_states];
                stage.back_project(a, o, &alpha.values, &mut values);
                values.iter_mut().for_each(|v| *v *= gamma);
                values
            })
        })
        .collect();
    let n_next = next.len();
    let backed: Vec<AlphaVector> = points
        .par_iter()
        .map(|b| {
            let mut best: Option<(f64, AlphaVector)> = None;
            for a in 0..stage.n_actions() {
                let mut values = stage.reward(a).to_vec();
                for o in 0..n_obs {
                    let block = &projections[(a * n_obs + o) * n_next..(a * n_obs + o + 1) * n_next];
                    let mut k_best = 0;
                    let mut v_best = f64::NEG_INFINITY;
                    for (k, g) in block.iter().enumerate() {
                        let v = dot(g, b);
                        if v > v_best {
                            v_best = v;
                            k_best = k;
                        }
                    }
                    values.iter_mut().zip(&block[k_best]).for_each(|(x, g)| *x += g);
                }
                let value = dot(&values, b);
                if best.as_ref().is_none_or(|(v, _)| value > *v) {
                    best = Some((value, AlphaVector { action: a, values }));
                }
            }
            best.map(|(_, v)| v).unwrap_or(AlphaVector { action: 0, values: vec![0.0; n_states] })
        })
        .collect();
    let mut unique: Vec<AlphaVector> = Vec::with_capacity(backed.len());
    for v in backed {
        if !unique.iter().any(|u| u.values == v.values) {
            unique.push(v);
        }
    }
    unique
}

/// A point-based backup that keeps, at each point, the old best vector when the backup does not
/// improve on it (as Perseus does), so `V_n(b)` never decreases on the belief set and the iteration
/// converges; every kept vector is still a lower bound on a concrete plan's value.
fn improving_backup(stage: &PomdpStage, current: &[AlphaVector], gamma: f64, points: &[Vec<f64>]) -> Vec<AlphaVector> {
    let backed = point_backup(stage, current, gamma, points);
    let mut out: Vec<AlphaVector> = Vec::with_capacity(backed.len());
    for b in points {
        let new_best = best_at(&backed, b);
        let old_best = best_at(current, b);
        let pick = if new_best.value(b) >= old_best.value(b) { new_best } else { old_best };
        if !out.iter().any(|u| u.values == pick.values) {
            out.push(pick.clone());
        }
    }
    out
}

fn best_at<'a>(vectors: &'a [AlphaVector], b: &[f64]) -> &'a AlphaVector {
    let mut best = &vectors[0];
    for v in &vectors[1..] {
        if v.value(b) > best.value(b) {
            best = v;
        }
    }
    best
}

fn max_value(vectors: &[AlphaVector], b: &[f64]) -> f64 {
    vectors.iter().map(|v| v.value(b)).fold(f64::NEG_INFINITY, f64::max)
}

fn expand(stage: &PomdpStage, beliefs: &[Belief], max_beliefs: usize) -> Result<Vec<Belief>> {
    let mut grown = beliefs.to_vec();
    for b in beliefs {
        if grown.len() >= max_beliefs {
            break;
        }
        let mut best: Option<(f64, Belief)> = None;
        for succ in successors(stage, b)? {
            let distance = grown.iter().map(|x| x.l1_distance(&succ)).fold(f64::INFINITY, f64::min);
            if best.as_ref().is_none_or(|(d, _)| distance > *d) {
                best = Some((distance, succ));
            }
        }
        if let Some((distance, succ)) = best
            && distance > 1e-9
        {
            grown.push(succ);
        }
    }
    Ok(grown)
}
