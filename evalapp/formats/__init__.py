"""File formats: MineStudio recordings in (v1, v2) and out (v2), trajectories, the info codec, the import folder
walk, and the escaping of exported text. No SQL: callers pass the store's rows in."""
