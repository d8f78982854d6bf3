# The 1 m x 2 m water column of Koshizuka & Oka (1996) in a 4 m tank (the set-up of the widely used
# Python SPH framework's dam_break_2d example), at dx = 0.01 m (20,000 fluid particles) to t = 0.75 s:
# the speed comparison of the README.  Front compared with Martin & Moyce (1952) n^2 = 2 (a = 1 m).
name: dam_break_column_1x2m
description: 1 m x 2 m column in a 4 m tank (speed comparison case)
preset: default
gravity_mps2: 9.81
tank: {length_m: 4.0, height_m: 4.0, open_top: true}
water:
  density_kgm3: 1000.0
  blocks:
    - {x_min_m: 0.0, x_max_m: 1.0, y_min_m: 0.0, y_max_m: 2.0}
resolution: {dx_m: 0.01}
time: {t_end_s: 0.75, output_interval_s: 0.005}
probes:
  - {name: front, kind: front}
experiments:
  - {probe: front, dataset: martin_moyce_1952_front_n2sq2_table2.csv, time_column: T_front, value_column: Z,
     length_scale_m: 1.0, time_scaling: "t*sqrt(2g/L)", value_scaling: "x/L", label: "Martin & Moyce (1952), Table 2", length_symbol: a}
output: {snapshot_interval_s: null}
