#!/usr/bin/env python3
"""Optional end-to-end check of `dynreg excite` and `dynreg identify` against
Pinocchio (pip install pin). Not part of CI.

    python3 tools/crosscheck_identify.py [--noise SIGMA] URDF ...

For each URDF (mimic joints read as independent, as Pinocchio reads them
without its mimic option): `dynreg excite --csv` writes one period of an excitation
trajectory (400 samples, torques zero); its torques are replaced by
Pinocchio's `rnea` at the same states (plus Gaussian noise of SIGMA N·m,
default 0); `dynreg identify --json` estimates the base parameters from
that log. Without noise the estimate must equal the model's own base
parameters (what `identify` returns on the torques of `dynreg eval`) to
1e-8 relative; with noise its errors over its own standard deviations
must have an RMS within 0.5 of 1 (calibrated), and the residual RMS must
be SIGMA within 20 %. With `--physical` the Pinocchio log is also
identified with `--physical`: its residual RMS must be below 1e-6 N·m
without noise (the models' bodies are realisable, so their own parameters
are a consistent exact fit), SIGMA within 20 % with noise, and every
body's smallest pseudo-inertia eigenvalue above −1e-12.
"""
import argparse, json, os, subprocess, sys, tempfile
import numpy as np
import pinocchio as pin

import dynreg_logs as logs
from crosscheck_generated import configuration

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DYNREG = os.path.join(ROOT, "target", "release", "dynreg")


def identify(path, data, *extra):
    run = subprocess.run([DYNREG, "identify", path, "--data", data, "--json", "--mimic", "independent", *extra],
                         capture_output=True, text=True, check=True)
    return json.loads(run.stdout)


def dynreg_log(path, log, out):
    """The log with dynreg's own torques (`eval`) in place of excite's zeros."""
    rows, names, states = logs.read(log)
    for row, state in zip(rows, logs.evaluate(path, states, "--mimic", "independent")["states"]):
        for n, t in zip(names, state["tau"]):
            row[f"tau_{n}"] = repr(float(t))
    logs.write(out, rows)


def pinocchio_log(path, log, out, noise, rng):
    model = pin.buildModelFromUrdf(path)
    data = model.createData()
    names = [model.names[i] for i in range(1, model.njoints)]
    rows, _, _ = logs.read(log)
    for row in rows:
        q, qd, qdd = (np.array([float(row[f"{k}_{n}"]) for n in names]) for k in ("q", "qd", "qdd"))
        tau = pin.rnea(model, data, configuration(model, q), qd, qdd) + noise * rng.standard_normal(model.nv)
        for n, t in zip(names, tau):
            row[f"tau_{n}"] = repr(float(t))
    logs.write(out, rows)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("urdf", nargs="+")
    ap.add_argument("--noise", type=float, default=0.0)
    ap.add_argument("--physical", action="store_true")
    args = ap.parse_args()
    rng = np.random.default_rng(2026)
    bad = 0
    for path in args.urdf:
        tmp = tempfile.mkdtemp()
        log, own_log = os.path.join(tmp, "excite.csv"), os.path.join(tmp, "dynreg.csv")
        pin_log = os.path.join(tmp, "pinocchio.csv")
        subprocess.run([DYNREG, "excite", path, "--samples", "400", "--iterations", "100", "--mimic", "independent", "--csv", log],
                       capture_output=True, check=True)
        dynreg_log(path, log, own_log)
        own = identify(path, own_log, "--ordinary")
        pinocchio_log(path, log, pin_log, args.noise, rng)
        fit = identify(path, pin_log, "--ordinary")
        theta, est, std = (np.array(x) for x in (own["estimate"], fit["estimate"], fit["std_dev"]))
        if args.noise == 0.0:
            err = np.max(np.abs(est - theta)) / max(np.max(np.abs(theta)), 1e-300)
            ok = err < 1e-8
            detail = f"estimate vs model θ_b: {err:.1e}"
        else:
            z = (est - theta) / std
            rms = np.array(fit["residual_rms_per_joint"])
            # Calibrated standard deviations: z ~ N(0, 1), so its RMS is 1.
            ok = abs(np.sqrt(np.mean(z**2)) - 1) < 0.5 and np.all(np.abs(rms / args.noise - 1) < 0.2)
            detail = (f"(θ̂ − θ_b)/σ RMS {np.sqrt(np.mean(z**2)):.2f}, worst {np.max(np.abs(z)):.2f}, "
                      f"residual RMS / noise {rms.min() / args.noise:.2f}–{rms.max() / args.noise:.2f}")
        if args.physical:
            physical = identify(path, pin_log, "--physical")
            rms = np.array(physical["residual_rms_per_joint"])
            lowest = min(physical["pseudo_inertia_min_eigenvalue"])
            fits = rms.max() < 1e-6 if args.noise == 0.0 else np.all(np.abs(rms / args.noise - 1) < 0.2)
            ok = ok and fits and lowest > -1e-12
            detail += f"; --physical residual RMS {rms.min():.1e}–{rms.max():.1e} N·m, smallest eigenvalue {lowest:.1e}"
        bad += not ok
        print(f"{os.path.basename(path)}: {len(theta)} base parameters, condition {fit['condition_number']:.0f}, "
              f"{detail}{'' if ok else '  FAIL'}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
