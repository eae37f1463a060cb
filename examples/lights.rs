//! Direct lighting from many lights, shaped as a renderer runs it: a row of
//! pixels, each with its own keyed random stream, picks one of 256 lights
//! by RIS over 8 candidates, keeps a finished reservoir per pixel from
//! frame to frame in `f32` (temporal reuse, M-capped), and reuses its
//! neighbours' one at a time through the incremental combiner (spatial
//! reuse, pairwise MIS). It prints the error of each frame against the
//! exact sum over the lights.
//!
//! Run with `cargo run --release --example lights`.

use rand::{Rng, RngExt};
use ris::Reservoir;
use ris::reuse::{Combiner, Finished, Identity};
use ris::stream::keyed;

const PIXELS: usize = 256;
const LIGHTS: usize = 256;
const CANDIDATES: u32 = 8;
const FRAMES: u32 = 8;
/// The temporal M-cap, in candidates: 20 frames' worth (RTXDI's default).
const CAP: u32 = 20 * CANDIDATES;
/// The stand-in of an empty reservoir: no light (RTXDI's invalid index).
const NO_LIGHT: u32 = u32::MAX;

/// What a pixel keeps: 16 bytes, `f32` W and p̂ (RTXDI's precision).
type Kept = Finished<u32, f32>;

/// A light on a line one unit above the row of pixels.
struct Light {
    x: f64,
    power: f64,
}

/// The pixel's position on [0, 1].
fn position(pixel: usize) -> f64 {
    (pixel as f64 + 0.5) / PIXELS as f64
}

/// The target p̂: power over squared distance (cheap, unshadowed).
fn target(lights: &[Light], pixel: usize, light: u32) -> f64 {
    let l = &lights[light as usize];
    let dx = l.x - position(pixel);
    l.power / (1.0 + dx * dx)
}

/// The integrand f: the target with the cosine at the pixel, 1/√(1 + dx²).
fn integrand(lights: &[Light], pixel: usize, light: u32) -> f64 {
    let dx = lights[light as usize].x - position(pixel);
    target(lights, pixel, light) / (1.0 + dx * dx).sqrt()
}

/// A fresh reservoir: M candidates drawn uniformly (p = 1/L), weighed by
/// w = p̂/p, from the pixel's own stream; the target of the one selected
/// is kept as it streams.
fn fresh(lights: &[Light], pixel: usize, rng: &mut impl Rng) -> Kept {
    let (mut reservoir, mut g) = (Reservoir::new(), 0.0);
    for _ in 0..CANDIDATES {
        let light = rng.random_range(0..LIGHTS as u32);
        let p_hat = target(lights, pixel, light);
        if reservoir.push(light, p_hat * LIGHTS as f64, rng) {
            g = p_hat;
        }
    }
    Finished::from_reservoir(reservoir, g as f32, NO_LIGHT)
}

fn main() {
    let mut scene = keyed(2026, u64::MAX);
    let lights: Vec<Light> = (0..LIGHTS)
        .map(|_| Light {
            x: scene.random::<f64>() * 1.4 - 0.2,
            // A few bright lights among many dim ones.
            power: 0.1 + 50.0 * scene.random::<f64>().powi(12),
        })
        .collect();
    // The exact value: the sum of f over the lights (p = 1/L, so the
    // estimate f(y)·W has this expectation).
    let exact: Vec<f64> = (0..PIXELS)
        .map(|p| (0..LIGHTS as u32).map(|l| integrand(&lights, p, l)).sum())
        .collect();

    // The temporal buffer: each pixel's finished reservoir of last frame.
    let mut previous: Vec<Kept> = vec![Finished::empty(NO_LIGHT, 0); PIXELS];
    let mut errors = Vec::new();
    for frame in 0..FRAMES {
        // Pixel p's stream in frame f: the same whatever the pixel order
        // or thread, so this loop parallelises as it stands.
        let key = |pixel: usize| (u64::from(frame) << 32) | pixel as u64;
        // Temporal: this frame's fresh reservoir (canonical) with the last
        // frame's, capped; the lights do not move, so the shift is the
        // identity, and both domains have the same target.
        let temporal: Vec<Kept> = (0..PIXELS)
            .map(|p| {
                let mut rng = keyed(7, key(p));
                let old = previous[p].capped(CAP);
                let here = |&y: &u32| target(&lights, p, y);
                let mut c =
                    Combiner::pairwise(fresh(&lights, p, &mut rng), old.confidence().into());
                c.add(old, &Identity, here, here, &mut rng);
                c.finish(&mut rng).reservoir
            })
            .collect();
        // Spatial: each pixel with its two neighbours' temporal results,
        // one at a time; neighbour d's domain is pixel d.
        let mut squared = 0.0;
        for p in 0..PIXELS {
            let mut rng = keyed(8, key(p));
            let domains = [p.saturating_sub(1), (p + 1).min(PIXELS - 1)];
            let rest = domains
                .iter()
                .map(|&d| u64::from(temporal[d].confidence()))
                .sum();
            let mut combiner = Combiner::pairwise(temporal[p], rest);
            for d in domains {
                let here = |&y: &u32| target(&lights, p, y);
                let there = |&y: &u32| target(&lights, d, y);
                combiner.add(temporal[d], &Identity, here, there, &mut rng);
            }
            let combined = combiner.finish(&mut rng).reservoir;
            let estimate = combined.sample().map_or(0.0, |&y| {
                integrand(&lights, p, y) * f64::from(combined.contribution_weight())
            });
            squared += ((estimate - exact[p]) / exact[p]).powi(2);
            previous[p] = combined;
        }
        let error = (squared / PIXELS as f64).sqrt();
        println!("frame {frame}: relative RMS error {error:.4}");
        errors.push(error);
    }
    // Reuse pays: the history of later frames makes them several times
    // less noisy than the first frame's reservoirs of 3 × 8 candidates.
    assert!(errors[FRAMES as usize - 1] < 0.5 * errors[0], "{errors:?}");
}
