# The published greedy baseline: the same learner without proximity penalty and without a
# terminal penalty; it relies on SSM. Plain Masked PPO with MaskablePPO's own settings (no
# imitation, lr 3e-4, no annealing, 1.3M steps). hrc_train --config configs/train_greedy.yaml
env:
  physics: kinematic
  terminate_on_halt: false
reward:
  lambda: 0.0
  halt_penalty: 0.0
  terminal_penalty: 0.0
learner:
  imitation_rounds: 0
  learning_rate: 0.0003
  anneal_lr: false
  total_steps: 1300000
