//! Training data of the placement classifier (paper §6): positives are
//! randomly subsampled real scenes with one object standing where it stood;
//! negatives move that object to a random collision-free cell in a random
//! orientation (so the classifier learns arrangement, not collision, which
//! the executor's validity pass already removes).

use placer_data::naive_program;
use placer_dsl::{ExecContext, Mask, Program, ValidityConfig};
use placer_model::SceneInput;
use placer_scene::Rng;
use placer_scene::{Grid, Placement, Scene};
use rayon::prelude::*;

use placer_infer::encode::{Vocabulary, scene_input};
use placer_infer::search::{Substitute, cell_placement, substitutions};

#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct ClassifierDataConfig {
    /// Positive (and as many negative) samples drawn from each scene.
    pub samples_per_scene: usize,
    /// A negative lies at least this far from the original, or faces another way.
    pub min_offset: f64,
    /// Fraction of negatives drawn from a relaxation of the original's
    /// naive program (one constraint deleted) instead of from every valid
    /// cell: the spots search proposes, which look plausible (against the
    /// same wall, facing the same way) but are not where the object stood.
    /// Absent in older configs: none.
    #[serde(default)]
    pub hard_negatives: f64,
    /// Show each sample the objects placed before the query (the partial
    /// scene a training pair and `suggest` show), instead of a random subset
    /// of all the others: a subset often drops the bed a nightstand stands
    /// by, which teaches that a nightstand against any wall is real.
    /// Absent in older configs: the subset.
    #[serde(default)]
    pub prefix_context: bool,
    /// With `prefix_context`, the fraction of samples that also see a random
    /// subset of the objects placed after the query. A prefix alone teaches
    /// the order the rooms were furnished in (chair k sees only chairs
    /// before it); the later objects show the same spot among its
    /// neighbours, while the anchors placed before (the bed) always stay.
    /// Absent in older configs: none.
    #[serde(default)]
    pub later_context: f64,
    /// No negative within `min_offset` of where another object of the
    /// query's category stands in the full scene: a room's other chairs and
    /// bookshelves show spots that are right, and a relaxation's mask, or a
    /// prefix that lacks them, would otherwise label those spots fake.
    /// Absent in older configs: off.
    #[serde(default)]
    pub spare_siblings: bool,
    /// Fraction of negatives drawn from a substitution of the original's
    /// naive program (one leaf moved to another wall, another object of its
    /// category, or the other side of its reference): the spots the
    /// search's substitutions propose, the wall away from the bed. Drawn
    /// before `hard_negatives`, which take the next share.
    /// Absent in older configs: none.
    #[serde(default)]
    pub substituted_negatives: f64,
    /// Which substitutions give those negatives: a TV stand's other walls
    /// are wrong where a nightstand's other side is right. Absent: all.
    #[serde(default, skip_serializing_if = "is_all")]
    pub substitute: Substitute,
}

fn is_all(kinds: &Substitute) -> bool {
    *kinds == Substitute::default()
}

impl Default for ClassifierDataConfig {
    fn default() -> Self {
        ClassifierDataConfig {
            samples_per_scene: 4,
            min_offset: 0.3,
            hard_negatives: 0.0,
            prefix_context: false,
            later_context: 0.0,
            spare_siblings: false,
            substituted_negatives: 0.0,
            substitute: Substitute::default(),
        }
    }
}

