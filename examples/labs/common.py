"""Helpers shared by the lab scripts (examples/labs/*/): find and run the imunav CLI, read its
CSV and JSON outputs with numpy/json, a few geodesy one-liners, figure output and the checks that
keep each README's numbers in step with what the scripts compute.

Only the Python standard library, numpy and matplotlib (Debian: python3-numpy, python3-matplotlib).
"""
import json
import math
import os
import re
import shutil
import subprocess
import sys

import numpy as np

LABS_DIR = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(LABS_DIR))


def repo_path(*parts):
    """A path inside the repository."""
    return os.path.join(REPO, *parts)


def imunav_cli():
    """The imunav executable: $IMUNAV_CLI, else build/apps/imunav of this checkout, else imunav on PATH."""
    env = os.environ.get("IMUNAV_CLI")
    if env:
        if not os.access(env, os.X_OK):
            sys.exit(f"IMUNAV_CLI={env} is not an executable")
        return env
    built = repo_path("build", "apps", "imunav")
    if os.access(built, os.X_OK):
        return built
    found = shutil.which("imunav")
    if found:
        return found
    sys.exit("imunav not found: build it (cmake --build build --target imunav) or set IMUNAV_CLI")


def run(*args, quiet=True):
    """Runs `imunav ARGS...`; returns its stdout. Stops with imunav's stderr when it fails."""
    # The lab writes only into its own output folder and may run again: let imunav replace what
    # an earlier run of the lab wrote there (imunav refuses to replace files unless told to).
    if args and args[0] in ("fuse", "decode", "simulate"):
        args = tuple(args) + ("--force",)
    cmd = [imunav_cli()] + [str(a) for a in args]
    if quiet:
        print("$ imunav " + " ".join(str(a) for a in args), flush=True)
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"command failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr}{p.stdout}")
    return p.stdout


def read_csv(path):
    """A CSV file with a header row as a dict of float numpy arrays, one per column (empty arrays
    when the file has only the header). Empty fields become NaN."""
    with open(path) as f:
        header = f.readline().strip().split(",")
        rows = [line.rstrip("\n").split(",") for line in f if line.strip()]
    cols = {}
    for i, name in enumerate(header):
        vals = []
        for r in rows:
            s = r[i] if i < len(r) else ""
            try:
                vals.append(float(s) if s != "" else math.nan)
            except ValueError:
                vals.append(math.nan)
        cols[name] = np.array(vals, dtype=float)
    return cols


def write_csv(path, cols, names, fmt="%.9g"):
    """Writes the columns `names` of the dict `cols` as a CSV file with a header row."""
    data = np.column_stack([cols[n] for n in names]) if len(cols[names[0]]) else np.zeros((0, len(names)))
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        for row in data:
            f.write(",".join(fmt % v for v in row) + "\n")


def read_json(path):
    with open(path) as f:
        return json.load(f)


def write_json(path, obj):
    with open(path, "w") as f:
        json.dump(obj, f, indent=2, sort_keys=True)
        f.write("\n")


# ---- Geodesy (WGS84) ---------------------------------------------------------------------------
WGS84_A = 6378137.0
WGS84_F = 1 / 298.257223563
WGS84_E2 = WGS84_F * (2 - WGS84_F)


def local_ne(lat_deg, lon_deg, lat0_deg, lon0_deg, h=0.0):
    """North and east offsets in metres of (lat, lon) from (lat0, lon0): the meridian and
    prime-vertical radii of curvature at lat0 (exact to mm over a few km)."""
    phi = math.radians(lat0_deg)
    w = math.sqrt(1 - WGS84_E2 * math.sin(phi) ** 2)
    r_n = WGS84_A * (1 - WGS84_E2) / w ** 3  # meridian radius M
    r_e = WGS84_A / w                        # prime vertical radius N
    n = np.radians(np.asarray(lat_deg) - lat0_deg) * (r_n + h)
    e = np.radians(np.asarray(lon_deg) - lon0_deg) * (r_e + h) * math.cos(phi)
    return n, e


def normal_gravity(lat_deg, h_m):
    """WGS84 normal gravity in m/s^2: Somigliana's formula on the ellipsoid and the second-order
    free-air correction for the height h above it (NIMA TR8350.2, eq. 4-1 and 4-3)."""
    s2 = math.sin(math.radians(lat_deg)) ** 2
    g_e, k, m = 9.7803253359, 0.00193185265241, 0.00344978650684
    g0 = g_e * (1 + k * s2) / math.sqrt(1 - WGS84_E2 * s2)
    return g0 * (1 - 2 / WGS84_A * (1 + WGS84_F + m - 2 * WGS84_F * s2) * h_m + 3 * h_m ** 2 / WGS84_A ** 2)


