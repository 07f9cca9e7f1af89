"""Tool tasks: use_bow, set_fires, lead_animals, carve_pumpkins, use_trident.

Each scorer reads the step's events (see interact.py for their names) and, where an event does not
say enough (the trident's charge), the player's privileged state; ``level`` is the highest rung of
the task's rubric ladder in evalapp/tasks/skillforge.json reached so far.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from .base import MobSpawn, Precondition, Scorer, Task, register

if TYPE_CHECKING:
    from ..env import SimEnv

FULL_CHARGE_TICKS = 20            # bow and trident: 1 s of drawing is a full charge (Minecraft)


# ---------------------------------------------------------------------------------------- use_bow
class UseBowScorer(Scorer):
    """0 just run; 1 shot an arrow (``shoot_arrow:<power>``); 2 shot one at full power (1.00 = drawn
    for a full second). Success (paper): an arrow fired after charging to the maximum = level 2."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        for e in events:
            if e.startswith("shoot_arrow:"):
                self.reach(1)
                if float(e.split(":", 1)[1]) >= 1.0:
                    self.reach(2)
                    self.success = True


@register
class UseBow(Task):
    id = "use_bow"
    precondition = Precondition(biome="plains", mainhand=("bow", 1), inventory=[("arrow", 64)])
    scorer = UseBowScorer


# -------------------------------------------------------------------------------------- set_fires
WILD_TREES = 3                    # trees (log or leaf blocks) set alight by the player ...
WILD_BURNT = 4                    # ... and blocks the fire has consumed: "go wild with the fire"
TREE_SUFFIXES = ("_log", "_leaves")


class SetFiresScorer(Scorer):
    """0 attack the tree (or nothing); 1 started a fire with the flint and steel (``place_block:fire``);
    2 went wild: set ``WILD_TREES`` log or leaf blocks alight (``ignite:<block>``; "set fires on the
    trees") and the fire has burnt ``WILD_BURNT`` blocks (``burn_block:*``). Success = level 2.
    (Lighting the grass at random does not count as going wild.)"""

    def update(self, env: SimEnv, events: list[str]) -> None:
        st = self.state
        for e in events:
            if e == "place_block:fire":
                self.reach(1)
            elif e.startswith("ignite:") and e.endswith(TREE_SUFFIXES):
                st["trees"] = st.get("trees", 0) + 1
            elif e.startswith("burn_block:"):
                st["burnt"] = st.get("burnt", 0) + 1
        if self.level >= 1 and st.get("trees", 0) >= WILD_TREES and st.get("burnt", 0) >= WILD_BURNT:
            self.reach(2)
            self.success = True


@register
class SetFires(Task):
    id = "set_fires"
    precondition = Precondition(biome="forest", mainhand=("flint_and_steel", 1))
    scorer = SetFiresScorer


# ---------------------------------------------------------------------------------- lead_animals
class LeadAnimalsScorer(Scorer):
    """0 ignore the animals; 1 tied an animal to a lead (``lead_entity:*``). Success (paper): at least
    one animal tethered = level 1."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        if any(e.startswith("lead_entity:") for e in events):
            self.reach(1)
            self.success = True


@register
class LeadAnimals(Task):
    id = "lead_animals"
    precondition = Precondition(biome="plains", mainhand=("lead", 64),
                                mobs=[MobSpawn("sheep", 5), MobSpawn("cow", 5)])
    scorer = LeadAnimalsScorer


# -------------------------------------------------------------------------------- carve_pumpkins
class CarvePumpkinsScorer(Scorer):
    """0 just run; 1 placed a pumpkin (``place_block:pumpkin``); 2 carved one with the shears
    (``carve_block:pumpkin``); 3 got a carved pumpkin: broke it and picked it up
    (``pickup:carved_pumpkin``, after a carving). Success = level 3."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        for e in events:
            if e == "place_block:pumpkin":
                self.reach(1)
            elif e == "carve_block:pumpkin":
                self.reach(2)
                self.state["carved"] = True
            elif e == "pickup:carved_pumpkin" and self.state.get("carved"):
                self.reach(3)
                self.success = True


@register
class CarvePumpkins(Task):
    id = "carve_pumpkins"
    # "a stack of pumpkins in the inventory": in the hotbar (slot 2), the part of the inventory
    # that can be used without opening the inventory screen
    precondition = Precondition(biome="plains", mainhand=("shears", 1), hotbar=[("pumpkin", 64)])
    scorer = CarvePumpkinsScorer


# ------------------------------------------------------------------------------------ use_trident
class UseTridentScorer(Scorer):
    """0 just run; 1 broke a block with the trident in the main hand (``mine_block:*``); 2 riptide
    launch (``riptide:<level>``) = quick movement; 3 a fully charged launch or throw (the trident
    held drawn ``FULL_CHARGE_TICKS`` before release, read from the player's use counter the step
    before the release, or ``throw_trident:1.00``). Success = level 3."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        p = env.player
        held = p.inventory.mainhand
        drawn = self.state.get("drawn", 0)
        for e in events:
            if e.startswith("mine_block:") and held is not None and held.item == "trident":
                self.reach(1)
            elif e.startswith("riptide:"):
                self.reach(2)
                if drawn >= FULL_CHARGE_TICKS:
                    self.reach(3)
                    self.success = True
            elif e.startswith("throw_trident:"):
                if float(e.split(":", 1)[1]) >= 1.0:
                    self.reach(3)
                    self.success = True
        self.state["drawn"] = p.use_ticks if p.using == "trident" else 0


@register
class UseTrident(Task):
    id = "use_trident"
    precondition = Precondition(biome="plains", mainhand=("trident", 1, {"riptide": 3}), rain=True)
    scorer = UseTridentScorer
