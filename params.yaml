# dyngrasp parameters: the default profile (profiles/smoke.yaml and profiles/paper.yaml override it;
# README "Profiles"). SI units throughout (m, kg, rad, N, s); the paper's cm are converted.
seed: 2024

scene:
  camera_height_m: 0.5       # overhead camera above the table top
  camera_fovy_deg: 27.0      # 32 x 24 cm of table at 1 mm per native pixel, 1 cm per pooled pixel
  table_friction: 0.5
  object_friction: 0.7
  workspace_half_m: 0.05     # objects are placed with their footprint centre uniform in [-w, w]^2

objects:
  density_kg_m3: [300, 900]  # training shapes: mass = density x volume
  sizes:                     # uniform ranges [low, high], metres
    box: {x: [0.02, 0.10], y: [0.02, 0.10], z: [0.02, 0.10]}
    cylinder: {radius: [0.012, 0.045], length: [0.03, 0.16]}
    sphere: {radius: [0.015, 0.045]}
    prism: {side: [0.03, 0.09], length: [0.04, 0.14]}       # equilateral cross-section
    card: {length: [0.05, 0.09], width: [0.03, 0.06], thickness: [0.001, 0.003]}
    capsule: {radius: [0.008, 0.025], length: [0.05, 0.16]}  # length: end to end
    ellipsoid: {a: [0.015, 0.05], b: [0.015, 0.05], c: [0.015, 0.04]}

world:
  n_perception_objects: 200  # random objects (all types) for the perception accuracy check
  perception_seed: 7
  settle_s: 0.5              # objects settle on the table before the depth image is taken

hand_study:                  # the hand stage's measurements (dyngrasp.hand_study)
  n_shapes: 60               # plausible actions on medium training shapes ...
  n_ycb: 28                  # ... and on the YCB development objects (outside test50)
  per_object: 3
  agreement_episodes: 200    # fast dataset settings vs slow reference labels
  card_placements: 20        # cards, each tried with card_actions sampled actions
  card_actions: 150          # (the planner samples 1000; the best of these is the card oracle)
  prism_actions: 150         # sampled actions on the Figure 9 prism
  gallery_tries: 40          # Figure 2: plausible actions tried per gesture and object until one holds
  closing_shapes: 60         # closing sequence: one plausible action per gesture on each, both sequences
  timestep_per_class: 150    # the same grasps at dt, dt/2 and shifted 0.1 mm, per size class (small, medium, large, thin); 95 % interval about +-3.5 points
  reach_objects: 50          # test50 objects grasped with reach_actions sampled actions each (what the hand can reach)
  reach_actions: 200
  pinch_objects: 40          # small objects pinched with the precision gesture at 3 closures (the pinch's force)
  seed: 17
  n_workers: 2

episode:                     # one dynamic grasp (dyngrasp.episode); SI units
  timestep_s: 0.002          # larger steps soften contacts into >4 mm penetrations (benchmark)
  lift_height_m: 0.30        # the paper's 30 cm
  n_pushes: 6
  push_force_max_n: 5.0      # push magnitudes uniform in [0, 5] N, directions uniform on the sphere
  penetration_tol_m: 0.004   # deeper hand-object penetration marks the grasp as a failure

randomization:               # sim-to-real draws, recorded with every sample
  friction_scale: [0.8, 1.2] # multiplies every geom's sliding friction
  mass_scale: [0.8, 1.2]     # multiplies the object's mass and inertia
  actuator_scale: [0.8, 1.2] # multiplies the six actuators' force limits
  depth_noise_m: [0.0, 0.001] # std of Gaussian depth noise, per image

action_space:                # the paper's sampling space; x, y, z in m (paper: [-3, 3] cm)
  x: [-0.03, 0.03]
  y: [-0.03, 0.03]
  z: [-0.03, 0.03]
  psi: [-0.2, 0.2]
  theta: [-0.1, 0.6]
  dphi: [-1.57, 1.57]        # phi = phi0 + dphi
  q: [0.2, 1.0]              # below 0.2 the hand barely closes

executor:                    # where the datasets' shards and the evaluation's trials run (dyngrasp.executors);
  kind: local                # the data do not depend on it. local: this machine's processes (n_workers of
  address: ""                # the stage); dask: the scheduler at address (tcp://host:8786, README "Dask"),
  retries: 2                 # or a LocalCluster of n_workers when address is "". Retries per failing shard

