"""Read judgments collected elsewhere (Label Studio exports, spreadsheets) from CSV or JSONL.

Columns/keys: ``agent_a``, ``agent_b``, ``outcome`` in {a, b, tie} (case-insensitive; always about a and b, never
about sides), optional ``task``, ``annotator``, ``left`` (the agent shown on the left: its name, or "a"/"b"),
``time`` (ISO 8601 or POSIX seconds), ``frames_a``, ``frames_b`` (the two videos' lengths in frames, for style
control) and ``seed`` (the world seed of the pair). The position effect is fitted only when every row says which side was left. Bad rows are collected with their line
number and reason and skipped; the rest are returned. A missing, unreadable or header-less file raises
``JudgmentFileError`` naming the file.
"""
from __future__ import annotations

import csv
import json
import os
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from typing import TextIO

import numpy as np
from numpy.typing import ArrayLike

from ..clock import as_utc
from ..errors import InvalidInput

__all__ = ["JudgmentFileError", "Judgments", "BadRow", "read_judgments", "judgments_from_records", "judgment_mask"]

OUTCOMES = {"a": 1.0, "b": 0.0, "tie": 0.5}
REQUIRED = ("agent_a", "agent_b", "outcome")


class JudgmentFileError(InvalidInput):
    """The file as a whole cannot be read (missing, unreadable, no header, unknown format)."""


@dataclass(frozen=True)
class BadRow:
    line: int  # 1-based line number in the file
    reason: str


@dataclass
class Judgments:
    """Judgments as arrays, in file order.

    agents: list[str] (index = agent id, in order of first appearance); a, b: int64[n]; score: float64[n];
    task, annotator: list[str | None] of n; left: bool[n] (a shown on the left) or None when no row says;
    time: float64[n] POSIX seconds (NaN where absent); lines: int64[n] source line of each judgment; bad: list[BadRow];
    frames_a, frames_b: float64[n] video lengths (NaN where absent) or None when no row gives them; seed: list of n
    (str | None).
    """

    agents: list[str]
    a: np.ndarray
    b: np.ndarray
    score: np.ndarray
    task: list
    annotator: list
    left: np.ndarray | None
    time: np.ndarray
    lines: np.ndarray
    bad: list[BadRow] = field(default_factory=list)
    frames_a: np.ndarray | None = None
    frames_b: np.ndarray | None = None
    seed: list | None = None

    def __len__(self) -> int:
        return int(self.a.shape[0])

    def subset(self, mask: ArrayLike) -> "Judgments":
        """The judgments where mask (bool[n]) is True, same agent list."""
        m = np.asarray(mask, dtype=bool)
        idx = np.flatnonzero(m)
        return Judgments(self.agents, self.a[m], self.b[m], self.score[m], [self.task[i] for i in idx],
                         [self.annotator[i] for i in idx], None if self.left is None else self.left[m], self.time[m],
                         self.lines[m], list(self.bad),
                         None if self.frames_a is None else self.frames_a[m],
                         None if self.frames_b is None else self.frames_b[m],
                         None if self.seed is None else [self.seed[i] for i in idx])


def _parse_time(v: object) -> float:
    if v is None or v == "":
        return float("nan")
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return float(v)
    s = str(v).strip()
    try:
        return float(s)
    except ValueError:
        pass
    try:
        dt = datetime.fromisoformat(s.replace("Z", "+00:00"))
    except ValueError:
        raise ValueError(f"time {s!r} is neither ISO 8601 nor a number") from None
    return as_utc(dt).timestamp()  # a time without a zone is UTC


def _frames(v: object, name: str) -> float:
    """A video length in frames: a positive whole number, or NaN when absent."""
    if v is None or v == "":
        return float("nan")
    try:
        x = float(str(v).strip()) if not isinstance(v, (int, float)) or isinstance(v, bool) else float(v)
    except ValueError:
        raise ValueError(f"{name} {v!r} is not a number of frames") from None
    if not (x >= 1 and x == int(x)) or x > 1e9:
        raise ValueError(f"{name} {v!r} is not a number of frames (a whole number >= 1)")
    return x


