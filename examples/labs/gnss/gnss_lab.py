#!/usr/bin/python3
"""Lab A (GNSS): decoding u-blox UBX and NMEA, fix types and accuracy figures, availability indoors
and outdoors, the scatter of a static receiver. Guide: examples/labs/gnss/README.md.

    /usr/bin/python3 examples/labs/gnss/gnss_lab.py [--out out/labs/gnss]

Writes the figures (PNG) and results.json (every number the guide quotes) into the output
directory. Needs the imunav CLI (build/apps/imunav or $IMUNAV_CLI), numpy and matplotlib.
"""
import collections
import os
import struct
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import common as c  # noqa: E402

UBX = c.repo_path("tests", "data", "rtk-walk", "gnss_1730.ubx")
LOGGER_FILES = [  # (file, where it was recorded)
    (c.repo_path("examples", "logger", "IMUDATA-tiltedStationary.BIN"), "indoors, static"),
    (c.repo_path("examples", "logger", "IMUDATA-ctverecChuze.BIN"), "indoors, rectangle walk"),
    (c.repo_path("examples", "logger", "IMUDATA-ctverecChuze2.BIN"), "indoors, rectangle walk"),
    (c.repo_path("examples", "logger", "IMUDATA-ctverecChuze3.BIN"), "indoors, rectangle walk"),
    (c.repo_path("tests", "data", "imunav", "IMUDATA-ctverecRychlaChuze.BIN"), "indoors, fast rectangle walk"),
    (c.repo_path("examples", "logger", "IMUDATA-chuzePoByte.BIN"), "indoors, walk through a flat"),
]
GPS_UNIX_EPOCH = 315964800  # 1980-01-06T00:00:00Z in UNIX seconds
GPS_UTC_LEAP_S = 18         # GPST - UTC since 2017

# ---- UBX ---------------------------------------------------------------------------------------
# NAV-PVT (class 0x01, id 0x07), 92-byte payload, u-blox 8 / M8 protocol description 32.17.14.
NAV_PVT = struct.Struct("<IHBBBBBBIiBBBBiiiiIIiiiiiIIH6xihH")
NAV_PVT_FIELDS = ("iTOW year month day hour min sec valid tAcc nano fixType flags flags2 numSV "
                  "lon lat height hMSL hAcc vAcc velN velE velD gSpeed headMot sAcc headAcc pDOP "
                  "headVeh magDec magAcc").split()
UBX_NAMES = {(0x01, 0x07): "NAV-PVT", (0x02, 0x15): "RXM-RAWX", (0x02, 0x13): "RXM-SFRBX"}


def parse_ubx(data):
    """Splits a raw receiver capture into UBX frames and NMEA sentences. A UBX frame is
    0xB5 0x62, class, id, length (uint16 LE), payload, CK_A CK_B (8-bit Fletcher over class..payload).
    Returns (frames [(class, id, payload)], nmea [sentence text], bad_checksums)."""
    frames, nmea, bad = [], [], 0
    i, n = 0, len(data)
    while i < n:
        if data[i] == 0xB5 and i + 1 < n and data[i + 1] == 0x62:
            if i + 6 > n:
                break
            cls, mid, length = data[i + 2], data[i + 3], data[i + 4] | data[i + 5] << 8
            end = i + 6 + length + 2
            if end > n:
                break
            ck_a = ck_b = 0
            for b in data[i + 2:i + 6 + length]:
                ck_a = (ck_a + b) & 0xFF
                ck_b = (ck_b + ck_a) & 0xFF
            if (ck_a, ck_b) == (data[end - 2], data[end - 1]):
                frames.append((cls, mid, data[i + 6:i + 6 + length]))
                i = end
                continue
            bad += 1
            i += 1
        elif data[i] == ord("$"):
            j = data.find(b"\n", i)
            j = n if j < 0 else j
            nmea.append(data[i:j].decode("ascii", "replace").strip())
            i = j + 1
        else:
            i += 1
    return frames, nmea, bad


