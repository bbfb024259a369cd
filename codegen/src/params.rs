//! Inertial parameter vectors (thesis [2.52], Appendix A): the thesis's 16 per body
//! [2.52, A.2, A.5, A.10, A.17, A.30], the standard 10 [derived, §1.2] in
//! Pinocchio's order, the map `θ10 = L·θ16`, and the optional drive columns
//! (rotor inertia, viscous and Coulomb friction, §1.4).
//!
//! Layout of θ: one block per moving joint, in joint order, for the body
//! that joint carries; then, when drive terms are requested, one block
//! `[I_m, F_v, F_c]` per joint.

use nalgebra::{DMatrix, DVector};

use crate::model::{Model, RigidInertia};
use crate::scalar::Real;

/// Which inertial parameterisation a regressor uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParamKind {
    /// `[m, m·cx, m·cy, m·cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`, inertia about
    /// the body-frame origin as tensor entries (Pinocchio's order).
    Ten,
    /// The thesis's `[m, m·p (3), m·pa·pb (6), Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`
    /// with inertia about the centre of mass and positive products
    /// (`Ixy = −ixy`, [A.9]).
    Sixteen,
}

impl ParamKind {
    /// Parameters per body block (10 or 16).
    pub fn per_body(self) -> usize {
        match self {
            ParamKind::Ten => 10,
            ParamKind::Sixteen => 16,
        }
    }

    /// Names of the parameters of one block, in layout order.
    pub fn short_names(self) -> &'static [&'static str] {
        match self {
            ParamKind::Ten => &NAMES10,
            ParamKind::Sixteen => &NAMES16,
        }
    }
}

const NAMES10: [&str; 10] = [
    "m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz",
];
const NAMES16: [&str; 16] = [
    "m", "mpx", "mpy", "mpz", "mpx2", "mpy2", "mpz2", "mpxpy", "mpxpz", "mpypz", "Icxx", "Icyy",
    "Iczz", "Icxy", "Icxz", "Icyz",
];
const DRIVE_NAMES: [&str; 3] = ["Im", "Fv", "Fc"];

/// The parameter layout of one regressor: kind and whether drive columns
/// (`[I_m, F_v, F_c]` per joint) follow the body blocks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ParamLayout {
    /// 10 or 16 parameters per body.
    pub kind: ParamKind,
    /// Whether the drive columns `[I_m, F_v, F_c]` per joint follow the body blocks.
    pub drive: bool,
}

impl ParamLayout {
    /// The layout of `kind` blocks, with or without drive columns.
    pub fn new(kind: ParamKind, drive: bool) -> Self {
        ParamLayout { kind, drive }
    }

    /// Number of inertial blocks: bodies, then attachments.
    pub fn blocks(model: &Model) -> usize {
        model.dof() + model.attachments.len()
    }

    /// Number of columns of the regressor for `model`.
    pub fn count(&self, model: &Model) -> usize {
        Self::blocks(model) * self.kind.per_body() + if self.drive { 3 * model.dof() } else { 0 }
    }

    /// First column of body `i`'s block.
    pub fn body_offset(&self, i: usize) -> usize {
        i * self.kind.per_body()
    }

    /// First column of attachment `a`'s block.
    pub fn attachment_offset(&self, model: &Model, a: usize) -> usize {
        (model.dof() + a) * self.kind.per_body()
    }

    /// Joint `i`'s drive columns of the regressor, `[q̈_i, q̇_i, sign(q̇_i)]`
    /// (rotor inertia, viscous and Coulomb friction, thesis §1.4), or of the
    /// Slotine–Li regressor with `q̈_r` for `q̈`.
    pub fn drive_columns<T: Real>(qdd: T, qd: T) -> [T; 3] {
        [qdd, qd, qd.sign()]
    }

    /// First column of joint `i`'s drive block.
    pub fn drive_offset(&self, model: &Model, i: usize) -> usize {
        Self::blocks(model) * self.kind.per_body() + 3 * i
    }

