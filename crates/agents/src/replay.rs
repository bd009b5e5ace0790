//! A preallocated replay buffer of transitions for the off-policy agents (DQN, SAC, TD3).
//!
//! Each row holds the observation, the action, the reward, the next observation and the
//! termination flag. With a same-step autoreset [`VecEnv`] the observation an environment returns
//! after an episode ends is already the next episode's first; the row stores the ended episode's
//! last observation ([`VecEnv::final_observations`]) instead, as SB3's and CleanRL's buffers do.
//! Only termination is stored as `done`: a truncated transition bootstraps from its next
//! observation, a terminated one does not.
//!
//! The buffer is a ring: once full, the oldest row is overwritten. Sampling is uniform over the
//! filled rows with replacement, from the caller's seeded generator.

use gomdp_core::VecEnv;
use gomdp_nn::Checkpoint;
use rand::{Rng, RngExt};

use crate::deep_error::{TrainError, TrainResult};

/// Transitions in preallocated row-major arrays.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayBuffer {
    capacity: usize,
    obs_dim: usize,
    act_dim: usize,
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    actions: Vec<f32>,
    rewards: Vec<f32>,
    terminated: Vec<f32>,
    /// The row the next transition is written to.
    pos: usize,
    /// Rows filled so far (at most `capacity`).
    len: usize,
}

/// A sampled minibatch, each array row-major with one row per sample.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReplayBatch {
    /// Observations, `batch x obs_dim`.
    pub obs: Vec<f32>,
    /// Actions, `batch x act_dim`.
    pub actions: Vec<f32>,
    /// Rewards.
    pub rewards: Vec<f32>,
    /// Next observations (the final observation of an ended episode), `batch x obs_dim`.
    pub next_obs: Vec<f32>,
    /// 1 where the transition terminated the episode (no bootstrap), else 0.
    pub terminated: Vec<f32>,
}

impl ReplayBatch {
    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// Whether the batch is empty.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }
}

impl ReplayBuffer {
    /// An empty buffer of `capacity` rows for `obs_dim`-dimensional observations and
    /// `act_dim`-dimensional actions (1 for a discrete action stored as its index).
    pub fn new(capacity: usize, obs_dim: usize, act_dim: usize) -> TrainResult<Self> {
        if capacity == 0 {
            return Err(TrainError::InvalidConfig { name: "buffer_size", value: "0".into(), reason: "must be at least 1" });
        }
        Ok(ReplayBuffer {
            capacity,
            obs_dim,
            act_dim,
            obs: vec![0.0; capacity * obs_dim],
            next_obs: vec![0.0; capacity * obs_dim],
            actions: vec![0.0; capacity * act_dim],
            rewards: vec![0.0; capacity],
            terminated: vec![0.0; capacity],
            pos: 0,
            len: 0,
        })
    }

