//! The shipped examples: thesis Figure 2.1 exactly, and the separated-path MDP of §3.4 against
//! its closed form.

use gomdp_mdp::{
    ConditionStatus, DiscountedMdp, EvaluationMethod, FiniteHorizonMdp, PolicyIterationConfig, RewardModel, SparseMatrix, TabularModel,
    ValueIterationConfig, backward_induction, discounted_gomdp_report, evaluate_finite_horizon_policy, gomdp_report, policy_iteration, read_model,
    value_iteration,
};

use crate::common::example;

fn grid() -> FiniteHorizonMdp {
    match read_model(&example("grid3x3.json")).unwrap().model {
        TabularModel::FiniteHorizon(m) => m,
        other => panic!("grid3x3.json is {}", other.kind()),
    }
}

/// Thesis Figure 2.1: V_t(s) for t = 0..4, states row by row from the top-left (the green
/// squares). Derived by hand: from state (r, c) the goal (2, 2) is 4 - r - c moves away; with
/// 4 - t moves left and the goal absorbing, V_t(s) = 1 exactly when 4 - r - c <= 4 - t.
const FIGURE_2_1: [[f64; 9]; 5] = [
    [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
    [0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
    [0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
];

#[test]
fn figure_2_1_values_at_every_t() {
    let mdp = grid();
    assert_eq!((mdp.horizon(), mdp.n_states(), mdp.n_actions()), (4, 9, 4));
    let sol = backward_induction(&mdp, &|_, _| {});
    for (t, expected) in FIGURE_2_1.iter().enumerate() {
        assert_eq!(sol.values[t].values(), expected, "V_{t}");
    }
    // The returned decision rules attain V_t (eq. 2.13 evaluates them independently).
    let evaluated = evaluate_finite_horizon_policy(&mdp, &sol.policy).unwrap();
    assert_eq!(evaluated, sol.values);
}

#[test]
fn figure_2_1_policy_walks_into_the_goal() {
    let mdp = grid();
    let sol = backward_induction(&mdp, &|_, _| {});
    // Follow pi_t from every state with a green square at t = 0: it reaches state 8 by t = 4.
    for start in 0..9 {
        let mut state = start;
        for t in 0..4 {
            let action = sol.policy[t].action(state);
            let (cols, _) = mdp.transition(action, t).row(state);
            state = cols[0] as usize;
        }
        assert_eq!(state, 8, "from {start}");
    }
    // At t = 3 only one move is left: down from (1, 2), right from (2, 1).
    assert_eq!(sol.policy[3].action(5), 1);
    assert_eq!(sol.policy[3].action(7), 3);
    let report = gomdp_report(&TabularModel::FiniteHorizon(mdp));
    assert_eq!(report.condition(2).unwrap().status, ConditionStatus::Fails);
}

fn separated_path() -> DiscountedMdp {
    match read_model(&example("separated_path.json")).unwrap().model {
        TabularModel::Discounted(m) => m,
        other => panic!("separated_path.json is {}", other.kind()),
    }
}

#[test]
fn separated_path_matches_its_closed_form() {
    let mdp = separated_path();
    let g = mdp.discount();
    let p = [0.9, 0.8, 0.7, 0.6];
    let vi = value_iteration(&mdp, &ValueIterationConfig { epsilon: 1e-12, max_iterations: 100_000 }, &|_, _| {}).unwrap();
    let pi = policy_iteration(&mdp, &PolicyIterationConfig { evaluation: EvaluationMethod::Exact, max_iterations: 100 }, &|_, _| {}).unwrap();
    for (a, pa) in p.iter().enumerate() {
        // V*(y1(s, a)) = -p / (1 - gamma p).
        let v_y1 = -pa / (1.0 - g * pa);
        assert!((pi.values.value(1 + a) - v_y1).abs() < 1e-12);
        assert!((vi.values.value(1 + a) - v_y1).abs() <= vi.bound + 1e-12);
        // Q*(s, a) = r(s, a, y1) + gamma V*(y1) = -1 / (1 - gamma p).
        let q = mdp.expected_reward(0, a) + g * pi.values.value(1 + a);
        assert!((q + 1.0 / (1.0 - g * pa)).abs() < 1e-12);
    }
    // The optimal path is the one left soonest: argmin p.
    assert_eq!(pi.policy.action(0), 3);
    assert_eq!(vi.policy.action(0), 3);
    assert!(discounted_gomdp_report(&mdp).is_generalized_gomdp());
}

/// The thesis's literal form, +1 for every arrival in Y1, breaks condition 3 (docs/theory-notes.md §0 item 3).
#[test]
fn the_positive_reward_separated_path_is_not_a_generalized_gomdp() {
    let shipped = separated_path();
    let flipped: Vec<SparseMatrix> = (0..shipped.n_actions())
        .map(|a| {
            let RewardModel::Transition(r) = shipped.rewards() else { panic!("transition rewards") };
            let dense: Vec<Vec<f64>> = r[a].to_dense().into_iter().map(|row| row.into_iter().map(|v| -v).collect()).collect();
            SparseMatrix::from_dense(&dense).unwrap()
        })
        .collect();
    let positive = DiscountedMdp::new(shipped.transitions().to_vec(), RewardModel::Transition(flipped), shipped.discount())
        .unwrap()
        .with_goal_states(shipped.goal_states().to_vec())
        .unwrap();
    let report = discounted_gomdp_report(&positive);
    assert!(!report.is_generalized_gomdp());
    let c3 = report.condition(3).unwrap();
    assert_eq!(c3.status, ConditionStatus::Fails);
    // 4 actions x (1 move s -> y1 + 4 self-loops).
    assert_eq!(c3.violation_count, 20);
    assert_eq!(c3.violations[0], "state 0, action 0 -> state 1: reward 1 > 0");
    assert_eq!(report.condition(4).unwrap().status, ConditionStatus::Holds);
}
