//! One Algorithm 3.2 (adaptive impedance) step on the 6-DOF PUMA 560 with a
//! 6-D task: the runtime on the generated code against the same runtime
//! code on the generic (run-time) dynamics and kinematics, and in the 20
//! nominally nonzero base parameters; one Algorithm
//! 3.1 step on the generated code; and the generated tool functions
//! against the generic tool kinematics.
//! `cargo bench --bench impedance_step`.

use std::hint::black_box;
use std::sync::OnceLock;

use criterion::{Criterion, criterion_group, criterion_main};
use dynreg_codegen::kinematics::tool_kinematics_in_coordinates;
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::regressor_recursive::regressor;
use dynreg_codegen::regressor_slotine_li::regressor_slotine_li;
use dynreg_codegen::{LoadOptions, Model, load_model};
use dynreg_runtime::{RobotModel, ToolModel};

dynreg_runtime::impl_robot_model!(Puma, dynreg::puma560);
dynreg_runtime::impl_tool_model!(Puma, dynreg::puma560);
dynreg_runtime::impl_robot_model!(PumaBaseReduced, dynreg::puma560_base_reduced);
dynreg_runtime::impl_tool_model!(PumaBaseReduced, dynreg::puma560_base_reduced);

#[path = "fixtures/impedance.rs"]
mod fixtures;
use fixtures::{N, P, controller, controller_base_reduced, craig_controller, inputs};

fn model() -> &'static Model {
    static MODEL: OnceLock<Model> = OnceLock::new();
    MODEL.get_or_init(|| {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/puma560.toml");
        load_model(path, &LoadOptions::default())
            .unwrap()
            .rigid_only()
    })
}

const LAYOUT: ParamLayout = ParamLayout {
    kind: ParamKind::Ten,
    drive: false,
};

fn copy_rows<const R: usize, const C: usize>(m: &nalgebra::DMatrix<f64>, out: &mut [[f64; C]; R]) {
    for (r, row) in out.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = m[(r, c)];
        }
    }
}

/// The PUMA 560 through the generic code, as the runtime sees a model.
struct GenericPuma;

impl RobotModel<N, P> for GenericPuma {
    type Scalar = f64;
    fn regressor(q: &[f64; N], qd: &[f64; N], qdd: &[f64; N], y: &mut [[f64; P]; N]) {
        copy_rows(&regressor(model(), LAYOUT, q, qd, qdd), y);
    }
    fn regressor_transpose_times(
        q: &[f64; N],
        qd: &[f64; N],
        qdd: &[f64; N],
        s: &[f64; N],
        out: &mut [f64; P],
    ) {
        let y = regressor(model(), LAYOUT, q, qd, qdd);
        out.copy_from_slice((y.transpose() * nalgebra::DVector::from_column_slice(s)).as_slice());
    }
    fn slotine_li_regressor(
        q: &[f64; N],
        qd: &[f64; N],
        qd_ref: &[f64; N],
        qdd_ref: &[f64; N],
        y: &mut [[f64; P]; N],
    ) {
        copy_rows(
            &regressor_slotine_li(model(), LAYOUT, q, qd, qd_ref, qdd_ref),
            y,
        );
    }
    fn inverse_dynamics(
        q: &[f64; N],
        qd: &[f64; N],
        qdd: &[f64; N],
        theta: &[f64; P],
        tau: &mut [f64; N],
    ) {
        let y = regressor(model(), LAYOUT, q, qd, qdd);
        tau.copy_from_slice((y * nalgebra::DVector::from_column_slice(theta)).as_slice());
    }
    fn gravity(q: &[f64; N], theta: &[f64; P], g: &mut [f64; N]) {
        Self::inverse_dynamics(q, &[0.0; N], &[0.0; N], theta, g);
    }
    fn theta_nominal() -> [f64; P] {
        Puma::theta_nominal()
    }
}

