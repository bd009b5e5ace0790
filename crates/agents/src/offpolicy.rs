//! What DQN, SAC and TD3 share: the environment loop with episode statistics and segment
//! resets, the learning-curve CSV with CleanRL's metric names, the progress record, Polyak
//! averaging, and the generator state in checkpoints.
//!
//! One loop iteration steps every environment once (a "vector step"); `global_step` counts
//! environment steps, `num_envs` per iteration, as SB3's `num_timesteps` does.

use std::io::Write;
use std::path::{Path, PathBuf};

use gomdp_core::{AutoresetMode, Space, VecEnv, derive_seed};
use gomdp_nn::{Activation, Adam, Checkpoint, Mlp, Tape};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::actor_critic::{EpisodeRecord, RunOptions, checkpoint_path};
use crate::deep_error::{TrainError, TrainResult};

/// Seed stream of the environment resets; segment `k` (after the k-th checkpoint) resets with
/// `derive_seed(derive_seed(seed, ENV_STREAM), k)`.
const ENV_STREAM: u64 = 1;
/// Seed stream of network initialisation.
pub(crate) const INIT_STREAM: u64 = 2;
/// Seed stream of exploration, replay sampling and policy noise.
pub(crate) const AGENT_STREAM: u64 = 3;

/// What an off-policy run reports to the progress callback and writes as one CSV row.
#[derive(Debug, Clone, PartialEq)]
pub struct OffPolicyLog {
    /// The algorithm (`dqn`, `sac`, `td3`).
    pub algo: &'static str,
    /// Environment steps so far (`global_step`).
    pub global_step: u64,
    /// Environment steps the run trains for.
    pub total_timesteps: u64,
    /// Mean return of the episodes that ended since the previous row (`charts/episodic_return`).
    pub episodic_return: Option<f64>,
    /// Their mean length (`charts/episodic_length`).
    pub episodic_length: Option<f64>,
    /// Episodes that ended since the previous row (`charts/episodes`).
    pub n_episodes: usize,
    /// Environment steps per second since the run (or resume) started (`charts/SPS`).
    pub sps: f64,
    /// The algorithm's losses and statistics of its latest gradient step, by CleanRL's names
    /// (`losses/td_loss`, `losses/qf1_loss`, `losses/alpha`, ...); `None` before learning starts.
    pub metrics: Vec<(&'static str, Option<f64>)>,
}

/// The learning-curve CSV: `global_step`, the chart columns, then the algorithm's metrics.
pub(crate) struct OffPolicyCurve {
    file: Option<(PathBuf, std::fs::File)>,
}

/// The columns every off-policy curve starts with.
pub const OFF_POLICY_CHART_COLUMNS: [&str; 5] =
    ["global_step", "charts/episodic_return", "charts/episodic_length", "charts/SPS", "charts/episodes"];

impl OffPolicyCurve {
    /// Opens `path` (appending when `append`, else truncating and writing the header).
    pub fn open(path: Option<&Path>, append: bool, metric_names: &[&str]) -> TrainResult<Self> {
        let Some(path) = path else { return Ok(OffPolicyCurve { file: None }) };
        let io = |source| TrainError::Io { path: path.to_owned(), source };
        let exists = path.exists();
        let mut file =
            std::fs::OpenOptions::new().create(true).append(append).write(true).truncate(!append).open(path).map_err(io)?;
        if !append || !exists {
            let header: Vec<&str> = OFF_POLICY_CHART_COLUMNS.iter().copied().chain(metric_names.iter().copied()).collect();
            writeln!(file, "{}", header.join(",")).map_err(io)?;
        }
        Ok(OffPolicyCurve { file: Some((path.to_owned(), file)) })
    }

