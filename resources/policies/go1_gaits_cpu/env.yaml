num_envs: 512
seed: 0
common_fraction: 0.75
sim:
  physics_dt: 0.005
  decimation: 4
  nconmax: 32
  njmax: 160
  use_graph: true
  graph_env_step: true
  backend: auto
control:
  action_scale:
  - 0.6
  - 1.2
  - 1.4
  clip_actions: 1.5
init:
  base_height: 0.34
  xy_noise: 1.0
  random_yaw: true
  joint_pos_noise: 0.1
  base_vel_noise: 0.2
terrain:
  mesh_type: plane
  seed: 0
  tile_size: 8.0
  num_rows: 10
  col_kinds:
  - rough
  - rough
  - slope_up
  - slope_down
  - wave
  - wave
  - stairs_up
  - stairs_up
  - discrete
  - discrete
  cols_per_kind: 1
  border_size: 2.0
  ground_extent: 500.0
  ground_depth: 3.0
  platform_size: 3.0
  hfield_resolution: 0.1
  height_map_resolution: 0.05
  edge_blend: 0.5
  rough_amplitude:
  - 0.01
  - 0.05
  rough_cell: 0.2
  slope:
  - 0.0
  - 0.7
  wave_amplitude:
  - 0.02
  - 0.12
  wave_length: 2.0
  stair_height:
  - 0.05
  - 0.2
  stair_width:
  - 0.25
  - 0.35
  discrete_height:
  - 0.05
  - 0.2
  discrete_num_blocks: 10
  discrete_block_size:
  - 0.8
  - 2.0
  num_flat_slots: 64
  flat_spacing: 4.0
  flat_gap: 100.0
  friction:
  - 1.0
  - 0.005
  - 0.0001
  geom_group: 0
  contype: 0
  conaffinity: 1
terrain_curriculum:
  enabled: false
  max_init_level: 0
  up_distance_frac: 0.8
  promote_distance: null
  down_distance_frac: 0.5
  min_command_distance: 2.0
  agile_switch: true
gait:
  freq_range:
  - 1.0
  - 4.0
  stance_range:
  - 0.25
  - 0.75
  height_range:
  - 0.26
  - 0.32
  sigma: 0.05
  dt: 0.02
  standing_prob: 0.05
  resample_time_s: null
  adaptive_height: 0.3
  adaptive_gait: trot
  adaptive_freq: 2.0
  adaptive_stance: 0.5
  common_gaits:
  - walk
  - walk
  - trot
  - pace
  - pace
  - pronk
  - bound
  - bound
  condition_sampling: grid
  condition_grid:
    walk:
    - - 0.75
      - 2.0
    - - 0.75
      - 3.0
    - - 0.75
      - 4.0
    trot:
    - - 0.5
      - 2.0
    - - 0.5
      - 3.0
    - - 0.5
      - 4.0
    pace:
    - - 0.5
      - 2.0
    - - 0.5
      - 3.0
    - - 0.5
      - 4.0
    pronk:
    - - 0.375
      - 2.0
    - - 0.625
      - 2.0
    - - 0.5
      - 3.0
    - - 0.5
      - 4.0
    bound:
    - - 0.5
      - 2.0
    - - 0.5
      - 3.0
    - - 0.5
      - 4.0
commands:
  resample_time_s: 10.0
  vx_limits:
  - -2.0
  - 4.5
  wz_limits:
  - -3.0
  - 3.0
  vx_bin: 0.5
  wz_bin: 0.5
  vy_range:
  - -0.6
  - 0.6
  init_vx:
  - -0.5
  - 1.5
  init_wz:
  - -1.0
  - 1.0
  adaptive_vx:
  - -1.0
  - 1.0
  adaptive_vy:
  - -0.6
  - 0.6
  adaptive_wz:
  - -1.0
  - 1.0
  curriculum: true
  lin_error_threshold: 0.24
  ang_error_threshold: 0.3
  adaptive_heading: true
  heading_stiffness: 0.5
  neighbor_cells: 1
  weight_step: 0.2
  small_command_threshold: 0.2
  gait_agreement_threshold: 0.7
  contact_force_threshold: 1.0
rewards:
  terms:
    tracking_lin_vel:
      func: legged_gait.envs.mdp.rewards:tracking_lin_vel
      weight: 1.0
      common_only: false
      values: nonnegative
      sigma: 0.15
      squared: false
      start_sigma: 0.25
      anneal_steps:
      - 57600
      - 192000
    tracking_ang_vel:
      func: legged_gait.envs.mdp.rewards:tracking_ang_vel
      weight: 0.5
      common_only: false
      values: nonnegative
      sigma: 0.15
      squared: false
      start_sigma: 0.25
      anneal_steps:
      - 57600
      - 192000
    torques:
      func: legged_gait.envs.mdp.rewards:torques
      weight: -0.0001
      common_only: false
      values: nonnegative
    dof_acc:
      func: legged_gait.envs.mdp.rewards:dof_acc
      weight: -2.5e-07
      common_only: false
      values: nonnegative
    dof_pos_change:
      func: legged_gait.envs.mdp.rewards:dof_pos_change
      weight: -0.1
      common_only: false
      values: nonnegative
    action_rate:
      func: legged_gait.envs.mdp.rewards:action_rate
      weight: 0.0
      common_only: false
      values: nonnegative
    base_height:
      func: legged_gait.envs.mdp.rewards:base_height
      weight: -1.0
      common_only: false
      values: nonnegative
    collision:
      func: legged_gait.envs.mdp.rewards:collision
      weight: -0.1
      common_only: false
      values: nonnegative
      threshold: 0.1
    gait_contact:
      func: legged_gait.envs.mdp.rewards:gait_contact
      weight: 1.0
      common_only: true
      values: nonpositive
      force_sigma: 50.0
      vel_sigma: 1.25
  total: positive_exp
  sigma_neg: 0.02
  termination_penalty: 0.0
noise:
  enabled: true
  level: 1.0
  projected_gravity: 0.05
  ang_vel: 0.2
  dof_pos: 0.01
  dof_vel: 1.5
  height_scan: 0.0
domain_rand:
  enabled: true
  friction_range:
  - 0.4
  - 1.25
  added_mass_range:
  - -1.0
  - 2.0
  com_offset_range:
  - -0.03
  - 0.03
  motor_strength_range:
  - 0.9
  - 1.1
  push_interval_s: 8.0
  max_push_vel: 0.5
  ext_force_prob: 0.3
  max_ext_force: 20.0
  ext_force_point_range:
  - -0.1
  - 0.1
  fixed_foot_friction: null
termination:
  episode_length_s: 20.0
  trunk_contact_force: 1.0
  min_base_height: 0.05
worlds: []
