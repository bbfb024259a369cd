//! One load distribution per control sample (Chapter 4): Algorithm 4.1 for
//! two and three robots with 3-DOF arms and a 3-D load and with 6-DOF arms
//! and a 6-D load, cold (from e/K) and warm (from the previous sample's
//! optimum of a slightly different load), Algorithm 4.2, and one whole
//! coordination step (§4.4.1) of two generated planar arms carrying a plate.
//! `cargo bench --bench load_distribution`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use dynreg_runtime::RobotModel;
use dynreg_runtime::coordination::{
    Coordinator, Distribution, Gains, ObjectController, ObjectState, RigidObject, Scheme, TaskLevel,
};
use dynreg_runtime::load_distribution::{Problem, Settings};
use dynreg_runtime::task_space::{Pose, TaskSample, TaskSpace};

dynreg_runtime::impl_robot_model!(Planar3, dynreg::planar_3dof);
dynreg_runtime::impl_tool_model!(Planar3, dynreg::planar_3dof);

fn problem<const K: usize, const N: usize, const M: usize>(seed: f64) -> Problem<f64, K, N, M> {
    let wave = |a: usize, b: usize, c: usize| ((a * 7 + b * 3 + c) as f64 * 0.37 + seed).sin();
    Problem {
        jacobians: std::array::from_fn(|k| {
            std::array::from_fn(|j| std::array::from_fn(|i| wave(k, j, i)))
        }),
        torques: std::array::from_fn(|k| std::array::from_fn(|i| 10.0 * wave(k, i, 1))),
        bounds: std::array::from_fn(|k| std::array::from_fn(|i| 60.0 + 20.0 * wave(k, i, 2))),
        load: std::array::from_fn(|j| 40.0 * wave(j, 0, 3) + 20.0),
    }
}

const SETTINGS: Settings<f64> = Settings {
    p: 6,
    epsilon: 1.0,
    mu: 0.0,
    tolerance: 1e-9,
    max_iterations: 50,
};

fn newton_case<const K: usize, const N: usize, const M: usize>(c: &mut Criterion, name: &str) {
    let first = problem::<K, N, M>(0.0);
    let previous = first.newton(&SETTINGS, None).unwrap().lambda;
    let mut next = first;
    for f in next.load.iter_mut() {
        *f *= 1.01;
    }
    let mut group = c.benchmark_group(name);
    group.bench_function("cold", |b| {
        b.iter(|| black_box(&next).newton(&SETTINGS, None).unwrap())
    });
    group.bench_function("warm", |b| {
        b.iter(|| {
            black_box(&next)
                .newton(&SETTINGS, Some(black_box(&previous)))
                .unwrap()
        })
    });
    group.finish();
}

fn algorithm_4_1(c: &mut Criterion) {
    newton_case::<2, 3, 3>(c, "algorithm_4_1_k2_3dof_3d_load");
    newton_case::<3, 3, 3>(c, "algorithm_4_1_k3_3dof_3d_load");
    newton_case::<2, 6, 6>(c, "algorithm_4_1_k2_6dof_6d_load");
    newton_case::<3, 6, 6>(c, "algorithm_4_1_k3_6dof_6d_load");
}

fn algorithm_4_2(c: &mut Criterion) {
    let two = problem::<2, 3, 3>(0.0);
    let previous = two.scalar(6, None, 1e-9, 50).unwrap().lambda[0][0];
    let mut group = c.benchmark_group("algorithm_4_2_k2_3dof");
    group.bench_function("cold", |b| {
        b.iter(|| black_box(&two).scalar(6, None, 1e-9, 50).unwrap())
    });
    group.bench_function("warm", |b| {
        b.iter(|| {
            black_box(&two)
                .scalar(6, Some(black_box(previous + 0.002)), 1e-9, 50)
                .unwrap()
        })
    });
    group.finish();
}

fn planar_pose(x: f64, y: f64, phi: f64) -> Pose<f64> {
    let (s, c) = phi.sin_cos();
    Pose {
        position: [x, y, 0.0],
        rotation: [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

/// The `coordination` experiment's controller (10 kg plate, two
/// `planar_3dof` arms, Algorithm 4.1).
fn coordinator() -> Coordinator<f64, 2, 3> {
    let task = TaskSpace::new([0, 1, 5]).unwrap();
    let gains = Gains {
        kp: [400.0; 3],
        kv: [40.0; 3],
    };
    let down = -std::f64::consts::FRAC_PI_2;
    Coordinator {
        object: ObjectController {
            task,
            object: RigidObject {
                mass: [[10.0, 0.0, 0.0], [0.0, 10.0, 0.0], [0.0, 0.0, 0.9]],
                damping: [[0.0; 3]; 3],
                gravity: [0.0, -9.81, 0.0],
            },
            gains: Gains {
                kp: [100.0; 3],
                kv: [20.0; 3],
            },
        },
        arms: [-0.6, 0.6].map(|x| TaskLevel {
            task,
            gains,
            base: planar_pose(x, 0.0, 0.0),
        }),
        grasps: [planar_pose(-0.3, 0.0, down), planar_pose(0.3, 0.0, down)],
        compliance: [1e-3; 6],
        scheme: Scheme::Object,
        distribution: Distribution::Newton(Settings {
            epsilon: 15.0,
            ..SETTINGS
        }),
        previous_share: [[0.0; 6]; 2],
        previous_lambda: None,
    }
}

/// One coordination step at the experiment's start, Algorithm 4.1 warm
/// started.
fn coordination_step(c: &mut Criterion) {
    let mut coordinator = coordinator();
    let desired = TaskSample {
        pose: planar_pose(0.25, 0.75, 0.0),
        velocity: [-0.4, 0.6, 0.0, 0.0, 0.0, 0.0],
        acceleration: [-3.0, 1.0, 0.0, 0.0, 0.0, 0.0],
    };
    let object = ObjectState {
        pose: planar_pose(0.251, 0.745, 0.002),
        velocity: [-0.4, 0.6, 0.01],
    };
    let joints = [
        ([1.9, -1.5, -2.0], [0.3, -0.2, 0.1]),
        ([1.3, 1.5, -4.4], [0.2, 0.3, -0.1]),
    ];
    let theta = [Planar3::theta_nominal(); 2];
    let bounds = [[420.0, 180.0, 32.0]; 2];
    let zero = [[0.0; 3]; 2];
    // Warm: the previous sample's λ is this sample's optimum of a nearby state.
    coordinator
        .step::<3, 30, Planar3>(&theta, &bounds, &desired, &object, &joints, &zero)
        .unwrap();
    c.bench_function("coordination_step_two_planar_arms_warm", |b| {
        b.iter(|| {
            let mut copy = black_box(coordinator);
            copy.step::<3, 30, Planar3>(
                &theta,
                &bounds,
                black_box(&desired),
                &object,
                &joints,
                &zero,
            )
            .unwrap()
        })
    });
}

criterion_group!(
    distribution,
    algorithm_4_1,
    algorithm_4_2,
    coordination_step
);
criterion_main!(distribution);