def nav_pvt_table(frames):
    """NAV-PVT payloads as a dict of numpy arrays in SI units (deg, m, m/s, s)."""
    rows = [NAV_PVT.unpack(p) for cls, mid, p in frames if (cls, mid) == (0x01, 0x07) and len(p) == 92]
    raw = {k: np.array([r[i] for r in rows], dtype=float) for i, k in enumerate(NAV_PVT_FIELDS)}
    flags = raw["flags"].astype(int)
    return {
        "t": raw["iTOW"] / 1000.0,                  # GPS time of week, s
        "fixType": raw["fixType"].astype(int),      # 0 none, 1 DR, 2 2D, 3 3D, 4 GNSS+DR, 5 time
        "gnssFixOK": flags & 1,                     # flags bit 0: fix within the DOP/accuracy masks
        "diffSoln": (flags >> 1) & 1,               # flags bit 1: differential corrections applied
        "carrSoln": (flags >> 6) & 3,               # flags bits 6-7: 0 none, 1 RTK float, 2 RTK fixed
        "numSV": raw["numSV"].astype(int),
        "lat": raw["lat"] * 1e-7, "lon": raw["lon"] * 1e-7,  # deg
        "height": raw["height"] / 1000.0,           # above the WGS84 ellipsoid, m
        "hMSL": raw["hMSL"] / 1000.0,               # above mean sea level, m
        "hAcc": raw["hAcc"] / 1000.0, "vAcc": raw["vAcc"] / 1000.0,  # 1-sigma estimates, m
        "velN": raw["velN"] / 1000.0, "velE": raw["velE"] / 1000.0, "velD": raw["velD"] / 1000.0,
        "gSpeed": raw["gSpeed"] / 1000.0,           # ground speed, m/s
        "sAcc": raw["sAcc"] / 1000.0,               # speed accuracy, m/s
        "pDOP": raw["pDOP"] * 0.01,
        "tAcc": raw["tAcc"],                        # time accuracy, ns
        "utc": ["%04d-%02d-%02dT%02d:%02d:%02d" % tuple(int(raw[k][i]) for k in ("year", "month", "day", "hour", "min", "sec"))
                for i in range(len(rows))],
    }


# ---- NMEA --------------------------------------------------------------------------------------
def nmea_checksum_ok(s):
    """`$...*hh`: hh = XOR of the characters between '$' and '*'."""
    if not s.startswith("$") or "*" not in s:
        return False
    body, ck = s[1:].split("*", 1)
    x = 0
    for ch in body:
        x ^= ord(ch)
    return ck[:2].upper() == "%02X" % x


