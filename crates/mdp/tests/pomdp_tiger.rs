//! The Tiger POMDP (Kaelbling, Littman and Cassandra 1998) against hand-computed numbers and an
//! independent brute-force enumeration of policy trees; model-file rejection; controlled sensing;
//! the POMDP environment.

use gomdp_core::{Action, Env};
use gomdp_mdp::Error;
use gomdp_mdp::pomdp::{
    Belief, BoundKind, ControlledSensing, DiscountedPomdp, ExactConfig, FiniteHorizonPomdp, ObservationMode, PbviConfig,
    Pomdp, PomdpEnv, Sensor, ValueIterationConfig, qmdp_discounted, qmdp_finite_horizon, solve_discounted_exact,
    solve_discounted_pbvi, solve_finite_horizon, with_measurement_actions,
};
use gomdp_mdp::SparseMatrix;

const TIGER: &str = include_str!("../../../examples/tiger.json");
const LISTEN: usize = 0;
const HEAR_LEFT: usize = 0;
const HEAR_RIGHT: usize = 1;

fn tiger() -> DiscountedPomdp {
    Pomdp::from_json_str(TIGER).unwrap().as_discounted().unwrap().clone()
}

fn exact() -> ExactConfig {
    ExactConfig { max_vectors: 100_000 }
}

fn grid(n: usize) -> Vec<[f64; 2]> {
    (0..=n).map(|i| i as f64 / n as f64).map(|p| [p, 1.0 - p]).collect()
}

/// Value vectors of every policy tree of depth `depth` of a discounted model, by recursion over
/// trees: `α(s) = r(s, a) + γ Σ_s' P(s, s'|a) Σ_o B(s', o|a) α_o(s')`. Independent of the solver's
/// backup code: it reads only the dense model.
fn policy_tree_vectors(model: &DiscountedPomdp, depth: usize) -> Vec<Vec<f64>> {
    let stage = model.stage();
    let n_states = model.n_states();
    let n_obs = model.n_observations();
    if depth == 0 {
        return vec![vec![0.0; n_states]];
    }
    let sub = policy_tree_vectors(model, depth - 1);
    let mut out = Vec::new();
    for a in 0..model.n_actions() {
        let p = stage.transition(a).to_dense();
        let b = stage.observation(a).to_dense();
        // Every assignment of a subtree to each observation: sub.len()^O choices.
        let n_choices = sub.len().pow(n_obs as u32);
        for choice in 0..n_choices {
            let mut pick = Vec::with_capacity(n_obs);
            let mut c = choice;
            for _ in 0..n_obs {
                pick.push(c % sub.len());
                c /= sub.len();
            }
            let alpha: Vec<f64> = (0..n_states)
                .map(|s| {
                    let mut future = 0.0;
                    for sp in 0..n_states {
                        for (o, &k) in pick.iter().enumerate() {
                            future += p[s][sp] * b[sp][o] * sub[k][sp];
                        }
                    }
                    stage.reward(a)[s] + model.discount() * future
                })
                .collect();
            out.push(alpha);
        }
    }
    out
}

