"""Files that are whole or absent: atomic writes, a run's output set, writable-folder checks.

Every file pathctl writes goes through :func:`atomic_path`: the content is written to a temporary
name in the target's own folder, flushed to disk (fsync), then renamed over the target (rename is
atomic within a file system). A crash, a kill -9, a full disk or Ctrl-C at any moment leaves either
the previous file or the new one, never a torn one; the temporary file is removed on failure.

:class:`OutputSet` extends this to the files of one run (results, summary, plots, page): they are
all written into a staging folder beside the output folder and moved into place only once every one
of them is complete, so a run that fails halfway leaves the previous run's files untouched.
"""

from __future__ import annotations

import contextlib
import fcntl
import io
import os
import re
import shutil
import stat
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Iterator
from pathlib import Path

from pathctl.exceptions import InvalidParameterError, PathctlError

_COMPONENT = re.compile(r"\w[\w .+-]{0,99}")


#: The largest input file pathctl reads (bytes): a URDF, an SRDF, an SVG drawing, a G-code
#: program, a point table or an obstacle's mesh (a binary STL of some 330,000 triangles). Real
#: ones are far smaller (a robot's URDF some 100 kB, a CAM program of 50,000 moves about 2 MB);
#: a file past it is refused before it is parsed, where a 100 MB XML comment kept the parser
#: busy past two minutes and deaf to SIGTERM.
MAX_INPUT_BYTES = 16 * 1024 * 1024


def check_input_size(path: str | Path, what: str, limit: int = MAX_INPUT_BYTES) -> Path:
    """``path``, or an error when the file is larger than ``limit`` bytes (``what`` names it)."""
    path = Path(path)
    size = path.stat().st_size
    if size > limit:
        raise InvalidParameterError(
            f"{what} {path.name} is {size / 2**20:.1f} MiB, past the {limit / 2**20:.0f} MiB"
            " pathctl reads: give a smaller file (split a program, thin a table, decimate a mesh)"
        )
    return path


def read_xml(path: str | Path) -> ET.Element:
    """The root of the XML file ``path``, its bytes handed to expat in one piece: fed in 64 KiB
    chunks (``ET.parse``), expat 2.5 scans a huge token again at each chunk, so a 15 MiB comment
    took 2.8 s, not 0.16 s. Raises ``ET.ParseError`` or ``OSError`` as ``ET.parse`` does."""
    return ET.fromstring(Path(path).read_bytes())


class WholeText(io.StringIO):
    """A text stream whose every ``read`` returns all that is left, so that a reader which pulls
    it in chunks (svgelements' ``iterparse``) gives expat the document in one piece (see
    :func:`read_xml`: a 15 MiB attribute took svgelements 17 s in chunks)."""

    def read(self, size: int | None = -1, /) -> str:
        """All that is left, whatever ``size`` asks."""
        return super().read()


