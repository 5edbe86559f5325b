# The smoke profile: the whole `dvc repro` in a few minutes (what tests/test_pipeline.py runs).
# Overrides of params.yaml (the default profile); `make repro PROFILE=smoke` runs it in runs/smoke/.
world: {n_perception_objects: 4, settle_s: 0.2}
data: {n_grasp_objects: 6, grasps_per_object: 2, n_gesture_images: 12, n_workers: 2, objects_per_shard: 3,
       heatmap_step_m: 0.03, heatmap_trials: 1, card_trials: 4}
evaluate: {trials: 1, max_objects: 1, static_samples: 20, static_anneal: 10, n_workers: 2, selection_trials: 1,
           methods: [paper, ours, random, static, ours_gsnn_gesture], spread_draws: 1, spread_methods: [ours]}
q1: {prism_trials: 1, mu: [0.3, 0.8]}
train:
  gsnn: {epochs: 2}
  dgqnn: {epochs: 2, members: 2}
  gsnn_paper: {epochs: 1}
  dgqnn_paper: {epochs: 1}
  onpolicy: {rounds: 1, n_objects: 2, grasps_per_object: 2, n_top: 1}
planner_benchmark: {plans: 2, objects: 1, dev_objects: 1, static_plans: 1}
hand_study: {n_shapes: 1, n_ycb: 1, per_object: 1, agreement_episodes: 2, card_placements: 1, card_actions: 2,
             prism_actions: 2, n_workers: 0, gallery_tries: 1,
             closing_shapes: 1, timestep_per_class: 1, reach_objects: 1, reach_actions: 2, pinch_objects: 1}
hardware_twin: {objects: [d_cups], placements: 1,
                levels: {calibration_mm: [0, 10], calibration_deg: [0, 4], depth_noise_mm: [0, 4], arm_latency: [0, 200],
                         arm_pose_error_mm: [0, 10], hand_strength: [1.0, 0.4]}}
