"""examples/dask/fuse_many.py on a two-worker LocalCluster (loopback, processes): every result
equals `imunav fuse` on the same input, a broken input fails alone."""
import os
import sys

import pytest

import imunav
from conftest import SOURCE, run_cli

DASK_DIR = SOURCE / "examples" / "dask"
sys.path.insert(0, str(DASK_DIR))  # the workers (spawned) inherit sys.path and PYTHONPATH
os.environ["PYTHONPATH"] = os.pathsep.join([str(DASK_DIR), os.environ.get("PYTHONPATH", "")])
fuse_many = pytest.importorskip("fuse_many")
pytest.importorskip("dask.distributed")

INPUTS = [SOURCE / "examples" / "rtk-walk", SOURCE / "examples" / "logger" / "IMUDATA-ctverecChuze.BIN",
          SOURCE / "tests" / "data" / "imunav" / "IMUDATA-ctverecRychlaChuze.BIN"]


def test_local_cluster_results_equal_the_cli(tmp_path):
    from dask.distributed import Client

    paths = [str(p) for p in INPUTS] + [str(tmp_path / "missing")]
    with fuse_many.local_cluster(2) as cluster, Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        results = fuse_many.fuse_all(client, paths)
    assert [r["input"] for r in results] == paths
    assert not results[-1]["ok"] and "no such dataset directory or log file" in results[-1]["error"]
    for k, (path, r) in enumerate(zip(INPUTS, results)):
        assert r["ok"], r["error"]
        out = tmp_path / f"cli{k}"
        run_cli("fuse", path, "--out", out, "-q")
        imunav.write_trajectory(r["trajectory"], tmp_path / f"py{k}.csv")
        assert (tmp_path / f"py{k}.csv").read_bytes() == (out / "trajectory.csv").read_bytes(), path
    assert results[0]["errors"]["epochs"] > 100  # rtk-walk has truth.csv
