//! Bitset masks `[4, H, W]`: one u64 word per 64 cells of a row, so `and`,
//! `or` and rectangle fills are word operations.

/// Placement options of the query: orientation k × row i × column j.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Mask {
    width: usize,
    height: usize,
    words_per_row: usize,
    bits: Vec<u64>,
}

impl Mask {
    pub fn empty(width: usize, height: usize) -> Mask {
        let words_per_row = width.div_ceil(64);
        Mask {
            width,
            height,
            words_per_row,
            bits: vec![0; 4 * height * words_per_row],
        }
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    fn plane(&self) -> usize {
        self.height * self.words_per_row
    }

    pub fn get(&self, k: usize, i: usize, j: usize) -> bool {
        let w = self.bits[k * self.plane() + i * self.words_per_row + j / 64];
        w >> (j % 64) & 1 == 1
    }

    pub fn set(&mut self, k: usize, i: usize, j: usize, value: bool) {
        let at = k * self.plane() + i * self.words_per_row + j / 64;
        if value {
            self.bits[at] |= 1 << (j % 64);
        } else {
            self.bits[at] &= !(1 << (j % 64));
        }
    }

    pub fn clear(&mut self) {
        self.bits.fill(0);
    }

    /// Sets rows `i0..=i1`, columns `j0..=j1` of orientation k (inclusive,
    /// already clipped to the grid).
    pub fn fill_rect(&mut self, k: usize, i0: usize, i1: usize, j0: usize, j1: usize) {
        // Checked in release too: past the width a fill would set a row's
        // padding bits, which `count` and `is_empty` would then see.
        assert!(
            k < 4 && i0 <= i1 && i1 < self.height && j0 <= j1 && j1 < self.width,
            "Mask::fill_rect: orientation {k}, rows {i0}..={i1}, columns {j0}..={j1} \
             outside a {}x{} mask",
            self.width,
            self.height
        );
        let (w0, w1) = (j0 / 64, j1 / 64);
        let base = k * self.plane();
        for i in i0..=i1 {
            let row =
                &mut self.bits[base + i * self.words_per_row..base + (i + 1) * self.words_per_row];
            for (w, word) in row.iter_mut().enumerate().take(w1 + 1).skip(w0) {
                let lo = if w == w0 { j0 % 64 } else { 0 };
                let hi = if w == w1 { j1 % 64 } else { 63 };
                *word |= (u64::MAX >> (63 - hi)) & (u64::MAX << lo);
            }
        }
    }

    /// Sets every cell of orientation k.
    pub fn fill_orientation(&mut self, k: usize) {
        if self.width > 0 && self.height > 0 {
            self.fill_rect(k, 0, self.height - 1, 0, self.width - 1);
        }
    }

    /// Row `i` of orientation `k` as words (for building masks row by row).
    pub fn row_mut(&mut self, k: usize, i: usize) -> &mut [u64] {
        let at = k * self.plane() + i * self.words_per_row;
        &mut self.bits[at..at + self.words_per_row]
    }

    /// Rows `start..end` of orientation k, as one run of words.
    pub fn rows_mut(&mut self, k: usize, start: usize, end: usize) -> &mut [u64] {
        let at = k * self.plane();
        &mut self.bits[at + start * self.words_per_row..at + end * self.words_per_row]
    }

    pub fn rows(&self, k: usize, start: usize, end: usize) -> &[u64] {
        let at = k * self.plane();
        &self.bits[at + start * self.words_per_row..at + end * self.words_per_row]
    }

    pub fn row(&self, k: usize, i: usize) -> &[u64] {
        let at = k * self.plane() + i * self.words_per_row;
        &self.bits[at..at + self.words_per_row]
    }

    /// Masks are combined only on one grid: a mask of another shape is a
    /// bug in the caller (inputs are checked against the grid when read),
    /// and word-wise combining would silently mix unrelated cells.
    fn check_same_shape(&self, other: &Mask, op: &str) {
        assert!(
            self.width == other.width && self.height == other.height,
            "Mask::{op}: a {}x{} mask combined with a {}x{} one",
            self.width,
            self.height,
            other.width,
            other.height
        );
    }

    pub fn and_assign(&mut self, other: &Mask) {
        self.check_same_shape(other, "and_assign");
        self.bits
            .iter_mut()
            .zip(&other.bits)
            .for_each(|(a, b)| *a &= b);
    }

    pub fn or_assign(&mut self, other: &Mask) {
        self.check_same_shape(other, "or_assign");
        self.bits
            .iter_mut()
            .zip(&other.bits)
            .for_each(|(a, b)| *a |= b);
    }

    /// Clears the cells set in `other`.
    pub fn and_not_assign(&mut self, other: &Mask) {
        self.check_same_shape(other, "and_not_assign");
        self.bits
            .iter_mut()
            .zip(&other.bits)
            .for_each(|(a, b)| *a &= !b);
    }

    pub fn count(&self) -> usize {
        self.bits.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Cells set in each orientation (N, E, S, W).
    pub fn orientation_counts(&self) -> [usize; 4] {
        std::array::from_fn(|k| self.count_orientation(k))
    }

    pub fn count_orientation(&self, k: usize) -> usize {
        let p = self.plane();
        self.bits[k * p..(k + 1) * p]
            .iter()
            .map(|w| w.count_ones() as usize)
            .sum()
    }

    pub fn is_empty(&self) -> bool {
        self.bits.iter().all(|&w| w == 0)
    }

    /// Orientations with at least one set cell.
    pub fn orientations(&self) -> Vec<usize> {
        (0..4).filter(|&k| self.count_orientation(k) > 0).collect()
    }

    /// This mask with every orientation but `k` cleared.
    pub fn only_orientation(&self, k: usize) -> Mask {
        let mut out = Mask::empty(self.width, self.height);
        let p = self.plane();
        out.bits[k * p..(k + 1) * p].copy_from_slice(&self.bits[k * p..(k + 1) * p]);
        out
    }

    /// OR over orientations, as `[H, W]` booleans row-major.
    pub fn collapsed(&self) -> Vec<bool> {
        let mut out = vec![false; self.width * self.height];
        for k in 0..4 {
            for i in 0..self.height {
                for j in 0..self.width {
                    out[i * self.width + j] |= self.get(k, i, j);
                }
            }
        }
        out
    }

    /// Set cells as `(k, i, j)`, in order.
    pub fn cells(&self) -> impl Iterator<Item = (usize, usize, usize)> + '_ {
        (0..4).flat_map(move |k| {
            (0..self.height).flat_map(move |i| {
                self.row(k, i)
                    .iter()
                    .enumerate()
                    .flat_map(move |(w, &word)| {
                        let mut word = word;
                        std::iter::from_fn(move || {
                            (word != 0).then(|| {
                                let b = word.trailing_zeros() as usize;
                                word &= word - 1;
                                (k, i, w * 64 + b)
                            })
                        })
                    })
            })
        })
    }

    /// Bytes `[4, H, W]`, C order, 0/1.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(4 * self.width * self.height);
        for k in 0..4 {
            for i in 0..self.height {
                for j in 0..self.width {
                    out.push(self.get(k, i, j) as u8);
                }
            }
        }
        out
    }

