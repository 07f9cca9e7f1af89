"""Whether an MP4/MOV file is whole, from its top-level boxes alone.

Why: a decoder reads a cut-off MP4 without complaint up to where the data stops (the index, written first by
faststart, still lists every frame), so the first visible symptom is a frame count that does not add up, which
says nothing about the cause. Every top-level ISO BMFF / QuickTime box starts with its size, so walking them says
exactly whether, and where, the file ends early.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Optional

# what an ISO BMFF or QuickTime file starts with; anything else (WebM, AVI, ...) is not this module's to judge
FIRST_BOXES = {b"ftyp", b"moov", b"mdat", b"free", b"skip", b"wide", b"pnot", b"styp"}


def truncation(path: str | Path) -> Optional[str]:
    """A sentence saying that and where the MP4/MOV file ``path`` is cut off (or lacks its index), else None
    (whole, or not an MP4/MOV file at all)."""
    size = os.stat(path).st_size
    pos, seen = 0, set()
    with open(path, "rb") as f:
        while pos < size:
            f.seek(pos)
            header = f.read(16)
            kind = header[4:8]
            if pos == 0 and kind not in FIRST_BOXES:
                return None
            if len(header) < 8:
                return f"truncated: the file is {size:,} bytes and ends inside a box header at byte {pos:,}"
            n = int.from_bytes(header[:4], "big")
            if n == 1:  # a 64-bit size follows the type
                if len(header) < 16:
                    return f"truncated: the file is {size:,} bytes and ends inside a box header at byte {pos:,}"
                n = int.from_bytes(header[8:16], "big")
            elif n == 0:  # the box runs to the end of the file
                n = size - pos
            if n < 8 or not all(32 <= b < 127 for b in kind):
                return None  # not a box structure (garbage, another format): leave the verdict to the decoder
            seen.add(kind)
            if pos + n > size:
                return (f"truncated: the file is {size:,} bytes, but its {kind.decode('latin-1')!r} box at byte {pos:,} "
                        f"declares {n:,} bytes (it is cut off {pos + n - size:,} bytes early)")
            pos += n
    if b"moov" not in seen and b"moof" not in seen:
        return ("truncated or never finished: there is no 'moov' box (the index a recorder writes when it stops), "
                "so the frames cannot be found")
    return None
