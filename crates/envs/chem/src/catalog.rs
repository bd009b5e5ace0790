//! Data sets: materials and reaction sets read from TOML files that users extend without
//! recompiling (thesis §6.1.1, the "template" for new reactions; §8.5.1 for the kinetics data).

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use serde::Deserialize;

use crate::error::{Error, Result};
use crate::material::{Densities, Formula, Material, Peak, Phase, unit_spectrum};
use crate::reaction::{Reaction, ReactionSet};

/// The data sets shipped with gomdp (embedded in the binary, also under `data/chem/`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DataSet {
    /// The original ChemGymRL's values, quirks included, so that its results reproduce.
    ChemGymRL,
    /// Physical values where the original is wrong (every difference is listed in docs/chem.md).
    Corrected,
}

impl DataSet {
    /// The name used on the command line and in `data/chem/<name>/`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            DataSet::ChemGymRL => "chemgymrl",
            DataSet::Corrected => "corrected",
        }
    }

    /// Parses `chemgymrl` or `corrected`.
    pub fn from_name(name: &str) -> Result<DataSet> {
        match name {
            "chemgymrl" => Ok(DataSet::ChemGymRL),
            "corrected" => Ok(DataSet::Corrected),
            other => Err(Error::InvalidArgument { what: "data set (expected chemgymrl or corrected)", value: other.to_owned() }),
        }
    }

    fn sources(self) -> (&'static str, &'static str) {
        match self {
            DataSet::ChemGymRL => (
                include_str!("../../../../data/chem/chemgymrl/materials.toml"),
                include_str!("../../../../data/chem/chemgymrl/reactions.toml"),
            ),
            DataSet::Corrected => (
                include_str!("../../../../data/chem/corrected/materials.toml"),
                include_str!("../../../../data/chem/corrected/reactions.toml"),
            ),
        }
    }
}

/// All materials and reaction sets of a data set.
#[derive(Debug, Clone)]
pub struct Catalog {
    name: String,
    materials: Vec<Arc<Material>>,
    reaction_sets: Vec<Arc<ReactionSet>>,
}

impl Catalog {
    /// One of the shipped data sets.
    pub fn builtin(data_set: DataSet) -> Result<Catalog> {
        let (materials, reactions) = data_set.sources();
        let mut catalog = Catalog { name: data_set.name().to_owned(), materials: Vec::new(), reaction_sets: Vec::new() };
        catalog.add_materials(materials, &format!("{}/materials.toml", data_set.name()))?;
        catalog.add_reactions(reactions, &format!("{}/reactions.toml", data_set.name()))?;
        Ok(catalog)
    }

    /// A catalog with no materials, to be filled with [`Catalog::add_materials`].
    #[must_use]
    pub fn empty(name: &str) -> Catalog {
        Catalog { name: name.to_owned(), materials: Vec::new(), reaction_sets: Vec::new() }
    }

    /// Reads `materials.toml` and (if present) `reactions.toml` from a directory.
    pub fn from_dir(dir: &Path) -> Result<Catalog> {
        let mut catalog = Catalog::empty(&dir.display().to_string());
        catalog.add_materials_file(&dir.join("materials.toml"))?;
        let reactions = dir.join("reactions.toml");
        if reactions.exists() {
            catalog.add_reactions_file(&reactions)?;
        }
        Ok(catalog)
    }

    /// Adds (or replaces, by name) the materials of a TOML file.
    pub fn add_materials_file(&mut self, path: &Path) -> Result<()> {
        let text = read(path)?;
        self.add_materials(&text, &path.display().to_string())
    }

    /// Adds (or replaces, by name) the reaction sets of a TOML file.
    pub fn add_reactions_file(&mut self, path: &Path) -> Result<()> {
        let text = read(path)?;
        self.add_reactions(&text, &path.display().to_string())
    }

    /// Adds (or replaces, by name) the materials in `text`; `origin` names the source in errors.
    ///
    /// Every field is validated; the first bad one is reported with its material and field name.
    pub fn add_materials(&mut self, text: &str, origin: &str) -> Result<()> {
        let file: MaterialsFile = toml::from_str(text).map_err(|e| Error::Parse { origin: origin.to_owned(), message: e.to_string() })?;
        check_version(file.format_version, origin)?;
        let mut seen = Vec::new();
        for raw in file.material {
            if seen.contains(&raw.name) {
                return Err(invalid(origin, &raw.name, "name", "is defined twice in this file".into()));
            }
            seen.push(raw.name.clone());
            let id = match self.materials.iter().position(|m| m.name == raw.name) {
                Some(idx) => idx as u32,
                None => self.materials.len() as u32,
            };
            let material = raw.into_material(origin, id)?;
            if (id as usize) < self.materials.len() {
                self.materials[id as usize] = Arc::new(material);
            } else {
                self.materials.push(Arc::new(material));
            }
        }
        Ok(())
    }

