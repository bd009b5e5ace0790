//! Property tests on random POMDPs: the belief filter stays on the simplex, exact DP equals an
//! independent enumeration of policy trees and stays within the reward bounds, point-based DP is
//! exact on reachable beliefs and a lower bound elsewhere, QMDP is an upper bound, and the
//! discounted value-iteration bound of thesis eq. (2.54) holds.

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use gomdp_mdp::{SparseMatrix, backward_induction, value_iteration};
use gomdp_mdp::pomdp::{
    Belief, BoundKind, DiscountedPomdp, ExactConfig, FiniteHorizonPomdp, Labels, PbviConfig, PomdpStage, ValueIterationConfig,
    qmdp_discounted, qmdp_finite_horizon, reachable_beliefs, solve_discounted_exact, solve_discounted_pbvi, solve_finite_horizon,
    solve_finite_horizon_pbvi,
};

/// A random row-stochastic `n_rows x n_cols` matrix; about a third of the entries are zero.
fn stochastic(rng: &mut ChaCha8Rng, n_rows: usize, n_cols: usize) -> SparseMatrix {
    let rows: Vec<Vec<f64>> = (0..n_rows)
        .map(|_| {
            let mut row: Vec<f64> =
                (0..n_cols).map(|_| if rng.random::<f64>() < 0.33 { 0.0 } else { rng.random::<f64>() }).collect();
            if row.iter().all(|x| *x == 0.0) {
                row[rng.random_range(0..n_cols)] = 1.0;
            }
            let sum: f64 = row.iter().sum();
            row.iter_mut().for_each(|x| *x /= sum);
            row
        })
        .collect();
    SparseMatrix::from_dense(&rows).unwrap()
}

fn random_belief(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
    let mut b: Vec<f64> = (0..n).map(|_| -(1.0 - rng.random::<f64>()).ln()).collect();
    let sum: f64 = b.iter().sum();
    b.iter_mut().for_each(|x| *x /= sum);
    b
}

fn random_stage(rng: &mut ChaCha8Rng, labels: &Labels) -> PomdpStage {
    let (s, a, o) = (labels.states.len(), labels.actions.len(), labels.observations.len());
    PomdpStage::new(
        (0..a).map(|_| stochastic(rng, s, s)).collect(),
        (0..a).map(|_| stochastic(rng, s, o)).collect(),
        (0..a).map(|_| (0..s).map(|_| rng.random::<f64>() * 2.0 - 1.0).collect()).collect(),
        labels,
    )
    .unwrap()
}

/// A random finite-horizon POMDP; time-varying when `seed` is odd.
fn random_finite(seed: u64, n_states: usize, n_obs: usize, horizon: usize) -> FiniteHorizonPomdp {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let labels = Labels::numbered(n_states, 2, n_obs);
    let n_stages = if seed % 2 == 1 { horizon } else { 1 };
    let stages = (0..n_stages).map(|_| random_stage(&mut rng, &labels)).collect();
    let terminal = (0..n_states).map(|_| rng.random::<f64>()).collect();
    let b0 = random_belief(&mut rng, n_states);
    FiniteHorizonPomdp::new(horizon, stages, terminal, b0, labels).unwrap()
}

fn random_discounted(seed: u64, n_states: usize, discount: f64) -> DiscountedPomdp {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let labels = Labels::numbered(n_states, 2, 2);
    let stage = random_stage(&mut rng, &labels);
    let b0 = random_belief(&mut rng, n_states);
    DiscountedPomdp::new(stage, discount, b0, labels).unwrap()
}

/// Value vectors of every policy tree from epoch `t` to `T`, enumerated from the dense model:
/// `α(s) = r_t(s, a) + Σ_s' P_t(s, s'|a) Σ_o B_t(s', o|a) α_o(s')`, with `r_T` at `t = T`.
fn policy_trees(model: &FiniteHorizonPomdp, t: usize) -> Vec<Vec<f64>> {
    if t == model.horizon() {
        return vec![model.terminal_reward().to_vec()];
    }
    let sub = policy_trees(model, t + 1);
    let stage = model.stage(t);
    let (n_states, n_obs) = (model.n_states(), model.n_observations());
    let mut out = Vec::new();
    for a in 0..model.n_actions() {
        let p = stage.transition(a).to_dense();
        let b = stage.observation(a).to_dense();
        for choice in 0..sub.len().pow(n_obs as u32) {
            let pick: Vec<usize> = (0..n_obs).map(|o| choice / sub.len().pow(o as u32) % sub.len()).collect();
            out.push(
                (0..n_states)
                    .map(|s| {
                        let mut future = 0.0;
                        for sp in 0..n_states {
                            for (o, &k) in pick.iter().enumerate() {
                                future += p[s][sp] * b[sp][o] * sub[k][sp];
                            }
                        }
                        stage.reward(a)[s] + future
                    })
                    .collect(),
            );
        }
    }
    out
}

