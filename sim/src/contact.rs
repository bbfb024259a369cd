//! Contact with an environment of planes, acting on the tool point.
//!
//! A plane (a wall) has a point, an outward unit normal (towards free
//! space), a stiffness `k`, a damping `c` and an optional Coulomb friction
//! coefficient `μ`. At penetration `d = −(p − p₀)·n > 0` the penalty force on
//! the tool is `f_n = max(0, k d + c ḋ)` along `n` (it never pulls), plus a
//! friction force `−μ f_n v_t / max(|v_t|, v_s)` against the tangential
//! velocity `v_t` (regularised below the slip velocity `v_s` so that it
//! has no discontinuity to integrate). The force acts on the tool origin:
//! `τ_ext = J_vᵀ F`.
//!
//! Integration: RK4 with the contact force re-evaluated at every stage and
//! a step short enough for the stiffest wall (`ω h ≪ 2.8`, RK4's stability
//! limit, with `ω = √(k / m_eff)`); [`contact_step`] picks it. A test checks
//! that the total energy does not grow through repeated impacts on an
//! undamped wall.

use dynreg_codegen::Model;
use dynreg_codegen::kinematics::tool_kinematics_in_coordinates;
use dynreg_codegen::model::Frame;
use nalgebra::Vector3;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;

use crate::plant;

/// A plane of the environment.
#[derive(Clone, Debug, Serialize)]
pub struct Plane {
    /// A point of the surface (m, base frame).
    pub point: [f64; 3],
    /// Outward unit normal (towards free space).
    pub normal: [f64; 3],
    /// Penalty stiffness (N/m).
    pub stiffness_n_per_m: f64,
    /// Penalty damping (N·s/m).
    pub damping_ns_per_m: f64,
    /// Coulomb friction coefficient (0: frictionless).
    pub friction: f64,
    /// Slip velocity of the friction regularisation (m/s).
    pub slip_velocity_m_s: f64,
}

impl Plane {
    /// A frictionless wall; the normal is normalised.
    ///
    /// # Errors
    /// A zero or non-finite normal, a non-positive stiffness or a negative
    /// damping.
    pub fn new(
        point: [f64; 3],
        normal: [f64; 3],
        stiffness: f64,
        damping: f64,
    ) -> Result<Self, String> {
        let n = Vector3::from(normal);
        let norm = n.norm();
        if !(norm.is_finite()
            && norm > 0.0
            && stiffness > 0.0
            && damping >= 0.0
            && damping.is_finite())
        {
            return Err(format!(
                "plane: normal {normal:?}, stiffness {stiffness}, damping {damping}: expected a nonzero normal, stiffness > 0, damping ≥ 0"
            ));
        }
        Ok(Plane {
            point,
            normal: (n / norm).into(),
            stiffness_n_per_m: stiffness,
            damping_ns_per_m: damping,
            friction: 0.0,
            slip_velocity_m_s: 1e-3,
        })
    }

    /// Penetration depth at `p` (m, positive inside the wall).
    pub fn penetration(&self, p: &Vector3<f64>) -> f64 {
        -(p - Vector3::from(self.point)).dot(&Vector3::from(self.normal))
    }

    /// The force of the wall on a tool at `p` moving at `v`.
    pub fn force(&self, p: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        let depth = self.penetration(p);
        if depth <= 0.0 {
            return Vector3::zeros();
        }
        let n = Vector3::from(self.normal);
        let depth_rate = -v.dot(&n);
        let normal_force =
            (self.stiffness_n_per_m * depth + self.damping_ns_per_m * depth_rate).max(0.0);
        let tangential = v - n * v.dot(&n);
        let friction = -tangential
            * (self.friction * normal_force / tangential.norm().max(self.slip_velocity_m_s));
        n * normal_force + friction
    }

    /// Elastic energy stored at `p` (J).
    pub fn energy(&self, p: &Vector3<f64>) -> f64 {
        let depth = self.penetration(p).max(0.0);
        0.5 * self.stiffness_n_per_m * depth * depth
    }
}

/// The planes around the robot.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Environment {
    /// The walls.
    pub planes: Vec<Plane>,
}

impl Environment {
    /// The total force of the environment on a tool at `p` moving at `v`.
    pub fn force(&self, p: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        self.planes.iter().map(|w| w.force(p, v)).sum()
    }

