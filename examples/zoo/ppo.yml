# rl-zoo3 hyperparameters for DroneBuildings-v0: the recipe of docs/learning.md (the defaults of
# examples/train_sb3.py). From the repository root, one training process, torch on one thread:
#
#   python -m rl_zoo3.train --algo ppo --env DroneBuildings-v0 --gym-packages drone_buildings \
#       -conf examples/zoo/ppo.yml --num-threads 1 --eval-freq -1 --seed 0 -f logs/
#
# rl-zoo3 steps 16 single envs in a DummyVecEnv (Python), slower than examples/train_sb3.py's
# Rust batch; the trained agent is the same kind. The env kwargs below are every gym.make
# argument the agent needs, with the training list of scenarios (each reset flies one entry,
# drawn from its seed: 3 in 5 a procedural city, 1 in 5 each paper case); the curriculum moves
# the target along the exact shortest path; training stops after 29 minutes of wall-clock time
# or n_timesteps. The validation callback evaluates the policy every 1 M steps on validation
# episodes (drone_buildings.validation) and keeps the best in logs/validation_best.zip (rl-zoo3's
# own evaluation is off: it would make its eval env without the env_kwargs below unless they are
# also given on the command line).
DroneBuildings-v0:
  n_envs: 16
  n_timesteps: !!float 2e7
  policy: 'MlpPolicy'
  n_steps: 256
  batch_size: 512
  n_epochs: 5
  learning_rate: !!float 3e-4
  gamma: 0.99
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_kwargs: &env
    scenario: [random, random, random, case1, case2]
    action_type: velocity
    control_hz: 10
    lidar_rays: 16
    observation: egocentric
    velocity_frame: yaw_hold
    progress: path
    time_cost: 0.5
    stall_s: 20.0
  callback:
    - drone_buildings.curriculum.curriculum_callback:
        levels: [30, 60, 120, null]
        promote_at: 0.8
        window: 200
    - drone_buildings.validation.WallClockCallback:
        minutes: 29
    - drone_buildings.validation.ValidationCallback:
        env_kwargs: *env
        best_path: logs/validation_best.zip
        every: 1000000
