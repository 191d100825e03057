//! Training pairs in placement order: for each scene and each non-door
//! object, the partial scene is the objects before it and the query is it.

use placer_scene::{Placement, Query, Scene};

use placer_scene::Rng;

#[derive(Clone, Debug)]
pub struct TrainingPair {
    /// `SCENE_ID#OBJECT_INDEX`, stable across runs.
    pub id: String,
    pub scene: usize,
    pub object: usize,
    pub partial: Scene,
    pub query: Query,
    pub original: Placement,
}

/// Scenes held out of training for validation losses and early stopping:
/// a seeded `fraction` of them, at least [`MIN_HELD_OUT_SCENES`] (and never
/// more than half); none at `fraction` 0.
pub struct SceneSplit {
    pub train: Vec<Scene>,
    pub held_out: Vec<Scene>,
}

pub const MIN_HELD_OUT_SCENES: usize = 40;

/// Splits `scenes` (the dataset's train scenes) into [`SceneSplit`]s. The
/// split depends on the seed and the scene count only, so a
/// `--train-fraction` run holds out the same scenes as the full run.
pub fn split_scenes(scenes: &[Scene], fraction: f64, seed: u64) -> SceneSplit {
    let n = scenes.len();
    let held = if fraction <= 0.0 {
        0
    } else {
        ((n as f64 * fraction).round() as usize)
            .max(MIN_HELD_OUT_SCENES)
            .min(n / 2)
    };
    let mut order: Vec<usize> = (0..n).collect();
    // Its own stream, so the split and the fraction's draw are independent.
    Rng::new(seed ^ 0x5eed_5917).shuffle(&mut order);
    let mut is_held = vec![false; n];
    for &i in &order[..held] {
        is_held[i] = true;
    }
    let (held_out, train): (Vec<_>, Vec<_>) =
        scenes.iter().cloned().zip(is_held).partition(|(_, h)| *h);
    SceneSplit {
        train: train.into_iter().map(|(s, _)| s).collect(),
        held_out: held_out.into_iter().map(|(s, _)| s).collect(),
    }
}

/// Pairs of a seeded `fraction` of the scenes (all of them at 1.0).
pub fn training_pairs(scenes: &[Scene], fraction: f64, seed: u64) -> Vec<TrainingPair> {
    let mut chosen: Vec<usize> = (0..scenes.len()).collect();
    if fraction < 1.0 {
        Rng::new(seed).shuffle(&mut chosen);
        let keep = ((scenes.len() as f64 * fraction).round() as usize)
            .clamp(1.min(scenes.len()), scenes.len());
        chosen.truncate(keep);
        chosen.sort_unstable();
    }
    let mut out = Vec::new();
    for s in chosen {
        let scene = &scenes[s];
        for (i, o) in scene.objects.iter().enumerate() {
            if o.is_door() {
                continue;
            }
            out.push(TrainingPair {
                id: format!("{}#{i}", scene.id),
                scene: s,
                object: i,
                partial: scene.prefix(i),
                query: o.as_query(),
                original: o.placement(),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::embedded::embedded_dataset;

    #[test]
    fn pairs_follow_placement_order_and_subsample() {
        let d = embedded_dataset();
        let all = training_pairs(&d.train, 1.0, 0);
        let doors: usize = d
            .train
            .iter()
            .map(|s| s.objects.iter().filter(|o| o.is_door()).count())
            .sum();
        let objects: usize = d.train.iter().map(|s| s.objects.len()).sum();
        assert_eq!(all.len(), objects - doors);
        let p = &all[3];
        assert_eq!(p.partial.objects.len(), p.object);
        assert_eq!(p.partial.objects[..], d.train[p.scene].objects[..p.object]);
        let few = training_pairs(&d.train, 0.05, 9);
        let scenes: std::collections::BTreeSet<usize> = few.iter().map(|p| p.scene).collect();
        assert_eq!(scenes.len(), 20);
        let again: Vec<String> = training_pairs(&d.train, 0.05, 9)
            .into_iter()
            .map(|p| p.id)
            .collect();
        assert_eq!(again, few.iter().map(|p| p.id.clone()).collect::<Vec<_>>());
    }

    #[test]
    fn held_out_scenes_are_disjoint_seeded_and_bounded() {
        let d = embedded_dataset();
        let split = split_scenes(&d.train, 0.05, 3);
        assert_eq!(split.held_out.len(), MIN_HELD_OUT_SCENES);
        assert_eq!(split.train.len() + split.held_out.len(), d.train.len());
        let held: std::collections::HashSet<&str> =
            split.held_out.iter().map(|s| s.id.as_str()).collect();
        assert!(split.train.iter().all(|s| !held.contains(s.id.as_str())));
        let again = split_scenes(&d.train, 0.05, 3);
        assert!(again.held_out.iter().all(|s| held.contains(s.id.as_str())));
        let other = split_scenes(&d.train, 0.05, 4);
        assert!(other.held_out.iter().any(|s| !held.contains(s.id.as_str())));
        assert_eq!(split_scenes(&d.train, 0.2, 3).held_out.len(), 80);
        assert!(split_scenes(&d.train, 0.0, 3).held_out.is_empty());
        assert_eq!(split_scenes(&d.train[..10], 0.05, 3).held_out.len(), 5);
    }
}
