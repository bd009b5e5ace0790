//! The distillation bench (thesis §6.1.4, §6.5; docs/chemgymrl-reference.md §4 "DiT"): `GenWurtzDistill-v2`, purifying a
//! Wurtz product by boiling off the hexane it is dissolved in. Heat contact follows Newton
//! cooling with the boiling-point cascade (thesis eqs. 6.1-6.2): the vapour condenses into Beaker
//! 1; salt dissolves and precipitates by the `precipitation` reaction set every step; the reward
//! is the absolute purity amount²/Σmol summed over the three vessels.

use std::sync::Arc;

use gomdp_core::{Action, Env, Info, InfoValue, Space, StepResult};

use crate::catalog::{Catalog, DataSet};
use crate::error::{Error, Result};
use crate::extract::{DiscreteBench, EpisodeClock, ResetTemplate, dissolved_amount, pair, step_discrete};
use crate::integrator::{IntegrationStats, Integrator, OdeSystem};
use crate::layers::{Kernels, LayeredVessel, settle_working, write_image};
use crate::legacy_rng::LegacyRng;
use crate::material::Phase;
use crate::reaction::Reactor;
use crate::reaction_bench::shared_catalog;
use crate::spectrometer::Spectrometer;
use crate::vessel::{EventStatus, Vessel};

/// The Wurtz products, the targets of `GenWurtzDistill-v2` (one-hot order).
const TARGETS: [&str; 7] = ["dodecane", "5-methylundecane", "4-ethyldecane", "5,6-dimethyldecane", "4-ethyl-5-methylnonane", "4,5-diethyloctane", "NaCl"];

/// Reservoir temperatures (K) and heat-transfer × time (J/K) of actions 0-9: a water bath
/// (`linspace(270, 300, 5)`, 200) and a Bunsen burner (`linspace(370, 1000, 5)`, 30).
pub const DISTILL_HEAT: [(f64, f64); 10] = [
    (270.0, 200.0),
    (277.5, 200.0),
    (285.0, 200.0),
    (292.5, 200.0),
    (300.0, 200.0),
    (370.0, 30.0),
    (527.5, 30.0),
    (685.0, 30.0),
    (842.5, 30.0),
    (1000.0, 30.0),
];

/// The original's `newton` solver (docs/chemgymrl-reference.md §3): explicit Euler on N base sub-steps dt/N with an
/// adaptive multiplier (doubled while the largest relative decrease is below 5e-4 and the
/// multiplier below 10, halved while above 0.1), concentrations clipped at 0 every sub-step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveEuler {
    /// Number of base sub-steps N (the original uses 100).
    pub steps: usize,
    /// Safety cap on the number of sub-steps per call.
    pub max_iterations: usize,
}

impl Default for AdaptiveEuler {
    fn default() -> Self {
        AdaptiveEuler { steps: 100, max_iterations: 10_000_000 }
    }
}

impl Integrator for AdaptiveEuler {
    fn integrate(&self, system: &dyn OdeSystem, y: &mut [f64], duration: f64) -> Result<IntegrationStats> {
        let ddt = duration / self.steps.max(1) as f64;
        let mut left = duration;
        let mut factor = 1.0f64;
        let mut d = vec![0.0; y.len()];
        let mut stats = IntegrationStats::default();
        while left > 0.0 {
            if stats.accepted >= self.max_iterations {
                return Err(Error::Integration(format!("adaptive Euler exceeded {} sub-steps", self.max_iterations)));
            }
            y.iter_mut().for_each(|c| *c = c.max(0.0));
            system.rhs(y, &mut d);
            stats.evaluations += 1;
            d.iter_mut().for_each(|x| *x *= ddt);
            let ratio = d.iter().zip(y.iter()).map(|(di, ci)| -di / (ci + 1e-6)).fold(f64::NEG_INFINITY, f64::max);
            while ratio * factor < 5e-4 && factor < 10.0 {
                factor *= 2.0;
            }
            while ratio * factor > 0.1 {
                factor *= 0.5;
            }
            if factor * ddt >= left {
                factor = left / ddt;
                left = 0.0;
            }
            left -= factor * ddt;
            for (c, di) in y.iter_mut().zip(&d) {
                *c += di * factor;
            }
            stats.accepted += 1;
        }
        Ok(stats)
    }
}

/// The rate constants of the temperature (bits) a vessel last reacted at.
#[derive(Debug, Clone, Default)]
pub(crate) struct RateCache {
    temperature: Option<u64>,
    k: [f64; FUSED_SPECIES],
}

/// Species and reactions up to which [`EulerReactor`] runs on the stack (larger sets use the
/// plain [`Reactor`]).
const FUSED_SPECIES: usize = 16;

/// The distillation bench's reaction step fused into one loop: the [`Reactor`] with
/// [`AdaptiveEuler`] (mass-action rates of eq. 8.6 at the vessel's temperature, eq. 8.7), with the
/// rate law and the sub-step control inlined and kept on the stack.
///
/// The arithmetic is the reference's operation for operation, so amounts agree bit for bit
/// (tested against [`Reactor::react`] on random vessels and along episodes). One shortcut: the
/// species no reaction changes (the solvents) are clipped once instead of every sub-step and
/// left out of the sub-step's updates, which add exactly 0 to them, and of the step-size ratio
/// max_i(−Δc_i/(c_i + 1e−6)), where their term is −0: that cannot change either of the
/// control's comparisons (ratio·factor against 5e−4 and 0.1) when another term is negative,
/// and equals it otherwise.
#[derive(Debug, Clone)]
pub(crate) struct EulerReactor {
    pub(crate) reference: Reactor,
    euler: AdaptiveEuler,
    species: Vec<Arc<crate::material::Material>>,
    pre_exponential: Vec<f64>,
    activation_energy: Vec<f64>,
    /// Per reaction, the first reaction with the same activation energy (bit for bit).
    same_activation: Vec<usize>,
    /// Per reaction: (species, order) of the rate law and (species, coefficient) of the change.
    factors: Vec<Vec<(usize, f64)>>,
    changes: Vec<Vec<(usize, f64)>>,
    /// Species some reaction changes (the only ones the step control reads).
    changing: Vec<usize>,
    fused: bool,
    /// The set as fixed-size arrays when every rate law is k·c_u·c_v (two first-order factors)
    /// and it has 4 reactions and 3 changing species (the `precipitation` set).
    bimolecular: Option<Bimolecular<4, 3>>,
    /// The same set when its changing species move along one reaction extent.
    extent: Option<SingleExtent<4, 3>>,
}

/// A reaction set whose rate laws are all r = (k·c_u)·c_v, unrolled: `u`/`v` index a value
/// vector whose first `S` entries are the changing species (in `changing` order) and whose
/// others are the constant ones; `coeff[r][s]` is reaction r's change of changing species s.
#[derive(Debug, Clone)]
struct Bimolecular<const R: usize, const S: usize> {
    u: [usize; R],
    v: [usize; R],
    coeff: [[f64; S]; R],
    /// Species index of each value slot beyond the changing ones.
    constants: Vec<usize>,
}

impl<const R: usize, const S: usize> Bimolecular<R, S> {
    fn new(factors: &[Vec<(usize, f64)>], changes: &[Vec<(usize, f64)>], changing: &[usize]) -> Option<Self> {
        if factors.len() != R || changing.len() != S || factors.iter().any(|f| f.len() != 2 || f.iter().any(|(_, o)| *o != 1.0)) {
            return None;
        }
        let mut constants: Vec<usize> = factors.iter().flatten().map(|(i, _)| *i).filter(|i| !changing.contains(i)).collect();
        constants.sort_unstable();
        constants.dedup();
        let slot = |i: usize| changing.iter().position(|&c| c == i).unwrap_or_else(|| S + constants.iter().position(|&c| c == i).unwrap_or(0));
        let mut bi = Bimolecular { u: [0; R], v: [0; R], coeff: [[0.0; S]; R], constants: constants.clone() };
        for r in 0..R {
            // Factors in species order, as the generic loop multiplies them.
            bi.u[r] = slot(factors[r][0].0);
            bi.v[r] = slot(factors[r][1].0);
            for &(i, c) in &changes[r] {
                bi.coeff[r][changing.iter().position(|&x| x == i)?] = c;
            }
        }
        Some(bi)
    }
}

