//! Solvers against closed forms and against each other (thesis eqs. (2.13)-(2.21)).

use proptest::prelude::*;

use gomdp_mdp::{
    DiscountedMdp, EvaluationMethod, Policy, PolicyIterationConfig, RewardModel, SparseMatrix, ValueIterationConfig, evaluate_policy, policy_iteration,
    value_iteration,
};

use crate::common::random_mdp;

/// A chain 0 -> 1 -> ... -> n-1: "advance" succeeds with probability q (else stays), "wait"
/// stays; the last state is absorbing and pays 1 per step. Closed form:
/// V*(i) = (gamma q / (1 - gamma (1 - q)))^(n-1-i) / (1 - gamma).
fn chain(n: usize, q: f64, g: f64) -> DiscountedMdp {
    let mut advance = Vec::new();
    let mut wait = Vec::new();
    for s in 0..n {
        if s + 1 < n {
            advance.push((s, s + 1, q));
            advance.push((s, s, 1.0 - q));
        } else {
            advance.push((s, s, 1.0));
        }
        wait.push((s, s, 1.0));
    }
    let mut reward = vec![0.0; n];
    reward[n - 1] = 1.0;
    DiscountedMdp::new(
        vec![SparseMatrix::from_triplets(n, n, &advance).unwrap(), SparseMatrix::from_triplets(n, n, &wait).unwrap()],
        RewardModel::StateAction(vec![reward.clone(), reward]),
        g,
    )
    .unwrap()
}

#[test]
fn chain_values_match_the_closed_form() {
    let (n, q, g) = (12, 0.7, 0.95);
    let mdp = chain(n, q, g);
    let ratio = g * q / (1.0 - g * (1.0 - q));
    let closed: Vec<f64> = (0..n).map(|i| ratio.powi((n - 1 - i) as i32) / (1.0 - g)).collect();
    let vi = value_iteration(&mdp, &ValueIterationConfig { epsilon: 1e-10, max_iterations: 100_000 }, &|_, _| {}).unwrap();
    let pi = policy_iteration(&mdp, &PolicyIterationConfig { evaluation: EvaluationMethod::Exact, max_iterations: 100 }, &|_, _| {}).unwrap();
    for (i, v) in closed.iter().enumerate() {
        assert!((vi.values.value(i) - v).abs() <= vi.bound + 1e-12, "vi state {i}");
        assert!((pi.values.value(i) - v).abs() < 1e-10, "pi state {i}");
    }
    // Advancing is optimal everywhere but in the absorbing end (a tie, lowest index).
    assert!(pi.policy.actions().iter().all(|a| *a == 0));
    let iterative =
        evaluate_policy(&mdp, &pi.policy, EvaluationMethod::Iterative { tolerance: 1e-11, max_iterations: 1_000_000 }).unwrap();
    for (i, v) in closed.iter().enumerate() {
        assert!((iterative.values.value(i) - v).abs() <= iterative.bound + 1e-12);
    }
    // Always waiting: only the end pays.
    let wait = evaluate_policy(&mdp, &Policy::new(vec![1; n]), EvaluationMethod::Exact).unwrap();
    assert_eq!(wait.values.value(0), 0.0);
    assert!((wait.values.value(n - 1) - 1.0 / (1.0 - g)).abs() < 1e-10);
}

#[test]
fn value_iteration_bound_holds_against_an_exact_solve() {
    for (seed, g) in [(1, 0.5), (2, 0.9), (3, 0.99), (4, 0.9)] {
        let mdp = random_mdp(seed, 60, 4, 5, g, seed % 2 == 0);
        let exact = policy_iteration(&mdp, &PolicyIterationConfig { evaluation: EvaluationMethod::Exact, max_iterations: 1000 }, &|_, _| {}).unwrap();
        assert!(exact.converged);
        for epsilon in [1e-2, 1e-5] {
            let vi = value_iteration(&mdp, &ValueIterationConfig { epsilon, max_iterations: 1_000_000 }, &|_, _| {}).unwrap();
            assert!(vi.converged);
            assert!(vi.bound <= epsilon * g / (1.0 - g));
            let err = vi.values.max_abs_diff(&exact.values);
            assert!(err <= vi.bound, "seed {seed} gamma {g} eps {epsilon}: error {err} > bound {}", vi.bound);
        }
    }
}

