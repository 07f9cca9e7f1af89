"""Research experiments on the GROOT model (not the product): ``levers`` (how much the goal is used, under the
levers against posterior collapse) and ``goal_probe`` (does a goal carry its task). Run them with ``groot levers``
and ``groot goal-probe``."""
