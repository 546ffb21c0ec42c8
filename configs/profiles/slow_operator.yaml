# Held-out operator profile: walks slowly and takes long over every task.
human:
  walk_speed: {min: 0.6, max: 0.9}
  pick_s: {min: 5.0, max: 9.0}
  load_s: {min: 10.0, max: 18.0}
  close_lid_s: {min: 6.0, max: 11.0}
  place_box_s: {min: 3.0, max: 6.0}
