"""The database schema: thin SQLAlchemy 2 typed models.

Why these tables: a *video* belongs to one *agent* and one *task*; a *study* fixes which
agents and tasks compete and the judging protocol; an *assignment* is one blinded pair served
to one *annotator* (sides fixed when served); a *judgment* is the annotator's answer to it
(at most one per assignment, which makes POSTs idempotent). *Jobs* are persisted background
work (rollouts) so that a restart resumes them.

Only ``evalapp.store`` talks SQL; these classes carry no behaviour beyond small derived values.
"""
from __future__ import annotations

from datetime import datetime
from typing import Any, Optional

from sqlalchemy import JSON, Boolean, DateTime, Float, ForeignKey, Index, Integer, String, Text, UniqueConstraint
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship

from ..clock import utcnow  # the column defaults: aware UTC (SQLite stores it naive; always UTC)


class Base(DeclarativeBase):
    type_annotation_map = {dict[str, Any]: JSON, list[Any]: JSON}


class Task(Base):
    """A SkillForge task (or a researcher's own), mirrored from the registry file by `evalapp init`."""

    __tablename__ = "task"

    id: Mapped[str] = mapped_column(String(80), primary_key=True)  # slug, e.g. "build_snow_golems"
    group: Mapped[str] = mapped_column(String(20), index=True)
    title: Mapped[str] = mapped_column(String(200))
    description: Mapped[str] = mapped_column(Text)
    precondition: Mapped[str] = mapped_column(Text, default="")
    skill_assessed: Mapped[str] = mapped_column(Text, default="")
    rubric: Mapped[list[Any]] = mapped_column(JSON)  # evaluation ladder, worst -> best
    source: Mapped[str] = mapped_column(String(200), default="skillforge")  # registry file it came from
    updated_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow, onupdate=utcnow)


class Agent(Base):
    """Who made videos: imported (videos only) or a runnable kind (groot, scripted, random, noop)."""

    __tablename__ = "agent"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(120), unique=True)  # what researchers call it: "GROOT", "VPT(bc)"
    kind: Mapped[str] = mapped_column(String(20), default="imported")
    settings: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)

    videos: Mapped[list["Video"]] = relationship(back_populates="agent")


class Video(Base):
    """One file in the content-addressed store (``<store>/<sha[:2]>/<sha>.mp4``), H.264 in the serving format
    (``format``) for every row written by the importer or a rollout."""

    __tablename__ = "video"
    __table_args__ = (UniqueConstraint("agent_id", "task_id", "sha256", name="uq_video_agent_task_sha"),
                      Index("ix_video_agent_task_id", "agent_id", "task_id", "id"))  # the admin list's order

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    sha256: Mapped[str] = mapped_column(String(64), index=True)  # of the stored (stripped/transcoded) file
    source_sha256: Mapped[str] = mapped_column(String(64), index=True)  # of the file as imported
    agent_id: Mapped[int] = mapped_column(ForeignKey("agent.id"), index=True)
    task_id: Mapped[str] = mapped_column(ForeignKey("task.id"), index=True)
    original_name: Mapped[str] = mapped_column(String(500), default="")  # admin-only; never shown to annotators
    duration_s: Mapped[float] = mapped_column(Float, default=0.0)
    frames: Mapped[int] = mapped_column(Integer, default=0)
    width: Mapped[int] = mapped_column(Integer, default=0)
    height: Mapped[int] = mapped_column(Integer, default=0)
    codec: Mapped[str] = mapped_column(String(40), default="")
    size_bytes: Mapped[int] = mapped_column(Integer, default=0)
    path: Mapped[str] = mapped_column(String(200), default="")  # under VIDEO_DIR: "<sha[:2]>/<sha>.mp4|webm"
    origin: Mapped[str] = mapped_column(String(20), default="import")  # import | rollout | demo
    seed: Mapped[Optional[int]] = mapped_column(Integer, nullable=True, index=True)  # world seed, pairs may share it
    episode: Mapped[Optional[int]] = mapped_column(Integer, nullable=True)
    level: Mapped[Optional[int]] = mapped_column(Integer, nullable=True)  # programmatic rubric level, if known
    success: Mapped[Optional[bool]] = mapped_column(Boolean, nullable=True)
    # the serving format the file was written in (media.video_format.SERVING.key); only rows whose format is the
    # current one are served, so a file stored before (or by code that bypasses the encoder) never is
    format: Mapped[Optional[str]] = mapped_column(String(40), nullable=True, index=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)

    agent: Mapped[Agent] = relationship(back_populates="videos")
    task: Mapped[Task] = relationship()
    actions: Mapped[Optional["VideoActions"]] = relationship(cascade="all, delete-orphan", passive_deletes=True)


