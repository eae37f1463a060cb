//! One shading point of the scene as a problem for the estimators: its
//! luminance, and its RGB light as the renderer estimates it.

use std::cell::Cell;

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::{LightPoint, Scene, Surface, Vec3, luminance};

/// Strata per side of a partially occluded spherical light in
/// [`ShadingPoint::exact`]: 4096 cells, one shading point.
const EXACT_STRATA: usize = 64;

/// One shading point of the scene as a [`Problem`](ris::Problem): the
/// sample is a point of a light drawn by light sampling, the target its
/// unshadowed luminance, and the integrand its luminance with visibility
/// (the shadow ray), so that the tuner and the estimators can work on the
/// lighting problem of a single pixel.
///
/// It is also [`Sources`](ris::mis::Sources): source 0 is light sampling,
/// source 1 BSDF sampling, whose sample is `None` when its direction meets
/// no light (target 0), so that [`MisRis`](ris::MisRis) runs on it.
///
/// # Example
///
/// ```
/// use ris_cli::lighting::{Scene, ShadingPoint};
/// use ris::mis::MisWeights;
/// use ris::{Estimator, MisRis, Ris};
///
/// let scene = Scene::new(100, 1);
/// let point = ShadingPoint::centre(&scene, 64, 64);
/// let s = Ris::new(8, 1)?.run(&point, 20_000, 2)?;
/// assert!(s.deviation(point.exact()).unwrap() < 5.0);
///
/// let scene = Scene::new(8, 1).with_light_radius(0.2);
/// let point = ShadingPoint::centre(&scene, 64, 64);
/// let s = MisRis::new(&[4, 4], 1, MisWeights::Balance)?.run(&point, 20_000, 2)?;
/// assert!(s.deviation(point.exact()).unwrap() < 5.0);
/// # Ok::<(), ris::ParamError>(())
/// ```
#[derive(Debug, Clone)]
pub struct ShadingPoint<'a> {
    scene: &'a Scene,
    point: Surface,
}

impl<'a> ShadingPoint<'a> {
    /// The surface seen through the centre of a `width × height` image:
    /// the ground, or an occluder.
    ///
    /// # Panics
    ///
    /// When a spherical light hides the centre; never with point lights,
    /// which the camera does not see.
    pub fn centre(scene: &'a Scene, width: usize, height: usize) -> ShadingPoint<'a> {
        let point = scene
            .shading_point(width / 2, height / 2, width, height)
            .expect("the camera sees a surface, not a light, at the image centre");
        ShadingPoint { scene, point }
    }

    /// The shading point seen through pixel (px, py), if the camera sees
    /// a surface (the ground or an occluder) there.
    pub fn at(
        scene: &'a Scene,
        (px, py): (usize, usize),
        (width, height): (usize, usize),
    ) -> Option<ShadingPoint<'a>> {
        let point = scene.shading_point(px, py, width, height)?;
        Some(ShadingPoint { scene, point })
    }

    /// The luminance of the direct light here: exact for point lights and
    /// for unoccluded spheres, else a stratified estimate over 64 × 64
    /// cells per partially occluded sphere (see
    /// [`Scene::direct_light`]), deterministic.
    pub fn exact(&self) -> f64 {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x0065_7861_6374);
        luminance(
            self.scene
                .direct_light(self.point, EXACT_STRATA, &mut 0, &mut rng),
        )
    }

    /// A light-sampled candidate with its density.
    fn light_candidate<R: Rng + ?Sized>(&self, rng: &mut R) -> ris::Candidate<LightPoint> {
        let y = self.scene.sample_light(self.point, rng);
        ris::Candidate {
            sample: y,
            pdf: self.scene.light_pdf(self.point, &y),
        }
    }

    /// The light `y` sends here, RGB, per unit of its light's measure:
    /// the unshadowed contribution times the visibility, one shadow ray
    /// counted in `rays`.
    fn radiance(&self, y: &LightPoint, rays: &mut u64) -> Vec3 {
        if self.scene.visible(self.point, y, rays) {
            self.scene.unshadowed(self.point, y)
        } else {
            [0.0; 3]
        }
    }

    /// A candidate of source 0 (light sampling) or 1 (BSDF sampling,
    /// `None` where its direction meets no light).
    fn draw_source<R: Rng + ?Sized>(&self, source: usize, rng: &mut R) -> Option<LightPoint> {
        match source {
            0 => Some(self.scene.sample_light(self.point, rng)),
            _ => self.scene.sample_bsdf(self.point, rng),
        }
    }

    /// Source `source`'s density at `y`.
    fn source_pdf(&self, source: usize, y: &Option<LightPoint>) -> f64 {
        match (source, y) {
            // A miss is BSDF sampling's own outcome, with target 0: any
            // positive density keeps its weight 0 rather than 0/0.
            (_, None) => 1.0,
            (0, Some(y)) => self.scene.light_pdf(self.point, y),
            (_, Some(y)) => self.scene.bsdf_pdf(self.point, y),
        }
    }

    fn integrand_at(&self, y: &LightPoint) -> f64 {
        luminance(self.radiance(y, &mut 0))
    }
}

