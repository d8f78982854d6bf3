# Laboratory rigid wedge after Heinrich (1992): a triangular section with a horizontal top face 0.5 m long
# and a vertical face 0.5 m high (so its base on the 45 degree slope is 0.707 m long and its apex, the right
# angle, is 0.354 m above the base's midpoint), density 2,000 kg/m^3, sliding down a 45 degree slope into
# 1 m of water, starting with its top face at the still-water level.  The flume here is 5 m long and ends
# in a 30 degree beach, so the run-up of the wave is measured too; gauges along the flume.
# The slope meets the bed with a 1.5 m fillet: a soil wedge 0.354 m thick follows bends of at least 4 thicknesses.
name: wedge_slide
description: Heinrich (1992) wedge, 45 degree slope, 1 m of water
preset: default
gravity_mps2: 9.81
valley:
  profile_m: [[0.0, 1.6], [1.6, 0.0], [5.0, 0.0], [7.0, 1.4]]
  water_level_m: 1.0
  corner_radius_m: 1.5
slide:
  kind: rigid
  mode: computed-coupled
  shape: wedge
  length_m: 0.70711          # 0.5 m * sqrt(2): the hypotenuse lies on the slope
  thickness_m: 0.35355       # apex (the right angle) 0.5/sqrt(2) above the base
  apex_fraction: 0.5
  density_kgm3: 2000.0
  friction_angle_deg: 0.0    # the wedge ran on rollers
  drag_coefficient: 1.0
  added_mass_coefficient: 1.0
  start_s_m: 0.84853         # rear of the base on the slope at z = 1.0 m: the top face at the water level
solver:
  eos: {sound_speed_coefficient: 200.0}   # the paper's c0 = sqrt(200 g H): slide speeds stay below 0.1 c0
resolution: {dx_m: 0.025}
time: {t_end_s: 1.5, output_interval_s: 0.01}
gauges:
  - {name: G1, x_m: 2.0}
  - {name: G2, x_m: 2.5}
  - {name: G3, x_m: 3.0}
  - {name: G4, x_m: 4.0}
output: {snapshot_times_s: [0.25, 0.5, 1.0, 1.5]}
