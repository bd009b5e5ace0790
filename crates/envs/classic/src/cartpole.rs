//! CartPole-v1 with the dynamics, constants, termination and seeding of Gymnasium 1.x
//! (`gymnasium/envs/classic_control/cartpole.py` in Farama-Foundation/Gymnasium, release 1.4.0).

use gomdp_core::{Action, Env, Info, NumpyGenerator, Result, Space, StepResult};

/// Id of the cart-pole environment.
pub const CARTPOLE_ID: &str = "gomdp/CartPole-v1";

/// Gymnasium's `max_episode_steps` for CartPole-v1.
pub const CARTPOLE_MAX_EPISODE_STEPS: u64 = 500;

/// Gravity in m/s^2.
pub const GRAVITY: f64 = 9.8;
/// Mass of the cart in kg.
pub const MASS_CART: f64 = 1.0;
/// Mass of the pole in kg.
pub const MASS_POLE: f64 = 0.1;
/// Half the pole's length in m (Gymnasium's `length`).
pub const HALF_POLE_LENGTH: f64 = 0.5;
/// Magnitude of the push in N.
pub const FORCE_MAG: f64 = 10.0;
/// Seconds between state updates.
pub const TAU: f64 = 0.02;
/// The cart position beyond which an episode terminates, in m.
pub const X_THRESHOLD: f64 = 2.4;
/// The pole angle beyond which an episode terminates, 12 degrees in rad, computed as Gymnasium
/// computes it (`12 * 2 * math.pi / 360`).
pub const THETA_THRESHOLD_RADIANS: f64 = 12.0 * 2.0 * std::f64::consts::PI / 360.0;

/// Total mass in kg, `masspole + masscart` as Gymnasium adds them.
const TOTAL_MASS: f64 = MASS_POLE + MASS_CART;
/// Pole mass times half length, in kg m.
const POLEMASS_LENGTH: f64 = MASS_POLE * HALF_POLE_LENGTH;
/// Initial state components are drawn from `uniform(-RESET_BOUND, RESET_BOUND)`.
const RESET_BOUND: f64 = 0.05;

/// Configuration of [`CartPole`].
///
/// | Name | Default | Purpose | Range |
/// |---|---|---|---|
/// | `sutton_barto_reward` | `false` | reward 0 per step and -1 at termination instead of 1 per step | `true`, `false` |
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CartPoleConfig {
    /// Gymnasium's `sutton_barto_reward`: 0 for every step that does not end the episode and -1
    /// for the terminating step (and every step after it), as in Barto, Sutton and Anderson (1983).
    pub sutton_barto_reward: bool,
}

