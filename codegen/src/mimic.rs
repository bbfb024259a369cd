//! Mimic joints (URDF `<mimic joint= multiplier= offset=>`) folded into
//! reduced coordinates. A mimic joint moves as `q_m = a·q_master + b`; it
//! has no coordinate of its own, so with `G` the joints × coordinates map
//! (`G[j][c] = a_j` where joint `j` is driven by coordinate `c`):
//!
//! * joint positions `q_j = G q + b`, rates `q̇_j = G q̇`, `q̈_j = G q̈`;
//! * torques and regressor rows `τ = Gᵀ τ_j`, `Y = Gᵀ Y_j`: the mimic's
//!   row is added `a` times to its master's (generalised-force duality,
//!   the virtual work `δq_jᵀ τ_j = δqᵀ Gᵀ τ_j`);
//! * `H = Gᵀ H_j G`, `C = Gᵀ C_j G` (G is constant, so `Ḣ − 2C` stays
//!   skew) and `g = Gᵀ g_j`.
//!
//! Every algorithm runs in joint space unchanged; these maps are applied at
//! the boundary (the generator, `dynreg eval`, the tests). Chains of mimics
//! compose; a mimic of a locked joint is locked with it (`crate::lock`).

use nalgebra::DMatrix;

use crate::model::Model;
use crate::scalar::Real;

/// How one joint is driven by the generalised coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coupling {
    /// Index of the coordinate that drives the joint.
    pub coordinate: usize,
    /// `a` (1 for an independent joint).
    pub multiplier: f64,
    /// `b` (0 for an independent joint).
    pub offset: f64,
}

impl Model {
    /// Number of generalised coordinates: the moving joints that are not
    /// mimics. The rows of every regressor and the entries of `q`.
    pub fn nq(&self) -> usize {
        self.joints.iter().filter(|j| j.mimic.is_none()).count()
    }

    /// Whether any joint is a mimic (then `nq() < dof()`).
    pub fn has_mimic(&self) -> bool {
        self.joints.iter().any(|j| j.mimic.is_some())
    }

    /// Names of the coordinates: the independent joints in joint order.
    pub fn coordinate_names(&self) -> Vec<String> {
        self.joints
            .iter()
            .filter(|j| j.mimic.is_none())
            .map(|j| j.name.clone())
            .collect()
    }

    /// The coupling of every joint, chains of mimics composed. The model
    /// is validated (masters exist, no cycles) by the readers.
    pub fn coupling(&self) -> Vec<Coupling> {
        let mut coordinate = vec![usize::MAX; self.dof()];
        for (c, j) in (0..self.dof())
            .filter(|&j| self.joints[j].mimic.is_none())
            .enumerate()
        {
            coordinate[j] = c;
        }
        (0..self.dof())
            .map(|j| {
                let (mut k, mut a, mut b) = (j, 1.0, 0.0);
                // Bounded: a validated chain has fewer links than joints.
                for _ in 0..self.dof() {
                    let Some(m) = &self.joints[k].mimic else {
                        break;
                    };
                    let Some(master) = self.joint_index(&m.master) else {
                        break;
                    };
                    (a, b) = (a * m.multiplier, a * m.offset + b);
                    k = master;
                }
                Coupling {
                    coordinate: coordinate[k],
                    multiplier: a,
                    offset: b,
                }
            })
            .collect()
    }
}

/// Joint positions `G q + b` from coordinates.
pub fn positions<S: Real>(model: &Model, q: &[S]) -> Vec<S> {
    model
        .coupling()
        .iter()
        .map(|c| S::constant(c.multiplier) * q[c.coordinate] + S::constant(c.offset))
        .collect()
}

/// Joint rates `G v` (velocities, accelerations, any joint-space
/// direction) from coordinate rates.
pub fn rates<S: Real>(model: &Model, v: &[S]) -> Vec<S> {
    model
        .coupling()
        .iter()
        .map(|c| S::constant(c.multiplier) * v[c.coordinate])
        .collect()
}

/// `Gᵀ τ_j`: joint-space forces (one per joint) to coordinate forces.
pub fn reduce<S: Real>(model: &Model, tau: &[S]) -> Vec<S> {
    let mut out = vec![S::constant(0.0); model.nq()];
    for (t, c) in tau.iter().zip(model.coupling()) {
        out[c.coordinate] += S::constant(c.multiplier) * *t;
    }
    out
}

/// `Gᵀ M`: the rows of a joint-space matrix (regressor, `H`) reduced.
pub fn reduce_rows<S: Real>(model: &Model, m: &DMatrix<S>) -> DMatrix<S> {
    let mut out = DMatrix::from_element(model.nq(), m.ncols(), S::constant(0.0));
    for (j, c) in model.coupling().iter().enumerate() {
        for k in 0..m.ncols() {
            out[(c.coordinate, k)] += S::constant(c.multiplier) * m[(j, k)];
        }
    }
    out
}

/// `Gᵀ M G`: a joint-space square matrix (`H`, `C`) in coordinates.
pub fn congruence<S: Real>(model: &Model, m: &DMatrix<S>) -> DMatrix<S> {
    reduce_rows(model, &reduce_rows(model, m).transpose()).transpose()
}

/// Inverse dynamics (the oracle Newton–Euler) in coordinates.
pub fn inverse_dynamics(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
    let tau = crate::rnea::inverse_dynamics(
        model,
        &positions(model, q),
        &rates(model, qd),
        &rates(model, qdd),
    );
    reduce(model, tau.as_slice())
}
