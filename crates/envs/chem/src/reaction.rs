//! Reaction kinetics: Arrhenius rate constants and rate laws (thesis eqs. 8.6-8.8), integrated
//! over a vessel's reaction step by an [`Integrator`].

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::integrator::{IntegrationStats, Integrator, OdeSystem};
use crate::material::Material;
use crate::vessel::Vessel;

/// The gas constant R in J/(mol K), as in the original.
pub const GAS_CONSTANT: f64 = 8.314462619;

/// One reaction of a set.
#[derive(Debug, Clone, PartialEq)]
pub struct Reaction {
    /// Human-readable equation, e.g. `2 1-chlorohexane + 2 Na -> dodecane + 2 NaCl`.
    pub equation: String,
    /// Pre-exponential factor A (thesis eq. 8.7), in the units that make the rate mol/(L s).
    pub pre_exponential: f64,
    /// Activation energy E_a in J/mol (thesis eq. 8.7).
    pub activation_energy: f64,
    /// Rate-law order of each of the set's reactants (eq. 8.6: rate = k Π c_j^order_j).
    pub orders: Vec<f64>,
    /// Change of each species' concentration per unit rate (dc/dt = Σ_r change·rate_r).
    pub change: Vec<f64>,
}

/// A family of reactions over a fixed list of species (one of the original's reaction files).
#[derive(Debug, Clone, PartialEq)]
pub struct ReactionSet {
    /// Name (`chloro_wurtz`, `fict_react`, ...).
    pub name: String,
    /// One-line description.
    pub description: String,
    /// Rate-law species, in order.
    pub reactants: Vec<String>,
    /// Products.
    pub products: Vec<String>,
    /// Solvents the reactions take place in.
    pub solvents: Vec<String>,
    /// The ODE state's species: reactants, then new products, then new solvents.
    pub species: Vec<Arc<Material>>,
    /// The reactions.
    pub reactions: Vec<Reaction>,
    pub(crate) n_reactants: usize,
}

/// One element's imbalance in one reaction (see [`ReactionSet::atom_imbalances`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Imbalance {
    /// Index of the reaction in the set.
    pub reaction: usize,
    /// Element symbol.
    pub element: String,
    /// Σ change · atoms (0 for a balanced reaction).
    pub excess: f64,
}

impl ReactionSet {
    /// Rate constants k_r = A_r · exp(−E_a,r / (R T)) at temperature `temperature` K (eq. 8.7).
    #[must_use]
    pub fn rate_constants(&self, temperature: f64) -> Vec<f64> {
        self.reactions.iter().map(|r| r.pre_exponential * (-r.activation_energy / (GAS_CONSTANT * temperature)).exp()).collect()
    }

    /// Whether every species has a formula, so atom conservation can be checked.
    #[must_use]
    pub fn has_formulas(&self) -> bool {
        self.species.iter().all(|m| m.formula.is_some())
    }

    /// Elements whose atoms a reaction creates or destroys: Σ_m change_m · atoms_m ≠ 0.
    ///
    /// `None` when a species has no formula (the fictitious reactions).
    #[must_use]
    pub fn atom_imbalances(&self) -> Option<Vec<Imbalance>> {
        if !self.has_formulas() {
            return None;
        }
        let mut elements: Vec<String> = Vec::new();
        for m in &self.species {
            for (symbol, _) in &m.formula.as_ref()?.elements {
                if !elements.contains(symbol) {
                    elements.push(symbol.clone());
                }
            }
        }
        let mut res = Vec::new();
        for (idx, reaction) in self.reactions.iter().enumerate() {
            for element in &elements {
                let excess: f64 = self
                    .species
                    .iter()
                    .zip(&reaction.change)
                    .map(|(m, c)| c * f64::from(m.formula.as_ref().map_or(0, |f| f.count(element))))
                    .sum();
                if excess.abs() > 1e-12 {
                    res.push(Imbalance { reaction: idx, element: element.clone(), excess });
                }
            }
        }
        Some(res)
    }

