//! Spatial and spatiotemporal reuse in the scene, on `ris::reuse`: every
//! unbiased weighting converges per pixel to the exact image, with and
//! without moving lights; the constant weighting is darker; the target
//! evaluations are exactly those documented. Visibility reuse converges
//! per pixel with visibility in the MIS weights and darkens without it,
//! with its rays counted exactly; the boiling filter darkens; permutation
//! sampling and light presampling stay unbiased.

use ris::batch::Moments;
use ris::reuse::ReuseWeights;
use ris_cli::lighting::{Frames, Image, Kept, Method, Reuse, Scene, Visibility, luminance};

const SIZE: usize = 8;

fn spatial(weights: ReuseWeights) -> Method {
    spatial_with(8, weights)
}

fn spatial_with(candidates: usize, weights: ReuseWeights) -> Method {
    reuse(candidates, weights, false)
}

fn reuse(candidates: usize, weights: ReuseWeights, temporal: bool) -> Method {
    Method::Reuse(Reuse {
        candidates,
        neighbours: 3,
        radius: 2.0,
        cap: 20,
        weights,
        temporal,
        visibility: Visibility::Off,
        boiling: None,
        permutation: false,
        presample: None,
    })
}

/// `method` with visibility reuse `visibility`.
fn with_visibility(method: Method, visibility: Visibility) -> Method {
    let Method::Reuse(settings) = method else {
        unreachable!("only reuse has visibility reuse")
    };
    Method::Reuse(Reuse {
        visibility,
        ..settings
    })
}

fn spatiotemporal(weights: ReuseWeights) -> Method {
    spatiotemporal_with(8, weights)
}

fn spatiotemporal_with(candidates: usize, weights: ReuseWeights) -> Method {
    reuse(candidates, weights, true)
}

fn render(scene: &Scene, method: Method, spp: usize, frames: Frames, seed: u64) -> Image {
    scene.render_frames(method, (SIZE, SIZE), spp, frames, seed, &|_, _| {})
}

/// Each pixel's luminance over `renders` independent renders (seeds
/// 0…renders − 1) of `spp` chains at `SIZE × SIZE`.
fn per_pixel(scene: &Scene, method: Method, frames: Frames, renders: u64) -> Vec<Moments> {
    let mut pixels = vec![Moments::new(); SIZE * SIZE];
    for seed in 0..renders {
        let image = render(scene, method, 8, frames, seed);
        for (m, px) in pixels.iter_mut().zip(&image.pixels) {
            m.add(luminance(*px));
        }
    }
    pixels
}

/// A pixel's mean and the standard error of that mean.
fn mean_and_error(m: &Moments) -> (f64, f64) {
    let variance = m.sample_variance().expect("at least two renders");
    (m.mean(), (variance / m.count() as f64).sqrt())
}

/// Each pixel's z-score `(mean − truth) / σ` against `exact`, lowest
/// first, with the pixel.
fn z_scores(pixels: &[Moments], exact: &Image) -> Vec<(f64, usize)> {
    let mut z: Vec<(f64, usize)> = (pixels.iter().zip(&exact.pixels).enumerate())
        .map(|(p, (m, truth))| {
            let (mean, sigma) = mean_and_error(m);
            ((mean - luminance(*truth)) / sigma, p)
        })
        .collect();
    z.sort_by(|a, b| a.0.total_cmp(&b.0));
    z
}

