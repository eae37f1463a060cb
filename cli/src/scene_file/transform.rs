//! Affine transforms of Mitsuba's `<transform>`: `translate`, `scale`,
//! `rotate`, `matrix` and `lookat`, composed in order.

use crate::lighting::{Vec3, dot};

/// An affine transform, as a 4 × 4 matrix, row-major (its last row
/// `0 0 0 1`). Mitsuba composes a `<transform>`'s children in order, each
/// applied after the ones before it: `M = Mₙ ⋯ M₂ M₁`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// The matrix, row-major.
    pub m: [[f64; 4]; 4],
}

impl Default for Transform {
    /// The identity.
    fn default() -> Transform {
        let mut m = [[0.0; 4]; 4];
        for (i, row) in m.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        Transform { m }
    }
}

impl Transform {
    /// `other · self`: `self`, then `other`.
    pub fn then(&self, other: &Transform) -> Transform {
        let mut m = [[0.0; 4]; 4];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                *cell = (0..4).map(|k| other.m[i][k] * self.m[k][j]).sum();
            }
        }
        Transform { m }
    }

    /// The translation by `t`.
    pub fn translate(t: Vec3) -> Transform {
        let mut out = Transform::default();
        for (i, ti) in t.iter().enumerate() {
            out.m[i][3] = *ti;
        }
        out
    }

    /// The scaling by `s` along the axes.
    pub fn scale(s: Vec3) -> Transform {
        let mut out = Transform::default();
        for (i, si) in s.iter().enumerate() {
            out.m[i][i] = *si;
        }
        out
    }

    /// The rotation by `degrees` about the unit `axis`, counter-clockwise
    /// looking down the axis (Rodrigues: `R = cos θ I + sin θ [a]ₓ +
    /// (1 − cos θ) a aᵀ`); `None` for a zero axis.
    pub fn rotate(axis: Vec3, degrees: f64) -> Option<Transform> {
        let norm = dot(axis, axis).sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            return None;
        }
        let a = axis.map(|c| c / norm);
        let (sin, cos) = degrees.to_radians().sin_cos();
        let cross = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]];
        let mut out = Transform::default();
        for i in 0..3 {
            for j in 0..3 {
                let identity = if i == j { cos } else { 0.0 };
                out.m[i][j] = identity + sin * cross[i][j] + (1.0 - cos) * a[i] * a[j];
            }
        }
        Some(out)
    }

    /// Mitsuba's `lookat`: the frame whose columns are `left = up ×
    /// dir` (normalised), `up' = dir × left`, `dir = (target −
    /// origin)/|·|` and the origin; `None` when the target is the origin
    /// or `up` is parallel to the view.
    pub fn look_at(origin: Vec3, target: Vec3, up: Vec3) -> Option<Transform> {
        let camera = crate::lighting::Camera::look_at(origin, target, up, 1.0)?;
        let left = camera.right.map(|c| -c);
        let columns = [left, camera.up, camera.forward, origin];
        let mut out = Transform::default();
        for (j, column) in columns.iter().enumerate() {
            for (row, value) in out.m.iter_mut().zip(column) {
                row[j] = *value;
            }
        }
        Some(out)
    }

    /// The image of the point `p`.
    pub fn point(&self, p: Vec3) -> Vec3 {
        let v = self.vector(p);
        [
            v[0] + self.m[0][3],
            v[1] + self.m[1][3],
            v[2] + self.m[2][3],
        ]
    }

    /// The image of the direction `v` (the translation left out).
    pub fn vector(&self, v: Vec3) -> Vec3 {
        let row = |i: usize| self.m[i][0] * v[0] + self.m[i][1] * v[1] + self.m[i][2] * v[2];
        [row(0), row(1), row(2)]
    }

    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.m.iter().flatten().all(|c| c.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    #[test]
    fn transforms_compose_in_order() {
        // Scale, then translate: the point is scaled about the origin
        // first.
        let t = Transform::scale([2.0, 3.0, 4.0]).then(&Transform::translate([1.0, 0.0, -1.0]));
        assert!(close(t.point([1.0, 1.0, 1.0]), [3.0, 3.0, 3.0]));
        assert!(close(t.vector([1.0, 1.0, 1.0]), [2.0, 3.0, 4.0]));
        // A quarter turn about +z takes +x to +y.
        let r = Transform::rotate([0.0, 0.0, 2.0], 90.0).unwrap();
        assert!(close(r.point([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0]));
        assert!(Transform::rotate([0.0; 3], 90.0).is_none());
    }

    #[test]
    fn look_at_maps_the_local_axes_to_the_view() {
        let t = Transform::look_at([0.0, -7.0, 5.0], [0.0; 3], [0.0, 0.0, 1.0]).unwrap();
        assert!(close(t.point([0.0; 3]), [0.0, -7.0, 5.0]));
        let n = (49.0f64 + 25.0).sqrt();
        assert!(close(t.vector([0.0, 0.0, 1.0]), [0.0, 7.0 / n, -5.0 / n]));
        // Local +x is the left, so the image's right is +x of the world.
        assert!(close(t.vector([1.0, 0.0, 0.0]), [-1.0, 0.0, 0.0]));
        assert!(Transform::look_at([0.0; 3], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]).is_none());
    }
}