    /// Appends one row.
    pub fn write(&mut self, log: &OffPolicyLog) -> TrainResult<()> {
        let Some((path, file)) = &mut self.file else { return Ok(()) };
        let opt = |x: Option<f64>| x.map(|v| format!("{v}")).unwrap_or_default();
        let mut row = vec![
            log.global_step.to_string(),
            opt(log.episodic_return),
            opt(log.episodic_length),
            format!("{:.0}", log.sps),
            log.n_episodes.to_string(),
        ];
        row.extend(log.metrics.iter().map(|(_, v)| opt(*v)));
        writeln!(file, "{}", row.join(",")).map_err(|source| TrainError::Io { path: path.clone(), source })
    }
}

/// The environments, the current observations and the unfinished episodes' statistics.
pub(crate) struct EnvLoop {
    pub envs: VecEnv,
    pub num_envs: usize,
    pub obs_dim: usize,
    /// The observations the next actions are chosen from, `num_envs x obs_dim`.
    pub obs: Vec<f32>,
    ep_return: Vec<f64>,
    ep_length: Vec<u64>,
    seed: u64,
    /// Episodes that ended since the last [`EnvLoop::take_episodes`].
    pending: Vec<EpisodeRecord>,
}

impl EnvLoop {
    /// Checks that `envs` autoreset in the same step and observe a box, and resets segment 0.
    pub fn new(algo: &'static str, envs: VecEnv, seed: u64) -> TrainResult<Self> {
        if envs.autoreset_mode() != AutoresetMode::SameStep {
            return Err(TrainError::Unsupported {
                algo,
                what: "a VecEnv with next-step autoreset (build it with AutoresetMode::SameStep)".into(),
            });
        }
        match envs.single_observation_space() {
            Space::Box { .. } => {}
            other => return Err(TrainError::Unsupported { algo, what: format!("the observation space {other}") }),
        }
        let num_envs = envs.num_envs();
        let obs_dim = envs.single_observation_space().flat_dim();
        let mut env_loop = EnvLoop {
            envs,
            num_envs,
            obs_dim,
            obs: vec![0.0; num_envs * obs_dim],
            ep_return: vec![0.0; num_envs],
            ep_length: vec![0; num_envs],
            seed,
            pending: Vec::new(),
        };
        env_loop.reset_segment(0)?;
        Ok(env_loop)
    }

    /// Resets every environment for segment `segment` and forgets unfinished episodes.
    pub fn reset_segment(&mut self, segment: u64) -> TrainResult<()> {
        let seed = derive_seed(derive_seed(self.seed, ENV_STREAM), segment);
        let obs = self.envs.reset(Some(seed))?;
        self.obs.copy_from_slice(obs);
        self.ep_return.fill(0.0);
        self.ep_length.fill(0);
        Ok(())
    }

    /// Records the episodes the latest step ended (at `global_step`); call after `envs.step`.
    pub fn record_episodes(&mut self, global_step: u64) {
        for e in 0..self.num_envs {
            self.ep_return[e] += self.envs.rewards()[e];
            self.ep_length[e] += 1;
            if self.envs.terminated()[e] || self.envs.truncated()[e] {
                self.pending.push(EpisodeRecord {
                    global_step,
                    episodic_return: self.ep_return[e],
                    episodic_length: self.ep_length[e],
                });
                self.ep_return[e] = 0.0;
                self.ep_length[e] = 0;
            }
        }
    }

    /// Copies the environments' current observations into [`EnvLoop::obs`].
    pub fn advance(&mut self) {
        self.obs.copy_from_slice(self.envs.observations());
    }