def judgments_from_records(records: Iterable[tuple[int, object]], source: str = "<records>") -> Judgments:
    """Build ``Judgments`` from an iterable of (line number, dict) pairs; bad rows are collected, not raised."""
    agents: dict[str, int] = {}
    a, b, sc, task, ann, left, tm, lines, fr_a, fr_b, seeds = [], [], [], [], [], [], [], [], [], [], []
    bad: list[BadRow] = []
    any_left = False
    for line, rec in records:
        if not isinstance(rec, dict):
            bad.append(BadRow(line, "not an object with agent_a, agent_b, outcome"))
            continue
        missing = [k for k in REQUIRED if rec.get(k) in (None, "")]
        if missing:
            bad.append(BadRow(line, f"missing {', '.join(missing)}"))
            continue
        na, nb = str(rec["agent_a"]).strip(), str(rec["agent_b"]).strip()
        out = str(rec["outcome"]).strip().lower()
        if out not in OUTCOMES:
            bad.append(BadRow(line, f"outcome {rec['outcome']!r} is not one of a, b, tie"))
            continue
        if na == nb:
            bad.append(BadRow(line, f"agent_a and agent_b are the same agent ({na!r})"))
            continue
        lv = rec.get("left")
        lf = None
        if lv not in (None, ""):
            lv = str(lv).strip()
            if lv == na or lv.lower() == "a":
                lf = True
            elif lv == nb or lv.lower() == "b":
                lf = False
            else:
                bad.append(BadRow(line, f"left {lv!r} names neither agent_a ({na!r}) nor agent_b ({nb!r})"))
                continue
        try:
            t = _parse_time(rec.get("time"))
            fa, fb = _frames(rec.get("frames_a"), "frames_a"), _frames(rec.get("frames_b"), "frames_b")
        except ValueError as e:
            bad.append(BadRow(line, str(e)))
            continue
        for n in (na, nb):
            if n not in agents:
                agents[n] = len(agents)
        a.append(agents[na])
        b.append(agents[nb])
        sc.append(OUTCOMES[out])
        task.append(None if rec.get("task") in (None, "") else str(rec["task"]))
        ann.append(None if rec.get("annotator") in (None, "") else str(rec["annotator"]))
        left.append(lf)
        tm.append(t)
        lines.append(line)
        fr_a.append(fa)
        fr_b.append(fb)
        seeds.append(None if rec.get("seed") in (None, "") else str(rec["seed"]).strip())
        any_left = any_left or lf is not None
    left_arr = None
    if any_left:
        # sides are used only when every row gives one (inventing the missing ones would invent data)
        if all(x is not None for x in left):
            left_arr = np.array(left, dtype=bool)
    fa_arr, fb_arr = np.array(fr_a, dtype=np.float64), np.array(fr_b, dtype=np.float64)
    has_frames = bool(np.any(np.isfinite(fa_arr) & np.isfinite(fb_arr)))
    return Judgments(list(agents), np.array(a, dtype=np.int64), np.array(b, dtype=np.int64),
                     np.array(sc, dtype=np.float64), task, ann, left_arr, np.array(tm, dtype=np.float64),
                     np.array(lines, dtype=np.int64), bad, fa_arr if has_frames else None,
                     fb_arr if has_frames else None, seeds)


def _csv_records(path: str, f: TextIO) -> Iterator[tuple[int, dict]]:
    reader = csv.DictReader(f)
    if reader.fieldnames is None:
        raise JudgmentFileError(f"{path}: empty file (expected a header with agent_a, agent_b, outcome)")
    names = [n.strip() if n else n for n in reader.fieldnames]
    reader.fieldnames = names
    missing = [k for k in REQUIRED if k not in names]
    if missing:
        raise JudgmentFileError(f"{path}: header lacks {', '.join(missing)} (has: {', '.join(n for n in names if n)})")
    for row in reader:
        yield reader.line_num, row


