//! The ideal-gas physics of the model heat engine: the eight processes of thesis Table 4.1.
//!
//! Units throughout: energy in kJ, temperature in K, volume in m^3 (1 L = 1e-3 m^3), pressure in
//! kPa (= kJ/m^3), amount of gas in mol.

use crate::error::{Error, Result};

/// Molar gas constant R = k_B N_A in kJ/(mol K) (k_B = 1.38064852e-23 J/K, N_A = 6.0221409e23/mol).
pub const GAS_CONSTANT: f64 = 8.314459921e-3;

/// Amount of gas N in mol: one molar volume at STP, 1/22.4 mol ("1 mol occupies 22.4 L").
pub const THESIS_MOLES: f64 = 1.0 / 22.4;

/// Temperatures within this many K of a bath temperature count as that temperature.
///
/// Floating-point products along an adiabat drift by ~1e-13 K; snapping such values onto the bath
/// temperature keeps a closed cycle closed. The work of the snapped step is computed from the
/// snapped temperature, so the first law stays exact.
pub const TEMPERATURE_TOLERANCE: f64 = 1e-9;

/// The physical parameters of the model heat engine, thesis §4.1.
///
/// | Name | Default | Purpose | Range |
/// |---|---|---|---|
/// | `hot_temp` | 500 K | T_h, hot bath | > `cold_temp` |
/// | `cold_temp` | 300 K | T_c, cold bath | > 0 |
/// | `min_volume` | 2e-4 m^3 (0.2 L) | V_min | > 0 |
/// | `max_volume` | 1e-3 m^3 (1 L) | V_max, also the starting volume | > `min_volume` |
/// | `moles` | 1/22.4 mol | N | > 0 |
/// | `volume_step` | 2e-5 m^3 | dV of every compression or expansion | (0, V_max - V_min] |
#[derive(Debug, Clone, PartialEq)]
pub struct EngineConfig {
    /// Hot bath temperature T_h in K (thesis: 500 K).
    pub hot_temp: f64,
    /// Cold bath temperature T_c in K (thesis: 300 K); the engine starts at this temperature.
    pub cold_temp: f64,
    /// Smallest volume V_min in m^3 (authors' code: 2e-4 m^3 = 0.2 L).
    pub min_volume: f64,
    /// Largest volume V_max in m^3 (authors' code: 1e-3 m^3 = 1 L); the engine starts here.
    pub max_volume: f64,
    /// Amount of monatomic ideal gas N in mol (authors' code: 1/22.4 mol).
    pub moles: f64,
    /// Volume change dV of one compression or expansion step in m^3 (default 2e-5; 2e-4 is coarse).
    pub volume_step: f64,
}

/// A validated [`EngineConfig`] with its derived constants: the gas and its volume grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Engine {
    config: EngineConfig,
    /// N R in kJ/K.
    nr: f64,
    /// C_v = 3/2 N R in kJ/K.
    heat_capacity: f64,
    /// Number of dV steps from V_max to V_min (the last one may be partial).
    n_volume_steps: usize,
}

/// The thermodynamic state (V, T) of the gas.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThermoState {
    /// Volume V in m^3.
    pub volume: f64,
    /// Temperature T in K.
    pub temperature: f64,
}

/// One of the eight processes of thesis Table 4.1 (figure 4.1 c).
///
/// Compressions and expansions change the volume by one step; the isothermal ones are preceded by
/// the isochoric step to the bath temperature when the gas is not at it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Process {
    /// Reversible adiabatic compression, T V^(2/3) constant.
    AdiabaticCompression,
    /// Reversible adiabatic expansion, T V^(2/3) constant.
    AdiabaticExpansion,
    /// Isothermal compression at T_h.
    HotIsothermalCompression,
    /// Isothermal expansion at T_h.
    HotIsothermalExpansion,
    /// Isothermal compression at T_c.
    ColdIsothermalCompression,
    /// Isothermal expansion at T_c.
    ColdIsothermalExpansion,
    /// Isochoric heating to T_h.
    IsochoricHeating,
    /// Isochoric cooling to T_c.
    IsochoricCooling,
}