fn brute_force_value(vectors: &[Vec<f64>], belief: &[f64]) -> f64 {
    vectors.iter().map(|v| v.iter().zip(belief).map(|(x, p)| x * p).sum::<f64>()).fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn belief_filter_matches_hand_computation() {
    let model = tiger();
    let stage = model.stage();
    let uniform = Belief::new(model.initial_belief().to_vec()).unwrap();
    // One "hear left": 0.85 / 0.15, with σ = 0.5·0.85 + 0.5·0.15 = 0.5.
    let (b1, sigma1) = uniform.update(stage, LISTEN, HEAR_LEFT).unwrap();
    assert!((b1.as_slice()[0] - 0.85).abs() < 1e-15);
    assert!((b1.as_slice()[1] - 0.15).abs() < 1e-15);
    assert!((sigma1 - 0.5).abs() < 1e-15);
    // Two: 0.85² / (0.85² + 0.15²), σ = 0.85² + 0.15².
    let (b2, sigma2) = b1.update(stage, LISTEN, HEAR_LEFT).unwrap();
    let expected = 0.85f64.powi(2) / (0.85f64.powi(2) + 0.15f64.powi(2));
    assert!((b2.as_slice()[0] - expected).abs() < 1e-15);
    assert!((sigma2 - (0.85f64.powi(2) + 0.15f64.powi(2))).abs() < 1e-15);
    // Hearing left then right returns to uniform.
    let (b3, _) = b1.update(stage, LISTEN, HEAR_RIGHT).unwrap();
    assert!((b3.as_slice()[0] - 0.5).abs() < 1e-15);
    // Opening a door resets to uniform whatever is heard.
    let (b4, sigma4) = b2.update(stage, 1, HEAR_RIGHT).unwrap();
    assert!((b4.as_slice()[0] - 0.5).abs() < 1e-15 && (sigma4 - 0.5).abs() < 1e-15);
    // σ over observations is a distribution.
    let dist = b2.observation_distribution(stage, LISTEN).unwrap();
    assert!((dist.iter().sum::<f64>() - 1.0).abs() < 1e-15);
}

#[test]
fn impossible_observation_is_an_error_not_nan() {
    // A perfect sensor: from certainty in state 0, observation 1 cannot happen.
    let text = r#"{"format_version": 1, "kind": "discounted_pomdp", "n_states": 2, "n_actions": 1,
        "n_observations": 2, "discount": 0.9,
        "transitions": [[[1.0, 0.0], [0.0, 1.0]]],
        "observation_model": [[[1.0, 0.0], [0.0, 1.0]]],
        "rewards": {"state_action": [[0.0, 1.0]]}}"#;
    let model = Pomdp::from_json_str(text).unwrap();
    let stage = model.as_discounted().unwrap().stage();
    let certain = Belief::point(2, 0);
    match certain.update(stage, 0, 1) {
        Err(Error::ImpossibleObservation { observation: 1, action: 0 }) => {}
        other => panic!("expected ImpossibleObservation, got {other:?}"),
    }
    assert!(Belief::new(vec![0.5, 0.6]).is_err());
    assert!(Belief::new(vec![f64::NAN, 1.0]).is_err());
}

#[test]
fn exact_tiger_values_match_policy_tree_enumeration_for_horizons_1_to_3() {
    let model = tiger();
    // Hand-derived values at the uniform belief (γ = 0.95, zero terminal reward):
    // T=1: listen, −1. T=2: listen twice, −1 − 0.95. T=3: listen twice, then open the door opposite
    // two equal observations (probability 0.745, belief 0.9698: 0.7225·10 − 0.0225·100 = 4.975 in
    // total) or listen after differing ones (probability 0.255): −1.95 + 0.95²·(4.975 − 0.255).
    let hand = [-1.0, -1.95, -1.95 + 0.9025 * (4.975 - 0.255)];
    for horizon in 1..=3 {
        let solution = solve_finite_horizon(&model.truncated(horizon).unwrap(), &exact(), &mut |_, _| {}).unwrap();
        let trees = policy_tree_vectors(&model, horizon);
        for b in grid(200) {
            let dp = solution.value(0, &b);
            let bf = brute_force_value(&trees, &b);
            assert!((dp - bf).abs() < 1e-9, "T={horizon} b={b:?}: dp {dp} vs enumeration {bf}");
        }
        let v0 = solution.value(0, &[0.5, 0.5]);
        assert!((v0 - hand[horizon - 1]).abs() < 1e-9, "T={horizon}: {v0} vs {}", hand[horizon - 1]);
        // Every pruned vector is the value of some policy tree.
        for alpha in solution.value_functions[0].vectors() {
            assert!(
                trees.iter().any(|t| t.iter().zip(&alpha.values).all(|(x, y)| (x - y).abs() < 1e-9)),
                "T={horizon}: vector {alpha:?} is no policy tree's value"
            );
        }
        // The belief policy's first action: listen at the uniform belief, open the safe door when sure.
        let policy = solution.policy().unwrap();
        assert_eq!(policy.action(0, &[0.5, 0.5]), LISTEN);
        assert_eq!(policy.action(0, &[0.999, 0.001]), 2);
    }
}

