//! The characterization bench: a UV-Vis spectrometer any vessel can be handed to (thesis §6.1.5),
//! plus the other observations benches build from a vessel (PVT, target one-hot; docs/chemgymrl-reference.md §4).

use std::sync::Arc;

use crate::material::{Material, SPECTRUM_MAX_NM, SPECTRUM_MIN_NM, SPECTRUM_POINTS};
use crate::vessel::Vessel;

/// A UV-Vis absorption spectrum on the 200-point axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// Absorbance at each axis point, clipped to [0, 1] as the original does.
    pub absorbance: Vec<f64>,
}

impl Spectrum {
    /// The normalized axis x ∈ [0, 1] (200 points).
    #[must_use]
    pub fn axis() -> Vec<f64> {
        (0..SPECTRUM_POINTS).map(|k| k as f64 / (SPECTRUM_POINTS - 1) as f64).collect()
    }

    /// The axis as wavelengths in nm (2000 nm at x = 0 to 20000 nm at x = 1).
    #[must_use]
    pub fn wavelengths_nm() -> Vec<f64> {
        Spectrum::axis().iter().map(|x| SPECTRUM_MIN_NM + x * (SPECTRUM_MAX_NM - SPECTRUM_MIN_NM)).collect()
    }
}

/// The characterization bench's UV-Vis spectrometer: it observes a vessel without changing it.
///
/// The spectrum is Σ over materials of c_m · (unit spectrum of m), c = n / filled volume in mol/L,
/// clipped to [0, 1] (thesis §6.1.5; docs/chemgymrl-reference.md §4).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Spectrometer;

impl Spectrometer {
    /// Measures the vessel's spectrum.
    #[must_use]
    pub fn measure(&self, vessel: &Vessel) -> Spectrum {
        let mut absorbance = vec![0.0; SPECTRUM_POINTS];
        self.accumulate(vessel, &mut absorbance);
        absorbance.iter_mut().for_each(|a| *a = a.clamp(0.0, 1.0));
        Spectrum { absorbance }
    }

    /// Writes the clipped spectrum into a 200-long observation slice.
    ///
    /// Deviation: an empty vessel (filled volume 0) gives a zero spectrum where the original
    /// divides by zero.
    pub fn measure_into(&self, vessel: &Vessel, out: &mut [f32]) {
        let mut absorbance = [0.0f64; SPECTRUM_POINTS];
        self.accumulate(vessel, &mut absorbance);
        for (o, a) in out.iter_mut().zip(absorbance) {
            *o = (a as f32).clamp(0.0, 1.0);
        }
    }

    fn accumulate(&self, vessel: &Vessel, absorbance: &mut [f64]) {
        let filled = vessel.filled_volume();
        if filled.is_nan() || filled <= 0.0 {
            return;
        }
        for portion in vessel.portions() {
            if let Some(unit) = portion.material.unit_spectrum() {
                let conc = portion.mol / filled;
                if conc != 0.0 {
                    for (a, u) in absorbance.iter_mut().zip(unit) {
                        *a += conc * u;
                    }
                }
            }
        }
    }

    /// The PVT observation [T/1000, filled/capacity, 0] clipped to [0, 1] (pressure is not
    /// modelled, as in the original).
    #[must_use]
    pub fn pvt(&self, vessel: &Vessel) -> [f32; 3] {
        let temp = (vessel.temperature / 1000.0) as f32;
        let fill = (vessel.filled_volume() / vessel.volume) as f32;
        [temp.clamp(0.0, 1.0), fill.clamp(0.0, 1.0), 0.0]
    }
}

/// The unit spectra of the materials a bench expects, each stored with the runs of axis points
/// where it is nonzero, so that a per-step observation only touches those points.
///
/// A spectrum is Σ_m c_m · unit_m (thesis §6.1.5); unit spectra are sums of Gaussians cut off at
/// ±6 widths, mostly zero on the 200-point axis. Measuring through the basis gives bit for bit
/// the spectrum of [`Spectrometer::measure_into`] (the skipped terms add exact zeros); materials
/// the basis does not know are measured over the whole axis.
#[derive(Debug, Clone, Default)]
pub(crate) struct SpectralBasis {
    entries: Vec<UnitRuns>,
}

/// A unit spectrum (shared with the material) and its nonzero runs `start..end`.
#[derive(Debug, Clone)]
struct UnitRuns {
    unit: Arc<[f64]>,
    runs: Vec<(usize, usize)>,
}

