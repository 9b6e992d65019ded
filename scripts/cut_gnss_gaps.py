#!/usr/bin/env python3
"""Copies a dataset directory with the gnss.csv rows inside given windows removed: GNSS outages
cut into a real recording, to measure how a run bridges them.

    scripts/cut_gnss_gaps.py SRC DST START:END[,START:END...]

START and END are seconds after the first IMU sample; rows with START <= t - t0 < END are
dropped. DST must not exist (nothing is overwritten)."""
import os
import shutil
import sys

from dataset_cut import arguments, copy_rows, first_and_last_time, staged


def main():
    src, dst, spec = arguments("cut_gnss_gaps", __doc__)
    try:
        gaps = [tuple(float(x) for x in g.split(":")) for g in spec.split(",")]
        if any(len(g) != 2 for g in gaps):
            raise ValueError
    except ValueError:
        sys.exit(f"cut_gnss_gaps: windows must be START:END[,START:END...] in seconds, got {spec!r}")
    t0, _ = first_and_last_time("cut_gnss_gaps", os.path.join(src, "imu.csv"))
    with staged(dst) as out:
        for name in os.listdir(src):
            if name != "gnss.csv" and os.path.isfile(os.path.join(src, name)):
                shutil.copy(os.path.join(src, name), out)
        kept, dropped = copy_rows("cut_gnss_gaps", os.path.join(src, "gnss.csv"), os.path.join(out, "gnss.csv"),
                                  lambda t: any(a <= t - t0 < b for a, b in gaps))
    print(f"{dst}: {kept} fixes kept, {dropped} removed in {len(gaps)} window(s)")


if __name__ == "__main__":
    main()
