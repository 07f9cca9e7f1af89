"""A person plays the embedded world on /play: the episode (``session``), the episodes of one server process
(``registry``) and the page's input turned into MineRL actions (``input``)."""
