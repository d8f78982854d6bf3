"""What a user describes: the scene schema (``schema``), reading a scene (``loading``), its geometric checks
(``checks``) and memory check (``limits``), the fidelity presets and target errors (``fidelity``), the particle
builders of tanks and valleys (``tank``, ``valley``, ``initial_wave``), the scene's slide as landslide objects
(``slide``), the packaged experimental records a scene is compared with (``validation_data``) and how fields
read as text (``fields``).

Floor 1: imports only ``sph``, ``landslide`` and ``output``."""
