//! Object-token feature columns, defined once.
//!
//! Each scene object becomes one token: a category id (embedded by the model) plus the f32
//! columns below. The caller (the scene→token bridge) is responsible for normalising sizes and
//! room-centred positions to roughly unit scale; this module only fixes the column layout.
//!
//! Frame convention (used by edge features and by the `left`/`right` program directions):
//! `heading_rad` is the counter-clockwise angle from the +x axis to the object's *front*.
//! The front axis is `(cos h, sin h)`, the right axis is `(sin h, -cos h)` (front turned
//! clockwise by 90°).

use serde::{Deserialize, Serialize};

use crate::error::{ModelError, Result};

/// Column of the object width (extent along its right axis).
pub const FEAT_SIZE_W: usize = 0;
/// Column of the object depth (extent along its front axis).
pub const FEAT_SIZE_D: usize = 1;
/// Column of the room-centred x position.
pub const FEAT_POS_X: usize = 2;
/// Column of the room-centred y position.
pub const FEAT_POS_Y: usize = 3;
/// Column of `sin(heading)`.
pub const FEAT_HEADING_SIN: usize = 4;
/// Column of `cos(heading)`.
pub const FEAT_HEADING_COS: usize = 5;
/// Column of the holds-humans flag (0/1).
pub const FEAT_HOLDS_HUMANS: usize = 6;
/// Column of the is-query flag (0/1): 1 only on the token of the object being placed.
pub const FEAT_IS_QUERY: usize = 7;
/// Number of f32 feature columns per token.
pub const NUM_FEATURES: usize = 8;

/// Edge column: offset of object j along object i's front axis.
pub const EDGE_FRONT: usize = 0;
/// Edge column: offset of object j along object i's right axis.
pub const EDGE_RIGHT: usize = 1;
/// Edge column: centre distance between i and j.
pub const EDGE_DIST: usize = 2;
/// Edge column: `sin(heading_j - heading_i)`.
pub const EDGE_REL_SIN: usize = 3;
/// Edge column: `cos(heading_j - heading_i)`.
pub const EDGE_REL_COS: usize = 4;
/// Edge column: 1 when both ends are real objects. Pairs that involve a padded position or a
/// program-structure token (in the second encoder) carry all-zero features, and this flag lets
/// the model tell "no relation" from "zero offset".
pub const EDGE_VALID: usize = 5;
/// Number of geometric edge feature columns.
pub const NUM_EDGE_FEATURES: usize = 6;
/// Width of the edge tensor the model consumes: the features plus a constant-1 column, so the
/// edge embedding's bias is one more weight row (this is what makes the factored edge-attention
/// form exact, see `nn::Attention`).
pub const EDGE_WIDTH: usize = NUM_EDGE_FEATURES + 1;

/// One object of a scene, at token level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectToken {
    /// Category id, `< num_categories` of the model config. Reserved ids (WALL, DOOR, UNKNOWN,
    /// QUERY, ...) are the caller's convention.
    pub category: u32,
    /// `[w, d]`: extent along the right axis and along the front axis (normalised by caller).
    pub size: [f32; 2],
    /// `[x, y]`: room-centred position (normalised by caller).
    pub position: [f32; 2],
    /// Heading in radians, counter-clockwise from +x to the object's front.
    pub heading_rad: f32,
    /// Whether the object's purpose is to hold a human (bed, chair, sofa).
    pub holds_humans: bool,
}

/// One model input: the scene's objects plus which token is the object to place.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneInput {
    /// All tokens: walls, doors, furniture and the query object.
    pub tokens: Vec<ObjectToken>,
    /// Index into `tokens` of the query (object to place / placed object for the classifier).
    pub query: usize,
    /// Per token: may be a constraint's reference (walls, doors, furniture; never the query).
    pub referenceable: Vec<bool>,
    /// Per token: may be the reference of `reachable_by_arm` (things that hold humans).
    pub holds_humans_ref: Vec<bool>,
}

impl SceneInput {
    /// Checks the invariants documented on the fields against a model's category count.
    pub fn validate(&self, num_categories: usize) -> Result<()> {
        let n = self.tokens.len();
        if n == 0 {
            return Err(ModelError::InvalidInput("scene has no tokens".into()));
        }
        if self.query >= n {
            return Err(ModelError::InvalidInput(format!(
                "query index {} out of {} tokens",
                self.query, n
            )));
        }
        if self.referenceable.len() != n || self.holds_humans_ref.len() != n {
            return Err(ModelError::InvalidInput(format!(
                "referenceable ({}) / holds_humans_ref ({}) lengths differ from {} tokens",
                self.referenceable.len(),
                self.holds_humans_ref.len(),
                n
            )));
        }
        if self.referenceable[self.query] {
            return Err(ModelError::InvalidInput(
                "the query token is marked referenceable".into(),
            ));
        }
        if let Some(t) = self
            .tokens
            .iter()
            .find(|t| t.category as usize >= num_categories)
        {
            return Err(ModelError::InvalidInput(format!(
                "category {} >= num_categories {}",
                t.category, num_categories
            )));
        }
        if let Some(t) = self.tokens.iter().find(|t| {
            !(t.size.iter().chain(&t.position).all(|v| v.is_finite()) && t.heading_rad.is_finite())
        }) {
            return Err(ModelError::InvalidInput(format!(
                "non-finite token feature: {t:?}"
            )));
        }
        Ok(())
    }
}

