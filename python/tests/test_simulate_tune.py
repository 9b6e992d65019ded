"""imunav.simulate() and imunav.tune() against `imunav simulate` / `imunav tune`."""
import json

import numpy as np

import imunav
from conftest import SOURCE, assert_same_results, run_cli

SCENARIO = SOURCE / "configs" / "scenarios" / "car-drive-short.json"
SIM_DRIVE = SOURCE / "examples" / "sim-drive"
WALK = SOURCE / "examples" / "rtk-walk"
SIM_CONFIG = SIM_DRIVE / "fuse-config.json"  # matches the simulated sensors (examples/README.md)


def test_simulate_equals_cli_and_seed_matters(tmp_path):
    run_cli("simulate", "--scenario", SCENARIO, "--seed", 5, "--out", tmp_path / "cli", "-q")
    cli = imunav.read_dataset(tmp_path / "cli")
    py = imunav.simulate(SCENARIO, seed=5, out=tmp_path / "py")
    assert py["simulation"]["seed"] == 5
    assert py["simulation"]["imu_samples"] == py["imu"]["t"].size
    for stream in ("imu", "mag", "gnss", "truth"):
        for k in cli[stream]:
            np.testing.assert_array_equal(py[stream][k], cli[stream][k], err_msg=f"{stream}.{k}")
    for name in ("imu.csv", "gnss.csv", "truth.csv"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    other = imunav.simulate(SCENARIO, seed=6)
    assert not np.array_equal(other["imu"]["gx"], py["imu"]["gx"])


def test_simulated_dict_fuses_close_to_truth():
    d = imunav.simulate(SCENARIO, seed=3)
    traj, summary = imunav.fuse(d, config=SIM_CONFIG, output_rate=10)
    errors = imunav.evaluate(traj, d)
    assert errors["epochs"] > 100
    assert errors["horizontal_rms_m"] < 5.0  # GNSS-aided car drive: metres, not tens of metres


def test_evaluate_at_the_antenna_of_a_real_walk():
    # The walk's truth is its receiver's RTK solution, at the antenna 5 cm from the IMU.
    traj, _ = imunav.fuse(WALK, smooth=False, output_rate=0)
    at_imu = imunav.evaluate(traj, WALK)
    at_antenna = imunav.evaluate(traj, WALK, at_antenna=True)
    assert at_antenna["epochs"] == at_imu["epochs"] > 500
    assert at_antenna["horizontal_rms_m"] < 0.5 * at_imu["horizontal_rms_m"]


def test_tune_equals_cli(tmp_path):
    args = ["--config", SIM_CONFIG, "--params", "gyroscope_noise", "--max-iterations", "2", "--threads", "1",
            "--prior-decades", "3"]
    run_cli("tune", SIM_DRIVE, "--out", tmp_path / "cli.json", "-q", *args)
    cli = json.loads((tmp_path / "cli.json").read_text())
    py = imunav.tune([SIM_DRIVE], config=SIM_CONFIG, params=["gyroscope_noise"], max_iterations=2, threads=1,
                      prior_decades=3, out=tmp_path / "py.json")
    written = json.loads((tmp_path / "py.json").read_text())
    for j in (cli, py, written):
        j["tuning_report"].pop("run_time_s")
    # The tuned configuration and the whole report. To 1e-6, not the conftest's 1e-12: the two links
    # keep different copies of the inline Kalman update (conftest), and the optimiser's steps carry
    # their last-bit differences into the tuned values (6.5e-9 relative measured after 2 iterations).
    assert_same_results(py, cli, rel=1e-6)
    assert written == py
    cost = py["tuning_report"]["cost"]
    # What the optimiser lowers is the objective (the errors, the consistency penalties, the prior):
    # the errors alone may rise to buy honest sigmas (here RMS error / RMS sigma 0.58 at the start).
    assert cost["kind"] == "truth" and py["tuning_report"]["rounds"] == 1
    assert cost["objective_after"] <= cost["objective_before"]
    assert cost["prior_decades"] == 3
