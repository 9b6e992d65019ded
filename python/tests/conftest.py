"""Shared fixtures: the source tree, the imunav CLI (IMUNAV_CLI, set by CTest) and CLI runs."""
import csv
import os
import pathlib
import re
import subprocess

import numpy as np
import pytest

SOURCE = pathlib.Path(os.environ.get("IMUNAV_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
CLI = os.environ.get("IMUNAV_CLI", str(SOURCE / "build" / "apps" / "imunav"))

# Decimals of trajectory.csv (io/include/imunav/io/trajectory_writer.hpp).
TRAJECTORY_DECIMALS = {"t": 6, "lat": 9, "lon": 9, "qw": 9, "qx": 9, "qy": 9, "qz": 9,
                       "roll_deg": 5, "pitch_deg": 5, "yaw_deg": 5,
                       "bgx": 9, "bgy": 9, "bgz": 9, "bax": 6, "bay": 6, "baz": 6}
for _c in ("alt", "n", "e", "d", "vn", "ve", "vd", "mn", "me", "md", "bmx", "bmy", "bmz"):
    TRAJECTORY_DECIMALS[_c] = 4
for _c in ("sigma_n", "sigma_e", "sigma_d", "sigma_vn", "sigma_ve", "sigma_vd",
           "sigma_roll_deg", "sigma_pitch_deg", "sigma_yaw_deg"):
    TRAJECTORY_DECIMALS[_c] = 5


def run_cli(*args, check=True):
    """Runs the imunav CLI; returns the CompletedProcess (text)."""
    p = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"imunav {' '.join(map(str, args))} failed ({p.returncode}):\n{p.stderr}")
    return p


def read_csv_columns(path):
    """A CSV file as {column: float64 array}, parsed by Python (empty cells -> NaN)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], [r for r in rows[1:] if r]
    return {name: np.array([float(r[k]) if r[k] != "" else np.nan for r in body]) for k, name in enumerate(header)}


def assert_matches_csv_print(traj, csv_cols):
    """Every trajectory column equals the CSV cell up to the CSV's printed rounding."""
    assert set(csv_cols) == set(traj), (sorted(csv_cols), sorted(traj))
    for name, cells in csv_cols.items():
        a = np.asarray(traj[name])
        assert a.shape == cells.shape, name
        half_ulp = 0.5 * 10.0 ** -TRAJECTORY_DECIMALS[name]
        finite = np.isfinite(cells)
        assert np.array_equal(finite, np.isfinite(a)), name
        err = np.abs(a[finite] - cells[finite])
        assert err.size == 0 or err.max() <= half_ulp * (1 + 1e-6) + 1e-12 * np.abs(cells[finite]).max(), \
            f"{name}: max diff {err.max()} > {half_ulp}"


@pytest.fixture(scope="session")
def source():
    return SOURCE


def assert_same_results(a, b, rel=1e-12, path=""):
    """Two summaries / reports of the same run by the CLI and by the module: the same keys, counts,
    strings and flags exactly, every float to `rel` relative. Not bit for bit: the two are separate
    links of the same static libraries, and an inline template compiled into several objects (the
    Kalman update is used by the batch engine, the facade and the online engine) can differ in its
    last bit between them (GCC's inlining and FMA contraction are decided per object); each link
    keeps one of the copies. The trajectories printed by the writer still agree byte for byte."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), f"{path}: keys {sorted(set(a) ^ set(b))}"
        for k in a:
            assert_same_results(a[k], b[k], rel, f"{path}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{path}: lengths"
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same_results(x, y, rel, f"{path}[{i}]")
    elif isinstance(a, float) and isinstance(b, (float, int)) and not isinstance(b, bool):
        assert a == pytest.approx(b, rel=rel, abs=1e-300, nan_ok=True), f"{path}: {a} != {b}"
    elif isinstance(a, str) and isinstance(b, str) and a != b:
        # A message that prints numbers (the optimiser's termination): its words exactly, its
        # numbers to `rel`.
        pa, pb = _NUMBER.split(a), _NUMBER.split(b)
        assert len(pa) == len(pb), f"{path}: {a!r} != {b!r}"
        for i, (x, y) in enumerate(zip(pa, pb)):
            if i % 2 == 0:
                assert x == y, f"{path}: {a!r} != {b!r}"
            else:
                assert float(x) == pytest.approx(float(y), rel=rel, abs=1e-300), f"{path}: {a!r} != {b!r}"
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


_NUMBER = re.compile(r"([-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?)")