/// A [`Bimolecular`] set that is one dissociation A ⇌ B + C + …: its changing species all move
/// along one reaction extent ξ, dc_0/dt = Σ_r a_r·rate_r and dc_s/dt = −Σ_r a_r·rate_r for the
/// others (the `precipitation` set: NaCl ⇌ Na + Cl, a_r = −1 for the three dissolutions and +1
/// for the precipitation).
#[derive(Debug, Clone)]
struct SingleExtent<const R: usize, const S: usize> {
    /// a_r: the first changing species' coefficient in reaction r (nonzero and finite).
    coeff: [f64; R],
}

impl<const R: usize, const S: usize> SingleExtent<R, S> {
    fn new(bi: &Bimolecular<R, S>) -> Option<Self> {
        let coeff: [f64; R] = std::array::from_fn(|r| bi.coeff[r][0]);
        let opposite = (1..S).all(|s| (0..R).all(|r| bi.coeff[r][s] == -coeff[r]));
        if S < 2 || !opposite || coeff.iter().any(|c| *c == 0.0 || !c.is_finite()) {
            return None;
        }
        Some(SingleExtent { coeff })
    }
}

impl EulerReactor {
    /// The fused step of `set` with the original's `newton` solver (N = 100).
    #[must_use]
    pub(crate) fn new(set: Arc<crate::reaction::ReactionSet>) -> EulerReactor {
        let euler = AdaptiveEuler::default();
        let factors: Vec<Vec<(usize, f64)>> = set.reactions.iter().map(|r| r.orders.iter().copied().enumerate().filter(|(_, o)| *o != 0.0).collect()).collect();
        let changes: Vec<Vec<(usize, f64)>> = set.reactions.iter().map(|r| r.change.iter().copied().enumerate().filter(|(_, c)| *c != 0.0).collect()).collect();
        let mut changing: Vec<usize> = changes.iter().flatten().map(|(i, _)| *i).collect();
        changing.sort_unstable();
        changing.dedup();
        let fused = set.species.len() <= FUSED_SPECIES && set.reactions.len() <= FUSED_SPECIES;
        let bimolecular = Bimolecular::new(&factors, &changes, &changing);
        let extent = bimolecular.as_ref().and_then(SingleExtent::new);
        EulerReactor {
            bimolecular,
            extent,
            reference: Reactor::new(set.clone(), Arc::new(euler)),
            euler,
            species: set.species.clone(),
            pre_exponential: set.reactions.iter().map(|r| r.pre_exponential).collect(),
            activation_energy: set.reactions.iter().map(|r| r.activation_energy).collect(),
            same_activation: (0..set.reactions.len())
                .map(|r| (0..=r).find(|&q| set.reactions[q].activation_energy.to_bits() == set.reactions[r].activation_energy.to_bits()).unwrap_or(r))
                .collect(),
            factors,
            changes,
            changing,
            fused,
        }
    }

    /// The plain reactor this step reproduces.
    #[must_use]
    #[cfg(test)]
    pub(crate) fn reference(&self) -> &Reactor {
        &self.reference
    }

    /// Lets the vessel react for `dt` s, as [`Reactor::react`] with [`AdaptiveEuler`] does:
    /// concentrations n/V over the filled volume V, Euler sub-steps, amounts ≤ 1e−12 mol set to 0.
    #[cfg(test)]
    pub(crate) fn react(&self, vessel: &mut Vessel, dt: f64) -> Result<IntegrationStats> {
        self.react_cached(vessel, dt, &mut RateCache::default())
    }

    /// [`EulerReactor::react`] with the rate constants of the vessel's last temperature kept in
    /// `cache` (k depends on T only, eq. 8.7; one `exp` per distinct activation energy).
    pub(crate) fn react_cached(&self, vessel: &mut Vessel, dt: f64, cache: &mut RateCache) -> Result<IntegrationStats> {
        if !(self.fused && dt.is_finite() && dt >= 0.0) {
            return self.reference.react(vessel, dt);
        }
        let n_species = self.species.len();
        let mut y = [0.0f64; FUSED_SPECIES];
        let y = &mut y[..n_species];
        // Where each species sits in the vessel, so the amounts are written back without a
        // second search (as `set_amount` would find them: the first portion of the species).
        let mut slots = [usize::MAX; FUSED_SPECIES];
        let mut total = 0.0;
        let portions = vessel.portions();
        for ((c, slot), material) in y.iter_mut().zip(&mut slots).zip(&self.species) {
            if let Some(idx) = portions.iter().position(|p| p.material.same_species(material)) {
                (*c, *slot) = (portions[idx].mol, idx);
            }
            total += *c;
        }
        if total < 1e-12 || dt == 0.0 {
            return Ok(IntegrationStats::default());
        }
        let volume = vessel.filled_volume();
        if volume.is_nan() || volume <= 0.0 {
            return Ok(IntegrationStats::default());
        }
        y.iter_mut().for_each(|x| *x /= volume);
        let temperature = vessel.temperature.to_bits();
        if cache.temperature != Some(temperature) {
            self.rate_constants_into(vessel.temperature, &mut cache.k);
            cache.temperature = Some(temperature);
        }
        let stats = self.integrate(&cache.k[..self.pre_exponential.len()], y, dt)?;
        for ((material, c), slot) in self.species.iter().zip(y.iter()).zip(slots) {
            let amount = c * volume;
            let amount = if amount > self.reference.threshold { amount } else { 0.0 };
            if slot == usize::MAX {
                // Absent before, so `set_amount` would find no portion either: it adds one
                // only for a positive amount.
                if amount > 0.0 {
                    vessel.set_amount(material, amount);
                }
            } else {
                vessel.portions_mut()[slot].mol = amount;
            }
        }
        vessel.validate_solvents();
        vessel.validate_solutes();
        Ok(stats)
    }

    /// k_r = A_r·exp(−E_a,r/(R·T)) (eq. 8.7) as [`Reactor`] computes them, with one `exp` per
    /// distinct E_a (the `precipitation` set has one).
    fn rate_constants_into(&self, temperature: f64, k: &mut [f64; FUSED_SPECIES]) {
        let mut boltzmann = [0.0f64; FUSED_SPECIES];
        for r in 0..self.pre_exponential.len() {
            let source = self.same_activation[r];
            if source == r {
                boltzmann[r] = (-self.activation_energy[r] / (crate::reaction::GAS_CONSTANT * temperature)).exp();
            } else {
                boltzmann[r] = boltzmann[source];
            }
            k[r] = self.pre_exponential[r] * boltzmann[r];
        }
    }

