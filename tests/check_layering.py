#!/usr/bin/env python3
"""The dependency direction, checked on the includes of every source file:

    models <- problems <- datasets <- calib/engine <- calib/analysis <- calib/report, calib/seeds <- calib/cli

A folder may include its own layer and those below it, never one above. A
measurement kind lives in a folder of its own (problems/<kind>/,
datasets/<kind>/) and includes no other kind's folder, unless the build says
it uses that kind (--kind-uses closed_loop:skin_touch, from CMakeLists.txt's
CALIB_KIND_USES). What several kinds share (problems/ and datasets/ outside a
kind's folder: problems/point/, the point-at-the-end-of-a-path kinds' common
part, datasets/io/, datasets/simulators/) and the engine include no kind's
folder at all.

Usage: check_layering.py SOURCE_DIR [--kind-uses A:B,...] [--expect-violations N]
prints each violation; exits 1 on any (with --expect-violations: unless there
are exactly N, the negative control's count).
"""
import argparse
import pathlib
import re
import sys

LAYERS = ["models", "problems", "datasets", "calib/engine", "calib/analysis", "calib/report", "calib/seeds",
          "calib/cli"]
# What each layer may include (itself included).
ALLOWED = {
    "models": {"models"},
    "problems": {"models", "problems"},
    "datasets": {"models", "problems", "datasets"},
    "calib/engine": {"models", "problems", "datasets", "calib/engine"},
    "calib/analysis": {"models", "problems", "datasets", "calib/engine", "calib/analysis"},
    "calib/report": {"models", "problems", "datasets", "calib/engine", "calib/analysis", "calib/report"},
    "calib/seeds": {"models", "problems", "datasets", "calib/engine", "calib/analysis", "calib/seeds"},
    "calib/cli": set(LAYERS),
}
SHARED = {"problems": {"point"}, "datasets": {"io", "simulators", "data"}}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def layer_of(path):
    for layer in sorted(LAYERS, key=len, reverse=True):
        if path == layer or path.startswith(layer + "/"):
            return layer
    return None


def kind_of(path):
    """('problems', 'planar') for problems/planar/x.h; None outside kind folders."""
    parts = path.split("/")
    if len(parts) >= 3 and parts[0] in SHARED and parts[1] not in SHARED[parts[0]]:
        return parts[0], parts[1]
    return None


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("root")
    parser.add_argument("--kind-uses", default="")
    parser.add_argument("--expect-violations", type=int, default=None)
    args = parser.parse_args()
    uses = {tuple(pair.split(":")) for pair in args.kind_uses.split(",") if pair}
    root = pathlib.Path(args.root)
    bad = []
    for f in sorted(root.glob("**/*")):
        if f.suffix not in (".h", ".cc") or "build" in f.relative_to(root).parts[0]:
            continue
        rel = f.relative_to(root).as_posix()
        layer = layer_of(rel)
        if layer is None:
            continue
        kind = kind_of(rel)
        for n, line in enumerate(f.read_text(errors="replace").splitlines(), 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            target = m.group(1)
            target_layer = layer_of(target)
            if target_layer is None:
                continue  # generated headers, system-like includes
            if target_layer not in ALLOWED[layer]:
                bad.append(f"{rel}:{n}: {layer} includes {target} ({target_layer} is above it)")
            other = kind_of(target)
            if other is None:
                continue
            if kind and other[1] != kind[1] and (kind[1], other[1]) not in uses:
                bad.append(f"{rel}:{n}: kind '{kind[1]}' includes another kind's {target}"
                           f" (declare it in CALIB_KIND_USES if it must)")
            elif not kind and layer in ("problems", "datasets", "calib/engine"):
                bad.append(f"{rel}:{n}: {layer} (shared by every kind) includes kind '{other[1]}' ({target})")
    for b in bad:
        print(b)
    print(f"layering: {len(bad)} violation(s)")
    if args.expect_violations is not None:
        return 0 if len(bad) == args.expect_violations else 1
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