class VideoActions(Base):
    """The actions behind one video, one per step (``evalapp.formats.trajectory``): a rollout's, or those of an
    imported MineStudio recording. ``reset_frame``: the video opens with the frame before the first action."""

    __tablename__ = "video_actions"

    video_id: Mapped[int] = mapped_column(ForeignKey("video.id", ondelete="CASCADE"), primary_key=True)
    source: Mapped[str] = mapped_column(String(20))  # rollout | minestudio-v1 | minestudio-v2
    steps: Mapped[int] = mapped_column(Integer)
    reset_frame: Mapped[bool] = mapped_column(Boolean, default=False)
    actions: Mapped[list[Any]] = mapped_column(JSON)  # [{"camera": [pitch, yaw], <held button>: 1, ...}, ...]
    actions_sha256: Mapped[str] = mapped_column(String(64))
    rewards: Mapped[Optional[list[Any]]] = mapped_column(JSON, nullable=True)  # [[step, reward], ...] not 0; None: unknown
    total_reward: Mapped[Optional[float]] = mapped_column(Float, nullable=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class Study(Base):
    """Which agents and tasks compete, and the protocol. ``None`` lists mean "all"."""

    __tablename__ = "study"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(120), unique=True)
    agents: Mapped[Optional[list[Any]]] = mapped_column(JSON, nullable=True)  # agent names, None = all
    tasks: Mapped[Optional[list[Any]]] = mapped_column(JSON, nullable=True)  # task ids, None = all
    allow_ties: Mapped[bool] = mapped_column(Boolean, default=False)  # the paper: forced choice
    ask_levels: Mapped[bool] = mapped_column(Boolean, default=False)  # also mark each video's rubric level
    scheduler: Mapped[str] = mapped_column(String(20), default="uniform")  # uniform | balanced | active
    repeat_fraction: Mapped[float] = mapped_column(Float, default=0.0)  # share of pairs re-served for agreement
    gold_fraction: Mapped[float] = mapped_column(Float, default=0.0)  # share of pairs drawn from the gold pairs
    active: Mapped[bool] = mapped_column(Boolean, default=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    # crowd recruiting (``evalapp.arena.crowd``): a public link, what a participant owes and how a vote is earned
    public: Mapped[bool] = mapped_column(Boolean, default=False, server_default="0")
    participant_params: Mapped[Optional[list[Any]]] = mapped_column(JSON, nullable=True)  # [pid, study, session]
    quota: Mapped[Optional[int]] = mapped_column(Integer, nullable=True)  # judgments per participant
    daily_cap: Mapped[Optional[int]] = mapped_column(Integer, nullable=True)  # judgments per annotator per UTC day
    min_watch_s: Mapped[Optional[float]] = mapped_column(Float, nullable=True)  # seconds since served
    min_watch_share: Mapped[Optional[float]] = mapped_column(Float, nullable=True)  # share of each video played
    completion_code: Mapped[str] = mapped_column(String(200), default="", server_default="")
    completion_url: Mapped[str] = mapped_column(String(1000), default="", server_default="")
    instructions: Mapped[str] = mapped_column(Text, default="", server_default="")
    require_desktop: Mapped[bool] = mapped_column(Boolean, default=False, server_default="0")
    allow_both_bad: Mapped[bool] = mapped_column(Boolean, default=False, server_default="0")
    criteria: Mapped[Optional[list[Any]]] = mapped_column(JSON, nullable=True)  # questions answered left/right/same
    ask_reason: Mapped[bool] = mapped_column(Boolean, default=False, server_default="0")
    # videos of different lengths (``evalapp.arena.lengths``): {"*": rule, task id: rule}, None = pad everywhere
    length_rules: Mapped[Optional[dict[str, Any]]] = mapped_column(JSON, nullable=True)
    places: Mapped[Optional[int]] = mapped_column(Integer, nullable=True)  # at most this many participants
    return_url: Mapped[str] = mapped_column(String(1000), default="", server_default="")  # for a full study


class Participant(Base):
    """A crowd platform's participant in one public study: the annotator made for them on first opening the link
    (no admin step). ``session_id`` is the platform session the participant id was first seen with: the same id with
    another session is refused, so knowing someone's participant id alone does not open their work."""

    __tablename__ = "participant"
    __table_args__ = (UniqueConstraint("study_id", "participant_id", name="uq_participant_study_pid"),
                      Index("ix_participant_address_key", "address_key", "created_at"))

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    study_id: Mapped[int] = mapped_column(ForeignKey("study.id"), index=True)
    annotator_id: Mapped[int] = mapped_column(ForeignKey("annotator.id"), unique=True)
    participant_id: Mapped[str] = mapped_column(String(64))
    platform_study_id: Mapped[str] = mapped_column(String(64), default="")
    session_id: Mapped[str] = mapped_column(String(64), default="")
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    started_at: Mapped[Optional[datetime]] = mapped_column(DateTime(timezone=True), nullable=True)
    completed_at: Mapped[Optional[datetime]] = mapped_column(DateTime(timezone=True), nullable=True)  # code shown
    # a keyed hash of the client address that made the participant (the per-address limit; never the address)
    address_key: Mapped[str] = mapped_column(String(64), default="", server_default="")


class Annotator(Base):
    """A person who judges. The sign-in token is stored only as its SHA-256.

    ``credential_generation`` counts the annotator's credentials: a session cookie carries the generation it was
    made under, and rotating the link, disabling or removing the annotator moves it on (with a new token hash), so
    every earlier cookie and token stops at once. A removed annotator stays a row (``removed_at``): their
    assignments and judgments point at it and keep their name."""

    __tablename__ = "annotator"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(120), unique=True)
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    is_admin: Mapped[bool] = mapped_column(Boolean, default=False)
    excluded: Mapped[bool] = mapped_column(Boolean, default=False)  # judgments kept, left out of leaderboards
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    credential_generation: Mapped[int] = mapped_column(Integer, default=0, server_default="0")
    disabled: Mapped[bool] = mapped_column(Boolean, default=False, server_default="0")  # may not sign in
    removed_at: Mapped[Optional[datetime]] = mapped_column(DateTime(timezone=True), nullable=True)