impl SpectralBasis {
    /// The basis of `materials` (those without a visible spectrum are skipped).
    pub(crate) fn new<'a>(materials: impl IntoIterator<Item = &'a Arc<Material>>) -> SpectralBasis {
        let mut basis = SpectralBasis::default();
        for material in materials {
            let Some(unit) = material.unit_spectrum.as_ref() else { continue };
            if basis.entries.iter().any(|known| Arc::ptr_eq(&known.unit, unit)) {
                continue;
            }
            let mut runs = Vec::new();
            let mut k = 0;
            while k < unit.len() {
                if unit[k] == 0.0 {
                    k += 1;
                    continue;
                }
                let start = k;
                while k < unit.len() && unit[k] != 0.0 {
                    k += 1;
                }
                runs.push((start, k));
            }
            basis.entries.push(UnitRuns { unit: unit.clone(), runs });
        }
        basis
    }

    /// Writes the vessel's clipped spectrum into a 200-long observation slice, as
    /// [`Spectrometer::measure_into`] does.
    pub(crate) fn measure_into(&self, vessel: &Vessel, out: &mut [f32]) {
        let mut absorbance = [0.0f64; SPECTRUM_POINTS];
        let filled = vessel.filled_volume();
        if !(filled.is_nan() || filled <= 0.0) {
            for portion in vessel.portions() {
                let Some(unit) = portion.material.unit_spectrum.as_ref() else { continue };
                let conc = portion.mol / filled;
                if conc == 0.0 {
                    continue;
                }
                match self.entries.iter().find(|known| Arc::ptr_eq(&known.unit, unit)) {
                    Some(known) => {
                        for &(start, end) in &known.runs {
                            for (a, u) in absorbance[start..end].iter_mut().zip(&unit[start..end]) {
                                *a += conc * u;
                            }
                        }
                    }
                    None => {
                        for (a, u) in absorbance.iter_mut().zip(unit.iter()) {
                            *a += conc * u;
                        }
                    }
                }
            }
        }
        for (o, a) in out.iter_mut().zip(absorbance) {
            *o = (a as f32).clamp(0.0, 1.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::{Catalog, DataSet};

    #[test]
    fn spectrum_is_linear_in_concentration_below_saturation() {
        let cat = Catalog::builtin(DataSet::ChemGymRL).unwrap();
        let mut v = Vessel::new("v", 1.0);
        v.add(cat.material("H2O").unwrap(), 30.0).unwrap();
        v.add(cat.material("fict_I").unwrap(), 0.01).unwrap();
        let one = Spectrometer.measure(&v);
        let mut w = v.clone();
        w.portions_mut()[1].mol = 0.02;
        let two = Spectrometer.measure(&w);
        let scale = v.filled_volume() / w.filled_volume();
        for (a, b) in one.absorbance.iter().zip(&two.absorbance) {
            assert!((2.0 * a * scale - b).abs() < 1e-12);
        }
        // fict_I's only peak: height 0.103611 at x0 = 0.4105, width 0.00163771.
        let peak = cat.material("fict_I").unwrap().peaks()[0];
        let axis = Spectrum::axis();
        let (idx, best) = one.absorbance.iter().enumerate().fold((0, 0.0), |acc, (i, a)| if *a > acc.1 { (i, *a) } else { acc });
        assert!((axis[idx] - peak.center()).abs() < 0.5 / 199.0 + 1e-9);
        let conc = 0.01 / v.filled_volume();
        assert!(best <= conc * peak.height + 1e-12 && best > 0.0);
    }

    #[test]
    fn the_sparse_basis_measures_bit_for_bit_what_the_full_axis_does() {
        let cat = Catalog::builtin(DataSet::ChemGymRL).unwrap();
        let names = ["H2O", "fict_A", "fict_B", "fict_C", "fict_D", "fict_E", "fict_F", "fict_G", "fict_H", "fict_I", "1-chlorohexane", "2-chlorohexane"];
        let mut v = Vessel::new("v", 1.0);
        for (idx, name) in names.iter().enumerate() {
            v.add(cat.material(name).unwrap(), 0.05 * (idx + 1) as f64).unwrap();
        }
        // The basis knows all but 2-chlorohexane, which is measured over the whole axis.
        let basis = SpectralBasis::new(names[..11].iter().map(|n| cat.material(n).unwrap()));
        let runs: usize = basis.entries.iter().map(|e| e.runs.iter().map(|(a, b)| b - a).sum::<usize>()).sum();
        assert!(runs < basis.entries.len() * SPECTRUM_POINTS / 2, "{runs} points");
        let mut full = [0.0f32; SPECTRUM_POINTS];
        let mut sparse = [0.0f32; SPECTRUM_POINTS];
        Spectrometer.measure_into(&v, &mut full);
        basis.measure_into(&v, &mut sparse);
        assert_eq!(full, sparse);
        assert!(full.iter().any(|a| *a > 0.0 && *a < 1.0));
        let empty = Vessel::new("e", 1.0);
        basis.measure_into(&empty, &mut sparse);
        assert!(sparse.iter().all(|a| *a == 0.0));
    }

    #[test]
    fn invisible_materials_give_a_flat_spectrum() {
        let cat = Catalog::builtin(DataSet::ChemGymRL).unwrap();
        let mut v = Vessel::new("v", 1.0);
        v.add(cat.material("H2O").unwrap(), 30.0).unwrap();
        // fict_F's only peak lies at x0 = 2.1466, outside the window (docs/chemgymrl-reference.md §10 item 3).
        v.add(cat.material("fict_F").unwrap(), 1.0).unwrap();
        assert!(Spectrometer.measure(&v).absorbance.iter().all(|a| *a == 0.0));
        assert!(cat.material("fict_F").unwrap().unit_spectrum().is_none());
    }
}
