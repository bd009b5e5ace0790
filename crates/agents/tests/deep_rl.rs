//! PPO and A2C: losses, GAE and approx_kl against independent references, gradient checks of
//! both losses through the networks, resume equality, and quick learning tests on tiny
//! environments defined here whose optimum is known.

use gomdp_agents::a2c::{self, A2cConfig, a2c_loss, batch_loss};
use gomdp_agents::ppo::{self, LossScratch, Minibatch, PpoConfig, PpoLossConfig, minibatch_loss, ppo_loss};
use gomdp_agents::{ActionKind, ActorCritic, Grads, NetworkConfig, Policy, Preset, RunOptions, gae};
use gomdp_core::{Action, AutoresetMode, Checked, Env, EnvRng, Info, Result as CoreResult, Space, StepResult, VecEnv};
use gomdp_nn::Activation;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rel_close(got: f64, want: f64, tol: f64) -> bool {
    (got - want).abs() <= tol * want.abs().max(1e-12)
}

// ---------------------------------------------------------------- GAE

#[test]
fn gae_matches_hand_computation() {
    // gamma = lambda = 0.5, rewards 1, values 0, bootstrap value 2.
    let (mut adv, mut ret) = ([0.0f32; 3], [0.0f32; 3]);
    gae(&[1.0; 3], &[0.0; 3], &[0.0; 3], &[2.0], &[0.0], 0.5, 0.5, &mut adv, &mut ret);
    assert_eq!(adv, [1.375, 1.5, 2.0]);
    // The observation of step 2 begins a new episode: step 1 does not bootstrap.
    gae(&[1.0; 3], &[0.0; 3], &[0.0, 0.0, 1.0], &[2.0], &[0.0], 0.5, 0.5, &mut adv, &mut ret);
    assert_eq!(adv, [1.25, 1.0, 2.0]);
    assert_eq!(ret, adv);
}

#[test]
fn gae_equals_the_discounted_sum_of_td_errors() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (num_steps, num_envs, gamma, lambda) = (9, 3, 0.97f32, 0.9f32);
    let n = num_steps * num_envs;
    let rewards: Vec<f32> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let values: Vec<f32> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let dones: Vec<f32> = (0..n).map(|_| if rng.random_range(0.0..1.0) < 0.2 { 1.0 } else { 0.0 }).collect();
    let next_value: Vec<f32> = (0..num_envs).map(|_| rng.random_range(-1.0..1.0)).collect();
    let next_done = [0.0, 1.0, 0.0];
    let (mut adv, mut ret) = (vec![0.0; n], vec![0.0; n]);
    gae(&rewards, &values, &dones, &next_value, &next_done, gamma, lambda, &mut adv, &mut ret);
    // A_t = sum_k (gamma lambda)^k delta_{t+k}, the sum stopping after the step that ends an episode.
    for e in 0..num_envs {
        let next = |t: usize| -> (f64, f64) {
            if t + 1 == num_steps {
                (f64::from(next_value[e]), f64::from(next_done[e]))
            } else {
                (f64::from(values[(t + 1) * num_envs + e]), f64::from(dones[(t + 1) * num_envs + e]))
            }
        };
        for t in 0..num_steps {
            let mut want = 0.0f64;
            let mut weight = 1.0f64;
            for k in t..num_steps {
                let (v_next, d_next) = next(k);
                let i = k * num_envs + e;
                let delta = f64::from(rewards[i]) + f64::from(gamma) * v_next * (1.0 - d_next) - f64::from(values[i]);
                want += weight * delta;
                if d_next == 1.0 {
                    break;
                }
                weight *= f64::from(gamma) * f64::from(lambda);
            }
            let i = t * num_envs + e;
            assert!((f64::from(adv[i]) - want).abs() < 1e-5 * (1.0 + want.abs()), "env {e} step {t}");
            assert!((f64::from(ret[i]) - (want + f64::from(values[i]))).abs() < 1e-5 * (1.0 + want.abs()));
        }
    }
}