/// Why a process was not performed (the state is left unchanged).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Rejection {
    /// An adiabatic step would leave [T_c, T_h] (thesis §4.1; authors' code).
    TemperatureBound,
    /// The step would make the work budget W* negative (thesis §4.3.1).
    WorkBudget,
    /// The step would make the heat budget Q* negative (thesis §4.3.1).
    HeatBudget,
}

/// What one step did: thesis Table 4.1's ΔW and ΔQ and eq. (4.1)'s ΔQ_in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRecord {
    /// The process chosen; `None` for the MDP engine's ending no-op.
    pub process: Option<Process>,
    /// State before the step.
    pub before: ThermoState,
    /// State after the step (equal to `before` when rejected).
    pub after: ThermoState,
    /// Temperature after the isochoric part of the step, before its volume change, in K
    /// (equal to `before.temperature` for steps without an isochoric part).
    pub isochoric_temperature: f64,
    /// Work done by the gas ΔW in kJ (Table 4.1).
    pub work: f64,
    /// Heat into the gas ΔQ in kJ from all baths, hot, cold and the isochoric ones (Table 4.1).
    pub heat: f64,
    /// Heat drawn from the hot bath ΔQ_in in kJ, eq. (4.1): ΔQ H(ΔQ δ_{T_f,T_h}).
    pub heat_in: f64,
    /// Why the process was not performed, if it was not.
    pub rejection: Option<Rejection>,
}

impl EngineConfig {
    /// The thesis's engine (§4.1) with the authors' volumes and the given dV in m^3.
    #[must_use]
    pub fn thesis(volume_step: f64) -> Self {
        EngineConfig {
            hot_temp: 500.0,
            cold_temp: 300.0,
            min_volume: 2e-4,
            max_volume: 1e-3,
            moles: THESIS_MOLES,
            volume_step,
        }
    }

    /// Validates the parameters and derives the gas constants and the volume grid.
    pub fn check(&self) -> Result<Engine> {
        let positive = |name: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(Error::InvalidConfig { name, value })
            }
        };
        positive("cold_temp", self.cold_temp)?;
        positive("hot_temp", self.hot_temp)?;
        positive("min_volume", self.min_volume)?;
        positive("max_volume", self.max_volume)?;
        positive("moles", self.moles)?;
        positive("volume_step", self.volume_step)?;
        if self.hot_temp <= self.cold_temp {
            return Err(Error::InvalidConfig {
                name: "hot_temp",
                value: self.hot_temp,
            });
        }
        if self.max_volume <= self.min_volume {
            return Err(Error::InvalidConfig {
                name: "max_volume",
                value: self.max_volume,
            });
        }
        let range = self.max_volume - self.min_volume;
        if self.volume_step > range * (1.0 + 1e-12) {
            return Err(Error::InvalidConfig {
                name: "volume_step",
                value: self.volume_step,
            });
        }
        let steps = range / self.volume_step;
        if steps > 1e6 {
            return Err(Error::InvalidConfig {
                name: "volume_step",
                value: self.volume_step,
            });
        }
        let n_volume_steps = ((steps - 1e-9).ceil() as usize).max(1);
        let nr = self.moles * GAS_CONSTANT;
        Ok(Engine {
            config: self.clone(),
            nr,
            heat_capacity: 1.5 * nr,
            n_volume_steps,
        })
    }
}

impl Engine {
    /// The parameters.
    #[must_use]
    pub fn config(&self) -> &EngineConfig {
        &self.config
    }

    /// N R in kJ/K.
    #[must_use]
    pub fn nr(&self) -> f64 {
        self.nr
    }

    /// Heat capacity at constant volume C_v = 3/2 N R in kJ/K (monatomic ideal gas).
    #[must_use]
    pub fn heat_capacity(&self) -> f64 {
        self.heat_capacity
    }

    /// T_h in K.
    #[must_use]
    pub fn hot_temp(&self) -> f64 {
        self.config.hot_temp
    }

    /// T_c in K.
    #[must_use]
    pub fn cold_temp(&self) -> f64 {
        self.config.cold_temp
    }

    /// V_min in m^3.
    #[must_use]
    pub fn min_volume(&self) -> f64 {
        self.config.min_volume
    }