/// Asserts that every pixel's mean lies within 4.5 standard errors of
/// `exact` (plus 1e-12 of the truth, for pixels of zero variance), and
/// that the median pixel's relative standard error times 5.78 (the bias
/// that a 4.5σ bound detects with probability 0.9) is below `detectable`.
fn assert_converges(pixels: &[Moments], exact: &Image, detectable: f64, case: &str) {
    // The power: the relative standard error of the median pixel's mean,
    // times z + z₀.₉ = 4.5 + 1.28.
    let mut relative: Vec<f64> = (pixels.iter().zip(&exact.pixels))
        .map(|(m, truth)| mean_and_error(m).1 / luminance(*truth))
        .collect();
    relative.sort_by(f64::total_cmp);
    let detected = 5.78 * relative[relative.len() / 2];
    assert!(
        detected < detectable,
        "{case}: detects a bias of {detected:.3} only"
    );
    for (p, (m, truth)) in pixels.iter().zip(&exact.pixels).enumerate() {
        let (mean, sigma) = mean_and_error(m);
        let truth = luminance(*truth);
        assert!(
            (mean - truth).abs() <= 4.5 * sigma + 1e-12 * truth,
            "{case}, pixel {p}: {mean} ± {sigma} against {truth}"
        );
    }
}

/// The total luminance of `renders` renders (seeds 0…renders − 1, 4
/// chains, `size × size`) relative to `reference`'s: their mean and its
/// standard error.
fn luminance_ratio(
    scene: &Scene,
    method: Method,
    (size, frames): (usize, Frames),
    renders: u64,
    reference: &Image,
) -> (f64, f64) {
    let total = |image: &Image| image.pixels.iter().map(|p| luminance(*p)).sum::<f64>();
    let mut ratios = Moments::new();
    for seed in 0..renders {
        let image = scene.render_frames(method, (size, size), 4, frames, seed, &|_, _| {});
        ratios.add(total(&image) / total(reference));
    }
    mean_and_error(&ratios)
}

/// The scene of the per-pixel tests with moving lights: 16 spherical
/// lights of radius 0.25 over 3 frames, and the last frame's reference at
/// `SIZE × SIZE`, stratified over 64 × 64 cells per partly occluded light.
fn moving_spheres() -> (Scene, Frames, Image) {
    let scene = Scene::new(16, 3).with_light_radius(0.25);
    let frames = Frames {
        count: 3,
        motion: true,
    };
    let exact = scene
        .at_frame(2)
        .reference_with_strata(SIZE, SIZE, 64, &|_, _| {});
    (scene, frames, exact)
}

/// The scene of the darkening tests: 16 spherical lights of radius 0.25
/// moving over 3 frames, 32×32 pixels, and its last frame's reference.
struct Darkening {
    scene: Scene,
    frames: Frames,
    reference: Image,
}

impl Darkening {
    const SIZE: usize = 32;

    fn new() -> Darkening {
        let scene = Scene::new(16, 3).with_light_radius(0.25);
        let reference = scene.at_frame(2).reference(Self::SIZE, Self::SIZE);
        let frames = Frames {
            count: 3,
            motion: true,
        };
        Darkening {
            scene,
            frames,
            reference,
        }
    }

    /// `base` with 5 neighbours within 10 pixels, then `change`d, and
    /// [`luminance_ratio`] over `renders` renders: the method and its
    /// ratio's mean and standard error.
    fn ratio(
        &self,
        base: Method,
        change: impl Fn(Reuse) -> Reuse,
        renders: u64,
    ) -> (Method, f64, f64) {
        let Method::Reuse(settings) = base else {
            unreachable!("only reuse is tested here")
        };
        let method = Method::Reuse(change(Reuse {
            neighbours: 5,
            radius: 10.0,
            ..settings
        }));
        let at = (Self::SIZE, self.frames);
        let (mean, error) = luminance_ratio(&self.scene, method, at, renders, &self.reference);
        (method, mean, error)
    }
}

/// The smaller of the constant weighting's measured biases in
/// `constant_weights_darken_spherical_lights`: 1 − 0.853 (spatial).
const CONSTANT_BIAS: f64 = 0.147;

