"""Readers and decoders: the arrays equal the CSV files (parsed by Python) and the CLI's decode;
bad input raises imunav.InputError naming the file and line."""
import shutil
import sqlite3
import struct

import numpy as np
import pytest

import imunav
from conftest import SOURCE, read_csv_columns, run_cli

RTK_WALK = SOURCE / "examples" / "rtk-walk"
SIM_DRIVE = SOURCE / "examples" / "sim-drive"
BIN = SOURCE / "tests" / "data" / "imunav" / "IMUDATA-ctverecRychlaChuze.BIN"
LOGGER_CSV = SOURCE / "tests" / "data" / "imunav" / "ctverecRychlaChuze.csv"
UBX = SOURCE / "tests" / "data" / "rtk-walk" / "gnss_1730.ubx"
NMEA = SOURCE / "tests" / "data" / "nmea" / "handmade.nmea"


def assert_stream_equals_csv(stream, path):
    cols = read_csv_columns(path)
    for name, cells in cols.items():
        a = np.asarray(stream[name], dtype=float)
        if name == "fix":
            a = np.where(a < 0, np.nan, a)
        np.testing.assert_array_equal(a, cells, err_msg=f"{path}: column {name}")


@pytest.mark.parametrize("dataset", [RTK_WALK, SIM_DRIVE], ids=lambda p: p.name)
def test_read_dataset_arrays_equal_the_csv_files(dataset):
    d = imunav.read_dataset(dataset)
    for stream in ("imu", "mag", "gnss", "truth"):
        path = dataset / f"{stream}.csv"
        if path.exists():
            assert_stream_equals_csv(d[stream], path)
        else:
            assert d[stream]["t"].size == 0
    assert d["imu"]["t"].size > 10000


def test_read_dataset_info():
    d = imunav.read_dataset(RTK_WALK)
    assert d["info"]["name"] == "rtk-walk"
    np.testing.assert_array_equal(d["info"]["sensor_to_body"], [[0, -1, 0], [-1, 0, 0], [0, 0, -1]])
    np.testing.assert_array_equal(d["info"]["gnss_lever_arm_m"], [0, -0.05, 0])
    assert d["info"]["start_utc"] == "2025-08-28T17:30:22.961Z"


def test_write_then_read_dataset_round_trips(tmp_path):
    d = imunav.read_dataset(SIM_DRIVE)
    imunav.write_dataset(d, tmp_path / "copy")
    e = imunav.read_dataset(tmp_path / "copy")
    for stream in ("imu", "mag", "gnss", "truth"):
        for k in d[stream]:
            np.testing.assert_array_equal(d[stream][k], e[stream][k], err_msg=f"{stream}.{k}")


def test_decode_bin_equals_cli_decode(tmp_path):
    out = tmp_path / "ds"
    run_cli("decode", BIN, "--dataset", out, "-q")
    cli = imunav.read_dataset(out)
    py = imunav.decode(BIN)
    assert py["type"] == "IMUnav .BIN"
    for stream in ("imu", "mag", "gnss"):
        for k in cli[stream]:
            np.testing.assert_array_equal(py["dataset"][stream][k], cli[stream][k], err_msg=f"{stream}.{k}")
    assert py["conversion"]["imu_samples"] == cli["imu"]["t"].size
    assert py["report"]["records"] == py["records"]["adisDataCNT"].size


def test_decode_logger_csv_records_equal_the_file():
    py = imunav.decode(LOGGER_CSV)
    assert py["type"] == "IMUnav logger CSV"
    cols = read_csv_columns(LOGGER_CSV)
    assert py["report"]["bad_records"] == 0
    for name in ("adisAccelX", "adisGyroZ", "adisDataCNT", "lsmMagY", "fLat", "hAcc"):
        rec = py["records"][name]
        ok = np.isfinite(rec)  # blocks a record does not carry are NaN
        assert ok.sum() > 0
        np.testing.assert_allclose(rec[ok], cols[name][ok], rtol=1e-6, atol=1e-6, err_msg=name)


