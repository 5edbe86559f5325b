# The paper profile: the paper's scale (section 3.3): about 300,000 dynamic grasps, about 60,000
# gesture images and the Figure 4E heat map every 2 mm with 20 trials per cell (the on-policy
# round grows with the data). Overrides of params.yaml; `make repro PROFILE=paper` runs it in runs/paper/.
# Its run time on the 2-core machine is estimated in RESULTS.md from the rates the default run measured.
data: {n_grasp_objects: 30000, grasps_per_object: 10, n_gesture_images: 60000, heatmap_step_m: 0.002,
       heatmap_trials: 20}
train:
  onpolicy: {n_objects: 9000}
hardware_twin: {placements: 10}  # tighter intervals on the twin's rehearsal (the paper: six objects, qualitative)
