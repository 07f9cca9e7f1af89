"""Build tasks that rest on the world's special rules: build_obsidian (water meets a lava source)
and build_snow_golems (a carved pumpkin on two stacked snow blocks). The other build tasks live in
tasks/build.py."""
from __future__ import annotations

from typing import TYPE_CHECKING

from .base import Precondition, Scorer, Task, register

if TYPE_CHECKING:
    from ..env import SimEnv


class BuildObsidianScorer(Scorer):
    """0 just run away; 1 poured water or lava (``empty_bucket:<liquid>``); 2 poured both; 3 the two
    met so that obsidian formed (``form_block:obsidian``, after the player poured both).
    Success (paper): pour a water bucket and a lava bucket so that they fuse into obsidian = level 3."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        poured = self.state.setdefault("poured", set())
        for e in events:
            if e.startswith("empty_bucket:"):
                poured.add(e.split(":", 1)[1])
                self.reach(2 if {"water", "lava"} <= poured else 1)
            elif e == "form_block:obsidian" and {"water", "lava"} <= poured:
                self.reach(3)
                self.success = True


@register
class BuildObsidian(Task):
    id = "build_obsidian"
    precondition = Precondition(biome="plains", mainhand=("water_bucket", 1),
                                hotbar=[("water_bucket", 1), ("lava_bucket", 1), ("lava_bucket", 1)])
    scorer = BuildObsidianScorer


class BuildSnowGolemsScorer(Scorer):
    """0 placed no block; 1 placed snow blocks or carved pumpkins (``place_block:snow_block`` /
    ``place_block:carved_pumpkin``); 2 placed both kinds; 3 built a snow golem
    (``summon:snow_golem``: the engine's rule turns a carved pumpkin set on two stacked snow blocks
    into one). Success (paper): 2 snow blocks then 1 carved pumpkin, in that order, and the golem
    appears = level 3 (the summon only happens when the pumpkin is placed last, on the two snow
    blocks)."""

    KINDS = ("snow_block", "carved_pumpkin")

    def update(self, env: SimEnv, events: list[str]) -> None:
        placed = self.state.setdefault("placed", set())
        for e in events:
            ev, _, what = e.partition(":")
            if ev == "place_block" and what in self.KINDS:
                placed.add(what)
                self.reach(2 if len(placed) == 2 else 1)
            elif e == "summon:snow_golem" and len(placed) == 2:
                self.reach(3)
                self.success = True


@register
class BuildSnowGolems(Task):
    id = "build_snow_golems"
    precondition = Precondition(biome="plains", mainhand=("snow_block", 64),
                                hotbar=[("snow_block", 64), ("carved_pumpkin", 64), ("carved_pumpkin", 64)])
    scorer = BuildSnowGolemsScorer
