//! The generalized-GOMDP report of thesis §3.2: conditions 1-4 (and 5-6 for continuous models),
//! one by one, naming every state or transition that breaks a condition.
//!
//! Rewards are judged on transitions of positive probability only: a reward on a transition that
//! never happens enters no return, so it cannot make a model more or less goal-oriented.

use std::collections::VecDeque;
use std::fmt;

use crate::format::TabularModel;
use crate::model::{ContinuousOrigin, DiscountedMdp, FiniteHorizonMdp, RewardModel};
use crate::sparse::SparseMatrix;

/// How many offending states or transitions a condition lists by name before it only counts.
pub const MAX_LISTED_VIOLATIONS: usize = 20;

/// Whether one condition holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConditionStatus {
    /// The condition holds.
    Holds,
    /// The condition is broken; the report names where.
    Fails,
    /// The condition does not concern this model (5-6 on a finite state space).
    NotApplicable,
    /// The condition cannot be decided from what the model stores.
    Unverifiable,
}

/// One condition of thesis §3.2 and its verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct ConditionReport {
    /// The condition's number in thesis §3.2 (1-6).
    pub number: u8,
    /// The condition as the thesis states it.
    pub statement: &'static str,
    /// The verdict.
    pub status: ConditionStatus,
    /// Why, in one line.
    pub reason: String,
    /// The first [`MAX_LISTED_VIOLATIONS`] offending states or transitions.
    pub violations: Vec<String>,
    /// Total number of offending states or transitions.
    pub violation_count: usize,
}

/// The generalized-GOMDP report of a model (thesis §3.2).
#[derive(Debug, Clone, PartialEq)]
pub struct GomdpReport {
    /// Conditions 1-6, in order.
    pub conditions: Vec<ConditionReport>,
    /// Facts that are not conditions of the definition but matter for goal-oriented use
    /// (goal absorption, states that cannot reach a goal).
    pub notes: Vec<String>,
}

impl fmt::Display for ConditionStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ConditionStatus::Holds => "holds",
            ConditionStatus::Fails => "FAILS",
            ConditionStatus::NotApplicable => "not applicable",
            ConditionStatus::Unverifiable => "cannot be verified",
        })
    }
}

impl GomdpReport {
    /// Whether conditions 1-4 hold: the model is a generalized GOMDP.
    #[must_use]
    pub fn is_generalized_gomdp(&self) -> bool {
        self.conditions.iter().filter(|c| c.number <= 4).all(|c| c.status == ConditionStatus::Holds)
    }

    /// Whether conditions 1-6 all hold: a continuous generalized GOMDP.
    #[must_use]
    pub fn is_continuous_generalized_gomdp(&self) -> bool {
        self.conditions.iter().all(|c| c.status == ConditionStatus::Holds)
    }

    /// The report of condition `number`.
    #[must_use]
    pub fn condition(&self, number: u8) -> Option<&ConditionReport> {
        self.conditions.iter().find(|c| c.number == number)
    }
}

impl fmt::Display for GomdpReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "generalized GOMDP (thesis §3.2): {}", if self.is_generalized_gomdp() { "yes" } else { "no" })?;
        for c in &self.conditions {
            writeln!(f, "  condition {} ({}): {} - {}", c.number, c.statement, c.status, c.reason)?;
            for v in &c.violations {
                writeln!(f, "    {v}")?;
            }
            if c.violation_count > c.violations.len() {
                writeln!(f, "    ... and {} more", c.violation_count - c.violations.len())?;
            }
        }
        for n in &self.notes {
            writeln!(f, "  note: {n}")?;
        }
        Ok(())
    }
}

/// The generalized-GOMDP report of either MDP kind.
#[must_use]
pub fn gomdp_report(model: &TabularModel) -> GomdpReport {
    match model {
        TabularModel::Discounted(m) => discounted_gomdp_report(m),
        TabularModel::FiniteHorizon(m) => finite_horizon_gomdp_report(m),
    }
}

