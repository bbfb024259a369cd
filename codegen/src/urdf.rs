//! URDF reader: parses with `urdf-rs`, validates, and builds a [`Model`].
//!
//! Joint order (the rows of every regressor and the entries of `q`): depth
//! first from the root link, the child joints of a link in the order of
//! their names (bytewise), which is the order of Pinocchio, KDL and RBDL
//! (urdfdom keeps child joints in a name-sorted map; measured against
//! Pinocchio 4.1.0). Every parent comes before its children.
//!
//! Revolute, continuous and prismatic joints become moving joints; fixed and
//! locked joints are merged exactly into their parent body (mass, centre of
//! mass, inertia) and recorded. Floating, planar and spherical joints are
//! rejected. `<mimic>` joints are folded into reduced coordinates
//! ([`crate::mimic`]) or read as independent joints ([`crate::MimicMode`]).

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::LoadOptions;
use crate::error::{ModelError, check};
use crate::model::{
    Attachment, Body, Frame, Joint, JointKind, MergedLink, Mimic, Model, RigidInertia, fingerprint,
};

/// Default gravity for URDF input, which carries none: `[0, 0, −9.81]` m/s².
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// Largest URDF text accepted, in bytes (meshes are referenced, not
/// inlined, so real robots stay far below).
pub const MAX_BYTES: usize = 64 << 20;
/// Deepest element nesting accepted (a URDF needs about 5; vendor
/// extensions such as `<gazebo>` plugins a few more).
pub const MAX_DEPTH: usize = 64;
/// Most elements accepted.
pub const MAX_ELEMENTS: usize = 1_000_000;

/// Parses URDF text; `file` names the source in error messages.
///
/// # Errors
/// Text past the size, nesting or element limits, malformed XML or URDF,
/// and every invalid model (see [`ModelError`]).
pub fn from_str(text: &str, file: &str, options: &LoadOptions) -> Result<Model, ModelError> {
    check_limits(text, file)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| {
        ModelError::new(
            file,
            "document",
            format!("not a readable URDF: {e}"),
            "a well-formed <robot> element with <link> and <joint> children",
        )
    })?;
    build(&robot, file, text.as_bytes(), options)
}

/// Checks size, nesting depth and element count with a streaming parser
/// before the document is deserialised (the deserialiser recurses per
/// level, so a deeply nested file would overflow the stack). Malformed XML
/// is left to the URDF reader, which reports it.
fn check_limits(text: &str, file: &str) -> Result<(), ModelError> {
    let limit = |element: String, problem: String, expected: String| {
        Err(ModelError::new(file, element, problem, expected))
    };
    if text.len() > MAX_BYTES {
        return limit(
            "document".into(),
            format!("is {} bytes long", text.len()),
            format!("a URDF of at most {MAX_BYTES} bytes"),
        );
    }
    let mut reader = xml::reader::EventReader::new(text.as_bytes());
    let (mut depth, mut elements) = (0usize, 0usize);
    loop {
        match reader.next() {
            Ok(xml::reader::XmlEvent::StartElement { name, .. }) => {
                depth += 1;
                elements += 1;
                let at = xml::common::Position::position(&reader);
                let here = format!(
                    "element <{}> (line {}, column {})",
                    crate::sanitize::comment(&name.local_name),
                    at.row + 1,
                    at.column + 1
                );
                if depth > MAX_DEPTH {
                    return limit(
                        here,
                        format!("is nested {depth} elements deep"),
                        format!("at most {MAX_DEPTH} levels of nesting"),
                    );
                }
                if elements > MAX_ELEMENTS {
                    return limit(
                        here,
                        format!("is element number {elements}"),
                        format!("at most {MAX_ELEMENTS} elements"),
                    );
                }
            }
            Ok(xml::reader::XmlEvent::EndElement { .. }) => depth = depth.saturating_sub(1),
            Ok(xml::reader::XmlEvent::EndDocument) | Err(_) => return Ok(()),
            Ok(_) => {}
        }
    }
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
    )
}

