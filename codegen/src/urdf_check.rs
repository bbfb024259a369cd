//! The structure of a URDF's links and joints, checked element by element
//! during the streaming pass of [`crate::urdf`], so that a missing or
//! malformed attribute is reported with its element, line and column (the
//! `urdf-rs` deserialiser names neither). The rules are the ones `urdf-rs`
//! enforces, plus one it does not: a vector attribute must hold exactly
//! three numbers (`urdf-rs` drops the tokens that are not numbers, so
//! `xyz="1 x 2 3"` would silently read as `1 2 3`).

/// What an attribute must hold.
#[derive(Clone, Copy)]
enum Kind {
    /// Any text (a name).
    Text,
    /// One number.
    Number,
    /// Three numbers separated by whitespace.
    Vector3,
    /// A URDF joint type.
    JointType,
}

/// `(element path from <robot>, attribute, kind, required)`.
const ATTRIBUTES: &[(&[&str], &str, Kind, bool)] = &[
    (&["robot", "link"], "name", Kind::Text, true),
    (&["robot", "joint"], "name", Kind::Text, true),
    (&["robot", "joint"], "type", Kind::JointType, true),
    (&["robot", "joint", "origin"], "xyz", Kind::Vector3, false),
    (&["robot", "joint", "origin"], "rpy", Kind::Vector3, false),
    (&["robot", "joint", "parent"], "link", Kind::Text, true),
    (&["robot", "joint", "child"], "link", Kind::Text, true),
    (&["robot", "joint", "axis"], "xyz", Kind::Vector3, true),
    (&["robot", "joint", "limit"], "lower", Kind::Number, false),
    (&["robot", "joint", "limit"], "upper", Kind::Number, false),
    (&["robot", "joint", "limit"], "effort", Kind::Number, false),
    (&["robot", "joint", "limit"], "velocity", Kind::Number, true),
    (
        &["robot", "joint", "dynamics"],
        "damping",
        Kind::Number,
        false,
    ),
    (
        &["robot", "joint", "dynamics"],
        "friction",
        Kind::Number,
        false,
    ),
    (&["robot", "joint", "mimic"], "joint", Kind::Text, true),
    (
        &["robot", "joint", "mimic"],
        "multiplier",
        Kind::Number,
        false,
    ),
    (&["robot", "joint", "mimic"], "offset", Kind::Number, false),
    (
        &["robot", "link", "inertial", "origin"],
        "xyz",
        Kind::Vector3,
        false,
    ),
    (
        &["robot", "link", "inertial", "origin"],
        "rpy",
        Kind::Vector3,
        false,
    ),
    (
        &["robot", "link", "inertial", "mass"],
        "value",
        Kind::Number,
        true,
    ),
    (
        &["robot", "link", "inertial", "inertia"],
        "ixx",
        Kind::Number,
        true,
    ),
    (
        &["robot", "link", "inertial", "inertia"],
        "ixy",
        Kind::Number,
        true,
    ),
    (
        &["robot", "link", "inertial", "inertia"],
        "ixz",
        Kind::Number,
        true,
    ),
    (
        &["robot", "link", "inertial", "inertia"],
        "iyy",
        Kind::Number,
        true,
    ),
    (
        &["robot", "link", "inertial", "inertia"],
        "iyz",
        Kind::Number,
        true,
    ),
    (
        &["robot", "link", "inertial", "inertia"],
        "izz",
        Kind::Number,
        true,
    ),
];

/// `(element path, children it holds at most once, children it must hold)`.
const CHILDREN: &[(&[&str], &[&str], &[&str])] = &[
    (
        &["robot", "joint"],
        &[
            "origin",
            "parent",
            "child",
            "axis",
            "limit",
            "calibration",
            "dynamics",
            "mimic",
            "safety_controller",
        ],
        &["parent", "child"],
    ),
    (&["robot", "link"], &["inertial"], &[]),
    (
        &["robot", "link", "inertial"],
        &["origin", "mass", "inertia"],
        &["mass", "inertia"],
    ),
];

const JOINT_TYPES: &[&str] = &[
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// A rule broken: the problem and what would be accepted.
pub struct Violation {
    /// What is wrong, for instance `has no velocity attribute`.
    pub problem: String,
    /// What would be accepted.
    pub expected: String,
}

fn violation(problem: String, expected: impl Into<String>) -> Violation {
    Violation {
        problem,
        expected: expected.into(),
    }
}

fn check_value(attribute: &str, value: &str, kind: Kind) -> Result<(), Violation> {
    let shown = crate::sanitize::comment(value);
    if value.contains("$(") || value.contains("${") {
        return Err(violation(
            format!("{attribute}=\"{shown}\" is an unexpanded xacro expression"),
            "a URDF: run xacro on the .xacro file first",
        ));
    }
    match kind {
        Kind::Text => Ok(()),
        Kind::Number if value.trim().parse::<f64>().is_ok() => Ok(()),
        Kind::Number => Err(violation(
            format!("{attribute}=\"{shown}\" is not a number"),
            format!("{attribute} as one number"),
        )),
        Kind::Vector3 => {
            let tokens: Vec<&str> = value.split_whitespace().collect();
            if tokens.len() == 3 && tokens.iter().all(|t| t.parse::<f64>().is_ok()) {
                return Ok(());
            }
            Err(violation(
                format!("{attribute}=\"{shown}\" is not three numbers"),
                format!("{attribute} as three numbers separated by spaces"),
            ))
        }
        Kind::JointType if JOINT_TYPES.contains(&value) => Ok(()),
        Kind::JointType => Err(violation(
            format!("type=\"{shown}\" is not a URDF joint type"),
            JOINT_TYPES.join(", "),
        )),
    }
}

/// The attribute rules of the element at `path`, given its attributes as
/// `(name, value)`.
pub fn attributes<'a>(
    path: &[String],
    attributes: impl Iterator<Item = (&'a str, &'a str)> + Clone,
) -> Result<(), Violation> {
    for &(rule_path, name, kind, required) in ATTRIBUTES {
        if !same_path(path, rule_path) {
            continue;
        }
        match attributes.clone().find(|(n, _)| *n == name) {
            Some((_, value)) => check_value(name, value, kind)?,
            None if required => {
                return Err(violation(
                    format!("has no {name} attribute"),
                    format!("<{} {name}=\"…\">", rule_path[rule_path.len() - 1]),
                ));
            }
            None => {}
        }
    }
    Ok(())
}

/// The child rules of the element at `path`, given the names of its child
/// elements.
pub fn children(path: &[String], children: &[String]) -> Result<(), Violation> {
    for &(rule_path, once, required) in CHILDREN {
        if !same_path(path, rule_path) {
            continue;
        }
        for name in once {
            if children.iter().filter(|c| c == name).count() > 1 {
                return Err(violation(
                    format!("has more than one <{name}>"),
                    format!("at most one <{name}>"),
                ));
            }
        }
        if let Some(missing) = required.iter().find(|r| !children.iter().any(|c| c == *r)) {
            return Err(violation(
                format!("has no <{missing}>"),
                format!("a <{missing}> element"),
            ));
        }
    }
    Ok(())
}

fn same_path(path: &[String], rule: &[&str]) -> bool {
    path.len() == rule.len() && path.iter().zip(rule).all(|(a, b)| a == b)
}
