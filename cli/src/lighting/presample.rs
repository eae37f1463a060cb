//! RTXDI's light presampling: per frame, tiles of lights drawn in
//! proportion to power, from which the pixels draw their fresh candidates.

use rand::{Rng, RngExt};
use ris::Reservoir;

use super::scene::{light_pdf_of, point_of};
use super::{Light, LightPoint, Scene, Surface, luminance};

/// The side, in pixels, of a screen tile whose pixels share one presampled
/// tile of lights in a frame: RTXDI's thread group of 8 × 8 pixels, each of
/// which reads the same tile.
pub const PRESAMPLE_GROUP: usize = 8;

/// The most presampled tiles per frame (`S`).
pub const MAX_PRESAMPLE_TILES: usize = 1024;

/// The most lights per presampled tile (`T`).
pub const MAX_PRESAMPLE_TILE_SIZE: usize = 16384;

/// The most presampled lights per frame, `S · T`: 2²⁰, RTXDI's default
/// 128 tiles of 1024 lights being 2¹⁷.
pub const MAX_PRESAMPLED: usize = 1 << 20;

/// RTXDI's light presampling ([`Reuse::presample`](super::Reuse::presample)):
/// how many tiles of how many lights a frame draws.
///
/// # Algorithm
///
/// RTXDI's "pre-sampling into tiles" (`RTXDI_PresampleLocalLights`, after
/// Wyman and Panteleev, *Rearchitecting Spatiotemporal Resampling for
/// Production*, HPG 2021). Each frame draws `S` tiles of `T` lights each,
/// every entry i.i.d. from the whole light list in proportion to power
/// ([`AliasTable`](ris::cdf::AliasTable)), and keeps with it its
/// probability `p(i)` under that whole-list distribution and a copy of
/// the light. Each screen tile of [`PRESAMPLE_GROUP`]² pixels picks one of
/// the `S` tiles uniformly, and each of its pixels draws each of its M
/// fresh candidates uniformly from that tile's `T` entries (then, for a
/// sphere, a point uniform in its solid angle), weighed by
/// `w = g(y) / p(y)` with the entry's whole-list density `p`.
///
/// It stays unbiased. A candidate's light is a uniform entry of a uniform
/// tile, and every entry is distributed as `p`, so each candidate's
/// marginal density is exactly `p`, as without presampling. The M
/// candidates of a pixel (and those of its neighbours) are correlated,
/// since they come from one tile of `T` draws, but RIS's estimate
/// `f(Y) · Σw / (M g(Y))` has the mean
/// `E[Σ_j (w_j / Σw) · f(x_j) Σw / (M g(x_j))] = (1/M) Σ_j E[f(x_j) / p(x_j)]`,
/// a sum of means that needs each candidate's marginal alone, not their
/// independence; so a fresh reservoir's contribution weight stays
/// unbiased, and so does every generalised-RIS combination of such
/// reservoirs, whose unbiasedness needs the same of each input. What the
/// correlation costs is variance: a tile of `T` entries holds at most `T`
/// distinct lights, so small tiles give neighbouring pixels the same
/// lights (`cli/tests/restir.rs` checks the image per pixel).
///
/// # Performance
///
/// Per frame, `S · T` alias-table draws (two uniforms each) and copies of
/// a light, and one uniform per screen tile; per candidate, one uniform
/// for the entry (two more for a sphere), one target evaluation and its
/// density from the entry's copy of the light, never the whole light list
/// or alias table. The alias table is already O(1) operations per
/// candidate; what grows with L without presampling is the memory the
/// candidates read, a table and a light list of L entries at random
/// places, where with presampling a frame's candidates read at most
/// `S · T` entries, in tiles that a screen tile shares. Memory: `S · T`
/// entries of 80 bytes and one index per screen tile.
///
/// # Example
///
/// ```
/// use ris::reuse::ReuseWeights;
/// use ris_cli::lighting::{Frames, Method, Presample, Reuse, Scene, Visibility};
///
/// let reuse = Reuse {
///     candidates: 8,
///     neighbours: 3,
///     radius: 4.0,
///     cap: 20,
///     weights: ReuseWeights::Pairwise,
///     temporal: true,
///     visibility: Visibility::Off,
///     boiling: None,
///     permutation: false,
///     presample: Some(Presample::new(16, 64)?),
/// };
/// let frames = Frames { count: 2, motion: true };
/// let image = Scene::new(1000, 1).render_frames(Method::Reuse(reuse), (8, 8), 1, frames, 2, &|_, _| {});
/// assert_eq!(image.pixels.len(), 64);
/// # Ok::<(), String>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Presample {
    tiles: usize,
    size: usize,
}