fn link_inertia(link: &urdf_rs::Link) -> Result<(RigidInertia, Option<String>), String> {
    let inertial = &link.inertial;
    check::finite(&inertial.origin.xyz.0)
        .and(check::finite(&inertial.origin.rpy.0))
        .map_err(|e| format!("<inertial><origin>: {e}"))?;
    check::mass(inertial.mass.value).map_err(|e| format!("<inertial><mass>: {e}"))?;
    let i = &inertial.inertia;
    let tensor = Matrix3::new(
        i.ixx, i.ixy, i.ixz, //
        i.ixy, i.iyy, i.iyz, //
        i.ixz, i.iyz, i.izz,
    );
    let warning = check::inertia(&tensor).map_err(|e| format!("<inertial><inertia>: {e}"))?;
    let local = RigidInertia {
        mass: inertial.mass.value,
        com: Vector3::zeros(),
        inertia_com: tensor,
    };
    Ok((local.transformed(&pose(&inertial.origin)), warning))
}

fn mimic_of(m: &urdf_rs::Mimic) -> Result<Mimic, String> {
    let multiplier = m.multiplier.unwrap_or(1.0);
    let offset = m.offset.unwrap_or(0.0);
    check::finite(&[multiplier, offset])?;
    Ok(Mimic {
        master: m.joint.clone(),
        multiplier,
        offset,
    })
}

/// The direction of a finite vector, normalised without overflow or
/// underflow (`1e308 1e308 0` and `1e-200 0 0` are valid directions):
/// scaled by its largest component first. `None` for the zero vector.
fn unit_axis(a: &Vector3<f64>) -> Option<Unit<Vector3<f64>>> {
    let largest = a.amax();
    if largest == 0.0 {
        return None;
    }
    Some(Unit::new_normalize(a / largest))
}

/// Where a URDF link ended up: on which body, at which offset from its frame.
#[derive(Clone, Copy)]
struct Place {
    body: Option<usize>,
    offset: Isometry3<f64>,
}

