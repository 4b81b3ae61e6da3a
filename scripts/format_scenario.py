#!/usr/bin/env python3
"""Rewrites scenario JSON files in place with each matrix row on one line (the layout of
assets/presets): python3 scripts/format_scenario.py FILE..."""
import json
import sys


def fmt(v, indent=0):
    pad = "  " * indent
    if isinstance(v, dict):
        items = [f'{pad}  {json.dumps(k)}: {fmt(x, indent + 1).lstrip()}' for k, x in v.items()]
        return pad + "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(v, list) and v and all(isinstance(r, list) for r in v):
        rows = [pad + "  " + json.dumps(r) for r in v]
        return pad + "[\n" + ",\n".join(rows) + "\n" + pad + "]"
    return pad + json.dumps(v)


for path in sys.argv[1:]:
    data = json.load(open(path))
    open(path, "w").write(fmt(data) + "\n")
