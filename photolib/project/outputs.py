"""The outputs of a command: checked before anything is computed, written all together or not at all.

:func:`plan_outputs` checks every output path of a command first (a usage
error, exit code 2, before the computation): ``-`` means standard output;
a path must be new or a regular file (a symlink is followed to its target,
which is replaced, never the link itself); a folder, a device, a FIFO or a
socket is refused; two outputs may not be the same file, a file may not lie
in the ``--figures`` folder, and no output may be the input file.

:func:`write_planned` then writes every file to a temporary file in its
own folder and renames them into place only when all are complete; if
anything fails (or SIGTERM / Ctrl-C arrives, see photolib.cli) the
temporaries are removed, files already renamed are put back as they were,
and folders it created are removed again.
"""
from dataclasses import dataclass, field
import os
from pathlib import Path
import shutil
import signal
import stat
import tempfile

__all__ = ["STDOUT", "OutputError", "OutputPlan", "plan_outputs", "write_planned"]

STDOUT = "-"


class OutputError(ValueError):
    """An output path that cannot be used (a usage error: exit code 2)."""


@dataclass
class OutputPlan:
    """Checked outputs: ``files`` {option: final Path or STDOUT}, ``figures`` a folder Path or None."""
    files: dict = field(default_factory=dict)
    figures: Path = None

    @property
    def to_stdout(self):
        """The option whose content goes to standard output (None when none does)."""
        return next((option for option, path in self.files.items() if path == STDOUT), None)


def _final_path(option, given):
    """The file a path names (symlinks followed), checked to be new or a regular file."""
    path = Path(given).expanduser()
    if str(given) == "" or path.name in ("", ".", ".."):
        raise OutputError(f"{option} {given!r}: not a file name")
    final = Path(os.path.abspath(path))
    if _names_a_device(final) or _names_a_device(path.resolve()):
        raise OutputError(f"{option} {given}: names a device or a file descriptor (/dev, /proc), not a regular "
                          "file; use - for standard output")
    if path.is_symlink():
        final = path.resolve()                 # write the link's target; the link stays a link
    else:
        final = final.parent.resolve() / final.name
    try:
        info = os.stat(final)
    except FileNotFoundError:
        info = None
    except OSError as exc:
        raise OutputError(f"{option} {given}: cannot use this path: {exc.strerror}") from None
    if info is not None and stat.S_ISDIR(info.st_mode):
        raise OutputError(f"{option} {given}: is a folder; give a file name")
    if info is not None and not stat.S_ISREG(info.st_mode):
        raise OutputError(f"{option} {given}: is a device, FIFO or socket, not a regular file; outputs are "
                          "written to regular files only (use - for standard output)")
    _check_folder(option, given, final.parent)
    return final


def _names_a_device(path):
    """True for paths in /dev (but /dev/shm) and /proc: /dev/stdout resolves to whatever fd 1 is."""
    parts = Path(path).parts
    return len(parts) > 2 and parts[0] == os.sep and (parts[1] == "proc" or (parts[1] == "dev" and parts[2] != "shm"))