fn build(
    robot: &urdf_rs::Robot,
    file: &str,
    source: &[u8],
    options: &LoadOptions,
) -> Result<Model, ModelError> {
    let err = |element: String, problem: String, expected: &str| {
        ModelError::new(file, element, problem, expected)
    };
    if robot.links.is_empty() {
        return Err(err(
            "robot".into(),
            "has no <link>".into(),
            "at least one link",
        ));
    }

    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (k, link) in robot.links.iter().enumerate() {
        if link_index.insert(link.name.as_str(), k).is_some() {
            return Err(err(
                format!("link '{}'", link.name),
                "name used twice".into(),
                "unique link names",
            ));
        }
    }
    let mut joint_names: HashMap<&str, usize> = HashMap::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (k, joint) in robot.joints.iter().enumerate() {
        let here = format!("joint '{}'", joint.name);
        if joint_names.insert(joint.name.as_str(), k).is_some() {
            return Err(err(here, "name used twice".into(), "unique joint names"));
        }
        let Some(&parent) = link_index.get(joint.parent.link.as_str()) else {
            return Err(err(
                here,
                format!("parent link '{}' does not exist", joint.parent.link),
                "the name of a <link> of this robot",
            ));
        };
        let Some(&child) = link_index.get(joint.child.link.as_str()) else {
            return Err(err(
                here,
                format!("child link '{}' does not exist", joint.child.link),
                "the name of a <link> of this robot",
            ));
        };
        if let Some(other) = parent_joint[child] {
            return Err(err(
                here,
                format!(
                    "link '{}' is already the child of joint '{}'",
                    joint.child.link, robot.joints[other].name
                ),
                "each link the child of at most one joint (a tree)",
            ));
        }
        parent_joint[child] = Some(k);
        children[parent].push(k);
    }

    // Siblings in the order of their joint names (bytewise), so that the
    // depth-first walk below numbers joints as urdfdom-based libraries do
    // (Pinocchio, KDL, RBDL keep a link's child joints in a name-sorted map).
    for siblings in &mut children {
        siblings.sort_by(|&a, &b| robot.joints[a].name.cmp(&robot.joints[b].name));
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => {
            return Err(err(
                "robot".into(),
                "every link is the child of a joint, so the joints form a cycle".into(),
                "a tree with exactly one root link",
            ));
        }
        many => {
            let names: Vec<String> = many
                .iter()
                .map(|&l| format!("'{}'", robot.links[l].name))
                .collect();
            return Err(err(
                "robot".into(),
                format!("links {} have no parent joint", names.join(", ")),
                "a single tree: exactly one root link",
            ));
        }
    };

    let gravity = options.gravity.unwrap_or(Vector3::from(DEFAULT_GRAVITY));
    let mut warnings = Vec::new();
    let mut inertias = Vec::with_capacity(robot.links.len());
    for link in &robot.links {
        let (inertia, warning) =
            link_inertia(link).map_err(|e| err(format!("link '{}'", link.name), e, ""))?;
        if let Some(w) = warning {
            warnings.push(format!("link '{}': {w}", link.name));
        }
        inertias.push(inertia);
    }

    let mut places: Vec<Option<Place>> = vec![None; robot.links.len()];
    places[root] = Some(Place {
        body: None,
        offset: Isometry3::identity(),
    });
    let mut joints: Vec<Joint> = Vec::new();
    let mut attachments: Vec<Attachment> = Vec::new();
    let mut bodies: Vec<Body> = Vec::new();
    let mut base = Body {
        name: robot.links[root].name.clone(),
        inertia: inertias[root],
        merged: Vec::new(),
    };
    let mut stack: Vec<usize> = children[root].iter().rev().copied().collect();
    while let Some(k) = stack.pop() {
        let joint = &robot.joints[k];
        let here = format!("joint '{}'", joint.name);
        let parent = link_index[joint.parent.link.as_str()];
        let child = link_index[joint.child.link.as_str()];
        let place = places[parent].expect("parents are placed before their children");
        check::finite(&joint.origin.xyz.0)
            .and(check::finite(&joint.origin.rpy.0))
            .map_err(|e| err(here.clone(), format!("<origin>: {e}"), "finite xyz and rpy"))?;
        let origin = place.offset * pose(&joint.origin);
        let kind = match joint.joint_type {
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                Some(JointKind::Revolute)
            }
            urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
            urdf_rs::JointType::Fixed => None,
            ref other => {
                return Err(err(
                    here,
                    format!("unsupported joint type '{other:?}'",).to_lowercase(),
                    "revolute, continuous, prismatic or fixed (dynreg models fixed-base arms with one-DOF joints)",
                ));
            }
        };
        let mimic = match (&joint.mimic, options.mimic) {
            (Some(m), crate::MimicMode::Fold) if kind.is_some() => {
                Some(mimic_of(m).map_err(|e| {
                    err(
                        here.clone(),
                        format!("<mimic>: {e}"),
                        "a finite multiplier and offset",
                    )
                })?)
            }
            _ => None,
        };
        let axis = match kind {
            Some(_) => {
                let a = Vector3::from(joint.axis.xyz.0);
                check::finite(a.as_slice())
                    .map_err(|e| err(here.clone(), format!("<axis>: {e}"), "finite xyz"))?;
                Some(unit_axis(&a).ok_or_else(|| {
                    err(
                        here.clone(),
                        "<axis xyz> is the zero vector".into(),
                        "a nonzero axis direction (it is normalised)",
                    )
                })?)
            }
            None => None,
        };
        let (viscous, coulomb) = match &joint.dynamics {
            Some(d) => {
                check::finite(&[d.damping, d.friction])
                    .map_err(|e| err(here.clone(), format!("<dynamics>: {e}"), ""))?;
                if d.damping < 0.0 || d.friction < 0.0 {
                    return Err(err(
                        here,
                        format!(
                            "<dynamics> damping {} / friction {} is negative",
                            d.damping, d.friction
                        ),
                        "damping ≥ 0 and friction ≥ 0",
                    ));
                }
                (d.damping, d.friction)
            }
            None => (0.0, 0.0),
        };
        let bounded = joint.joint_type == urdf_rs::JointType::Revolute
            || joint.joint_type == urdf_rs::JointType::Prismatic;
        let (lower, upper) = (joint.limit.lower, joint.limit.upper);
        if bounded && lower > upper {
            warnings.push(format!(
                "joint '{}': <limit lower=\"{lower}\" upper=\"{upper}\"> is inverted (lower > upper); the limits are ignored",
                joint.name
            ));
        }
        let limits = bounded.then_some((lower, upper)).filter(|(lo, hi)| lo < hi);

        match (kind, axis) {
            (Some(kind), Some(axis)) => {
                let index = joints.len();
                joints.push(Joint {
                    name: joint.name.clone(),
                    kind,
                    parent: place.body,
                    origin,
                    axis,
                    rotor_inertia: 0.0,
                    viscous,
                    coulomb,
                    limits,
                    mimic,
                });
                bodies.push(Body {
                    name: joint.child.link.clone(),
                    inertia: inertias[child],
                    merged: Vec::new(),
                });
                places[child] = Some(Place {
                    body: Some(index),
                    offset: Isometry3::identity(),
                });
            }
            _ if place.body.is_some() && options.separate.contains(&joint.child.link) => {
                let body = place.body.expect("checked by the guard");
                attachments.push(Attachment {
                    name: joint.child.link.clone(),
                    body,
                    offset: origin,
                    inertia: inertias[child],
                });
                places[child] = Some(Place {
                    body: place.body,
                    offset: origin,
                });
            }
            _ => {
                let target = match place.body {
                    Some(b) => &mut bodies[b],
                    None => &mut base,
                };
                target.inertia = target
                    .inertia
                    .combined(&inertias[child].transformed(&origin));
                target.merged.push(MergedLink {
                    link: joint.child.link.clone(),
                    via_joint: joint.name.clone(),
                    locked_at: None,
                });
                places[child] = Some(Place {
                    body: place.body,
                    offset: origin,
                });
            }
        }
        stack.extend(children[child].iter().rev().copied());
    }

    if let Some(l) = places.iter().position(Option::is_none) {
        return Err(err(
            format!("link '{}'", robot.links[l].name),
            "is not reachable from the root link: its joints form a cycle".into(),
            "a tree with exactly one root link",
        ));
    }
    for link in &robot.links {
        if link.inertial.mass.value == 0.0 {
            let is_root = link.name == base.name;
            if !is_root {
                warnings.push(format!(
                    "link '{}' has no <inertial> (or zero mass): treated as massless",
                    link.name
                ));
            }
        }
    }
    let frames = robot
        .links
        .iter()
        .zip(&places)
        .map(|(link, place)| {
            let place = place.expect("checked above");
            Frame {
                name: link.name.clone(),
                body: place.body,
                offset: place.offset,
            }
        })
        .collect();
    let options_text = options.fingerprint_text();
    for name in &options.separate {
        if !attachments.iter().any(|a| a.name == *name) {
            return Err(err(
                format!("--separate {name}"),
                "is not a link attached by a fixed joint to a moving body".into(),
                "the name of a link whose parent joint is fixed and not on the base",
            ));
        }
    }
    let model = Model {
        attachments,
        name: if robot.name.is_empty() {
            "robot".into()
        } else {
            robot.name.clone()
        },
        content_hash: fingerprint(&[source, options_text.as_bytes()]),
        gravity,
        joints,
        bodies,
        base,
        frames,
        warnings,
    };
    crate::lock::apply(model, &options.locks, file)
}
