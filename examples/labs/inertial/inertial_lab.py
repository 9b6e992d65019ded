#!/usr/bin/python3
"""Lab B (inertial): what an IMU measures, six-position accelerometer calibration, Allan variance,
tilt from the accelerometer, pure inertial navigation and its drift, GNSS/INS fusion and the
effect of noise tuning. Guide: examples/labs/inertial/README.md.

    /usr/bin/python3 examples/labs/inertial/inertial_lab.py [--out out/labs/inertial]

Writes the figures (PNG) and results.json (every number the guide quotes) into the output
directory. Needs the imunav CLI (build/apps/imunav or $IMUNAV_CLI), numpy and matplotlib.
"""
import json
import math
import os
import shutil
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
import common as c  # noqa: E402

LOGGER = c.repo_path("examples", "logger")
STATIC_BIN = os.path.join(LOGGER, "IMUDATA-tiltedStationary.BIN")
RECTANGLES = [os.path.join(LOGGER, f"IMUDATA-ctverecChuze{s}.BIN") for s in ("", "2", "3")]
RTK_WALK = c.repo_path("examples", "rtk-walk")
# Brno, where the logger recordings were made: the indoor walk's GNSS fixes (49.2239 N, 16.5885 E,
# about 299 m above the ellipsoid, examples/logger/README.md and Lab A).
BRNO_LAT, BRNO_LON, BRNO_H = 49.2239, 16.5885, 299.0
# The accelerometer errors put into the simulated six-position recording (six-position.json: the
# mpu6050 preset's scale factors and misalignment, a fixed bias instead of a random turn-on bias).
SIM_ACCEL_BIAS = np.array([0.12, -0.09, 0.21])
SIM_ACCEL_SCALE_PPM = np.array([5000, -4000, 7000])
STILL_S = 20.0  # IMUDATA-tiltedStationary.BIN is still for its first 20 s, then picked up
NOISE_SCALES = [0.01, 0.1, 1.0, 10.0, 100.0]
GAPS = [(50, 60), (80, 90), (110, 120)]  # s after the first truth epoch: GNSS removed (lab part 6)


def decode(path, out):
    """imunav decode LOG --dataset DIR; returns (imu columns, dataset.json)."""
    name = os.path.basename(path).replace(".BIN", "")
    d = os.path.join(out, "datasets", name)
    c.run("decode", path, "--dataset", d)
    return c.read_csv(os.path.join(d, "imu.csv")), c.read_json(os.path.join(d, "dataset.json")), d


def sensor_to_body(info):
    m = info.get("sensor_to_body", {}).get("matrix")
    return np.array(m) if m else np.eye(3)


def tilt_deg(f_b):
    """Roll and pitch from a specific force in FRD body axes at rest. At rest f_b = R_nb^T (0, 0, -g)
    = g (sin(theta), -sin(phi) cos(theta), -cos(phi) cos(theta)), hence
    phi = atan2(-f_y, -f_z), theta = atan2(f_x, sqrt(f_y^2 + f_z^2))."""
    f_b = np.atleast_2d(f_b)
    roll = np.degrees(np.arctan2(-f_b[:, 1], -f_b[:, 2]))
    pitch = np.degrees(np.arctan2(f_b[:, 0], np.hypot(f_b[:, 1], f_b[:, 2])))
    return roll, pitch


def fuse(dataset, out, config=None, smooth=False, extra=()):
    """imunav fuse; returns (trajectory columns, summary.json)."""
    args = ["fuse", dataset, "--out", out, "-q"] + list(extra)
    if config:
        args += ["--config", config]
    if not smooth:
        args.append("--no-smooth")
    c.run(*args)
    return c.read_csv(os.path.join(out, "trajectory.csv")), c.read_json(os.path.join(out, "summary.json"))


def horizontal_error(traj, truth):
    """Per truth epoch inside the trajectory's time span: (t, horizontal error, vertical error),
    the trajectory interpolated linearly to the truth times, both mapped to north/east about the
    first truth point."""
    t = truth["t"]
    inside = (t >= traj["t"][0]) & (t <= traj["t"][-1])
    t = t[inside]
    lat0, lon0 = truth["lat"][inside][0], truth["lon"][inside][0]
    nt, et = c.local_ne(truth["lat"][inside], truth["lon"][inside], lat0, lon0)
    nf, ef = c.local_ne(np.interp(t, traj["t"], traj["lat"]), np.interp(t, traj["t"], traj["lon"]), lat0, lon0)
    dv = np.interp(t, traj["t"], traj["alt"]) - truth["alt"][inside]
    return t, np.hypot(nf - nt, ef - et), dv