    /// The episodes ended since the previous call.
    pub fn take_episodes(&mut self) -> Vec<EpisodeRecord> {
        std::mem::take(&mut self.pending)
    }
}

/// The chart part of a log row from the episodes that ended since the previous row.
pub(crate) fn episode_means(episodes: &[EpisodeRecord]) -> (Option<f64>, Option<f64>) {
    let n = episodes.len();
    if n == 0 {
        return (None, None);
    }
    let ret = episodes.iter().map(|e| e.episodic_return).sum::<f64>() / n as f64;
    let len = episodes.iter().map(|e| e.episodic_length as f64).sum::<f64>() / n as f64;
    (Some(ret), Some(len))
}

/// `target = tau * source + (1 - tau) * target`, element by element (tau 1 copies).
pub fn polyak_update(target: &mut [f32], source: &[f32], tau: f32) {
    if tau == 1.0 {
        target.copy_from_slice(source);
        return;
    }
    for (t, s) in target.iter_mut().zip(source) {
        *t = tau * s + (1.0 - tau) * *t;
    }
}

/// `out[i] = [a[i], b[i]]` for `rows` rows of widths `da` and `db` (a critic's state-action input).
pub(crate) fn concat_rows(a: &[f32], da: usize, b: &[f32], db: usize, out: &mut Vec<f32>) {
    let rows = a.len().checked_div(da).unwrap_or_else(|| b.len() / db.max(1));
    out.clear();
    out.reserve(rows * (da + db));
    for r in 0..rows {
        out.extend_from_slice(&a[r * da..(r + 1) * da]);
        out.extend_from_slice(&b[r * db..(r + 1) * db]);
    }
}

/// Stores a ChaCha8 generator's full state as metadata `{key}.seed`, `{key}.stream`, `{key}.word_pos`.
pub(crate) fn save_rng(checkpoint: &mut Checkpoint, key: &str, rng: &ChaCha8Rng) {
    let seed: String = rng.get_seed().iter().map(|b| format!("{b:02x}")).collect();
    checkpoint.set_metadata(&format!("{key}.seed"), &seed);
    checkpoint.set_metadata(&format!("{key}.stream"), &rng.get_stream().to_string());
    checkpoint.set_metadata(&format!("{key}.word_pos"), &rng.get_word_pos().to_string());
}

/// The generator [`save_rng`] stored.
pub(crate) fn load_rng(checkpoint: &Checkpoint, key: &str) -> TrainResult<ChaCha8Rng> {
    let hex = checkpoint.metadata(&format!("{key}.seed"))?;
    if hex.len() != 64 || !hex.is_ascii() {
        return Err(TrainError::Checkpoint(format!("{key}.seed {hex:?} is not 64 hex digits")));
    }
    let mut seed = [0u8; 32];
    for (i, b) in seed.iter_mut().enumerate() {
        *b = u8::from_str_radix(&hex[2 * i..2 * i + 2], 16)
            .map_err(|e| TrainError::Checkpoint(format!("{key}.seed {hex:?}: {e}")))?;
    }
    let mut rng = ChaCha8Rng::from_seed(seed);
    rng.set_stream(checkpoint.metadata_parse(&format!("{key}.stream"))?);
    rng.set_word_pos(checkpoint.metadata_parse(&format!("{key}.word_pos"))?);
    Ok(rng)
}

/// Checks the run options, creates the output directory and, when resuming, loads the
/// checkpoint and checks it was written by `algo` with the same config (only
/// `total_timesteps` may change: `same_but_total` returns the stored config with this run's
/// total).
pub(crate) fn open_run<C: Serialize + DeserializeOwned + PartialEq>(
    algo: &str,
    config: &C,
    options: &RunOptions,
    same_but_total: impl Fn(&C) -> C,
) -> TrainResult<Option<Checkpoint>> {
    if let (Some(every), Some(stop)) = (options.checkpoint_every, options.stop_after)
        && (every == 0 || stop % every != 0)
    {
        return Err(TrainError::InvalidConfig {
            name: "stop_after",
            value: stop.to_string(),
            reason: "must be a multiple of checkpoint_every",
        });
    }
    if let Some(dir) = &options.out_dir {
        std::fs::create_dir_all(dir).map_err(|source| TrainError::Io { path: dir.clone(), source })?;
    }
    if !options.resume {
        if let Some(dir) = &options.out_dir {
            let path = dir.join("config.json");
            let text = serde_json::to_string_pretty(config)
                .map_err(|e| TrainError::Io { path: path.clone(), source: std::io::Error::other(e) })?;
            std::fs::write(&path, text).map_err(|source| TrainError::Io { path, source })?;
        }
        return Ok(None);
    }
    let dir = options.out_dir.as_deref().ok_or_else(|| TrainError::Checkpoint("resume needs an output directory".into()))?;
    let ckpt = Checkpoint::load(&checkpoint_path(dir))?;
    let written_by = ckpt.metadata("algo")?;
    if written_by != algo {
        return Err(TrainError::Checkpoint(format!("it was written by {written_by}, not {algo}")));
    }
    let stored: C = ckpt.metadata_json("config")?;
    if same_but_total(&stored) != *config {
        return Err(TrainError::Checkpoint("its config differs from this run's (only total_timesteps may change)".into()));
    }
    Ok(Some(ckpt))
}

/// The metadata every off-policy checkpoint carries: algorithm, format, config, counters.
pub(crate) fn save_run_metadata<C: Serialize>(
    checkpoint: &mut Checkpoint,
    algo: &str,
    config: &C,
    vector_step: u64,
    env_id: Option<&str>,
) -> TrainResult<()> {
    checkpoint.set_metadata("algo", algo);
    checkpoint.set_metadata("format_version", "1");
    checkpoint.set_metadata_json("config", config)?;
    checkpoint.set_metadata("vector_step", &vector_step.to_string());
    if let Some(id) = env_id {
        checkpoint.set_metadata("env_id", id);
    }
    Ok(())
}

/// Whether to save a checkpoint after vector step `step` (1-based) and then start a new segment.
pub(crate) fn is_boundary(options: &RunOptions, step: u64) -> bool {
    options.checkpoint_every.is_some_and(|k| k > 0 && step.is_multiple_of(k))
}

/// A linear schedule from `start` to `end` over `duration` steps, then constant (CleanRL's
/// `linear_schedule`).
#[must_use]
pub fn linear_schedule(start: f64, end: f64, duration: f64, t: f64) -> f64 {
    if duration <= 0.0 {
        return end;
    }
    let slope = (end - start) / duration;
    let value = slope * t + start;
    if start >= end { value.max(end) } else { value.min(end) }
}

/// The seeded generator of network initialisation.
pub(crate) fn init_rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(derive_seed(seed, INIT_STREAM))
}