data:
  n_grasp_objects: 2000      # grasp dataset: objects x grasps_per_object rows (paper: ~300,000)
  grasps_per_object: 10
  grasp_seed: 1
  n_gesture_images: 15000    # gesture dataset for the GSNN (paper: ~60,000, the paper profile)
  gesture_balance: true      # draw objects until the three gesture classes are equally frequent
  gesture_seed: 2
  objects_per_shard: 25
  n_workers: 2               # processes; the data do not depend on it
  heatmap_step_m: 0.005      # Figure 4E grid step, 13 x 13 cells over [-3, 3] cm (paper: 2 mm; the paper profile)
  heatmap_trials: 10         # randomised trials per cell (paper: 20)
  card_trials: 300           # sampled actions on 1-2 mm cards
  figure_seed: 3

train:                       # paper Table 2 (SGD with momentum, cross-entropy)
  split: [0.8, 0.1, 0.1]     # train / val / test, by object instance
  split_seed: 5
  seed: 7                    # weight initialisation and batch order
  threads: 2
  # view_cell_m: the input image, 0 = the paper's pooled depth image (1 cm, world frame), else the
  # canonical view (centred on the perceived centroid, turned by phi0) at 2, 4 or 6 mm per pixel
  # the GSNN: Table 2's lr, batch and dropout; momentum 0.9, 60 epochs and random flips of the
  # images (the gesture rule depends on the extents only) chosen on the validation split
  gsnn: {lr: 0.01, batch_size: 64, epochs: 60, momentum: 0.9, dropout: 0.5, view_cell_m: 0.006, class_weight: none,
         flip_augment: true}
  # the planner's DGQNN (models/dgqnn.pt), chosen on the validation split and the YCB development
  # objects: Table 2's optimiser with a 100x learning rate for 5x fewer epochs, class-balanced
  # loss, an ensemble of `members` scored by mean - kappa * std
  dgqnn: {lr: 0.01, batch_size: 100, epochs: 20, momentum: 0.9, dropout: 0.5, view_cell_m: 0.004,
          class_weight: balanced, members: 3, kappa: 0.5}
  # the paper's method as published (the `paper` evaluation method): Table 2's schedules exactly, the
  # pooled 32 x 24 depth image (view_cell_m 0), unweighted loss, one DGQNN on the uniform data, no
  # flips; the DGQNN's schedule is also the Table 2 lever of the ablation (on the canonical view)
  gsnn_paper: {lr: 0.01, batch_size: 64, epochs: 30, momentum: 0.5, dropout: 0.5, view_cell_m: 0.0,
               class_weight: none, flip_augment: false}
  dgqnn_paper: {lr: 0.0001, batch_size: 100, epochs: 100, momentum: 0.9, dropout: 0.5, view_cell_m: 0.0,
                class_weight: none, members: 1}
  # the planner's DGQNN (one member) re-trained on nested subsets of the training objects
  learning_curve: {fractions: [0.125, 0.25, 0.5, 1.0], seed: 3}
  # on-policy rounds (dyngrasp.onpolicy): new training objects, the model's n_top best candidates
  # and (grasps_per_object - n_top) explored ones executed and added to the training data; explore:
  # uniform (random candidates of C) or elite (drawn near the best, from the Gaussian fitted to the
  # model's n_elite best candidates, as the planner's CEM samples: the data where the planner acts)
  onpolicy: {rounds: 3, n_objects: 600, grasps_per_object: 10, n_top: 6, seed: 101, explore: elite, n_elite: 25}

