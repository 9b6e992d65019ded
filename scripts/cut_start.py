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

CUT = ("imu.csv", "mag.csv", "gnss.csv", "truth.csv")


def first_and_last_time(path):
    with open(path) as f:
        f.readline()
        first = last = None
        for line in f:
            if line.strip():
                last = float(line.split(",", 1)[0])
                first = last if first is None else first
    if first is None:
        sys.exit(f"cut_start: {path} has no rows")
    return first, last


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    src, dst, spec = sys.argv[1:4]
    if os.path.exists(dst):
        sys.exit(f"cut_start: {dst} exists; choose a new folder")
    t0, t1 = first_and_last_time(os.path.join(src, "imu.csv"))
    if spec == "mid":
        t_cut = 0.5 * (t0 + t1)
    else:
        try:
            t_cut = t0 + float(spec)
        except ValueError:
            sys.exit(f"cut_start: START must be seconds or 'mid', got {spec!r}")
    if not t_cut < t1:
        sys.exit(f"cut_start: START {spec} is at or after the last IMU sample ({t1 - t0:.3f} s after the first)")
    os.makedirs(dst)
    report = []
    for name in sorted(os.listdir(src)):
        path = os.path.join(src, name)
        if not os.path.isfile(path):
            continue
        if name not in CUT:
            shutil.copy(path, dst)
            continue
        kept = dropped = 0
        with open(path) as f, open(os.path.join(dst, name), "w") as out:
            out.write(f.readline())
            for number, line in enumerate(f, start=2):
                if not line.strip():
                    continue
                try:
                    t = float(line.split(",", 1)[0])
                except ValueError:
                    sys.exit(f"cut_start: {path} line {number}, field t: not a number: {line.split(',', 1)[0]!r}")
                if t < t_cut:
                    dropped += 1
                else:
                    out.write(line)
                    kept += 1
        report.append(f"{name} {kept} kept, {dropped} removed")
    print(f"{dst}: from t = {t_cut:.6f} ({t_cut - t0:.3f} s after the first IMU sample); " + "; ".join(report))


if __name__ == "__main__":
    main()