def copy_dataset(src, dst, gnss_keep=None):
    """Copies a dataset directory; gnss_keep(t) -> bool mask thins gnss.csv."""
    os.makedirs(dst, exist_ok=True)
    for f in os.listdir(src):
        if f.endswith((".csv", ".json")) and f != "gnss.csv":
            shutil.copy(os.path.join(src, f), dst)
    if gnss_keep is not None:
        with open(os.path.join(src, "gnss.csv")) as f:
            lines = f.readlines()
        t = np.array([float(line.split(",")[0]) for line in lines[1:]])
        keep = gnss_keep(t)
        with open(os.path.join(dst, "gnss.csv"), "w") as f:
            f.write(lines[0])
            f.writelines(line for line, k in zip(lines[1:], keep) if k)
        return int(keep.sum())
    return 0


def still_part(out):
    """The tilted static recording up to STILL_S (the device is picked up after it) as a dataset
    directory with imu.csv and dataset.json; returns (full imu columns, info, directory)."""
    imu, info, d = decode(STATIC_BIN, out)
    keep = imu["t"] - imu["t"][0] < STILL_S
    still = os.path.join(out, "datasets", "tiltedStationary-still")
    os.makedirs(still, exist_ok=True)
    names = ["t", "ax", "ay", "az", "gx", "gy", "gz"]
    c.write_csv(os.path.join(still, "imu.csv"), {k: imu[k][keep] for k in names}, names, fmt="%.10g")
    info2 = dict(info)
    info2["name"] = "tiltedStationary-still"
    info2["description"] = f"the first {STILL_S:g} s of IMUDATA-tiltedStationary.BIN (still), lab B"
    c.write_json(os.path.join(still, "dataset.json"), info2)
    return imu, info, still