    /// Adds (or replaces, by name) the reaction sets in `text`; their materials must already be
    /// in the catalog.
    pub fn add_reactions(&mut self, text: &str, origin: &str) -> Result<()> {
        let file: ReactionsFile = toml::from_str(text).map_err(|e| Error::Parse { origin: origin.to_owned(), message: e.to_string() })?;
        check_version(file.format_version, origin)?;
        for raw in file.reaction_set {
            let set = raw.into_set(self, origin)?;
            match self.reaction_sets.iter().position(|s| s.name == set.name) {
                Some(idx) => self.reaction_sets[idx] = Arc::new(set),
                None => self.reaction_sets.push(Arc::new(set)),
            }
        }
        Ok(())
    }

    /// Name of the data set (or directory) this catalog came from.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// All materials, in file order.
    #[must_use]
    pub fn materials(&self) -> &[Arc<Material>] {
        &self.materials
    }

    /// All reaction sets, in file order.
    #[must_use]
    pub fn reaction_sets(&self) -> &[Arc<ReactionSet>] {
        &self.reaction_sets
    }

    /// The material called `name`.
    pub fn material(&self, name: &str) -> Result<&Arc<Material>> {
        self.materials.iter().find(|m| m.name == name).ok_or_else(|| Error::UnknownMaterial { name: name.to_owned() })
    }

    /// The reaction set called `name`.
    pub fn reaction_set(&self, name: &str) -> Result<&Arc<ReactionSet>> {
        self.reaction_sets.iter().find(|s| s.name == name).ok_or_else(|| Error::UnknownReactionSet {
            name: name.to_owned(),
            known: self.reaction_sets.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(", "),
        })
    }
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::Io { path: path.display().to_string(), message: e.to_string() })
}

fn invalid(origin: &str, item: &str, field: &str, problem: String) -> Error {
    Error::InvalidField { origin: origin.to_owned(), item: item.to_owned(), field: field.to_owned(), problem }
}

