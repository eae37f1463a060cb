//! How a pixel of the demo combines finished reservoirs for reuse: its
//! neighbours (their reservoirs and domains, this frame's or the previous
//! one's), the shift of a light point between frames, and the
//! neighbourhood's random pixels.

use std::cell::Cell;

use rand::{Rng, RngExt};
use ris::reuse::{Combined, Combiner, Finished, Shift};

use super::reuse::Reuse;
use super::{LightPoint, Scene, Surface, Visibility};

impl Scene {
    /// Combines `own`, this pixel's reservoir at `x`, with `neighbours`
    /// under the settings' weights: one neighbour at a time by a
    /// [`Combiner`] for the weightings that stream (constant, pairwise),
    /// else by the slice form over the neighbours moved here. The
    /// neighbours' targets are those of the settings' visibility, their
    /// shadow rays added to `rays`.
    pub(super) fn combine<R: Rng + ?Sized>(
        &self,
        x: Surface,
        own: Finished<LightPoint>,
        neighbours: &[Neighbour<'_>],
        (params, cap, rays): (Reuse, u32, &Cell<u64>),
        (reuse, inputs): (&mut ris::reuse::Reuse, &mut Vec<Finished<LightPoint>>),
        rng: &mut R,
    ) -> Combined<LightPoint> {
        let here = |y: &LightPoint| self.target(x, y);
        let rest = neighbours
            .iter()
            .map(|n| u64::from(n.reservoir.confidence()));
        if let Some(combiner) = Combiner::new(params.weights, own, rest.sum()) {
            let mut combiner = combiner.with_cap(cap);
            for n in neighbours {
                let there = |y: &LightPoint| n.target(y, params.visibility, rays);
                combiner.add(n.reservoir, &n.motion(self), here, there, rng);
            }
            return combiner.finish(rng);
        }
        inputs.clear();
        inputs.push(own);
        inputs.extend(
            neighbours
                .iter()
                .map(|n| n.reservoir.shifted(&n.motion(self))),
        );
        // Input j > 0's domain is neighbour j − 1's, its target read at the
        // light point moved back (Jacobian 1).
        let target = |j: usize, y: &LightPoint| match j.checked_sub(1) {
            None => here(y),
            Some(n) => {
                let n = &neighbours[n];
                n.target(&n.scene.follow(self, y), params.visibility, rays)
            }
        };
        reuse.combine(inputs, 0, target, rng)
    }
}

/// The stand-in of an empty finished reservoir at `x`: no light (an index
/// past every light, as RTXDI's invalid light index), never shaded.
pub(super) fn no_light(x: Surface) -> LightPoint {
    LightPoint {
        light: usize::MAX,
        point: x.point,
    }
}

/// A neighbour of a reuse: its finished reservoir and its domain, a
/// surface of a scene (this frame's, or the previous one's).
#[derive(Debug, Clone, Copy)]
pub(super) struct Neighbour<'a> {
    pub(super) reservoir: Finished<LightPoint>,
    pub(super) scene: &'a Scene,
    pub(super) surface: Surface,
}

impl<'a> Neighbour<'a> {
    /// The neighbour's target at `y`, a light point of its own scene, as
    /// the MIS weights see it under `visibility`.
    fn target(&self, y: &LightPoint, visibility: Visibility, rays: &Cell<u64>) -> f64 {
        (self.scene).weighed_target(self.surface, y, visibility, rays)
    }

    /// The shift from this neighbour's scene to `to`: every light point
    /// moves with its light.
    fn motion(&self, to: &'a Scene) -> Motion<'a> {
        Motion {
            from: self.scene,
            to,
        }
    }
}

/// The shift of a light point from one frame's scene to another's: it
/// moves rigidly with its light ([`Scene::follow`]), so `|J| = 1` both
/// ways.
struct Motion<'a> {
    from: &'a Scene,
    to: &'a Scene,
}

