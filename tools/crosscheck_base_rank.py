#!/usr/bin/env python3
"""Optional cross-check of `dynreg info --base` against the numerical rank of
Pinocchio's stacked joint torque regressor (pip install pin). Not part of CI.

    python3 tools/crosscheck_base_rank.py [--states N] URDF ...

For each URDF (fixed base, mimic joints read as independent joints by
both), Pinocchio's `computeJointTorqueRegressor` is stacked over N random
states, with the drive columns dynreg adds per joint when the model has
drive terms (rotor inertia q̈_j, viscous q̇_j, Coulomb sign q̇_j on row j)
appended; its columns are scaled to unit norm
and its rank is the number of singular values above 1e-9 of the largest.
The script prints dynreg's base-parameter count, that rank, and the
singular values either side of the gap, and exits non-zero on a mismatch.
"""
import argparse, os, re, subprocess, sys
import numpy as np
import pinocchio as pin

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DYNREG = os.path.join(ROOT, "target", "release", "dynreg")


def dynreg_count(path):
    run = subprocess.run([DYNREG, "info", path, "--base", "--mimic", "independent"], capture_output=True, text=True)
    if run.returncode != 0:
        return None, run.stderr.strip().splitlines()[0]
    m = re.search(r"base parameters: (\d+) of (\d+)", run.stdout)
    return (int(m.group(1)), int(m.group(2))), None


def stacked(model, states, rng, drive):
    data = model.createData()
    nv = model.nv
    rows = []
    for _ in range(states):
        q = pin.randomConfiguration(model, -3 * np.ones(model.nq), 3 * np.ones(model.nq))
        qd, qdd = rng.uniform(-2, 2, nv), rng.uniform(-4, 4, nv)
        Y = np.atleast_2d(pin.computeJointTorqueRegressor(model, data, q, qd, qdd)).reshape(nv, -1)
        columns = [Y] + ([np.diag(qdd), np.diag(qd), np.diag(np.sign(qd))] if drive else [])
        rows.append(np.hstack(columns))
    return np.vstack(rows)


def rank(W):
    norms = np.linalg.norm(W, axis=0)
    W = W[:, norms > 1e-12 * max(norms.max(), 1.0)] / norms[norms > 1e-12 * max(norms.max(), 1.0)]
    s = np.linalg.svd(W, compute_uv=False)
    r = int(np.sum(s > 1e-9 * s[0]))
    below = s[r] / s[0] if r < len(s) else 0.0
    return r, s[r - 1] / s[0], below


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("urdf", nargs="+")
    ap.add_argument("--states", type=int, default=200)
    args = ap.parse_args()
    rng = np.random.default_rng(2026)
    bad = 0
    for path in args.urdf:
        name = os.path.basename(path)
        try:
            model = pin.buildModelFromUrdf(path)
        except ValueError as e:
            print(name, "skipped, Pinocchio refuses it:", e)
            continue
        if model.nv == 0:
            print(name, "skipped: no joint")
            continue
        counts, error = dynreg_count(path)
        if counts is None:
            print(name, "refused by dynreg:", error)
            continue
        # dynreg adds the drive columns when the model has drive terms.
        drive = counts[1] == 10 * (model.njoints - 1) + 3 * model.nv
        r, last, below = rank(stacked(model, args.states, rng, drive))
        ok = r == counts[0]
        bad += not ok
        print(f"{name}: dynreg {counts[0]} of {counts[1]}, rank {r} "
              f"(σ_r/σ_1 {last:.1e}, σ_r+1/σ_1 {below:.1e}){'' if ok else '  MISMATCH'}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
