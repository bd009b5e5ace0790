//! Brief overview
//!
//! `gomdp-core` is the environment contract every other gomdp crate speaks:
//!
//! - [`Space`] describes observations and actions (discrete, multi-discrete, box), with
//!   [`Space::sample`] and [`Space::contains`], as Gymnasium's `spaces` do.
//! - [`Action`] is one action of a single environment.
//! - [`Env`] is the single-environment contract (`reset(seed) -> (obs, info)`,
//!   `step(action) -> (obs, reward, terminated, truncated, info)`), with flat `f32` observations.
//! - [`Checked`] wraps any [`Env`] with Gymnasium's order enforcing, action checking and time limit,
//!   so misuse is an [`Error`], never a panic.
//! - [`VecEnv`] steps N environments in parallel into one contiguous buffer, with next-step or
//!   same-step autoreset.
//! - [`Registry`] maps ids such as `gomdp/HeatEngine-v0` to constructors (gomdp's `gym.make`).
//! - [`derive_seed`] and [`EnvRng`] make every random stream a pure function of one run seed;
//!   [`NumpyGenerator`] is numpy's `default_rng(seed)`, for ports that must draw what Gymnasium draws.
//!
//! ```
//! use gomdp_core::{Action, Env, Space, StepResult, Info, Result, EnvRng};
//!
//! /// A one-dimensional corridor: walk right to reach cell 3.
//! struct Corridor { pos: u32, rng: EnvRng, obs_space: Space, act_space: Space }
//!
//! impl Env for Corridor {
//!     fn observation_space(&self) -> &Space { &self.obs_space }
//!     fn action_space(&self) -> &Space { &self.act_space }
//!     fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<Info> {
//!         self.rng.reseed(seed);
//!         self.pos = 0;
//!         obs[0] = 0.0;
//!         Ok(Info::new())
//!     }
//!     fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> Result<StepResult> {
//!         let a = self.act_space.check_discrete(action)?;
//!         if a == 1 { self.pos += 1 }
//!         obs[0] = self.pos as f32;
//!         Ok(StepResult { reward: if self.pos == 3 { 1.0 } else { 0.0 },
//!                         terminated: self.pos == 3, truncated: false, info: Info::new() })
//!     }
//! }
//!
//! let mut env = gomdp_core::Checked::new(Corridor {
//!     pos: 0, rng: EnvRng::default(),
//!     obs_space: Space::boxed(vec![0.0], vec![3.0]).unwrap(), act_space: Space::Discrete { n: 2 },
//! }, Some(10));
//! let (obs, _) = env.reset(Some(7)).unwrap();
//! assert_eq!(obs, vec![0.0]);
//! let mut ret = 0.0;
//! for _ in 0..3 { ret += env.step(&Action::Discrete(1)).unwrap().1; }
//! assert_eq!(ret, 1.0);
//! // The episode has ended: stepping again is an error, not a panic.
//! assert!(env.step(&Action::Discrete(1)).is_err());
//! ```
#![deny(missing_docs)]

mod check;
mod env;
mod error;
mod numpy_rng;
mod registry;
mod rollout;
mod seed;
mod space;
mod vec_env;

pub use check::{EnvReport, check_env};
pub use env::{Action, Checked, Env, Info, InfoValue, StepResult, Transition};
pub use error::{Error, Result};
pub use numpy_rng::NumpyGenerator;
pub use registry::{EnvOptions, EnvSpec, Registry};
pub use rollout::{Episode, Outcome, rollout};
pub use seed::{EnvRng, derive_seed};
pub use space::Space;
pub use vec_env::{AutoresetMode, VecEnv};
