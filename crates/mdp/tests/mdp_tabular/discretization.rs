//! Grid discretisation of continuous-state models (thesis §2.1.2) against closed forms: for
//! affine dynamics and a reward linear in the state, V* is affine, multilinear interpolation
//! represents it exactly, so the discretised values at the nodes are exact.

use gomdp_mdp::{
    ConditionStatus, DiscretizationConfig, StateGrid, ValueIterationConfig, backward_induction, discounted_gomdp_report, discretize_discounted,
    discretize_finite_horizon, value_iteration,
};

const G: f64 = 0.9;

/// x' = (0.5 x + 0.25, 0.8 y + 0.1), r = x + 2 y: V(x, y) = Vx(x) + 2 Vy(y) with
/// Vx(x) = 0.5 / (1 - g) + (x - 0.5) / (1 - 0.5 g) and Vy(y) = 0.5 / (1 - g) + (y - 0.5) / (1 - 0.8 g).
fn closed_form(x: f64, y: f64) -> f64 {
    let vx = 0.5 / (1.0 - G) + (x - 0.5) / (1.0 - 0.5 * G);
    let vy = 0.5 / (1.0 - G) + (y - 0.5) / (1.0 - 0.8 * G);
    vx + 2.0 * vy
}

fn sampler(p: &[f64], _action: usize, _rng: &mut rand_chacha::ChaCha8Rng) -> (Vec<f64>, f64) {
    (vec![0.5 * p[0] + 0.25, 0.8 * p[1] + 0.1], p[0] + 2.0 * p[1])
}

#[test]
fn affine_dynamics_are_solved_exactly_at_the_nodes() {
    let grid = StateGrid::new(vec![0.0, 0.0], vec![1.0, 1.0], vec![11, 7]).unwrap();
    let cfg = DiscretizationConfig { samples_per_pair: 1, seed: 3 };
    let mdp = discretize_discounted(&grid, 1, sampler, |x| x[0] > 0.99 && x[1] > 0.99, G, &cfg).unwrap();
    assert_eq!(mdp.n_states(), 77);
    let sol = value_iteration(&mdp, &ValueIterationConfig { epsilon: 1e-12, max_iterations: 100_000 }, &|_, _| {}).unwrap();
    for i in 0..grid.n_points() {
        let p = grid.point(i);
        assert!((sol.values.value(i) - closed_form(p[0], p[1])).abs() < 1e-9, "node {i} at {p:?}");
    }
    // Between the nodes the interpolated value is exact too.
    assert!((grid.interpolate(sol.values.values(), &[0.33, 0.71]) - closed_form(0.33, 0.71)).abs() < 1e-9);
    // Conditions 5-6 are judged for discretised models.
    let report = discounted_gomdp_report(&mdp);
    assert_eq!(report.condition(5).unwrap().status, ConditionStatus::Holds);
    assert_eq!(report.condition(6).unwrap().status, ConditionStatus::Unverifiable);
    assert_eq!(report.condition(1).unwrap().status, ConditionStatus::Holds);
    // The reward x + 2y > 0 breaks condition 3 on transitions to non-goal nodes.
    assert_eq!(report.condition(3).unwrap().status, ConditionStatus::Fails);
}

#[test]
fn noisy_sampling_is_reproducible_for_any_thread_count() {
    let grid = StateGrid::new(vec![-1.0], vec![1.0], vec![41]).unwrap();
    let cfg = DiscretizationConfig { samples_per_pair: 64, seed: 11 };
    let noisy = |x: &[f64], a: usize, rng: &mut rand_chacha::ChaCha8Rng| {
        use rand::RngExt;
        let push = if a == 0 { -0.1 } else { 0.1 };
        (vec![x[0] + push + rng.random_range(-0.05..0.05)], -x[0].abs())
    };
    let build = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| discretize_finite_horizon(&grid, 2, 5, noisy, |x| -x[0].abs(), &cfg).unwrap())
    };
    let one = build(1);
    let two = build(2);
    assert_eq!(one, two);
    // Rows are probability vectors (validated by the constructor) and the sampled mean successor of
    // node 20 (x = 0) under action 1 is within 4 standard errors of 0.1 (noise sd 0.0289 / sqrt 64).
    let (cols, probs) = one.transition(1, 0).row(20);
    let mean: f64 = cols.iter().zip(probs).map(|(c, p)| p * grid.point(*c as usize)[0]).sum();
    assert!((mean - 0.1).abs() < 4.0 * 0.0289 / 8.0, "{mean}");
    // Pushing towards 0 is optimal: at x = 0.5 with 5 steps left, action 0.
    let sol = backward_induction(&one, &|_, _| {});
    assert_eq!(sol.policy[0].action(30), 0);
    assert_eq!(sol.policy[0].action(10), 1);
}
