#!/usr/bin/env python3
"""Compare the JSON outputs of two calib run folders, timings aside.

    scripts/compare_results.py BEFORE_DIR AFTER_DIR [--rtol 1e-12] [--files result.json,identifiability.json]

Prints every difference (path, before, after) beyond the relative tolerance
and exits 1 when there is one. Keys that record time or the writer
(time_s, written_utc, writer, ...) are ignored; so are file paths.
"""
import argparse
import json
import math
import sys

IGNORED = {"time_s", "written_utc", "writer"}


def walk(a, b, path, rtol, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in IGNORED:
                continue
            if k not in a or k not in b:
                out.append((f"{path}.{k}", a.get(k, "<missing>"), b.get(k, "<missing>")))
                continue
            walk(a[k], b[k], f"{path}.{k}", rtol, out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append((path + " (length)", len(a), len(b)))
            return
        for i, (x, y) in enumerate(zip(a, b)):
            walk(x, y, f"{path}[{i}]", rtol, out)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        if a == b:
            return
        if math.isfinite(a) and math.isfinite(b) and abs(a - b) <= rtol * max(abs(a), abs(b), 1e-300):
            return
        out.append((path, a, b))
    elif a != b:
        out.append((path, a, b))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("before")
    p.add_argument("after")
    p.add_argument("--rtol", type=float, default=1e-12)
    p.add_argument("--files", default="result.json,identifiability.json")
    args = p.parse_args()
    diffs = []
    for name in args.files.split(","):
        with open(f"{args.before}/{name}") as f:
            a = json.load(f)
        with open(f"{args.after}/{name}") as f:
            b = json.load(f)
        walk(a, b, name, args.rtol, diffs)
    for path, x, y in diffs:
        print(f"{path}: {json.dumps(x)[:80]} -> {json.dumps(y)[:80]}")
    print(f"{len(diffs)} difference(s) between {args.before} and {args.after}")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
