#!/usr/bin/python3
"""Checks Lab A's computed numbers (results.json of gnss_lab.py) against physical ranges and against
the numbers examples/labs/gnss/README.md states, so the guide cannot go stale.

    /usr/bin/python3 examples/labs/gnss/check.py [OUT_DIR]      (default out/labs/gnss)
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import common  # noqa: E402

# (results key, format in the README or None for a range check only, lowest, highest)
EXPECTED = [
    ("ubx.bytes", "%d", 1551471, 1551471),
    ("ubx.frames", "%d", 3400, 3400),
    ("ubx.messages.NAV-PVT", "%d", 536, 536),
    ("ubx.messages.RXM-RAWX", "%d", 536, 536),
    ("ubx.messages.RXM-SFRBX", "%d", 2328, 2328),
    ("ubx.bad_checksums", "%d", 0, 0),
    ("ubx.nmea_sentences", "%d", 2010, 2010),
    ("ubx.nmea_checksum_ok", "%d", 2010, 2010),
    ("ubx.nmea_types.TXT", "%d", 402, 402),
    ("ubx.rate_hz", "%.2f", 3.99, 4.01),
    ("ubx.duration_s", "%.2f", 130, 140),
    # the decoder agrees with the script's own NAV-PVT parser
    ("decode_ubx.rows", "%d", 536, 536),
    ("decode_ubx.max_lat_lon_diff_deg", None, 0, 1e-9),
    ("decode_ubx.max_h_acc_diff_m", None, 0, 1e-9),
    ("nav_pvt_first.t", "%.2f", 408639.75, 408639.75),
    ("nav_pvt_first.utc", "%s", "2025-08-28T17:30:21", "2025-08-28T17:30:21"),
    ("nav_pvt_first.fixType", "%d", 3, 3),
    ("nav_pvt_first.gnssFixOK", None, 1, 1),
    ("nav_pvt_first.diffSoln", None, 1, 1),
    ("nav_pvt_first.carrSoln", "%d", 2, 2),
    ("nav_pvt_first.numSV", "%d", 4, 40),
    ("nav_pvt_first.lat", "%.7f", 40.09, 40.10),
    ("nav_pvt_first.lon", "%.7f", -105.15, -105.14),
    ("nav_pvt_first.height", "%.3f", 1500, 1700),
    ("nav_pvt_first.hMSL", "%.3f", 1500, 1700),
    ("nav_pvt_first.hAcc", "%.3f", 0.001, 0.1),
    ("nav_pvt_first.vAcc", "%.3f", 0.001, 0.1),
    ("nav_pvt_first.sAcc", "%.3f", 0.001, 0.5),
    ("nav_pvt_first.pDOP", "%.2f", 0.5, 3),
    ("gga_first.quality", "%d", 4, 4),
    ("gga_first.satellites", "%d", 12, 12),
    ("gga_first.hdop", "%.2f", 0.3, 3),
    ("gga_first.geoid_separation_m", "%.3f", -30, -15),
    ("nmea_vs_ubx.epochs_matched", "%d", 536, 536),
    ("nmea_vs_ubx.max_horizontal_diff_mm", "%.1f", 0, 12),  # NAV-PVT's 1e-7 deg rounding
    ("nmea_vs_ubx.max_alt_diff_m", "%.3f", 0, 0.002),
    ("nmea_vs_ubx.geoid_separation_m", "%.3f", -21.4, -21.3),
    ("nmea_vs_ubx.nmea_h_acc_m.median", "%.2f", 0.5, 5),
    ("nmea_vs_ubx.ubx_h_acc_m.median", "%.3f", 0.005, 0.05),
    ("outdoor.fixType.3", "%d", 536, 536),
    ("outdoor.availability", None, 1.0, 1.0),
    ("outdoor.carrSoln.2", "%d", 300, 400),
    ("outdoor.carrSoln.1", "%d", 136, 236),
    ("outdoor.hAcc_m.min", "%.3f", 0.005, 0.05),
    ("outdoor.hAcc_m.max", "%.3f", 0.005, 0.05),
    ("outdoor.vAcc_m.min", "%.3f", 0.005, 0.05),
    ("outdoor.vAcc_m.max", "%.3f", 0.005, 0.05),
    ("outdoor.sAcc_m_s.min", "%.3f", 0.01, 0.2),
    ("outdoor.sAcc_m_s.max", "%.3f", 0.01, 0.2),
    ("outdoor.numSV.min", "%d", 10, 40),
    ("outdoor.numSV.max", "%d", 10, 40),
    ("outdoor.pDOP.min", "%.2f", 0.5, 3),
    ("outdoor.pDOP.max", "%.2f", 0.5, 3),
    # indoors: no fix in five recordings, metre-level fixes in the sixth
    ("logger_no_fix_files", "%d", 5, 5),
    ("logger_no_fix_hAcc_min_m", "%.0f", 100, 1e6),
    ("logger_no_fix_hAcc_max_km", "%.0f", 1, 1e3),
    ("indoor_walk.fixes_3d", "%d", 16, 16),
    ("indoor_walk.blocks", "%d", 16, 16),
    ("indoor_walk.hAcc_3d_m.min", "%.1f", 1, 20),
    ("indoor_walk.hAcc_3d_m.max", "%.1f", 1, 20),
    ("indoor_walk.hAcc_3d_m.median", "%.1f", 1, 20),
    ("indoor_walk.hAcc_first_m", "%.1f", 1, 20),
    ("indoor_walk.hAcc_last_m", "%.1f", 1, 20),
    ("indoor_walk.hAcc_peak_after_s", "%.0f", 2, 30),
    ("logger_no_fix_hAcc_increasing", None, 1, 1),
    # static scatter of the still start and end of the capture
    ("static.start.epochs", "%d", 30, 60),
    ("static.start.duration_s", "%.1f", 8, 15),
    ("static.start.carrSoln", None, 2, 2),
    ("static.start.drms_mm", "%.1f", 0.5, 20),
    ("static.start.std_n_mm", "%.1f", 0.1, 20),
    ("static.start.std_e_mm", "%.1f", 0.1, 20),
    ("static.start.std_u_mm", "%.1f", 0.1, 30),
    ("static.start.hAcc_median_mm", "%.0f", 5, 50),
    ("static.end.epochs", "%d", 50, 90),
    ("static.end.duration_s", "%.2f", 12, 22),
    ("static.end.carrSoln", None, 1, 1),
    ("static.end.drms_mm", "%.1f", 0.5, 20),
    ("static.end.std_u_mm", "%.1f", 0.1, 30),
]

if __name__ == "__main__":
    common.check_main("gnss", EXPECTED)