fn envelope(vectors: &[Vec<f64>], b: &[f64]) -> f64 {
    vectors.iter().map(|v| v.iter().zip(b).map(|(x, p)| x * p).sum::<f64>()).fold(f64::NEG_INFINITY, f64::max)
}

const EXACT: ExactConfig = ExactConfig { max_vectors: 200_000 };

proptest! {
    // Fixed seeds: the same cases on every run, so a failure reproduces and CI time is bounded.
    #![proptest_config(ProptestConfig { cases: 12, rng_seed: RngSeed::Fixed(20261213), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn beliefs_stay_on_the_simplex(seed in 0u64..1_000_000, n_states in 2usize..6, n_obs in 2usize..4) {
        let model = random_finite(seed, n_states, n_obs, 1);
        let stage = model.stage(0);
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xbe11ef);
        let mut belief = Belief::new(model.initial_belief().to_vec()).unwrap();
        for _ in 0..50 {
            let a = rng.random_range(0..2);
            let dist = belief.observation_distribution(stage, a).unwrap();
            prop_assert!((dist.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            let possible: Vec<usize> = (0..n_obs).filter(|o| dist[*o] > 0.0).collect();
            let o = possible[rng.random_range(0..possible.len())];
            let (next, sigma) = belief.update(stage, a, o).unwrap();
            prop_assert!((sigma - dist[o]).abs() < 1e-12);
            prop_assert!(next.is_on_simplex(1e-12), "{:?}", next);
            // An observation of probability zero is an error, never a NaN belief.
            for o in (0..n_obs).filter(|o| dist[*o] == 0.0) {
                prop_assert!(belief.update(stage, a, o).is_err());
            }
            belief = next;
        }
    }

    #[test]
    fn qmdp_uses_the_underlying_mdp_values(seed in 0u64..1_000_000, n_states in 2usize..6, horizon in 1usize..5) {
        // QMDP's own MDP recursion against the MDP solvers of this crate on the underlying MDP.
        let model = random_finite(seed, n_states, 2, horizon);
        let qmdp = qmdp_finite_horizon(&model).unwrap();
        let mdp = backward_induction(&model.underlying_mdp().unwrap(), &|_, _| {});
        for t in 0..horizon {
            for s in 0..n_states {
                let point = Belief::point(n_states, s);
                prop_assert!((qmdp.value(t, point.as_slice()) - mdp.values[t].value(s)).abs() < 1e-12);
            }
        }
        let discounted = random_discounted(seed, n_states, 0.9);
        let config = ValueIterationConfig { epsilon: 1e-10, max_iterations: 10_000, max_vectors: 0 };
        let q = qmdp_discounted(&discounted, &config).unwrap();
        let vi = value_iteration(
            &discounted.underlying_mdp().unwrap(),
            &gomdp_mdp::ValueIterationConfig { epsilon: 1e-10, max_iterations: 10_000 },
            &|_, _| {},
        ).unwrap();
        for s in 0..n_states {
            let point = Belief::point(n_states, s);
            prop_assert!((q.value_function.value(point.as_slice()) - vi.values.value(s)).abs() < 1e-8);
        }
    }

    #[test]
    fn exact_dp_equals_policy_tree_enumeration_and_respects_bounds(
        seed in 0u64..1_000_000, n_states in 2usize..4, n_obs in 2usize..4, horizon in 1usize..4,
    ) {
        let horizon = if n_obs == 3 { horizon.min(2) } else { horizon };
        let model = random_finite(seed, n_states, n_obs, horizon);
        let solution = solve_finite_horizon(&model, &EXACT, &mut |_, _| {}).unwrap();
        let trees = policy_trees(&model, 0);
        let (mut lo, mut hi) = (0.0, 0.0);
        for t in 0..horizon {
            let (a, b) = model.stage(t).reward_range();
            lo += a;
            hi += b;
        }
        lo += model.terminal_reward().iter().cloned().fold(f64::INFINITY, f64::min);
        hi += model.terminal_reward().iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
        for _ in 0..40 {
            let b = random_belief(&mut rng, n_states);
            let dp = solution.value(0, &b);
            let bf = envelope(&trees, &b);
            prop_assert!((dp - bf).abs() < 1e-9, "dp {} vs enumeration {}", dp, bf);
            prop_assert!(dp >= lo - 1e-12 && dp <= hi + 1e-12, "{} outside [{}, {}]", dp, lo, hi);
        }
    }

    #[test]
    fn point_based_dp_is_exact_on_reachable_beliefs_and_qmdp_is_an_upper_bound(
        seed in 0u64..1_000_000, n_states in 2usize..5, horizon in 1usize..4,
    ) {
        let model = random_finite(seed, n_states, 2, horizon);
        let exact = solve_finite_horizon(&model, &EXACT, &mut |_, _| {}).unwrap();
        let qmdp = qmdp_finite_horizon(&model).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xb0b);
        let roots: Vec<Belief> = (0..3).map(|_| Belief::new(random_belief(&mut rng, n_states)).unwrap()).collect();
        let beliefs = reachable_beliefs(&model, &roots, horizon - 1, 10_000).unwrap();
        let pbvi = solve_finite_horizon_pbvi(&model, &beliefs).unwrap();
        for r in &roots {
            let (e, p) = (exact.value(0, r.as_slice()), pbvi.value(0, r.as_slice()));
            prop_assert!((e - p).abs() < 1e-9, "exact {} vs point-based {}", e, p);
        }
        for _ in 0..30 {
            let b = random_belief(&mut rng, n_states);
            let e = exact.value(0, &b);
            prop_assert!(pbvi.value(0, &b) <= e + 1e-9);
            prop_assert!(qmdp.value(0, &b) >= e - 1e-9, "QMDP {} below exact {}", qmdp.value(0, &b), e);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, rng_seed: RngSeed::Fixed(20261214), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    // Two states: exact discounted VI on random 3-state models can need more than 20 000
    // alpha-vectors per backup, which makes the test minutes long.
    fn discounted_value_iteration_bound_holds(seed in 0u64..1_000_000, n_states in 2usize..3) {
        let model = random_discounted(seed, n_states, 0.6);
        let coarse = ValueIterationConfig { epsilon: 0.05, max_iterations: 500, max_vectors: 200_000 };
        let tight = ValueIterationConfig { epsilon: 1e-5, max_iterations: 500, max_vectors: 20_000 };
        let v_coarse = solve_discounted_exact(&model, &coarse, &mut |_, _| {}).unwrap();
        let v_tight = solve_discounted_exact(&model, &tight, &mut |_, _| {}).unwrap();
        prop_assert!(v_coarse.converged && v_tight.converged);
        prop_assert!(v_coarse.residual <= 0.05);
        let distance = v_coarse.value_function.sup_distance(&v_tight.value_function).unwrap();
        prop_assert!(distance <= v_coarse.bound + v_tight.bound + 1e-12, "{} > {}", distance, v_coarse.bound);
        // Point-based value iteration: a lower bound whose gap certifies V*(ρ_0).
        let pbvi = solve_discounted_pbvi(
            &model,
            &PbviConfig { epsilon: 1e-6, max_iterations: 500, n_expansions: 4, max_beliefs: 32, exact_bound_max_vectors: 10_000 },
            &mut |_, _| {},
        ).unwrap();
        let b0 = model.initial_belief();
        let v_star = v_tight.value_function.value(b0);
        let v_pbvi = pbvi.value_function.value(b0);
        prop_assert!(v_pbvi <= v_star + v_tight.bound + 1e-9);
        prop_assert!(v_star <= v_pbvi + pbvi.bound + v_tight.bound + 1e-9);
        if pbvi.bound_kind == BoundKind::SupNorm {
            let distance = pbvi.value_function.sup_distance(&v_tight.value_function).unwrap();
            prop_assert!(distance <= pbvi.bound + v_tight.bound + 1e-9, "{} > {}", distance, pbvi.bound);
        }
    }
}
