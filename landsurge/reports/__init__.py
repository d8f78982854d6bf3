"""What a run's files become for a reader, built from the result files alone: the page layout (``pages``), the
case report (``case``, its figures ``case_figures``, screening pages ``screening_pages`` and provenance page
``provenance``), the batch report (``batch_report``), the particle panels (``panels``) and animation
(``animation``), the probe plots against experiments (``probe_plots``, ``plots``) and the slide's figures
(``landslide_plots``).

Floor 3: imports ``runs``, ``screening``, ``scenes`` and the ground floor."""
