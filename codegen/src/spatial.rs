//! Spatial 6-vectors over the [`Real`] scalar (numbers or expression-graph
//! nodes), in one order: **angular part first**. A [`Motion`] is
//! `[ω; v]` (angular velocity, velocity of the frame origin), a [`Force`]
//! is `[n; f]` (moment about the frame origin, force), both in the axes of
//! one frame (Featherstone's convention). The recursive regressor, the
//! Slotine–Li regressor and the passivity recursion all use them; the
//! operations are written so that each builds its expression nodes in the
//! same order as the formulas read.

use std::ops::Add;

use nalgebra::{Matrix3, Vector3};

use crate::scalar::Real;

/// A spatial motion vector `[ω; v]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion<T: Real> {
    /// `ω`.
    pub angular: Vector3<T>,
    /// `v`, the velocity of the frame origin.
    pub linear: Vector3<T>,
}

/// A spatial force vector `[n; f]`: moment about the frame origin, force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Force<T: Real> {
    /// `n`, the moment about the frame origin.
    pub moment: Vector3<T>,
    /// `f`.
    pub force: Vector3<T>,
}

impl<T: Real> Motion<T> {
    /// `[angular; linear]`.
    pub fn new(angular: Vector3<T>, linear: Vector3<T>) -> Self {
        Motion { angular, linear }
    }

    /// The zero motion.
    pub fn zero() -> Self {
        Motion::new(Vector3::zeros(), Vector3::zeros())
    }

    /// The motion subspace of a joint with unit `axis`: `[a; 0]` for a
    /// revolute joint, `[0; a]` for a prismatic one.
    pub fn joint_axis(axis: Vector3<T>, revolute: bool) -> Self {
        if revolute {
            Motion::new(axis, Vector3::zeros())
        } else {
            Motion::new(Vector3::zeros(), axis)
        }
    }

    /// `k · self`.
    pub fn scaled(&self, k: T) -> Self {
        Motion::new(self.angular * k, self.linear * k)
    }

    /// `self ×ₘ m`: `[ω × ω₂; ω × v₂ + v × ω₂]`.
    pub fn cross(&self, m: &Motion<T>) -> Motion<T> {
        Motion::new(
            self.angular.cross(&m.angular),
            self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
        )
    }

    /// `self ×f f`: `[ω × n + v × f; ω × f]`.
    pub fn cross_force(&self, f: &Force<T>) -> Force<T> {
        Force::new(
            self.angular.cross(&f.moment) + self.linear.cross(&f.force),
            self.angular.cross(&f.force),
        )
    }

    /// The same motion seen from a child frame at `(rot, pos)` in this
    /// one's frame: `[Rᵀ ω; Rᵀ (v + ω × p)]`.
    pub fn to_child(&self, rot: &Matrix3<T>, pos: &Vector3<T>) -> Motion<T> {
        let rt = rot.transpose();
        Motion::new(
            rt * self.angular,
            rt * (self.linear + self.angular.cross(pos)),
        )
    }

    /// `sᵀ f`: the power of `f` along this motion (`ω·n + v·f`).
    pub fn dot(&self, f: &Force<T>) -> T {
        self.angular.dot(&f.moment) + self.linear.dot(&f.force)
    }
}

impl<T: Real> Force<T> {
    /// `[moment; force]`.
    pub fn new(moment: Vector3<T>, force: Vector3<T>) -> Self {
        Force { moment, force }
    }

    /// The zero force.
    pub fn zero() -> Self {
        Force::new(Vector3::zeros(), Vector3::zeros())
    }

    /// `k · self`.
    pub fn scaled(&self, k: T) -> Self {
        Force::new(self.moment * k, self.force * k)
    }

    /// The same force in the parent frame, where this frame sits at
    /// `(rot, pos)`: `[R n + p × R f; R f]` (thesis [2.102]–[2.105]).
    pub fn to_parent(&self, rot: &Matrix3<T>, pos: &Vector3<T>) -> Force<T> {
        let force = rot * self.force;
        Force::new(rot * self.moment + pos.cross(&force), force)
    }
}

impl<T: Real> Add for Motion<T> {
    type Output = Motion<T>;
    fn add(self, m: Motion<T>) -> Motion<T> {
        Motion::new(self.angular + m.angular, self.linear + m.linear)
    }
}

impl<T: Real> Add for Force<T> {
    type Output = Force<T>;
    fn add(self, f: Force<T>) -> Force<T> {
        Force::new(self.moment + f.moment, self.force + f.force)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    /// Power is frame-independent: `(X m)ᵀ (X* f) = mᵀ f` for a motion taken
    /// to a child frame and a force brought back to the parent.
    #[test]
    fn transforms_preserve_power() {
        let rot = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
        let pos = v(0.2, -0.4, 0.9);
        let m = Motion::new(v(0.1, 0.5, -0.3), v(1.0, -2.0, 0.5));
        let f_child = Force::new(v(0.7, 0.1, -0.2), v(-0.3, 0.8, 0.4));
        let parent_power = m.dot(&f_child.to_parent(&rot, &pos));
        let child_power = m.to_child(&rot, &pos).dot(&f_child);
        assert!((parent_power - child_power).abs() < 1e-14);
    }

    /// `(m ×ₘ n)ᵀ f = −nᵀ (m ×f f)`: the force cross product is the dual.
    #[test]
    fn force_cross_is_the_dual_of_motion_cross() {
        let m = Motion::new(v(0.1, 0.5, -0.3), v(1.0, -2.0, 0.5));
        let n = Motion::new(v(-0.4, 0.2, 0.6), v(0.3, 0.9, -1.2));
        let f = Force::new(v(0.7, 0.1, -0.2), v(-0.3, 0.8, 0.4));
        let a = m.cross(&n).dot(&f);
        let b = -n.dot(&m.cross_force(&f));
        assert!((a - b).abs() < 1e-14);
    }
}
