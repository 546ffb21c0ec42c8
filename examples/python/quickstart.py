"""The README's Python example: make the environment, step it with masks, load the committed
proactive policy and evaluate 5 episodes; the numbers equal
`build/hrc_eval --policy docs/runs/proactive --episodes 5 --seed 1000`.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/quickstart.py
"""

import os

import numpy as np

import hrc_twin

repo = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")

# one environment (the palletizing cell, the default config): step it with random valid actions
env = hrc_twin.Env()
obs, info = env.reset(seed=1000)
rng = np.random.default_rng(0)
terminated = truncated = False
while not (terminated or truncated):
    action = rng.choice(np.flatnonzero(info["action_mask"]))  # only valid actions
    obs, reward, terminated, truncated, info = env.step(action)
print(f"random valid actions: {info['episode']['cycle_time_min']:.2f} min, "
      f"{info['episode']['halts']} halts")

# the committed policy, 5 episodes from seed 1000, as hrc_eval runs them
policy = hrc_twin.load_policy(os.path.join(repo, "docs", "runs", "proactive"))
print("| seed | cycle time (min) | halts | success |\n|---|---|---|---|")
for e in hrc_twin.evaluate(policy, episodes=5, seed=1000, env=env):
    print(f"| {e['seed']} | {e['cycle_time_min']:.4f} | {e['halts']} | {e['success']} |")
