//! Property tests of the library entry points with generated, often hostile
//! input: parsing scenes and programs and executing them either works or
//! returns an error (never a panic), within a time bound, and a program that
//! parses prints back to itself.

use std::time::{Duration, Instant};

use placer_dsl::{ExecContext, ValidityConfig, parse_program};
use placer_scene::{CategoryTable, Query, parse_scene};
use proptest::prelude::*;

/// Numbers as a hostile file writes them: ordinary, tiny, huge, non-finite.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => (-20.0f64..20.0).prop_map(|v| format!("{v}")),
        1 => Just("0".to_string()),
        1 => Just("1e308".to_string()),
        1 => Just("-1e39".to_string()),
        1 => Just("1e-300".to_string()),
        1 => Just("NaN".to_string()),
        1 => Just("1e999".to_string()),
        1 => Just("\"7\"".to_string()),
    ]
}

fn point() -> impl Strategy<Value = String> {
    (number(), number()).prop_map(|(x, y)| format!("[{x},{y}]"))
}

fn object() -> impl Strategy<Value = String> {
    let category = prop_oneof![
        Just("door"),
        Just("double_bed"),
        Just("nightstand"),
        Just("sofa"),
        Just("spaceship"),
        Just(""),
    ];
    (category, point(), point(), number()).prop_map(|(c, size, pos, h)| {
        format!(r#"{{"category":"{c}","size":{size},"position":{pos},"heading":{h}}}"#)
    })
}

fn scene_text() -> impl Strategy<Value = String> {
    let floor = prop_oneof![
        3 => Just("[[0,0],[4,0],[4,3],[0,3]]".to_string()),
        2 => prop::collection::vec(point(), 0..9).prop_map(|v| format!("[{}]", v.join(","))),
    ];
    (floor, prop::collection::vec(object(), 0..8)).prop_map(|(f, o)| {
        format!(
            r#"{{"format":"placer-scene/1","floor":{f},"objects":[{}]}}"#,
            o.join(",")
        )
    })
}

/// Program text from the grammar's words, well-formed or not.
fn program_text() -> impl Strategy<Value = String> {
    let leaf = (
        prop_oneof![
            Just("attach"),
            Just("reachable_by_arm"),
            Just("align"),
            Just("face"),
            Just("hover")
        ],
        prop_oneof![Just("wall"), Just("obj")],
        0u32..12,
        prop_oneof![
            Just(",up"),
            Just(",down"),
            Just(",left"),
            Just(",right"),
            Just(",null"),
            Just("")
        ],
    )
        .prop_map(|(k, r, n, d)| format!("{k}({r}{n}{d})"));
    let metres = || {
        prop_oneof![
            4 => (-32767i32..=32767).prop_map(|cm| {
                let sign = if cm < 0 { "-" } else { "" };
                format!("{sign}{}.{:02}", cm.abs() / 100, cm.abs() % 100)
            }),
            1 => Just("inf".to_string()),
            1 => Just("-inf".to_string()),
            1 => Just("--0.5".to_string()),
            1 => Just("-400".to_string()),
            1 => Just("1.234".to_string()),
            1 => Just("700".to_string()),
            1 => Just("1e3".to_string()),
            1 => Just("".to_string()),
        ]
    };
    let gap = (
        prop_oneof![Just("wall"), Just("obj")],
        0u32..12,
        metres(),
        metres(),
    )
        .prop_map(|(r, n, lo, hi)| format!("gap({r}{n},{lo},{hi})"));
    let leaf = prop_oneof![4 => leaf, 1 => gap];
    leaf.prop_recursive(6, 32, 2, |inner| {
        (
            prop_oneof![Just("and"), Just("or"), Just("xor")],
            inner.clone(),
            inner,
        )
            .prop_map(|(op, a, b)| format!("{op}({a},{b})"))
    })
}

/// Any text: arbitrary characters, programs, and programs cut short at any
/// character (so both the program and the error branch are exercised).
fn any_text() -> impl Strategy<Value = String> {
    let cut = (program_text(), any::<prop::sample::Index>()).prop_map(|(text, at)| {
        let ends: Vec<usize> = (0..=text.len())
            .filter(|&n| text.is_char_boundary(n))
            .collect();
        text[..ends[at.index(ends.len())]].to_string()
    });
    prop_oneof!["\\PC{0,80}", program_text(), cut]
}

const BOUND: Duration = Duration::from_secs(5);

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn any_text_parses_to_a_program_or_an_error(text in any_text()) {
        match parse_program(&text) {
            Ok(p) => prop_assert_eq!(parse_program(&p.to_string()), Ok(p)),
            Err(e) => {
                // The offset points into the text, at a character.
                prop_assert!(e.offset <= text.len(), "{e} past the end of {text:?}");
                prop_assert!(text.is_char_boundary(e.offset), "{e} inside a character of {text:?}");
                let line = e.to_string();
                prop_assert!(!e.message.is_empty() && !line.contains('\n'), "{line:?}");
            }
        }
    }

    #[test]
    fn parsed_programs_print_back_to_themselves(text in program_text()) {
        if let Ok(p) = parse_program(&text) {
            prop_assert_eq!(parse_program(&p.to_string()).unwrap(), p);
        }
    }

    #[test]
    fn scenes_and_programs_execute_or_fail_cleanly(
        scene in scene_text(),
        program in program_text(),
        w in 0.05f64..3.0,
        d in 0.05f64..3.0,
        resolution in prop_oneof![Just(0.05), Just(0.1), Just(0.013)],
    ) {
        let start = Instant::now();
        let table = CategoryTable::embedded();
        if let (Ok(scene), Ok(program)) = (parse_scene(&scene, "generated"), parse_program(&program))
            && let Ok(ctx) = ExecContext::new(&scene, &table, &Query::new("nightstand", [w, d]), resolution, ValidityConfig::default())
            && let Ok(mask) = ctx.execute(&program)
        {
            prop_assert!(mask.count() <= ctx.validity().count());
        }
        prop_assert!(start.elapsed() < BOUND, "took {:?}", start.elapsed());
    }
}
