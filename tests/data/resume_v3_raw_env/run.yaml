# the run's environment copies and seed (the config is config.yaml)
envs: 1
seed: 0
