#!/usr/bin/env python3
"""Optional check of `dynreg identify --physical` against an independent
semidefinite solver (pip install cvxpy clarabel numpy). Not part of CI.

    python3 tools/crosscheck_physical.py MODEL LOG.csv [MODEL LOG.csv ...]
    python3 tools/crosscheck_physical.py --synthetic [--random N]

`--synthetic` writes its own logs first (SYNTHETIC below: `dynreg excite`
trajectories, `dynreg eval` torques, Gaussian noise, and joint 2's torque
scaled, a model error that pushes bodies onto the consistent set's
boundary) and checks those; `--random N` adds N random URDF trees
(`crosscheck_pinocchio.random_urdf`, 4, 5, … links, seed 2024; needs
Pinocchio's package for that module's import) with 600-sample logs, noise
0.3 N·m and joint 2's torque scaled by 1.15.

For each rigid-body log (columns t, q_, qd_, qdd_, tau_ per joint), the
problem `--physical` solves is rebuilt from dynreg's public outputs: the
regressor of every sample (`dynreg eval --json`, `Y10`), each joint's rows
divided by the residual RMS of the weighted full fit (`identify --params
full --json`), the prior θ₀ the consistent projection of the nominal bodies
(pseudo-inertia eigenvalues raised to 10⁻⁶ of the largest for a realisable
body, 10⁻² otherwise) and μ = 10⁻⁶ |W|²_F / p; then
`|W θ − τ|² + μ |θ − θ₀|²` subject to every body's pseudo-inertia ⪰ 0 is
solved by cvxpy with Clarabel (an interior-point conic solver). Exits
non-zero when dynreg's estimate costs more than Clarabel's by over 10⁻⁷ of
the cost, or leaves the consistent set by more than 10⁻⁹ of its largest
eigenvalue.
"""
import json, os, subprocess, sys, tempfile
import numpy as np
import cvxpy as cp

import dynreg_logs as logs
from dynreg_logs import DYNREG, ROOT


def run_json(*args):
    return json.loads(subprocess.run([DYNREG, *args], capture_output=True, text=True, check=True).stdout)


def pseudo_inertia(t):
    """J = [[½ tr(I) 1 − I, h], [hᵀ, m]] of [m, hx, hy, hz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]."""
    m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = t
    half = 0.5 * (ixx + iyy + izz)
    return [[half - ixx, -ixy, -ixz, hx], [-ixy, half - iyy, -iyz, hy],
            [-ixz, -iyz, half - izz, hz], [hx, hy, hz, m]]


def projected(body):
    """The consistent projection of one nominal body, as dynreg's prior."""
    lam, vec = np.linalg.eigh(np.array(pseudo_inertia(body)))
    top = max(lam.max(), 1e-12)
    floor = 1e-6 if lam.min() > 1e-6 * lam.max() else 1e-2
    j = vec @ np.diag(np.maximum(lam, floor * top)) @ vec.T
    sigma = j[:3, :3]
    inertia = np.trace(sigma) * np.eye(3) - sigma
    return [j[3, 3], j[0, 3], j[1, 3], j[2, 3], inertia[0, 0], inertia[0, 1], inertia[1, 1],
            inertia[0, 2], inertia[1, 2], inertia[2, 2]]


def problem(model, log):
    rows, names, states = logs.read(log)
    tau = np.array([[float(r[f"tau_{n}"]) for n in names] for r in rows])
    evaluated = logs.evaluate(model, states)
    if evaluated["joint_names"] != names:
        raise SystemExit(f"{log}: joint order {names} is not dynreg's {evaluated['joint_names']}")
    y = np.array([s["Y10"] for s in evaluated["states"]])  # samples × n × p
    sigma = np.array(run_json("identify", model, "--data", log, "--params", "full", "--json")["residual_rms_per_joint"])
    weights = np.where(sigma > 0, 1.0 / np.where(sigma > 0, sigma, 1.0), 1.0)
    w = (y * weights[None, :, None]).reshape(-1, y.shape[2])
    t = (tau * weights[None, :]).reshape(-1)
    nominal = np.array(evaluated["theta10"])
    bodies = len(nominal) // 10
    prior = np.concatenate([projected(nominal[10 * b:10 * b + 10]) for b in range(bodies)])
    mu = 1e-6 * np.sum(w * w) / w.shape[1]
    return w, t, prior, mu, bodies, evaluated["param_names10"]


