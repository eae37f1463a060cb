//! Lights: points or emitting spheres, sampled uniformly in the solid angle
//! they subtend.

use std::f64::consts::{PI, TAU};

use super::{Vec3, add, dot, normalize, scale, sub};

/// A light: a point, or a sphere emitting uniform radiance, with its
/// radiant intensity per colour channel.
///
/// A sphere of radius r and radiance `L = I / (π r²)` has the point light's
/// intensity I in every direction, so that the two agree far away; fully
/// above a shading point's horizon and unoccluded, it lights the point
/// exactly as the point light does (`E = π L sin²θ_max cos α = I cos α / d²`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    /// Where it is: the point, or the sphere's centre.
    pub position: Vec3,
    /// Radiant intensity, RGB (power / 4π per channel).
    pub intensity: Vec3,
    /// Its power, the luminance of 4π · intensity: the source samples lights
    /// in proportion to it.
    pub power: f64,
    /// The sphere's radius; 0 for a point light.
    pub radius: f64,
}

/// A point on a light, the sample of the lighting estimators: the light's
/// position for a point light, a point of its sphere otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightPoint {
    /// Which light.
    pub light: usize,
    /// The point.
    pub point: Vec3,
}

/// The cone a sphere subtends from a point outside it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cone {
    /// Unit vector from the point to the centre.
    pub axis: Vec3,
    /// Distance to the centre.
    pub distance: f64,
    /// `sin θ_max = r / d`.
    pub sin_max: f64,
    /// `1 − cos θ_max`, computed as `sin²θ_max / (1 + cos θ_max)` so that
    /// it keeps its digits for small, distant spheres.
    pub one_minus_cos: f64,
}

impl Cone {
    /// The solid angle `Ω = 2π (1 − cos θ_max)`.
    pub fn solid_angle(&self) -> f64 {
        TAU * self.one_minus_cos
    }
}

impl Light {
    /// The radiance of a spherical light, RGB.
    pub fn radiance(&self) -> Vec3 {
        scale(self.intensity, 1.0 / (PI * self.radius * self.radius))
    }

    /// The cone this light's sphere subtends from `x`, or `None` when `x`
    /// is inside the sphere.
    pub(crate) fn cone(&self, x: Vec3) -> Option<Cone> {
        let to = sub(self.position, x);
        let distance = dot(to, to).sqrt();
        if !(distance > self.radius) {
            return None;
        }
        let sin_max = self.radius / distance;
        let sin2 = sin_max * sin_max;
        Some(Cone {
            axis: scale(to, 1.0 / distance),
            distance,
            sin_max,
            one_minus_cos: sin2 / (1.0 + (1.0 - sin2).sqrt()),
        })
    }

    /// A point of the sphere seen from `x`, uniform in the solid angle of
    /// its cone: with `u = (u0, u1)` uniform in [0, 1)², the direction's
    /// angle to the axis has `1 − cos θ = u0 (1 − cos θ_max)` and its
    /// azimuth is `2π u1`; the point is where that ray first meets the
    /// sphere, found through the angle α at the centre,
    /// `cos α = (d/r) sin²θ + cos θ √(1 − (d/r)² sin²θ)`, so that it lies on
    /// the sphere to rounding (pbrt-v4, `Sphere::Sample`).
    pub(crate) fn sample_cone(&self, cone: &Cone, u: [f64; 2]) -> Vec3 {
        let one_minus_cos = u[0] * cone.one_minus_cos;
        let cos_theta = 1.0 - one_minus_cos;
        // sin²θ = (1 − cos θ)(1 + cos θ), exact for small angles.
        let sin2_theta = one_minus_cos * (2.0 - one_minus_cos);
        let ratio = sin2_theta / (cone.sin_max * cone.sin_max);
        let cos_alpha = (sin2_theta / cone.sin_max + cos_theta * (1.0 - ratio).max(0.0).sqrt())
            .clamp(-1.0, 1.0);
        let sin_alpha = (1.0 - cos_alpha * cos_alpha).max(0.0).sqrt();
        let phi = TAU * u[1];
        // The normal at the point, in a frame whose z points from the
        // centre back towards x.
        let z = scale(cone.axis, -1.0);
        let (e1, e2) = frame(z);
        let normal = add(
            add(
                scale(e1, sin_alpha * phi.cos()),
                scale(e2, sin_alpha * phi.sin()),
            ),
            scale(z, cos_alpha),
        );
        add(self.position, scale(normal, self.radius))
    }

    /// The distance along the unit `direction` from `x` to where the ray
    /// first enters the sphere, if it does.
    pub(crate) fn hit(&self, x: Vec3, direction: Vec3) -> Option<f64> {
        first_hit(x, direction, self.position, self.radius)
    }