#[test]
fn value_and_policy_iteration_agree_on_random_models() {
    for seed in 10..16 {
        let g = 0.95;
        let mdp = random_mdp(seed, 80, 5, 4, g, seed % 2 == 1);
        let vi = value_iteration(&mdp, &ValueIterationConfig { epsilon: 1e-11, max_iterations: 1_000_000 }, &|_, _| {}).unwrap();
        let pi = policy_iteration(&mdp, &PolicyIterationConfig { evaluation: EvaluationMethod::Exact, max_iterations: 1000 }, &|_, _| {}).unwrap();
        assert_eq!(vi.policy, pi.policy, "seed {seed}");
        assert!(vi.values.max_abs_diff(&pi.values) <= vi.bound + 1e-9);
        // The PI bound is a Bellman residual: tiny at convergence.
        assert!(pi.bound < 1e-9, "{}", pi.bound);
        // Iterative evaluation inside PI reaches the same policy.
        let pi_iter = policy_iteration(
            &mdp,
            &PolicyIterationConfig { evaluation: EvaluationMethod::Iterative { tolerance: 1e-12, max_iterations: 1_000_000 }, max_iterations: 1000 },
            &|_, _| {},
        )
        .unwrap();
        assert_eq!(pi_iter.policy, pi.policy);
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    // 3000 states: six rayon tasks per sweep.
    let mdp = random_mdp(99, 3000, 6, 6, 0.97, true);
    let config = ValueIterationConfig { epsilon: 1e-9, max_iterations: 100_000 };
    let solve = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| value_iteration(&mdp, &config, &|_, _| {}).unwrap())
    };
    let one = solve(1);
    let two = solve(2);
    assert_eq!(one.iterations, two.iterations);
    assert_eq!(one.residual.to_bits(), two.residual.to_bits());
    assert!(one.values.values().iter().zip(two.values.values()).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert_eq!(one.policy, two.policy);
    // Policy iteration with the dense exact evaluation, too.
    let small = random_mdp(98, 300, 4, 6, 0.97, false);
    let pi_config = PolicyIterationConfig { evaluation: EvaluationMethod::Exact, max_iterations: 1000 };
    let solve_pi = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| policy_iteration(&small, &pi_config, &|_, _| {}).unwrap())
    };
    let (one, two) = (solve_pi(1), solve_pi(2));
    assert!(one.values.values().iter().zip(two.values.values()).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert_eq!(one.policy, two.policy);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, .. ProptestConfig::default() })]

    /// V* lies within [min r / (1 - gamma), max r / (1 - gamma)] (every return is a discounted
    /// sum of rewards), and VI and PI values agree within the VI bound.
    #[test]
    fn values_stay_within_the_reward_bounds(seed in 0u64..1_000_000, n_states in 2usize..40, n_actions in 1usize..5, successors in 1usize..5, g in 0.0f64..0.98, per_transition: bool) {
        let mdp = random_mdp(seed, n_states, n_actions, successors, g, per_transition);
        let (lo, hi) = mdp.reward_range();
        let pi = policy_iteration(&mdp, &PolicyIterationConfig { evaluation: EvaluationMethod::Exact, max_iterations: 1000 }, &|_, _| {}).unwrap();
        let vi = value_iteration(&mdp, &ValueIterationConfig { epsilon: 1e-9, max_iterations: 1_000_000 }, &|_, _| {}).unwrap();
        let slack = 1e-9;
        for v in pi.values.values() {
            prop_assert!(*v >= lo / (1.0 - g) - slack && *v <= hi / (1.0 - g) + slack, "{v} outside [{lo}, {hi}] / (1 - {g})");
        }
        prop_assert!(vi.values.max_abs_diff(&pi.values) <= vi.bound + 1e-9);
    }
}
