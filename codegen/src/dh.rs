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
//!
//! [tool]               # optional: the tool frame "tool" of the task-space
//! origin_xyz = [0.0, 0.0, 0.1]  # functions, in the last link's DH frame
//! origin_rpy = [0.0, 0.0, 0.0]  # angle_unit (default: the last frame itself)
//! ```
//!
//! Inertial data are given in the DH frame of the link. With the modified
//! convention that frame is the body frame. With the standard convention the
//! body frame is frame `i−1` moved by `RotZ(θ_i) TransZ(d_i)` (the joint
//! frame, where `z` is the joint axis), and the data are transformed into it.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use toml::Spanned;

use crate::error::{ModelError, check};
use crate::load::LoadOptions;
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
    #[serde(default)]
    tool: Option<Spanned<DhTool>>,
}

/// The tool frame in the last link's frame (default: that frame itself).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DhTool {
    #[serde(default)]
    origin_xyz: [f64; 3],
    /// Roll-pitch-yaw (angle_unit).
    #[serde(default)]
    origin_rpy: [f64; 3],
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

/// The table-wide conventions, checked.
struct Conventions {
    standard: bool,
    /// Radians per angle unit.
    angle_scale: f64,
    /// `+1` for tensor products of inertia, `−1` for the thesis's positive ones.
    product_sign: f64,
}

/// The reader's context: the source text (for line numbers) and file name.
struct Source<'a> {
    text: &'a str,
    file: &'a str,
}

