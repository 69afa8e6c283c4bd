"""Writing files: each to a temporary file next to it, then renamed over it."""
import os
import tempfile


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path, write):
    """Calls write(tmp) on a temporary file next to path, then renames it."""
    directory = os.path.dirname(path) or "."
    base, ext = os.path.splitext(os.path.basename(path))
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{base}.", suffix=ext)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_text(path, text):
    def write(tmp):
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
    atomic_write(path, write)


def save_figure(fig, base):
    """Writes base.png and base.svg; returns the two paths."""
    paths = []
    for ext, metadata in (("png", None), ("svg", {"Date": None})):
        path = f"{base}.{ext}"
        atomic_write(path, lambda tmp: fig.savefig(
            tmp, format=ext, metadata=metadata))
        paths.append(path)
    return paths
