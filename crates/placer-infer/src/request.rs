//! One placement request, the same for every interface: the command line
//! (`placer suggest` / `exec`), `placer serve`'s API and the Python package
//! each read their own inputs into a [`PlaceRequest`] and hand it to
//! [`suggest`] or [`exec`], so the same room and object get the same
//! program and mask however they are asked for.
//!
//! The category table is the model's own (the one it was trained with);
//! a request may carry another in its place for [`exec`] (the command
//! line's `--categories`), never for [`suggest`], whose model reads
//! categories by its own table's ids.

use placer_dsl::{ExecContext, ExecError, LeafGrammar, Mask, Program, ValidityConfig};
use placer_scene::{CategoryTable, DEFAULT_RESOLUTION, Query, Scene, SceneError};
use thiserror::Error;

use crate::InferError;
use crate::model::{ModelSource, PredictOptions, TrainedModel};

/// A scene, the object to place in it and the grid its mask is made on.
#[derive(Clone, Debug)]
pub struct PlaceRequest {
    pub scene: Scene,
    /// The category of the object to place.
    pub object: String,
    /// Width and depth, metres; `None`: the category's mean size.
    pub size: Option<[f64; 2]>,
    /// Metres per mask cell.
    pub resolution: f64,
    pub validity: ValidityConfig,
    /// The leaf grammar a fit to a drawn mask searches in
    /// ([`grammar_named`]).
    pub grammar: LeafGrammar,
    /// A category table in place of the model's own ([`exec`] only).
    pub categories: Option<CategoryTable>,
}

impl PlaceRequest {
    /// `object` in `scene` at its mean size, on the default grid and
    /// validity, in the paper's grammar, with the model's table.
    pub fn new(scene: Scene, object: impl Into<String>) -> PlaceRequest {
        PlaceRequest {
            scene,
            object: object.into(),
            size: None,
            resolution: DEFAULT_RESOLUTION,
            validity: ValidityConfig::default(),
            grammar: LeafGrammar::paper(),
            categories: None,
        }
    }

    /// The table the request places with: its own, else `model_table`.
    pub fn table<'a>(&'a self, model_table: &'a CategoryTable) -> &'a CategoryTable {
        self.categories.as_ref().unwrap_or(model_table)
    }

    /// The query and the executor context on the request's grid.
    pub fn context(
        &self,
        model_table: &CategoryTable,
    ) -> Result<(Query, ExecContext), RequestError> {
        let table = self.table(model_table);
        let query = table.query(&self.object, self.size)?;
        let ctx = ExecContext::new(&self.scene, table, &query, self.resolution, self.validity)
            .map_err(RequestError::Context)?;
        Ok((query, ctx))
    }
}

/// What a request gave: the program, its mask, and the query and context
/// they were made with (the mask's grid is `ctx.grid()`).
pub struct Placed {
    pub query: Query,
    pub ctx: ExecContext,
    pub program: Program,
    pub mask: Mask,
}

/// Why a request gave nothing; each interface prints it as its one line
/// (the command line puts the scene's file before a [`Self::Context`]).
#[derive(Debug, Error)]
pub enum RequestError {
    /// The object or its size.
    #[error(transparent)]
    Query(#[from] SceneError),
    /// The scene on the request's grid.
    #[error(transparent)]
    Context(ExecError),
    /// The model's part: no program, or a setting it cannot honour.
    #[error(transparent)]
    Suggest(#[from] InferError),
    /// The given program on this scene (the message holds the
    /// executor's, which is therefore no source of its own).
    #[error("{program}: {error}")]
    Program { program: Program, error: ExecError },
    #[error(
        "categories: suggesting uses the table the model was trained with (its categories.json), not another"
    )]
    CategoriesWithModel,
}

/// The model's program for the request in its canonical form, executed.
/// The generator may write a term twice (`or(a,a)`); the canonical form
/// says the same mask once, as a user reads it. Its chains are nested
/// balanced, so that a long answer (a vote's terms, bound templates)
/// parses back within the parser's 64 levels.
pub fn suggest(
    model: &TrainedModel,
    request: &PlaceRequest,
    options: PredictOptions,
) -> Result<Placed, RequestError> {
    if request.categories.is_some() {
        return Err(RequestError::CategoriesWithModel);
    }
    let (query, ctx) = request.context(&model.vocab.table)?;
    let program = model
        .suggest(&request.scene, &query, &ctx, options)?
        .canonical()
        .balanced();
    let mask = ctx.executor().run(&program);
    Ok(Placed {
        query,
        ctx,
        program,
        mask,
    })
}

/// `program` executed for the request; `model_table` is the table of the
/// model the interface uses ([`table_of`]), which the request's own
/// replaces.
pub fn exec(
    model_table: &CategoryTable,
    request: &PlaceRequest,
    program: Program,
) -> Result<Placed, RequestError> {
    let (query, ctx) = request.context(model_table)?;
    let mask = match ctx.execute(&program) {
        Ok(mask) => mask,
        Err(error) => return Err(RequestError::Program { program, error }),
    };
    Ok(Placed {
        query,
        ctx,
        program,
        mask,
    })
}

/// The category table of the model an interface uses without being given
/// one, read without loading the model; the embedded world-v1 table where
/// there is none (a build that ships no model).
pub fn table_of(source: Option<&ModelSource>) -> Result<CategoryTable, InferError> {
    match source {
        Some(source) => source.categories(),
        None => Ok(CategoryTable::embedded()),
    }
}

