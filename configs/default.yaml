# HRC Twin default configuration. Every key is validated at load time; see docs/configuration.md.
# Override any key from the command line: --set section.key=value
env:
  physics: kinematic        # dynamic (mj_step, position servos) | kinematic (mj_kinematics, exact tracking)
  cell: ""                  # empty: the embedded palletizing cell (configs/cells/palletizing.yaml); else a path to a cell description (docs/cells.md)
  mjcf: ""                  # empty: the cell description's MJCF (mjcf/cell.xml for the embedded cell); else a path to an MJCF file
  control_dt: 0.02          # SSM / control tick, s
  time_limit_min: 60        # episode truncation, simulated minutes
  max_wait_s: 15            # a Wait ends at the latest after this long, s
  terminate_on_halt: false  # end the episode (terminated) at the first halt
  skip_free_ticks: true     # kinematic mode: skip SSM work while the robot is provably free
                            # (bit-identical results, faster)
process:
  box_capacity: 6
  crate_capacity: 4
  feeder_capacity: 12
  feeder_initial: 12
  order_crates_a: 2
  order_crates_b: 2
  piece_mass: 0             # kg carried with a piece, box, crate; simulated in dynamic mode
  box_mass: 0               # (0: massless; configs/commission.yaml has commissioned masses)
  crate_mass: 0
robot:
  rail_vmax: 1.0            # m/s
  rail_amax: 1.5            # m/s^2
  joint_vmax: 1.6           # rad/s, arm joints
  joint_amax: 3.0           # rad/s^2, arm joints
  approach_height: 0.18     # m above a pick/place point where descents start
  grasp_s: 0.4              # gripper close
  release_s: 0.3            # gripper open
  tool_lock_s: 1.0          # tool changer lock / unlock
human:
  walk_speed: {min: 1.0, max: 1.4}        # m/s, drawn per task
  pick_s: {min: 3.0, max: 6.0}            # picking components / an empty box, s
  load_s: {min: 6.0, max: 12.0}           # loading a feeder, s
  close_lid_s: {min: 4.0, max: 8.0}       # closing a full box, s
  place_box_s: {min: 2.0, max: 4.0}       # placing an empty box in a slot, s
  desk_s: {min: 15.0, max: 45.0}          # desk work, s
  weight_restock: {min: 1.0, max: 2.0}    # per-episode task weights
  weight_close_lid: {min: 2.0, max: 4.0}
  weight_bring_box: {min: 2.0, max: 4.0}
  weight_desk: {min: 0.5, max: 1.5}
  low_feeder_level: 4                      # a feeder at or below this raises restocking
  low_feeder_boost: 3.0                    # weight multiplier for a low feeder
  source: fsm                              # fsm | trace: replay human.trace instead of the FSM
  trace: ""                                # CSV: t, x, y[, task] (docs/perception.md)
ssm:
  model: iso15066           # iso15066 (continuous) | zones (staircase): constant S_p at v_robot;
                            # iso15066_speed: S_p from the robot's speed towards the human
                            # and its stopping table (docs/ssm.md)
  v_human: 1.6              # m/s, ISO 13855 walking speed
  v_robot: 0.5              # m/s, robot speed towards the human used in S_p
  t_reaction: 0.1           # s, T_r
  t_stop: 0.25              # s, T_s (also the override ramp-down time from 1 to 0)
  c_intrusion: 0.1          # m, C
  z_human: 0.05             # m, Z_d (human position uncertainty)
  z_robot: 0.02             # m, Z_r (robot position uncertainty)
  slow_margin: 0.35         # m, extra distance over S_p where slowing starts
  zone_slow_override: 0.3   # override in the slow zone of the zones model
  ramp_up: 2.0              # 1/s, fastest override increase
  stopping_table: ""        # iso15066_speed: stopping table CSV (hrc_commission --csv);
                            # empty: the ramp's own stop (T_s = t_stop, S_s = v t_stop / 2)
reward:
  w_time: -0.01             # per simulated second (living penalty)
  piece: 0.05
  box: 0.2
  crate: 0.5
  order: 5.0
  lambda: 0.03              # proximity penalty weight (per second in the slowing zone, scaled by depth)
  halt_penalty: 50.0        # per halt, scaled by lambda (1.5 per halt with the default lambda)
  terminal_penalty: 0.0     # extra penalty when terminate_on_halt ends an episode
  redundant_tool_change: 0.2
  needless_wait: 0.05