    /// [`AdaptiveEuler::integrate`] with the rate law inlined. Kept out of line: inlined into
    /// the caller, its sub-step loops were compiled a few instructions longer.
    #[inline(never)]
    fn integrate(&self, k: &[f64], y: &mut [f64], duration: f64) -> Result<IntegrationStats> {
        if let Some(bi) = &self.bimolecular {
            if let Some(ex) = &self.extent
                && let Some(stats) = self.integrate_extent(bi, ex, k, y, duration)
            {
                return Ok(stats);
            }
            return self.integrate_bimolecular(bi, k, y, duration);
        }
        let ddt = duration / self.euler.steps.max(1) as f64;
        let mut left = duration;
        let mut factor = 1.0f64;
        let mut d = [0.0f64; FUSED_SPECIES];
        let d = &mut d[..y.len()];
        let mut stats = IntegrationStats::default();
        // Species no reaction changes keep their (clipped) value: clip them once, and run the
        // per-sub-step updates (which add exactly 0 to them in the reference) over the others.
        let changing = &self.changing;
        y.iter_mut().for_each(|c| *c = c.max(0.0));
        while left > 0.0 {
            if stats.accepted >= self.euler.max_iterations {
                return Err(Error::Integration(format!("adaptive Euler exceeded {} sub-steps", self.euler.max_iterations)));
            }
            for &i in changing {
                y[i] = y[i].max(0.0);
                d[i] = 0.0;
            }
            for ((kr, factors), changes) in k.iter().zip(&self.factors).zip(&self.changes) {
                let mut r = *kr;
                for &(j, order) in factors {
                    let c = y[j];
                    r *= if order == 1.0 {
                        c
                    } else if order == 2.0 {
                        c * c
                    } else {
                        c.powf(order)
                    };
                }
                for &(i, coeff) in changes {
                    d[i] += coeff * r;
                }
            }
            stats.evaluations += 1;
            for &i in changing {
                d[i] *= ddt;
            }
            let ratio = changing.iter().map(|&i| -d[i] / (y[i] + 1e-6)).fold(f64::NEG_INFINITY, f64::max);
            while ratio * factor < 5e-4 && factor < 10.0 {
                factor *= 2.0;
            }
            while ratio * factor > 0.1 {
                factor *= 0.5;
            }
            if factor * ddt >= left {
                factor = left / ddt;
                left = 0.0;
            }
            left -= factor * ddt;
            for &i in changing {
                y[i] += d[i] * factor;
            }
            stats.accepted += 1;
        }
        Ok(stats)
    }
}

impl EulerReactor {
    /// [`EulerReactor::integrate`] for a [`Bimolecular`] set: the same operations in the same
    /// order on fixed-size arrays, so the loop is unrolled and its values stay in registers.
    /// Adding a zero coefficient's 0·r changes nothing but the sign of a zero, which no
    /// comparison and no result sees (amounts below the threshold become +0).
    fn integrate_bimolecular<const R: usize, const S: usize>(&self, bi: &Bimolecular<R, S>, k: &[f64], y: &mut [f64], duration: f64) -> Result<IntegrationStats> {
        let ddt = duration / self.euler.steps.max(1) as f64;
        let mut left = duration;
        let mut factor = 1.0f64;
        let mut stats = IntegrationStats::default();
        y.iter_mut().for_each(|c| *c = c.max(0.0));
        let mut vals = [0.0f64; FUSED_SPECIES];
        for (s, &i) in self.changing.iter().enumerate() {
            vals[s] = y[i];
        }
        for (s, &i) in bi.constants.iter().enumerate() {
            vals[S + s] = y[i];
        }
        let mut kk = [0.0f64; R];
        kk.copy_from_slice(&k[..R]);
        while left > 0.0 {
            if stats.accepted >= self.euler.max_iterations {
                return Err(Error::Integration(format!("adaptive Euler exceeded {} sub-steps", self.euler.max_iterations)));
            }
            let mut d = [0.0f64; S];
            for v in &mut vals[..S] {
                *v = v.max(0.0);
            }
            for r in 0..R {
                let rate = kk[r] * vals[bi.u[r]] * vals[bi.v[r]];
                for (ds, c) in d.iter_mut().zip(&bi.coeff[r]) {
                    *ds += c * rate;
                }
            }
            stats.evaluations += 1;
            let mut ratio = f64::NEG_INFINITY;
            for s in 0..S {
                d[s] *= ddt;
                ratio = ratio.max(-d[s] / (vals[s] + 1e-6));
            }
            while ratio * factor < 5e-4 && factor < 10.0 {
                factor *= 2.0;
            }
            while ratio * factor > 0.1 {
                factor *= 0.5;
            }
            if factor * ddt >= left {
                factor = left / ddt;
                left = 0.0;
            }
            left -= factor * ddt;
            for s in 0..S {
                vals[s] += d[s] * factor;
            }
            stats.accepted += 1;
        }
        for (s, &i) in self.changing.iter().enumerate() {
            y[i] = vals[s];
        }
        Ok(stats)
    }
}

impl EulerReactor {
    /// [`EulerReactor::integrate_bimolecular`] for a [`SingleExtent`] set, with the same
    /// results bit for bit (signs of zero aside, which no comparison and no result sees); `None`
    /// when a guard below fails or the sub-step limit is reached, and the caller runs the
    /// unrolled loop instead (`y` is untouched then).
    ///
    /// The shortcuts, each exact:
    /// * Reactions with a constant factor (a solvent) of exactly 0 have rate (k·c_u)·0 = ±0 at
    ///   every sub-step, and adding ±0 to a nonzero sum changes nothing, so they are left out
    ///   (DiT's vessels hold hexane but no water or ether: 2 of the 4 reactions remain). This
    ///   needs every k·c to stay finite (inf·0 is NaN): the largest value met is tracked, and
    ///   the result is discarded unless 2R·k_max·peak² is finite, which also keeps every sum
    ///   finite (a NaN would order differently in the ratio's maximum).
    /// * The changes are Δc_0 = Δξ and Δc_s = −Δξ with Δξ = ddt·Σ_r a_r·rate_r computed once
    ///   (negation is exact), and the step-size ratio max_s(−Δc_s/(c_s + 1e−6)) is
    ///   |Δξ|/(min_{s∈P} c_s + 1e−6) over the species P that decrease: division and addition
    ///   are monotone in the denominator, and the other terms are ≤ 0, which no comparison of
    ///   the control tells from 0 (the ratio is only compared, times a positive factor, with
    ///   5e−4 and 0.1). One division per sub-step instead of three.
    /// * a_r = ±1 is folded into the rate constant, and Δξ·factor is Σ·(ddt·factor) while the
    ///   factor is a power of two (see [`EulerReactor::run_extent`]).
    /// * Once Σ = 0 the amounts stay where they are (c ± 0 = c, the clip is idempotent), so the
    ///   remaining sub-steps only advance the time and the factor, with ratio 0.
    fn integrate_extent<const R: usize, const S: usize>(
        &self,
        bi: &Bimolecular<R, S>,
        ex: &SingleExtent<R, S>,
        k: &[f64],
        y: &mut [f64],
        duration: f64,
    ) -> Option<IntegrationStats> {
        // Value slots as in `Bimolecular`: the changing species, then the constant ones.
        let mut values = [0.0f64; FUSED_SPECIES];
        for (s, &i) in self.changing.iter().chain(&bi.constants).enumerate() {
            values[s] = y[i].max(0.0);
        }
        let n_values = S + bi.constants.len();
        let peak = values[..n_values].iter().copied().fold(0.0f64, f64::max);
        let mut live = Live { terms: [(0, 0, 0.0, 0.0); R], len: 0 };
        // With a_r = ±1 the sign goes into the rate constant: (a·k·c_u)·c_v = a·((k·c_u)·c_v)
        // exactly, one multiplication less per sub-step.
        let unit = ex.coeff.iter().all(|a| a.abs() == 1.0);
        for r in 0..R {
            if !k[r].is_finite() {
                return None;
            }
            let dead = (bi.u[r] >= S && values[bi.u[r]] == 0.0) || (bi.v[r] >= S && values[bi.v[r]] == 0.0);
            if !dead {
                let (rate_constant, coeff) = if unit { (ex.coeff[r] * k[r], 1.0) } else { (k[r], ex.coeff[r]) };
                live.terms[live.len] = (bi.u[r], bi.v[r], rate_constant, coeff);
                live.len += 1;
            }
        }
        let start = ExtentRun { stats: IntegrationStats::default(), changing: std::array::from_fn(|s| values[s]), peak };
        let (live, values) = (&live, &values);
        let pair = if unit { DissolutionPair::find(live, values, &start.changing) } else { None };
        let run = match (pair, live.len, unit) {
            (Some(p), ..) => match (p.constant_first, p.equal_ions) {
                (false, true) => self.run_pair::<false, true, S>(&p, start, duration),
                (true, true) => self.run_pair::<true, true, S>(&p, start, duration),
                (false, false) => self.run_pair::<false, false, S>(&p, start, duration),
                (true, false) => self.run_pair::<true, false, S>(&p, start, duration),
            },
            (None, 0, _) => self.run_extent::<0, true, R, S>(live, values, start, duration),
            (None, 1, true) => self.run_extent::<1, true, R, S>(live, values, start, duration),
            (None, 2, true) => self.run_extent::<2, true, R, S>(live, values, start, duration),
            (None, 3, true) => self.run_extent::<3, true, R, S>(live, values, start, duration),
            (None, _, true) => self.run_extent::<R, true, R, S>(live, values, start, duration),
            (None, 1, false) => self.run_extent::<1, false, R, S>(live, values, start, duration),
            (None, 2, false) => self.run_extent::<2, false, R, S>(live, values, start, duration),
            (None, 3, false) => self.run_extent::<3, false, R, S>(live, values, start, duration),
            (None, _, false) => self.run_extent::<R, false, R, S>(live, values, start, duration),
        }?;
        // Every rate is at most k_max·peak² and every sum at most R times that (to rounding):
        // when that bound is finite, no sum was inf or NaN and no left-out rate was anything
        // but ±0.
        let k_max = k[..R].iter().fold(0.0f64, |m, k| m.max(k.abs()));
        let bound = 2.0 * R as f64 * k_max * run.peak * run.peak;
        if !(bound.is_finite() && run.changing.iter().all(|v| v.is_finite())) {
            return None;
        }
        y.iter_mut().for_each(|c| *c = c.max(0.0));
        for (&i, c) in self.changing.iter().zip(run.changing) {
            y[i] = c;
        }
        Some(run.stats)
    }

