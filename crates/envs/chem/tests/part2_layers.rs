//! Layer separation physics (thesis eqs. 8.9-8.12, docs/chemgymrl-reference.md §5a-5b): equilibrium partition
//! independent of the starting split, conservation of every material, density ordering.

use std::sync::Arc;

use gomdp_chem::{Catalog, DataSet, LayerMode, LayeredVessel, LegacyRng, Vessel};

fn catalog() -> Catalog {
    Catalog::builtin(DataSet::ChemGymRL).unwrap()
}

/// Hexane and water with 0.5 mol dodecane (polarity 0) dissolved, split `in_hexane` : rest.
fn two_solvents(cat: &Catalog, in_hexane: f64) -> LayeredVessel {
    let mut v = Vessel::new("sep", 1.0);
    v.add(cat.material("H2O").unwrap(), 15.0).unwrap();
    v.add(cat.material("C6H14").unwrap(), 2.0).unwrap();
    v.add(&Arc::new(cat.material("dodecane").unwrap().dissolved()), 0.5).unwrap();
    let cols: Vec<String> = v.solvents().to_vec();
    let row = &mut v.solute_table_mut()[0].1;
    for (cell, name) in row.iter_mut().zip(&cols) {
        *cell = if name == "C6H14" { 0.5 * in_hexane } else { 0.5 * (1.0 - in_hexane) };
    }
    LayeredVessel::new(v)
}

fn totals(vessels: &[&Vessel], names: &[&str]) -> Vec<f64> {
    names.iter().map(|n| vessels.iter().map(|v| v.mol(n)).sum()).collect()
}

#[test]
fn shake_then_settle_reaches_the_same_partition_from_any_split() {
    let cat = catalog();
    let mut finals = Vec::new();
    for split in [0.0, 0.3, 1.0] {
        let mut lv = two_solvents(&cat, split);
        let mut rng = LegacyRng::new(1);
        lv.settle_and_draw(-1.0, &mut rng).unwrap();
        for _ in 0..300 {
            lv.settle_and_draw(0.16, &mut rng).unwrap();
        }
        let hexane = lv.vessel.dissolved("dodecane", "C6H14");
        let water = lv.vessel.dissolved("dodecane", "H2O");
        assert!((hexane + water - 0.5).abs() < 1e-6, "solute not conserved: {hexane} + {water}");
        finals.push(hexane);
    }
    for f in &finals {
        assert!((f - finals[0]).abs() < 1e-5, "{finals:?}");
    }
    // Like dissolves like: the nonpolar alkane ends mostly in hexane (polarity 0 vs 1.43).
    assert!(finals[0] > 0.5 * 0.5, "{finals:?}");
}

#[test]
fn denser_solvent_settles_at_the_bottom() {
    let cat = catalog();
    let mut lv = two_solvents(&cat, 0.5);
    let mut rng = LegacyRng::new(7);
    lv.settle_and_draw(-1.0, &mut rng).unwrap();
    for _ in 0..100 {
        lv.settle_and_draw(0.16, &mut rng).unwrap();
    }
    let mats = lv.layers.layer_materials().to_vec();
    let water = mats.iter().position(|m| m == "H2O").unwrap();
    let hexane = mats.iter().position(|m| m == "C6H14").unwrap();
    let pos = lv.layers.positions();
    assert!(pos[water] < pos[hexane], "{pos:?}");
    let px = lv.layers.pixel_layers();
    // Water (0.27 L) fills the bottom pixels, hexane with its dissolved alkane above, air on top.
    assert!(px[..20].iter().all(|&k| k == water), "{px:?}");
    assert!(px[35..40].iter().all(|&k| k == hexane), "{px:?}");
    assert!(px[70..].iter().all(|&k| k == mats.len()), "{px:?}");
}