// ---------------------------------------------------------------- losses

fn loss_cfg(norm_adv: bool, clip_vloss: bool, half: bool) -> PpoLossConfig {
    PpoLossConfig { norm_adv, clip_coef: 0.2, clip_vloss, ent_coef: 0.01, vf_coef: 0.5, half_value_loss: half }
}

#[test]
fn ppo_loss_matches_hand_computation() {
    // r = (1.5, 0.9), A = (1, -1): surrogate min(rA, clip(r)A) = (1.2, -0.9), policy loss -0.15;
    // approx_kl = ((0.5 - ln 1.5) + (-0.1 - ln 0.9)) / 2; one ratio of two leaves [0.8, 1.2].
    let new = [1.5f32.ln(), 0.9f32.ln()];
    let (mut dl, mut dv, mut de) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    let out = ppo_loss(&new, &[0.0; 2], &[1.0, -1.0], &[1.0, 2.0], &[0.0; 2], &[0.0; 2], &[0.5, 0.7], &loss_cfg(false, false, false), &mut dl, &mut dv, &mut de);
    let kl = ((0.5 - 1.5f64.ln()) + (-0.1 - 0.9f64.ln())) / 2.0;
    assert!(rel_close(out.policy_loss, -0.15, 1e-5), "{}", out.policy_loss);
    assert!(rel_close(out.approx_kl, kl, 1e-4), "{} vs {kl}", out.approx_kl);
    assert!(rel_close(out.old_approx_kl, -(1.5f64.ln() + 0.9f64.ln()) / 2.0, 1e-5));
    assert_eq!(out.clipfrac, 0.5);
    assert!(rel_close(out.value_loss, 2.5, 1e-6));
    assert!(rel_close(out.entropy, 0.6, 1e-6));
    assert!(rel_close(out.loss, -0.15 - 0.006 + 1.25, 1e-5), "{}", out.loss);
    // The clipped sample carries no policy gradient; the other -A r / m.
    assert_eq!(dl[0], 0.0);
    assert!(rel_close(f64::from(dl[1]), 0.45, 1e-5));
}

/// PPO's loss written from thesis eqs. (4.8)-(4.11) in f64: maximise min(r A, clip(r) A).
#[allow(clippy::too_many_arguments)]
fn reference_ppo(new: &[f32], old: &[f32], adv: &[f32], v: &[f32], v_old: &[f32], ret: &[f32], ent: &[f32], c: &PpoLossConfig) -> [f64; 5] {
    let m = new.len() as f64;
    let a: Vec<f64> = adv.iter().map(|&x| f64::from(x)).collect();
    let mean = a.iter().sum::<f64>() / m;
    let std = (a.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (m - 1.0)).sqrt();
    let eps = f64::from(c.clip_coef);
    let (mut surrogate, mut vf, mut kl, mut h) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..new.len() {
        let a = if c.norm_adv { (a[i] - mean) / (std + 1e-8) } else { a[i] };
        let r = (f64::from(new[i]) - f64::from(old[i])).exp();
        surrogate += (r * a).min(r.clamp(1.0 - eps, 1.0 + eps) * a);
        let (vi, vo, ri) = (f64::from(v[i]), f64::from(v_old[i]), f64::from(ret[i]));
        let unclipped = (vi - ri).powi(2);
        vf += if c.clip_vloss { unclipped.max((vo + (vi - vo).clamp(-eps, eps) - ri).powi(2)) } else { unclipped };
        kl += (r - 1.0) - r.ln();
        h += f64::from(ent[i]);
    }
    let scale = if c.half_value_loss { 0.5 } else { 1.0 };
    let (pg, vf, kl, h) = (-surrogate / m, scale * vf / m, kl / m, h / m);
    [pg, vf, kl, h, pg - f64::from(c.ent_coef) * h + f64::from(c.vf_coef) * vf]
}

