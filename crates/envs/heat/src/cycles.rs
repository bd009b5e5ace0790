//! Reference cycles (Carnot, Stirling, Otto) as stroke sequences with their closed forms, the
//! discretised Carnot cycle on the dV grid, and the exhaustive search for the most efficient
//! four-stroke cycle the grid allows (thesis §4.1, figure 4.2).

use crate::error::{Error, Result};
use crate::ledger::ThermoLedger;
use crate::physics::{Engine, Process, ThermoState};

/// η_C = 1 - T_c/T_h, the Carnot efficiency, thesis eq. (4.3) (temperatures in K).
#[must_use]
pub fn carnot_efficiency(cold_temp: f64, hot_temp: f64) -> f64 {
    1.0 - cold_temp / hot_temp
}

/// η_S = (T_h - T_c) ln r / (T_h ln r + 3/2 (T_h - T_c)): the Stirling cycle of compression ratio
/// r without regenerator, for a monatomic ideal gas (Q_in = C_v (T_h - T_c) + N R T_h ln r,
/// W = N R (T_h - T_c) ln r).
#[must_use]
pub fn stirling_efficiency(cold_temp: f64, hot_temp: f64, ratio: f64) -> f64 {
    let log_r = ratio.ln();
    (hot_temp - cold_temp) * log_r / (hot_temp * log_r + 1.5 * (hot_temp - cold_temp))
}

/// η_O = 1 - r^(-2/3): the Otto cycle of compression ratio r for a monatomic ideal gas (γ = 5/3).
#[must_use]
pub fn otto_efficiency(ratio: f64) -> f64 {
    1.0 - ratio.powf(-2.0 / 3.0)
}

/// The largest Otto compression ratio that stays within [T_c, T_h]: (T_h/T_c)^(3/2).
#[must_use]
pub fn otto_max_ratio(cold_temp: f64, hot_temp: f64) -> f64 {
    (hot_temp / cold_temp).powf(1.5)
}

/// The most net work the MDP engine can make, η_C Q_0^* in kJ (thesis §4.3.1, Appendix 8.3).
#[must_use]
pub fn mdp_work_ceiling(engine: &Engine, heat_budget: f64) -> f64 {
    carnot_efficiency(engine.cold_temp(), engine.hot_temp()) * heat_budget
}

/// The work the MDP engine would make if all of Q_0^* were spent at the full-range Stirling
/// efficiency η_S(V_max/V_min), in kJ (the trap PPO falls into, thesis §4.3.3).
#[must_use]
pub fn mdp_stirling_work(engine: &Engine, heat_budget: f64) -> f64 {
    let ratio = engine.max_volume() / engine.min_volume();
    stirling_efficiency(engine.cold_temp(), engine.hot_temp(), ratio) * heat_budget
}

/// Q_in of the ideal full-range Carnot cycle in kJ: N R T_h ln(V_max (T_c/T_h)^(3/2) / V_min).
#[must_use]
pub fn carnot_heat_in(engine: &Engine) -> f64 {
    let hot_end = engine.max_volume() * (engine.cold_temp() / engine.hot_temp()).powf(1.5);
    engine.nr() * engine.hot_temp() * (hot_end / engine.min_volume()).ln()
}

/// Which reference cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CycleKind {
    /// Two isotherms and two adiabats (figure 4.2 a).
    Carnot,
    /// Two isotherms and two isochores (figure 4.2 b).
    Stirling,
    /// Two adiabats and two isochores (figure 4.2 c).
    Otto,
}

/// One stroke of a cycle: `process` repeated until the volume reaches `volume` (m^3); isochoric
/// strokes take one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stroke {
    /// The process.
    pub process: Process,
    /// Volume at the end of the stroke in m^3.
    pub volume: f64,
}

/// A reference cycle starting and ending at (V_max, T_c).
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceCycle {
    /// Which cycle.
    pub kind: CycleKind,
    /// Compression ratio V_max / V_smallest of the cycle.
    pub ratio: f64,
    /// The strokes, in order.
    pub strokes: Vec<Stroke>,
}

