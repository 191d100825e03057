//! One self-training iteration after the first, as named phases:
//! choose pairs → sample programs → propose and split candidates → score →
//! accept and combine → fine-tune → evaluate.

use std::time::Instant;

use placer_dsl::Program;
use placer_model::{Classifier, DecodeMode, Generator, SceneInput, train_generator};
use placer_scene::Rng;
use rayon::prelude::*;

use super::config::train_config;
use super::report::{IterationRecord, Phase, Progress, Seconds, progress_bar, say};
use super::{EvalSets, Run};
use crate::TrainError;
use crate::classifier_data::cell_placement;
use crate::encode::scene_input;
use crate::predictor::ModelPredictor;
use crate::search::{
    Candidate, SearchCounts, carried_modes, combine, mean_scores, propose, split_candidates,
};

/// A searched pair's candidates (carried modes of its current program
/// included) and how many programs were proposed for it.
struct PairCandidates {
    candidates: Vec<Candidate>,
    proposed: usize,
}

/// Which iteration runs.
pub(super) struct Step {
    /// This iteration (1-based: iteration 0 is [`super::zero`]).
    pub iteration: usize,
    /// The last iteration of the run.
    pub iterations: usize,
    /// The generator's total epoch count after this iteration's fine-tune.
    pub generator_epochs: usize,
}

/// Runs one iteration: updates `programs` and fine-tunes the generator in
/// `run.dir.work_generator()`, which must hold the generator of the last
/// finished iteration.
pub(super) fn run_iteration(
    run: &Run,
    classifier: &Classifier,
    programs: &mut [Option<Program>],
    step: Step,
    sets: &EvalSets,
    progress: Progress,
) -> Result<IterationRecord, TrainError> {
    let Step {
        iteration,
        iterations,
        generator_epochs,
    } = step;
    let start = Instant::now();
    let config = run.config;
    let mut seconds = Seconds::default();
    let generator = Generator::load(run.dir.work_generator())?;
    let rng = Rng::new(config.seed ^ (iteration as u64).wrapping_mul(0x9E37_79B9));
    let chosen = choose_pairs(run, programs, &rng);
    say(
        progress,
        &format!(
            "{} iteration {iteration}/{iterations}: searching {} pairs",
            progress_bar(iteration - 1, iterations),
            chosen.len()
        ),
    );
    let search = Phase {
        what: "search",
        name: format!("iteration {iteration}/{iterations}: searching"),
        iteration,
        iterations,
        phase: 0,
        phases: 2,
        first_epoch: 1,
        epochs: 1,
    };
    search.at(progress, 0, chosen.len());
    let t = Instant::now();
    let samples = sample_programs(run, &generator, &chosen, iteration)?;
    let per_pair = propose_and_split(run, programs, &chosen, &samples, &rng);
    seconds.search = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let scores = score_candidates(run, classifier, &chosen, &per_pair, &rng)?;
    seconds.score = t.elapsed().as_secs_f64();
    let (counts, changed) = accept_and_combine(run, programs, &chosen, &per_pair, &scores);
    search.at(progress, chosen.len(), chosen.len());
    say(
        progress,
        &format!(
            "iteration {iteration}: {} proposed, {} candidates, {} accepted, {changed} programs changed",
            counts.proposed, counts.kept, counts.accepted
        ),
    );
    let t = Instant::now();
    let data = run.generator_data(programs);
    let finetune = Phase {
        what: "generator",
        name: format!("iteration {iteration}/{iterations}: fine-tuning"),
        iteration,
        iterations,
        phase: 1,
        phases: 2,
        first_epoch: generator_epochs + 1 - config.finetune_epochs.min(generator_epochs),
        epochs: config.finetune_epochs,
    };
    let (generator, _) = train_generator(
        &config.generator,
        &train_config(config, generator_epochs, config.generator_batch),
        &data,
        &[],
        Some(&run.dir.work_generator()),
        true,
        &mut finetune.watch(progress),
    )?;
    seconds.finetune = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let (val, loo) = run.evaluate(&generator, sets)?;
    seconds.eval = t.elapsed().as_secs_f64();
    seconds.total = start.elapsed().as_secs_f64();
    Ok(IterationRecord {
        iteration,
        val,
        loo_hit: loo.as_ref().map(|l| l.hit),
        loo_area: loo.as_ref().map(|l| l.area_fraction),
        programs_changed: changed,
        mean_mask_cells: run.mean_cells(programs),
        candidates: counts,
        seconds,
        classifier_accuracy: None,
        classifier_auc: None,
    })
}

/// The pairs searched this iteration: a seeded `searched_fraction` of those
/// with a program and a context, in pair order.
fn choose_pairs(run: &Run, programs: &[Option<Program>], rng: &Rng) -> Vec<usize> {
    let mut chosen: Vec<usize> = (0..run.pairs.len())
        .filter(|&i| programs[i].is_some() && run.contexts[i].is_some())
        .collect();
    rng.fork(0).shuffle(&mut chosen);
    chosen.truncate(((chosen.len() as f64) * run.config.searched_fraction).ceil() as usize);
    chosen.sort_unstable();
    chosen
}

