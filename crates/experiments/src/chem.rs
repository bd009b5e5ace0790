//! Chapter 6 reaction-bench results that need no deep RL (thesis §6.1.2, §6.6.1): the original's
//! heuristics and random baselines against the reference returns of the original ChemGymRL
//! (docs/chemgymrl-reference.md §9), a bandit search on FictReactBandit-v1, amounts through an episode, UV-Vis spectra.

use std::path::{Path, PathBuf};

use gomdp_chem::{
    DataSet, EpisodeTrace, ReactionEnv, ReactionPolicy, Spectrometer, Spectrum, Vessel, run_episode, shared_catalog,
};
use gomdp_core::{Action, Env, EnvOptions, derive_seed};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::error::Result;
use crate::plot::{Axes, Series, line_plot};
use crate::report::{Figure, ReproduceContext, Scale, Section, Table};

/// The original's heuristic returns per target (docs/chemgymrl-reference.md §9, chemgymrl/chemgymrl@ab8227b).
pub const WURTZ_REFERENCE: [(u64, &str, f64); 7] = [
    (2, "dodecane", 0.449358),
    (10, "5-methylundecane", 0.270060),
    (3, "4-ethyldecane", 0.270394),
    (5, "5,6-dimethyldecane", 0.449440),
    (0, "4-ethyl-5-methylnonane", 0.270388),
    (1, "4,5-diethyloctane", 0.449917),
    (9, "NaCl", 2.079276),
];

/// The original's FictReact-v2 heuristic returns per target (docs/chemgymrl-reference.md §9), with a seed drawing it.
pub const FICT_REFERENCE: [(u64, &str, f64); 5] =
    [(2, "fict_E", 0.855762), (10, "fict_F", 0.996951), (3, "fict_G", 0.997040), (1, "fict_H", 0.997040), (0, "fict_I", 0.286320)];

fn options(data: DataSet) -> EnvOptions {
    EnvOptions::new().with("data", data.name())
}

fn policy_fn(policy: &mut ReactionPolicy) -> impl FnMut(&[f32]) -> Vec<f32> + '_ {
    move |obs| match policy.act(obs) {
        Action::Continuous(a) => a,
        _ => Vec::new(),
    }
}

/// One heuristic episode of `id` from `seed`.
pub fn heuristic_episode(id: &str, data: DataSet, seed: u64) -> Result<EpisodeTrace> {
    let mut env = ReactionEnv::make(id, &options(data))?;
    let mut policy = env.heuristic()?;
    Ok(run_episode(&mut env, id, seed, &mut policy_fn(&mut policy))?)
}

/// Mean return and its standard error over `seeds` for the heuristic (`random = None`) or a
/// random policy seeded per episode from `random = Some(run_seed)`.
pub fn mean_return(id: &str, data: DataSet, seeds: std::ops::Range<u64>, random: Option<u64>) -> Result<(f64, f64)> {
    let returns: Vec<f64> = seeds
        .into_par_iter()
        .map(|seed| -> Result<f64> {
            let mut env = ReactionEnv::make(id, &options(data))?;
            let mut policy = match random {
                Some(run_seed) => ReactionPolicy::random(env.action_space().flat_dim(), derive_seed(run_seed, seed)),
                None => env.heuristic()?,
            };
            Ok(run_episode(&mut env, id, seed, &mut policy_fn(&mut policy))?.episodic_return)
        })
        .collect::<Result<_>>()?;
    let n = returns.len() as f64;
    let mean = returns.iter().sum::<f64>() / n;
    let var = returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    Ok((mean, (var / n).sqrt()))
}

/// Random search on a bandit id: `pulls` uniform actions from `seed`; returns the best return and
/// its action.
pub fn bandit_search(id: &str, data: DataSet, pulls: usize, seed: u64) -> Result<(f64, Vec<f32>)> {
    let probe = ReactionEnv::make(id, &options(data))?;
    let dim = probe.action_space().flat_dim();
    let results: Vec<(f64, Vec<f32>)> = (0..pulls)
        .into_par_iter()
        .map(|pull| -> Result<(f64, Vec<f32>)> {
            let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, pull as u64));
            let action: Vec<f32> = (0..dim).map(|_| rng.random::<f32>()).collect();
            let mut env = ReactionEnv::make(id, &options(data))?;
            env.reset(Some(0))?;
            let (_, reward, _, _, _) = env.step(&Action::Continuous(action.clone()))?;
            Ok((reward, action))
        })
        .collect::<Result<_>>()?;
    Ok(results.into_iter().fold((f64::NEG_INFINITY, Vec::new()), |best, r| if r.0 > best.0 { r } else { best }))
}

