//! The executor benchmark behind `placer bench exec`, measured so that it
//! compares like with like with the NumPy reference
//! (`python_tests/bench_reference.py`, which prints the same field names).
//!
//! Inputs: `SET/scenes.jsonl` (one `{"id", "scene", "object", "size"}` per
//! line) and `SET/programs.jsonl` (one `{"scene", "program"}` per line), at
//! resolution 0.05 m with the default tolerances, one thread. Untimed on
//! both sides: reading and parsing the files, turning each scene into a
//! [`Scene`] (floor checked and made counter-clockwise, walls), parsing and
//! checking every program (checking on throwaway contexts here). The grid
//! and the snapped reference boxes are inside the cold timer here, while
//! the NumPy side makes them in its untimed `load_scene` / `make_grid`.
//!
//! - **cold** (`cold_*`): one pass over every program once, in file order,
//!   starting from parsed scenes, timed as a whole: every [`ExecContext`] is
//!   built inside the timer (grid, reference boxes, validity; each leaf's
//!   rectangle when a program first uses it), an executor per context, then
//!   each program's mask (program AND validity) by
//!   [`Executor::run_reused`]. `cold_programs_per_s` is the programs over
//!   the wall time of the median of [`COLD_PASSES`] passes, each with fresh
//!   contexts; `cold_first_programs_per_s` is the very first pass.
//! - **warm** (`warm_*`): the contexts of the last cold pass (validity and
//!   every leaf the set uses already built), one untimed pass with fresh
//!   executors (so they hold their leaves and masks), then `repeats` passes
//!   each timed per program around [`Executor::run_reused`] alone.
//!   `warm_programs_per_s` is runs over the sum of those times; `warm_p50_us`
//!   and `warm_p99_us` are nearest-rank percentiles of them.
//! - `context_p50_us`: the median [`ExecContext::new`] over all cold passes.
//! - `checksum_cells`: the set cells of all masks of one warm pass, counted
//!   outside every timer; the NumPy reference must count the same.

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::time::Instant;

use placer_scene::{CategoryTable, Query, Scene, SceneError, scene_from_value};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::exec::{ExecContext, ExecError, Executor, ValidityConfig};
use crate::program::Program;
use crate::text::{ParseError, parse_program};

/// Fresh-context passes behind the cold figure (odd, for a plain median).
pub const COLD_PASSES: usize = 11;

const RESOLUTION: f64 = 0.05;

/// The figures of [`bench_exec`]; the module header says what each includes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ExecBench {
    /// (scene, query) pairs, one context each.
    pub scenes: usize,
    /// Programs in one pass.
    pub programs: usize,
    pub cold_passes: usize,
    pub cold_programs_per_s: f64,
    pub cold_first_programs_per_s: f64,
    /// Wall time of the median cold pass.
    pub cold_seconds: f64,
    pub context_p50_us: f64,
    /// Timed warm runs: programs × repeats.
    pub warm_runs: usize,
    pub warm_programs_per_s: f64,
    pub warm_p50_us: f64,
    pub warm_p99_us: f64,
    /// Wall time of all warm passes, timers and counting included.
    pub warm_wall_seconds: f64,
    /// Set cells over one pass.
    pub checksum_cells: u64,
}

#[derive(Debug, Error)]
pub enum BenchError {
    #[error("cannot read {}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{}:{line}: {error}", path.display())]
    Json {
        path: PathBuf,
        line: usize,
        error: serde_json::Error,
    },
    #[error("{}:{line}: {error}", path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        error: ParseError,
    },
    #[error("{}:{line}: {error}", path.display())]
    Exec {
        path: PathBuf,
        line: usize,
        error: ExecError,
    },
    #[error("{}:{line}: program names unknown scene {scene:?}", path.display())]
    UnknownScene {
        path: PathBuf,
        line: usize,
        scene: String,
    },
    #[error("{}: no programs", path.display())]
    Empty { path: PathBuf },
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error("scene {scene}: {error}")]
    Context { scene: String, error: ExecError },
}

#[derive(Deserialize)]
struct BenchScene {
    id: String,
    scene: serde_json::Value,
    object: String,
    size: [f64; 2],
}

#[derive(Deserialize)]
struct BenchProgram {
    scene: String,
    program: String,
}

