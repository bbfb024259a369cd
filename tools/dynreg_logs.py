"""Identification logs for the optional cross-checks in tools/: reading and
writing the CSV `dynreg identify --data` takes, and `dynreg eval --json` at
a log's states."""
import csv, json, os, subprocess, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DYNREG = os.environ.get("DYNREG_BIN", os.path.join(ROOT, "target", "release", "dynreg"))


def read(path):
    """The rows of a log, its joint names and its states (q, qd, qdd per row)."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    names = [k[2:] for k in rows[0] if k.startswith("q_")]
    states = [{k: [float(row[f"{k}_{n}"]) for n in names] for k in ("q", "qd", "qdd")} for row in rows]
    return rows, names, states


def write(out, rows):
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)


def evaluate(model, states, *extra):
    """`dynreg eval MODEL --states … --json [extra]` at the states."""
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(states, f)
    try:
        run = subprocess.run([DYNREG, "eval", model, "--states", f.name, "--json", *extra],
                             capture_output=True, text=True, check=True)
    finally:
        os.unlink(f.name)
    return json.loads(run.stdout)
