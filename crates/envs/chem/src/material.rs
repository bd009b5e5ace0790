//! Materials: the physical and spectral properties of one chemical species (thesis §6.1.1, §6.1.5).

use std::sync::Arc;

/// Number of points of the UV-Vis spectrum axis (thesis §6.1.5).
pub const SPECTRUM_POINTS: usize = 200;
/// Short end of the spectrometer's window in nm.
pub const SPECTRUM_MIN_NM: f64 = 2000.0;
/// Long end of the spectrometer's window in nm.
pub const SPECTRUM_MAX_NM: f64 = 20000.0;

/// State of matter of a material portion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// Solid.
    Solid,
    /// Liquid.
    Liquid,
    /// Gas.
    Gas,
}

impl Phase {
    /// The lowercase name used in data files (`solid`, `liquid`, `gas`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Phase::Solid => "solid",
            Phase::Liquid => "liquid",
            Phase::Gas => "gas",
        }
    }
}

/// Densities of a material per phase, in g/cm³; `None` where the data set defines none.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Densities {
    /// Density of the solid, g/cm³.
    pub solid: Option<f64>,
    /// Density of the liquid, g/cm³.
    pub liquid: Option<f64>,
    /// Density of the gas, g/cm³.
    pub gas: Option<f64>,
}

impl Densities {
    /// The density of `phase`, if defined.
    #[must_use]
    pub fn of(&self, phase: Phase) -> Option<f64> {
        match phase {
            Phase::Solid => self.solid,
            Phase::Liquid => self.liquid,
            Phase::Gas => self.gas,
        }
    }
}

/// One UV-Vis absorption peak: a Gaussian on the normalized spectrum axis (thesis §6.1.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Peak height per mol/L.
    pub height: f64,
    /// Position as a wavenumber in 1/cm (the axis covers 2000-20000 nm, i.e. 5000-500 1/cm).
    pub wavenumber: f64,
    /// Standard deviation in units of the normalized axis x ∈ [0, 1].
    pub width: f64,
}

impl Peak {
    /// Centre on the normalized axis: x0 = |(1e7/wavenumber − 2000)/(2000 − 20000)|.
    ///
    /// A centre above 1 lies outside the spectrometer's window (the original's fict_F is such a
    /// material, docs/chemgymrl-reference.md §10 item 3).
    #[must_use]
    pub fn center(&self) -> f64 {
        ((1e7 / self.wavenumber - SPECTRUM_MIN_NM) / (SPECTRUM_MIN_NM - SPECTRUM_MAX_NM)).abs()
    }
}

/// A chemical formula as element counts, e.g. `C6H13Cl` = [(C, 6), (H, 13), (Cl, 1)].
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Formula {
    /// Element symbol and count, in order of first appearance.
    pub elements: Vec<(String, u32)>,
}

impl Formula {
    /// Parses a Hill-style formula without brackets (`C12H26`, `NaCl`, `CuSO9H10`).
    ///
    /// Returns `None` for anything else (so the caller can name the bad field).
    #[must_use]
    pub fn parse(text: &str) -> Option<Formula> {
        let chars: Vec<char> = text.chars().collect();
        let mut elements: Vec<(String, u32)> = Vec::new();
        let mut idx = 0;
        if chars.is_empty() {
            return None;
        }
        while idx < chars.len() {
            if !chars[idx].is_ascii_uppercase() {
                return None;
            }
            let mut symbol = chars[idx].to_string();
            idx += 1;
            while idx < chars.len() && chars[idx].is_ascii_lowercase() {
                symbol.push(chars[idx]);
                idx += 1;
            }
            let start = idx;
            while idx < chars.len() && chars[idx].is_ascii_digit() {
                idx += 1;
            }
            let count: u32 = if start == idx {
                1
            } else {
                chars[start..idx].iter().collect::<String>().parse().ok()?
            };
            if let Some(entry) = elements.iter_mut().find(|(s, _)| *s == symbol) {
                entry.1 += count;
            } else {
                elements.push((symbol, count));
            }
        }
        Some(Formula { elements })
    }

    /// Number of atoms of `element`.
    #[must_use]
    pub fn count(&self, element: &str) -> u32 {
        self.elements.iter().find(|(s, _)| s == element).map_or(0, |(_, n)| *n)
    }

    /// Molar mass from standard atomic weights (g/mol), when every element is known.
    #[must_use]
    pub fn molar_mass(&self) -> Option<f64> {
        self.elements.iter().try_fold(0.0, |acc, (symbol, n)| Some(acc + atomic_weight(symbol)? * f64::from(*n)))
    }
}

/// Standard atomic weights (IUPAC 2021, abridged) of the elements in the shipped data sets.
fn atomic_weight(symbol: &str) -> Option<f64> {
    Some(match symbol {
        "H" => 1.008,
        "Li" => 6.94,
        "C" => 12.011,
        "N" => 14.007,
        "O" => 15.999,
        "F" => 18.998,
        "Na" => 22.990,
        "S" => 32.06,
        "Cl" => 35.45,
        "Cu" => 63.546,
        _ => return None,
    })
}