    /// V_max in m^3.
    #[must_use]
    pub fn max_volume(&self) -> f64 {
        self.config.max_volume
    }

    /// dV in m^3.
    #[must_use]
    pub fn volume_step(&self) -> f64 {
        self.config.volume_step
    }

    /// Number of compression steps from V_max to V_min (the last is partial when dV does not
    /// divide V_max - V_min).
    #[must_use]
    pub fn n_volume_steps(&self) -> usize {
        self.n_volume_steps
    }

    /// Volume of grid point `index` (0 = V_max) in m^3: V_max - index dV, clamped to V_min.
    #[must_use]
    pub fn grid_volume(&self, index: usize) -> f64 {
        if index >= self.n_volume_steps {
            self.config.min_volume
        } else {
            (self.config.max_volume - index as f64 * self.config.volume_step)
                .max(self.config.min_volume)
        }
    }

    /// The starting state (V_max, T_c), thesis §4.3 ("s_0 = (V_max, T_c)").
    #[must_use]
    pub fn initial_state(&self) -> ThermoState {
        ThermoState {
            volume: self.config.max_volume,
            temperature: self.config.cold_temp,
        }
    }

    /// Internal energy U = C_v T in kJ (monatomic ideal gas).
    #[must_use]
    pub fn internal_energy(&self, state: ThermoState) -> f64 {
        self.heat_capacity * state.temperature
    }

    /// Pressure P = N R T / V in kPa (ideal-gas law).
    #[must_use]
    pub fn pressure(&self, state: ThermoState) -> f64 {
        self.nr * state.temperature / state.volume
    }

    /// Entropy S = C_v ln T + N R ln V in kJ/K, up to a constant.
    #[must_use]
    pub fn entropy(&self, state: ThermoState) -> f64 {
        self.heat_capacity * state.temperature.ln() + self.nr * state.volume.ln()
    }

    /// Performs `process` from `state`, moving a compression or expansion to `target_volume` (m^3,
    /// clamped to [V_min, V_max]); thesis Table 4.1 and eq. (4.1).
    ///
    /// Isochoric processes ignore `target_volume`. Compressions never increase and expansions never
    /// decrease the volume: a target on the wrong side leaves the volume where it is.
    /// An adiabatic step whose final temperature would leave [T_c, T_h] is rejected.
    #[must_use]
    pub fn apply(&self, state: ThermoState, process: Process, target_volume: f64) -> StepRecord {
        let (t_cold, t_hot) = (self.config.cold_temp, self.config.hot_temp);
        let target = target_volume.clamp(self.config.min_volume, self.config.max_volume);
        let v_i = state.volume;
        let t_i = state.temperature;
        let v_f = match process {
            Process::AdiabaticCompression
            | Process::HotIsothermalCompression
            | Process::ColdIsothermalCompression => target.min(v_i),
            Process::AdiabaticExpansion
            | Process::HotIsothermalExpansion
            | Process::ColdIsothermalExpansion => target.max(v_i),
            Process::IsochoricHeating | Process::IsochoricCooling => v_i,
        };
        let mut record = StepRecord {
            process: Some(process),
            before: state,
            after: state,
            isochoric_temperature: t_i,
            work: 0.0,
            heat: 0.0,
            heat_in: 0.0,
            rejection: None,
        };
        match process {
            Process::AdiabaticCompression | Process::AdiabaticExpansion => {
                // T V^(2/3) = const; ΔW = -3/2 N k_B T_i ((V_i/V_f)^(2/3) - 1) = -C_v (T_f - T_i).
                let mut t_f = t_i * (v_i / v_f).powf(2.0 / 3.0);
                if (t_f - t_cold).abs() <= TEMPERATURE_TOLERANCE {
                    t_f = t_cold;
                } else if (t_f - t_hot).abs() <= TEMPERATURE_TOLERANCE {
                    t_f = t_hot;
                }
                if !(t_cold..=t_hot).contains(&t_f) {
                    record.rejection = Some(Rejection::TemperatureBound);
                    return record;
                }
                record.after = ThermoState {
                    volume: v_f,
                    temperature: t_f,
                };
                record.work = -self.heat_capacity * (t_f - t_i);
            }
            Process::HotIsothermalCompression
            | Process::HotIsothermalExpansion
            | Process::ColdIsothermalCompression
            | Process::ColdIsothermalExpansion => {
                let bath = match process {
                    Process::HotIsothermalCompression | Process::HotIsothermalExpansion => t_hot,
                    _ => t_cold,
                };
                // Isochoric step to the bath first (Table 4.1 rows with T != T_bath), then
                // ΔW = ΔQ = N k_B T_bath ln(V_f / V_i).
                let isochoric_heat = self.heat_capacity * (bath - t_i);
                let isothermal = self.nr * bath * (v_f / v_i).ln();
                record.isochoric_temperature = bath;
                record.after = ThermoState {
                    volume: v_f,
                    temperature: bath,
                };
                record.work = isothermal;
                record.heat = isothermal + isochoric_heat;
            }
            Process::IsochoricHeating | Process::IsochoricCooling => {
                let bath = if process == Process::IsochoricHeating {
                    t_hot
                } else {
                    t_cold
                };
                record.isochoric_temperature = bath;
                record.after = ThermoState {
                    volume: v_i,
                    temperature: bath,
                };
                record.heat = self.heat_capacity * (bath - t_i);
            }
        }
        // Eq. (4.1): only heat drawn while ending at T_h counts as heat from the hot bath.
        if record.heat > 0.0 && record.after.temperature == t_hot {
            record.heat_in = record.heat;
        }
        record
    }

