//! The category table (`placer-categories/1`): which categories hold humans,
//! their mean sizes and room types, and which may stand partly under which
//! (`tucks_under`, an extension of the format). The table of the embedded
//! default dataset (world-v1's, plus the tucking relation) ships inside the
//! binary.

use std::collections::{BTreeMap, HashMap};

use serde::{Deserialize, Serialize};

use crate::error::SceneError;
use crate::limits::MAX_SIZE;
use crate::scene::Query;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Category {
    pub name: String,
    pub holds_humans: bool,
    #[serde(default)]
    pub room_types: Vec<String>,
    pub mean_size: [f64; 2],
    /// Categories an object of this one may stand partly under, each with
    /// how deep its front may reach under such an object, in metres (a chair
    /// under a table). `None` is "not stated": see
    /// [`CategoryTable::with_tucks_from`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tucks_under: Option<BTreeMap<String, f64>>,
}

/// Categories in table order; the order gives the category ids the models use.
#[derive(Clone, Debug, PartialEq)]
pub struct CategoryTable {
    categories: Vec<Category>,
    index: HashMap<String, usize>,
}

impl CategoryTable {
    /// A table as given: a category without `tucks_under` tucks under nothing.
    pub fn new(categories: Vec<Category>) -> CategoryTable {
        let index = categories
            .iter()
            .enumerate()
            .map(|(i, c)| (c.name.clone(), i))
            .collect();
        CategoryTable { categories, index }
    }

    pub fn categories(&self) -> &[Category] {
        &self.categories
    }

    pub fn len(&self) -> usize {
        self.categories.len()
    }

    pub fn is_empty(&self) -> bool {
        self.categories.is_empty()
    }

    pub fn id(&self, name: &str) -> Option<usize> {
        self.index.get(name).copied()
    }

    pub fn get(&self, name: &str) -> Option<&Category> {
        self.id(name).map(|i| &self.categories[i])
    }

    /// The category of a query: unlike scene objects, a query must be known
    /// (its mean size and human-holding flag come from here).
    pub fn require(&self, name: &str) -> Result<&Category, SceneError> {
        self.get(name)
            .ok_or_else(|| SceneError::UnknownCategory(name.to_string()))
    }

    /// The query of placing an object of category `name`: its size is
    /// `size` when given (width and depth, both positive), else the
    /// category's mean size. Doors are architecture, never placed.
    pub fn query(&self, name: &str, size: Option<[f64; 2]>) -> Result<Query, SceneError> {
        if name == "door" {
            return Err(SceneError::invalid(
                "query",
                "object",
                "doors are architecture, never the object to place",
            ));
        }
        let known = self.require(name)?;
        let size = match size {
            None => known.mean_size,
            Some([w, d])
                if w.is_finite() && d.is_finite() && w > 0.0 && d > 0.0 && w.max(d) <= MAX_SIZE =>
            {
                [w, d]
            }
            Some(s) => {
                return Err(SceneError::invalid(
                    "query",
                    "size",
                    format!(
                        "width and depth must be positive numbers of at most {MAX_SIZE} m, got {s:?}"
                    ),
                ));
            }
        };
        Ok(Query {
            category: name.to_string(),
            size,
            holds_humans: None,
        })
    }

    /// The same table where no category states `tucks_under` at all (world-v1's
    /// own table, older model folders): every category takes the relation
    /// of the same-named category of `defaults`.
    pub fn with_tucks_from(mut self, defaults: &CategoryTable) -> CategoryTable {
        if self.categories.iter().all(|c| c.tucks_under.is_none()) {
            for c in &mut self.categories {
                c.tucks_under = defaults.get(&c.name).and_then(|d| d.tucks_under.clone());
            }
        }
        self
    }

    /// How deep an object of category `query` may stand under one of
    /// category `under`, if at all.
    pub fn tuck_depth(&self, query: &str, under: &str) -> Option<f64> {
        self.get(query)?.tucks_under.as_ref()?.get(under).copied()
    }

    /// Whether objects of this category hold humans; unknown ones do not.
    pub fn holds_humans(&self, name: &str) -> bool {
        self.get(name).is_some_and(|c| c.holds_humans)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_table_knows_world_v1_categories() {
        let t = CategoryTable::embedded();
        assert!(t.len() >= 20);
        assert!(t.holds_humans("double_bed"));
        assert!(!t.holds_humans("nightstand"));
        assert!(!t.holds_humans("house_plant"));
        assert!(t.require("nightstand").is_ok());
        assert!(matches!(
            t.require("spaceship"),
            Err(SceneError::UnknownCategory(_))
        ));
    }

    #[test]
    fn a_query_takes_the_mean_size_or_a_checked_one() {
        let t = CategoryTable::embedded();
        let mean = t.require("nightstand").unwrap().mean_size;
        assert_eq!(t.query("nightstand", None).unwrap().size, mean);
        assert_eq!(
            t.query("nightstand", Some([0.4, 0.5])).unwrap().size,
            [0.4, 0.5]
        );
        for bad in [[0.0, 1.0], [f64::NAN, 1.0], [1.0, -2.0], [1e308, 1e308]] {
            let e = t.query("nightstand", Some(bad)).unwrap_err().to_string();
            assert!(e.contains("size"), "{e}");
        }
        assert!(
            t.query("door", None)
                .unwrap_err()
                .to_string()
                .contains("door")
        );
    }
}
