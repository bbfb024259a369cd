//! Random robots (as URDF and DH text, so the parsers are exercised too),
//! random states and relative-error helpers shared by the integration tests.
#![allow(dead_code)]

use dynreg_codegen::{LoadOptions, Model, dh, urdf};
use nalgebra::{Matrix3, Rotation3, Vector3};
use proptest::prelude::*;

pub fn models_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models")
}

pub fn shipped(name: &str) -> Model {
    dynreg_codegen::load_model(models_dir().join(name), &LoadOptions::default())
        .unwrap_or_else(|e| panic!("{e}"))
}

/// `|a − b|_∞ / max(1, |b|_∞)` over matrices or vectors of equal shape.
pub fn rel_err<R: nalgebra::Dim, C: nalgebra::Dim, S1, S2>(
    a: &nalgebra::Matrix<f64, R, C, S1>,
    b: &nalgebra::Matrix<f64, R, C, S2>,
) -> f64
where
    S1: nalgebra::RawStorage<f64, R, C>,
    S2: nalgebra::RawStorage<f64, R, C>,
{
    assert_eq!(a.shape(), b.shape());
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b.iter())
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

pub fn rel_err_slice(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// A random physical inertia about the COM: `R diag(p) Rᵀ` with principal
/// moments satisfying the triangle inequality.
fn inertia_strategy() -> impl Strategy<Value = Matrix3<f64>> {
    (
        0.01f64..1.0,
        0.01f64..1.0,
        0.0f64..1.0,
        prop::array::uniform3(-3.0f64..3.0),
    )
        .prop_map(|(a, b, t, rpy)| {
            let c = (a - b).abs() + t * (a + b - (a - b).abs());
            let r = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
            r.matrix() * Matrix3::from_diagonal(&Vector3::new(a, b, c)) * r.matrix().transpose()
        })
}

#[derive(Clone, Debug)]
pub struct RandomLink {
    pub parent: usize,
    pub kind: u8, // 0 revolute, 1 continuous, 2 prismatic, 3 fixed
    pub xyz: [f64; 3],
    pub rpy: [f64; 3],
    pub axis: [f64; 3],
    pub mass: f64,
    pub com: [f64; 3],
    pub inertial_rpy: [f64; 3],
    pub inertia: Matrix3<f64>,
}

fn link_strategy(max_parent: usize) -> impl Strategy<Value = RandomLink> {
    (
        0..=max_parent,
        prop_oneof![4 => Just(0u8), 1 => Just(1u8), 2 => Just(2u8), 1 => Just(3u8)],
        prop::array::uniform3(-0.5f64..0.5),
        prop::array::uniform3(-3.1f64..3.1),
        prop::array::uniform3(-1.0f64..1.0).prop_filter("nonzero axis", |a| {
            a.iter().map(|x| x * x).sum::<f64>() > 0.05
        }),
        0.1f64..5.0,
        prop::array::uniform3(-0.3f64..0.3),
        prop::array::uniform3(-3.1f64..3.1),
        inertia_strategy(),
    )
        .prop_map(
            |(parent, kind, xyz, rpy, axis, mass, com, inertial_rpy, inertia)| RandomLink {
                parent,
                kind,
                xyz,
                rpy,
                axis,
                mass,
                com,
                inertial_rpy,
                inertia,
            },
        )
}

/// A random URDF tree of `links.len()` links after the root; link `k + 1`
/// hangs from link `min(parent, k)`.
pub fn urdf_text(links: &[RandomLink]) -> String {
    let mut s = String::from("<robot name=\"random\">\n  <link name=\"root\"/>\n");
    let v = |a: &[f64; 3]| format!("{:e} {:e} {:e}", a[0], a[1], a[2]);
    for (k, l) in links.iter().enumerate() {
        let i = &l.inertia;
        s += &format!(
            "  <link name=\"l{}\"><inertial><origin xyz=\"{}\" rpy=\"{}\"/><mass value=\"{:e}\"/>\
             <inertia ixx=\"{:e}\" ixy=\"{:e}\" ixz=\"{:e}\" iyy=\"{:e}\" iyz=\"{:e}\" izz=\"{:e}\"/></inertial></link>\n",
            k + 1,
            v(&l.com),
            v(&l.inertial_rpy),
            l.mass,
            i[(0, 0)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 1)],
            i[(1, 2)],
            i[(2, 2)]
        );
    }
    for (k, l) in links.iter().enumerate() {
        let parent = if l.parent.min(k) == 0 {
            "root".to_string()
        } else {
            format!("l{}", l.parent.min(k))
        };
        let kind = ["revolute", "continuous", "prismatic", "fixed"][l.kind as usize];
        s += &format!(
            "  <joint name=\"j{}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"l{}\"/>\
             <origin xyz=\"{}\" rpy=\"{}\"/><axis xyz=\"{}\"/><limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>\n",
            k + 1,
            k + 1,
            v(&l.xyz),
            v(&l.rpy),
            v(&l.axis)
        );
    }
    s + "</robot>\n"
}