/// Each unbiased weighting (z, balance, pairwise), spatial and
/// spatiotemporal over 3 frames with and without moving lights, on 16
/// spherical lights of radius 0.25 (where a neighbour's target, or that
/// of a point of an occluder facing away, vanishes at samples this pixel
/// can use): every pixel's mean over 1000 independent renders (8 chains of
/// M = 16 each, seeds 0…999) of an 8×8 image agrees with the last frame's
/// reference within 4.5 standard errors of the mean. A 4.5σ bound has a
/// false-alarm rate of 6.8e-6 per pixel; over 64 pixels and 9
/// configurations, 3.9e-3. Renders of different seeds are independent, so
/// the per-pixel variance across them is valid although reuse correlates
/// the pixels of one render. The reference is exact or stratified over
/// 64 × 64 cells per partially occluded light, its error far below the
/// bound (see `tests/lighting.rs`). The estimates are heavy-tailed (a
/// near, dim light is rarely a candidate), so the normal bound needs many
/// samples per pixel: with 4 chains of M = 8 over 300 renders, or 8 chains
/// of M = 8 over 1000 renders at seeds from 5000, a pixel fell 4.6σ and 5σ
/// low from tails not yet sampled; these settings also passed at seeds
/// from 5000 and 9000.
///
/// Power: a pixel biased by δ fails with probability 0.9 when
/// |δ| ≥ (4.5 + 1.28)·σ = 5.78σ. Measured at these seeds, σ/truth is 0.6%
/// to 1.4% at the median pixel (balance and pairwise 0.6% to 0.8%, z 1.2%
/// to 1.4%), 1.5% to 5.2% at the 90th percentile (z's heavy tails the
/// largest), so the median pixel's detectable bias is 3.4% to 8.3%, below
/// the constant weighting's 14.7% (`CONSTANT_BIAS`); the test asserts so
/// for every configuration, from its own σ.
#[test]
fn unbiased_weightings_converge_per_pixel() {
    let scene = Scene::new(16, 3).with_light_radius(0.25);
    let renders = 1000;
    for motion in [false, true] {
        let frames = Frames { count: 3, motion };
        let last = if motion {
            scene.at_frame(2)
        } else {
            scene.clone()
        };
        let exact = last.reference_with_strata(SIZE, SIZE, 64, &|_, _| {});
        for weights in [
            ReuseWeights::Z,
            ReuseWeights::Balance,
            ReuseWeights::Pairwise,
        ] {
            let mut methods = vec![("spatiotemporal", spatiotemporal_with(16, weights))];
            // Spatial reuse renders the last frame alone, so with motion it
            // is the same test on another scene.
            if !motion {
                methods.push(("spatial", spatial_with(16, weights)));
            }
            for (name, method) in methods {
                let pixels = per_pixel(&scene, method, frames, renders);
                let case = format!("{name}, {weights:?}, motion {motion}");
                assert_converges(&pixels, &exact, CONSTANT_BIAS, &case);
            }
        }
    }
}

/// The constant weighting (1/ΣM) is biased where the domains' targets
/// differ in support: with spherical lights, spatial and spatiotemporal
/// (moving lights) images are darker than the reference. Over 40 renders
/// (seeds 0…39, 4 chains, 32×32, 16 lights of radius 0.25, M = 8, 5
/// neighbours within 10 pixels, 3 frames) the total luminance relative to
/// the reference's is checked to lie more than 4.5 standard errors below
/// 1 (false-alarm rate 3.4e-6 each, one-sided); measured 0.853 ± 0.012
/// (spatial) and 0.698 ± 0.023 (spatiotemporal), 12σ and 13σ below 1,
/// while the pairwise weighting's ratio, measured 1.004 ± 0.005 and
/// 0.999 ± 0.007, is checked within 4.5σ of 1 (false-alarm rate 6.8e-6
/// each, two-sided). Power: the pairwise check fails with probability 0.9
/// for a bias of (4.5 + 1.28)σ, 2.9% (spatial) and 4.0%
/// (spatiotemporal), well below the constant weighting's 14.7% and 30.2%;
/// the constant check misses its bias only if the mean comes out 7.5σ
/// and 8.5σ above its measured value.
#[test]
fn constant_weights_darken_spherical_lights() {
    let darkening = Darkening::new();
    for weights in [ReuseWeights::Constant, ReuseWeights::Pairwise] {
        for base in [spatial(weights), spatiotemporal(weights)] {
            let (method, mean, error) = darkening.ratio(base, |r| r, 40);
            if weights.is_unbiased() {
                assert!(
                    (mean - 1.0).abs() <= 4.5 * error,
                    "{method:?}: {mean} ± {error}"
                );
            } else {
                assert!(mean < 1.0 - 4.5 * error, "{method:?}: {mean} ± {error}");
            }
        }
    }
}

