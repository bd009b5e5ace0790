//! DQN, SAC and TD3: their targets and losses against numbers computed here from the equations,
//! gradients against finite differences, the replay buffer's truncation handling, quick learning
//! runs on one-step tasks with a known optimum, and resumed runs against uninterrupted ones.

use gomdp_agents::dqn::{self, DqnConfig, DqnScratch, TdLoss, dqn_batch_loss, dqn_targets, td_loss};
use gomdp_agents::sac::{
    self, AlphaLoss, LogStdBound, SacConfig, Squash, SacScratch, alpha_loss, sac_actor_loss, sac_actor_objective, sac_mean_action,
    sac_targets, squashed_gaussian, squashed_gaussian_grad,
};
use gomdp_agents::td3::{self, Td3Config, Td3Scratch, smoothed_target_actions, squash_actions, td3_actor_loss, td3_targets};
use gomdp_agents::{OffPolicyPolicy, Preset, ReplayBatch, ReplayBuffer, RunOptions};
use gomdp_core::{Action, AutoresetMode, Checked, Env, EnvRng, Info, Result as CoreResult, Space, StepResult, VecEnv};
use gomdp_nn::{Activation, Mlp};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rel_close(got: f64, want: f64, tol: f64) -> bool {
    (got - want).abs() <= tol * want.abs().max(1e-12)
}

fn assert_rel(got: f64, want: f64, what: &str) {
    assert!(rel_close(got, want, 1e-5), "{what}: got {got}, want {want}");
}

// ---------------------------------------------------------------- DQN

#[test]
fn dqn_target_and_losses_match_hand_computation() {
    // y = r + gamma (1 - d) max_a Q'(s', a): [1 + 0.9 * 3, 0.5].
    let mut y = [0.0f32; 2];
    dqn_targets(&[1.0, 0.5], &[0.0, 1.0], &[1.0, 3.0, 2.0, -1.0], 2, 0.9, &mut y);
    assert_rel(f64::from(y[0]), 3.7, "target 0");
    assert_rel(f64::from(y[1]), 0.5, "target 1");
    // TD errors d = q - y = [-0.7, 2.0].
    let q = [3.0f32, 2.5];
    let mut g = [0.0f32; 2];
    let mse = td_loss(&q, &y, TdLoss::Mse, &mut g);
    assert_rel(mse, (0.49 + 4.0) / 2.0, "mse");
    assert_rel(f64::from(g[0]), -0.7, "mse grad 0");
    assert_rel(f64::from(g[1]), 2.0, "mse grad 1");
    // Huber: 0.5 d^2 inside |d| < 1, |d| - 0.5 outside.
    let huber = td_loss(&q, &y, TdLoss::Huber, &mut g);
    assert_rel(huber, (0.245 + 1.5) / 2.0, "huber");
    assert_rel(f64::from(g[0]), -0.35, "huber grad 0");
    assert_rel(f64::from(g[1]), 0.5, "huber grad 1");
}

fn random_net(sizes: &[usize], act: Activation, seed: u64) -> Mlp {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut net = Mlp::new(sizes, act).unwrap();
    net.init_default(&mut rng);
    net
}

fn random_vec(rng: &mut ChaCha8Rng, n: usize, lo: f32, hi: f32) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(lo..hi)).collect()
}

/// Central differences of `loss` over every third parameter of `net`, against `grads`.
fn check_param_gradients(net: &Mlp, grads: &[f32], loss: &dyn Fn(&Mlp) -> f64, label: &str) {
    let h = 1e-2f32;
    for k in (0..net.n_params()).step_by(3) {
        let at = |delta: f32| {
            let mut p = net.clone();
            p.params_mut()[k] += delta;
            loss(&p)
        };
        let fd = (at(h) - at(-h)) / (2.0 * f64::from(h));
        let got = f64::from(grads[k]);
        let err = (got - fd).abs() / (1e-3 + fd.abs().max(got.abs()));
        assert!(err < 2e-2, "{label} param {k}: backprop {got}, finite difference {fd}");
    }
}

