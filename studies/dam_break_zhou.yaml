# Dam break of Zhou, De Kat & Buchner (1999), the set-up of Miao et al.; right-wall pressures of
# Buchner (2002).  Tank 3.22 m (5.366 H) long, water column 1.2 m (2H) long and 0.6 m (H) high at the
# left wall, released at t = 0.  Probes: right-wall pressure at the sensor centres P1 (y = 0.160 m)
# and P2 (y = 0.584 m), and the water front along the bed measured from the left wall.
name: dam_break_zhou
description: Zhou et al. (1999) dam break, Buchner (2002) wall pressures
preset: default
gravity_mps2: 9.81
tank: {length_m: 3.22, height_m: 1.8, open_top: true}
water:
  density_kgm3: 1000.0
  blocks:
    - {x_min_m: 0.0, x_max_m: 1.2, y_min_m: 0.0, y_max_m: 0.6}
resolution: {dx_m: 0.015}   # H/dx = 40
time: {t_end_s: 1.6, output_interval_s: 0.002}
probes:
  - {name: P1, kind: pressure, x_m: 3.22, y_m: 0.160}
  - {name: P2, kind: pressure, x_m: 3.22, y_m: 0.584}
  - {name: front, kind: front}
experiments:
  - {probe: P1, dataset: buchner_2002_pressure_P1.csv, time_column: t_sqrt_g_over_H,
     value_column: p_over_rho_g_H, length_scale_m: 0.6, time_scaling: "t*sqrt(g/L)",
     value_scaling: "p/(rho*g*L)", label: "Buchner (2002)", length_symbol: H}
  - {probe: P2, dataset: buchner_2002_pressure_P2.csv, time_column: t_sqrt_g_over_H,
     value_column: p_over_rho_g_H, length_scale_m: 0.6, time_scaling: "t*sqrt(g/L)",
     value_scaling: "p/(rho*g*L)", label: "Buchner (2002)", length_symbol: H}
output: {snapshot_interval_s: 0.1}
