#!/usr/bin/env python3
"""Per-axis consistency of a fused run against truth: RMS error / RMS sigma for N, E, D.

    scripts/error_sigma.py RUN_DIR/trajectory.csv DATASET_DIR [--json]

The trajectory (lat, lon, alt, sigma_n, sigma_e, sigma_d) is interpolated linearly in time at
every truth.csv epoch inside its span; the error estimate - truth is taken in the local NED at
the truth point (WGS84 meridian and prime-vertical radii). Printed per axis: RMS error, RMS
sigma and their ratio (a consistent filter gives about 1), and the horizontal RMS error as
`imunav evaluate` gives it. Standard library only (no numpy).
"""
import argparse
import bisect
import csv
import json
import math
import os
import sys

A = 6378137.0
F = 1 / 298.257223563
E2 = F * (2 - F)


def read_csv(path):
    with open(path, newline="") as f:
        r = csv.DictReader(f)
        return list(r)


def num(row, key):
    v = row.get(key, "")
    return float(v) if v not in ("", None) else math.nan


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trajectory")
    ap.add_argument("dataset")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    ap.add_argument("--after", type=float, default=-math.inf, help="score only truth epochs at t >= this")
    ap.add_argument("--at-antenna", action="store_true",
                    help="move the trajectory's positions from the IMU to the GNSS antenna (dataset.json "
                    "gnss_lever_arm_m, body axes), where a receiver's own RTK reference is; the sigmas stay the IMU's")
    a = ap.parse_args()
    lever = [0.0, 0.0, 0.0]
    if a.at_antenna:
        with open(os.path.join(a.dataset, "dataset.json")) as f:
            lever = [float(v) for v in json.load(f).get("gnss_lever_arm_m", lever)]

    traj = []
    for r in read_csv(a.trajectory):
        row = [num(r, k) for k in ("t", "lat", "lon", "alt", "sigma_n", "sigma_e", "sigma_d", "qw", "qx", "qy", "qz")]
        if all(math.isfinite(x) for x in row):
            traj.append(row)
    if len(traj) < 2:
        sys.exit("trajectory: fewer than two rows with a geodetic position and sigmas")
    ts = [r[0] for r in traj]
    truth = read_csv(os.path.join(a.dataset, "truth.csv"))

    se = [0.0, 0.0, 0.0]
    ss = [0.0, 0.0, 0.0]
    n = 0
    for r in truth:
        t = num(r, "t")
        if not (t >= ts[0] and t <= ts[-1]) or t < a.after:
            continue
        i = bisect.bisect_left(ts, t)
        if ts[i] == t:
            x = traj[i]
        else:
            p, q = traj[i - 1], traj[i]
            u = (t - p[0]) / (q[0] - p[0])
            x = [p[k] + u * (q[k] - p[k]) for k in range(7)]
        lat, lon, alt = num(r, "lat"), num(r, "lon"), num(r, "alt")
        phi = math.radians(lat)
        w = math.sqrt(1 - E2 * math.sin(phi) ** 2)
        m_r = A * (1 - E2) / w ** 3
        n_r = A / w
        d = [
            math.radians(x[1] - lat) * (m_r + alt),
            math.radians(x[2] - lon) * (n_r + alt) * math.cos(phi),
            -(x[3] - alt),
        ]
        if a.at_antenna:  # + R_nb l_b, the attitude of the row before (the lever arm is centimetres)
            qw, qx, qy, qz = traj[max(i - 1, 0)][7:11]
            R = [[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)],
                 [2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)],
                 [2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)]]
            d = [d[j] + sum(R[j][k] * lever[k] for k in range(3)) for j in range(3)]
        for k in range(3):
            se[k] += d[k] ** 2
            ss[k] += x[4 + k] ** 2
        n += 1
    if n == 0:
        sys.exit("no truth epoch inside the trajectory's span")
    out = {"epochs": n, "horizontal_rms_m": math.sqrt((se[0] + se[1]) / n)}
    for k, name in enumerate("ned"):
        out[name] = {
            "rms_error_m": math.sqrt(se[k] / n),
            "rms_sigma_m": math.sqrt(ss[k] / n),
            "error_over_sigma": math.sqrt(se[k] / ss[k]) if ss[k] > 0 else math.nan,
        }
    out["horizontal_error_over_sigma"] = math.sqrt((se[0] + se[1]) / (ss[0] + ss[1]))
    if a.json:
        print(json.dumps(out))
        return
    print(f"epochs {n}, horizontal RMS {out['horizontal_rms_m']:.3f} m, "
          f"horizontal error/sigma {out['horizontal_error_over_sigma']:.2f}")
    for name in "ned":
        o = out[name]
        print(f"  {name.upper()}: RMS error {o['rms_error_m']:.3f} m, RMS sigma {o['rms_sigma_m']:.3f} m, "
              f"error/sigma {o['error_over_sigma']:.2f}")


if __name__ == "__main__":
    main()
