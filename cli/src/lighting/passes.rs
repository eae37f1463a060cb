//! The passes of one frame of a reuse chain, each a loop over the whole
//! image: fresh candidates, the temporal combination, the visibility
//! test, the spatial combination and the shading. Apart, each can be
//! timed around its loop ([`Profile`](super::Profile)), with no timer
//! inside it.

use std::cell::Cell;

use rand_xoshiro::Xoshiro256PlusPlus;
use ris::reuse::Finished;

use super::combine::{Neighbour, neighbour, no_light};
use super::presample::Presampled;
use super::reuse::Reuse;
use super::{LightPoint, Progress, Scene, Surface, Vec3, scale};

/// A pixel's finished reservoir; `None` where the pixel shows no surface.
pub(super) type Stored = Option<Finished<LightPoint>>;

/// The previous frame: its scene and what each pixel saw.
pub(super) type Previous<'a> = (&'a Scene, &'a [Option<Surface>]);

/// What a pass did, summed over its rows: target evaluations, reservoirs
/// combined into another (each neighbour, or the previous frame's), and
/// shadow rays.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) struct Tally {
    pub(super) evaluations: u64,
    pub(super) inputs: u64,
    pub(super) rays: u64,
}

impl Tally {
    pub(super) fn add(self, other: Tally) -> Tally {
        Tally {
            evaluations: self.evaluations + other.evaluations,
            inputs: self.inputs + other.inputs,
            rays: self.rays + other.rays,
        }
    }
}

/// The frame a pass runs in: what each pixel sees, the image's size, the
/// settings with the cap in candidates, and the progress report with its
/// total of rows.
#[derive(Clone, Copy)]
pub(super) struct Pass<'a> {
    pub(super) points: &'a [Option<Surface>],
    pub(super) size: (usize, usize),
    pub(super) params: Reuse,
    pub(super) cap: u32,
    pub(super) progress: Progress<'a>,
    pub(super) total_rows: u64,
}

impl Pass<'_> {
    /// `work(py, rng, tally)` over every row, in parallel, each row with its
    /// own stream of `seed`: the rows' outputs in order, and their tallies
    /// summed.
    fn rows<T: Send>(
        &self,
        seed: u64,
        work: impl Fn(usize, &mut Xoshiro256PlusPlus, &mut Tally) -> Vec<T> + Sync + Send,
    ) -> (Vec<T>, Tally) {
        let rows = ris::batch::per_stream(seed, self.size.1, |py, mut rng| {
            let mut tally = Tally::default();
            let row = work(py, &mut rng, &mut tally);
            (self.progress)(1, self.total_rows);
            (row, tally)
        });
        let tally = rows.iter().fold(Tally::default(), |t, r| t.add(r.1));
        // One allocation of the image's size, each row moved in once: a
        // flat_map's collect would grow by doubling, copying the image
        // again at each step.
        let mut image = Vec::with_capacity(rows.iter().map(|r| r.0.len()).sum());
        for (row, _) in rows {
            image.extend(row);
        }
        (image, tally)
    }
}

impl Scene {
    /// Every pixel's fresh reservoir of M candidates, light-sampled or,
    /// with `presampled`, drawn from its screen tile's presampled tile: M
    /// target evaluations each.
    pub(super) fn fresh_pass(
        &self,
        pass: &Pass<'_>,
        presampled: Option<&Presampled>,
        seed: u64,
    ) -> (Vec<Stored>, Tally) {
        let (width, m) = (pass.size.0, pass.params.candidates);
        pass.rows(seed, |py, rng, tally| {
            (0..width)
                .map(|px| {
                    let x = pass.points[py * width + px]?;
                    tally.evaluations += m as u64;
                    let r = match presampled {
                        Some(tiles) => self.presampled_candidates(x, tiles.tile((px, py)), m, rng),
                        None => self.candidates(x, m, rng),
                    };
                    // The candidates carry their target; the finished
                    // reservoir keeps the selected one's, and the sample
                    // alone.
                    let g = r.sample().map_or(0.0, |s| s.1);
                    Some(Finished::from_reservoir(r, g, (no_light(x), 0.0)).map(|(y, _)| y))
                })
                .collect()
        })
    }

