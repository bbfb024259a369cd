//! Denavit–Hartenberg tables in TOML (thesis Table 2.1 style).
//!
//! ```toml
//! name = "puma560"
//! convention = "modified"        # Craig: RotX(α_{i−1}) TransX(a_{i−1}) RotZ(θ_i) TransZ(d_i)
//!                                # or "standard": RotZ(θ_i) TransZ(d_i) TransX(a_i) RotX(α_i)
//! angle_unit = "deg"             # "deg" or "rad": applies to alpha, theta and limits
//! products_of_inertia = "tensor" # "tensor": off-diagonals are tensor entries (URDF ixy)
//!                                # "positive": the thesis's Ixy = −ixy [A.9]
//! gravity = [0.0, 0.0, -9.81]    # base frame, m/s² (optional, this default)
//!
//! [[link]]
//! name = "shoulder"    # optional; the joint is named "<name>_joint"
//! type = "revolute"    # or "prismatic" (optional, revolute)
//! alpha = -90.0
//! a = 0.0
//! d = 0.234            # for a prismatic joint, the offset added to q
//! theta = 0.0          # for a revolute joint, the offset added to q (optional)
//! mass = 16.8
//! com = [0.068, 0.006, -0.016]                  # in the link's DH frame
//! inertia = [0.130, 0.524, 0.539, 0.0, 0.0, 0.0] # about the COM: ixx iyy izz ixy ixz iyz
//! rotor_inertia = 4.71  # optional, per joint
//! viscous = 0.0         # optional
//! coulomb = 0.0         # optional
//! limits = [-216.0, 35.0] # optional, angle_unit (metres for prismatic)
//!
//! [payload]            # optional, rigidly attached to the last link
//! mass = 1.0
//! com = [0.0, 0.0, 0.1]                       # in the payload frame
//! inertia = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]    # about the COM, payload axes
//! origin_xyz = [0.0, 0.0, 0.0]  # payload frame in the last link's DH frame (optional)
//! origin_rpy = [0.0, 0.0, 0.0]  # angle_unit (optional)
//! separate = false     # true: its own parameter block (the thesis's link n+1)
//! ```
//!
//! Inertial data are given in the DH frame of the link. With the modified
//! convention that frame is the body frame. With the standard convention the
//! body frame is frame `i−1` moved by `RotZ(θ_i) TransZ(d_i)` (the joint
//! frame, where `z` is the joint axis), and the data are transformed into it.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use toml::Spanned;

use crate::LoadOptions;
use crate::error::{ModelError, check};
use crate::model::{
    Attachment, Body, Frame, Joint, JointKind, MergedLink, Model, RigidInertia, fingerprint,
};
use crate::urdf::DEFAULT_GRAVITY;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DhFile {
    name: String,
    convention: Spanned<String>,
    angle_unit: Spanned<String>,
    products_of_inertia: Spanned<String>,
    #[serde(default)]
    gravity: Option<Spanned<[f64; 3]>>,
    link: Vec<Spanned<DhLink>>,
    #[serde(default)]
    payload: Option<Spanned<DhBody>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DhLink {
    #[serde(default)]
    name: Option<String>,
    #[serde(default, rename = "type")]
    kind: Option<String>,
    alpha: f64,
    a: f64,
    d: f64,
    #[serde(default)]
    theta: f64,
    #[serde(default)]
    mass: f64,
    #[serde(default)]
    com: [f64; 3],
    #[serde(default)]
    inertia: [f64; 6],
    #[serde(default)]
    rotor_inertia: f64,
    #[serde(default)]
    viscous: f64,
    #[serde(default)]
    coulomb: f64,
    #[serde(default)]
    limits: Option<[f64; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DhBody {
    mass: f64,
    #[serde(default)]
    com: [f64; 3],
    #[serde(default)]
    inertia: [f64; 6],
    /// The payload frame in the last link's DH frame: translation…
    #[serde(default)]
    origin_xyz: [f64; 3],
    /// …and roll-pitch-yaw (angle_unit).
    #[serde(default)]
    origin_rpy: [f64; 3],
    /// Keep the payload as a parameter block of its own (the thesis's link
    /// n+1) instead of merging it into the last link.
    #[serde(default)]
    separate: bool,
}

/// 1-based line of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

fn rot_x(a: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), a),
    )
}
fn rot_z(a: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a),
    )
}
fn trans_x(a: f64) -> Isometry3<f64> {
    Isometry3::translation(a, 0.0, 0.0)
}
fn trans_z(d: f64) -> Isometry3<f64> {
    Isometry3::translation(0.0, 0.0, d)
}

