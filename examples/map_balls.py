#!/usr/bin/env python3
"""Held-out balls for a style map: N balls on segments between two random hit balls of the
map (radius 1 cm), written as a target file. Used for the 200-ball figure in BENCHMARKS.md:

    python3 examples/map_balls.py map.json 200 > t200.json
    sdmp-sweep --target t200.json --map map.json --trajectory out/b.csv --out out/result.json --quiet
"""
import json
import random
import sys

path, n = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 200
random.seed(1)
hits = [b for b in json.load(open(path))["balls"] if b.get("style")]
out = []
for _ in range(n):
    a, c = random.sample(hits, 2)
    w = random.random()
    p = [a["position"][k] * w + c["position"][k] * (1 - w) for k in range(3)]
    out.append({"ball": {"position": p, "radius": 0.01}})
json.dump(out, sys.stdout)
