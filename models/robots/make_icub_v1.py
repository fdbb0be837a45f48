#!/usr/bin/env python3
"""Writes icub_v1.json: the iCub v1 upper body (iKin tables, docs/reference.md §2),
an index fingertip on each hand and the two left-forearm skin patches of seed 000
(84 and 192 taxels) on a tapered cylinder around the forearm axis.

Run from this folder: python3 make_icub_v1.py > icub_v1.json
"""
import json
import math

PI = math.pi
D = PI / 180.0


def joint(name, a, d, alpha, offset, lim_deg, variable=None):
    j = {"name": name, "a": a, "d": d, "alpha": alpha, "offset": offset,
         "limits": [round(lim_deg[0] * D, 10), round(lim_deg[1] * D, 10)]}
    if variable:
        j["variable"] = variable
    return j


joints = [
    joint("torso_pitch", 0.032, 0.0, PI / 2, 0.0, (-22, 84)),
    joint("torso_roll", 0.0, -0.0055, PI / 2, -PI / 2, (-39, 39)),
    joint("l_torso_yaw", 0.0233647, -0.1433, -PI / 2, 105 * D, (-59, 59), "torso_yaw"),
    joint("r_torso_yaw", -0.0233647, -0.1433, PI / 2, -105 * D, (-59, 59), "torso_yaw"),
    joint("head_torso_yaw", 0.00231, -0.1933, -PI / 2, -PI / 2, (-59, 59), "torso_yaw"),
]
ARM = [  # name, right (a, d, alpha, offset), left, limits
    ("shoulder_pitch", (0, -0.10774, PI / 2, -PI / 2), (0, 0.10774, -PI / 2, PI / 2), (-95.5, 5)),
    ("shoulder_roll", (0, 0, -PI / 2, -PI / 2), (0, 0, PI / 2, -PI / 2), (0, 160.8)),
    ("shoulder_yaw", (-0.015, -0.15228, -PI / 2, -105 * D), (0.015, 0.15228, -PI / 2, 75 * D), (-37, 100)),
    ("elbow", (0.015, 0, PI / 2, 0), (-0.015, 0, PI / 2, 0), (5.5, 106)),
    ("wrist_prosup", (0, -0.1373, PI / 2, -PI / 2), (0, 0.1373, PI / 2, -PI / 2), (-50, 50)),
    ("wrist_pitch", (0, 0, PI / 2, PI / 2), (0, 0, PI / 2, PI / 2), (-65, 10)),
    ("wrist_yaw", (0.0625, 0.016, 0, PI), (0.0625, -0.016, 0, 0), (-25, 25)),
]
for side, col in (("r", 1), ("l", 2)):
    for name, right, left, lim in ARM:
        p = right if side == "r" else left
        joints.append(joint(f"{side}_{name}", *p, lim))
HEAD = [
    joint("neck_pitch", 0.033, 0.0, PI / 2, PI / 2, (-40, 30)),
    joint("neck_roll", 0.0, 0.001, -PI / 2, -PI / 2, (-70, 60)),
    joint("neck_yaw", -0.054, 0.0825, -PI / 2, PI / 2, (-55, 55)),
    joint("r_eye_tilt", 0.0, 0.034, -PI / 2, 0.0, (-35, 15), "eyes_tilt"),
    joint("l_eye_tilt", 0.0, -0.034, -PI / 2, 0.0, (-35, 15), "eyes_tilt"),
    joint("r_eye_pan", 0.0, 0.0, PI / 2, -PI / 2, (-50, 50)),
    joint("l_eye_pan", 0.0, 0.0, PI / 2, -PI / 2, (-50, 50)),
]
joints += HEAD

H0 = {"xyz": [0, 0, 0], "rotation": [[0, -1, 0], [0, 0, -1], [1, 0, 0]]}
torso = ["torso_pitch", "torso_roll"]
arm_names = [n for n, _, _, _ in ARM]
chains = [
    {"name": "left_arm", "base": H0, "joints": torso + ["l_torso_yaw"] + ["l_" + n for n in arm_names]},
    {"name": "right_arm", "base": H0, "joints": torso + ["r_torso_yaw"] + ["r_" + n for n in arm_names]},
    {"name": "left_eye", "base": H0,
     "joints": torso + ["head_torso_yaw", "neck_pitch", "neck_roll", "neck_yaw", "l_eye_tilt", "l_eye_pan"]},
    {"name": "right_eye", "base": H0,
     "joints": torso + ["head_torso_yaw", "neck_pitch", "neck_roll", "neck_yaw", "r_eye_tilt", "r_eye_pan"]},
]

# Index fingertips: the palm frame's x axis points from the wrist to the
# fingers; the fingertip frame's z axis points along the finger (Ry(pi/2)), so
# that z opposes the normal of a surface the finger presses on (seed eq. 2).
# The palm frame's z axis is the palm normal, opposite for the two hands.
frames = [
    {"name": "r_index_tip", "parent": "r_wrist_yaw",
     "transform": {"xyz": [0.058, 0.022, 0.012], "rpy": [0, PI / 2, 0]}},
    {"name": "l_index_tip", "parent": "l_wrist_yaw",
     "transform": {"xyz": [0.058, 0.022, -0.012], "rpy": [0, PI / 2, 0]}},
]


def forearm_patch(name, first_id, rings, y_range, columns, phi_centre, phi_span):
    """Taxels on r(y) = 0.026 - 0.06 y around the forearm axis (the y axis of
    the frame after wrist prosup; elbow at y = -0.1373, wrist at y = 0)."""
    taxels = []
    tid = first_id
    for i in range(rings):
        y = y_range[0] + (y_range[1] - y_range[0]) * i / (rings - 1)
        r = 0.026 - 0.06 * y
        for k in range(columns):
            phi = phi_centre - phi_span / 2 + phi_span * (k + 0.5) / columns
            pos = [r * math.cos(phi), y, r * math.sin(phi)]
            n = [math.cos(phi), 0.06, math.sin(phi)]
            norm = math.sqrt(sum(c * c for c in n))
            taxels.append({"id": tid, "position": [round(c, 9) for c in pos],
                           "normal": [c / norm for c in n]})
            tid += 1
    return {"name": name, "link": "l_wrist_prosup", "taxels": taxels}


skin = [
    forearm_patch("l_forearm_upper", 0, 12, (-0.105, -0.035), 7, 0.0, 100 * D),
    forearm_patch("l_forearm_lower", 100, 16, (-0.115, -0.02), 12, PI, 200 * D),
]

model = {
    "name": "icub_v1",
    "description": "iCub v1 upper body (iKin DH tables): torso, both arms to the palm, both eyes; "
                   "index fingertips; left-forearm skin patches of 84 and 192 taxels (seed 000). "
                   "Units: m, rad. Generated by make_icub_v1.py.",
    "joints": joints, "chains": chains, "frames": frames, "skin": skin,
}
print(json.dumps(model, indent=1))
