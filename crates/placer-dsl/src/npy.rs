//! The `.npy` files of masks (NumPy format 1.0, `[4, H, W]`, C order):
//! written as `uint8`, read as `uint8` or `bool`. Writing goes to a temporary
//! file renamed into place (`placer_scene::write_atomically`), so a failed
//! write leaves nothing behind.

use std::path::Path;

use thiserror::Error;

use crate::mask::Mask;

#[derive(Debug, Error)]
pub enum NpyError {
    #[error(transparent)]
    Io(#[from] placer_scene::PathError),
    #[error("{path}: not a mask .npy: {message}")]
    Format { path: String, message: String },
}

pub fn mask_to_npy_bytes(mask: &Mask) -> Vec<u8> {
    let mut header = format!(
        "{{'descr': '|u1', 'fortran_order': False, 'shape': (4, {}, {}), }}",
        mask.height(),
        mask.width()
    );
    // Magic (6) + version (2) + length (2) + header + '\n' is a multiple of 64.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + 4 * mask.width() * mask.height());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(&mask.to_bytes());
    out
}

pub fn write_mask_npy(path: &Path, mask: &Mask) -> Result<(), NpyError> {
    Ok(placer_scene::write_atomically(
        path,
        &mask_to_npy_bytes(mask),
    )?)
}

pub fn read_mask_npy(path: &Path) -> Result<Mask, NpyError> {
    // The largest grid's mask (2^26 cells) and a generous header.
    let bytes = placer_scene::read_limited(path, (1 << 26) + (1 << 16))?;
    read_mask_npy_bytes(&bytes, &path.display().to_string())
}

/// Parses `.npy` bytes; `origin` names them in errors.
pub fn read_mask_npy_bytes(bytes: &[u8], origin: &str) -> Result<Mask, NpyError> {
    let fail = |message: &str| NpyError::Format {
        path: origin.to_string(),
        message: message.to_string(),
    };
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(fail("missing NumPy magic"));
    }
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10usize),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        _ => return Err(fail("unsupported .npy version")),
    };
    let header = bytes
        .get(start..start.saturating_add(len))
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(|| fail("truncated header"))?;
    let squashed: String = header.chars().filter(|c| !c.is_whitespace()).collect();
    if !(squashed.contains("'descr':'|u1'")
        || squashed.contains("'descr':'|b1'")
        || squashed.contains("'descr':'u1'"))
    {
        return Err(fail("dtype must be uint8 or bool"));
    }
    if squashed.contains("'fortran_order':True") {
        return Err(fail("Fortran order is not supported"));
    }
    let shape_at = squashed.find("'shape':(").ok_or_else(|| fail("no shape"))? + 9;
    let shape_end = squashed[shape_at..]
        .find(')')
        .ok_or_else(|| fail("bad shape"))?
        + shape_at;
    let dims: Vec<usize> = squashed[shape_at..shape_end]
        .split(',')
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().map_err(|_| fail("bad shape")))
        .collect::<Result<_, _>>()?;
    let [four, h, w] = dims[..] else {
        return Err(fail("shape must be [4, H, W]"));
    };
    if four != 4 {
        return Err(fail("first dimension must be 4 orientations"));
    }
    // The grid's limits, before anything is allocated for the shape (and
    // with no product that could wrap).
    let (max_side, max_cells) = (placer_scene::MAX_GRID_SIDE, placer_scene::MAX_GRID_CELLS);
    if h == 0 || w == 0 || h > max_side || w > max_side || 4 * h * w > max_cells {
        return Err(fail(&format!(
            "shape (4, {h}, {w}) is outside the grid limits (1 to {max_side} rows and columns, 4·H·W at most {max_cells})"
        )));
    }
    let data = &bytes[start + len..];
    if data.len() != 4 * h * w {
        return Err(fail("data length does not match the shape"));
    }
    Ok(Mask::from_bytes(w, h, data))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_round_trip() {
        let mut m = Mask::empty(70, 3);
        m.fill_rect(1, 0, 2, 5, 66);
        m.set(3, 2, 69, true);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.npy");
        write_mask_npy(&path, &m).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!((bytes.len() - 4 * 70 * 3) % 64, 0);
        assert_eq!(read_mask_npy(&path).unwrap(), m);
        std::fs::write(&path, &bytes[..bytes.len() - 1]).unwrap();
        assert!(read_mask_npy(&path).is_err());
        assert!(write_mask_npy(&dir.path().join("no-such-dir/m.npy"), &m).is_err());
    }

    fn with_shape(shape: &str, data: usize) -> Vec<u8> {
        let header = format!("{{'descr': '|u1', 'fortran_order': False, 'shape': {shape}, }}\n");
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.resize(out.len() + data, 0);
        out
    }

    #[test]
    fn a_crafted_shape_is_refused_before_anything_is_allocated() {
        // 4·h·w wraps to 0 in 64 bits: an empty body once matched it.
        for shape in [
            "(4, 4294967296, 1073741824)",
            "(4, 18446744073709551615, 1)",
            "(4, 0, 5)",
            "(4, 4097, 1)",
        ] {
            let e = read_mask_npy_bytes(&with_shape(shape, 0), "m.npy").unwrap_err();
            assert!(e.to_string().contains("grid limits"), "{shape}: {e}");
        }
        let ok = read_mask_npy_bytes(&with_shape("(4, 2, 3)", 24), "m.npy").unwrap();
        assert_eq!((ok.width(), ok.height()), (3, 2));
        // A v2 header length past the end of the bytes.
        let mut v2 = b"\x93NUMPY\x02\x00\xff\xff\xff\xff".to_vec();
        v2.push(b'{');
        assert!(read_mask_npy_bytes(&v2, "m.npy").is_err());
    }
}
