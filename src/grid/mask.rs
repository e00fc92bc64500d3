//! The 512-bit active mask of one tile, bit `n` for leaf offset `n`, laid out
//! as OpenVDB's `NodeMask<3>` (eight 64-bit words, word `n >> 6`).
//!
//! ```
//! use firehair::grid::Mask;
//! let mut m = Mask::EMPTY;
//! m.set(5, true);
//! assert!(m.get(5) && m.count() == 1);
//! ```

/// Active bits of one tile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Mask(pub [u64; 8]);

impl Mask {
    /// No voxel active.
    pub const EMPTY: Mask = Mask([0; 8]);
    /// Every voxel active.
    pub const FULL: Mask = Mask([u64::MAX; 8]);

    /// Whether voxel `n` is active.
    #[inline]
    pub fn get(&self, n: usize) -> bool {
        self.0[n >> 6] >> (n & 63) & 1 == 1
    }

    /// Sets voxel `n`'s state.
    #[inline]
    pub fn set(&mut self, n: usize, on: bool) {
        let bit = 1u64 << (n & 63);
        if on {
            self.0[n >> 6] |= bit;
        } else {
            self.0[n >> 6] &= !bit;
        }
    }

    /// Number of active voxels.
    pub fn count(&self) -> u32 {
        self.0.iter().map(|w| w.count_ones()).sum()
    }

    /// No voxel active.
    pub fn is_empty(&self) -> bool {
        self.0.iter().all(|&w| w == 0)
    }

    /// Every voxel active.
    pub fn is_full(&self) -> bool {
        self.0.iter().all(|&w| w == u64::MAX)
    }

    /// Bitwise union.
    pub fn union(&self, other: &Mask) -> Mask {
        let mut out = *self;
        for (a, b) in out.0.iter_mut().zip(other.0) {
            *a |= b;
        }
        out
    }

    /// Bitwise intersection.
    pub fn intersection(&self, other: &Mask) -> Mask {
        let mut out = *self;
        for (a, b) in out.0.iter_mut().zip(other.0) {
            *a &= b;
        }
        out
    }

    /// Offsets of the active voxels, ascending.
    pub fn iter_on(&self) -> impl Iterator<Item = usize> + '_ {
        self.0.iter().enumerate().flat_map(|(w, &word)| {
            let mut bits = word;
            std::iter::from_fn(move || {
                if bits == 0 {
                    return None;
                }
                let b = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                Some(w * 64 + b)
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_and_iteration() {
        let mut m = Mask::EMPTY;
        for n in [0, 63, 64, 511] {
            m.set(n, true);
        }
        assert_eq!(m.iter_on().collect::<Vec<_>>(), vec![0, 63, 64, 511]);
        m.set(63, false);
        assert_eq!(m.count(), 3);
        assert!(Mask::FULL.is_full() && Mask::EMPTY.is_empty());
        assert_eq!(Mask::FULL.count(), 512);
        let mut a = Mask::EMPTY;
        a.set(0, true);
        a.set(511, true);
        assert_eq!(
            a.intersection(&m).iter_on().collect::<Vec<_>>(),
            vec![0, 511]
        );
        assert_eq!(a.intersection(&Mask::EMPTY), Mask::EMPTY);
    }
}