/// Cross-entropy search on a bandit id: `generations` rounds of `population` pulls from a
/// Gaussian over [0, 1]^dim (clipped), refitted to the best `population / 5` each round.
/// Returns the best return seen, its action, and the total number of pulls.
pub fn bandit_cross_entropy(id: &str, data: DataSet, population: usize, generations: usize, seed: u64) -> Result<(f64, Vec<f32>, usize)> {
    let probe = ReactionEnv::make(id, &options(data))?;
    let dim = probe.action_space().flat_dim();
    let n_elite = (population / 5).max(1);
    let mut mean = vec![0.5f64; dim];
    let mut std = vec![0.35f64; dim];
    let mut best = (f64::NEG_INFINITY, Vec::new());
    for generation in 0..generations {
        let mut scored: Vec<(f64, Vec<f32>)> = (0..population)
            .into_par_iter()
            .map(|member| -> Result<(f64, Vec<f32>)> {
                let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, (generation * population + member) as u64));
                let action: Vec<f32> = (0..dim)
                    .map(|d| {
                        // Box-Muller normal draw.
                        let (u1, u2) = (1.0 - rng.random::<f64>(), rng.random::<f64>());
                        let z = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
                        (mean[d] + std[d] * z).clamp(0.0, 1.0) as f32
                    })
                    .collect();
                let mut env = ReactionEnv::make(id, &options(data))?;
                env.reset(Some(0))?;
                let (_, reward, _, _, _) = env.step(&Action::Continuous(action.clone()))?;
                Ok((reward, action))
            })
            .collect::<Result<_>>()?;
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        if scored[0].0 > best.0 {
            best = scored[0].clone();
        }
        for d in 0..dim {
            let m = scored[..n_elite].iter().map(|(_, a)| f64::from(a[d])).sum::<f64>() / n_elite as f64;
            let v = scored[..n_elite].iter().map(|(_, a)| (f64::from(a[d]) - m).powi(2)).sum::<f64>() / n_elite as f64;
            mean[d] = m;
            std[d] = v.sqrt().max(0.02);
        }
    }
    Ok((best.0, best.1, population * generations))
}

/// Plots the amount of every material in the reaction vessel through an episode.
pub fn plot_amounts(path: &Path, trace: &EpisodeTrace, dt: f64) -> Result<()> {
    let mut names: Vec<String> = Vec::new();
    for state in &trace.reaction_vessel {
        for m in &state.materials {
            if !names.contains(&m.name) {
                names.push(m.name.clone());
            }
        }
    }
    let series: Vec<Series> = names
        .iter()
        .enumerate()
        .map(|(idx, name)| {
            let points = trace
                .reaction_vessel
                .iter()
                .enumerate()
                .map(|(step, state)| (step as f64 * dt, state.materials.iter().find(|m| m.name == *name).map_or(0.0, |m| m.mol)))
                .collect();
            Series::new(name.clone(), points, idx)
        })
        .collect();
    let axes = Axes::new(format!("{} (seed {}), target {}", trace.env, trace.seed, trace.target), "reaction time (s)", "amount (mol)");
    line_plot(path, &axes, &series)
}

/// Plots UV-Vis spectra against wavelength.
pub fn plot_spectra(path: &Path, title: &str, spectra: &[(String, Spectrum)]) -> Result<()> {
    let wavelengths = Spectrum::wavelengths_nm();
    let series: Vec<Series> = spectra
        .iter()
        .enumerate()
        .map(|(idx, (name, s))| Series::new(name.clone(), wavelengths.iter().copied().zip(s.absorbance.iter().copied()).collect(), idx))
        .collect();
    let axes = Axes::new(title, "wavelength (nm)", "absorbance (clipped to [0, 1])").with_y_range(0.0, 1.05);
    line_plot(path, &axes, &series)
}

fn single_material_spectra(data: DataSet, names: &[&str], mol: f64, solvent: (&str, f64)) -> Result<Vec<(String, Spectrum)>> {
    let catalog = shared_catalog(data)?;
    let mut res = Vec::new();
    for name in names {
        let mut vessel = Vessel::new("cuvette", 1.0);
        vessel.add(catalog.material(solvent.0)?, solvent.1)?;
        vessel.add(catalog.material(name)?, mol)?;
        res.push(((*name).to_owned(), Spectrometer.measure(&vessel)));
    }
    Ok(res)
}

