# Held-out combination: a fast operator under the strictest walking-speed assumption of
# ISO 13855 (2.4 m/s) with a wider slowing margin.
human:
  walk_speed: {min: 1.4, max: 1.8}
ssm:
  v_human: 2.4
  slow_margin: 0.5