# (model, samples, noise in N·m, seed, factor on joint 2's torque)
SYNTHETIC = [
    ("puma560.toml", 1500, 0.5, 1, 1.0),
    ("puma560.toml", 1500, 2.0, 2, 1.1),
    ("kuka_like_7dof.urdf", 1500, 0.2, 3, 1.0),
    ("kuka_like_7dof.urdf", 1500, 1.0, 4, 0.9),
    ("planar_3dof.toml", 800, 0.3, 5, 1.2),
    ("puma_like_3dof.toml", 800, 0.3, 6, 0.8),
]


def synthetic_log(model, samples, noise, seed, factor, out):
    """An excitation trajectory with dynreg's torques, noise and joint 2 scaled."""
    trajectory = out + ".excite.csv"
    subprocess.run([DYNREG, "excite", model, "--samples", str(samples), "--seed", str(seed),
                    "--csv", trajectory], check=True, capture_output=True)
    rows, names, states = logs.read(trajectory)
    rng = np.random.default_rng(seed)
    for row, state in zip(rows, logs.evaluate(model, states)["states"]):
        for j, (n, t) in enumerate(zip(names, state["tau"])):
            row[f"tau_{n}"] = repr(t * (factor if j == 1 else 1.0) + noise * rng.standard_normal())
    logs.write(out, rows)


def cost(w, t, prior, mu, theta):
    return float(np.sum((w @ theta - t) ** 2) + mu * np.sum((theta - prior) ** 2))


def clarabel(w, t, prior, mu, bodies):
    # The fit through its QR factor: |W θ − τ|² = |R θ − Qᵀτ|² + const.
    q, r = np.linalg.qr(w)
    z = q.T @ t
    theta = cp.Variable(w.shape[1])
    constraints = [cp.bmat(pseudo_inertia([theta[10 * b + k] for k in range(10)])) >> 0
                   for b in range(bodies)]
    objective = cp.sum_squares(r @ theta - z) + mu * cp.sum_squares(theta - prior)
    cp.Problem(cp.Minimize(objective), constraints).solve(solver=cp.CLARABEL, tol_gap_rel=1e-10,
                                                         tol_gap_abs=1e-10, tol_feas=1e-10)
    return np.array(theta.value)


def check(model, log):
    w, t, prior, mu, bodies, names = problem(model, log)
    ours = np.array(run_json("identify", model, "--data", log, "--physical", "--json")["estimate"])
    theirs = clarabel(w, t, prior, mu, bodies)
    c_ours, c_theirs = cost(w, t, prior, mu, ours), cost(w, t, prior, mu, theirs)
    smallest = []
    for b in range(bodies):
        lam = np.linalg.eigvalsh(np.array(pseudo_inertia(ours[10 * b:10 * b + 10])))
        smallest.append(lam.min() / max(lam.max(), 1e-300))
    excess = (c_ours - c_theirs) / c_theirs
    k = int(np.argmax(np.abs(ours - theirs)))
    print(f"{os.path.basename(model)} {os.path.basename(log)}: {len(t)} rows; cost dynreg {c_ours:.12g}, "
          f"Clarabel {c_theirs:.12g} (dynreg {excess:+.2e} relative); smallest eigenvalue / largest "
          f"{min(smallest):.2e}; largest estimate difference {abs(ours[k] - theirs[k]):.2e} ({names[k]})")
    return excess <= 1e-7 and min(smallest) >= -1e-9


if __name__ == "__main__":
    args = sys.argv[1:]
    if args[:1] == ["--synthetic"]:
        random = int(args[2]) if args[1:2] == ["--random"] else 0
        directory = tempfile.mkdtemp()
        args = []
        for k, (name, samples, noise, seed, factor) in enumerate(SYNTHETIC):
            model = os.path.join(ROOT, "models", name)
            log = os.path.join(directory, f"{k}-{name}.csv")
            synthetic_log(model, samples, noise, seed, factor, log)
            args += [model, log]
        if random:
            from crosscheck_pinocchio import random_urdf
            rng = np.random.default_rng(2024)
            for k in range(random):
                model = os.path.join(directory, f"random{k}.urdf")
                with open(model, "w") as f:
                    f.write(random_urdf(rng, 4 + k))
                log = model + ".csv"
                synthetic_log(model, 600, 0.3, 10 + k, 1.15, log)
                args += [model, log]
    if not args or len(args) % 2:
        raise SystemExit(__doc__)
    results = [check(args[i], args[i + 1]) for i in range(0, len(args), 2)]
    sys.exit(0 if all(results) else 1)
