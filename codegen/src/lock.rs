//! Locking joints at given positions (the way users remove gripper fingers
//! from an arm): the body of a locked joint is merged exactly into its
//! parent, its children re-attached, and the model re-indexed; followers of
//! locked mimic masters are locked with them. Then [`Model::validate`].

use nalgebra::Isometry3;

use crate::error::ModelError;
use crate::model::{MergedLink, Model};

/// Locks `locks` (joint name, position) in `model`, then validates it.
///
/// # Errors
/// A joint locked twice, an unknown joint, a non-finite position, a mimic
/// of a joint that is not moving, and every check of [`Model::validate`].
pub fn apply(mut model: Model, locks: &[(String, f64)], file: &str) -> Result<Model, ModelError> {
    for (index, (name, value)) in locks.iter().enumerate() {
        let element = format!("--lock {name}={value}");
        if locks[..index].iter().any(|(earlier, _)| earlier == name) {
            return Err(ModelError::new(
                file,
                element,
                format!("joint '{name}' is locked twice"),
                "each joint locked at most once",
            ));
        }
        let Some(k) = model.joint_index(name) else {
            return Err(ModelError::new(
                file,
                element,
                format!("there is no moving joint '{name}'"),
                format!("one of {}", model.joint_names().join(", ")),
            ));
        };
        if !value.is_finite() {
            return Err(ModelError::new(
                file,
                element,
                "non-finite lock position",
                "a finite position in radians (metres for prismatic joints)",
            ));
        }
        lock_joint(&mut model, k, *value);
    }
    resolve_mimics(&mut model, locks, file)?;
    model.validate(file)
}

/// Checks every mimic's master and locks the followers of locked joints
/// (`q = a·v + b` for a master locked at `v`, through chains). A master
/// that is fixed or absent is an error.
fn resolve_mimics(
    model: &mut Model,
    locks: &[(String, f64)],
    file: &str,
) -> Result<(), ModelError> {
    let mut locked: Vec<(String, f64)> = locks.to_vec();
    while let Some((k, value)) = follower_of_locked(model, &locked, file)? {
        locked.push((model.joints[k].name.clone(), value));
        lock_joint(model, k, value);
    }
    Ok(())
}

/// The first mimic joint whose master is not moving: `Some` with its lock
/// position if the master is locked, an error if it is fixed or absent.
fn follower_of_locked(
    model: &Model,
    locked: &[(String, f64)],
    file: &str,
) -> Result<Option<(usize, f64)>, ModelError> {
    for (k, joint) in model.joints.iter().enumerate() {
        let Some(m) = &joint.mimic else { continue };
        if model.joint_index(&m.master).is_some() {
            continue;
        }
        return match locked.iter().find(|(name, _)| *name == m.master) {
            Some((_, v)) => Ok(Some((k, m.multiplier * v + m.offset))),
            None => Err(ModelError::new(
                file,
                format!("joint '{}' <mimic joint=\"{}\">", joint.name, m.master),
                format!("'{}' is not a moving joint of this robot", m.master),
                "the name of a revolute, continuous or prismatic joint (or lock both joints)",
            )),
        };
    }
    Ok(None)
}

/// Joint `k` fixed at `value`: its body merged into its parent (or the
/// base), what was on it moved there.
fn lock_joint(model: &mut Model, k: usize, value: f64) {
    let joint = model.joints.remove(k);
    let body = model.bodies.remove(k);
    if let Some((lo, hi)) = joint.limits
        && !(lo..=hi).contains(&value)
    {
        model.warnings.push(format!(
            "joint '{}' locked at {value}, outside its limits [{lo}, {hi}]",
            joint.name
        ));
    }
    let offset = joint.transform(value);
    let new_parent = joint.parent.map(|p| reindexed(p, k));
    reattach_children(model, k, new_parent, &offset);
    move_attachments(model, k, new_parent, &offset);
    let target = match new_parent {
        Some(p) => &mut model.bodies[p],
        None => &mut model.base,
    };
    target.inertia = target.inertia.combined(&body.inertia.transformed(&offset));
    target.merged.push(MergedLink {
        link: body.name,
        via_joint: joint.name,
        locked_at: Some(value),
    });
    target.merged.extend(body.merged);
}

/// Index `p` after body `k` is removed.
fn reindexed(p: usize, k: usize) -> usize {
    if p > k { p - 1 } else { p }
}

/// The joints and frames on body `k` (being removed, locked by `offset`)
/// moved to `new_parent`; the other bodies' indices shifted.
fn reattach_children(
    model: &mut Model,
    k: usize,
    new_parent: Option<usize>,
    offset: &Isometry3<f64>,
) {
    for j in &mut model.joints {
        match j.parent {
            Some(p) if p == k => {
                j.parent = new_parent;
                j.origin = offset * j.origin;
            }
            Some(p) => j.parent = Some(reindexed(p, k)),
            None => {}
        }
    }
    for f in &mut model.frames {
        match f.body {
            Some(b) if b == k => {
                f.body = new_parent;
                f.offset = offset * f.offset;
            }
            Some(b) => f.body = Some(reindexed(b, k)),
            None => {}
        }
    }
}

/// Attachments move with their body; on the base they no longer move and
/// are merged into it.
fn move_attachments(
    model: &mut Model,
    k: usize,
    new_parent: Option<usize>,
    offset: &Isometry3<f64>,
) {
    let mut kept = Vec::with_capacity(model.attachments.len());
    for mut a in std::mem::take(&mut model.attachments) {
        if a.body == k {
            a.offset = offset * a.offset;
            match new_parent {
                Some(p) => a.body = p,
                None => {
                    model.base.inertia = model
                        .base
                        .inertia
                        .combined(&a.inertia.transformed(&a.offset));
                    continue;
                }
            }
        } else {
            a.body = reindexed(a.body, k);
        }
        kept.push(a);
    }
    model.attachments = kept;
}
