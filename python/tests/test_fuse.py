"""imunav.fuse() against `imunav fuse` on the same recordings: the same trajectory (the arrays
printed by the same writer give the same bytes; compared as numbers, they agree to the CSV's
printed rounding) and the same summary counts."""
import json

import numpy as np
import pytest

import imunav
from conftest import SOURCE, assert_matches_csv_print, assert_same_results, read_csv_columns, run_cli

RTK_WALK = SOURCE / "examples" / "rtk-walk"
LOGGER_BIN = SOURCE / "examples" / "logger" / "IMUDATA-ctverecChuze.BIN"

# Keys of summary.json that are not fusion results (paths, wall time).
# The CLI's summary.json also has the command line it ran (Python's fuse() has none).
NOT_COMPARED = {"run_time_s", "trajectory", "events", "innovations", "dataset", "command_line"}


def cli_fuse(tmp_path, input_path, *flags):
    out = tmp_path / "cli"
    run_cli("fuse", input_path, "--out", out, "-q", *flags)
    return out


def compare(tmp_path, input_path, traj, summary, *flags):
    out = cli_fuse(tmp_path, input_path, *flags)
    cli_csv = (out / "trajectory.csv").read_bytes()
    # 1. The arrays written by the C++ trajectory writer reproduce the CLI's file byte for byte.
    imunav.write_trajectory(traj, tmp_path / "py.csv")
    assert (tmp_path / "py.csv").read_bytes() == cli_csv
    # 2. As numbers (parsed by Python), within the printed rounding of each column.
    assert_matches_csv_print(traj, read_csv_columns(out / "trajectory.csv"))
    # 3. The summary: every count, the reference, the alignment.
    cli_summary = json.loads((out / "summary.json").read_text())
    for s in (summary, cli_summary):  # the latency and correlation estimations' own wall times, as run_time_s
        s.get("gnss_time_offset_estimate", {}).pop("run_time_s", None)
        s.get("gnss_correlation_estimate", {}).pop("run_time_s", None)
    assert_same_results({k: v for k, v in summary.items() if k not in NOT_COMPARED},
                        {k: v for k, v in cli_summary.items() if k not in NOT_COMPARED})
    assert summary["dataset"] == str(input_path)
    return cli_summary


def test_dataset_smoothed_equals_cli(tmp_path):
    traj, summary = imunav.fuse(RTK_WALK)
    assert list(traj) == imunav.trajectory_columns(extra_columns=True)  # the default config writes them
    n = summary["output_rows"]
    assert n > 1000 and all(a.shape == (n,) and a.dtype == np.float64 for a in traj.values())
    s = compare(tmp_path, RTK_WALK, traj, summary)
    assert s["counts"]["gnss_position"]["fused"] > 400


def test_dataset_forward_only_differs_from_smoothed_and_equals_cli(tmp_path):
    fwd, summary = imunav.fuse(str(RTK_WALK), smooth=False)
    compare(tmp_path, RTK_WALK, fwd, summary, "--no-smooth")
    smoothed, _ = imunav.fuse(RTK_WALK, smooth=True)
    assert not np.array_equal(fwd["lat"], smoothed["lat"])  # the option reaches the engine


def test_logger_bin_equals_cli(tmp_path):
    traj, summary = imunav.fuse(LOGGER_BIN, output_rate=10)
    compare(tmp_path, LOGGER_BIN, traj, summary, "--output-rate", "10")
    assert np.all(np.diff(traj["t"]) > 0)


def test_config_dict_and_file_are_the_same_config(tmp_path):
    cfg = {"smoother": {"enabled": False}, "output": {"rate_hz": 5, "extra_columns": False},
           "gnss": {"use_velocity": False}}
    path = tmp_path / "cfg.json"
    path.write_text(json.dumps(cfg))
    a, sa = imunav.fuse(RTK_WALK, config=cfg)
    b, sb = imunav.fuse(RTK_WALK, config=str(path))
    assert list(a) == imunav.trajectory_columns()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    assert sa["counts"]["gnss_velocity"]["fused"] == 0 and sa["counts"]["gnss_velocity"]["disabled"] > 0
    compare(tmp_path, RTK_WALK, a, sa, "--config", path)


def test_dataset_dict_input_equals_path_input():
    d = imunav.read_dataset(RTK_WALK)
    a, _ = imunav.fuse(d, smooth=False, output_rate=1)
    b, _ = imunav.fuse(RTK_WALK, smooth=False, output_rate=1)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])


def test_no_mag_flag():
    _, s = imunav.fuse(LOGGER_BIN, mag=False, smooth=False, output_rate=1)
    assert s["counts"]["mag"]["fused"] == 0 and s["counts"]["mag"]["disabled"] == s["counts"]["mag"]["input"] > 0


def test_bad_config_key_raises_with_the_key_named():
    with pytest.raises(imunav.InputError, match=r"unknown key 'gnss\.positon_noise_scale'.*did you mean"):
        imunav.fuse(RTK_WALK, config={"gnss": {"positon_noise_scale": 1}})


def test_threads_fusing_at_once_give_the_serial_results():
    # fuse() releases the GIL; concurrent runs must not share state (engine/batch.hpp).
    from concurrent.futures import ThreadPoolExecutor

    inputs = [RTK_WALK, LOGGER_BIN, RTK_WALK, LOGGER_BIN]
    serial = [imunav.fuse(p, output_rate=5)[0] for p in inputs[:2]]
    with ThreadPoolExecutor(max_workers=4) as pool:
        parallel = list(pool.map(lambda p: imunav.fuse(p, output_rate=5)[0], inputs))
    for k, traj in enumerate(parallel):
        for col in traj:
            np.testing.assert_array_equal(traj[col], serial[k % 2][col], err_msg=f"{inputs[k]} {col}")
