//! Pendulum-v1 with the dynamics, cost, clipping and seeding of Gymnasium 1.x
//! (`gymnasium/envs/classic_control/pendulum.py` in Farama-Foundation/Gymnasium, release 1.4.0).

use std::f64::consts::PI;
use std::hint::black_box;

use gomdp_core::{Action, Env, Info, NumpyGenerator, Result, Space, StepResult};

use crate::cartpole::check_len;

/// Id of the pendulum environment.
pub const PENDULUM_ID: &str = "gomdp/Pendulum-v1";

/// Gymnasium's `max_episode_steps` for Pendulum-v1.
pub const PENDULUM_MAX_EPISODE_STEPS: u64 = 200;

/// Gymnasium's default gravity in m/s^2.
pub const DEFAULT_GRAVITY: f64 = 10.0;
/// The angular speed is clipped to ±`MAX_SPEED` rad/s.
pub const MAX_SPEED: f64 = 8.0;
/// The torque is clipped to ±`MAX_TORQUE` N m.
pub const MAX_TORQUE: f64 = 2.0;
/// Seconds per step.
pub const DT: f64 = 0.05;
/// Mass of the pendulum in kg.
pub const MASS: f64 = 1.0;
/// Length of the pendulum in m.
pub const LENGTH: f64 = 1.0;

/// Configuration of [`Pendulum`].
///
/// | Name | Default | Purpose | Range |
/// |---|---|---|---|
/// | `gravity` | 10.0 | Gymnasium's `g`, in m/s^2 | finite |
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PendulumConfig {
    /// Gravitational acceleration g in m/s^2 (Gymnasium's `g` argument).
    pub gravity: f64,
}

/// The inverted pendulum swing-up: Gymnasium's Pendulum-v1.
///
/// ## Description
/// A rigid rod of mass m = 1 kg and length l = 1 m hangs from a frictionless pivot; a torque at
/// the pivot must swing it up and hold it upright. θ is measured from the upright position.
/// One step is Gymnasium's semi-implicit Euler update with dt = 0.05 s:
/// θ_dot' = clip(θ_dot + (3g/(2l) sin θ + 3/(m l^2) u) dt, -8, 8), then θ' = θ + θ_dot' dt,
/// evaluated in Gymnasium's order and precision (θ and θ_dot in f64, the torque u in f32 as
/// numpy keeps a float32 action), so that a seeded trajectory equals Gymnasium's bit for bit
/// (checked against recorded Gymnasium trajectories in `tests/gymnasium.rs`).
/// It is a sanity task for agents with continuous actions, not a thesis environment.
///
/// ## Action Space
/// `Box([-2], [2])`: the torque u in N m. The environment itself clips u to [-2, 2] as Gymnasium
/// does; through the registry an action outside the box is an error, as for every gomdp id.
///
/// ## Observation Space
/// | Index | Name | Unit | Min | Max |
/// |---|---|---|---|---|
/// | 0 | cos θ | 1 | -1 | 1 |
/// | 1 | sin θ | 1 | -1 | 1 |
/// | 2 | angular velocity θ_dot | rad/s | -8 | 8 |
///
/// ## Rewards
/// r = -(θ_n^2 + 0.1 θ_dot^2 + 0.001 u^2), with θ_n = θ normalised into [-π, π) and u the clipped
/// torque, all from the state before the step. The best reward is 0 (upright, at rest, no
/// torque); the worst is about -16.27.
///
/// ## Starting State
/// θ uniform in [-π, π] and θ_dot uniform in [-1, 1], drawn by numpy's `default_rng(seed)` as
/// `uniform([-π, -1], [π, 1])`. `reset(Some(seed))` makes a fresh generator; `reset(None)`
/// continues the stream (a never-seeded environment starts from seed 0, gomdp's convention).
///
/// ## Episode End
/// 1. Truncation: 200 steps (the registry's `max_episode_steps`). The pendulum never terminates.
///
/// ## Arguments
/// See [`PendulumConfig`]. Registry option: `g` (m/s^2, Gymnasium's name).
/// ```
/// let mut reg = gomdp_core::Registry::new();
/// gomdp_classic::register(&mut reg);
/// let opts = gomdp_core::EnvOptions::new().with("g", 9.81);
/// let mut env = reg.make("gomdp/Pendulum-v1", &opts).unwrap();
/// let (obs, _) = env.reset(Some(0)).unwrap();
/// assert!((obs[0] * obs[0] + obs[1] * obs[1] - 1.0).abs() < 1e-6);
/// let (_, reward, terminated, _, _) = env.step(&gomdp_core::Action::Continuous(vec![0.5])).unwrap();
/// assert!(reward <= 0.0 && !terminated);
/// ```
///
/// ## Vectorized
/// No native batched form; use `gomdp_core::VecEnv`.
///
/// ## Version History
/// - v1: Gymnasium's Pendulum-v1 (200-step limit), the only version ported.
#[derive(Debug, Clone)]
pub struct Pendulum {
    gravity: f64,
    /// (θ, θ_dot) in rad and rad/s.
    state: [f64; 2],
    numpy: NumpyGenerator,
    obs_space: Space,
    act_space: Space,
}

