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

impl Shift<LightPoint> for Motion<'_> {
    fn shift(&self, y: &LightPoint) -> Option<(LightPoint, f64)> {
        Some((self.to.follow(self.from, y), 1.0))
    }

    fn inverse(&self, x: &LightPoint) -> Option<(LightPoint, f64)> {
        Some((self.from.follow(self.to, x), 1.0))
    }
}

/// The entries of [`neighbour_offsets`]: RTXDI's neighbour offset buffer
/// holds 8192.
const OFFSETS: usize = 8192;

/// RTXDI's neighbour offsets (`RTXDI_FillNeighborOffsetBuffer`): 8192
/// points of the unit disc in the order of the R2 low-discrepancy
/// sequence, `(u, v) += (1/φ₂, 1/φ₂²)` modulo 1 with φ₂ the plastic
/// number, each kept where `(u − ½)² + (v − ½)² ≤ ¼` and scaled by 2, so
/// that consecutive entries spread over the disc. Made once.
fn neighbour_offsets() -> &'static [[f64; 2]] {
    static TABLE: std::sync::OnceLock<Vec<[f64; 2]>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let phi = 1.0 / 1.324_717_957_244_746;
        let (mut u, mut v) = (0.5f64, 0.5f64);
        let mut table = Vec::with_capacity(OFFSETS);
        while table.len() < OFFSETS {
            u = (u + phi).fract();
            v = (v + phi * phi).fract();
            let (x, y) = (u - 0.5, v - 0.5);
            if x * x + y * y <= 0.25 {
                table.push([2.0 * x, 2.0 * y]);
            }
        }
        table
    })
}

/// A pixel's neighbourhood, as RTXDI samples it: one uniform start in the
/// offset table ([`neighbour_offsets`]), then consecutive entries, each
/// scaled by the radius, rounded and clamped to the image. The draw is
/// independent of the reservoirs, as the MIS weights need; it replaces
/// two uniforms, a square root and a sine and cosine per neighbour by one
/// uniform per pixel.
pub(super) struct Neighbourhood {
    pixel: (usize, usize),
    size: (usize, usize),
    radius: f64,
    next: usize,
}

impl Neighbourhood {
    /// The neighbourhood of `pixel` in an image of `size`, within
    /// `radius`: one uniform.
    pub(super) fn new<R: Rng + ?Sized>(
        pixel: (usize, usize),
        size: (usize, usize),
        radius: f64,
        rng: &mut R,
    ) -> Neighbourhood {
        Neighbourhood {
            pixel,
            size,
            radius,
            next: rng.random_range(0..OFFSETS),
        }
    }
}

impl Iterator for Neighbourhood {
    type Item = usize;

    /// The next neighbour, row-major.
    fn next(&mut self) -> Option<usize> {
        let [dx, dy] = neighbour_offsets()[self.next % OFFSETS];
        self.next += 1;
        let ((px, py), (width, height)) = (self.pixel, self.size);
        let qx = (px as f64 + self.radius * dx)
            .round()
            .clamp(0.0, (width - 1) as f64) as usize;
        let qy = (py as f64 + self.radius * dy)
            .round()
            .clamp(0.0, (height - 1) as f64) as usize;
        Some(qy * width + qx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The offsets lie in the unit disc and fill it evenly: each quadrant
    /// holds 2048 ± 64 of the 8192 and the inner disc of radius 1/√2, half
    /// the area, 4096 ± 64; the first 1024 of them, 256 ± 16 and 512 ± 16,
    /// consecutive entries being low-discrepancy.
    #[test]
    fn offsets_fill_the_disc() {
        let table = neighbour_offsets();
        assert_eq!(table.len(), OFFSETS);
        assert!(table.iter().all(|[x, y]| x * x + y * y <= 1.0));
        for (n, slack) in [(OFFSETS, 64), (1024, 16)] {
            let part = &table[..n];
            let quarter = n / 4;
            let count = |f: &dyn Fn(&[f64; 2]) -> bool| part.iter().filter(|p| f(p)).count();
            let quadrants = [
                count(&|p| p[0] >= 0.0 && p[1] >= 0.0),
                count(&|p| p[0] < 0.0 && p[1] >= 0.0),
                count(&|p| p[0] < 0.0 && p[1] < 0.0),
                count(&|p| p[0] >= 0.0 && p[1] < 0.0),
            ];
            let inner = count(&|p| p[0] * p[0] + p[1] * p[1] < 0.5);
            for c in quadrants {
                assert!(c.abs_diff(quarter) <= slack, "{n}: {c} of {quarter}");
            }
            assert!(inner.abs_diff(n / 2) <= slack, "{n}: {inner} of {}", n / 2);
        }
    }
}