class PlayPermission(Base):
    """An annotator an admin allowed to play the embedded world on /play (admins always may)."""

    __tablename__ = "play_permission"

    annotator_id: Mapped[int] = mapped_column(ForeignKey("annotator.id", ondelete="CASCADE"), primary_key=True)
    granted_by: Mapped[str] = mapped_column(String(120), default="")  # the admin's name, for the audit trail
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class Assignment(Base):
    """One blinded pair served to one annotator. Video URLs use the opaque per-side tokens."""

    __tablename__ = "assignment"
    # (annotator_id, id): an annotator's assignments newest first in one index walk. SQLite's one-column index
    # holds the rowid (= id) anyway; PostgreSQL's does not, and would walk every assignment backwards instead.
    __table_args__ = (Index("ix_assignment_annotator_id", "annotator_id", "id"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    study_id: Mapped[int] = mapped_column(ForeignKey("study.id"), index=True)
    annotator_id: Mapped[int] = mapped_column(ForeignKey("annotator.id"))
    task_id: Mapped[str] = mapped_column(ForeignKey("task.id"), index=True)
    left_video_id: Mapped[int] = mapped_column(ForeignKey("video.id"), index=True)
    right_video_id: Mapped[int] = mapped_column(ForeignKey("video.id"), index=True)
    left_token: Mapped[str] = mapped_column(String(64), unique=True)
    right_token: Mapped[str] = mapped_column(String(64), unique=True)
    repeat_of_id: Mapped[Optional[int]] = mapped_column(ForeignKey("assignment.id"), nullable=True, index=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    expires_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    # the length both videos are served at when one is padded or trimmed to it (None: each as stored)
    frames: Mapped[Optional[int]] = mapped_column(Integer, nullable=True)
    # when the annotator's browser first asked for each video (a crowd completion needs both loaded)
    left_fetched_at: Mapped[Optional[datetime]] = mapped_column(DateTime(timezone=True), nullable=True)
    right_fetched_at: Mapped[Optional[datetime]] = mapped_column(DateTime(timezone=True), nullable=True)

    left_video: Mapped[Video] = relationship(foreign_keys=[left_video_id])
    right_video: Mapped[Video] = relationship(foreign_keys=[right_video_id])
    task: Mapped[Task] = relationship()
    judgment: Mapped[Optional["Judgment"]] = relationship(back_populates="assignment", uselist=False)


class Judgment(Base):
    """An annotator's answer to one assignment (unique per assignment: resubmits are idempotent)."""

    __tablename__ = "judgment"
    # (study_id, id): a study's first and last judgment id are one index probe each (repeats, the scheduler's
    # history), on PostgreSQL as on SQLite, whose one-column index holds the rowid (= id) anyway.
    __table_args__ = (Index("ix_judgment_study_id", "study_id", "id"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    assignment_id: Mapped[int] = mapped_column(ForeignKey("assignment.id"), unique=True)
    study_id: Mapped[int] = mapped_column(ForeignKey("study.id"))
    annotator_id: Mapped[int] = mapped_column(ForeignKey("annotator.id"), index=True)
    outcome: Mapped[str] = mapped_column(String(8))  # left | right | tie | both_bad (counted as a tie)
    left_level: Mapped[Optional[int]] = mapped_column(Integer, nullable=True)
    right_level: Mapped[Optional[int]] = mapped_column(Integer, nullable=True)
    left_watched_ms: Mapped[Optional[int]] = mapped_column(Integer, nullable=True)
    right_watched_ms: Mapped[Optional[int]] = mapped_column(Integer, nullable=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow, index=True)
    criteria: Mapped[Optional[dict[str, Any]]] = mapped_column(JSON, nullable=True)  # question -> left|right|same
    reason: Mapped[Optional[str]] = mapped_column(Text, nullable=True)

    assignment: Mapped[Assignment] = relationship(back_populates="judgment")


class GoldPair(Base):
    """An admin-marked pair with a known answer, to measure each annotator's accuracy."""

    __tablename__ = "gold_pair"
    __table_args__ = (UniqueConstraint("video_a_id", "video_b_id", name="uq_gold_pair"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    video_a_id: Mapped[int] = mapped_column(ForeignKey("video.id"), index=True)
    video_b_id: Mapped[int] = mapped_column(ForeignKey("video.id"), index=True)
    expected: Mapped[str] = mapped_column(String(8))  # a | b | tie
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class Job(Base):
    """Persisted background work (rollouts), run by `evalapp worker`; survives restarts."""

    __tablename__ = "job"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    kind: Mapped[str] = mapped_column(String(20), default="rollout")
    params: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)
    status: Mapped[str] = mapped_column(String(20), default="queued", index=True)  # queued|running|done|failed|cancelled
    done: Mapped[int] = mapped_column(Integer, default=0)
    total: Mapped[int] = mapped_column(Integer, default=0)
    error: Mapped[str] = mapped_column(Text, default="")
    cancel_requested: Mapped[bool] = mapped_column(Boolean, default=False)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    started_at: Mapped[Optional[datetime]] = mapped_column(DateTime(timezone=True), nullable=True)
    finished_at: Mapped[Optional[datetime]] = mapped_column(DateTime(timezone=True), nullable=True)
    heartbeat_at: Mapped[Optional[datetime]] = mapped_column(DateTime(timezone=True), nullable=True)
