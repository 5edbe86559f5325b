# The pipeline: each stage executes a notebook with papermill. Parameters come from
# params.yaml through DVC templating (${section.key}), so DVC tracks every one of them.
# Executed notebooks, metrics, plot data and figures are small uncached outputs committed
# with dvc.lock; data and models (later stages) are cached outputs.
stages:
  world:
    cmd: >-
      papermill notebooks/00_world.ipynb reports/00_world.ipynb -k python3 --no-progress-bar
      -p params_file params.yaml
      -p n_perception_objects ${world.n_perception_objects}
      -p perception_seed ${world.perception_seed}
      -p settle_s ${world.settle_s}
      -p workspace_half_m ${scene.workspace_half_m}
      -p camera_height_m ${scene.camera_height_m}
      -p camera_fovy_deg ${scene.camera_fovy_deg}
    deps:
      - notebooks/00_world.ipynb
      - dyngrasp
      - assets/hand
      - assets/ycb/mustard_bottle
    params:
      - seed
      - scene
      - objects
      - world
    outs:
      - reports/00_world.ipynb:
          cache: false
      - figures/fig2_gestures.png:
          cache: false
      - figures/world_depth.png:
          cache: false
      - figures/perception_errors.png:
          cache: false
    metrics:
      - metrics/world.json:
          cache: false
    plots:
      - metrics/perception_errors.csv:
          cache: false
          x: sample
          y: err_xy_mm
          template: scatter