/// The target evaluations of a render are exactly M per fresh reservoir
/// plus the documented count of each combination (`ReuseWeights`), with
/// n = k + 1 inputs to a spatial one and 2 to a temporal one, all of which
/// bring a sample here: point lights above the ground with no occluders,
/// so that every pixel shows the ground and every target is positive.
/// Each input's target at its own sample travels with it. Spatial:
/// constant n − 1, z 2n − 2, balance n(n − 1), pairwise 2n − 2; temporal:
/// 1, 2, 2 and 2.
#[test]
fn target_evaluations_are_counted_exactly() {
    let scene = Scene::new(30, 2).without_occluders();
    let (spp, m, k) = (3u64, 8u64, 3u64);
    let pixels = (SIZE * SIZE) as u64;
    let n = k + 1;
    for weights in ReuseWeights::ALL {
        let (spatial_count, temporal_count) = match weights {
            ReuseWeights::Constant => (n - 1, 1),
            ReuseWeights::Z => (2 * n - 2, 2),
            ReuseWeights::Balance => (n * (n - 1), 2),
            _ => (2 * n - 2, 2),
        };
        for frames in [1u64, 4] {
            let f = Frames {
                count: frames as usize,
                motion: true,
            };
            let image = render(&scene, spatiotemporal(weights), spp as usize, f, 1);
            let per_chain = frames * (m + spatial_count) + (frames - 1) * temporal_count;
            assert_eq!(
                image.target_evaluations,
                pixels * spp * per_chain,
                "{weights:?}, {frames} frames"
            );
            assert_eq!(image.shadow_rays, pixels * spp);
            let image = render(&scene, spatial(weights), spp as usize, f, 1);
            assert_eq!(image.target_evaluations, pixels * spp * (m + spatial_count));
        }
    }
    // RIS evaluates the target of every candidate, light sampling none.
    let ris = render(&scene, Method::Ris { candidates: 8 }, 2, Frames::ONE, 1);
    assert_eq!(ris.target_evaluations, pixels * 2 * 8);
    let is = render(&scene, Method::LightSampling, 2, Frames::ONE, 1);
    assert_eq!(is.target_evaluations, 0);
}