/// A request's size as width and depth (`None`: the mean size); any other
/// count of numbers is refused.
pub fn size_pair(size: Option<&[f64]>) -> Result<Option<[f64; 2]>, String> {
    match size {
        None => Ok(None),
        Some(&[w, d]) => Ok(Some([w, d])),
        Some(s) => Err(size_count_error(s.len())),
    }
}

/// The refusal of a size of `count` numbers, not two (also for callers
/// that count a size before reading it: Python's sequences).
pub fn size_count_error(count: usize) -> String {
    format!("size: expected width and depth, got {count} numbers")
}

/// The grammar a request names ([`LeafGrammar::by_name`]; `None`: the
/// paper's).
pub fn grammar_named(name: Option<&str>) -> Result<LeafGrammar, String> {
    let Some(name) = name else {
        return Ok(LeafGrammar::paper());
    };
    LeafGrammar::by_name(name).ok_or_else(|| {
        format!(
            "grammar: {name:?} is not one of {}",
            LeafGrammar::NAMES.join(", ")
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::ModelDir;
    use placer_dsl::parse_program;
    use placer_scene::{parse_categories, parse_scene};

    fn bedroom() -> Scene {
        parse_scene(
            r#"{"floor":[[0,0],[4,0],[4,3],[0,3]],"objects":[
              {"category":"door","size":[0.9,0.9],"position":[0.6,0.45],"heading":0},
              {"category":"double_bed","size":[1.6,2],"position":[2,1.9],"heading":180}]}"#,
            "t",
        )
        .unwrap()
    }

    /// A table whose nightstands are larger than world-v1's.
    fn other_table() -> CategoryTable {
        parse_categories(
            r#"{"format":"placer-categories/1","categories":[
              {"name":"nightstand","mean_size":[0.9,0.8],"room_types":["bedroom"],"holds_humans":false},
              {"name":"double_bed","mean_size":[1.6,2],"room_types":["bedroom"],"holds_humans":true}]}"#,
            "other",
        )
        .unwrap()
    }

    #[test]
    fn exec_places_with_the_model_table_unless_the_request_carries_its_own() {
        let model_table = CategoryTable::embedded();
        let program = parse_program("attach(wall0,up)").unwrap();
        let plain = PlaceRequest::new(bedroom(), "nightstand");
        let own = exec(&model_table, &plain, program.clone()).unwrap();
        assert_eq!(
            own.query.size,
            model_table.get("nightstand").unwrap().mean_size
        );
        assert_eq!(own.mask, own.ctx.execute(&program).unwrap());
        let other = PlaceRequest {
            categories: Some(other_table()),
            ..plain.clone()
        };
        let theirs = exec(&model_table, &other, program.clone()).unwrap();
        assert_eq!(theirs.query.size, [0.9, 0.8]);
        assert_ne!(
            theirs.mask, own.mask,
            "a deeper nightstand has fewer places"
        );
        // A given size wins over either table's.
        let sized = PlaceRequest {
            size: Some([0.4, 0.3]),
            ..other
        };
        assert_eq!(
            exec(&model_table, &sized, program).unwrap().query.size,
            [0.4, 0.3]
        );
    }

    #[test]
    fn failures_name_what_is_wrong_once() {
        let table = CategoryTable::embedded();
        let request = PlaceRequest::new(bedroom(), "nightstand");
        // reachable_by_arm needs a reference that holds humans: the door does not.
        let program = parse_program("reachable_by_arm(obj0,left)").unwrap();
        let Err(e) = exec(&table, &request, program) else {
            panic!("a door holds no humans");
        };
        assert!(matches!(e, RequestError::Program { .. }), "{e}");
        let text = e.to_string();
        assert!(text.starts_with("reachable_by_arm(obj0,left): "), "{text}");
        // The executor's message is part of this one, not a cause to repeat.
        assert!(std::error::Error::source(&e).is_none());
        let unknown = PlaceRequest::new(bedroom(), "spaceship");
        let Err(e) = exec(&table, &unknown, parse_program("attach(wall0,up)").unwrap()) else {
            panic!("no such category");
        };
        assert!(matches!(e, RequestError::Query(_)), "{e}");
        assert_eq!(
            size_pair(Some(&[1.0, 2.0, 3.0])).unwrap_err(),
            "size: expected width and depth, got 3 numbers"
        );
        assert_eq!(size_pair(Some(&[1.0, 2.0])), Ok(Some([1.0, 2.0])));
        assert_eq!(
            grammar_named(Some("v3")).unwrap_err(),
            r#"grammar: "v3" is not one of paper, v2"#
        );
        assert_eq!(grammar_named(None), Ok(LeafGrammar::paper()));
        assert_eq!(grammar_named(Some("v2")), Ok(LeafGrammar::v2()));
    }

    #[test]
    fn suggest_runs_the_model_s_program_with_its_own_table_only() {
        let dir = ModelDir::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/default"));
        let model = TrainedModel::load(&dir).unwrap();
        assert_eq!(
            ModelSource::Dir(dir).categories().unwrap(),
            model.vocab.table
        );
        let options = PredictOptions {
            vote_over_frames: true,
            search: None,
        };
        let request = PlaceRequest::new(bedroom(), "nightstand");
        let placed = suggest(&model, &request, options).unwrap();
        let (query, ctx) = request.context(&model.vocab.table).unwrap();
        let program = model
            .suggest(&request.scene, &query, &ctx, options)
            .unwrap();
        assert_eq!(placed.program, program.canonical().balanced());
        assert_eq!(placed.mask, ctx.executor().run(&program));
        let other = PlaceRequest {
            categories: Some(other_table()),
            ..request
        };
        assert!(matches!(
            suggest(&model, &other, options),
            Err(RequestError::CategoriesWithModel)
        ));
    }
}