/// Random URDF trees with at least one moving joint.
pub fn urdf_model_strategy(max_links: usize) -> impl Strategy<Value = (String, Model)> {
    prop::collection::vec(link_strategy(max_links), 1..=max_links).prop_filter_map(
        "needs a moving joint",
        |links| {
            let text = urdf_text(&links);
            urdf::from_str(&text, "random.urdf", &LoadOptions::default())
                .ok()
                .map(|m| (text, m))
        },
    )
}

/// One DH row: `[alpha, a, d, theta]`, prismatic?, mass, COM, inertia.
pub type DhRow = ([f64; 4], bool, f64, [f64; 3], Matrix3<f64>);

/// A random DH chain in either convention as TOML text.
pub fn dh_text(standard: bool, rows: &[DhRow]) -> String {
    let mut s = format!(
        "name = \"random_dh\"\nconvention = \"{}\"\nangle_unit = \"rad\"\nproducts_of_inertia = \"tensor\"\ngravity = [0.3, -1.2, -9.81]\n",
        if standard { "standard" } else { "modified" }
    );
    for ([alpha, a, d, theta], prismatic, mass, com, i) in rows {
        s += &format!(
            "[[link]]\ntype = \"{}\"\nalpha = {alpha:e}\na = {a:e}\nd = {d:e}\ntheta = {theta:e}\nmass = {mass:e}\ncom = [{:e}, {:e}, {:e}]\ninertia = [{:e}, {:e}, {:e}, {:e}, {:e}, {:e}]\nrotor_inertia = 0.1\nviscous = 0.2\ncoulomb = 0.3\n",
            if *prismatic { "prismatic" } else { "revolute" },
            com[0],
            com[1],
            com[2],
            i[(0, 0)],
            i[(1, 1)],
            i[(2, 2)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 2)]
        );
    }
    s
}

pub fn dh_model_strategy(max_links: usize) -> impl Strategy<Value = (String, Model)> {
    (
        prop::option::of((
            0.1f64..3.0,
            prop::array::uniform3(-0.3f64..0.3),
            prop::array::uniform3(-0.3f64..0.3),
            prop::array::uniform3(-3.0f64..3.0),
            any::<bool>(),
            inertia_strategy(),
        )),
        any::<bool>(),
        prop::collection::vec(
            (
                prop::array::uniform4(-1.5f64..1.5),
                prop::bool::weighted(0.2),
                0.1f64..5.0,
                prop::array::uniform3(-0.3f64..0.3),
                inertia_strategy(),
            ),
            1..=max_links,
        ),
    )
        .prop_map(|(payload, standard, rows)| {
            let mut text = dh_text(standard, &rows);
            if let Some((mass, com, xyz, rpy, separate, i)) = payload {
                text += &format!(
                    "[payload]\nseparate = {separate}\nmass = {mass:e}\ncom = [{:e}, {:e}, {:e}]\norigin_xyz = [{:e}, {:e}, {:e}]\norigin_rpy = [{:e}, {:e}, {:e}]\ninertia = [{:e}, {:e}, {:e}, {:e}, {:e}, {:e}]\n",
                    com[0], com[1], com[2], xyz[0], xyz[1], xyz[2], rpy[0], rpy[1], rpy[2],
                    i[(0, 0)], i[(1, 1)], i[(2, 2)], i[(0, 1)], i[(0, 2)], i[(1, 2)]
                );
            }
            let model = dh::from_str(&text, "random.toml", &LoadOptions::default())
                .unwrap_or_else(|e| panic!("{e}\n{text}"));
            (text, model)
        })
}

/// A random state for `n` joints.
pub fn state_strategy(n: usize) -> impl Strategy<Value = (Vec<f64>, Vec<f64>, Vec<f64>)> {
    (
        prop::collection::vec(-3.0f64..3.0, n),
        prop::collection::vec(-2.0f64..2.0, n),
        prop::collection::vec(-4.0f64..4.0, n),
    )
}

/// Deterministic pseudo-random states for loops over many states.
pub fn states(n: usize, count: usize, seed: u8) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    use proptest::prelude::Rng;
    use proptest::test_runner::{RngAlgorithm, TestRng};
    let mut rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]);
    let mut draw = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
        (0..n).map(|_| rng.random_range(lo..hi)).collect()
    };
    (0..count)
        .map(|_| (draw(-3.0, 3.0, n), draw(-2.0, 2.0, n), draw(-4.0, 4.0, n)))
        .collect()
}

/// Runs `cargo ARGS --offline --quiet --manifest-path MANIFEST` with its own
/// target directory (the generated crates are built as firmware users do)
/// and panics with cargo's messages if it fails; returns its stdout.
pub fn cargo_offline(
    args: &[&str],
    manifest: &std::path::Path,
    target_dir: &std::path::Path,
) -> String {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let output = std::process::Command::new(cargo)
        .args(args)
        .args(["--offline", "--quiet", "--manifest-path"])
        .arg(manifest)
        .env("CARGO_TARGET_DIR", target_dir)
        .output()
        .expect("cargo runs");
    assert!(
        output.status.success(),
        "cargo {args:?} failed for {}:\n{}",
        manifest.display(),
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).expect("UTF-8 output")
}