    /// The cosine at a point `y` of the sphere between its outward normal
    /// and the direction back to `x`: positive exactly where `x` sees `y`.
    pub(crate) fn cos_at(&self, y: Vec3, x: Vec3) -> f64 {
        let normal = scale(sub(y, self.position), 1.0 / self.radius);
        let back = sub(x, y);
        dot(normal, back) / dot(back, back).sqrt()
    }
}

/// The nearest `t > 1e-9` where the ray `x + t·direction` (unit direction)
/// enters the sphere at `centre` with `radius`.
pub(crate) fn first_hit(x: Vec3, direction: Vec3, centre: Vec3, radius: f64) -> Option<f64> {
    let oc = sub(x, centre);
    let b = dot(oc, direction);
    let c = dot(oc, oc) - radius * radius;
    let disc = b * b - c;
    if !(disc > 0.0) {
        return None;
    }
    let t = -b - disc.sqrt();
    (t > 1e-9).then_some(t)
}

/// Two unit vectors completing the unit `z` to an orthonormal frame
/// (Duff et al. 2017).
pub(crate) fn frame(z: Vec3) -> (Vec3, Vec3) {
    let sign = 1f64.copysign(z[2]);
    let a = -1.0 / (sign + z[2]);
    let b = z[0] * z[1] * a;
    let e1 = [1.0 + sign * z[0] * z[0] * a, sign * b, -sign * z[0]];
    let e2 = [b, sign + z[1] * z[1] * a, -z[1]];
    (normalize(e1), normalize(e2))
}

/// A cosine-distributed direction about +z: `(√u0 cos 2πu1, √u0 sin 2πu1,
/// √(1 − u0))`, with density `cos θ / π` in solid angle.
pub(crate) fn cosine_direction(u: [f64; 2]) -> Vec3 {
    let r = u[0].sqrt();
    let phi = TAU * u[1];
    [r * phi.cos(), r * phi.sin(), (1.0 - u[0]).max(0.0).sqrt()]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere() -> Light {
        Light {
            position: [0.3, -0.2, 1.5],
            intensity: [1.0, 2.0, 3.0],
            power: 1.0,
            radius: 0.4,
        }
    }

    #[test]
    fn cone_samples_lie_on_the_visible_cap() {
        let light = sphere();
        let x = [0.1, 0.4, 0.0];
        let cone = light.cone(x).unwrap();
        for i in 0..64 {
            for j in 0..8 {
                let u = [i as f64 / 64.0, j as f64 / 8.0];
                let y = light.sample_cone(&cone, u);
                let r = dot(sub(y, light.position), sub(y, light.position)).sqrt();
                assert!((r - light.radius).abs() < 1e-12, "{u:?}: {r}");
                assert!(light.cos_at(y, x) >= -1e-9, "{u:?}");
                // The direction's angle to the axis is the one asked for.
                let dir = normalize(sub(y, x));
                let one_minus_cos = 1.0 - dot(dir, cone.axis);
                assert!((one_minus_cos - u[0] * cone.one_minus_cos).abs() < 1e-9);
                // And the ray along it first meets the sphere at y.
                let t = light.hit(x, dir).unwrap_or(f64::NAN);
                let expected = dot(sub(y, x), sub(y, x)).sqrt();
                assert!((t - expected).abs() < 1e-6 || u[0] > 0.999, "{u:?}");
            }
        }
    }

    #[test]
    fn a_distant_small_sphere_keeps_its_solid_angle() {
        let light = Light {
            radius: 1e-6,
            ..sphere()
        };
        let cone = light.cone([0.0; 3]).unwrap();
        let d2 = dot(light.position, light.position);
        // Ω → π r² / d² as r/d → 0.
        let expected = PI * 1e-12 / d2;
        assert!((cone.solid_angle() / expected - 1.0).abs() < 1e-9);
        assert!(light.cone(light.position).is_none());
    }

    #[test]
    fn frames_are_orthonormal() {
        for z in [
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
            normalize([1.0, -2.0, 0.5]),
        ] {
            let (e1, e2) = frame(z);
            for (a, b) in [(e1, e2), (e1, z), (e2, z)] {
                assert!(dot(a, b).abs() < 1e-12);
            }
            for v in [e1, e2] {
                assert!((dot(v, v) - 1.0).abs() < 1e-12);
            }
        }
        let d = cosine_direction([0.25, 0.5]);
        assert!((dot(d, d) - 1.0).abs() < 1e-12 && d[2] > 0.0);
    }
}