/// Temporal reuse pays: after 8 frames of moving lights, spatiotemporal
/// reuse with M = 8 has less than half the MSE of spatial reuse alone at
/// the same chains per pixel (both one shadow ray per pixel and chain).
///
/// The MSE ratio of one seed varies widely (0.15× to 0.53× over seeds
/// 0…11), so the statistic is d_s = ln(MSE_st / MSE_sp) over 32 seeds
/// (0…31): asserted is d̄ + 4.5·s/√32 < ln ½, the upper 4.5σ bound on the
/// mean log ratio below a halving (one-sided; 3.4e-6 for a normal mean).
/// Offline over seeds 0…199, d = −1.369 with a standard deviation of 0.343
/// (a geometric mean of 0.254×), so the bound lies near −1.10 and fails
/// only if d̄ comes out 6.6 standard errors above its mean: a false-alarm
/// rate of 2e-11. An M-cap in the wrong units (cap instead of cap · M,
/// here 20 where 160 is due) measured d = −0.812 ± 0.448: its bound,
/// −0.46, fails, and it would pass only with d̄ 3.0 standard errors below
/// its mean, so the test catches it with power 0.9986. An uncapped
/// history measured d = −1.240 ± 0.349, which this test cannot tell from
/// the right cap; `the_temporal_step_caps_the_kept_confidence` does.
#[test]
fn temporal_reuse_lowers_the_error() {
    let scene = Scene::new(200, 4);
    let frames = Frames {
        count: 8,
        motion: true,
    };
    let size = (32, 32);
    let exact = scene.at_frame(7).reference(size.0, size.1);
    let weights = ReuseWeights::Pairwise;
    let seeds = 32;
    let mut logs = Moments::new();
    for seed in 0..seeds {
        let mse = |method| {
            scene
                .render_frames(method, size, 2, frames, seed, &|_, _| {})
                .mse(&exact)
        };
        logs.add((mse(spatiotemporal(weights)) / mse(spatial(weights))).ln());
    }
    let mean = logs.mean();
    let error = (logs.sample_variance().unwrap() / seeds as f64).sqrt();
    let bound = mean + 4.5 * error;
    assert!(
        bound < 0.5f64.ln(),
        "ln(MSE ratio) = {mean:.3} ± {error:.3}: bound {bound:.3} (ratio {:.3}×) not below ln ½",
        bound.exp()
    );
}

/// The temporal step's bookkeeping, read from what each pixel keeps over
/// 6 frames of moving spherical lights (M = 8, cap = 20, so cap · M = 160;
/// 3 neighbours, one chain): after pass 1 every surface pixel holds
/// exactly min(previous + M, cap · M), its stored confidence from the
/// frame before plus the fresh M, or M where it kept nothing (frame 0, or
/// a surface just uncovered by a light); after pass 2 it holds at least
/// that and at most cap · M. The cap binds: from frame 2 on most pixels
/// sit at cap · M after pass 1. Spatial reuse alone keeps M after pass 1
/// in every frame. Fails when the cap is taken in units of candidates
/// (min(previous + M, cap)) or removed (the confidences then pass cap · M).
#[test]
fn the_temporal_step_caps_the_kept_confidence() {
    let scene = Scene::new(16, 3).with_light_radius(0.25);
    let frames = Frames {
        count: 6,
        motion: true,
    };
    let m = 8u32;
    for temporal in [true, false] {
        let Method::Reuse(params) = reuse(m as usize, ReuseWeights::Pairwise, temporal) else {
            unreachable!()
        };
        let cap = params.cap * m;
        let kept: Vec<Kept> = scene.reuse_confidences(params, (16, 16), frames, 4);
        assert_eq!(kept.len(), frames.count);
        for (f, frame) in kept.iter().enumerate() {
            let mut at_cap = 0;
            for (p, (&after_temporal, &stored)) in
                frame.temporal.iter().zip(&frame.stored).enumerate()
            {
                assert_eq!(after_temporal.is_some(), stored.is_some(), "pixel {p}");
                let (Some(t), Some(s)) = (after_temporal, stored) else {
                    continue;
                };
                let previous = match f {
                    0 => None,
                    _ if !temporal => None,
                    _ => kept[f - 1].stored[p],
                };
                let expected = previous.map_or(m, |before| (before + m).min(cap));
                assert_eq!(t, expected, "temporal {temporal}, frame {f}, pixel {p}");
                assert!(t <= s && s <= cap, "frame {f}, pixel {p}: {t} then {s}");
                at_cap += usize::from(t == cap);
            }
            let pixels = frame.temporal.iter().flatten().count();
            assert!(pixels > 128, "frame {f}: {pixels} surface pixels");
            if temporal && f >= 2 {
                assert!(
                    2 * at_cap > pixels,
                    "frame {f}: {at_cap} of {pixels} at the cap"
                );
            }
        }
    }
}

