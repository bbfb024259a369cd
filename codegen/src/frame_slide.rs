//! Body frames slid along their joint axes, where that removes offsets.
//!
//! A revolute joint's torque is the moment of the wrench it transmits about
//! its axis, the same about every point of the axis, and the body's motion
//! is a rotation about that axis. So the body frame may sit anywhere on the
//! axis: sliding it by `s` along the axis `u` moves the joint's origin by
//! `s u` and every child's origin by `−s u` (in the body frame), and
//! re-expresses the body's ten parameters about the new origin. The joint
//! torques are unchanged for every θ and state: `Y θ = Y'(T θ)`, with `T`
//! the body blocks' change of reference point ([`crate::regrouping`]'s
//! `transformed`). With DH frames on two parallel axes this is the choice
//! Denavit–Hartenberg leaves open (the common normal of parallel axes is
//! anywhere along them): the thesis PUMA's `d₂ = 0.234` m and
//! `d₃ = −0.094` m become `0` and `0.14` m, which puts the shoulder frame on
//! the base axis (its origin then accelerates with gravity only).
//!
//! A prismatic joint's force does not depend on the point it is taken
//! about, so its body frame may move in any direction: onto the point its
//! offset from the parent starts at (the offset then vanishes), or onto a
//! child's origin.
//!
//! The generator uses it only inside the functions that take θ, and only
//! where it saves enough operations ([`SlideFrames`], [`crate::symbolic`]):
//! θ still comes in the model's own frames, so nothing a user sees (`Y`,
//! θ, the base parameters and their names) depends on it.

use nalgebra::{Isometry3, Translation3, Vector3};

use crate::Model;
use crate::identities::Signs;
use crate::model::{Joint, JointKind};
use crate::params::{ParamKind, ParamLayout};
use crate::regrouping::transformed;
use crate::scalar::Real;

/// When the generated functions that take θ may compute in slid frames,
/// form the wrenches of bodies symmetric about their joint axes before
/// their joints' rotation ([`crate::axisymmetric`]), and move joints
/// parallel to their parents' by the compound angle
/// ([`crate::compound_angles`]): all are frames other than the model's,
/// taken under the same margin.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SlideFrames {
    /// Never.
    Never,
    /// Where the function costs at least [`PAYING_SAVING`] fewer operations:
    /// on this project's x86-64 host, smaller savings were no faster.
    #[default]
    WhenItPays,
    /// Wherever the function costs fewer operations: for a scalar FPU,
    /// where time follows the operation count, and for native + FMA x86-64
    /// builds, where the slid code was never slower. Negations are carried
    /// too ([`SlideFrames::signs`]).
    FewestOperations,
}

/// The fraction of a function's operations the slid frames must save under
/// [`SlideFrames::WhenItPays`]. Measured in the default x86-64 build
/// (docs/performance.md, "Slid frames"): savings of 2.5–8.3 % ran 5–25 %
/// slower or no faster (PUMA 560 inverse dynamics, base-reduced, reduced and
/// all 60 parameters; the 7-DOF arm's and a UR5's inverse dynamics; the
/// UR5's mass matrix), savings of 10.5–39 % ran 5–20 % faster (the 4-DOF
/// case study's inverse dynamics, the 7-DOF arm's mass matrix, ANYmal's
/// inverse dynamics and mass matrix); one saving of 8.4 % (the case study's
/// mass matrix) ran 7 % faster. Built with `-C target-cpu=native` and FMA
/// contraction the same nine were never slower.
pub const PAYING_SAVING: f64 = 0.10;

impl SlideFrames {
    /// How the generated functions' negations are built:
    /// [`SlideFrames::FewestOperations`] carries them to the consumers that
    /// absorb them ([`Signs::Carried`]), which saves up to 8 % of a
    /// function's operations, 1–3 % of the large ones (PUMA 560 inverse
    /// dynamics 575 → 569, base-reduced 322 → 319): under the margin that
    /// made slid frames pay on x86-64.
    pub fn signs(self) -> Signs {
        match self {
            SlideFrames::FewestOperations => Signs::Carried,
            SlideFrames::Never | SlideFrames::WhenItPays => Signs::Built,
        }
    }

    /// The saving a slid function must make, `None` for never.
    pub fn margin(self) -> Option<f64> {
        match self {
            SlideFrames::Never => None,
            SlideFrames::WhenItPays => Some(PAYING_SAVING),
            SlideFrames::FewestOperations => Some(0.0),
        }
    }
}

/// A model with some body frames slid along their joint axes.
#[derive(Clone, Debug)]
pub struct FrameSlide {
    /// The same robot in the slid frames.
    pub model: Model,
    /// Per joint, where its body frame's origin moved, in the body frame
    /// (m; zero where the frame stays): along the axis of a revolute joint,
    /// in any direction for a prismatic one.
    pub shifts: Vec<Vector3<f64>>,
}

/// The slides that leave the fewest nonzero offset components, `None` when
/// no frame moves (or the layout is not the ten-parameter one, whose blocks
/// `T` re-expresses).
pub fn frame_slide(model: &Model, layout: ParamLayout) -> Option<FrameSlide> {
    if layout.kind != ParamKind::Ten {
        return None;
    }
    let mut slid = model.clone();
    let mut shifts = Vec::with_capacity(model.dof());
    for i in 0..model.dof() {
        let shift = best_shift(&slid, i);
        if shift != Vector3::zeros() {
            slide_body(&mut slid, i, &shift);
        }
        shifts.push(shift);
    }
    shifts
        .iter()
        .any(|c| *c != Vector3::zeros())
        .then_some(FrameSlide {
            model: slid,
            shifts,
        })
}