def test_decode_ubx_equals_the_dataset_gnss_csv():
    py = imunav.decode(UBX)
    assert py["type"] == "UBX"
    assert_stream_equals_csv(py["gnss"], SOURCE / "tests" / "data" / "rtk-walk" / "gnss.csv")


def test_decode_nmea_equals_cli_decode(tmp_path):
    run_cli("decode", NMEA, "--out", tmp_path / "gnss.csv", "-q")
    py = imunav.decode(NMEA)
    assert py["type"] == "NMEA 0183" and py["gnss"]["t"].size > 0
    assert_stream_equals_csv(py["gnss"], tmp_path / "gnss.csv")


def test_decode_ulog_equals_cli_decode(tmp_path):
    ulog = SOURCE / "tests" / "data" / "fuzz-seeds" / "ulog" / "sensor_gps.ulg"
    run_cli("decode", ulog, "--dataset", tmp_path / "ds", "-q")
    py = imunav.decode(ulog)
    assert py["type"] == "PX4 ULog"
    assert py["report"]["problems"] == 0 and py["report"]["dropouts"] == 1
    assert py["conversion"]["mag_topic"] == "sensor_mag" and py["conversion"]["mag_instance"] == 1
    info = py["dataset"]["info"]
    assert info["truth_independent"] is False and info["truth_source"].startswith("vehicle_global_position")
    for stream in ("imu", "mag", "gnss", "truth"):
        assert_stream_equals_csv(py["dataset"][stream], tmp_path / "ds" / (stream + ".csv"))


def write_phone_export(d):
    """A Sensor Logger export (phone_dataset.hpp): 2 s lying face up, the accelerometer half a sample after the gyroscope."""
    d.mkdir()
    t0 = 1749536000000000000

    def sensor(name, dt, offset, xyz):
        rows = ["time,seconds_elapsed,z,y,x"]
        for k in range(int(2 / dt)):
            t = offset + k * dt
            rows.append(f"{t0 + round(t * 1e9)},{t:.3f},{xyz[2]},{xyz[1]},{xyz[0]}")
        (d / name).write_text("\n".join(rows) + "\n")

    sensor("Gyroscope.csv", 0.01, 0.005, (0.001, -0.002, 0.003))
    sensor("TotalAcceleration.csv", 0.01, 0.0, (0.05, 0.1, 9.8))
    (d / "Location.csv").write_text(
        "time,seconds_elapsed,bearingAccuracy,speedAccuracy,verticalAccuracy,horizontalAccuracy,speed,bearing,"
        f"altitude,longitude,latitude\n{t0 + 1000000000},1,0,0,3,4.5,0,0,80,13.4,52.5\n")
    (d / "Metadata.csv").write_text("platform,device name,appVersion\nandroid,Pixel,1.40\n")


def test_decode_phone_export_equals_cli_decode(tmp_path):
    phone = tmp_path / "phone"
    write_phone_export(phone)
    run_cli("decode", phone, "--dataset", tmp_path / "ds", "-q")
    py = imunav.decode(phone)
    assert py["type"] == "Sensor Logger CSV export"
    assert py["conversion"]["platform"] == "android" and py["conversion"]["imu_samples"] == 199
    assert py["report"]["problems"] == 1  # the gyroscope's last row, after the accelerometer's
    np.testing.assert_allclose(py["dataset"]["gnss"]["h_acc"], [4.5 / 1.5096], rtol=1e-4)
    for stream in ("imu", "gnss"):
        assert_stream_equals_csv(py["dataset"][stream], tmp_path / "ds" / (stream + ".csv"))
    d = imunav.read_recording(phone)
    np.testing.assert_array_equal(d["imu"]["t"], py["dataset"]["imu"]["t"])


