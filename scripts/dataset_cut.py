"""What the dataset-cutting scripts (cut_start.py, cut_gnss_gaps.py) share: their arguments (SRC
DST SPEC, DST never overwritten), the IMU's time span, and copying a CSV without the rows a
predicate drops (each bad time stamp reported with its file and line), into a folder that
appears at DST only once every file is written."""
import contextlib
import os
import shutil
import sys
import tempfile


def arguments(prog, doc):
    """SRC, DST and SPEC from the command line; exits with the usage, or when DST exists."""
    if len(sys.argv) != 4:
        sys.exit(doc)
    src, dst, spec = sys.argv[1:4]
    if os.path.exists(dst):
        sys.exit(f"{prog}: {dst} exists; choose a new folder")
    return src, dst, spec


@contextlib.contextmanager
def staged(dst):
    """A new folder next to DST to write into; renamed to DST when the block ends without an
    error, removed when it fails (a bad row in the last file leaves no partial copy behind)."""
    parent = os.path.dirname(os.path.abspath(dst))
    os.makedirs(parent, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="." + os.path.basename(os.path.abspath(dst)) + ".partial-", dir=parent)
    try:
        yield tmp
        os.rename(tmp, dst)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _rows(prog, path, f):
    """(line number, t, line) of every non-empty row of the open file f after its header."""
    for number, line in enumerate(f, start=2):
        if not line.strip():
            continue
        field = line.split(",", 1)[0]
        try:
            yield number, float(field), line
        except ValueError:
            sys.exit(f"{prog}: {path} line {number}, field t: not a number: {field!r}")


def row_times(prog, path):
    """(line number, t, line) of every non-empty row after the header."""
    with open(path) as f:
        f.readline()
        yield from _rows(prog, path, f)


def first_and_last_time(prog, path):
    first = last = None
    for _, t, _ in row_times(prog, path):
        first = t if first is None else first
        last = t
    if first is None:
        sys.exit(f"{prog}: {path} has no rows")
    return first, last


def copy_rows(prog, src_path, dst_path, drop):
    """Copies src_path to dst_path (header included) without the rows whose t drop(t) is true;
    returns (kept, dropped)."""
    kept = dropped = 0
    with open(src_path) as f, open(dst_path, "w") as out:
        out.write(f.readline())
        for _, t, line in _rows(prog, src_path, f):
            if drop(t):
                dropped += 1
            else:
                out.write(line)
                kept += 1
    return kept, dropped
