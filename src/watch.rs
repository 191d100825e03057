//! The live view of a bootstrap run on stderr: on a terminal, two bars (the
//! current phase, and the whole run) with samples/s and the time left, and
//! the run's lines printed above them; elsewhere (a log, a pipe) only the
//! lines, as before.

use std::io::IsTerminal;
use std::time::Duration;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};
use placer_train::bootstrap::RunEvent;

/// Positions of the whole-run bar per iteration: the bar counts iterations in
/// thousandths so its time left follows fractions of one.
const PER_ITERATION: f64 = 1000.0;

/// Where a run's events go.
pub enum Watch {
    /// Lines to stderr.
    Lines,
    /// Bars on the terminal.
    Bars {
        multi: MultiProgress,
        phase: ProgressBar,
        run: ProgressBar,
        name: String,
    },
}

impl Watch {
    /// Bars when stderr is a terminal, lines otherwise.
    pub fn for_stderr() -> Watch {
        if !std::io::stderr().is_terminal() {
            return Watch::Lines;
        }
        let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
        let style = |template: &str| {
            ProgressStyle::with_template(template)
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .with_key("rate", |s: &ProgressState, w: &mut dyn std::fmt::Write| {
                    let _ = write!(w, "{:.0} samples/s", s.per_sec());
                })
                .progress_chars("#>-")
        };
        let phase = multi.add(ProgressBar::new(1).with_style(style(
            "{msg:32} [{bar:30}] {percent:>3}%  {rate:>15}  {eta:>4} left",
        )));
        let run = multi.add(ProgressBar::new(1).with_style(style(
            "{msg:32} [{bar:30}] {percent:>3}%  elapsed {elapsed_precise}, about {eta} left",
        )));
        run.set_message("whole run");
        for bar in [&phase, &run] {
            bar.enable_steady_tick(Duration::from_millis(500));
        }
        Watch::Bars {
            multi,
            phase,
            run,
            name: String::new(),
        }
    }

    /// Shows one event.
    pub fn show(&mut self, event: &RunEvent) {
        match (self, event) {
            (Watch::Lines, RunEvent::Line(line)) => eprintln!("{line}"),
            (Watch::Lines, RunEvent::At { .. }) => {}
            (Watch::Bars { multi, .. }, RunEvent::Line(line)) => {
                if multi.println(line).is_err() {
                    eprintln!("{line}");
                }
            }
            (
                Watch::Bars {
                    phase, run, name, ..
                },
                RunEvent::At {
                    phase: now,
                    done,
                    total,
                    iterations_done,
                    iterations,
                },
            ) => {
                if name != now {
                    // A new phase: its rate and time left start afresh.
                    *name = now.to_string();
                    phase.reset();
                    phase.set_message(name.clone());
                }
                phase.set_length(*total as u64);
                phase.set_position(*done as u64);
                run.set_length(((iterations + 1) as f64 * PER_ITERATION) as u64);
                run.set_position((iterations_done * PER_ITERATION) as u64);
            }
        }
    }
}

impl Drop for Watch {
    fn drop(&mut self) {
        if let Watch::Bars { phase, run, .. } = self {
            phase.finish_and_clear();
            run.finish_and_clear();
        }
    }
}
