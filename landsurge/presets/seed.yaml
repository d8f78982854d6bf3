# The set-up of Miao, Long, Miao & Qin, "Interactive Simulation of Realistic Fluid Movement Based on
# SPH Method": quadratic kernel, h = 1.4 d0, staggered lattice, Lennard-Jones repulsive walls,
# predictor-corrector, laminar viscosity nu0 = 1e-6 m^2/s, Shepard density correction with the
# free-surface density reset, XSPH.  With d0 = 0.03 m it gives the paper's 1,580 fluid particles.
kernel: {name: quadratic, h_over_dx: 1.4}
lattice: staggered
viscosity: {name: laminar, alpha: 0.0, nu_m2s: 1.0e-6}
eos: {gamma: 7.0, sound_speed_rule: paper, sound_speed_coefficient: 200.0}
walls: {name: lennard_jones, lj_strength_coefficient: 5.0, lj_p1: 12.0, lj_p2: 4.0}
density_diffusion: {name: none, delta: 0.1}
density_reinit: {name: shepard, every_steps: 30}
xsph: {epsilon: 0.5}
free_surface: {threshold: 1.5, reset_density: true}
integrator: {name: predictor_corrector, cfl: 0.2}
