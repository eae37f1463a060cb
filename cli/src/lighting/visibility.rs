//! Visibility reuse: shadow-testing samples before reuse stores them, as
//! RTXDI does.

use std::cell::Cell;

use super::{LightPoint, Scene, Surface};

/// How reuse ([`Reuse`](super::Reuse)) treats the visibility of the
/// samples it stores for the neighbours and the next frame.
///
/// # Algorithm
///
/// The reuse's target `p̂ = lum(f_r · G · L_e)` ignores shadows, so without
/// visibility reuse ([`Off`](Self::Off)) a pixel's stored sample is as
/// often occluded as the occluders make it, and its neighbours inherit
/// it. RTXDI's visibility reuse (`RTXDI_StoreVisibilityInDIReservoir`
/// with `discardIfInvisible`) traces the shadow ray of each pixel's
/// selected sample before the reservoir is stored, and drops an occluded
/// sample: W = 0, its confidence M kept for the MIS weights
/// ([`Finished::with_visibility`](ris::reuse::Finished::with_visibility)).
/// Here that happens twice per frame and chain: after pass 1 (the fresh
/// reservoir, combined with the previous frame's under temporal reuse),
/// whose result the neighbours reuse, and after the final shading, whose
/// ray is traced anyway, before the result is kept for the next frame.
///
/// A dropped reservoir's W is `V_i(y) · W`, an unbiased contribution
/// weight over its domain's visible support only, so a combination is
/// unbiased only if the neighbours' targets in its MIS weights include
/// their visibility, `p̂_i · V_i` ([`Unbiased`](Self::Unbiased)). With
/// the unshadowed targets ([`Biased`](Self::Biased)) the image's
/// expectation is `∫ f(x) (1 − Σ_{i: p̂_i(x) > 0, V_i(x) = 0} m_i(x)) dx`:
/// darker by the MIS share of the neighbours (and the previous frame) that
/// do not see a light point that this pixel sees, at the edges of shadows.
/// This pixel's own visibility needs no ray in the weights: where it does
/// not see x its integrand is 0.
///
/// # Performance
///
/// Shadow rays per pixel, frame and chain (one for the final shading
/// without visibility reuse):
/// - `Biased`: one more, the test after pass 1; the final shading's ray
///   also decides what is stored.
/// - `Unbiased`: that, and one per call of a neighbour's target in the MIS
///   weights where that target is positive (the weights' target
///   evaluations of the other domains, [`ReuseWeights`](ris::reuse::ReuseWeights)).
///   For a temporal combination (2 inputs) that is 1 (0 for constant). For
///   a spatial one with k neighbours it is k for pairwise (when the pixel's
///   own reservoir has a sample) and 1/Z, and k² for balance. Constant
///   weights call no neighbour's target, so `Unbiased` is `Biased` for
///   them, and still biased.
///
/// Each ray is counted in [`Image::shadow_rays`](super::Image::shadow_rays)
/// (the last frame's). No random numbers.
///
/// # Example
///
/// ```
/// use ris::reuse::ReuseWeights;
/// use ris_cli::lighting::{Frames, Method, Reuse, Scene, Visibility};
///
/// let scene = Scene::new(16, 1).without_occluders();
/// let reuse = |visibility| Reuse {
///     candidates: 8,
///     neighbours: 3,
///     radius: 4.0,
///     cap: 20,
///     weights: ReuseWeights::Pairwise,
///     temporal: false,
///     visibility,
///     boiling: None,
///     permutation: false,
///     presample: None,
/// };
/// let rays = |visibility| {
///     let method = Method::Reuse(reuse(visibility));
///     scene.render_frames(method, (8, 8), 1, Frames::ONE, 2, &|_, _| {}).shadow_rays
/// };
/// // Every pixel sees the ground and every light: 1, 2 and 2 + k rays.
/// assert_eq!(rays(Visibility::Off), 64);
/// assert_eq!(rays(Visibility::Biased), 2 * 64);
/// assert_eq!(rays(Visibility::Unbiased), (2 + 3) * 64);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Visibility {
    /// No visibility reuse: samples are stored whether occluded or not.
    #[default]
    Off,
    /// Each stored sample shadow-tested and dropped if occluded; the MIS
    /// weights use the unshadowed targets. Darker at shadow edges.
    Biased,
    /// As `Biased`, with each neighbour's visibility in its target in the
    /// MIS weights, one shadow ray per evaluation: unbiased with the
    /// unbiased weightings.
    Unbiased,
}

impl Visibility {
    /// Whether stored samples are shadow-tested and dropped if occluded.
    pub fn drops(self) -> bool {
        self != Visibility::Off
    }

    /// The lower-case name: `off`, `biased` or `unbiased`.
    pub fn name(self) -> &'static str {
        match self {
            Visibility::Off => "off",
            Visibility::Biased => "biased",
            Visibility::Unbiased => "unbiased",
        }
    }
}

impl Scene {
    /// The target of the domain `x` (a surface of this scene) at its own
    /// light point `y`, as the MIS weights of a reuse under `visibility`
    /// see it: with [`Visibility::Unbiased`], times whether `x` sees `y`,
    /// a shadow ray added to `rays` where the target is positive.
    pub(super) fn weighed_target(
        &self,
        x: Surface,
        y: &LightPoint,
        visibility: Visibility,
        rays: &Cell<u64>,
    ) -> f64 {
        let g = self.target(x, y);
        if visibility != Visibility::Unbiased || !(g > 0.0) {
            return g;
        }
        let mut traced = 0;
        let seen = self.visible(x, y, &mut traced);
        rays.set(rays.get() + traced);
        if seen { g } else { 0.0 }
    }

    /// `reservoir` as reuse stores it under `visibility`: with visibility
    /// reuse, its sample shadow-tested from `x` (a ray added to `rays`)
    /// and dropped if occluded; else itself, with no ray.
    pub(super) fn tested(
        &self,
        x: Surface,
        reservoir: ris::reuse::Finished<LightPoint>,
        visibility: Visibility,
        rays: &mut u64,
    ) -> ris::reuse::Finished<LightPoint> {
        match reservoir.sample() {
            Some(y) if visibility.drops() => {
                let seen = self.visible(x, y, rays);
                reservoir.with_visibility(seen)
            }
            _ => reservoir,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_drops() {
        let all = [Visibility::Off, Visibility::Biased, Visibility::Unbiased];
        let names: Vec<_> = all.iter().map(|v| v.name()).collect();
        assert_eq!(names, ["off", "biased", "unbiased"]);
        let drops: Vec<_> = all.iter().map(|v| v.drops()).collect();
        assert_eq!(drops, [false, true, true]);
        assert_eq!(Visibility::default(), Visibility::Off);
    }
}
