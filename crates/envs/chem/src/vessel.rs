//! Vessels: the containers that hold materials and pass between benches (thesis §6.1.1), with the
//! original's events (pour, drain, heat contact with the boiling cascade; docs/chemgymrl-reference.md §1 and §5c).

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::material::Material;

/// Heat capacity of air per litre of vessel capacity, J/(L K) (the original's constant).
pub const AIR_HEAT_CAPACITY_PER_LITRE: f64 = 1.2292875;

/// Outcome of a vessel event, the original's status codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventStatus {
    /// The event happened (status 0).
    Done,
    /// The event was illegal or lossy (status −1): the receiving vessel overflowed, or an empty
    /// vessel was heated with a reservoir at 373 K or more. Benches with penalties charge −0.1.
    Illegal,
}

/// Behaviours of the original that are bugs but that reproducing its numbers may need.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct VesselQuirks {
    /// When a material is poured into a vessel that lacks it, recreate it from its class
    /// defaults (the original's `ration()`, docs/chemgymrl-reference.md §10 item 5), dropping per-instance properties such as
    /// the polarity 2.0 and charge ±1 of dissolved Na⁺/Cl⁻ but keeping the phase and the
    /// solute/solvent flags ([`Portion::rationed`]). `false` (corrected) keeps everything.
    pub pour_reverts_to_class: bool,
}

/// An amount of one material in a vessel, with its per-instance properties.
#[derive(Debug, PartialEq)]
pub struct Portion {
    /// The instance's properties (identity = `material.name`); shared until changed
    /// (`Arc::make_mut` gives an instance its own copy).
    pub material: Arc<Material>,
    /// Amount in mol.
    pub mol: f64,
    class: Arc<Material>,
}

impl Clone for Portion {
    fn clone(&self) -> Portion {
        Portion { material: Arc::clone(&self.material), mol: self.mol, class: Arc::clone(&self.class) }
    }

    /// Copies `source` into `self`, keeping `self`'s materials where they already share
    /// `source`'s (a reset copying a template over its own last copy): no reference-count
    /// traffic, whose atomic operations wait for every earlier store.
    fn clone_from(&mut self, source: &Portion) {
        share_arc(&mut self.material, &source.material);
        self.mol = source.mol;
        share_arc(&mut self.class, &source.class);
    }
}

impl Vessel {
    /// Makes this vessel's portions share the materials (instances and classes) of `other`'s
    /// portions that are equal to theirs, bit for bit (a bench's reset templates for different
    /// targets, built separately, hold equal solvents and ions: sharing them lets a reset
    /// from one template over another's copy skip their reference counts).
    pub(crate) fn share_equal_materials(&mut self, other: &Vessel) {
        for p in &mut self.contents {
            for q in &other.contents {
                share_if_identical(&mut p.material, &q.material);
                share_if_identical(&mut p.class, &q.class);
            }
        }
    }
}

/// Points `dst` at `src` when both hold the same material, every field equal and printed the
/// same (so −0.0 and 0.0 stay apart).
fn share_if_identical(dst: &mut Arc<Material>, src: &Arc<Material>) {
    if !Arc::ptr_eq(dst, src) && **dst == **src && format!("{dst:?}") == format!("{src:?}") {
        *dst = Arc::clone(src);
    }
}

/// Makes `dst` share `src`'s allocation, touching the reference counts only when it does not.
#[inline]
pub(crate) fn share_arc<T: ?Sized>(dst: &mut Arc<T>, src: &Arc<T>) {
    if !Arc::ptr_eq(dst, src) {
        *dst = Arc::clone(src);
    }
}

impl Portion {
    /// The catalog entry this instance was made from.
    #[must_use]
    pub fn class(&self) -> &Arc<Material> {
        &self.class
    }

    /// Volume of this portion in L.
    #[must_use]
    pub fn litres(&self) -> f64 {
        self.material.litres(self.mol)
    }

    /// The material the original's `ration()` creates when this portion enters a vessel that
    /// lacks it (docs/chemgymrl-reference.md §1 "pour by percent", §10 item 5): a fresh instance of the class that keeps only
    /// the instance's phase and solute/solvent flags; polarity, charge, colour and boiling point
    /// revert to the class's. A dissolved Na⁺ thus stays a liquid solute (0.856 g/cm³, not the
    /// class's solid 0.968) wherever it is poured, drained or boiled to.
    #[must_use]
    pub fn rationed(&self) -> Arc<Material> {
        let (m, class) = (&self.material, &self.class);
        if m.phase == class.phase && m.solute == class.solute && m.solvent == class.solvent {
            return class.clone();
        }
        let mut fresh = class.as_ref().clone();
        fresh.phase = m.phase;
        fresh.solute = m.solute;
        fresh.solvent = m.solvent;
        Arc::new(fresh)
    }
}

