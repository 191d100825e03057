//! How pieces stand, synthesized against real (`placer eval-synth`): does a
//! synthesized nightstand stand as real nightstands do?
//!
//! A piece's *stand* is where its naive program in its finished room (every
//! other piece kept; `placer_data::naive_program`, the paper's leaves) puts
//! it: the program's `attach` and `reachable_by_arm` leaves, each wall or
//! object written as its kind, in text order. `attach(double_bed,left) &
//! attach(wall,up)` is "against a wall, at the left of a double bed". How
//! the piece turns (`face`, `align`) is left out: against a wall the wall
//! turns it, and what it faces says where the other pieces stand. Per
//! category the check compares the stands of the reference pieces with
//! those of the synthesized ones: the share standing a *usual* way (one at
//! least [`USUAL_SHARE`] of the reference pieces stand), and the total
//! variation distance of the two distributions.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use placer_data::{ExtractConfig, naive_program};
use placer_dsl::{ConstraintKind, ExecContext, LeafGrammar, Reference};
use placer_scene::{CategoryTable, Scene};
use rayon::prelude::*;
use serde::Serialize;

use crate::SynthError;

/// A stand held by at least this share of a category's reference pieces is
/// a usual one.
pub const USUAL_SHARE: f64 = 0.05;

/// The stand of a piece nothing in its room holds in place.
pub const FREE: &str = "(free)";

/// The stand of a piece without a naive program (one it overlaps, say):
/// not said to be free.
pub const NO_PROGRAM: &str = "(no naive program)";

/// One category's stands.
#[derive(Clone, Debug, Serialize)]
pub struct CategoryStands {
    pub category: String,
    pub reference_pieces: usize,
    pub synthesized_pieces: usize,
    /// Shares standing a usual way (the reference's own: in-sample).
    pub reference_usual: f64,
    pub synthesized_usual: f64,
    /// Half the summed absolute difference of the two stand distributions:
    /// 0 when they are the same, 1 when they share no stand.
    pub total_variation: f64,
    /// The reference's most common stand, and its share in each set.
    pub top_stand: String,
    pub top_reference: f64,
    pub top_synthesized: f64,
    /// Every stand at least [`USUAL_SHARE`] of either set holds, most
    /// common in the reference first: what a difference is made of.
    pub common: Vec<StandShares>,
}

/// One stand's share of a category's pieces in each set.
#[derive(Clone, Debug, Serialize)]
pub struct StandShares {
    pub stand: String,
    pub reference: f64,
    pub synthesized: f64,
}

/// Every furniture piece's stand in `rooms`, by category.
pub fn stands(
    rooms: &[&Scene],
    table: &CategoryTable,
) -> Result<BTreeMap<String, Vec<String>>, SynthError> {
    let pieces: Vec<(&Scene, usize)> = (rooms.iter())
        .flat_map(|s| {
            (0..s.objects.len())
                .filter(|&i| !s.objects[i].is_door())
                .map(move |i| (*s, i))
        })
        .collect();
    let each = (pieces.par_iter())
        .map(|&(s, i)| Ok((s.objects[i].category.clone(), stand(s, i, table)?)))
        .collect::<Result<Vec<_>, SynthError>>()?;
    let mut by: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (category, stand) in each {
        by.entry(category).or_default().push(stand);
    }
    Ok(by)
}

/// Piece `i` of `scene`'s stand among the rest of its room.
pub fn stand(scene: &Scene, i: usize, table: &CategoryTable) -> Result<String, SynthError> {
    let piece = &scene.objects[i];
    let mut rest = scene.clone();
    rest.objects.remove(i);
    let config = ExtractConfig::default();
    let ctx = ExecContext::new(
        &rest,
        table,
        &piece.as_query(),
        config.resolution,
        config.validity,
    )?;
    let grammar = LeafGrammar::paper();
    let Some(naive) = naive_program(&ctx, &rest, piece.placement(), &config, &grammar) else {
        return Ok(NO_PROGRAM.to_string());
    };
    let mut ties: Vec<String> = (naive.program.leaves().into_iter())
        .filter(|c| {
            matches!(
                c.kind,
                ConstraintKind::Attach | ConstraintKind::ReachableByArm
            )
        })
        .map(|c| {
            let kind = match c.reference {
                Reference::Wall(_) => "wall",
                Reference::Object(o) => rest.objects[o].category.as_str(),
            };
            format!("{}({kind},{})", c.kind.name(), c.direction.name())
        })
        .collect();
    ties.sort();
    Ok(match ties.is_empty() {
        true => FREE.to_string(),
        false => ties.join(" & "),
    })
}

/// Each stand's share of `stands`: counted, then divided once, so that a
/// stand of exactly [`USUAL_SHARE`] of them is usual.
fn shares(stands: &[String]) -> HashMap<&str, f64> {
    let mut c: HashMap<&str, usize> = HashMap::new();
    for s in stands {
        *c.entry(s.as_str()).or_default() += 1;
    }
    (c.into_iter())
        .map(|(s, n)| (s, n as f64 / stands.len() as f64))
        .collect()
}

