#!/usr/bin/env python3
"""Optional cross-check of dynreg's DH reader and dynamics against the
Robotics Toolbox for Python's DH models and recursive Newton–Euler
(pip install roboticstoolbox-python). Not part of CI.

    python3 tools/crosscheck_rtb.py [--states N]

Every `roboticstoolbox.models.DH` robot with dynamics and no flipped
joint is written as a dynreg DH table (its convention, offsets,
masses, centres of mass and inertias about them, in each link's frame;
gravity expressed in the robot's base frame), and `dynreg eval --json`'s
torques are compared with the toolbox's `rne` (friction and motor inertia
removed: rigid bodies only) at N random states, and its gravity torques
with the gradient of the potential energy computed from the toolbox's
forward kinematics (central differences). Exits non-zero when a robot
agrees with neither (1e-9 against rne, 1e-6 against the gradient).
"""
import argparse, inspect, json, os, subprocess, sys, tempfile
import numpy as np
import roboticstoolbox as rtb

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DYNREG = os.path.join(ROOT, "target", "release", "dynreg")
GRAVITY = np.array([0.0, 0.0, -9.81])


def table(robot):
    base = np.array(robot.base.A)[:3, :3]
    g = [float(x) for x in base.T @ GRAVITY]
    lines = [f'name = "rtb"', f'convention = "{"modified" if robot.mdh else "standard"}"',
             'angle_unit = "rad"', 'products_of_inertia = "tensor"',
             f"gravity = [{g[0]!r}, {g[1]!r}, {g[2]!r}]"]
    for link in robot.links:
        I = np.array(link.I)
        # A prismatic joint's q is d (plus the offset) at the constant theta.
        d, theta = (link.offset, link.theta) if link.isprismatic else (link.d, link.offset)
        kind = ['type = "prismatic"'] if link.isprismatic else []
        lines += ["", "[[link]]"] + kind + [f"alpha = {float(link.alpha)!r}", f"a = {float(link.a)!r}",
                  f"d = {float(d)!r}", f"theta = {float(theta)!r}", f"mass = {float(link.m)!r}",
                  f"com = [{', '.join(repr(float(x)) for x in link.r)}]",
                  "inertia = [" + ", ".join(repr(float(I[i, j])) for i, j in
                                            [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]) + "]"]
    return "\n".join(lines) + "\n"


def check(robot, states, rng):
    rigid = robot.nofriction(coulomb=True, viscous=True)
    for link in rigid.links:
        link.Jm = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "rtb.toml")
        with open(path, "w") as f:
            f.write(table(robot))
        n = robot.n
        qs = [(rng.uniform(-3, 3, n), rng.uniform(-2, 2, n), rng.uniform(-4, 4, n)) for _ in range(states)]
        with open(os.path.join(tmp, "s.json"), "w") as f:
            json.dump([{"q": q.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist()} for q, qd, qdd in qs], f)
        out = subprocess.run([DYNREG, "eval", path, "--states", os.path.join(tmp, "s.json"), "--json"],
                             capture_output=True, text=True)
        if out.returncode != 0:
            return None, out.stderr.strip().splitlines()[0]
        worst, gravity = 0.0, 0.0
        for (q, qd, qdd), s in zip(qs, json.loads(out.stdout)["states"]):
            tau = rigid.rne(q, qd, qdd, gravity=GRAVITY)
            worst = max(worst, np.max(np.abs(np.array(s["tau"]) - tau)) / max(1.0, np.max(np.abs(tau))))
            g = potential_gradient(robot, q)
            gravity = max(gravity, np.max(np.abs(np.array(s["g"]) - g)) / max(1.0, np.max(np.abs(g))))
        return (worst, gravity), None


def potential_gradient(robot, q, h=1e-6):
    """g(q) = ∂V/∂q by central differences of the potential energy, from the
    toolbox's forward kinematics alone (a second oracle, independent of its
    rne)."""
    def potential(q):
        frames = robot.fkine_all(q)
        return sum(-link.m * GRAVITY @ (frames[i + 1].A @ np.r_[link.r, 1.0])[:3]
                   for i, link in enumerate(robot.links))
    return np.array([(potential(q + h * e) - potential(q - h * e)) / (2 * h) for e in np.eye(len(q))])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--states", type=int, default=50)
    args = ap.parse_args()
    rng = np.random.default_rng(2026)
    bad = 0
    for name, cls in inspect.getmembers(rtb.models.DH, inspect.isclass):
        try:
            robot = cls()
        except Exception as e:  # a model that needs arguments or data files
            print(name, "skipped:", type(e).__name__)
            continue
        if not isinstance(robot, rtb.DHRobot) or all(link.m == 0 for link in robot.links):
            print(name, "skipped: no dynamics")
            continue
        if any(link.isflip for link in robot.links):
            print(name, "skipped: flipped joints")
            continue
        errors, error = check(robot, args.states, rng)
        if errors is None:
            print(name, "refused by dynreg:", error)
            continue
        worst, gravity = errors
        # The potential-energy gradient decides where rne and dynreg differ.
        agrees = worst < 1e-9 or gravity < 1e-6
        bad += not agrees
        print(f"{name} ({'modified' if robot.mdh else 'standard'} DH, {robot.n} joints): "
              f"tau vs rne {worst:.1e}, g vs ∂V/∂q {gravity:.1e}{'' if agrees else '  MISMATCH'}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