#[test]
fn exact_discounted_value_iteration_bound_holds_and_pbvi_brackets_it() {
    let model = tiger();
    let loose = ValueIterationConfig { epsilon: 1.0, max_iterations: 1000, max_vectors: 100_000 };
    let tight = ValueIterationConfig { epsilon: 1e-6, max_iterations: 2000, max_vectors: 100_000 };
    let coarse = solve_discounted_exact(&model, &loose, &mut |_, _| {}).unwrap();
    let fine = solve_discounted_exact(&model, &tight, &mut |_, _| {}).unwrap();
    assert!(coarse.converged && fine.converged);
    assert_eq!(coarse.bound_kind, BoundKind::SupNorm);
    assert!((coarse.bound - coarse.residual * 0.95 / 0.05).abs() < 1e-12);
    // ||V_coarse − V*|| ≤ bound (eq. 2.54), with V* within fine.bound of V_fine.
    let distance = coarse.value_function.sup_distance(&fine.value_function).unwrap();
    assert!(distance <= coarse.bound + fine.bound, "{distance} > {} + {}", coarse.bound, fine.bound);
    assert!(fine.bound < 1e-4);
    // PBVI is a lower bound, and its gap certifies the exact value at ρ_0.
    let pbvi = solve_discounted_pbvi(
        &model,
        &PbviConfig { epsilon: 1e-4, max_iterations: 1000, n_expansions: 6, max_beliefs: 64, exact_bound_max_vectors: 0 },
        &mut |_, _| {},
    )
    .unwrap();
    let b0 = model.initial_belief();
    let v_star = fine.value_function.value(b0);
    let v_pbvi = pbvi.value_function.value(b0);
    assert!(v_pbvi <= v_star + fine.bound + 1e-9, "PBVI {v_pbvi} above V* {v_star}");
    assert!(v_star - fine.bound <= v_pbvi + pbvi.bound + 1e-9);
    // On Tiger a few dozen beliefs already recover V*(ρ_0) closely.
    assert!(v_star - v_pbvi < 0.5, "PBVI {v_pbvi} far below V* {v_star}");
    assert_eq!(pbvi.bound_kind, BoundKind::InitialBeliefGap);
    // With one exact backup the bound covers the whole simplex, and it holds.
    let certified = solve_discounted_pbvi(
        &model,
        &PbviConfig { epsilon: 1e-4, max_iterations: 1000, n_expansions: 6, max_beliefs: 64, exact_bound_max_vectors: 10_000 },
        &mut |_, _| {},
    )
    .unwrap();
    assert_eq!(certified.bound_kind, BoundKind::SupNorm);
    let distance = certified.value_function.sup_distance(&fine.value_function).unwrap();
    assert!(distance <= certified.bound + fine.bound, "{distance} > {}", certified.bound);
    assert!(certified.bound < pbvi.bound);
    // QMDP is an upper bound (it assumes the tiger's side is revealed after one step).
    let qmdp = qmdp_discounted(&model, &tight).unwrap();
    for b in grid(50) {
        assert!(qmdp.value_function.value(&b) + 1e-6 >= fine.value_function.value(&b) - fine.bound);
    }
}

#[test]
fn qmdp_finite_horizon_is_an_upper_bound_on_tiger() {
    let model = tiger().truncated(3).unwrap();
    let exact_solution = solve_finite_horizon(&model, &exact(), &mut |_, _| {}).unwrap();
    let qmdp = qmdp_finite_horizon(&model).unwrap();
    for b in grid(100) {
        assert!(qmdp.value(0, &b) >= exact_solution.value(0, &b) - 1e-12);
    }
    // At the uniform belief QMDP opens the door it believes safe half the time: value
    // max(−1 + ..., 0.5·10 + 0.5·(−100) + ...); QMDP values listening as if the next step revealed all.
    assert!(qmdp.value(0, &[0.5, 0.5]) > exact_solution.value(0, &[0.5, 0.5]));
}

fn expect_rejected(text: &str, needles: &[&str]) {
    match Pomdp::from_json_str(text) {
        Err(e) => {
            let message = e.to_string();
            for n in needles {
                assert!(message.contains(n), "message {message:?} lacks {n:?}");
            }
        }
        Ok(_) => panic!("accepted a malformed file, expected {needles:?}"),
    }
}

