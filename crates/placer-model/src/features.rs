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

/// How token geometry enters the encoders (a model's config records it).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub enum Frame {
    /// Room-centred position and heading (checkpoints written before the
    /// choice was recorded).
    #[default]
    Room,
    /// Each token in its own frame: instead of position and heading, the
    /// room centre's offset along the token's front and right axes (the
    /// heading columns are 0). Edges are already relative; those touching
    /// an unplaced query (the generator's, which waits at the centre facing
    /// +x) keep only what does not depend on that made-up pose. A turned
    /// room then looks the same to the model.
    Relative,
}

impl<'de> Deserialize<'de> for Frame {
    fn deserialize<D: serde::Deserializer<'de>>(
        deserializer: D,
    ) -> std::result::Result<Self, D::Error> {
        #[derive(Deserialize)]
        enum Record {
            Room,
            Relative,
        }
        // A missing field reaches an `Option` as `None`: a checkpoint
        // written before the frame was recorded used the room's.
        Ok(match Option::<Record>::deserialize(deserializer)? {
            Some(Record::Relative) => Frame::Relative,
            Some(Record::Room) | None => Frame::Room,
        })
    }
}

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

/// One of the eight symmetries of the square (the dihedral group D4): a
/// mirror `x → -x` (when `mirror`), then `quarter_turns` counter-clockwise
/// quarter turns about the room centre.
///
/// Programs are written in their reference objects' frames, so a turned
/// room keeps its program and a mirrored one keeps it with `left` and
/// `right` swapped ([`ProgramTarget::mirrored`](crate::ProgramTarget::mirrored)).
/// Training on random symmetries of each scene stops the models from
/// learning where rooms happen to put their doors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Symmetry {
    /// Counter-clockwise quarter turns, 0–3.
    pub quarter_turns: u8,
    /// Whether x is negated first.
    pub mirror: bool,
}

impl Symmetry {
    /// The identity.
    pub const IDENTITY: Symmetry = Symmetry {
        quarter_turns: 0,
        mirror: false,
    };

    /// Symmetry `i % 8`: turns `i % 4`, mirrored when `i % 8 >= 4`.
    pub fn from_index(i: u64) -> Symmetry {
        Symmetry {
            quarter_turns: (i % 4) as u8,
            mirror: i % 8 >= 4,
        }
    }

    /// Image of a room-centred point.
    pub fn apply_point(self, [x, y]: [f32; 2]) -> [f32; 2] {
        let x = if self.mirror { -x } else { x };
        match self.quarter_turns % 4 {
            0 => [x, y],
            1 => [-y, x],
            2 => [-x, -y],
            _ => [y, -x],
        }
    }

    /// Image of a heading (radians counter-clockwise from +x).
    pub fn apply_heading(self, h: f32) -> f32 {
        let h = if self.mirror {
            std::f32::consts::PI - h
        } else {
            h
        };
        h + f32::from(self.quarter_turns % 4) * std::f32::consts::FRAC_PI_2
    }

    /// Image of a token (size and flags are unchanged).
    pub fn apply_token(self, t: &ObjectToken) -> ObjectToken {
        ObjectToken {
            position: self.apply_point(t.position),
            heading_rad: self.apply_heading(t.heading_rad),
            ..t.clone()
        }
    }
}

impl SceneInput {
    /// The scene under symmetry `s`. The query token moves too when
    /// `move_query`; the generator's query has no placement (it waits at
    /// the centre facing +x), so it keeps that pose.
    pub fn transformed(&self, s: Symmetry, move_query: bool) -> SceneInput {
        let tokens = self
            .tokens
            .iter()
            .enumerate()
            .map(|(i, t)| {
                if i == self.query && !move_query {
                    t.clone()
                } else {
                    s.apply_token(t)
                }
            })
            .collect();
        SceneInput {
            tokens,
            ..self.clone()
        }
    }
}

/// The f32 feature row of one token, in the column order of the `FEAT_*` constants.
pub fn token_features(token: &ObjectToken, is_query: bool, frame: Frame) -> [f32; NUM_FEATURES] {
    let mut f = [0.0; NUM_FEATURES];
    f[FEAT_SIZE_W] = token.size[0];
    f[FEAT_SIZE_D] = token.size[1];
    match frame {
        Frame::Room => {
            f[FEAT_POS_X] = token.position[0];
            f[FEAT_POS_Y] = token.position[1];
            f[FEAT_HEADING_SIN] = token.heading_rad.sin();
            f[FEAT_HEADING_COS] = token.heading_rad.cos();
        }
        Frame::Relative => {
            let (s, c) = token.heading_rad.sin_cos();
            let [x, y] = token.position;
            // The centre (origin) seen from the token, as edge_features sees j from i.
            f[FEAT_POS_X] = -(x * c + y * s);
            f[FEAT_POS_Y] = -(x * s - y * c);
        }
    }
    f[FEAT_HOLDS_HUMANS] = token.holds_humans as u8 as f32;
    f[FEAT_IS_QUERY] = is_query as u8 as f32;
    f
}

