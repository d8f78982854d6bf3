# Reservoir landslide after Miao et al., section 4 (their river cross-section is not published).
# The profile and slide are designed so that the slide's own equation of motion (computed-empirical, the
# paper's method: resistance 1/2 m dv/dt = added mass C_m 0.5, drag 1/2 c_d rho v^2 S) reproduces the
# paper's timeline: uniform acceleration on the dry bank (20 degrees, friction angle 12 degrees) until the
# front meets the water at t = 4 s; under water the bank steepens to 45 degrees 8 m below the level, so the
# acceleration dips at entry and then rises, peaking near t = 10 s; the slide reaches the riverbed 50 m
# down and decelerates on a 40 m wide bed.  The far bank rises at 22 degrees to z = 100 m, 50 m above the still
# water: high enough for this slide's own wave.  How high is enough: above the largest run-up, with a margin;
# before a run landsurge warns when the crest is under 2.5 times the screening's run-up estimate (here 16.9 m,
# so 42 m), and a run whose water reaches the top of the modelled bank reports its run-up as a lower bound
# (runup_status: overtopped).  With the bank's former crest at 72 m (22 m above the water) the wave went over it.
# Particle spacing 1 m (the paper's), time step from the CFL condition.  README "Landslides" compares every
# figure with the paper's.
name: reservoir_landslide
description: Miao et al. sec. 4 reservoir landslide (designed profile), soil slide, empirical motion
preset: default
gravity_mps2: 9.81
valley:
  profile_m: [[0.0, 72.0], [82.42, 42.0], [124.42, 0.0], [164.42, 0.0], [411.93, 100.0]]
  water_level_m: 50.0
  corner_radius_m: 40.0     # a soil slide 10 m thick follows bends of at least 4 thicknesses
slide:
  kind: soil
  mode: computed-empirical
  shape: rectangle
  length_m: 40.0
  thickness_m: 10.0
  density_kgm3: 2600.0
  friction_angle_deg: 12.0
  drag_coefficient: 1.0
  added_mass_coefficient: 0.5
  start_s_m: 13.16          # its front reaches the water at t = 4 s on the dry bank
  slices: 40
solver:
  eos: {sound_speed_coefficient: 200.0}   # the paper's c0 = sqrt(200 g H) = 313 m/s, 18 times the slide's speed
resolution: {dx_m: 1.0}
# The run ends when its answer is known (the slide at rest, the run-up past its peak, the waves' energy
# under a quarter of its peak), at the latest at t_end_s; at t = 25 s, where runs used to end, the run-up had not
# peaked.
time: {t_end_s: 60.0, output_interval_s: 0.05, stop: answer_known}
gauges:
  - {name: G1, x_m: 110.0}
  - {name: G2, x_m: 170.0}
  - {name: G3, x_m: 230.0}
  - {name: G4, x_m: 260.0}
output: {snapshot_times_s: [4.0, 8.0, 10.0, 12.0, 14.2, 18.0, 25.0]}
