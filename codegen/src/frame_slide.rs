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
//! The generator uses it only inside the functions that take θ, and only
//! where it saves enough operations ([`SlideFrames`], [`crate::symbolic`]):
//! θ still comes in the model's own frames, so nothing a user sees (`Y`,
//! θ, the base parameters and their names) depends on it.

use nalgebra::{Isometry3, Translation3, Vector3};

use crate::Model;
use crate::model::JointKind;
use crate::params::{ParamKind, ParamLayout};
use crate::regrouping::transformed;
use crate::scalar::Real;

/// When the generated functions that take θ may compute in slid frames.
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
    /// builds, where the slid code was never slower.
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
    /// Per joint, the slide `s` along its axis (m; 0 where the frame stays).
    pub slides: Vec<f64>,
}

/// The slides that leave the fewest nonzero offset components, `None` when
/// no frame moves (or the layout is not the ten-parameter one, whose blocks
/// `T` re-expresses).
pub fn frame_slide(model: &Model, layout: ParamLayout) -> Option<FrameSlide> {
    if layout.kind != ParamKind::Ten {
        return None;
    }
    let mut slid = model.clone();
    let mut slides = Vec::with_capacity(model.dof());
    for i in 0..model.dof() {
        let s = match slid.joints[i].kind {
            JointKind::Revolute => best_slide(&slid, i),
            JointKind::Prismatic => 0.0,
        };
        if s != 0.0 {
            slide_body(&mut slid, i, s);
        }
        slides.push(s);
    }
    slides.iter().any(|&s| s != 0.0).then_some(FrameSlide {
        model: slid,
        slides,
    })
}

impl FrameSlide {
    /// `T θ`: θ given in the model's frames, in the slid ones (body blocks
    /// re-expressed about their new origins; attachment and drive
    /// coordinates unchanged, their frames did not move).
    pub fn theta<T: Real>(&self, layout: ParamLayout, theta: &[T]) -> Vec<T> {
        let mut out = theta.to_vec();
        for (i, &s) in self.slides.iter().enumerate() {
            if s != 0.0 {
                let offset = layout.body_offset(i);
                let block: [T; 10] = std::array::from_fn(|k| theta[offset + k]);
                let pose = shift(&self.model, i, -s);
                out[offset..offset + 10].copy_from_slice(&transformed(&block, &pose));
            }
        }
        out
    }
}

/// `Tr(s u)` for joint `i`'s axis `u`.
fn shift(model: &Model, i: usize, s: f64) -> Isometry3<f64> {
    Translation3::from(model.joints[i].axis.into_inner() * s).into()
}

/// The offsets a slide of body `i` moves: each vector with the direction
/// it moves in per unit slide; the joint's own origin first.
fn moved_offsets(model: &Model, i: usize) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    let joint = &model.joints[i];
    let u = joint.axis.into_inner();
    let mut offsets = vec![(joint.origin.translation.vector, joint.origin.rotation * u)];
    let children = model.joints.iter().filter(|j| j.parent == Some(i));
    offsets.extend(children.map(|j| (j.origin.translation.vector, -u)));
    let attached = model.attachments.iter().filter(|a| a.body == i);
    offsets.extend(attached.map(|a| (a.offset.translation.vector, -u)));
    offsets
}

/// Components below this fraction of the offsets' scale are zero (the
/// rounding of a cancelled offset, as `regressor_recursive::snap` does).
const ZERO: f64 = 1e-12;

/// Nonzero components of the moved offsets after a slide `s`: in all of
/// them, and in the joint's own origin.
fn nonzero_after(offsets: &[(Vector3<f64>, Vector3<f64>)], s: f64, scale: f64) -> (usize, usize) {
    let count = |(v, d): &(Vector3<f64>, Vector3<f64>)| {
        (v + d * s)
            .iter()
            .filter(|x| x.abs() > ZERO * scale)
            .count()
    };
    let own = offsets.first().map_or(0, count);
    (offsets.iter().map(count).sum(), own)
}

/// The slide of body `i` that zeroes the most offset components: among the
/// slides that zero one component, the one leaving the fewest nonzero
/// (ties: the fewest in the joint's own origin, then the shortest), taken
/// only when strictly better than staying.
fn best_slide(model: &Model, i: usize) -> f64 {
    let offsets = moved_offsets(model, i);
    let scale = offsets
        .iter()
        .map(|(v, _)| v.amax())
        .fold(f64::MIN_POSITIVE, f64::max);
    let candidates = offsets.iter().flat_map(|(v, d)| {
        (0..3)
            .filter(|&c| d[c].abs() > 1e-9)
            .map(move |c| -v[c] / d[c])
    });
    let stay = nonzero_after(&offsets, 0.0, scale).0;
    candidates
        .filter(|s| s.abs() > ZERO * scale)
        .map(|s| (nonzero_after(&offsets, s, scale.max(s.abs())), s))
        .filter(|((total, _), _)| *total < stay)
        .min_by(|(a, s), (b, t)| a.cmp(b).then(s.abs().total_cmp(&t.abs())))
        .map_or(0.0, |(_, s)| s)
}

/// Slides body `i`'s frame by `s` along its axis in `model`.
fn slide_body(model: &mut Model, i: usize, s: f64) {
    let (forward, back) = (shift(model, i, s), shift(model, i, -s));
    let scale = model.joints[i]
        .origin
        .translation
        .vector
        .amax()
        .max(s.abs());
    let joint = &mut model.joints[i];
    joint.origin *= forward;
    clean(&mut joint.origin, scale);
    for child in model.joints.iter_mut().filter(|j| j.parent == Some(i)) {
        let scale = child.origin.translation.vector.amax().max(s.abs());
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