    /// Mass created per unit rate by each reaction, Σ_m change_m · M_m in g/(L s) per rate;
    /// 0 for reactions whose data conserve mass.
    #[must_use]
    pub fn mass_imbalances(&self) -> Vec<f64> {
        self.reactions.iter().map(|r| self.species.iter().zip(&r.change).map(|(m, c)| c * m.molar_mass).sum()).collect()
    }
}

/// The rate equations of a set at a fixed temperature, as an [`OdeSystem`] over concentrations.
#[derive(Debug, Clone)]
pub struct Kinetics {
    rate_constants: Vec<f64>,
    plan: Arc<RatePlan>,
}

/// Sparse rate-law exponents and concentration changes of each reaction, flattened.
#[derive(Debug)]
struct RatePlan {
    pre_exponential: Vec<f64>,
    activation_energy: Vec<f64>,
    /// `factors[factor_start[r]..factor_start[r + 1]]` are reaction r's (species, order) for
    /// orders that are not small integers.
    factor_start: Vec<usize>,
    factors: Vec<(usize, f64)>,
    /// `unit_factors[unit_start[r]..unit_start[r + 1]]` are reaction r's species with integer
    /// orders 1-4, each repeated `order` times: Π c_j^order_j as plain products.
    unit_start: Vec<usize>,
    unit_factors: Vec<usize>,
    /// Concentration changes by species: `terms[term_start[i]..term_start[i + 1]]` are the
    /// (reaction, coefficient) pairs changing species i, in reaction order.
    term_start: Vec<usize>,
    terms: Vec<(usize, f64)>,
}

impl RatePlan {
    /// Rate of `reaction` with rate constant `k` at concentrations `conc`, negative ones
    /// counted as 0: k Π_j max(c_j, 0)^order_j (eq. 8.6). Integer orders are repeated
    /// multiplications; other orders use `powf`.
    #[inline]
    fn rate(&self, reaction: usize, k: f64, conc: &[f64]) -> f64 {
        let mut r = k;
        for &j in &self.unit_factors[self.unit_start[reaction]..self.unit_start[reaction + 1]] {
            r *= conc[j].max(0.0);
        }
        for &(j, order) in &self.factors[self.factor_start[reaction]..self.factor_start[reaction + 1]] {
            r *= conc[j].max(0.0).powf(order);
        }
        r
    }

    /// k_r = A_r · exp(−E_a,r / (R T)) (eq. 8.7) into `out` (one per reaction).
    fn rate_constants_into(&self, temperature: f64, out: &mut [f64]) {
        for ((k, a), ea) in out.iter_mut().zip(&self.pre_exponential).zip(&self.activation_energy) {
            *k = a * (-ea / (GAS_CONSTANT * temperature)).exp();
        }
    }

    /// dc/dt = Σ_r change_r · rate_r at `y` (negative concentrations count as 0), eq. 8.8.
    ///
    /// The rates go to a stack array first and each dc_i/dt is summed in a register, in
    /// reaction order (the same sum, to the bit, as accumulating reaction by reaction), so the
    /// evaluation stores each result once instead of chaining loads and stores through `dydt`.
    #[inline]
    fn rhs(&self, rate_constants: &[f64], y: &[f64], dydt: &mut [f64]) {
        let mut stack = [0.0f64; STACK_REACTIONS];
        let mut heap = Vec::new();
        let rates: &mut [f64] = if rate_constants.len() <= STACK_REACTIONS {
            &mut stack[..rate_constants.len()]
        } else {
            heap.resize(rate_constants.len(), 0.0);
            &mut heap
        };
        for (idx, (rate, k)) in rates.iter_mut().zip(rate_constants).enumerate() {
            *rate = self.rate(idx, *k, y);
        }
        for (d, range) in dydt.iter_mut().zip(self.term_start.windows(2)) {
            let mut sum = 0.0;
            for &(r, coeff) in &self.terms[range[0]..range[1]] {
                sum += coeff * rates[r];
            }
            *d = sum;
        }
    }
}

/// Species and reaction count up to which a reaction step works on the stack.
const STACK_SPECIES: usize = 32;