impl Motion<'_> {
    /// `y` of scene `from` in scene `to`: itself within one scene (spatial
    /// reuse), where every light's step is 0, with no light read (the sum
    /// `y + 0` would give the same bits, but for a coordinate -0.0).
    fn moved(from: &Scene, to: &Scene, y: &LightPoint) -> LightPoint {
        match core::ptr::eq(from, to) {
            true => *y,
            false => to.follow(from, y),
        }
    }
}

impl Shift<LightPoint> for Motion<'_> {
    fn shift(&self, y: &LightPoint) -> Option<(LightPoint, f64)> {
        Some((Motion::moved(self.from, self.to, y), 1.0))
    }

    fn inverse(&self, x: &LightPoint) -> Option<(LightPoint, f64)> {
        Some((Motion::moved(self.to, self.from, x), 1.0))
    }
}

/// A pixel uniform in the disc of `radius` about (px, py), rounded and
/// clamped to the image: two uniforms.
pub(super) fn neighbour<R: rand::Rng + ?Sized>(
    (px, py): (usize, usize),
    (width, height): (usize, usize),
    radius: f64,
    rng: &mut R,
) -> usize {
    let (r, a) = (
        radius * rng.random::<f64>().sqrt(),
        rng.random::<f64>() * std::f64::consts::TAU,
    );
    let (qx, qy) = rounded_polar((px as f64, py as f64), r, a);
    let qx = qx.clamp(0.0, (width - 1) as f64) as usize;
    let qy = qy.clamp(0.0, (height - 1) as f64) as usize;
    qy * width + qx
}

/// A bound on `|sin_cos(a) − libm's|` over [0, 2π): the polynomials'
/// truncation (below t¹³/13! < 7e-12 on [−π/4, π/4]), the reduction's
/// `n · fl(π/2)` (below 1e-15) and their roundings, ten times over
/// (`rounded_polar_is_libm_s` measures the largest difference).
const SIN_COS_ERROR: f64 = 1e-10;

/// `(round(x + r cos a), round(y + r sin a))` exactly as with libm's sine
/// and cosine, for `a` in [0, 2π) and `|x|, |y|, r ≤ 2¹⁴`, at the cost of
/// two short polynomials: only the rounded pixel matters, and the
/// polynomials' point lies within `r · SIN_COS_ERROR` (plus a few ulps of
/// 2¹⁴ for the roundings, below 1e-11) of libm's. Where either coordinate
/// lies that close to a half-integer, libm's `sin_cos` decides, about
/// once in 10⁸ draws.
fn rounded_polar((x, y): (f64, f64), r: f64, a: f64) -> (f64, f64) {
    let (sin, cos) = sin_cos(a);
    let (qx, qy) = (x + r * cos, y + r * sin);
    let margin = r * SIN_COS_ERROR + 1e-9;
    // A coordinate's distance to the nearest half-integer, by its
    // fraction f = q − trunc(q) in (−1, 1): | |f| − 1/2 |.
    let near_half = |q: f64| ((q - q as i64 as f64).abs() - 0.5).abs() <= margin;
    if near_half(qx) || near_half(qy) {
        let (sin, cos) = a.sin_cos();
        return (round(x + r * cos), round(y + r * sin));
    }
    (round(qx), round(qy))
}

