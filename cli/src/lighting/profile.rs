//! The cost profile of a reuse chain per pixel and frame: what its
//! candidates, target evaluations, combination bookkeeping and shadow rays
//! cost, counted and timed.

use std::time::{Duration, Instant};

use serde::Serialize;

use super::Scene;
use super::passes::{Pass, Stored, Tally};

/// One part of a chain's cost: how many times it was done and its time,
/// both per pixel of the image and per frame (and chain) rendered.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Cost {
    /// Operations per pixel and frame.
    pub count: f64,
    /// Nanoseconds per pixel and frame.
    pub nanoseconds: f64,
}

/// The cost profile of reuse chains ([`Scene::profile_frames`]), per pixel
/// of the image and per frame rendered (all frames of every chain).
///
/// # Algorithm
///
/// Each frame of a chain runs as whole-image passes: fresh
/// candidates (after the frame's presampling, if any), the temporal
/// combination, the visibility test, the boiling filter, the spatial
/// combination and the shading. Each pass is timed around its loop over
/// the whole image, never per call inside it, and counts what it does.
/// After each frame a calibration pass, outside the chain, times `E`
/// target evaluations at the pixels' own surfaces, each at the stored
/// sample of another pixel of its row (`E` about the frame's own target
/// evaluations), for the time of one evaluation, `t_g`; the shading pass
/// gives the time of one shadow ray, `t_r` (its time over its rays, the
/// few `f · W` products included). Then, with `n` candidates, `e` target
/// evaluations and `r` rays inside the combinations:
///
/// - **candidates**: `n`, and the fresh pass's time less `n · t_g`:
///   drawing the light and its point, its density, and the reservoir's
///   streaming (and the presampling);
/// - **target evaluations**: `n + e`, and `(n + e) · t_g`;
/// - **bookkeeping**: the reservoirs combined (each neighbour and the
///   previous frame's), and the combination passes' time (with the
///   boiling filter's) less `e · t_g` and `r · t_r`: the MIS weights'
///   arithmetic, the resampling, the shifts, the neighbours' choice and
///   the buffers;
/// - **rays**: every shadow ray, and the shading and test passes' time
///   plus `r · t_r`.
///
/// The four sum to the chain's time. A part obtained by subtraction may
/// come out slightly negative when it is below the timings' noise.
///
/// # Performance
///
/// Timing adds two clock reads per pass; the calibration pass costs about
/// as much as the frame's target evaluations again, and is not counted in
/// the profile.
///
/// # Example
///
/// See [`Scene::profile_frames`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Profile {
    /// The fresh candidates.
    pub candidates: Cost,
    /// The target evaluations, of the candidates and of the MIS weights.
    pub target_evaluations: Cost,
    /// The combinations' bookkeeping; its count is the reservoirs
    /// combined.
    pub bookkeeping: Cost,
    /// The shadow rays.
    pub rays: Cost,
    /// The time of one target evaluation, measured by the calibration, in
    /// nanoseconds.
    pub target_nanoseconds: f64,
    /// The alias-table draws of presampling per pixel and frame: `S · T`
    /// per frame, over the pixels (0 without presampling).
    pub presampled: f64,
    /// The fresh candidates per pixel and frame that read the whole
    /// light list and its alias table (0 with presampling).
    pub whole_list_candidates: f64,
}

impl Profile {
    /// The chain's time per pixel and frame, in nanoseconds: the sum of
    /// the four parts.
    pub fn nanoseconds(&self) -> f64 {
        self.candidates.nanoseconds
            + self.target_evaluations.nanoseconds
            + self.bookkeeping.nanoseconds
            + self.rays.nanoseconds
    }
}

