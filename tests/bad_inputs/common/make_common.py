#!/usr/bin/env python3
"""Writes the bad-input corpus's valid base files (robot.json and one small
dataset of every kind), noise-free from the model itself, so that a case that
breaks one field of them breaks nothing else. Run from this folder; the files
are committed, this script records how they were made."""
import json
import math
import random

import numpy as np

JOINTS = [
    # name, a, d, alpha, offset, limits
    ("l1", 0.0, 0.1, math.pi / 2, 0.0, [-2.0, 2.0]),
    ("l2", 0.25, 0.0, 0.0, 0.0, [-2.0, 2.0]),
    ("r1", 0.0, 0.1, math.pi / 2, 0.0, [-2.0, 2.0]),
    ("r2", 0.3, 0.0, 0.0, 0.0, [-2.0, 2.0]),
    ("r3", 0.2, 0.0, 0.0, 0.0, [-2.0, 2.0]),
]
CHAINS = {"left": ([0.0, 0.1, 0.0], ["l1", "l2"]), "right": ([0.0, -0.1, 0.0], ["r1", "r2", "r3"])}
FRAMES = {"tip": ("r3", [0.02, 0.0, 0.0]), "hand": ("r3", [0.0, 0.0, 0.03]), "camera": ("l2", [0.05, 0.0, 0.02])}


def dh(q, a, d, alpha, offset):
    t = q + offset
    ct, st, ca, sa = math.cos(t), math.sin(t), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])


def link_pose(link, q):
    for base, links in CHAINS.values():
        if link in links:
            T = np.eye(4)
            T[:3, 3] = base
            for name in links[: links.index(link) + 1]:
                _, a, d, alpha, offset, _ = next(j for j in JOINTS if j[0] == name)
                T = T @ dh(q[name], a, d, alpha, offset)
            return T
    raise KeyError(link)


def frame_pose(frame, q):
    parent, xyz = FRAMES[frame]
    F = np.eye(4)
    F[:3, 3] = xyz
    return link_pose(parent, q) @ F


def configs(n, rng):
    return [{j[0]: round(rng.uniform(-1.2, 1.2), 6) for j in JOINTS} for _ in range(n)]


def csv(path, header, rows, comment):
    with open(path, "w") as f:
        f.write("# " + comment + "\n" + ",".join(header) + "\n")
        for r in rows:
            f.write(",".join(str(x) for x in r) + "\n")


def main():
    rng = random.Random(7)
    names = [j[0] for j in JOINTS]
    qs = configs(8, rng)
    robot = {
        "name": "corpus_arm",
        "description": "Two small arms on one root (left: 2 links holding a skin patch and a camera; right: 3 links with a fingertip and a hand frame): the base of the bad-input corpus",
        "joints": [{"name": n, "a": a, "d": d, "alpha": al, "offset": o, "limits": lim} for n, a, d, al, o, lim in JOINTS],
        "chains": [{"name": c, "base": {"xyz": b, "rpy": [0, 0, 0]}, "joints": l} for c, (b, l) in CHAINS.items()],
        "frames": [{"name": f, "parent": p, "transform": {"xyz": x, "rpy": [0, 0, 0]}} for f, (p, x) in FRAMES.items()],
        "skin": [],
    }
    # Skin: one taxel where the fingertip lands on the left link in each configuration.
    taxels, skin_rows = [], []
    for i, q in enumerate(qs):
        p = (np.linalg.inv(link_pose("l2", q)) @ frame_pose("tip", q))[:3, 3]
        taxels.append({"id": i, "position": [round(float(x), 9) for x in p], "normal": [0, 0, 1]})
        skin_rows.append([q[n] for n in names] + [str(i), 1])
    robot["skin"] = [{"name": "patch", "link": "l2", "taxels": taxels}]
    with open("robot.json", "w") as f:
        json.dump(robot, f, indent=1)
        f.write("\n")
    csv("skin.csv", names + ["taxels", "weight"], skin_rows, "self-touch samples of corpus_arm (noise-free)")
    json.dump({"kind": "skin_touch", "touched_link": "l2", "touching_frame": "tip", "samples": "skin.csv",
               "position_sigma_m": 0.001}, open("skin.json", "w"), indent=1)
    # Position: the fingertip in the root frame.
    rows = [[q[n] for n in names] + [round(float(x), 9) for x in frame_pose("tip", q)[:3, 3]] + [1] for q in qs]
    csv("position.csv", names + ["x", "y", "z", "weight"], rows, "fingertip positions of corpus_arm (noise-free)")
    json.dump({"kind": "position", "frame": "tip", "samples": "position.csv", "position_sigma_m": 0.001},
              open("position.json", "w"), indent=1)
    # Planar: touches of a table z = -0.3 with the measured signed distance.
    rows = [[q[n] for n in names] + ["table", round(float(frame_pose("tip", q)[2, 3]) + 0.3, 9)] for q in qs]
    csv("planar.csv", names + ["plane", "distance_m"], rows, "distances of the fingertip from the table (noise-free)")
    json.dump({"kind": "planar", "frame": "tip", "samples": "planar.csv", "position_sigma_m": 0.001,
               "planes": [{"name": "table", "normal": [0, 0, 1], "offset_m": -0.3}]}, open("planar.json", "w"), indent=1)
    # Closed loop: two groups of four configurations (the point is estimated).
    rows = [[q[n] for n in names] + ["g%d" % (i // 4)] for i, q in enumerate(qs)]
    csv("closed.csv", names + ["group"], rows, "contact groups of corpus_arm")
    json.dump({"kind": "closed_loop", "touched_link": "l2", "touching_frame": "tip", "samples": "closed.csv",
               "position_sigma_m": 0.001}, open("closed.json", "w"), indent=1)
    # Camera arm: the hand seen from the camera, only where it lies in front (z > 0).
    rows = []
    while len(rows) < 8:
        q = configs(1, rng)[0]
        p = (np.linalg.inv(frame_pose("camera", q)) @ frame_pose("hand", q))[:3, 3]
        if p[2] > 0.05:
            rows.append([q[n] for n in names] + [round(float(x), 9) for x in p])
    csv("camera.csv", names + ["camera_x", "camera_y", "camera_z"], rows, "hand in the camera frame (noise-free)")
    json.dump({"kind": "camera_arm", "hand_frame": "hand", "camera_frame": "camera", "samples": "camera.csv",
               "position_sigma_m": 0.001}, open("camera.json", "w"), indent=1)
    # The job every case starts from.
    json.dump({"name": "corpus", "robot": "robot.json",
               "datasets": [{"name": "tip", "kind": "position", "path": "position.json"}],
               "parameters": {"free": ["r2.a", "r3.a", "r2.offset"]}}, open("job.json", "w"), indent=1)


if __name__ == "__main__":
    main()