#[test]
fn malformed_pomdp_files_are_rejected_with_the_right_message() {
    let tiger: serde_json::Value = serde_json::from_str(TIGER).unwrap();
    let with = |pointer: &str, value: serde_json::Value| {
        let mut v = tiger.clone();
        *v.pointer_mut(pointer).unwrap() = value;
        v.to_string()
    };
    use serde_json::json;
    expect_rejected(
        &with("/observation_model/0/1", json!([0.15, 0.80])),
        &["observation_model[action 0 `listen`] row 1 `tiger-right` sums to 0.95", "expected 1 within 1e-9"],
    );
    expect_rejected(
        &with("/transitions/1/0", json!([1.2, -0.2])),
        &["transitions[action 1 `open-left`] row 0 `tiger-left` column 0: probability 1.2 outside [0, 1]", "column 1: probability -0.2"],
    );
    expect_rejected(&with("/discount", json!(1.0)), &["discount 1 outside [0, 1)"]);
    expect_rejected(&with("/initial_belief", json!([0.7, 0.7])), &["initial_belief sums to 1.4"]);
    expect_rejected(&with("/kind", json!("discounted_mdp")), &["kind \"discounted_mdp\" is not a POMDP kind"]);
    expect_rejected(&with("/format_version", json!(2)), &["format_version 2 is not supported"]);
    expect_rejected(
        &with("/observation_model/2/0", json!({"5": 1.0})),
        &["observation_model[action 2 `open-right`] row 0: index 5 out of range 0..2"],
    );
    expect_rejected(&with("/transitions/0", json!([[1.0, 0.0]])), &["transitions[action 0 `listen`] has 1 rows, expected 2"]);
    expect_rejected(&with("/rewards/state_action/1", json!([1.0])), &["rewards[action 1 `open-left`] has 1 entries"]);
    // Two problems at once: both are reported.
    let mut two = tiger.clone();
    *two.pointer_mut("/discount").unwrap() = json!(-0.5);
    *two.pointer_mut("/observation_model/0/0").unwrap() = json!([0.5, 0.6]);
    expect_rejected(&two.to_string(), &["discount -0.5", "row 0 `tiger-left` sums to 1.1"]);
    // Syntax and unknown fields.
    expect_rejected("{\"format_version\": 1,", &["cannot read pomdp file"]);
    let mut extra = tiger.clone();
    extra.as_object_mut().unwrap().insert("discont".into(), json!(0.9));
    expect_rejected(&extra.to_string(), &["unknown field `discont`"]);
    let mut fh = tiger.clone();
    *fh.pointer_mut("/kind").unwrap() = json!("finite_horizon_pomdp");
    expect_rejected(&fh.to_string(), &["discount is not a field of kind \"finite_horizon_pomdp\"", "horizon is missing"]);
}

#[test]
fn model_files_round_trip() {
    let model = Pomdp::from_json_str(TIGER).unwrap();
    let back = Pomdp::from_json_str(&model.to_json().unwrap()).unwrap();
    assert_eq!(back, model);
    // A time-varying finite-horizon model, in JSON and in TOML.
    let fh = Pomdp::FiniteHorizon(tiger().truncated(3).unwrap());
    assert_eq!(Pomdp::from_json_str(&fh.to_json().unwrap()).unwrap(), fh);
    let toml_text = toml::to_string(&fh.to_file()).unwrap();
    assert_eq!(Pomdp::from_text(&toml_text, gomdp_mdp::FileSyntax::Toml).unwrap(), fh);
    let mut both: serde_json::Value = serde_json::from_str(&fh.to_json().unwrap()).unwrap();
    both.as_object_mut().unwrap().insert("rewards".into(), serde_json::json!({"state_action": [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]}));
    expect_rejected(&both.to_string(), &["give either rewards or rewards_by_time, not both"]);
}

#[test]
fn measurement_action_value_matches_closed_form() {
    // A hidden coin that never moves; "guess-heads"/"guess-tails" earn 1 when right, leave the
    // coin and observe nothing useful. A perfect sensor costs c = 0.2. Without the sensor every
    // guess is worth 0.5, so V_T = T/2; with it, measure once and then guess right: −0.2 + (T − 1).
    let text = r#"{"format_version": 1, "kind": "finite_horizon_pomdp", "n_states": 2, "n_actions": 2,
        "n_observations": 1, "horizon": 3,
        "transitions": [[[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 1.0]]],
        "observation_model": [[[1.0], [1.0]], [[1.0], [1.0]]],
        "rewards": {"state_action": [[1.0, 0.0], [0.0, 1.0]]}}"#;
    let base = Pomdp::from_json_str(text).unwrap();
    let sensor = Sensor {
        name: "look".into(),
        readings: vec!["heads".into(), "tails".into()],
        observation: SparseMatrix::from_dense(&[vec![1.0, 0.0], vec![0.0, 1.0]]).unwrap(),
        cost: vec![0.15, 0.15],
        loss: vec![0.05, 0.05],
    };
    let sensed = with_measurement_actions(&base, std::slice::from_ref(&sensor)).unwrap();
    let sensed = sensed.as_finite_horizon().unwrap();
    assert_eq!(sensed.n_actions(), 3);
    assert_eq!(sensed.labels().observations, vec!["0", "look:heads", "look:tails"]);
    let plain = solve_finite_horizon(base.as_finite_horizon().unwrap(), &exact(), &mut |_, _| {}).unwrap();
    let with_sensor = solve_finite_horizon(sensed, &exact(), &mut |_, _| {}).unwrap();
    assert!((plain.value(0, &[0.5, 0.5]) - 1.5).abs() < 1e-12);
    assert!((with_sensor.value(0, &[0.5, 0.5]) - 1.8).abs() < 1e-12);
    assert_eq!(with_sensor.policy().unwrap().action(0, &[0.5, 0.5]), 2);
    // With two steps left the sensor does not pay: −0.2 + 1 < 1.
    assert!((with_sensor.value(1, &[0.5, 0.5]) - 1.0).abs() < 1e-12);
    // The pure controlled-sensing model of §2.4.4: with one sensor every step costs c + d (eq. 2.56).
    let pure = ControlledSensing {
        states: vec!["heads".into(), "tails".into()],
        transition: SparseMatrix::from_dense(&[vec![0.9, 0.1], vec![0.2, 0.8]]).unwrap(),
        sensors: vec![sensor],
        terminal_cost: vec![1.0, 1.0],
        initial_belief: vec![0.5, 0.5],
    };
    let fh: FiniteHorizonPomdp = pure.finite_horizon(4).unwrap();
    let v = solve_finite_horizon(&fh, &exact(), &mut |_, _| {}).unwrap().value(0, &[0.3, 0.7]);
    assert!((v - (-4.0 * 0.2 - 1.0)).abs() < 1e-12, "{v}");
}