/// A four-stroke cycle on the dV grid: isotherm at T_c from grid point `start` to `cold_end`,
/// adiabat to `hot_start`, isotherm at T_h to `hot_end`, adiabat back to `start`, with the
/// isochoric corrections the grid forces (heating to T_h before the hot isotherm, cooling to T_c
/// before the cold one). Grid indices count dV steps down from V_max.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridCycle {
    /// Grid index of the largest volume (start of the cold isotherm).
    pub start: usize,
    /// Grid index where the cold isotherm ends.
    pub cold_end: usize,
    /// Grid index of the smallest volume (start of the hot isotherm).
    pub hot_start: usize,
    /// Grid index where the hot isotherm ends.
    pub hot_end: usize,
    /// Net work per cycle in kJ.
    pub work: f64,
    /// Heat from the hot bath per cycle in kJ.
    pub heat_in: f64,
    /// work / heat_in.
    pub efficiency: f64,
}

/// Where the exhaustive grid search lets a cycle start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GridStart {
    /// Any grid volume: the most efficient cycle the grid allows (its steady-state efficiency).
    Anywhere,
    /// Only V_max, the engines' starting volume: reachable without a lossy transient.
    MaxVolume,
}

impl CycleKind {
    /// Parses `carnot`, `stirling` or `otto`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "carnot" => Ok(CycleKind::Carnot),
            "stirling" => Ok(CycleKind::Stirling),
            "otto" => Ok(CycleKind::Otto),
            other => Err(Error::UnknownName {
                what: "cycle",
                name: other.to_owned(),
                expected: "carnot, stirling, otto",
            }),
        }
    }

    /// Lower-case name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            CycleKind::Carnot => "carnot",
            CycleKind::Stirling => "stirling",
            CycleKind::Otto => "otto",
        }
    }
}

impl ReferenceCycle {
    /// The full-range Carnot cycle: isotherm at T_c from V_max to V_min (T_h/T_c)^(3/2), adiabat
    /// to V_min, isotherm at T_h to V_max (T_c/T_h)^(3/2), adiabat back to V_max.
    pub fn carnot(engine: &Engine) -> Result<Self> {
        let (cold, hot) = (engine.cold_temp(), engine.hot_temp());
        let cold_end = engine.min_volume() * (hot / cold).powf(1.5);
        let hot_end = engine.max_volume() * (cold / hot).powf(1.5);
        let ratio = engine.max_volume() / engine.min_volume();
        if cold_end > engine.max_volume() {
            return Err(Error::InfeasibleCycle {
                cycle: "carnot",
                ratio,
                reason: format!(
                    "V_max / V_min must be at least (T_h/T_c)^(3/2) = {}",
                    (hot / cold).powf(1.5)
                ),
            });
        }
        Ok(ReferenceCycle {
            kind: CycleKind::Carnot,
            ratio,
            strokes: vec![
                Stroke {
                    process: Process::ColdIsothermalCompression,
                    volume: cold_end,
                },
                Stroke {
                    process: Process::AdiabaticCompression,
                    volume: engine.min_volume(),
                },
                Stroke {
                    process: Process::HotIsothermalExpansion,
                    volume: hot_end,
                },
                Stroke {
                    process: Process::AdiabaticExpansion,
                    volume: engine.max_volume(),
                },
            ],
        })
    }

    /// The Stirling cycle of compression ratio `ratio`: isotherm at T_c from V_max to V_max/r,
    /// isochoric heating, isotherm at T_h back to V_max, isochoric cooling.
    pub fn stirling(engine: &Engine, ratio: f64) -> Result<Self> {
        let small = check_ratio(engine, "stirling", ratio)?;
        Ok(ReferenceCycle {
            kind: CycleKind::Stirling,
            ratio,
            strokes: vec![
                Stroke {
                    process: Process::ColdIsothermalCompression,
                    volume: small,
                },
                Stroke {
                    process: Process::IsochoricHeating,
                    volume: small,
                },
                Stroke {
                    process: Process::HotIsothermalExpansion,
                    volume: engine.max_volume(),
                },
                Stroke {
                    process: Process::IsochoricCooling,
                    volume: engine.max_volume(),
                },
            ],
        })
    }