learner:                    # Masked PPO (sb3-contrib MaskablePPO defaults unless noted)
  n_steps: 2048             # rollout steps per environment per update
  batch_size: 64
  n_epochs: 10
  learning_rate: 0.0001     # (MaskablePPO: 3e-4) fine-tuning the imitated policy
  anneal_lr: true           # linear decay to 0 over total_steps (MaskablePPO: false)
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  clip_range_vf: 0          # 0: no value clipping
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  target_kl: 0              # 0: no early stop
  normalize_advantage: true
  hidden: 64                # units per hidden layer in actor and critic
  depth: 2                  # hidden layers per head, 1..8
  activation: tanh          # of the hidden layers: tanh | relu
  critic_input: observation # observation | oracle: the critic also reads the oracle fields (an
                            # asymmetric actor-critic; needs perception.mode: tracked or seed)
  total_steps: 3000000      # PPO environment steps over all environments (~7 min on 2 cores
                            # with the imitation rounds)
  checkpoint_every: 5       # updates between checkpoints
  imitation_rounds: 8       # DAgger before PPO (0: none): round 0 the teacher acts, later rounds
                            # the student's most likely action; the teacher labels every state
  imitation_steps: 256      # steps per environment per round
  imitation_epochs: 10      # passes over all rounds' labelled data per round
  imitation_lr: 0.001       # Adam step size while imitating (PPO starts with a fresh Adam)
  imitation_teacher: rollout # a policy name or a checkpoint file / run folder
eval:                       # the evaluation at the end of hrc_train
  episodes: 20
  seed: 1000000             # never used in training
  sample_actions: false     # trained policies in every app: false: most likely valid action;
                            # true: sampled from the masked distribution, seeded per episode
planner:                    # policies rollout / clairvoyant / belief / tree / tree-clairvoyant
  copies: 16                # K: sampled human futures per action (clairvoyant: exact copies)
  horizon_s: 30             # H: simulated seconds each branch runs past the decision
  safety_window_s: 0        # W: seconds from the decision a branch runs under SSM (its first
                            # action always does); later the robot ignores the human (>= H: all)
  charge_next_motion: false # true: SSM stays on until a branch's first productive motion has
                            # run, so a Wait is charged for the motion it leads to (never stalls
                            # under a strict SSM, more halts on the default cell; docs/evaluation.md)
  work_piece_s: 7.25        # value of a branch's end state under a baseline base: the reward of
  work_box_s: 20.7          # the work left minus its nominal robot seconds per piece, box (its
  work_crate_s: 15.2        # move and the tool changes it implies) and crate (measured: greedy
                            # with SSM bypassed, 8 episodes); all 0: no value
  tree_depth: 2             # tree search (tree, tree-clairvoyant): decisions searched per
                            # branch, each under SSM (1..4)
  tree_width: 3             # sequences of each level extended by every valid action (1..9)
  tree_extend_all: false    # false: only sequences that have not run a productive motion yet
  base: greedy              # continues each branch: greedy, proactive-rule, random or a checkpoint
  threads: 1                # threads for one decision's branches (0: all cores)
perception:                 # what the policy sees of the human (SSM always uses the true human)
  mode: oracle              # oracle: the human FSM's destination, task and time left;
                            # tracked: only a tracker's measurements and goal inference;
                            # seed: the thesis's (true position, velocity, destination; no task)
  noise_std: 0.05           # m, Gaussian noise per measured position coordinate
  latency_s: 0.1            # s from the human being somewhere to its measurement arriving
  rate_hz: 10               # measurements per second (<= 1 / env.control_dt)
  dropout_prob: 0.01        # probability that a measurement starts a dropout
  dropout_mean_s: 0.5       # s, mean dropout length (exponential)
  intent_kappa: 4           # goal inference: heading concentration of a walking human
  intent_stop_speed: 0.3    # m/s: slower near a zone is arriving there
  intent_zone_radius: 0.3   # m: standing this close to a zone's point is working there
  intent_switch_rate: 0.02  # 1/s: hazard that a walking human's goal changes
  intent_speed_window_s: 0.5 # s of measurements the velocity estimate spans
  intent_leave_model: mean  # expected time to leaving a zone: the nominal mean work time minus
                            # the time spent (mean), or given the time spent under the nominal
                            # ranges, with the next task there (conditional; calibrated)
  max_speed: 5              # m/s: hrc_serve refuses two streamed measurements that imply a
                            # faster human (beyond 6 noise_std of their difference)
distributed:                # hrc_train across processes / machines (torchrun; docs/distributed.md)
  timeout_s: 60             # s: the rendezvous, and every collective: a rank silent this long
                            # ends every rank's run with a message naming it
  check_every: 10           # PPO updates between checks that all ranks hold equal parameters
render:                     # hrc_render: headless video of an evaluation episode
  width: 640                # pixels, even (H.264 yuv420p)
  height: 480
  camera: overview          # overview | top | side (cameras of the cell model)
  fps: 30                   # video frames per second
  speed: 1                  # simulated seconds per video second
  max_seconds: 0            # simulated seconds to render (0: the whole episode)
  timeline_dt: 0.1          # simulated seconds between timeline samples