/// A pole hinged on a cart that moves along a frictionless track: Gymnasium's CartPole-v1.
///
/// ## Description
/// The cart-pole problem of Barto, Sutton and Anderson (1983), with the equations of Florian
/// (2007), "Correct equations for the dynamics of the cart-pole system", integrated by explicit
/// Euler with τ = 0.02 s exactly as Gymnasium 1.x's `cartpole.py` does it: the same constants,
/// the same order of floating-point operations in f64 (Python floats), observations cast to f32.
/// A seeded trajectory therefore equals Gymnasium's bit for bit (checked against recorded
/// Gymnasium trajectories in `tests/gymnasium.rs`).
/// It is a sanity task for learning agents, not a thesis environment: the thesis's agents are
/// checked on it before they meet the thesis's own problems.
///
/// ## Action Space
/// `Discrete(2)`: 0 pushes the cart to the left with 10 N, 1 pushes it to the right.
///
/// ## Observation Space
/// | Index | Name | Unit | Min | Max |
/// |---|---|---|---|---|
/// | 0 | cart position x | m | -4.8 | 4.8 |
/// | 1 | cart velocity | m/s | -inf | inf |
/// | 2 | pole angle θ (0 is upright) | rad | -0.41887903 (-24°) | 0.41887903 (24°) |
/// | 3 | pole angular velocity | rad/s | -inf | inf |
///
/// The bounds are Gymnasium's, as f32. The episode terminates well inside them: at
/// |x| > 2.4 m or |θ| > 12° (0.2094 rad).
///
/// ## Rewards
/// +1 for every step, the terminating step included (Gymnasium's default). With
/// `sutton_barto_reward`, 0 per step and -1 for the terminating step.
///
/// ## Starting State
/// Every component uniform in [-0.05, 0.05], drawn by numpy's `default_rng(seed)` as
/// `uniform(-0.05, 0.05, size=4)`. `reset(Some(seed))` makes a fresh generator; `reset(None)`
/// continues the stream (a never-seeded environment starts from seed 0, gomdp's convention).
///
/// ## Episode End
/// 1. Termination: the pole angle leaves ±12°.
/// 2. Termination: the cart position leaves ±2.4 m (the cart's centre reaches the display edge).
/// 3. Truncation: 500 steps (the registry's `max_episode_steps`).
///
/// ## Arguments
/// See [`CartPoleConfig`]. Registry option: `sutton_barto_reward` (boolean).
/// ```
/// let mut reg = gomdp_core::Registry::new();
/// gomdp_classic::register(&mut reg);
/// let mut env = reg.make("gomdp/CartPole-v1", &gomdp_core::EnvOptions::new()).unwrap();
/// let (obs, _) = env.reset(Some(0)).unwrap();
/// assert!(obs.iter().all(|x| x.abs() <= 0.05));
/// let (_, reward, terminated, truncated, _) = env.step(&gomdp_core::Action::Discrete(1)).unwrap();
/// assert_eq!((reward, terminated, truncated), (1.0, false, false));
/// ```
///
/// ## Vectorized
/// No native batched form; use `gomdp_core::VecEnv`.
///
/// ## Version History
/// - v1: Gymnasium's CartPole-v1 (500-step limit, reward threshold 475), the only version ported.
#[derive(Debug, Clone)]
pub struct CartPole {
    config: CartPoleConfig,
    /// (x, x_dot, theta, theta_dot) in m, m/s, rad, rad/s.
    state: [f64; 4],
    /// Steps taken since the episode terminated (Gymnasium's `steps_beyond_terminated`).
    steps_beyond_terminated: Option<u64>,
    numpy: NumpyGenerator,
    obs_space: Space,
    act_space: Space,
}

impl CartPole {
    /// A cart-pole with the given reward convention; call `reset` before `step`.
    #[must_use]
    pub fn new(config: CartPoleConfig) -> Self {
        // Gymnasium builds the bound vector in f32.
        let x_bound = f64::from((X_THRESHOLD * 2.0) as f32);
        let theta_bound = f64::from((THETA_THRESHOLD_RADIANS * 2.0) as f32);
        let high = vec![x_bound, f64::INFINITY, theta_bound, f64::INFINITY];
        let low = high.iter().map(|h| -h).collect();
        CartPole {
            config,
            state: [0.0; 4],
            steps_beyond_terminated: None,
            numpy: NumpyGenerator::new(0),
            obs_space: Space::Box { low, high },
            act_space: Space::Discrete { n: 2 },
        }
    }

    /// The physical state (x, x_dot, θ, θ_dot) in f64, as Gymnasium's `env.unwrapped.state`.
    #[must_use]
    pub fn state(&self) -> [f64; 4] {
        self.state
    }

    /// Starts an episode from `state` (x, x_dot, θ, θ_dot) instead of a random one, without
    /// touching the random stream, and writes its observation into `obs`.
    ///
    /// Gymnasium users do this by assigning `env.unwrapped.state`; a non-finite component is an
    /// error here.
    pub fn reset_to_state(&mut self, state: [f64; 4], obs: &mut [f32]) -> Result<()> {
        if let Some(bad) = state.iter().find(|v| !v.is_finite()) {
            return Err(gomdp_core::Error::Env(format!("cart-pole state component {bad} is not finite")));
        }
        check_len(obs, 4)?;
        self.state = state;
        self.steps_beyond_terminated = None;
        self.write_obs(obs);
        Ok(())
    }

