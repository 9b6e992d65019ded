#!/usr/bin/env python3
"""Copies a dataset directory from a given time on: every imu.csv, mag.csv, gnss.csv and
truth.csv row before it removed, so that the recording starts where the cut is (mid-drive: a
start in motion, as a recording switched on while driving).

    scripts/cut_start.py SRC DST START

START is seconds after the first IMU sample, or `mid` for the middle of the IMU's span (the
cut the tests make of rtk-drive-a: MotionAids.*SecondHalf*). Rows with t < t0 + START are
dropped. DST must not exist (nothing is overwritten); the other files are copied as they are."""
import os
import shutil
import sys

from dataset_cut import arguments, copy_rows, first_and_last_time, staged

CUT = ("imu.csv", "mag.csv", "gnss.csv", "truth.csv")


def main():
    src, dst, spec = arguments("cut_start", __doc__)
    t0, t1 = first_and_last_time("cut_start", os.path.join(src, "imu.csv"))
    if spec == "mid":
        t_cut = 0.5 * (t0 + t1)
    else:
        try:
            t_cut = t0 + float(spec)
        except ValueError:
            sys.exit(f"cut_start: START must be seconds or 'mid', got {spec!r}")
    if not t_cut < t1:
        sys.exit(f"cut_start: START {spec} is at or after the last IMU sample ({t1 - t0:.3f} s after the first)")
    report = []
    with staged(dst) as out:
        for name in sorted(os.listdir(src)):
            path = os.path.join(src, name)
            if not os.path.isfile(path):
                continue
            if name not in CUT:
                shutil.copy(path, out)
                continue
            kept, dropped = copy_rows("cut_start", path, os.path.join(out, name), lambda t: t < t_cut)
            report.append(f"{name} {kept} kept, {dropped} removed")
    print(f"{dst}: from t = {t_cut:.6f} ({t_cut - t0:.3f} s after the first IMU sample); " + "; ".join(report))


if __name__ == "__main__":
    main()