/// `(sin a, cos a)` for `a` in [0, 2π), within [`SIN_COS_ERROR`]: `a`
/// reduced by the nearest multiple n of π/2 to t in [−π/4, π/4], then
/// Taylor series to t¹¹ and t¹² in powers of t² = u, each summed in pairs
/// (Estrin's scheme, so that the terms do not wait on each other), and the
/// quadrant's signs.
fn sin_cos(a: f64) -> (f64, f64) {
    use std::f64::consts::FRAC_PI_2;
    let n = round(a * (1.0 / FRAC_PI_2));
    let t = a - n * FRAC_PI_2;
    let u = t * t;
    let (u2, u4) = (u * u, u * u * (u * u));
    // sin t = t (1 − u/3! + u²/5! − u³/7! + u⁴/9! − u⁵/11!).
    let s = t
        * ((1.0 - u * (1.0 / 6.0))
            + u2 * (1.0 / 120.0 - u * (1.0 / 5_040.0))
            + u4 * (1.0 / 362_880.0 - u * (1.0 / 39_916_800.0)));
    // cos t = 1 − u/2! + u²/4! − u³/6! + u⁴/8! − u⁵/10! + u⁶/12!.
    let c = (1.0 - u * 0.5)
        + u2 * (1.0 / 24.0 - u * (1.0 / 720.0))
        + u4 * ((1.0 / 40_320.0 - u * (1.0 / 3_628_800.0)) + u2 * (1.0 / 479_001_600.0));
    match n as i64 & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `x.round()` (half away from zero) for `|x| < 2⁵²`, where the pixels
/// lie, without a call to libm's `round`: `t = trunc(x)` by the integer
/// cast, and `x − t` is exact (t is x with its fraction bits cleared),
/// so comparing it with ±0.5 decides as `round` does.
fn round(x: f64) -> f64 {
    debug_assert!(x.abs() < 4_503_599_627_370_496.0);
    let t = x as i64 as f64;
    let f = x - t;
    if f >= 0.5 {
        t + 1.0
    } else if f <= -0.5 {
        t - 1.0
    } else {
        // round keeps x's sign on a zero: -0.0 for x in (-0.5, 0].
        t.copysign(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn rounded_polar_is_libm_s() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(25);
        let mut largest: f64 = 0.0;
        let (mut draws, mut near) = (0, 0);
        for i in 0..200_000 {
            let a = rng.random::<f64>() * std::f64::consts::TAU;
            let (s, c) = sin_cos(a);
            let (sin, cos) = a.sin_cos();
            largest = largest.max((s - sin).abs()).max((c - cos).abs());
            // The demo's draw, and points built a hair from a half-integer
            // (where the fallback must decide), radii up to 2¹⁴.
            let r = [10.0, 8192.0, 16384.0][i % 3] * rng.random::<f64>().sqrt();
            let mut p = (
                rng.random_range(0..256) as f64,
                rng.random_range(0..256) as f64,
            );
            if i % 2 == 1 {
                // Move p so that p.0 + r cos a lies at 7.5 but for its
                // roundings: there the polynomials' last bits alone would
                // round some points the other way.
                p.0 = 7.5 - r * cos;
                near += 1;
            }
            let exact = (round(p.0 + r * cos), round(p.1 + r * sin));
            assert_eq!(rounded_polar(p, r, a), exact, "{a} {r} {p:?}");
            draws += 1;
        }
        assert_eq!((draws, near), (200_000, 100_000));
        assert!(largest < SIN_COS_ERROR / 10.0, "{largest}");
        // The quadrant boundaries and the ends of the range.
        for a in [
            0.0,
            std::f64::consts::FRAC_PI_4,
            std::f64::consts::PI,
            std::f64::consts::TAU.next_down(),
        ] {
            let ((s, c), (sin, cos)) = (sin_cos(a), a.sin_cos());
            let close = |x: f64, y: f64| (x - y).abs() < SIN_COS_ERROR / 10.0;
            assert!(close(s, sin) && close(c, cos), "{a}");
        }
    }

    #[test]
    fn round_is_libm_round_on_pixels() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(25);
        let halves = (-40..40).map(|i| f64::from(i) * 0.5);
        // Each half, its neighbours a bit apart, and random offsets.
        let near = halves.flat_map(|h: f64| [h, h.next_up(), h.next_down(), h + 1e-9, h - 1e-9]);
        let random = (0..10_000).map(|_| rng.random_range(-9000.0..9000.0));
        let mut checked = 0;
        for x in near.chain(random).chain([0.0, -0.0, 0.49999999999999994]) {
            assert_eq!(round(x).to_bits(), x.round().to_bits(), "{x}");
            checked += 1;
        }
        assert_eq!(checked, 10_403);
    }
}
