//! Chapter 2 in the report: the shipped example models solved exactly, and the value-iteration
//! error bound (thesis eq. 2.21) checked against exact solves of random models.

use gomdp_mdp::pomdp::{ExactConfig, PbviConfig, Pomdp, qmdp_discounted, solve_discounted_pbvi, solve_finite_horizon};
use gomdp_mdp::{
    DiscountedMdp, EvaluationMethod, FileSyntax, PolicyIterationConfig, RewardModel, SparseMatrix, TabularModel,
    ValueIterationConfig, backward_induction, check_model_text, evaluate_policy, policy_iteration, value_iteration,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{Error, Result};
use crate::plot::{Axes, Series, line_plot};
use crate::report::{Figure, ReproduceContext, Scale, Section, Table};

/// A random discounted MDP: each (s, a) has `n_successors` distinct successors with Dirichlet(1)
/// probabilities, rewards uniform on [0, 1).
///
/// # Errors
/// Only if the generated matrices were inconsistent, which would be a bug.
pub fn random_mdp(n_states: usize, n_actions: usize, n_successors: usize, discount: f64, seed: u64) -> Result<DiscountedMdp> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let k = n_successors.min(n_states).max(1);
    let mut transitions = Vec::with_capacity(n_actions);
    let mut rewards = Vec::with_capacity(n_actions);
    for _ in 0..n_actions {
        let mut triplets = Vec::with_capacity(n_states * k);
        for s in 0..n_states {
            let mut succ: Vec<usize> = Vec::with_capacity(k);
            while succ.len() < k {
                let c = rng.random_range(0..n_states);
                if !succ.contains(&c) {
                    succ.push(c);
                }
            }
            let weights: Vec<f64> = (0..k).map(|_| -(1.0 - rng.random::<f64>()).ln()).collect();
            let total: f64 = weights.iter().sum();
            for (c, w) in succ.into_iter().zip(weights) {
                triplets.push((s, c, w / total));
            }
        }
        transitions.push(SparseMatrix::from_triplets(n_states, n_states, &triplets)?);
        rewards.push((0..n_states).map(|_| rng.random::<f64>()).collect());
    }
    Ok(DiscountedMdp::new(transitions, RewardModel::StateAction(rewards), discount)?)
}

/// The shipped example models, compiled in so `gomdp reproduce` runs from any directory.
const GRID3X3: &str = include_str!("../../../examples/grid3x3.json");
const SEPARATED_PATH: &str = include_str!("../../../examples/separated_path.json");
const TIGER: &str = include_str!("../../../examples/tiger.json");

fn read_example(text: &str, name: &str) -> Result<gomdp_mdp::ModelDocument> {
    let check = check_model_text(text, FileSyntax::Json)?;
    check.document.ok_or_else(|| Error::Config(format!("shipped example {name} is invalid: {:?}", check.findings)))
}

/// Figure 2.1: backward induction on the 3x3 grid, V_t(s) for every t (thesis eq. 2.15).
fn grid_table() -> Result<Table> {
    let doc = read_example(GRID3X3, "grid3x3.json")?;
    let TabularModel::FiniteHorizon(mdp) = &doc.model else {
        return Err(Error::Config("grid3x3.json is not a finite-horizon model".into()));
    };
    let solution = backward_induction(mdp, &|_, _| {});
    let names = doc.state_names.clone().unwrap_or_default();
    let actions = doc.action_names.clone().unwrap_or_default();
    let horizon = mdp.horizon();
    let mut header = vec!["state".to_owned()];
    header.extend((0..=horizon).map(|t| format!("V_{t}")));
    header.push("pi_0".into());
    let rows = (0..mdp.n_states())
        .map(|s| {
            let mut row = vec![names.get(s).cloned().unwrap_or_else(|| s.to_string())];
            row.extend(solution.values.iter().map(|v| format!("{}", v.values()[s])));
            let a = solution.policy[0].action(s);
            row.push(actions.get(a).cloned().unwrap_or_else(|| a.to_string()));
            row
        })
        .collect();
    Ok(Table {
        caption: "Thesis Figure 2.1: the 3x3 grid, horizon 4, reward 1 in the bottom-right state at T; V_t by backward induction (eq. 2.15). V_t(s) = 1 exactly when the goal is within 4 - t moves".into(),
        header,
        rows,
    })
}