/// The report of a discounted MDP: condition 2 (infinite horizon) holds.
#[must_use]
pub fn discounted_gomdp_report(mdp: &DiscountedMdp) -> GomdpReport {
    let horizon = ConditionReport::new(2, ConditionStatus::Holds, format!("discounted infinite horizon, gamma = {}", mdp.discount()));
    build_report(&[(mdp.transitions(), mdp.rewards())], mdp.n_states(), mdp.goal_states(), horizon, mdp.continuous_origin())
}

/// The report of a finite-horizon MDP: condition 2 (infinite horizon) fails.
#[must_use]
pub fn finite_horizon_gomdp_report(mdp: &FiniteHorizonMdp) -> GomdpReport {
    let horizon = ConditionReport::new(
        2,
        ConditionStatus::Fails,
        format!("finite horizon T = {}; a generalized GOMDP has an infinite horizon", mdp.horizon()),
    );
    let n_layers = if mdp.is_time_homogeneous() { 1 } else { mdp.horizon() };
    let layers: Vec<(&[SparseMatrix], &RewardModel)> = (0..n_layers).map(|t| (mdp.transitions_at(t), mdp.rewards_at(t))).collect();
    let mut report = build_report(&layers, mdp.n_states(), mdp.goal_states(), horizon, mdp.continuous_origin());
    if mdp.terminal_rewards().iter().any(|r| *r != 0.0) {
        report.notes.push("the terminal reward r_T is not part of the generalized-GOMDP definition; it is not judged by conditions 3-4".into());
    }
    report
}

impl ConditionReport {
    fn new(number: u8, status: ConditionStatus, reason: String) -> Self {
        ConditionReport { number, statement: STATEMENTS[usize::from(number) - 1], status, reason, violations: Vec::new(), violation_count: 0 }
    }

    fn add_violation(&mut self, text: impl FnOnce() -> String) {
        if self.violations.len() < MAX_LISTED_VIOLATIONS {
            self.violations.push(text());
        }
        self.violation_count += 1;
    }
}

const STATEMENTS: [&str; 6] = [
    "a non-empty set of goal states G",
    "an infinite horizon",
    "r(s, a, s') <= 0 for every s' outside G",
    "r(s, a, g) >= 0 for every goal g in G",
    "S and A compact subsets of R^n (continuous models)",
    "r continuous on S x A x (S \\ G) (continuous models)",
];

fn build_report(
    layers: &[(&[SparseMatrix], &RewardModel)],
    n_states: usize,
    goal_states: &[usize],
    horizon: ConditionReport,
    origin: Option<&ContinuousOrigin>,
) -> GomdpReport {
    let mut is_goal = vec![false; n_states];
    for g in goal_states {
        is_goal[*g] = true;
    }
    let time_label = |t: usize| if layers.len() > 1 { format!(", t {t}") } else { String::new() };
    let goals = if goal_states.is_empty() {
        ConditionReport::new(1, ConditionStatus::Fails, "no goal states declared (field goal_states)".into())
    } else {
        ConditionReport::new(1, ConditionStatus::Holds, format!("{} goal state(s): {:?}", goal_states.len(), goal_states))
    };
    let mut outside = ConditionReport::new(3, ConditionStatus::Holds, "every transition to a non-goal state has reward <= 0".into());
    let mut into_goal = ConditionReport::new(4, ConditionStatus::Holds, "every transition into a goal has reward >= 0".into());
    for (t, (transitions, rewards)) in layers.iter().enumerate() {
        for (action, p) in transitions.iter().enumerate() {
            for state in 0..n_states {
                let (cols, probs) = p.row(state);
                for (next, prob) in cols.iter().zip(probs) {
                    let next = *next as usize;
                    if *prob <= 0.0 {
                        continue;
                    }
                    let r = rewards.reward(state, action, next);
                    if !is_goal[next] && r > 0.0 {
                        outside.add_violation(|| format!("state {state}, action {action} -> state {next}{}: reward {r} > 0", time_label(t)));
                    } else if is_goal[next] && r < 0.0 {
                        into_goal.add_violation(|| format!("state {state}, action {action} -> goal {next}{}: reward {r} < 0", time_label(t)));
                    }
                }
            }
        }
    }
    for c in [&mut outside, &mut into_goal] {
        if c.violation_count > 0 {
            c.status = ConditionStatus::Fails;
            c.reason = format!("{} transition(s) of positive probability break it", c.violation_count);
        }
    }
    if goal_states.is_empty() {
        into_goal.reason = "holds vacuously: there are no goals".into();
    }
    let (compact, continuity) = continuity_conditions(origin);
    let mut notes = Vec::new();
    absorption_notes(layers, goal_states, &mut notes);
    reachability_note(layers, n_states, &is_goal, goal_states, &mut notes);
    GomdpReport { conditions: vec![goals, horizon, outside, into_goal, compact, continuity], notes }
}