def write_ros2_bag(path):
    """A rosbag2 sqlite3 file (docs/ros2.md) with 20 Imu messages (FLU, little-endian CDR)."""
    db = sqlite3.connect(path)
    db.executescript(
        "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT, serialization_format TEXT);"
        "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);"
        "INSERT INTO topics VALUES(1, '/imu', 'sensor_msgs/msg/Imu', 'cdr');")
    for k in range(20):
        frame = b"imu_link\0"
        head = struct.pack("<4BiII", 0, 1, 0, 0, 1700000000, k * 10000000, len(frame)) + frame
        head += b"\0" * (-(len(head) - 4) % 8)
        cov = struct.pack("<9d", *([0.0] * 9))
        data = head + struct.pack("<4d", 0, 0, 0, 1) + cov + struct.pack("<3d", 0.1, 0.2, 0.3) + cov
        data += struct.pack("<3d", 0.0, 0.5, 9.81) + cov
        db.execute("INSERT INTO messages(topic_id, timestamp, data) VALUES(1, ?, ?)", (1700000000 * 10**9 + k * 10**7, data))
    db.commit()
    db.close()


def test_decode_ros2_bag_equals_cli_decode(tmp_path):
    bag = tmp_path / "drive.db3"
    write_ros2_bag(bag)
    run_cli("decode", bag, "--dataset", tmp_path / "ds", "-q")
    py = imunav.decode(bag)
    assert py["type"] == "ROS 2 bag"
    assert py["report"]["problems"] == 0 and py["report"]["decoded"] == 20
    assert py["conversion"]["imu_topic"] == "/imu"
    np.testing.assert_array_equal(py["dataset"]["imu"]["az"][:1], [-9.81])  # FLU -> FRD
    assert_stream_equals_csv(py["dataset"]["imu"], tmp_path / "ds" / "imu.csv")


def test_trajectory_reader_matches_the_csv(tmp_path):
    run_cli("fuse", RTK_WALK, "--out", tmp_path, "-q", "--output-rate", "2")
    traj = imunav.read_trajectory(tmp_path / "trajectory.csv")
    cols = read_csv_columns(tmp_path / "trajectory.csv")
    assert list(traj) == list(cols)
    for k in cols:
        np.testing.assert_array_equal(traj[k], cols[k], err_msg=k)


def test_bad_cell_raises_input_error_with_file_line_and_column(tmp_path):
    bad = tmp_path / "bad"
    shutil.copytree(SIM_DRIVE, bad)
    lines = (bad / "imu.csv").read_text().splitlines(keepends=True)
    header = lines[0].strip().split(",")
    cells = lines[4].strip().split(",")
    cells[header.index("gy")] = "abc"
    lines[4] = ",".join(cells) + "\n"
    (bad / "imu.csv").write_text("".join(lines))
    with pytest.raises(imunav.InputError) as e:
        imunav.read_dataset(bad)
    assert str(e.value).startswith(f"{bad / 'imu.csv'}:5: column 'gy': ")
    assert e.value.file == str(bad / "imu.csv") and e.value.line == 5 and e.value.field == "gy"
    assert isinstance(e.value, ValueError)
    with pytest.raises(imunav.InputError, match=r"imu\.csv:5: column 'gy'"):
        imunav.fuse(bad)


def test_missing_paths_and_non_logs_raise(tmp_path):
    with pytest.raises(imunav.InputError):
        imunav.read_dataset(tmp_path / "nope")
    with pytest.raises(ValueError, match="no such dataset directory or log file"):
        imunav.fuse(tmp_path / "nope")
    with pytest.raises(ValueError, match="UBX file has no IMU data"):
        imunav.fuse(UBX)
    (tmp_path / "empty.BIN").write_bytes(b"")
    with pytest.raises(imunav.InputError, match="empty.BIN: file is empty"):
        imunav.decode(tmp_path / "empty.BIN")


def test_find_inputs_lists_datasets_and_logs_like_batch():
    found = imunav.find_inputs(SOURCE / "examples")
    names = [p.split("/examples/", 1)[1] for p in found]
    assert names == ["logger/IMUDATA-chuzePoByte.BIN", "logger/IMUDATA-ctverecChuze.BIN",
                     "logger/IMUDATA-ctverecChuze2.BIN", "logger/IMUDATA-ctverecChuze3.BIN",
                     "logger/IMUDATA-tiltedStationary.BIN", "rtk-drive-a", "rtk-walk", "sim-drive"]
    assert imunav.find_inputs(str(LOGGER_CSV)) == [str(LOGGER_CSV)]
    with pytest.raises(ValueError, match="no such file or directory"):
        imunav.find_inputs(SOURCE / "no-such-folder")