    /// The Otto cycle of compression ratio `ratio`: adiabat from V_max to V_max/r, isochoric
    /// heating to T_h, adiabat back to V_max, isochoric cooling. Feasible within the bath
    /// temperatures only for r <= (T_h/T_c)^(3/2).
    pub fn otto(engine: &Engine, ratio: f64) -> Result<Self> {
        let small = check_ratio(engine, "otto", ratio)?;
        let limit = otto_max_ratio(engine.cold_temp(), engine.hot_temp());
        if ratio > limit * (1.0 + 1e-12) {
            return Err(Error::InfeasibleCycle {
                cycle: "otto",
                ratio,
                reason: format!(
                    "adiabatic compression from T_c would reach {:.1} K > T_h; r must be at most (T_h/T_c)^(3/2) = {limit:.6}",
                    engine.cold_temp() * ratio.powf(2.0 / 3.0)
                ),
            });
        }
        Ok(ReferenceCycle {
            kind: CycleKind::Otto,
            ratio,
            strokes: vec![
                Stroke {
                    process: Process::AdiabaticCompression,
                    volume: small,
                },
                Stroke {
                    process: Process::IsochoricHeating,
                    volume: small,
                },
                Stroke {
                    process: Process::AdiabaticExpansion,
                    volume: engine.max_volume(),
                },
                Stroke {
                    process: Process::IsochoricCooling,
                    volume: engine.max_volume(),
                },
            ],
        })
    }

    /// The thesis's three cycles at figure 4.2's ratios: Carnot (full range), Stirling r = 5
    /// (full range), Otto r = 2.
    pub fn figure_4_2(engine: &Engine, kind: CycleKind) -> Result<Self> {
        match kind {
            CycleKind::Carnot => ReferenceCycle::carnot(engine),
            CycleKind::Stirling => {
                ReferenceCycle::stirling(engine, engine.max_volume() / engine.min_volume())
            }
            CycleKind::Otto => ReferenceCycle::otto(engine, 2.0),
        }
    }

    /// The closed-form efficiency of this cycle.
    #[must_use]
    pub fn closed_form_efficiency(&self, engine: &Engine) -> f64 {
        let (cold, hot) = (engine.cold_temp(), engine.hot_temp());
        match self.kind {
            CycleKind::Carnot => carnot_efficiency(cold, hot),
            CycleKind::Stirling => stirling_efficiency(cold, hot, self.ratio),
            CycleKind::Otto => otto_efficiency(self.ratio),
        }
    }

    /// The closed-form heat drawn from the hot bath per cycle, in kJ.
    #[must_use]
    pub fn closed_form_heat_in(&self, engine: &Engine) -> f64 {
        let (cold, hot) = (engine.cold_temp(), engine.hot_temp());
        match self.kind {
            CycleKind::Carnot => carnot_heat_in(engine),
            CycleKind::Stirling => {
                engine.heat_capacity() * (hot - cold) + engine.nr() * hot * self.ratio.ln()
            }
            CycleKind::Otto => engine.heat_capacity() * (hot - cold * self.ratio.powf(2.0 / 3.0)),
        }
    }

    /// Runs `n_cycles` cycles from (V_max, T_c), splitting every stroke into equal steps of at
    /// most `max_step` m^3 (so strokes end exactly on their volumes whatever the step).
    #[must_use]
    pub fn simulate(&self, engine: &Engine, n_cycles: usize, max_step: f64) -> ThermoLedger {
        let mut ledger = ThermoLedger::new();
        let mut state = engine.initial_state();
        for _ in 0..n_cycles {
            for stroke in &self.strokes {
                let change = stroke.volume - state.volume;
                let n_steps = if change == 0.0 {
                    1
                } else {
                    ((change.abs() / max_step - 1e-9).ceil() as usize).max(1)
                };
                let start = state.volume;
                for k in 1..=n_steps {
                    let target = if k == n_steps {
                        stroke.volume
                    } else {
                        start + change * k as f64 / n_steps as f64
                    };
                    let record = engine.apply(state, stroke.process, target);
                    state = record.after;
                    ledger.push(record);
                }
            }
        }
        ledger
    }

