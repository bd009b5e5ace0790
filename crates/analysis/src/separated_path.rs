//! The separated-path abstraction of thesis figure 3.2 and §3.4: one choice state per decision
//! point, one action per homotopy class, each leading to a Y¹ state that loops on itself with
//! probability p and otherwise exits to a goal state in Y², as a tabular [`DiscountedMdp`].
//!
//! State layout for K decision states and L actions: decision state `s` is `s`, y₁(s, a) is
//! `K + s L + a`, y₂(s, a) is `K + K L + s L + a` (K + 2KL states; the state-action count of the thesis, N = 3KL, counts
//! the L actions of each decision state and the single action of each Y state; every state has L actions, the
//! L actions of a Y¹ or Y² state are identical, which is how a single-action state is written in a
//! tabular model with a fixed action count).

use gomdp_mdp::{DiscountedMdp, RewardModel, SparseMatrix};

use crate::error::{Error, Result};
use crate::homotopy::PathClass;

/// Which rewards the separated-path MDP pays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardForm {
    /// r = +1 on every transition out of a Y¹ state (self-loop and exit), 0 elsewhere, so that
    /// Q*(s, a) = γ/(1 − γp), thesis eq. (3.6) (docs/theory-notes.md §0 item 2). The bounds are stated for
    /// this form. It pays +1 outside goal states, so it is not a generalized GOMDP (condition 3).
    StateReward,
    /// The sign flip of the thesis's wording: r = −1 for arriving in a Y¹ state (from S or from
    /// itself), 0 on the exit into Y² and inside Y², so Q*(s, a) = −1/(1 − γp). A generalized
    /// GOMDP (conditions 3 and 4 hold; goals absorbing with zero reward); the best class is
    /// argmin p. Since Q_cost = −Q_state/γ, an accuracy ε in this form is an accuracy γε in the
    /// state-reward form: the bounds apply with ε replaced by γε.
    ///
    /// Deviation: docs/theory-notes.md §1 proposes −1 on every transition out of Y¹; that pays −1 on entering
    /// the goal and so breaks condition 4 (r(s, a, g) ≥ 0), hence the arrival form here.
    Cost,
}

/// A single-choice separated-path MDP: `p[s][a]` = p_sa, the self-transition probability of y₁(s, a).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SeparatedPathModel {
    /// p_sa per decision state (rows) and action (columns), each in [0, 1).
    pub p: Vec<Vec<f64>>,
    /// γ in (0, 1).
    pub gamma: f64,
}

impl SeparatedPathModel {
    /// Builds and checks a model: a non-empty rectangular matrix with entries in [0, 1), γ ∈ (0, 1).
    pub fn new(p: Vec<Vec<f64>>, gamma: f64) -> Result<Self> {
        let l = p.first().map_or(0, Vec::len);
        if p.is_empty() || l == 0 {
            return Err(Error::Domain("a separated-path model needs at least one state and one action".into()));
        }
        for (s, row) in p.iter().enumerate() {
            if row.len() != l {
                return Err(Error::Domain(format!("P is ragged: state {s} has {} actions, state 0 has {l}", row.len())));
            }
            if let Some(x) = row.iter().find(|x| !(**x >= 0.0 && **x < 1.0)) {
                return Err(Error::Domain(format!("p_sa must lie in [0, 1), got {x} in state {s}")));
            }
        }
        if !(gamma > 0.0 && gamma < 1.0) {
            return Err(Error::Domain(format!("gamma must lie in (0, 1), got {gamma}")));
        }
        Ok(SeparatedPathModel { p, gamma })
    }

    /// The abstraction of figure 3.2 for one start state: one action per path class. Class `i` gets
    /// the per-step success (exit) probability `success[i]` if given, else 1/ℓᵢ with ℓᵢ the length
    /// of its shortest representative, so that the expected time spent in y₁ is ℓᵢ steps; p = 1 − success.
    pub fn from_path_classes(classes: &[PathClass], success: Option<&[f64]>, gamma: f64) -> Result<Self> {
        if classes.is_empty() {
            return Err(Error::Domain("no path classes to abstract".into()));
        }
        let row: Vec<f64> = match success {
            Some(q) => {
                if q.len() != classes.len() {
                    return Err(Error::Domain(format!("{} success probabilities for {} classes", q.len(), classes.len())));
                }
                if let Some(x) = q.iter().find(|x| !(**x > 0.0 && **x <= 1.0)) {
                    return Err(Error::Domain(format!("success probabilities must lie in (0, 1], got {x}")));
                }
                q.iter().map(|q| 1.0 - q).collect()
            }
            None => classes.iter().map(|c| 1.0 - 1.0 / f64::from(c.length.max(1))).collect(),
        };
        SeparatedPathModel::new(vec![row], gamma)
    }

    /// K, the number of decision states.
    #[must_use]
    pub fn n_decision_states(&self) -> usize {
        self.p.len()
    }

