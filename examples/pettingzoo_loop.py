"""A PettingZoo parallel loop: both AVs of stage 4 (two-way V2V) act at once.

    python examples/pettingzoo_loop.py [STEPS]   # default: until the race ends

Here the shipped stage-4 (blue) and stage-3 (red) models drive, through the same numpy
policies as `coopdrive run`; put your own policy in `act`.
"""

import sys

from agents.policy_formats import load_actor
from agents.policy_io import shipped_model_file
from cosim.envs.parallel_env import CoopDriveParallelEnv

max_steps = int(sys.argv[1]) if len(sys.argv) > 1 else 10_000
policies = {
    "blue": load_actor(shipped_model_file("stage4")),
    "red": load_actor(shipped_model_file("stage3")),
}


def act(agent, obs):
    return policies[agent].act(obs[None, :])[0]


env = CoopDriveParallelEnv("stage4_bidirectional")
observations, infos = env.reset(seed=0)
totals = dict.fromkeys(env.possible_agents, 0.0)
steps = 0
while env.agents and steps < max_steps:
    actions = {a: act(a, observations[a]) for a in env.agents}
    observations, rewards, terminations, truncations, infos = env.step(actions)
    for a, r in rewards.items():
        totals[a] += r
    steps += 1
for a, total in totals.items():
    print(f"{a}: return {total:.1f} after {steps} steps")
env.close()