/// Reaction count up to which the right-hand side keeps its rates on the stack.
const STACK_REACTIONS: usize = 16;

impl Kinetics {
    /// The rate equations of `set` at `temperature` K.
    #[must_use]
    pub fn new(set: &ReactionSet, temperature: f64) -> Kinetics {
        let mut plan = RatePlan {
            pre_exponential: set.reactions.iter().map(|r| r.pre_exponential).collect(),
            activation_energy: set.reactions.iter().map(|r| r.activation_energy).collect(),
            factor_start: vec![0],
            factors: Vec::new(),
            unit_start: vec![0],
            unit_factors: Vec::new(),
            term_start: vec![0],
            terms: Vec::new(),
        };
        for r in &set.reactions {
            for (species_idx, order) in r.orders.iter().copied().enumerate().filter(|(_, o)| *o != 0.0) {
                if order.fract() == 0.0 && (1.0..=4.0).contains(&order) {
                    plan.unit_factors.extend(std::iter::repeat_n(species_idx, order as usize));
                } else {
                    plan.factors.push((species_idx, order));
                }
            }
            plan.factor_start.push(plan.factors.len());
            plan.unit_start.push(plan.unit_factors.len());
        }
        for species_idx in 0..set.species.len() {
            for (reaction_idx, r) in set.reactions.iter().enumerate() {
                if let Some(coeff) = r.change.get(species_idx).copied().filter(|c| *c != 0.0) {
                    plan.terms.push((reaction_idx, coeff));
                }
            }
            plan.term_start.push(plan.terms.len());
        }
        Kinetics { rate_constants: set.rate_constants(temperature), plan: Arc::new(plan) }
    }

    /// The same rate equations at another temperature (k re-evaluated with eq. 8.7).
    #[must_use]
    pub fn at_temperature(&self, temperature: f64) -> Kinetics {
        let mut rate_constants = vec![0.0; self.plan.pre_exponential.len()];
        self.plan.rate_constants_into(temperature, &mut rate_constants);
        Kinetics { rate_constants, plan: self.plan.clone() }
    }

    /// Rate of each reaction at concentrations `conc` (negative concentrations count as 0,
    /// as in the original): rate_r = k_r Π_j max(c_j, 0)^order_rj (eq. 8.6).
    pub fn rates(&self, conc: &[f64], rates: &mut [f64]) {
        for (idx, (rate, k)) in rates.iter_mut().zip(&self.rate_constants).enumerate() {
            *rate = self.plan.rate(idx, *k, conc);
        }
    }
}

impl OdeSystem for Kinetics {
    fn rhs(&self, y: &[f64], dydt: &mut [f64]) {
        self.plan.rhs(&self.rate_constants, y, dydt);
    }
}

/// [`Kinetics`] with borrowed rate constants: what a reaction step integrates, without
/// allocating.
struct KineticsAt<'a> {
    plan: &'a RatePlan,
    rate_constants: &'a [f64],
}

impl OdeSystem for KineticsAt<'_> {
    fn rhs(&self, y: &[f64], dydt: &mut [f64]) {
        self.plan.rhs(self.rate_constants, y, dydt);
    }
}

/// Runs a reaction set in vessels: the original's `react` event (docs/chemgymrl-reference.md §3).
#[derive(Debug, Clone)]
pub struct Reactor {
    set: Arc<ReactionSet>,
    kinetics: Kinetics,
    integrator: Arc<dyn Integrator>,
    /// Amounts at or below this many mol are set to 0 after each step (the original's 1e-12).
    pub threshold: f64,
}

impl Reactor {
    /// A reactor for `set` using `integrator`.
    #[must_use]
    pub fn new(set: Arc<ReactionSet>, integrator: Arc<dyn Integrator>) -> Reactor {
        Reactor { kinetics: Kinetics::new(&set, 298.15), set, integrator, threshold: 1e-12 }
    }

    /// The reaction set.
    #[must_use]
    pub fn set(&self) -> &Arc<ReactionSet> {
        &self.set
    }

