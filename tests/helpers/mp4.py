"""Reading a served MP4 the way a curious annotator could: its boxes, its H.264 NAL units, what a decoder reports.

:func:`skeleton` is every byte of a file except the coded pictures: the boxes with the tables that only index
the picture payload emptied (``stsz`` sample sizes, ``stsc``/``stco``/``co64`` chunks, ``btrt`` bit rates, all
derived from how many bytes each picture took), and in ``mdat`` each sample's NAL units by type, with the bytes of
every non-picture unit (SPS, PPS, SEI, access unit delimiters, ...) kept whole. Two files with equal skeletons
differ in nothing but their pictures. :func:`stream_facts` is what ffprobe would print, read with PyAV.
"""
from __future__ import annotations

import struct
from pathlib import Path

import av

CONTAINERS = {b"moov", b"trak", b"mdia", b"minf", b"stbl", b"dinf", b"edts", b"udta", b"mvex", b"moof", b"traf"}
# derived from the pictures' sizes only (the muxer starts a new chunk every 1 MiB, so even the chunk tables are):
# how many bytes of each are kept - version and flags, and for stsz the sample count, which is the frame count
INDEX_TABLES = {b"stsz": 12, b"stco": 4, b"co64": 4, b"stsc": 4, b"btrt": 0}
VCL = set(range(1, 6))  # coded slices: the pictures
SEI = 6


def boxes(data: bytes, start: int = 0, end: int | None = None):
    """(type, payload start, payload end) of the boxes in ``data[start:end]``, in order."""
    end = len(data) if end is None else end
    i = start
    while i + 8 <= end:
        size, kind = struct.unpack(">I4s", data[i:i + 8])
        head = 8
        if size == 1:
            size, head = struct.unpack(">Q", data[i + 8:i + 16])[0], 16
        elif size == 0:
            size = end - i
        if size < head or i + size > end:
            raise ValueError(f"box {kind!r} at {i} runs past its parent")
        yield kind, i + head, i + size
        i += size


def _sample_sizes(stsz: bytes) -> list[int]:
    fixed, count = struct.unpack(">II", stsz[4:12])
    return [fixed] * count if fixed else list(struct.unpack(f">{count}I", stsz[12:12 + 4 * count]))


def _walk(data: bytes, start: int, end: int, path: str, out: list, tables: dict) -> None:
    for kind, a, b in boxes(data, start, end):
        here = f"{path}/{kind.decode('latin-1')}"
        payload = data[a:b]
        if kind in CONTAINERS:
            out.append((here, b""))
            _walk(data, a, b, here, out, tables)
        elif kind == b"meta":  # a full box with children
            out.append((here, payload[:4]))
            _walk(data, a + 4, b, here, out, tables)
        elif kind == b"stsd":  # full box, entry count, then sample entries (avc1: 78 bytes, then avcC, ...)
            out.append((here, payload[:8]))
            for entry, ea, eb in boxes(data, a + 8, b):
                out.append((f"{here}/{entry.decode('latin-1')}", data[ea:ea + 78]))
                _walk(data, ea + 78, eb, f"{here}/{entry.decode('latin-1')}", out, tables)
        elif kind in INDEX_TABLES:
            tables[kind] = payload
            out.append((here, payload[:INDEX_TABLES[kind]]))
        elif kind == b"mdat":
            tables["mdat"] = (a, b)
            out.append((here, b"<pictures>"))
        else:
            out.append((here, payload))


def nal_units(sample: bytes, length_size: int = 4) -> list[tuple[int, bytes]]:
    """(NAL unit type, the unit's bytes) of one length-prefixed H.264 sample."""
    out, i = [], 0
    while i < len(sample):
        n = int.from_bytes(sample[i:i + length_size], "big")
        unit = sample[i + length_size:i + length_size + n]
        out.append((unit[0] & 0x1F, unit))
        i += length_size + n
    return out


def samples(path: Path) -> list[list[tuple[int, bytes]]]:
    """The NAL units of every sample of the (only) video track, in order."""
    data = Path(path).read_bytes()
    tables: dict = {}
    _walk(data, 0, len(data), "", [], tables)
    sizes = _sample_sizes(tables[b"stsz"])
    count = struct.unpack(">I", tables[b"stco"][4:8])[0]
    offsets = struct.unpack(f">{count}I", tables[b"stco"][8:8 + 4 * count])
    start, end = tables["mdat"]
    if offsets[0] != start or sum(sizes) != end - start:  # one track, samples back to back: the whole mdat
        raise ValueError("mdat is not exactly the video samples")
    out, i = [], start
    for n in sizes:
        out.append(nal_units(data[i:i + n]))
        i += n
    return out


def skeleton(path: Path) -> list[tuple[str, bytes]]:
    """Every byte of the file but the coded pictures (see the module doc), as (where, bytes) items."""
    data = Path(path).read_bytes()
    out: list = []
    _walk(data, 0, len(data), "", out, {})
    for k, units in enumerate(samples(path)):
        out.append((f"sample{k}", b",".join(bytes([t]) + (b"" if t in VCL else u) for t, u in units)))
    return out


def sei_units(path: Path) -> list[bytes]:
    """The SEI NAL units in the file's samples (x264 writes its version and options string in one)."""
    return [u for units in samples(path) for t, u in units if t == SEI]


def stream_facts(path: Path) -> dict:
    """What ffprobe shows of the file's container and video stream, and the decoded frame count and duration."""
    with av.open(str(path)) as c:
        st = c.streams.video[0]
        cc = st.codec_context
        frames = list(c.decode(st))
        facts = {"format": c.format.name, "streams": len(c.streams), "container_tags": dict(c.metadata),
                 "stream_tags": dict(st.metadata), "codec": cc.name, "profile": cc.profile, "level": cc.level,
                 "width": cc.width, "height": cc.height, "pix_fmt": cc.format.name if cc.format else None,
                 "fps": st.average_rate, "time_base": st.time_base, "has_b_frames": cc.has_b_frames,
                 "color": (cc.color_range, cc.colorspace, cc.color_primaries, cc.color_trc),
                 "extradata": bytes(cc.extradata or b""), "frames": len(frames),
                 "duration_s": float(st.duration * st.time_base) if st.duration else None,
                 "keyframes": [i for i, f in enumerate(frames) if f.key_frame]}
    return facts
