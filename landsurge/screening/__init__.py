"""The empirical impulse-wave screening (Heller et al. 2009; Evers et al. 2019): the manual's equations as pure
functions and their adapter from a scene (``equations``).

Floor 2: imports ``scenes`` and the ground floor."""