def part_gravity(out, plt, res):
    """1. What an IMU measures: gravity at rest (tilted static) and the effect of motion (rectangle)."""
    imu, info, _ = still_part(out)
    f_all = np.column_stack([imu["ax"], imu["ay"], imu["az"]])
    keep = imu["t"] - imu["t"][0] < STILL_S
    f = f_all[keep]
    w = np.column_stack([imu["gx"], imu["gy"], imu["gz"]])[keep]
    mag = np.linalg.norm(f, axis=1)
    g_brno = c.normal_gravity(BRNO_LAT, BRNO_H)
    res["static"] = {
        "samples": int(f_all.shape[0]), "duration_s": float(imu["t"][-1] - imu["t"][0]),
        "still_samples": int(f.shape[0]), "still_s": STILL_S,
        "handling_accel_norm_max": float(np.linalg.norm(f_all[~keep], axis=1).max()),
        "mean_f_sensor": f.mean(axis=0).tolist(), "gravity_magnitude": float(mag.mean()),
        "gravity_magnitude_std": float(mag.std()), "normal_gravity_brno": g_brno,
        "gravity_error_percent": float(100 * (mag.mean() - g_brno) / g_brno),
        "mean_w_sensor_deg_s": np.degrees(w.mean(axis=0)).tolist(),
        "gyro_norm_deg_s": float(np.degrees(np.linalg.norm(w.mean(axis=0)))),
        "earth_rate_deg_s": math.degrees(7.292115e-5),
    }
    res["static"]["gyro_over_earth_rate"] = res["static"]["gyro_norm_deg_s"] / res["static"]["earth_rate_deg_s"]
    # Tilt from the accelerometer (part 4) on the same recording.
    R = sensor_to_body(info)
    f_b = f @ R.T
    roll, pitch = tilt_deg(f_b)
    roll_m, pitch_m = tilt_deg(f_b.mean(axis=0))
    traj, summ = fuse(STATIC_BIN, os.path.join(out, "fused-static"), extra=["--no-mag"])
    res["tilt"] = {
        "roll_deg": float(roll_m[0]), "pitch_deg": float(pitch_m[0]),
        "roll_std_deg": float(roll.std()), "pitch_std_deg": float(pitch.std()),
        "imunav_roll_deg": float(summ["alignment"]["roll_deg"]),
        "imunav_pitch_deg": float(summ["alignment"]["pitch_deg"]),
    }

    fig, ax = plt.subplots(2, 2, figsize=(12, 6.5))
    t = imu["t"] - imu["t"][0]
    for k, lab in enumerate("xyz"):
        ax[0, 0].plot(t, f_all[:, k], lw=0.6, label=f"a{lab}")
    ax[0, 0].plot(t, np.linalg.norm(f_all, axis=1), "k", lw=0.6, label="|a|")
    ax[0, 0].axvline(STILL_S, color="0.5", ls="--", lw=1)
    ax[0, 0].axhline(g_brno, color="k", ls=":", lw=1)
    ax[0, 0].set_ylabel("specific force, m/s^2")
    ax[0, 0].set_title("tiltedStationary: accelerometer (sensor axes)")
    ax[0, 0].legend(ncol=4, loc="center right")
    roll_all, pitch_all = tilt_deg(f_all @ R.T)
    ax[1, 0].plot(t, roll_all, lw=0.6, label="roll")
    ax[1, 0].plot(t, pitch_all, lw=0.6, label="pitch")
    ax[1, 0].axvline(STILL_S, color="0.5", ls="--", lw=1)
    ax[1, 0].set_ylabel("deg")
    ax[1, 0].set_xlabel("t, s")
    ax[1, 0].set_title("tilt from the accelerometer, per sample")
    ax[1, 0].legend()

    imu_r, info_r, _ = decode(RECTANGLES[0], out)
    fr = np.column_stack([imu_r["ax"], imu_r["ay"], imu_r["az"]])
    wr = np.column_stack([imu_r["gx"], imu_r["gy"], imu_r["gz"]])
    tr = imu_r["t"] - imu_r["t"][0]
    mr = np.linalg.norm(fr, axis=1)
    ax[0, 1].plot(tr, mr, lw=0.5, color="k")
    ax[0, 1].axhline(g_brno, color="C3", ls=":")
    ax[0, 1].set_ylabel("|a|, m/s^2")
    ax[0, 1].set_title("ctverecChuze (rectangle walk): |specific force|")
    R_r = sensor_to_body(info_r)
    wz = (wr @ R_r.T)[:, 2]
    ax[1, 1].plot(tr, np.degrees(wz), lw=0.6)
    ax[1, 1].set_ylabel("body z rate, deg/s")
    ax[1, 1].set_xlabel("t, s")
    ax[1, 1].set_title("the turns in the yaw rate")
    c.save(fig, out, "imu_at_rest_and_walking.png")
    dt = np.diff(imu_r["t"]).mean()
    res["rectangle_imu"] = {"accel_norm_min": float(mr.min()), "accel_norm_max": float(mr.max()),
                            "yaw_rate_max_deg_s": float(np.degrees(np.abs(wz).max())),
                            "yaw_integral_deg": float(np.degrees(np.sum(wz) * dt))}


