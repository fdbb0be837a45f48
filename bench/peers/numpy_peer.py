#!/usr/bin/env python3
"""The seed-1 calibration as a Python user writes it: vectorized numpy DH
kinematics and scipy.optimize.least_squares, with finite differences (the
default) and with a hand-written numpy analytic Jacobian.

Reads a problem exported by bench_suite (the path's steps, the samples, which
DH values are free), solves it both ways and prints one JSON object: per
method the solve time (time.perf_counter around least_squares alone), the
evaluation counts, the final cost 0.5 * sum r^2 and scipy's status.

  python3 bench/peers/numpy_peer.py PROBLEM.json [--methods fd,analytic]
"""
import argparse
import json
import sys
import time

import numpy as np
from scipy.optimize import least_squares


def _trig(alpha, theta):
    """The batch size and cos, sin of theta and of alpha: what every link matrix and derivative is made of."""
    return theta.shape[0], np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)


def dh(a, d, alpha, theta):
    """Standard DH A = Rz(theta) Tz(d) Tx(a) Rx(alpha) for arrays of theta (N,)."""
    n, ct, st, ca, sa = _trig(alpha, theta)
    m = np.zeros((n, 4, 4))
    m[:, 0, 0] = ct
    m[:, 0, 1] = -st * ca
    m[:, 0, 2] = st * sa
    m[:, 0, 3] = a * ct
    m[:, 1, 0] = st
    m[:, 1, 1] = ct * ca
    m[:, 1, 2] = -ct * sa
    m[:, 1, 3] = a * st
    m[:, 2, 1] = sa
    m[:, 2, 2] = ca
    m[:, 2, 3] = d
    m[:, 3, 3] = 1.0
    return m


def dh_derivatives(a, d, alpha, theta):
    """dA/da, dA/dd, dA/dalpha, dA/dtheta of dh(), each (N, 4, 4)."""
    n, ct, st, ca, sa = _trig(alpha, theta)
    da, dd, dal, dth = np.zeros((4, n, 4, 4))  # one (N, 4, 4) array each
    da[:, 0, 3] = ct
    da[:, 1, 3] = st
    dd[:, 2, 3] = 1.0
    dal[:, 0, 1] = st * sa
    dal[:, 0, 2] = st * ca
    dal[:, 1, 1] = -ct * sa
    dal[:, 1, 2] = -ct * ca
    dal[:, 2, 1] = ca
    dal[:, 2, 2] = -sa
    dth[:, 0, 0] = -st
    dth[:, 0, 1] = -ct * ca
    dth[:, 0, 2] = ct * sa
    dth[:, 0, 3] = -a * st
    dth[:, 1, 0] = ct
    dth[:, 1, 1] = -st * ca
    dth[:, 1, 2] = st * sa
    dth[:, 1, 3] = a * ct
    return [da, dd, dal, dth]


def rdh(a, d, alpha, theta):
    """The seed's reversed link: inverse of a standard link, in (-a, -d, -alpha, -theta):
    Tx(a) Rx(alpha) Rz(theta) Tz(d) with the negated values passed in."""
    n, ct, st, ca, sa = _trig(alpha, theta)
    m = np.zeros((n, 4, 4))
    m[:, 0, 0] = ct
    m[:, 0, 1] = -st
    m[:, 0, 3] = a
    m[:, 1, 0] = st * ca
    m[:, 1, 1] = ct * ca
    m[:, 1, 2] = -sa
    m[:, 1, 3] = -d * sa
    m[:, 2, 0] = st * sa
    m[:, 2, 1] = ct * sa
    m[:, 2, 2] = ca
    m[:, 2, 3] = d * ca
    m[:, 3, 3] = 1.0
    return m


def rdh_derivatives(a, d, alpha, theta):
    """Derivatives of rdh() in its own (negated) arguments."""
    n, ct, st, ca, sa = _trig(alpha, theta)
    da, dd, dal, dth = np.zeros((4, n, 4, 4))  # one (N, 4, 4) array each
    da[:, 0, 3] = 1.0
    dd[:, 1, 3] = -sa
    dd[:, 2, 3] = ca
    dal[:, 1, 0] = -st * sa
    dal[:, 1, 1] = -ct * sa
    dal[:, 1, 2] = -ca
    dal[:, 1, 3] = -d * ca
    dal[:, 2, 0] = st * ca
    dal[:, 2, 1] = ct * ca
    dal[:, 2, 2] = -sa
    dal[:, 2, 3] = -d * sa
    dth[:, 0, 0] = -st
    dth[:, 0, 1] = -ct
    dth[:, 1, 0] = ct * ca
    dth[:, 1, 1] = -st * ca
    dth[:, 2, 0] = ct * sa
    dth[:, 2, 1] = -st * sa
    return [da, dd, dal, dth]


