"""The evaluation scripts the docs' commands use (scripts/): cut_start.py keeps exactly the rows
from its cut on, and mounting_truth.py finds a known mounting in a trajectory built from it."""
import csv
import math
import subprocess
import sys

import numpy as np

from conftest import SOURCE

SCRIPTS = SOURCE / "scripts"
DRIVE = SOURCE / "examples" / "rtk-drive-a"


def run(script, *args):
    return subprocess.run([sys.executable, SCRIPTS / script, *map(str, args)], capture_output=True, text=True)


def times(path):
    with open(path) as f:
        next(f)
        return [float(line.split(",", 1)[0]) for line in f if line.strip()]


def test_cut_start_keeps_the_rows_from_the_middle_of_the_imu_span(tmp_path):
    dst = tmp_path / "half"
    p = run("cut_start.py", DRIVE, dst, "mid")
    assert p.returncode == 0, p.stderr
    t_imu = times(DRIVE / "imu.csv")
    t_cut = 0.5 * (t_imu[0] + t_imu[-1])
    for name in ("imu.csv", "gnss.csv", "truth.csv"):
        src, out = times(DRIVE / name), times(dst / name)
        assert out == [t for t in src if t >= t_cut], name  # every later row, in order, none earlier
        assert 0 < len(out) < len(src), name
    # The other files are copied as they are; the header rows too.
    assert (dst / "dataset.json").read_bytes() == (DRIVE / "dataset.json").read_bytes()
    assert (dst / "imu.csv").open().readline() == (DRIVE / "imu.csv").open().readline()
    # Nothing is overwritten.
    again = run("cut_start.py", DRIVE, dst, "10")
    assert again.returncode != 0 and "exists" in again.stderr


def test_cut_start_refuses_a_cut_after_the_recording(tmp_path):
    p = run("cut_start.py", DRIVE, tmp_path / "late", "1e6")
    assert p.returncode != 0 and "after the last IMU sample" in p.stderr
    assert not (tmp_path / "late").exists()


def quat_from_euler(roll, pitch, yaw):  # Hamilton, scalar first, ZYX (body to navigation)
    cr, sr, cp, sp, cy, sy = (math.cos(roll / 2), math.sin(roll / 2), math.cos(pitch / 2), math.sin(pitch / 2),
                              math.cos(yaw / 2), math.sin(yaw / 2))
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy)


def test_mounting_truth_finds_the_mounting_a_trajectory_was_built_with(tmp_path):
    # A car driving a curve, the IMU turned in it by the mounting: C_vb = Rz(yaw) Ry(pitch) (the
    # angles of vehicle.mount_rpy_deg) is the body's attitude in the vehicle's axes, so the body's
    # yaw is the course + the mounting's yaw and its pitch the velocity's climb + the mounting's
    # pitch (no sideslip).
    mount_yaw, mount_pitch = math.radians(2.5), math.radians(-1.2)
    t = np.arange(0.0, 60.0, 0.1)
    course = 0.02 * t
    climb = math.radians(1.0) * np.sin(0.1 * t)
    speed = 8.0
    truth = tmp_path / "truth.csv"
    traj = tmp_path / "trajectory.csv"
    with truth.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "lat", "lon", "alt", "vn", "ve", "vd"])
        for k in range(len(t)):
            w.writerow([t[k], 40.0, -105.0, 1500.0, speed * math.cos(climb[k]) * math.cos(course[k]),
                        speed * math.cos(climb[k]) * math.sin(course[k]), -speed * math.sin(climb[k])])
    with traj.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "qw", "qx", "qy", "qz"])
        for k in range(len(t)):
            w.writerow([t[k], *quat_from_euler(0.0, climb[k] + mount_pitch, course[k] + mount_yaw)])
    p = run("mounting_truth.py", truth, traj)
    assert p.returncode == 0, p.stderr
    words = p.stdout.split()
    yaw = float(words[words.index("yaw") + 1])
    pitch = float(words[words.index("pitch") + 1])
    assert abs(yaw - 2.5) < 0.05, p.stdout
    assert abs(pitch - (-1.2)) < 0.05, p.stdout


def test_cut_gnss_gaps_removes_exactly_the_fixes_in_its_windows(tmp_path):
    dst = tmp_path / "gaps"
    p = run("cut_gnss_gaps.py", DRIVE, dst, "60:90,120.5:150")
    assert p.returncode == 0, p.stderr
    t0 = times(DRIVE / "imu.csv")[0]
    src, out = times(DRIVE / "gnss.csv"), times(dst / "gnss.csv")
    assert out == [t for t in src if not (60 <= t - t0 < 90 or 120.5 <= t - t0 < 150)]
    assert len(out) < len(src)
    assert (dst / "imu.csv").read_bytes() == (DRIVE / "imu.csv").read_bytes()
    again = run("cut_gnss_gaps.py", DRIVE, dst, "1:2")
    assert again.returncode != 0 and "exists" in again.stderr
    bad = run("cut_gnss_gaps.py", DRIVE, tmp_path / "bad", "60-90")
    assert bad.returncode != 0 and "START:END" in bad.stderr and not (tmp_path / "bad").exists()


def test_a_bad_time_stamp_is_reported_with_its_file_and_line(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    (src / "imu.csv").write_text("t,wx\n0.0,1\n0.5,1\nabc,1\n1.0,1\n")
    p = run("cut_start.py", src, tmp_path / "dst", "0.2")
    assert p.returncode != 0 and "imu.csv line 4, field t: not a number: 'abc'" in p.stderr


def test_a_bad_row_in_a_later_file_leaves_no_partial_copy(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    (src / "imu.csv").write_text("t,wx\n0.0,1\n0.5,1\n1.0,1\n")
    (src / "gnss.csv").write_text("t,lat\n0.1,1\n0.6,1\nx7,1\n")
    for script, spec in (("cut_start.py", "0.2"), ("cut_gnss_gaps.py", "0.2:0.4")):
        dst = tmp_path / ("dst-" + script)
        p = run(script, src, dst, spec)
        assert p.returncode != 0 and "gnss.csv line 4, field t: not a number: 'x7'" in p.stderr
        assert not dst.exists()
    assert sorted(x.name for x in tmp_path.iterdir()) == ["src"]