/// A vessel: materials with phases, the solute table per solvent, temperature and capacity.
///
/// Temperature in K, volumes in L, amounts in mol. `ignore_layout` vessels (the reaction bench's)
/// keep no solvent/solute bookkeeping, as in the original.
#[derive(Debug, PartialEq)]
pub struct Vessel {
    /// Name shown in observations and reports.
    pub label: String,
    /// Temperature T in K.
    pub temperature: f64,
    /// Capacity in L; filling beyond it overflows.
    pub volume: f64,
    /// Reaction time per bench step in s (the original's `default_dt`).
    pub default_dt: f64,
    /// Skip solvent/solute bookkeeping (reaction-bench vessels).
    pub ignore_layout: bool,
    /// Which of the original's bugs this vessel reproduces.
    pub quirks: VesselQuirks,
    contents: Vec<Portion>,
    solvents: Vec<String>,
    solutes: Vec<(String, Vec<f64>)>,
}

impl Clone for Vessel {
    fn clone(&self) -> Vessel {
        Vessel {
            label: self.label.clone(),
            temperature: self.temperature,
            volume: self.volume,
            default_dt: self.default_dt,
            ignore_layout: self.ignore_layout,
            quirks: self.quirks,
            contents: self.contents.clone(),
            solvents: self.solvents.clone(),
            solutes: self.solutes.clone(),
        }
    }

    /// Copies `source` into `self` reusing `self`'s allocations (benches reset from templates).
    fn clone_from(&mut self, source: &Vessel) {
        self.label.clone_from(&source.label);
        self.temperature = source.temperature;
        self.volume = source.volume;
        self.default_dt = source.default_dt;
        self.ignore_layout = source.ignore_layout;
        self.quirks = source.quirks;
        self.contents.clone_from(&source.contents);
        self.solvents.clone_from(&source.solvents);
        self.solutes.truncate(source.solutes.len());
        let kept = self.solutes.len();
        for (dst, src) in self.solutes.iter_mut().zip(&source.solutes) {
            dst.0.clone_from(&src.0);
            dst.1.clone_from(&src.1);
        }
        self.solutes.extend_from_slice(&source.solutes[kept..]);
    }
}

impl Vessel {
    /// An empty vessel at 297 K with `volume` litres of capacity and a 0.01 s reaction step.
    #[must_use]
    pub fn new(label: &str, volume: f64) -> Vessel {
        Vessel {
            label: label.to_owned(),
            temperature: 297.0,
            volume,
            default_dt: 0.01,
            ignore_layout: false,
            quirks: VesselQuirks::default(),
            contents: Vec::new(),
            solvents: Vec::new(),
            solutes: Vec::new(),
        }
    }

    /// Adds `mol` of a fresh instance of `class` (or more of it, if already present).
    pub fn add(&mut self, class: &Arc<Material>, mol: f64) -> Result<()> {
        self.add_instance(class.as_ref().clone(), class.clone(), mol)
    }

    /// Adds `mol` of a specific instance (e.g. a dissolved ion with its own charge and
    /// polarity) whose catalog entry is `class`.
    pub fn add_instance(&mut self, material: Material, class: Arc<Material>, mol: f64) -> Result<()> {
        if !(mol.is_finite() && mol >= 0.0) {
            return Err(Error::InvalidArgument { what: "amount in mol", value: mol.to_string() });
        }
        if let Some(portion) = self.contents.iter_mut().find(|p| p.material.same_species(&material)) {
            portion.mol += mol;
        } else {
            let material = if material == *class { class.clone() } else { Arc::new(material) };
            self.contents.push(Portion { material, mol, class });
        }
        self.validate_solvents();
        self.validate_solutes();
        Ok(())
    }

    /// All portions, in order of arrival (the original's `material_dict` order).
    #[must_use]
    pub fn portions(&self) -> &[Portion] {
        &self.contents
    }

    /// Mutable access to the portions (for benches that edit instances, e.g. dissolved ions).
    pub fn portions_mut(&mut self) -> &mut [Portion] {
        &mut self.contents
    }

    /// The portion of the material called `name`.
    #[must_use]
    pub fn portion(&self, name: &str) -> Option<&Portion> {
        self.contents.iter().find(|p| p.material.name == name)
    }

