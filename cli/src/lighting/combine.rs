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
    /// Borrowed from the frame's surfaces, not copied per neighbour.
    pub(super) surface: &'a Surface,
}

impl<'a> Neighbour<'a> {
    /// The neighbour's target at `y`, a light point of its own scene, as
    /// the MIS weights see it under `visibility`.
    fn target(&self, y: &LightPoint, visibility: Visibility, rays: &Cell<u64>) -> f64 {
        (self.scene).weighed_target(*self.surface, y, visibility, rays)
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
    let (sin, cos) = a.sin_cos();
    let qx = round(px as f64 + r * cos).clamp(0.0, (width - 1) as f64) as usize;
    let qy = round(py as f64 + r * sin).clamp(0.0, (height - 1) as f64) as usize;
    qy * width + qx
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

    #[test]
    fn round_is_libm_round_on_pixels() {
        use rand::{RngExt, SeedableRng};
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