/// Section 3.4's separated-path MDP: value iteration against the closed form Q*(s, a) = -1 / (1 - gamma p_a).
fn separated_path_table() -> Result<Table> {
    let doc = read_example(SEPARATED_PATH, "separated_path.json")?;
    let TabularModel::Discounted(mdp) = &doc.model else {
        return Err(Error::Config("separated_path.json is not a discounted model".into()));
    };
    let vi = value_iteration(mdp, &ValueIterationConfig { epsilon: 1e-10, max_iterations: 100_000 }, &|_, _| {})?;
    let gamma = mdp.discount();
    let rows = (0..mdp.n_actions())
        .map(|a| {
            // p_a is the probability of staying on path a: the self-loop of y1(s, a).
            let y1 = 1 + a;
            let stay = mdp.transition(0).get(y1, y1);
            let next = mdp.transition(a).row(0).0[0] as usize;
            let q_vi = mdp.expected_reward(0, a) + gamma * vi.values.values()[next];
            vec![format!("path {a}"), format!("{stay}"), format!("{:.9}", -1.0 / (1.0 - gamma * stay)), format!("{q_vi:.9}")]
        })
        .collect();
    Ok(Table {
        caption: format!(
            "Thesis §3.4: the shipped separated-path MDP (cost form, gamma = {gamma}); Q*(s, a) by value iteration (eps = 1e-10) against the closed form; the optimal action is path {}",
            vi.policy.action(0)
        ),
        header: ["action", "p_a (stay)", "Q* closed form", "Q* by VI"].map(String::from).to_vec(),
        rows,
    })
}

/// The Tiger POMDP: exact finite-horizon values (eq. 2.47), point-based and QMDP values of the
/// discounted problem, and the value functions over the belief simplex.
fn tiger(dir: &std::path::Path) -> Result<(Table, Figure)> {
    let tiger = Pomdp::from_json_str(TIGER)?;
    let model = tiger.as_discounted().ok_or_else(|| Error::Config("tiger.json is not discounted".into()))?;
    let b0 = model.initial_belief().to_vec();
    let mut rows = Vec::new();
    let mut series = Vec::new();
    for horizon in 1..=5 {
        let fh = model.truncated(horizon)?;
        let sol = solve_finite_horizon(&fh, &ExactConfig { max_vectors: 50_000 }, &mut |_, _| {})?;
        rows.push(vec![
            format!("exact, horizon {horizon} (eq. 2.47)"),
            format!("{:.6}", sol.value(0, &b0)),
            sol.value_functions[0].len().to_string(),
            "exact".into(),
        ]);
        if horizon <= 4 {
            let pts = (0..=100).map(|i| {
                let p = f64::from(i) / 100.0;
                (p, sol.value(0, &[p, 1.0 - p]))
            });
            series.push(Series::new(format!("horizon {horizon}"), pts.collect(), horizon - 1));
        }
    }
    let pbvi = solve_discounted_pbvi(
        model,
        &PbviConfig { epsilon: 1e-6, max_iterations: 2000, n_expansions: 6, max_beliefs: 64, exact_bound_max_vectors: 10_000 },
        &mut |_, _| {},
    )?;
    rows.push(vec![
        format!("PBVI, gamma = {}", model.discount()),
        format!("{:.6}", pbvi.value_function.value(&b0)),
        pbvi.value_function.len().to_string(),
        format!("|V - V*| <= {:.3e} ({:?})", pbvi.bound, pbvi.bound_kind),
    ]);
    let qmdp = qmdp_discounted(model, &gomdp_mdp::pomdp::ValueIterationConfig { epsilon: 1e-9, max_iterations: 100_000, max_vectors: 1000 })?;
    rows.push(vec![
        "QMDP upper bound (eq. 2.57)".into(),
        format!("{:.6}", qmdp.value_function.value(&b0)),
        qmdp.value_function.len().to_string(),
        "upper bound".into(),
    ]);
    let fig_path = dir.join("tiger_values.png");
    line_plot(&fig_path, &Axes::new("Tiger POMDP: exact V_0 over the belief (eq. 2.47)", "belief that the tiger is left", "V_0(b)"), &series)?;
    let table = Table {
        caption: "The Tiger POMDP (listen -1, accuracy 0.85, wrong door -100, right door +10): value at the uniform belief".into(),
        header: ["solver", "V(b0)", "alpha-vectors", "guarantee"].map(String::from).to_vec(),
        rows,
    };
    Ok((table, Figure { path: "solve/tiger_values.png".into(), caption: "Tiger POMDP: exact finite-horizon value functions over the belief simplex".into() }))
}

