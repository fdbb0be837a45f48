#!/usr/bin/env python3
"""The dependency direction, checked on the includes of every source file:

    models <- problems <- datasets <- calib/engine <- calib/analysis <- calib/report, calib/seeds <- calib/cli

A folder may include its own layer and those below it, never one above. A
measurement kind lives in a folder of its own (problems/<kind>/,
datasets/<kind>/) and includes no other kind's folder (problems/point/, the
point-at-the-end-of-a-path machinery several kinds share, is not a kind).
Usage: check_layering.py SOURCE_DIR; prints each violation, exits 1 on any.
"""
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
    root = pathlib.Path(sys.argv[1])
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
            if kind and other and other[1] != kind[1]:
                bad.append(f"{rel}:{n}: kind '{kind[1]}' includes another kind's {target}")
    for b in bad:
        print(b)
    print(f"layering: {len(bad)} violation(s)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
