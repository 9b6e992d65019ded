#!/usr/bin/env python3
"""Fuses many recordings in parallel with dask.distributed and the imunav Python module.

    PYTHONPATH=build/python:examples/dask /usr/bin/python3 examples/dask/fuse_many.py \
        examples/ tests/data/imunav --workers 2 [--scheduler tcp://host:8786] [--table fleet.csv]

Every dataset directory (with imu.csv) and IMUnav log (.BIN, logger CSV) under the given folders
(imunav.find_inputs, the same search as `imunav batch`) becomes one task: imunav.fuse() in a
worker process, returning the trajectory arrays and the summary. Without --scheduler a
LocalCluster on the loopback interface is started (processes, one thread each); with it, the
tasks go to an existing cluster whose workers can import imunav (PYTHONPATH=build/python) and
read the same paths. A failing recording is reported and does not stop the others.
The workers import this file as the module `fuse_many` (it must be on their PYTHONPATH).
"""
import argparse
import csv
import sys
import time


def fuse_one(path, config=None, smooth=True):
    """One task: {"input", "ok", "error", "trajectory", "summary", "errors", "run_time_s"}."""
    import imunav  # imported in the worker

    start = time.perf_counter()
    out = {"input": path, "ok": False, "error": "", "trajectory": None, "summary": None, "errors": None}
    try:
        out["trajectory"], out["summary"] = imunav.fuse(path, config=config, smooth=smooth)
        data = imunav.read_recording(path)
        if data["truth"]["t"].size:
            out["errors"] = imunav.evaluate(out["trajectory"], data)
        out["ok"] = True
    except Exception as e:  # noqa: BLE001 - reported per recording, like `imunav batch`
        out["error"] = f"{type(e).__name__}: {e}"
    out["run_time_s"] = time.perf_counter() - start
    return out


def fuse_all(client, paths, config=None, smooth=True):
    """Submits one fuse_one() task per path and gathers the results (in the order of paths)."""
    futures = client.map(fuse_one, paths, config=config, smooth=smooth, pure=False)
    return client.gather(futures)


def local_cluster(n_workers=2):
    """A LocalCluster on loopback: worker processes with one thread each, no dashboard."""
    from dask.distributed import LocalCluster

    return LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                        dashboard_address=None)


def main(argv=None):
    import imunav
    from dask.distributed import Client

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("roots", nargs="+", help="folders searched for dataset directories and IMUnav logs")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    p.add_argument("--scheduler", help="address of an existing dask scheduler instead of a LocalCluster")
    p.add_argument("--no-smooth", action="store_true", help="forward filter only")
    p.add_argument("--table", help="CSV file with one row per recording")
    a = p.parse_args(argv)

    paths = imunav.find_inputs(a.roots)
    if not paths:
        print("no recordings found", file=sys.stderr)
        return 1
    cluster = None if a.scheduler else local_cluster(a.workers)
    with Client(a.scheduler or cluster) as client:
        results = fuse_all(client, paths, smooth=not a.no_smooth)
    if cluster is not None:
        cluster.close()
    rows = []
    for r in results:
        s, e = r["summary"], r["errors"]
        rows.append({"input": r["input"], "status": "ok" if r["ok"] else "failed", "error": r["error"],
                     "output_rows": s["output_rows"] if s else "",
                     "gnss_position_fused": s["counts"]["gnss_position"]["fused"] if s else "",
                     "horizontal_rms_m": f"{e['horizontal_rms_m']:.3f}" if e else "",
                     "run_time_s": f"{r['run_time_s']:.2f}"})
        print(f"{rows[-1]['status']:6} {r['input']}: " +
              (f"{s['output_rows']} rows" + (f", horizontal RMS {e['horizontal_rms_m']:.3f} m" if e else "")
               if r["ok"] else r["error"]))
    if a.table:
        with open(a.table, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    return 0 if all(r["ok"] for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
