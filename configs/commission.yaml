# Commissioning the speed-dependent SSM (docs/ssm.md). Applied over the embedded defaults:
#   build/hrc_commission --config configs/commission.yaml --csv configs/stopping/default.csv
# measures the stopping table with these masses; the same file then runs the cell under
# ssm.model=iso15066_speed with that table (in dynamic mode the masses are simulated).
process:
  piece_mass: 0.05          # kg, one component
  box_mass: 0.6             # kg, a small box with its components
  crate_mass: 4.0           # kg, a crate of boxes
ssm:
  model: iso15066_speed
  stopping_table: configs/stopping/default.csv
