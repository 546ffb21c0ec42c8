env:
  physics: kinematic
  cell: configs/cells/kitting.yaml
  mjcf: ""
  control_dt: 0.02
  time_limit_min: 60
  max_wait_s: 15
  terminate_on_halt: false
  skip_free_ticks: true
process:
  box_capacity: 6
  crate_capacity: 4
  feeder_capacity: 12
  feeder_initial: 12
  order_crates_a: 2
  order_crates_b: 2
  piece_mass: 0
  box_mass: 0
  crate_mass: 0
robot:
  rail_vmax: 1
  rail_amax: 1.5
  joint_vmax: 1.6
  joint_amax: 3
  approach_height: 0.18
  grasp_s: 0.4
  release_s: 0.3
  tool_lock_s: 1
human:
  walk_speed:
    min: 1
    max: 1.4
  pick_s:
    min: 3
    max: 6
  load_s:
    min: 6
    max: 12
  close_lid_s:
    min: 4
    max: 8
  place_box_s:
    min: 2
    max: 4
  desk_s:
    min: 15
    max: 45
  weight_restock:
    min: 1
    max: 2
  weight_close_lid:
    min: 2
    max: 4
  weight_bring_box:
    min: 2
    max: 4
  weight_desk:
    min: 0.5
    max: 1.5
  source: fsm
  trace: ""
  low_feeder_level: 4
  low_feeder_boost: 3
ssm:
  model: iso15066
  v_human: 1.6
  v_robot: 0.5
  t_reaction: 0.1
  t_stop: 0.25
  c_intrusion: 0.1
  z_human: 0.05
  z_robot: 0.02
  slow_margin: 0.35
  zone_slow_override: 0.3
  ramp_up: 2
  stopping_table: ""
reward:
  w_time: -0.01
  piece: 0.05
  box: 0.2
  crate: 0.5
  order: 5
  lambda: 0
  halt_penalty: 50
  terminal_penalty: 0
  redundant_tool_change: 0.2
  needless_wait: 0.05
learner:
  n_steps: 2048
  batch_size: 64
  n_epochs: 10
  learning_rate: 0.0001
  anneal_lr: true
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  clip_range_vf: 0
  ent_coef: 0
  vf_coef: 0.5
  max_grad_norm: 0.5
  target_kl: 0
  normalize_advantage: true
  hidden: 64
  depth: 2
  activation: tanh
  critic_input: observation
  total_steps: 3000000
  checkpoint_every: 5
  intent_curriculum_steps: 0
  imitation_rounds: 8
  imitation_steps: 256
  imitation_epochs: 10
  imitation_lr: 0.001
  imitation_teacher: rollout
eval:
  episodes: 20
  seed: 1000000
  sample_actions: false
planner:
  copies: 16
  horizon_s: 30
  safety_window_s: 0
  charge_next_motion: false
  work_piece_s: 7.25
  work_box_s: 20.7
  work_crate_s: 15.2
  tree_depth: 2
  tree_width: 3
  tree_extend_all: false
  base: greedy
  threads: 1
distributed:
  timeout_s: 60
  check_every: 10
perception:
  mode: oracle
  noise_std: 0.05
  latency_s: 0.1
  rate_hz: 10
  dropout_prob: 0.01
  dropout_mean_s: 0.5
  intent_kappa: 4
  intent_stop_speed: 0.3
  intent_zone_radius: 0.3
  intent_switch_rate: 0.02
  intent_speed_window_s: 0.5
  intent_leave_model: mean
  intent_adapt_weight: 2
  max_speed: 5
render:
  width: 640
  height: 480
  camera: overview
  fps: 30
  speed: 1
  max_seconds: 0
  timeline_dt: 0.1
