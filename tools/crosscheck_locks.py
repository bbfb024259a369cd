#!/usr/bin/env python3
"""Optional cross-check of `dynreg eval --lock` against Pinocchio's
`buildReducedModel` (pip install pin). Not part of CI.

    python3 tools/crosscheck_locks.py [--trials N] URDF ...

For each URDF (mimic joints read as independent joints by both), N times:
two random joints are locked at random positions in
both libraries, and the torques of the reduced models are compared at five
random states. Pinocchio 4.1 refuses to reduce some models (frames with the
same name); those trials are reported and skipped. Exits non-zero when the
worst relative error exceeds 1e-9.
"""
import argparse, json, os, subprocess, sys, tempfile
import numpy as np
import pinocchio as pin

from crosscheck_generated import DYNREG, configuration, relative_error


def reduced(full, values):
    q0 = pin.neutral(full)
    for name, v in values.items():
        joint = full.joints[full.getJointId(name)]
        if joint.nq == 2:  # continuous: (cos, sin)
            q0[joint.idx_q:joint.idx_q + 2] = [np.cos(v), np.sin(v)]
        else:
            q0[joint.idx_q] = v
    return pin.buildReducedModel(full, [full.getJointId(n) for n in values], q0)


def trial(path, full, rng):
    names = [full.names[i] for i in range(1, full.njoints)]
    locked = rng.choice(names, size=min(2, len(names) - 1), replace=False)
    values = {str(n): float(rng.uniform(-1, 1)) for n in locked}
    model = reduced(full, values)
    data = model.createData()
    n = model.nv
    states = [{k: rng.uniform(-2, 2, n).tolist() for k in ("q", "qd", "qdd")} for _ in range(5)]
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(states, f)
    locks = sum([["--lock", f"{name}={v!r}"] for name, v in values.items()], [])
    run = subprocess.run([DYNREG, "eval", path, "--states", f.name, "--json", "--mimic", "independent"] + locks,
                         capture_output=True, text=True, check=True)
    os.unlink(f.name)
    out = json.loads(run.stdout)
    if out["joint_names"] != [model.names[i] for i in range(1, model.njoints)]:
        raise SystemExit(f"{path}: joint order differs from Pinocchio's")
    worst = 0.0
    for s in out["states"]:
        tau = pin.rnea(model, data, configuration(model, np.array(s["q"])), np.array(s["qd"]), np.array(s["qdd"]))
        worst = max(worst, relative_error(s["tau"], tau))
    return worst


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("urdf", nargs="+")
    ap.add_argument("--trials", type=int, default=3)
    args = ap.parse_args()
    rng = np.random.default_rng(2026)
    total = 0.0
    for path in args.urdf:
        full = pin.buildModelFromUrdf(path)
        worst, done = 0.0, 0
        for _ in range(args.trials):
            try:
                worst = max(worst, trial(path, full, rng))
                done += 1
            except ValueError as e:
                print(os.path.basename(path), "trial skipped, Pinocchio refuses to reduce:", e)
        total = max(total, worst)
        print(f"{os.path.basename(path)}: {done} trials, tau {worst:.1e}")
    print(f"worst over all: tau {total:.1e}")
    sys.exit(0 if total < 1e-9 else 1)


if __name__ == "__main__":
    main()
