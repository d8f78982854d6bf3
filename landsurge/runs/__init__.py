"""A run in time: the tank simulation (``simulation``), the valley run coupled to the slide every step
(``valley_simulation``, ``coupling``), and what is read from the particles while it runs: the free surface,
gauges and run-up (``surface``, ``wave_records``) and the live view (``live``).

Floor 2: imports ``scenes`` and the ground floor."""
