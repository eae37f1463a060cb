//! RTXDI's permutation sampling for temporal reuse: the previous frame's
//! reservoir taken from a permuted pixel nearby.

/// The pixel whose previous reservoir `(px, py)` reuses under RTXDI's
/// permutation sampling (`RTXDI_ApplyPermutationSampling`), for the
/// frame's random 4-bit `offset`: with `o = (offset & 3, offset >> 2 & 3)`,
/// `q = ((p + o) xor 3) − o` per axis, a pixel within 3 of p in each axis
/// and never p itself; the map is an involution, so that every previous
/// reservoir is reused by exactly one pixel. Where q falls outside the
/// `width × height` image, p itself. Row-major index.
///
/// Permuting breaks the correlation that a static camera leaves between a
/// pixel's reservoir and its own history, which shows as stable
/// blotches; the previous reservoir's domain is then q's surface in the
/// previous frame, which the MIS weights use, so the unbiased weightings
/// stay unbiased.
pub fn permuted((px, py): (usize, usize), (width, height): (usize, usize), offset: u32) -> usize {
    let (ox, oy) = ((offset & 3) as usize, (offset >> 2 & 3) as usize);
    let (qx, qy) = (
        ((px + ox) ^ 3).wrapping_sub(ox),
        ((py + oy) ^ 3).wrapping_sub(oy),
    );
    if qx < width && qy < height {
        qy * width + qx
    } else {
        py * width + px
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_permutation_is_an_involution_without_fixed_points_inside() {
        let (width, height) = (13, 9);
        for offset in 0..16 {
            let mut hit = vec![0u32; width * height];
            for py in 0..height {
                for px in 0..width {
                    let q = permuted((px, py), (width, height), offset);
                    let (qx, qy) = (q % width, q / width);
                    assert!(qx.abs_diff(px) <= 3 && qy.abs_diff(py) <= 3);
                    // Back again, unless it fell back to itself.
                    assert_eq!(permuted((qx, qy), (width, height), offset), py * width + px);
                    hit[q] += 1;
                    if px >= 3 && px + 3 < width && py >= 3 && py + 3 < height {
                        assert_ne!(q, py * width + px, "{offset}: ({px}, {py})");
                    }
                }
            }
            assert!(hit.iter().all(|&h| h == 1), "{offset}: a bijection");
        }
        // Offset 0: x xor 3 within aligned blocks of 4.
        assert_eq!(permuted((0, 0), (8, 8), 0), 3 * 8 + 3);
        assert_eq!(permuted((5, 2), (8, 8), 0), 8 + 6);
        // Offset 1 in x: (0 + 1) xor 3 − 1 = 1; (3 + 1) xor 3 − 1 = 6.
        assert_eq!(permuted((0, 0), (8, 8), 1), 3 * 8 + 1);
        assert_eq!(permuted((3, 0), (8, 8), 1), 3 * 8 + 6);
    }
}