fn check_version(version: u32, origin: &str) -> Result<()> {
    if version == 1 {
        Ok(())
    } else {
        Err(invalid(origin, "file", "format_version", format!("must be 1, got {version}")))
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialsFile {
    format_version: u32,
    #[serde(default)]
    material: Vec<RawMaterial>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDensity {
    solid: Option<f64>,
    liquid: Option<f64>,
    gas: Option<f64>,
}

/// A material as written in a data file; defaults are the original's (docs/chemgymrl-reference.md §2).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    name: String,
    class: Option<String>,
    formula: Option<String>,
    molar_mass: f64,
    density: RawDensity,
    phase: String,
    #[serde(default)]
    polarity: f64,
    #[serde(default)]
    charge: f64,
    #[serde(default)]
    color: f64,
    #[serde(default)]
    solute: bool,
    #[serde(default)]
    solvent: bool,
    #[serde(default = "one")]
    boiling_point: f64,
    #[serde(default = "one")]
    melting_point: f64,
    #[serde(default = "one")]
    specific_heat: f64,
    #[serde(default = "one")]
    enthalpy_fusion: f64,
    #[serde(default = "one")]
    enthalpy_vaporization: f64,
    #[serde(default)]
    peaks: Vec<[f64; 3]>,
}

fn one() -> f64 {
    1.0
}

impl RawMaterial {
    fn into_material(self, origin: &str, id: u32) -> Result<Material> {
        let item = format!("material `{}`", self.name);
        let bad = |field: &str, problem: String| invalid(origin, &item, field, problem);
        if self.name.trim().is_empty() {
            return Err(bad("name", "must not be empty".into()));
        }
        let positive = |field: &str, v: f64| -> Result<()> {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err(bad(field, format!("must be a positive number, got {v}"))) }
        };
        let finite = |field: &str, v: f64| -> Result<()> {
            if v.is_finite() { Ok(()) } else { Err(bad(field, format!("must be finite, got {v}"))) }
        };
        positive("molar_mass", self.molar_mass)?;
        for (field, value) in [("density.solid", self.density.solid), ("density.liquid", self.density.liquid), ("density.gas", self.density.gas)] {
            if let Some(v) = value {
                positive(field, v)?;
            }
        }
        let phase = match self.phase.as_str() {
            "solid" => Phase::Solid,
            "liquid" => Phase::Liquid,
            "gas" => Phase::Gas,
            other => return Err(bad("phase", format!("must be solid, liquid or gas, got `{other}`"))),
        };
        let density = Densities { solid: self.density.solid, liquid: self.density.liquid, gas: self.density.gas };
        if density.of(phase).is_none() {
            return Err(bad(&format!("density.{}", phase.name()), format!("is required for a material whose phase is {}", phase.name())));
        }
        finite("polarity", self.polarity)?;
        finite("charge", self.charge)?;
        if !(0.0..=1.0).contains(&self.color) {
            return Err(bad("color", format!("must lie in [0, 1], got {}", self.color)));
        }
        positive("specific_heat", self.specific_heat)?;
        finite("boiling_point", self.boiling_point)?;
        finite("melting_point", self.melting_point)?;
        finite("enthalpy_fusion", self.enthalpy_fusion)?;
        finite("enthalpy_vaporization", self.enthalpy_vaporization)?;
        let formula = match &self.formula {
            None => None,
            Some(text) => Some(Formula::parse(text).ok_or_else(|| bad("formula", format!("is not a formula like C6H13Cl, got `{text}`")))?),
        };
        let mut peaks = Vec::with_capacity(self.peaks.len());
        for (idx, [height, wavenumber, width]) in self.peaks.iter().copied().enumerate() {
            if !(height.is_finite() && height >= 0.0) {
                return Err(bad(&format!("peaks[{idx}][0] (height)"), format!("must be a non-negative number, got {height}")));
            }
            positive(&format!("peaks[{idx}][1] (wavenumber)"), wavenumber)?;
            positive(&format!("peaks[{idx}][2] (width)"), width)?;
            peaks.push(Peak { height, wavenumber, width });
        }
        Ok(Material {
            class: self.class.unwrap_or_else(|| self.name.clone()),
            name: self.name,
            formula,
            molar_mass: self.molar_mass,
            density,
            phase,
            polarity: self.polarity,
            charge: self.charge,
            color: self.color,
            solute: self.solute,
            solvent: self.solvent,
            boiling_point: self.boiling_point,
            melting_point: self.melting_point,
            specific_heat: self.specific_heat,
            enthalpy_fusion: self.enthalpy_fusion,
            enthalpy_vaporization: self.enthalpy_vaporization,
            unit_spectrum: unit_spectrum(&peaks),
            peaks,
            id,
        })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ReactionsFile {
    format_version: u32,
    #[serde(default)]
    reaction_set: Vec<RawReactionSet>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawReactionSet {
    name: String,
    #[serde(default)]
    description: String,
    reactants: Vec<String>,
    products: Vec<String>,
    #[serde(default)]
    solvents: Vec<String>,
    #[serde(default)]
    reaction: Vec<RawReaction>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawReaction {
    equation: Option<String>,
    pre_exponential: f64,
    activation_energy: f64,
    orders: BTreeMap<String, f64>,
    change: BTreeMap<String, f64>,
}

impl RawReactionSet {
    fn into_set(self, catalog: &Catalog, origin: &str) -> Result<ReactionSet> {
        let set_item = format!("reaction set `{}`", self.name);
        if self.reactants.is_empty() {
            return Err(invalid(origin, &set_item, "reactants", "must list at least one material".into()));
        }
        if self.reaction.is_empty() {
            return Err(invalid(origin, &set_item, "reaction", "must contain at least one reaction".into()));
        }
        let mut species_names: Vec<String> = Vec::new();
        for (field, list) in [("reactants", &self.reactants), ("products", &self.products), ("solvents", &self.solvents)] {
            for name in list {
                if catalog.material(name).is_err() {
                    return Err(invalid(origin, &set_item, field, format!("names unknown material `{name}`")));
                }
                if !species_names.contains(name) {
                    species_names.push(name.clone());
                }
            }
        }
        let species: Vec<Arc<Material>> = species_names.iter().map(|n| catalog.material(n).cloned()).collect::<Result<_>>()?;
        let mut reactions = Vec::with_capacity(self.reaction.len());
        for (idx, raw) in self.reaction.into_iter().enumerate() {
            let item = format!("reaction set `{}` reaction {idx}", self.name);
            let bad = |field: &str, problem: String| invalid(origin, &item, field, problem);
            if !(raw.pre_exponential.is_finite() && raw.pre_exponential >= 0.0) {
                return Err(bad("pre_exponential", format!("must be a non-negative number, got {}", raw.pre_exponential)));
            }
            if !raw.activation_energy.is_finite() {
                return Err(bad("activation_energy", format!("must be finite, got {}", raw.activation_energy)));
            }
            let mut orders = vec![0.0; self.reactants.len()];
            for (name, order) in &raw.orders {
                let Some(pos) = self.reactants.iter().position(|r| r == name) else {
                    return Err(bad(&format!("orders.{name}"), "names a material that is not among the set's reactants".into()));
                };
                if !(order.is_finite() && *order >= 0.0) {
                    return Err(bad(&format!("orders.{name}"), format!("must be a non-negative number, got {order}")));
                }
                orders[pos] = *order;
            }
            let mut change = vec![0.0; species.len()];
            for (name, coeff) in &raw.change {
                let Some(pos) = species_names.iter().position(|r| r == name) else {
                    return Err(bad(&format!("change.{name}"), "names a material that is not among the set's reactants, products or solvents".into()));
                };
                if !coeff.is_finite() {
                    return Err(bad(&format!("change.{name}"), format!("must be finite, got {coeff}")));
                }
                change[pos] = *coeff;
            }
            reactions.push(Reaction {
                equation: raw.equation.unwrap_or_default(),
                pre_exponential: raw.pre_exponential,
                activation_energy: raw.activation_energy,
                orders,
                change,
            });
        }
        Ok(ReactionSet {
            name: self.name,
            description: self.description,
            n_reactants: self.reactants.len(),
            reactants: self.reactants,
            products: self.products,
            solvents: self.solvents,
            species,
            reactions,
        })
    }
}
