"""The entries under an imported folder that the import passes over, each with why, so that none is skipped silently.

The import reads regular files (and symlinks to them). It does not follow symlinks to folders (one can point back
up the tree, or out of it), and cannot read FIFOs (a read would block), sockets, devices, dangling symlinks or
symlink loops; hidden entries (``.DS_Store``, ``.git``, the store's own ``.tmp``) are left alone on purpose.
"""
from __future__ import annotations

import errno
import os
import stat
from pathlib import Path
from typing import Optional

KINDS = ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISSOCK, "a socket"), (stat.S_ISCHR, "a character device"),
         (stat.S_ISBLK, "a block device"))


def _special(mode: int) -> Optional[str]:
    return next((f"{name}, not a regular file" for test, name in KINDS if test(mode)), None)


def entry_problem(p: Path, root: Path) -> Optional[str]:
    """Why the import passes over ``p`` (an entry under ``root``), or None when it reads it (a regular file, a
    symlink to one) or walks into it (a real folder)."""
    try:
        st = p.lstat()
    except OSError as e:
        return f"cannot read: {e.strerror or e}"
    if not stat.S_ISLNK(st.st_mode):
        return _special(st.st_mode)
    try:
        target = p.stat()
    except OSError as e:
        if e.errno == errno.ELOOP:
            return "a symlink loop (it resolves to itself), not followed"
        if e.errno == errno.ENOENT:
            return f"a dangling symlink (its target {os.readlink(p)!r} does not exist)"
        return f"a symlink that cannot be followed: {e.strerror or e}"
    if stat.S_ISDIR(target.st_mode):
        resolved, inside = p.resolve(), p.parent.resolve()
        if resolved == inside or resolved in inside.parents:
            where = "the imported folder" if resolved == root.resolve() else repr(str(resolved))
            return f"a directory loop (a symlink back to {where}), not followed"
        return "a symlink to a folder, not followed (import that folder itself)"
    problem = _special(target.st_mode)
    return f"a symlink to {problem}" if problem else None


def passed_over(root: Path) -> list[tuple[str, str]]:
    """(entry relative to ``root``, why) for every entry the import of folder ``root`` neither reads nor walks into,
    in path order; a hidden folder is named once, not its contents."""
    out: list[tuple[str, str]] = []

    def walk(folder: Path) -> None:
        try:
            entries = sorted(os.scandir(folder), key=lambda e: e.name)
        except OSError as e:
            out.append((str(folder.relative_to(root)) if folder != root else ".", f"cannot list: {e.strerror or e}"))
            return
        for e in entries:
            p = Path(e.path)
            label = str(p.relative_to(root))
            if e.name.startswith("."):
                out.append((label, "hidden (its name starts with '.')"))
                continue
            problem = entry_problem(p, root)
            if problem:
                out.append((label, problem))
            elif e.is_dir(follow_symlinks=False):
                walk(p)

    walk(root)
    return out