#[test]
fn dqn_loss_gradient_matches_finite_differences() {
    let q = random_net(&[3, 8, 4], Activation::Tanh, 1);
    let target = random_net(&[3, 8, 4], Activation::Tanh, 2);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let m = 6;
    let batch = ReplayBatch {
        obs: random_vec(&mut rng, m * 3, -1.0, 1.0),
        actions: (0..m).map(|i| (i % 4) as f32).collect(),
        rewards: random_vec(&mut rng, m, -1.0, 1.0),
        next_obs: random_vec(&mut rng, m * 3, -1.0, 1.0),
        terminated: (0..m).map(|i| if i == 2 { 1.0 } else { 0.0 }).collect(),
    };
    for loss_kind in [TdLoss::Mse, TdLoss::Huber] {
        let mut grads = vec![0.0; q.n_params()];
        dqn_batch_loss(&q, &target, &batch, 0.99, loss_kind, &mut grads, &mut DqnScratch::default()).unwrap();
        let loss = |net: &Mlp| {
            let mut g = vec![0.0; net.n_params()];
            dqn_batch_loss(net, &target, &batch, 0.99, loss_kind, &mut g, &mut DqnScratch::default()).unwrap().0
        };
        check_param_gradients(&q, &grads, &loss, &format!("dqn {loss_kind:?}"));
    }
}

// ---------------------------------------------------------------- SAC

/// `log N(x; mean, std) - log(scale (1 - tanh(x)^2) + 1e-6)` in f64, from the density of x.
fn reference_log_prob(mean: f64, log_std: f64, x: f64, scale: f64) -> f64 {
    let std = log_std.exp();
    let z = (x - mean) / std;
    -0.5 * z * z - log_std - 0.5 * (2.0 * std::f64::consts::PI).ln() - (scale * (1.0 - x.tanh().powi(2)) + 1e-6).ln()
}

#[test]
fn squashed_gaussian_log_prob_has_the_tanh_correction() {
    let tanh_bound = LogStdBound::Tanh { min: -5.0, max: 2.0 };
    let clamp_bound = LogStdBound::Clamp { min: -20.0, max: 2.0 };
    // Two components: scale 2 (bias 0) and scale 0.5 (bias 1).
    let (scale, bias) = ([2.0f32, 0.5], [0.0f32, 1.0]);
    let out = [0.3f32, -0.8, -0.5, 0.4];
    let eps = [0.7f32, -1.3];
    for (bound, env_units) in [(tanh_bound, true), (clamp_bound, false), (tanh_bound, false)] {
        let mut a = [0.0f32; 2];
        let lp = squashed_gaussian(&out, &eps, &scale, &bias, Squash { bound, env_units }, &mut a);
        let mut want = 0.0;
        for j in 0..2 {
            let raw = f64::from(out[2 + j]);
            let log_std = match bound {
                LogStdBound::Tanh { .. } => -5.0 + 3.5 * (raw.tanh() + 1.0),
                LogStdBound::Clamp { .. } => raw.clamp(-20.0, 2.0),
            };
            let x = f64::from(out[j]) + log_std.exp() * f64::from(eps[j]);
            assert_rel(f64::from(a[j]), f64::from(scale[j]) * x.tanh() + f64::from(bias[j]), "action");
            let k = if env_units { f64::from(scale[j]) } else { 1.0 };
            want += reference_log_prob(f64::from(out[j]), log_std, x, k);
        }
        assert_rel(f64::from(lp), want, "log prob");
    }
    // The corrected density of a = 2 tanh(x), x ~ N(0.3, 0.8^2), integrates to 1 over (-2, 2).
    let (mean, log_std) = (0.3f32, 0.8f32.ln());
    let n = 20_000;
    let mut total = 0.0f64;
    for k in 0..n {
        let a = -2.0 + 4.0 * (k as f64 + 0.5) / n as f64;
        let x = (a / 2.0).atanh();
        let e = ((x - f64::from(mean)) / f64::from(log_std).exp()) as f32;
        let mut act = [0.0f32];
        let lp = squashed_gaussian(&[mean, log_std], &[e], &[2.0], &[0.0], Squash { bound: clamp_bound, env_units: true }, &mut act);
        total += f64::from(lp).exp() * 4.0 / n as f64;
    }
    assert!((total - 1.0).abs() < 2e-3, "density integrates to {total}");
}