/// Parses a DH table; `file` names the source in error messages.
pub fn from_str(text: &str, file: &str, options: &LoadOptions) -> Result<Model, ModelError> {
    let parsed: DhFile = toml::from_str(text).map_err(|e| {
        let line = e.span().map(|s| format!(" (line {})", line_of(text, s.start)));
        ModelError::new(
            file,
            format!("TOML{}", line.unwrap_or_default()),
            e.message().to_string(),
            "a DH table as documented in dynreg_codegen::dh (keys name, convention, angle_unit, products_of_inertia, gravity, [[link]], [payload])",
        )
    })?;
    let at = |key: &str, span: std::ops::Range<usize>| {
        format!("key {key} (line {})", line_of(text, span.start))
    };
    let err = |element: String, problem: String, expected: &str| {
        ModelError::new(file, element, problem, expected)
    };

    let standard = match parsed.convention.get_ref().as_str() {
        "modified" => false,
        "standard" => true,
        other => {
            return Err(err(
                at("convention", parsed.convention.span()),
                format!("unknown DH convention '{other}'"),
                "\"modified\" (Craig) or \"standard\"",
            ));
        }
    };
    let angle_scale = match parsed.angle_unit.get_ref().as_str() {
        "deg" => std::f64::consts::PI / 180.0,
        "rad" => 1.0,
        other => {
            return Err(err(
                at("angle_unit", parsed.angle_unit.span()),
                format!("unknown angle unit '{other}'"),
                "\"deg\" or \"rad\"",
            ));
        }
    };
    let product_sign = match parsed.products_of_inertia.get_ref().as_str() {
        "tensor" => 1.0,
        "positive" => -1.0,
        other => {
            return Err(err(
                at("products_of_inertia", parsed.products_of_inertia.span()),
                format!("unknown sign convention '{other}'"),
                "\"tensor\" (off-diagonals are tensor entries, as URDF) or \"positive\" (the thesis's Ixy = −ixy)",
            ));
        }
    };
    let gravity = match (&options.gravity, &parsed.gravity) {
        (Some(g), _) => *g,
        (None, Some(g)) => {
            check::finite(g.get_ref())
                .map_err(|e| err(at("gravity", g.span()), e, "three finite numbers"))?;
            Vector3::from(*g.get_ref())
        }
        (None, None) => Vector3::from(DEFAULT_GRAVITY),
    };
    if parsed.link.is_empty() {
        return Err(err(
            "key link".into(),
            "the table has no [[link]]".into(),
            "at least one [[link]] table",
        ));
    }

    let inertia_of = |mass: f64, com: [f64; 3], i: [f64; 6], element: &str| {
        check::mass(mass).map_err(|e| err(format!("{element}.mass"), e, "a mass ≥ 0 in kg"))?;
        check::finite(&com)
            .map_err(|e| err(format!("{element}.com"), e, "three finite numbers"))?;
        let [ixx, iyy, izz, ixy, ixz, iyz] = i;
        let (ixy, ixz, iyz) = (product_sign * ixy, product_sign * ixz, product_sign * iyz);
        let tensor = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let warning = check::inertia(&tensor).map_err(|e| {
            err(
                format!("{element}.inertia"),
                e,
                "[ixx, iyy, izz, ixy, ixz, iyz] of a positive semi-definite tensor",
            )
        })?;
        Ok((
            RigidInertia {
                mass,
                com: Vector3::from(com),
                inertia_com: tensor,
            },
            warning.map(|w| format!("{element}: {w}")),
        ))
    };

    let mut warnings = Vec::new();
    let mut joints = Vec::new();
    let mut bodies = Vec::new();
    let mut frames = vec![Frame {
        name: "frame0".into(),
        body: None,
        offset: Isometry3::identity(),
    }];
    // Standard DH: the fixed part after the joint motion of the previous link.
    let mut previous_post = Isometry3::identity();
    let mut names = std::collections::HashSet::new();
    for (i, spanned) in parsed.link.iter().enumerate() {
        let line = line_of(text, spanned.span().start);
        let element = format!("link[{i}] (line {line})");
        let link = spanned.get_ref();
        check::finite(&[
            link.alpha,
            link.a,
            link.d,
            link.theta,
            link.rotor_inertia,
            link.viscous,
            link.coulomb,
        ])
        .map_err(|e| {
            err(
                element.clone(),
                e,
                "finite alpha, a, d, theta and drive terms",
            )
        })?;
        if link.rotor_inertia < 0.0 || link.viscous < 0.0 || link.coulomb < 0.0 {
            return Err(err(
                element,
                "negative rotor_inertia, viscous or coulomb".into(),
                "values ≥ 0",
            ));
        }
        let kind = match link.kind.as_deref() {
            None | Some("revolute") => JointKind::Revolute,
            Some("prismatic") => JointKind::Prismatic,
            Some(other) => {
                return Err(err(
                    format!("{element}.type"),
                    format!("unknown joint type '{other}'"),
                    "\"revolute\" or \"prismatic\"",
                ));
            }
        };
        let link_name = link
            .name
            .clone()
            .unwrap_or_else(|| format!("link{}", i + 1));
        if !names.insert(link_name.clone()) {
            return Err(err(
                format!("{element}.name"),
                format!("name '{link_name}' used twice"),
                "unique link names",
            ));
        }
        let alpha = link.alpha * angle_scale;
        let theta = link.theta * angle_scale;
        let (origin, post) = if standard {
            (
                previous_post * rot_z(theta) * trans_z(link.d),
                trans_x(link.a) * rot_x(alpha),
            )
        } else {
            (
                rot_x(alpha) * trans_x(link.a) * rot_z(theta) * trans_z(link.d),
                Isometry3::identity(),
            )
        };
        previous_post = post;
        let (inertia, warning) = inertia_of(link.mass, link.com, link.inertia, &element)?;
        warnings.extend(warning);
        let limits = match link.limits {
            Some([lo, hi]) => {
                let scale = if kind == JointKind::Revolute {
                    angle_scale
                } else {
                    1.0
                };
                check::finite(&[lo, hi])
                    .map_err(|e| err(format!("{element}.limits"), e, "[lower, upper]"))?;
                if lo > hi {
                    return Err(err(
                        format!("{element}.limits"),
                        format!("lower limit {lo} above upper limit {hi}"),
                        "[lower, upper] with lower ≤ upper",
                    ));
                }
                Some((lo * scale, hi * scale))
            }
            None => None,
        };
        joints.push(Joint {
            name: format!("{link_name}_joint"),
            kind,
            parent: i.checked_sub(1),
            origin,
            axis: Vector3::z_axis(),
            rotor_inertia: link.rotor_inertia,
            viscous: link.viscous,
            coulomb: link.coulomb,
            limits,
            mimic: None,
        });
        bodies.push(Body {
            name: link_name.clone(),
            inertia: inertia.transformed(&post),
            merged: Vec::new(),
        });
        frames.push(Frame {
            name: link_name,
            body: Some(i),
            offset: post,
        });
        frames.push(Frame {
            name: format!("frame{}", i + 1),
            body: Some(i),
            offset: post,
        });
    }
    let last = bodies.len() - 1;
    let mut attachments = Vec::new();
    if let Some(payload) = &parsed.payload {
        let element = format!("payload (line {})", line_of(text, payload.span().start));
        let p = payload.get_ref();
        let (inertia, warning) = inertia_of(p.mass, p.com, p.inertia, &element)?;
        warnings.extend(warning);
        check::finite(&p.origin_xyz)
            .and(check::finite(&p.origin_rpy))
            .map_err(|e| {
                err(
                    format!("{element}.origin"),
                    e,
                    "finite origin_xyz and origin_rpy",
                )
            })?;
        let [r, pi, y] = p.origin_rpy.map(|a| a * angle_scale);
        let frame = previous_post
            * Isometry3::from_parts(
                Translation3::from(Vector3::from(p.origin_xyz)),
                UnitQuaternion::from_euler_angles(r, pi, y),
            );
        if p.separate {
            attachments.push(Attachment {
                name: "payload".into(),
                body: last,
                offset: frame,
                inertia,
            });
        } else {
            let body = &mut bodies[last];
            body.inertia = body.inertia.combined(&inertia.transformed(&frame));
            body.merged.push(MergedLink {
                link: "payload".into(),
                via_joint: "payload attachment".into(),
                locked_at: None,
            });
        }
        frames.push(Frame {
            name: "payload".into(),
            body: Some(last),
            offset: frame,
        });
    }
    let model = Model {
        attachments,
        name: parsed.name,
        content_hash: fingerprint(&[text.as_bytes(), options.fingerprint_text().as_bytes()]),
        gravity,
        joints,
        bodies,
        base: Body {
            name: "base".into(),
            inertia: RigidInertia::zero(),
            merged: Vec::new(),
        },
        frames,
        warnings,
    };
    crate::lock::apply(model, &options.locks, file)
}