def _check_folder(option, given, folder):
    """The nearest existing ancestor of ``folder`` must be a writable folder."""
    existing = folder
    while not os.path.lexists(existing) and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise OutputError(f"{option} {given}: {existing} is not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise OutputError(f"{option} {given}: the folder {existing} is not writable")


def plan_outputs(files, figures=None, protect=()):
    """Check the outputs {option: path or None} and the figures folder -> :class:`OutputPlan`.

    Raises :class:`OutputError` naming the option and the problem; nothing
    is created or written.
    """
    plan = OutputPlan()
    for option, given in files.items():
        if given is None:
            continue
        plan.files[option] = STDOUT if given == STDOUT else _final_path(option, given)
    if sum(path == STDOUT for path in plan.files.values()) > 1:
        raise OutputError("only one output can go to standard output (-): " +
                          " and ".join(o for o, p in plan.files.items() if p == STDOUT))
    if figures is not None:
        if figures == STDOUT:
            raise OutputError("--figures -: figures are written into a folder, not to standard output")
        folder = Path(os.path.abspath(Path(figures).expanduser())).resolve()
        if folder.exists() and not folder.is_dir():
            raise OutputError(f"--figures {figures}: is not a folder")
        _check_folder("--figures", figures, folder)
        plan.figures = folder
    inputs = {Path(os.path.abspath(p)).resolve(): p for p in protect}
    seen = {}
    for option, path in plan.files.items():
        if path == STDOUT:
            continue
        if path in inputs:
            raise OutputError(f"{option} {files[option]}: refusing to overwrite the input file {inputs[path]}")
        if path in seen:
            raise OutputError(f"{seen[path]} and {option} name the same file {path}: each output needs its own")
        if plan.figures is not None and (path == plan.figures or plan.figures in path.parents):
            raise OutputError(f"{option} {files[option]}: lies in the --figures folder {plan.figures}; "
                              "put it elsewhere")
        seen[path] = option
    if plan.figures is not None and any(plan.figures == i or plan.figures in i.parents for i in inputs):
        raise OutputError(f"--figures {figures}: the input file lies in this folder; choose another")
    return plan


def _umask():
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


class _Writing:
    """The state of one all-or-none write, undone by :meth:`undo`."""

    def __init__(self):
        self.folders = []          # created, in order
        self.temporaries = {}      # final path -> temporary path
        self.backups = {}          # final path -> hard link to its previous content (or None: was new)
        self.committed = []

    def make_folders(self, folder):
        missing = []
        while not folder.exists():
            missing.append(folder)
            folder = folder.parent
        for path in reversed(missing):
            path.mkdir()
            self.folders.append(path)

    def temporary(self, final, content):
        self.make_folders(final.parent)
        handle, temporary = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent)
        self.temporaries[final] = temporary
        with os.fdopen(handle, "wb") as stream:
            for piece in content:
                stream.write(piece)
        os.chmod(temporary, 0o666 & ~_umask())       # mkstemp makes it private; give it the usual mode

    def commit(self):
        for final, temporary in self.temporaries.items():
            self.backups[final] = None
            if final.exists():
                backup = f"{temporary}.old"
                try:
                    os.link(final, backup)
                except OSError:                    # no hard links here: a copy keeps the old content
                    shutil.copyfile(final, backup)
                self.backups[final] = backup
            os.replace(temporary, final)
            self.committed.append(final)

    def undo(self):
        for final in reversed(self.committed):
            backup = self.backups.get(final)
            _quietly(os.replace, backup, final) if backup else _quietly(os.unlink, final)
        for temporary in self.temporaries.values():
            _quietly(os.unlink, temporary)
        self.forget_backups()
        for folder in reversed(self.folders):
            _quietly(os.rmdir, folder)

    def forget_backups(self):
        for backup in self.backups.values():
            if backup:
                _quietly(os.unlink, backup)


def _quietly(function, *args):
    try:
        function(*args)
    except OSError:
        pass


def _signals_blocked():
    """Block SIGTERM and SIGINT while the renames run (Unix), so they cannot stop it half way."""
    if not hasattr(signal, "pthread_sigmask"):
        return None
    return signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM, signal.SIGINT})


def _encoded(content):
    """The pieces of bytes of a str, bytes, or list of str (written one after the other)."""
    if isinstance(content, str):
        return [content.encode("utf-8", "backslashreplace")]
    if isinstance(content, (bytes, bytearray, memoryview)):
        return [bytes(content)]
    return (piece.encode("utf-8", "backslashreplace") for piece in content)


def write_planned(plan, contents, figures=None):
    """Write {option: str, bytes or a list of str} and figures {name: bytes} as planned; the paths written.

    All or nothing: an exception (OSError, or the KeyboardInterrupt /
    termination raised by a signal) removes every temporary and created
    folder and restores files already replaced, then propagates.  Text is
    encoded as UTF-8, characters that cannot be (lone surrogates of a path)
    as backslash escapes.
    """
    targets = {}
    for option, content in contents.items():
        path = plan.files.get(option)
        if path is not None and path != STDOUT:
            targets[path] = content
    for name, content in (figures or {}).items():
        targets[plan.figures / name] = content
    writing = _Writing()
    previous = None
    try:
        for final, content in targets.items():
            writing.temporary(final, _encoded(content))
        previous = _signals_blocked()
        writing.commit()
        writing.forget_backups()
    except BaseException:
        if previous is None:
            previous = _signals_blocked()            # a second Ctrl-C cannot stop the cleanup half way
        writing.undo()
        raise
    finally:
        if previous is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)   # a signal that came meanwhile acts now
    return list(targets)
