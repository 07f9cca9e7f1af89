"""Research measurements of the arena's own worlds and agents: does an agent follow its reference video
(``evaluate``, its figures in ``evaluate_plots``), GROOT's training episodes (``dataset``), a checkpoint's held-out
BC loss and shipping it (``weights_eval``), and the start probe (``start_probe``)."""