    /// Rows the buffer holds when full.
    #[must_use]
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Rows filled so far.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no transition has been added.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Adds one transition; the slices must have the buffer's dimensions.
    pub fn push(&mut self, obs: &[f32], action: &[f32], reward: f32, next_obs: &[f32], terminated: bool) -> TrainResult<()> {
        check_len("observation", self.obs_dim, obs.len())?;
        check_len("next observation", self.obs_dim, next_obs.len())?;
        check_len("action", self.act_dim, action.len())?;
        let (i, d, a) = (self.pos, self.obs_dim, self.act_dim);
        self.obs[i * d..(i + 1) * d].copy_from_slice(obs);
        self.next_obs[i * d..(i + 1) * d].copy_from_slice(next_obs);
        self.actions[i * a..(i + 1) * a].copy_from_slice(action);
        self.rewards[i] = reward;
        self.terminated[i] = if terminated { 1.0 } else { 0.0 };
        self.pos = (self.pos + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
        Ok(())
    }

    /// Adds the transitions of the step `envs` just took from observations `obs`
    /// (`num_envs x obs_dim`) with stored actions `actions` (`num_envs x act_dim`): the next
    /// observation is the environment's current one, or its final observation where the
    /// episode ended (terminated or truncated).
    pub fn push_vec_step(&mut self, obs: &[f32], actions: &[f32], envs: &VecEnv) -> TrainResult<()> {
        let (n, d, a) = (envs.num_envs(), self.obs_dim, self.act_dim);
        check_len("observation batch", n * d, obs.len())?;
        check_len("action batch", n * a, actions.len())?;
        let (next, finals) = (envs.observations(), envs.final_observations());
        for e in 0..n {
            let ended = envs.terminated()[e] || envs.truncated()[e];
            let source = if ended { finals } else { next };
            self.push(
                &obs[e * d..(e + 1) * d],
                &actions[e * a..(e + 1) * a],
                envs.rewards()[e] as f32,
                &source[e * d..(e + 1) * d],
                envs.terminated()[e],
            )?;
        }
        Ok(())
    }

    /// Draws `batch` rows uniformly with replacement into `out`.
    pub fn sample<R: Rng + ?Sized>(&self, batch: usize, rng: &mut R, out: &mut ReplayBatch) -> TrainResult<()> {
        if self.len == 0 {
            return Err(TrainError::InvalidConfig { name: "learning_starts", value: "0".into(), reason: "sampling needs at least one stored transition" });
        }
        let (d, a) = (self.obs_dim, self.act_dim);
        out.obs.clear();
        out.next_obs.clear();
        out.actions.clear();
        out.rewards.clear();
        out.terminated.clear();
        for _ in 0..batch {
            let i = rng.random_range(0..self.len);
            out.obs.extend_from_slice(&self.obs[i * d..(i + 1) * d]);
            out.next_obs.extend_from_slice(&self.next_obs[i * d..(i + 1) * d]);
            out.actions.extend_from_slice(&self.actions[i * a..(i + 1) * a]);
            out.rewards.push(self.rewards[i]);
            out.terminated.push(self.terminated[i]);
        }
        Ok(())
    }

    /// Stores the filled rows as tensors `{prefix}.{obs,next_obs,actions,rewards,terminated}`
    /// and the ring position and capacity as metadata.
    pub fn save_into(&self, prefix: &str, checkpoint: &mut Checkpoint) -> TrainResult<()> {
        let (n, d, a) = (self.len, self.obs_dim, self.act_dim);
        checkpoint.insert_tensor(&format!("{prefix}.obs"), &[n, d], &self.obs[..n * d])?;
        checkpoint.insert_tensor(&format!("{prefix}.next_obs"), &[n, d], &self.next_obs[..n * d])?;
        checkpoint.insert_tensor(&format!("{prefix}.actions"), &[n, a], &self.actions[..n * a])?;
        checkpoint.insert_tensor(&format!("{prefix}.rewards"), &[n], &self.rewards[..n])?;
        checkpoint.insert_tensor(&format!("{prefix}.terminated"), &[n], &self.terminated[..n])?;
        checkpoint.set_metadata(&format!("{prefix}.len"), &n.to_string());
        checkpoint.set_metadata(&format!("{prefix}.pos"), &self.pos.to_string());
        checkpoint.set_metadata(&format!("{prefix}.capacity"), &self.capacity.to_string());
        Ok(())
    }

    /// Restores what [`ReplayBuffer::save_into`] stored into a buffer of the same capacity and
    /// dimensions.
    pub fn load_from(&mut self, prefix: &str, checkpoint: &Checkpoint) -> TrainResult<()> {
        let capacity: usize = checkpoint.metadata_parse(&format!("{prefix}.capacity"))?;
        if capacity != self.capacity {
            return Err(TrainError::Checkpoint(format!("replay buffer capacity {capacity}, this run has {}", self.capacity)));
        }
        let n: usize = checkpoint.metadata_parse(&format!("{prefix}.len"))?;
        let pos: usize = checkpoint.metadata_parse(&format!("{prefix}.pos"))?;
        if n > capacity || pos >= capacity || (n < capacity && pos != n) {
            return Err(TrainError::Checkpoint(format!("replay buffer length {n} and position {pos} do not fit capacity {capacity}")));
        }
        let (d, a) = (self.obs_dim, self.act_dim);
        self.obs[..n * d].copy_from_slice(checkpoint.tensor(&format!("{prefix}.obs"), &[n, d])?);
        self.next_obs[..n * d].copy_from_slice(checkpoint.tensor(&format!("{prefix}.next_obs"), &[n, d])?);
        self.actions[..n * a].copy_from_slice(checkpoint.tensor(&format!("{prefix}.actions"), &[n, a])?);
        self.rewards[..n].copy_from_slice(checkpoint.tensor(&format!("{prefix}.rewards"), &[n])?);
        self.terminated[..n].copy_from_slice(checkpoint.tensor(&format!("{prefix}.terminated"), &[n])?);
        self.len = n;
        self.pos = pos;
        Ok(())
    }
}

fn check_len(what: &'static str, expected: usize, got: usize) -> TrainResult<()> {
    if expected == got {
        Ok(())
    } else {
        Err(TrainError::Nn(gomdp_nn::Error::BufferLength { what, expected, got }))
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;

    #[test]
    fn the_ring_overwrites_the_oldest_row_and_samples_only_filled_rows() {
        let mut buf = ReplayBuffer::new(3, 2, 1).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let mut batch = ReplayBatch::default();
        assert!(buf.sample(4, &mut rng, &mut batch).is_err());
        buf.push(&[1.0, 1.0], &[0.0], 1.0, &[1.5, 1.5], false).unwrap();
        buf.sample(50, &mut rng, &mut batch).unwrap();
        assert!(batch.rewards.iter().all(|&r| r == 1.0));
        for k in 2..=5 {
            let x = k as f32;
            buf.push(&[x, x], &[x], x, &[x + 0.5, x + 0.5], k == 4).unwrap();
        }
        assert_eq!(buf.len(), 3);
        buf.sample(200, &mut rng, &mut batch).unwrap();
        // Rows 3, 4, 5 remain; each row's fields stay together.
        for i in 0..batch.len() {
            let r = batch.rewards[i];
            assert!([3.0, 4.0, 5.0].contains(&r), "{r}");
            assert_eq!(batch.obs[2 * i], r);
            assert_eq!(batch.next_obs[2 * i + 1], r + 0.5);
            assert_eq!(batch.actions[i], r);
            assert_eq!(batch.terminated[i], if r == 4.0 { 1.0 } else { 0.0 });
        }
        for r in [3.0, 4.0, 5.0] {
            assert!(batch.rewards.contains(&r));
        }
        assert!(buf.push(&[0.0], &[0.0], 0.0, &[0.0, 0.0], false).is_err());
        assert!(ReplayBuffer::new(0, 1, 1).is_err());
    }

    #[test]
    fn a_saved_buffer_loads_back_equal() {
        let mut buf = ReplayBuffer::new(4, 1, 2).unwrap();
        for k in 0..6 {
            buf.push(&[k as f32], &[k as f32, -(k as f32)], 0.5 * k as f32, &[k as f32 + 1.0], k % 2 == 0).unwrap();
        }
        let mut ckpt = Checkpoint::new();
        buf.save_into("replay", &mut ckpt).unwrap();
        let mut other = ReplayBuffer::new(4, 1, 2).unwrap();
        other.load_from("replay", &ckpt).unwrap();
        assert_eq!(other, buf);
        let mut half = ReplayBuffer::new(4, 1, 2).unwrap();
        half.push(&[1.0], &[1.0, 1.0], 1.0, &[2.0], false).unwrap();
        let mut ckpt = Checkpoint::new();
        half.save_into("replay", &mut ckpt).unwrap();
        let mut back = ReplayBuffer::new(4, 1, 2).unwrap();
        back.load_from("replay", &ckpt).unwrap();
        assert_eq!(back, half);
        let mut wrong = ReplayBuffer::new(5, 1, 2).unwrap();
        assert!(wrong.load_from("replay", &ckpt).unwrap_err().to_string().contains("capacity 4"));
    }
}