    /// The sub-steps of [`EulerReactor::integrate_extent`] with the first `L` reactions of
    /// `live` (times their coefficients unless `UNIT`), in [`AdaptiveEuler::integrate`]'s order of
    /// operations. The changing species stay in registers: the factors are picked by slot.
    #[inline(always)]
    fn run_extent<const L: usize, const UNIT: bool, const R: usize, const S: usize>(
        &self,
        live: &Live<R>,
        values: &[f64; FUSED_SPECIES],
        start: ExtentRun<S>,
        duration: f64,
    ) -> Option<ExtentRun<S>> {
        let ddt = duration / self.euler.steps.max(1) as f64;
        let mut left = duration;
        let mut factor = 1.0f64;
        let ExtentRun { mut stats, changing: mut c, mut peak } = start;
        while left > 0.0 {
            if stats.accepted >= self.euler.max_iterations {
                // The unrolled loop reports it (or, after a non-finite sum, whatever it does).
                return None;
            }
            for x in &mut c {
                *x = x.max(0.0);
                peak = if *x > peak { *x } else { peak };
            }
            // Σ_r a_r·rate_r over the live reactions, in reaction order.
            let mut sum = 0.0f64;
            for (l, &(u, v, rate_constant, coeff)) in live.terms[..L].iter().enumerate() {
                let rate = rate_constant * pick(u, &c, values) * pick(v, &c, values);
                let term = if UNIT { rate } else { coeff * rate };
                sum = if l == 0 { term } else { sum + term };
            }
            if sum == 0.0 {
                stats = self.finish_at_rest(factor, left, ddt, stats)?;
                break;
            }
            let step = sum * ddt;
            // Species that decrease: the first when Δξ < 0, the others when Δξ > 0 (a NaN
            // is caught by `finite`, so plain comparisons do for the minimum).
            let mut low = c[0];
            if step > 0.0 {
                low = c[1];
                for &x in &c[2..] {
                    low = if x < low { x } else { low };
                }
            }
            let change = advance(sum, step, low, &mut factor, &mut left, ddt)?;
            c[0] += change;
            for x in &mut c[1..] {
                *x -= change;
            }
            stats.accepted += 1;
            stats.evaluations += 1;
        }
        Some(ExtentRun { stats, changing: c, peak })
    }

    /// The remaining sub-steps once the amounts are at rest (ratio 0), from the current one;
    /// `None` past the sub-step limit.
    fn finish_at_rest(&self, mut factor: f64, mut left: f64, ddt: f64, mut stats: IntegrationStats) -> Option<IntegrationStats> {
        if factor.is_nan() || factor <= 0.0 {
            return None;
        }
        loop {
            while factor < 10.0 {
                factor *= 2.0;
            }
            if factor * ddt >= left {
                factor = left / ddt;
                left = 0.0;
            }
            left -= factor * ddt;
            stats.accepted += 1;
            stats.evaluations += 1;
            if left <= 0.0 || left.is_nan() {
                return Some(stats);
            }
            if stats.accepted >= self.euler.max_iterations {
                return None;
            }
        }
    }
}

impl EulerReactor {
    /// [`EulerReactor::run_extent`] for the [`DissolutionPair`] shape (two live reactions, all
    /// a_r = ±1): the same operations in the same order on named values instead of slots picked
    /// per factor, and with equal ions (`EQUAL`: the two decreasing species' values have the same
    /// bits, as NaCl's own Na and Cl do) one of them carried for both, since every operation
    /// applies to both alike. `CONSTANT_FIRST`: the dissolution's rate is (k·solvent)·c_0, whose
    /// first product is the same every sub-step; otherwise (k·c_0)·solvent. The sum of the two
    /// rates is the same in either order (IEEE addition is commutative), so the reaction order
    /// does not matter.
    #[inline(always)]
    fn run_pair<const CONSTANT_FIRST: bool, const EQUAL: bool, const S: usize>(
        &self,
        pair: &DissolutionPair,
        start: ExtentRun<S>,
        duration: f64,
    ) -> Option<ExtentRun<S>> {
        let ddt = duration / self.euler.steps.max(1) as f64;
        let mut left = duration;
        let mut factor = 1.0f64;
        let ExtentRun { mut stats, changing: mut c, mut peak } = start;
        let (k_dissolve, solvent, k_precipitate) = (pair.k_dissolve, pair.solvent, pair.k_precipitate);
        let k_solvent = k_dissolve * solvent;
        let (mut x0, mut x1, mut x2) = (c[0], c[1], c[2]);
        while left > 0.0 {
            if stats.accepted >= self.euler.max_iterations {
                return None;
            }
            x0 = x0.max(0.0);
            peak = if x0 > peak { x0 } else { peak };
            x1 = x1.max(0.0);
            peak = if x1 > peak { x1 } else { peak };
            if !EQUAL {
                x2 = x2.max(0.0);
                peak = if x2 > peak { x2 } else { peak };
            }
            let dissolve = if CONSTANT_FIRST { k_solvent * x0 } else { k_dissolve * x0 * solvent };
            let precipitate = if EQUAL { k_precipitate * x1 * x1 } else { k_precipitate * x1 * x2 };
            let sum = dissolve + precipitate;
            if sum == 0.0 {
                stats = self.finish_at_rest(factor, left, ddt, stats)?;
                break;
            }
            let step = sum * ddt;
            let low = if step > 0.0 {
                if !EQUAL && x2 < x1 { x2 } else { x1 }
            } else {
                x0
            };
            let change = advance(sum, step, low, &mut factor, &mut left, ddt)?;
            x0 += change;
            x1 -= change;
            if !EQUAL {
                x2 -= change;
            }
            stats.accepted += 1;
            stats.evaluations += 1;
        }
        (c[0], c[1], c[2]) = (x0, x1, if EQUAL { x1 } else { x2 });
        Some(ExtentRun { stats, changing: c, peak })
    }
}