#[test]
fn squashed_gaussian_gradient_matches_finite_differences() {
    let (scale, bias) = ([2.0f32, 0.5], [0.0f32, 1.0]);
    let eps = [0.7f32, -1.3];
    let (w, c) = ([0.6f32, -1.1], 0.35f32);
    for (bound, env_units) in [(LogStdBound::Tanh { min: -5.0, max: 2.0 }, true), (LogStdBound::Clamp { min: -20.0, max: 2.0 }, false)] {
        let squash = Squash { bound, env_units };
        let out = [0.3f32, -0.8, -0.5, 0.4];
        let objective = |o: &[f32]| -> f64 {
            let mut a = [0.0f32; 2];
            let lp = squashed_gaussian(o, &eps, &scale, &bias, squash, &mut a);
            f64::from(w[0] * a[0] + w[1] * a[1] + c * lp)
        };
        let mut grad = [0.0f32; 4];
        squashed_gaussian_grad(&out, &eps, &scale, squash, &w, c, &mut grad);
        for k in 0..4 {
            let h = 1e-3f32;
            let (mut plus, mut minus) = (out, out);
            plus[k] += h;
            minus[k] -= h;
            let fd = (objective(&plus) - objective(&minus)) / (2.0 * f64::from(h));
            assert!((f64::from(grad[k]) - fd).abs() < 2e-3 * (1.0 + fd.abs()), "{bound:?} output {k}: {} vs {fd}", grad[k]);
        }
    }
}

#[test]
fn sac_losses_match_hand_computation() {
    // y = r + gamma (1 - d) (min(q1', q2') - alpha log pi'): 1 + 0.99 (2.5 + 0.24), and 2.
    let mut y = [0.0f32; 2];
    sac_targets(&[1.0, 2.0], &[0.0, 1.0], &[3.0, 4.0], &[2.5, 5.0], &[-1.2, 0.3], 0.2, 0.99, &mut y);
    assert_rel(f64::from(y[0]), 1.0 + 0.99 * 2.74, "target 0");
    assert_rel(f64::from(y[1]), 2.0, "target 1");
    // Actor: mean(alpha log pi - min(q1, q2)) = mean(-0.24 - 2.5, 0.06 - 4).
    let (mut dl, mut d1, mut d2) = ([0.0f32; 2], [0.0f32; 2], [0.0f32; 2]);
    let actor = sac_actor_objective(&[-1.2, 0.3], &[3.0, 4.0], &[2.5, 5.0], 0.2, &mut dl, &mut d1, &mut d2);
    assert_rel(actor, (-2.74 - 3.94) / 2.0, "actor loss");
    assert_eq!((dl, d1, d2), ([0.1, 0.1], [0.0, -0.5], [-0.5, 0.0]));
    // Temperature: mean(log pi + target) = mean(-2.2, -0.7) = -1.45 with target entropy -1.
    let log_alpha = 0.2f32.ln();
    let (loss, grad) = alpha_loss(log_alpha, &[-1.2, 0.3], -1.0, AlphaLoss::Alpha);
    assert_rel(loss, 0.2 * 1.45, "cleanrl alpha loss");
    assert_rel(f64::from(grad), 0.2 * 1.45, "cleanrl alpha grad");
    let (loss, grad) = alpha_loss(log_alpha, &[-1.2, 0.3], -1.0, AlphaLoss::LogAlpha);
    assert_rel(loss, 0.2f64.ln() * 1.45, "sb3 alpha loss");
    assert_rel(f64::from(grad), 1.45, "sb3 alpha grad");
    // Both gradients are the finite differences of their losses in log alpha.
    for kind in [AlphaLoss::Alpha, AlphaLoss::LogAlpha] {
        let h = 1e-3f32;
        let fd = (alpha_loss(log_alpha + h, &[-1.2, 0.3], -1.0, kind).0 - alpha_loss(log_alpha - h, &[-1.2, 0.3], -1.0, kind).0) / (2.0 * f64::from(h));
        assert!((fd - f64::from(alpha_loss(log_alpha, &[-1.2, 0.3], -1.0, kind).1)).abs() < 1e-3, "{kind:?}");
    }
}

#[test]
fn twin_critic_loss_matches_hand_computation() {
    let (mut d1, mut d2) = ([0.0f32; 2], [0.0f32; 2]);
    let (l1, l2) = gomdp_agents::twin_critic_loss(&[1.0, 2.0], &[0.0, 3.0], &[1.5, 1.0], 0.5, &mut d1, &mut d2);
    assert_rel(l1, 0.625, "qf1 loss");
    assert_rel(l2, 3.125, "qf2 loss");
    // d/dq of 0.5 (l1 + l2) = 0.5 * 2 (q - y) / m.
    assert_eq!(d1, [-0.25, 0.5]);
    assert_eq!(d2, [-0.75, 1.0]);
}