    /// A step of the MDP engine's ending no-op (thesis §4.3.1): nothing changes.
    #[must_use]
    pub fn no_op(&self, state: ThermoState) -> StepRecord {
        StepRecord {
            process: None,
            before: state,
            after: state,
            isochoric_temperature: state.temperature,
            work: 0.0,
            heat: 0.0,
            heat_in: 0.0,
            rejection: None,
        }
    }
}

impl Process {
    /// All eight processes, in action-index order.
    pub const ALL: [Process; 8] = [
        Process::AdiabaticCompression,
        Process::AdiabaticExpansion,
        Process::HotIsothermalCompression,
        Process::HotIsothermalExpansion,
        Process::ColdIsothermalCompression,
        Process::ColdIsothermalExpansion,
        Process::IsochoricHeating,
        Process::IsochoricCooling,
    ];

    /// The action index of this process in both engines.
    #[must_use]
    pub fn index(self) -> usize {
        Process::ALL.iter().position(|&p| p == self).unwrap_or(0)
    }

    /// The process of action index `index`, if it is one of the eight.
    #[must_use]
    pub fn from_index(index: usize) -> Option<Process> {
        Process::ALL.get(index).copied()
    }

    /// A short label for legends and tables.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Process::AdiabaticCompression => "adiabatic compression",
            Process::AdiabaticExpansion => "adiabatic expansion",
            Process::HotIsothermalCompression => "isothermal compression at T_h",
            Process::HotIsothermalExpansion => "isothermal expansion at T_h",
            Process::ColdIsothermalCompression => "isothermal compression at T_c",
            Process::ColdIsothermalExpansion => "isothermal expansion at T_c",
            Process::IsochoricHeating => "isochoric heating",
            Process::IsochoricCooling => "isochoric cooling",
        }
    }

    /// Whether the process decreases the volume.
    #[must_use]
    pub fn is_compression(self) -> bool {
        matches!(
            self,
            Process::AdiabaticCompression
                | Process::HotIsothermalCompression
                | Process::ColdIsothermalCompression
        )
    }

    /// Whether the process increases the volume.
    #[must_use]
    pub fn is_expansion(self) -> bool {
        matches!(
            self,
            Process::AdiabaticExpansion
                | Process::HotIsothermalExpansion
                | Process::ColdIsothermalExpansion
        )
    }
}

