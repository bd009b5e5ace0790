//! Shared builders: random sparse MDPs with a fixed seed.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use gomdp_mdp::{DiscountedMdp, RewardModel, SparseMatrix};

/// A random MDP: every (s, a) has `successors` distinct successors with random probabilities;
/// rewards uniform in [-1, 1], per transition when `transition_rewards`, else per (s, a).
pub fn random_mdp(seed: u64, n_states: usize, n_actions: usize, successors: usize, discount: f64, transition_rewards: bool) -> DiscountedMdp {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut transitions = Vec::new();
    let mut reward_matrices = Vec::new();
    let mut state_action = vec![vec![0.0; n_states]; n_actions];
    for action_rewards in &mut state_action {
        let mut p = Vec::new();
        let mut r = Vec::new();
        for (state, state_reward) in action_rewards.iter_mut().enumerate() {
            let mut next: Vec<usize> = Vec::new();
            while next.len() < successors.min(n_states) {
                let c = rng.random_range(0..n_states);
                if !next.contains(&c) {
                    next.push(c);
                }
            }
            let weights: Vec<f64> = next.iter().map(|_| rng.random::<f64>() + 0.01).collect();
            let total: f64 = weights.iter().sum();
            for (c, w) in next.iter().zip(&weights) {
                p.push((state, *c, w / total));
                r.push((state, *c, rng.random_range(-1.0..1.0)));
            }
            *state_reward = rng.random_range(-1.0..1.0);
        }
        transitions.push(SparseMatrix::from_triplets(n_states, n_states, &p).unwrap());
        reward_matrices.push(SparseMatrix::from_triplets(n_states, n_states, &r).unwrap());
    }
    let rewards = if transition_rewards { RewardModel::Transition(reward_matrices) } else { RewardModel::StateAction(state_action) };
    DiscountedMdp::new(transitions, rewards, discount).unwrap()
}

/// Path of a shipped example.
pub fn example(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(name)
}
