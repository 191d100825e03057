//! A 3D-FRONT piece (an entry of `furniture[]` placed by a room's child):
//! its category from its names ([`crate::threedfront_names`]), its
//! footprint from its `bbox` or its model's box, its heading; or a door.

use crate::threedfront::{Child, DOOR_REACH, Kind, ModelDb, Names, heading_of, rotate};
use crate::threedfront_house::{BboxItem, FurnitureRec};
use crate::{Door, ImportError, Object, Room};

/// A piece's `bbox` (at `field`): three numbers, also as `[[a, b, c]]`
/// (as some real files nest it), in the order the file gives them.
fn read_bbox(items: &[BboxItem], origin: &str, field: &str) -> Result<[f64; 3], ImportError> {
    let wrong = |at: String, got: usize| {
        ImportError::field(origin, at, format!("expected 3 numbers, got {got}"))
    };
    let s: Vec<f64> = match items {
        [BboxItem::List(inner)] if inner.len() == 3 => inner.clone(),
        [BboxItem::List(inner)] => return Err(wrong(format!("{field}[0]"), inner.len())),
        _ if items.len() != 3 => return Err(wrong(field.to_string(), items.len())),
        _ => items
            .iter()
            .enumerate()
            .map(|(i, b)| match b {
                BboxItem::Num(x) => Ok(*x),
                BboxItem::List(_) => Err(ImportError::field(
                    origin,
                    format!("{field}[{i}]"),
                    "expected a number, got a list",
                )),
            })
            .collect::<Result<_, _>>()?,
    };
    if s.iter().any(|&v| v < 0.0) {
        return Err(ImportError::field(
            origin,
            field,
            format!("sizes must not be negative, got {s:?}"),
        ));
    }
    Ok([s[0], s[1], s[2]])
}

fn text(t: &Option<crate::json::Text>) -> Option<&str> {
    t.as_ref().map(|t| t.0.as_str())
}

/// A piece of the house's `furniture`, with where it is.
pub(crate) struct Piece<'a> {
    pub(crate) f: &'a FurnitureRec,
    pub(crate) origin: &'a str,
    pub(crate) index: usize,
}

/// One furniture child of `room`: pushed to its furniture, or returned
/// when it is a door; left out (with a note where worth one) otherwise.
pub(crate) fn read_piece(
    child: &Child,
    piece: &Piece,
    db: Option<&ModelDb>,
    room: &mut Room,
    notes: &mut Vec<String>,
) -> Result<Option<Door>, ImportError> {
    let f = piece.f;
    let name = f.uid.0.as_str();
    let model = text(&f.jid).and_then(|j| db.and_then(|db| db.models.get(j)));
    let names = Names {
        model,
        category: text(&f.category),
        super_category: text(&f.super_category),
        title: text(&f.title),
    };
    let bbox = match &f.bbox {
        Some(b) => {
            let b = read_bbox(
                &b.0,
                piece.origin,
                &format!("furniture[{}].bbox", piece.index),
            )?;
            // An entry with a `category` gives its model's extents along
            // the model's own x, y (up), z; a title-only entry gives them
            // as width, depth, height, as the ToolBox tables do. Measured
            // on real houses: each reading is the only one whose
            // footprints stay inside their floors (docs/import.md).
            Some(match f.category {
                Some(_) => [b[0], b[2], b[1]],
                None => b,
            })
        }
        None => model.and_then(|m| m.size),
    };
    let size = bbox.map(|b| [b[0] * child.scale[0].abs(), b[1] * child.scale[2].abs()]);
    let kind = names.kind(size.map_or(0.0, |s| s[0]), &room.room_type);
    let label = match &kind {
        Kind::Category(_, orig) => orig.clone(),
        _ => names.category.or(names.title).unwrap_or("door").to_string(),
    };
    if kind == Kind::Skip {
        return Ok(None);
    }
    let Some(size) = size else {
        notes.push(format!("{}: skipped {name} ({label}): no bbox", room.id));
        return Ok(None);
    };
    let position = [child.pos[0], -child.pos[2]];
    let x = rotate(child.rot, [1.0, 0.0, 0.0]);
    let (ax, ay) = (x[0], -x[2]);
    let axis_len = ax.hypot(ay);
    let Kind::Category(cat, _) = kind else {
        return Ok(Some(Door {
            center: position,
            width: size[0],
            orig: label,
            reach: DOOR_REACH,
            axis: (axis_len > 1e-6).then(|| [ax / axis_len, ay / axis_len]),
        }));
    };
    let Some(heading) = heading_of(child.rot) else {
        notes.push(format!(
            "{}: skipped {name}: its front points up or down",
            room.id
        ));
        return Ok(None);
    };
    room.add_piece(Object {
        category: cat.to_string(),
        size,
        position,
        heading,
        orig: label,
    });
    Ok(None)
}
