# landsurge default solver preset: the combination that best matches the dam-break experiments
# (see docs/validation.md).  Every entry can be overridden in a scene's `solver:` block or with
# `--set solver.<key>=<value>`.
kernel: {name: wendland_c2, h_over_dx: 2.0}
lattice: square
viscosity: {name: artificial, alpha: 0.01, nu_m2s: 1.0e-6}
# c0 = sqrt(1000 g H), 2.24 times the paper's sqrt(200 g H): a dam-break front reaches 2 sqrt(gH), and with
# the paper's c0 its wall impact compresses the water by 5-8 % (water hammer, d rho/rho ~ v/c0); with
# sqrt(800 g H) the late plunging impacts still reach 3.2 %, with sqrt(1000 g H) 2.7 % (docs/method.md).
eos: {gamma: 7.0, sound_speed_rule: paper, sound_speed_coefficient: 1000.0}
# no-slip walls with the fluid-wall viscous terms scaled by 0.25 (DualSPHysics' ViscoBoundFactor): full
# artificial-viscosity friction slows the Zhou front too much (P1 onset 2.70-3.0), free slip makes the
# Martin & Moyce front run 11 % ahead; 0.25 meets both (docs/method.md).
walls: {name: adami, pressure_clamp: true, slip: no_slip, viscosity_factor: 0.25}
# delta-SPH with renormalized density gradients (Antuono et al. 2010): the diffusion vanishes for any linear
# density, also where the free surface cuts the kernel, so still water stays still for 60 s and more; the
# Fourtakas term lifts a still tank's centroid by 0.05 mm/s at H/dx = 10 (docs/accuracy.md, Stability at the extremes).
density_diffusion: {name: antuono, delta: 0.1}
density_reinit: {name: none, every_steps: 30}
xsph: {epsilon: 0.0}
free_surface: {threshold: 1.5, reset_density: false}
integrator: {name: symplectic, cfl: 0.2}