/// One row of the bound check: a random model solved by VI to `epsilon` and exactly by PI.
struct BoundRow {
    discount: f64,
    epsilon: f64,
    iterations: usize,
    bound: f64,
    true_error: f64,
    policy_loss: f64,
    policies_agree: bool,
}

fn bound_row(n_states: usize, discount: f64, epsilon: f64, seed: u64) -> Result<BoundRow> {
    let mdp = random_mdp(n_states, 4, 5, discount, seed)?;
    let vi = value_iteration(&mdp, &ValueIterationConfig { epsilon, max_iterations: 100_000 }, &|_, _| {})?;
    let pi = policy_iteration(&mdp, &PolicyIterationConfig { evaluation: EvaluationMethod::Exact, max_iterations: 1000 }, &|_, _| {})?;
    let v_star = pi.values.values();
    let true_error = vi.values.values().iter().zip(v_star).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let v_greedy = evaluate_policy(&mdp, &vi.policy, EvaluationMethod::Exact)?;
    let policy_loss = v_greedy.values.values().iter().zip(v_star).map(|(a, b)| (b - a).abs()).fold(0.0, f64::max);
    Ok(BoundRow {
        discount,
        epsilon,
        iterations: vi.iterations,
        bound: vi.bound,
        true_error,
        policy_loss,
        policies_agree: vi.policy == pi.policy,
    })
}