impl FrameSlide {
    /// `T θ`: θ given in the model's frames, in the slid ones (body blocks
    /// re-expressed about their new origins; attachment and drive
    /// coordinates unchanged, their frames did not move).
    pub fn theta<T: Real>(&self, layout: ParamLayout, theta: &[T]) -> Vec<T> {
        let mut out = theta.to_vec();
        for (i, c) in self.shifts.iter().enumerate() {
            if *c != Vector3::zeros() {
                let offset = layout.body_offset(i);
                let block: [T; 10] = std::array::from_fn(|k| theta[offset + k]);
                let pose = Translation3::from(-c).into();
                out[offset..offset + 10].copy_from_slice(&transformed(&block, &pose));
            }
        }
        out
    }
}

/// The offsets a shift of body `i`'s frame moves: its joint's origin (in
/// the parent frame), then its children's and attachments' (in its frame).
struct Offsets {
    own: Vector3<f64>,
    /// The parent-frame direction of the joint frame's axes.
    rotation: nalgebra::UnitQuaternion<f64>,
    others: Vec<Vector3<f64>>,
    scale: f64,
}

impl Offsets {
    fn of(model: &Model, i: usize) -> Offsets {
        let joint = &model.joints[i];
        let children = model.joints.iter().filter(|j| j.parent == Some(i));
        let attached = model.attachments.iter().filter(|a| a.body == i);
        let others: Vec<Vector3<f64>> = children
            .map(|j| j.origin.translation.vector)
            .chain(attached.map(|a| a.offset.translation.vector))
            .collect();
        let own = joint.origin.translation.vector;
        let scale = others.iter().map(|v| v.amax()).fold(own.amax(), f64::max);
        Offsets {
            own,
            rotation: joint.origin.rotation,
            others,
            scale: scale.max(f64::MIN_POSITIVE),
        }
    }

    /// Nonzero components after moving the frame by `c` (its frame): in all
    /// the offsets, and in the joint's own origin.
    fn nonzero_after(&self, c: &Vector3<f64>) -> (usize, usize) {
        let scale = self.scale.max(c.amax());
        let count = |v: Vector3<f64>| v.iter().filter(|x| x.abs() > ZERO * scale).count();
        let own = count(self.own + self.rotation * c);
        (
            own + self.others.iter().map(|v| count(v - c)).sum::<usize>(),
            own,
        )
    }

    /// Shifts that zero a component: along a revolute joint's axis `u`,
    /// each slide that cancels one component of one offset; for a
    /// prismatic joint (free in every direction), the shifts that cancel
    /// one offset whole.
    fn candidates(&self, joint: &Joint) -> Vec<Vector3<f64>> {
        match joint.kind {
            JointKind::Revolute => {
                let u = joint.axis.into_inner();
                let moved = std::iter::once((self.own, self.rotation * u))
                    .chain(self.others.iter().map(|v| (*v, -u)));
                moved
                    .flat_map(|(v, d)| {
                        (0..3)
                            .filter(move |&k| d[k].abs() > 1e-9)
                            .map(move |k| u * (-v[k] / d[k]))
                    })
                    .collect()
            }
            JointKind::Prismatic => std::iter::once(-(self.rotation.inverse() * self.own))
                .chain(self.others.iter().copied())
                .collect(),
        }
    }
}

/// Components below this fraction of the offsets' scale are zero (the
/// rounding of a cancelled offset, as `regressor_recursive::snap` does).
const ZERO: f64 = 1e-12;

/// The shift of body `i`'s frame that zeroes the most offset components:
/// among the [`Offsets::candidates`], the one leaving the fewest nonzero
/// (ties: the fewest in the joint's own origin, then the shortest), taken
/// only when strictly better than staying.
fn best_shift(model: &Model, i: usize) -> Vector3<f64> {
    let offsets = Offsets::of(model, i);
    let stay = offsets.nonzero_after(&Vector3::zeros()).0;
    offsets
        .candidates(&model.joints[i])
        .into_iter()
        .filter(|c| c.amax() > ZERO * offsets.scale)
        .map(|c| (offsets.nonzero_after(&c), c))
        .filter(|((total, _), _)| *total < stay)
        .min_by(|(a, c), (b, d)| a.cmp(b).then(c.norm().total_cmp(&d.norm())))
        .map_or(Vector3::zeros(), |(_, c)| c)
}

/// Moves body `i`'s frame origin by `c` (body frame) in `model`.
fn slide_body(model: &mut Model, i: usize, c: &Vector3<f64>) {
    let forward: Isometry3<f64> = Translation3::from(*c).into();
    let back: Isometry3<f64> = Translation3::from(-c).into();
    let s = c.amax();
    let scale = model.joints[i].origin.translation.vector.amax().max(s);
    let joint = &mut model.joints[i];
    joint.origin *= forward;
    clean(&mut joint.origin, scale);
    for child in model.joints.iter_mut().filter(|j| j.parent == Some(i)) {
        let scale = child.origin.translation.vector.amax().max(s);
        child.origin = back * child.origin;
        clean(&mut child.origin, scale);
    }
    for attachment in model.attachments.iter_mut().filter(|a| a.body == i) {
        attachment.offset = back * attachment.offset;
    }
    for frame in model.frames.iter_mut().filter(|f| f.body == Some(i)) {
        frame.offset = back * frame.offset;
    }
    model.bodies[i].inertia = model.bodies[i].inertia.transformed(&back);
}

/// Zeroes the translation components a slide cancelled (left as rounding).
fn clean(pose: &mut Isometry3<f64>, scale: f64) {
    for x in pose.translation.vector.iter_mut() {
        if x.abs() <= ZERO * scale {
            *x = 0.0;
        }
    }
}
