//! Is the next-category model calibrated on real rooms? Per room type, the
//! summed predicted probability of each class over every prefix of the
//! given rooms (teacher forcing: the real order), against how often the
//! class comes next. A model calibrated here but not in synthesized rooms
//! drifts on its own furnishings.
//!
//! cargo run --release -p placer-synth --example next_category_calibration -- MODEL_DIR ROOMS.jsonl

use std::collections::BTreeMap;
use std::path::Path;

use placer_data::{BadLines, read_scenes_jsonl};
use placer_synth::{ROOM_TYPES, SynthModel, training_items};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, model, rooms] = args.as_slice() else {
        return Err("usage: next_category_calibration MODEL_DIR ROOMS.jsonl".into());
    };
    let model = SynthModel::find(Some(Path::new(model)), None)?;
    let (scenes, _) = read_scenes_jsonl(Path::new(rooms), BadLines::Stop)?;
    let items = training_items(&scenes, &model.placement.vocab, &model.choices);
    let mut predicted: BTreeMap<(usize, usize), f64> = BTreeMap::new();
    let mut actual: BTreeMap<(usize, usize), f64> = BTreeMap::new();
    for chunk in items.chunks(256) {
        for (item, p) in chunk.iter().zip(model.next.probabilities(chunk)?) {
            for (c, v) in p.iter().enumerate() {
                *predicted.entry((item.room_type, c)).or_default() += *v as f64;
            }
            *actual.entry((item.room_type, item.class)).or_default() += 1.0;
        }
    }
    for (r, room_type) in ROOM_TYPES.iter().enumerate() {
        println!("{room_type}: class, next in the rooms, predicted");
        for c in 0..model.choices.len() {
            let (a, p) = (
                actual.get(&(r, c)).copied().unwrap_or(0.0),
                predicted[&(r, c)],
            );
            if a > 0.0 || p > 1.0 {
                let name = model
                    .choices
                    .categories
                    .get(c)
                    .map_or("STOP", String::as_str);
                println!("  {name:20} {a:6.0} {p:8.1}");
            }
        }
    }
    Ok(())
}