#[test]
fn ppo_loss_matches_the_reference_on_random_minibatches() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for case in 0..8 {
        let m = 37;
        let draw = |rng: &mut ChaCha8Rng, lo: f32, hi: f32| -> Vec<f32> { (0..m).map(|_| rng.random_range(lo..hi)).collect() };
        let old = draw(&mut rng, -2.0, 0.0);
        let new: Vec<f32> = old.iter().map(|o| o + rng.random_range(-0.4..0.4)).collect();
        let (adv, v, ret, ent) = (draw(&mut rng, -2.0, 3.0), draw(&mut rng, -1.0, 1.0), draw(&mut rng, -1.0, 1.0), draw(&mut rng, 0.0, 1.0));
        let v_old: Vec<f32> = v.iter().map(|x| x + rng.random_range(-0.5..0.5)).collect();
        let c = loss_cfg(case % 2 == 0, case % 4 < 2, case < 4);
        let (mut dl, mut dv, mut de) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
        let out = ppo_loss(&new, &old, &adv, &v, &v_old, &ret, &ent, &c, &mut dl, &mut dv, &mut de);
        let [pg, vf, kl, h, loss] = reference_ppo(&new, &old, &adv, &v, &v_old, &ret, &ent, &c);
        assert!(rel_close(out.policy_loss, pg, 1e-5), "case {case}: {} vs {pg}", out.policy_loss);
        assert!(rel_close(out.value_loss, vf, 1e-5), "case {case}");
        assert!(rel_close(out.approx_kl, kl, 1e-4), "case {case}: {} vs {kl}", out.approx_kl);
        assert!(rel_close(out.entropy, h, 1e-5), "case {case}");
        assert!(rel_close(out.loss, loss, 1e-5), "case {case}");
    }
}

#[test]
fn a2c_loss_matches_hand_computation() {
    // -mean(A log p) = -(1 * -0.5 + -2 * -1) / 2 = -0.75; mean((V - R)^2) = (1 + 0) / 2.
    let (mut dl, mut dv, mut de) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    let out = a2c_loss(&[-0.5, -1.0], &[1.0, -2.0], &[1.0, 0.5], &[0.0, 0.5], &[0.3, 0.5], false, 0.01, 0.5, &mut dl, &mut dv, &mut de);
    assert!(rel_close(out.policy_loss, -0.75, 1e-6));
    assert!(rel_close(out.value_loss, 0.5, 1e-6));
    assert!(rel_close(out.entropy, 0.4, 1e-6));
    assert!(rel_close(out.loss, -0.75 - 0.004 + 0.25, 1e-6));
    assert_eq!(dl, [-0.5, 1.0]);
    assert_eq!(dv, [0.5, 0.0]);
}

// ---------------------------------------------------------------- gradient checks

fn tiny_actor_critic(kind: ActionKind, obs_dim: usize, seed: u64) -> ActorCritic {
    let net = NetworkConfig { hidden: vec![6, 5], activation: Activation::Tanh, ortho_init: false, log_std_init: -0.3 };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    ActorCritic::new(obs_dim, kind, &net, &mut rng).unwrap()
}

