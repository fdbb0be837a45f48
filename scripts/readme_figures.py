#!/usr/bin/env python3
"""The figures README.md and the user guide state, from the example jobs as shipped.

Runs the example jobs the README's headline table quotes (`calib run` on
examples/seed1/exp1.json, tracker/ur5_urdf.json, seed2/exp1.json,
planar/corner.json, fusion/ur5.json, closed_loop/mix.json; a few seconds in
all), each into a folder of its own under the system's temporary folder, and
from their result.json / identifiability.json makes
  - the README's headline table (the block between the markers
    <!-- readme_figures:begin --> and <!-- readme_figures:end -->), and
  - the seed-1 figures the guide words in its text (docs/reproductions.md,
    docs/analysis.md).
It also draws the README's pictures (docs/images/): two SVGs of the tracker
example's report and a screenshot of that report's first screen (Chromium).
Without options it prints the table and the figures. --write README.md replaces
the README's block with the table (the rest of the file is left as it is) and
redraws the pictures. --check FILE... exits 1
naming every figure that the files given (README.md and the guide's pages) do
not state as the jobs give it now, and every SVG picture that is not the one the
run draws now (the screenshot, which depends on the browser, only for being
there), so that none can drift from the jobs (tests/CMakeLists.txt runs it).

Usage: scripts/readme_figures.py [--calib build/bin/calib] [--write README.md | --check README.md docs/*.md]
"""
import argparse
import glob
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

BEGIN, END = "<!-- readme_figures:begin -->", "<!-- readme_figures:end -->"
# The README shows this run's report: its first screen (a screenshot) and two of its pictures.
PICTURED_JOB = "tracker/ur5_urdf"
PICTURES = {"tracker_error_map.svg": "plots/error_map_tracker.svg",
            "tracker_predicted_accuracy.svg": "plots/predicted_accuracy_reflector.svg"}
SCREENSHOT = "report_first_screen.png"
JOBS = ["seed1/exp1", "tracker/ur5_urdf", "seed2/exp1", "planar/corner", "fusion/ur5", "closed_loop/mix"]


def sig(x, digits=4):
    """x to `digits` significant digits, as the guide writes it."""
    return f"{x:.{digits}g}" if abs(x) >= 1e-3 else f"{x:.{digits - 1}e}".replace("e-0", "e-")


def three(value):
    """`value` with three significant digits and no exponent (as models/base/quantity.h)."""
    if value == 0:
        return "0"
    decimals = max(0, 2 - math.floor(math.log10(abs(value))))
    return f"{value:.{decimals}f}"


def length(metres):
    """A length in the unit that fits: µm below 1 mm, mm below 1 m, else m (as quantity.h)."""
    size = abs(metres)
    if 0 < size < 1e-3:
        return three(metres * 1e6) + " µm"
    if 0 < size < 1:
        return three(metres * 1e3) + " mm"
    return three(metres) + " m"


def run_jobs(calib, root, tmp):
    """Each example job's result.json and identifiability.json, by job name."""
    out = {}
    for job in JOBS:
        folder = os.path.join(tmp, job.replace("/", "_"))
        path = os.path.join(root, "examples", job + ".json")
        plots = [] if job == PICTURED_JOB else ["--noplots"]
        r = subprocess.run([calib, "run", path, "--out", folder, "--quiet"] + plots, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"readme_figures: calib run {path} failed ({r.returncode}):\n{r.stdout}{r.stderr}")
        out[job] = {name: json.load(open(os.path.join(folder, name + ".json"), encoding="utf-8"))
                    for name in ("result", "identifiability")}
        out[job]["folder"] = folder
    return out


def frame(result, name):
    return next(f for f in result["frame_accuracy"]["frames"] if f["name"] == name)


