# the run's environment copies and seed (the config is config.yaml)
envs: 8
seed: 0
