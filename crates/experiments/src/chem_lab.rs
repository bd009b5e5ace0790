//! Chapter 6, part 2 in the report: the extraction bench's heuristics against the original
//! ChemGymRL's returns, and the lab workflows RxN -> ExT -> DiT and RxN -> DiT (thesis §6.3.2).

use gomdp_chem::{DataSet, ExtractBench, ExtractConfig, ExtractKind, LabConfig, Workflow, run_workflow, wurtz_extract_heuristic};
use gomdp_core::{Action, Env};

use crate::error::{Error, Result};
use crate::report::{ReproduceContext, Section, Table};

fn chem_err(e: impl std::fmt::Display) -> Error {
    Error::Config(format!("chemistry lab: {e}"))
}

/// The return of one extraction episode replaying `actions` from `seed`.
fn extraction_return(data: DataSet, seed: u64, actions: &[usize]) -> Result<(String, f64)> {
    let mut env = ExtractBench::new(ExtractKind::WurtzV2, &ExtractConfig::new(data)).map_err(chem_err)?;
    env.reset(Some(seed))?;
    let target = env.target().to_owned();
    let mut total = 0.0;
    for &a in actions {
        let (_, r, terminated, truncated, _) = env.step(&Action::Discrete(a))?;
        total += r;
        if terminated || truncated {
            break;
        }
    }
    Ok((target, total))
}

/// Runs the part-2 chemistry section of the report.
pub fn reproduce(ctx: &ReproduceContext) -> Result<Section> {
    // Spec §9: seeds 2 and 9 of the original draw dodecane and NaCl; its level-2 and level-3
    // heuristic returns for them.
    let reference = [(2u64, 0.510567, 0.654272), (9, 0.411101, 0.493511)];
    let mut ext_rows = Vec::new();
    for (i, (seed, l2, l3)) in reference.iter().enumerate() {
        let (target, r2) = extraction_return(DataSet::ChemGymRL, *seed, &wurtz_extract_heuristic(2))?;
        let (_, r3) = extraction_return(DataSet::ChemGymRL, *seed, &wurtz_extract_heuristic(3))?;
        let (_, c3) = extraction_return(DataSet::Corrected, *seed, &wurtz_extract_heuristic(3))?;
        ext_rows.push(vec![
            target,
            format!("{r2:.6}"),
            format!("{l2:.6}"),
            format!("{r3:.6}"),
            format!("{l3:.6}"),
            format!("{c3:.6}"),
        ]);
        (ctx.progress)("extraction heuristics", i as u64 + 1, reference.len() as u64);
    }
    let mut wf_rows = Vec::new();
    let cases = [
        (DataSet::ChemGymRL, Workflow::Full),
        (DataSet::ChemGymRL, Workflow::Shortcut),
        (DataSet::Corrected, Workflow::Full),
        (DataSet::Corrected, Workflow::Shortcut),
    ];
    for (i, (data, workflow)) in cases.iter().enumerate() {
        let config = LabConfig { seed: ctx.seed, ..LabConfig::new(*data) };
        let report = run_workflow(&config, *workflow, Vec::new()).map_err(chem_err)?;
        let stages: Vec<String> =
            report.stages.iter().map(|s| format!("{:?} {:.3} mol, purity {:.3}", s.bench, s.output.target_mol, s.output.purity)).collect();
        wf_rows.push(vec![
            format!("{data:?}"),
            format!("{workflow:?}"),
            stages.join(" -> "),
            format!("{:.4}", report.product.target_mol),
            format!("{:.4}", report.product.purity),
        ]);
        (ctx.progress)("lab workflows", i as u64 + 1, cases.len() as u64);
    }
    Ok(Section {
        title: "Chapter 6: extraction, distillation and the lab".into(),
        body: "The extraction bench (GenWurtzExtract-v2) replays the original's level-2 and level-3 heuristics; in \
               `chemgymrl` mode (the original's data and quirks, the layer image drawn from MT19937 seeded with the \
               reset seed) the returns reproduce the original's to 1e-6. The lab hands one vessel from bench to bench \
               (thesis §6.3.2): each bench is driven by its heuristic and passes on the working vessel holding the most \
               dodecane. With the original's data the distillation step barely purifies, because of the data set's \
               diethyl-ether heat capacity; the `corrected` data set fixes it. See docs/chem-lab.md."
            .into(),
        tables: vec![
            Table {
                caption: "Extraction-bench heuristic returns against the original ChemGymRL (spec §9), and in corrected mode".into(),
                header: ["target", "level 2", "original", "level 3", "original", "level 3 corrected"].map(String::from).to_vec(),
                rows: ext_rows,
            },
            Table {
                caption: "Lab workflows for dodecane, heuristic bench agents: amount and absolute purity handed on by each bench".into(),
                header: ["data set", "workflow", "benches", "dodecane (mol)", "purity"].map(String::from).to_vec(),
                rows: wf_rows,
            },
        ],
        figures: vec![],
    })
}