#[test]
fn pomdp_env_runs_tiger_and_the_exact_policy_earns_its_value() {
    let model = tiger().truncated(3).unwrap();
    let solution = solve_finite_horizon(&model, &exact(), &mut |_, _| {}).unwrap();
    let policy = solution.policy().unwrap();
    let mut env = PomdpEnv::new(Pomdp::FiniteHorizon(model.clone()), ObservationMode::Belief).unwrap();
    let (obs, _) = env.reset(Some(3)).unwrap();
    assert_eq!(obs, vec![0.5, 0.5]);
    // Monte Carlo: the exact policy's mean return estimates V_0(ρ_0) (standard error ≈ 0.25).
    let n_episodes = 20_000;
    let mut total = 0.0;
    for episode in 0..n_episodes {
        let (mut obs, _) = env.reset(Some(episode)).unwrap();
        for t in 0..3 {
            // The observation is the filter's belief, in f32.
            let belief = env.belief().as_slice().to_vec();
            assert!(obs.iter().zip(&belief).all(|(o, b)| (f64::from(*o) - b).abs() < 1e-6));
            let (next, reward, terminated, truncated, _) = env.step(&Action::Discrete(policy.action(t, &belief))).unwrap();
            total += reward;
            obs = next;
            assert!(!truncated);
            assert_eq!(terminated, t == 2);
        }
        assert!(env.step(&Action::Discrete(0)).is_err());
    }
    let mean = total / n_episodes as f64;
    let v0 = solution.value(0, &[0.5, 0.5]);
    assert!((mean - v0).abs() < 1.0, "mean return {mean} vs V_0 {v0}");
    // One-hot observations, and a bad action is an error.
    let mut env = PomdpEnv::new(Pomdp::Discounted(tiger()), ObservationMode::OneHot).unwrap();
    let (obs, _) = env.reset(Some(1)).unwrap();
    assert_eq!(obs, vec![0.0, 0.0]);
    let (obs, reward, ..) = env.step(&Action::Discrete(LISTEN)).unwrap();
    assert_eq!(reward, -1.0);
    assert_eq!(obs.iter().sum::<f32>(), 1.0);
    assert!(env.step(&Action::Discrete(3)).is_err());
}

/// `gomdp pomdp solve examples/tiger.json --horizon 100000000000000` used to clone the stage once
/// per epoch and wrap `γ^t` past `i32::MAX`: the truncation names the horizon and the limit.
#[test]
fn truncating_beyond_the_horizon_limit_is_an_error_naming_both() {
    let err = tiger().truncated(100_000_000_000_000).unwrap_err().to_string();
    assert_eq!(err, format!("invalid solver option: horizon 100000000000000 is above the limit {}", gomdp_mdp::MAX_HORIZON));
    assert!(tiger().truncated(gomdp_mdp::MAX_HORIZON + 1).is_err());
    // A long truncation within the limit is built, with γ^t folded in exactly.
    let m = tiger();
    let long = m.truncated(2000).unwrap();
    assert_eq!(long.horizon(), 2000);
    let t = 1999;
    assert_eq!(long.stage(t).reward(LISTEN)[0], m.stage().reward(LISTEN)[0] * m.discount().powi(t as i32));
}
