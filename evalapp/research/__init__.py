"""Research measurements of the arena's own worlds and agents (the start probe; evaluate-agents lives in
evalapp/rollout/evaluate.py for now)."""