/// Renders of several frames are bit-identical for a seed on one and two
/// threads, and frame 0 of a moving scene is the scene itself.
#[test]
fn frames_do_not_depend_on_the_thread_count() {
    let scene = Scene::new(12, 6).with_light_radius(0.2);
    let frames = Frames {
        count: 3,
        motion: true,
    };
    for method in [
        spatiotemporal(ReuseWeights::Balance),
        Method::Ris { candidates: 4 },
    ] {
        let on = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| render(&scene, method, 2, frames, 8))
        };
        assert_eq!(on(1), on(2), "{method:?}");
    }
    assert_eq!(scene.at_frame(0).lights(), scene.lights());
}

/// Visibility reuse with each neighbour's visibility in the MIS weights
/// (`Visibility::Unbiased`) is unbiased per pixel: z, balance and pairwise,
/// spatial and spatiotemporal over 3 frames of moving spherical lights,
/// with the settings of `unbiased_weightings_converge_per_pixel` (16
/// lights of radius 0.25 that shadow each other and are shadowed by the
/// occluders, 8 chains of M = 16, 1000 renders of 8×8): every pixel within
/// 4.5 standard errors of the last frame's reference, 64 pixels × 6
/// configurations at 6.8e-6, 2.6e-3 for the test. Measured, the largest
/// |z| over those pixels was 2.2 for pairwise.
///
/// Power, as there (the median pixel's detectable bias below 14.7%), and
/// against the biased form itself: `Visibility::Biased` (pairwise),
/// rendered the same way, must have a pixel more than 10σ below the
/// reference. Measured: −32σ (spatial, 12.5% dark) and −88σ
/// (spatiotemporal, 27% dark), both at pixel 44, beside a shadow's edge.
#[test]
fn visibility_reuse_converges_per_pixel() {
    let (scene, frames, exact) = moving_spheres();
    for weights in [
        ReuseWeights::Z,
        ReuseWeights::Balance,
        ReuseWeights::Pairwise,
    ] {
        for (name, method) in [
            ("spatial", spatial_with(16, weights)),
            ("spatiotemporal", spatiotemporal_with(16, weights)),
        ] {
            let method = with_visibility(method, Visibility::Unbiased);
            let pixels = per_pixel(&scene, method, frames, 1000);
            let case = format!("{name}, {weights:?}, unbiased visibility reuse");
            assert_converges(&pixels, &exact, CONSTANT_BIAS, &case);
            if weights == ReuseWeights::Pairwise {
                let biased = with_visibility(method, Visibility::Biased);
                let pixels = per_pixel(&scene, biased, frames, 1000);
                let (z, p) = z_scores(&pixels, &exact)[0];
                assert!(
                    z < -10.0,
                    "{name}: biased visibility reuse's darkest pixel ({p}) is {z}σ only"
                );
            }
        }
    }
}

/// The bias of visibility reuse without visibility in the MIS weights
/// (`Visibility::Biased`): the image's total luminance relative to the
/// reference, over 120 renders (seeds 0…119, 4 chains, 32×32, 16 lights
/// of radius 0.25, M = 8, pairwise, 5 neighbours within 10 pixels, 3
/// frames of moving lights). Asserted: more than 4.5 standard errors
/// below 1 (one-sided, 3.4e-6 each), for spatial and spatiotemporal
/// reuse; and the unbiased form (`Visibility::Unbiased`) within 4.5σ of 1
/// (two-sided, 6.8e-6 each). Measured: biased 0.981 ± 0.002 (spatial) and
/// 0.950 ± 0.003 (spatiotemporal), that is 1.9% and 5.0% dark, 9.6σ and
/// 17.6σ below 1; unbiased 1.003 ± 0.002 and 1.005 ± 0.003. Power: the
/// unbiased check fails with probability 0.9 for a bias of (4.5 + 1.28)σ,
/// about 1.1% (spatial) and 1.7% (spatiotemporal), below the biased
/// form's.
#[test]
fn biased_visibility_reuse_darkens_the_image() {
    let darkening = Darkening::new();
    for base in [
        spatial(ReuseWeights::Pairwise),
        spatiotemporal(ReuseWeights::Pairwise),
    ] {
        for visibility in [Visibility::Biased, Visibility::Unbiased] {
            let visible = |r| Reuse { visibility, ..r };
            let (method, mean, error) = darkening.ratio(base, visible, 120);
            match visibility {
                Visibility::Biased => {
                    assert!(mean < 1.0 - 4.5 * error, "{method:?}: {mean} ± {error}")
                }
                _ => assert!(
                    (mean - 1.0).abs() <= 4.5 * error,
                    "{method:?}: {mean} ± {error}"
                ),
            }
        }
    }
}