def part_calibration(out, plt, res):
    """2. Six-position accelerometer calibration on a simulated recording."""
    s1, s2, sc = (os.path.join(out, "sim", n) for n in ("six-position", "six-position-flipped", "six-combined"))
    c.run("simulate", "--scenario", os.path.join(HERE, "six-position.json"), "--out", s1, "-q")
    c.run("simulate", "--scenario", os.path.join(HERE, "six-position-flipped.json"), "--out", s2, "-q")
    # One recording: the flipped pose appended after the five others (same IMU error model).
    os.makedirs(sc, exist_ok=True)
    a, b = c.read_csv(os.path.join(s1, "imu.csv")), c.read_csv(os.path.join(s2, "imu.csv"))
    names = ["t", "ax", "ay", "az", "gx", "gy", "gz"]
    both = {k: np.concatenate([a[k], b[k] + (a["t"][-1] if k == "t" else 0)]) for k in names}
    c.write_csv(os.path.join(sc, "imu.csv"), both, names, fmt="%.10g")
    info = c.read_json(os.path.join(s1, "dataset.json"))
    info["name"] = "six-combined"
    info["description"] = "six-position.json followed by six-position-flipped.json (imunav simulate, lab B)"
    c.write_json(os.path.join(sc, "dataset.json"), info)

    g_local = c.normal_gravity(49.2239, 300.0)
    cal_path = os.path.join(out, "accel-calibration.json")
    if os.path.exists(cal_path):
        os.remove(cal_path)
    text = c.run("calibrate", "accel", sc, "--out", cal_path, "--gravity", "%.6f" % g_local, "-q")
    with open(os.path.join(out, "calibrate-accel.txt"), "w") as f:
        f.write(text)
    cal = c.read_json(cal_path)["accel"]
    M, bias = np.array(cal["matrix"]), np.array(cal["bias"])

    # Pose means (the same static segments the calibration found: 2 s in the middle of each hold).
    f = np.column_stack([both["ax"], both["ay"], both["az"]])
    t = both["t"]
    holds = [(0, 10), (14, 24), (30, 40), (44, 54), (60, 70), (70, 80)]
    means = np.array([f[(t > s + 2) & (t < e - 2)].mean(axis=0) for s, e in holds])
    raw = np.linalg.norm(means, axis=1)
    corrected = np.linalg.norm((means - bias) @ M.T, axis=1)
    true_gain = 1.0 / (1.0 + 1e-6 * SIM_ACCEL_SCALE_PPM)
    res["calibration"] = {
        "gravity_local": g_local,
        "poses": len(holds),
        "raw_magnitudes": raw.tolist(), "corrected_magnitudes": corrected.tolist(),
        "raw_mean": float(raw.mean()), "raw_min": float(raw.min()), "raw_max": float(raw.max()),
        "corrected_mean": float(corrected.mean()),
        "corrected_max_error": float(np.max(np.abs(corrected - g_local))),
        "raw_max_error": float(np.max(np.abs(raw - g_local))),
        "bias": bias.tolist(), "true_bias": SIM_ACCEL_BIAS.tolist(),
        "bias_error_max": float(np.max(np.abs(bias - SIM_ACCEL_BIAS))),
        "gain": np.diag(M).tolist(), "true_gain": true_gain.tolist(),
        "gain_error_ppm_max": float(1e6 * np.max(np.abs(np.diag(M) - true_gain))),
        "model": cal.get("report", {}).get("model", ""),
    }
    # The six poses give six equations for six unknowns: the fit is exact and its residual says
    # nothing. Validate on an independent recording: the same poses with other noise (seeds 11, 12).
    v1, v2 = os.path.join(out, "sim", "six-position-seed11"), os.path.join(out, "sim", "six-position-flipped-seed12")
    c.run("simulate", "--scenario", os.path.join(HERE, "six-position.json"), "--out", v1, "--seed", "11", "-q")
    c.run("simulate", "--scenario", os.path.join(HERE, "six-position-flipped.json"), "--out", v2, "--seed", "12", "-q")
    va, vb = c.read_csv(os.path.join(v1, "imu.csv")), c.read_csv(os.path.join(v2, "imu.csv"))
    vf = np.vstack([np.column_stack([va["ax"], va["ay"], va["az"]]), np.column_stack([vb["ax"], vb["ay"], vb["az"]])])
    vt = np.concatenate([va["t"], vb["t"] + va["t"][-1]])
    vmeans = np.array([vf[(vt > s + 2) & (vt < e - 2)].mean(axis=0) for s, e in holds])
    vraw = np.linalg.norm(vmeans, axis=1)
    vcor = np.linalg.norm((vmeans - bias) @ M.T, axis=1)
    res["calibration"]["validation"] = {
        "raw_magnitudes": vraw.tolist(), "corrected_magnitudes": vcor.tolist(),
        "raw_mean": float(vraw.mean()), "raw_min": float(vraw.min()), "raw_max": float(vraw.max()),
        "corrected_mean": float(vcor.mean()), "corrected_min": float(vcor.min()), "corrected_max": float(vcor.max()),
        "raw_rms_error": float(np.sqrt(np.mean((vraw - g_local) ** 2))),
        "corrected_rms_error": float(np.sqrt(np.mean((vcor - g_local) ** 2))),
    }
    seg_line = text.splitlines()[0]  # "INPUT: N IMU samples, K static segment(s) (thresholds ...)"
    res["calibration"]["segments_found"] = int(seg_line.split(" static segment")[0].split()[-1])
    rms_line = next((ln for ln in text.splitlines() if ln.startswith("RMS of |f| - g")), "")
    res["calibration"]["imunav_rms_before"] = float(rms_line.split(":")[1].split()[0]) if rms_line else -1.0
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.2))
    tt = t
    ax[0].plot(tt, f[:, 0], lw=0.6, label="ax")
    ax[0].plot(tt, f[:, 1], lw=0.6, label="ay")
    ax[0].plot(tt, f[:, 2], lw=0.6, label="az")
    ax[0].set_xlabel("t, s")
    ax[0].set_ylabel("m/s^2")
    ax[0].set_title("simulated six-position recording (MPU-6050 model)")
    ax[0].legend(ncol=3)
    x = np.arange(len(holds))
    ax[1].bar(x - 0.2, 1000 * (vraw - g_local), 0.4, label="raw")
    ax[1].bar(x + 0.2, 1000 * (vcor - g_local), 0.4, label="calibrated")
    ax[1].set_xticks(x, ["-z (level)", "-y", "+y", "+x", "-x", "+z (flipped)"])
    ax[1].set_xlabel("pose: the sensor axis along which the specific force (+g) points")
    ax[1].set_ylabel("|f| - g, mm/s^2")
    ax[1].set_title(f"|f| per pose, validation recording (g = {g_local:.4f} m/s^2)")
    ax[1].legend()
    c.save(fig, out, "six_position.png")


