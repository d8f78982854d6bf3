# Martin & Moyce (1952) collapse of a water column of width a and height 2a (n^2 = 2), a = 2.25 in
# (0.05715 m), in a tank 4a long (the Koshizuka & Oka 1996 set-up).  Probe: the surge front along
# the bed from the left wall, compared with Martin & Moyce's Table 2 (T = t sqrt(2g/a), Z = x/a).
name: dam_break_martin_moyce
description: Martin & Moyce (1952) column collapse, n^2 = 2, front position
preset: default
gravity_mps2: 9.81
tank: {length_m: 0.2286, height_m: 0.2286, open_top: true}
water:
  density_kgm3: 1000.0
  blocks:
    - {x_min_m: 0.0, x_max_m: 0.05715, y_min_m: 0.0, y_max_m: 0.1143}
resolution: {dx_m: 0.0028575}   # 2a/dx = 40
time: {t_end_s: 0.18, output_interval_s: 0.0005}
probes:
  - {name: front, kind: front}
experiments:
  - {probe: front, dataset: martin_moyce_1952_front_n2sq2_table2.csv, time_column: T_front, value_column: Z,
     length_scale_m: 0.05715, time_scaling: "t*sqrt(2g/L)", value_scaling: "x/L", label: "Martin & Moyce (1952), Table 2", length_symbol: a}
  - {probe: front, dataset: koshizuka_oka_1996_front.csv, time_column: T, value_column: Z, where: {kind: experiment},
     length_scale_m: 0.05715, time_scaling: "t*sqrt(2g/L)", value_scaling: "x/L", label: "Koshizuka & Oka (1996)", length_symbol: a}
output: {snapshot_interval_s: 0.02}