/// The seeded generator of exploration, sampling and noise.
pub(crate) fn agent_rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(derive_seed(seed, AGENT_STREAM))
}

/// Multiply-adds of a forward pass of `sizes` on `m` rows, times 2.
pub(crate) fn forward_flops(sizes: &[usize], m: usize) -> f64 {
    2.0 * sizes.windows(2).map(|w| w[0] * w[1]).sum::<usize>() as f64 * m as f64
}

/// The mean squared errors `mean((q1 - y)^2)` and `mean((q2 - y)^2)` of twin critics; writes
/// `scale * d/dq` of their sum to `d_q1` and `d_q2` (the loss minimised is `scale (l1 + l2)`:
/// CleanRL and SB3's TD3 use scale 1, SB3's SAC 0.5).
pub fn twin_critic_loss(q1: &[f32], q2: &[f32], targets: &[f32], scale: f32, d_q1: &mut [f32], d_q2: &mut [f32]) -> (f64, f64) {
    let m = targets.len();
    let g = 2.0 * scale / m as f32;
    let (mut l1, mut l2) = (0.0f64, 0.0f64);
    for i in 0..m {
        let (e1, e2) = (q1[i] - targets[i], q2[i] - targets[i]);
        l1 += f64::from(e1 * e1);
        l2 += f64::from(e2 * e2);
        d_q1[i] = g * e1;
        d_q2[i] = g * e2;
    }
    (l1 / m as f64, l2 / m as f64)
}