#[test]
fn shaking_mixes_the_layers() {
    let cat = catalog();
    let mut lv = two_solvents(&cat, 0.5);
    let mut rng = LegacyRng::new(3);
    for _ in 0..50 {
        lv.settle_and_draw(0.16, &mut rng).unwrap();
    }
    let settled = lv.layers.variances()[0];
    lv.settle_and_draw(-1.0, &mut rng).unwrap();
    let shaken = lv.layers.variances()[0];
    // Variance grows towards V/3 when shaken and returns to v/3.5 when settled (eq. 8.10).
    let water_litres = lv.vessel.portion("H2O").unwrap().litres();
    assert!((settled - water_litres / 3.5).abs() < 1e-3, "{settled}");
    assert!(shaken > 2.0 * settled, "{settled} -> {shaken}");
}

#[test]
fn mix_settle_pour_and_drain_conserve_every_material() {
    let cat = catalog();
    let names = ["H2O", "C6H14", "dodecane"];
    for mode in [LayerMode::ChemGymRL, LayerMode::Corrected] {
        let mut a = two_solvents(&cat, 0.2);
        let mut b = LayeredVessel::new(Vessel::new("b", 1.0));
        let before = totals(&[&a.vessel, &b.vessel], &names);
        let mut rng = LegacyRng::new(11);
        a.settle_and_draw(-0.6, &mut rng).unwrap();
        for k in 0..40 {
            a.settle_and_draw(0.08, &mut rng).unwrap();
            if k % 5 == 0 {
                a.drain_by_pixel(&mut b.vessel, 6, mode).unwrap();
                b.settle_and_draw(0.01, &mut rng).unwrap();
            }
            if k == 20 {
                b.vessel.pour_by_volume(&mut a.vessel, 0.05).unwrap();
            }
        }
        let after = totals(&[&a.vessel, &b.vessel], &names);
        for (x, y) in before.iter().zip(&after) {
            assert!((x - y).abs() < 1e-9 * x.max(1.0), "{mode:?}: {before:?} -> {after:?}");
        }
        assert!(b.vessel.mol("H2O") > 0.0, "drain moved nothing");
        // Solute tables stay consistent with the amounts.
        for v in [&a.vessel, &b.vessel] {
            for (name, row) in v.solute_table() {
                let sum: f64 = row.iter().sum();
                assert!((sum - v.mol(name)).abs() < 1e-6, "{name}: {sum} vs {}", v.mol(name));
            }
        }
    }
}

#[test]
fn overflow_is_the_only_loss() {
    let cat = catalog();
    let mut a = two_solvents(&cat, 0.5);
    let mut b = Vessel::new("small", 0.1);
    let filled = a.vessel.filled_volume();
    let water_before = a.vessel.mol("H2O");
    a.vessel.pour_by_volume(&mut b, 0.3).unwrap();
    // 0.3 L poured into 0.1 L: the receiver keeps exactly its capacity, the rest is lost.
    assert!((b.filled_volume() - 0.1).abs() < 1e-12);
    let kept = (a.vessel.mol("H2O") + b.mol("H2O")) / water_before;
    assert!((kept - (1.0 - 0.2 / filled)).abs() < 1e-9, "{kept}");
}

#[test]
fn corrected_drain_counts_pixels_in_the_vessel_capacity() {
    // A 2 L vessel: one pixel is 0.02 L when corrected, 0.01 L in the original.
    let cat = catalog();
    let run = |mode| {
        let mut v = Vessel::new("big", 2.0);
        v.add(cat.material("H2O").unwrap(), 40.0).unwrap();
        let mut lv = LayeredVessel::new(v);
        let mut rng = LegacyRng::new(5);
        for _ in 0..50 {
            lv.settle_and_draw(0.16, &mut rng).unwrap();
        }
        let mut out = Vessel::new("out", 2.0);
        lv.drain_by_pixel(&mut out, 10, mode).unwrap();
        out.filled_volume()
    };
    let original = run(LayerMode::ChemGymRL);
    let corrected = run(LayerMode::Corrected);
    assert!((corrected / original - 2.0).abs() < 0.05, "{original} {corrected}");
    assert!((corrected - 0.2).abs() < 0.03, "{corrected}");
}