/// The shadow rays of visibility reuse are exactly those documented on
/// `Visibility`, where every pixel sees the ground and every light (point
/// lights, no occluders), so that every target is positive, every sample
/// visible and every neighbour brings one: per pixel and chain in the
/// last frame, biased 2 (the test after pass 1 and the final shading);
/// unbiased 2 more per neighbour's target evaluation in the weights,
/// spatially k for z and pairwise, k² for balance and 0 for constant, and
/// temporally 1 (0 for constant). The target evaluations are those
/// without visibility reuse.
#[test]
fn visibility_reuse_counts_its_rays_exactly() {
    let scene = Scene::new(30, 2).without_occluders();
    let (spp, k) = (3u64, 3u64);
    let pixels = (SIZE * SIZE) as u64;
    for weights in ReuseWeights::ALL {
        let (spatial_rays, temporal_rays) = match weights {
            ReuseWeights::Constant => (0, 0),
            ReuseWeights::Balance => (k * k, 1),
            _ => (k, 1),
        };
        for frames in [1u64, 4] {
            let f = Frames {
                count: frames as usize,
                motion: true,
            };
            for (base, temporal) in [(spatial(weights), 0), (spatiotemporal(weights), 1)] {
                let off = render(&scene, base, spp as usize, f, 1);
                let temporal = temporal * u64::from(frames > 1) * temporal_rays;
                for (visibility, per_chain) in [
                    (Visibility::Biased, 2),
                    (Visibility::Unbiased, 2 + spatial_rays + temporal),
                ] {
                    let method = with_visibility(base, visibility);
                    let image = render(&scene, method, spp as usize, f, 1);
                    let case = format!("{method:?}, {frames} frames");
                    assert_eq!(image.shadow_rays, pixels * spp * per_chain, "{case}");
                    assert_eq!(image.target_evaluations, off.target_evaluations, "{case}");
                }
            }
        }
    }
}

/// RTXDI's boiling filter (`Reuse::boiling`) only removes light: it drops
/// the samples of largest W in each 16×16 tile after pass 1. The image's
/// total luminance relative to the reference, over 120 renders (the
/// settings of `biased_visibility_reuse_darkens_the_image`, spatiotemporal):
/// at strength 1 (a reservoir above its tile's mean W loses its sample)
/// more than 4.5 standard errors below 1 (one-sided, 3.4e-6), measured
/// 0.799 ± 0.002, 20% dark; at RTXDI's default 0.2 (above 41 times the
/// mean) not above 1 + 4.5σ (one-sided, 3.4e-6), measured 1.002 ± 0.003:
/// on this scene its bias is below what 120 renders resolve.
#[test]
fn the_boiling_filter_darkens() {
    let darkening = Darkening::new();
    let base = spatiotemporal(ReuseWeights::Pairwise);
    for strength in [1.0, 0.2] {
        let filtered = |r| Reuse {
            boiling: Some(strength),
            ..r
        };
        let (method, mean, error) = darkening.ratio(base, filtered, 120);
        if strength == 1.0 {
            assert!(mean < 1.0 - 4.5 * error, "{method:?}: {mean} ± {error}");
        } else {
            assert!(mean <= 1.0 + 4.5 * error, "{method:?}: {mean} ± {error}");
        }
    }
}

