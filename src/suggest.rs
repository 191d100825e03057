//! `placer suggest`: the model's program for placing an object, executed.

use anyhow::Result;
use placer_dsl::report;
use placer_scene::Rng;

use crate::args::SuggestArgs;
use crate::inputs::{
    model, model_files, no_categories_flag, place_request, predict_options, request_error,
};
use crate::outputs::{mask_json, print_summary, refuse_overwriting_inputs, write_outputs};

pub fn suggest(args: SuggestArgs) -> Result<()> {
    let place = &args.place;
    no_categories_flag(&place.grid, "suggest")?;
    refuse_overwriting_inputs(place, &model_files(args.model.model.as_deref()))?;
    let options = predict_options(&args.model)?;
    let model = model(args.model.model.as_deref())?;
    let request = place_request(place)?;
    let placed = placer_infer::request::suggest(&model, &request, options)
        .map_err(|e| request_error(e, &place.scene))?;
    let (program, mask, ctx) = (&placed.program, &placed.mask, &placed.ctx);
    write_outputs(place, &request.scene, ctx, mask)?;
    if place.json {
        // A few example placements drawn from the mask, seeded.
        let samples = report::example_placements(ctx.grid(), mask, 5, &mut Rng::new(args.seed));
        println!(
            "{}",
            mask_json(program, mask, serde_json::json!({ "placements": samples }))
        );
    } else {
        print_summary(program, mask);
    }
    Ok(())
}