fn continuity_conditions(origin: Option<&ContinuousOrigin>) -> (ConditionReport, ConditionReport) {
    let Some(origin) = origin else {
        let reason = "finite state space; conditions 5-6 concern continuous models".to_string();
        return (ConditionReport::new(5, ConditionStatus::NotApplicable, reason.clone()), ConditionReport::new(6, ConditionStatus::NotApplicable, reason));
    };
    let mut compact = ConditionReport::new(
        5,
        ConditionStatus::Holds,
        format!("S is the closed box {:?} x {:?} (compact); A is finite (compact)", origin.lower, origin.upper),
    );
    for (d, (lo, hi)) in origin.lower.iter().zip(&origin.upper).enumerate() {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            compact.add_violation(|| format!("dimension {d}: bounds [{lo}, {hi}] are not a bounded interval"));
        }
    }
    if compact.violation_count > 0 {
        compact.status = ConditionStatus::Fails;
        compact.reason = "the state box is not bounded".into();
    }
    let continuity = ConditionReport::new(
        6,
        ConditionStatus::Unverifiable,
        "the continuous reward is known only through samples of the transition sampler, so its continuity cannot be checked here".into(),
    );
    (compact, continuity)
}

/// Goals absorbing with zero reward, as in the GOMDPs the thesis generalises (docs/theory-notes.md §1, item 4).
fn absorption_notes(layers: &[(&[SparseMatrix], &RewardModel)], goal_states: &[usize], notes: &mut Vec<String>) {
    let mut not_absorbing = Vec::new();
    let mut paying = Vec::new();
    for (transitions, rewards) in layers {
        for (action, p) in transitions.iter().enumerate() {
            for &g in goal_states {
                if p.get(g, g) < 1.0 - crate::validate::ROW_SUM_TOLERANCE {
                    not_absorbing.push(format!("goal {g} under action {action}"));
                } else if rewards.reward(g, action, g) != 0.0 {
                    paying.push(format!("goal {g} under action {action} (reward {})", rewards.reward(g, action, g)));
                }
            }
        }
    }
    let list = |v: &[String]| {
        let shown: Vec<&str> = v.iter().take(MAX_LISTED_VIOLATIONS).map(String::as_str).collect();
        let more = if v.len() > shown.len() { format!(", ... and {} more", v.len() - shown.len()) } else { String::new() };
        format!("{}{more}", shown.join(", "))
    };
    if !not_absorbing.is_empty() {
        notes.push(format!("goals are not absorbing (allowed by §3.2, unlike classic GOMDPs): {}", list(&not_absorbing)));
    }
    if !paying.is_empty() {
        notes.push(format!("absorbing goals with non-zero reward for staying: {}", list(&paying)));
    }
}