    /// Lets the vessel's contents react for `dt` seconds at the vessel's temperature.
    ///
    /// Concentrations c = n/V use the filled volume V at the start of the step (held constant);
    /// after integrating, n = c·V and amounts ≤ `threshold` become 0, so no amount is ever
    /// negative. Products the vessel lacks are added as fresh class instances.
    pub fn react(&self, vessel: &mut Vessel, dt: f64) -> Result<IntegrationStats> {
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(Error::InvalidArgument { what: "reaction time in s", value: dt.to_string() });
        }
        let species = &self.set.species;
        let plan = &*self.kinetics.plan;
        let n_reactions = plan.pre_exponential.len();
        let mut stack = [0.0f64; 2 * STACK_SPECIES];
        let mut heap = Vec::new();
        let buffer: &mut [f64] = if species.len() <= STACK_SPECIES && n_reactions <= STACK_SPECIES {
            &mut stack[..species.len() + n_reactions]
        } else {
            heap.resize(species.len() + n_reactions, 0.0);
            &mut heap
        };
        let (conc, rate_constants) = buffer.split_at_mut(species.len());
        let mut total = 0.0;
        for (c, material) in conc.iter_mut().zip(species) {
            *c = vessel.mol_of(material);
            total += *c;
        }
        if total < 1e-12 || dt == 0.0 {
            return Ok(IntegrationStats::default());
        }
        let volume = vessel.filled_volume();
        if volume.is_nan() || volume <= 0.0 {
            return Ok(IntegrationStats::default());
        }
        conc.iter_mut().for_each(|x| *x /= volume);
        plan.rate_constants_into(vessel.temperature, rate_constants);
        let stats = self.integrator.integrate(&KineticsAt { plan, rate_constants }, conc, dt)?;
        for (material, c) in species.iter().zip(conc.iter()) {
            let amount = c * volume;
            let amount = if amount > self.threshold { amount } else { 0.0 };
            vessel.set_amount(material, amount);
        }
        vessel.validate_solvents();
        vessel.validate_solutes();
        Ok(stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::{Catalog, DataSet};
    use crate::integrator::{DormandPrince, IntegratorKind, Tolerances};

    #[test]
    fn every_reaction_with_formulas_conserves_atoms() {
        for data in [DataSet::ChemGymRL, DataSet::Corrected] {
            let cat = Catalog::builtin(data).unwrap();
            let mut checked = 0;
            for set in cat.reaction_sets() {
                if let Some(imbalances) = set.atom_imbalances() {
                    assert!(imbalances.is_empty(), "{} {}: {imbalances:?}", data.name(), set.name);
                    checked += 1;
                }
            }
            // chloro_wurtz, precipitation and decomp have formulas; the fictitious sets do not.
            assert_eq!(checked, 3);
        }
    }

    #[test]
    fn wurtz_reactions_conserve_mass_with_the_data_molar_masses() {
        let cat = Catalog::builtin(DataSet::ChemGymRL).unwrap();
        let set = cat.reaction_set("chloro_wurtz").unwrap();
        for excess in set.mass_imbalances() {
            // 2 · 120.62 + 2 · 22.99 = 287.22 = 170.34 + 2 · 58.443 + 0.0 (to the data's rounding).
            assert!(excess.abs() < 0.01, "{excess}");
        }
    }

    #[test]
    fn integrated_wurtz_step_conserves_chlorine_sodium_and_carbon() {
        let cat = Catalog::builtin(DataSet::ChemGymRL).unwrap();
        let set = cat.reaction_set("chloro_wurtz").unwrap().clone();
        for integrator in IntegratorKind::ALL {
            let mut vessel = Vessel::new("rv", 1.0);
            vessel.ignore_layout = true;
            for (name, mol) in [("diethyl ether", 4.0), ("1-chlorohexane", 1.0), ("2-chlorohexane", 0.7), ("3-chlorohexane", 0.4), ("Na", 3.0)] {
                vessel.add(cat.material(name).unwrap(), mol).unwrap();
            }
            let atoms = |v: &Vessel, element: &str| -> f64 {
                v.portions().iter().map(|p| p.mol * f64::from(p.material.formula.as_ref().map_or(0, |f| f.count(element)))).sum()
            };
            let before: Vec<f64> = ["C", "H", "Cl", "Na", "O"].iter().map(|e| atoms(&vessel, e)).collect();
            let reactor = Reactor::new(set.clone(), integrator.build(Tolerances::default()).unwrap());
            for _ in 0..20 {
                reactor.react(&mut vessel, 0.01).unwrap();
            }
            let after: Vec<f64> = ["C", "H", "Cl", "Na", "O"].iter().map(|e| atoms(&vessel, e)).collect();
            for (b, a) in before.iter().zip(&after) {
                assert!((b - a).abs() < 1e-9 * b.max(1.0), "{}: {before:?} -> {after:?}", integrator.name());
            }
            assert!(vessel.mol("dodecane") > 0.0 && vessel.mol("NaCl") > 0.0);
            assert!(vessel.portions().iter().all(|p| p.mol >= 0.0));
        }
    }

    #[test]
    fn the_rate_equations_match_the_rate_law_summed_reaction_by_reaction() {
        // dc/dt from the species-major plan equals Σ_r change_r · rate_r with the rates of
        // eq. 8.6 (computed by `rates`), to the bit, at concentrations with a negative entry.
        let cat = Catalog::builtin(DataSet::ChemGymRL).unwrap();
        for name in ["chloro_wurtz", "fict_react"] {
            let set = cat.reaction_set(name).unwrap();
            let kinetics = Kinetics::new(set, 310.0);
            let n = set.species.len();
            let conc: Vec<f64> = (0..n).map(|i| if i == 1 { -1e-3 } else { 0.1 + 0.05 * i as f64 }).collect();
            let mut rates = vec![0.0; set.reactions.len()];
            kinetics.rates(&conc, &mut rates);
            let mut expect = vec![0.0; n];
            for (reaction, rate) in set.reactions.iter().zip(&rates) {
                for (d, change) in expect.iter_mut().zip(&reaction.change) {
                    if *change != 0.0 {
                        *d += change * rate;
                    }
                }
            }
            let mut got = vec![f64::NAN; n];
            kinetics.rhs(&conc, &mut got);
            assert_eq!(got, expect, "{name}");
            assert!(got.iter().any(|d| *d != 0.0));
        }
    }

    #[test]
    fn dormand_prince_agrees_with_a_tightly_toleranced_run() {
        // Two independent accuracies of the same method: the default tolerance must be within a
        // few rtol of the converged answer.
        let cat = Catalog::builtin(DataSet::ChemGymRL).unwrap();
        let set = cat.reaction_set("fict_react").unwrap().clone();
        let run = |tol: Tolerances| {
            let mut vessel = Vessel::new("rv", 1.0);
            vessel.ignore_layout = true;
            for (name, mol) in [("H2O", 30.0), ("fict_A", 1.0), ("fict_B", 1.0), ("fict_C", 1.0), ("fict_D", 3.0)] {
                vessel.add(cat.material(name).unwrap(), mol).unwrap();
            }
            let reactor = Reactor::new(set.clone(), Arc::new(DormandPrince { tolerances: tol, ..DormandPrince::default() }));
            for _ in 0..20 {
                reactor.react(&mut vessel, 0.01).unwrap();
            }
            vessel.mol("fict_I") + vessel.mol("fict_E")
        };
        let coarse = run(Tolerances::default());
        let fine = run(Tolerances { rtol: 1e-10, atol: 1e-12 });
        assert!((coarse - fine).abs() < 1e-3 * fine.abs().max(1e-3), "{coarse} vs {fine}");
    }

    #[test]
    fn arrhenius_constant_follows_eq_8_7() {
        let cat = Catalog::builtin(DataSet::ChemGymRL).unwrap();
        let set = cat.reaction_set("decomp").unwrap();
        let k = set.rate_constants(300.0)[0];
        assert!((k - (-8.0 / (GAS_CONSTANT * 300.0)).exp()).abs() < 1e-15);
    }
}
