# rl-zoo3 hyperparameters for DroneBuildings-v0: the recipe of docs/learning.md (the defaults of
# examples/train_sb3.py) on the benchmark's train split (docs/benchmark.md). From the repository
# root, one training process, torch on one thread:
#
#   python -m rl_zoo3.train --algo ppo --env DroneBuildings-v0 --gym-packages drone_buildings \
#       -conf examples/zoo/ppo.yml --num-threads 1 --eval-freq -1 --seed 0 -f logs/
#
# rl-zoo3 steps 16 single envs in a DummyVecEnv (Python), slower than examples/train_sb3.py's
# Rust batch; the trained agent is the same kind. The env kwargs below are every gym.make
# argument the agent needs with the train split's (drone_buildings.benchmark.train_env_kwargs(16)):
# its scenario list (each reset of a single env flies one entry, drawn from its seed: 3 in 4 a
# procedural city of the training generator, the rest Helsinki's training tiles by name), its
# city keywords and the realism ranges drawn per episode; the curriculum moves the target along
# the exact shortest path; training stops after 60 minutes of wall-clock time or n_timesteps.
# The validation callback evaluates the policy every 1 M steps on the benchmark's validation
# split (drone_buildings.validation) and keeps the best in logs/validation_best.zip (rl-zoo3's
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
    scenario: [random, random, random, random, random, random, random, random, random, random, random, random,
               helsinki/r0c0/0, helsinki/r0c1/1, helsinki/r0c2/2, helsinki/r1c0/3]
    city: {turn: 180.0, shapes: 0.5}
    wind: {speed: [0.0, 4.0], gust: [0.0, 2.0]}
    obs_noise: {position: [0.0, 0.6], velocity: [0.0, 0.24], attitude: [0.0, 0.024], rates: [0.0, 0.06],
                lidar: [0.0, 0.036], lidar_dropout: [0.0, 0.06]}
    motor_tau: [0.0, 0.06]
    randomize: 0.1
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
        minutes: 60
    - drone_buildings.validation.ValidationCallback:
        env_kwargs: *env
        best_path: logs/validation_best.zip
        every: 1000000
        split: validation
