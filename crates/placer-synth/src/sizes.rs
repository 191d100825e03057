//! The sizes synthesis gives new furniture: drawn from the sizes of that
//! category in that room type in the training scenes, and, as the training
//! rooms do, the size of a piece of the same category already in the room
//! as often as they share one (a set of chairs is one size). The table also
//! keeps the smallest floor on which the training rooms hold each category,
//! and synthesis draws no category for a smaller floor (world-v1 puts no
//! dining table in a living room under 20 m²).

use std::collections::BTreeMap;

use placer_scene::{Rng, Scene};
use serde::{Deserialize, Serialize};

use crate::SynthError;

/// Format tag of `sizes.json`.
pub const SIZES_FORMAT: &str = "placer-sizes/1";

/// Every distinct `[width, depth]` of one category in one room type, with
/// how often it occurs, in first-seen order.
pub type SizeCounts = Vec<([f64; 2], usize)>;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SizeTable {
    pub format: String,
    /// Per room type, per category, in the training scenes.
    pub sizes: BTreeMap<String, BTreeMap<String, SizeCounts>>,
    /// How often a piece whose category is already in its room has the
    /// size of one of those earlier pieces.
    pub shared: f64,
    /// Per room type, per category: the smallest floor area (m²) of a
    /// training room holding it. Absent (older tables): no limit.
    #[serde(default)]
    pub smallest_floor: BTreeMap<String, BTreeMap<String, f64>>,
}

fn same_size(a: [f64; 2], b: [f64; 2]) -> bool {
    (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9
}

impl SizeTable {
    /// The table of `scenes` (doors are architecture and are left out).
    pub fn from_scenes(scenes: &[Scene]) -> SizeTable {
        let mut sizes: BTreeMap<String, BTreeMap<String, SizeCounts>> = BTreeMap::new();
        let mut smallest_floor: BTreeMap<String, BTreeMap<String, f64>> = BTreeMap::new();
        let (mut repeats, mut shared) = (0usize, 0usize);
        for scene in scenes {
            let area = scene.floor().area();
            let mut seen: Vec<(&str, [f64; 2])> = Vec::new();
            for o in scene.objects.iter().filter(|o| !o.is_door()) {
                let earlier: Vec<[f64; 2]> = seen
                    .iter()
                    .filter(|(c, _)| *c == o.category)
                    .map(|s| s.1)
                    .collect();
                if !earlier.is_empty() {
                    repeats += 1;
                    shared += earlier.iter().any(|&s| same_size(s, o.size)) as usize;
                }
                seen.push((&o.category, o.size));
                let smallest = smallest_floor
                    .entry(scene.room_type.clone())
                    .or_default()
                    .entry(o.category.clone())
                    .or_insert(area);
                *smallest = smallest.min(area);
                let list = sizes
                    .entry(scene.room_type.clone())
                    .or_default()
                    .entry(o.category.clone())
                    .or_default();
                match list.iter_mut().find(|(s, _)| same_size(*s, o.size)) {
                    Some(entry) => entry.1 += 1,
                    None => list.push((o.size, 1)),
                }
            }
        }
        SizeTable {
            format: SIZES_FORMAT.to_string(),
            sizes,
            shared: if repeats == 0 {
                0.0
            } else {
                shared as f64 / repeats as f64
            },
            smallest_floor,
        }
    }

    pub fn parse(text: &str, origin: &str) -> Result<SizeTable, SynthError> {
        let table: SizeTable =
            serde_json::from_str(text).map_err(|e| SynthError::Config(format!("{origin}: {e}")))?;
        if table.format != SIZES_FORMAT {
            return Err(SynthError::Config(format!(
                "{origin}: format {:?}, expected {SIZES_FORMAT:?}",
                table.format
            )));
        }
        let bad = table
            .sizes
            .values()
            .flat_map(|c| c.values())
            .flatten()
            .any(|(s, n)| *n == 0 || !s.iter().all(|v| v.is_finite() && *v > 0.0));
        if bad || !(0.0..=1.0).contains(&table.shared) {
            return Err(SynthError::Config(format!(
                "{origin}: a size is not positive and finite, a count is 0, or `shared` is not in 0..1"
            )));
        }
        Ok(table)
    }

    /// Whether synthesis may draw `category` for `scene`: the training rooms
    /// of its type hold it, none of them on a larger floor than this one.
    pub fn allows(&self, scene: &Scene, category: &str) -> bool {
        let known = self
            .sizes
            .get(&scene.room_type)
            .is_some_and(|c| c.contains_key(category));
        let smallest = self
            .smallest_floor
            .get(&scene.room_type)
            .and_then(|c| c.get(category))
            .copied()
            .unwrap_or(0.0);
        known && scene.floor().area() >= smallest
    }

    /// A size for a new `category` piece in `scene`: an earlier piece's
    /// with probability `shared`, else one drawn from the training sizes
    /// (weighted by how often each occurs). `None` for a category the room
    /// type's training scenes never hold.
    pub fn draw(&self, scene: &Scene, category: &str, rng: &mut Rng) -> Option<[f64; 2]> {
        let list = self.sizes.get(&scene.room_type)?.get(category)?;
        let earlier: Vec<[f64; 2]> = scene
            .objects
            .iter()
            .filter(|o| o.category == category)
            .map(|o| o.size)
            .collect();
        if !earlier.is_empty() && rng.next_f64() < self.shared {
            return Some(earlier[rng.below(earlier.len())]);
        }
        let total: usize = list.iter().map(|e| e.1).sum();
        let mut pick = rng.below(total);
        for (size, n) in list {
            if pick < *n {
                return Some(*size);
            }
            pick -= n;
        }
        list.last().map(|e| e.0)
    }
}
