"""A set of files written atomically as a set: into a temporary sibling folder, which is then
renamed into place. A reader (or a run killed at any moment) sees no folder or a complete one.

Claiming ``DIR``, ``DIR-2``, ``DIR-3``... is the rename itself: ``rename(2)`` of a folder onto a
path succeeds only if nothing or an empty folder is there, so two concurrent runs can never
pick the same folder. Replacing an earlier set (``overwrite``) swaps the two folders in one
``renameat2(RENAME_EXCHANGE)`` where Linux offers it; elsewhere the old folder is moved aside
first (a kill between the two renames leaves no set, never a mixed one). The one exception:
a folder this process stands in (``--export .``) is filled in place, file by file, so that the
user's shell is not left in a removed folder.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import errno
import os
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path

from faceinspect.errors import InputError
from faceinspect.io.atomic import TEMP_MARK, output_error, remove_stale_temporaries

MAX_SUFFIX = 10_000  # DIR-2 ... DIR-10000, then give up with an error


def plan_folder(target: Path | str, names: tuple[str, ...], overwrite: bool) -> Path:
    """Check before any work that a set of ``names`` can be written at ``target``; the absolute
    target. Raises a one-line InputError naming the path otherwise."""
    target = Path(os.path.abspath(Path(target).expanduser()))
    try:
        return _plan(target, names, overwrite)
    except OSError as exc:  # a name too long, a folder we may not list
        raise output_error(target, exc) from None


def _plan(target: Path, names: tuple[str, ...], overwrite: bool) -> Path:
    if target == target.parent:
        raise InputError(target, None, "expected a folder for the export, not the file-system root")
    if target.exists() and not target.is_dir():
        raise InputError(target, None, "expected a folder for the export, found a file")
    if target.is_dir():
        foreign = _foreign_entries(target, names)
        holds_set = any((target / n).exists() for n in names)
        if overwrite and foreign:
            raise InputError(
                target, None, f"--overwrite replaces only an earlier export, and this folder also holds {_listed(foreign)}"
            )
        if not overwrite and foreign and not holds_set:
            raise InputError(target, None, f"expected a new or empty folder for the export, this one holds {_listed(foreign)}")
    parent = _existing_ancestor(target)
    try:
        probe = tempfile.mkdtemp(prefix=f".{target.name}.{TEMP_MARK}{os.getpid()}-probe-", dir=parent)
        os.rmdir(probe)
    except OSError as exc:
        raise output_error(parent, exc) from None
    return target


def write_folder_set(target: Path | str, files: Mapping[str, str | bytes], overwrite: bool = False) -> Path:
    """Write ``files`` (name -> text, or bytes as they are) as one set at ``target``, or at the first free
    ``target-N`` when ``target`` holds something and ``overwrite`` is off; the folder used."""
    names = tuple(files)
    target = plan_folder(target, names, overwrite)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise output_error(target.parent, exc) from None
    remove_stale_temporaries(target.parent, f".{target.name}.{TEMP_MARK}")
    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.{TEMP_MARK}{os.getpid()}-", dir=target.parent))
    except OSError as exc:
        raise output_error(target.parent, exc) from None
    try:
        for name, content in files.items():
            with open(staging / name, "wb") as handle:
                handle.write(content if isinstance(content, bytes) else content.encode("utf-8"))
                handle.flush()
                os.fsync(handle.fileno())
            os.chmod(staging / name, 0o644)
        os.chmod(staging, 0o755)
        if _holds_cwd(target) and target.is_dir() and (overwrite or not any(target.iterdir())):
            return _fill_in_place(staging, target)
        if overwrite and target.is_dir():
            return _replace(staging, target)
        return _claim(staging, target)
    except OSError as exc:
        raise output_error(target, exc) from None
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)


def _holds_cwd(target: Path) -> bool:
    """Whether ``target`` is the working directory or one of its parents: replacing that folder
    would leave this process (and the user's shell) in a removed folder."""
    try:
        cwd = Path(os.getcwd())
    except OSError:
        return False
    return cwd == target or target in cwd.parents


def _fill_in_place(staging: Path, target: Path) -> Path:
    """Move the staged files into ``target`` itself, one ``rename`` each (the set is complete
    within microseconds, but not in one step: the one case that is not atomic as a set)."""
    for entry in sorted(staging.iterdir()):
        os.replace(entry, target / entry.name)
    return target


def _claim(staging: Path, target: Path) -> Path:
    for n in range(1, MAX_SUFFIX + 1):
        candidate = target if n == 1 else target.with_name(f"{target.name}-{n}")
        try:
            os.rename(staging, candidate)
            return candidate
        except OSError as exc:
            if exc.errno in (errno.EEXIST, errno.ENOTEMPTY):
                continue
            if exc.errno == errno.ENOTDIR and candidate != target:
                continue  # a file named DIR-N: skip it
            raise
    raise InputError(target, None, f"no free folder name among {target.name}-2 ... {target.name}-{MAX_SUFFIX}")


def _replace(staging: Path, target: Path) -> Path:
    if _exchange(staging, target):
        shutil.rmtree(staging, ignore_errors=True)  # now the earlier set
        return target
    aside = Path(tempfile.mkdtemp(prefix=f".{target.name}.{TEMP_MARK}{os.getpid()}-old-", dir=target.parent))
    os.rename(target, aside / "set")
    os.rename(staging, target)
    shutil.rmtree(aside, ignore_errors=True)
    return target


_RENAME_EXCHANGE = 2
_libc: ctypes.CDLL | bool | None = None  # False: renameat2 is not available here


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux ``renameat2``); False where that is not available."""
    global _libc
    if not hasattr(os, "uname") or os.uname().sysname != "Linux":
        return False
    if _libc is None:
        try:
            _libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            _libc.renameat2  # noqa: B018 - glibc >= 2.28
        except (OSError, AttributeError):
            _libc = False
    if not isinstance(_libc, ctypes.CDLL):
        return False
    at_fdcwd = -100
    result = _libc.renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), _RENAME_EXCHANGE)
    if result == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False  # kernel or file system without the exchange
    raise OSError(code, os.strerror(code), str(b))


def _foreign_entries(folder: Path, names: tuple[str, ...]) -> list[str]:
    """Entries of ``folder`` that are not part of a set of ``names`` (our own temporaries of an
    earlier version, ``.<name>.*`` files, count as part of it)."""
    try:
        entries = sorted(p.name for p in folder.iterdir())
    except OSError as exc:
        raise output_error(folder, exc) from None
    stems = tuple(f".{Path(n).stem}." for n in names)
    return [e for e in entries if e not in names and not e.startswith(stems)]


def _existing_ancestor(path: Path) -> Path:
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(parent, None, "expected a folder here, found a file")
    return parent


def _listed(entries: list[str]) -> str:
    shown = ", ".join(entries[:3])
    return shown + (f" and {len(entries) - 3} more" if len(entries) > 3 else "")
