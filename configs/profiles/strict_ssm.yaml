# Held-out SSM commissioning: stricter than the training default (faster assumed approach,
# slower reaction and stop, larger intrusion and slowing margins).
ssm:
  v_human: 2.0
  t_reaction: 0.15
  t_stop: 0.3
  c_intrusion: 0.15
  slow_margin: 0.5
