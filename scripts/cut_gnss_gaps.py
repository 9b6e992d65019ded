#!/usr/bin/env python3
"""Copies a dataset directory with the gnss.csv rows inside given windows removed: GNSS outages
cut into a real recording, to measure how a run bridges them.

    scripts/cut_gnss_gaps.py SRC DST START:END[,START:END...]

START and END are seconds after the first IMU sample; rows with START <= t - t0 < END are
dropped. DST must not exist (nothing is overwritten)."""
import os
import shutil
import sys


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    src, dst, spec = sys.argv[1:4]
    if os.path.exists(dst):
        sys.exit(f"cut_gnss_gaps: {dst} exists; choose a new folder")
    try:
        gaps = [tuple(float(x) for x in g.split(":")) for g in spec.split(",")]
    except ValueError:
        sys.exit(f"cut_gnss_gaps: windows must be START:END[,START:END...] in seconds, got {spec!r}")
    with open(os.path.join(src, "imu.csv")) as f:
        f.readline()
        t0 = float(f.readline().split(",")[0])
    os.makedirs(dst)
    for name in os.listdir(src):
        if name != "gnss.csv" and os.path.isfile(os.path.join(src, name)):
            shutil.copy(os.path.join(src, name), dst)
    kept = dropped = 0
    with open(os.path.join(src, "gnss.csv")) as f, open(os.path.join(dst, "gnss.csv"), "w") as out:
        out.write(f.readline())
        for line in f:
            t = float(line.split(",")[0]) - t0
            if any(a <= t < b for a, b in gaps):
                dropped += 1
            else:
                out.write(line)
                kept += 1
    print(f"{dst}: {kept} fixes kept, {dropped} removed in {len(gaps)} window(s)")


if __name__ == "__main__":
    main()