/// The f32 feature row of one token, in the column order of the `FEAT_*` constants.
pub fn token_features(token: &ObjectToken, is_query: bool) -> [f32; NUM_FEATURES] {
    let mut f = [0.0; NUM_FEATURES];
    f[FEAT_SIZE_W] = token.size[0];
    f[FEAT_SIZE_D] = token.size[1];
    f[FEAT_POS_X] = token.position[0];
    f[FEAT_POS_Y] = token.position[1];
    f[FEAT_HEADING_SIN] = token.heading_rad.sin();
    f[FEAT_HEADING_COS] = token.heading_rad.cos();
    f[FEAT_HOLDS_HUMANS] = token.holds_humans as u8 as f32;
    f[FEAT_IS_QUERY] = is_query as u8 as f32;
    f
}

/// Edge features of object `j` seen from object `i`'s frame (`EDGE_*` column order).
pub fn edge_features(i: &ObjectToken, j: &ObjectToken) -> [f32; NUM_EDGE_FEATURES] {
    let (s, c) = i.heading_rad.sin_cos();
    let dx = j.position[0] - i.position[0];
    let dy = j.position[1] - i.position[1];
    let rel = j.heading_rad - i.heading_rad;
    let mut e = [0.0; NUM_EDGE_FEATURES];
    e[EDGE_FRONT] = dx * c + dy * s;
    e[EDGE_RIGHT] = dx * s - dy * c;
    e[EDGE_DIST] = (dx * dx + dy * dy).sqrt();
    e[EDGE_REL_SIN] = rel.sin();
    e[EDGE_REL_COS] = rel.cos();
    e[EDGE_VALID] = 1.0;
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tok(x: f32, y: f32, h: f32) -> ObjectToken {
        ObjectToken {
            category: 1,
            size: [2.0, 1.0],
            position: [x, y],
            heading_rad: h,
            holds_humans: true,
        }
    }

    #[test]
    fn columns_are_distinct_and_dense() {
        let mut cols = [
            FEAT_SIZE_W,
            FEAT_SIZE_D,
            FEAT_POS_X,
            FEAT_POS_Y,
            FEAT_HEADING_SIN,
            FEAT_HEADING_COS,
            FEAT_HOLDS_HUMANS,
            FEAT_IS_QUERY,
        ];
        cols.sort();
        assert_eq!(cols.to_vec(), (0..NUM_FEATURES).collect::<Vec<_>>());
        let mut ecols = [
            EDGE_FRONT,
            EDGE_RIGHT,
            EDGE_DIST,
            EDGE_REL_SIN,
            EDGE_REL_COS,
            EDGE_VALID,
        ];
        ecols.sort();
        assert_eq!(ecols.to_vec(), (0..NUM_EDGE_FEATURES).collect::<Vec<_>>());
    }

    #[test]
    fn token_features_land_in_their_columns() {
        let f = token_features(&tok(0.5, -0.25, std::f32::consts::FRAC_PI_2), true);
        assert_eq!(f[FEAT_SIZE_W], 2.0);
        assert_eq!(f[FEAT_SIZE_D], 1.0);
        assert_eq!(f[FEAT_POS_X], 0.5);
        assert_eq!(f[FEAT_POS_Y], -0.25);
        assert!((f[FEAT_HEADING_SIN] - 1.0).abs() < 1e-6);
        assert!(f[FEAT_HEADING_COS].abs() < 1e-6);
        assert_eq!(f[FEAT_HOLDS_HUMANS], 1.0);
        assert_eq!(f[FEAT_IS_QUERY], 1.0);
        assert_eq!(
            token_features(&tok(0.0, 0.0, 0.0), false)[FEAT_IS_QUERY],
            0.0
        );
    }

    #[test]
    fn edge_features_follow_the_frame_convention() {
        // i faces +y (heading 90°): its right axis is +x.
        let i = tok(0.0, 0.0, std::f32::consts::FRAC_PI_2);
        let right_of_i = tok(1.0, 0.0, 0.0);
        let e = edge_features(&i, &right_of_i);
        assert!(e[EDGE_FRONT].abs() < 1e-6);
        assert!((e[EDGE_RIGHT] - 1.0).abs() < 1e-6);
        assert!((e[EDGE_DIST] - 1.0).abs() < 1e-6);
        assert!(
            (e[EDGE_REL_SIN] + 1.0).abs() < 1e-6,
            "relative heading -90°"
        );
        assert_eq!(e[EDGE_VALID], 1.0);
        let ahead = edge_features(&i, &tok(0.0, 2.0, 0.0));
        assert!((ahead[EDGE_FRONT] - 2.0).abs() < 1e-6 && ahead[EDGE_RIGHT].abs() < 1e-6);
    }

    #[test]
    fn validate_rejects_broken_scenes() {
        let good = SceneInput {
            tokens: vec![tok(0.0, 0.0, 0.0), tok(1.0, 0.0, 0.0)],
            query: 1,
            referenceable: vec![true, false],
            holds_humans_ref: vec![true, false],
        };
        assert!(good.validate(4).is_ok());
        let mut bad = good.clone();
        bad.referenceable[1] = true;
        assert!(bad.validate(4).is_err());
        let mut bad = good.clone();
        bad.query = 5;
        assert!(bad.validate(4).is_err());
        assert!(
            good.validate(1).is_err(),
            "category 1 needs num_categories >= 2"
        );
    }
}