    /// Steps per cycle when simulated with `max_step`.
    #[must_use]
    pub fn steps_per_cycle(&self, engine: &Engine, max_step: f64) -> usize {
        self.simulate(engine, 1, max_step).len()
    }
}

impl GridCycle {
    /// The cycle as actions of the engines, from (V of `start`, any T); the first step of each
    /// repetition includes the isochoric cooling to T_c.
    #[must_use]
    pub fn actions(&self) -> Vec<Process> {
        let mut actions = Vec::new();
        actions.extend(std::iter::repeat_n(
            Process::ColdIsothermalCompression,
            self.cold_end - self.start,
        ));
        actions.extend(std::iter::repeat_n(
            Process::AdiabaticCompression,
            self.hot_start - self.cold_end,
        ));
        actions.extend(std::iter::repeat_n(
            Process::HotIsothermalExpansion,
            self.hot_start - self.hot_end,
        ));
        actions.extend(std::iter::repeat_n(
            Process::AdiabaticExpansion,
            self.hot_end - self.start,
        ));
        actions
    }

    /// The actions that bring the engine from (V_max, T_c) to the cycle's start (cold
    /// isothermal compressions), then `n_cycles` repetitions.
    #[must_use]
    pub fn trajectory(&self, n_cycles: usize) -> Vec<Process> {
        let mut actions = vec![Process::ColdIsothermalCompression; self.start];
        let cycle = self.actions();
        for _ in 0..n_cycles {
            actions.extend_from_slice(&cycle);
        }
        actions
    }
}

/// Work and heat of a grid four-stroke cycle in closed form (kJ), or `None` when an adiabat
/// would leave [T_c, T_h]:
/// T_3 = T_c (V_b/V_c)^(2/3), T_5 = T_h (V_d/V_a)^(2/3),
/// Q_in = C_v (T_h - T_3) + N R T_h ln(V_d/V_c),
/// W = N R T_h ln(V_d/V_c) - N R T_c ln(V_a/V_b) - C_v (T_3 - T_c) + C_v (T_h - T_5).
#[must_use]
pub fn grid_cycle(
    engine: &Engine,
    start: usize,
    cold_end: usize,
    hot_start: usize,
    hot_end: usize,
) -> Option<GridCycle> {
    if !(start < cold_end && cold_end < hot_start && hot_end < hot_start && hot_end >= start) {
        return None;
    }
    let v = |i: usize| engine.grid_volume(i);
    let (cold, hot, nr, cv) = (
        engine.cold_temp(),
        engine.hot_temp(),
        engine.nr(),
        engine.heat_capacity(),
    );
    let t3 = cold * (v(cold_end) / v(hot_start)).powf(2.0 / 3.0);
    let t5 = hot * (v(hot_end) / v(start)).powf(2.0 / 3.0);
    if t3 > hot + crate::physics::TEMPERATURE_TOLERANCE
        || t5 < cold - crate::physics::TEMPERATURE_TOLERANCE
    {
        return None;
    }
    let hot_work = nr * hot * (v(hot_end) / v(hot_start)).ln();
    let heat_in = cv * (hot - t3) + hot_work;
    let work =
        hot_work - nr * cold * (v(start) / v(cold_end)).ln() - cv * (t3 - cold) + cv * (hot - t5);
    Some(GridCycle {
        start,
        cold_end,
        hot_start,
        hot_end,
        work,
        heat_in,
        efficiency: work / heat_in,
    })
}