#[test]
fn sac_actor_gradient_reaches_the_actor_through_dq_da() {
    let (obs_dim, d, m) = (3, 2, 5);
    let actor = random_net(&[obs_dim, 8, 2 * d], Activation::Tanh, 4);
    let qf1 = random_net(&[obs_dim + d, 8, 1], Activation::Tanh, 5);
    let qf2 = random_net(&[obs_dim + d, 8, 1], Activation::Tanh, 6);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let obs = random_vec(&mut rng, m * obs_dim, -1.0, 1.0);
    let eps = random_vec(&mut rng, m * d, -1.5, 1.5);
    let (low, high) = ([-2.0f32, 0.0], [2.0f32, 1.0]);
    for (bound, env_units) in [(LogStdBound::Tanh { min: -5.0, max: 2.0 }, true), (LogStdBound::Clamp { min: -20.0, max: 2.0 }, false)] {
        let bound = Squash { bound, env_units };
        let mut grads = vec![0.0; actor.n_params()];
        sac_actor_loss(&actor, &qf1, &qf2, &obs, &eps, &low, &high, bound, 0.3, &mut grads, &mut SacScratch::default()).unwrap();
        let loss = |net: &Mlp| {
            let mut g = vec![0.0; net.n_params()];
            sac_actor_loss(net, &qf1, &qf2, &obs, &eps, &low, &high, bound, 0.3, &mut g, &mut SacScratch::default()).unwrap()
        };
        check_param_gradients(&actor, &grads, &loss, &format!("sac actor {bound:?}"));
    }
}

// ---------------------------------------------------------------- TD3

#[test]
fn td3_target_and_smoothing_match_hand_computation() {
    let mut y = [0.0f32; 2];
    td3_targets(&[1.0, 2.0], &[0.0, 1.0], &[3.0, 4.0], &[2.5, 5.0], 0.99, &mut y);
    assert_rel(f64::from(y[0]), 1.0 + 0.99 * 2.5, "target 0");
    assert_rel(f64::from(y[1]), 2.0, "target 1");
    // Noise 0.2 * 3 = 0.6 is clipped to 0.5, times scale 2: 1.8 + 1 = 2.8, clipped to the box's 2.
    // Noise 0.2 * -1 = -0.2, times scale 1: -0.2 - 0.2 = -0.4.
    let mut out = [0.0f32; 4];
    smoothed_target_actions(&[1.8, -0.2, 0.0, 0.5], &[3.0, -1.0, 0.1, 0.0], 0.2, 0.5, &[2.0, 1.0], &[-2.0, -1.0], &[2.0, 1.0], &mut out);
    for (got, want) in out.iter().zip([2.0, -0.4, 0.04, 0.5]) {
        assert_rel(f64::from(*got), want, "smoothed action");
    }
    let mut a = [0.0f32; 2];
    squash_actions(&[0.5, -2.0], &[2.0, 0.5], &[0.0, 1.0], &mut a);
    assert_rel(f64::from(a[0]), 2.0 * 0.5f64.tanh(), "squash 0");
    assert_rel(f64::from(a[1]), 0.5 * (-2.0f64).tanh() + 1.0, "squash 1");
}

#[test]
fn td3_actor_gradient_matches_finite_differences() {
    let (obs_dim, d, m) = (3, 2, 5);
    let actor = random_net(&[obs_dim, 8, d], Activation::Tanh, 8);
    let qf1 = random_net(&[obs_dim + d, 8, 1], Activation::Tanh, 9);
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    let obs = random_vec(&mut rng, m * obs_dim, -1.0, 1.0);
    let (scale, bias) = ([2.0f32, 0.5], [0.0f32, 0.5]);
    let mut grads = vec![0.0; actor.n_params()];
    td3_actor_loss(&actor, &qf1, &obs, &scale, &bias, &mut grads, &mut Td3Scratch::default()).unwrap();
    let loss = |net: &Mlp| {
        let mut g = vec![0.0; net.n_params()];
        td3_actor_loss(net, &qf1, &obs, &scale, &bias, &mut g, &mut Td3Scratch::default()).unwrap()
    };
    check_param_gradients(&actor, &grads, &loss, "td3 actor");
}

// ---------------------------------------------------------------- tiny environments

/// A one-step task with observation (1): three discrete actions paying 0, 1 and 0.3, or a box
/// action in [-1, 1] paying `-(a - 0.5)^2`. Every step terminates.
struct Bandit {
    obs_space: Space,
    act_space: Space,
}

