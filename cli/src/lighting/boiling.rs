//! RTXDI's boiling filter: dropping reservoirs whose W stands far above
//! their tile's.

use ris::reuse::Finished;

use super::LightPoint;

/// The side of a boiling filter's tile, in pixels: RTXDI's suggested
/// `RTXDI_BOILING_FILTER_GROUP_SIZE`.
pub const BOILING_TILE: usize = 16;

/// The factor over a tile's mean nonzero W above which the boiling filter
/// of strength `strength` drops a reservoir: `10 / s − 9` with `s` clamped
/// to [10⁻⁶, 1], as RTXDI (`RTXDI_BoilingFilterInternal`): 1 at strength
/// 1, 41 at RTXDI's default strength 0.2, and `+inf` for a strength that
/// is NaN (no filter).
pub fn boiling_multiplier(strength: f64) -> f64 {
    if strength.is_nan() {
        return f64::INFINITY;
    }
    10.0 / strength.clamp(1e-6, 1.0) - 9.0
}

/// Applies RTXDI's boiling filter of strength `strength` to one frame's
/// reservoirs (`width × height`, row-major; `None` where a pixel shows no
/// surface): in each tile of [`BOILING_TILE`]² pixels, a reservoir whose W
/// exceeds [`boiling_multiplier`] times the tile's mean nonzero W loses
/// its sample. It keeps its confidence, so that it stays a canonical
/// input of positive confidence for pairwise MIS (RTXDI empties it
/// whole). Returns how many it dropped.
///
/// Boiling is a rare sample, one with a far larger W than its
/// neighbours', spreading by reuse into a bright blotch; the filter
/// removes such samples before they spread, at the price of bias: the
/// image loses their energy.
pub(super) fn boiling_filter(
    reservoirs: &mut [Option<Finished<LightPoint>>],
    (width, height): (usize, usize),
    strength: f64,
) -> u64 {
    let multiplier = boiling_multiplier(strength);
    let mut dropped = 0;
    for ty in (0..height).step_by(BOILING_TILE) {
        for tx in (0..width).step_by(BOILING_TILE) {
            let tile = || {
                (ty..(ty + BOILING_TILE).min(height)).flat_map(move |y| {
                    (tx..(tx + BOILING_TILE).min(width)).map(move |x| y * width + x)
                })
            };
            let (sum, count) = tile()
                .filter_map(|p| reservoirs[p].map(|f| f.contribution_weight()))
                .filter(|&w| w > 0.0)
                .fold((0.0, 0u32), |(s, n), w| (s + w, n + 1));
            let threshold = multiplier * sum / f64::from(count.max(1));
            for p in tile() {
                if let Some(f) = &mut reservoirs[p]
                    && f.contribution_weight() > threshold
                {
                    *f = f.with_visibility(false);
                    dropped += 1;
                }
            }
        }
    }
    dropped
}

#[cfg(test)]
mod tests {
    use super::*;
    fn reservoir(w: f64) -> Option<Finished<LightPoint>> {
        let y = LightPoint {
            light: 0,
            point: [0.0; 3],
        };
        Some(Finished::new(y, w, 1.0, 8))
    }

    #[test]
    fn the_multiplier_is_rtxdis() {
        assert_eq!(boiling_multiplier(1.0), 1.0);
        assert!((boiling_multiplier(0.2) - 41.0).abs() < 1e-12);
        assert_eq!(boiling_multiplier(2.0), 1.0);
        assert_eq!(boiling_multiplier(0.0), 1e7 - 9.0);
        assert_eq!(boiling_multiplier(f64::NAN), f64::INFINITY);
    }

    #[test]
    fn only_ws_far_above_their_tiles_mean_are_dropped() {
        // Two tiles side by side (32 × 16): the first has 255 reservoirs
        // of W = 1 and one of W = 1000, whose tile mean of nonzero W is
        // (255 + 1000) / 256 = 4.90, so at strength 0.2 (× 41: 201) it is
        // dropped; the second has W = 100 at one pixel, 1 elsewhere, an
        // empty one and one pixel without surface, mean (253 + 100) / 254
        // = 1.39, threshold 57: 100 is dropped too. At strength 0.1 (× 91)
        // the first tile's threshold is 446 and the second's 126: only
        // the first drops.
        let (width, height) = (32, 16);
        let mut frame = vec![reservoir(1.0); width * height];
        frame[5 * width + 3] = reservoir(1000.0);
        frame[2 * width + 20] = reservoir(100.0);
        frame[7 * width + 21] = reservoir(0.0);
        frame[9 * width + 22] = None;
        let mut strong = frame.clone();
        assert_eq!(boiling_filter(&mut strong, (width, height), 0.2), 2);
        let dropped = strong[5 * width + 3].unwrap();
        assert_eq!((dropped.sample(), dropped.confidence()), (None, 8));
        assert!(strong[2 * width + 20].unwrap().is_empty());
        assert_eq!(
            strong
                .iter()
                .filter(|f| f.is_some_and(|f| f.is_empty()))
                .count(),
            3
        );
        let mut weak = frame.clone();
        assert_eq!(boiling_filter(&mut weak, (width, height), 0.1), 1);
        assert!(!weak[2 * width + 20].unwrap().is_empty());
        // Strength 1: everything above its tile's mean.
        let mut all = frame;
        assert_eq!(boiling_filter(&mut all, (width, height), 1.0), 2);
    }
}
