//! Brief overview
//!
//! ChemGymRL in Rust (thesis chapter 6, appendix 8.5): materials and reactions as data files,
//! vessels that pass between benches, reaction kinetics integrated with Dormand-Prince 5(4), the
//! reaction bench (RxN) and the characterization bench (UV-Vis spectrometer).
//!
//! - [`Catalog`] reads materials and reaction sets from TOML ([`DataSet::ChemGymRL`] reproduces the
//!   original, [`DataSet::Corrected`] fixes its physical errors); users add their own files.
//! - [`Vessel`] holds [`Portion`]s of materials with their per-instance properties, the solute
//!   table, temperature and capacity; events pour, drain and heat-contact.
//! - [`Reactor`] integrates a [`ReactionSet`]'s rate laws (eqs. 8.6-8.8) with an [`Integrator`].
//! - [`Spectrometer`] measures any vessel's 200-point UV-Vis spectrum.
//! - [`LayeredVessel`] adds layer separation (appendix 8.5.2); [`ExtractBench`] and
//!   [`DistillBench`] are `GenWurtzExtract-v2`, `WaterOilExtract-v0` and `GenWurtzDistill-v2`;
//!   [`run_workflow`] chains the benches (RxN → ExT → DiT) and [`LabManager`] is the lab-manager
//!   env of §6.8 (see `docs/chem-lab.md`).
//! - [`ReactionBench`] and [`ReactionBandit`] are the `GenWurtzReact-v2`, `GenWurtzReact-v0`,
//!   `FictReact-v2` and `FictReactBandit-v0/-v1` environments; [`register`] adds them to a
//!   [`gomdp_core::Registry`] as `gomdp/<name>`.
//!
//! ```
//! use gomdp_chem::{ReactionBench, ReactionBenchConfig, ReactionBenchKind, DataSet, wurtz_heuristic};
//! use gomdp_core::{Action, Env};
//!
//! let mut env = ReactionBench::new(ReactionBenchKind::GenWurtzV2, &ReactionBenchConfig::new(DataSet::ChemGymRL)).unwrap();
//! // Seed 2 draws the dodecane target, exactly as the original's np.random.seed(2) does.
//! let (mut obs, _) = env.reset(Some(2)).unwrap();
//! assert_eq!(env.target(), "dodecane");
//! let mut ret = 0.0;
//! for _ in 0..20 {
//!     let action = Action::Continuous(wurtz_heuristic(&obs, 7).to_vec());
//!     let (next, reward, _, _, _) = env.step(&action).unwrap();
//!     obs = next;
//!     ret += reward;
//! }
//! assert!((ret - 0.449358).abs() < 2e-5); // the original's heuristic return (docs/chemgymrl-reference.md §9)
//! ```
#![deny(missing_docs)]

mod catalog;
mod episode;
mod error;
mod heuristics;
mod integrator;
mod layers;
mod extract;
mod distill;
mod lab;
mod manager;
mod legacy_rng;
mod material;
mod reaction;
mod reaction_bench;
mod register;
mod rk45;
mod spectrometer;
mod vessel;

pub use catalog::{Catalog, DataSet};
pub use episode::{EpisodeTrace, MaterialAmount, ReactionEnv, VesselState, replay, run_episode};
pub use error::{Error, Result};
pub use layers::{AIR_COLOR, AIR_DENSITY, Kernels, LAYER_PIXELS, LayerMode, LayerState, LayeredVessel};
pub use lab::{BenchKind, Driver, LabConfig, PolicyFn, StageReport, VesselSummary, Workflow, WorkflowReport, run_distillation, run_extraction, run_reaction, run_workflow};
pub use manager::{LAB_ENV_IDS, LabManager, ManagerAction, ManagerConfig, SLOT_FEATURES, register_lab};
pub use distill::{AdaptiveEuler, DISTILL_HEAT, DistillBench, DistillConfig, distill_action_label, wurtz_distill_heuristic};
pub use extract::{ExtractBench, ExtractConfig, ExtractKind, EXTRACT_AMOUNTS, water_oil_heuristic, wurtz_extract_heuristic};
pub use heuristics::{ReactionPolicy, fict_heuristic, wurtz_heuristic};
pub use integrator::{DormandPrince, IntegrationStats, Integrator, IntegratorKind, OdeSystem, Tolerances};
pub use rk45::Rk45;
pub use legacy_rng::LegacyRng;
/// numpy's `default_rng(seed)`, which replays the original's random actions (its `integers(n)` is
/// Gymnasium's `Discrete.sample()`); it lives in gomdp-core and is re-exported here.
pub use gomdp_core::NumpyGenerator;
pub use material::{Densities, Formula, Material, Peak, Phase, SPECTRUM_MAX_NM, SPECTRUM_MIN_NM, SPECTRUM_POINTS};
pub use reaction::{GAS_CONSTANT, Imbalance, Kinetics, Reaction, ReactionSet, Reactor};
pub use reaction_bench::{ReactionBandit, ReactionBench, ReactionBenchConfig, ReactionBenchKind, ReactionBenchLayout, shared_catalog};
pub use register::{REACTION_BENCH_IDS, register};
pub use spectrometer::{Spectrometer, Spectrum};
pub use vessel::{AIR_HEAT_CAPACITY_PER_LITRE, EventStatus, Portion, Vessel, VesselQuirks};
