"""examples/python/fuse_and_plot.py runs on a logger recording and writes a real PNG plot."""
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.image  # noqa: E402

from conftest import SOURCE  # noqa: E402

SCRIPT = SOURCE / "examples" / "python" / "fuse_and_plot.py"


def test_fuse_and_plot_logger_recording(tmp_path):
    png = tmp_path / "fuse.png"
    p = subprocess.run([sys.executable, SCRIPT, SOURCE / "examples" / "logger" / "IMUDATA-ctverecChuze.BIN",
                        "--out", png], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "IMUDATA-ctverecChuze.BIN:" in p.stdout and "GNSS fixes fused" in p.stdout
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = matplotlib.image.imread(png)
    assert img.shape[:2] == (800, 1100)  # figsize 11 x 8 in at 100 dpi
    # Something was drawn: the image is not one colour.
    assert img[..., :3].std() > 0.05
