"""Atomic file output: results are written to a temporary file and renamed into place."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from hsplan.errors import HsplanError
from hsplan.interrupt import raise_if_interrupted


def output_problem(path: str | Path, *, create_parent: bool = False) -> str | None:
    """Why ``path`` cannot be written as a file (a folder, a missing or non-folder parent, a
    read-only place), or None if it can. ``create_parent``: a missing parent will be made."""
    path = Path(path)
    if path.name in ("", ".", ".."):
        return "is a folder, not a file name"
    path = _target(path)
    if path.is_dir():
        return "is a folder"
    if path.exists() and not path.is_file():
        return "is not a regular file (a device, pipe or socket); hsplan writes files"
    parent = path.parent
    while create_parent and not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.exists():
        return f"its folder {parent} does not exist"
    if not parent.is_dir():
        return f"{parent} is not a folder"
    if not os.access(parent, os.W_OK | os.X_OK):
        return f"its folder {parent} is not writable"
    return None


def check_output(path: str | Path, option: str, *, create_parent: bool = False) -> None:
    """Raise :class:`HsplanError` naming ``option`` if ``path`` cannot be written; called
    before work starts, so that a bad ``--out`` does not cost a planning run."""
    try:
        problem = output_problem(path, create_parent=create_parent)
        if problem is None and Path(path).parent.is_dir():
            folder = _target(Path(path)).parent
            try:
                probe_folder(folder)
            except OSError as exc:
                problem = f"cannot create a file in {folder} ({exc.strerror or exc})"
    except OSError as exc:  # a name too long, a folder on the way that cannot be entered
        problem = exc.strerror or str(exc)
    if problem is not None:
        raise HsplanError(f"option '{option}': cannot write {path}: {problem}")


def check_distinct(outputs: dict[str, Path | None], inputs: dict[str, Path | None]) -> None:
    """Raise :class:`HsplanError` if two outputs are one file, or an output is one of the
    command's inputs (``--html`` naming the result being replayed would destroy it). Keys
    name the option (``--out``) or the input (``the scene file``); None entries are ignored."""
    seen: dict[str, str] = {}
    for what, path in inputs.items():
        if path is not None:
            seen[os.path.realpath(path)] = what
    for option, path in outputs.items():
        if path is None:
            continue
        key = os.path.realpath(path)
        if key in seen:
            raise HsplanError(f"option '{option}': {path} is also {seen[key]}; give another file")
        seen[key] = f"the {option} file"


def is_file(path: Path) -> bool:
    """``path.is_file()`` that answers False instead of raising (a name too long, a folder
    that cannot be entered)."""
    try:
        return path.is_file()
    except OSError:
        return False


def probe_folder(folder: Path) -> None:
    """Create and remove a temporary file in ``folder`` (OSError if that fails): what
    permissions cannot tell (a read-only file system, /proc). Its name is unique, so processes
    probing one folder at once do not remove each other's."""
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".hsplan-probe-", suffix=".tmp")
    os.close(fd)
    Path(tmp).unlink(missing_ok=True)


def _target(path: Path) -> Path:
    """The file a write to ``path`` lands in: a symbolic link's target (so the link stays)."""
    return Path(os.path.realpath(path)) if path.is_symlink() else path


def write_atomic(path: str | Path, data: bytes | str, *, create_parent: bool = False) -> Path:
    """Write ``data`` to ``path`` so that readers see the old file or the new one, never half.

    The data goes to a temporary file beside ``path`` (fsynced), which is then renamed over it;
    on any failure or interruption the temporary file is removed. ``create_parent`` makes a
    missing parent folder; otherwise a missing parent is an error.
    """
    shown = path
    path = _target(Path(path))
    problem = output_problem(path, create_parent=create_parent)
    if problem is not None:
        raise HsplanError(f"cannot write {shown}: {problem}")
    try:
        if create_parent:
            path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise HsplanError(f"cannot write {path}: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data.encode() if isinstance(data, str) else data)
            handle.flush()
            os.fsync(handle.fileno())
        # mkstemp makes the file private (0600); give it the mode a plain open() would.
        os.chmod(tmp, _mode_of(path))
        raise_if_interrupted()  # a Ctrl-C whose KeyboardInterrupt was dropped (hsplan.interrupt)
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise HsplanError(f"cannot write {path}: {exc.strerror or exc}") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _umask() -> int:
    umask = os.umask(0o022)  # reading the umask means setting it; done once, at import
    os.umask(umask)
    return umask


_UMASK = _umask()


def _mode_of(path: Path) -> int:
    """The permissions of the file ``path`` replaces, or 0666 less the umask for a new one."""
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        return 0o666 & ~_UMASK


def not_a_file(path: Path) -> str:
    """Why ``path``, which is not a regular file, cannot be read as one."""
    try:
        if path.is_dir():
            return "is a folder"
        return "is not a regular file" if path.exists() else "not found"
    except OSError as exc:
        return f"cannot be read ({exc.strerror or exc})"
