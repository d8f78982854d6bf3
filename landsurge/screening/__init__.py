"""The empirical impulse-wave screening (Heller et al. 2009; Evers et al. 2019): the manual's equations as pure
functions (``equations``), their adapter from a valley scene (``adapter``) and the screening as text (``text``).

Floor 2: imports ``scenes`` and the ground floor."""
