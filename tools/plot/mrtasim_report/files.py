"""Writing the output: the output directory, and every file written
atomically (a temporary file renamed into place), so that a failed or
interrupted run never leaves a half-written figure or page."""

import os
import tempfile

from .errors import ReportError


def atomic_write(path, write):
    """Calls write(file object) on a temporary file next to path, then
    renames it into place."""
    directory = os.path.dirname(os.path.abspath(path))
    fd, temporary = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".",
                                     suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(temporary, 0o644)
        os.replace(temporary, path)
    except BaseException:
        try:
            os.unlink(temporary)
        except OSError:
            pass
        raise


def make_out_dir(args):
    out_dir = args.out or args.directory
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as e:
        raise ReportError(f"{out_dir}: cannot create the output directory: {e}")
    return out_dir


def write_index(out_dir, page):
    index = os.path.join(out_dir, "index.html")
    try:
        atomic_write(index, lambda f: f.write(page.encode("utf-8")))
    except OSError as e:
        raise ReportError(f"{index}: cannot write: {e}")
    return index