def ddmm(value, hemi):
    """NMEA ddmm.mmmm / dddmm.mmmm with N/S or E/W to signed degrees."""
    v = float(value)
    deg = int(v // 100)
    d = deg + (v - 100 * deg) / 60.0
    return -d if hemi in ("S", "W") else d


def gga_fields(s):
    f = s.split("*")[0].split(",")
    return {"talker_type": f[0][1:], "utc": f[1], "lat_deg": ddmm(f[2], f[3]), "lon_deg": ddmm(f[4], f[5]),
            "quality": int(f[6]), "satellites": int(f[7]), "hdop": float(f[8]), "alt_msl_m": float(f[9]),
            "geoid_separation_m": float(f[11]), "dgps_age_s": float(f[13]) if f[13] else None,
            "station": f[14]}


def rmc_fields(s):
    f = s.split("*")[0].split(",")
    return {"talker_type": f[0][1:], "utc": f[1], "status": f[2], "lat_deg": ddmm(f[3], f[4]),
            "lon_deg": ddmm(f[5], f[6]), "speed_knots": float(f[7]), "course_deg": f[8] or None,
            "date": f[9], "mode": f[12], "nav_status": f[13] if len(f) > 13 else None}


# ---- Logger recordings -------------------------------------------------------------------------
_LOGGER_CACHE = {}


def logger_gnss(path, out):
    """The GNSS blocks of an IMUnav logger recording (imunav decode to the logger's CSV layout):
    one row per NAV-PVT excerpt the logger stored (about every 2 s)."""
    if path in _LOGGER_CACHE:
        return _LOGGER_CACHE[path]
    csv = os.path.join(out, os.path.basename(path).replace(".BIN", ".csv"))
    c.run("decode", path, "--out", csv)
    d = c.read_csv(csv)
    has = ~np.isnan(d["fixType"])
    g = {k: d[k][has] for k in ("fixType", "fLat", "fLon", "height", "hAcc", "vAcc", "gSpeed")}
    g["hAcc"] = g["hAcc"] / 1000.0  # the logger stores NAV-PVT's mm
    g["vAcc"] = g["vAcc"] / 1000.0
    g["duration_s"] = (d["adisDataCNT"].size) / 400.0  # records at the ADIS16505's 400 Hz
    _LOGGER_CACHE[path] = g
    return g


def stats(x):
    return {"median": float(np.median(x)), "min": float(np.min(x)), "max": float(np.max(x))}


def main():
    args = c.out_dir("gnss")
    out = args.out
    plt = c.pyplot()
    res = {}

    # 1. Raw capture: frames, sentences, NAV-PVT fields.
    with open(UBX, "rb") as f:
        data = f.read()
    frames, nmea, bad = parse_ubx(data)
    kinds = collections.Counter(UBX_NAMES.get((cl, mi), "0x%02X-0x%02X" % (cl, mi)) for cl, mi, _ in frames)
    sentence_types = collections.Counter(s.split(",")[0][3:] for s in nmea if nmea_checksum_ok(s))
    pvt = nav_pvt_table(frames)
    n = len(pvt["t"])
    res["ubx"] = {"bytes": len(data), "frames": len(frames), "bad_checksums": bad, "messages": dict(kinds),
                  "nmea_sentences": len(nmea), "nmea_checksum_ok": sum(nmea_checksum_ok(s) for s in nmea),
                  "nmea_types": dict(sentence_types), "nav_pvt": n,
                  "duration_s": float(pvt["t"][-1] - pvt["t"][0]),
                  "rate_hz": float((n - 1) / (pvt["t"][-1] - pvt["t"][0]))}
    first = {k: (v[0] if isinstance(v, list) else float(v[0]) if v.dtype.kind == "f" else int(v[0]))
             for k, v in pvt.items()}
    res["nav_pvt_first"] = first

    # 2. imunav decode of the same capture: the contract gnss.csv must hold the same numbers.
    dec_csv = os.path.join(out, "gnss_ubx.csv")
    c.run("decode", UBX, "--out", dec_csv)
    dec = c.read_csv(dec_csv)
    res["decode_ubx"] = {
        "rows": int(dec["t"].size),
        "max_lat_lon_diff_deg": float(max(np.max(np.abs(dec["lat"] - pvt["lat"])),
                                          np.max(np.abs(dec["lon"] - pvt["lon"])))),
        "max_h_acc_diff_m": float(np.max(np.abs(dec["h_acc"] - pvt["hAcc"]))),
        "fix_codes": {str(int(k)): int(v) for k, v in zip(*np.unique(dec["fix"], return_counts=True))},
    }

    # 3. NMEA: the receiver's own GGA/RMC between the frames, decoded by imunav.
    nmea_path = os.path.join(out, "gnss_1730.nmea")
    with open(nmea_path, "w") as f:
        f.write("\n".join(nmea) + "\n")
    nmea_csv = os.path.join(out, "gnss_nmea.csv")
    c.run("decode", nmea_path, "--out", nmea_csv)
    nm = c.read_csv(nmea_csv)
    gga = gga_fields(next(s for s in nmea if s[3:6] == "GGA"))
    rmc = rmc_fields(next(s for s in nmea if s[3:6] == "RMC"))
    res["gga_first"], res["rmc_first"] = gga, rmc
    # NMEA time is UTC (UNIX seconds in gnss.csv); NAV-PVT iTOW is GPS time of week.
    tow = np.mod(nm["t"] - GPS_UNIX_EPOCH + GPS_UTC_LEAP_S, 604800.0)
    idx = np.searchsorted(pvt["t"], tow)
    ok = (idx < n) & (np.abs(pvt["t"][np.minimum(idx, n - 1)] - tow) < 1e-3)
    lat0, lon0 = pvt["lat"][0], pvt["lon"][0]
    n_nm, e_nm = c.local_ne(nm["lat"][ok], nm["lon"][ok], lat0, lon0)
    n_ub, e_ub = c.local_ne(pvt["lat"][idx[ok]], pvt["lon"][idx[ok]], lat0, lon0)
    dn, de = n_nm - n_ub, e_nm - e_ub
    res["nmea_vs_ubx"] = {
        "epochs_matched": int(ok.sum()),
        "max_horizontal_diff_mm": float(1000 * np.max(np.hypot(dn, de))),
        "max_alt_diff_m": float(np.max(np.abs(nm["alt"][ok] - pvt["height"][idx[ok]]))),
        "nmea_h_acc_m": stats(nm["h_acc"]),
        "ubx_h_acc_m": stats(pvt["hAcc"]),
        "geoid_separation_m": float(np.median(pvt["height"] - pvt["hMSL"])),
    }

    # 4. Fix types and accuracy figures over the outdoor walk.
    moving = pvt["gSpeed"] > 0.2
    res["outdoor"] = {
        "fixType": {str(k): int(v) for k, v in zip(*np.unique(pvt["fixType"], return_counts=True))},
        "carrSoln": {str(k): int(v) for k, v in zip(*np.unique(pvt["carrSoln"], return_counts=True))},
        "hAcc_m": stats(pvt["hAcc"]), "vAcc_m": stats(pvt["vAcc"]), "sAcc_m_s": stats(pvt["sAcc"]),
        "numSV": stats(pvt["numSV"]), "pDOP": stats(pvt["pDOP"]),
        "hAcc_fixed_m": stats(pvt["hAcc"][pvt["carrSoln"] == 2]),
        "hAcc_float_m": stats(pvt["hAcc"][pvt["carrSoln"] == 1]),
        "sAcc_moving_m_s": stats(pvt["sAcc"][moving]), "sAcc_still_m_s": stats(pvt["sAcc"][~moving]),
        "availability": float(np.mean(pvt["fixType"] >= 3)),
    }
    t0 = pvt["t"][0]
    fig, ax = plt.subplots(4, 1, figsize=(8, 8.5), sharex=True)
    tt = pvt["t"] - t0
    ax[0].semilogy(tt, pvt["hAcc"], label="hAcc")
    ax[0].semilogy(tt, pvt["vAcc"], label="vAcc")
    ax[0].semilogy(tt, pvt["sAcc"], label="sAcc (m/s)")
    ax[0].set_ylabel("1-sigma, m or m/s")
    ax[0].legend(loc="center right", ncol=3, fontsize=8)
    ax[1].step(tt, pvt["carrSoln"], where="post")
    ax[1].set_yticks([0, 1, 2], ["none", "RTK float", "RTK fixed"])
    ax[1].set_ylim(-0.3, 2.3)
    ax[2].plot(tt, pvt["numSV"], label="numSV")
    ax2 = ax[2].twinx()
    ax2.plot(tt, pvt["pDOP"], color="C1", label="pDOP")
    ax[2].set_ylabel("numSV")
    ax2.set_ylabel("pDOP", color="C1")
    ax[3].plot(tt, pvt["gSpeed"])
    ax[3].set_ylabel("gSpeed, m/s")
    ax[3].set_xlabel("time since the first NAV-PVT, s")
    ax[0].set_title("Outdoor RTK walk (gnss_1730.ubx): NAV-PVT accuracy figures")
    c.save(fig, out, "outdoor_accuracy.png")

    # 5. Availability indoors (logger) vs outdoors (the capture).
    rows = []
    for path, where in LOGGER_FILES:
        g = logger_gnss(path, out)
        fix3 = g["fixType"] >= 3
        rows.append({"file": os.path.basename(path), "where": where, "duration_s": g["duration_s"],
                     "blocks": int(g["fixType"].size), "fixes_3d": int(fix3.sum()),
                     "fixType": {str(int(k)): int(v) for k, v in zip(*np.unique(g["fixType"], return_counts=True))},
                     "hAcc_m": stats(g["hAcc"]),
                     "hAcc_3d_m": stats(g["hAcc"][fix3]) if fix3.any() else None,
                     "availability": float(fix3.mean())})
    res["logger"] = rows
    indoor_fix = next(r for r in rows if r["file"] == "IMUDATA-chuzePoByte.BIN")
    res["indoor_walk"] = {"fixes_3d": indoor_fix["fixes_3d"], "blocks": indoor_fix["blocks"],
                          "hAcc_3d_m": indoor_fix["hAcc_3d_m"]}
    g_in = logger_gnss(c.repo_path("examples", "logger", "IMUDATA-chuzePoByte.BIN"), out)
    h_in = g_in["hAcc"][g_in["fixType"] >= 3]
    res["indoor_walk"]["hAcc_first_m"] = float(h_in[0])
    res["indoor_walk"]["hAcc_last_m"] = float(h_in[-1])
    res["indoor_walk"]["hAcc_peak_after_s"] = float(2.0 * np.argmax(h_in))  # blocks every 2 s
    # without a fix the receiver's hAcc only grows
    res["logger_no_fix_hAcc_increasing"] = all(
        bool(np.all(np.diff(logger_gnss(p, out)["hAcc"]) > 0)) for p, _ in LOGGER_FILES
        if os.path.basename(p) != "IMUDATA-chuzePoByte.BIN")
    no_fix = [r for r in rows if r["fixes_3d"] == 0]
    res["logger_no_fix_files"] = len(no_fix)
    res["logger_no_fix_hAcc_min_m"] = float(min(r["hAcc_m"]["min"] for r in no_fix))
    res["logger_no_fix_hAcc_max_km"] = float(max(r["hAcc_m"]["max"] for r in no_fix) / 1000)

    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    labels = [r["file"].replace("IMUDATA-", "").replace(".BIN", "") for r in rows] + ["gnss_1730.ubx\n(outdoors)"]
    avail = [100 * r["availability"] for r in rows] + [100 * res["outdoor"]["availability"]]
    ax[0].barh(labels, avail, color=["C3"] * len(rows) + ["C2"])
    ax[0].set_xlabel("epochs with a 3D fix, %")
    ax[0].set_xlim(0, 105)
    for i, r in enumerate(rows):
        ax[1].semilogx(r["hAcc_m"]["min"], i, "o", color="C3")
        ax[1].semilogx([r["hAcc_m"]["min"], r["hAcc_m"]["max"]], [i, i], color="C3")
    ax[1].semilogx([res["outdoor"]["hAcc_m"]["min"], res["outdoor"]["hAcc_m"]["max"]], [len(rows)] * 2,
                   "o-", color="C2")
    ax[1].set_yticks(range(len(labels)), labels)
    ax[1].set_xlabel("hAcc reported by the receiver, m (min..max)")
    ax[0].set_title("GNSS availability")
    ax[1].set_title("horizontal accuracy estimate")
    c.save(fig, out, "availability.png")

    # The indoor walk's 16 fixes with their hAcc circles.
    g = logger_gnss(c.repo_path("examples", "logger", "IMUDATA-chuzePoByte.BIN"), out)
    f3 = g["fixType"] >= 3
    lat, lon, hacc = g["fLat"][f3], g["fLon"][f3], g["hAcc"][f3]
    n_i, e_i = c.local_ne(lat, lon, lat[0], lon[0])
    fig, ax = plt.subplots(figsize=(6, 6))
    for k in range(len(lat)):
        ax.add_patch(plt.Circle((e_i[k], n_i[k]), hacc[k], fill=False, color="C0", alpha=0.35))
    sc = ax.scatter(e_i, n_i, c=np.arange(len(lat)) * 2.0, cmap="viridis", zorder=3)
    fig.colorbar(sc, ax=ax, label="time since the first fix, s")
    ax.set_aspect("equal")
    ax.set_xlabel("east, m")
    ax.set_ylabel("north, m")
    ax.set_title("Indoor walk (chuzePoByte): fixes and hAcc circles")
    c.save(fig, out, "indoor_fixes.png")

    # NMEA positions at the NAV-PVT epochs: 1e-7 arc minute resolution (0.2 mm) against NAV-PVT's
    # 1e-7 deg (11 mm north, 8.5 mm east here), so the scatter below uses them.
    nm_lat = np.full(n, np.nan)
    nm_lon = np.full(n, np.nan)
    nm_lat[idx[ok]], nm_lon[idx[ok]] = nm["lat"][ok], nm["lon"][ok]

    # 6. Static scatter: the stationary start (RTK fixed) and end (RTK float) of the outdoor capture.
    still = pvt["gSpeed"] < 0.05
    # first and last runs of still epochs
    edges = np.flatnonzero(np.diff(still.astype(int)))
    start = slice(0, edges[0] + 1)
    end = slice(edges[-1] + 1, n)
    fig, ax = plt.subplots(1, 2, figsize=(11, 5))
    res["static"] = {}
    for k, (name, sl) in enumerate((("start", start), ("end", end))):
        la, lo = nm_lat[sl], nm_lon[sl]
        nn, ee = c.local_ne(la, lo, la.mean(), lo.mean())
        uu = pvt["height"][sl] - pvt["height"][sl].mean()
        r = np.hypot(nn, ee)
        res["static"][name] = {
            "epochs": int(nn.size), "duration_s": float(pvt["t"][sl][-1] - pvt["t"][sl][0]),
            "carrSoln": int(np.median(pvt["carrSoln"][sl])),
            "std_n_mm": float(1000 * nn.std()), "std_e_mm": float(1000 * ee.std()), "std_u_mm": float(1000 * uu.std()),
            "drms_mm": float(1000 * np.sqrt(np.mean(r ** 2))), "max_mm": float(1000 * r.max()),
            "hAcc_median_mm": float(1000 * np.median(pvt["hAcc"][sl])),
            "vAcc_median_mm": float(1000 * np.median(pvt["vAcc"][sl])),
        }
        s = res["static"][name]
        ax[k].scatter(1000 * ee, 1000 * nn, s=12, c=pvt["t"][sl] - pvt["t"][sl][0], cmap="viridis")
        ax[k].add_patch(plt.Circle((0, 0), s["drms_mm"], fill=False, color="C3", label="DRMS"))
        ax[k].add_patch(plt.Circle((0, 0), s["hAcc_median_mm"], fill=False, color="C1", ls="--",
                                   label="median hAcc"))
        lim = 1.3 * max(s["max_mm"], s["hAcc_median_mm"])
        ax[k].set_xlim(-lim, lim)
        ax[k].set_ylim(-lim, lim)
        ax[k].set_aspect("equal")
        ax[k].set_xlabel("east, mm")
        ax[k].set_ylabel("north, mm")
        ax[k].legend(loc="upper right")
        ax[k].set_title(f"still at the {name}: {s['epochs']} epochs, "
                        f"{['no RTK', 'RTK float', 'RTK fixed'][s['carrSoln']]}")
    c.save(fig, out, "static_scatter.png")

    c.write_json(os.path.join(out, "results.json"), res)
    o, st = res["outdoor"], res["static"]
    print(f"UBX: {n} NAV-PVT at {res['ubx']['rate_hz']:.2f} Hz; NMEA {dict(sentence_types)}")
    print(f"outdoor: hAcc {o['hAcc_m']['min']:.3f}..{o['hAcc_m']['max']:.3f} m, numSV {o['numSV']['min']:.0f}.."
          f"{o['numSV']['max']:.0f}, pDOP {o['pDOP']['min']:.2f}..{o['pDOP']['max']:.2f}")
    print(f"static start: DRMS {st['start']['drms_mm']:.1f} mm (hAcc {st['start']['hAcc_median_mm']:.0f} mm); "
          f"end: DRMS {st['end']['drms_mm']:.1f} mm (hAcc {st['end']['hAcc_median_mm']:.0f} mm)")
    for r in rows:
        print(f"{r['file']:32s} {r['blocks']:3d} blocks, {r['fixes_3d']:3d} 3D fixes, hAcc "
              f"{r['hAcc_m']['min']:.1f}..{r['hAcc_m']['max']:.1f} m")
    print(f"results: {os.path.join(out, 'results.json')}")


if __name__ == "__main__":
    main()
