# Held-out operator profile: almost no desk work, so the human is at the bench nearly all the
# time, with short tasks.
human:
  desk_s: {min: 3.0, max: 6.0}
  weight_desk: {min: 0.05, max: 0.2}
  pick_s: {min: 2.0, max: 3.0}
  close_lid_s: {min: 2.5, max: 4.0}