/// `search.samples` generator samples for each chosen pair.
fn sample_programs(
    run: &Run,
    generator: &Generator,
    chosen: &[usize],
    iteration: usize,
) -> Result<Vec<Vec<Program>>, TrainError> {
    let config = run.config;
    let predictor = ModelPredictor::new(generator, &run.vocab);
    let tasks: Vec<_> = chosen.iter().map(|&i| run.task(i)).collect();
    let mut out: Vec<Vec<Program>> = vec![Vec::new(); chosen.len()];
    for s in 0..config.search.samples {
        let mode = DecodeMode::Sample {
            temperature: config.search.temperature,
            seed: config.seed ^ ((iteration * 1000 + s) as u64),
        };
        for (o, p) in out.iter_mut().zip(predictor.programs(&tasks, mode)?) {
            o.extend(p);
        }
    }
    Ok(out)
}

/// The current program, the samples and their relaxations, executed and
/// split into single-orientation candidates; the current program's own
/// modes are carried.
fn propose_and_split(
    run: &Run,
    programs: &[Option<Program>],
    chosen: &[usize],
    samples: &[Vec<Program>],
    rng: &Rng,
) -> Vec<PairCandidates> {
    let search = &run.config.search;
    chosen
        .par_iter()
        .zip(samples)
        .map(|(&i, s)| {
            let ctx = run.context(i);
            let current = programs[i].as_ref().expect("chosen pairs have programs");
            let mut r = rng.fork(1 + i as u64);
            let proposals = propose(current, s, &mut r, search);
            let mut ex = ctx.executor();
            let mut candidates = split_candidates(&mut ex, &proposals, search);
            let carried = carried_modes(&mut ex, current);
            candidates.retain(|c| !carried.iter().any(|k| k.program == c.program));
            candidates.extend(carried);
            PairCandidates {
                candidates,
                proposed: proposals.len(),
            }
        })
        .collect()
}

/// Each candidate's mean classifier score over the placements the accept
/// rule draws for it (1 for carried modes), batched over all pairs.
fn score_candidates(
    run: &Run,
    classifier: &Classifier,
    chosen: &[usize],
    per_pair: &[PairCandidates],
    rng: &Rng,
) -> Result<Vec<Vec<f32>>, TrainError> {
    let rule = &run.config.search.accept;
    let inputs: Vec<Vec<Vec<SceneInput>>> = chosen
        .par_iter()
        .zip(per_pair)
        .map(|(&i, pc)| {
            let p = &run.pairs[i];
            let ctx = run.context(i);
            let mut r = rng.fork(1_000_003 + i as u64);
            let carried: Vec<&Candidate> = pc.candidates.iter().filter(|c| c.carried).collect();
            pc.candidates
                .iter()
                .map(|c| {
                    rule.placements(c, &carried, &mut r)
                        .into_iter()
                        .map(|(k, ci, cj)| {
                            let at = cell_placement(ctx, k, ci, cj);
                            scene_input(&p.partial, &run.vocab, &p.query, Some(at))
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    let per_pair_counts: Vec<usize> = inputs.iter().map(Vec::len).collect();
    let groups: Vec<Vec<SceneInput>> = inputs.into_iter().flatten().collect();
    let mut means = mean_scores(classifier, groups)?.into_iter();
    Ok(per_pair_counts
        .into_iter()
        .map(|n| means.by_ref().take(n).collect())
        .collect())
}

/// Keeps the candidates the accept rule passes and combines them into each
/// chosen pair's new program; returns the counts and how many programs changed.
fn accept_and_combine(
    run: &Run,
    programs: &mut [Option<Program>],
    chosen: &[usize],
    per_pair: &[PairCandidates],
    scores: &[Vec<f32>],
) -> (SearchCounts, usize) {
    let search = &run.config.search;
    let mut counts = SearchCounts::default();
    let mut changed = 0;
    for ((&i, pc), s) in chosen.iter().zip(per_pair).zip(scores) {
        counts.proposed += pc.proposed;
        counts.kept += pc.candidates.iter().filter(|c| !c.carried).count();
        let accepted: Vec<&Candidate> = pc
            .candidates
            .iter()
            .zip(s)
            .filter(|(c, s)| search.accept.accepts(c, **s))
            .map(|(c, _)| c)
            .collect();
        counts.accepted += accepted.iter().filter(|c| !c.carried).count();
        let current = programs[i].as_ref().expect("chosen pairs have programs");
        let new = combine(
            current,
            &accepted,
            run.pairs[i].original,
            run.context(i),
            search,
        );
        if &new != current {
            changed += 1;
            programs[i] = Some(new);
        }
    }
    (counts, changed)
}
