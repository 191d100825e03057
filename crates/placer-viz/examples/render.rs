//! Renders example pictures for a visual check:
//! `cargo run --release -p placer-viz --example render [scenes.jsonl] [out dir]`
//! (defaults: the repository's `data/default/scenes/val.jsonl`, `/tmp/viz-examples`).

use std::path::PathBuf;

use placer_dsl::{ExecContext, ValidityConfig, parse_program};
use placer_scene::{CategoryTable, Grid, Query, Scene, parse_scene};

fn main() {
    let mut args = std::env::args().skip(1);
    let scenes = args.next().map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/default/scenes/val.jsonl")
    });
    let out = PathBuf::from(args.next().unwrap_or_else(|| "/tmp/viz-examples".into()));
    std::fs::create_dir_all(&out).expect("the output folder");
    let text = std::fs::read_to_string(&scenes).unwrap_or_default();
    let mut rooms: Vec<Scene> = text
        .lines()
        .take(4)
        .enumerate()
        .filter_map(|(n, l)| parse_scene(l, &format!("line {}", n + 1)).ok())
        .collect();
    rooms.extend(HAND_WRITTEN.iter().map(|s| parse_scene(s, "hand").unwrap()));
    for (n, scene) in rooms.iter().enumerate() {
        let path = out.join(format!("room-{n}.png"));
        std::fs::write(&path, picture(scene, n)).expect("writing a picture");
        println!("{}", path.display());
    }
    let plots: [(&str, Vec<f64>); 4] = [
        ("plot-3", vec![0.52, 0.61, 0.66]),
        ("plot-1", vec![0.58]),
        ("plot-0", vec![]),
        (
            "plot-25",
            (0..25)
                .map(|i| 0.3 + 0.4 * (i as f64 / 24.0).sqrt())
                .collect(),
        ),
    ];
    for (name, p) in plots {
        let r: Vec<f64> = p.iter().map(|v| v * 0.8).collect();
        let f: Vec<f64> = p
            .iter()
            .zip(&r)
            .map(|(p, r)| 2.0 * p * r / (p + r))
            .collect();
        let path = out.join(format!("{name}.png"));
        std::fs::write(&path, placer_viz::plot_iterations(&p, &r, &f)).expect("writing a plot");
        println!("{}", path.display());
    }
}

/// A nightstand mask beside the first bed (else against wall 0); every
/// third room without a mask, as `placer synth` draws them.
fn picture(scene: &Scene, n: usize) -> Vec<u8> {
    let table = CategoryTable::embedded();
    let query = Query::new("nightstand", [0.5, 0.4]);
    let ctx = ExecContext::new(scene, &table, &query, 0.05, ValidityConfig::default()).unwrap();
    if n % 3 == 2 {
        let grid = Grid::for_floor(scene.floor(), 0.05).unwrap();
        return placer_viz::render_png(scene, &grid, None);
    }
    let program = match scene
        .objects
        .iter()
        .position(|o| o.category.contains("bed"))
    {
        Some(b) => format!("or(attach(obj{b},left),attach(obj{b},right))"),
        None => "attach(wall0,null)".to_string(),
    };
    let mask = ctx.execute(&parse_program(&program).unwrap()).unwrap();
    placer_viz::render_png(scene, ctx.grid(), Some(&mask))
}

const HAND_WRITTEN: [&str; 2] = [
    r#"{"floor":[[0,0],[5,0],[5,2.5],[2.5,2.5],[2.5,4],[0,4]],"objects":[{"category":"door","size":[0.9,0.9],"position":[4.0,0.45],"heading":0},{"category":"door","size":[0.8,0.8],"position":[0.4,2.0],"heading":90},{"category":"double_bed","size":[1.6,2.0],"position":[1.2,2.8],"heading":180},{"category":"dressing_table","size":[1.0,0.45],"position":[3.5,2.2],"heading":180},{"category":"armchair","size":[0.8,0.8],"position":[3.8,1.2],"heading":300}]}"#,
    r#"{"floor":[[0,0],[1.8,0],[1.8,1.4],[0,1.4]],"objects":[{"category":"door","size":[0.7,0.7],"position":[1.45,1.05],"heading":270},{"category":"children_cabinet","size":[0.6,0.4],"position":[0.4,0.2],"heading":0}]}"#,
];