def file_name(name: str, what: str) -> str:
    """``name`` if it can be one file or folder name inside an output folder, else an error.

    The one rule for every name that becomes part of a path (a scenario's ``name``, the output
    folder named after it): letters, digits, ``_``, and inside the name also spaces, ``.``, ``+``
    and ``-``, at most 100 in all; so no ``/``, no ``..``, no absolute path can take a write
    elsewhere.
    """
    if not isinstance(name, str) or not _COMPONENT.fullmatch(name):
        raise PathctlError(
            f"{what} = {name!r} cannot name an output folder: use letters, digits and '_', then"
            " also ' ', '.', '+' or '-' (up to 100; no '/'), e.g. \"my-run\""
        )
    return name


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _fsync_folder(folder: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | Path, suffix: str | None = None) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; renamed to ``path`` when the block ends
    without error (after fsync), deleted otherwise. ``suffix`` keeps an extension that a writer
    needs (numpy's savez appends .npz to names without it).

    A target that is not a regular file is never replaced: a character device or a FIFO (or a
    symbolic link to one, as ``/dev/stdout`` is) gets the content written into it once the
    block ends; a folder or a socket is refused. A symbolic link to a regular file has that file
    replaced, the link kept."""
    path = Path(path)
    try:
        mode: int | None = os.stat(path).st_mode  # (through links: /dev/stdout's too)
    except OSError:
        mode = None
    if mode is not None and not stat.S_ISREG(mode):
        with _written_into(path, mode, suffix) as into:
            yield into
        return
    if mode is not None and path.is_symlink():
        path = Path(os.path.realpath(path))
    ensure_folder(path.parent)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.",
        suffix=suffix if suffix is not None else path.suffix + ".tmp",
        dir=path.parent,
    )
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        os.chmod(tmp_path, 0o666 & ~_umask())  # mkstemp makes 0600; a file gets the umask's mode
        yield tmp_path
        with open(tmp_path, "rb+") as fh:
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp_path, path)
        _fsync_folder(path.parent)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()


@contextlib.contextmanager
def _written_into(target: Path, mode: int, suffix: str | None) -> Iterator[Path]:
    """A temporary path whose content is copied into ``target`` (a device or a FIFO, of file
    ``mode``, which cannot be renamed over) when the block ends without error."""
    if not (stat.S_ISCHR(mode) or stat.S_ISFIFO(mode)):
        kind = "a folder" if stat.S_ISDIR(mode) else "neither a file, a device nor a FIFO"
        raise PathctlError(f"cannot write {target}: it is {kind}; give a file's path")
    with tempfile.TemporaryDirectory(prefix="pathctl-") as folder:
        tmp = Path(folder) / ("out" + (suffix if suffix is not None else target.suffix))
        yield tmp
        with open(tmp, "rb") as source, open(target, "wb") as sink:
            shutil.copyfileobj(source, sink)


def write_bytes_atomic(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (a temporary file beside it, then a rename)."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (a temporary file beside it, then a rename)."""
    return write_bytes_atomic(path, text.encode("utf-8"))


def ensure_folder(folder: str | Path) -> Path:
    """``folder``, created if missing, or a clear error when it cannot be (a file in the way, no
    permission)."""
    folder = Path(folder)
    if folder.is_symlink() and not folder.exists():
        raise PathctlError(
            f"cannot write into {folder}: it is a symbolic link to {os.readlink(folder)}, which"
            " does not exist; create that folder or give another one"
        )
    if folder.exists() and not folder.is_dir():
        raise PathctlError(f"cannot write into {folder}: it is a file, not a folder")
    for parent in folder.parents:
        if parent.exists() and not parent.is_dir():
            raise PathctlError(f"cannot write into {folder}: {parent} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise PathctlError(f"cannot create the folder {folder}: {exc.strerror or exc}") from exc
    return folder


def check_writable(folder: str | Path) -> Path:
    """Refuse early (before a long simulation) an output folder that cannot be written."""
    folder = ensure_folder(folder)
    try:
        fd, probe = tempfile.mkstemp(prefix=".pathctl-probe.", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise PathctlError(f"cannot write into {folder}: {exc.strerror or exc}") from exc
    return folder


def check_output_file(path: str | Path) -> Path:
    """An output file's path whose folder is writable and which is not a folder itself."""
    path = Path(path)
    if path.is_dir():
        raise PathctlError(f"{path} is a folder; give a file name")
    check_writable(path.parent)
    return path


class Busy(PathctlError):
    """Another process holds a lock pathctl needs (a sweep table, an output folder)."""


class FileLock:
    """An exclusive, non-blocking lock on ``path`` (``flock``), holding the owner's pid.

    Taking it when another process holds it raises :class:`Busy` with ``busy`` (formatted with
    ``pid``, the holder's). The lock file is removed on release; a process that took the lock on
    a file that its holder removed meanwhile takes it again on the new file (inode check), so two
    processes never both hold it.
    """

    def __init__(self, path: str | Path, busy: str, error: type[Busy] = Busy) -> None:
        self.path = Path(path)
        self.busy, self.error = busy, error
        self._fd: int | None = None

    def __enter__(self) -> FileLock:
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666 & ~_umask())
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
                os.close(fd)
                raise self.error(self.busy.format(pid=holder)) from None
            try:
                current = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                current = False
            if current:
                break
            os.close(fd)  # its holder removed it as we took it: lock the file there now
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._fd = fd
        return self

    def __exit__(self, *exc: object) -> None:
        if self._fd is None:
            return
        with contextlib.suppress(OSError):
            os.unlink(self.path)  # while still held: a waiting process sees the inode change
        with contextlib.suppress(OSError):
            fcntl.flock(self._fd, fcntl.LOCK_UN)
        os.close(self._fd)
        self._fd = None


class OutputSet:
    """The files of one run, written into a staging folder and moved into ``folder`` together.

    Use as a context manager; write each file under :attr:`staging` (with the atomic helpers or
    directly). On a clean exit every staged file replaces its namesake in ``folder``; on an error
    the staging folder is removed and ``folder`` keeps what it had. The folder is locked for the
    set's life (``.pathctl.lock``): a second run into it is refused, naming the first one's pid, so
    two runs never mix their files. Staging folders that a killed run left behind are removed.
    """

    LOCK = ".pathctl.lock"
    #: the names the last committed set wrote, one per line
    MANIFEST = ".pathctl-files"

    def __init__(self, folder: str | Path) -> None:
        self.folder = check_writable(folder)
        self._lock = FileLock(
            self.folder / self.LOCK,
            f"another pathctl process (pid {{pid}}) is writing into {self.folder}; wait for it to"
            " finish or give this run another --out",
        )
        self._lock.__enter__()
        try:
            prefix = f".{self.folder.name}.staging."
            for stale in self.folder.glob(prefix + "*"):  # the lock is ours: no one writes there
                shutil.rmtree(stale, ignore_errors=True)
            self.staging = Path(tempfile.mkdtemp(prefix=prefix, dir=self.folder))
        except BaseException:
            self._lock.__exit__()
            raise

    def __enter__(self) -> OutputSet:
        return self

    def __exit__(self, kind, value, tb) -> None:
        try:
            if kind is None:
                self.commit()
        finally:
            shutil.rmtree(self.staging, ignore_errors=True)
            self._lock.__exit__()

    def path(self, name: str) -> Path:
        """Where to write ``name`` now; it lands at ``folder / name`` on commit."""
        return self.staging / name

    def final(self, name: str) -> Path:
        """Where ``name`` will be once the set is committed."""
        return self.folder / name

    def commit(self, names: Iterable[str] | None = None) -> None:
        """Move every staged file (or only those of ``names``: the complete ones of a set cut
        short) into the folder, one rename each; and remove the files the folder's previous set
        had that this one does not (its :data:`MANIFEST`), so that a run without plots does not
        leave the last run's plots beside its results. Only plain names the manifest lists are
        ever removed: a user's own files in the folder stay."""
        staged = sorted(self.staging.iterdir())
        if names is not None:
            wanted = set(names)
            staged = [p for p in staged if p.name in wanted]
        previous = self._manifest()
        for path in staged:
            os.replace(path, self.folder / path.name)
        kept = {p.name for p in staged}
        for name in sorted(previous - kept):
            with contextlib.suppress(OSError):
                (self.folder / name).unlink()
        write_text_atomic(self.folder / self.MANIFEST, "".join(f"{n}\n" for n in sorted(kept)))
        _fsync_folder(self.folder)

    def _manifest(self) -> set[str]:
        """The names the folder's last committed set wrote (none when it has no manifest)."""
        try:
            lines = (self.folder / self.MANIFEST).read_text(encoding="utf-8").splitlines()
        except (OSError, UnicodeDecodeError):
            return set()
        return {n for n in lines if _COMPONENT.fullmatch(n) and not n.startswith(".")}
