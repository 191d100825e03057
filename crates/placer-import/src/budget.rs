//! Bounds on the work one house may ask for. A file within the size limits
//! can still amplify: every door of a Sweet Home 3D plan is tested against
//! every room (5,000 rooms and 200,000 doors fit in 103 KB), and a 3D-FRONT
//! mesh is read again for each child that places it (one mesh, 3,000
//! children: 133 M triangles). The readers count that work as they go and
//! stop at a limit, with one line saying what was too much.

use crate::ImportError;

/// Most floor-edge tests one house may take to find the rooms of its doors
/// and pieces (each candidate room costs its floor's vertex count).
pub const MAX_PLACEMENT_TESTS: u64 = 1 << 24;
/// Most numbers (coordinates and vertex indices) one house may read from
/// floor and door meshes, counting a mesh again for each child placing it.
pub const MAX_MESH_NUMBERS: u64 = 1 << 22;
/// Most doors one room may gather; a room reached by more is left out with
/// a note (no real room has this many, and each costs work in `finish`).
pub const MAX_ROOM_DOORS: usize = 4 * placer_scene::MAX_OBJECTS;

/// Work left of one limit while one house is read.
pub(crate) struct Budget {
    left: u64,
    limit: u64,
    unit: &'static str,
}

impl Budget {
    /// Tests of doors and pieces against floors, up to [`MAX_PLACEMENT_TESTS`].
    pub fn placement() -> Budget {
        Budget {
            left: MAX_PLACEMENT_TESTS,
            limit: MAX_PLACEMENT_TESTS,
            unit: "floor-edge tests placing doors and pieces in rooms",
        }
    }

    /// Numbers read from meshes, up to [`MAX_MESH_NUMBERS`].
    pub fn meshes() -> Budget {
        Budget {
            left: MAX_MESH_NUMBERS,
            limit: MAX_MESH_NUMBERS,
            unit: "numbers read from floor and door meshes (once per child placing one)",
        }
    }

    /// Spends `n`; past the limit, an error at `origin` naming `what`
    /// (the element that went over, and why it costs so much).
    pub fn spend(
        &mut self,
        n: usize,
        origin: &str,
        what: impl FnOnce() -> String,
    ) -> Result<(), ImportError> {
        match self.left.checked_sub(n as u64) {
            Some(left) => {
                self.left = left;
                Ok(())
            }
            None => Err(ImportError::file(
                origin,
                format!(
                    "{}: the house takes more than the limit of {} {}",
                    what(),
                    self.limit,
                    self.unit
                ),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spending_stops_exactly_at_the_limit() {
        let mut b = Budget::placement();
        b.spend(MAX_PLACEMENT_TESTS as usize - 1, "h", String::new)
            .unwrap();
        b.spend(1, "h", String::new).unwrap();
        let e = b.spend(1, "h", || "door 7".into()).unwrap_err().to_string();
        assert!(e.starts_with("h: door 7: the house takes more than"), "{e}");
        assert!(!e.contains('\n'), "{e}");
    }
}
