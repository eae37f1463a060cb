//! Direct lighting from many lights, shaped as a renderer runs it: a row of
//! pixels, each with its own keyed random stream, picks one of 256 lights
//! by RIS over 8 candidates, keeps a finished reservoir per pixel from
//! frame to frame (temporal reuse, M-capped), and reuses its neighbours'
//! (spatial reuse, pairwise MIS). It prints the error of each frame against
//! the exact sum over the lights.
//!
//! Run with `cargo run --release --example lights`.

use rand::{Rng, RngExt};
use ris::Reservoir;
use ris::reuse::{Finished, Reuse, ReuseWeights};
use ris::stream::keyed;

const PIXELS: usize = 256;
const LIGHTS: usize = 256;
const CANDIDATES: u32 = 8;
const FRAMES: u32 = 8;
/// The temporal M-cap, in candidates: 20 frames' worth (RTXDI's default).
const CAP: u32 = 20 * CANDIDATES;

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
/// w = p̂/p, from the pixel's own stream.
fn fresh(lights: &[Light], pixel: usize, rng: &mut impl Rng) -> Finished<u32> {
    let mut reservoir = Reservoir::new();
    for _ in 0..CANDIDATES {
        let light = rng.random_range(0..LIGHTS as u32);
        reservoir.push(light, target(lights, pixel, light) * LIGHTS as f64, rng);
    }
    let g = reservoir
        .sample()
        .map_or(0.0, |&y| target(lights, pixel, y));
    Finished::from_reservoir(reservoir, g).expect("W is finite for a positive target")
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

    // One reuse per thread in a renderer: it keeps its buffers.
    let mut reuse = Reuse::new(ReuseWeights::Pairwise);
    let mut previous: Vec<Finished<u32>> = vec![Finished::empty(0); PIXELS];
    let mut errors = Vec::new();
    for frame in 0..FRAMES {
        // Pixel p's stream in frame f: the same whatever the pixel order
        // or thread, so this loop parallelises as it stands.
        let key = |pixel: usize| (u64::from(frame) << 32) | pixel as u64;
        // Temporal: this frame's fresh reservoir (canonical) with the last
        // frame's, capped; the lights do not move, so the shift is the
        // identity, and both domains have the same target.
        let temporal: Vec<Finished<u32>> = (0..PIXELS)
            .map(|p| {
                let mut rng = keyed(7, key(p));
                let inputs = [fresh(&lights, p, &mut rng), previous[p].capped(CAP)];
                reuse
                    .combine(&inputs, 0, |_, &y| target(&lights, p, y), &mut rng)
                    .expect("a canonical with confidence")
                    .reservoir
            })
            .collect();
        // Spatial: each pixel with its two neighbours' temporal results;
        // input j's domain is pixel `domains[j]`.
        let mut squared = 0.0;
        for p in 0..PIXELS {
            let mut rng = keyed(8, key(p));
            let domains = [p, p.saturating_sub(1), (p + 1).min(PIXELS - 1)];
            let inputs = domains.map(|d| temporal[d]);
            let combined = reuse
                .combine(&inputs, 0, |j, &y| target(&lights, domains[j], y), &mut rng)
                .expect("a canonical with confidence");
            let estimate = combined.reservoir.sample().map_or(0.0, |&y| {
                integrand(&lights, p, y) * combined.reservoir.contribution_weight()
            });
            squared += ((estimate - exact[p]) / exact[p]).powi(2);
            previous[p] = combined.reservoir;
        }
        let error = (squared / PIXELS as f64).sqrt();
        println!("frame {frame}: relative RMS error {error:.4}");
        errors.push(error);
    }
    // Reuse pays: the history of later frames makes them several times
    // less noisy than the first frame's reservoirs of 3 × 8 candidates.
    assert!(errors[FRAMES as usize - 1] < 0.5 * errors[0], "{errors:?}");
}