impl ris::Problem for ShadingPoint<'_> {
    type Sample = LightPoint;

    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> ris::Candidate<LightPoint> {
        self.light_candidate(rng)
    }

    fn target(&self, y: &LightPoint) -> f64 {
        self.scene.target(self.point, y)
    }

    fn integrand(&self, y: &LightPoint) -> f64 {
        self.integrand_at(y)
    }
}

impl ris::mis::Sources for ShadingPoint<'_> {
    type Sample = Option<LightPoint>;

    fn sources(&self) -> usize {
        2
    }

    fn draw_from<R: Rng + ?Sized>(&self, source: usize, rng: &mut R) -> Option<LightPoint> {
        self.draw_source(source, rng)
    }

    fn pdf(&self, source: usize, y: &Option<LightPoint>) -> f64 {
        self.source_pdf(source, y)
    }

    fn target(&self, y: &Option<LightPoint>) -> f64 {
        y.as_ref().map_or(0.0, |y| self.scene.target(self.point, y))
    }

    fn integrand(&self, y: &Option<LightPoint>) -> f64 {
        y.as_ref().map_or(0.0, |y| self.integrand_at(y))
    }
}

/// One shading point's RGB light as the renderer estimates it, with the
/// library's estimators: the sample is a point of a light, the target its
/// unshadowed luminance g, and the integrand its RGB contribution with
/// visibility, so that the shadow ray is traced only for the K selected
/// samples. It tallies its shadow rays and target evaluations (one per
/// candidate that meets a light), which [`Tallied::counts`] reports.
///
/// As [`Sources`](ris::mis::Sources), source 0 is light sampling and
/// source 1 BSDF sampling, whose sample is `None` where its direction
/// meets no light: a candidate of weight 0 that counts towards M, with no
/// target evaluation.
#[derive(Debug)]
pub(super) struct Tallied<'a> {
    point: ShadingPoint<'a>,
    rays: Cell<u64>,
    targets: Cell<u64>,
}

impl<'a> Tallied<'a> {
    /// The shading point `x` of `scene`, with nothing counted yet.
    pub(super) fn new(scene: &'a Scene, x: Surface) -> Tallied<'a> {
        Tallied {
            point: ShadingPoint { scene, point: x },
            rays: Cell::new(0),
            targets: Cell::new(0),
        }
    }

    /// (shadow rays, target evaluations) so far.
    pub(super) fn counts(&self) -> (u64, u64) {
        (self.rays.get(), self.targets.get())
    }

    fn target_at(&self, y: &LightPoint) -> f64 {
        self.targets.set(self.targets.get() + 1);
        self.point.scene.target(self.point.point, y)
    }

    fn radiance(&self, y: &LightPoint) -> Vec3 {
        let mut rays = self.rays.get();
        let light = self.point.radiance(y, &mut rays);
        self.rays.set(rays);
        light
    }
}

impl ris::Problem<Vec3> for Tallied<'_> {
    type Sample = LightPoint;

    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> ris::Candidate<LightPoint> {
        self.point.light_candidate(rng)
    }

    fn target(&self, y: &LightPoint) -> f64 {
        self.target_at(y)
    }

    fn integrand(&self, y: &LightPoint) -> Vec3 {
        self.radiance(y)
    }
}

impl ris::mis::Sources<Vec3> for Tallied<'_> {
    type Sample = Option<LightPoint>;

    fn sources(&self) -> usize {
        2
    }

    fn draw_from<R: Rng + ?Sized>(&self, source: usize, rng: &mut R) -> Option<LightPoint> {
        self.point.draw_source(source, rng)
    }

    fn pdf(&self, source: usize, y: &Option<LightPoint>) -> f64 {
        self.point.source_pdf(source, y)
    }

    fn target(&self, y: &Option<LightPoint>) -> f64 {
        y.as_ref().map_or(0.0, |y| self.target_at(y))
    }

    fn integrand(&self, y: &Option<LightPoint>) -> Vec3 {
        y.as_ref().map_or([0.0; 3], |y| self.radiance(y))
    }
}