/// Rescales a squashed output `y` in [-1, 1] to the box: `scale y + bias`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ActionBox {
    pub low: Vec<f32>,
    pub high: Vec<f32>,
    /// `(high - low) / 2`.
    pub scale: Vec<f32>,
    /// `(high + low) / 2`.
    pub bias: Vec<f32>,
}

impl ActionBox {
    /// The box of a continuous action space; its bounds must be finite.
    pub fn from_space(algo: &'static str, space: &Space) -> TrainResult<Self> {
        let Space::Box { low, high } = space else {
            return Err(TrainError::Unsupported { algo, what: format!("the action space {space} (only box actions)") });
        };
        if low.iter().chain(high).any(|v| !v.is_finite()) {
            return Err(TrainError::Unsupported { algo, what: format!("the unbounded action space {space} (the squashed policy needs finite bounds)") });
        }
        let (low, high): (Vec<f32>, Vec<f32>) = (low.iter().map(|&v| v as f32).collect(), high.iter().map(|&v| v as f32).collect());
        let scale = low.iter().zip(&high).map(|(l, h)| (h - l) / 2.0).collect();
        let bias = low.iter().zip(&high).map(|(l, h)| (h + l) / 2.0).collect();
        Ok(ActionBox { low, high, scale, bias })
    }

    pub fn dim(&self) -> usize {
        self.low.len()
    }
}

/// The reusable buffers of twin-critic passes.
#[derive(Debug, Clone, Default)]
pub(crate) struct CriticScratch {
    pub sa: Vec<f32>,
    pub tape1: Tape,
    pub tape2: Tape,
    pub q1: Vec<f32>,
    pub q2: Vec<f32>,
    pub d_q1: Vec<f32>,
    pub d_q2: Vec<f32>,
    pub grads1: Vec<f32>,
    pub grads2: Vec<f32>,
    pub grad_in: Vec<f32>,
}

/// Statistics of one twin-critic update (CleanRL's `qf1_values`, `qf2_values`, `qf1_loss`, `qf2_loss`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct CriticStats {
    pub q1_mean: f64,
    pub q2_mean: f64,
    pub q1_loss: f64,
    pub q2_loss: f64,
}

/// Both critics' values at `(obs, actions)` into `scratch.q1`, `scratch.q2` (tapes kept for backward).
pub(crate) fn twin_q_values(qf1: &Mlp, qf2: &Mlp, obs: &[f32], obs_dim: usize, actions: &[f32], act_dim: usize, scratch: &mut CriticScratch) -> TrainResult<()> {
    concat_rows(obs, obs_dim, actions, act_dim, &mut scratch.sa);
    let m = scratch.sa.len() / (obs_dim + act_dim);
    scratch.q1.clear();
    scratch.q1.extend_from_slice(qf1.forward(&scratch.sa, m, &mut scratch.tape1)?);
    scratch.q2.clear();
    scratch.q2.extend_from_slice(qf2.forward(&scratch.sa, m, &mut scratch.tape2)?);
    Ok(())
}

/// One Adam step of each critic on the twin MSE loss against `targets`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn update_critics(
    qf1: &mut Mlp,
    qf2: &mut Mlp,
    opt1: &mut Adam,
    opt2: &mut Adam,
    obs: &[f32],
    actions: &[f32],
    targets: &[f32],
    dims: (usize, usize),
    scale: f32,
    scratch: &mut CriticScratch,
) -> TrainResult<CriticStats> {
    let m = targets.len();
    twin_q_values(qf1, qf2, obs, dims.0, actions, dims.1, scratch)?;
    scratch.d_q1.resize(m, 0.0);
    scratch.d_q2.resize(m, 0.0);
    let (q1_loss, q2_loss) = twin_critic_loss(&scratch.q1, &scratch.q2, targets, scale, &mut scratch.d_q1, &mut scratch.d_q2);
    scratch.grads1.clear();
    scratch.grads1.resize(qf1.n_params(), 0.0);
    scratch.grads2.clear();
    scratch.grads2.resize(qf2.n_params(), 0.0);
    qf1.backward(&mut scratch.tape1, &scratch.d_q1, &mut scratch.grads1, None)?;
    qf2.backward(&mut scratch.tape2, &scratch.d_q2, &mut scratch.grads2, None)?;
    opt1.step(qf1.params_mut(), &scratch.grads1)?;
    opt2.step(qf2.params_mut(), &scratch.grads2)?;
    let mean = |v: &[f32]| v.iter().map(|&x| f64::from(x)).sum::<f64>() / m as f64;
    Ok(CriticStats { q1_mean: mean(&scratch.q1), q2_mean: mean(&scratch.q2), q1_loss, q2_loss })
}

