"""Atomic file output for the plotting scripts: write to a temporary file in the same folder,
fsync, rename; a crash leaves the old file or none, never a partial one."""

import os
import tempfile


def save_atomically(write, path):
    """Calls write(binary_file) on a temporary file beside `path`, then renames it to `path`."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix="." + os.path.basename(path) + ".", suffix=".tmp")
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; the other output files are 0644
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
