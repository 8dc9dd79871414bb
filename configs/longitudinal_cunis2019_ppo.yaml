# PPO on the longitudinal environment flying the corrected 2019 fit (aero: cunis2019, with its
# NASA design parameters and 100 Hz physics): the recipe of longitudinal_ppo.yaml with the
# altitude-loss term weighted 3x (with weight 1 the policy recovered but lost about twice the
# baseline's altitude in a stall; 10 and 30 traded nose_low recoveries for altitude).
# The first 3M steps of agents/pretrained/longitudinal_cunis2019 (NUMBA_NUM_THREADS=1), which
# was then resumed to 18M with stall and nose_low weighted twice, altitude_loss 5 and
# load_factor 4, then to 24M with an altitude-first reward (altitude_loss 10, load_factor 0.5,
# alpha_excess 0.25, flight_path 0.5; best validation at 19.25M), then from that model with
# its exploration noise cut (python -m agents.set_log_std) to 29.25M on a mixture that draws
# the steep, fast nose_low corner often (the commands: agents/pretrained/README.md).
env_id: GTMStallRecoveryLongitudinal-v0
env_kwargs:
  aero: cunis2019
  scenario: mixed
  # the default dense reward with heavier success/failure events (default 10 each); with
  # gamma 0.998 (a 25 s horizon at 20 Hz) the success bonus after the 3 s hold reaches the
  # start of the recovery (gamma 0.99: loops over the top, overspeed)
  reward_weights: {failure: 20.0, success: 20.0, altitude_loss: 3.0}
algo: ppo
n_envs: 64
n_timesteps: !!float 3e6
seed: 0
normalize: true
progress_bar: false
eval:
  freq: 250000
  n_episodes: 20
  scenarios: [deep_stall, stall, nose_high, nose_low]
  seed: 10000
hyperparams:
  policy: MlpPolicy
  n_steps: 64            # x 64 envs = 4096 per update
  batch_size: 1024
  n_epochs: 5
  gamma: 0.998
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: {pi: [128, 128], vf: [128, 128]}
    activation_fn: tanh
    log_std_init: -0.5