impl Presample {
    /// `tiles` tiles (`S`) of `size` lights (`T`) per frame.
    ///
    /// # Errors
    ///
    /// A message when `S` is not in 1 to [`MAX_PRESAMPLE_TILES`], `T` not
    /// in 1 to [`MAX_PRESAMPLE_TILE_SIZE`], or `S · T` above
    /// [`MAX_PRESAMPLED`].
    pub fn new(tiles: usize, size: usize) -> Result<Presample, String> {
        if !(1..=MAX_PRESAMPLE_TILES).contains(&tiles) {
            return Err(format!("{tiles} tiles: must be 1 to {MAX_PRESAMPLE_TILES}"));
        }
        if !(1..=MAX_PRESAMPLE_TILE_SIZE).contains(&size) {
            return Err(format!(
                "{size} lights per tile: must be 1 to {MAX_PRESAMPLE_TILE_SIZE}"
            ));
        }
        if tiles * size > MAX_PRESAMPLED {
            return Err(format!(
                "{tiles} tiles of {size} lights: at most {MAX_PRESAMPLED} in all"
            ));
        }
        Ok(Presample { tiles, size })
    }

    /// `S`, the tiles per frame.
    pub fn tiles(&self) -> usize {
        self.tiles
    }

    /// `T`, the lights per tile.
    pub fn size(&self) -> usize {
        self.size
    }
}

/// A presampled light: its index, its probability under the whole list's
/// power distribution, and a copy of it.
#[derive(Debug, Clone, Copy)]
pub(super) struct Entry {
    light: usize,
    probability: f64,
    copy: Light,
}

/// One frame's presampled tiles, and the tile each screen tile reads.
#[derive(Debug, Clone)]
pub(super) struct Presampled {
    entries: Vec<Entry>,
    size: usize,
    /// Per screen tile, row-major, the first entry of the tile it reads.
    chosen: Vec<usize>,
    groups_per_row: usize,
}

impl Presampled {
    /// The tiles of `presample` for a frame of `scene` at `width × height`
    /// pixels, from `rng`: `S · T` alias-table draws, then one uniform
    /// tile per screen tile.
    pub(super) fn new<R: Rng + ?Sized>(
        scene: &Scene,
        presample: Presample,
        (width, height): (usize, usize),
        rng: &mut R,
    ) -> Presampled {
        let entries = (0..presample.tiles * presample.size)
            .map(|_| {
                let light = scene.source.sample(rng);
                Entry {
                    light,
                    probability: scene.source.probability(light),
                    copy: scene.lights[light],
                }
            })
            .collect();
        let groups_per_row = width.div_ceil(PRESAMPLE_GROUP);
        let groups = groups_per_row * height.div_ceil(PRESAMPLE_GROUP);
        let chosen = (0..groups)
            .map(|_| rng.random_range(0..presample.tiles) * presample.size)
            .collect();
        Presampled {
            entries,
            size: presample.size,
            chosen,
            groups_per_row,
        }
    }

    /// The alias-table draws that made the tiles, `S · T`.
    pub(super) fn draws(&self) -> u64 {
        self.entries.len() as u64
    }

    /// The tile that pixel (px, py) draws its candidates from.
    pub(super) fn tile(&self, (px, py): (usize, usize)) -> &[Entry] {
        let group = (py / PRESAMPLE_GROUP) * self.groups_per_row + px / PRESAMPLE_GROUP;
        let start = self.chosen[group];
        &self.entries[start..start + self.size]
    }
}