impl Source<'_> {
    fn err(&self, element: String, problem: String, expected: &str) -> ModelError {
        ModelError::new(self.file, element, problem, expected)
    }

    fn at(&self, key: &str, span: std::ops::Range<usize>) -> String {
        format!("key {key} (line {})", line_of(self.text, span.start))
    }

    fn parse(&self) -> Result<DhFile, ModelError> {
        toml::from_str(self.text).map_err(|e| {
            let line = e.span().map(|s| format!(" (line {})", line_of(self.text, s.start)));
            ModelError::new(
                self.file,
                format!("TOML{}", line.unwrap_or_default()),
                e.message().to_string(),
                "a DH table as documented in dynreg_codegen::dh (keys name, convention, angle_unit, products_of_inertia, gravity, [[link]], [payload], [tool])",
            )
        })
    }

    fn conventions(&self, parsed: &DhFile) -> Result<Conventions, ModelError> {
        let choose = |key: &str,
                      what: &str,
                      value: &Spanned<String>,
                      table: &[(&str, f64)],
                      expected: &str| {
            table
                .iter()
                .find(|(name, _)| *name == value.get_ref())
                .map(|(_, x)| *x)
                .ok_or_else(|| {
                    self.err(
                        self.at(key, value.span()),
                        format!("unknown {what} '{}'", value.get_ref()),
                        expected,
                    )
                })
        };
        let standard = choose(
            "convention",
            "DH convention",
            &parsed.convention,
            &[("modified", 0.0), ("standard", 1.0)],
            "\"modified\" (Craig) or \"standard\"",
        )? == 1.0;
        let angle_scale = choose(
            "angle_unit",
            "angle unit",
            &parsed.angle_unit,
            &[("deg", std::f64::consts::PI / 180.0), ("rad", 1.0)],
            "\"deg\" or \"rad\"",
        )?;
        let product_sign = choose(
            "products_of_inertia",
            "sign convention",
            &parsed.products_of_inertia,
            &[("tensor", 1.0), ("positive", -1.0)],
            "\"tensor\" (off-diagonals are tensor entries, as URDF) or \"positive\" (the thesis's Ixy = −ixy)",
        )?;
        Ok(Conventions {
            standard,
            angle_scale,
            product_sign,
        })
    }

    fn gravity(&self, parsed: &DhFile, options: &LoadOptions) -> Result<Vector3<f64>, ModelError> {
        match (&options.gravity, &parsed.gravity) {
            (Some(g), _) => Ok(*g),
            (None, Some(g)) => {
                check::finite(g.get_ref()).map_err(|e| {
                    self.err(self.at("gravity", g.span()), e, "three finite numbers")
                })?;
                Ok(Vector3::from(*g.get_ref()))
            }
            (None, None) => Ok(Vector3::from(DEFAULT_GRAVITY)),
        }
    }

    /// Mass, COM and inertia about the COM (in the DH frame), with a
    /// triangle-inequality warning.
    fn inertia(
        &self,
        conv: &Conventions,
        (mass, com, i): (f64, [f64; 3], [f64; 6]),
        element: &str,
    ) -> Result<(RigidInertia, Option<String>), ModelError> {
        check::mass(mass)
            .map_err(|e| self.err(format!("{element}.mass"), e, "a mass ≥ 0 in kg"))?;
        check::finite(&com)
            .map_err(|e| self.err(format!("{element}.com"), e, "three finite numbers"))?;
        let [ixx, iyy, izz, ixy, ixz, iyz] = i;
        let sign = conv.product_sign;
        let (ixy, ixz, iyz) = (sign * ixy, sign * ixz, sign * iyz);
        let tensor = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let warning = check::inertia(&tensor, 0.0).map_err(|e| {
            self.err(
                format!("{element}.inertia"),
                e,
                "[ixx, iyy, izz, ixy, ixz, iyz] of a positive semi-definite tensor",
            )
        })?;
        let inertia = RigidInertia {
            mass,
            com: Vector3::from(com),
            inertia_com: tensor,
        };
        Ok((inertia, warning.map(|w| format!("{element}: {w}"))))
    }

    fn joint_kind(&self, link: &DhLink, element: &str) -> Result<JointKind, ModelError> {
        match link.kind.as_deref() {
            None | Some("revolute") => Ok(JointKind::Revolute),
            Some("prismatic") => Ok(JointKind::Prismatic),
            Some(other) => Err(self.err(
                format!("{element}.type"),
                format!("unknown joint type '{other}'"),
                "\"revolute\" or \"prismatic\"",
            )),
        }
    }

    fn drive_terms(&self, link: &DhLink, element: &str) -> Result<(), ModelError> {
        let values = [
            link.alpha,
            link.a,
            link.d,
            link.theta,
            link.rotor_inertia,
            link.viscous,
            link.coulomb,
        ];
        check::finite(&values).map_err(|e| {
            self.err(
                element.to_string(),
                e,
                "finite alpha, a, d, theta and drive terms",
            )
        })?;
        if link.rotor_inertia < 0.0 || link.viscous < 0.0 || link.coulomb < 0.0 {
            return Err(self.err(
                element.to_string(),
                "negative rotor_inertia, viscous or coulomb".into(),
                "values ≥ 0",
            ));
        }
        Ok(())
    }

    fn limits(
        &self,
        link: &DhLink,
        kind: JointKind,
        conv: &Conventions,
        element: &str,
    ) -> Result<Option<(f64, f64)>, ModelError> {
        let Some([lo, hi]) = link.limits else {
            return Ok(None);
        };
        let scale = if kind == JointKind::Revolute {
            conv.angle_scale
        } else {
            1.0
        };
        check::finite(&[lo, hi])
            .map_err(|e| self.err(format!("{element}.limits"), e, "[lower, upper]"))?;
        if lo > hi {
            return Err(self.err(
                format!("{element}.limits"),
                format!("lower limit {lo} above upper limit {hi}"),
                "[lower, upper] with lower ≤ upper",
            ));
        }
        Ok(Some((lo * scale, hi * scale)))
    }
}

