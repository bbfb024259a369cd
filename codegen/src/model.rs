//! The validated robot model: a fixed-base kinematic tree of rigid bodies and
//! one-degree-of-freedom joints, holding constants only (geometry, inertias,
//! drive parameters, gravity).
//!
//! Per-call quantities (velocities, accelerations, force buffers) never live
//! here; the algorithms take `&Model` and allocate or receive their own
//! workspace, as Pinocchio separates `Model` from `Data`.
//!
//! Conventions (thesis [1.1], [2.20]–[2.21]; modified DH as in Table 2.1):
//! * every moving joint `i` carries body `i`; joint order is the order of the
//!   rows of every regressor and of every `q` vector;
//! * a body's frame is its joint frame after the joint motion, i.e. the URDF
//!   child-link frame (for modified DH: frame `i`);
//! * `origin` maps the parent body frame to the joint frame at `q = 0`:
//!   `ᵖX_j = origin · Motion(q)`.

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::ModelError;

/// Kind of a moving joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about `axis` by `q` radians.
    Revolute,
    /// Translation along `axis` by `q` metres.
    Prismatic,
}

impl JointKind {
    /// `"revolute"` or `"prismatic"`.
    pub fn as_str(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
        }
    }
}

/// Mass, centre of mass and inertia about the centre of mass, all in one
/// frame's axes (the tensor uses the standard sign convention: off-diagonal
/// entries are `−∫xy dm`, as URDF's `ixy`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidInertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the frame (m).
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, frame axes (kg·m²).
    pub inertia_com: Matrix3<f64>,
}

impl RigidInertia {
    /// No mass, no inertia.
    pub fn zero() -> Self {
        RigidInertia {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
        }
    }

    /// Whether there is neither mass nor inertia.
    pub fn is_zero(&self) -> bool {
        self.mass == 0.0 && self.inertia_com.iter().all(|&x| x == 0.0)
    }

    /// The same body expressed in a parent frame where this frame sits at
    /// `pose` (`parent_X_this`).
    pub fn transformed(&self, pose: &Isometry3<f64>) -> Self {
        let r = pose.rotation.to_rotation_matrix();
        RigidInertia {
            mass: self.mass,
            com: pose.transform_point(&self.com.into()).coords,
            inertia_com: r.matrix() * self.inertia_com * r.matrix().transpose(),
        }
    }

    /// Inertia tensor about the frame origin (parallel-axis theorem).
    pub fn inertia_origin(&self) -> Matrix3<f64> {
        let c = self.com;
        self.inertia_com + self.mass * (Matrix3::identity() * c.norm_squared() - c * c.transpose())
    }

    /// The union of two bodies given in the same frame: exact mass, centre
    /// of mass and inertia about the new centre of mass.
    pub fn combined(&self, other: &RigidInertia) -> Self {
        let mass = self.mass + other.mass;
        if mass == 0.0 {
            return RigidInertia {
                mass: 0.0,
                com: Vector3::zeros(),
                inertia_com: self.inertia_com + other.inertia_com,
            };
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |b: &RigidInertia| {
            let d = b.com - com;
            b.inertia_com + b.mass * (Matrix3::identity() * d.norm_squared() - d * d.transpose())
        };
        RigidInertia {
            mass,
            com,
            inertia_com: shift(self) + shift(other),
        }
    }
}

/// A moving joint; joint `i` carries body `i`.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The joint's name (URDF `<joint name>`, DH `<link>_joint`).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Parent body index, `None` for the fixed base.
    pub parent: Option<usize>,
    /// Parent body frame to joint frame at `q = 0`.
    pub origin: Isometry3<f64>,
    /// Unit joint axis in the joint (= body) frame.
    pub axis: Unit<Vector3<f64>>,
    /// Rotor inertia reflected to the joint (kg·m² or kg), adds `I_m q̈`.
    pub rotor_inertia: f64,
    /// Viscous friction coefficient, adds `F_v q̇`.
    pub viscous: f64,
    /// Coulomb friction level, adds `F_c sign(q̇)`.
    pub coulomb: f64,
    /// Position limits `(lower, upper)` if the source gives them.
    pub limits: Option<(f64, f64)>,
    /// URDF `<mimic>`: this joint follows another and has no coordinate of
    /// its own ([`crate::mimic`]).
    pub mimic: Option<Mimic>,
}