impl Scene {
    /// A reservoir over `m` candidates at `x` drawn uniformly from `tile`,
    /// each with its target g and resampling weight `g / p`, `p` the
    /// entry's whole-list density (see [`Presample`]): m target
    /// evaluations, each from the entry's copy of its light.
    pub(super) fn presampled_candidates<R: Rng + ?Sized>(
        &self,
        x: Surface,
        tile: &[Entry],
        m: usize,
        rng: &mut R,
    ) -> Reservoir<(LightPoint, f64)> {
        let mut r = Reservoir::new();
        for _ in 0..m {
            let entry = &tile[rng.random_range(0..tile.len())];
            let y = point_of(x, entry.light, &entry.copy, rng);
            let g = luminance(self.unshadowed_by(x, &entry.copy, y.point));
            let pdf = light_pdf_of(x, &entry.copy, entry.probability, y.point);
            r.push((y, g), super::render::weight(g, pdf), rng);
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn limits_are_refused() {
        assert!(Presample::new(0, 8).is_err());
        assert!(Presample::new(8, 0).is_err());
        assert!(Presample::new(MAX_PRESAMPLE_TILES + 1, 1).is_err());
        assert!(Presample::new(1, MAX_PRESAMPLE_TILE_SIZE + 1).is_err());
        assert!(Presample::new(1024, 2048).is_err());
        let p = Presample::new(128, 1024).unwrap();
        assert_eq!((p.tiles(), p.size()), (128, 1024));
    }

    /// Each screen tile of 8 × 8 pixels reads one tile, the same for all
    /// its pixels, and every entry carries its light's copy and whole-list
    /// probability.
    #[test]
    fn screen_tiles_share_a_tile() {
        let scene = Scene::new(50, 2);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let presampled = Presampled::new(&scene, Presample::new(4, 16).unwrap(), (20, 9), &mut rng);
        assert_eq!(presampled.draws(), 64);
        assert_eq!(presampled.chosen.len(), 3 * 2);
        for (px, py) in [(0, 0), (7, 7), (16, 8), (19, 0)] {
            let tile = presampled.tile((px, py));
            assert_eq!(tile.len(), 16);
            let corner = presampled.tile((px / 8 * 8, py / 8 * 8));
            assert!(std::ptr::eq(tile, corner));
            for e in tile {
                assert_eq!(e.copy, scene.lights()[e.light]);
                assert_eq!(e.probability, scene.source_probability(e.light));
            }
        }
    }

    /// Candidate work is O(1) in the number of lights, counted: at 10³ and
    /// 10⁵ lights a frame makes `S · T` alias-table draws whatever the
    /// pixels, and each candidate (M = 1, so that the selected sample is
    /// the candidate) reads one entry of its screen tile's tile, so that a
    /// screen tile's candidates read at most T distinct lights and the
    /// frame's at most `S · T` (64). Without presampling the same 32 × 32
    /// pixels' 1 024 candidates read 363 and 1 009 distinct lights of the
    /// whole list, growing with L (asserted above 256).
    #[test]
    fn candidates_read_only_their_tile() {
        let (width, height) = (32, 32);
        let presample = Presample::new(4, 16).unwrap();
        for lights in [1_000, 100_000] {
            let scene = Scene::new(lights, 5).without_occluders();
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(lights as u64);
            let presampled = Presampled::new(&scene, presample, (width, height), &mut rng);
            assert_eq!(presampled.draws(), 64);
            let mut frame = std::collections::BTreeSet::new();
            let mut whole = std::collections::BTreeSet::new();
            for group in 0..(width / PRESAMPLE_GROUP) * (height / PRESAMPLE_GROUP) {
                let (gx, gy) = (group % 4 * PRESAMPLE_GROUP, group / 4 * PRESAMPLE_GROUP);
                let tile: Vec<usize> = presampled.tile((gx, gy)).iter().map(|e| e.light).collect();
                let mut read = std::collections::BTreeSet::new();
                for (px, py) in (gy..gy + 8).flat_map(|y| (gx..gx + 8).map(move |x| (x, y))) {
                    let x = scene.shading_point(px, py, width, height).unwrap();
                    let r = scene.presampled_candidates(x, presampled.tile((px, py)), 1, &mut rng);
                    let light = r.sample().unwrap().0.light;
                    assert!(
                        tile.contains(&light),
                        "{lights} lights: {light} not in its tile"
                    );
                    read.insert(light);
                    let r = scene.candidates(x, 1, &mut rng);
                    whole.insert(r.sample().unwrap().0.light);
                }
                assert!(read.len() <= presample.size());
                frame.extend(read);
            }
            assert!(frame.len() <= presample.tiles() * presample.size());
            // The whole list: more than 4 · S · T distinct lights.
            assert!(whole.len() > 256, "{lights} lights: {}", whole.len());
        }
    }
}
