#!/usr/bin/env python3
"""Reference projections from OpenCV (cv2.projectPoints and
cv2.fisheye.projectPoints) for tests/camera_model_test.cc: prints each case's
point and the pixel OpenCV gives, to paste into the test. Needs Debian's
python3-opencv (4.6 here); run with /usr/bin/python3."""
import numpy as np
import cv2

K = np.array([[812.5, 0, 641.3], [0, 798.25, 477.9], [0, 0, 1]])
POINTS = [(0.12, -0.07, 0.85), (-0.31, 0.22, 0.64), (0.0, 0.0, 1.3), (0.45, 0.38, 0.52)]
PINHOLE = {
    "five": [-0.28, 0.11, 0.0012, -0.0009, -0.021],
    "rational": [0.31, -0.12, 0.0015, -0.0011, 0.042, 0.62, -0.09, 0.11],
}
FISHEYE = [-0.013, 0.0042, -0.0021, 0.0005]


def show(name, X, uv):
    print("%-9s {%.17g, %.17g, %.17g} -> {%.17g, %.17g}" % (name, *X, *uv))


for name, d in PINHOLE.items():
    for X in POINTS:
        uv, _ = cv2.projectPoints(np.array([X]), np.zeros(3), np.zeros(3), K, np.array(d))
        show(name, X, uv.ravel())
for X in POINTS:
    uv, _ = cv2.fisheye.projectPoints(np.array([[X]]), np.zeros(3), np.zeros(3), K, np.array(FISHEYE))
    show("fisheye", X, uv.ravel())