    /// Amount of `name` in mol (0 when absent).
    #[must_use]
    pub fn mol(&self, name: &str) -> f64 {
        self.portion(name).map_or(0.0, |p| p.mol)
    }

    /// Amount of `material`'s species in mol (0 when absent); faster than [`Vessel::mol`].
    #[must_use]
    pub fn mol_of(&self, material: &Material) -> f64 {
        self.contents.iter().find(|p| p.material.same_species(material)).map_or(0.0, |p| p.mol)
    }

    /// Total amount of all materials in mol.
    #[must_use]
    pub fn total_mol(&self) -> f64 {
        self.contents.iter().map(|p| p.mol).sum()
    }

    /// Volume occupied by the contents in L: Σ 1e-3 · n · M / ρ.
    #[must_use]
    pub fn filled_volume(&self) -> f64 {
        self.contents.iter().map(Portion::litres).sum()
    }

    /// Heat capacity C in J/K: capacity · 1.2292875 (air) + Σ n · M · c_p (thesis eq. 6.1's C).
    #[must_use]
    pub fn heat_capacity(&self) -> f64 {
        self.volume * AIR_HEAT_CAPACITY_PER_LITRE
            + self.contents.iter().map(|p| p.mol * p.material.molar_mass * p.material.specific_heat).sum::<f64>()
    }

    /// Solvent names, in order of appearance (the solute table's columns).
    #[must_use]
    pub fn solvents(&self) -> &[String] {
        &self.solvents
    }

    /// The solute table: for each solute, mol dissolved in each solvent (column order of
    /// [`Vessel::solvents`]).
    #[must_use]
    pub fn solute_table(&self) -> &[(String, Vec<f64>)] {
        &self.solutes
    }

    /// Mutable solute table, for separation models (mix/settle) that move solutes between
    /// solvents; call [`Vessel::validate_solutes`] afterwards.
    pub fn solute_table_mut(&mut self) -> &mut [(String, Vec<f64>)] {
        &mut self.solutes
    }

    /// mol of `solute` dissolved in `solvent`.
    #[must_use]
    pub fn dissolved(&self, solute: &str, solvent: &str) -> f64 {
        let Some(col) = self.solvents.iter().position(|s| s == solvent) else { return 0.0 };
        self.solutes.iter().find(|(s, _)| s == solute).map_or(0.0, |(_, row)| row[col])
    }

    /// Sets the amount of an existing material, or adds a fresh instance of `class` when the
    /// vessel lacks it and `mol > 0`. Bookkeeping is left to the caller.
    pub(crate) fn set_amount(&mut self, class: &Arc<Material>, mol: f64) {
        if let Some(portion) = self.contents.iter_mut().find(|p| p.material.same_species(class)) {
            portion.mol = mol;
        } else if mol > 0.0 {
            self.contents.push(Portion { material: class.clone(), mol, class: class.clone() });
        }
    }

    /// Rebuilds the solute table's columns when the set of solvents changed (the original's
    /// `validate_solvents`): old values are kept by name, new columns start at 0, and going from
    /// no solvent to some dissolves every solute evenly.
    pub fn validate_solvents(&mut self) {
        if self.ignore_layout {
            return;
        }
        // Unchanged solvents (the usual case) are detected without allocating.
        let mut listed = self.contents.iter().filter(|p| p.material.solvent).map(|p| &p.material.name);
        if self.solvents.iter().all(|s| listed.next() == Some(s)) && listed.next().is_none() {
            return;
        }
        let current: Vec<String> = self.contents.iter().filter(|p| p.material.solvent).map(|p| p.material.name.clone()).collect();
        let had_none = self.solvents.is_empty();
        for (name, row) in &mut self.solutes {
            let old = std::mem::take(row);
            *row = current
                .iter()
                .map(|solvent| self.solvents.iter().position(|s| s == solvent).map_or(0.0, |col| old[col]))
                .collect();
            if had_none && !current.is_empty() {
                let mol = self.contents.iter().find(|p| p.material.name == *name).map_or(0.0, |p| p.mol);
                row.iter_mut().for_each(|v| *v = mol / current.len() as f64);
            }
        }
        self.solvents = current;
    }

