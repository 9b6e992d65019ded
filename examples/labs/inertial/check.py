#!/usr/bin/python3
"""Checks Lab B's computed numbers (results.json of inertial_lab.py) against physical ranges,
against the numbers examples/labs/inertial/README.md states (so the guide cannot go stale), and a
few relations the guide's explanations rely on.

    /usr/bin/python3 examples/labs/inertial/check.py [OUT_DIR]      (default out/labs/inertial)
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import common  # noqa: E402

sci = common.sci
# (results key, format in the README or None for a range check only, lowest, highest)
EXPECTED = [
    # 1. at rest and walking
    ("static.samples", "%d", 8406, 8406),
    ("static.duration_s", "%.1f", 20.9, 21.1),
    ("static.mean_f_sensor.0", "%.3f", 2, 5),
    ("static.mean_f_sensor.1", "%.3f", 1, 3),
    ("static.mean_f_sensor.2", "%.3f", 8, 9.5),
    ("static.gravity_magnitude", "%.4f", 9.78, 9.84),
    ("static.normal_gravity_brno", "%.4f", 9.809, 9.8092),
    ("static.gravity_error_percent", "%.2f", -0.3, 0.3),
    ("static.still_s", "%.0f", 20, 20),
    ("static.handling_accel_norm_max", "%.1f", 10.5, 30),
    ("static.gravity_magnitude_std", "%.4f", 0.001, 0.05),
    ("static.gyro_norm_deg_s", "%.3f", 0.005, 0.5),
    ("static.earth_rate_deg_s", "%.4f", 0.0041, 0.0042),
    ("static.gyro_over_earth_rate", "%.0f", 2, 100),
    ("rectangle_imu.accel_norm_min", "%.1f", 1, 9),
    ("rectangle_imu.accel_norm_max", "%.1f", 11, 30),
    ("rectangle_imu.yaw_rate_max_deg_s", "%.0f", 45, 400),
    # 2. six-position calibration (simulated)
    ("calibration.gravity_local", "%.6f", 9.8090, 9.8092),
    ("calibration.gravity_local", "%.4f", 9.8090, 9.8092),
    ("calibration.poses", None, 6, 6),
    ("calibration.segments_found", "%d", 6, 6),
    ("calibration.bias.0", "%.4f", 0.11, 0.13),
    ("calibration.bias.1", "%.4f", -0.10, -0.08),
    ("calibration.bias.2", "%.4f", 0.20, 0.22),
    ("calibration.bias_error_max", None, 0, 0.01),
    ("calibration.gain.0", "%.5f", 0.99, 1.01),
    ("calibration.gain.1", "%.5f", 0.99, 1.01),
    ("calibration.gain.2", "%.5f", 0.99, 1.01),
    ("calibration.true_gain.0", "%.5f", 0.99502, 0.99503),
    ("calibration.true_gain.1", "%.5f", 1.00401, 1.00402),
    ("calibration.true_gain.2", "%.5f", 0.99304, 0.99305),
    ("calibration.gain_error_ppm_max", None, 0, 2000),
    ("calibration.imunav_rms_before", "%.5f", 0.05, 0.5),
    ("calibration.validation.raw_mean", "%.4f", 9.7, 9.95),
    ("calibration.validation.raw_min", "%.4f", 9.5, 9.8),
    ("calibration.validation.raw_max", "%.4f", 9.9, 10.2),
    ("calibration.validation.raw_rms_error", "%.4f", 0.05, 0.5),
    ("calibration.validation.corrected_mean", "%.4f", 9.800, 9.818),
    ("calibration.validation.corrected_min", "%.4f", 9.79, 9.81),
    ("calibration.validation.corrected_max", "%.4f", 9.805, 9.83),
    ("calibration.validation.corrected_rms_error", "%.4f", 0, 0.02),
    # 3. Allan deviation
    ("allan.logger_duration_s", "%.1f", 19.9, 20.1),
    ("allan.logger.gyro_noise_density.0", sci(2), 1e-5, 2e-4),
    ("allan.logger.gyro_noise_density.1", sci(2), 1e-5, 2e-4),
    ("allan.logger.gyro_noise_density.2", sci(2), 1e-5, 2e-4),
    ("allan.preset.gyro_noise_density.2", sci(2), 5.9e-5, 6e-5),
    ("allan.logger_gyro_z_over_datasheet", "%.1f", 0.3, 3),
    ("allan.logger.accel_noise_density.2", sci(2), 5e-5, 1e-3),
    ("allan.preset.accel_noise_density.2", sci(2), 2.4e-4, 2.5e-4),
    ("allan.logger_accel_z_over_datasheet", "%.1f", 0.3, 3),
    ("allan.logger_whole_file.duration_s", "%.1f", 20.9, 21.1),
    ("allan.logger_whole_file.gyro_noise_density.2", sci(2), 5e-5, 1e-3),
    ("allan.whole_file_gyro_z_over_datasheet", "%.1f", 1, 10),
    ("allan.logger.minimum_at_edge.2", None, 1, 1),
    ("allan.sim.gyro_noise_density.0", sci(2), 7e-5, 8e-5),
    ("allan.sim_noise_max_deviation_percent", None, 0, 0.3),
    ("allan.sim.tau_at_minimum_s.0", "%.0f", 10, 500),
    # 4. tilt
    ("tilt.roll_deg", "%.2f", -21, -18),
    ("tilt.pitch_deg", "%.2f", 10, 13),
    ("tilt.imunav_roll_deg", "%.2f", -21, -18),
    ("tilt.imunav_pitch_deg", "%.2f", 10, 13),
    ("tilt.roll_std_deg", "%.2f", 0.01, 1),
    ("tilt.pitch_std_deg", "%.2f", 0.01, 1),
    # 5. pure INS
    ("rectangles.0.closure_horizontal_m", "%.2f", 0.1, 10),
    ("rectangles.1.closure_horizontal_m", "%.2f", 5, 100),
    ("rectangles.2.closure_horizontal_m", "%.2f", 0.1, 10),
    ("rectangles.0.closure_vertical_m", "%.2f", 0, 10),
    ("rectangles.1.closure_vertical_m", "%.2f", 0, 10),
    ("rectangles.2.closure_vertical_m", "%.2f", 0, 10),
    ("rectangle_no_reference.closure_vertical_m", "%.2f", 3, 15),
    ("rectangle_no_reference.gravity_difference", "%.4f", 0.0287, 0.0289),
    ("ins_rtk_walk.rms_before_cut_m", None, 0, 0.2),
    ("ins_rtk_walk.error_after_s.5", "%.2f", 0, 1),
    ("ins_rtk_walk.error_after_s.10", "%.2f", 0.1, 5),
    ("ins_rtk_walk.error_after_s.20", "%.2f", 0.5, 20),
    ("ins_rtk_walk.error_after_s.40", "%.2f", 2, 100),
    ("ins_rtk_walk.error_at_end_m", "%.0f", 50, 5000),
    ("ins_rtk_walk.end_after_cut_s", "%.0f", 100, 115),
    # 6. fusion and noise
    ("fusion.gnss_rows_kept", "%d", 90, 120),
    ("fusion.noise_scales.0.rms_m", "%.3f", 0.1, 3),
    ("fusion.noise_scales.0.rms_gaps_m", "%.3f", 0.1, 5),
    ("fusion.noise_scales.1.rms_m", "%.3f", 0.1, 3),
    ("fusion.noise_scales.1.rms_gaps_m", "%.3f", 0.1, 5),
    ("fusion.noise_scales.2.rms_m", "%.3f", 0.1, 3),
    ("fusion.noise_scales.2.rms_gaps_m", "%.3f", 0.1, 5),
    ("fusion.noise_scales.3.rms_m", "%.3f", 0.1, 3),
    ("fusion.noise_scales.3.rms_gaps_m", "%.3f", 0.1, 5),
    ("fusion.noise_scales.4.rms_m", "%.3f", 0.1, 3),
    ("fusion.noise_scales.4.rms_gaps_m", "%.3f", 0.1, 5),
    ("fusion.tuned.accelerometer_noise", "%.3f", 0.01, 100),
    ("fusion.tuned.gyroscope_noise", "%.6f", 1e-6, 1e-2),
    ("fusion.tuned.rms_m", "%.3f", 0.1, 3),
    ("fusion.tuned.rms_gaps_m", "%.3f", 0.1, 5),
    ("fusion.smoothed_default_rms_gaps_m", "%.3f", 0.01, 0.5),
]

RELATIONS = [
    ("calibration brings |f| closer to g on the validation recording (RMS at least 5x smaller)",
     lambda r: r["calibration"]["validation"]["corrected_rms_error"] * 5 < r["calibration"]["validation"]["raw_rms_error"]),
    ("accelerometer tilt agrees with imunav's leveling to 0.05 deg",
     lambda r: abs(r["tilt"]["roll_deg"] - r["tilt"]["imunav_roll_deg"]) < 0.05
     and abs(r["tilt"]["pitch_deg"] - r["tilt"]["imunav_pitch_deg"]) < 0.05),
    ("pure INS error grows after the last fix (5 s < 10 s < 20 s < 40 s < end)",
     lambda r: (lambda e: e["5"] < e["10"] < e["20"] < e["40"] < r["ins_rtk_walk"]["error_at_end_m"])(r["ins_rtk_walk"]["error_after_s"])),
    ("the half second of handling at the end of the static file inflates the white-noise fit",
     lambda r: r["allan"]["logger_whole_file"]["gyro_noise_density"][2] > 2 * r["allan"]["logger"]["gyro_noise_density"][2]),
    ("the wrong reference (0 N) makes the vertical drift worse",
     lambda r: r["rectangle_no_reference"]["closure_vertical_m"] > r["rectangles"][0]["closure_vertical_m"]),
    ("process noise: the default k = 1 is the best of the five scales, both extremes are worse",
     lambda r: r["fusion"]["best_scale"] == 1.0
     and min(r["fusion"]["noise_scales"][0]["rms_gaps_m"], r["fusion"]["noise_scales"][4]["rms_gaps_m"])
     > r["fusion"]["default_rms_gaps_m"]),
    ("imunav tune (which minimises the per-epoch errors) lowers the all-epoch horizontal RMS",
     lambda r: r["fusion"]["tuned"]["rms_m"] < r["fusion"]["noise_scales"][2]["rms_m"]),
    ("the smoother beats the forward filter inside the gaps",
     lambda r: r["fusion"]["smoothed_default_rms_gaps_m"] < r["fusion"]["default_rms_gaps_m"]),
]

if __name__ == "__main__":
    common.check_main("inertial", EXPECTED, RELATIONS)
