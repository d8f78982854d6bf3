"""What a run's files become for a reader, built from the result files alone: the page layout (``pages``), the
case report (``case``), the batch report (``batch_report``), the particle panels (``panels``) and animation
(``animation``), the probe plots against experiments (``probe_plots``, ``plots``) and the slide's figures
(``landslide_plots``).

Floor 3: imports ``runs``, ``screening``, ``scenes`` and the ground floor."""