    fn write_obs(&self, obs: &mut [f32]) {
        for (o, s) in obs.iter_mut().zip(self.state) {
            *o = s as f32;
        }
    }
}

/// One Euler step of Gymnasium's cart-pole from `state` under `force` (N): the new state.
///
/// Written in the order Gymnasium evaluates it, so that every intermediate rounds the same way:
/// `temp = (F + m_p l θ_dot^2 sin θ) / M`,
/// `θ_acc = (g sin θ - cos θ temp) / (l (4/3 - m_p cos^2 θ / M))`,
/// `x_acc = temp - m_p l θ_acc cos θ / M`, then x += τ x_dot, x_dot += τ x_acc, θ += τ θ_dot,
/// θ_dot += τ θ_acc.
#[must_use]
pub fn cartpole_step(state: [f64; 4], force: f64) -> [f64; 4] {
    let [x, x_dot, theta, theta_dot] = state;
    let costheta = theta.cos();
    let sintheta = theta.sin();
    let temp = (force + POLEMASS_LENGTH * (theta_dot * theta_dot) * sintheta) / TOTAL_MASS;
    let thetaacc = (GRAVITY * sintheta - costheta * temp)
        / (HALF_POLE_LENGTH * (4.0 / 3.0 - MASS_POLE * (costheta * costheta) / TOTAL_MASS));
    let xacc = temp - POLEMASS_LENGTH * thetaacc * costheta / TOTAL_MASS;
    [x + TAU * x_dot, x_dot + TAU * xacc, theta + TAU * theta_dot, theta_dot + TAU * thetaacc]
}

/// Whether Gymnasium's cart-pole terminates in `state`.
#[must_use]
// Gymnasium's four comparisons, kept literally: unlike `!range.contains`, they are false for NaN.
#[allow(clippy::manual_range_contains)]
pub fn cartpole_terminated(state: [f64; 4]) -> bool {
    let [x, _, theta, _] = state;
    x < -X_THRESHOLD || x > X_THRESHOLD || theta < -THETA_THRESHOLD_RADIANS || theta > THETA_THRESHOLD_RADIANS
}

impl Env for CartPole {
    fn observation_space(&self) -> &Space {
        &self.obs_space
    }

