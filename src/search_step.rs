//! `placer search-step`: self-training's search measured offline on
//! evaluation pairs (crate `placer_train::offline`).

use std::path::Path;

use anyhow::{Context, Result};
use placer_data::EvalPair;
use placer_dsl::LeafGrammar;
use placer_infer::layout::ModelDir;
use placer_scene::{refuse_inputs_as_outputs, write_all_or_nothing};
use placer_train::bootstrap::BootstrapConfig;
use placer_train::offline::{TargetStep, target_steps};

use crate::args::SearchStepArgs;
use crate::inputs::{eval_pairs, model, tolerance};

pub fn search_step(args: SearchStepArgs) -> Result<()> {
    tolerance(args.tolerance)?;
    let trained = model(args.model.as_deref())?;
    let grammar = &trained.vocab.grammar;
    let config = match (&args.config, &args.model) {
        (Some(file), _) => read_config(file, grammar)?,
        (None, Some(dir)) if ModelDir::new(dir).config().is_file() => {
            read_config(&ModelDir::new(dir).config(), grammar)?
        }
        _ => BootstrapConfig::new(trained.vocab.num_categories(), 0, 1.0),
    };
    if let (Some(out), Some(config)) = (&args.programs, &args.config) {
        refuse_inputs_as_outputs(&[out.as_path()], &[config.as_path()])?;
    }
    let pairs = eval_pairs(args.pairs.as_deref())?;
    let steps = target_steps(
        &pairs,
        &trained,
        &config,
        args.steps as usize,
        args.tolerance,
        args.join_templates,
    )?;
    if let Some(out) = &args.programs {
        write_all_or_nothing(&[(out.as_path(), program_lines(&pairs, &steps)?.as_bytes())])?;
    }
    if args.json {
        println!("{}", serde_json::to_string(&steps)?);
        return Ok(());
    }
    if let Some(n) = trained.judge.as_ref().map(|j| j.count()).filter(|&n| n > 1) {
        println!("judged by the mean of {n} classifiers (classifier/ and judges/)");
    }
    for s in &steps {
        let all = s.table.all();
        println!(
            "step {}: targets precision {:.3} recall {:.3} F1 {:.3} hit {:.3} ({} programs changed; {} proposed, {} candidates, {} accepted)",
            s.step,
            all.scores.precision,
            all.scores.recall,
            all.scores.f1,
            all.scores.hit,
            s.changed,
            s.candidates.proposed,
            s.candidates.kept,
            s.candidates.accepted
        );
        if let Some(j) = &s.joined {
            let j = j.all();
            println!(
                "        joined with the templates: precision {:.3} recall {:.3} F1 {:.3} hit {:.3}",
                j.scores.precision, j.scores.recall, j.scores.f1, j.scores.hit
            );
        }
        if let Some(c) = &s.classifier {
            println!(
                "        classifier on {} judged cells ({:.0}% inside the masks): cell AUC {:.3}, candidate AUC {:.3} ({} candidates)",
                c.cells,
                100.0 * c.inside,
                c.cell_auc,
                c.candidate_auc,
                c.candidates
            );
        }
    }
    if let Some(last) = steps.last() {
        print!(
            "targets after step {} on {} pairs (t = {} m)\n{}",
            last.step,
            pairs.len(),
            args.tolerance,
            last.table.render()
        );
        if let Some(j) = &last.joined {
            print!("joined with the templates\n{}", j.render());
        }
    }
    Ok(())
}

/// One line per pair and step: the target the step left it and its scores.
fn program_lines(pairs: &[EvalPair], steps: &[TargetStep]) -> Result<String> {
    let mut text = String::new();
    for s in steps {
        for ((pair, program), (_, scores)) in pairs.iter().zip(&s.programs).zip(&s.table.per_pair) {
            let line = serde_json::json!({
                "step": s.step,
                "pair": pair.pair.id,
                "category": pair.pair.query.category,
                "program": program.as_ref().map(|p| p.to_string()),
                "scores": scores,
            });
            text.push_str(&serde_json::to_string(&line)?);
            text.push('\n');
        }
    }
    Ok(text)
}

/// The config at `path`, checked with the model's `grammar`: the search
/// runs with the model's generator, whatever grammar the file names.
fn read_config(path: &Path, grammar: &LeafGrammar) -> Result<BootstrapConfig> {
    let text = placer_scene::read_document(path)?;
    let mut config: BootstrapConfig = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a bootstrap config", path.display()))?;
    config.generator.grammar = grammar.clone();
    config
        .check()
        .with_context(|| format!("{}", path.display()))?;
    Ok(config)
}