impl Bandit {
    fn new(continuous: bool) -> Self {
        let act_space = if continuous { Space::uniform_box(1, -1.0, 1.0).unwrap() } else { Space::Discrete { n: 3 } };
        Bandit { obs_space: Space::uniform_box(1, 0.0, 1.0).unwrap(), act_space }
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
        self.act_space.check(action)?;
        let reward = match action {
            Action::Discrete(a) => [0.0, 1.0, 0.3][*a],
            Action::Continuous(a) => -(f64::from(a[0]) - 0.5).powi(2),
            Action::MultiDiscrete(_) => unreachable!("checked above"),
        };
        obs[0] = 1.0;
        Ok(StepResult { reward, terminated: true, truncated: false, info: Info::new() })
    }
}

/// A noisy walk on the line: observation (x, t / 5), x moves by the action (discrete: -0.5 or
/// +0.5; box: a in [-1, 1]) plus noise, reward `-|x|`; terminates when |x| > 2, and the registry
/// style time limit truncates at 5 steps.
struct Walk {
    x: f64,
    t: u64,
    rng: EnvRng,
    obs_space: Space,
    act_space: Space,
}

impl Walk {
    fn new(continuous: bool) -> Self {
        let act_space = if continuous { Space::uniform_box(1, -1.0, 1.0).unwrap() } else { Space::Discrete { n: 2 } };
        Walk { x: 0.0, t: 0, rng: EnvRng::default(), obs_space: Space::uniform_box(2, -10.0, 10.0).unwrap(), act_space }
    }
    fn write(&self, obs: &mut [f32]) {
        obs[0] = self.x as f32;
        obs[1] = self.t as f32 / 5.0;
    }
}

impl Env for Walk {
    fn observation_space(&self) -> &Space {
        &self.obs_space
    }
    fn action_space(&self) -> &Space {
        &self.act_space
    }
    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> CoreResult<Info> {
        self.rng.reseed(seed);
        self.x = self.rng.rng().random_range(-1.0..1.0);
        self.t = 0;
        self.write(obs);
        Ok(Info::new())
    }
    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> CoreResult<StepResult> {
        self.act_space.check(action)?;
        let push = match action {
            Action::Discrete(a) => if *a == 1 { 0.5 } else { -0.5 },
            Action::Continuous(a) => f64::from(a[0]),
            Action::MultiDiscrete(_) => unreachable!("checked above"),
        };
        self.x += push + self.rng.rng().random_range(-0.3..0.3);
        self.t += 1;
        self.write(obs);
        Ok(StepResult { reward: -self.x.abs(), terminated: self.x.abs() > 2.0, truncated: false, info: Info::new() })
    }
}

fn vec_env(n: usize, make: impl Fn() -> Box<dyn Env>) -> VecEnv {
    VecEnv::new((0..n).map(|_| make()).collect(), AutoresetMode::SameStep).unwrap()
}

fn bandit_envs(continuous: bool) -> VecEnv {
    vec_env(1, || Box::new(Checked::new(Bandit::new(continuous), None)))
}