/// One `mix` event and the original's results after it: t, the Na⁺ row, the layer variances,
/// layer volumes and centres (float32).
type MixRecord = (f64, [f32; 2], [f32; 3], [f32; 3], [f32; 3]);

#[test]
fn shaking_and_settling_give_the_original_float32_values_bit_for_bit() {
    // The water/oil extraction vessel after reset (seed 0), 0.3 L of water poured in, then the
    // original's `mix` events. Expected: a transcription of the original (`separate.mix` under
    // numba 0.68.1, float32 arrays) run on the same vessel. gomdp's `mix` in f64 (rounding only
    // inputs and outputs) missed the first settled Na⁺ row by one float32 ulp.
    use gomdp_chem::{ExtractBench, ExtractConfig, ExtractKind, Kernels};
    use gomdp_core::Env;
    let expected: [MixRecord; 8] = [
        (0.0, [1.0, 0.0], [0.33333334, 0.33333334, 0.28901735], [0.18117782, 0.3, 0.5188222], [0.5, 0.5, 0.56237847]),
        (-0.6, [1.0, 0.0], [0.33333334, 0.33333334, 0.33333334], [0.18117782, 0.3, 0.5188222], [0.5, 0.5, 0.5]),
        (-0.2, [1.0, 0.0], [0.33333334, 0.33333334, 0.33333334], [0.18117782, 0.3, 0.5188222], [0.5, 0.5, 0.5]),
        (0.01, [0.26194635, 0.7380536], [0.33232424, 0.29903927, 0.19801134], [0.14456081, 0.33661702, 0.51882225], [0.49968922, 0.45406234, 0.69047713]),
        (0.01, [0.2285288, 0.7714712], [0.3293175, 0.22211441, 0.16273174], [0.14290288, 0.33827496, 0.5188222], [0.4987742, 0.35139197, 0.7401361]),
        (0.16, [0.113026716, 0.88697326], [0.13530761, 0.08571429, 0.16241004], [0.13717246, 0.34400535, 0.51882213], [0.4414725, 0.17200267, 0.7405889]),
        (0.01, [0.11255004, 0.88745], [0.123699374, 0.08571429, 0.16241004], [0.13714881, 0.344029, 0.5188222], [0.43805003, 0.1720145, 0.7405889]),
        (5.0, [0.110871755, 0.88912827], [0.037589967, 0.08571429, 0.16241004], [0.13706554, 0.34411228, 0.5188222], [0.41264504, 0.17205614, 0.7405889]),
    ];
    let mut env = ExtractBench::new(ExtractKind::WaterOilV0, &ExtractConfig::new(DataSet::ChemGymRL)).unwrap();
    env.reset(Some(0)).unwrap();
    for kernels in [Kernels::Fast, Kernels::Reference] {
        let mut ev = env.vessels()[0].clone();
        let mut water = env.vessels()[4].vessel.clone();
        water.pour_by_volume(&mut ev.vessel, 0.3).unwrap();
        for (k, (t, na, var, vol, pos)) in expected.iter().enumerate() {
            ev.mix_with(*t, kernels).unwrap();
            let f = |x: &[f64]| x.iter().map(|v| *v as f32).collect::<Vec<f32>>();
            let row = f(&ev.vessel.solute_table().iter().find(|(n, _)| n == "Na").unwrap().1);
            assert_eq!(row, na.to_vec(), "{kernels:?} event {k} (t {t}): Na row");
            assert_eq!(f(ev.layers.variances()), var.to_vec(), "{kernels:?} event {k}: variances");
            assert_eq!(f(ev.layers.layer_volumes()), vol.to_vec(), "{kernels:?} event {k}: layer volumes");
            assert_eq!(f(ev.layers.positions()), pos.to_vec(), "{kernels:?} event {k}: centres");
        }
    }
}