    /// From bytes `[4, H, W]` (non-zero = set).
    pub fn from_bytes(width: usize, height: usize, bytes: &[u8]) -> Mask {
        let mut m = Mask::empty(width, height);
        for (n, &b) in bytes.iter().enumerate().take(4 * width * height) {
            if b != 0 {
                let (k, rest) = (n / (width * height), n % (width * height));
                m.set(k, rest / width, rest % width, true);
            }
        }
        m
    }
}

/// The mask as an `ndarray` array `[4, H, W]` (orientation, row, column;
/// row 0 the southmost), as the `.npy` files hold it.
#[cfg(feature = "ndarray")]
impl Mask {
    pub fn to_ndarray(&self) -> ndarray::Array3<bool> {
        ndarray::Array3::from_shape_fn((4, self.height, self.width), |(k, i, j)| self.get(k, i, j))
    }

    /// From an array `[4, H, W]`; `None` when its first axis is not 4.
    pub fn from_ndarray(array: ndarray::ArrayView3<bool>) -> Option<Mask> {
        let (four, height, width) = array.dim();
        if four != 4 {
            return None;
        }
        let mut m = Mask::empty(width, height);
        for ((k, i, j), &set) in array.indexed_iter() {
            if set {
                m.set(k, i, j, true);
            }
        }
        Some(m)
    }
}

