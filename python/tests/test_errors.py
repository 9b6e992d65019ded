"""Errors as the CLI's: bad input raises imunav.InputError with file, line and field (as the
message names them), a refused or unwritable output imunav.OutputError, and the Python writers
refuse to overwrite a dataset unless force=True, like the CLI's --force."""
import shutil

import numpy as np
import pytest

import imunav
from conftest import SOURCE, run_cli

SIM_DRIVE = SOURCE / "examples" / "sim-drive"
STATIC = SOURCE / "configs" / "scenarios" / "static.json"


def small_dataset(tmp_path, name="ds"):
    """sim-drive's first 200 IMU samples and its first gnss rows, as a dataset directory."""
    d = tmp_path / name
    d.mkdir()
    for f, n in (("imu.csv", 201), ("gnss.csv", 4)):
        lines = (SIM_DRIVE / f).read_text().splitlines(keepends=True)[:n]
        (d / f).write_text("".join(lines))
    return d


def test_missing_path_is_an_input_error_with_its_attributes(tmp_path):
    nope = tmp_path / "no" / "such" / "dir"
    for call in (imunav.fuse, imunav.read_recording, imunav.read_dataset):
        with pytest.raises(imunav.InputError) as e:
            call(nope)
        assert e.value.file == str(nope), call
        assert e.value.line == 0 and e.value.field == ""
        assert str(e.value).startswith(str(nope) + ": ")
        assert isinstance(e.value, ValueError)
    assert run_cli("fuse", nope, "--out", tmp_path / "out", check=False).returncode == 3  # the CLI's class


def test_missing_column_names_the_column_as_field(tmp_path):
    d = small_dataset(tmp_path)
    lines = (d / "gnss.csv").read_text().splitlines()
    header = lines[0].split(",")
    k = header.index("lon")
    (d / "gnss.csv").write_text("\n".join(",".join(c for i, c in enumerate(l.split(",")) if i != k) for l in lines) + "\n")
    with pytest.raises(imunav.InputError, match="missing required column 'lon'") as e:
        imunav.read_dataset(d)
    assert e.value.file == str(d / "gnss.csv") and e.value.line == 1 and e.value.field == "lon"


def test_columns_given_together_name_the_missing_one(tmp_path):
    d = small_dataset(tmp_path)
    (d / "gnss.csv").write_text("t,lat,lon,alt,vn\n0.5,49.0,16.0,300.0,1.0\n")
    with pytest.raises(imunav.InputError, match="must be given together") as e:
        imunav.read_dataset(d)
    assert e.value.field == "ve" and e.value.line == 1
    with pytest.raises(imunav.InputError) as e:  # through fuse() the same error
        imunav.fuse(d)
    assert e.value.field == "ve"


def test_config_errors_carry_the_key(tmp_path):
    with pytest.raises(imunav.InputError) as e:
        imunav.fuse(SIM_DRIVE, config={"gnss": {"min_fix": "3"}})
    assert e.value.field == "gnss.min_fix" and "key 'gnss.min_fix'" in str(e.value)


def test_write_dataset_refuses_an_existing_dataset_unless_forced(tmp_path):
    d = imunav.read_dataset(small_dataset(tmp_path))
    out = tmp_path / "copy"
    imunav.write_dataset(d, out)
    imu = (out / "imu.csv").read_bytes()
    (out / "notes.txt").write_text("mine")
    half = dict(d, imu={k: v[:100] for k, v in d["imu"].items()})
    with pytest.raises(imunav.OutputError, match="already holds a dataset.*force=True") as e:
        imunav.write_dataset(half, out)
    assert isinstance(e.value, OSError) and e.value.path == str(out)
    assert (out / "imu.csv").read_bytes() == imu  # nothing replaced
    imunav.write_dataset(half, out, force=True)
    assert imunav.read_dataset(out)["imu"]["t"].size == 100
    assert (out / "notes.txt").read_text() == "mine"  # other files kept
    empty = tmp_path / "empty"
    empty.mkdir()
    imunav.write_dataset(d, empty)  # an empty folder is no one's files


def test_simulate_out_refuses_an_existing_dataset_unless_forced(tmp_path):
    out = tmp_path / "sim"
    first = imunav.simulate(STATIC, seed=1, out=out)
    imu = (out / "imu.csv").read_bytes()
    with pytest.raises(imunav.OutputError, match="already holds a dataset"):
        imunav.simulate(STATIC, seed=2, out=out)
    assert (out / "imu.csv").read_bytes() == imu
    second = imunav.simulate(STATIC, seed=2, out=out, force=True)
    assert not np.array_equal(first["imu"]["gx"], second["imu"]["gx"])
    assert (out / "imu.csv").read_bytes() != imu
    # The CLI refuses the same folder the same way (exit code 4).
    assert run_cli("simulate", "--scenario", STATIC, "--out", out, "-q", check=False).returncode == 4


def test_an_unwritable_output_is_an_output_error(tmp_path):
    traj, _ = imunav.fuse(small_dataset(tmp_path))
    target = tmp_path / "no-such-folder" / "trajectory.csv"
    with pytest.raises(imunav.OutputError, match="cannot open for writing") as e:
        imunav.write_trajectory(traj, target)
    assert e.value.path == str(target) + ".tmp"
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(imunav.OutputError, match="exists and is not a folder"):
        imunav.write_dataset(imunav.read_dataset(small_dataset(tmp_path, "ds2")), blocker)


def test_tune_out_refuses_an_existing_file_before_tuning(tmp_path):
    out = tmp_path / "tuned.json"
    out.write_text("mine")
    with pytest.raises(imunav.OutputError, match="already exists; pass force=True") as e:
        imunav.tune([small_dataset(tmp_path)], out=out)
    assert e.value.path == str(out)
    assert out.read_text() == "mine"


def test_a_file_of_no_known_type_is_an_input_error(tmp_path):
    junk = tmp_path / "junk.dat"
    junk.write_text("hello, world\n")
    with pytest.raises(imunav.InputError, match="not a known device log") as e:
        imunav.fuse(junk)
    assert e.value.file == str(junk)