/// [`edge_features`] under `frame`, where `i_unplaced` / `j_unplaced` say
/// that end is a query without a placement: in [`Frame::Relative`] its
/// made-up heading is left out, and so is its made-up frame when it is `i`.
pub fn edge_features_in(
    i: &ObjectToken,
    j: &ObjectToken,
    frame: Frame,
    i_unplaced: bool,
    j_unplaced: bool,
) -> [f32; NUM_EDGE_FEATURES] {
    let mut e = edge_features(i, j);
    if frame == Frame::Relative && (i_unplaced || j_unplaced) {
        e[EDGE_REL_SIN] = 0.0;
        e[EDGE_REL_COS] = 0.0;
        if i_unplaced {
            e[EDGE_FRONT] = 0.0;
            e[EDGE_RIGHT] = 0.0;
        }
    }
    e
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
        let f = token_features(
            &tok(0.5, -0.25, std::f32::consts::FRAC_PI_2),
            true,
            Frame::Room,
        );
        assert_eq!(f[FEAT_SIZE_W], 2.0);
        assert_eq!(f[FEAT_SIZE_D], 1.0);
        assert_eq!(f[FEAT_POS_X], 0.5);
        assert_eq!(f[FEAT_POS_Y], -0.25);
        assert!((f[FEAT_HEADING_SIN] - 1.0).abs() < 1e-6);
        assert!(f[FEAT_HEADING_COS].abs() < 1e-6);
        assert_eq!(f[FEAT_HOLDS_HUMANS], 1.0);
        assert_eq!(f[FEAT_IS_QUERY], 1.0);
        assert_eq!(
            token_features(&tok(0.0, 0.0, 0.0), false, Frame::Room)[FEAT_IS_QUERY],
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
    fn symmetries_keep_edge_geometry_and_mirrors_flip_sides() {
        let a = tok(0.3, -0.7, 0.4);
        let b = tok(-1.1, 0.9, 2.0);
        let e = edge_features(&a, &b);
        for i in 0..8 {
            let s = Symmetry::from_index(i);
            let f = edge_features(&s.apply_token(&a), &s.apply_token(&b));
            let sign = if s.mirror { -1.0 } else { 1.0 };
            assert!((f[EDGE_FRONT] - e[EDGE_FRONT]).abs() < 1e-5, "{s:?}");
            assert!((f[EDGE_RIGHT] - sign * e[EDGE_RIGHT]).abs() < 1e-5, "{s:?}");
            assert!((f[EDGE_DIST] - e[EDGE_DIST]).abs() < 1e-5, "{s:?}");
            assert!(
                (f[EDGE_REL_SIN] - sign * e[EDGE_REL_SIN]).abs() < 1e-5,
                "{s:?}"
            );
            assert!((f[EDGE_REL_COS] - e[EDGE_REL_COS]).abs() < 1e-5, "{s:?}");
        }
        // A quarter turn takes +x to +y and heading 0 to 90°.
        let q = Symmetry::from_index(1);
        assert_eq!(q.apply_point([1.0, 0.0]), [0.0, 1.0]);
        assert!((q.apply_heading(0.0) - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
        assert_eq!(Symmetry::from_index(0), Symmetry::IDENTITY);
        let distinct: std::collections::HashSet<_> = (0..8).map(Symmetry::from_index).collect();
        assert_eq!(distinct.len(), 8);
    }

    #[test]
    fn relative_features_do_not_see_a_turn_and_mirrors_flip_sides() {
        let scene = SceneInput {
            tokens: vec![tok(1.0, 0.5, 0.3), tok(-0.4, 0.9, 2.0), tok(0.0, 0.0, 0.0)],
            query: 2,
            referenceable: vec![true, true, false],
            holds_humans_ref: vec![true, true, false],
        };
        let features = |s: &SceneInput| -> Vec<f32> {
            let n = s.tokens.len();
            let mut out = Vec::new();
            for (i, t) in s.tokens.iter().enumerate() {
                out.extend(token_features(t, i == s.query, Frame::Relative));
                for j in 0..n {
                    out.extend(edge_features_in(
                        t,
                        &s.tokens[j],
                        Frame::Relative,
                        i == s.query,
                        j == s.query,
                    ));
                }
            }
            out
        };
        let base = features(&scene);
        for i in 0..8 {
            let sym = Symmetry::from_index(i);
            let turned = features(&scene.transformed(sym, false));
            for (a, b) in base.iter().zip(&turned) {
                // A mirror flips the sign of the right-axis and sine columns.
                assert!((a.abs() - b.abs()).abs() < 1e-5, "{sym:?}: {a} vs {b}");
                if !sym.mirror {
                    assert!((a - b).abs() < 1e-5, "{sym:?}: {a} vs {b}");
                }
            }
        }
        // The room frame does see the turn.
        let room = token_features(&scene.tokens[0], false, Frame::Room);
        let turned = token_features(
            &Symmetry::from_index(1).apply_token(&scene.tokens[0]),
            false,
            Frame::Room,
        );
        assert_ne!(room, turned);
    }

    #[test]
    fn the_generator_query_keeps_its_pose() {
        let scene = SceneInput {
            tokens: vec![tok(1.0, 0.5, 0.0), tok(0.0, 0.0, 0.0)],
            query: 1,
            referenceable: vec![true, false],
            holds_humans_ref: vec![true, false],
        };
        let s = Symmetry::from_index(5);
        let kept = scene.transformed(s, false);
        assert_eq!(kept.tokens[1], scene.tokens[1]);
        assert_eq!(kept.tokens[0], s.apply_token(&scene.tokens[0]));
        let moved = scene.transformed(s, true);
        assert_eq!(moved.tokens[1], s.apply_token(&scene.tokens[1]));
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
