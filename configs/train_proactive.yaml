# The proactive policy: proximity penalty on (docs/DESIGN.md#reward), learned by imitating the
# rollout planner (DAgger) and fine-tuning with Masked PPO (docs/experiments.md, issue 12). These
# are the embedded defaults, stated here so that a run's intent is explicit:
#   hrc_train --config configs/train_proactive.yaml
env:
  physics: kinematic
  terminate_on_halt: false
reward:
  lambda: 0.03
  halt_penalty: 50.0
  terminal_penalty: 0.0
learner:
  imitation_rounds: 8
  imitation_teacher: rollout
  learning_rate: 0.0001
  anneal_lr: true
  total_steps: 3000000