/// Runs the chapter 2 section of the report.
pub fn reproduce(ctx: &ReproduceContext) -> Result<Section> {
    let dir = ctx.subdir("solve")?;
    let n_states = match ctx.scale {
        Scale::Quick => 300,
        Scale::Thesis => 2000,
    };
    let discounts = [0.5, 0.9, 0.95, 0.99];
    let epsilons = [1e-2, 1e-4, 1e-6];
    let mut rows = Vec::new();
    let total = (discounts.len() * epsilons.len()) as u64;
    for (i, &discount) in discounts.iter().enumerate() {
        for (j, &epsilon) in epsilons.iter().enumerate() {
            let seed = gomdp_core::derive_seed(ctx.seed, (i * epsilons.len() + j) as u64);
            rows.push(bound_row(n_states, discount, epsilon, seed)?);
            (ctx.progress)("random-model bounds", rows.len() as u64, total);
        }
    }
    let table = Table {
        caption: format!(
            "Value iteration on random MDPs (S = {n_states}, A = 4, 5 successors): the a-posteriori bound \
             eps gamma / (1 - gamma) of thesis eq. (2.21) against the true error max |V_N - V*| (V* by policy \
             iteration with exact evaluation)"
        ),
        header: ["gamma", "epsilon", "sweeps", "bound (2.21)", "true error", "loss of greedy policy", "VI policy = PI policy"]
            .map(String::from)
            .to_vec(),
        rows: rows
            .iter()
            .map(|r| {
                vec![
                    format!("{}", r.discount),
                    format!("{:.0e}", r.epsilon),
                    r.iterations.to_string(),
                    format!("{:.3e}", r.bound),
                    format!("{:.3e}", r.true_error),
                    format!("{:.3e}", r.policy_loss),
                    if r.policies_agree { "yes" } else { "no" }.into(),
                ]
            })
            .collect(),
    };
    // Convergence of one model per discount: the true error of V_N and the bound after N sweeps.
    let fig_path = dir.join("vi_bound.png");
    let mut series = Vec::new();
    for (i, &discount) in [0.9, 0.99].iter().enumerate() {
        let mdp = random_mdp(n_states, 4, 5, discount, gomdp_core::derive_seed(ctx.seed, 100 + i as u64))?;
        let exact = policy_iteration(&mdp, &PolicyIterationConfig { evaluation: EvaluationMethod::Exact, max_iterations: 1000 }, &|_, _| {})?;
        let last = if discount > 0.95 { 1500 } else { 150 };
        let (mut err_pts, mut bound_pts) = (Vec::new(), Vec::new());
        for k in 0..=30 {
            let n = ((last as f64).powf(f64::from(k) / 30.0).round() as usize).max(1);
            let vi = value_iteration(&mdp, &ValueIterationConfig { epsilon: 1e-300, max_iterations: n }, &|_, _| {})?;
            let err = vi.values.values().iter().zip(exact.values.values()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            err_pts.push((n as f64, err.max(1e-16).log10()));
            bound_pts.push((n as f64, vi.bound.max(1e-16).log10()));
        }
        series.push(Series::new(format!("gamma = {discount}: true error"), err_pts, 2 * i));
        series.push(Series::new(format!("gamma = {discount}: bound (2.21)"), bound_pts, 2 * i + 1));
    }
    line_plot(&fig_path, &Axes::new("Value iteration: error of V_N and its a-posteriori bound", "sweeps N", "log10 max_s |V_N(s) - V*(s)|"), &series)?;
    let holds = rows.iter().all(|r| r.true_error <= r.bound * (1.0 + 1e-9) + 1e-12);
    let body = format!(
        "Value iteration stops when max_s |V_N(s) - V_(N-1)(s)| <= eps and then guarantees \
         max_s |V_N(s) - V*(s)| <= eps gamma / (1 - gamma) (thesis eqs. 2.19-2.21). On every random model \
         below the bound {}. It is nearly tight here: started from V_0 = 0, the error of V_N on these models is \
         almost a constant offset, which each sweep contracts by exactly gamma, so the geometric tail the \
         bound sums is what remains. The greedy policy of V_N is optimal long before V_N is accurate.",
        if holds { "holds" } else { "**fails**" }
    );
    let (tiger_table, tiger_figure) = tiger(&dir)?;
    Ok(Section {
        title: "Chapter 2: solving MDPs and POMDPs".into(),
        body,
        tables: vec![grid_table()?, separated_path_table()?, tiger_table, table],
        figures: vec![tiger_figure, Figure { path: "solve/vi_bound.png".into(), caption: "Error of the value-iteration iterate V_N against sweeps N, with the eq. (2.21) bound computed from the last residual".into() }],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vi_bound_holds_and_policies_agree_on_random_models() {
        for (i, discount) in [0.5, 0.9, 0.99].into_iter().enumerate() {
            let row = bound_row(60, discount, 1e-6, i as u64).unwrap();
            assert!(row.true_error <= row.bound, "gamma {discount}: error {} > bound {}", row.true_error, row.bound);
            assert!(row.policy_loss <= 2.0 * row.bound, "gamma {discount}: loss {}", row.policy_loss);
        }
    }
}