fn walk_envs(n: usize, continuous: bool) -> VecEnv {
    vec_env(n, || Box::new(Checked::new(Walk::new(continuous), Some(5))))
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("gomdp-offpolicy-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

// ---------------------------------------------------------------- replay and truncation

#[test]
fn the_replay_buffer_bootstraps_truncated_and_not_terminated_transitions() {
    // Walk truncates at step 5 unless |x| > 2 terminated it earlier.
    let mut envs = walk_envs(3, false);
    envs.reset(Some(5)).unwrap();
    let mut rb = ReplayBuffer::new(100, 2, 1).unwrap();
    let mut obs = envs.observations().to_vec();
    let mut n_truncated = 0;
    let mut expected = Vec::new();
    for step in 0..12 {
        let actions: Vec<Action> = (0..3).map(|e| Action::Discrete((step + e) % 2)).collect();
        envs.step(&actions).unwrap();
        let stored: Vec<f32> = (0..3).map(|e| ((step + e) % 2) as f32).collect();
        rb.push_vec_step(&obs, &stored, &envs).unwrap();
        for e in 0..3 {
            let ended = envs.terminated()[e] || envs.truncated()[e];
            let next = if ended { &envs.final_observations()[2 * e..2 * e + 2] } else { &envs.observations()[2 * e..2 * e + 2] };
            if ended {
                // The stored next observation is the ended episode's last one, not the reset one.
                assert!(next[1] > 0.0 && envs.observations()[2 * e + 1] == 0.0);
            }
            n_truncated += usize::from(envs.truncated()[e]);
            expected.push((obs[2 * e..2 * e + 2].to_vec(), next.to_vec(), if envs.terminated()[e] { 1.0 } else { 0.0 }));
        }
        obs = envs.observations().to_vec();
    }
    assert!(n_truncated > 0, "the walk never hit its time limit");
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut batch = ReplayBatch::default();
    rb.sample(400, &mut rng, &mut batch).unwrap();
    for i in 0..batch.len() {
        let row = expected.iter().find(|(o, n, _)| o[..] == batch.obs[2 * i..2 * i + 2] && n[..] == batch.next_obs[2 * i..2 * i + 2]);
        let (_, next, done) = row.expect("every sampled row is a stored transition");
        assert_eq!(batch.terminated[i], *done);
        // A truncated row (t = 5 / 5 reached without termination) keeps done = 0.
        if next[1] == 1.0 && next[0].abs() <= 2.0 {
            assert_eq!(batch.terminated[i], 0.0);
        }
    }
}

// ---------------------------------------------------------------- learning

#[test]
fn dqn_learns_the_bandit() {
    let config = DqnConfig {
        total_timesteps: 2_000,
        learning_rate: 1e-3,
        buffer_size: 1_000,
        batch_size: 32,
        target_network_frequency: 50,
        learning_starts: 200,
        train_frequency: 1,
        exploration_fraction: 0.3,
        hidden: vec![32],
        seed: 3,
        ..DqnConfig::preset(Preset::CleanRl)
    };
    let dir = temp_dir("dqn-bandit");
    let options = RunOptions { out_dir: Some(dir.clone()), ..RunOptions::default() };
    let mut rows = 0;
    let out = dqn::train(bandit_envs(false), &config, &options, Some("test/Bandit"), &mut |_| rows += 1).unwrap();
    assert_eq!(rows, 20, "a progress record every 100 steps");
    let curve = std::fs::read_to_string(dir.join("curve.csv")).unwrap();
    assert_eq!(
        curve.lines().next().unwrap(),
        "global_step,charts/episodic_return,charts/episodic_length,charts/SPS,charts/episodes,losses/td_loss,losses/q_values,charts/epsilon"
    );
    assert_eq!(curve.lines().count(), 21);
    // The checkpoint's policy acts greedily.
    let mut policy = OffPolicyPolicy::load(&gomdp_agents::checkpoint_path(&dir)).unwrap();
    assert_eq!((policy.algo.as_str(), policy.env_id.as_deref()), ("dqn", Some("test/Bandit")));
    assert_eq!(policy.act(&[1.0]).unwrap(), Action::Discrete(1));
    assert!(policy.act(&[1.0, 2.0]).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
    let mut q = [0.0f32; 3];
    let mut scratch = vec![0.0; out.q_network.scratch_len()];
    out.q_network.forward_one(&[1.0], &mut q, &mut scratch).unwrap();
    assert_eq!(dqn::argmax(&q), 1, "Q = {q:?}");
    // One-step episodes: Q(s, a) is the expected reward.
    for (got, want) in q.iter().zip([0.0, 1.0, 0.3]) {
        assert!((got - want).abs() < 0.1, "Q = {q:?}");
    }
    assert_eq!(out.global_step, 2_000);
}

#[test]
fn sac_learns_the_continuous_bandit() {
    let config = SacConfig {
        total_timesteps: 1_500,
        learning_starts: 100,
        batch_size: 64,
        policy_lr: 1e-3,
        q_lr: 1e-3,
        hidden: vec![32, 32],
        seed: 2,
        ..SacConfig::preset(Preset::CleanRl)
    };
    let dir = temp_dir("sac-bandit");
    let options = RunOptions { out_dir: Some(dir.clone()), ..RunOptions::default() };
    let out = sac::train(bandit_envs(true), &config, &options, None, &mut |_| {}).unwrap();
    let mut policy = OffPolicyPolicy::load(&gomdp_agents::checkpoint_path(&dir)).unwrap();
    let Action::Continuous(loaded) = policy.act(&[1.0]).unwrap() else { panic!("SAC acts in a box") };
    std::fs::remove_dir_all(&dir).unwrap();
    let mut head = [0.0f32; 2];
    let mut scratch = vec![0.0; out.actor.scratch_len()];
    out.actor.forward_one(&[1.0], &mut head, &mut scratch).unwrap();
    let mut a = [0.0f32];
    sac_mean_action(&head, &[-1.0], &[1.0], &mut a);
    assert!((a[0] - 0.5).abs() < 0.15, "SAC's mean action {} (optimum 0.5)", a[0]);
    assert_eq!(loaded[0], a[0]);
    assert!(out.alpha < 1.0, "the temperature fell to {}", out.alpha);
}

#[test]
fn td3_learns_the_continuous_bandit() {
    let config = Td3Config {
        total_timesteps: 1_500,
        learning_starts: 100,
        batch_size: 64,
        learning_rate: 1e-3,
        actor_hidden: vec![32, 32],
        critic_hidden: vec![32, 32],
        seed: 2,
        ..Td3Config::preset(Preset::CleanRl)
    };
    let dir = temp_dir("td3-bandit");
    let options = RunOptions { out_dir: Some(dir.clone()), ..RunOptions::default() };
    let out = td3::train(bandit_envs(true), &config, &options, None, &mut |_| {}).unwrap();
    let mut policy = OffPolicyPolicy::load(&gomdp_agents::checkpoint_path(&dir)).unwrap();
    let Action::Continuous(a) = policy.act(&[1.0]).unwrap() else { panic!("TD3 acts in a box") };
    assert!((a[0] - 0.5).abs() < 0.1, "TD3's loaded policy acts {}", a[0]);
    std::fs::remove_dir_all(&dir).unwrap();
    let mut raw = [0.0f32];
    let mut scratch = vec![0.0; out.actor.scratch_len()];
    out.actor.forward_one(&[1.0], &mut raw, &mut scratch).unwrap();
    let mut a = [0.0f32];
    squash_actions(&raw, &[1.0], &[0.0], &mut a);
    assert!((a[0] - 0.5).abs() < 0.1, "TD3's action {} (optimum 0.5)", a[0]);
}

// ---------------------------------------------------------------- resume

fn strip_sps(path: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let mut cols: Vec<&str> = l.split(',').collect();
            cols[3] = "";
            cols.join(",")
        })
        .collect()
}

/// Runs `train` whole with checkpoints every `every` vector steps, then again stopped after
/// `every` steps and resumed; checks the learning curves agree and returns both results.
fn whole_and_resumed<T>(name: &str, every: u64, train: &dyn Fn(&RunOptions) -> T) -> (T, T) {
    let whole_dir = temp_dir(&format!("{name}-whole"));
    let full = train(&RunOptions { out_dir: Some(whole_dir.clone()), checkpoint_every: Some(every), ..RunOptions::default() });
    let split_dir = temp_dir(&format!("{name}-split"));
    train(&RunOptions { out_dir: Some(split_dir.clone()), checkpoint_every: Some(every), stop_after: Some(every), resume: false });
    let resumed = train(&RunOptions { out_dir: Some(split_dir.clone()), checkpoint_every: Some(every), stop_after: None, resume: true });
    let whole_curve = strip_sps(&whole_dir.join("curve.csv"));
    assert_eq!(strip_sps(&split_dir.join("curve.csv")), whole_curve, "{name}: learning curves differ");
    assert!(whole_curve.len() > 3);
    std::fs::remove_dir_all(&whole_dir).unwrap();
    std::fs::remove_dir_all(&split_dir).unwrap();
    (full, resumed)
}

#[test]
fn resumed_dqn_equals_the_uninterrupted_run() {
    let config = DqnConfig {
        total_timesteps: 2 * 300,
        buffer_size: 200,
        batch_size: 16,
        learning_starts: 50,
        train_frequency: 2,
        target_network_frequency: 20,
        hidden: vec![16],
        log_frequency: 25,
        seed: 9,
        ..DqnConfig::preset(Preset::Sb3)
    };
    let (full, resumed) = whole_and_resumed("dqn", 100, &|o| dqn::train(walk_envs(2, false), &config, o, Some("test/Walk"), &mut |_| {}).unwrap().q_network);
    assert_eq!(full, resumed);
    // Another algorithm's or another config's checkpoint is refused.
    let dir = temp_dir("dqn-refuse");
    let options = RunOptions { out_dir: Some(dir.clone()), checkpoint_every: Some(50), stop_after: Some(50), resume: false };
    dqn::train(walk_envs(2, false), &config, &options, None, &mut |_| {}).unwrap();
    let resume = RunOptions { resume: true, stop_after: None, ..options };
    let other = DqnConfig { gamma: 0.9, ..config.clone() };
    let err = dqn::train(walk_envs(2, false), &other, &resume, None, &mut |_| {}).unwrap_err().to_string();
    assert!(err.contains("config differs"), "{err}");
    let err = td3::train(walk_envs(2, true), &Td3Config::preset(Preset::Sb3), &resume, None, &mut |_| {}).unwrap_err().to_string();
    assert!(err.contains("not td3"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn resumed_sac_equals_the_uninterrupted_run() {
    let config = SacConfig {
        total_timesteps: 2 * 120,
        buffer_size: 100,
        batch_size: 16,
        learning_starts: 30,
        hidden: vec![16],
        log_frequency: 25,
        seed: 5,
        ..SacConfig::preset(Preset::CleanRl)
    };
    let (full, resumed) = whole_and_resumed("sac", 40, &|o| {
        let out = sac::train(walk_envs(2, true), &config, o, None, &mut |_| {}).unwrap();
        (out.actor, out.qf1, out.qf2, out.alpha, out.global_step)
    });
    assert_eq!(full, resumed);
}

#[test]
fn resumed_td3_equals_the_uninterrupted_run() {
    let config = Td3Config {
        total_timesteps: 2 * 120,
        buffer_size: 100,
        batch_size: 16,
        learning_starts: 30,
        actor_hidden: vec![16],
        critic_hidden: vec![16],
        log_frequency: 25,
        seed: 6,
        ..Td3Config::preset(Preset::Sb3)
    };
    let (full, resumed) = whole_and_resumed("td3", 40, &|o| {
        let out = td3::train(walk_envs(2, true), &config, o, None, &mut |_| {}).unwrap();
        (out.actor, out.qf1, out.qf2, out.global_step)
    });
    assert_eq!(full, resumed);
}

// ---------------------------------------------------------------- determinism and bad input

#[test]
fn one_seed_reproduces_a_run_and_bad_input_is_an_error() {
    let config = SacConfig { total_timesteps: 80, learning_starts: 20, batch_size: 8, hidden: vec![8], ..SacConfig::preset(Preset::Sb3) };
    let a = sac::train(walk_envs(1, true), &config, &RunOptions::default(), None, &mut |_| {}).unwrap();
    let b = sac::train(walk_envs(1, true), &config, &RunOptions::default(), None, &mut |_| {}).unwrap();
    assert_eq!(a.actor, b.actor);
    assert_eq!(a.episodes, b.episodes);
    let other = sac::train(walk_envs(1, true), &SacConfig { seed: 2, ..config.clone() }, &RunOptions::default(), None, &mut |_| {}).unwrap();
    assert_ne!(a.actor, other.actor);

    let err = dqn::train(walk_envs(1, true), &DqnConfig::preset(Preset::Sb3), &RunOptions::default(), None, &mut |_| {}).unwrap_err();
    assert_eq!(err.to_string(), "DQN does not support the action space Box(shape=(1,)) (only discrete actions)");
    let err = sac::train(walk_envs(1, false), &SacConfig::preset(Preset::Sb3), &RunOptions::default(), None, &mut |_| {}).unwrap_err();
    assert!(err.to_string().starts_with("SAC does not support the action space Discrete(2)"), "{err}");
    let err = td3::train(walk_envs(1, false), &Td3Config::preset(Preset::Sb3), &RunOptions::default(), None, &mut |_| {}).unwrap_err();
    assert!(err.to_string().starts_with("TD3 does not support the action space Discrete(2)"), "{err}");
    let bad = DqnConfig { batch_size: 0, ..DqnConfig::preset(Preset::Sb3) };
    let err = dqn::train(walk_envs(1, false), &bad, &RunOptions::default(), None, &mut |_| {}).unwrap_err();
    assert_eq!(err.to_string(), "invalid batch_size = 0: must be at least 1");
    let bad = SacConfig { tau: 0.0, ..SacConfig::preset(Preset::Sb3) };
    assert!(sac::train(walk_envs(1, true), &bad, &RunOptions::default(), None, &mut |_| {}).is_err());
    let next_step = VecEnv::new(vec![Box::new(Checked::new(Walk::new(true), Some(5))) as Box<dyn Env>], AutoresetMode::NextStep).unwrap();
    let err = td3::train(next_step, &Td3Config::preset(Preset::Sb3), &RunOptions::default(), None, &mut |_| {}).unwrap_err();
    assert!(err.to_string().contains("same-step") || err.to_string().contains("SameStep"), "{err}");
}