    /// L, the number of actions (path classes).
    #[must_use]
    pub fn n_actions(&self) -> usize {
        self.p[0].len()
    }

    /// Q*(s, a) in the given form: γ/(1 − γp) (eq. (3.6)) or −1/(1 − γp).
    #[must_use]
    pub fn q_star(&self, form: RewardForm) -> Vec<Vec<f64>> {
        let g = self.gamma;
        self.p
            .iter()
            .map(|row| {
                row.iter()
                    .map(|&p| match form {
                        RewardForm::StateReward => g / (1.0 - g * p),
                        RewardForm::Cost => -1.0 / (1.0 - g * p),
                    })
                    .collect()
            })
            .collect()
    }

    /// The tabular MDP (K + 2KL states, goal states Y²) that the foundation's solvers accept.
    pub fn to_mdp(&self, form: RewardForm) -> Result<DiscountedMdp> {
        let (k, l) = (self.n_decision_states(), self.n_actions());
        let n = k + 2 * k * l;
        let y1 = |s: usize, a: usize| k + s * l + a;
        let y2 = |s: usize, a: usize| k + k * l + s * l + a;
        let mut transitions = Vec::with_capacity(l);
        let mut rewards = Vec::with_capacity(l);
        for action in 0..l {
            let mut p_trip = Vec::new();
            let mut r_trip = Vec::new();
            for s in 0..k {
                p_trip.push((s, y1(s, action), 1.0));
                if form == RewardForm::Cost {
                    r_trip.push((s, y1(s, action), -1.0));
                }
                for a in 0..l {
                    let (me, goal, p) = (y1(s, a), y2(s, a), self.p[s][a]);
                    if p > 0.0 {
                        p_trip.push((me, me, p));
                    }
                    p_trip.push((me, goal, 1.0 - p));
                    match form {
                        RewardForm::StateReward => {
                            r_trip.push((me, me, 1.0));
                            r_trip.push((me, goal, 1.0));
                        }
                        RewardForm::Cost => r_trip.push((me, me, -1.0)),
                    }
                    p_trip.push((goal, goal, 1.0));
                }
            }
            transitions.push(SparseMatrix::from_triplets(n, n, &p_trip)?);
            rewards.push(SparseMatrix::from_triplets(n, n, &r_trip)?);
        }
        let goals: Vec<usize> = (0..k).flat_map(|s| (0..l).map(move |a| (s, a))).map(|(s, a)| y2(s, a)).collect();
        Ok(DiscountedMdp::new(transitions, RewardModel::Transition(rewards), self.gamma)?.with_goal_states(goals)?)
    }

    /// Recognises a separated-path MDP in a tabular model written with the layout of
    /// [`SeparatedPathModel::to_mdp`] (either reward form); `None` if the model does not have it.
    #[must_use]
    pub fn recognize(mdp: &DiscountedMdp) -> Option<(SeparatedPathModel, RewardForm)> {
        let l = mdp.n_actions();
        let n = mdp.n_states();
        if l == 0 || n == 0 || !n.is_multiple_of(1 + 2 * l) {
            return None;
        }
        let k = n / (1 + 2 * l);
        let prob = |a: usize, from: usize, to: usize| {
            let (cols, vals) = mdp.transition(a).row(from);
            cols.iter().zip(vals).find(|(c, _)| **c as usize == to).map_or(0.0, |(_, v)| *v)
        };
        let reward = |a: usize, from: usize, to: usize| mdp.rewards().reward(from, a, to);
        let mut p = vec![vec![0.0; l]; k];
        let mut form = None;
        for s in 0..k {
            for a in 0..l {
                let (me, goal) = (k + s * l + a, k + k * l + s * l + a);
                if (prob(a, s, me) - 1.0).abs() > 1e-12 {
                    return None;
                }
                let psa = prob(0, me, me);
                for b in 0..l {
                    if (prob(b, me, me) - psa).abs() > 1e-12 || (prob(b, me, goal) - (1.0 - psa)).abs() > 1e-9 || (prob(b, goal, goal) - 1.0).abs() > 1e-12 {
                        return None;
                    }
                }
                let this = if reward(a, s, me) == 0.0 && reward(0, me, goal) == 1.0 && (psa == 0.0 || reward(0, me, me) == 1.0) {
                    RewardForm::StateReward
                } else if reward(a, s, me) == -1.0 && reward(0, me, goal) == 0.0 && (psa == 0.0 || reward(0, me, me) == -1.0) {
                    RewardForm::Cost
                } else {
                    return None;
                };
                if form.is_some_and(|f| f != this) {
                    return None;
                }
                form = Some(this);
                p[s][a] = psa;
            }
        }
        Some((SeparatedPathModel { p, gamma: mdp.discount() }, form?))
    }
}

