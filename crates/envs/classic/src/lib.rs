//! Brief overview
//!
//! Gymnasium's classic-control sanity tasks on gomdp's `Env` contract, for checking learning
//! agents before they meet the thesis's environments:
//!
//! - [`CartPole`] (`gomdp/CartPole-v1`, 500-step limit): balance a pole on a cart with two pushes.
//! - [`Pendulum`] (`gomdp/Pendulum-v1`, 200-step limit): swing a pendulum up with a bounded torque.
//!
//! Both follow Gymnasium 1.x (`gymnasium/envs/classic_control/{cartpole,pendulum}.py` in
//! Farama-Foundation/Gymnasium) to the last bit: the same constants, the same order of
//! floating-point operations in the same precisions, and initial states drawn by numpy's
//! `default_rng(seed).uniform(..)` ([`gomdp_core::NumpyGenerator`]). A seeded gomdp trajectory
//! equals Gymnasium's for the same actions; `tests/gymnasium.rs` checks it against trajectories
//! recorded from Gymnasium. The exact equality assumes the platform's C math library is the one
//! numpy calls (glibc on Linux), since both take `sin`, `cos` and `pow` from it.
//!
//! [`register`] adds both ids to a [`gomdp_core::Registry`], with Gymnasium's time limits.
//!
//! ```
//! use gomdp_core::{Action, EnvOptions, Registry};
//!
//! let mut reg = Registry::new();
//! gomdp_classic::register(&mut reg);
//! let mut env = reg.make("gomdp/CartPole-v1", &EnvOptions::new()).unwrap();
//! env.reset(Some(0)).unwrap();
//! let mut steps = 0;
//! loop {
//!     let (_, _, terminated, truncated, _) = env.step(&Action::Discrete(steps % 2)).unwrap();
//!     steps += 1;
//!     if terminated || truncated { break; }
//! }
//! // Alternating pushes keep the pole up for a while, but not for the 500-step limit.
//! assert!(steps > 10 && steps < 500);
//! ```
#![deny(missing_docs)]

mod cartpole;
mod pendulum;

use gomdp_core::{Env, EnvOptions, EnvSpec, Registry};

pub use cartpole::{
    CARTPOLE_ID, CARTPOLE_MAX_EPISODE_STEPS, CartPole, CartPoleConfig, FORCE_MAG, GRAVITY, HALF_POLE_LENGTH, MASS_CART,
    MASS_POLE, TAU, THETA_THRESHOLD_RADIANS, X_THRESHOLD, cartpole_step, cartpole_terminated,
};
pub use pendulum::{
    DEFAULT_GRAVITY, DT, LENGTH, MASS, MAX_SPEED, MAX_TORQUE, PENDULUM_ID, PENDULUM_MAX_EPISODE_STEPS, Pendulum,
    PendulumConfig, angle_normalize, pendulum_step,
};

/// Registers `gomdp/CartPole-v1` and `gomdp/Pendulum-v1` with Gymnasium's time limits.
pub fn register(reg: &mut Registry) {
    reg.register(EnvSpec {
        id: CARTPOLE_ID,
        description: "Gymnasium's CartPole-v1 bit for bit: balance a pole on a cart (sanity task)",
        max_episode_steps: Some(CARTPOLE_MAX_EPISODE_STEPS),
        constructor: make_cartpole,
    });
    reg.register(EnvSpec {
        id: PENDULUM_ID,
        description: "Gymnasium's Pendulum-v1 bit for bit: swing up a pendulum (sanity task)",
        max_episode_steps: Some(PENDULUM_MAX_EPISODE_STEPS),
        constructor: make_pendulum,
    });
}

fn make_cartpole(opts: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    opts.reject_unknown(CARTPOLE_ID, &["sutton_barto_reward"])?;
    let sutton_barto_reward = opts.bool_or(CARTPOLE_ID, "sutton_barto_reward", false)?;
    Ok(Box::new(CartPole::new(CartPoleConfig { sutton_barto_reward })))
}

fn make_pendulum(opts: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    opts.reject_unknown(PENDULUM_ID, &["g"])?;
    let gravity = opts.f64_or(PENDULUM_ID, "g", DEFAULT_GRAVITY)?;
    Ok(Box::new(Pendulum::new(PendulumConfig { gravity })?))
}
