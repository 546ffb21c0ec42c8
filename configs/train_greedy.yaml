# The published greedy baseline: the same learner without proximity penalty and without a
# terminal penalty; it relies on SSM. hrc_train --config configs/train_greedy.yaml
env:
  physics: kinematic
  terminate_on_halt: false
reward:
  lambda: 0.0
  halt_penalty: 0.0
  terminal_penalty: 0.0