/// The passes' times and counts, summed over the frames of every chain,
/// before they are divided into the profile's parts.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Timings {
    pub(super) fresh: Duration,
    pub(super) combine: Duration,
    pub(super) shade: Duration,
    pub(super) calibration: Duration,
    pub(super) candidates: u64,
    pub(super) fresh_evaluations: u64,
    pub(super) evaluations: u64,
    pub(super) inputs: u64,
    pub(super) combine_rays: u64,
    pub(super) shade_rays: u64,
    pub(super) calibrated: u64,
    pub(super) presampled: u64,
    pub(super) whole_list: u64,
    pub(super) frames: u64,
}

impl Timings {
    /// A combination pass's counts: its target evaluations, inputs and
    /// the rays inside its MIS weights.
    pub(super) fn note_combination(&mut self, tally: Tally) {
        self.evaluations += tally.evaluations;
        self.inputs += tally.inputs;
        self.combine_rays += tally.rays;
    }
}

/// `work()`, and the time it took added to `total`.
pub(super) fn timed<T>(total: &mut Duration, work: impl FnOnce() -> T) -> T {
    let start = Instant::now();
    let out = work();
    *total += start.elapsed();
    out
}

impl Timings {
    /// The profile over `pixels` pixels per frame.
    pub(super) fn profile(&self, pixels: usize) -> Profile {
        let per = (pixels as f64 * self.frames.max(1) as f64).max(1.0);
        let ns = |d: Duration| d.as_secs_f64() * 1e9;
        let ratio = |a: f64, b: u64| if b > 0 { a / b as f64 } else { 0.0 };
        let t_g = ratio(ns(self.calibration), self.calibrated);
        let t_r = ratio(ns(self.shade), self.shade_rays);
        let (n, e, r) = (self.candidates, self.evaluations, self.combine_rays);
        let cost = |count: u64, nanoseconds: f64| Cost {
            count: count as f64 / per,
            nanoseconds: nanoseconds / per,
        };
        Profile {
            candidates: cost(n, ns(self.fresh) - self.fresh_evaluations as f64 * t_g),
            target_evaluations: cost(
                self.fresh_evaluations + e,
                (self.fresh_evaluations + e) as f64 * t_g,
            ),
            bookkeeping: cost(
                self.inputs,
                ns(self.combine) - e as f64 * t_g - r as f64 * t_r,
            ),
            rays: cost(self.shade_rays + r, ns(self.shade) + r as f64 * t_r),
            target_nanoseconds: t_g,
            presampled: self.presampled as f64 / per,
            whole_list_candidates: self.whole_list as f64 / per,
        }
    }
}

impl Scene {
    /// The calibration of [`Profile`]: about `evaluations` target
    /// evaluations, each pixel's surface against the stored samples of the
    /// pixels after it in its row (cyclically), as many per pixel as the
    /// frame evaluated on average; their time, and how many.
    pub(super) fn calibrate(
        &self,
        pass: &Pass<'_>,
        stored: &[Stored],
        evaluations: u64,
    ) -> (Duration, u64) {
        let (width, height) = pass.size;
        let surfaces = pass.points.iter().filter(|p| p.is_some()).count().max(1) as u64;
        let per_pixel = evaluations.div_ceil(surfaces) as usize;
        // In parallel over rows, as the passes run, so that t_g is the
        // time of an evaluation as they see it.
        let start = Instant::now();
        let rows = ris::batch::per_stream(0, height, |py, _| {
            let (mut sum, mut count) = (0.0, 0u64);
            for px in 0..width {
                let Some(x) = pass.points[py * width + px] else {
                    continue;
                };
                for j in 1..=per_pixel {
                    let q = py * width + (px + j) % width;
                    if let Some(y) = stored[q].and_then(|f| f.sample().copied()) {
                        sum += self.target(x, &y);
                        count += 1;
                    }
                }
            }
            (sum, count)
        });
        let (sum, count) = rows.iter().fold((0.0, 0), |(s, c), r| (s + r.0, c + r.1));
        std::hint::black_box(sum);
        (start.elapsed(), count)
    }
}