/// Backpropagates `d_q` (one per row) through `net` at the input recorded in `tape` and ADDS
/// the action part of the input gradient (the last `act_dim` columns), `dL/da`, to `d_action`.
pub(crate) fn add_action_gradient(
    net: &Mlp,
    tape: &mut Tape,
    d_q: &[f32],
    act_dim: usize,
    scratch_grads: &mut Vec<f32>,
    grad_in: &mut Vec<f32>,
    d_action: &mut [f32],
) -> TrainResult<()> {
    let m = d_q.len();
    let width = net.n_inputs();
    scratch_grads.clear();
    scratch_grads.resize(net.n_params(), 0.0);
    grad_in.clear();
    grad_in.resize(m * width, 0.0);
    net.backward(tape, d_q, scratch_grads, Some(grad_in))?;
    let obs_dim = width - act_dim;
    for i in 0..m {
        for j in 0..act_dim {
            d_action[i * act_dim + j] += grad_in[i * width + obs_dim + j];
        }
    }
    Ok(())
}

/// A network `sizes` with PyTorch's default initialisation.
pub(crate) fn default_mlp<R: rand::Rng + ?Sized>(sizes: &[usize], activation: Activation, rng: &mut R) -> TrainResult<Mlp> {
    let mut net = Mlp::new(sizes, activation)?;
    net.init_default(rng);
    Ok(net)
}

/// `[input, hidden..., output]`.
pub(crate) fn layer_sizes(input: usize, hidden: &[usize], output: usize) -> Vec<usize> {
    let mut sizes = vec![input];
    sizes.extend(hidden);
    sizes.push(output);
    sizes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_schedule_matches_cleanrl() {
        // CleanRL: slope = (end - start) / duration; max(slope * t + start, end).
        assert_eq!(linear_schedule(1.0, 0.05, 100.0, 0.0), 1.0);
        assert!((linear_schedule(1.0, 0.05, 100.0, 50.0) - 0.525).abs() < 1e-12);
        assert_eq!(linear_schedule(1.0, 0.05, 100.0, 1000.0), 0.05);
        assert!((linear_schedule(1.0, 0.01, 30_000.0, 15_000.0) - 0.505).abs() < 1e-12);
        assert_eq!(linear_schedule(1.0, 0.05, 0.0, 0.0), 0.05);
    }

    #[test]
    fn polyak_moves_tau_of_the_way() {
        let mut t = [0.0f32, 1.0];
        polyak_update(&mut t, &[1.0, -1.0], 0.25);
        assert_eq!(t, [0.25, 0.5]);
        polyak_update(&mut t, &[3.0, 4.0], 1.0);
        assert_eq!(t, [3.0, 4.0]);
    }

    #[test]
    fn rng_state_round_trips() {
        use rand::Rng;
        let mut rng = agent_rng(7);
        for _ in 0..13 {
            rng.next_u32();
        }
        let mut ckpt = Checkpoint::new();
        save_rng(&mut ckpt, "rng", &rng);
        let mut back = load_rng(&ckpt, "rng").unwrap();
        assert_eq!(back.next_u64(), rng.next_u64());
        ckpt.set_metadata("rng.seed", "zz");
        assert!(load_rng(&ckpt, "rng").is_err());
    }
}
