//! The category table (`placer-categories/1`): which categories hold humans,
//! their mean sizes and room types. The table of the embedded default dataset
//! (world-v1's) ships inside the binary.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use crate::error::SceneError;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Category {
    pub name: String,
    pub holds_humans: bool,
    #[serde(default)]
    pub room_types: Vec<String>,
    pub mean_size: [f64; 2],
}

/// Categories in table order; the order gives the category ids the models use.
#[derive(Clone, Debug, PartialEq)]
pub struct CategoryTable {
    categories: Vec<Category>,
    index: HashMap<String, usize>,
}

const EMBEDDED: &str = include_str!("../../../data/default/categories.json");

impl CategoryTable {
    pub fn new(categories: Vec<Category>) -> CategoryTable {
        let index = categories
            .iter()
            .enumerate()
            .map(|(i, c)| (c.name.clone(), i))
            .collect();
        CategoryTable { categories, index }
    }

    /// world-v1's table, compiled into the binary.
    pub fn embedded() -> CategoryTable {
        crate::io::parse_categories(EMBEDDED, "embedded categories.json")
            .expect("the embedded category table is valid JSON checked by a test")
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
}
