#!/usr/bin/env python3
"""Fuses a recording with the imunav Python module and plots it (matplotlib, Agg backend).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/fuse_and_plot.py \
        [examples/logger/IMUDATA-ctverecChuze.BIN] [--out fuse.png] [--no-smooth]

The input is an IMUnav logger recording (.BIN / logger CSV) or a dataset directory (e.g.
examples/rtk-walk). The figure: the track (north/east about the fused reference point) with the
GNSS fixes, the speed, the attitude and the filter's 1-sigma horizontal position uncertainty.
The logger's rectangle walks have no GNSS fix, so what they show is free-inertial drift (the
fused track leaves the 3.5 m x 4 m rectangle by tens of metres in 17 s, and the 1-sigma says
so); examples/rtk-walk shows a GNSS-aided track.
"""
import argparse
import math
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import imunav  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
WGS84_A = 6378137.0


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("input", nargs="?", default=str(HERE.parent / "logger" / "IMUDATA-ctverecChuze.BIN"))
    p.add_argument("--out", default="fuse.png", help="PNG file to write")
    p.add_argument("--no-smooth", action="store_true", help="forward filter only")
    a = p.parse_args(argv)

    traj, summary = imunav.fuse(a.input, smooth=not a.no_smooth)
    data = imunav.read_recording(a.input)
    ref = summary["reference"]
    gnss = data["gnss"]
    if "lat_deg" in ref:
        # GNSS fixes about the same reference point (small-area approximation, enough for a plot).
        lat0, lon0 = math.radians(ref["lat_deg"]), math.radians(ref["lon_deg"])
        g_n = (np.radians(gnss["lat"]) - lat0) * WGS84_A
        g_e = (np.radians(gnss["lon"]) - lon0) * WGS84_A * math.cos(lat0)
    else:  # no GNSS fix and no configured reference: positions relative to the start, no fixes to draw
        g_n = g_e = np.array([])

    t = traj["t"] - traj["t"][0]
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    ax[0, 0].plot(traj["e"], traj["n"], lw=1, label="fused")
    ax[0, 0].plot(g_e, g_n, ".", ms=3, label=f"GNSS ({gnss['t'].size} fixes)")
    ax[0, 0].set(xlabel="east (m)", ylabel="north (m)", title="track", aspect="equal")
    ax[0, 0].legend()
    ax[0, 1].plot(t, np.hypot(traj["vn"], traj["ve"]), lw=1)
    ax[0, 1].set(xlabel="t (s)", ylabel="horizontal speed (m/s)", title="speed")
    for k in ("roll_deg", "pitch_deg", "yaw_deg"):
        ax[1, 0].plot(t, traj[k], lw=1, label=k.split("_")[0])
    ax[1, 0].set(xlabel="t (s)", ylabel="deg", title="attitude")
    ax[1, 0].legend()
    ax[1, 1].semilogy(t, np.hypot(traj["sigma_n"], traj["sigma_e"]), lw=1)
    ax[1, 1].set(xlabel="t (s)", ylabel="m", title="1-sigma horizontal position")
    name = pathlib.Path(a.input).name
    c = summary["counts"]
    drift = "" if c["gnss_position"]["fused"] else " (no GNSS fused: free-inertial drift)"
    fig.suptitle(f"{name}: {summary['output_rows']} epochs, GNSS {c['gnss_position']['fused']} fused / "
                 f"{c['gnss_position']['gated']} gated, heading from {summary['alignment']['heading_source']}{drift}")
    fig.tight_layout()
    fig.savefig(a.out, dpi=100)
    print(f"{name}: {summary['output_rows']} rows, {c['gnss_position']['fused']} GNSS fixes fused; plot: {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