def _jsonl_records(path: str, f: TextIO) -> Iterator[tuple[int, object]]:
    for line, text in enumerate(f, start=1):
        text = text.strip()
        if not text:
            continue
        try:
            yield line, json.loads(text)
        except json.JSONDecodeError as e:
            yield line, f"invalid JSON ({e.msg})"


def read_judgments(path: str | os.PathLike[str], fmt: str | None = None) -> Judgments:
    """Read a CSV or JSONL judgments file; fmt "csv" | "jsonl" | None (by extension: .csv, .jsonl/.ndjson/.json).

    Raises JudgmentFileError naming the file when it cannot be read at all; bad rows end up in ``.bad``.
    """
    path = os.fspath(path)
    if fmt is None:
        ext = os.path.splitext(path)[1].lower()
        fmt = {".csv": "csv", ".jsonl": "jsonl", ".ndjson": "jsonl", ".json": "jsonl"}.get(ext)
        if fmt is None:
            raise JudgmentFileError(f"{path}: unknown file type {ext or '(none)'}; use .csv or .jsonl")
    if fmt not in ("csv", "jsonl"):
        raise JudgmentFileError(f"{path}: unknown format {fmt!r}; use csv or jsonl")
    try:
        with open(path, newline="" if fmt == "csv" else None, encoding="utf-8-sig") as f:
            recs = list(_csv_records(path, f) if fmt == "csv" else _jsonl_records(path, f))
    except FileNotFoundError:
        raise JudgmentFileError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise JudgmentFileError(f"{path}: is a directory, not a judgments file") from None
    except PermissionError:
        raise JudgmentFileError(f"{path}: permission denied") from None
    except UnicodeDecodeError as e:
        raise JudgmentFileError(f"{path}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    except csv.Error as e:
        raise JudgmentFileError(f"{path}: unreadable CSV ({e})") from None
    out = judgments_from_records(((ln, r if not isinstance(r, str) else None) for ln, r in recs), source=path)
    # JSON decode errors carry their own message
    msgs = {ln: r for ln, r in recs if isinstance(r, str)}
    out.bad = [BadRow(b.line, msgs.get(b.line, b.reason)) for b in out.bad]
    return out


def judgment_mask(n: int, task: Sequence[str | None] | None = None, tasks: str | Iterable[str] | None = None,
                  task_groups: Sequence[str | None] | None = None, group: str | Iterable[str] | None = None,
                  annotator: Sequence[str | None] | None = None,
                  exclude_annotators: str | Iterable[str] | None = None, time: ArrayLike | None = None,
                  time_from: float | None = None, time_to: float | None = None) -> np.ndarray:
    """bool[n] filter over judgments: all given conditions must hold.

    task: list of n task ids with ``tasks`` (a set/list of ids to keep); task_groups: list of n group names with
    ``group`` (a name or a set of names to keep); annotator: list of n annotator names with
    ``exclude_annotators`` (names to drop); time: float64[n] POSIX seconds with ``time_from`` <= t < ``time_to``
    (NaN times fail a time condition).
    """
    m = np.ones(int(n), dtype=bool)

    def _in(vals: Sequence[str | None], keep: str | Iterable[str]) -> np.ndarray:
        keep = {keep} if isinstance(keep, str) else set(keep)
        return np.fromiter((v in keep for v in vals), dtype=bool, count=int(n))

    if tasks is not None:
        m &= _in(task, tasks)
    if group is not None:
        m &= _in(task_groups, group)
    if exclude_annotators:
        m &= ~_in(annotator, exclude_annotators)
    if time_from is not None or time_to is not None:
        t = np.asarray(time, dtype=np.float64)
        if time_from is not None:
            m &= t >= time_from
        if time_to is not None:
            m &= t < time_to
    return m