class Problem:
    def __init__(self, spec):
        self.steps = spec["steps"]
        self.q = np.array(spec["q"], dtype=float)  # (N, variables)
        self.target = np.array(spec["target"], dtype=float)  # (N, 3)
        self.w = np.array(spec["whitening"], dtype=float)  # (N, 3, 3)
        self.n = self.q.shape[0]
        self.free = []  # (step, value index) of each free value
        x0 = []
        for k, s in enumerate(self.steps):
            if s["kind"] == "link":
                for i in range(4):
                    if s["free"][i]:
                        self.free.append((k, i))
                        x0.append(s["dh"][i])
        self.x0 = np.array(x0)
        self.tolerances = spec["solver"]

    def link_values(self, x):
        values = {k: list(s["dh"]) for k, s in enumerate(self.steps) if s["kind"] == "link"}
        for j, (k, i) in enumerate(self.free):
            values[k][i] = x[j]
        return values

    def step_matrices(self, x, derivatives=False):
        values = self.link_values(x)
        mats, ders = [], []
        for k, s in enumerate(self.steps):
            if s["kind"] != "link":
                m = np.broadcast_to(np.array(s["matrix"], dtype=float), (self.n, 4, 4))
                mats.append(m)
                ders.append(None)
                continue
            a, d, alpha, offset = values[k]
            theta = self.q[:, s["variable"]] + offset
            if s["reversed"]:
                mats.append(rdh(-a, -d, -alpha, -theta))
                if derivatives:
                    ders.append([-g for g in rdh_derivatives(-a, -d, -alpha, -theta)])
            else:
                mats.append(dh(a, d, alpha, theta))
                if derivatives:
                    ders.append(dh_derivatives(a, d, alpha, theta))
        return mats, ders

    def residuals(self, x):
        mats, _ = self.step_matrices(x)
        m = mats[0]
        for a in mats[1:]:
            m = m @ a
        e = m[:, :3, 3] - self.target
        return np.einsum("nij,nj->ni", self.w, e).ravel()

    def jacobian(self, x):
        mats, ders = self.step_matrices(x, derivatives=True)
        count = len(mats)
        prefix = [None] * (count + 1)  # product of the steps before k
        prefix[0] = np.broadcast_to(np.eye(4), (self.n, 4, 4))
        for k in range(count):
            prefix[k + 1] = prefix[k] @ mats[k]
        suffix = [None] * (count + 1)  # the end point in the frame after step k
        suffix[count] = np.tile(np.array([0.0, 0.0, 0.0, 1.0]), (self.n, 1))
        for k in range(count - 1, -1, -1):
            suffix[k] = np.einsum("nij,nj->ni", mats[k], suffix[k + 1])
        jac = np.zeros((self.n, 3, len(self.free)))
        for j, (k, i) in enumerate(self.free):
            dm = ders[k][i]
            dp = np.einsum("nij,nj->ni", prefix[k], np.einsum("nij,nj->ni", dm, suffix[k + 1]))[:, :3]
            jac[:, :, j] = np.einsum("nij,nj->ni", self.w, dp)
        return jac.reshape(3 * self.n, len(self.free))


def solve(problem, method):
    tol = problem.tolerances
    kwargs = dict(method="lm", x_scale="jac", ftol=tol["function_tolerance"], xtol=tol["parameter_tolerance"],
                  gtol=tol["gradient_tolerance"], max_nfev=tol["max_evaluations"])
    if method == "analytic":
        kwargs["jac"] = problem.jacobian
    start = time.perf_counter()
    result = least_squares(problem.residuals, problem.x0, **kwargs)
    seconds = time.perf_counter() - start
    return {"solve_s": seconds, "nfev": int(result.nfev), "njev": int(result.njev or 0),
            "cost": float(result.cost), "status": int(result.status), "message": result.message}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problem")
    parser.add_argument("--methods", default="fd,analytic")
    parser.add_argument("--check", action="store_true", help="compare the analytic Jacobian with differences")
    args = parser.parse_args()
    with open(args.problem) as f:
        problem = Problem(json.load(f))
    out = {"samples": problem.n, "parameters": len(problem.free), "numpy": np.__version__}
    if args.check:
        j = problem.jacobian(problem.x0)
        h = 1e-7
        num = np.zeros_like(j)
        for c in range(len(problem.x0)):
            e = np.zeros_like(problem.x0)
            e[c] = h
            num[:, c] = (problem.residuals(problem.x0 + e) - problem.residuals(problem.x0 - e)) / (2 * h)
        out["jacobian_max_abs_difference"] = float(np.max(np.abs(j - num)))
        out["jacobian_max_abs"] = float(np.max(np.abs(j)))
    out["initial_cost"] = float(0.5 * np.sum(problem.residuals(problem.x0) ** 2))
    for method in args.methods.split(","):
        out[method] = solve(problem, method)
    json.dump(out, sys.stdout)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
