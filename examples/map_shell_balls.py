#!/usr/bin/env python3
"""Balls just outside a style map's box: N balls drawn uniformly in the box grown by M
metres on every side, keeping only those outside the box itself (radius 1 cm), written as
a target file. Used for the grown-map figures in BENCHMARKS.md:

    python3 examples/map_shell_balls.py map.json 100 0.04 > shell.json
    sdmp-sweep --target shell.json --map map.json --out r.json --quiet
"""
import json
import random
import sys

path = sys.argv[1]
n = int(sys.argv[2]) if len(sys.argv) > 2 else 100
m = float(sys.argv[3]) if len(sys.argv) > 3 else 0.04
random.seed(1)
box = json.load(open(path))["build"]["box"]
lo, hi = box["min"], box["max"]
out = []
while len(out) < n:
    p = [random.uniform(lo[k] - m, hi[k] + m) for k in range(3)]
    if all(lo[k] <= p[k] <= hi[k] for k in range(3)):
        continue
    out.append({"ball": {"position": p, "radius": 0.01}})
json.dump(out, sys.stdout)
