//! Throughput report (ignored by default: it takes a minute or two).
//! Run: `CARGO_TARGET_DIR=/work/target-model cargo test -p placer-model --test bench -- --ignored --nocapture`

#[test]
#[ignore]
fn bench_report() {
    let infer = placer_model::bench::bench_infer(20).unwrap();
    eprintln!("{infer:#?}");
    let train = placer_model::bench::bench_train(3).unwrap();
    eprintln!("{train:#?}");
}
