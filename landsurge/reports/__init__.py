"""What a run's files become for a reader: the PDF case and batch reports and their page helpers (``report``),
the probe plots against experiments (``probe_plots``, ``plots``) and the slide's figures and animation
(``landslide_plots``).  Reports are built from the result files alone.

Floor 3: imports ``runs``, ``screening``, ``scenes`` and the ground floor."""
