//! `--models` for 3D-FRONT: 3D-FUTURE model tables, as they are published.
//!
//! Three shapes, told apart by their first character and header:
//! - 3D-FUTURE's `model_info.json`: a list of `{"model_id", "category",
//!   "super-category", ...}`;
//! - the 3D-FRONT-ToolBox's `config/model_info.json`: an object, model id →
//!   `{"category_id", "boundingBox": {"xLen", "yLen", "zLen"}}` (centimetres;
//!   `category_id` is an opaque id, so no category comes from it);
//! - the ToolBox's `ModelCategoryMapping.csv`: `index,model_id,category,
//!   super-category`.
//!
//! Several files merge (a later one fills what an earlier one lacks), so the
//! ToolBox's boxes and its category table can be given together.

use std::collections::{BTreeMap, HashMap};

use serde::Deserialize;

use crate::ImportError;
use crate::json::parse_typed;

/// What the tables know of one model.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Model {
    /// 3D-FUTURE category (`King-size Bed`); empty when none.
    pub category: String,
    /// 3D-FUTURE super-category (`Bed`, `Lighting`); empty when none.
    pub super_category: String,
    /// `[width, depth, height]`, metres (the ToolBox's xLen, yLen, zLen).
    pub size: Option<[f64; 3]>,
}

/// Model id → what the `--models` files say of it.
#[derive(Clone, Debug, Default)]
pub struct ModelDb {
    pub models: HashMap<String, Model>,
}

/// An entry of 3D-FUTURE's list (other fields ignored; null is absent).
#[derive(Deserialize)]
struct FutureModel {
    model_id: String,
    #[serde(default)]
    category: Option<String>,
    #[serde(default, rename = "super-category")]
    super_category: Option<String>,
}

/// An entry of the ToolBox's object, by model id.
#[derive(Deserialize)]
struct ToolboxModel {
    #[serde(default)]
    category: Option<String>,
    #[serde(default, rename = "super-category")]
    super_category: Option<String>,
    #[serde(default, rename = "boundingBox")]
    bounding_box: Option<Lengths>,
}

/// A ToolBox box, centimetres.
#[derive(Deserialize)]
struct Lengths {
    #[serde(rename = "xLen")]
    x_len: f64,
    #[serde(rename = "yLen")]
    y_len: f64,
    #[serde(rename = "zLen")]
    z_len: f64,
}

fn set(slot: &mut String, value: &str) {
    if slot.is_empty() {
        *slot = value.trim().to_string();
    }
}

impl ModelDb {
    /// Parses one table (any of the three shapes) and merges it in.
    pub fn parse(text: &str, origin: &str) -> Result<ModelDb, ImportError> {
        let mut db = ModelDb::default();
        db.merge(text, origin)?;
        Ok(db)
    }

    /// Merges one more table; what is already known is kept.
    pub fn merge(&mut self, text: &str, origin: &str) -> Result<(), ImportError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let start = text.trim_start();
        if start.starts_with('[') || start.starts_with('{') {
            self.merge_json(text, origin)
        } else {
            self.merge_csv(text, origin)
        }
    }

    fn entry(&mut self, id: &str) -> &mut Model {
        self.models.entry(id.to_string()).or_default()
    }

    fn merge_json(&mut self, text: &str, origin: &str) -> Result<(), ImportError> {
        if text.trim_start().starts_with('[') {
            for m in parse_typed::<Vec<FutureModel>>(text, origin)? {
                let e = self.entry(&m.model_id);
                set(&mut e.category, m.category.as_deref().unwrap_or(""));
                set(
                    &mut e.super_category,
                    m.super_category.as_deref().unwrap_or(""),
                );
            }
            return Ok(());
        }
        // Sorted by id, so a file with two bad boxes always names the same.
        for (id, m) in parse_typed::<BTreeMap<String, ToolboxModel>>(text, origin)? {
            let size = match m.bounding_box {
                Some(b) => {
                    let s = [b.x_len, b.y_len, b.z_len];
                    if s.iter().any(|&x| x < 0.0) {
                        return Err(ImportError::field(
                            origin,
                            format!("{id}.boundingBox"),
                            format!("sizes must not be negative, got {s:?}"),
                        ));
                    }
                    Some(s.map(|x| x / 100.0))
                }
                None => None,
            };
            let e = self.entry(&id);
            set(&mut e.category, m.category.as_deref().unwrap_or(""));
            set(
                &mut e.super_category,
                m.super_category.as_deref().unwrap_or(""),
            );
            if e.size.is_none() {
                e.size = size;
            }
        }
        Ok(())
    }

    fn merge_csv(&mut self, text: &str, origin: &str) -> Result<(), ImportError> {
        let mut lines = text.lines().enumerate();
        let header: Vec<String> = match lines.next() {
            Some((_, h)) => split_csv(h)
                .into_iter()
                .map(|c| c.to_ascii_lowercase())
                .collect(),
            None => return Err(ImportError::file(origin, "empty file")),
        };
        let col = |name: &str| header.iter().position(|h| h == name);
        let (Some(id_col), Some(cat_col)) = (col("model_id"), col("category")) else {
            return Err(ImportError::file(
                origin,
                "not a model table: expected JSON, or CSV with model_id and category columns",
            ));
        };
        let sup_col = col("super-category");
        for (i, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let cells = split_csv(line);
            let Some(id) = cells.get(id_col).filter(|s| !s.is_empty()) else {
                return Err(ImportError::field(
                    origin,
                    format!("line {}", i + 1),
                    "no model_id",
                ));
            };
            let cat = cells.get(cat_col).cloned().unwrap_or_default();
            let sup = sup_col
                .and_then(|c| cells.get(c).cloned())
                .unwrap_or_default();
            let e = self.entry(id);
            set(&mut e.category, &cat);
            set(&mut e.super_category, &sup);
        }
        Ok(())
    }
}

