#!/usr/bin/env python3
"""The seed-1 figures README.md states, from the jobs as shipped.

Runs `calib run examples/seed1/exp1.json` (the bundled self-touch dataset) into
a folder of its own under the system's temporary folder, and prints each
figure as the README words it. With --check README.md it instead looks for
every printed phrase in that file and exits 1 naming the ones it lacks, so the
README cannot drift from what the job gives (tests/CMakeLists.txt runs it).

Usage: scripts/readme_figures.py [--calib build/bin/calib] [--check README.md]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile


def sig(x, digits=4):
    """x to `digits` significant digits, as the README writes it."""
    return f"{x:.{digits}g}" if abs(x) >= 1e-3 else f"{x:.{digits - 1}e}".replace("e-0", "e-")


def figures(calib, root):
    with tempfile.TemporaryDirectory(prefix="calib-readme-") as tmp:
        out = os.path.join(tmp, "exp1")
        job = os.path.join(root, "examples", "seed1", "exp1.json")
        r = subprocess.run([calib, "run", job, "--out", out, "--quiet", "--noplots"], capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"readme_figures: calib run {job} failed ({r.returncode}):\n{r.stdout}{r.stderr}")
        ident = json.load(open(os.path.join(out, "identifiability.json")))
        result = json.load(open(os.path.join(out, "result.json")))
    o = {k: v["value"] for k, v in ident["observability_identifiable_set"].items()}
    cov = ident["covariance"]
    pos = cov["position_std_m"]
    check = result["metrics"]["truth_check"]
    dependent = [d["name"] for d in ident["dependent"]]
    bias = result.get("bias_correction", {})
    before, after = result["metrics"]["before"], result["metrics"]["after"]
    return [
        f"| Exp 1 (CAD) | 0.0226 | 0.0208 | {before['mean_m']:.4f} | {after['mean_m']:.4f} | "
        f"{before['held_out']['mean_m']:.4f} → {after['held_out']['mean_m']:.4f} |",
        f"| Exp 1 | {before['parameter_error']['length_rms_m']:.4f} → {after['parameter_error']['length_rms_m']:.4f} | "
        f"{before['parameter_error']['angle_rms_rad']:.4f} → {after['parameter_error']['angle_rms_rad']:.4f} |",
        f"falls from 1 cm to {after['held_out']['mean_m'] * 1e3:.2f} mm",
        f"rank {ident['rank']} of {ident['num_parameters']}",
        f"`{dependent[0]}` is the dependent one",
        f"O1 = {sig(o['O1'])}, O2 = {sig(o['O2'])}, O3 = {sig(o['O3'])}, O4 = {sig(o['O4'], 3)}, O5 = {sig(o['O5'])}",
        f"{pos['mean'] * 1e3:.2f} mm mean, {pos['max'] * 1e3:.2f} mm max",
        f"variance factor 2·cost/(m − n) = {cov['variance_factor']:.2f}",
        f"z rms {check['z_rms']:.2f}, {check['beyond_3_sigma']} of {check['count']} beyond 3σ",
        f"bias correction from {bias.get('converged', 0)} redrawn datasets",
    ]


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--calib", default=os.path.join(root, "build", "bin", "calib"))
    p.add_argument("--check", metavar="README", help="exit 1 unless every figure appears in this file")
    a = p.parse_args()
    lines = figures(a.calib, root)
    if not a.check:
        print("\n".join(lines))
        return
    text = " ".join(open(a.check, encoding="utf-8").read().split())  # line breaks as spaces
    missing = [line for line in lines if line not in text]
    for line in missing:
        print(f"{a.check}: does not state '{line}' (what examples/seed1/exp1.json gives now)", file=sys.stderr)
    if missing:
        sys.exit(1)
    print(f"{a.check}: all {len(lines)} seed-1 figures are those of the job as shipped")


if __name__ == "__main__":
    main()
