//! `placer`: the command line. Argument parsing and dispatch only; the work
//! lives in the crates under `crates/`. Every failure is printed once, on one
//! line, and exits with status 2.

mod allocator;
mod args;
mod bench;
mod data;
mod exec;
mod export;
mod import;
mod inputs;
mod outputs;
mod run;
mod search_step;
mod serve;
mod suggest;
mod synth;
mod watch;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    allocator::hold_freed_memory();
    // A panic is a bug; should one slip through, it still ends as every
    // failure does: one line, exit 2, no backtrace note.
    std::panic::set_hook(Box::new(|info| {
        let what = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        // `println!` panics when stdout cannot be written (a full disk,
        // `> /dev/full`): a failure of the output, not a bug.
        if let Some(why) = what.strip_prefix("failed printing to stdout: ") {
            eprintln!("placer: error: writing to standard output: {why}");
            std::process::exit(2);
        }
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        let line = format!(
            "placer: error: internal error{at}: {}",
            what.replace('\n', " ")
        );
        // `serve` catches a request's panic and answers 500: the server
        // must go on for every other client.
        if placer_serve::is_running() {
            eprintln!("{line} (the request got 500; still serving)");
            return;
        }
        eprintln!("{line}");
        std::process::exit(2);
    }));
    let cli = match args::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                print!("{e}");
                return ExitCode::SUCCESS;
            }
            // clap's message spans lines (what is wrong, then usage); keep the
            // part before the usage, on one line.
            let text = e.to_string();
            let what: Vec<&str> = text
                .lines()
                .map(str::trim)
                .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
                .filter(|l| !l.is_empty())
                .collect();
            eprintln!(
                "placer: error: {}",
                what.join(" ").trim_start_matches("error: ")
            );
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let message = format!("{e:#}").replace('\n', " ");
            eprintln!("placer: error: {message}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: args::Cli) -> anyhow::Result<()> {
    match cli.command {
        args::Command::Exec(a) => exec::exec(a),
        args::Command::ExecBatch(a) => exec::exec_batch(a),
        args::Command::Suggest(a) => suggest::suggest(a),
        args::Command::Train(a) => run::train(a),
        args::Command::Bootstrap(a) => run::bootstrap_command(a),
        args::Command::Extract(a) => data::extract(a),
        args::Command::Eval(a) => data::eval(a),
        args::Command::SearchStep(a) => search_step::search_step(a),
        args::Command::Bench(a) => bench::bench(a),
        args::Command::Fit(a) => data::fit(a),
        args::Command::Synthesize(a) => synth::synthesize(a),
        args::Command::EvalSynth(a) => synth::eval_synth(a),
        args::Command::TrainSynth(a) => synth::train_synth(a),
        args::Command::Serve(a) => serve::serve(a),
        args::Command::Import(a) => import::import(a),
        args::Command::Export(a) => export::export(a),
        args::Command::HalfPrecision(a) => {
            let n = placer_infer::half::write_half_precision(
                &placer_infer::layout::ModelDir::new(&a.model),
                &a.out,
            )?;
            println!(
                "{}: {n} checkpoints in half precision, from {}",
                a.out.display(),
                a.model.display()
            );
            Ok(())
        }
        args::Command::Grammar(a) => {
            use std::io::Write;
            let text = serde_json::to_string(&a.grammar.grammar())?;
            let mut out = std::io::stdout().lock();
            writeln!(out, "{text}")
                .and_then(|()| out.flush())
                .map_err(|e| anyhow::anyhow!("writing to standard output: {e}"))
        }
    }
}