/// `q = multiplier · q_master + offset`: a joint driven by another.
#[derive(Clone, Debug, PartialEq)]
pub struct Mimic {
    /// Name of the joint followed (itself possibly a mimic).
    pub master: String,
    /// `a` in `q = a·q_master + b`.
    pub multiplier: f64,
    /// `b` in `q = a·q_master + b` (rad or m).
    pub offset: f64,
}

impl Joint {
    /// Joint motion `Motion(q)` in the joint frame.
    pub fn motion(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Revolute => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
        }
    }

    /// Parent body frame to this body's frame at position `q`.
    pub fn transform(&self, q: f64) -> Isometry3<f64> {
        self.origin * self.motion(q)
    }
}

/// A rigid body carried by one moving joint, with everything rigidly
/// attached to it merged in.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Name of the link whose frame is the body frame.
    pub name: String,
    /// Inertia in the body frame.
    pub inertia: RigidInertia,
    /// Links merged into this body through fixed or locked joints, with the
    /// joint that attached each.
    pub merged: Vec<MergedLink>,
}

/// A link folded into a body through a fixed (or locked) joint.
#[derive(Clone, Debug, PartialEq)]
pub struct MergedLink {
    /// The merged link's name.
    pub link: String,
    /// The fixed (or locked) joint it was attached by.
    pub via_joint: String,
    /// The lock position, if it was a locked moving joint.
    pub locked_at: Option<f64>,
}

/// A rigid body fixed to a moving body that keeps its own parameter block
/// (the thesis's payload as "link n+1"): its parameters are expressed in its
/// own frame, so a user can adapt exactly them (e.g. a payload's mass and
/// first moment about the tool frame).
#[derive(Clone, Debug, PartialEq)]
pub struct Attachment {
    /// The attached link's name.
    pub name: String,
    /// The moving body it is fixed to.
    pub body: usize,
    /// Body frame to the attachment frame.
    pub offset: Isometry3<f64>,
    /// Inertia in the attachment frame.
    pub inertia: RigidInertia,
}

/// A named frame of the source model (every URDF link, every DH frame)
/// located on a body.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// The link's name.
    pub name: String,
    /// Body the frame is fixed to, `None` for the base.
    pub body: Option<usize>,
    /// Body frame to this frame.
    pub offset: Isometry3<f64>,
}

/// The validated model.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// The robot's name (URDF `<robot name>`, DH `name`).
    pub name: String,
    /// SHA-256 of the source bytes and the load options (first 16 hex
    /// digits), written into generated headers to tell models apart.
    pub content_hash: String,
    /// Gravity in the base frame (m/s²).
    pub gravity: Vector3<f64>,
    /// Moving joints in joint order; joint `i` carries body `i`.
    pub joints: Vec<Joint>,
    /// Bodies, one per moving joint.
    pub bodies: Vec<Body>,
    /// Bodies fixed to moving bodies with parameter blocks of their own,
    /// after the body blocks in θ.
    pub attachments: Vec<Attachment>,
    /// Name of the base link and the links merged into it.
    pub base: Body,
    /// Every link frame of the source (and DH frames), on its body.
    pub frames: Vec<Frame>,
    /// Non-fatal findings (triangle inequality, massless bodies, …).
    pub warnings: Vec<String>,
    /// The tool frame's name (one of `frames`), if the model has one: the
    /// frame of the generated task-space functions.
    pub tool: Option<String>,
}

