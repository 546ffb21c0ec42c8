# Held-out operator profile (never used in training): a fast walker who restocks early and
# spends little time at the desk.
human:
  walk_speed: {min: 1.5, max: 1.9}
  load_s: {min: 4.0, max: 7.0}
  desk_s: {min: 5.0, max: 15.0}
  weight_restock: {min: 3.0, max: 5.0}
  low_feeder_level: 8
  low_feeder_boost: 4.0
