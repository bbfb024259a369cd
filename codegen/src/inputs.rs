//! The inputs of generated functions as expression-graph values: the
//! coordinate arrays (`q`, `q̇`, `q̈`) expanded to every joint (mimic joints
//! follow their masters, [`crate::mimic`]) and the parameter vector `θ`.
//! Shared by the recursive and the closed-form builders.

use crate::Model;
use crate::expr::{Input, Sym};
use crate::mimic;
use crate::scalar::Real;

/// `q`, `q̇`, `q̈` of every joint as graph expressions of the coordinate
/// inputs (mimic joints follow their masters, [`mimic`]).
pub fn state_inputs(model: &Model) -> (Vec<Sym>, Vec<Sym>, Vec<Sym>) {
    let (q, qd) = position_velocity_inputs(model);
    (
        q,
        qd,
        mimic::rates(model, &Sym::inputs(Input::Qdd, model.nq())),
    )
}

/// `q` and `q̇` of every joint as in [`state_inputs`], for functions that
/// take no `q̈` (no unused input node, so node numbering stays stable).
pub fn position_velocity_inputs(model: &Model) -> (Vec<Sym>, Vec<Sym>) {
    let n = model.nq();
    (
        mimic::positions(model, &Sym::inputs(Input::Q, n)),
        mimic::rates(model, &Sym::inputs(Input::Qd, n)),
    )
}

/// θ as graph inputs for the kept columns (`kept[k]` is `theta[k]`) and
/// zero for dropped ones.
pub fn theta_inputs(count: usize, kept: &[usize]) -> Vec<Sym> {
    let mut theta = vec![Sym::constant(0.0); count];
    for (k, &column) in kept.iter().enumerate() {
        theta[column] = Sym::input(Input::Theta, k);
    }
    theta
}
