//! Brief overview
//!
//! The model heat engine of thesis chapter 4 (and Appendix 8.3): a monatomic ideal gas between a
//! hot bath (T_h = 500 K) and a cold bath (T_c = 300 K), driven by the eight reversible processes
//! of thesis Table 4.1 with a fixed volume step dV. Units: kJ, K, m^3 (1 L = 1e-3 m^3), kPa.
//!
//! - [`Engine`] (from a checked [`EngineConfig`]) is the physics: [`Engine::apply`] performs one
//!   [`Process`] and returns a [`StepRecord`] with ΔW, ΔQ and eq. (4.1)'s ΔQ_in.
//! - [`HeatEngine`] (`gomdp/HeatEngine-v0`) is the POMDP engine of §4.1: observe (V, T), score
//!   η = max_K η_K (eq. 4.2). [`HeatEngineMdp`] (`gomdp/HeatEngineMdp-v0`) is the MDP engine of
//!   §4.3.1 with work and heat budgets and reward ΔW.
//! - [`ThermoLedger`] records W and Q per step for plots and checks.
//! - [`ReferenceCycle`] builds the Carnot, Stirling and Otto cycles with their closed forms
//!   ([`carnot_efficiency`], [`stirling_efficiency`], [`otto_efficiency`]);
//!   [`best_grid_cycle`] finds the most efficient four-stroke cycle the dV grid allows.
//!
//! ```
//! use gomdp_heat::{CycleKind, EngineConfig, ReferenceCycle};
//!
//! let engine = EngineConfig::thesis(2e-5).check().unwrap();
//! let carnot = ReferenceCycle::figure_4_2(&engine, CycleKind::Carnot).unwrap();
//! let ledger = carnot.simulate(&engine, 3, engine.volume_step());
//! let eta = ledger.efficiency().unwrap();
//! assert!((eta - 0.4).abs() < 1e-9);
//! let best = gomdp_heat::best_grid_cycle(&engine, gomdp_heat::GridStart::Anywhere).unwrap();
//! assert!((best.efficiency - 0.399990).abs() < 5e-7);
//! ```
#![deny(missing_docs)]

mod cycles;
mod env;
mod error;
mod ledger;
mod physics;

pub use cycles::{
    CycleKind, GridCycle, GridStart, ReferenceCycle, Stroke, best_grid_cycle, carnot_efficiency,
    carnot_heat_in, discretised_carnot, grid_cycle, mdp_stirling_work, mdp_work_ceiling,
    otto_efficiency, otto_max_ratio, run_on_grid, stirling_efficiency,
};
pub use env::{
    HEAT_ENGINE_ID, HEAT_ENGINE_MDP_ID, HeatEngine, HeatEngineConfig, HeatEngineMdp,
    HeatEngineMdpConfig, ObservationScale, THESIS_EPISODE_STEPS, THESIS_HEAT_BUDGET,
    THESIS_VOLUME_STEP, THESIS_WORK_BUDGET, register,
};
pub use error::{Error, Result};
pub use ledger::ThermoLedger;
pub use physics::{
    Engine, EngineConfig, GAS_CONSTANT, Process, Rejection, StepRecord, TEMPERATURE_TOLERANCE,
    THESIS_MOLES, ThermoState,
};
