//! The classifier judged where the search uses it: its scores on the cells
//! of the candidates a step proposes, labelled in or out by each pair's
//! exhaustive mask. A classifier that cannot rank these cells lets the
//! search accept the wrong wall whatever its held-out accuracy on random
//! negatives.

use std::collections::BTreeMap;

use placer_data::EvalPair;
use placer_infer::accept::Origin;
use placer_infer::search::mean_score;
use serde::Serialize;

use crate::bootstrap::step::Judged;
use crate::classifier_data::roc_auc;

/// ROC-AUC of the classifier on judged cells, overall and per category.
#[derive(Debug, Serialize, PartialEq)]
pub struct CellAudit {
    /// Placements scored (of proposed and substituted candidates).
    pub cells: usize,
    /// The share of them inside the pair's mask.
    pub inside: f64,
    /// Cell scores against cell labels.
    pub cell_auc: f64,
    /// Candidates judged, and the AUC of their mean scores against whether
    /// most of their scored cells lie inside the mask: the accept rule's
    /// own decision.
    pub candidates: usize,
    pub candidate_auc: f64,
    /// Per query category: cells scored, share inside, cell AUC.
    pub by_category: BTreeMap<String, (usize, f64, f64)>,
}

/// Audits `judged` (per pair of `ids`, an index into `pairs`).
pub fn audit(pairs: &[EvalPair], ids: &[usize], judged: &[Vec<Judged>]) -> CellAudit {
    let mut cells: BTreeMap<&str, (Vec<f32>, Vec<bool>)> = BTreeMap::new();
    let (mut means, mut majority) = (Vec::new(), Vec::new());
    for (&i, pair) in ids.iter().zip(judged) {
        let p = &pairs[i];
        let at = cells.entry(p.pair.query.category.as_str()).or_default();
        for j in pair.iter().filter(|j| judged_by_rule(j.origin)) {
            let inside: Vec<bool> = (j.cells.iter())
                .map(|&(k, r, c)| p.truth.get(k, r, c))
                .collect();
            if inside.is_empty() {
                continue;
            }
            at.0.extend(&j.scores);
            means.push(mean_score(&j.scores));
            majority.push(2 * inside.iter().filter(|&&b| b).count() > inside.len());
            at.1.extend(inside);
        }
    }
    let share = |l: &[bool]| l.iter().filter(|&&b| b).count() as f64 / l.len().max(1) as f64;
    let (all_scores, all_labels): (Vec<f32>, Vec<bool>) = (cells.values())
        .flat_map(|(s, l)| s.iter().copied().zip(l.iter().copied()))
        .unzip();
    CellAudit {
        cells: all_labels.len(),
        inside: share(&all_labels),
        cell_auc: roc_auc(&all_scores, &all_labels),
        candidates: means.len(),
        candidate_auc: roc_auc(&means, &majority),
        by_category: (cells.iter())
            .filter(|(_, (_, l))| !l.is_empty())
            .map(|(c, (s, l))| (c.to_string(), (l.len(), share(l), roc_auc(s, l))))
            .collect(),
    }
}

/// Whether the accept rule judges candidates of this origin (carried modes
/// are kept without a score).
fn judged_by_rule(origin: Origin) -> bool {
    matches!(origin, Origin::Proposed | Origin::Substituted)
}

#[cfg(test)]
mod tests {
    use super::*;
    use placer_data::embedded_pairs;

    /// Cells inside the first pair's mask scored high and those outside
    /// low give AUC 1; reversed, 0; carried modes are not counted; a
    /// candidate is labelled by the majority of its cells.
    #[test]
    fn labels_come_from_the_pairs_masks() {
        let pairs = embedded_pairs().unwrap();
        let p = &pairs[0];
        let truth = &p.truth;
        let (h, w) = (truth.height(), truth.width());
        let all: Vec<(usize, usize, usize)> = (0..4)
            .flat_map(|k| (0..h).flat_map(move |i| (0..w).map(move |j| (k, i, j))))
            .collect();
        let inside: Vec<_> = all
            .iter()
            .copied()
            .filter(|&(k, i, j)| truth.get(k, i, j))
            .collect();
        let outside: Vec<_> = all
            .iter()
            .copied()
            .filter(|&(k, i, j)| !truth.get(k, i, j))
            .collect();
        assert!(!inside.is_empty() && !outside.is_empty());
        let judged = |good: f32, bad: f32| {
            let cand = |cells: &[(usize, usize, usize)], s: f32, origin| Judged {
                origin,
                cells: cells[..3].to_vec(),
                scores: vec![s; 3],
            };
            vec![vec![
                cand(&inside, good, Origin::Proposed),
                cand(&outside, bad, Origin::Substituted),
                cand(&outside, good, Origin::Carried),
            ]]
        };
        let a = audit(&pairs, &[0], &judged(0.9, 0.1));
        assert_eq!((a.cells, a.candidates), (6, 2));
        assert_eq!(a.inside, 0.5);
        assert_eq!((a.cell_auc, a.candidate_auc), (1.0, 1.0));
        assert_eq!(a.by_category[&p.pair.query.category], (6, 0.5, 1.0));
        let b = audit(&pairs, &[0], &judged(0.1, 0.9));
        assert_eq!((b.cell_auc, b.candidate_auc), (0.0, 0.0));
    }
}