def part_allan(out, plt, res):
    """3. Allan deviation: the real 21 s static recording and a simulated 30-minute one."""
    _, _, still = still_part(out)
    c.run("allan", still, "--out", os.path.join(out, "allan-logger"), "-q")
    sim = os.path.join(out, "sim", "static-30min")
    c.run("simulate", "--scenario", os.path.join(HERE, "static-30min.json"), "--out", sim, "-q")
    c.run("allan", sim, "--out", os.path.join(out, "allan-sim"), "-q")
    c.run("allan", STATIC_BIN, "--out", os.path.join(out, "allan-logger-whole-file"), "-q")
    whole = c.read_json(os.path.join(out, "allan-logger-whole-file", "allan_report.json"))
    real = c.read_json(os.path.join(out, "allan-logger", "allan_report.json"))
    simr = c.read_json(os.path.join(out, "allan-sim", "allan_report.json"))
    preset = c.read_json(c.repo_path("configs", "sensors", "adis16505-2.json"))
    res["allan"] = {
        "logger": {k: real[s][q] for k, (s, q) in {
            "gyro_noise_density": ("gyro", "noise_density"), "accel_noise_density": ("accel", "noise_density"),
            "gyro_bias_instability": ("gyro", "bias_instability"), "accel_bias_instability": ("accel", "bias_instability"),
            "minimum_at_edge": ("gyro", "minimum_at_edge")}.items()},
        "logger_duration_s": real["duration_s"],
        "logger_whole_file": {"gyro_noise_density": whole["gyro"]["noise_density"],
                              "accel_noise_density": whole["accel"]["noise_density"],
                              "duration_s": whole["duration_s"]},
        "sim": {k: simr[s][q] for k, (s, q) in {
            "gyro_noise_density": ("gyro", "noise_density"), "accel_noise_density": ("accel", "noise_density"),
            "gyro_bias_instability": ("gyro", "bias_instability"), "accel_bias_instability": ("accel", "bias_instability"),
            "tau_at_minimum_s": ("gyro", "tau_at_minimum_s")}.items()},
        "sim_duration_s": simr["duration_s"],
        "preset": {k: preset[k] for k in ("gyro_noise_density", "accel_noise_density", "gyro_bias_instability",
                                           "accel_bias_instability")},
    }
    a = res["allan"]
    a["logger_gyro_z_over_datasheet"] = a["logger"]["gyro_noise_density"][2] / preset["gyro_noise_density"][2]
    a["logger_accel_z_over_datasheet"] = a["logger"]["accel_noise_density"][2] / preset["accel_noise_density"][2]
    a["whole_file_gyro_z_over_datasheet"] = (a["logger_whole_file"]["gyro_noise_density"][2]
                                             / preset["gyro_noise_density"][2])
    a["sim_gyro_noise_ratio"] = [s / p for s, p in zip(a["sim"]["gyro_noise_density"], preset["gyro_noise_density"])]
    a["sim_accel_noise_ratio"] = [s / p for s, p in zip(a["sim"]["accel_noise_density"], preset["accel_noise_density"])]
    a["sim_noise_max_deviation_percent"] = 100 * max(abs(r - 1) for r in a["sim_gyro_noise_ratio"] + a["sim_accel_noise_ratio"])
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.6))
    for k, sensor in enumerate(("gyro", "accel")):
        for rep, style, lab in ((real, "-", f"logger {STILL_S:g} s"), (simr, "--", "simulated 30 min")):
            cv = rep[sensor]["curve"]
            for j, axis in enumerate("xyz"):
                ax[k].loglog(cv["tau_s"], cv[axis], style, color=f"C{j}", label=f"{axis}, {lab}")
        unit = "rad/s" if sensor == "gyro" else "m/s^2"
        ax[k].set_xlabel("averaging time tau, s")
        ax[k].set_ylabel(f"Allan deviation, {unit}")
        ax[k].set_title(f"{sensor}: ADIS16505-2")
        ax[k].legend(fontsize=7, ncol=2)
    c.save(fig, out, "allan.png")