/// Non-blank lines of a JSON-lines file, with their 1-based line numbers.
fn read_lines<T: serde::de::DeserializeOwned>(path: &Path) -> Result<Vec<(usize, T)>, BenchError> {
    let io = |error| BenchError::Io {
        path: path.to_path_buf(),
        error,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut out = Vec::new();
    for (n, line) in std::io::BufReader::new(file).lines().enumerate() {
        let line = line.map_err(io)?;
        if line.trim().is_empty() {
            continue;
        }
        let value = serde_json::from_str(&line).map_err(|error| BenchError::Json {
            path: path.to_path_buf(),
            line: n + 1,
            error,
        })?;
        out.push((n + 1, value));
    }
    Ok(out)
}

/// Nearest-rank percentile of sorted values (the NumPy side uses the same rule).
fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// The parsed inputs: scenes with their query sizes, and per program the
/// index of its scene.
struct Set {
    /// Per scene: its id, the scene and the query.
    scenes: Vec<(String, Scene, Query)>,
    jobs: Vec<(usize, Program)>,
    table: CategoryTable,
}

impl Set {
    fn context(&self, scene: usize) -> Result<ExecContext, BenchError> {
        let (id, s, query) = &self.scenes[scene];
        ExecContext::new(s, &self.table, query, RESOLUTION, ValidityConfig::default()).map_err(
            |error| BenchError::Context {
                scene: id.clone(),
                error,
            },
        )
    }

    /// One cold pass: fresh contexts, every program once. Returns the
    /// contexts, the pass's seconds and each context's build time in µs.
    fn cold_pass(&self) -> Result<(Vec<ExecContext>, f64, Vec<f64>), BenchError> {
        let mut build_us = Vec::with_capacity(self.scenes.len());
        let start = Instant::now();
        let mut contexts = Vec::with_capacity(self.scenes.len());
        for n in 0..self.scenes.len() {
            let t = Instant::now();
            contexts.push(self.context(n)?);
            build_us.push(t.elapsed().as_secs_f64() * 1e6);
        }
        let mut executors: Vec<Executor> = contexts.iter().map(ExecContext::executor).collect();
        for (scene, program) in &self.jobs {
            std::hint::black_box(executors[*scene].run_reused(program));
        }
        let seconds = start.elapsed().as_secs_f64();
        drop(executors);
        Ok((contexts, seconds, build_us))
    }
}

fn read_set(set: &Path) -> Result<Set, BenchError> {
    let table = CategoryTable::embedded();
    let scene_path = set.join("scenes.jsonl");
    let mut ids = std::collections::HashMap::new();
    let mut scenes = Vec::new();
    for (_, s) in read_lines::<BenchScene>(&scene_path)? {
        let scene = scene_from_value(s.scene, &s.id)?;
        ids.insert(s.id.clone(), scenes.len());
        scenes.push((s.id, scene, Query::new(&s.object, s.size)));
    }
    let program_path = set.join("programs.jsonl");
    let mut jobs = Vec::new();
    for (line, p) in read_lines::<BenchProgram>(&program_path)? {
        let Some(&scene) = ids.get(&p.scene) else {
            return Err(BenchError::UnknownScene {
                path: program_path,
                line,
                scene: p.scene,
            });
        };
        let program = parse_program(&p.program).map_err(|error| BenchError::Parse {
            path: program_path.clone(),
            line,
            error,
        })?;
        jobs.push((scene, line, program));
    }
    if jobs.is_empty() {
        return Err(BenchError::Empty { path: program_path });
    }
    let set = Set {
        scenes,
        jobs: Vec::new(),
        table,
    };
    // Checked on throwaway contexts, so the timed passes start from scratch.
    let mut checked = Vec::with_capacity(jobs.len());
    let mut contexts: Vec<Option<ExecContext>> = (0..set.scenes.len()).map(|_| None).collect();
    for (scene, line, program) in jobs {
        let exec = |error| BenchError::Exec {
            path: program_path.clone(),
            line,
            error,
        };
        if contexts[scene].is_none() {
            contexts[scene] = Some(set.context(scene)?);
        }
        let ctx = contexts[scene].as_ref().expect("built above");
        ctx.check(&program).map_err(exec)?;
        checked.push((scene, program));
    }
    Ok(Set {
        jobs: checked,
        ..set
    })
}

/// Times the executor on the benchmark set in `set` (e.g. `fixtures/bench`):
/// [`COLD_PASSES`] cold passes, then `repeats` (at least 1) warm passes.
pub fn bench_exec(set: &Path, repeats: usize) -> Result<ExecBench, BenchError> {
    let set = read_set(set)?;
    let mut pass_seconds = Vec::with_capacity(COLD_PASSES);
    let mut build_us = Vec::new();
    let mut contexts = Vec::new();
    for _ in 0..COLD_PASSES {
        let (c, seconds, us) = set.cold_pass()?;
        pass_seconds.push(seconds);
        build_us.extend(us);
        contexts = c;
    }
    let first_seconds = pass_seconds[0];
    pass_seconds.sort_by(f64::total_cmp);
    build_us.sort_by(f64::total_cmp);
    let cold_seconds = percentile(&pass_seconds, 0.5);

    let mut executors: Vec<Executor> = contexts.iter().map(ExecContext::executor).collect();
    for (scene, program) in &set.jobs {
        executors[*scene].run_reused(program);
    }
    let repeats = repeats.max(1);
    let mut times = Vec::with_capacity(set.jobs.len() * repeats);
    let mut checksum = 0u64;
    let wall = Instant::now();
    for _ in 0..repeats {
        checksum = 0;
        for (scene, program) in &set.jobs {
            let executor = &mut executors[*scene];
            let start = Instant::now();
            let out = executor.run_reused(program);
            times.push(start.elapsed().as_secs_f64() * 1e6);
            checksum += out.count() as u64;
        }
    }
    let warm_wall_seconds = wall.elapsed().as_secs_f64();
    let run_seconds = times.iter().sum::<f64>() / 1e6;
    times.sort_by(f64::total_cmp);
    let programs = set.jobs.len();
    Ok(ExecBench {
        scenes: set.scenes.len(),
        programs,
        cold_passes: COLD_PASSES,
        cold_programs_per_s: programs as f64 / cold_seconds,
        cold_first_programs_per_s: programs as f64 / first_seconds,
        cold_seconds,
        context_p50_us: percentile(&build_us, 0.5),
        warm_runs: times.len(),
        warm_programs_per_s: times.len() as f64 / run_seconds,
        warm_p50_us: percentile(&times, 0.5),
        warm_p99_us: percentile(&times, 0.99),
        warm_wall_seconds,
        checksum_cells: checksum,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bench_set_runs_and_agrees_with_itself() {
        let set = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/bench");
        if !set.join("programs.jsonl").exists() {
            return;
        }
        let b = bench_exec(&set, 1).unwrap();
        assert_eq!(b.programs, 2000);
        assert_eq!(b.warm_runs, 2000);
        let parsed = read_set(&set).unwrap();
        let cells: usize = parsed
            .jobs
            .iter()
            .map(|(scene, program)| {
                let ctx = parsed.context(*scene).unwrap();
                ctx.execute(program).unwrap().count()
            })
            .sum();
        assert_eq!(b.checksum_cells, cells as u64);
        assert!(b.cold_programs_per_s > 0.0 && b.warm_p50_us <= b.warm_p99_us);
        let line = serde_json::to_string(&b).unwrap();
        assert!(line.contains("\"cold_programs_per_s\""));
    }

    #[test]
    fn unknown_scene_names_the_line() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        std::fs::write(
            dir.join("scenes.jsonl"),
            r#"{"id":"a","scene":{"floor":[[0,0],[2,0],[2,2],[0,2]],"objects":[]},"object":"chair","size":[0.4,0.4]}"#,
        )
        .unwrap();
        std::fs::write(
            dir.join("programs.jsonl"),
            "{\"scene\":\"a\",\"program\":\"align(wall0)\"}\n\n{\"scene\":\"b\",\"program\":\"align(wall0)\"}\n",
        )
        .unwrap();
        let err = bench_exec(dir, 1).unwrap_err().to_string();
        assert!(
            err.ends_with("programs.jsonl:3: program names unknown scene \"b\""),
            "{err}"
        );
    }
}