/// One sub-step's control of [`AdaptiveEuler::integrate`] from the extent's change `step` = Σ·ddt
/// and the smallest decreasing value `low`: the factor doubled or halved against the ratio
/// |step|/(low + 1e−6), the last sub-step cut to the time left; returns the change of the
/// first species, `None` when the factor fell to 0.
#[inline(always)]
fn advance(sum: f64, step: f64, low: f64, factor: &mut f64, left: &mut f64, ddt: f64) -> Option<f64> {
    let ratio = step.abs() / (low + 1e-6);
    while ratio * *factor < 5e-4 && *factor < 10.0 {
        *factor *= 2.0;
    }
    while ratio * *factor > 0.1 {
        *factor *= 0.5;
    }
    if *factor == 0.0 {
        // An infinite ratio halved the factor to 0: time no longer advances (the reference
        // runs into its sub-step limit, or hangs once at rest).
        return None;
    }
    let last = *factor * ddt >= *left;
    if last {
        *factor = *left / ddt;
        *left = 0.0;
    }
    *left -= *factor * ddt;
    // (Σ·ddt)·factor is Σ·(ddt·factor) when factor is a power of two and every value stays in
    // the normal range (scaling by 2^e commutes with rounding there); ddt·factor does not wait
    // for Σ. The last sub-step's factor left/ddt is not a power of two.
    let magnitude = step.abs();
    Some(if !last && (2f64.powi(-900)..2f64.powi(1000)).contains(&magnitude) && *factor >= 2f64.powi(-100) {
        sum * (ddt * *factor)
    } else {
        step * *factor
    })
}

/// A [`SingleExtent`] step of three changing species with two live reactions, a dissolution
/// A → B + C whose rate is k·c_A·c_solvent and a precipitation B + C → A whose rate is
/// k·c_B·c_C, both with a_r = ±1 folded into k (the `precipitation` set in a vessel with one
/// solvent, DiT's hexane): the shape [`EulerReactor::run_pair`] runs.
struct DissolutionPair {
    k_dissolve: f64,
    solvent: f64,
    k_precipitate: f64,
    /// The dissolution's rate law lists the solvent before A.
    constant_first: bool,
    /// B and C have the same bits.
    equal_ions: bool,
}

impl DissolutionPair {
    fn find<const R: usize, const S: usize>(live: &Live<R>, values: &[f64; FUSED_SPECIES], changing: &[f64; S]) -> Option<DissolutionPair> {
        if S != 3 || live.len != 2 {
            return None;
        }
        // Value slots follow the species order, so a law over B and C reads (k·c_B)·c_C.
        let is_ions = |u: usize, v: usize| u == 1 && v == 2;
        let is_dissolution = |u: usize, v: usize| (u == 0 && v >= S) || (u >= S && v == 0);
        let (a, b) = (live.terms[0], live.terms[1]);
        let (dissolve, ions) = if is_dissolution(a.0, a.1) && is_ions(b.0, b.1) {
            (a, b)
        } else if is_dissolution(b.0, b.1) && is_ions(a.0, a.1) {
            (b, a)
        } else {
            return None;
        };
        let constant_first = dissolve.0 >= S;
        Some(DissolutionPair {
            k_dissolve: dissolve.2,
            solvent: values[if constant_first { dissolve.0 } else { dissolve.1 }],
            k_precipitate: ions.2,
            constant_first,
            equal_ions: changing[1].to_bits() == changing[2].to_bits(),
        })
    }
}

/// The reactions of a [`SingleExtent`] step whose rates are not identically 0: value slots of
/// the two factors, rate constant (times a_r when all a_r are ±1) and a_r; the first `len`.
struct Live<const R: usize> {
    terms: [(usize, usize, f64, f64); R],
    len: usize,
}

/// The changing species and counts of a [`SingleExtent`] step, with the largest value met.
struct ExtentRun<const S: usize> {
    stats: IntegrationStats,
    changing: [f64; S],
    peak: f64,
}

/// Value slot `slot`: a changing species (kept in registers: compared with each constant index)
/// or a constant one.
#[inline(always)]
fn pick<const S: usize>(slot: usize, changing: &[f64; S], values: &[f64; FUSED_SPECIES]) -> f64 {
    let mut x = values[slot];
    for (s, c) in changing.iter().enumerate() {
        if slot == s {
            x = *c;
        }
    }
    x
}

/// Configuration of the distillation bench.
#[derive(Debug, Clone, PartialEq)]
pub struct DistillConfig {
    /// Data set; [`DataSet::ChemGymRL`] keeps the original's initial-reward bug (computed before
    /// the salt's first dissolution step, docs/chemgymrl-reference.md §10 item 9), [`DataSet::Corrected`] lets the starting
    /// vessel reach dissolution equilibrium (one reaction step) before the initial reward.
    pub data_set: DataSet,
    /// Fix the target instead of drawing it at reset.
    pub target: Option<String>,
    /// Fix whether the second material (NaCl, or dodecane for the NaCl target) is added,
    /// instead of the original's coin (still drawn, so seeds keep their targets).
    pub second_material: Option<bool>,
}

impl DistillConfig {
    /// Defaults for `data_set`.
    #[must_use]
    pub fn new(data_set: DataSet) -> DistillConfig {
        DistillConfig { data_set, target: None, second_material: None }
    }
}

/// `GenWurtzDistill-v2`.
///
/// # Arguments
///
/// | Name | Default | Purpose | Range |
/// |---|---|---|---|
/// | `data` | `chemgymrl` | data set and bug fidelity | `chemgymrl`, `corrected` |
/// | `target` | drawn | fix the target | a target name |
///
/// # Observation
/// Per vessel (boil vessel, Beaker 1, Beaker 2): layer image (100), PVT (3), target one-hot (7):
/// Box(0, 1, (330,)).
///
/// # Action
/// Discrete(31): 0-9 heat contact of the boil vessel with the reservoirs of [`DISTILL_HEAT`]
/// (vapour into Beaker 1); 10-19 pour `k/9` L boil vessel → Beaker 1; 20-29 pour Beaker 1 →
/// Beaker 2; 30 end.
///
/// # Version History
/// - v2: port of ChemGymRL@ab8227b (its registered TimeLimit of 100 is never reached: episodes
///   last at most 50 steps).
#[derive(Debug, Clone)]
pub struct DistillBench {
    config: DistillConfig,
    catalog: Arc<Catalog>,
    reactor: EulerReactor,
    vessels: Vec<LayeredVessel>,
    targets: Vec<String>,
    target: usize,
    clock: EpisodeClock,
    target_rng: LegacyRng,
    layer_rng: LegacyRng,
    obs_space: Space,
    act_space: Space,
    kernels: Kernels,
    /// The starting vessels per (target, second material), built once ([`DistillBench::build`]
    /// is deterministic); resets copy them into the current vessels' allocations.
    templates: Vec<Option<ResetTemplate>>,
    /// Per vessel, the salt reactions' rate constants at its last temperature.
    rate_caches: Vec<RateCache>,
}

/// What discrete action `a` of GenWurtzDistill-v2 does, as (event, amount) in the terms of
/// thesis figure 6.4: DV the distillation (boil) vessel, B1 and B2 the beakers; heat contact with a reservoir
/// below room temperature (297 K) is `cool`, above it `heat`. `None` outside Discrete(31). For
/// plots and logs.
#[must_use]
pub fn distill_action_label(a: usize) -> Option<(String, String)> {
    Some(match a {
        0..=9 => {
            let (tf, _) = DISTILL_HEAT[a];
            (if tf < 297.0 { "cool DV" } else { "heat DV" }.to_owned(), format!("{tf} K"))
        }
        10..=19 => ("pour DV→B1".to_owned(), format!("{:.2} L", (a - 10) as f64 / 9.0)),
        20..=29 => ("pour B1→B2".to_owned(), format!("{:.2} L", (a - 20) as f64 / 9.0)),
        30 => ("end".to_owned(), String::new()),
        _ => return None,
    })
}