/// The most efficient four-stroke cycle (isotherm, adiabat, isotherm, adiabat) on the dV grid,
/// found exhaustively; ties go to the first found in (start, cold_end, hot_start, hot_end) order.
/// At the thesis's engine it is 0.397204 for dV = 2e-4 m^3 and 0.399990 for 2e-5 m^3.
#[must_use]
pub fn best_grid_cycle(engine: &Engine, start: GridStart) -> Option<GridCycle> {
    let n = engine.n_volume_steps();
    let last_start = match start {
        GridStart::Anywhere => n,
        GridStart::MaxVolume => 0,
    };
    let mut best: Option<GridCycle> = None;
    for a in 0..=last_start {
        for b in a + 1..=n {
            for c in b + 1..=n {
                // T_3 grows with c: once too hot, every larger c is too.
                let t3 = engine.cold_temp()
                    * (engine.grid_volume(b) / engine.grid_volume(c)).powf(2.0 / 3.0);
                if t3 > engine.hot_temp() + crate::physics::TEMPERATURE_TOLERANCE {
                    break;
                }
                for d in a..c {
                    if let Some(cycle) = grid_cycle(engine, a, b, c, d)
                        && best.is_none_or(|bst| cycle.efficiency > bst.efficiency)
                    {
                        best = Some(cycle);
                    }
                }
            }
        }
    }
    best
}

/// The discretised Carnot cycle of the authors' code (`get_perfect_action_set`): the ideal
/// stroke lengths divided by dV and truncated to integers, as a cycle from (V_max, T_c).
/// Its efficiency is 0.347827 at dV = 2e-4, 0.381999 at 1e-4 and 0.398519 at 2e-5 m^3.
pub fn discretised_carnot(engine: &Engine) -> Result<GridCycle> {
    let (cold, hot, dv) = (engine.cold_temp(), engine.hot_temp(), engine.volume_step());
    let cold_end_volume = engine.min_volume() * (hot / cold).powf(1.5);
    let hot_end_volume = engine.max_volume() * (cold / hot).powf(1.5);
    let floor = |x: f64| (x / dv + 1e-9).floor() as usize;
    let n1 = floor(engine.max_volume() - cold_end_volume);
    let n2 = floor(cold_end_volume - engine.min_volume());
    let n3 = floor(hot_end_volume - engine.min_volume());
    let (cold_end, hot_start) = (n1, n1 + n2);
    let ratio = engine.max_volume() / engine.min_volume();
    let infeasible = |reason: String| Error::InfeasibleCycle {
        cycle: "discretised carnot",
        ratio,
        reason,
    };
    if n1 == 0 || n2 == 0 || n3 == 0 || n3 > hot_start {
        return Err(infeasible(format!(
            "dV = {dv} m^3 is too coarse for the Carnot strokes"
        )));
    }
    grid_cycle(engine, 0, cold_end, hot_start, hot_start - n3).ok_or_else(|| {
        infeasible(format!(
            "the truncated strokes leave [T_c, T_h] at dV = {dv} m^3"
        ))
    })
}

/// Runs `actions` on the engine from `state` on the dV grid, returning the ledger (a reference
/// trajectory without the `Env` wrapper; the environments use the same grid rule).
#[must_use]
pub fn run_on_grid(
    engine: &Engine,
    start_index: usize,
    state: ThermoState,
    actions: &[Process],
) -> ThermoLedger {
    let mut ledger = ThermoLedger::with_capacity(actions.len());
    let (mut index, mut state) = (start_index, state);
    for &process in actions {
        let next = if process.is_compression() {
            (index + 1).min(engine.n_volume_steps())
        } else if process.is_expansion() {
            index.saturating_sub(1)
        } else {
            index
        };
        let record = engine.apply(state, process, engine.grid_volume(next));
        if record.rejection.is_none() {
            index = next;
            state = record.after;
        }
        ledger.push(record);
    }
    ledger
}

fn check_ratio(engine: &Engine, cycle: &'static str, ratio: f64) -> Result<f64> {
    let full = engine.max_volume() / engine.min_volume();
    if !(ratio.is_finite() && ratio > 1.0 && ratio <= full * (1.0 + 1e-12)) {
        return Err(Error::InfeasibleCycle {
            cycle,
            ratio,
            reason: format!("the compression ratio must lie in (1, V_max/V_min = {full}]"),
        });
    }
    Ok((engine.max_volume() / ratio).max(engine.min_volume()))
}
