//! Brief overview
//!
//! Nautical navigation of thesis chapter 5 and appendix 8.4: a submarine crosses a periodic chart
//! of Gaussian islands towards a circular target, pushed by unknown water currents, and may pay for
//! a GPS fix or a current profile.
//!
//! - [`Chart`] (eqs. 8.1-8.2): islands drawn from (seed, N), land where f >= 0.9,
//!   [`Chart::current`] (eqs. 8.3-8.5) with the exact O(N log N) sign maximiser
//!   [`max_norm_signed_sum`].
//! - [`NavConfig`]: the thesis's constants ([`NavConfig::thesis`]) or the paper's
//!   ([`NavConfig::paper`]), with the value function's crash check ([`CrashCheck`]) and the
//!   still-water lookahead ([`StillLookahead`]).
//! - [`Scenario`]: a chart, its target, the agent's hazard raster and the W = 0 value function
//!   [`ValueFunction`] (eq. 5.2, Algorithm 8.6), with reachable-start sampling.
//! - [`Navigator`]: the uncertainty-aware controlled-sensing policy (§5.3.2, eqs. 5.3-5.4,
//!   Algorithm 8.7); [`sail`] runs one episode of it on the true [`Sea`].
//! - [`NauticalNav`]: the same dynamics behind the [`gomdp_core::Env`] contract, registered as
//!   `gomdp/NauticalNav-v1` (and the earlier `-v0`) by [`register`].
//!
//! ```
//! use gomdp_nav::{NavConfig, Scenario, Navigator, NavigatorConfig, DiscRule, Interpolation, Sea, sail};
//! use rand::SeedableRng;
//!
//! let mut config = NavConfig::thesis();
//! config.grid = 60; // a coarse grid keeps the example fast
//! let scenario = Scenario::sample(&config, 3, 4).unwrap();
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
//! let start = scenario.sample_start(&mut rng).unwrap();
//! let nav = Navigator::new(&scenario, NavigatorConfig {
//!     growth: 0.0, w_max: 0.0, rule: DiscRule::standard(), interpolation: Interpolation::Bilinear,
//! });
//! let voyage = sail(&Sea::new(&scenario, 0.0), &nav, start);
//! assert!(voyage.moves <= 25);
//! ```
#![deny(missing_docs)]

mod chart;
mod config;
mod current;
mod env;
mod error;
mod policy;
mod scenario;
mod value;
mod voyage;

pub use chart::{CURRENT_SCALE_RESOLUTION, Chart, ChartParams, Island, MAX_ISLANDS, Target, torus_delta, wrap};
pub use config::{CrashCheck, NavConfig, StillLookahead};
pub use current::{max_norm_signed_sum, max_norm_signs};
pub use env::{NAUTICAL_NAV_ID, NAUTICAL_NAV_V0_ID, NauticalNav, NauticalNavConfig, OBS_HEADER, OBS_PER_ISLAND, register};
pub use error::{Error, Result};
pub use policy::{Belief, Decision, DiscRule, Navigator, NavigatorConfig, Taken, quadrature_error};
pub use scenario::{Grid, Scenario, hazard_raster};
pub use value::{CurrentModel, Interpolation, UNREACHABLE, ValueFunction};
pub use voyage::{Motion, NavOutcome, Sea, Voyage, Waypoint, sail};