/// A material: one species with its class properties, as read from a data set.
///
/// Vessels hold per-instance copies, so an instance can differ from its class (a dissolved
/// Na⁺ ion has charge +1 and polarity 2.0 where the class `Na` has 0 and 0); pouring keeps the
/// instance's values (docs/chemgymrl-reference.md §10 item 5 fixed) unless a vessel's quirks ask for the original's reversion.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Registry name (`dodecane`, `1-chlorohexane`, `fict_A`): the material's identity.
    pub name: String,
    /// The original's class name (`Dodecane`), kept for reference.
    pub class: String,
    /// Chemical formula, when known (fictitious materials have none).
    pub formula: Option<Formula>,
    /// Molar mass M in g/mol.
    pub molar_mass: f64,
    /// Densities per phase in g/cm³.
    pub density: Densities,
    /// Current phase.
    pub phase: Phase,
    /// Polarity (dimensionless; H2O = 1.43132), used by solute partitioning.
    pub polarity: f64,
    /// Charge in elementary charges.
    pub charge: f64,
    /// Grey level (0..1) of this material's layer in vessel images.
    pub color: f64,
    /// Whether the material dissolves in solvents.
    pub solute: bool,
    /// Whether the material is a solvent.
    pub solvent: bool,
    /// Boiling point in K.
    pub boiling_point: f64,
    /// Melting point in K.
    pub melting_point: f64,
    /// Specific heat c_p in J/(g K).
    pub specific_heat: f64,
    /// Enthalpy of fusion in J/mol.
    pub enthalpy_fusion: f64,
    /// Enthalpy of vaporization ΔH_v in J/mol (thesis eq. 6.2).
    pub enthalpy_vaporization: f64,
    pub(crate) peaks: Vec<Peak>,
    /// Absorbance of 1 mol/L on the spectrum axis, precomputed from `peaks`.
    pub(crate) unit_spectrum: Option<Arc<[f64]>>,
    /// Index in the catalog that defined the class (fast identity check with `name`).
    pub(crate) id: u32,
}

impl Material {
    /// UV-Vis absorption peaks.
    #[must_use]
    pub fn peaks(&self) -> &[Peak] {
        &self.peaks
    }

    /// Replaces the absorption peaks (and the precomputed unit spectrum).
    pub fn set_peaks(&mut self, peaks: Vec<Peak>) {
        self.unit_spectrum = unit_spectrum(&peaks);
        self.peaks = peaks;
    }

    /// Absorbance of a 1 mol/L solution on the 200-point axis, `None` when the material has no
    /// peak inside the window.
    #[must_use]
    pub fn unit_spectrum(&self) -> Option<&[f64]> {
        self.unit_spectrum.as_deref()
    }

    /// Density of the current phase in g/cm³.
    ///
    /// Deviation: where the data set has no density for the current phase (the original raises
    /// a `TypeError`), the density of the first defined phase (liquid, solid, gas) is used.
    #[must_use]
    pub fn current_density(&self) -> f64 {
        self.density
            .of(self.phase)
            .or(self.density.liquid)
            .or(self.density.solid)
            .or(self.density.gas)
            .unwrap_or(1.0)
    }

    /// Volume of `mol` of this material in L: 1e-3 · n · M / ρ (ρ in g/cm³).
    #[must_use]
    pub fn litres(&self, mol: f64) -> f64 {
        1e-3 * mol * self.molar_mass / self.current_density()
    }

    /// Whether `other` is the same species (same catalog entry).
    #[must_use]
    pub fn same_species(&self, other: &Material) -> bool {
        self.id == other.id && self.name == other.name
    }

    /// The dissolved form (the original's `Material.dissolve()`): a solute in the liquid phase
    /// drawn with colour 0.
    #[must_use]
    pub fn dissolved(&self) -> Material {
        let mut res = self.clone();
        res.solute = true;
        res.color = 0.0;
        res.phase = Phase::Liquid;
        res
    }
}

/// The original's `calc_absorb3` for one material at unit concentration: every peak adds
/// h·exp(−½((x−x0)/w)²) within a window of ±6·w·200 points around x0·200 (values below 1e−30
/// dropped); x = linspace(0, 1, 200) in f32 as in the original.
pub(crate) fn unit_spectrum(peaks: &[Peak]) -> Option<Arc<[f64]>> {
    let n = SPECTRUM_POINTS;
    let mut absorb = vec![0.0f64; n];
    let mut any = false;
    for peak in peaks {
        let center = peak.center();
        let radius = 6.0 * peak.width * n as f64;
        let left_f = center * n as f64 - radius - 1.0;
        let right_f = center * n as f64 + radius + 2.0;
        // Python's int() truncates toward zero.
        let left = (left_f.trunc().max(0.0)) as usize;
        let right = (right_f.trunc().min(n as f64)).max(0.0) as usize;
        for (k, slot) in absorb.iter_mut().enumerate().take(right).skip(left) {
            let x = f64::from((k as f64 / (n - 1) as f64) as f32);
            let mut decay = (-0.5 * ((x - center) / peak.width).powi(2)).exp();
            if decay < 1e-30 {
                decay = 0.0;
            }
            if decay > 0.0 {
                any = true;
            }
            *slot += peak.height * decay;
        }
    }
    any.then(|| absorb.into())
}
