#!/usr/bin/env python3
"""Reference deprojection and projection from librealsense itself (pyrealsense2).

Writes volumetric/tests/fixtures/librealsense_deproject.csv and
volumetric/tests/fixtures/librealsense_project.csv, which the `librealsense` test
reads. CI does not need pyrealsense2: the CSV files are committed.

    python3 -m venv .venv && .venv/bin/pip install pyrealsense2==2.59.1.11053
    # pyrealsense2 needs libusb at import time: apt-get install libusb-1.0-0
    .venv/bin/python volumetric/reference/make_fixtures.py

Every float is written with 9 significant digits, which round-trips an f32 exactly.
"""
import csv
import os

import pyrealsense2 as rs

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "tests", "fixtures")

# (name, model, coeffs): D435 colour streams report inverse_brown_conrady, the depth
# stream brown_conrady; the coefficients here are strong on purpose, so that every
# term of the models is exercised.
CAMERAS = [
    ("none", rs.distortion.none, [0.0, 0.0, 0.0, 0.0, 0.0]),
    ("brown_conrady", rs.distortion.brown_conrady, [0.139, -0.471, 0.0021, -0.0017, 0.43]),
    ("inverse_brown_conrady", rs.distortion.inverse_brown_conrady, [-0.0551, 0.0633, -0.0009, 0.0012, -0.0203]),
    ("brown_conrady_mild", rs.distortion.brown_conrady, [0.01, -0.002, 0.0004, 0.0003, 0.0]),
]


def intrinsics(model, coeffs):
    i = rs.intrinsics()
    i.width, i.height = 640, 480
    i.ppx, i.ppy = 321.4375, 238.8125
    i.fx, i.fy = 615.2734375, 614.9921875
    i.model = model
    i.coeffs = coeffs
    return i


def g(x):
    return "%.9g" % x


def main():
    os.makedirs(OUT, exist_ok=True)
    with open(os.path.join(OUT, "librealsense_deproject.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["model", "k1", "k2", "p1", "p2", "k3", "u", "v", "depth_m", "x_m", "y_m", "z_m"])
        for name, model, coeffs in CAMERAS:
            intr = intrinsics(model, coeffs)
            for v in [0.0, 37.5, 120.25, 238.8125, 300.0, 419.75, 479.0]:
                for u in [0.0, 63.5, 200.0, 321.4375, 455.125, 600.0, 639.0]:
                    for depth in [0.3, 1.0, 1.873]:
                        x, y, z = rs.rs2_deproject_pixel_to_point(intr, [u, v], depth)
                        w.writerow([name] + [g(c) for c in coeffs] + [g(u), g(v), g(depth), g(x), g(y), g(z)])
    with open(os.path.join(OUT, "librealsense_project.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["model", "k1", "k2", "p1", "p2", "k3", "x_m", "y_m", "z_m", "u", "v"])
        for name, model, coeffs in CAMERAS:
            intr = intrinsics(model, coeffs)
            for y in [-0.4, -0.11, 0.0, 0.23, 0.37]:
                for x in [-0.5, -0.2, 0.0, 0.05, 0.31, 0.52]:
                    for z in [0.8, 1.37, 2.0]:
                        u, v = rs.rs2_project_point_to_pixel(intr, [x, y, z])
                        w.writerow([name] + [g(c) for c in coeffs] + [g(x), g(y), g(z), g(u), g(v)])


if __name__ == "__main__":
    main()