    /// Every pixel's fresh reservoir combined with its previous one (or,
    /// with permutation sampling, a nearby pixel's), capped at `cap`, its
    /// domain that pixel's surface in `previous`, the previous frame.
    pub(super) fn temporal_pass(
        &self,
        pass: &Pass<'_>,
        (fresh, history, previous): (&[Stored], &[Stored], Previous<'_>),
        seed: u64,
    ) -> (Vec<Stored>, Tally) {
        let (width, height) = pass.size;
        let (before, seen_before) = previous;
        // Permutation sampling's offset: 4 bits of the frame's seed.
        let offset = (seed >> 60) as u32;
        pass.rows(seed, |py, rng, tally| {
            let mut reuse = ris::reuse::Reuse::new(pass.params.weights).with_cap(pass.cap);
            let mut buffer = Vec::with_capacity(2);
            let rays = Cell::new(0);
            let row = (0..width)
                .map(|px| {
                    let p = py * width + px;
                    let (x, fresh) = (pass.points[p]?, fresh[p]?);
                    // The previous sample moves with its light; a pixel
                    // with history showed a surface then.
                    let q = match pass.params.permutation {
                        true => super::permuted((px, py), (width, height), offset),
                        false => p,
                    };
                    let Some(old) = history[q].and_then(|old| {
                        seen_before[q].map(|surface| Neighbour {
                            reservoir: old.capped(pass.cap),
                            scene: before,
                            surface,
                        })
                    }) else {
                        return Some(fresh);
                    };
                    tally.inputs += 1;
                    let buffers = (&mut reuse, &mut buffer);
                    let settings = (pass.params, pass.cap, &rays);
                    let c = self.combine(x, fresh, &[old], settings, buffers, rng);
                    tally.evaluations += c.evaluations;
                    Some(c.reservoir)
                })
                .collect();
            tally.rays += rays.get();
            row
        })
    }

    /// Visibility reuse's test of every pixel's reservoir: its sample
    /// dropped if occluded (one shadow ray each). Draws no random numbers.
    pub(super) fn test_pass(&self, pass: &Pass<'_>, reservoirs: &[Stored]) -> (Vec<Stored>, Tally) {
        let width = pass.size.0;
        let visibility = pass.params.visibility;
        pass.rows(0, |py, _, tally| {
            (py * width..(py + 1) * width)
                .map(|p| {
                    let (x, r) = (pass.points[p]?, reservoirs[p]?);
                    Some(self.tested(x, r, visibility, &mut tally.rays))
                })
                .collect()
        })
    }

    /// Every pixel's reservoir combined with those of `neighbours` random
    /// pixels within `radius` that show a surface, not yet shaded.
    pub(super) fn spatial_pass(
        &self,
        pass: &Pass<'_>,
        reservoirs: &[Stored],
        seed: u64,
    ) -> (Vec<Stored>, Tally) {
        let (width, height) = pass.size;
        let params = pass.params;
        pass.rows(seed, |py, rng, tally| {
            let mut reuse = ris::reuse::Reuse::new(params.weights).with_cap(pass.cap);
            let rays = Cell::new(0);
            let mut neighbours = Vec::with_capacity(params.neighbours);
            let mut buffer = Vec::with_capacity(params.neighbours + 1);
            let row = (0..width)
                .map(|px| {
                    let p = py * width + px;
                    let (x, own) = (pass.points[p]?, reservoirs[p]?);
                    neighbours.clear();
                    for _ in 0..params.neighbours {
                        let q = neighbour((px, py), (width, height), params.radius, rng);
                        if let (Some(surface), Some(reservoir)) = (pass.points[q], reservoirs[q]) {
                            neighbours.push(Neighbour {
                                reservoir,
                                scene: self,
                                surface,
                            });
                        }
                    }
                    tally.inputs += neighbours.len() as u64;
                    let buffers = (&mut reuse, &mut buffer);
                    let settings = (params, pass.cap, &rays);
                    let c = self.combine(x, own, &neighbours, settings, buffers, rng);
                    tally.evaluations += c.evaluations;
                    Some(c.reservoir)
                })
                .collect();
            tally.rays += rays.get();
            row
        })
    }

    /// Every pixel's colour, `f(y) · W` with one shadow ray for its
    /// sample, and what it keeps for the next frame: under visibility
    /// reuse that ray also decides whether the sample is kept. No random
    /// numbers.
    pub(super) fn shade_pass(
        &self,
        pass: &Pass<'_>,
        combined: &[Stored],
    ) -> (Vec<(Stored, Vec3)>, Tally) {
        let width = pass.size.0;
        let visibility = pass.params.visibility;
        pass.rows(0, |py, _, tally| {
            (py * width..(py + 1) * width)
                .map(|p| {
                    let (Some(x), Some(c)) = (pass.points[p], combined[p]) else {
                        return (None, [0.0; 3]);
                    };
                    let w = c.contribution_weight();
                    let stored = self.tested(x, c, visibility, &mut tally.rays);
                    let colour = match (c.sample(), visibility.drops()) {
                        // The test's ray was the shading's: a kept sample
                        // is a visible one.
                        (Some(y), true) if !stored.is_empty() => scale(self.unshadowed(x, y), w),
                        (Some(y), false) if self.visible(x, y, &mut tally.rays) => {
                            scale(self.unshadowed(x, y), w)
                        }
                        _ => [0.0; 3],
                    };
                    (Some(stored), colour)
                })
                .collect()
        })
    }
}
