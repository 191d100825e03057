//! `POST /api/suggest`, `/api/exec` and `/api/fit`: the model's program, a
//! given program, and the best program for a drawn mask, each executed on
//! the body's scene.

use placer_data::{FitConfig, fit_program, score};
use placer_dsl::report::{example_placements, mask_summary, with_fields};
use placer_dsl::{ExecContext, LeafGrammar, Mask, Program, parse_program};
use placer_infer::model::PredictOptions;
use placer_infer::request::{self, PlaceRequest, Placed, RequestError, grammar_named, size_pair};
use placer_scene::{DEFAULT_RESOLUTION, Placement, Query, Rng, Scene};
use serde_json::{Value, json};

use crate::api::Refusal;
use crate::app::App;
use crate::wire::{self, PlaceBody};

/// A body's scene and query, and the executor context on its grid.
pub struct Placing {
    pub scene: Scene,
    pub query: Query,
    pub ctx: ExecContext,
    pub resolution: f64,
    /// The grammar the body names (`/api/fit`).
    pub grammar: LeafGrammar,
}

impl Placing {
    pub fn read(app: &App, body: &PlaceBody) -> Result<Placing, Refusal> {
        let r = place_request(body)?;
        let (query, ctx) = r
            .context(&app.model.placement().vocab.table)
            .map_err(refused)?;
        Ok(Placing {
            scene: r.scene,
            query,
            ctx,
            resolution: r.resolution,
            grammar: r.grammar,
        })
    }
}

/// The placement request of a body: its scene on a grid the API serves,
/// the object and its size, and the grammar it names.
pub fn place_request(body: &PlaceBody) -> Result<PlaceRequest, Refusal> {
    let scene = wire::scene(body.scene.clone())?;
    let size = size_pair(body.size.as_deref()).map_err(Refusal::bad)?;
    let resolution = body.resolution.unwrap_or(DEFAULT_RESOLUTION);
    wire::grid(&scene, resolution)?;
    Ok(PlaceRequest {
        size,
        resolution,
        grammar: grammar_named(body.grammar.as_deref()).map_err(Refusal::bad)?,
        ..PlaceRequest::new(scene, &body.object)
    })
}

fn refused(e: RequestError) -> Refusal {
    Refusal::bad(e.to_string())
}

/// The fields every answer with a program carries: those of `placer exec
/// --json`, the mask, its grid and the program's leaves.
fn program_answer(ctx: &ExecContext, program: &Program, mask: &Mask, extra: Value) -> Value {
    let answer = with_fields(
        mask_summary(program, mask),
        json!({
            "mask": wire::mask_json(mask),
            "grid": wire::grid_json(ctx.grid()),
            "leaves": wire::leaves_json(program),
        }),
    );
    with_fields(answer, extra)
}

pub fn suggest(app: &App, body: &[u8]) -> Result<Value, Refusal> {
    let b: PlaceBody = wire::parse_body(body)?;
    let r = place_request(&b)?;
    let options = PredictOptions {
        vote_over_frames: true,
        search: None,
    };
    let Placed {
        ctx, program, mask, ..
    } = request::suggest(app.model.placement(), &r, options).map_err(refused)?;
    let mut rng = Rng::new(b.seed.unwrap_or(0));
    let placements = example_placements(ctx.grid(), &mask, 5, &mut rng);
    Ok(program_answer(
        &ctx,
        &program,
        &mask,
        json!({ "placements": placements }),
    ))
}

pub fn exec(app: &App, body: &[u8]) -> Result<Value, Refusal> {
    let b: PlaceBody = wire::parse_body(body)?;
    let text = b
        .program
        .as_deref()
        .ok_or_else(|| Refusal::bad("program: missing (the program text to execute)"))?;
    let r = place_request(&b)?;
    let program = parse_program(text.trim()).map_err(|e| Refusal::bad(format!("program: {e}")))?;
    let table = &app.model.placement().vocab.table;
    let Placed {
        ctx, program, mask, ..
    } = request::exec(table, &r, program).map_err(refused)?;
    Ok(program_answer(&ctx, &program, &mask, json!({})))
}

/// The drawn mask of a body, on the body's grid.
pub fn body_mask(b: &PlaceBody, p: &Placing) -> Result<Mask, Refusal> {
    let m = b
        .mask
        .as_ref()
        .ok_or_else(|| Refusal::bad("mask: missing (the annotated cells)"))?;
    wire::mask(m, p.ctx.grid())
}

/// The body's `original`, else the first annotated cell.
pub fn original(b: &PlaceBody, p: &Placing, mask: &Mask) -> Result<Placement, Refusal> {
    if let Some(o) = b.original {
        return Ok(Placement {
            position: o.position,
            heading: o.heading,
        });
    }
    let (k, i, j) = mask
        .cells()
        .next()
        .ok_or_else(|| Refusal::bad("mask: no cell is annotated"))?;
    let g = p.ctx.grid();
    Ok(Placement {
        position: [g.x(j), g.y(i)],
        heading: 90.0 * k as f64,
    })
}

/// Most cells times references (walls and objects) `/api/fit` searches:
/// the search executes leaves of every reference over the whole grid, so
/// its time grows with both, and every other client waits for it.
pub const MAX_FIT_WORK: usize = 4 << 20;

/// Refuses a fit whose grid and references pass [`MAX_FIT_WORK`].
fn fit_budget(p: &Placing) -> Result<(), Refusal> {
    let g = p.ctx.grid();
    let refs = p.scene.walls().len() + p.scene.objects.len();
    if g.width * g.height * refs > MAX_FIT_WORK {
        return Err(Refusal::bad(format!(
            "fit: {} x {} cells and {refs} walls and objects are over the {MAX_FIT_WORK} cell-references /api/fit searches; use a coarser resolution",
            g.width, g.height
        )));
    }
    Ok(())
}

pub fn fit(app: &App, body: &[u8]) -> Result<Value, Refusal> {
    let b: PlaceBody = wire::parse_body(body)?;
    let p = Placing::read(app, &b)?;
    let grammar = &p.grammar;
    fit_budget(&p)?;
    let truth = body_mask(&b, &p)?;
    let original = original(&b, &p, &truth)?;
    let config = FitConfig::default();
    let Some((program, mask)) = fit_program(&p.ctx, &truth, grammar, &config) else {
        return Ok(json!({
            "program": null,
            "f1": 0.0,
            "why": format!("no leaf of the {} grammar allows any annotated cell", grammar.name),
        }));
    };
    let s = score(&mask, &truth, p.ctx.grid(), &original, config.tolerance);
    Ok(program_answer(
        &p.ctx,
        &program,
        &mask,
        json!({"grammar": grammar.name, "precision": s.precision, "recall": s.recall, "f1": s.f1, "tolerance": config.tolerance}),
    ))
}