impl PendulumConfig {
    /// Gymnasium's defaults (g = 10).
    #[must_use]
    pub fn gymnasium() -> Self {
        PendulumConfig { gravity: DEFAULT_GRAVITY }
    }
}

impl Pendulum {
    /// A pendulum; a non-finite gravity is an error. Call `reset` before `step`.
    pub fn new(config: PendulumConfig) -> Result<Self> {
        if !config.gravity.is_finite() {
            return Err(gomdp_core::Error::Env(format!("pendulum gravity g = {} is not finite", config.gravity)));
        }
        Ok(Pendulum {
            gravity: config.gravity,
            state: [0.0; 2],
            numpy: NumpyGenerator::new(0),
            obs_space: Space::Box { low: vec![-1.0, -1.0, -MAX_SPEED], high: vec![1.0, 1.0, MAX_SPEED] },
            act_space: Space::Box { low: vec![-MAX_TORQUE], high: vec![MAX_TORQUE] },
        })
    }

    /// The physical state (θ, θ_dot) in f64, as Gymnasium's `env.unwrapped.state`.
    #[must_use]
    pub fn state(&self) -> [f64; 2] {
        self.state
    }

    /// Starts an episode from `state` (θ, θ_dot) instead of a random one, without touching the
    /// random stream, and writes its observation into `obs`; a non-finite component is an error.
    pub fn reset_to_state(&mut self, state: [f64; 2], obs: &mut [f32]) -> Result<()> {
        if let Some(bad) = state.iter().find(|v| !v.is_finite()) {
            return Err(gomdp_core::Error::Env(format!("pendulum state component {bad} is not finite")));
        }
        check_len(obs, 3)?;
        self.state = state;
        self.write_obs(obs);
        Ok(())
    }

    fn write_obs(&self, obs: &mut [f32]) {
        let [theta, theta_dot] = self.state;
        obs[0] = theta.cos() as f32;
        obs[1] = theta.sin() as f32;
        obs[2] = theta_dot as f32;
    }
}

/// Gymnasium's `angle_normalize`: `((x + π) mod 2π) - π`, with Python's floored modulo.
#[must_use]
pub fn angle_normalize(x: f64) -> f64 {
    python_mod(x + PI, 2.0 * PI) - PI
}