/// One row's placement: the joint origin in the previous body frame and the
/// fixed part after the joint motion (standard DH: `TransX(a) RotX(α)`).
fn placement(
    link: &DhLink,
    conv: &Conventions,
    previous_post: Isometry3<f64>,
) -> (Isometry3<f64>, Isometry3<f64>) {
    let alpha = link.alpha * conv.angle_scale;
    let theta = link.theta * conv.angle_scale;
    if conv.standard {
        (
            previous_post * rot_z(theta) * trans_z(link.d),
            trans_x(link.a) * rot_x(alpha),
        )
    } else {
        (
            rot_x(alpha) * trans_x(link.a) * rot_z(theta) * trans_z(link.d),
            Isometry3::identity(),
        )
    }
}

/// What the rows of the table become.
#[derive(Default)]
struct Chain {
    joints: Vec<Joint>,
    bodies: Vec<Body>,
    frames: Vec<Frame>,
    attachments: Vec<Attachment>,
    warnings: Vec<String>,
    /// Standard DH: the fixed part after the last joint's motion.
    last_post: Isometry3<f64>,
}

impl Source<'_> {
    fn chain(&self, parsed: &DhFile, conv: &Conventions) -> Result<Chain, ModelError> {
        if parsed.link.is_empty() {
            return Err(self.err(
                "key link".into(),
                "the table has no [[link]]".into(),
                "at least one [[link]] table",
            ));
        }
        let mut chain = Chain {
            frames: vec![Frame {
                name: "frame0".into(),
                body: None,
                offset: Isometry3::identity(),
            }],
            last_post: Isometry3::identity(),
            ..Chain::default()
        };
        let mut names = std::collections::HashSet::new();
        for (i, spanned) in parsed.link.iter().enumerate() {
            self.push_link(&mut chain, i, spanned, conv, &mut names)?;
        }
        Ok(chain)
    }

    /// Link `i` of the table appended to `chain`: its joint (on the
    /// previous link), its body and its two frame names.
    fn push_link(
        &self,
        chain: &mut Chain,
        i: usize,
        spanned: &Spanned<DhLink>,
        conv: &Conventions,
        names: &mut std::collections::HashSet<String>,
    ) -> Result<(), ModelError> {
        let element = format!(
            "link[{i}] (line {})",
            line_of(self.text, spanned.span().start)
        );
        let link = spanned.get_ref();
        self.drive_terms(link, &element)?;
        let kind = self.joint_kind(link, &element)?;
        let link_name = link
            .name
            .clone()
            .unwrap_or_else(|| format!("link{}", i + 1));
        if !names.insert(link_name.clone()) {
            return Err(self.err(
                format!("{element}.name"),
                format!("name '{link_name}' used twice"),
                "unique link names",
            ));
        }
        let (origin, post) = placement(link, conv, chain.last_post);
        chain.last_post = post;
        let (inertia, warning) =
            self.inertia(conv, (link.mass, link.com, link.inertia), &element)?;
        chain.warnings.extend(warning);
        chain.joints.push(Joint {
            name: format!("{link_name}_joint"),
            kind,
            parent: i.checked_sub(1),
            origin,
            axis: Vector3::z_axis(),
            rotor_inertia: link.rotor_inertia,
            viscous: link.viscous,
            coulomb: link.coulomb,
            limits: self.limits(link, kind, conv, &element)?,
            mimic: None,
        });
        chain.bodies.push(Body {
            name: link_name.clone(),
            inertia: inertia.transformed(&post),
            merged: Vec::new(),
        });
        for name in [link_name, format!("frame{}", i + 1)] {
            chain.frames.push(Frame {
                name,
                body: Some(i),
                offset: post,
            });
        }
        Ok(())
    }

    /// The `[payload]`: merged into the last body, or kept as its own
    /// parameter block (`separate = true`).
    fn payload(
        &self,
        payload: &Spanned<DhBody>,
        conv: &Conventions,
        chain: &mut Chain,
    ) -> Result<(), ModelError> {
        let element = format!(
            "payload (line {})",
            line_of(self.text, payload.span().start)
        );
        let p = payload.get_ref();
        let (inertia, warning) = self.inertia(conv, (p.mass, p.com, p.inertia), &element)?;
        chain.warnings.extend(warning);
        check::finite(&p.origin_xyz)
            .and(check::finite(&p.origin_rpy))
            .map_err(|e| {
                self.err(
                    format!("{element}.origin"),
                    e,
                    "finite origin_xyz and origin_rpy",
                )
            })?;
        let [r, pi, y] = p.origin_rpy.map(|a| a * conv.angle_scale);
        let frame = chain.last_post
            * Isometry3::from_parts(
                Translation3::from(Vector3::from(p.origin_xyz)),
                UnitQuaternion::from_euler_angles(r, pi, y),
            );
        let last = chain.bodies.len() - 1;
        if p.separate {
            chain.attachments.push(Attachment {
                name: "payload".into(),
                body: last,
                offset: frame,
                inertia,
            });
        } else {
            let body = &mut chain.bodies[last];
            body.inertia = body.inertia.combined(&inertia.transformed(&frame));
            body.merged.push(MergedLink {
                link: "payload".into(),
                via_joint: "payload attachment".into(),
                locked_at: None,
            });
        }
        chain.frames.push(Frame {
            name: "payload".into(),
            body: Some(last),
            offset: frame,
        });
        Ok(())
    }
}