/// Runs the chapter 6 reaction-bench section of the report.
pub fn reproduce(ctx: &ReproduceContext) -> Result<Section> {
    let dir = ctx.subdir("chem")?;
    let rel = |p: &Path| PathBuf::from("chem").join(p.file_name().unwrap_or_default());
    let (n_seeds, n_random, pulls) = match ctx.scale {
        Scale::Quick => (200u64, 200u64, 400usize),
        Scale::Thesis => (200, 2000, 5000),
    };
    let total = 6u64;
    let mut done = 0u64;
    let mut tick = || {
        done += 1;
        (ctx.progress)("chem", done, total);
    };

    // Table: heuristic returns per target against the original.
    let mut rows = Vec::new();
    for (id, reference) in [("GenWurtzReact-v2", &WURTZ_REFERENCE[..]), ("FictReact-v2", &FICT_REFERENCE[..])] {
        for (seed, target, expect) in reference {
            let ours = heuristic_episode(id, DataSet::ChemGymRL, *seed)?;
            let corrected = heuristic_episode(id, DataSet::Corrected, *seed)?;
            rows.push(vec![
                id.to_owned(),
                (*target).to_owned(),
                seed.to_string(),
                format!("{expect:.6}"),
                format!("{:.6}", ours.episodic_return),
                format!("{:.1e}", (ours.episodic_return - expect).abs()),
                format!("{:.6}", corrected.episodic_return),
            ]);
        }
    }
    tick();
    let per_target = Table {
        caption: "Heuristic returns per target: the original ChemGymRL (docs/chemgymrl-reference.md §9) against gomdp with the `chemgymrl` data set, and with the `corrected` data set (thesis §6.6.1 baselines)".into(),
        header: ["env", "target", "seed", "original", "gomdp (chemgymrl)", "|difference|", "gomdp (corrected)"].map(String::from).to_vec(),
        rows,
    };

    // Table: means over seeds.
    let mut rows = Vec::new();
    for (id, reference) in [("GenWurtzReact-v2", "0.6187"), ("FictReact-v2", "0.8366")] {
        let (mean, se) = mean_return(id, DataSet::ChemGymRL, 0..n_seeds, None)?;
        let (corrected, _) = mean_return(id, DataSet::Corrected, 0..n_seeds, None)?;
        rows.push(vec![id.to_owned(), "heuristic".into(), format!("0-{}", n_seeds - 1), reference.into(), format!("{mean:.4} ± {se:.4}"), format!("{corrected:.4}")]);
    }
    tick();
    for (id, reference) in [("GenWurtzReact-v2", "-"), ("FictReact-v2", "0.110 ± 0.009")] {
        let seed = derive_seed(ctx.seed, 1);
        let (mean, se) = mean_return(id, DataSet::ChemGymRL, 0..n_random, Some(seed))?;
        let (corrected, _) = mean_return(id, DataSet::Corrected, 0..n_random, Some(seed))?;
        rows.push(vec![id.to_owned(), "random".into(), format!("0-{}", n_random - 1), reference.into(), format!("{mean:.4} ± {se:.4}"), format!("{corrected:.4}")]);
    }
    tick();
    let (best, _) = bandit_search("FictReactBandit-v1", DataSet::ChemGymRL, pulls, derive_seed(ctx.seed, 2))?;
    let (best_corrected, _) = bandit_search("FictReactBandit-v1", DataSet::Corrected, pulls, derive_seed(ctx.seed, 2))?;
    rows.push(vec![
        "FictReactBandit-v1".into(),
        format!("random search, {pulls} pulls (best)"),
        "0".into(),
        "0.286320 (fict_I heuristic)".into(),
        format!("{best:.4}"),
        format!("{best_corrected:.4}"),
    ]);
    let population = 40;
    let generations = pulls / population;
    let (cem, cem_action, cem_pulls) = bandit_cross_entropy("FictReactBandit-v1", DataSet::ChemGymRL, population, generations, derive_seed(ctx.seed, 3))?;
    let (cem_corrected, _, _) = bandit_cross_entropy("FictReactBandit-v1", DataSet::Corrected, population, generations, derive_seed(ctx.seed, 3))?;
    rows.push(vec![
        "FictReactBandit-v1".into(),
        format!("cross-entropy, {cem_pulls} pulls (best)"),
        "0".into(),
        "0.286320 (fict_I heuristic)".into(),
        format!("{cem:.4}"),
        format!("{cem_corrected:.4}"),
    ]);
    tick();
    let means = Table {
        caption: "Mean returns (± standard error) over reset seeds; the original's values from docs/chemgymrl-reference.md §9 (paper: ≈0.62 Wurtz, ≈0.83 fictitious)".into(),
        header: ["env", "policy", "seeds", "original", "gomdp (chemgymrl)", "gomdp (corrected)"].map(String::from).to_vec(),
        rows,
    };

    // Figures: amounts through heuristic episodes.
    let mut figures = Vec::new();
    for (id, seed, file) in [("GenWurtzReact-v2", 2, "wurtz_dodecane_amounts.png"), ("FictReact-v2", 0, "fict_I_amounts.png")] {
        let trace = heuristic_episode(id, DataSet::ChemGymRL, seed)?;
        let path = dir.join(file);
        plot_amounts(&path, &trace, 0.01)?;
        figures.push(Figure { path: rel(&path), caption: format!("Amount of every material in the reaction vessel through the heuristic {id} episode for {} (seed {seed})", trace.target) });
    }
    tick();

    // Figure: UV-Vis spectra (figure 6.2 a's form).
    let wurtz = single_material_spectra(DataSet::ChemGymRL, &["1-chlorohexane", "2-chlorohexane", "3-chlorohexane"], 0.2, ("diethyl ether", 4.0))?;
    let path = dir.join("spectra_chlorohexanes.png");
    plot_spectra(&path, "UV-Vis spectra: 0.2 mol chlorohexane in 4 mol diethyl ether", &wurtz)?;
    figures.push(Figure { path: rel(&path), caption: "UV-Vis absorption spectra of the Wurtz reactants as the characterization bench measures them (figure 6.2 a's form; the alkane products have no peaks)".into() });
    let fict = single_material_spectra(DataSet::ChemGymRL, &["fict_A", "fict_B", "fict_C", "fict_D", "fict_E", "fict_G", "fict_H", "fict_I"], 0.5, ("H2O", 30.0))?;
    let path = dir.join("spectra_fictitious.png");
    plot_spectra(&path, "UV-Vis spectra: 0.5 mol of each fictitious material in 30 mol water", &fict)?;
    figures.push(Figure { path: rel(&path), caption: "UV-Vis spectra of the fictitious materials (fict_F's only peak lies outside the window and is omitted)".into() });
    tick();

    let body = format!(
        "The reaction bench (RxN, thesis §6.1.2) is reproduced without deep RL: the original's hand-written heuristics \
         (docs/chemgymrl-reference.md §6) and a uniform random policy run on gomdp's port with the `chemgymrl` data set, whose values are the \
         original's, and with the `corrected` data set (physical values; the cross couplings get their statistical factor 2, \
         which raises the cross products' yields). Targets are drawn from the reset seed exactly as the original does \
         (MT19937, `np.random.choice`), so each row compares the same episode. Reaction kinetics (eqs. 8.6-8.8) are \
         integrated with Dormand-Prince 5(4) at the original's tolerances (rtol 1e-3, atol 1e-6). The bandit row searches \
         FictReactBandit-v1 (target fict_I, one pull = one 20-step episode) with {pulls} uniform random 9-dimensional \
         actions (run seed {}).",
        ctx.seed
    );
    let body = format!(
        "{body} The cross-entropy row refits a Gaussian to the best fifth of {population} pulls per round; its best action was \
         [{}].",
        cem_action.iter().map(|a| format!("{a:.2}")).collect::<Vec<_>>().join(", ")
    );
    Ok(Section { title: "Chapter 6: ChemGymRL reaction bench".into(), body, tables: vec![per_target, means], figures })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heuristic_rows_reproduce_the_original() {
        for (seed, target, expect) in WURTZ_REFERENCE {
            let trace = heuristic_episode("GenWurtzReact-v2", DataSet::ChemGymRL, seed).unwrap();
            assert_eq!(trace.target, target);
            assert!((trace.episodic_return - expect).abs() < 2e-5);
        }
        for (seed, target, expect) in FICT_REFERENCE {
            let trace = heuristic_episode("FictReact-v2", DataSet::ChemGymRL, seed).unwrap();
            assert_eq!(trace.target, target);
            assert!((trace.episodic_return - expect).abs() < 2e-5);
        }
    }

    #[test]
    fn random_fict_mean_agrees_with_the_original_within_its_error() {
        // docs/chemgymrl-reference.md §9: random 0.110 ± 0.009 (its standard error); ours over 400 seeds.
        let (mean, se) = mean_return("FictReact-v2", DataSet::ChemGymRL, 0..400, Some(5)).unwrap();
        assert!((mean - 0.110).abs() < 3.0 * (se * se + 0.009f64 * 0.009).sqrt(), "{mean} ± {se}");
    }

    #[test]
    fn cross_entropy_improves_on_its_first_generation() {
        let (first, _, _) = bandit_cross_entropy("FictReactBandit-v1", DataSet::ChemGymRL, 16, 1, 4).unwrap();
        let (later, action, pulls) = bandit_cross_entropy("FictReactBandit-v1", DataSet::ChemGymRL, 16, 6, 4).unwrap();
        assert_eq!(pulls, 96);
        assert_eq!(action.len(), 9);
        assert!(later >= first);
    }

    #[test]
    fn bandit_search_finds_a_positive_return() {
        let (best, action) = bandit_search("FictReactBandit-v1", DataSet::ChemGymRL, 64, 3).unwrap();
        assert_eq!(action.len(), 9);
        assert!(best > 0.0 && best.is_finite());
    }
}