/// One step of Gymnasium's pendulum from `state` under torque `torque` (clipped to ±2 here) with
/// gravity `gravity`: the new state and the step's reward.
///
/// The torque is an f32, as numpy keeps Gymnasium's float32 action: its terms `0.001 u^2` and
/// `3/(m l^2) u` are computed in f32 and only then added to the f64 terms, as numpy does.
#[must_use]
pub fn pendulum_step(state: [f64; 2], torque: f32, gravity: f64) -> ([f64; 2], f64) {
    let [th, thdot] = state;
    let u = torque.clamp(-MAX_TORQUE as f32, MAX_TORQUE as f32);
    let costs = numpy_square(angle_normalize(th)) + 0.1 * numpy_square(thdot) + f64::from(0.001_f32 * numpy_square_f32(u));
    let torque_term = (3.0 / (MASS * LENGTH * LENGTH)) as f32 * u;
    let newthdot = thdot + (3.0 * gravity / (2.0 * LENGTH) * th.sin() + f64::from(torque_term)) * DT;
    let newthdot = newthdot.clamp(-MAX_SPEED, MAX_SPEED);
    let newth = th + newthdot * DT;
    ([newth, newthdot], -costs)
}

impl Env for Pendulum {
    fn observation_space(&self) -> &Space {
        &self.obs_space
    }

