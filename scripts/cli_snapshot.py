#!/usr/bin/env python3
"""Snapshot of every CLI command on every preset, to show a refactor changes no answer.

    python3 scripts/cli_snapshot.py capture DIR [--cli target/release/sporadic-cli]
    python3 scripts/cli_snapshot.py compare DIR_BEFORE DIR_AFTER [--numeric]

`capture` runs each command below on each preset and writes DIR/<preset>.<command>.out
(stdout as printed, then a line with the exit status). Wall-clock fields (`solve_time`, the
solver's own timer) are the only run-to-run differences; `compare` blanks them, then
reports every file that differs, with the first differing JSON keys. With --numeric it
reports, per differing file, the largest relative difference of any number instead (for
changes that are expected to move only rounding).
"""
import json
import os
import re
import subprocess
import sys

PRESETS = ["example1", "example1-published", "example2", "example2-published",
           "ramp-double-integrator", "two-output"]
SIM = ["--paths", "64", "--horizon", "4", "--threads", "1"]
COMMANDS = {
    "check": ["check"],
    "synth": ["synth"],
    "synth-lambda1": ["synth", "--sampling-rate", "1"],
    "max-decay": ["max-decay"],
    "min-rate": ["min-rate", "--decay-rate", "0.1"],
    "curve": ["curve", "--decay-from", "0.02", "--decay-to", "0.12", "--points", "4", "--threads", "1"],
    "verify": ["verify"],
    "simulate": ["simulate", *SIM, "--displayed-paths", "2"],
    "simulate-zoh": ["simulate", *SIM, "--baseline", "zoh", "--displayed-paths", "1"],
    "simulate-periodic": ["simulate", *SIM, "--process", "periodic", "--displayed-paths", "1"],
    "simulate-csv": ["simulate", *SIM, "--format", "csv"],
}
TIMERS = re.compile(r'"solve_time":[-0-9.eE+]+')


def capture(out, cli):
    os.makedirs(out, exist_ok=True)
    for preset in PRESETS:
        path = f"assets/presets/{preset}.json"
        for name, args in COMMANDS.items():
            r = subprocess.run([cli, args[0], path, *args[1:]], capture_output=True, text=True)
            with open(f"{out}/{preset}.{name}.out", "w") as f:
                f.write(r.stdout)
                f.write(f"\n# exit {r.returncode}\n# stderr-last: {r.stderr.strip().splitlines()[-1:]}\n")
            print(f"{preset} {name}: exit {r.returncode}", file=sys.stderr)


def keys_differing(a, b, path=""):
    if type(a) is not type(b):
        return [path or "."]
    if isinstance(a, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{path}.{k}")
            else:
                out += keys_differing(a[k], b[k], f"{path}.{k}")
        return out
    if isinstance(a, list):
        if len(a) != len(b):
            return [f"{path}[len]"]
        out = []
        for i, (x, y) in enumerate(zip(a, b)):
            out += keys_differing(x, y, f"{path}[{i}]")
            if len(out) > 5:
                break
        return out
    return [] if a == b else [path]


def numbers(v, path=""):
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return
    if isinstance(v, (int, float)):
        yield path, float(v)
    elif isinstance(v, dict):
        for k in v:
            yield from numbers(v[k], f"{path}.{k}")
    elif isinstance(v, list):
        for i, x in enumerate(v):
            yield from numbers(x, f"{path}[{i}]")


def largest_relative_difference(a, b):
    na, nb = dict(numbers(a)), dict(numbers(b))
    worst, where = 0.0, ""
    for k in na.keys() & nb.keys():
        x, y = na[k], nb[k]
        d = abs(x - y) / max(abs(x), abs(y), 1e-300) if x != y else 0.0
        if d > worst:
            worst, where = d, k
    return worst, where, sorted(na.keys() ^ nb.keys())[:5]


def compare(before, after, numeric=False):
    names = sorted(set(os.listdir(before)) | set(os.listdir(after)))
    same = 0
    for n in names:
        try:
            a = TIMERS.sub('"solve_time":0', open(f"{before}/{n}").read())
            b = TIMERS.sub('"solve_time":0', open(f"{after}/{n}").read())
        except FileNotFoundError:
            print(f"MISSING {n}")
            continue
        if a == b:
            same += 1
            continue
        detail = ""
        try:
            ja = json.loads(a.split("\n# exit")[0])
            jb = json.loads(b.split("\n# exit")[0])
            detail = ", ".join(keys_differing(ja, jb)[:8])
            if numeric:
                worst, where, missing = largest_relative_difference(ja, jb)
                detail = f"largest relative difference {worst:.1e} at {where}" + (
                    f"; keys only on one side: {missing}" if missing else "")
        except ValueError:
            la, lb = a.splitlines(), b.splitlines()
            first = next((i for i, (x, y) in enumerate(zip(la, lb)) if x != y), min(len(la), len(lb)))
            detail = f"line {first + 1}"
        print(f"DIFFERS {n}: {detail}")
    print(f"{same} of {len(names)} identical (solver timers blanked)")


if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[1] == "capture":
        cli = "target/release/sporadic-cli"
        if "--cli" in sys.argv:
            cli = sys.argv[sys.argv.index("--cli") + 1]
        capture(sys.argv[2], cli)
    elif len(sys.argv) in (4, 5) and sys.argv[1] == "compare":
        compare(sys.argv[2], sys.argv[3], numeric="--numeric" in sys.argv)
    else:
        print(__doc__)
        sys.exit(2)