#[cfg(test)]
mod tests {

    #[cfg(feature = "ndarray")]
    #[test]
    fn the_ndarray_view_has_the_npy_layout_and_round_trips() {
        let mut m = Mask::empty(70, 3);
        m.set(2, 1, 65, true);
        m.set(0, 0, 0, true);
        let a = m.to_ndarray();
        assert_eq!(a.dim(), (4, 3, 70));
        let flat: Vec<u8> = a.iter().map(|&b| b as u8).collect();
        assert_eq!(flat, m.to_bytes());
        assert!(a[[2, 1, 65]] && !a[[2, 1, 64]]);
        assert_eq!(Mask::from_ndarray(a.view()), Some(m));
        assert_eq!(
            Mask::from_ndarray(ndarray::Array3::from_elem((3, 1, 1), true).view()),
            None
        );
    }
    use super::*;

    #[test]
    fn rect_fill_crosses_word_boundaries() {
        let mut m = Mask::empty(130, 5);
        m.fill_rect(2, 1, 3, 60, 129);
        assert_eq!(m.count(), 3 * 70);
        assert!(m.get(2, 1, 60) && m.get(2, 3, 129) && m.get(2, 2, 64));
        assert!(!m.get(2, 1, 59) && !m.get(2, 0, 100) && !m.get(1, 2, 100));
        assert_eq!(m.orientations(), vec![2]);
        let mut other = Mask::empty(130, 5);
        other.fill_rect(2, 0, 4, 0, 63);
        let mut both = m.clone();
        both.and_assign(&other);
        assert_eq!(both.count(), 3 * 4);
        let mut only_m = m.clone();
        only_m.and_not_assign(&other);
        assert_eq!(only_m.count(), 3 * 70 - 12);
        assert!(only_m.get(2, 1, 64) && !only_m.get(2, 1, 63));
        m.or_assign(&other);
        assert_eq!(m.count(), 3 * 70 + 5 * 64 - 12);
        assert_eq!(Mask::from_bytes(130, 5, &m.to_bytes()), m);
        assert_eq!(m.cells().count(), m.count());
    }

    #[test]
    #[should_panic(expected = "Mask::and_assign: a 65x2 mask combined with a 70x2 one")]
    fn masks_of_two_shapes_are_not_combined() {
        // The same number of words per row: only the shape check can tell.
        Mask::empty(65, 2).and_assign(&Mask::empty(70, 2));
    }

    #[test]
    fn out_of_range_fills_and_combinations_are_refused_in_release_too() {
        let fill = |k, i1, j1| {
            std::panic::catch_unwind(move || Mask::empty(70, 3).fill_rect(k, 0, i1, 0, j1))
        };
        assert!(fill(0, 2, 69).is_ok());
        // Past the width but inside the row's last word.
        assert!(fill(0, 2, 70).is_err());
        assert!(fill(0, 3, 69).is_err());
        assert!(fill(4, 2, 69).is_err());
        let (a, b) = (Mask::empty(70, 3), Mask::empty(70, 2));
        let or = std::panic::catch_unwind(|| a.clone().or_assign(&b));
        let and_not = std::panic::catch_unwind(|| a.clone().and_not_assign(&b));
        assert!(or.is_err() && and_not.is_err());
    }
}
