"""imunav: GNSS/INS fusion with a 22-state error-state Kalman filter (C++ engine, pybind11).

Recordings are given as paths (a dataset directory, docs/dataset-format.md, a Sensor Logger
export folder, docs/phone.md, or an IMUnav .BIN / logger CSV / PX4 ULog) or as the dataset dicts read_dataset() returns. Streams are dicts of
float64 numpy arrays named like the CSV columns; GNSS "fix" is int64 with -1 for no value.

    traj, summary = imunav.fuse("examples/rtk-walk")          # smoothed, default config
    traj["lat"], traj["sigma_n"], summary["counts"]["gnss_position"]["fused"]
    traj, summary = imunav.fuse(path, config={"smoother": {"enabled": False}})

Functions (all long ones release the GIL, so threads run them in parallel):
  fuse(input, config=None, smooth=None, output_rate=None, mag=True, gnss_velocity=True,
       calibration=None) -> (trajectory dict, summary dict)   as `imunav fuse`
  read_dataset(dir), read_recording(path), write_dataset(dataset, dir, force=False)
  decode(path, type="auto", imu="adis", sensor_to_body_rpy=None, ...)  as `imunav decode`
  read_trajectory(path), write_trajectory(trajectory, path), trajectory_columns(extra_columns)
  evaluate(trajectory, truth_dataset_or_dir) -> error statistics dict
  simulate(scenario, seed=None, out=None, force=False) -> dataset dict (+ "simulation" report)
  tune(inputs, config=None, params=[], truth_free=False, ..., objective="forward", out=None, force=False) -> tuned configuration dict
  default_config(), load_config(path_or_dict), find_inputs(roots)
  InsFilterMARG: MATLAB insfilterMARG facade (predict, fusegps, fusemag, correct, ...)
Errors, as the CLI's exit codes: InputError (a ValueError; exit code 3) for bad input names file,
line and field (attributes file, line (0: none), field ('' : none), message); OutputError (an
OSError; exit code 4, attribute path) for an output refused (write_dataset and simulate(out=)
into a folder that already holds files, unless force=True) or not written; ValueError for
arguments that do not fit (usage, exit code 2).
"""

from ._imunav import __version__  # noqa: F401
from ._imunav import (  # noqa: F401
    InputError,
    InsFilterMARG,
    OutputError,
    Residual,
    decode,
    default_config,
    evaluate,
    find_inputs,
    fuse,
    load_config,
    read_dataset,
    read_recording,
    read_trajectory,
    simulate,
    trajectory_columns,
    tune,
    write_dataset,
    write_trajectory,
)

__all__ = [
    "__version__", "InputError", "InsFilterMARG", "OutputError", "Residual", "decode", "default_config", "evaluate", "find_inputs",
    "fuse", "load_config", "read_dataset", "read_recording", "read_trajectory", "simulate",
    "trajectory_columns", "tune", "write_dataset", "write_trajectory",
]