# ---- Output ------------------------------------------------------------------------------------
def out_dir(default_name, argv=None, extra=None):
    """Parses `[--out DIR]` (default out/labs/<name> under the current directory) and creates it.
    `extra(parser)` may add options. Returns the parsed arguments (args.out)."""
    import argparse
    p = argparse.ArgumentParser(description=f"Lab {default_name}: computes its figures and numbers")
    p.add_argument("--out", default=os.path.join("out", "labs", default_name),
                   help="output directory for the PNG figures, results.json and intermediate files")
    if extra:
        extra(p)
    args = p.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    stale = os.path.join(args.out, "results.json")  # never check the numbers of an earlier run
    if os.path.exists(stale):
        os.remove(stale)
    return args


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update({"figure.dpi": 100, "savefig.dpi": 110, "axes.grid": True, "grid.alpha": 0.3})
    return plt


def save(fig, out, name):
    path = os.path.join(out, name)
    fig.tight_layout()
    fig.savefig(path)
    import matplotlib.pyplot as plt
    plt.close(fig)
    print(f"figure: {path}")
    return path


# ---- Checks: the README states what the script computes ---------------------------------------
def check(results_path, readme_path, expected):
    """`expected` is a list of (key, fmt, lo, hi): results[key] must lie in [lo, hi] and the
    README must contain it formatted with fmt ("%.3f", a function of the value, or None for a range
    check only), so that the guide's
    numbers cannot go stale. Keys may be dotted paths into nested objects. Returns the number of failures (printed)."""
    results = read_json(results_path)
    with open(readme_path) as f:
        readme = f.read()
    failures = 0
    for key, fmt, lo, hi in expected:
        v = results
        try:
            for part in key.split("."):
                v = v[int(part)] if isinstance(v, list) else v[part]
        except (KeyError, IndexError, ValueError, TypeError):
            print(f"FAIL {key}: missing from {results_path}")
            failures += 1
            continue
        text = (fmt(v) if callable(fmt) else fmt % v) if fmt else repr(v)
        ok_range = lo <= v <= hi
        # The number must appear as a whole token (not as a part of a longer number); fmt None:
        # a range check only (a figure the guide does not quote).
        ok_readme = not fmt or re.search(r"(?<!\d)(?<!\d\.)" + re.escape(text) + r"(?!\d)", readme) is not None
        near = None
        if not ok_readme:
            near = near_token(text, readme)
            ok_readme = near is not None
        status = "ok  " if ok_range and ok_readme else "FAIL"
        if not (ok_range and ok_readme):
            failures += 1
        notes = []
        if not ok_range:
            notes.append(f"outside [{lo}, {hi}]")
        if not ok_readme:
            notes.append(f"'{text}' not in {os.path.basename(os.path.dirname(readme_path))}/README.md")
        if near is not None:
            notes.append(f"README says {near}: one unit in the last digit (rounding on this CPU)")
        print(f"{status} {key} = {text} {'; '.join(notes)}")
    print(f"{len(expected) - failures} of {len(expected)} checks passed")
    return failures


def near_token(text, readme):
    """A number in the README written with the same digits as `text` that differs from it by at
    most one unit in its last digit (floating-point results round differently on other CPUs and
    compilers, e.g. with fused multiply-adds), or None."""
    m = re.fullmatch(r"(-?)(\d+)(?:\.(\d+))?(e-?\d+)?", text)
    if not m:
        return None
    decimals = len(m.group(3) or "")
    if decimals == 0 and not m.group(4):
        return None  # integers (counts) must match exactly
    unit = 10.0 ** -decimals
    exp = m.group(4) or ""
    mantissa = float(text[: len(text) - len(exp)] if exp else text)
    pattern = r"(?<![\d.])-?\d+" + (r"\.\d{%d}" % decimals if decimals else "") + re.escape(exp) + r"(?![\d])"
    for tok in re.findall(pattern, readme):
        tm = float(tok[: len(tok) - len(exp)] if exp else tok)
        if abs(tm - mantissa) <= 1.0001 * unit:
            return tok
    return None


def sci(digits):
    """A formatter for the README's short scientific notation: sci(2)(1.631e-4) == "1.63e-4"."""
    def f(v):
        m, e = ("%.*e" % (digits, v)).split("e")
        return f"{m}e{int(e)}"
    return f


def check_main(lab, expected, relations=()):
    """`check.py [OUT_DIR]`: checks OUT_DIR/results.json (default out/labs/<lab>) against the lab's
    README.md, and each (description, predicate(results)) in `relations`; exit status 1 on any
    failure."""
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join("out", "labs", lab)
    results_path = os.path.join(out, "results.json")
    failures = check(results_path, os.path.join(LABS_DIR, lab, "README.md"), expected)
    results = read_json(results_path)
    for text, pred in relations:
        ok = bool(pred(results))
        print(f"{'ok  ' if ok else 'FAIL'} {text}")
        failures += 0 if ok else 1
    sys.exit(1 if failures else 0)
