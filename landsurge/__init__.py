"""landsurge: landslide-generated impulse waves with a 2D weakly-compressible SPH solver."""

__version__ = "0.1.0"
