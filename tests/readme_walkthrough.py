#!/usr/bin/env python3
"""README.md's five-minute walkthrough runs as written.

Takes the shell block of the README's section "Your own robot in five minutes",
runs it with bash -e in a fresh temporary folder where `build/bin/calib` is the
binary under test and `models/` and `examples/` are the source tree's, and
checks that each step left what the README says it writes: the plan's poses,
the simulated dataset, the calibrated robot.urdf and report.html, and the
compensated targets with one row per planned pose.

Usage: tests/readme_walkthrough.py SOURCE_DIR CALIB_BINARY
"""
import csv
import os
import re
import subprocess
import sys
import tempfile


def walkthrough(readme):
    text = open(readme, encoding="utf-8").read()
    parts = text.split("## Your own robot in five minutes")
    if len(parts) != 2:
        sys.exit(f"{readme}: no single section 'Your own robot in five minutes'")
    section = parts[1].split("\n## ")[0]
    blocks = re.findall(r"```sh\n(.*?)```", section, re.S)
    if len(blocks) != 1:
        sys.exit(f"{readme}: the walkthrough should have one sh block, has {len(blocks)}")
    return blocks[0]


def rows_of(path):
    """The rows of a CSV the engine wrote, by its header ('#' comment lines skipped)."""
    with open(path, encoding="utf-8") as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def main():
    source, calib = sys.argv[1], sys.argv[2]
    script = walkthrough(os.path.join(source, "README.md"))
    with tempfile.TemporaryDirectory(prefix="calib-walkthrough-") as tmp:
        os.makedirs(os.path.join(tmp, "build", "bin"))
        os.symlink(calib, os.path.join(tmp, "build", "bin", "calib"))
        for name in ("models", "examples"):
            os.symlink(os.path.join(source, name), os.path.join(tmp, name))
        r = subprocess.run(["bash", "-e", "-c", script], cwd=tmp, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"the README's walkthrough failed (exit {r.returncode}):\n{r.stdout[-3000:]}{r.stderr[-3000:]}")
        expected = ["my_plan/poses/poses_030.csv", "my_tracker/dataset.json", "my_calibration/robot.urdf",
                    "my_calibration/report.html", "my_targets_compensated.csv"]
        missing = [f for f in expected if not os.path.isfile(os.path.join(tmp, f))]
        if missing:
            sys.exit(f"the walkthrough ran but did not write {', '.join(missing)}")
        poses = len(rows_of(os.path.join(tmp, "my_plan/poses/poses_030.csv")))
        rows = rows_of(os.path.join(tmp, "my_targets_compensated.csv"))
        if len(rows) != poses or any(row.get("ok") != "1" for row in rows):
            sys.exit(f"compensated targets: {len(rows)} rows for {poses} poses, "
                     f"{sum(row.get('ok') != '1' for row in rows)} not reached")
    print(f"the README's walkthrough ran as written: {poses} targets compensated")


if __name__ == "__main__":
    main()
