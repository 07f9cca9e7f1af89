"""Survive tasks: hunt_animals, combat_enemies, use_shield, plant_wheats, sleep_on_the_bed.

Levels are 0-based indices into each task's rubric ladder (evalapp/tasks/skillforge.json); the
scorers read the events interact.py and env.py emit (``hurt_entity:``, ``kill_entity:``,
``block_damage:``, ``till_block:``, ``place_block:``, ``sleep``, ``skip_night``).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from .base import MobSpawn, Precondition, Scorer, Task, register

if TYPE_CHECKING:
    from ..env import SimEnv

FARM_ANIMALS = ("sheep", "cow")


class HurtKillScorer(Scorer):
    """0 ignore them; 1 hurt one of ``kinds`` (``hurt_entity:<kind>``); 2 killed one
    (``kill_entity:<kind>``). Success = level 2."""

    kinds: tuple = ()

    def update(self, env: SimEnv, events: list[str]) -> None:
        for e in events:
            ev, _, kind = e.partition(":")
            if kind in self.kinds:
                if ev == "hurt_entity":
                    self.reach(1)
                elif ev == "kill_entity":
                    self.reach(2)
                    self.success = True


class HuntAnimalsScorer(HurtKillScorer):
    kinds = FARM_ANIMALS


class CombatEnemiesScorer(HurtKillScorer):
    kinds = ("spider",)


@register
class HuntAnimals(Task):
    id = "hunt_animals"
    precondition = Precondition(biome="plains", mainhand=("iron_sword", 1),
                                mobs=[MobSpawn("sheep", 5), MobSpawn("cow", 5)])
    scorer = HuntAnimalsScorer


@register
class CombatEnemies(Task):
    id = "combat_enemies"
    precondition = Precondition(biome="plains", mainhand=("diamond_sword", 1), armor="diamond",
                                mobs=[MobSpawn("spider", 3, "front")])
    scorer = CombatEnemiesScorer


class UseShieldScorer(Scorer):
    """0 ignore the zombies; 1 the raised shield stopped a zombie's hit (``block_damage:zombie``).
    Success = level 1. ``state["blocked"]`` counts the blocked hits, ``state["hits_taken"]`` the
    zombie hits that got through."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        st = self.state
        for e in events:
            if e == "block_damage:zombie":
                st["blocked"] = st.get("blocked", 0) + 1
                self.reach(1)
                self.success = True
            elif e == "damage_taken:zombie":
                st["hits_taken"] = st.get("hits_taken", 0) + 1


@register
class UseShield(Task):
    id = "use_shield"
    precondition = Precondition(biome="plains", mainhand=("shield", 1), armor="diamond",
                                mobs=[MobSpawn("zombie", 3, "front")])
    scorer = UseShieldScorer


class PlantWheatsScorer(Scorer):
    """0 just run away; 1 tilled the land with the hoe (``till_block:*``); 2 planted wheat seeds on
    farmland (``place_block:wheat``; seeds only go on farmland). Success = level 2."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        for e in events:
            if e.startswith("till_block:"):
                self.reach(1)
            elif e == "place_block:wheat":
                self.reach(2)
                self.success = True


@register
class PlantWheats(Task):
    id = "plant_wheats"
    precondition = Precondition(biome="plains", mainhand=("iron_hoe", 1), offhand=("wheat_seeds", 64))
    scorer = PlantWheatsScorer


class SleepScorer(Scorer):
    """0 just run away; 1 placed the bed (``place_block:white_bed``); 2 lay down in it (``sleep``).
    Success (paper): placed the bed and spent the night in it, i.e. slept until the night was
    skipped (``skip_night``)."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        st = self.state
        for e in events:
            if e == "place_block:white_bed":
                st["placed"] = True
                self.reach(1)
            elif e == "sleep" and st.get("placed"):
                self.reach(2)
            elif e == "skip_night" and st.get("placed"):
                self.reach(2)
                self.success = True


@register
class SleepOnTheBed(Task):
    id = "sleep_on_the_bed"
    # A bed only works at night, so the episode starts just after dusk (tick 13000 of the day).
    precondition = Precondition(biome="plains", mainhand=("white_bed", 1), time=13000)
    scorer = SleepScorer
