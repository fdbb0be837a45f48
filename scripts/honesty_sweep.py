#!/usr/bin/env python3
"""Is the reported covariance honest on datasets it was not tuned on?

Draws whole datasets from the simulator (truth, touches, skin activation,
encoders: `calib simulate --seed S`) for fresh seeds, calibrates each with the
given jobs (`calib run`), and compares every estimate with its
truth-equivalent by the reported standard deviation:

  pooled rms z      sqrt(sum z^2 / count) over every value and seed (1: honest)
  beyond 3 sigma    count of |z| > 3 against the Gaussian 0.27 %
  mean NEES         e' C^-1 e per seed over the identifiable set (its dimension
                    when honest), with the 95 % band of the mean of N chi-square
                    draws (Wilson-Hilferty)
  biased values     mean z over the seeds beyond +-1 (the same sign every time)

Unlike the Monte Carlo study (`calib`'s monte_carlo, build/bin/cramer_rao),
which redraws the model's own Gaussian noise on fixed poses and so cannot
reveal a wrong noise model, this draws what the simulator's sensors do.

Usage:
  scripts/honesty_sweep.py --work DIR [--calib build/bin/calib] [--seeds 101-120]
      [--job examples/seed1/exp1.json ...] [--simulate ARGS]

DIR is made by this script (it refuses one that exists); each seed's dataset
and runs go below it. The jobs are copied with their first dataset's path
replaced by the seed's simulated dataset.
"""
import argparse
import json
import math
import os
import subprocess
import sys


def seeds_of(text):
    out = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out.extend(range(int(a), int(b) + 1))
        else:
            out.append(int(part))
    return out


def run(cmd, log):
    r = subprocess.run(cmd, capture_output=True, text=True)
    with open(log, "w") as f:
        f.write(" ".join(cmd) + "\n" + r.stdout + r.stderr)
    return r.returncode


def cholesky_solve(a, b):
    """x with a x = b for a symmetric positive definite a (lists)."""
    n = len(a)
    low = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1):
            s = a[i][j] - sum(low[i][k] * low[j][k] for k in range(j))
            if i == j:
                if s <= 0:
                    return None
                low[i][i] = math.sqrt(s)
            else:
                low[i][j] = s / low[j][j]
    y = [0.0] * n
    for i in range(n):
        y[i] = (b[i] - sum(low[i][k] * y[k] for k in range(i))) / low[i][i]
    x = [0.0] * n
    for i in reversed(range(n)):
        x[i] = (y[i] - sum(low[k][i] * x[k] for k in range(i + 1, n))) / low[i][i]
    return x


def chi2_mean_band(dof, draws, z=1.959964):
    """95 % band of the mean of `draws` chi-square(dof) values."""
    k = dof * draws
    c = 2.0 / (9.0 * k)
    return tuple(k * (1 - c + s * z * math.sqrt(c)) ** 3 / draws for s in (-1, 1))


