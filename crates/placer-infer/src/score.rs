//! The judge's scores of many placements at once, for the search. Each
//! distinct input is scored once: cells are drawn with replacement, and the
//! candidates of one pair (relaxations of each other) share most of their
//! cells. The distinct inputs go to the judge in chunks of similar
//! token counts, since a chunk is padded to its longest scene.

use std::collections::HashMap;

use placer_model::backend::side_by_side;
use placer_model::{ObjectToken, SceneInput};

use crate::InferError;
use crate::judge::Judge;

/// Inputs per classifier call (one call per core at a time).
const CHUNK: usize = 512;

/// The judge's mean real-probability over each group of placements
/// (1 for an empty group: a candidate not judged), batched over all
/// groups.
pub fn mean_scores(judge: &Judge, groups: Vec<Vec<SceneInput>>) -> Result<Vec<f32>, InferError> {
    Ok(group_scores(judge, groups)?
        .iter()
        .map(|g| mean_score(g))
        .collect())
}

/// The mean of one candidate's placement scores, which the accept rule
/// compares (1 for none: a candidate not judged).
pub fn mean_score(scores: &[f32]) -> f32 {
    if scores.is_empty() {
        1.0
    } else {
        scores.iter().sum::<f32>() / scores.len() as f32
    }
}

/// The judge's real-probability of every placement of each group,
/// batched over all groups.
pub fn group_scores(
    judge: &Judge,
    groups: Vec<Vec<SceneInput>>,
) -> Result<Vec<Vec<f32>>, InferError> {
    let sizes: Vec<usize> = groups.iter().map(Vec::len).collect();
    let (distinct, of_input) = distinct(groups.into_iter().flatten());
    let probs = scores(judge, distinct)?;
    let mut at = 0;
    Ok(sizes
        .into_iter()
        .map(|n| {
            let group = &of_input[at..at + n];
            at += n;
            group.iter().map(|&d| probs[d]).collect()
        })
        .collect())
}

/// The classifier's probability for each input, scored in chunks of
/// inputs of similar length (shortest first, ties in input order).
fn scores(judge: &Judge, inputs: Vec<SceneInput>) -> Result<Vec<f32>, InferError> {
    let mut order: Vec<usize> = (0..inputs.len()).collect();
    order.sort_by_key(|&i| inputs[i].tokens.len());
    let mut slots: Vec<Option<SceneInput>> = inputs.into_iter().map(Some).collect();
    let by_length: Vec<SceneInput> = order.iter().filter_map(|&i| slots[i].take()).collect();
    let chunks: Vec<&[SceneInput]> = by_length.chunks(CHUNK).collect();
    let sorted: Vec<f32> = side_by_side(&chunks, |chunk| judge.score(chunk))
        .into_iter()
        .collect::<Result<Vec<Vec<f32>>, _>>()?
        .concat();
    let mut probs = vec![0.0; order.len()];
    for (&i, p) in order.iter().zip(sorted) {
        probs[i] = p;
    }
    Ok(probs)
}

/// The distinct inputs in first-seen order, and for each input its index
/// among them. Equal means equal bit for bit, so an input and its copy
/// would get the same score anyway.
fn distinct(inputs: impl Iterator<Item = SceneInput>) -> (Vec<SceneInput>, Vec<usize>) {
    let mut seen: HashMap<Vec<u32>, usize> = HashMap::new();
    let mut out = Vec::new();
    let of_input = inputs
        .map(|input| {
            *seen.entry(key(&input)).or_insert_with(|| {
                out.push(input);
                out.len() - 1
            })
        })
        .collect();
    (out, of_input)
}

/// Every field of an input, as bits.
fn key(input: &SceneInput) -> Vec<u32> {
    let mut k = Vec::with_capacity(2 + input.tokens.len() * 9);
    k.push(input.tokens.len() as u32);
    k.push(input.query as u32);
    for (i, t) in input.tokens.iter().enumerate() {
        let ObjectToken {
            category,
            size,
            position,
            heading_rad,
            holds_humans,
        } = *t;
        let flags = u32::from(holds_humans)
            | u32::from(input.referenceable[i]) << 1
            | u32::from(input.holds_humans_ref[i]) << 2;
        k.extend([category, flags, heading_rad.to_bits()]);
        k.extend(size.iter().chain(&position).map(|v| v.to_bits()));
    }
    k
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// `n` tokens at x = 0, 1, … and the query at `x`.
    pub(crate) fn input(x: f32, n: usize) -> SceneInput {
        let token = |x: f32| ObjectToken {
            category: 1,
            size: [1.0, 0.5],
            position: [x, 0.0],
            heading_rad: 0.0,
            holds_humans: false,
        };
        let mut tokens: Vec<ObjectToken> = (0..n).map(|i| token(i as f32)).collect();
        tokens.push(token(x));
        SceneInput {
            query: n,
            referenceable: (0..=n).map(|i| i < n).collect(),
            holds_humans_ref: vec![false; n + 1],
            tokens,
        }
    }

    #[test]
    fn copies_are_one_input_and_every_field_counts() {
        let a = input(0.5, 3);
        let mut flag = a.clone();
        flag.holds_humans_ref[0] = true;
        let mut zero = a.clone();
        zero.tokens[3].position[0] = -0.0;
        let all = vec![
            a.clone(),
            input(0.25, 3),
            a.clone(),
            flag,
            zero,
            input(0.5, 4),
        ];
        let (d, of) = distinct(all.into_iter());
        assert_eq!(of, vec![0, 1, 0, 2, 3, 4]);
        assert_eq!(d.len(), 5);
        assert_eq!(key(&d[0]), key(&a));
    }

    /// Scores by group, deduplicated and reordered by length, are each
    /// group's mean of the inputs scored one by one.
    #[test]
    fn grouped_scores_are_the_means_of_single_scores() {
        use placer_model::{Classifier, ClassifierConfig, backend};
        let config = ClassifierConfig::new(4);
        let classifier = Classifier::new(config, &backend::inference_device());
        let judge = Judge::one(classifier.clone());
        let groups = vec![
            vec![input(0.5, 3), input(1.5, 5), input(0.5, 3)],
            vec![],
            vec![input(2.0, 1)],
            vec![input(1.5, 5), input(0.25, 3)],
        ];
        let means = mean_scores(&judge, groups.clone()).unwrap();
        assert_eq!(means[1], 1.0);
        for (g, m) in groups.iter().zip(&means).filter(|(g, _)| !g.is_empty()) {
            let alone: f32 = g
                .iter()
                .map(|i| classifier.score(std::slice::from_ref(i)).unwrap()[0])
                .sum::<f32>()
                / g.len() as f32;
            assert!((alone - m).abs() < 1e-5, "{alone} against {m}");
        }
        assert!(means[0] != means[3], "distinct groups, distinct scores");
    }
}