    /// Makes the solute table consistent with the amounts (the original's `validate_solutes`):
    /// every solute row sums to the solute's mol (excess scaled down; a deficit dissolved in
    /// proportion to the solvents' mol fractions); negligible solutes (< 1e-16 mol) and
    /// solvents (< 1e-12 mol) get zero entries.
    pub fn validate_solutes(&mut self) {
        if self.ignore_layout {
            return;
        }
        for portion in &self.contents {
            if portion.material.solute && !self.solutes.iter().any(|(s, _)| *s == portion.material.name) {
                self.solutes.push((portion.material.name.clone(), vec![0.0; self.solvents.len()]));
            }
        }
        // Solvent amounts on the stack for the usual few solvents.
        let mut stack = [0.0f64; 8];
        let mut heap = Vec::new();
        let solvent_mol: &mut [f64] = if self.solvents.len() <= stack.len() {
            &mut stack[..self.solvents.len()]
        } else {
            heap.resize(self.solvents.len(), 0.0);
            &mut heap
        };
        for (m, s) in solvent_mol.iter_mut().zip(&self.solvents) {
            *m = self.mol(s);
        }
        let solvent_mol = &*solvent_mol;
        let total: f64 = solvent_mol.iter().sum();
        for idx in 0..self.solutes.len() {
            let mol = self.mol(&self.solutes[idx].0);
            let row = &mut self.solutes[idx].1;
            if total < 1e-12 || mol < 1e-16 {
                row.iter_mut().for_each(|v| *v = 0.0);
                continue;
            }
            for (v, m) in row.iter_mut().zip(solvent_mol) {
                if *m < 1e-12 {
                    *v = 0.0;
                }
            }
            let sum: f64 = row.iter().sum();
            if sum > mol {
                row.iter_mut().for_each(|v| *v *= mol / sum);
            } else if sum < mol {
                for (v, m) in row.iter_mut().zip(solvent_mol) {
                    *v += (mol - sum) * m / total;
                }
            }
        }
    }

    /// When the contents exceed the capacity, scales every amount and solute entry by
    /// capacity/filled (the excess is lost) and reports [`EventStatus::Illegal`].
    pub fn handle_overflow(&mut self) -> EventStatus {
        let filled = self.filled_volume();
        if filled <= self.volume {
            return EventStatus::Done;
        }
        let keep = self.volume / filled;
        self.contents.iter_mut().for_each(|p| p.mol *= keep);
        self.solutes.iter_mut().for_each(|(_, row)| row.iter_mut().for_each(|v| *v *= keep));
        EventStatus::Illegal
    }

    /// Receives `mol` of `portion`'s material (keeping or reverting its instance properties as
    /// the quirks say), without bookkeeping.
    fn receive(&mut self, source: &Portion, mol: f64) {
        if let Some(portion) = self.contents.iter_mut().find(|p| p.material.same_species(&source.material)) {
            portion.mol += mol;
        } else {
            let material = if self.quirks.pour_reverts_to_class { source.rationed() } else { source.material.clone() };
            self.contents.push(Portion { material, mol, class: source.class.clone() });
        }
    }

    /// Pours `fraction` (clipped to [0, 1]) of everything into `target` (the original's
    /// `pour by percent`); the target's overflow decides the status.
    pub fn pour_by_fraction(&mut self, target: &mut Vessel, fraction: f64) -> Result<EventStatus> {
        if fraction.is_nan() {
            return Err(Error::InvalidArgument { what: "pour fraction", value: fraction.to_string() });
        }
        let fraction = fraction.clamp(0.0, 1.0);
        if fraction < 1e-16 {
            return Ok(EventStatus::Done);
        }
        for (_, row) in &mut self.solutes {
            row.iter_mut().for_each(|v| *v *= 1.0 - fraction);
        }
        for idx in 0..self.contents.len() {
            let (mol, moved) = (self.contents[idx].mol, self.contents[idx].mol * fraction);
            // The original keeps mol·(1 − f) when the target holds the material and mol − f·mol
            // when `ration()` creates it there: equal up to rounding, which decides whether a
            // vessel filled to exactly its capacity overflows when the same volume comes back.
            let held = target.contents.iter().any(|p| p.material.same_species(&self.contents[idx].material));
            self.contents[idx].mol = if held { mol * (1.0 - fraction) } else { mol - moved };
            target.receive(&self.contents[idx], moved);
        }
        target.validate_solvents();
        target.validate_solutes();
        Ok(target.handle_overflow())
    }

    /// Pours `litres` (at most everything) into `target` (the original's `pour by volume`).
    pub fn pour_by_volume(&mut self, target: &mut Vessel, litres: f64) -> Result<EventStatus> {
        if !(litres.is_finite()) {
            return Err(Error::InvalidArgument { what: "pour volume in L", value: litres.to_string() });
        }
        let filled = self.filled_volume();
        if filled < 1e-12 {
            return Ok(EventStatus::Done);
        }
        self.pour_by_fraction(target, (litres / filled).clamp(0.0, 1.0))
    }