    fn action_space(&self) -> &Space {
        &self.act_space
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<Info> {
        check_len(obs, 3)?;
        if let Some(seed) = seed {
            self.numpy = NumpyGenerator::new(seed);
        }
        let drawn = self.numpy.uniform_each(&[-PI, -1.0], &[PI, 1.0])?;
        self.state = [drawn[0], drawn[1]];
        self.write_obs(obs);
        Ok(Info::new())
    }

    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> Result<StepResult> {
        check_len(obs, 3)?;
        // Out-of-range torques are clipped, as in Gymnasium; the shape and finiteness are checked.
        let torque = match action {
            Action::Continuous(u) if u.len() == 1 => u[0],
            _ => {
                return Err(gomdp_core::Error::ActionOutOfSpace {
                    action: format!("{action:?}"),
                    space: self.act_space.to_string(),
                });
            }
        };
        if !torque.is_finite() {
            return Err(gomdp_core::Error::NonFiniteAction { index: 0, value: f64::from(torque) });
        }
        let (state, reward) = pendulum_step(self.state, torque, self.gravity);
        self.state = state;
        self.write_obs(obs);
        Ok(StepResult { reward, terminated: false, truncated: false, info: Info::new() })
    }
}

/// Python's float `%` (and numpy's `remainder`): the C remainder, moved into the divisor's sign.
fn python_mod(x: f64, y: f64) -> f64 {
    let m = x % y;
    if m != 0.0 {
        if (y < 0.0) != (m < 0.0) { m + y } else { m }
    } else {
        0.0_f64.copysign(y)
    }
}

/// numpy's `x ** 2` on a float64 scalar, which calls the C library's `pow(x, 2.0)`: not always
/// the correctly rounded `x * x` (they differ in about 1 of 1000 random arguments with glibc).
/// The exponent goes through `black_box` so the compiler cannot turn `pow` into `x * x`.
fn numpy_square(x: f64) -> f64 {
    x.powf(black_box(2.0))
}

/// numpy's `u ** 2` on a float32 scalar, the C library's `powf(u, 2.0f)`; see [`numpy_square`].
fn numpy_square_f32(u: f32) -> f32 {
    u.powf(black_box(2.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env_at(state: [f64; 2]) -> (Pendulum, Vec<f32>) {
        let mut env = Pendulum::new(PendulumConfig::gymnasium()).unwrap();
        let mut obs = vec![0.0; 3];
        env.reset_to_state(state, &mut obs).unwrap();
        (env, obs)
    }

    fn push(env: &mut Pendulum, u: f32) -> (Vec<f32>, f64) {
        let mut obs = vec![0.0; 3];
        let res = env.step_into(&Action::Continuous(vec![u]), &mut obs).unwrap();
        assert!(!res.terminated && !res.truncated);
        (obs, res.reward)
    }

    /// One step from a known state against the equations written out in plain f64:
    /// θ_dot' = θ_dot + (3g/(2l) sin θ + 3u/(m l^2)) dt, θ' = θ + θ_dot' dt, and the cost.
    #[test]
    fn one_step_matches_the_closed_form() {
        let (th, w, u) = (2.0_f64, -1.5_f64, 0.75_f32);
        let (mut env, _) = env_at([th, w]);
        let (obs, reward) = push(&mut env, u);
        let u64 = f64::from(u);
        let w1 = w + (15.0 * th.sin() + 3.0 * u64) * 0.05;
        let th1 = th + w1 * 0.05;
        let [got_th, got_w] = env.state();
        assert!((got_w - w1).abs() < 1e-14 && (got_th - th1).abs() < 1e-14, "{:?} vs {:?}", env.state(), (th1, w1));
        let cost = th * th + 0.1 * w * w + 0.001 * u64 * u64;
        assert!((reward + cost).abs() < 1e-9, "{reward} vs {}", -cost);
        assert_eq!(obs, vec![th1.cos() as f32, th1.sin() as f32, w1 as f32]);
    }

    #[test]
    fn the_cost_normalises_the_angle_and_uses_the_clipped_torque() {
        // θ = 3π/2 is -π/2 after normalisation; a torque of 5 is clipped to 2.
        let th = 1.5 * PI;
        let (mut clipped, _) = env_at([th, 0.0]);
        let (mut at_bound, _) = env_at([th, 0.0]);
        let (_, r_clipped) = push(&mut clipped, 5.0);
        let (_, r_bound) = push(&mut at_bound, 2.0);
        assert_eq!(r_clipped, r_bound);
        assert_eq!(clipped.state(), at_bound.state());
        let want = -(PI * PI / 4.0 + 0.001 * 4.0);
        assert!((r_clipped - want).abs() < 1e-6, "{r_clipped} vs {want}");
        assert!((angle_normalize(th) + PI / 2.0).abs() < 1e-15);
        assert_eq!(angle_normalize(PI), -PI);
        assert!((angle_normalize(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-15);
    }

    #[test]
    fn the_speed_is_clipped_before_the_angle_moves() {
        let (mut env, _) = env_at([PI / 2.0, 7.9]);
        let (obs, _) = push(&mut env, 2.0);
        assert_eq!(env.state()[1], MAX_SPEED);
        assert_eq!(env.state()[0], PI / 2.0 + MAX_SPEED * DT);
        assert_eq!(obs[2], 8.0);
        let (mut env, _) = env_at([-PI / 2.0, -7.9]);
        push(&mut env, -2.0);
        assert_eq!(env.state()[1], -MAX_SPEED);
    }

    #[test]
    fn upright_at_rest_without_torque_stays_with_zero_cost() {
        let (mut env, obs) = env_at([0.0, 0.0]);
        assert_eq!(obs, vec![1.0, 0.0, 0.0]);
        for _ in 0..500 {
            let (obs, reward) = push(&mut env, 0.0);
            assert_eq!((obs, reward), (vec![1.0, 0.0, 0.0], 0.0));
        }
        assert_eq!(env.state(), [0.0, 0.0]);
    }

    /// Small oscillations about the hanging position θ = π: φ = θ - π obeys φ'' = -ω^2 φ with
    /// ω^2 = 3g/(2l) = 15. The semi-implicit Euler step is symplectic, so the amplitude holds, and
    /// its discrete frequency is ω' = acos(1 - (ω dt)^2 / 2) / dt.
    #[test]
    fn small_oscillations_keep_their_amplitude_and_period() {
        let amplitude = 1e-3;
        let (mut env, _) = env_at([PI + amplitude, 0.0]);
        let omega_dt = (15.0_f64).sqrt() * DT;
        let omega_discrete_dt = (1.0 - omega_dt * omega_dt / 2.0).acos();
        let n_steps = 2000;
        let mut crossings = 0;
        let mut last = amplitude;
        let mut peak: f64 = 0.0;
        for _ in 0..n_steps {
            push(&mut env, 0.0);
            let phi = env.state()[0] - PI;
            if (phi < 0.0) != (last < 0.0) {
                crossings += 1;
            }
            peak = peak.max(phi.abs());
            last = phi;
        }
        // Half periods in n_steps: n ω' dt / π, to within one crossing.
        let expected = n_steps as f64 * omega_discrete_dt / PI;
        assert!((f64::from(crossings) - expected).abs() <= 1.0, "{crossings} crossings, expected {expected}");
        // The amplitude neither grows nor decays: the extra (ω dt / 2) is the symplectic step's
        // bounded oscillation of the energy.
        assert!(peak <= amplitude * (1.0 + omega_dt) && peak >= amplitude * 0.999, "peak {peak}");
    }

    /// Without torque the energy E = (m l^2/6) θ_dot^2 + (m g l/2) cos θ of a rod pivoted at its
    /// end is conserved by the equations; the symplectic step keeps it within a bounded band over a
    /// long large swing, with no drift.
    #[test]
    fn large_swings_conserve_energy_without_drift() {
        let energy = |s: [f64; 2]| s[1] * s[1] / 6.0 + 5.0 * s[0].cos();
        let (mut env, _) = env_at([PI - 1.0, 0.0]);
        let e0 = energy(env.state());
        let mut worst: f64 = 0.0;
        let mut first_half: f64 = 0.0;
        for t in 0..4000 {
            push(&mut env, 0.0);
            let dev = (energy(env.state()) - e0).abs();
            worst = worst.max(dev);
            if t < 2000 {
                first_half = first_half.max(dev);
            }
        }
        let scale = 5.0 * (1.0 + (PI - 1.0).cos());
        assert!(worst < 0.1 * scale, "energy deviation {worst} against swing energy {scale}");
        assert!(worst <= first_half * 1.05, "energy drifts: {first_half} then {worst}");
    }

    #[test]
    fn seeded_resets_draw_what_numpy_draws() {
        let mut env = Pendulum::new(PendulumConfig::gymnasium()).unwrap();
        let mut obs = vec![0.0; 3];
        env.reset_into(Some(11), &mut obs).unwrap();
        let first = env.state();
        env.reset_into(None, &mut obs).unwrap();
        let second = env.state();
        let mut numpy = NumpyGenerator::new(11);
        assert_eq!(first.to_vec(), numpy.uniform_each(&[-PI, -1.0], &[PI, 1.0]).unwrap());
        assert_eq!(second.to_vec(), numpy.uniform_each(&[-PI, -1.0], &[PI, 1.0]).unwrap());
        assert!(first[0].abs() <= PI && first[1].abs() <= 1.0);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(Pendulum::new(PendulumConfig { gravity: f64::NAN }).is_err());
        let (mut env, _) = env_at([0.0, 0.0]);
        let mut obs = vec![0.0; 3];
        assert!(env.step_into(&Action::Continuous(vec![f32::NAN]), &mut obs).is_err());
        assert!(env.step_into(&Action::Continuous(vec![1.0, 1.0]), &mut obs).is_err());
        assert!(env.step_into(&Action::Discrete(0), &mut obs).is_err());
        assert!(env.step_into(&Action::Continuous(vec![1.0]), &mut obs[..2]).is_err());
        assert!(env.reset_to_state([0.0, f64::INFINITY], &mut obs).is_err());
    }

    #[test]
    fn squares_are_the_c_librarys_pow() {
        // numpy's float64 `x ** 2` of this argument, printed by numpy 2.4.6 with float.hex, is
        // 0x1.62e2563033e0cp+8, one unit below the correctly rounded x * x.
        let x: f64 = -18.838_368_497_005_284;
        assert_eq!(x.to_bits(), 0xc032_d69f_515c_a266);
        let square = numpy_square(x);
        assert_eq!(square.to_bits(), 0x4076_2e25_6303_3e0c, "{square:e}");
        assert_eq!(python_mod(-1.0, 3.0), 2.0);
        assert_eq!(python_mod(1.0, -3.0), -2.0);
        assert!(python_mod(-3.0, 3.0) == 0.0 && python_mod(-3.0, 3.0).is_sign_positive());
    }
}