/// States from which no policy can reach a goal (no successful policy exists from them, §3.2.1).
fn reachability_note(layers: &[(&[SparseMatrix], &RewardModel)], n_states: usize, is_goal: &[bool], goal_states: &[usize], notes: &mut Vec<String>) {
    if goal_states.is_empty() {
        return;
    }
    // Reverse graph over the union of all actions and time steps.
    let mut predecessors: Vec<Vec<usize>> = vec![Vec::new(); n_states];
    for (transitions, _) in layers {
        for p in *transitions {
            for state in 0..n_states {
                let (cols, probs) = p.row(state);
                for (next, prob) in cols.iter().zip(probs) {
                    if *prob > 0.0 {
                        predecessors[*next as usize].push(state);
                    }
                }
            }
        }
    }
    let mut reached = is_goal.to_vec();
    let mut queue: VecDeque<usize> = goal_states.iter().copied().collect();
    while let Some(s) = queue.pop_front() {
        for &p in &predecessors[s] {
            if !reached[p] {
                reached[p] = true;
                queue.push_back(p);
            }
        }
    }
    let cut_off: Vec<usize> = (0..n_states).filter(|s| !reached[*s]).collect();
    if !cut_off.is_empty() {
        let shown: Vec<String> = cut_off.iter().take(MAX_LISTED_VIOLATIONS).map(ToString::to_string).collect();
        notes.push(format!(
            "{} state(s) cannot reach any goal under any policy, so no policy is successful from them: {}{}",
            cut_off.len(),
            shown.join(", "),
            if cut_off.len() > shown.len() { ", ..." } else { "" }
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 0 -> 1 -> 2 (goal, absorbing); state 3 is isolated.
    fn line(step_reward: f64, goal_reward: f64) -> DiscountedMdp {
        let p = SparseMatrix::from_dense(&[
            vec![0.0, 1.0, 0.0, 0.0],
            vec![0.0, 0.0, 1.0, 0.0],
            vec![0.0, 0.0, 1.0, 0.0],
            vec![0.0, 0.0, 0.0, 1.0],
        ])
        .unwrap();
        let r = SparseMatrix::from_dense(&[
            vec![0.0, step_reward, 0.0, 0.0],
            vec![0.0, 0.0, goal_reward, 0.0],
            vec![0.0, 0.0, 0.0, 0.0],
            vec![0.0, 0.0, 0.0, -1.0],
        ])
        .unwrap();
        DiscountedMdp::new(vec![p], RewardModel::Transition(vec![r]), 0.9).unwrap().with_goal_states(vec![2]).unwrap()
    }

    #[test]
    fn a_cost_to_go_model_is_a_generalized_gomdp() {
        let report = discounted_gomdp_report(&line(-1.0, 1.0));
        assert!(report.is_generalized_gomdp(), "{report}");
        assert_eq!(report.condition(5).unwrap().status, ConditionStatus::NotApplicable);
        assert_eq!(report.notes, vec!["1 state(s) cannot reach any goal under any policy, so no policy is successful from them: 3".to_string()]);
    }

    #[test]
    fn each_broken_condition_names_its_transition() {
        let report = discounted_gomdp_report(&line(0.5, -2.0));
        assert!(!report.is_generalized_gomdp());
        let c3 = report.condition(3).unwrap();
        assert_eq!(c3.status, ConditionStatus::Fails);
        assert_eq!(c3.violations, vec!["state 0, action 0 -> state 1: reward 0.5 > 0".to_string()]);
        let c4 = report.condition(4).unwrap();
        assert_eq!(c4.violations, vec!["state 1, action 0 -> goal 2: reward -2 < 0".to_string()]);
        let no_goals = discounted_gomdp_report(&DiscountedMdp::new(vec![SparseMatrix::from_dense(&[vec![1.0]]).unwrap()], RewardModel::StateAction(vec![vec![0.0]]), 0.5).unwrap());
        assert_eq!(no_goals.condition(1).unwrap().status, ConditionStatus::Fails);
    }

    #[test]
    fn finite_horizon_models_fail_condition_two() {
        let p = SparseMatrix::from_dense(&[vec![1.0]]).unwrap();
        let mdp = FiniteHorizonMdp::time_homogeneous(3, vec![p], RewardModel::StateAction(vec![vec![0.0]]), vec![1.0]).unwrap().with_goal_states(vec![0]).unwrap();
        let report = finite_horizon_gomdp_report(&mdp);
        assert_eq!(report.condition(2).unwrap().status, ConditionStatus::Fails);
        assert_eq!(report.condition(2).unwrap().reason, "finite horizon T = 3; a generalized GOMDP has an infinite horizon");
        assert!(!report.is_generalized_gomdp());
    }
}
