//! Layer separation physics (thesis eqs. 8.9-8.12, spec §5a-5b): equilibrium partition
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