/// Balanced real / fake samples from `scenes`; deterministic for a seed.
pub fn classifier_samples(
    scenes: &[Scene],
    vocab: &Vocabulary,
    validity: ValidityConfig,
    resolution: f64,
    config: &ClassifierDataConfig,
    seed: u64,
) -> Vec<(SceneInput, bool)> {
    let base = Rng::new(seed);
    scenes
        .par_iter()
        .enumerate()
        .flat_map_iter(|(s, scene)| {
            let mut rng = base.fork(s as u64);
            let furniture: Vec<usize> = (0..scene.objects.len())
                .filter(|&i| !scene.objects[i].is_door())
                .collect();
            let mut out = Vec::new();
            if furniture.is_empty() {
                return out.into_iter();
            }
            for _ in 0..config.samples_per_scene {
                let q = furniture[rng.below(furniture.len())];
                let partial = sample_context(scene, q, config, &mut rng);
                let o = &scene.objects[q];
                let query = o.as_query();
                let original = o.placement();
                out.push((scene_input(&partial, vocab, &query, Some(original)), true));
                let Ok(ctx) =
                    ExecContext::new(&partial, &vocab.table, &o.as_query(), resolution, validity)
                else {
                    continue;
                };
                let spared: Vec<[f64; 2]> = if config.spare_siblings {
                    (scene.objects.iter().enumerate())
                        .filter(|&(i, s)| i != q && s.category == o.category)
                        .map(|(_, s)| s.position)
                        .collect()
                } else {
                    Vec::new()
                };
                let far =
                    |m: &Mask| negative_cells(m, ctx.grid(), original, &spared, config.min_offset);
                let hard = negative_source(config, &mut rng)
                    .and_then(|source| {
                        let program = naive(&ctx, &partial, original, vocab, validity)?;
                        let near =
                            source.program(&program, &partial, config.substitute, &mut rng)?;
                        Some(ctx.executor().run(&near))
                    })
                    .map(|m| far(&m))
                    .filter(|c| !c.is_empty());
                let cells = hard.unwrap_or_else(|| far(ctx.validity()));
                if cells.is_empty() {
                    continue;
                }
                let (k, i, j) = cells[rng.below(cells.len())];
                out.push((
                    scene_input(&partial, vocab, &query, Some(cell_placement(&ctx, k, i, j))),
                    false,
                ));
            }
            out.into_iter()
        })
        .collect()
}

/// The cells of `mask` a negative may take: none within `min_offset` of the
/// original in its own orientation, nor of a `spared` spot in any.
fn negative_cells(
    mask: &Mask,
    grid: &Grid,
    original: Placement,
    spared: &[[f64; 2]],
    min_offset: f64,
) -> Vec<(usize, usize, usize)> {
    mask.cells()
        .filter(|&(k, i, j)| {
            let (x, y) = (grid.x(j), grid.y(i));
            let near = |p: [f64; 2]| {
                let (dx, dy) = (x - p[0], y - p[1]);
                (dx * dx + dy * dy).sqrt() < min_offset
            };
            (k != original.orientation() || !near(original.position))
                && !spared.iter().any(|&p| near(p))
        })
        .collect()
}

/// The scene object `q` is judged in: the objects placed before it with
/// `prefix_context` (and, for a `later_context` share of the samples, a
/// random subset of those after it), else a random subset of the others
/// (doors always kept).
fn sample_context(scene: &Scene, q: usize, config: &ClassifierDataConfig, rng: &mut Rng) -> Scene {
    let kept_before = if config.prefix_context {
        if config.later_context <= 0.0 || rng.next_f64() >= config.later_context {
            return scene.prefix(q);
        }
        q
    } else {
        0
    };
    let keep = 0.3 + 0.7 * rng.next_f64();
    let mut partial = scene.clone();
    partial.objects = scene
        .objects
        .iter()
        .enumerate()
        .filter(|(i, o)| *i != q && (*i < kept_before || o.is_door() || rng.next_f64() < keep))
        .map(|(_, o)| o.clone())
        .collect();
    partial
}

/// Where a negative comes from, when not from every valid cell.
#[derive(Clone, Copy, Debug, PartialEq)]
enum NegativeSource {
    /// The naive program with one random leaf deleted.
    Relaxed,
    /// The naive program with one random leaf substituted.
    Substituted,
}

/// The source of the next negative: one draw decides between a
/// substitution, a relaxation and any valid cell (no draw when neither
/// share is set, so older configs draw as they did).
fn negative_source(config: &ClassifierDataConfig, rng: &mut Rng) -> Option<NegativeSource> {
    let (sub, hard) = (config.substituted_negatives, config.hard_negatives);
    if sub <= 0.0 && hard <= 0.0 {
        return None;
    }
    let u = rng.next_f64();
    if u < sub {
        Some(NegativeSource::Substituted)
    } else if u < sub + hard {
        Some(NegativeSource::Relaxed)
    } else {
        None
    }
}

impl NegativeSource {
    /// `program` changed by this source (`None` when it cannot be: a
    /// single leaf to delete, nothing to substitute).
    fn program(
        self,
        program: &Program,
        partial: &Scene,
        kinds: Substitute,
        rng: &mut Rng,
    ) -> Option<Program> {
        match self {
            NegativeSource::Relaxed => {
                if program.num_leaves() < 2 {
                    return None;
                }
                program.without_leaf(rng.below(program.num_leaves()))
            }
            NegativeSource::Substituted => substitutions(program, partial, kinds, 1, rng)
                .into_iter()
                .next(),
        }
    }
}

