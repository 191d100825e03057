//! `placer suggest`: the model's program for placing an object, executed.

use anyhow::{Context, Result};
use placer_dsl::{ExecContext, report};
use placer_scene::{Rng, read_scene};

use crate::args::SuggestArgs;
use crate::inputs::{
    model, model_files, no_categories_flag, predict_options, query, resolution, validity_config,
};
use crate::outputs::{mask_json, print_summary, refuse_overwriting_inputs, write_outputs};

pub fn suggest(args: SuggestArgs) -> Result<()> {
    let place = &args.place;
    no_categories_flag(&place.grid, "suggest")?;
    refuse_overwriting_inputs(place, &model_files(args.model.model.as_deref()))?;
    let options = predict_options(&args.model)?;
    let model = model(args.model.model.as_deref())?;
    let table = &model.vocab.table;
    let scene = read_scene(&place.scene)?;
    let q = query(table, &place.object, place.size.as_deref())?;
    let ctx = ExecContext::new(
        &scene,
        table,
        &q,
        resolution(&place.grid)?,
        validity_config(&place.grid)?,
    )
    .with_context(|| place.scene.display().to_string())?;
    let program = model.suggest(&scene, &q, &ctx, options)?;
    let mask = ctx.executor().run(&program);
    write_outputs(place, &scene, &ctx, &mask)?;
    if place.json {
        // A few example placements drawn from the mask, seeded.
        let samples = report::example_placements(ctx.grid(), &mask, 5, &mut Rng::new(args.seed));
        println!(
            "{}",
            mask_json(
                &program,
                &mask,
                serde_json::json!({ "placements": samples })
            )
        );
    } else {
        print_summary(&program, &mask);
    }
    Ok(())
}