    fn action_space(&self) -> &Space {
        &self.act_space
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<Info> {
        check_len(obs, 4)?;
        if let Some(seed) = seed {
            self.numpy = NumpyGenerator::new(seed);
        }
        let drawn = self.numpy.uniform_n(-RESET_BOUND, RESET_BOUND, 4)?;
        self.state.copy_from_slice(&drawn);
        self.steps_beyond_terminated = None;
        self.write_obs(obs);
        Ok(Info::new())
    }

    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> Result<StepResult> {
        let a = self.act_space.check_discrete(action)?;
        check_len(obs, 4)?;
        let force = if a == 1 { FORCE_MAG } else { -FORCE_MAG };
        self.state = cartpole_step(self.state, force);
        let terminated = cartpole_terminated(self.state);
        let sutton_barto = self.config.sutton_barto_reward;
        let reward = if !terminated {
            if sutton_barto { 0.0 } else { 1.0 }
        } else if let Some(beyond) = self.steps_beyond_terminated.as_mut() {
            // Gymnasium warns here: any further step is undefined behaviour, rewarded 0 (or -1).
            *beyond += 1;
            if sutton_barto { -1.0 } else { 0.0 }
        } else {
            self.steps_beyond_terminated = Some(0);
            if sutton_barto { -1.0 } else { 1.0 }
        };
        self.write_obs(obs);
        Ok(StepResult { reward, terminated, truncated: false, info: Info::new() })
    }
}

/// An observation buffer of the wrong length is an error, not a panic.
pub(crate) fn check_len(obs: &[f32], expected: usize) -> Result<()> {
    if obs.len() == expected {
        Ok(())
    } else {
        Err(gomdp_core::Error::BufferLength { expected, got: obs.len() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pushed(state: [f64; 4], action: usize) -> (CartPole, Vec<f32>, StepResult) {
        let mut env = CartPole::new(CartPoleConfig { sutton_barto_reward: false });
        let mut obs = vec![0.0; 4];
        env.reset_to_state(state, &mut obs).unwrap();
        let res = env.step_into(&Action::Discrete(action), &mut obs).unwrap();
        (env, obs, res)
    }

    /// One step from a known state against the equations of motion written out independently:
    /// the pole's angular acceleration from Florian's (2007) frictionless equations,
    /// θ_acc = (g sin θ - cos θ (F + m_p l θ_dot^2 sin θ)/M) / (l (4/3 - m_p cos^2 θ / M)).
    #[test]
    fn one_step_matches_the_closed_form() {
        let (x, v, th, w) = (0.3, -0.7, 0.1, 0.9);
        for (action, f) in [(0, -10.0), (1, 10.0)] {
            let (env, obs, res) = pushed([x, v, th, w], action);
            let (m_c, m_p, l, g) = (1.0, 0.1, 0.5, 9.8);
            let m = m_c + m_p;
            let q = (f + m_p * l * w * w * th.sin()) / m;
            let th_acc = (g * th.sin() - th.cos() * q) / (l * (4.0 / 3.0 - m_p * th.cos().powi(2) / m));
            let x_acc = q - m_p * l * th_acc * th.cos() / m;
            let want = [x + 0.02 * v, v + 0.02 * x_acc, th + 0.02 * w, w + 0.02 * th_acc];
            for (got, want) in env.state().iter().zip(want) {
                assert!((got - want).abs() <= 1e-15 * (1.0 + want.abs()), "action {action}: {got} vs {want}");
            }
            assert_eq!(obs, env.state().map(|s| s as f32).to_vec());
            assert_eq!((res.reward, res.terminated, res.truncated), (1.0, false, false));
        }
    }

    #[test]
    fn upright_and_at_rest_only_the_push_moves_the_cart() {
        // θ = 0, θ_dot = 0: temp = F/M, θ_acc = -F/M / (l (4/3 - m_p/M)), x_acc = temp - m_p l θ_acc / M.
        let (env, _, _) = pushed([0.0; 4], 1);
        let temp = 10.0 / 1.1;
        let th_acc = -temp / (0.5 * (4.0 / 3.0 - 0.1 / 1.1));
        let x_acc = temp - 0.05 * th_acc / 1.1;
        let s = env.state();
        assert_eq!(s[0], 0.0);
        assert_eq!(s[2], 0.0);
        assert!((s[1] - 0.02 * x_acc).abs() < 1e-15 && (s[3] - 0.02 * th_acc).abs() < 1e-15, "{s:?}");
        // Pushing right tips the pole left (negative θ acceleration), and the two pushes mirror.
        assert!(s[3] < 0.0 && s[1] > 0.0);
        let (left, _, _) = pushed([0.0; 4], 0);
        assert_eq!(left.state().map(|v| -v), s);
    }

    #[test]
    fn terminates_exactly_past_the_thresholds() {
        // Position: x_dot carries x across 2.4 in one step (x += τ x_dot, computed first).
        let eps = 1e-9;
        for (x0, v, expect) in [(2.4 - 0.02, 1.0 - 1e-6, false), (2.4 - 0.02, 1.0 + 1e-6, true), (-2.4 + 0.02, -1.0 - 1e-6, true)] {
            let (env, _, res) = pushed([x0, v, 0.0, 0.0], 1);
            assert_eq!(res.terminated, expect, "x0 {x0} v {v}: x = {}", env.state()[0]);
        }
        // Angle: 12 degrees exactly is still alive, a hair beyond is not.
        let thr = THETA_THRESHOLD_RADIANS;
        assert!((thr - 12f64.to_radians()).abs() < 1e-15);
        assert!(!cartpole_terminated([0.0, 0.0, thr, 0.0]));
        assert!(cartpole_terminated([0.0, 0.0, thr + eps, 0.0]));
        assert!(cartpole_terminated([0.0, 0.0, -thr - eps, 0.0]));
        assert!(!cartpole_terminated([X_THRESHOLD, 0.0, -thr, 0.0]));
        assert!(cartpole_terminated([-X_THRESHOLD - eps, 0.0, 0.0, 0.0]));
    }

    #[test]
    fn rewards_follow_both_conventions_including_steps_after_the_end() {
        let start = [2.39, 5.0, 0.0, 0.0];
        for (sutton_barto, want) in [(false, [1.0, 0.0, 0.0]), (true, [-1.0, -1.0, -1.0])] {
            let mut env = CartPole::new(CartPoleConfig { sutton_barto_reward: sutton_barto });
            let mut obs = vec![0.0; 4];
            env.reset_to_state(start, &mut obs).unwrap();
            let got: Vec<f64> = (0..3).map(|_| env.step_into(&Action::Discrete(1), &mut obs).unwrap().reward).collect();
            assert_eq!(got, want, "sutton_barto_reward {sutton_barto}");
            env.reset_to_state([0.0; 4], &mut obs).unwrap();
            let alive = env.step_into(&Action::Discrete(0), &mut obs).unwrap();
            assert_eq!(alive.reward, if sutton_barto { 0.0 } else { 1.0 });
        }
    }

    #[test]
    fn observation_bounds_are_gymnasiums_f32_values() {
        let env = CartPole::new(CartPoleConfig { sutton_barto_reward: false });
        let Space::Box { high, low } = env.observation_space() else { panic!("box expected") };
        assert_eq!(high[0], f64::from(4.8f32));
        assert_eq!(high[2], f64::from(0.418_879_03_f32));
        assert!(high[1].is_infinite() && high[3].is_infinite());
        assert_eq!(low[0], -high[0]);
    }

    #[test]
    fn bad_input_is_an_error() {
        let mut env = CartPole::new(CartPoleConfig { sutton_barto_reward: false });
        let mut obs = vec![0.0; 4];
        assert!(env.reset_to_state([f64::NAN, 0.0, 0.0, 0.0], &mut obs).is_err());
        env.reset_into(Some(1), &mut obs).unwrap();
        assert!(env.step_into(&Action::Discrete(2), &mut obs).is_err());
        assert!(env.step_into(&Action::Continuous(vec![1.0]), &mut obs).is_err());
        let mut short = vec![0.0; 3];
        assert!(env.step_into(&Action::Discrete(1), &mut short).is_err());
        assert!(env.reset_into(None, &mut short).is_err());
    }

    #[test]
    fn seeded_resets_repeat_and_unseeded_resets_continue() {
        let mut env = CartPole::new(CartPoleConfig { sutton_barto_reward: false });
        let mut obs = vec![0.0; 4];
        env.reset_into(Some(5), &mut obs).unwrap();
        let first = env.state();
        env.reset_into(None, &mut obs).unwrap();
        let second = env.state();
        env.reset_into(Some(5), &mut obs).unwrap();
        assert_eq!(env.state(), first);
        let mut numpy = NumpyGenerator::new(5);
        let want: Vec<f64> = numpy.uniform_n(-0.05, 0.05, 8).unwrap();
        assert_eq!(first.to_vec(), want[..4]);
        assert_eq!(second.to_vec(), want[4..]);
    }
}