    /// Drains the given fraction of each solvent (in [`Vessel::solvents`] order) and the same
    /// fraction of every solute dissolved in it into `target`: the transfer that drain-by-pixel
    /// performs once a layer model has turned pixels into fractions.
    pub fn drain_solvent_fractions(&mut self, target: &mut Vessel, fractions: &[f64]) -> Result<EventStatus> {
        if fractions.len() != self.solvents.len() {
            return Err(Error::InvalidArgument { what: "number of drain fractions", value: format!("{} for {} solvents", fractions.len(), self.solvents.len()) });
        }
        if let Some(bad) = fractions.iter().find(|f| f.is_nan()) {
            return Err(Error::InvalidArgument { what: "drain fraction", value: bad.to_string() });
        }
        let fractions: Vec<f64> = fractions.iter().map(|f| f.clamp(0.0, 1.0)).collect();
        let mut solute_moved: Vec<(String, f64)> = Vec::new();
        for (name, row) in &mut self.solutes {
            let mut moved = 0.0;
            for (v, f) in row.iter_mut().zip(&fractions) {
                moved += *v * f;
                *v -= *v * f;
            }
            solute_moved.push((name.clone(), moved));
        }
        for (col, solvent) in self.solvents.clone().iter().enumerate() {
            if let Some(idx) = self.contents.iter().position(|p| p.material.name == *solvent) {
                let moved = self.contents[idx].mol * fractions[col];
                self.contents[idx].mol -= moved;
                target.receive(&self.contents[idx], moved);
            }
        }
        for (name, moved) in solute_moved {
            if let Some(idx) = self.contents.iter().position(|p| p.material.name == name) {
                let moved = moved.min(self.contents[idx].mol);
                self.contents[idx].mol -= moved;
                target.receive(&self.contents[idx], moved);
            }
        }
        self.validate_solutes();
        target.validate_solvents();
        target.validate_solutes();
        Ok(target.handle_overflow())
    }

