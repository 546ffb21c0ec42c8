# The robust policy: one policy trained across operators and SSM commissionings (docs/experiments.md).
# Every episode draws the keys below from their ranges (randomize.KEY: {min, max}); the
# observation carries S_p and the slowing distance, so the policy sees the SSM in force. The
# held-out profiles of configs/profiles/ are never used in training: their values fall inside
# these ranges but their combinations are not the training distribution's.
#   hrc_train --config configs/train_robust.yaml --envs 8 --out runs/robust   (6M PPO steps)
randomize:
  ssm.v_human: {min: 1.0, max: 2.6}
  ssm.slow_margin: {min: 0.25, max: 0.6}
  ssm.t_reaction: {min: 0.08, max: 0.2}
  ssm.t_stop: {min: 0.2, max: 0.35}
  ssm.c_intrusion: {min: 0.05, max: 0.2}
  human.walk_speed.min: {min: 0.5, max: 1.4}
  human.walk_speed.max: {min: 1.4, max: 2.0}
  human.pick_s.min: {min: 1.5, max: 4.0}
  human.pick_s.max: {min: 4.0, max: 10.0}
  human.load_s.min: {min: 3.0, max: 8.0}
  human.load_s.max: {min: 8.0, max: 20.0}
  human.close_lid_s.min: {min: 2.0, max: 8.0}
  human.close_lid_s.max: {min: 8.0, max: 18.0}
  human.place_box_s.min: {min: 1.5, max: 5.0}
  human.place_box_s.max: {min: 5.0, max: 11.0}
  human.desk_s.min: {min: 2.0, max: 15.0}
  human.desk_s.max: {min: 15.0, max: 60.0}
  human.weight_restock.min: {min: 0.5, max: 2.0}
  human.weight_restock.max: {min: 2.0, max: 6.0}
  human.weight_close_lid.min: {min: 1.0, max: 3.0}
  human.weight_close_lid.max: {min: 3.0, max: 7.0}
  human.weight_bring_box.min: {min: 1.0, max: 3.0}
  human.weight_bring_box.max: {min: 3.0, max: 7.0}
  human.weight_desk.min: {min: 0.03, max: 0.5}
  human.weight_desk.max: {min: 0.5, max: 2.0}
  human.low_feeder_level: {min: 2, max: 9}
  human.low_feeder_boost: {min: 1.5, max: 5.0}
learner:
  imitation_rounds: 8
  learning_rate: 0.0001
  anneal_lr: true
  total_steps: 6000000