impl ToolModel<N, P> for GenericPuma {
    fn tool_pose(q: &[f64; N], p: &mut [f64; 3], r: &mut [[f64; 3]; 3]) {
        let k = tool_kinematics_in_coordinates(model(), tool(), q, &[0.0; N]);
        p.copy_from_slice(k.position.as_slice());
        *r = std::array::from_fn(|i| std::array::from_fn(|j| k.rotation[(i, j)]));
    }
    fn tool_jacobian(q: &[f64; N], j: &mut [[f64; N]; 6]) {
        let k = tool_kinematics_in_coordinates(model(), tool(), q, &[0.0; N]);
        *j = std::array::from_fn(|r| std::array::from_fn(|c| k.columns[c][r]));
    }
    fn tool_jacobian_derivative(q: &[f64; N], qd: &[f64; N], jd: &mut [[f64; N]; 6]) {
        let k = tool_kinematics_in_coordinates(model(), tool(), q, qd);
        *jd = std::array::from_fn(|r| std::array::from_fn(|c| k.column_rates[c][r]));
    }
    fn tool_bias_acceleration(q: &[f64; N], qd: &[f64; N], a: &mut [f64; 6]) {
        *a = tool_kinematics_in_coordinates(model(), tool(), q, qd).bias;
    }
    fn tool_jacobian_transpose_times(q: &[f64; N], w: &[f64; 6], tau: &mut [f64; N]) {
        let k = tool_kinematics_in_coordinates(model(), tool(), q, &[0.0; N]);
        *tau = std::array::from_fn(|c| (0..6).map(|r| k.columns[c][r] * w[r]).sum());
    }
}

fn tool() -> &'static dynreg_codegen::model::Frame {
    model().frame("tool").unwrap()
}

fn algorithm_3_2(c: &mut Criterion) {
    let (m, force, sample) = inputs();
    let mut group = c.benchmark_group("puma560_algorithm_3_2_step");
    let mut generated = controller();
    group.bench_function("generated", |b| {
        b.iter(|| {
            generated
                .step::<Puma>(black_box(&m), black_box(&force), black_box(&sample), 0.002)
                .unwrap()
        })
    });
    let mut in_base = controller_base_reduced();
    group.bench_function("generated_base_reduced", |b| {
        b.iter(|| {
            in_base
                .step::<PumaBaseReduced>(
                    black_box(&m),
                    black_box(&force),
                    black_box(&sample),
                    0.002,
                )
                .unwrap()
        })
    });
    let mut generic = controller();
    group.bench_function("generic", |b| {
        b.iter(|| {
            generic
                .step::<GenericPuma>(black_box(&m), black_box(&force), black_box(&sample), 0.002)
                .unwrap()
        })
    });
    group.finish();
}

/// One Algorithm 3.1 step: tool kinematics, inverse dynamics, the
/// generated mass matrix and the adaptation's `Yᵀ x`, all at one `q` with
/// the joint trigonometry evaluated once.
fn algorithm_3_1(c: &mut Criterion) {
    let (m, force, sample) = inputs();
    let mut group = c.benchmark_group("puma560_algorithm_3_1_step");
    let mut generated = craig_controller();
    group.bench_function("generated", |b| {
        b.iter(|| {
            generated
                .step::<Puma>(black_box(&m), black_box(&force), black_box(&sample), 0.002)
                .unwrap()
        })
    });
    group.finish();
}

/// Pose, Jacobian, `J̇` and `J̇ q̇` of the tool: the four generated
/// functions, the fused `tool_kinematics` (with `J̇ q̇` from `J̇`), and one
/// call of the generic tool kinematics (which computes all).
fn tool_functions(c: &mut Criterion) {
    use dynreg::puma560 as g;
    let (m, _, _) = inputs();
    let mut group = c.benchmark_group("puma560_tool_kinematics");
    group.bench_function("generated", |b| {
        b.iter(|| {
            let (q, qd) = (black_box(&m.q), black_box(&m.qd));
            let (mut p, mut r, mut j, mut jd, mut a) = (
                [0.0; 3],
                [[0.0; 3]; 3],
                [[0.0; N]; 6],
                [[0.0; N]; 6],
                [0.0; 6],
            );
            g::tool_pose(q, &mut p, &mut r);
            g::tool_jacobian(q, &mut j);
            g::tool_jacobian_derivative(q, qd, &mut jd);
            g::tool_bias_acceleration(q, qd, &mut a);
            black_box((p, r, j, jd, a))
        })
    });
    group.bench_function("generated_fused", |b| {
        b.iter(|| {
            let (q, qd) = (black_box(&m.q), black_box(&m.qd));
            let (mut p, mut r, mut j, mut jd) =
                ([0.0; 3], [[0.0; 3]; 3], [[0.0; N]; 6], [[0.0; N]; 6]);
            g::tool_kinematics(q, qd, &mut p, &mut r, &mut j, &mut jd);
            let a: [f64; 6] = core::array::from_fn(|row| (0..N).map(|c| jd[row][c] * qd[c]).sum());
            black_box((p, r, j, jd, a))
        })
    });
    group.bench_function("generic", |b| {
        b.iter(|| {
            black_box(tool_kinematics_in_coordinates(
                model(),
                tool(),
                black_box(&m.q),
                black_box(&m.qd),
            ))
        })
    });
    group.finish();
}

criterion_group!(impedance, algorithm_3_2, algorithm_3_1, tool_functions);
criterion_main!(impedance);