    /// Whether `p` is inside any wall.
    pub fn in_contact(&self, p: &Vector3<f64>) -> bool {
        self.planes.iter().any(|w| w.penetration(p) > 0.0)
    }

    /// Elastic energy stored at `p`.
    pub fn energy(&self, p: &Vector3<f64>) -> f64 {
        self.planes.iter().map(|w| w.energy(p)).sum()
    }

    /// The stiffest wall (N/m), 0 without walls.
    pub fn max_stiffness(&self) -> f64 {
        self.planes
            .iter()
            .fold(0.0, |m, w| m.max(w.stiffness_n_per_m))
    }
}

/// The tool point of a plant: position, velocity and the joint torque of
/// the environment's force on it.
pub struct ToolContact<'a> {
    /// The plant.
    pub model: &'a Model,
    /// The tool frame.
    pub frame: &'a Frame,
    /// The environment.
    pub environment: &'a Environment,
}

impl ToolContact<'_> {
    /// Tool position, velocity and the environment's force on it.
    pub fn state(&self, q: &[f64], qd: &[f64]) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let (position, velocity, _) = self.point(q, qd);
        let force = self.environment.force(&position, &velocity);
        (position, velocity, force)
    }

    /// `τ_ext = J_vᵀ F` of the environment's force.
    pub fn torque(&self, q: &[f64], qd: &[f64]) -> Vec<f64> {
        let (position, velocity, columns) = self.point(q, qd);
        let force = self.environment.force(&position, &velocity);
        columns.iter().map(|c| c.dot(&force)).collect()
    }

    /// Position, velocity and the linear Jacobian columns of the tool origin.
    fn point(&self, q: &[f64], qd: &[f64]) -> (Vector3<f64>, Vector3<f64>, Vec<Vector3<f64>>) {
        let k = tool_kinematics_in_coordinates(self.model, self.frame, q, qd);
        let columns: Vec<Vector3<f64>> = k
            .columns
            .iter()
            .map(|c| Vector3::new(c[0], c[1], c[2]))
            .collect();
        let velocity = columns.iter().zip(qd).map(|(c, v)| c * *v).sum();
        (k.position, velocity, columns)
    }

    /// One RK4 step of length `h` under the actuator torque `tau` and the
    /// contact force.
    ///
    /// # Errors
    /// As [`plant::acceleration`].
    pub fn step(&self, q: &mut [f64], qd: &mut [f64], tau: &[f64], h: f64) -> Result<(), String> {
        plant::rk4_with(self.model, q, qd, h, |q, qd| {
            let contact = self.torque(q, qd);
            tau.iter().zip(&contact).map(|(a, b)| a + b).collect()
        })
    }
}

/// The integration step for walls up to `stiffness` against a tool whose
/// smallest effective mass is about `min_mass` kg: `ω h = 0.05`, at most
/// `max_step`.
pub fn contact_step(stiffness: f64, min_mass: f64, max_step: f64) -> f64 {
    if stiffness <= 0.0 {
        return max_step;
    }
    (0.05 / (stiffness / min_mass).sqrt()).min(max_step)
}

/// A force/torque sensor at the tool: the force the tool exerts on the
/// environment (`F_ext = −F_wall`, zero moment about the tool origin) plus
/// seeded Gaussian noise.
pub struct ForceSensor {
    force_noise: Normal<f64>,
    moment_noise: Normal<f64>,
    rng: StdRng,
}

impl ForceSensor {
    /// Noise standard deviations of the force (N) and moment (N·m) rows.
    ///
    /// # Errors
    /// A negative or non-finite standard deviation.
    pub fn new(force_std: f64, moment_std: f64, seed: u64) -> Result<Self, String> {
        let normal = |s: f64| Normal::new(0.0, s).map_err(|e| format!("sensor noise {s}: {e}"));
        Ok(ForceSensor {
            force_noise: normal(force_std)?,
            moment_noise: normal(moment_std)?,
            rng: StdRng::seed_from_u64(seed),
        })
    }

    /// The reading `[f; n]` for the true `F_ext` (force rows).
    pub fn measure(&mut self, f_ext: &Vector3<f64>) -> [f64; 6] {
        let mut w = [0.0; 6];
        for k in 0..3 {
            w[k] = f_ext[k] + self.force_noise.sample(&mut self.rng);
            w[k + 3] = self.moment_noise.sample(&mut self.rng);
        }
        w
    }
}