impl StepRecord {
    /// Points (V in m^3, P in kPa) along the step's path in the P-V plane: the isochore (a vertical
    /// segment) and then the isotherm or adiabat, with `n` points on the curved part.
    #[must_use]
    pub fn path(&self, engine: &Engine, n: usize) -> Vec<(f64, f64)> {
        let n = n.max(2);
        let mut points = vec![(self.before.volume, engine.pressure(self.before))];
        let start = ThermoState {
            volume: self.before.volume,
            temperature: self.isochoric_temperature,
        };
        if start.temperature != self.before.temperature {
            points.push((start.volume, engine.pressure(start)));
        }
        if self.after.volume != start.volume {
            for k in 1..=n {
                let frac = k as f64 / n as f64;
                let volume = start.volume + frac * (self.after.volume - start.volume);
                // Along an isotherm T is constant; along an adiabat T V^(2/3) is.
                let temperature = if self.after.temperature == start.temperature {
                    start.temperature
                } else {
                    start.temperature * (start.volume / volume).powf(2.0 / 3.0)
                };
                points.push((
                    volume,
                    engine.pressure(ThermoState {
                        volume,
                        temperature,
                    }),
                ));
            }
        }
        points
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn engine(dv: f64) -> Engine {
        EngineConfig::thesis(dv).check().unwrap()
    }

    /// First law for one step: ΔU = ΔQ - ΔW with U = C_v T.
    fn assert_first_law(engine: &Engine, r: &StepRecord) {
        let du = engine.internal_energy(r.after) - engine.internal_energy(r.before);
        assert!(
            (du - (r.heat - r.work)).abs() < 1e-15,
            "{r:?}: dU {du} vs Q - W {}",
            r.heat - r.work
        );
    }

    #[test]
    fn gas_constants_match_the_authors_code() {
        let e = engine(2e-5);
        assert!((e.nr() - 3.711812465e-4).abs() < 1e-13);
        assert!((e.heat_capacity() - 5.567718697e-4).abs() < 1e-13);
        assert_eq!(e.n_volume_steps(), 40);
        assert_eq!(engine(2e-4).n_volume_steps(), 4);
        assert_eq!(engine(3e-4).n_volume_steps(), 3);
        assert_eq!(engine(3e-4).grid_volume(3), 2e-4);
    }

    #[test]
    fn table_4_1_rows() {
        let e = engine(2e-4);
        let (nr, cv) = (e.nr(), e.heat_capacity());
        let s = ThermoState {
            volume: 6e-4,
            temperature: 400.0,
        };
        let check_from =
            |s: ThermoState, p: Process, v: f64, w: f64, q: f64, q_in: f64, t_f: f64| {
                let r = e.apply(s, p, v);
                assert!((r.work - w).abs() < 1e-15, "{p:?} work {} vs {w}", r.work);
                assert!((r.heat - q).abs() < 1e-15, "{p:?} heat {} vs {q}", r.heat);
                assert!(
                    (r.heat_in - q_in).abs() < 1e-15,
                    "{p:?} heat_in {} vs {q_in}",
                    r.heat_in
                );
                assert!((r.after.temperature - t_f).abs() < 1e-12);
                assert_first_law(&e, &r);
            };
        let check = |p: Process, v: f64, w: f64, q: f64, q_in: f64, t_f: f64| {
            check_from(s, p, v, w, q, q_in, t_f)
        };
        let cool = ThermoState {
            volume: 6e-4,
            temperature: 330.0,
        };
        let t_ad = 330.0 * (6.0f64 / 4.0).powf(2.0 / 3.0);
        let w_ad = -1.5 * nr * 330.0 * ((6.0f64 / 4.0).powf(2.0 / 3.0) - 1.0);
        check_from(
            cool,
            Process::AdiabaticCompression,
            4e-4,
            w_ad,
            0.0,
            0.0,
            t_ad,
        );
        let warm = ThermoState {
            volume: 6e-4,
            temperature: 450.0,
        };
        let t_ex = 450.0 * (6.0f64 / 8.0).powf(2.0 / 3.0);
        let w_ex = -1.5 * nr * 450.0 * ((6.0f64 / 8.0).powf(2.0 / 3.0) - 1.0);
        check_from(
            warm,
            Process::AdiabaticExpansion,
            8e-4,
            w_ex,
            0.0,
            0.0,
            t_ex,
        );
        let hot_expand = nr * 500.0 * (8.0f64 / 6.0).ln();
        check(
            Process::HotIsothermalExpansion,
            8e-4,
            hot_expand,
            hot_expand + cv * 100.0,
            hot_expand + cv * 100.0,
            500.0,
        );
        let hot_compress = nr * 500.0 * (4.0f64 / 6.0).ln();
        let q = hot_compress + cv * 100.0;
        check(
            Process::HotIsothermalCompression,
            4e-4,
            hot_compress,
            q,
            q.max(0.0),
            500.0,
        );
        let cold_compress = nr * 300.0 * (4.0f64 / 6.0).ln();
        check(
            Process::ColdIsothermalCompression,
            4e-4,
            cold_compress,
            cold_compress - cv * 100.0,
            0.0,
            300.0,
        );
        let cold_expand = nr * 300.0 * (8.0f64 / 6.0).ln();
        check(
            Process::ColdIsothermalExpansion,
            8e-4,
            cold_expand,
            cold_expand - cv * 100.0,
            0.0,
            300.0,
        );
        check(
            Process::IsochoricHeating,
            1.0,
            0.0,
            cv * 100.0,
            cv * 100.0,
            500.0,
        );
        check(Process::IsochoricCooling, 1.0, 0.0, -cv * 100.0, 0.0, 300.0);
    }

    #[test]
    fn adiabats_leaving_the_bath_range_are_rejected() {
        let e = engine(2e-4);
        let cold = ThermoState {
            volume: 1e-3,
            temperature: 300.0,
        };
        let hot = ThermoState {
            volume: 2e-4,
            temperature: 500.0,
        };
        // Expanding at T_c would cool below T_c; compressing at T_h would heat above T_h.
        let r = e.apply(cold, Process::AdiabaticExpansion, 1.2e-3);
        assert_eq!(
            (r.after, r.rejection),
            (cold, None),
            "clamped at V_max: a no-op"
        );
        let r = e.apply(
            ThermoState {
                volume: 8e-4,
                temperature: 300.0,
            },
            Process::AdiabaticExpansion,
            1e-3,
        );
        assert_eq!(r.rejection, Some(Rejection::TemperatureBound));
        assert_eq!(r.after, r.before);
        let r = e.apply(
            ThermoState {
                volume: 4e-4,
                temperature: 500.0,
            },
            Process::AdiabaticCompression,
            2e-4,
        );
        assert_eq!(r.rejection, Some(Rejection::TemperatureBound));
        assert_eq!((r.work, r.heat), (0.0, 0.0));
        let r = e.apply(hot, Process::AdiabaticCompression, 0.0);
        assert_eq!((r.after, r.rejection), (hot, None));
    }

    #[test]
    fn pressure_follows_the_ideal_gas_law() {
        let e = engine(2e-4);
        // P V = N R T: 1/22.4 mol at 300 K in 1 L is 111.35 kPa.
        let p = e.pressure(ThermoState {
            volume: 1e-3,
            temperature: 300.0,
        });
        assert!((p - 3.711812465e-4 * 300.0 / 1e-3).abs() < 1e-6);
        assert!((p - 111.354).abs() < 1e-3);
    }

    #[test]
    fn invalid_configs_are_errors() {
        for (cfg, name) in [
            (
                EngineConfig {
                    volume_step: 0.0,
                    ..EngineConfig::thesis(2e-5)
                },
                "volume_step",
            ),
            (
                EngineConfig {
                    volume_step: f64::NAN,
                    ..EngineConfig::thesis(2e-5)
                },
                "volume_step",
            ),
            (
                EngineConfig {
                    volume_step: 1e-2,
                    ..EngineConfig::thesis(2e-5)
                },
                "volume_step",
            ),
            (
                EngineConfig {
                    hot_temp: 250.0,
                    ..EngineConfig::thesis(2e-5)
                },
                "hot_temp",
            ),
            (
                EngineConfig {
                    max_volume: 1e-4,
                    ..EngineConfig::thesis(2e-5)
                },
                "max_volume",
            ),
        ] {
            match cfg.check() {
                Err(Error::InvalidConfig { name: got, .. }) => assert_eq!(got, name),
                other => panic!("{cfg:?}: {other:?}"),
            }
        }
    }
}
