//! Morton (Z-order) codes of pixel coordinates: the bits of x and y interleaved, x in the even
//! bits. Pixels whose codes share a prefix of 2k bits lie in one aligned 2^(m−k) square, so
//! consecutive codes walk the image quadrant by quadrant.

/// The Morton code of `(x, y)`, each below 2^16.
#[inline]
pub fn morton_2d(x: u32, y: u32) -> u32 {
    spread(x) | (spread(y) << 1)
}

/// The low 16 bits of `v` moved to the even bit positions.
#[inline]
fn spread(v: u32) -> u32 {
    let mut v = v & 0xFFFF;
    v = (v | (v << 8)) & 0x00FF_00FF;
    v = (v | (v << 4)) & 0x0F0F_0F0F;
    v = (v | (v << 2)) & 0x3333_3333;
    (v | (v << 1)) & 0x5555_5555
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interleaves_bits() {
        assert_eq!(morton_2d(0, 0), 0);
        assert_eq!(morton_2d(1, 0), 1);
        assert_eq!(morton_2d(0, 1), 2);
        assert_eq!(morton_2d(3, 3), 15);
        assert_eq!(morton_2d(0xFFFF, 0xFFFF), u32::MAX);
        for (x, y) in [(5u32, 9u32), (1234, 4321), (65535, 0)] {
            let m = morton_2d(x, y);
            let bits =
                |v: u32, off: u32| (0..16).fold(0, |a, k| a | (((v >> (2 * k + off)) & 1) << k));
            assert_eq!((bits(m, 0), bits(m, 1)), (x, y));
        }
    }

    #[test]
    fn aligned_squares_are_contiguous_ranges() {
        // The 4x4 square at (4, 8) holds exactly the 16 codes of one aligned range.
        let mut codes: Vec<u32> = (4..8)
            .flat_map(|x| (8..12).map(move |y| morton_2d(x, y)))
            .collect();
        codes.sort();
        assert_eq!(codes[0] % 16, 0);
        assert!(codes.windows(2).all(|w| w[1] == w[0] + 1));
    }
}
