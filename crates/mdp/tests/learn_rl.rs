//! Tabular RL of thesis §2.3 against the exact solvers: Q-learning (eqs. (2.22)-(2.28)) and
//! REINFORCE with a softmax policy (eqs. (2.30)-(2.34)), each with a fixed seed.

use std::path::Path;

use gomdp_mdp::learn::{
    Baseline, Exploration, LearningRate, QLearningConfig, ReinforceConfig, StartState, q_learning, q_learning_finite_horizon, reinforce,
    reinforce_finite_horizon,
};
use gomdp_mdp::sweep::{PackedMdp, RandomMdpConfig};
use gomdp_mdp::{
    DiscountedMdp, FiniteHorizonMdp, TabularModel, ValueIterationConfig, backward_induction, evaluate_finite_horizon_policy, read_model,
    value_iteration,
};

/// A small random discounted model: 6 states, 3 actions, 1-3 successors per pair.
fn small_model(discount: f64, seed: u64) -> DiscountedMdp {
    PackedMdp::random(&RandomMdpConfig { n_states: 6, n_actions: 3, min_successors: 1, max_successors: 3, discount, seed })
        .and_then(|m| m.to_discounted())
        .expect("valid random model")
}

fn exact_values(mdp: &DiscountedMdp) -> Vec<f64> {
    let sol = value_iteration(mdp, &ValueIterationConfig { epsilon: 1e-13, max_iterations: 1_000_000 }, &|_, _| {}).expect("solves");
    sol.values.values().to_vec()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

fn grid() -> FiniteHorizonMdp {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/grid3x3.json");
    match read_model(&path).expect("the shipped grid reads").model {
        TabularModel::FiniteHorizon(mdp) => mdp,
        other => panic!("grid3x3.json is not a finite-horizon model: {other:?}"),
    }
}

fn q_config(episodes: usize, learning_rate: LearningRate, seed: u64) -> QLearningConfig {
    QLearningConfig {
        episodes,
        episode_length: 50,
        learning_rate,
        exploration: Exploration { start: 1.0, end: 0.2, decay_fraction: 0.5 },
        start: StartState::Uniform,
        initial_q: 0.0,
        curve_every: 100,
        seed,
    }
}

#[test]
fn q_learning_with_the_robbins_monro_rate_reaches_v_star_within_0_05() {
    // Eq. (2.26), alpha / Visit(s, a), on a model with gamma = 0.5.
    let mdp = small_model(0.5, 3);
    let v_star = exact_values(&mdp);
    let learned = q_learning(&mdp, &q_config(8_000, LearningRate::RobbinsMonro { alpha: 1.0 }, 7)).expect("runs");
    let err = max_abs_diff(learned.values().values(), &v_star);
    assert!(err <= 0.05, "max_s |max_a Q(s, a) - V*(s)| = {err}, V* = {v_star:?}, learned {:?}", learned.values());
    // Its greedy policy is optimal: evaluated exactly it attains V*.
    let eval = gomdp_mdp::evaluate_policy(&mdp, &learned.policy(), gomdp_mdp::EvaluationMethod::Exact).expect("evaluates");
    assert!(max_abs_diff(eval.values.values(), &v_star) < 1e-9);
    assert_eq!(learned.env_steps, 8_000 * 50);
    assert_eq!(learned.visits.iter().sum::<u64>(), 8_000 * 50);
    assert_eq!(learned.curve.len(), 80);
}

#[test]
fn q_learning_with_a_polynomial_rate_reaches_v_star_where_alpha_over_n_lags() {
    // At gamma = 0.8 the rate alpha / n of eq. (2.26) converges like n^-(1 - gamma) (Szepesvari
    // 1997): after 400k steps it is still about 0.36 below V*, while alpha / n^0.7 is within 0.05,
    // at gamma = 0.8 and at gamma = 0.9.
    let mdp = small_model(0.8, 3);
    let v_star = exact_values(&mdp);
    let slow = q_learning(&mdp, &q_config(8_000, LearningRate::RobbinsMonro { alpha: 1.0 }, 7)).expect("runs");
    let fast = q_learning(&mdp, &q_config(8_000, LearningRate::Polynomial { alpha: 1.0, exponent: 0.7 }, 7)).expect("runs");
    let (slow_err, fast_err) = (max_abs_diff(slow.values().values(), &v_star), max_abs_diff(fast.values().values(), &v_star));
    assert!(fast_err <= 0.05 && slow_err > 0.2, "alpha/n^0.7: {fast_err}, alpha/n: {slow_err}");
    // alpha / n underestimates: each Q(s, a) is an average of targets that started at Q = 0.
    assert!(slow.values().values().iter().zip(&v_star).all(|(q, v)| q < v));
    let mdp = small_model(0.9, 4);
    let v_star = exact_values(&mdp);
    let learned = q_learning(&mdp, &q_config(8_000, LearningRate::Polynomial { alpha: 1.0, exponent: 0.7 }, 5)).expect("runs");
    let err = max_abs_diff(learned.values().values(), &v_star);
    assert!(err <= 0.05, "gamma 0.9: error {err}, V* = {v_star:?}");
}

#[test]
fn q_learning_is_deterministic_per_seed() {
    let mdp = small_model(0.8, 3);
    let config = q_config(300, LearningRate::RobbinsMonro { alpha: 1.0 }, 11);
    let a = q_learning(&mdp, &config).expect("runs");
    assert_eq!(a, q_learning(&mdp, &config).expect("runs"));
    let b = q_learning(&mdp, &QLearningConfig { seed: 12, ..config }).expect("runs");
    assert_ne!(a.q, b.q);
}

#[test]
fn time_indexed_q_learning_converges_on_the_figure_2_1_grid() {
    let mdp = grid();
    let exact = backward_induction(&mdp, &|_, _| {});
    let config = QLearningConfig {
        episodes: 20_000,
        episode_length: 0,
        learning_rate: LearningRate::RobbinsMonro { alpha: 1.0 },
        exploration: Exploration { start: 1.0, end: 0.3, decay_fraction: 0.5 },
        start: StartState::Uniform,
        initial_q: 0.0,
        curve_every: 200,
        seed: 2,
    };
    let learned = q_learning_finite_horizon(&mdp, &config).expect("runs");
    let values = learned.values();
    assert_eq!(values.len(), 5);
    for (t, (learned_t, exact_t)) in values.iter().zip(&exact.values).enumerate() {
        let err = max_abs_diff(learned_t.values(), exact_t.values());
        assert!(err <= 0.05, "t = {t}: learned {learned_t:?}, exact {exact_t:?}");
    }
    // Greedy decision rules reach the goal by T whenever that is possible.
    let attained = evaluate_finite_horizon_policy(&mdp, &learned.policy()).expect("evaluates");
    assert_eq!(attained[0].values(), exact.values[0].values());
    // The curve ends higher than it starts (exploration decays).
    let (first, last) = (learned.curve[0].mean_return, learned.curve.last().expect("points").mean_return);
    assert!(last > first, "curve {first} -> {last}");
}

#[test]
fn reinforce_improves_and_reaches_near_optimal_on_a_small_model() {
    let mdp = small_model(0.8, 3);
    let v_star = exact_values(&mdp);
    let j_star = v_star.iter().sum::<f64>() / v_star.len() as f64;
    let config = ReinforceConfig {
        iterations: 400,
        episodes_per_iteration: 16,
        learning_rate: 0.5,
        episode_length: 40,
        baseline: Baseline::LeaveOneOut,
        start: StartState::Uniform,
        seed: 9,
    };
    let learned = reinforce(&mdp, &config).expect("runs");
    let uniform = gomdp_mdp::learn::SoftmaxPolicy::uniform(6, 3).evaluate(&mdp).expect("evaluates");
    let j_uniform = uniform.values().iter().sum::<f64>() / 6.0;
    let values = learned.policy.evaluate(&mdp).expect("evaluates");
    let j = values.values().iter().sum::<f64>() / 6.0;
    assert!(j > j_uniform + 0.5 * (j_star - j_uniform), "J {j} did not improve on uniform {j_uniform} (J* {j_star})");
    assert!(j_star - j <= 0.02 * j_star.abs(), "J {j} not within 2% of J* {j_star}");
    assert!(j <= j_star + 1e-9);
    assert_eq!(learned.curve.len(), 400);
    assert_eq!(learned, reinforce(&mdp, &config).expect("runs"), "same seed, same run");
}

#[test]
fn finite_horizon_reinforce_learns_the_grid() {
    let mdp = grid();
    let exact = backward_induction(&mdp, &|_, _| {});
    let config = ReinforceConfig {
        iterations: 600,
        episodes_per_iteration: 16,
        learning_rate: 2.0,
        episode_length: 0,
        baseline: Baseline::LeaveOneOut,
        start: StartState::Uniform,
        seed: 4,
    };
    let learned = reinforce_finite_horizon(&mdp, &config).expect("runs");
    let values = learned.policy.evaluate(&mdp).expect("evaluates");
    let j: f64 = values[0].values().iter().sum::<f64>() / 9.0;
    let j_star: f64 = exact.values[0].values().iter().sum::<f64>() / 9.0;
    let j_uniform: f64 = gomdp_mdp::learn::TimeIndexedSoftmaxPolicy::uniform(4, 9, 4).evaluate(&mdp).expect("evaluates")[0].values().iter().sum::<f64>() / 9.0;
    assert!(j > j_uniform, "no improvement: {j} vs uniform {j_uniform}");
    assert!(j_star - j <= 0.02, "J {j} not within 0.02 of J* {j_star}");
}

#[test]
fn bad_configs_are_rejected() {
    let mdp = small_model(0.8, 3);
    let mut config = q_config(10, LearningRate::RobbinsMonro { alpha: 0.0 }, 0);
    assert_eq!(q_learning(&mdp, &config).unwrap_err().to_string(), "invalid solver option: learning rate alpha 0 must be positive and finite");
    config.learning_rate = LearningRate::RobbinsMonro { alpha: 1.0 };
    config.start = StartState::Fixed(6);
    assert_eq!(q_learning(&mdp, &config).unwrap_err().to_string(), "invalid solver option: start state 6 out of range 0..6");
    let config = ReinforceConfig {
        iterations: 1,
        episodes_per_iteration: 1,
        learning_rate: 0.1,
        episode_length: 5,
        baseline: Baseline::LeaveOneOut,
        start: StartState::Uniform,
        seed: 0,
    };
    assert!(reinforce(&mdp, &config).unwrap_err().to_string().contains("at least 2 episodes"));
}