    /// Heat contact with a reservoir at `reservoir_temperature` K through a thermal conductance
    /// × time `heat_transfer` (J/K), with the boiling cascade (thesis eqs. 6.1-6.2, docs/chemgymrl-reference.md §5c).
    ///
    /// Newton cooling T* = T_f + (T − T_f)·exp(−ht/C); while T* passes the next boiling point
    /// (materials sorted by boiling point), the heat-time needed to reach it is spent, then
    /// ΔH_v·n of heat boils off material (eq. 6.2) into `receiver` (instant condensation; the
    /// receiver's temperature is unchanged). `receiver = None` is the reaction bench's
    /// self-referential contact: the vapour condenses back into this vessel (reflux).
    pub fn heat_contact(&mut self, reservoir_temperature: f64, heat_transfer: f64, mut receiver: Option<&mut Vessel>) -> Result<EventStatus> {
        let tf = reservoir_temperature;
        if !(tf.is_finite() && tf > 0.0) {
            return Err(Error::InvalidArgument { what: "reservoir temperature in K", value: tf.to_string() });
        }
        if !(heat_transfer.is_finite() && heat_transfer >= 0.0) {
            return Err(Error::InvalidArgument { what: "heat transfer in J/K", value: heat_transfer.to_string() });
        }
        let mut ht = heat_transfer;
        let mut capacity = self.heat_capacity();
        let mut temp = self.temperature;
        let mut t_star = tf + (temp - tf) * (-ht / capacity).exp();
        if self.total_mol() < 1e-12 {
            self.temperature = t_star;
            return Ok(if tf < 373.0 { EventStatus::Done } else { EventStatus::Illegal });
        }
        if t_star <= temp || !self.contents.iter().any(|p| p.material.boiling_point < t_star) {
            // No boiling point is passed: plain Newton cooling.
            self.temperature = t_star;
            if receiver.is_some() {
                self.validate_solutes();
            }
            return Ok(EventStatus::Done);
        }
        let mut order: Vec<usize> = (0..self.contents.len()).collect();
        order.sort_by(|a, b| self.contents[*a].material.boiling_point.total_cmp(&self.contents[*b].material.boiling_point));
        let mut boiled = false;
        for idx in order {
            let bp = self.contents[idx].material.boiling_point;
            if !(t_star > bp && t_star > temp) {
                if t_star <= bp {
                    break;
                }
                continue;
            }
            ht += ((tf - bp) / (tf - temp)).ln() * capacity;
            temp = bp;
            let energy = self.contents[idx].mol * self.contents[idx].material.enthalpy_vaporization;
            let used = ht.min(energy / (tf - bp)).max(0.0);
            ht -= used;
            let fraction = if energy > 0.0 { (used * (tf - bp) / energy).clamp(0.0, 1.0) } else { 0.0 };
            if let Some(target) = receiver.as_deref_mut() {
                let moved = self.contents[idx].mol * fraction;
                self.contents[idx].mol -= moved;
                let name = self.contents[idx].material.name.clone();
                if let Some((_, row)) = self.solutes.iter_mut().find(|(s, _)| *s == name) {
                    row.iter_mut().for_each(|v| *v *= 1.0 - fraction);
                }
                target.receive(&self.contents[idx], moved);
                boiled = true;
            }
            capacity = self.heat_capacity();
            t_star = tf + (temp - tf) * (-ht / capacity).exp();
        }
        self.temperature = t_star;
        if let Some(target) = receiver {
            self.validate_solutes();
            if boiled {
                target.validate_solvents();
                target.validate_solutes();
                return Ok(target.handle_overflow());
            }
        }
        Ok(EventStatus::Done)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::{Catalog, DataSet};
    use crate::material::Phase;

    fn catalog() -> Catalog {
        Catalog::builtin(DataSet::ChemGymRL).unwrap()
    }

    #[test]
    fn clone_from_equals_clone_and_shares_the_source_materials() {
        // A vessel copied over another (a reset over the last episode's vessel) equals the
        // source's clone, whatever it held, and shares the source's materials afterwards,
        // including portions whose material the destination already shared.
        let cat = catalog();
        let mut source = Vessel::new("extraction_vessel", 1.0);
        source.add(cat.material("diethyl ether").unwrap(), 4.0).unwrap();
        let na = cat.material("Na").unwrap();
        let mut ion = na.dissolved();
        ion.charge = 1.0;
        source.add_instance(ion, na.clone(), 1.0).unwrap();
        source.add(cat.material("dodecane").unwrap(), 1.0).unwrap();
        let mut other = Vessel::new("Beaker 1", 2.0);
        other.add(cat.material("H2O").unwrap(), 3.0).unwrap();
        other.temperature = 350.0;
        let mut copied = source.clone();
        copied.pour_by_fraction(&mut other, 0.5).unwrap();
        for mut dst in [Vessel::new("empty", 0.5), other, copied, source.clone()] {
            dst.clone_from(&source);
            assert_eq!(dst, source.clone());
            assert_eq!(dst.label, "extraction_vessel");
            for (d, s) in dst.portions().iter().zip(source.portions()) {
                assert!(Arc::ptr_eq(&d.material, &s.material) && Arc::ptr_eq(d.class(), s.class()), "{}", s.material.name);
            }
        }
        // A shared material that the source then changes is not changed in the copy.
        let mut dst = source.clone();
        let mut changed = source.clone();
        Arc::make_mut(&mut changed.portions_mut()[0].material).polarity = 9.0;
        dst.clone_from(&changed);
        assert_eq!(dst.portions()[0].material.polarity, 9.0);
        assert_ne!(source.portions()[0].material.polarity, 9.0);
        dst.clone_from(&source);
        assert_eq!(dst, source);
    }

    #[test]
    fn equal_materials_are_shared_and_different_ones_kept() {
        // Two separately built vessels: the equal ether instance and class become shared, the
        // ions differ from their counterparts (charge +1 against −0.0 and 0.0) and stay apart.
        let cat = catalog();
        let na = cat.material("Na").unwrap();
        let build = |charge: f64| {
            let mut v = Vessel::new("v", 1.0);
            v.add_instance(cat.material("diethyl ether").unwrap().as_ref().clone(), cat.material("diethyl ether").unwrap().clone(), 4.0).unwrap();
            let mut ion = na.dissolved();
            ion.charge = charge;
            v.add_instance(ion, na.clone(), 1.0).unwrap();
            v
        };
        let (reference, mut same, mut zero, mut negative_zero) = (build(1.0), build(1.0), build(0.0), build(-0.0));
        let before = same.clone();
        for v in [&mut same, &mut zero, &mut negative_zero] {
            v.share_equal_materials(&reference);
        }
        assert_eq!(same, before);
        assert!(Arc::ptr_eq(&same.portions()[0].material, &reference.portions()[0].material));
        assert!(Arc::ptr_eq(&same.portions()[1].material, &reference.portions()[1].material));
        assert!(!Arc::ptr_eq(&zero.portions()[1].material, &reference.portions()[1].material));
        negative_zero.share_equal_materials(&zero);
        assert!(!Arc::ptr_eq(&negative_zero.portions()[1].material, &zero.portions()[1].material));
        assert_eq!(negative_zero.portions()[1].material.charge.to_bits(), (-0.0f64).to_bits());
    }

    #[test]
    fn filled_volume_and_heat_capacity_match_the_original() {
        let cat = catalog();
        let mut v = Vessel::new("Reaction Vessel", 1.0);
        v.add(cat.material("diethyl ether").unwrap(), 4.0).unwrap();
        // docs/chemgymrl-reference.md §3: initial filled volume 0.415604 L and C = 35420.16 J/K.
        assert!((v.filled_volume() - 0.41560414914493976).abs() < 1e-15);
        assert!((v.heat_capacity() - 35420.16).abs() < 0.01, "{}", v.heat_capacity());
    }

    #[test]
    fn pour_conserves_every_amount_and_keeps_instance_properties() {
        let cat = catalog();
        let mut a = Vessel::new("a", 1.0);
        let mut b = Vessel::new("b", 1.0);
        a.add(cat.material("H2O").unwrap(), 10.0).unwrap();
        let na = cat.material("Na").unwrap();
        let mut ion = na.dissolved();
        ion.charge = 1.0;
        ion.polarity = 2.0;
        a.add_instance(ion, na.clone(), 0.5).unwrap();
        assert!((a.dissolved("Na", "H2O") - 0.5).abs() < 1e-15);
        assert_eq!(a.pour_by_fraction(&mut b, 0.3).unwrap(), EventStatus::Done);
        for name in ["H2O", "Na"] {
            let total = a.mol(name) + b.mol(name);
            let initial = if name == "H2O" { 10.0 } else { 0.5 };
            assert!((total - initial).abs() < 1e-12, "{name}");
        }
        let poured = b.portion("Na").unwrap();
        assert_eq!(poured.material.charge, 1.0);
        assert_eq!(poured.material.polarity, 2.0);
        assert!((b.dissolved("Na", "H2O") - 0.15).abs() < 1e-12);
        assert!((a.dissolved("Na", "H2O") - 0.35).abs() < 1e-12);

        // The original's ration() quirk reverts the ion to the class defaults.
        let mut c = Vessel::new("c", 1.0);
        c.quirks.pour_reverts_to_class = true;
        a.pour_by_fraction(&mut c, 0.5).unwrap();
        let reverted = c.portion("Na").unwrap();
        assert_eq!(reverted.material.charge, 0.0);
        assert_eq!(reverted.material.polarity, 0.0);
    }

    #[test]
    fn a_rationed_pour_keeps_phase_and_flags_so_volume_is_conserved() {
        // The original's ration() re-creates the class but copies the instance's phase and
        // solute/solvent flags (docs/chemgymrl-reference.md §1, §10 item 5): a dissolved Na⁺ (liquid, 0.856 g/cm³; the class
        // is a solid of 0.968) keeps its volume when poured into an empty vessel, and a product
        // made a solute (5-methylundecane's class is not one) stays dissolved there.
        let cat = catalog();
        let mut a = Vessel::new("a", 1.0);
        a.add(cat.material("C6H14").unwrap(), 2.0).unwrap();
        let na = cat.material("Na").unwrap();
        let mut ion = na.dissolved();
        ion.charge = 1.0;
        ion.polarity = 2.0;
        a.add_instance(ion, na.clone(), 1.0).unwrap();
        let mu = cat.material("5-methylundecane").unwrap();
        assert!(!mu.solute);
        a.add_instance(mu.dissolved(), mu.clone(), 0.5).unwrap();
        let before = a.filled_volume();
        let mut c = Vessel::new("c", 1.0);
        c.quirks.pour_reverts_to_class = true;
        assert_eq!(a.pour_by_fraction(&mut c, 0.25).unwrap(), EventStatus::Done);
        let (b, r) = (c.portion("Na").unwrap(), c.portion("5-methylundecane").unwrap());
        assert_eq!((b.material.phase, b.material.solute), (Phase::Liquid, true));
        assert_eq!((b.material.polarity, b.material.charge), (na.polarity, na.charge));
        assert!(r.material.solute);
        assert!((c.filled_volume() - 0.25 * before).abs() < 1e-15, "{} of {before}", c.filled_volume());
        assert!((a.filled_volume() + c.filled_volume() - before).abs() < 1e-15);
        assert!(c.dissolved("5-methylundecane", "C6H14") > 0.124);
        // A material whose instance matches its class keeps sharing the class.
        assert!(Arc::ptr_eq(&c.portion("C6H14").unwrap().material, c.portion("C6H14").unwrap().class()));
    }

    #[test]
    fn pour_leaves_the_source_amounts_the_original_computes() {
        // The original keeps mol·(1 − f) of a material the target already holds and mol − f·mol
        // of one that ration() creates there; the two differ in the last bit for these values.
        let cat = catalog();
        let (m, f) = (7.332516160038044, 0.2);
        assert_ne!(m * (1.0 - f), m - m * f);
        for held in [false, true] {
            let mut a = Vessel::new("a", 10.0);
            a.add(cat.material("C6H14").unwrap(), m).unwrap();
            let mut t = Vessel::new("t", 10.0);
            if held {
                t.add(cat.material("C6H14").unwrap(), 1.0).unwrap();
            }
            a.pour_by_fraction(&mut t, f).unwrap();
            let expected = if held { m * (1.0 - f) } else { m - m * f };
            assert_eq!(a.mol("C6H14").to_bits(), expected.to_bits(), "held {held}");
            assert_eq!(t.mol("C6H14"), if held { 1.0 + m * f } else { m * f });
        }
    }

    #[test]
    fn overflow_loses_the_excess_and_is_illegal() {
        let cat = catalog();
        let mut a = Vessel::new("a", 1.0);
        let mut b = Vessel::new("b", 0.5);
        a.add(cat.material("H2O").unwrap(), 50.0).unwrap(); // 0.903 L
        assert_eq!(a.pour_by_volume(&mut b, 2.0).unwrap(), EventStatus::Illegal);
        assert!((b.filled_volume() - 0.5).abs() < 1e-12);
        assert!(a.mol("H2O").abs() < 1e-12);
    }

    #[test]
    fn heat_contact_follows_newton_cooling_without_boiling() {
        let cat = catalog();
        let mut v = Vessel::new("v", 1.0);
        v.add(cat.material("diethyl ether").unwrap(), 4.0).unwrap();
        let c = v.heat_capacity();
        v.heat_contact(307.0, 500.0, None).unwrap();
        let expect = 307.0 + (297.0 - 307.0) * (-500.0 / c).exp();
        assert!((v.temperature - expect).abs() < 1e-12);
    }

    #[test]
    fn boiling_moves_solvent_with_the_heat_of_vaporization() {
        let cat = catalog();
        let mut boil = Vessel::new("boil", 1.0);
        let mut receiver = Vessel::new("receiver", 1.0);
        boil.add(cat.material("C6H14").unwrap(), 4.0).unwrap();
        boil.add(cat.material("dodecane").unwrap(), 1.0).unwrap();
        boil.temperature = 330.0;
        let c0 = boil.heat_capacity();
        let ht = 30.0;
        boil.heat_contact(1000.0, ht, Some(&mut receiver)).unwrap();
        // Heat-time left after reaching the boiling point (eq. 6.1), then n = Q/ΔH_v (eq. 6.2).
        let bp = 342.15;
        let left = ht + ((1000.0 - bp) / (1000.0 - 330.0f64)).ln() * c0;
        let boiled = (left * (1000.0 - bp) / 1.0).min(4.0);
        assert!((receiver.mol("C6H14") - boiled).abs() < 1e-9, "{} vs {boiled}", receiver.mol("C6H14"));
        assert!((boil.mol("C6H14") + receiver.mol("C6H14") - 4.0).abs() < 1e-12);
        assert_eq!(boil.mol("dodecane"), 1.0);
    }

    #[test]
    fn drain_moves_solvent_and_its_solutes() {
        let cat = catalog();
        let mut a = Vessel::new("a", 1.0);
        let mut b = Vessel::new("b", 1.0);
        a.add(cat.material("H2O").unwrap(), 10.0).unwrap();
        a.add(cat.material("C6H14").unwrap(), 2.0).unwrap();
        a.add(&Arc::new(cat.material("dodecane").unwrap().dissolved()), 1.0).unwrap();
        let in_water = a.dissolved("dodecane", "H2O");
        a.drain_solvent_fractions(&mut b, &[0.5, 0.0]).unwrap();
        assert!((b.mol("H2O") - 5.0).abs() < 1e-12);
        assert_eq!(b.mol("C6H14"), 0.0);
        assert!((b.mol("dodecane") - 0.5 * in_water).abs() < 1e-12);
        assert!((a.mol("dodecane") + b.mol("dodecane") - 1.0).abs() < 1e-12);
        assert!(a.drain_solvent_fractions(&mut b, &[0.5]).is_err());
    }
}