def part_pure_ins(out, plt, res):
    """5. Pure inertial navigation: the rectangle walks with GNSS and magnetometer off, and the RTK
    walk with GNSS removed after the first 25 s (error against truth)."""
    # The logger recordings without a fix have no location: give the reference (Brno), else the
    # filter takes 0 N 0 E and its normal gravity (9.780 m/s^2) is 0.029 m/s^2 off the local value.
    cfg = os.path.join(out, "ins-only.json")
    # Pure INS: no motion aid either (the platform detection would give a walker its steps).
    c.write_json(cfg, {"gnss": {"enabled": False}, "mag": {"enabled": False}, "platform": {"detect": False},
                       "reference": {"set": True, "lat_deg": BRNO_LAT, "lon_deg": BRNO_LON, "alt_m": BRNO_H}})
    cfg0 = os.path.join(out, "ins-only-no-reference.json")
    c.write_json(cfg0, {"gnss": {"enabled": False}, "mag": {"enabled": False}, "platform": {"detect": False}})
    traj0, _ = fuse(RECTANGLES[0], os.path.join(out, "ins-ctverecChuze-no-reference"), config=cfg0)
    res["rectangle_no_reference"] = {"closure_vertical_m": float(abs(traj0["d"][-1])),
                                     "gravity_difference": c.normal_gravity(BRNO_LAT, BRNO_H) - c.normal_gravity(0.0, 0.0)}
    fig, ax = plt.subplots(1, 2, figsize=(12, 5))
    res["rectangles"] = []
    for k, path in enumerate(RECTANGLES):
        name = os.path.basename(path).replace("IMUDATA-", "").replace(".BIN", "")
        traj, _ = fuse(path, os.path.join(out, "ins-" + name), config=cfg)
        t = traj["t"] - traj["t"][0]
        res["rectangles"].append({
            "name": name, "duration_s": float(t[-1]),
            "closure_horizontal_m": float(np.hypot(traj["n"][-1], traj["e"][-1])),
            "closure_vertical_m": float(abs(traj["d"][-1])),
            "max_extent_m": float(np.max(np.hypot(traj["n"], traj["e"]))),
            "end_speed_m_s": float(math.sqrt(traj["vn"][-1] ** 2 + traj["ve"][-1] ** 2 + traj["vd"][-1] ** 2)),
        })
        ax[0].plot(traj["e"], traj["n"], label=name)
        ax[0].plot(traj["e"][-1], traj["n"][-1], "x", color=f"C{k}")
        ax[1].plot(t, -traj["d"], label=name)
    ax[0].plot(0, 0, "ko")
    ax[0].set_aspect("equal")
    ax[0].set_xlabel("east, m (heading unknown: initial yaw 0)")
    ax[0].set_ylabel("north, m")
    ax[0].set_title("pure INS: 3.5 m x 4 m rectangle walks (x = end)")
    ax[0].legend()
    ax[1].set_xlabel("t, s")
    ax[1].set_ylabel("height above the start, m")
    ax[1].set_title("vertical channel")
    c.save(fig, out, "pure_ins_rectangles.png")

    truth = c.read_csv(os.path.join(RTK_WALK, "truth.csv"))
    t_cut = truth["t"][0] + 25.0
    d = os.path.join(out, "datasets", "rtk-walk-gnss-until-25s")
    copy_dataset(RTK_WALK, d, gnss_keep=lambda t: t <= t_cut)
    pcfg = os.path.join(out, "ins-after-25s.json")
    c.write_json(pcfg, {"platform": {"detect": False}})
    traj, _ = fuse(d, os.path.join(out, "ins-rtk-walk"), config=pcfg)
    t, eh, ev = horizontal_error(traj, truth)
    after = t > t_cut
    since = t - t_cut
    marks = {}
    for s in (5, 10, 20, 40):
        i = np.argmin(np.abs(since - s))
        marks[str(s)] = float(eh[i])
    res["ins_rtk_walk"] = {"cut_after_s": 25.0, "error_after_s": marks,
                           "error_at_end_m": float(eh[-1]), "end_after_cut_s": float(since[-1]),
                           "rms_before_cut_m": float(np.sqrt(np.mean(eh[~after] ** 2)))}
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.semilogy(since[after], np.maximum(eh[after], 1e-3), label="horizontal")
    ax.semilogy(since[after], np.maximum(np.abs(ev[after]), 1e-3), label="vertical")
    ts = np.linspace(1, since[-1], 100)
    ax.semilogy(ts, 0.5 * 0.02 * ts ** 2, "k:", label="accelerometer bias 0.02 m/s^2: b t^2 / 2")
    ax.semilogy(ts, 9.81 * math.radians(0.01) * ts ** 3 / 6, "k--", label="gyro bias 0.01 deg/s: g b t^3 / 6")
    ax.set_xlabel("time since the last GNSS fix, s")
    ax.set_ylabel("error against truth, m")
    ax.set_title("rtk-walk, GNSS removed after 25 s: pure INS drift")
    ax.legend()
    c.save(fig, out, "pure_ins_drift.png")