impl Source<'_> {
    /// The `tool` frame: the last link's frame moved by the optional
    /// `[tool]` offset.
    fn tool(
        &self,
        tool: Option<&Spanned<DhTool>>,
        conv: &Conventions,
        chain: &mut Chain,
    ) -> Result<(), ModelError> {
        let offset = match tool {
            None => Isometry3::identity(),
            Some(spanned) => {
                let t = spanned.get_ref();
                let element = format!("tool (line {})", line_of(self.text, spanned.span().start));
                check::finite(&t.origin_xyz)
                    .and(check::finite(&t.origin_rpy))
                    .map_err(|e| self.err(element, e, "finite origin_xyz and origin_rpy"))?;
                let [r, p, y] = t.origin_rpy.map(|a| a * conv.angle_scale);
                Isometry3::from_parts(
                    Translation3::from(Vector3::from(t.origin_xyz)),
                    UnitQuaternion::from_euler_angles(r, p, y),
                )
            }
        };
        chain.frames.push(Frame {
            name: "tool".into(),
            body: Some(chain.bodies.len() - 1),
            offset: chain.last_post * offset,
        });
        Ok(())
    }
}

/// Parses a DH table; `file` names the source in error messages.
///
/// # Errors
/// Malformed TOML, unknown keys or conventions, non-finite or negative
/// values, inverted limits, duplicate names (each naming the key and line),
/// and every check of [`Model::validate`].
pub fn from_str(text: &str, file: &str, options: &LoadOptions) -> Result<Model, ModelError> {
    let source = Source { text, file };
    let parsed = source.parse()?;
    let conv = source.conventions(&parsed)?;
    let gravity = source.gravity(&parsed, options)?;
    let mut chain = source.chain(&parsed, &conv)?;
    if let Some(payload) = &parsed.payload {
        source.payload(payload, &conv, &mut chain)?;
    }
    source.tool(parsed.tool.as_ref(), &conv, &mut chain)?;
    let model = Model {
        attachments: chain.attachments,
        name: parsed.name,
        content_hash: fingerprint(&[text.as_bytes(), options.fingerprint_text().as_bytes()]),
        gravity,
        joints: chain.joints,
        bodies: chain.bodies,
        base: Body {
            name: "base".into(),
            inertia: RigidInertia::zero(),
            merged: Vec::new(),
        },
        frames: chain.frames,
        warnings: chain.warnings,
        tool: Some(options.tool.clone().unwrap_or_else(|| "tool".into())),
    };
    crate::lock::apply(model, &options.locks, file)
}
