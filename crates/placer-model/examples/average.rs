//! Averages checkpoints weight by weight (see `average_checkpoints`):
//!
//!     cargo run --release --locked -p placer-model --example average -- OUT IN1 IN2 ...

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        eprintln!("average: OUT and at least two checkpoint folders are needed");
        std::process::exit(2);
    }
    let from: Vec<&std::path::Path> = args[1..].iter().map(std::path::Path::new).collect();
    if let Err(e) = placer_model::average_checkpoints(&from, std::path::Path::new(&args[0])) {
        eprintln!("average: {e}");
        std::process::exit(2);
    }
}