evaluate:                    # simulated evaluation on unseen objects (paper 4.1, Table 3)
  sets: [unseen, ycb, thin]
  trials: 8                  # random placements per object, the same for every method (YCB: 400, CI <= +-5 points)
  seed: 11
  methods: [paper, ours, ours_argmax, ours_round0, ours_gsnn_gesture, random, centroid, static]
  n_candidates: 1000         # the paper's 1000 sampled actions (per gesture tried)
  cem_iterations: 3          # ours refines its best candidates by GQ-CNN's cross-entropy method (beyond the paper;
                             # ours_argmax: none); kept because the development set supports it (selection_trials)
  gesture_choice: outcome    # ours (and ours_argmax, ours_round0) plan every gesture and take the one whose best
                             # action the DGQNN scores highest (beyond the paper; gsnn: the GSNN's argmax, as
                             # ours_gsnn_gesture does); kept because the development set supports it
  selection_trials: 16       # placements per development object (YCB outside test50, thin_dev) for ours and ours
                             # without each addition (ours_argmax, ours_round0, ours_gsnn_gesture)
  gsnn_checkpoint: models/gsnn.pt
  dgqnn_checkpoint: models/dgqnn.pt   # the planner's DGQNN ensemble (uniform and on-policy rows; schedule: train_dgqnn)
  dgqnn_round0_checkpoint: models/dgqnn_round0.pt  # of ours_round0: before the on-policy rounds
  paper_gsnn_checkpoint: models/paper_gsnn.pt    # of paper: the networks trained as published (train.*_paper)
  paper_dgqnn_checkpoint: models/paper_dgqnn.pt
  static_samples: 200        # static baseline: random hand poses, then
  static_anneal: 200         # simulated-annealing steps (GraspIt!-style)
  n_workers: 2
  max_objects: 0             # per test set; 0: all of them (a smoke run uses a few)
  study_top: 10              # candidate study: execute the DGQNN's 10 best candidates and
  study_random: 20           # 20 random ones of C, on the first
  study_trials: 1            # placement of every object
  spread_draws: 4            # the candidate draw's spread: spread_methods re-planned with 4 further, independent
  spread_sets: [thin]        # draws on the same placements and pushes of spread_sets (thin: where a draw moves
  spread_methods: [paper, ours, ours_argmax, ours_round0]  # the first choice most; 1280 more trials)

planner_benchmark:           # benchmarks/planner.py: time per plan on this CPU (timings/planner_benchmark.json)
  plans: 30                  # plans per object for our planner (and for its CEM variant)
  objects: 6                 # training shapes, one of each type in turn
  dev_objects: 6             # YCB development objects (outside test50): test-like images
  static_plans: 1            # plans per object for the static planner (about a second each)

q1:                          # Ferrari-Canny Q1 comparison (paper 4.3, Figure 9)
  mu: [0.1, 0.2, 0.3, 0.4, 0.5, 0.55, 0.6, 0.7, 0.8, 1.0, 1.2]
  prism_trials: 20           # placements of the Figure 9 prism for the dynamic grasp
  seed: 13

hardware_twin:               # notebooks/07_hardware.ipynb on the twin (dyngrasp.hardware); SI units
  objects: [b_colored_wood_blocks, b_marbles, c_toy_airplane, e_lego_duplo, a_lego_duplo, d_cups]  # YCB development objects (outside test50)
  placements: 8              # per object and condition (48 trials per condition)
  seed: 31
  n_workers: 2
  rig:                       # where the twin's devices truly are (table frame)
    camera_position_m: [0.10, 0.0, 0.60]   # a RealSense D435 9.5 deg off the vertical
    camera_target_m: [0.0, 0.0, 0.0]
    base_position_m: [-0.45, 0.0, 0.0]     # the Kinova's base beside the table
    base_yaw_deg: 0.0
  safety:
    workspace_min_m: [-0.40, -0.40, 0.0]   # the palm centre stays above the table top ...
    workspace_max_m: [0.40, 0.40, 0.60]
    floor_clearance_m: 0.01                # ... at least 1 cm above it
    speed_cap_m_s: 0.15                    # Gen3 maximum: 0.5 m/s
  protocol:
    approach_speed_m_s: 0.05
    hold_s: 2.0
    lift_height_m: 0.30                    # paper: 30 cm
  calibration_poses: 15      # hand-eye poses of the calibration (turned up to 60 deg, tilted up to 30 deg)
  levels:                    # each perturbation alone; the first level is the nominal rig
    calibration_mm: [0, 2, 5, 10]
    calibration_deg: [0, 1, 2, 4]
    depth_noise_mm: [0, 1, 2, 4]
    arm_latency: [0, 50, 100, 200]       # ms
    arm_pose_error_mm: [0, 2, 5, 10]
    hand_strength: [1.0, 0.8, 0.6, 0.4]
