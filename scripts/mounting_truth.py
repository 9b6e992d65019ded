#!/usr/bin/env python3
"""The vehicle mounting a reference implies: the truth.csv velocity turned into the body frame
of a trajectory.csv, its direction there while the truth is faster than 3 m/s. A car's velocity
lies along its forward axis, so the median direction is the mounting's yaw and pitch (the
angles of `vehicle.mount_rpy_deg`, which summary.json's platform.vehicle.mount reports when the
engine estimates it). The trajectory's own attitude must not come from that constraint: take a
run without the vehicle aid,

    imunav fuse DATASET --platform none --out RUN
    scripts/mounting_truth.py DATASET/truth.csv RUN/trajectory.csv

Prints the yaw and pitch with their quartiles. Needs numpy."""
import math
import sys

import numpy as np

MIN_SPEED = 3.0  # m/s: below it the velocity's direction is noise and the car may turn on the spot


def load(path, columns):
    try:
        data = np.genfromtxt(path, delimiter=",", names=True)
    except OSError as e:
        sys.exit(f"mounting_truth: {path}: {e}")
    missing = [c for c in columns if c not in (data.dtype.names or ())]
    if missing:
        sys.exit(f"mounting_truth: {path} line 1: missing column(s) {', '.join(missing)}")
    return data


def rotation(w, x, y, z):  # body to NED of a Hamilton quaternion, scalar first
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    truth = load(sys.argv[1], ("t", "vn", "ve", "vd"))
    traj = load(sys.argv[2], ("t", "qw", "qx", "qy", "qz"))
    speed = np.hypot(truth["vn"], truth["ve"])
    use = (speed > MIN_SPEED) & (truth["t"] >= traj["t"][0]) & (truth["t"] <= traj["t"][-1])
    yaw, pitch = [], []
    for i in np.flatnonzero(use):
        j = int(np.argmin(np.abs(traj["t"] - truth["t"][i])))
        R_nb = rotation(traj["qw"][j], traj["qx"][j], traj["qy"][j], traj["qz"][j])
        v_b = R_nb.T @ np.array([truth["vn"][i], truth["ve"][i], truth["vd"][i]])
        # The vehicle's forward axis u is along v_b; C_vb = Rz(yaw) Ry(pitch) turns it onto e_x
        # (engine/src/platform.cpp, mount_from_forward_axis).
        u = v_b / np.linalg.norm(v_b)
        pitch.append(math.degrees(math.atan2(u[2], u[0])))
        yaw.append(math.degrees(math.atan2(-u[1], math.hypot(u[0], u[2]))))
    if not yaw:
        sys.exit(f"mounting_truth: no truth epoch faster than {MIN_SPEED} m/s inside the trajectory's span")
    yaw, pitch = np.array(yaw), np.array(pitch)
    q = lambda a: (np.median(a), np.percentile(a, 25), np.percentile(a, 75))
    print("mounting from the truth over %d epochs faster than %.0f m/s: yaw %.2f deg (quartiles %.2f .. %.2f), "
          "pitch %.2f deg (quartiles %.2f .. %.2f)" % ((len(yaw), MIN_SPEED) + q(yaw) + q(pitch)))


if __name__ == "__main__":
    main()