/// Each category's stands in `synthesized` against `reference`, for the
/// categories the reference holds.
pub fn compare(
    reference: &BTreeMap<String, Vec<String>>,
    synthesized: &BTreeMap<String, Vec<String>>,
) -> Vec<CategoryStands> {
    let none: Vec<String> = Vec::new();
    (reference.iter())
        .map(|(category, r)| {
            let s = synthesized.get(category).unwrap_or(&none);
            let (p, q) = (shares(r), shares(s));
            let usual = |stands: &[String]| {
                let n = (stands.iter())
                    .filter(|x| share(&p, x) >= USUAL_SHARE)
                    .count();
                n as f64 / stands.len().max(1) as f64
            };
            let common = common_stands(&p, &q);
            let tv = (p.keys().chain(q.keys()).collect::<BTreeSet<_>>().iter())
                .map(|k| (share(&p, k) - share(&q, k)).abs())
                .sum::<f64>()
                / 2.0;
            // Ties go to the first in text order, so that the report is
            // the same run to run.
            let (top, top_share) = (p.iter())
                .max_by(|a, b| a.1.total_cmp(b.1).then_with(|| b.0.cmp(a.0)))
                .map(|(k, w)| (k.to_string(), *w))
                .unwrap_or_default();
            CategoryStands {
                common,
                category: category.clone(),
                reference_pieces: r.len(),
                synthesized_pieces: s.len(),
                reference_usual: usual(r),
                synthesized_usual: usual(s),
                total_variation: if s.is_empty() { 1.0 } else { tv },
                top_reference: top_share,
                top_synthesized: share(&q, &top),
                top_stand: top,
            }
        })
        .collect()
}

/// `stand`'s share in `shares` (0 where it is not there).
fn share(shares: &HashMap<&str, f64>, stand: &str) -> f64 {
    shares.get(stand).copied().unwrap_or(0.0)
}

/// The stands at least [`USUAL_SHARE`] of either set holds, most common in
/// the reference first.
fn common_stands(p: &HashMap<&str, f64>, q: &HashMap<&str, f64>) -> Vec<StandShares> {
    let keys: BTreeSet<&str> = p.keys().chain(q.keys()).copied().collect();
    let mut common: Vec<StandShares> = (keys.into_iter())
        .filter(|k| share(p, k) >= USUAL_SHARE || share(q, k) >= USUAL_SHARE)
        .map(|k| StandShares {
            stand: k.to_string(),
            reference: share(p, k),
            synthesized: share(q, k),
        })
        .collect();
    common.sort_by(|a, b| {
        (b.reference.total_cmp(&a.reference))
            .then(b.synthesized.total_cmp(&a.synthesized))
            .then_with(|| a.stand.cmp(&b.stand))
    });
    common
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(items: &[(&str, usize)]) -> Vec<String> {
        (items.iter())
            .flat_map(|(s, n)| std::iter::repeat_n(s.to_string(), *n))
            .collect()
    }

    fn bedroom() -> Scene {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/scenes/rect-bedroom.json"
        );
        placer_scene::read_scene(std::path::Path::new(path)).unwrap()
    }

    #[test]
    fn a_nightstand_stands_at_its_beds_side_and_names_it_by_kind() {
        let scene = bedroom();
        let table = CategoryTable::embedded();
        let i = (scene.objects.iter())
            .position(|o| o.category == "nightstand")
            .unwrap();
        let at_bed = stand(&scene, i, &table).unwrap();
        assert_eq!(at_bed, "attach(double_bed,right) & attach(wall,up)");
        // Moved to the far corner by the door's wall, nothing ties it to the bed.
        let mut moved = scene.clone();
        moved.objects[i].position = [3.6, 0.6];
        let alone = stand(&moved, i, &table).unwrap();
        assert!(!alone.contains("double_bed"), "{alone}");
        let by = stands(&[&scene, &moved], &table).unwrap();
        assert_eq!(by["nightstand"], vec![at_bed, alone]);
        assert_eq!(by["double_bed"].len(), 2);
    }

    #[test]
    fn the_same_stands_are_no_distance_and_disjoint_ones_all_of_it() {
        let r = BTreeMap::from([("nightstand".to_string(), set(&[("a", 8), ("b", 2)]))]);
        let same = compare(&r, &r);
        assert_eq!(same[0].total_variation, 0.0);
        assert_eq!(same[0].synthesized_usual, 1.0);
        assert_eq!(same[0].top_stand, "a");
        assert!((same[0].top_reference - 0.8).abs() < 1e-12);
        let other = BTreeMap::from([("nightstand".to_string(), set(&[("c", 3)]))]);
        let apart = compare(&r, &other);
        assert!((apart[0].total_variation - 1.0).abs() < 1e-12);
        assert_eq!(apart[0].synthesized_usual, 0.0);
        assert_eq!(apart[0].top_synthesized, 0.0);
    }

    #[test]
    fn a_rare_stand_is_not_usual() {
        // "b" is 1 of 40 reference pieces: under the usual share.
        let r = BTreeMap::from([("desk".to_string(), set(&[("a", 39), ("b", 1)]))]);
        let s = BTreeMap::from([("desk".to_string(), set(&[("a", 1), ("b", 3)]))]);
        let c = &compare(&r, &s)[0];
        assert_eq!(c.synthesized_usual, 0.25);
        assert!((c.total_variation - (0.75 - 0.025)).abs() < 1e-12);
        // Exactly the usual share is usual, whatever the count's rounding.
        let r120 = BTreeMap::from([("desk".to_string(), set(&[("a", 114), ("b", 6)]))]);
        let s1 = BTreeMap::from([("desk".to_string(), set(&[("b", 1)]))]);
        assert_eq!(compare(&r120, &s1)[0].synthesized_usual, 1.0);
        let missing = &compare(&r, &BTreeMap::new())[0];
        assert_eq!(
            (missing.synthesized_pieces, missing.total_variation),
            (0, 1.0)
        );
    }
}
