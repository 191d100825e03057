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
}