/// One CSV line's cells (double quotes group, `""` is a quote).
fn split_csv(line: &str) -> Vec<String> {
    let mut cells = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.trim_end_matches('\r').chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                cells.last_mut().unwrap().push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => cells.push(String::new()),
            (c, _) => cells.last_mut().unwrap().push(c),
        }
    }
    cells.into_iter().map(|c| c.trim().to_string()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_cells_with_quotes() {
        assert_eq!(
            split_csv(r#"1,"a, b",c"#),
            ["1".to_string(), "a, b".into(), "c".into()]
        );
    }

    #[test]
    fn the_three_shapes_merge() {
        let mut db = ModelDb::parse(
            r#"{"m1": {"category_id": "x", "boundingBox": {"xLen": 200, "yLen": 150, "zLen": 50}}}"#,
            "model_info.json",
        )
        .unwrap();
        db.merge(
            "index,model_id,category,super-category\n0,m1,Double Bed,Bed\n1,m2,,Others\n",
            "map.csv",
        )
        .unwrap();
        db.merge(r#"[{"model_id": "m2", "category": "Desk"}]"#, "future.json")
            .unwrap();
        let m1 = &db.models["m1"];
        assert_eq!(m1.category, "Double Bed");
        assert_eq!(m1.super_category, "Bed");
        assert_eq!(m1.size, Some([2.0, 1.5, 0.5]));
        assert_eq!(db.models["m2"].category, "Desk");
        assert_eq!(db.models["m2"].super_category, "Others");
        let e = ModelDb::parse("a,b\n1,2\n", "x.csv")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("x.csv: not a model table"), "{e}");
    }

    #[test]
    fn a_bad_json_table_names_the_field() {
        let err = |text: &str| ModelDb::parse(text, "m.json").unwrap_err().to_string();
        let e = err(r#"{"m1": {"boundingBox": {"xLen": "2", "yLen": 1, "zLen": 1}}}"#);
        assert!(
            e.starts_with("m.json: m1.boundingBox.xLen: invalid type: string \"2\""),
            "{e}"
        );
        let e = err(r#"{"m1": {"boundingBox": {"xLen": -2, "yLen": 1, "zLen": 1}}}"#);
        assert_eq!(
            e,
            "m.json: m1.boundingBox: sizes must not be negative, got [-2.0, 1.0, 1.0]"
        );
        let e = err(r#"[{"model_id": "a", "category": 7}]"#);
        assert!(
            e.starts_with("m.json: [0].category: invalid type: integer `7`"),
            "{e}"
        );
        assert!(err("[{]").starts_with("m.json: not valid JSON: "));
        assert!(err("[] []").starts_with("m.json: not valid JSON: trailing"));
        let db = ModelDb::parse(r#"[{"model_id": "a", "category": null}]"#, "m.json").unwrap();
        assert_eq!(db.models["a"], Model::default());
    }
}
