seed: 1
runner:
  num_steps_per_env: 24
  max_iterations: 1600
  save_interval: 25
  experiment_name: go1_gaits
  run_name: cpu_gaits
  logger: tensorboard
  check_for_nan: true
  save_on_interrupt: true
  log_format: compact
  obs_groups:
    actor:
    - proprio_history
    - command
    - gait
    - proprio
    - group
    critic:
    - command
    - proprio
    - privileged
    - height_scan
algorithm:
  class_name: legged_gait.algo.camp_ppo:CAMPPPO
  num_learning_epochs: 5
  num_mini_batches: 4
  clip_param: 0.2
  gamma: 0.99
  lam: 0.95
  value_loss_coef: 1.0
  entropy_coef: 0.01
  learning_rate: 0.001
  max_grad_norm: 1.0
  use_clipped_value_loss: true
  schedule: adaptive
  desired_kl: 0.01
  normalize_advantage_per_mini_batch: false
  optimizer: adam
  estimator_loss_coef: 1.0
  framework: concurrent
  hrl_phase1_iterations: 25000
  optimizer_impl: auto
  lr_schedule_on_device: true
  update_threads: 1
  camp:
    dataset_path: resources/robots/go1/camp_dataset.npz
    dataset_subset: all
    hidden_dims:
    - 1024
    - 512
    activation: relu
    learning_rate: 0.0001
    weight_decay: 0.001
    logit_weight_decay: 0.1
    grad_penalty_coef: 10.0
    grad_penalty_condition: false
    expert_weighting: policy
    style_reward_weight: 0.5
    dt: 0.02
    replay_buffer_size: 20000
    batch_size: 256
    batch_scaling: mini_batch
    state_normalization: true
    disc_step_interval: 2
  symmetry:
    mirror_loss_coef: 5.0
    mirror_loss_fraction: 0.25
    data_augmentation_func: legged_gait.envs.mirror:augment_mirror
actor:
  class_name: legged_gait.algo.models:GaitActor
  stm_hidden_dims:
  - 256
  - 128
  history_latent_dim: 32
  estimator_hidden_dims:
  - 64
  - 32
  velocity_dim: 3
  gait_encoder_hidden_dims:
  - 64
  - 32
  gait_generator_hidden_dims:
  - 128
  - 64
  latent_dim: 16
  low_level_hidden_dims:
  - 256
  - 128
  - 64
  activation: elu
  obs_normalization: true
  detach_velocity_estimate: true
  init_noise_std: 0.2
  std_type: scalar
critic:
  class_name: legged_gait.algo.models:GaitCritic
  hidden_dims:
  - 512
  - 256
  - 128
  activation: elu
  obs_normalization: true
