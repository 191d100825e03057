//! The location-distribution metric of `shared/spec/evaluation.md`:
//! collapse orientations, dilate by `t`, precision / recall / F1, the hit of
//! the original placement, and the oriented F1 (no collapse).

use placer_dsl::Mask;
use placer_scene::{Grid, Placement};
use serde::{Deserialize, Serialize};

use crate::extract::mask_hits;

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Scores {
    pub precision: f64,
    pub recall: f64,
    pub f1: f64,
    pub hit: f64,
    pub oriented_f1: f64,
}

impl Scores {
    pub fn mean(all: &[Scores]) -> Scores {
        let n = all.len().max(1) as f64;
        let sum = |f: fn(&Scores) -> f64| all.iter().map(f).sum::<f64>() / n;
        Scores {
            precision: sum(|s| s.precision),
            recall: sum(|s| s.recall),
            f1: sum(|s| s.f1),
            hit: sum(|s| s.hit),
            oriented_f1: sum(|s| s.oriented_f1),
        }
    }
}

/// Cell offsets within `radius` cells (centre to centre).
fn disk(radius: f64) -> Vec<(isize, isize)> {
    let r = (radius * radius + 1e-9).sqrt().floor() as isize;
    let r2 = radius * radius + 1e-9;
    let mut out = Vec::new();
    for di in -r..=r {
        for dj in -r..=r {
            if ((di * di + dj * dj) as f64) <= r2 {
                out.push((di, dj));
            }
        }
    }
    out
}

fn dilate(cells: &[bool], w: usize, h: usize, offsets: &[(isize, isize)]) -> Vec<bool> {
    let mut out = vec![false; cells.len()];
    for i in 0..h {
        for j in 0..w {
            if cells[i * w + j] {
                for &(di, dj) in offsets {
                    let (a, b) = (i as isize + di, j as isize + dj);
                    if a >= 0 && b >= 0 && (a as usize) < h && (b as usize) < w {
                        out[a as usize * w + b as usize] = true;
                    }
                }
            }
        }
    }
    out
}

/// (|P ∩ D(G)|, |P|, |G ∩ D(P)|, |G|) for one pair of boolean planes.
fn counts(p: &[bool], g: &[bool], w: usize, h: usize, offsets: &[(isize, isize)]) -> [usize; 4] {
    let dg = dilate(g, w, h, offsets);
    let dp = dilate(p, w, h, offsets);
    let both = |a: &[bool], b: &[bool]| a.iter().zip(b).filter(|(x, y)| **x && **y).count();
    [
        both(p, &dg),
        p.iter().filter(|&&x| x).count(),
        both(g, &dp),
        g.iter().filter(|&&x| x).count(),
    ]
}

fn prf(c: [usize; 4]) -> (f64, f64, f64) {
    if c[1] == 0 {
        return (0.0, 0.0, 0.0);
    }
    let precision = c[0] as f64 / c[1] as f64;
    let recall = if c[3] == 0 {
        0.0
    } else {
        c[2] as f64 / c[3] as f64
    };
    let f1 = if precision + recall > 0.0 {
        2.0 * precision * recall / (precision + recall)
    } else {
        0.0
    };
    (precision, recall, f1)
}

fn plane(m: &Mask, k: usize) -> Vec<bool> {
    let mut out = vec![false; m.width() * m.height()];
    for i in 0..m.height() {
        for j in 0..m.width() {
            out[i * m.width() + j] = m.get(k, i, j);
        }
    }
    out
}

/// The collapsed F1 of many candidate masks against one ground truth: the
/// truth's plane and its dilation are made once (what `placer fit` asks
/// thousands of times per pair). Equal to [`score`]'s `f1`.
pub(crate) struct F1Scorer {
    width: usize,
    height: usize,
    offsets: Vec<(isize, isize)>,
    truth: Vec<bool>,
    dilated_truth: Vec<bool>,
    truth_cells: usize,
}

impl F1Scorer {
    pub(crate) fn new(truth: &Mask, grid: &Grid, tolerance: f64) -> F1Scorer {
        let (width, height) = (grid.width, grid.height);
        let offsets = disk(tolerance / grid.resolution);
        let truth = truth.collapsed();
        let dilated_truth = dilate(&truth, width, height, &offsets);
        let truth_cells = truth.iter().filter(|&&x| x).count();
        F1Scorer {
            width,
            height,
            offsets,
            truth,
            dilated_truth,
            truth_cells,
        }
    }

    pub(crate) fn f1(&self, predicted: &Mask) -> f64 {
        let p = predicted.collapsed();
        let dp = dilate(&p, self.width, self.height, &self.offsets);
        let both = |a: &[bool], b: &[bool]| a.iter().zip(b).filter(|(x, y)| **x && **y).count();
        let c = [
            both(&p, &self.dilated_truth),
            p.iter().filter(|&&x| x).count(),
            both(&self.truth, &dp),
            self.truth_cells,
        ];
        prf(c).2
    }
}

/// Scores a predicted mask against the ground truth of the same grid.
pub fn score(
    predicted: &Mask,
    truth: &Mask,
    grid: &Grid,
    original: &Placement,
    tolerance: f64,
) -> Scores {
    let (w, h) = (grid.width, grid.height);
    let offsets = disk(tolerance / grid.resolution);
    let (precision, recall, f1) = prf(counts(
        &predicted.collapsed(),
        &truth.collapsed(),
        w,
        h,
        &offsets,
    ));
    let mut total = [0usize; 4];
    for k in 0..4 {
        let c = counts(&plane(predicted, k), &plane(truth, k), w, h, &offsets);
        for (t, v) in total.iter_mut().zip(c) {
            *t += v;
        }
    }
    let (_, _, oriented_f1) = prf(total);
    let hit = mask_hits(predicted, grid, original.position, tolerance, None);
    Scores {
        precision,
        recall,
        f1,
        hit: if hit { 1.0 } else { 0.0 },
        oriented_f1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shifted_square_is_forgiven_within_tolerance() {
        let grid = Grid {
            xmin: 0.0,
            ymin: 0.0,
            resolution: 0.05,
            width: 20,
            height: 20,
        };
        let mut truth = Mask::empty(20, 20);
        truth.fill_rect(0, 5, 9, 5, 9);
        let mut shifted = Mask::empty(20, 20);
        shifted.fill_rect(1, 5, 9, 7, 11);
        let original = Placement {
            position: [0.35, 0.35],
            heading: 0.0,
        };
        let s = score(&shifted, &truth, &grid, &original, 0.10);
        assert_eq!((s.precision, s.recall, s.f1), (1.0, 1.0, 1.0));
        assert_eq!(s.oriented_f1, 0.0, "wrong orientation");
        assert_eq!(s.hit, 1.0);
        let mut far = Mask::empty(20, 20);
        far.fill_rect(0, 5, 9, 8, 12);
        let s = score(&far, &truth, &grid, &original, 0.10);
        assert!((s.precision - 0.8).abs() < 1e-12 && (s.recall - 0.8).abs() < 1e-12);
        let s = score(&Mask::empty(20, 20), &truth, &grid, &original, 0.10);
        assert_eq!(s, Scores::default());
        assert_eq!(disk(2.0).len(), 13);
    }
}