def headline(runs):
    """The README's headline table: one row per example, each number from its run."""
    exp1 = runs["seed1/exp1"]["result"]["metrics"]
    tracker = runs["tracker/ur5_urdf"]["result"]
    tool0 = frame(tracker, "tool0")["measured_region"]
    hand_eye = runs["seed2/exp1"]["result"]["evaluation"]
    corner = runs["planar/corner"]["result"]["metrics"]
    fusion = runs["fusion/ur5"]["result"]["validation"]["datasets"]
    mix = runs["closed_loop/mix"]["result"]["metrics"]
    exp1_check = exp1["truth_check"]
    rows = [
        ("UR5 from its URDF, laser tracker at an unknown pose (`examples/tracker/ur5_urdf.json`)",
         f"reflector on held-out poses {length(tracker['metrics']['before']['held_out']['rms_m'])} → "
         f"{length(tracker['metrics']['after']['held_out']['rms_m'])} rms; tool0 against the truth "
         f"{length(tool0['truth']['nominal_position_rms_m'])} → {length(tool0['truth']['calibrated_position_rms_m'])}",
         "[tracker](docs/tracker.md)"),
        ("iCub self-touch, Roncone et al. 2014 Exp 1: 48 DH values, 300 touches (`examples/seed1/exp1.json`)",
         f"held-out touches against the truth {length(exp1['before']['held_out']['mean_m'])} → "
         f"{length(exp1['after']['held_out']['mean_m'])} mean; estimates against the truth z rms "
         f"{exp1_check['z_rms']:.2f} (1 is honest)",
         "[self-touch](docs/self-touch.md), [reproductions](docs/reproductions.md)"),
        ("WAM arm + stereo head placing a cube, the JPL ARM-S study's Exp 1 (`examples/seed2/exp1.json`)",
         f"placement error {length(hand_eye['uncalibrated_m'])} → {length(hand_eye['hybrid_m'])} "
         f"(model + kNN map; kNN alone {length(hand_eye['knn_m'])}; the paper: 6.8 cm → 2.0 cm)",
         "[cameras](docs/cameras.md)"),
        ("UR5 probe touching the three planes of a corner (`examples/planar/corner.json`)",
         f"held-out probe error {length(corner['before']['held_out']['rms_m'])} → "
         f"{length(corner['after']['held_out']['rms_m'])} rms",
         "[planes and closed loops](docs/planes-closed-loop.md)"),
        ("Tracker and planes in one job (`examples/fusion/ur5.json`), 5-fold cross-validation",
         "; ".join(f"{d['dataset']} {length(d['rms_m'])} measured / {length(d['predicted_rms_m'])} predicted"
                   for d in fusion),
         "[several kinds](docs/fusion.md)"),
        ("iCub skin touches + contacts held while the arms move (`examples/closed_loop/mix.json`)",
         f"held-out touches against the truth {length(mix['before']['held_out']['rms_m'])} → "
         f"{length(mix['after']['held_out']['rms_m'])} rms",
         "[planes and closed loops](docs/planes-closed-loop.md)"),
    ]
    lines = ["| example | result (simulated truth; figures from the run as shipped) | how, in the guide |",
             "|---|---|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    return lines


def seed_one_phrases(run):
    """The seed-1 figures the guide states in its text, worded as there."""
    ident, result = run["identifiability"], run["result"]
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


def block_of(text, name):
    if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
        sys.exit(f"readme_figures: {name} must hold the markers {BEGIN} and {END} once each, in that order")
    return text.index(BEGIN) + len(BEGIN), text.index(END)


def check(files, table, phrases):
    """Names each figure the files do not state; True when all are there."""
    texts = {f: open(f, encoding="utf-8").read() for f in files}
    readme = next((f for f in files if os.path.basename(f) == "README.md"), None)
    ok = True
    if readme:
        start, end = block_of(texts[readme], readme)
        stated = [line for line in texts[readme][start:end].strip().split("\n") if line]
        for line in table:
            if line not in stated:
                print(f"{readme}: the headline table lacks '{line}' (what the jobs give now; "
                      f"scripts/readme_figures.py --write README.md rewrites it)", file=sys.stderr)
                ok = False
    joined = " ".join(" ".join(t.split()) for t in texts.values())  # line breaks as spaces
    for phrase in phrases:
        if phrase not in joined:
            print(f"none of {', '.join(files)} states '{phrase}' (what examples/seed1/exp1.json gives now)",
                  file=sys.stderr)
            ok = False
    return ok


def write_pictures(run, images):
    """The README's pictures from the run: its SVGs copied, its report's first screen shot in Chromium."""
    os.makedirs(images, exist_ok=True)
    for name, source in PICTURES.items():
        shutil.copyfile(os.path.join(run["folder"], source), os.path.join(images, name))
    chromium = shutil.which("chromium")
    if not chromium:
        print("readme_figures: no chromium: the report's screenshot is left as it is", file=sys.stderr)
        return
    report = "file://" + os.path.join(run["folder"], "report.html")
    shot = os.path.join(images, SCREENSHOT)
    subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                    "--window-size=1100,1300", f"--screenshot={shot}", report],
                   capture_output=True, check=True, timeout=120)


def check_pictures(run, images):
    """Names each README picture that is not what the run draws now (the screenshot: only that it exists)."""
    ok = True
    for name, source in PICTURES.items():
        mine = os.path.join(images, name)
        if not os.path.isfile(mine) or open(mine, "rb").read() != open(os.path.join(run["folder"], source), "rb").read():
            print(f"{mine}: not the picture {PICTURED_JOB} draws now (scripts/readme_figures.py --write "
                  f"README.md redraws it)", file=sys.stderr)
            ok = False
    if not os.path.isfile(os.path.join(images, SCREENSHOT)):
        print(f"{os.path.join(images, SCREENSHOT)}: missing", file=sys.stderr)
        ok = False
    return ok


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--calib", default=os.path.join(root, "build", "bin", "calib"))
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--check", nargs="+", metavar="FILE", help="exit 1 unless these files state every figure")
    mode.add_argument("--write", metavar="README", help="rewrite the headline table between the markers")
    a = p.parse_args()
    images = os.path.join(root, "docs", "images")
    with tempfile.TemporaryDirectory(prefix="calib-readme-") as tmp:
        runs = run_jobs(a.calib, root, tmp)
        if a.write:
            write_pictures(runs[PICTURED_JOB], images)
        pictures_ok = check_pictures(runs[PICTURED_JOB], images) if a.check else True
    table, phrases = headline(runs), seed_one_phrases(runs["seed1/exp1"])
    if a.write:
        text = open(a.write, encoding="utf-8").read()
        start, end = block_of(text, a.write)
        new = text[:start] + "\n" + "\n".join(table) + "\n" + text[end:]
        fd, temporary = tempfile.mkstemp(prefix=".readme-figures-", dir=os.path.dirname(os.path.abspath(a.write)))
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(new)
        os.replace(temporary, a.write)
        print(f"{a.write}: headline table rewritten ({len(table) - 2} rows)")
    elif a.check:
        files = [f for pattern in a.check for f in (sorted(glob.glob(pattern)) or [pattern])]
        if not check(files, table, phrases) or not pictures_ok:
            sys.exit(1)
        print(f"{len(table) - 2} headline rows and {len(phrases)} seed-1 figures are those of the jobs as shipped")
    else:
        print("\n".join(table + [""] + phrases))


if __name__ == "__main__":
    main()