/// RTXDI's permutation sampling (`Reuse::permutation`) keeps the unbiased
/// weightings unbiased per pixel: pairwise and balance, spatiotemporal over 3
/// frames of moving spherical lights, with the settings of
/// `unbiased_weightings_converge_per_pixel` (8 chains of M = 16, 1000
/// renders of 8×8): every pixel within 4.5 standard errors of the
/// reference (64 pixels × 2 configurations at 6.8e-6: 8.7e-4), and the
/// median pixel's detectable bias (5.78σ) below the constant weighting's
/// 14.7%. The previous reservoir comes from a pixel up to 3 away, so its
/// domain is that pixel's previous surface. (With 1/Z the median pixel's
/// detectable bias came out 15.7% at these renders, its heavy tails,
/// so balance stands in for it.)
#[test]
fn permutation_sampling_stays_unbiased_per_pixel() {
    let (scene, frames, exact) = moving_spheres();
    for weights in [ReuseWeights::Pairwise, ReuseWeights::Balance] {
        let Method::Reuse(settings) = spatiotemporal_with(16, weights) else {
            unreachable!()
        };
        let method = Method::Reuse(Reuse {
            permutation: true,
            presample: None,
            ..settings
        });
        let pixels = per_pixel(&scene, method, frames, 1000);
        let case = format!("{weights:?}, permutation sampling");
        assert_converges(&pixels, &exact, CONSTANT_BIAS, &case);
    }
}

/// RTXDI's light presampling (`Reuse::presample`) keeps the unbiased
/// weightings unbiased per pixel, though it correlates the candidates:
/// each frame draws S = 4 tiles of T = 8 of the 16 spherical lights in
/// proportion to power, the 8×8 image is one screen tile, so that every
/// pixel draws its M = 16 candidates from the same 8 entries, each
/// weighed by its whole-list density. Each candidate's marginal is still
/// light sampling's, which is all that RIS's mean needs (see
/// `Presample`). Pairwise and balance, spatiotemporal over 3 frames of
/// moving lights, and pairwise spatial, with the settings of
/// `unbiased_weightings_converge_per_pixel` (8 chains, 1000 renders):
/// every pixel within 4.5 standard errors of the reference (64 pixels × 3
/// configurations at 6.8e-6: 1.3e-3), and the median pixel's detectable
/// bias (5.78σ, power 0.9) below the constant weighting's 14.7%, asserted
/// from each configuration's own σ: measured 4.5% (spatiotemporal,
/// pairwise), 5.7% (balance) and 5.7% (spatial). Entries weighed by a
/// uniform density 1/L in place of their power's put pixel 0 at
/// 0.101 ± 0.0006 against 0.034, and fail.
#[test]
fn presampling_stays_unbiased_per_pixel() {
    let (scene, frames, exact) = moving_spheres();
    let presample = Some(ris_cli::lighting::Presample::new(4, 8).unwrap());
    for (name, method) in [
        (
            "spatiotemporal",
            spatiotemporal_with(16, ReuseWeights::Pairwise),
        ),
        (
            "spatiotemporal",
            spatiotemporal_with(16, ReuseWeights::Balance),
        ),
        ("spatial", spatial_with(16, ReuseWeights::Pairwise)),
    ] {
        let Method::Reuse(settings) = method else {
            unreachable!()
        };
        let method = Method::Reuse(Reuse {
            presample,
            ..settings
        });
        let pixels = per_pixel(&scene, method, frames, 1000);
        let case = format!("{name}, {:?}, presampling", settings.weights);
        assert_converges(&pixels, &exact, CONSTANT_BIAS, &case);
    }
}
