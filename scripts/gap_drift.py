#!/usr/bin/env python3
"""Horizontal error of a trajectory.csv against truth.csv, overall and inside given windows
(the GNSS gaps cut by cut_gnss_gaps.py): RMS over the run, and per window the largest error
and that error in % of the distance travelled along the truth in the window.

    scripts/gap_drift.py TRUTH_CSV TRAJECTORY_CSV [START:END[,START:END...]]

START and END are seconds after the trajectory's first row. Needs numpy."""
import csv
import math
import sys

import numpy as np


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    truth = list(csv.DictReader(open(sys.argv[1])))
    traj = list(csv.DictReader(open(sys.argv[2])))
    t = np.array([float(r["t"]) for r in traj])
    lat = np.array([float(r["lat"]) for r in traj])
    lon = np.array([float(r["lon"]) for r in traj])
    t0 = t[0]
    m_lat = 111320.0
    m_lon = m_lat * math.cos(math.radians(lat[0]))
    tt, err, pos = [], [], []
    for r in truth:
        tr = float(r["t"])
        if tr < t[0] or tr > t[-1]:
            continue
        la, lo = float(r["lat"]), float(r["lon"])
        tt.append(tr - t0)
        err.append(math.hypot((np.interp(tr, t, lat) - la) * m_lat, (np.interp(tr, t, lon) - lo) * m_lon))
        pos.append((la * m_lat, lo * m_lon))
    tt, err, pos = np.array(tt), np.array(err), np.array(pos)
    parts = [f"horizontal RMS {math.sqrt(np.mean(err ** 2)):.3f} m over {len(err)} epochs"]
    if len(sys.argv) == 4:
        for g in sys.argv[3].split(","):
            a, b = (float(x) for x in g.split(":"))
            m = (tt >= a) & (tt < b)
            if m.sum() < 2:
                sys.exit(f"gap_drift: no truth epochs in {a}..{b} s")
            d = np.sum(np.hypot(*np.diff(pos[m], axis=0).T))
            parts.append(f"gap {a:.0f}-{b:.0f} s: max {err[m].max():.2f} m in {d:.0f} m = {100 * err[m].max() / d:.1f} %")
    print("; ".join(parts))


if __name__ == "__main__":
    main()
