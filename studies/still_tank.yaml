# Still water: a tank 2 m long with 1 m of water at rest for 3 s.  The hydrostatic start must stay
# still: bottom-centre pressure rho g H, speeds below 0.01 sqrt(gH), no particle through a wall.
name: still_tank
description: Hydrostatic tank at rest (2 m long, 1 m deep, 3 s)
preset: default
gravity_mps2: 9.81
tank: {length_m: 2.0, height_m: 1.5, open_top: true}
water:
  density_kgm3: 1000.0
  blocks:
    - {x_min_m: 0.0, x_max_m: 2.0, y_min_m: 0.0, y_max_m: 1.0}
resolution: {dx_m: 0.025}   # H/dx = 40
time: {t_end_s: 3.0, output_interval_s: 0.01}
probes:
  - {name: bottom, kind: pressure, x_m: 1.0, y_m: 0.0}
  - {name: surface, kind: elevation, x_m: 1.0}
output: {snapshot_interval_s: 1.0}