def part_fusion(out, plt, res):
    """6. GNSS/INS fusion on the RTK walk with GNSS thinned to 1 Hz and 10 s gaps every 30 s, and
    the effect of the process-noise setting (and of imunav tune) on the error against truth."""
    truth = c.read_csv(os.path.join(RTK_WALK, "truth.csv"))
    t0 = truth["t"][0]
    in_gap = lambda t: np.any([(t - t0 >= a) & (t - t0 < b) for a, b in GAPS], axis=0)  # noqa: E731
    d = os.path.join(out, "datasets", "rtk-walk-1hz-gaps")
    kept = copy_dataset(RTK_WALK, d, gnss_keep=lambda t: (np.abs(t - np.round(t)) < 1e-3) & ~in_gap(t))
    base = c.read_json(c.repo_path("configs", "default.json"))
    pn0 = dict(base["process_noise"])
    # No latency estimation: the walk's fixes and truth come from one receiver, so a clock offset
    # between IMU and GNSS (the engine finds about 0.03 s here) cannot be scored against this
    # truth, and it would mix with the process-noise effect studied here. No motion aid either
    # (the detected walker's ZUPT): this part is about the filter's process noise.
    no_latency = {"estimate_time_offset": False}
    no_aid = {"detect": False}
    rows = []
    for k in NOISE_SCALES:
        cfg = os.path.join(out, f"noise-x{k:g}.json")
        c.write_json(cfg, {"process_noise": {"accelerometer_noise": pn0["accelerometer_noise"] * k,
                                             "gyroscope_noise": pn0["gyroscope_noise"] * k},
                           "gnss": no_latency, "platform": no_aid})
        traj, _ = fuse(d, os.path.join(out, f"fused-x{k:g}"), config=cfg)
        t, eh, _ = horizontal_error(traj, truth)
        g = in_gap(t)
        rows.append({"scale": k, "rms_m": float(np.sqrt(np.mean(eh ** 2))),
                     "rms_gaps_m": float(np.sqrt(np.mean(eh[g] ** 2))), "max_m": float(eh.max())})
    ncfg = os.path.join(out, "no-smooth.json")
    c.write_json(ncfg, {"smoother": {"enabled": False}, "gnss": no_latency, "platform": no_aid})
    tuned = os.path.join(out, "tuned.json")
    # --consistency-weight 0: plain least squares on the errors. The walk's truth is the receiver's
    # own RTK solution, so its errors against truth say nothing about how honest the sigmas are.
    # --significance 0: the fit is handed out although it does not pass Akaike's criterion on this
    # one walk (tuned and scored on the same data: the lab shows what tuning does, not what a
    # second walk would gain).
    text = c.run("tune", d, "--config", ncfg, "--out", tuned, "--threads", "1", "--max-iterations", "10",
                 "--params", "accelerometer_noise,gyroscope_noise", "--consistency-weight", "0",
                 "--significance", "0", "-q")
    with open(os.path.join(out, "tune.txt"), "w") as f:
        f.write(text)
    tj = c.read_json(tuned)
    traj, _ = fuse(d, os.path.join(out, "fused-tuned"), config=tuned)
    t, eh, _ = horizontal_error(traj, truth)
    g = in_gap(t)
    scfg = os.path.join(out, "smoothed.json")
    c.write_json(scfg, {"gnss": no_latency, "platform": no_aid})
    sm, _ = fuse(d, os.path.join(out, "fused-default-smoothed"), config=scfg, smooth=True)
    ts_, eh_s, _ = horizontal_error(sm, truth)
    default_row = next(r for r in rows if r["scale"] == 1.0)
    res["fusion"] = {
        "gnss_rows_kept": kept, "gaps": [list(g) for g in GAPS],
        "noise_scales": rows,
        "best_scale": min(rows, key=lambda r: r["rms_gaps_m"])["scale"],
        "tuned": {"accelerometer_noise": tj["process_noise"]["accelerometer_noise"],
                  "gyroscope_noise": tj["process_noise"]["gyroscope_noise"],
                  "rms_m": float(np.sqrt(np.mean(eh ** 2))), "rms_gaps_m": float(np.sqrt(np.mean(eh[g] ** 2)))},
        "default_rms_gaps_m": default_row["rms_gaps_m"],
        "smoothed_default_rms_gaps_m": float(np.sqrt(np.mean(eh_s[in_gap(ts_)] ** 2))),
    }
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    sc = [r["scale"] for r in rows]
    ax[0].loglog(sc, [r["rms_gaps_m"] for r in rows], "o-", label="inside the gaps")
    ax[0].loglog(sc, [r["rms_m"] for r in rows], "s-", label="all epochs")
    ax[0].set_xlabel("process noise scale (accelerometer_noise and gyroscope_noise x k)")
    ax[0].set_ylabel("horizontal RMS error, m")
    ax[0].set_title("forward filter, 1 Hz GNSS with 10 s gaps")
    ax[0].legend()
    for k in (0.01, 1.0, 100.0):
        trj = c.read_csv(os.path.join(out, f"fused-x{k:g}", "trajectory.csv"))
        tt, e, _ = horizontal_error(trj, truth)
        ax[1].plot(tt - t0, e, lw=0.8, label=f"x{k:g}")
    ax[1].plot(t - t0, eh, lw=0.8, color="k", label="tuned")
    for a, b in GAPS:
        ax[1].axvspan(a, b, color="0.9")
    ax[1].set_xlabel("t, s (grey: GNSS gaps)")
    ax[1].set_ylabel("horizontal error, m")
    ax[1].set_title("error against RTK truth")
    ax[1].legend()
    c.save(fig, out, "noise_tuning.png")


def main():
    args = c.out_dir("inertial")
    plt = c.pyplot()
    res = {}
    part_gravity(args.out, plt, res)
    part_calibration(args.out, plt, res)
    part_allan(args.out, plt, res)
    part_pure_ins(args.out, plt, res)
    part_fusion(args.out, plt, res)
    c.write_json(os.path.join(args.out, "results.json"), res)
    print(json.dumps({k: res[k] for k in ("static", "tilt", "calibration")}, indent=1)[:3000])
    print(f"results: {os.path.join(args.out, 'results.json')}")


if __name__ == "__main__":
    main()
