//! Reading JSON house files field by field, so that every error names the
//! file and the field (`house.json: rooms[2].floorPolygon[0].x: ...`); or,
//! for a file of plain records (a model table), into typed records through
//! `serde_path_to_error`, which names the field itself.

use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

use crate::ImportError;

/// Parses a whole document; a syntax error gives its line and column.
pub(crate) fn parse(text: &str, origin: &str) -> Result<Value, ImportError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    serde_json::from_str(text)
        .map_err(|e| ImportError::file(origin, format!("not valid JSON: {e}")))
}

/// Parses a whole document into typed records, through
/// `serde_path_to_error`, so that a wrong or missing field is named by its
/// path (`[2]`, `m1.boundingBox.xLen`) as the scene reader names it; a
/// syntax error gives its line and column, as [`parse`]'s does.
pub(crate) fn parse_typed<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T, ImportError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let de = &mut serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        if inner.is_syntax() || inner.is_eof() {
            ImportError::file(origin, format!("not valid JSON: {inner}"))
        } else if path == "." || path.is_empty() {
            ImportError::file(origin, inner.to_string())
        } else {
            ImportError::field(origin, path, inner.to_string())
        }
    })?;
    de.end()
        .map_err(|e| ImportError::file(origin, format!("not valid JSON: {e}")))?;
    Ok(value)
}

fn kind(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => n.to_string(),
        Value::String(s) => {
            let short: String = s.chars().take(40).collect();
            format!("\"{short}\"")
        }
        Value::Array(_) => "a list".into(),
        Value::Object(_) => "an object".into(),
    }
}

/// A JSON value with where it is: the file and the field path.
pub(crate) struct Node<'a> {
    pub v: &'a Value,
    pub origin: &'a str,
    pub path: String,
}

impl<'a> Node<'a> {
    pub fn root(v: &'a Value, origin: &'a str) -> Node<'a> {
        Node {
            v,
            origin,
            path: String::new(),
        }
    }

    pub fn err(&self, message: impl Into<String>) -> ImportError {
        let field = if self.path.is_empty() {
            "(top level)".to_string()
        } else {
            self.path.clone()
        };
        ImportError::field(self.origin, field, message)
    }

    fn join(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    pub fn object(&self) -> Result<&'a Map<String, Value>, ImportError> {
        self.v
            .as_object()
            .ok_or_else(|| self.err(format!("expected an object, got {}", kind(self.v))))
    }

    /// The field `key`; missing (or null) is an error.
    pub fn get(&self, key: &str) -> Result<Node<'a>, ImportError> {
        self.opt(key)?
            .ok_or_else(|| ImportError::field(self.origin, self.join(key), "missing"))
    }

    /// The field `key`, if present and not null.
    pub fn opt(&self, key: &str) -> Result<Option<Node<'a>>, ImportError> {
        Ok(self
            .object()?
            .get(key)
            .filter(|v| !v.is_null())
            .map(|v| Node {
                v,
                origin: self.origin,
                path: self.join(key),
            }))
    }

    pub fn items(&self) -> Result<Vec<Node<'a>>, ImportError> {
        let list = self
            .v
            .as_array()
            .ok_or_else(|| self.err(format!("expected a list, got {}", kind(self.v))))?;
        Ok(list
            .iter()
            .enumerate()
            .map(|(i, v)| Node {
                v,
                origin: self.origin,
                path: format!("{}[{i}]", self.path),
            })
            .collect())
    }

    pub fn num(&self) -> Result<f64, ImportError> {
        match self.v.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(self.err(format!("expected a number, got {}", kind(self.v)))),
        }
    }

    pub fn str(&self) -> Result<&'a str, ImportError> {
        self.v
            .as_str()
            .ok_or_else(|| self.err(format!("expected a string, got {}", kind(self.v))))
    }

    /// A list of exactly `n` numbers.
    pub fn nums(&self, n: usize) -> Result<Vec<f64>, ImportError> {
        let items = self.items()?;
        if items.len() != n {
            return Err(self.err(format!("expected {n} numbers, got {}", items.len())));
        }
        items.iter().map(Node::num).collect()
    }

    pub fn num_field(&self, key: &str) -> Result<f64, ImportError> {
        self.get(key)?.num()
    }

    pub fn str_field(&self, key: &str) -> Result<&'a str, ImportError> {
        self.get(key)?.str()
    }

    pub fn opt_str(&self, key: &str) -> Result<Option<&'a str>, ImportError> {
        self.opt(key)?.map(|n| n.str()).transpose()
    }
}