impl DistillBench {
    /// A new bench (not yet reset).
    pub fn new(config: &DistillConfig) -> Result<DistillBench> {
        let catalog = shared_catalog(config.data_set)?;
        let targets: Vec<String> = TARGETS.iter().map(|s| (*s).to_owned()).collect();
        if let Some(t) = &config.target
            && !targets.contains(t)
        {
            return Err(Error::Config(format!("unknown target `{t}` of GenWurtzDistill-v2; known: {}", targets.join(", "))));
        }
        let set = catalog.reaction_set("precipitation")?.clone();
        let reactor = EulerReactor::new(set);
        let obs_space = Space::uniform_box(3 * (100 + 3 + targets.len()), 0.0, 1.0)?;
        let mut bench = DistillBench {
            config: config.clone(),
            catalog,
            reactor,
            vessels: Vec::new(),
            targets,
            target: 0,
            clock: EpisodeClock::new(50),
            target_rng: LegacyRng::new(0),
            layer_rng: LegacyRng::new(5489),
            obs_space,
            act_space: Space::Discrete { n: 31 },
            kernels: Kernels::Fast,
            templates: Vec::new(),
            rate_caches: Vec::new(),
        };
        bench.templates.resize(2 * bench.targets.len(), None);
        bench.reset_state(Some(0))?;
        bench.clock.started = false;
        Ok(bench)
    }

    /// The vessels: boil vessel, Beaker 1 (receiver), Beaker 2 (storage).
    #[must_use]
    pub fn vessels(&self) -> &[LayeredVessel] {
        &self.vessels
    }

    /// The current target.
    #[must_use]
    pub fn target(&self) -> &str {
        &self.targets[self.target]
    }

    /// Switches between the fast kernels and the plain reference ones (same trajectories; for
    /// benchmarks and tests).
    pub fn set_kernels(&mut self, kernels: Kernels) {
        self.kernels = kernels;
    }

    /// Whether Na, Cl or NaCl (more than 1e-3 mol) is in any vessel.
    #[must_use]
    pub fn has_salt(&self) -> bool {
        self.vessels.iter().any(|v| ["Na", "Cl", "NaCl"].iter().any(|m| v.vessel.mol(m) > 1e-3))
    }

    fn fresh(&self, label: &str) -> Vessel {
        let mut v = Vessel::new(label, 1.0);
        v.quirks.pour_reverts_to_class = self.config.data_set == DataSet::ChemGymRL;
        v
    }

    pub(crate) fn build(&self, target: &str, second: bool) -> Result<Vessel> {
        let cat = &self.catalog;
        let mut bv = self.fresh("boil_vessel");
        bv.add(cat.material("C6H14")?, 4.0)?;
        let class = cat.material(target)?.clone();
        let mut m = class.as_ref().clone();
        if target != "NaCl" {
            m.solute = true;
            m.phase = Phase::Liquid;
        }
        bv.add_instance(m, class, 1.0)?;
        if second {
            let other = if target == "NaCl" { "dodecane" } else { "NaCl" };
            bv.add(cat.material(other)?, 1.0)?;
        }
        bv.default_dt = 0.01;
        Ok(bv)
    }

    fn react_all(&mut self) -> Result<()> {
        if self.rate_caches.len() != self.vessels.len() {
            self.rate_caches.resize(self.vessels.len(), RateCache::default());
        }
        for (v, cache) in self.vessels.iter_mut().zip(&mut self.rate_caches) {
            let dt = v.vessel.default_dt;
            match self.kernels {
                Kernels::Fast => self.reactor.react_cached(&mut v.vessel, dt, cache)?,
                Kernels::Reference => self.reactor.reference.react(&mut v.vessel, dt)?,
            };
        }
        Ok(())
    }

    fn begin(&mut self) -> Result<()> {
        if self.config.data_set != DataSet::ChemGymRL {
            self.react_all()?;
        }
        self.clock.begin(self.reward_value());
        Ok(())
    }

    /// Resets with `seed`: target and second-material coin from `np.random.seed(seed)`'s stream,
    /// layer image stream seeded with the same seed (`None` continues both).
    pub fn reset_state(&mut self, seed: Option<u64>) -> Result<()> {
        self.reset_from(seed, false)
    }

    /// [`DistillBench::reset_state`], then, when `observed`, the first observation's images
    /// drawn from the template's vessels as that observation finds them (see
    /// [`ResetTemplate`]): the same vessels, reward, images and draws, without the mixes and
    /// the corrected data's first reaction step.
    fn reset_from(&mut self, seed: Option<u64>, observed: bool) -> Result<()> {
        if let Some(s) = seed {
            self.target_rng.reseed_pair(&mut self.layer_rng, s);
        }
        let drawn = self.target_rng.choice(self.targets.len());
        self.target = match &self.config.target {
            Some(t) => self.targets.iter().position(|x| x == t).unwrap_or(drawn),
            None => drawn,
        };
        let coin = self.target_rng.choice(2) == 1;
        let second = self.config.second_material.unwrap_or(coin);
        let slot = 2 * self.target + usize::from(second);
        if self.templates[slot].is_none() {
            let template = self.template(second)?;
            self.templates[slot] = Some(template);
        }
        let Some(template) = &self.templates[slot] else {
            return Err(Error::Config("reset template missing".to_owned()));
        };
        if observed {
            self.vessels.clone_from(&template.observed);
            for &v in &template.draws {
                self.vessels[v].layers.refresh_image(&mut self.layer_rng);
            }
            self.clock.begin(template.reward);
            return Ok(());
        }
        self.vessels.clone_from(&template.vessels);
        self.begin()
    }

    /// Builds the current target's [`ResetTemplate`] (its vessels after `begin` are left in
    /// `vessels`).
    fn template(&mut self, second: bool) -> Result<ResetTemplate> {
        let bv = self.build(&self.targets[self.target], second)?;
        let mut vessels = vec![LayeredVessel::new(bv), LayeredVessel::new(self.fresh("Beaker 1")), LayeredVessel::new(self.fresh("Beaker 2"))];
        for vessel in &mut vessels {
            // `reset_state` + `observe` draw their first images from these states (the
            // `chemgymrl` data: no reaction step first).
            vessel.prepare_first_image()?;
        }
        self.vessels.clone_from(&vessels);
        self.begin()?;
        let observed = self.vessels.clone();
        let reward = self.reward_value();
        ResetTemplate::new(vessels, observed, 3, reward)
    }

    /// Starts an episode from a given boil vessel (the lab's hand-over, unchanged); Beakers are
    /// fresh.
    pub fn reset_with(&mut self, input: LayeredVessel, target: &str, seed: Option<u64>) -> Result<()> {
        self.target = self.targets.iter().position(|x| x == target).ok_or_else(|| Error::Config(format!("unknown target `{target}` of GenWurtzDistill-v2")))?;
        if let Some(s) = seed {
            self.layer_rng.reseed(s);
        }
        self.vessels = vec![input, LayeredVessel::new(self.fresh("Beaker 1")), LayeredVessel::new(self.fresh("Beaker 2"))];
        self.begin()
    }

    /// Writes the observation.
    pub fn observe(&mut self, obs: &mut [f32]) -> Result<()> {
        let width = 103 + self.targets.len();
        for v in 0..3 {
            let image = self.vessels[v].observe_with(&mut self.layer_rng, self.kernels)?;
            let out = &mut obs[v * width..(v + 1) * width];
            write_image(&mut out[..100], image);
            out[100..103].copy_from_slice(&Spectrometer.pvt(&self.vessels[v].vessel));
            for (k, o) in out[103..].iter_mut().enumerate() {
                *o = if k == self.target { 1.0 } else { 0.0 };
            }
        }
        Ok(())
    }

    /// R = Σ_v amount²/Σ mol (solvents included; dissolved Na⁺/Cl⁻ pairs count for NaCl).
    #[must_use]
    pub fn reward_value(&self) -> f64 {
        let target = self.target();
        self.vessels
            .iter()
            .map(|lv| {
                let v = &lv.vessel;
                let (dissolved, exclude) = dissolved_amount(v, target);
                let amount = dissolved + v.mol(target);
                let all = v.total_mol() - exclude;
                if all > 0.0 { amount * amount / all } else { 0.0 }
            })
            .sum()
    }


}