    /// `body.name` per column, e.g. `upper_arm.Ixx`, `shoulder.Fv`.
    pub fn names(&self, model: &Model) -> Vec<String> {
        let block_names = model
            .bodies
            .iter()
            .map(|b| &b.name)
            .chain(model.attachments.iter().map(|a| &a.name));
        let mut out: Vec<String> = block_names
            .flat_map(|name| {
                self.kind
                    .short_names()
                    .iter()
                    .map(move |n| format!("{name}.{n}"))
            })
            .collect();
        if self.drive {
            out.extend(
                model
                    .joints
                    .iter()
                    .flat_map(|j| DRIVE_NAMES.iter().map(move |n| format!("{}.{n}", j.name))),
            );
        }
        out
    }

    /// The model's nominal θ in this layout.
    pub fn nominal(&self, model: &Model) -> DVector<f64> {
        let inertias = model
            .bodies
            .iter()
            .map(|b| &b.inertia)
            .chain(model.attachments.iter().map(|a| &a.inertia));
        let mut theta: Vec<f64> = inertias
            .flat_map(|b| match self.kind {
                ParamKind::Ten => theta10(b).to_vec(),
                ParamKind::Sixteen => theta16(b).to_vec(),
            })
            .collect();
        if self.drive {
            theta.extend(
                model
                    .joints
                    .iter()
                    .flat_map(|j| [j.rotor_inertia, j.viscous, j.coulomb]),
            );
        }
        DVector::from_vec(theta)
    }
}

/// The 10 standard parameters of one body.
pub fn theta10(b: &RigidInertia) -> [f64; 10] {
    let m = b.mass;
    let c = b.com * m;
    let i = b.inertia_origin();
    [
        m,
        c.x,
        c.y,
        c.z,
        i[(0, 0)],
        i[(0, 1)],
        i[(1, 1)],
        i[(0, 2)],
        i[(1, 2)],
        i[(2, 2)],
    ]
}

/// The thesis's 16 parameters of one body.
pub fn theta16(b: &RigidInertia) -> [f64; 16] {
    let m = b.mass;
    let p = b.com;
    let i = &b.inertia_com;
    [
        m,
        m * p.x,
        m * p.y,
        m * p.z,
        m * p.x * p.x,
        m * p.y * p.y,
        m * p.z * p.z,
        m * p.x * p.y,
        m * p.x * p.z,
        m * p.y * p.z,
        i[(0, 0)],
        i[(1, 1)],
        i[(2, 2)],
        -i[(0, 1)],
        -i[(0, 2)],
        -i[(1, 2)],
    ]
}

/// The 10×16 map of one body, `θ10 = L_body · θ16`.
pub fn l_block() -> DMatrix<f64> {
    let mut l = DMatrix::zeros(10, 16);
    for k in 0..4 {
        l[(k, k)] = 1.0;
    }
    // θ16 indices: 4 mpx2, 5 mpy2, 6 mpz2, 7 mpxpy, 8 mpxpz, 9 mpypz,
    // 10 Icxx, 11 Icyy, 12 Iczz, 13 Icxy, 14 Icxz, 15 Icyz.
    let rows: [(usize, &[(usize, f64)]); 6] = [
        (4, &[(10, 1.0), (5, 1.0), (6, 1.0)]),
        (5, &[(13, -1.0), (7, -1.0)]),
        (6, &[(11, 1.0), (4, 1.0), (6, 1.0)]),
        (7, &[(14, -1.0), (8, -1.0)]),
        (8, &[(15, -1.0), (9, -1.0)]),
        (9, &[(12, 1.0), (4, 1.0), (5, 1.0)]),
    ];
    for (r, entries) in rows {
        for &(c, v) in entries {
            l[(r, c)] = v;
        }
    }
    l
}

/// The full map `θ10 = L·θ16` for `model` (block diagonal; drive columns,
/// when present, map to themselves).
pub fn l_matrix(model: &Model, drive: bool) -> DMatrix<f64> {
    let b = ParamLayout::blocks(model);
    let extra = if drive { 3 * model.dof() } else { 0 };
    let mut l = DMatrix::zeros(10 * b + extra, 16 * b + extra);
    let block = l_block();
    for i in 0..b {
        l.view_mut((10 * i, 16 * i), (10, 16)).copy_from(&block);
    }
    for k in 0..extra {
        l[(10 * b + k, 16 * b + k)] = 1.0;
    }
    l
}
