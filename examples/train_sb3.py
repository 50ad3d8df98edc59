"""Train PPO (stable-baselines3) on the paper's stage 1 by its Gymnasium id, save, reload.

    python examples/train_sb3.py [STEPS]       # default 20000 (a few minutes on 2 cores)

One env per process (libsumo): for more, use SubprocVecEnv or agents.training.vec_env.BatchedVecEnv.
"""

import sys

import gymnasium as gym
from stable_baselines3 import PPO

import coopdrive

gym.register_envs(coopdrive)
steps = int(sys.argv[1]) if len(sys.argv) > 1 else 20_000
env = gym.make("coopdrive/Stage1-v0")
model = PPO("MlpPolicy", env, n_steps=min(2048, steps), batch_size=64, seed=0, device="cpu")
model.learn(total_timesteps=steps)
model.save("ppo_stage1.zip")
obs, _ = env.reset(seed=0)
action, _ = PPO.load("ppo_stage1.zip", device="cpu").predict(obs, deterministic=True)
print(f"trained {steps} steps, saved ppo_stage1.zip; first action {action}")
env.close()