impl Env for DistillBench {
    fn observation_space(&self) -> &Space {
        &self.obs_space
    }

    fn action_space(&self) -> &Space {
        &self.act_space
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> gomdp_core::Result<Info> {
        // The reference kernels take the plain way: mix and draw in `observe`.
        self.reset_from(seed, self.kernels == Kernels::Fast)?;
        self.observe(obs)?;
        Ok(Info::new().with("target", InfoValue::Text(self.target().to_owned())).with("salt", InfoValue::Bool(self.has_salt())))
    }

    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> gomdp_core::Result<StepResult> {
        step_discrete(self, action, obs)
    }
}

impl DiscreteBench for DistillBench {
    fn clock(&mut self) -> &mut EpisodeClock {
        &mut self.clock
    }

    fn bench_apply(&mut self, a: usize) -> Result<(bool, f64)> {
        let (src, dt, status, terminal) = match a {
            0..=9 => {
                let (tf, ht) = DISTILL_HEAT[a];
                let (s, d) = pair(&mut self.vessels, 0, 1);
                (0, 0.01, s.vessel.heat_contact(tf, ht, Some(&mut d.vessel))?, false)
            }
            10..=19 => {
                let (s, d) = pair(&mut self.vessels, 0, 1);
                (0, 0.01, s.vessel.pour_by_volume(&mut d.vessel, (a - 10) as f64 / 9.0)?, false)
            }
            20..=29 => {
                let (s, d) = pair(&mut self.vessels, 1, 2);
                (1, 0.01, s.vessel.pour_by_volume(&mut d.vessel, (a - 20) as f64 / 9.0)?, false)
            }
            30 => {
                self.vessels[0].mix_with(0.0, self.kernels)?;
                (0, 0.0, EventStatus::Done, true)
            }
            _ => return Err(Error::InvalidArgument { what: "distillation action", value: a.to_string() }),
        };
        let penalty = if status == EventStatus::Illegal { -0.1 } else { 0.0 };
        settle_working(&mut self.vessels, src, 3, dt, &mut self.layer_rng, self.kernels)?;
        self.react_all()?;
        Ok((terminal, penalty))
    }

    fn bench_reward(&self) -> f64 {
        self.reward_value()
    }

    fn bench_observe(&mut self, obs: &mut [f32]) -> Result<()> {
        self.observe(obs)
    }

    fn bench_final_info(&self, ret: f64) -> Info {
        let target = self.target().to_owned();
        let best = self.vessels.iter().map(|v| v.vessel.mol(&target) / v.vessel.total_mol().max(1e-300)).fold(0.0, f64::max);
        Info::new()
            .with("outcome", InfoValue::Text(if ret > 0.0 { "success" } else { "failure" }.into()))
            .with("target", InfoValue::Text(target))
            .with("best_purity", InfoValue::Float(best))
    }
}

/// The original's `WurtzDistillHeuristic` (docs/chemgymrl-reference.md §6) for levels 2 and 3: level 2 is
/// [9, 9, 9, 9, 30]; level 3 adds a pour of everything into Beaker 2 and a second boil when
/// salt is present.
#[must_use]
pub fn wurtz_distill_heuristic(level: u8, salt: bool) -> Vec<usize> {
    if level == 3 && salt {
        vec![9, 9, 9, 9, 9, 29, 9, 9, 9, 9, 9, 30]
    } else {
        vec![9, 9, 9, 9, 30]
    }
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};

    use super::*;

    #[test]
    fn premixed_resets_equal_a_reset_then_observe() {
        // `reset_into` copies the template as the first observation finds it and draws its
        // images; the plain way resets (the corrected data's first reaction step included) and
        // lets `observe` mix and draw: the same observations, rewards and streams along
        // random episodes after each reset.
        for data in [DataSet::ChemGymRL, DataSet::Corrected] {
            let mut fast = DistillBench::new(&DistillConfig::new(data)).unwrap();
            let mut plain = DistillBench::new(&DistillConfig::new(data)).unwrap();
            let dim = fast.observation_space().flat_dim();
            let (mut o_fast, mut o_plain) = (vec![0.0f32; dim], vec![0.0f32; dim]);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(6);
            for seed in [Some(0), Some(1), None, Some(2), Some(5), None, Some(9)] {
                fast.reset_into(seed, &mut o_fast).unwrap();
                plain.reset_state(seed).unwrap();
                plain.observe(&mut o_plain).unwrap();
                assert_eq!(o_fast, o_plain, "{data:?} seed {seed:?}");
                assert!(fast.vessels() == plain.vessels(), "{data:?} seed {seed:?}");
                for _ in 0..rng.random_range(0..30) {
                    let a = Action::Discrete(rng.random_range(0..31));
                    let (r1, r2) = (fast.step_into(&a, &mut o_fast).unwrap(), plain.step_into(&a, &mut o_plain).unwrap());
                    assert_eq!((r1.reward.to_bits(), r1.terminated), (r2.reward.to_bits(), r2.terminated), "{data:?} seed {seed:?}");
                    assert_eq!(o_fast, o_plain, "{data:?} seed {seed:?}");
                    if r1.terminated || r1.truncated {
                        break;
                    }
                }
            }
        }
    }

    fn same_contents(a: &Vessel, b: &Vessel) -> bool {
        a.portions().len() == b.portions().len()
            && a.portions().iter().zip(b.portions()).all(|(p, q)| p.material.name == q.material.name && p.mol.to_bits() == q.mol.to_bits())
            && a.solute_table() == b.solute_table()
    }