def judge(run_dir):
    """z per value and the NEES of one run (None when the run has no truth)."""
    result = json.load(open(os.path.join(run_dir, "result.json")))
    ident = json.load(open(os.path.join(run_dir, "identifiability.json")))
    z = {}
    error = {}
    for p in result["parameters"]:
        if p.get("free") and "z_score" in p and p["z_score"] is not None:
            z[p["name"]] = p["z_score"]
            error[p["name"]] = p["final"] - p["truth_equivalent"]
    cov = ident["covariance"]
    names = [n for n in cov.get("parameters", []) if n in error]
    nees = None
    if cov.get("ok") and names:
        index = {n: i for i, n in enumerate(cov["parameters"])}
        std, corr = cov["std"], cov["correlation"]
        scale = cov.get("variance_factor", 1.0) if cov.get("scaled_by_variance_factor") else 1.0
        c = [[corr[index[a]][index[b]] * std[index[a]] * std[index[b]] / scale for b in names] for a in names]
        e = [error[n] for n in names]
        x = cholesky_solve(c, e)
        if x is not None:
            nees = sum(ei * xi for ei, xi in zip(e, x))
    return z, nees, len(names)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--work", required=True, help="a new folder for the datasets and runs")
    ap.add_argument("--calib", default="build/bin/calib")
    ap.add_argument("--seeds", default="101-120")
    ap.add_argument("--job", action="append", help="job file(s); default the two seed-1 Exp 1 jobs")
    ap.add_argument("--simulate", default="", help="more arguments for calib simulate (e.g. '--scenario tracker')")
    a = ap.parse_args()
    jobs = a.job or ["examples/seed1/exp1.json", "examples/seed1/exp1_eiv.json"]
    if os.path.exists(a.work):
        sys.exit(f"honesty_sweep: {a.work} exists; give a new folder (nothing in an existing one is touched)")
    os.makedirs(a.work)
    seeds = seeds_of(a.seeds)
    per_job = {j: {"z": {}, "nees": [], "dof": 0, "failed": []} for j in jobs}
    for i, s in enumerate(seeds):
        sim = os.path.join(a.work, f"sim_{s}")
        code = run([a.calib, "simulate", "--seed", str(s), "--out", sim, "--quiet"] + a.simulate.split(),
                   os.path.join(a.work, f"sim_{s}.log"))
        if code != 0:
            sys.exit(f"honesty_sweep: simulate --seed {s} failed (see {a.work}/sim_{s}.log)")
        for j in jobs:
            job = json.load(open(j))
            base = os.path.dirname(os.path.abspath(j))
            job["robot"] = os.path.normpath(os.path.join(base, job["robot"]))
            for d in job["datasets"]:
                d["path"] = os.path.abspath(os.path.join(sim, "dataset.json"))
            # Files an evaluation block names (the hand-eye protocol's scenario):
            # the seed's own when the simulation wrote one, else the job's.
            for key, value in list(job.get("evaluation", {}).items()):
                if isinstance(value, str) and value.endswith(".json"):
                    own = os.path.join(sim, os.path.basename(value))
                    job["evaluation"][key] = os.path.abspath(own if os.path.exists(own) else os.path.join(base, value))
            tag = os.path.splitext(os.path.basename(j))[0]
            job_file = os.path.join(a.work, f"{tag}_{s}.json")
            json.dump(job, open(job_file, "w"), indent=1)
            out = os.path.join(a.work, f"run_{tag}_{s}")
            code = run([a.calib, "run", job_file, "--out", out, "--quiet", "--noplots"],
                       os.path.join(a.work, f"run_{tag}_{s}.log"))
            if code not in (0, 1) or not os.path.exists(os.path.join(out, "result.json")):
                per_job[j]["failed"].append(s)
                continue
            z, nees, dof = judge(out)
            for name, value in z.items():
                per_job[j]["z"].setdefault(name, []).append(value)
            if nees is not None:
                per_job[j]["nees"].append(nees)
                per_job[j]["dof"] = dof
        print(f"seed {s} done ({i + 1}/{len(seeds)})", file=sys.stderr, flush=True)
    print(f"seeds {a.seeds} ({len(seeds)} datasets of `calib simulate {a.simulate}`)\n")
    print("| job | pooled rms z | beyond 3σ (of n; Gaussian) | mean NEES (95 % band) | values biased > 1σ on average |")
    print("|---|---|---|---|---|")
    for j in jobs:
        r = per_job[j]
        values = [v for vs in r["z"].values() for v in vs]
        if not values:
            print(f"| {j} | – | – | – | (no run with a truth; failed seeds {r['failed']}) |")
            continue
        rms = math.sqrt(sum(v * v for v in values) / len(values))
        beyond = sum(1 for v in values if abs(v) > 3)
        expected = 0.0027 * len(values)
        if r["nees"]:
            lo, hi = chi2_mean_band(r["dof"], len(r["nees"]))
            nees = f"{sum(r['nees']) / len(r['nees']):.1f} ([{lo:.1f}, {hi:.1f}], dof {r['dof']})"
        else:
            nees = "–"
        biased = sorted(((sum(v) / len(v), n) for n, v in r["z"].items() if abs(sum(v) / len(v)) > 1),
                        key=lambda t: -abs(t[0]))
        biased_text = ", ".join(f"`{n}` {m:+.2f}" for m, n in biased) or "none"
        failed = f" (failed seeds: {r['failed']})" if r["failed"] else ""
        print(f"| {j}{failed} | {rms:.2f} | {beyond} (of {len(values)}; {expected:.1f}) | {nees} | {biased_text} |")


if __name__ == "__main__":
    main()