/// What `gomdp check` should add for a model with the separated-path layout: which reward form it
/// has and whether that form is a generalized GOMDP (docs/theory-notes.md §0 item 3); `None` for other models.
#[must_use]
pub fn gomdp_form_note(mdp: &DiscountedMdp) -> Option<String> {
    let (model, form) = SeparatedPathModel::recognize(mdp)?;
    let (k, l) = (model.n_decision_states(), model.n_actions());
    Some(match form {
        RewardForm::StateReward => format!(
            "separated-path MDP (K = {k}, L = {l}) in the state-reward form of thesis eq. (3.6): it pays +1 on transitions between non-goal states, \
             so it is not a generalized GOMDP (condition 3); the sign-flipped cost form (`--form cost`) is one, with the same bounds at accuracy gamma*eps"
        ),
        RewardForm::Cost => format!(
            "separated-path MDP (K = {k}, L = {l}) in the cost form: a generalized GOMDP; Q*(s, a) = -1/(1 - gamma p_sa), \
             the sample-complexity bounds of thesis §3.4 apply with eps replaced by gamma*eps"
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use gomdp_mdp::{ConditionStatus, ValueIterationConfig, discounted_gomdp_report};

    fn solve(mdp: &DiscountedMdp) -> Vec<f64> {
        // Plain value iteration on Q, independent of the foundation's solver configuration.
        let n = mdp.n_states();
        let mut v = vec![0.0; n];
        for _ in 0..5000 {
            let mut next = vec![f64::NEG_INFINITY; n];
            for a in 0..mdp.n_actions() {
                for s in 0..n {
                    let (cols, vals) = mdp.transition(a).row(s);
                    let q: f64 = cols.iter().zip(vals).map(|(c, p)| p * (mdp.rewards().reward(s, a, *c as usize) + mdp.discount() * v[*c as usize])).sum();
                    next[s] = next[s].max(q);
                }
            }
            v = next;
        }
        v
    }

    #[test]
    fn values_match_eq_3_6_in_both_forms() {
        let model = SeparatedPathModel::new(vec![vec![0.9, 0.6], vec![0.7, 0.8]], 0.9).unwrap();
        for form in [RewardForm::StateReward, RewardForm::Cost] {
            let mdp = model.to_mdp(form).unwrap();
            assert_eq!(mdp.n_states(), 10);
            let v = solve(&mdp);
            let q = model.q_star(form);
            for s in 0..2 {
                let best = q[s].iter().copied().fold(f64::NEG_INFINITY, f64::max);
                assert!((v[s] - best).abs() < 1e-9, "{form:?} state {s}: {} vs {best}", v[s]);
            }
            assert_eq!(SeparatedPathModel::recognize(&mdp), Some((model.clone(), form)));
        }
        // The cost form prefers the smaller p (shorter class).
        let q = model.q_star(RewardForm::Cost);
        assert!(q[0][1] > q[0][0]);
        // The foundation's value iteration (a solver that accepts the model) agrees.
        let mdp = model.to_mdp(RewardForm::Cost).unwrap();
        let sol = gomdp_mdp::value_iteration(&mdp, &ValueIterationConfig { epsilon: 1e-10, max_iterations: 100_000 }, &|_, _| {}).unwrap();
        assert!((sol.values.value(0) - q[0][1]).abs() < 1e-6);
        assert_eq!(sol.policy.action(0), 1);
    }

    #[test]
    fn only_the_cost_form_is_a_generalized_gomdp() {
        let model = SeparatedPathModel::new(vec![vec![0.9, 0.6, 0.75]], 0.95).unwrap();
        let cond3 = |form| {
            let report = discounted_gomdp_report(&model.to_mdp(form).unwrap());
            report.conditions.iter().filter(|c| c.number == 3 || c.number == 4).map(|c| c.status).collect::<Vec<_>>()
        };
        assert_eq!(cond3(RewardForm::StateReward)[0], ConditionStatus::Fails);
        assert_eq!(cond3(RewardForm::Cost), vec![ConditionStatus::Holds, ConditionStatus::Holds]);
        assert!(gomdp_form_note(&model.to_mdp(RewardForm::StateReward).unwrap()).unwrap().contains("not a generalized GOMDP"));
        assert!(gomdp_form_note(&model.to_mdp(RewardForm::Cost).unwrap()).unwrap().contains("a generalized GOMDP"));
    }

    #[test]
    fn path_classes_map_to_probabilities() {
        let class = |length| PathClass { word: vec![], length, geodesic_count: 0, representative: vec![] };
        let m = SeparatedPathModel::from_path_classes(&[class(4), class(10)], None, 0.9).unwrap();
        assert_eq!(m.p, vec![vec![0.75, 0.9]]);
        let m = SeparatedPathModel::from_path_classes(&[class(4), class(10)], Some(&[0.5, 0.2]), 0.9).unwrap();
        assert_eq!(m.p, vec![vec![0.5, 0.8]]);
        assert!(SeparatedPathModel::from_path_classes(&[class(4)], Some(&[0.0]), 0.9).is_err());
        assert!(SeparatedPathModel::new(vec![vec![1.0]], 0.9).is_err());
    }
}