impl Model {
    /// Number of moving joints (mimic joints included; the generalised
    /// coordinates are [`Model::nq`]).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Names of the moving joints in joint order (mimic joints included).
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Index of the moving joint `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The frame `name` (a link of the source).
    pub fn frame(&self, name: &str) -> Option<&Frame> {
        self.frames.iter().find(|f| f.name == name)
    }

    /// The whole rigid body moved by joint `i`: body `i` with its
    /// attachments merged in (what the oracle Newton–Euler uses).
    pub fn effective_inertia(&self, i: usize) -> RigidInertia {
        self.attachments
            .iter()
            .filter(|a| a.body == i)
            .fold(self.bodies[i].inertia, |acc, a| {
                acc.combined(&a.inertia.transformed(&a.offset))
            })
    }

    /// Whether any joint has a nonzero rotor inertia or friction.
    pub fn has_drive_terms(&self) -> bool {
        self.joints
            .iter()
            .any(|j| j.rotor_inertia != 0.0 || j.viscous != 0.0 || j.coulomb != 0.0)
    }

    /// Body indices from body `i` up to the root (inclusive of `i`).
    pub fn ancestors(&self, i: usize) -> Vec<usize> {
        let mut out = vec![i];
        let mut k = i;
        while let Some(p) = self.joints[k].parent {
            out.push(p);
            k = p;
        }
        out
    }

    /// The same model without rotor inertia and friction (the rigid-body
    /// part that URDF-based libraries compute).
    pub fn rigid_only(&self) -> Model {
        let mut m = self.clone();
        for j in &mut m.joints {
            j.rotor_inertia = 0.0;
            j.viscous = 0.0;
            j.coulomb = 0.0;
        }
        m
    }

    /// The same model with another gravity vector.
    pub fn with_gravity(&self, gravity: Vector3<f64>) -> Model {
        let mut m = self.clone();
        m.gravity = gravity;
        m
    }
}

/// Most moving joints a model may have: every per-state result is at
/// least `DOF × 10·DOF` numbers (80 MB at this size), and generation is
/// bounded by its budget long before.
pub const MAX_JOINTS: usize = 1000;

impl Model {
    /// The checks every finished model passes, run by both readers after
    /// locking: at least one and at most [`MAX_JOINTS`] moving joints, mimic
    /// chains without cycles; warnings for massless bodies.
    ///
    /// # Errors
    /// A model without moving joints, with too many, or with a mimic cycle.
    pub fn validate(mut self, file: &str) -> Result<Model, ModelError> {
        let model = &mut self;
        if model.joints.len() > MAX_JOINTS {
            return Err(ModelError::new(
                file,
                "robot",
                format!("has {} moving joints", model.joints.len()),
                format!(
                    "at most {MAX_JOINTS} moving joints (lock joints with --lock to reduce them)"
                ),
            ));
        }
        if model.joints.is_empty() {
            return Err(ModelError::new(
                file,
                "robot",
                "has no moving joint (after locking)",
                "at least one revolute, continuous or prismatic joint",
            ));
        }
        for (b, body) in model.bodies.iter().enumerate() {
            if model.effective_inertia(b).is_zero() {
                let carries_mass = (b..model.dof()).any(|c| {
                    model.ancestors(c).contains(&b) && !model.effective_inertia(c).is_zero()
                });
                model.warnings.push(format!(
                    "body '{}' moved by joint '{}' is massless{}",
                    body.name,
                    model.joints[b].name,
                    if carries_mass {
                        ""
                    } else {
                        " and carries nothing with mass: the mass matrix is singular"
                    }
                ));
            }
        }
        model.check_mimic_cycles(file)?;
        if let Some(tool) = &model.tool
            && model.frame(tool).is_none()
        {
            let names: Vec<&str> = model.frames.iter().map(|f| f.name.as_str()).collect();
            return Err(ModelError::new(
                file,
                format!("--tool {tool}"),
                "is not a link or frame of this model",
                format!("one of {}", names.join(", ")),
            ));
        }
        Ok(self)
    }

    fn check_mimic_cycles(&self, file: &str) -> Result<(), ModelError> {
        for (k, joint) in self.joints.iter().enumerate() {
            let mut at = k;
            for _ in 0..=self.joints.len() {
                match &self.joints[at].mimic {
                    Some(m) => at = self.joint_index(&m.master).unwrap_or(at),
                    None => break,
                }
                if at == k {
                    return Err(ModelError::new(
                        file,
                        format!("joint '{}' <mimic>", joint.name),
                        "the mimic chain through it returns to it (a cycle)",
                        "mimic chains that end at an independent joint",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// SHA-256 over the given parts (each length-prefixed), first 16 hex digits.
pub fn fingerprint(parts: &[&[u8]]) -> String {
    use sha2::{Digest, Sha256};
    let mut hasher = Sha256::new();
    for part in parts {
        hasher.update((part.len() as u64).to_le_bytes());
        hasher.update(part);
    }
    hasher.finalize()[..8]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