/// The base-reduced module of `model` built for the fewest operations, as
/// its expression graph computes it from the nominal base parameters:
/// `τ`, `g`, `H` against Newton–Euler at a few states (1e-10 relative);
/// how its `τ` takes θ.
pub fn base_reduced_fewest_agrees(
    model: &Model,
    seed: u8,
) -> Result<dynreg_codegen::symbolic::ThetaEntry, TestCaseError> {
    use dynreg_codegen::columns::column_set;
    use dynreg_codegen::expr::Id;
    use dynreg_codegen::generate::{Form, SlideFrames, build_symbolic};
    use dynreg_codegen::params::{ParamKind, ParamLayout};
    use dynreg_codegen::{Columns, dynamics, rnea};
    let layout = ParamLayout::new(ParamKind::Ten, false);
    let set = column_set(model, layout, Columns::BaseReduced).map_err(TestCaseError::fail)?;
    let slide = SlideFrames::FewestOperations;
    let sym = build_symbolic(model, layout, Form::Recursive, &set.kept, usize::MAX, slide)
        .map_err(|e| TestCaseError::fail(e.to_string()))?
        .merged_with(slide.signs());
    let n = model.dof();
    let rest = vec![0.0; n];
    for (q, qd, qdd) in states(n, 3, seed) {
        let values = sym
            .graph
            .evaluate(graph_inputs([&q, &qd, &qdd], &set.nominal));
        let read = |ids: &[Id]| -> Vec<f64> { ids.iter().map(|&id| values[id as usize]).collect() };
        let h = dynamics::mass_matrix(model, &q);
        let checks = [
            (
                "τ",
                read(&sym.tau),
                rnea::inverse_dynamics(model, &q, &qd, &qdd),
            ),
            (
                "g",
                read(&sym.gravity),
                rnea::inverse_dynamics(model, &q, &rest, &rest),
            ),
            (
                "H",
                read(&sym.mass_matrix.concat()),
                nalgebra::DVector::from_column_slice(h.transpose().as_slice()),
            ),
        ];
        for (what, graph, oracle) in checks {
            let e = rel_err_slice(&graph, oracle.as_slice());
            prop_assert!(
                e < 1e-10,
                "{what}: relative error {e:e} ({:?})",
                sym.regrouped
            );
        }
    }
    Ok(sym.regrouped.tau)
}

/// Makes every joint `j` with a nonzero `senses[j]` parallel (+1) or
/// antiparallel (−1) to its parent's axis (roots stay), its origin then
/// turned by `turn(j)` about that axis.
pub fn make_parallel(model: &mut Model, senses: &[f64], turn: impl Fn(usize) -> f64) {
    for (j, &sense) in senses.iter().enumerate().take(model.dof()) {
        if sense != 0.0 {
            align_to_parent(model, j, sense, turn(j));
        }
    }
}

/// Joint `j`'s axis along `sense` times its parent's, the origin's rotation
/// then turned by `turn` about the parent's axis.
fn align_to_parent(model: &mut Model, j: usize, sense: f64, turn: f64) {
    let Some(p) = model.joints[j].parent else {
        return;
    };
    let a_p = model.joints[p].axis.into_inner();
    let a_j = model.joints[j].axis.into_inner();
    let align =
        nalgebra::UnitQuaternion::rotation_between(&a_j, &(a_p * sense)).unwrap_or_else(|| {
            // a_j = −σ a_p: half a turn about an axis across it (crossed
            // with the frame axis it leans on least).
            let least = a_j.iamin();
            let across = a_j.cross(&Vector3::ith(least, 1.0));
            nalgebra::UnitQuaternion::from_axis_angle(
                &nalgebra::Unit::new_normalize(across),
                std::f64::consts::PI,
            )
        });
    let about = nalgebra::UnitQuaternion::from_axis_angle(&model.joints[p].axis, turn);
    model.joints[j].origin.rotation = about * align;
}

/// Senses for [`make_parallel`] of `n` joints: parallel twice as often as
/// antiparallel, and with `keep` some joints left as they are.
pub fn senses_strategy(n: usize, keep: bool) -> impl Strategy<Value = Vec<f64>> {
    let keep_weight = u32::from(keep);
    prop::collection::vec(
        prop_oneof![2 => Just(1.0), 1 => Just(-1.0), keep_weight => Just(0.0)],
        n,
    )
}

/// The expression graph's inputs at a state and θ (the other inputs zero).
pub fn graph_inputs<'a>(
    [q, qd, qdd]: [&'a [f64]; 3],
    theta: &'a [f64],
) -> impl Fn(dynreg_codegen::expr::Input, u32) -> f64 + 'a {
    use dynreg_codegen::expr::Input;
    move |kind, i| match kind {
        Input::Q => q[i as usize],
        Input::Qd => qd[i as usize],
        Input::Qdd => qdd[i as usize],
        Input::Theta => theta[i as usize],
        _ => 0.0,
    }
}