fn random_minibatch(ac: &ActorCritic, m: usize, obs_dim: usize, rng: &mut ChaCha8Rng) -> Minibatch {
    let obs: Vec<f32> = (0..m * obs_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut mb = Minibatch { obs: obs.clone(), ..Minibatch::default() };
    let (n_out, act_dim) = (ac.kind.n_outputs(), ac.kind.action_dim());
    let mut out = vec![0.0; n_out];
    let mut scratch = vec![0.0; ac.policy.scratch_len()];
    let mut action = vec![0.0; act_dim];
    for i in 0..m {
        ac.policy.forward_one(&obs[i * obs_dim..(i + 1) * obs_dim], &mut out, &mut scratch).unwrap();
        let lp = ac.sample(&out, rng, &mut action);
        mb.actions.extend_from_slice(&action);
        // Old log-probabilities and values away from the current ones, so clipping is exercised
        // (but not within 0.05 of a clipping kink, where finite differences would straddle it).
        let mut shift: f32 = rng.random_range(-0.5..0.5);
        for kink in [0.8f32.ln(), 1.2f32.ln(), 0.0] {
            if (-shift - kink).abs() < 0.05 {
                shift += 0.1;
            }
        }
        mb.old_logprob.push(lp + shift);
        mb.advantages.push(rng.random_range(-2.0..2.0));
        mb.returns.push(rng.random_range(-1.0..1.0));
        mb.old_value.push(rng.random_range(-1.0..1.0));
    }
    mb
}

/// Central differences of `loss` over a sample of each parameter group, against `grads`.
fn check_gradients(ac: &ActorCritic, grads: &Grads, loss: &dyn Fn(&ActorCritic) -> f64, label: &str) {
    let h = 1e-2f32;
    let mut worst = 0.0f64;
    let groups: [(&str, usize); 3] = [("policy", ac.policy.n_params()), ("value", ac.value.n_params()), ("log_std", ac.log_std.len())];
    for (group, n) in groups {
        for k in (0..n).step_by(3) {
            let perturbed = |delta: f32| {
                let mut net = ac.clone();
                match group {
                    "policy" => net.policy.params_mut()[k] += delta,
                    "value" => net.value.params_mut()[k] += delta,
                    _ => net.log_std[k] += delta,
                }
                loss(&net)
            };
            let fd = (perturbed(h) - perturbed(-h)) / (2.0 * f64::from(h));
            let got = f64::from(match group {
                "policy" => grads.policy[k],
                "value" => grads.value[k],
                _ => grads.log_std[k],
            });
            let err = (got - fd).abs() / (1e-3 + fd.abs().max(got.abs()));
            worst = worst.max(err);
            assert!(err < 2e-2, "{label} {group}[{k}]: backprop {got}, finite difference {fd}");
        }
    }
    assert!(worst.is_finite());
}

#[test]
fn ppo_and_a2c_gradients_match_finite_differences() {
    let obs_dim = 4;
    let kinds = [
        ActionKind::Discrete { n: 3 },
        ActionKind::MultiDiscrete { nvec: vec![2, 3] },
        ActionKind::Box { low: vec![-1.0, -1.0], high: vec![1.0, 1.0] },
    ];
    for (i, kind) in kinds.into_iter().enumerate() {
        let ac = tiny_actor_critic(kind, obs_dim, 40 + i as u64);
        let mut rng = ChaCha8Rng::seed_from_u64(50 + i as u64);
        let mb = random_minibatch(&ac, 16, obs_dim, &mut rng);
        for cfg in [loss_cfg(true, true, true), loss_cfg(false, false, false)] {
            let mut grads = Grads::zeros(&ac);
            let mut scratch = LossScratch::default();
            minibatch_loss(&ac, &mb, &cfg, &mut grads, &mut scratch).unwrap();
            let loss = |net: &ActorCritic| {
                let mut g = Grads::zeros(net);
                minibatch_loss(net, &mb, &cfg, &mut g, &mut LossScratch::default()).unwrap().loss
            };
            check_gradients(&ac, &grads, &loss, &format!("ppo {:?}", ac.kind));
        }
        let config = A2cConfig { ent_coef: 0.01, ..A2cConfig::preset(Preset::Sb3) };
        let mut grads = Grads::zeros(&ac);
        batch_loss(&ac, &mb, &config, &mut grads, &mut a2c::A2cScratch::default()).unwrap();
        let loss = |net: &ActorCritic| {
            let mut g = Grads::zeros(net);
            batch_loss(net, &mb, &config, &mut g, &mut a2c::A2cScratch::default()).unwrap().loss
        };
        check_gradients(&ac, &grads, &loss, &format!("a2c {:?}", ac.kind));
    }
}

// ---------------------------------------------------------------- tiny environments

/// A one-step bandit: observation (1), action 1 pays 1 and action 0 pays 0; or, with box
/// actions, the reward is -(a - 0.5)^2.
struct Bandit {
    obs_space: Space,
    act_space: Space,
}

impl Bandit {
    fn discrete() -> Self {
        Bandit { obs_space: Space::uniform_box(1, 0.0, 1.0).unwrap(), act_space: Space::Discrete { n: 2 } }
    }
    fn continuous() -> Self {
        Bandit { obs_space: Space::uniform_box(1, 0.0, 1.0).unwrap(), act_space: Space::uniform_box(1, -2.0, 2.0).unwrap() }
    }
}

impl Env for Bandit {
    fn observation_space(&self) -> &Space {
        &self.obs_space
    }
    fn action_space(&self) -> &Space {
        &self.act_space
    }
    fn reset_into(&mut self, _seed: Option<u64>, obs: &mut [f32]) -> CoreResult<Info> {
        obs[0] = 1.0;
        Ok(Info::new())
    }
    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> CoreResult<StepResult> {
        obs[0] = 1.0;
        let reward = match action {
            Action::Discrete(a) => *a as f64,
            Action::Continuous(a) => -(f64::from(a[0]) - 0.5).powi(2),
            Action::MultiDiscrete(_) => 0.0,
        };
        Ok(StepResult { reward, terminated: true, truncated: false, info: Info::new() })
    }
}

/// A noisy corridor of 6 cells under a 10-step time limit: right moves on, left moves back,
/// each step pays a little noise, the last cell pays 1 and terminates. Exercises termination,
/// truncation, observation and reward normalisation and the environments' random streams.
struct Corridor {
    pos: usize,
    rng: EnvRng,
    obs_space: Space,
    act_space: Space,
}

impl Env for Corridor {
    fn observation_space(&self) -> &Space {
        &self.obs_space
    }
    fn action_space(&self) -> &Space {
        &self.act_space
    }
    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> CoreResult<Info> {
        self.rng.reseed(seed);
        self.pos = self.rng.rng().random_range(0..3);
        obs[0] = self.pos as f32;
        obs[1] = 1.0;
        Ok(Info::new())
    }
    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> CoreResult<StepResult> {
        let a = self.act_space.check_discrete(action)?;
        self.pos = if a == 1 { self.pos + 1 } else { self.pos.saturating_sub(1) };
        obs[0] = self.pos as f32;
        obs[1] = 1.0;
        let noise: f64 = self.rng.rng().random_range(-0.1..0.1);
        let done = self.pos == 5;
        Ok(StepResult { reward: noise + if done { 1.0 } else { 0.0 }, terminated: done, truncated: false, info: Info::new() })
    }
}

fn corridor_envs(n: usize) -> VecEnv {
    let envs: Vec<Box<dyn Env>> = (0..n)
        .map(|_| {
            let env = Corridor {
                pos: 0,
                rng: EnvRng::default(),
                obs_space: Space::uniform_box(2, 0.0, 5.0).unwrap(),
                act_space: Space::Discrete { n: 2 },
            };
            Box::new(Checked::new(env, Some(10))) as Box<dyn Env>
        })
        .collect();
    VecEnv::new(envs, AutoresetMode::SameStep).unwrap()
}

fn bandit_envs(n: usize, continuous: bool) -> VecEnv {
    let envs: Vec<Box<dyn Env>> = (0..n)
        .map(|_| Box::new(Checked::new(if continuous { Bandit::continuous() } else { Bandit::discrete() }, None)) as Box<dyn Env>)
        .collect();
    VecEnv::new(envs, AutoresetMode::SameStep).unwrap()
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("gomdp-agents-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

// ---------------------------------------------------------------- learning

#[test]
fn ppo_learns_the_bandit() {
    let config = PpoConfig { total_timesteps: 4096, num_steps: 64, minibatch_size: 64, seed: 3, ..PpoConfig::preset(Preset::CleanRl, 4, false) };
    let out = ppo::train(bandit_envs(4, false), &config, &RunOptions::default(), None, &mut |_| {}).unwrap();
    let last: Vec<f64> = out.episodes.iter().rev().take(200).map(|e| e.episodic_return).collect();
    let mean = last.iter().sum::<f64>() / last.len() as f64;
    assert!(mean > 0.9, "PPO's late mean bandit return {mean}");
}

#[test]
fn ppo_learns_the_continuous_bandit() {
    let config = PpoConfig {
        total_timesteps: 8192,
        num_steps: 256,
        minibatch_size: 64,
        learning_rate: 3e-3,
        seed: 5,
        ..PpoConfig::preset(Preset::Sb3, 4, true)
    };
    let out = ppo::train(bandit_envs(4, true), &config, &RunOptions::default(), None, &mut |_| {}).unwrap();
    let mean_head = out.actor_critic.policy.layer(out.actor_critic.policy.n_layers() - 1).1[0];
    let last: Vec<f64> = out.episodes.iter().rev().take(200).map(|e| e.episodic_return).collect();
    let mean = last.iter().sum::<f64>() / last.len() as f64;
    // A random N(0, 1) policy earns -(0.25 + 1) = -1.25.
    assert!(mean > -0.3, "PPO's late mean continuous-bandit return {mean} (head bias {mean_head})");
}

#[test]
fn a2c_learns_the_bandit() {
    let config = A2cConfig { total_timesteps: 4000, seed: 2, ..A2cConfig::preset(Preset::Sb3) };
    let out = a2c::train(bandit_envs(8, false), &config, &RunOptions::default(), None, &mut |_| {}).unwrap();
    let last: Vec<f64> = out.episodes.iter().rev().take(200).map(|e| e.episodic_return).collect();
    let mean = last.iter().sum::<f64>() / last.len() as f64;
    assert!(mean > 0.9, "A2C's late mean bandit return {mean}");
}

// ---------------------------------------------------------------- resume

#[test]
fn resumed_ppo_equals_the_uninterrupted_run() {
    let config = PpoConfig {
        total_timesteps: 4 * 4 * 32,
        num_steps: 32,
        minibatch_size: 32,
        normalize_obs: true,
        normalize_reward: true,
        bootstrap_truncation: true,
        seed: 11,
        ..PpoConfig::preset(Preset::CleanRl, 4, false)
    };
    let whole_dir = temp_dir("ppo-whole");
    let whole = RunOptions { out_dir: Some(whole_dir.clone()), checkpoint_every: Some(2), ..RunOptions::default() };
    let full = ppo::train(corridor_envs(4), &config, &whole, Some("test/Corridor"), &mut |_| {}).unwrap();

    let split_dir = temp_dir("ppo-split");
    let first = RunOptions { out_dir: Some(split_dir.clone()), checkpoint_every: Some(2), stop_after: Some(2), resume: false };
    ppo::train(corridor_envs(4), &config, &first, Some("test/Corridor"), &mut |_| {}).unwrap();
    let second = RunOptions { out_dir: Some(split_dir.clone()), checkpoint_every: Some(2), stop_after: None, resume: true };
    let resumed = ppo::train(corridor_envs(4), &config, &second, Some("test/Corridor"), &mut |_| {}).unwrap();

    assert_eq!(resumed.global_step, full.global_step);
    assert_eq!(resumed.actor_critic, full.actor_critic, "final weights differ");
    assert_eq!(resumed.obs_rms, full.obs_rms);
    // The learning curves agree except for the wall-clock column.
    let strip_sps = |path: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(path).unwrap().lines().map(|l| {
            let mut cols: Vec<&str> = l.split(',').collect();
            cols[3] = "";
            cols.join(",")
        }).collect()
    };
    assert_eq!(strip_sps(&split_dir.join("curve.csv")), strip_sps(&whole_dir.join("curve.csv")));
    // A different config is refused.
    let other = PpoConfig { clip_coef: 0.3, ..config.clone() };
    let err = ppo::train(corridor_envs(4), &other, &second, None, &mut |_| {}).unwrap_err().to_string();
    assert!(err.contains("config differs"), "{err}");
    // The policy loads for evaluation and acts.
    let mut policy = Policy::load(&gomdp_agents::checkpoint_path(&whole_dir)).unwrap();
    assert_eq!(policy.algo, "ppo");
    assert_eq!(policy.env_id.as_deref(), Some("test/Corridor"));
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    assert!(matches!(policy.act(&[1.0, 1.0], true, &mut rng).unwrap(), Action::Discrete(_)));
    assert!(policy.act(&[1.0], true, &mut rng).is_err());
    std::fs::remove_dir_all(&whole_dir).unwrap();
    std::fs::remove_dir_all(&split_dir).unwrap();
}

#[test]
fn resumed_a2c_equals_the_uninterrupted_run() {
    let config = A2cConfig { total_timesteps: 6 * 4 * 5, normalize_obs: true, seed: 4, ..A2cConfig::preset(Preset::Sb3) };
    let whole_dir = temp_dir("a2c-whole");
    let whole = RunOptions { out_dir: Some(whole_dir.clone()), checkpoint_every: Some(3), ..RunOptions::default() };
    let full = a2c::train(corridor_envs(4), &config, &whole, None, &mut |_| {}).unwrap();
    let split_dir = temp_dir("a2c-split");
    let first = RunOptions { out_dir: Some(split_dir.clone()), checkpoint_every: Some(3), stop_after: Some(3), resume: false };
    a2c::train(corridor_envs(4), &config, &first, None, &mut |_| {}).unwrap();
    let second = RunOptions { out_dir: Some(split_dir.clone()), checkpoint_every: Some(3), stop_after: None, resume: true };
    let resumed = a2c::train(corridor_envs(4), &config, &second, None, &mut |_| {}).unwrap();
    assert_eq!(resumed.actor_critic, full.actor_critic, "final weights differ");
    // A PPO run cannot resume an A2C checkpoint.
    let ppo_config = PpoConfig::preset(Preset::Sb3, 4, false);
    let err = ppo::train(corridor_envs(4), &ppo_config, &second, None, &mut |_| {}).unwrap_err().to_string();
    assert!(err.contains("not ppo"), "{err}");
    std::fs::remove_dir_all(&whole_dir).unwrap();
    std::fs::remove_dir_all(&split_dir).unwrap();
}

#[test]
fn one_seed_reproduces_a_run_and_bad_input_is_an_error() {
    let config = PpoConfig { total_timesteps: 256, num_steps: 32, minibatch_size: 32, ..PpoConfig::preset(Preset::CleanRl, 2, false) };
    let a = ppo::train(corridor_envs(2), &config, &RunOptions::default(), None, &mut |_| {}).unwrap();
    let b = ppo::train(corridor_envs(2), &config, &RunOptions::default(), None, &mut |_| {}).unwrap();
    assert_eq!(a.actor_critic, b.actor_critic);
    let next_step = VecEnv::new(vec![Box::new(Checked::new(Bandit::discrete(), None)) as Box<dyn Env>], AutoresetMode::NextStep).unwrap();
    let err = ppo::train(next_step, &config, &RunOptions::default(), None, &mut |_| {}).unwrap_err().to_string();
    assert!(err.contains("next-step autoreset"), "{err}");
    let bad = PpoConfig { gamma: 1.5, ..config };
    let err = ppo::train(corridor_envs(2), &bad, &RunOptions::default(), None, &mut |_| {}).unwrap_err().to_string();
    assert_eq!(err, "invalid gamma = 1.5: must lie in [0, 1]");
}
