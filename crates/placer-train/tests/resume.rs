//! A bootstrap run interrupted after an iteration (with a half-trained
//! generator left in `work/`) and resumed ends exactly where an
//! uninterrupted run with the same seed ends: same programs, same metrics;
//! so does one killed while it replaced its generator folder.

use placer_infer::encode::Vocabulary;
use placer_train::bootstrap::{IterationRecord, bootstrap};

mod common;
use common::{four_pairs, tiny_config, tiny_dataset};

fn without_times(records: &[IterationRecord]) -> Vec<IterationRecord> {
    records
        .iter()
        .cloned()
        .map(|mut r| {
            r.seconds = Default::default();
            r
        })
        .collect()
}

#[test]
fn killed_and_resumed_equals_uninterrupted() {
    let (d, pairs) = tiny_dataset();
    let sets = four_pairs(&pairs);
    let config = tiny_config(Vocabulary::new(d.categories.clone()).num_categories());
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path();
    let (a, b) = (root.join("straight"), root.join("interrupted"));
    let quiet = &mut |_: &placer_train::bootstrap::RunEvent| {};
    let straight = bootstrap(&config, &d, &sets, &a, 2, false, quiet).unwrap();
    bootstrap(&config, &d, &sets, &b, 1, false, quiet).unwrap();
    // The kill: iteration 2 had started training when the process died.
    std::fs::write(
        b.join("work/generator/progress.json"),
        "{\"epochs_done\": 99, \"hist",
    )
    .unwrap();
    // ... and had set iteration 1's generator aside to rename the next in.
    let generator = b.join("generator");
    std::fs::rename(&generator, placer_scene::set_aside_name(&generator)).unwrap();
    let resumed = bootstrap(&config, &d, &sets, &b, 2, true, quiet).unwrap();
    assert_eq!(straight.len(), 3);
    assert_eq!(without_times(&straight), without_times(&resumed));
    let programs = |dir: &std::path::Path| {
        let state: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("state.json")).unwrap())
                .unwrap();
        state["programs"].clone()
    };
    assert_eq!(programs(&a), programs(&b));
    // Resuming with other settings is refused.
    let mut other = config.clone();
    other.search.accept.threshold = 0.5;
    assert!(bootstrap(&other, &d, &sets, &b, 3, true, quiet).is_err());
    // A state whose program does not parse is an error naming it, not a panic.
    let state_path = b.join("state.json");
    let mut state: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&state_path).unwrap()).unwrap();
    let first = state["programs"]
        .as_array()
        .unwrap()
        .iter()
        .position(|p| p.is_string())
        .unwrap();
    state["programs"][first] = serde_json::json!("attach(wall0,");
    std::fs::write(&state_path, state.to_string()).unwrap();
    let e = bootstrap(&config, &d, &sets, &b, 3, true, quiet).unwrap_err();
    let e = e.to_string();
    assert!(
        e.contains("state.json") && e.contains("does not parse"),
        "{e}"
    );
    // A folder placer did not make is neither resumed nor written into.
    let user = root.join("user");
    std::fs::create_dir_all(user.join("generator")).unwrap();
    std::fs::write(user.join("generator/keep.txt"), "mine").unwrap();
    for resume in [false, true] {
        let e = bootstrap(&config, &d, &sets, &user, 1, resume, quiet).unwrap_err();
        assert!(e.to_string().contains(".placer-run"), "{e}");
    }
    assert_eq!(
        std::fs::read_to_string(user.join("generator/keep.txt")).unwrap(),
        "mine"
    );
    assert_eq!(std::fs::read_dir(&user).unwrap().count(), 1);
}