    #[test]
    fn fused_euler_step_equals_the_reactor_bit_for_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for data in [DataSet::ChemGymRL, DataSet::Corrected] {
            let cat = shared_catalog(data).unwrap();
            let fused = EulerReactor::new(cat.reaction_set("precipitation").unwrap().clone());
            // The unrolled two-factor loop is the one under test.
            assert!(fused.bimolecular.is_some());
            let mut stepped = 0;
            for case in 0..400 {
                let mut v = Vessel::new("v", 1.0);
                for name in ["C6H14", "H2O", "diethyl ether", "NaCl", "Na", "Cl", "dodecane"] {
                    if rng.random_bool(0.6) {
                        let mol = if rng.random_bool(0.2) { 10f64.powf(rng.random_range(-14.0..-6.0)) } else { rng.random_range(0.0..4.0) };
                        v.add(cat.material(name).unwrap(), mol).unwrap();
                    }
                }
                v.temperature = rng.random_range(250.0..900.0);
                let dt = if case % 10 == 0 { rng.random_range(0.0..0.1) } else { 0.01 };
                let (mut a, mut b) = (v.clone(), v);
                let sa = fused.react(&mut a, dt).unwrap();
                let sb = fused.reference().react(&mut b, dt).unwrap();
                assert_eq!(sa.accepted, sb.accepted, "case {case}");
                assert!(same_contents(&a, &b), "case {case}: {a:?} vs {b:?}");
                stepped += usize::from(sa.accepted > 100);
            }
            // Salt equilibria take hundreds of sub-steps: the stiff control path is exercised.
            assert!(stepped > 50, "{stepped}");
        }
    }

    #[test]
    fn single_extent_kernel_equals_the_unrolled_loop_or_declines() {
        // The dissociation kernel against the unrolled loop on concentration vectors: every
        // number of live reactions (1 + the solvents present), amounts at rest (no salt or no
        // ions), and amounts so large that k·c overflows, where it must decline.
        let cat = shared_catalog(DataSet::ChemGymRL).unwrap();
        let set = cat.reaction_set("precipitation").unwrap();
        let mut fused = EulerReactor::new(set.clone());
        // Huge amounts shrink the factor to nothing and would run to the 10^7 sub-step limit.
        fused.euler.max_iterations = 100_000;
        let (bi, ex) = (fused.bimolecular.as_ref().unwrap(), fused.extent.as_ref().unwrap());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let (mut by_live, mut at_rest, mut declined) = ([0usize; 5], 0, 0);
        for case in 0..3000 {
            // Species order: NaCl, Na, Cl, H2O, C6H14, diethyl ether.
            let mut y0: Vec<f64> = (0..6)
                .map(|_| match rng.random_range(0..4) {
                    0 => 0.0,
                    1 => 10f64.powf(rng.random_range(-15.0..-5.0)),
                    _ => rng.random_range(0.0..8.0),
                })
                .collect();
            if case % 100 == 0 {
                y0[rng.random_range(0..3)] = 1e303;
            }
            let k = set.rate_constants(rng.random_range(250.0..900.0));
            let dt = if case % 7 == 0 { rng.random_range(0.001..0.05) } else { 0.01 };
            let (mut fast, mut slow) = (y0.clone(), y0.clone());
            let Some(stats) = fused.integrate_extent(bi, ex, &k, &mut fast, dt) else {
                declined += 1;
                assert_eq!(fast, y0, "case {case}: a declined step leaves the input");
                continue;
            };
            let reference = fused.integrate_bimolecular(bi, &k, &mut slow, dt).unwrap();
            assert_eq!(stats, reference, "case {case}");
            // `==` on f64: equal bits, or zeros of either sign.
            assert_eq!(fast, slow, "case {case}: {y0:?}");
            by_live[1 + y0[3..].iter().filter(|c| **c > 0.0).count()] += 1;
            at_rest += usize::from(y0[1] * y0[2] == 0.0 && (y0[0] == 0.0 || y0[3..].iter().all(|c| *c == 0.0)));
        }
        assert!(by_live[1..].iter().all(|n| *n > 30), "{by_live:?}");
        assert!(at_rest > 200, "{at_rest}");
        assert!((25..=30).contains(&declined), "{declined}");
    }

    /// The `precipitation` set with its species reordered as `order` (indices into the
    /// catalog's species), the rate laws and changes permuted alike.
    fn permuted_precipitation(data: DataSet, order: &[usize]) -> Arc<crate::reaction::ReactionSet> {
        let cat = shared_catalog(data).unwrap();
        let mut set = cat.reaction_set("precipitation").unwrap().as_ref().clone();
        set.species = order.iter().map(|&i| set.species[i].clone()).collect();
        set.reactants = order.iter().map(|&i| set.reactants[i].clone()).collect();
        for r in &mut set.reactions {
            r.orders = order.iter().map(|&i| r.orders[i]).collect();
            r.change = order.iter().map(|&i| r.change[i]).collect();
        }
        Arc::new(set)
    }

    #[test]
    fn dissolution_pair_kernel_equals_the_unrolled_loop() {
        // The two-reaction kernel (one solvent present) against the unrolled loop, with Na and
        // Cl equal (one carried for both) and different, in the catalog's species order
        // ((k·c_NaCl)·c_solvent) and with the solvents first ((k·c_solvent)·c_NaCl), and
        // against the plain reactor on vessels of the reordered set.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31);
        let catalog_order = [0, 1, 2, 3, 4, 5];
        let solvents_first = [3, 4, 5, 0, 1, 2];
        for data in [DataSet::ChemGymRL, DataSet::Corrected] {
            for (order, constant_first) in [(catalog_order, false), (solvents_first, true)] {
                let set = permuted_precipitation(data, &order);
                let mut fused = EulerReactor::new(set.clone());
                fused.euler.max_iterations = 100_000;
                let (bi, ex) = (fused.bimolecular.clone().unwrap(), fused.extent.clone().unwrap());
                // Where NaCl, Na, Cl and the solvents sit in the reordered species.
                let at = |catalog: usize| order.iter().position(|&i| i == catalog).unwrap();
                let mut shapes = [0usize; 2];
                for case in 0..3000 {
                    let value = |rng: &mut rand_chacha::ChaCha8Rng| match rng.random_range(0..5) {
                        0 => 0.0,
                        1 => 10f64.powf(rng.random_range(-15.0..-5.0)),
                        _ => rng.random_range(0.0..8.0),
                    };
                    let mut y0 = vec![0.0; 6];
                    y0[at(0)] = value(&mut rng);
                    y0[at(1)] = value(&mut rng);
                    y0[at(2)] = if rng.random_bool(0.5) { y0[at(1)] } else { value(&mut rng) };
                    // Mostly one solvent (the pair's shape), sometimes none or several.
                    let solvents = if rng.random_bool(0.8) { 1 } else { rng.random_range(0..4) };
                    let mut which = [3, 4, 5];
                    which.sort_by_key(|_| rng.random_range(0..100));
                    for &w in &which[..solvents] {
                        y0[at(w)] = rng.random_range(0.01..12.0);
                    }
                    let k = set.rate_constants(rng.random_range(250.0..900.0));
                    let dt = if case % 7 == 0 { rng.random_range(0.001..0.05) } else { 0.01 };
                    let (mut fast, mut slow) = (y0.clone(), y0.clone());
                    let Some(stats) = fused.integrate_extent(&bi, &ex, &k, &mut fast, dt) else {
                        assert_eq!(fast, y0, "case {case}: a declined step leaves the input");
                        continue;
                    };
                    let reference = fused.integrate_bimolecular(&bi, &k, &mut slow, dt).unwrap();
                    assert_eq!(stats, reference, "case {case}");
                    assert_eq!(fast, slow, "case {case}: {y0:?}");
                    if solvents == 1 {
                        shapes[usize::from(y0[at(1)].to_bits() == y0[at(2)].to_bits())] += 1;
                    }
                }
                // Both kinds of ions, each with hundreds of equilibria.
                assert!(shapes.iter().all(|n| *n > 800), "{constant_first}: {shapes:?}");
                // The same on vessels, against the plain reactor.
                let cat = shared_catalog(data).unwrap();
                for case in 0..150 {
                    let mut v = Vessel::new("v", 1.0);
                    let solvent = ["C6H14", "H2O", "diethyl ether"][case % 3];
                    v.add(cat.material(solvent).unwrap(), rng.random_range(0.5..6.0)).unwrap();
                    let salt = rng.random_range(0.0..2.0);
                    v.add(cat.material("NaCl").unwrap(), salt).unwrap();
                    if case % 2 == 0 {
                        let ions = rng.random_range(0.0..1.0);
                        v.add(cat.material("Na").unwrap(), ions).unwrap();
                        v.add(cat.material("Cl").unwrap(), ions).unwrap();
                    }
                    v.temperature = rng.random_range(250.0..900.0);
                    let (mut a, mut b) = (v.clone(), v);
                    for _ in 0..3 {
                        let sa = fused.react(&mut a, 0.01).unwrap();
                        let sb = fused.reference().react(&mut b, 0.01).unwrap();
                        assert_eq!(sa.accepted, sb.accepted, "case {case}");
                        assert!(same_contents(&a, &b), "case {case}: {a:?} vs {b:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn fused_euler_step_equals_the_reactor_along_random_episodes() {
        let mut env = DistillBench::new(&DistillConfig::new(DataSet::ChemGymRL)).unwrap();
        let mut obs = vec![0.0f32; env.observation_space().flat_dim()];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for ep in 0..6 {
            env.reset_into(Some(ep), &mut obs).unwrap();
            for _ in 0..50 {
                for v in env.vessels() {
                    let (mut a, mut b) = (v.vessel.clone(), v.vessel.clone());
                    env.reactor.react(&mut a, 0.01).unwrap();
                    env.reactor.reference().react(&mut b, 0.01).unwrap();
                    assert!(same_contents(&a, &b), "{a:?} vs {b:?}");
                }
                let a = Action::Discrete(rng.random_range(0..31));
                if env.step_into(&a, &mut obs).unwrap().terminated {
                    break;
                }
            }
        }
    }
}
