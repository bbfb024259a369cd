"""The Python package against the `dynreg` CLI's `eval --json` (shipped
models and a random URDF), batches against single states, identification
against known parameters, code generation, and bad inputs raising."""

import json
import os
import pathlib
import subprocess
import tempfile

import numpy as np
import pytest

import dynreg

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODELS = ROOT / "models"


def cli():
    """The dynreg binary: $DYNREG_BIN, or one cargo built, or cargo run."""
    if os.environ.get("DYNREG_BIN"):
        return [os.environ["DYNREG_BIN"]]
    for profile in ("debug", "release"):
        path = ROOT / "target" / profile / "dynreg"
        if path.exists():
            return [str(path)]
    return ["cargo", "run", "-q", "--manifest-path", str(ROOT / "Cargo.toml"), "-p", "dynreg-cli", "--"]


def evaluate(model_path, states, extra=()):
    text = json.dumps([{"q": list(q), "qd": list(qd), "qdd": list(qdd)} for q, qd, qdd in states])
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        f.write(text)
    try:
        out = subprocess.run(
            cli() + ["eval", str(model_path), "--states", f.name, "--json", *extra],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    finally:
        os.unlink(f.name)
    return json.loads(out)


def random_states(n, count, seed):
    rng = np.random.default_rng(seed)
    return [tuple(rng.uniform(-2, 2, n) for _ in range(3)) for _ in range(count)]


def random_urdf(path, links, seed):
    rng = np.random.default_rng(seed)
    parts = ['<robot name="random"><link name="base"/>']
    parent = "base"
    for k in range(links):
        axis = " ".join(f"{x:.3f}" for x in rng.normal(size=3))
        xyz = " ".join(f"{x:.3f}" for x in rng.uniform(-0.4, 0.4, 3))
        rpy = " ".join(f"{x:.3f}" for x in rng.uniform(-1, 1, 3))
        m = rng.uniform(0.5, 3)
        parts.append(
            f'<link name="l{k}"><inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{m:.3f}"/>'
            f'<inertia ixx="0.3" ixy="0.01" ixz="0.02" iyy="0.25" iyz="0.01" izz="0.2"/></inertial></link>'
            f'<joint name="j{k}" type="revolute"><parent link="{parent}"/><child link="l{k}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
            f'<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
        )
        parent = f"l{k}"
    parts.append("</robot>")
    path.write_text("".join(parts))
    return path


def close(a, b, tol=1e-14):
    a, b = np.asarray(a), np.asarray(b)
    scale = max(1.0, float(np.max(np.abs(b))))
    assert a.shape == b.shape, (a.shape, b.shape)
    assert np.max(np.abs(a - b)) <= tol * scale, np.max(np.abs(a - b))


@pytest.mark.parametrize(
    "name", ["puma560.toml", "puma560.urdf", "kuka_like_7dof.urdf", "gripper_mimic.urdf", "planar_3dof.toml"]
)
def test_matches_the_cli(name):
    model = dynreg.Model(MODELS / name)
    states = random_states(model.dof, 4, 1)
    reference = evaluate(MODELS / name, states)
    assert model.joint_names == reference["joint_names"]
    assert model.param_names == reference["param_names10"]
    for (q, qd, qdd), r in zip(states, reference["states"]):
        close(model.regressor(q, qd, qdd), r["Y10"])
        close(model.regressor(q, qd, qdd, sixteen=True), r["Y16"])
        close(model.inverse_dynamics(q, qd, qdd), r["tau"])
        close(model.inverse_dynamics(q, qd, qdd, theta=model.theta10), r["tau"], 1e-10)
        close(model.mass_matrix(q), r["H"])
        close(model.mass_matrix(q, theta=model.theta10), r["H"], 1e-10)
        close(model.gravity(q), r["g"])
        close(model.coriolis_matrix(q, qd), r["C"])
        close(model.coriolis_matrix(q, qd, theta=model.theta10), r["C"], 1e-10)
        if "tool" in r:
            position, rotation = model.tool_pose(q)
            close(position, r["tool"]["position"])
            close(rotation, r["tool"]["rotation"])
            close(model.tool_jacobian(q), r["tool"]["J"])
            close(model.tool_bias_acceleration(q, qd), r["tool"]["Jdot_qd"])


def test_random_urdf_matches_the_cli(tmp_path):
    path = random_urdf(tmp_path / "random.urdf", 5, 7)
    model = dynreg.Model(path)
    states = random_states(model.dof, 3, 2)
    for (q, qd, qdd), r in zip(states, evaluate(path, states)["states"]):
        close(model.regressor(q, qd, qdd), r["Y10"])
        close(model.inverse_dynamics(q, qd, qdd), r["tau"])
        close(model.mass_matrix(q), r["H"])
        close(model.coriolis_matrix(q, qd), r["C"])
        close(model.coriolis_matrix(q, qd, theta=model.theta10), r["C"], 1e-10)


def test_drive_matches_the_cli():
    model = dynreg.Model(MODELS / "puma560.toml", drive=True)
    states = random_states(6, 3, 3)
    for (q, qd, qdd), r in zip(states, evaluate(MODELS / "puma560.toml", states, ["--drive"])["states"]):
        close(model.regressor(q, qd, qdd), r["Y10"])
        close(model.inverse_dynamics(q, qd, qdd), r["tau"])
        close(model.coriolis_matrix(q, qd, theta=model.theta10), r["C"], 1e-10)


def test_batches_equal_single_states():
    model = dynreg.Model(MODELS / "puma560.toml")
    rng = np.random.default_rng(4)
    q, qd, qdd = (rng.uniform(-2, 2, (50, 6)) for _ in range(3))
    y = model.regressor(q, qd, qdd)
    assert y.shape == (50, 6, 60)
    tau = model.inverse_dynamics(q, qd, qdd)
    h = model.mass_matrix(q)
    position, rotation = model.tool_pose(q)
    j = model.tool_jacobian(q)
    assert position.shape == (50, 3) and rotation.shape == (50, 3, 3) and j.shape == (50, 6, 6)
    for k in (0, 17, 49):
        close(y[k], model.regressor(q[k], qd[k], qdd[k]), 0)
        close(tau[k], model.inverse_dynamics(q[k], qd[k], qdd[k]), 0)
        close(h[k], model.mass_matrix(q[k]), 0)
        close(j[k], model.tool_jacobian(q[k]), 0)
        close(rotation[k], model.tool_pose(q[k])[1], 0)
    close(np.einsum("snp,p->sn", y, model.theta10), tau, 1e-10)


def test_base_parameters_reproduce_the_torque():
    model = dynreg.Model(MODELS / "puma560.toml")
    base = model.base_parameters()
    assert len(base["names"]) == 36
    assert all(base["exact"]), "the rules leave nothing to least squares on the PUMA"
    k = base["regrouping"]
    rng = np.random.default_rng(5)
    q, qd, qdd = (rng.uniform(-2, 2, (20, 6)) for _ in range(3))
    y = model.regressor(q, qd, qdd)
    y_b = y[:, :, base["independent"]]
    close(np.einsum("snb,b->sn", y_b, k @ model.theta10), model.inverse_dynamics(q, qd, qdd), 1e-9)


def test_identify_recovers_the_parameters():
    model = dynreg.Model(MODELS / "puma560.toml")
    t = np.arange(2000) / 100.0
    w = 2 * np.pi * 0.05 * np.arange(1, 6)
    phase = 0.7 * np.outer(np.arange(6), np.arange(1, 6))
    amp = 0.9 / np.arange(1, 6)
    arg = t[:, None, None] * w[None, None, :] + phase[None, :, :]
    q = (amp * np.sin(arg)).sum(axis=2)
    qd = (amp * w * np.cos(arg)).sum(axis=2)
    qdd = -(amp * w * w * np.sin(arg)).sum(axis=2)
    rng = np.random.default_rng(6)
    tau = model.inverse_dynamics(q, qd, qdd) + rng.normal(0, 0.2, (2000, 6))
    result = dynreg.identify(model, t, q, qd, qdd, tau)
    truth = model.base_parameters()["regrouping"] @ model.theta10
    z = (np.asarray(result["estimate"]) - truth) / np.asarray(result["std_dev"], dtype=float)
    assert np.max(np.abs(z)) < 4.5
    assert np.all(np.abs(np.asarray(result["residual_rms_per_joint"]) - 0.2) < 0.03)
    physical = dynreg.identify(model, t, q, qd, qdd, tau, physical=True)
    assert min(physical["pseudo_inertia_min_eigenvalue"]) > -1e-12
    assert np.all(np.asarray(physical["residual_rms_per_joint"]) < 0.3)
    # A heavier prior fits worse (the misfit can only grow with it).
    trusting = dynreg.identify(model, t, q, qd, qdd, tau, physical=True, prior_weight=1e2)
    misfit = lambda r: np.sum(np.asarray(r["residual_rms_per_joint"]) ** 2)
    assert misfit(trusting) >= misfit(physical)
    with pytest.raises(ValueError, match="prior weight"):
        dynreg.identify(model, t, q, qd, qdd, tau, physical=True, prior_weight=0.0)


def test_generate_writes_rust_and_c(tmp_path):
    model = dynreg.Model(MODELS / "impedance_2dof.toml")
    (rust,) = dynreg.generate(model, tmp_path / "arm.rs")
    assert "pub fn regressor(" in pathlib.Path(rust).read_text()
    header, source = dynreg.generate(model, tmp_path / "c", lang="c", name="arm")
    assert "void arm_regressor(" in pathlib.Path(header).read_text()
    assert pathlib.Path(source).name == "arm.c"


def test_bad_inputs_raise():
    with pytest.raises(dynreg.ModelError, match="missing.urdf"):
        dynreg.Model("missing.urdf")
    with pytest.raises(ValueError, match="mimic"):
        dynreg.Model(MODELS / "puma560.toml", mimic="sometimes")
    model = dynreg.Model(MODELS / "puma560.toml")
    with pytest.raises(ValueError, match=r"expected \(6,\)"):
        model.regressor(np.zeros(5), np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="not finite"):
        model.inverse_dynamics([0, 0, 0, 0, 0, np.nan], np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="mix"):
        model.regressor(np.zeros((3, 6)), np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="theta"):
        model.gravity(np.zeros(6), theta=np.zeros(5))
    with pytest.raises(dynreg.ModelError, match="C keyword"):
        dynreg.generate(model, "/tmp/unused", lang="c", name="double")
    with pytest.raises(ValueError, match="excites only"):
        still = np.tile(np.full(6, 0.3), (100, 1))
        dynreg.identify(model, np.arange(100) * 0.01, still, 0 * still, 0 * still, model.gravity(still))


def test_oversized_geometry_raises(tmp_path):
    inertial = '<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>'
    limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
    urdf = tmp_path / "far.urdf"
    urdf.write_text(
        f'<robot name="far"><link name="base"/><link name="a">{inertial}</link><link name="b">{inertial}</link>'
        f'<joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 1 0"/>{limit}</joint>'
        f'<joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="1e200 0 0"/>'
        f'<axis xyz="0 1 0"/>{limit}</joint></robot>'
    )
    with pytest.raises(ValueError, match="not finite"):
        dynreg.Model(urdf).base_parameters()