/// The original's naive program in the partial scene.
fn naive(
    ctx: &ExecContext,
    partial: &Scene,
    original: Placement,
    vocab: &Vocabulary,
    validity: ValidityConfig,
) -> Option<Program> {
    let config = placer_data::ExtractConfig {
        resolution: ctx.grid().resolution,
        validity,
        ..placer_data::ExtractConfig::default()
    };
    Some(naive_program(ctx, partial, original, &config, &vocab.grammar)?.program)
}

/// Area under the ROC curve of scores for labels (ties count half).
pub fn roc_auc(scores: &[f32], labels: &[bool]) -> f64 {
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_by(|&a, &b| scores[a].total_cmp(&scores[b]));
    let (mut rank_sum, mut i) = (0.0, 0);
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && scores[order[j + 1]] == scores[order[i]] {
            j += 1;
        }
        let mid = (i + j) as f64 / 2.0 + 1.0;
        for &o in &order[i..=j] {
            if labels[o] {
                rank_sum += mid;
            }
        }
        i = j + 1;
    }
    let pos = labels.iter().filter(|&&l| l).count() as f64;
    let neg = labels.len() as f64 - pos;
    if pos == 0.0 || neg == 0.0 {
        return 0.5;
    }
    (rank_sum - pos * (pos + 1.0) / 2.0) / (pos * neg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use placer_data::embedded_dataset;

    #[test]
    fn auc_of_perfect_and_reversed_scores() {
        assert_eq!(
            roc_auc(&[0.1, 0.2, 0.8, 0.9], &[false, false, true, true]),
            1.0
        );
        assert_eq!(
            roc_auc(&[0.9, 0.8, 0.2, 0.1], &[false, false, true, true]),
            0.0
        );
        assert_eq!(roc_auc(&[0.5, 0.5], &[false, true]), 0.5);
    }

    #[test]
    fn samples_are_balanced_and_deterministic() {
        let d = embedded_dataset();
        let vocab = Vocabulary::new(d.categories.clone());
        let samples = |cfg: &ClassifierDataConfig| {
            classifier_samples(
                &d.train[..20],
                &vocab,
                ValidityConfig::default(),
                0.05,
                cfg,
                3,
            )
        };
        let cfg = ClassifierDataConfig::default();
        let a = samples(&cfg);
        assert_eq!(a, samples(&cfg));
        let pos = a.iter().filter(|s| s.1).count();
        assert_eq!(pos, 80);
        assert!(a.len() - pos >= 70, "negatives {}", a.len() - pos);
        let hard = ClassifierDataConfig {
            hard_negatives: 1.0,
            prefix_context: true,
            ..cfg
        };
        let h = samples(&hard);
        assert_eq!(h.iter().filter(|s| s.1).count(), 80);
        assert_ne!(h, a);
        let substituted = ClassifierDataConfig {
            substituted_negatives: 1.0,
            hard_negatives: 0.0,
            ..hard
        };
        let s = samples(&substituted);
        assert_eq!(s.iter().filter(|s| s.1).count(), 80);
        assert!(s.len() - 80 >= 70, "negatives {}", s.len() - 80);
        assert_ne!(s, h);
    }

    /// Substituted negatives draw only the substitutions asked for.
    #[test]
    fn substituted_negatives_draw_the_kinds_asked_for() {
        let d = embedded_dataset();
        let scene = &d.train[0];
        assert!(scene.walls().len() > 1 && !scene.objects.is_empty());
        let program = placer_dsl::parse_program("and(attach(wall0,up),attach(obj0,left))").unwrap();
        let drawn = |kinds: Substitute| -> Vec<String> {
            let mut rng = Rng::new(3);
            (0..40)
                .filter_map(|_| {
                    NegativeSource::Substituted.program(&program, scene, kinds, &mut rng)
                })
                .map(|p| p.to_string())
                .collect()
        };
        let none = Substitute {
            walls: false,
            objects: false,
            sides: false,
            bands: false,
        };
        // Walls only keep the object's leaf; sides only keep the wall's.
        for (kinds, kept, moved) in [
            (
                Substitute {
                    walls: true,
                    ..none
                },
                "attach(obj0,left)",
                "wall0",
            ),
            (
                Substitute {
                    sides: true,
                    ..none
                },
                "attach(wall0,up)",
                "obj0,left",
            ),
        ] {
            let got = drawn(kinds);
            assert!(!got.is_empty(), "{kinds:?}");
            assert!(
                got.iter().all(|p| p.contains(kept) && !p.contains(moved)),
                "{got:?}"
            );
        }
        assert!(drawn(none).is_empty());
    }

    /// One draw splits negatives into substituted, relaxed and any-cell
    /// shares; with neither share set nothing is drawn.
    #[test]
    fn negative_sources_take_their_shares() {
        let mut rng = Rng::new(5);
        let none = ClassifierDataConfig::default();
        assert_eq!(negative_source(&none, &mut rng), None);
        assert_eq!(rng.next_f64(), Rng::new(5).next_f64(), "no draw");
        let config = ClassifierDataConfig {
            substituted_negatives: 0.2,
            hard_negatives: 0.3,
            ..none
        };
        let n = 10_000;
        let mut counts = [0usize; 3];
        for _ in 0..n {
            counts[match negative_source(&config, &mut rng) {
                Some(NegativeSource::Substituted) => 0,
                Some(NegativeSource::Relaxed) => 1,
                None => 2,
            }] += 1;
        }
        let share = |c: usize| c as f64 / n as f64;
        assert!((share(counts[0]) - 0.2).abs() < 0.02, "{counts:?}");
        assert!((share(counts[1]) - 0.3).abs() < 0.02, "{counts:?}");
        assert!((share(counts[2]) - 0.5).abs() < 0.02, "{counts:?}");
    }

    #[test]
    fn negatives_keep_away_from_the_original_and_spared_spots() {
        let grid = Grid {
            xmin: 0.0,
            ymin: 0.0,
            resolution: 0.1,
            width: 40,
            height: 20,
        };
        let mut mask = Mask::empty(grid.width, grid.height);
        (0..4).for_each(|k| mask.fill_orientation(k));
        let original = Placement {
            position: [1.0, 1.0],
            heading: 90.0,
        };
        let spared = [[3.0, 1.0]];
        let dist = |(i, j): (usize, usize), p: [f64; 2]| (grid.x(j) - p[0]).hypot(grid.y(i) - p[1]);
        let plain = negative_cells(&mask, &grid, original, &[], 0.3);
        let cells = negative_cells(&mask, &grid, original, &spared, 0.3);
        for &(k, i, j) in &cells {
            assert!(
                dist((i, j), spared[0]) >= 0.3,
                "spared in every orientation"
            );
            assert!(k != original.orientation() || dist((i, j), original.position) >= 0.3);
        }
        // The original's spot stays a negative in the other orientations,
        // and sparing removes exactly the disk around the sibling.
        assert!(
            cells
                .iter()
                .any(|&(k, i, j)| k != original.orientation()
                    && dist((i, j), original.position) < 0.1)
        );
        let disk = plain
            .iter()
            .filter(|&&(_, i, j)| dist((i, j), spared[0]) < 0.3)
            .count();
        assert!(disk > 0);
        assert_eq!(cells.len() + disk, plain.len());
    }

    #[test]
    fn a_prefix_context_is_what_was_placed_before() {
        let d = embedded_dataset();
        let scene = &d.train[0];
        let q = scene.objects.len() - 1;
        let mut rng = Rng::new(1);
        let prefix = ClassifierDataConfig {
            prefix_context: true,
            ..ClassifierDataConfig::default()
        };
        assert_eq!(
            sample_context(scene, q, &prefix, &mut rng).objects,
            scene.objects[..q]
        );
        let with_later = ClassifierDataConfig {
            later_context: 1.0,
            ..prefix
        };
        let big = d.train.iter().find(|s| s.objects.len() >= 8).unwrap();
        let mut later_seen = 0;
        for _ in 0..20 {
            let c = sample_context(big, 3, &with_later, &mut rng);
            assert_eq!(c.objects[..3], big.objects[..3], "the prefix always stays");
            assert!(c.objects[3..].iter().all(|o| big.objects[4..].contains(o)));
            later_seen += c.objects.len() - 3;
        }
        assert!(later_seen > 0, "later objects are shown");
        let subset = sample_context(scene, 0, &ClassifierDataConfig::default(), &mut rng);
        assert!(subset.objects.len() < scene.objects.len());
        assert!(
            subset
                .objects
                .iter()
                .all(|o| scene.objects[1..].contains(o))
        );
    }
}
