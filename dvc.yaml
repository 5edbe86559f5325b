# The pipeline: each stage executes a notebook with papermill. A notebook takes params.yaml itself
# (`-p params_file params.yaml`, plus output paths) and reads every value from it; each stage's
# `params:` lists the sections and keys its notebook reads, so DVC re-runs it when one of them changes.
# Executed notebooks, metrics (results only; wall times go to timings/), plot data (plots/),
# figures, RESULTS.md and the trained checkpoints (models/, each under 1 MB) are small uncached
# outputs committed with dvc.lock; the datasets (data/) are cached outputs. Every command runs through
# `python -m dyngrasp.infra.stagerun NAME --`, which records the stage's wall time and peak memory
# when it computes (timings/stages/NAME.json; a run-cache restore brings back the computing run's record).
stages:
  world:
    cmd: >-
      python -m dyngrasp.infra.stagerun world -- papermill notebooks/00_world.ipynb reports/00_world.ipynb -k python3 --no-progress-bar
      -p params_file params.yaml
    deps:
      - notebooks/00_world.ipynb
      - dyngrasp/__init__.py
      - dyngrasp/config/__init__.py
      - dyngrasp/config/params.py
      - dyngrasp/infra/__init__.py
      - dyngrasp/infra/checks.py
      - dyngrasp/infra/executors.py
      - dyngrasp/infra/io.py
      - dyngrasp/infra/metrics.py
      - dyngrasp/infra/parallel.py
      - dyngrasp/infra/paths.py
      - dyngrasp/infra/progress.py
      - dyngrasp/infra/provenance.py
      - dyngrasp/infra/rng.py
      - dyngrasp/infra/stagerun.py
      - dyngrasp/infra/timings.py
      - dyngrasp/report/__init__.py
      - dyngrasp/report/plotting.py
      - dyngrasp/report/words.py
      - dyngrasp/sim/__init__.py
      - dyngrasp/sim/arm.py
      - dyngrasp/sim/geometry.py
      - dyngrasp/sim/gestures.py
      - dyngrasp/sim/hand.py
      - dyngrasp/sim/objects.py
      - dyngrasp/sim/perception.py
      - dyngrasp/sim/render.py
      - dyngrasp/sim/scene.py
      - dyngrasp/studies/__init__.py
      - dyngrasp/studies/world.py
      - assets/hand
      - assets/ycb/mustard_bottle
    params:
      - seed
      - scene
      - objects
      - world
    outs:
      - timings/stages/world.json:  # its wall time and peak memory when it computed (infra/stagerun)
          cache: false
      - reports/00_world.ipynb:
          cache: false
      - plots/fig2_hand:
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
  hand:
    cmd: >-
      python -m dyngrasp.infra.stagerun hand -- papermill notebooks/00b_hand.ipynb reports/00b_hand.ipynb -k python3 --no-progress-bar
      -p params_file params.yaml
    deps:
      - notebooks/00b_hand.ipynb
      - dyngrasp/__init__.py
      - dyngrasp/config/__init__.py
      - dyngrasp/config/params.py
      - dyngrasp/datasets/__init__.py
      - dyngrasp/datasets/dataset.py
      - dyngrasp/infra/__init__.py
      - dyngrasp/infra/checks.py
      - dyngrasp/infra/executors.py
      - dyngrasp/infra/io.py
      - dyngrasp/infra/layers.py
      - dyngrasp/infra/metrics.py
      - dyngrasp/infra/parallel.py
      - dyngrasp/infra/paths.py
      - dyngrasp/infra/progress.py
      - dyngrasp/infra/provenance.py
      - dyngrasp/infra/rng.py
      - dyngrasp/infra/stagerun.py
      - dyngrasp/infra/timings.py
      - dyngrasp/report/__init__.py
      - dyngrasp/report/plotting.py
      - dyngrasp/report/words.py
      - dyngrasp/sim/__init__.py
      - dyngrasp/sim/actions.py
      - dyngrasp/sim/arm.py
      - dyngrasp/sim/episode/__init__.py
      - dyngrasp/sim/episode/cpu.py
      - dyngrasp/sim/episode/recorders.py
      - dyngrasp/sim/episode/schedule.py
      - dyngrasp/sim/geometry.py
      - dyngrasp/sim/gestures.py
      - dyngrasp/sim/hand.py
      - dyngrasp/sim/objects.py
      - dyngrasp/sim/perception.py
      - dyngrasp/sim/quality.py
      - dyngrasp/sim/render.py
      - dyngrasp/sim/scene.py
      - dyngrasp/sim/testsets.py
      - dyngrasp/studies/__init__.py
      - dyngrasp/studies/hand_study.py
      - dyngrasp/studies/probes.py
      - assets/hand
      - assets/ycb
    params:
      - seed
      - scene
      - objects
      - world.settle_s
      - episode
      - randomization
      - action_space
      - hand_study
    outs:
      - timings/stages/hand.json:  # its wall time and peak memory when it computed (infra/stagerun)
          cache: false
      - timings/hand.json:  # the wall-time cost of the half timestep
          cache: false
      - reports/00b_hand.ipynb:
          cache: false
      - figures/hand_preshape.png:
          cache: false
      - figures/arm_guarded_descent.png:
          cache: false
      - figures/hand_card_pickup.png:
          cache: false
      - figures/hand_prism_grasp.png:
          cache: false
      - figures/hand_timestep_agreement.png:
          cache: false
      - figures/hand_pinch_geometry.png:
          cache: false
      - plots/fig2_grasps:
          cache: false
    metrics:
      - metrics/hand.json:
          cache: false
  generate_data:
    cmd: >-
      python -m dyngrasp.infra.stagerun generate_data -- papermill notebooks/01_generate_data.ipynb reports/01_generate_data.ipynb -k python3 --no-progress-bar
      -p params_file params.yaml
    deps:  # the library files this stage runs (tests/test_layers.py follows every import)
      - notebooks/01_generate_data.ipynb
      - dyngrasp/__init__.py
      - dyngrasp/config/__init__.py
      - dyngrasp/config/params.py
      - dyngrasp/datasets/__init__.py
      - dyngrasp/datasets/dataset.py
      - dyngrasp/infra/__init__.py
      - dyngrasp/infra/checks.py
      - dyngrasp/infra/executors.py
      - dyngrasp/infra/io.py
      - dyngrasp/infra/layers.py
      - dyngrasp/infra/metrics.py
      - dyngrasp/infra/parallel.py
      - dyngrasp/infra/paths.py
      - dyngrasp/infra/progress.py
      - dyngrasp/infra/provenance.py
      - dyngrasp/infra/rng.py
      - dyngrasp/infra/stagerun.py
      - dyngrasp/infra/timings.py
      - dyngrasp/learn/__init__.py
      - dyngrasp/learn/inputs.py
      - dyngrasp/learn/nets.py
      - dyngrasp/report/__init__.py
      - dyngrasp/report/plotting.py
      - dyngrasp/report/published.py
      - dyngrasp/report/published.yaml
      - dyngrasp/report/words.py
      - dyngrasp/sim/__init__.py
      - dyngrasp/sim/actions.py
      - dyngrasp/sim/arm.py
      - dyngrasp/sim/episode/__init__.py
      - dyngrasp/sim/episode/cpu.py
      - dyngrasp/sim/episode/recorders.py
      - dyngrasp/sim/episode/schedule.py
      - dyngrasp/sim/geometry.py
      - dyngrasp/sim/gestures.py
      - dyngrasp/sim/hand.py
      - dyngrasp/sim/objects.py
      - dyngrasp/sim/perception.py
      - dyngrasp/sim/quality.py
      - dyngrasp/sim/render.py
      - dyngrasp/sim/scene.py
      - dyngrasp/studies/__init__.py
      - dyngrasp/studies/probes.py
      - assets/hand
    params:
      - seed
      - scene
      - objects
      - world.settle_s
      - episode
      - randomization
      - action_space
      - data
      - executor  # where the shards run (the data do not depend on it)
    outs:
      - timings/stages/generate_data.json:  # its wall time and peak memory when it computed (infra/stagerun)
          cache: false
      # persist: an interrupted run resumes from its finished shards; the library wipes
      # shards made with other parameters (their config hash differs)
      - data/grasps:
          persist: true
      - data/gestures:
          persist: true
      - reports/01_generate_data.ipynb:
          cache: false
      - figures/action_convention.png:
          cache: false
      - plots/fig4c_quality.csv:
          cache: false
      - plots/fig4e_heatmap.csv:
          cache: false
      - plots/fig4e_prism.json:
          cache: false
      - timings/data.json:
          cache: false
      - figures/card_pickup.png:
          cache: false
      - figures/gesture_examples.png:
          cache: false
    metrics:
      - metrics/data.json:
          cache: false
  train_gsnn:
    cmd: >-
      python -m dyngrasp.infra.stagerun train_gsnn -- papermill notebooks/02_train_gsnn.ipynb reports/02_train_gsnn.ipynb -k python3 --no-progress-bar
      -p params_file params.yaml
    deps:
      - notebooks/02_train_gsnn.ipynb
      - dyngrasp/__init__.py
      - dyngrasp/config/__init__.py
      - dyngrasp/config/params.py
      - dyngrasp/datasets/__init__.py
      - dyngrasp/datasets/dataset.py
      - dyngrasp/infra/__init__.py
      - dyngrasp/infra/checks.py
      - dyngrasp/infra/executors.py
      - dyngrasp/infra/io.py
      - dyngrasp/infra/layers.py
      - dyngrasp/infra/metrics.py
      - dyngrasp/infra/parallel.py
      - dyngrasp/infra/paths.py
      - dyngrasp/infra/progress.py
      - dyngrasp/infra/provenance.py
      - dyngrasp/infra/rng.py
      - dyngrasp/infra/stagerun.py
      - dyngrasp/infra/timings.py
      - dyngrasp/learn/__init__.py
      - dyngrasp/learn/checkpoints.py
      - dyngrasp/learn/inputs.py
      - dyngrasp/learn/nets.py
      - dyngrasp/learn/schedule.py
      - dyngrasp/learn/scores.py
      - dyngrasp/learn/training.py
      - dyngrasp/report/__init__.py
      - dyngrasp/report/plotting.py
      - dyngrasp/report/published.py
      - dyngrasp/report/published.yaml
      - dyngrasp/report/words.py
      - dyngrasp/sim/__init__.py
      - dyngrasp/sim/actions.py
      - dyngrasp/sim/arm.py
      - dyngrasp/sim/episode/__init__.py
      - dyngrasp/sim/episode/cpu.py
      - dyngrasp/sim/episode/schedule.py
      - dyngrasp/sim/geometry.py
      - dyngrasp/sim/gestures.py
      - dyngrasp/sim/hand.py
      - dyngrasp/sim/objects.py
      - dyngrasp/sim/perception.py
      - dyngrasp/sim/scene.py
      - data/gestures
    params:
      - train.split
      - train.split_seed
      - train.seed
      - train.threads
      - train.gsnn
      - train.gsnn_paper
    outs:
      - timings/stages/train_gsnn.json:  # its wall time and peak memory when it computed (infra/stagerun)
          cache: false
      - models/gsnn.pt:  # committed to git (under 1 MB): a fresh clone plans without retraining
          cache: false
      - models/paper_gsnn.pt:  # the paper's GSNN as published (train.gsnn_paper)
          cache: false
      - timings/gsnn.json:
          cache: false
      - reports/02_train_gsnn.ipynb:
          cache: false
      - figures/gsnn_confusion.png:
          cache: false
    metrics:
      - metrics/gsnn.json:
          cache: false
    plots:
      - metrics/gsnn_history.csv:
          cache: false
          x: epoch
          y: val_loss
  train_dgqnn:
    cmd: >-
      python -m dyngrasp.infra.stagerun train_dgqnn -- papermill notebooks/03_train_dgqnn.ipynb reports/03_train_dgqnn.ipynb -k python3 --no-progress-bar
      -p params_file params.yaml
    deps:
      - notebooks/03_train_dgqnn.ipynb
      - dyngrasp/__init__.py
      - dyngrasp/config/__init__.py
      - dyngrasp/config/params.py
      - dyngrasp/datasets/__init__.py
      - dyngrasp/datasets/dataset.py
      - dyngrasp/datasets/onpolicy.py
      - dyngrasp/infra/__init__.py
      - dyngrasp/infra/checks.py
      - dyngrasp/infra/executors.py
      - dyngrasp/infra/io.py
      - dyngrasp/infra/layers.py
      - dyngrasp/infra/metrics.py
      - dyngrasp/infra/parallel.py
      - dyngrasp/infra/paths.py
      - dyngrasp/infra/progress.py
      - dyngrasp/infra/provenance.py
      - dyngrasp/infra/rng.py
      - dyngrasp/infra/stagerun.py
      - dyngrasp/infra/timings.py
      - dyngrasp/learn/__init__.py
      - dyngrasp/learn/calibration.py
      - dyngrasp/learn/checkpoints.py
      - dyngrasp/learn/inputs.py
      - dyngrasp/learn/nets.py
      - dyngrasp/learn/schedule.py
      - dyngrasp/learn/scores.py
      - dyngrasp/learn/training.py
      - dyngrasp/plan/__init__.py
      - dyngrasp/plan/planner.py
      - dyngrasp/plan/scoring.py
      - dyngrasp/report/__init__.py
      - dyngrasp/report/plotting.py
      - dyngrasp/report/published.py
      - dyngrasp/report/published.yaml
      - dyngrasp/report/words.py
      - dyngrasp/sim/__init__.py
      - dyngrasp/sim/actions.py
      - dyngrasp/sim/arm.py
      - dyngrasp/sim/episode/__init__.py
      - dyngrasp/sim/episode/cpu.py
      - dyngrasp/sim/episode/schedule.py
      - dyngrasp/sim/geometry.py
      - dyngrasp/sim/gestures.py
      - dyngrasp/sim/hand.py
      - dyngrasp/sim/objects.py
      - dyngrasp/sim/perception.py
      - dyngrasp/sim/scene.py
      - data/grasps
      - assets/hand
    params:
      - train.split
      - train.split_seed
      - train.seed
      - train.threads
      - train.dgqnn
      - train.dgqnn_paper
      - train.learning_curve
      - train.onpolicy
      - seed
      - scene
      - objects
      - world.settle_s
      - episode
      - randomization
      - action_space
      - data.n_workers
      - data.objects_per_shard
      - executor  # where the on-policy rounds' shards run
    outs:
      - timings/stages/train_dgqnn.json:  # its wall time and peak memory when it computed (infra/stagerun)
          cache: false
      # persist: an interrupted round resumes from its finished shards (config hash guarded)
      - data/onpolicy:
          persist: true
      - models/dgqnn.pt:  # committed to git, like every checkpoint here (each under 1 MB)
          cache: false
      - models/dgqnn_round0.pt:
          cache: false
      - models/paper_dgqnn.pt:  # the paper's DGQNN as published (train.dgqnn_paper)
          cache: false
      - models/ablation:
          cache: false
      - timings/dgqnn.json:
          cache: false
      - reports/03_train_dgqnn.ipynb:
          cache: false
      - figures/dgqnn_reliability.png:
          cache: false
      - figures/dgqnn_learning_curve.png:
          cache: false
    metrics:
      - metrics/dgqnn.json:
          cache: false
    plots:
      - metrics/dgqnn_history.csv:
          cache: false
          x: epoch
          y: val_loss
      - metrics/dgqnn_table2_history.csv:
          cache: false
          x: epoch
          y: val_loss
      - metrics/dgqnn_calibration.csv:
          cache: false
          x: mean_predicted
          y: observed
  planner_benchmark:
    # planning time per plan on this CPU (1000 candidates; the static planner in the same run)
    cmd: python -m dyngrasp.infra.stagerun planner_benchmark -- python benchmarks/planner.py --plans ${planner_benchmark.plans} --objects ${planner_benchmark.objects} --dev-objects ${planner_benchmark.dev_objects} --static-plans ${planner_benchmark.static_plans} --cem-iterations ${evaluate.cem_iterations} --gesture-choice ${evaluate.gesture_choice} --out timings/planner_benchmark.json
    deps:
      - benchmarks/planner.py
      - dyngrasp/__init__.py
      - dyngrasp/datasets/__init__.py
      - dyngrasp/datasets/dataset.py
      - dyngrasp/infra/__init__.py
      - dyngrasp/infra/checks.py
      - dyngrasp/infra/executors.py
      - dyngrasp/infra/io.py
      - dyngrasp/infra/layers.py
      - dyngrasp/infra/metrics.py
      - dyngrasp/infra/parallel.py
      - dyngrasp/infra/paths.py
      - dyngrasp/infra/progress.py
      - dyngrasp/infra/provenance.py
      - dyngrasp/infra/rng.py
      - dyngrasp/infra/stagerun.py
      - dyngrasp/infra/timings.py
      - dyngrasp/learn/__init__.py
      - dyngrasp/learn/checkpoints.py
      - dyngrasp/learn/nets.py
      - dyngrasp/learn/schedule.py
      - dyngrasp/plan/__init__.py
      - dyngrasp/plan/baselines.py
      - dyngrasp/plan/planner.py
      - dyngrasp/plan/scoring.py
      - dyngrasp/report/__init__.py
      - dyngrasp/report/published.py
      - dyngrasp/report/published.yaml
      - dyngrasp/sim/__init__.py
      - dyngrasp/sim/actions.py
      - dyngrasp/sim/arm.py
      - dyngrasp/sim/episode/__init__.py
      - dyngrasp/sim/episode/cpu.py
      - dyngrasp/sim/episode/recorders.py
      - dyngrasp/sim/episode/schedule.py
      - dyngrasp/sim/geometry.py
      - dyngrasp/sim/gestures.py
      - dyngrasp/sim/hand.py
      - dyngrasp/sim/objects.py
      - dyngrasp/sim/perception.py
      - dyngrasp/sim/quality.py
      - dyngrasp/sim/render.py
      - dyngrasp/sim/scene.py
      - dyngrasp/sim/testsets.py
      - dyngrasp/studies/__init__.py
      - dyngrasp/studies/probes.py
      - models/gsnn.pt
      - models/dgqnn.pt
      - assets/hand
      - assets/ycb
    params:
      - planner_benchmark
      - evaluate.cem_iterations  # our planner's refinement rounds
      - evaluate.gesture_choice  # and its gesture choice
    outs:  # wall times: a timing file, not a result metric
      - timings/stages/planner_benchmark.json:  # its wall time and peak memory when it computed (infra/stagerun)
          cache: false
      - timings/planner_benchmark.json:
          cache: false
  evaluate:
    cmd: >-
      python -m dyngrasp.infra.stagerun evaluate -- papermill notebooks/04_evaluate.ipynb reports/04_evaluate.ipynb -k python3 --no-progress-bar
      -p params_file params.yaml
    deps:
      - notebooks/04_evaluate.ipynb
      - dyngrasp/__init__.py
      - dyngrasp/config/__init__.py
      - dyngrasp/config/params.py
      - dyngrasp/datasets/__init__.py
      - dyngrasp/datasets/dataset.py
      - dyngrasp/datasets/onpolicy.py
      - dyngrasp/evaluate/__init__.py
      - dyngrasp/evaluate/evaluation.py
      - dyngrasp/evaluate/methods.py
      - dyngrasp/infra/__init__.py
      - dyngrasp/infra/checks.py
      - dyngrasp/infra/executors.py
      - dyngrasp/infra/io.py
      - dyngrasp/infra/layers.py
      - dyngrasp/infra/metrics.py
      - dyngrasp/infra/parallel.py
      - dyngrasp/infra/paths.py
      - dyngrasp/infra/progress.py
      - dyngrasp/infra/provenance.py
      - dyngrasp/infra/rng.py
      - dyngrasp/infra/stagerun.py
      - dyngrasp/infra/timings.py
      - dyngrasp/learn/__init__.py
      - dyngrasp/learn/checkpoints.py
      - dyngrasp/learn/inputs.py
      - dyngrasp/learn/nets.py
      - dyngrasp/learn/schedule.py
      - dyngrasp/learn/scores.py
      - dyngrasp/learn/training.py
      - dyngrasp/plan/__init__.py
      - dyngrasp/plan/baselines.py
      - dyngrasp/plan/planner.py
      - dyngrasp/plan/scoring.py
      - dyngrasp/report/__init__.py
      - dyngrasp/report/plotting.py
      - dyngrasp/report/published.py
      - dyngrasp/report/published.yaml
      - dyngrasp/report/results.py
      - dyngrasp/report/words.py
      - dyngrasp/sim/__init__.py
      - dyngrasp/sim/actions.py
      - dyngrasp/sim/arm.py
      - dyngrasp/sim/episode/__init__.py
      - dyngrasp/sim/episode/cpu.py
      - dyngrasp/sim/episode/recorders.py
      - dyngrasp/sim/episode/schedule.py
      - dyngrasp/sim/geometry.py
      - dyngrasp/sim/gestures.py
      - dyngrasp/sim/hand.py
      - dyngrasp/sim/objects.py
      - dyngrasp/sim/perception.py
      - dyngrasp/sim/quality.py
      - dyngrasp/sim/render.py
      - dyngrasp/sim/scene.py
      - dyngrasp/sim/testsets.py
      - models/gsnn.pt
      - models/dgqnn.pt
      - models/dgqnn_round0.pt
      - models/paper_gsnn.pt
      - models/paper_dgqnn.pt
      - models/ablation
      - assets/ycb
      - assets/hand
    params:
      - seed
      - scene
      - world.settle_s
      - episode
      - action_space
      - evaluate
      - executor  # where the trials run
    outs:
      - timings/stages/evaluate.json:  # its wall time and peak memory when it computed (infra/stagerun)
          cache: false
      - reports/04_evaluate.ipynb:
          cache: false
      - figures/evaluation_success.png:
          cache: false
      - figures/evaluation_size.png:
          cache: false
      - figures/evaluation_ranking.png:
          cache: false
      - figures/evaluation_levers.png:
          cache: false
      - figures/evaluation_draw_spread.png:
          cache: false
      - plots/fig7:
          cache: false
      - timings/evaluation.json:
          cache: false
      - timings/evaluation_plan_times.csv:
          cache: false
      - metrics/planner_selection_trials.csv:  # the development sets' trials (never a result)
          cache: false
      - metrics/draw_spread_trials.csv:  # the further candidate draws' trials, draw 0 the reported one
          cache: false
    metrics:
      - metrics/evaluation.json:
          cache: false
    plots:
      - metrics/evaluation_trials.csv:
          cache: false
          x: longest_m
          y: Q
          template: scatter
  q1_comparison:
    cmd: >-
      python -m dyngrasp.infra.stagerun q1_comparison -- papermill notebooks/05_q1_comparison.ipynb reports/05_q1_comparison.ipynb -k python3 --no-progress-bar
      -p params_file params.yaml
    deps:
      - notebooks/05_q1_comparison.ipynb
      - dyngrasp/__init__.py
      - dyngrasp/config/__init__.py
      - dyngrasp/config/params.py
      - dyngrasp/datasets/__init__.py
      - dyngrasp/datasets/dataset.py
      - dyngrasp/datasets/onpolicy.py
      - dyngrasp/evaluate/__init__.py
      - dyngrasp/evaluate/evaluation.py
      - dyngrasp/evaluate/methods.py
      - dyngrasp/infra/__init__.py
      - dyngrasp/infra/checks.py
      - dyngrasp/infra/executors.py
      - dyngrasp/infra/io.py
      - dyngrasp/infra/layers.py
      - dyngrasp/infra/metrics.py
      - dyngrasp/infra/parallel.py
      - dyngrasp/infra/paths.py
      - dyngrasp/infra/progress.py
      - dyngrasp/infra/provenance.py
      - dyngrasp/infra/rng.py
      - dyngrasp/infra/stagerun.py
      - dyngrasp/infra/timings.py
      - dyngrasp/learn/__init__.py
      - dyngrasp/learn/checkpoints.py
      - dyngrasp/learn/inputs.py
      - dyngrasp/learn/nets.py
      - dyngrasp/learn/schedule.py
      - dyngrasp/learn/scores.py
      - dyngrasp/learn/training.py
      - dyngrasp/plan/__init__.py
      - dyngrasp/plan/baselines.py
      - dyngrasp/plan/planner.py
      - dyngrasp/plan/scoring.py
      - dyngrasp/report/__init__.py
      - dyngrasp/report/plotting.py
      - dyngrasp/report/published.py
      - dyngrasp/report/published.yaml
      - dyngrasp/report/results.py
      - dyngrasp/report/words.py
      - dyngrasp/sim/__init__.py
      - dyngrasp/sim/actions.py
      - dyngrasp/sim/arm.py
      - dyngrasp/sim/episode/__init__.py
      - dyngrasp/sim/episode/cpu.py
      - dyngrasp/sim/episode/recorders.py
      - dyngrasp/sim/episode/schedule.py
      - dyngrasp/sim/geometry.py
      - dyngrasp/sim/gestures.py
      - dyngrasp/sim/hand.py
      - dyngrasp/sim/objects.py
      - dyngrasp/sim/perception.py
      - dyngrasp/sim/quality.py
      - dyngrasp/sim/render.py
      - dyngrasp/sim/scene.py
      - dyngrasp/sim/testsets.py
      - dyngrasp/studies/__init__.py
      - dyngrasp/studies/comparison.py
      - dyngrasp/studies/probes.py
      - metrics/evaluation_trials.csv
      - models/gsnn.pt
      - models/dgqnn.pt
      - assets/hand
    params:
      - seed
      - scene
      - world.settle_s
      - episode
      - action_space
      - evaluate.static_samples
      - evaluate.static_anneal
      - evaluate.gsnn_checkpoint
      - evaluate.dgqnn_checkpoint
      - evaluate.n_candidates
      - evaluate.cem_iterations  # ours plans with the CEM refinement
      - evaluate.gesture_choice  # and its gesture choice
      - q1
    outs:
      - timings/stages/q1_comparison.json:  # its wall time and peak memory when it computed (infra/stagerun)
          cache: false
      - reports/05_q1_comparison.ipynb:
          cache: false
      - plots/fig9:
          cache: false
      - figures/q1_by_set.png:
          cache: false
    metrics:
      - metrics/q1.json:
          cache: false
    plots:
      - metrics/q1_vs_mu.csv:
          cache: false
          x: mu
          y: q1_static
  hardware_twin:
    # the real-robot notebook on the MuJoCo twin: calibration, protocol, safety, the sim-to-real rehearsal
    cmd: >-
      python -m dyngrasp.infra.stagerun hardware_twin -- papermill notebooks/07_hardware.ipynb reports/07_hardware.ipynb -k python3 --no-progress-bar
      -p params_file params.yaml
    deps:
      - notebooks/07_hardware.ipynb
      - dyngrasp/__init__.py
      - dyngrasp/config/__init__.py
      - dyngrasp/config/params.py
      - dyngrasp/datasets/__init__.py
      - dyngrasp/datasets/dataset.py
      - dyngrasp/evaluate/__init__.py
      - dyngrasp/evaluate/evaluation.py
      - dyngrasp/evaluate/methods.py
      - dyngrasp/hardware/__init__.py
      - dyngrasp/hardware/calibration.py
      - dyngrasp/hardware/interfaces.py
      - dyngrasp/hardware/kortex.py
      - dyngrasp/hardware/plots.py
      - dyngrasp/hardware/protocol.py
      - dyngrasp/hardware/realsense.py
      - dyngrasp/hardware/reprojection.py
      - dyngrasp/hardware/rig.py
      - dyngrasp/hardware/robustness.py
      - dyngrasp/hardware/safety.py
      - dyngrasp/hardware/serial_hand.py
      - dyngrasp/hardware/transforms.py
      - dyngrasp/hardware/twin.py
      - dyngrasp/infra/__init__.py
      - dyngrasp/infra/checks.py
      - dyngrasp/infra/executors.py
      - dyngrasp/infra/io.py
      - dyngrasp/infra/layers.py
      - dyngrasp/infra/metrics.py
      - dyngrasp/infra/parallel.py
      - dyngrasp/infra/paths.py
      - dyngrasp/infra/progress.py
      - dyngrasp/infra/provenance.py
      - dyngrasp/infra/rng.py
      - dyngrasp/infra/stagerun.py
      - dyngrasp/infra/timings.py
      - dyngrasp/learn/__init__.py
      - dyngrasp/learn/checkpoints.py
      - dyngrasp/learn/nets.py
      - dyngrasp/learn/schedule.py
      - dyngrasp/learn/scores.py
      - dyngrasp/plan/__init__.py
      - dyngrasp/plan/baselines.py
      - dyngrasp/plan/planner.py
      - dyngrasp/plan/scoring.py
      - dyngrasp/report/__init__.py
      - dyngrasp/report/plotting.py
      - dyngrasp/report/published.py
      - dyngrasp/report/published.yaml
      - dyngrasp/report/words.py
      - dyngrasp/sim/__init__.py
      - dyngrasp/sim/actions.py
      - dyngrasp/sim/arm.py
      - dyngrasp/sim/episode/__init__.py
      - dyngrasp/sim/episode/cpu.py
      - dyngrasp/sim/episode/recorders.py
      - dyngrasp/sim/episode/schedule.py
      - dyngrasp/sim/geometry.py
      - dyngrasp/sim/gestures.py
      - dyngrasp/sim/hand.py
      - dyngrasp/sim/objects.py
      - dyngrasp/sim/perception.py
      - dyngrasp/sim/quality.py
      - dyngrasp/sim/render.py
      - dyngrasp/sim/scene.py
      - dyngrasp/sim/testsets.py
      - models/gsnn.pt
      - models/dgqnn.pt
      - metrics/evaluation.json
      - assets/hand
      - assets/ycb
      - assets/hardware
    params:
      - seed
      - scene
      - world.settle_s
      - episode
      - action_space
      - evaluate.gsnn_checkpoint
      - evaluate.dgqnn_checkpoint
      - evaluate.n_candidates
      - evaluate.cem_iterations  # ours plans with the CEM refinement
      - evaluate.gesture_choice  # and its gesture choice
      - hardware_twin
    outs:
      - timings/stages/hardware_twin.json:  # its wall time and peak memory when it computed (infra/stagerun)
          cache: false
      - reports/07_hardware.ipynb:
          cache: false
      - figures/hardware_twin_views.png:
          cache: false
      - figures/hardware_twin_robustness.png:
          cache: false
      - metrics/hardware_twin_trials.csv:
          cache: false
    metrics:
      - metrics/hardware_twin.json:
          cache: false
  figures:
    # the paper's figures and Table 3 from the saved plot data, and RESULTS.md (no simulation here)
    cmd: >-
      python -m dyngrasp.infra.stagerun figures -- papermill notebooks/06_figures.ipynb reports/06_figures.ipynb -k python3 --no-progress-bar
      -p params_file params.yaml
    deps:
      - notebooks/06_figures.ipynb
      - dyngrasp/__init__.py
      - dyngrasp/config/__init__.py
      - dyngrasp/config/params.py
      - dyngrasp/config/profiles.py
      - dyngrasp/datasets/__init__.py
      - dyngrasp/datasets/dataset.py
      - dyngrasp/datasets/onpolicy.py
      - dyngrasp/evaluate/__init__.py
      - dyngrasp/evaluate/evaluation.py
      - dyngrasp/evaluate/methods.py
      - dyngrasp/infra/__init__.py
      - dyngrasp/infra/checks.py
      - dyngrasp/infra/executors.py
      - dyngrasp/infra/io.py
      - dyngrasp/infra/layers.py
      - dyngrasp/infra/metrics.py
      - dyngrasp/infra/parallel.py
      - dyngrasp/infra/paths.py
      - dyngrasp/infra/progress.py
      - dyngrasp/infra/provenance.py
      - dyngrasp/infra/rng.py
      - dyngrasp/infra/stagerun.py
      - dyngrasp/infra/timings.py
      - dyngrasp/learn/__init__.py
      - dyngrasp/learn/checkpoints.py
      - dyngrasp/learn/inputs.py
      - dyngrasp/learn/nets.py
      - dyngrasp/learn/schedule.py
      - dyngrasp/learn/scores.py
      - dyngrasp/learn/training.py
      - dyngrasp/plan/__init__.py
      - dyngrasp/plan/baselines.py
      - dyngrasp/plan/planner.py
      - dyngrasp/plan/scoring.py
      - dyngrasp/report/__init__.py
      - dyngrasp/report/figures.py
      - dyngrasp/report/plotting.py
      - dyngrasp/report/published.py
      - dyngrasp/report/published.yaml
      - dyngrasp/report/results.py
      - dyngrasp/report/words.py
      - dyngrasp/review/__init__.py
      - dyngrasp/review/compare.py
      - dyngrasp/sim/__init__.py
      - dyngrasp/sim/actions.py
      - dyngrasp/sim/arm.py
      - dyngrasp/sim/episode/__init__.py
      - dyngrasp/sim/episode/cpu.py
      - dyngrasp/sim/episode/recorders.py
      - dyngrasp/sim/episode/schedule.py
      - dyngrasp/sim/geometry.py
      - dyngrasp/sim/gestures.py
      - dyngrasp/sim/hand.py
      - dyngrasp/sim/objects.py
      - dyngrasp/sim/perception.py
      - dyngrasp/sim/quality.py
      - dyngrasp/sim/render.py
      - dyngrasp/sim/scene.py
      - dyngrasp/sim/testsets.py
      - profiles
      - reruns  # a published re-run of one commit on two machines: the spread section of RESULTS.md
      - plots/fig2_hand
      - plots/fig2_grasps
      - plots/fig4c_quality.csv
      - plots/fig4e_heatmap.csv
      - plots/fig4e_prism.json
      - plots/fig7
      - plots/fig9
      - metrics/gpu_equivalence.json
      - timings/gpu_equivalence.json
      - timings/scaling.json
      - metrics/data.json
      - metrics/gsnn.json
      - metrics/gsnn_history.csv
      - metrics/dgqnn.json
      - metrics/dgqnn_history.csv
      - metrics/dgqnn_table2_history.csv
      - metrics/evaluation.json
      - metrics/evaluation_trials.csv
      - metrics/q1.json
      - metrics/q1_vs_mu.csv
      - metrics/hardware_twin.json
      - timings/data.json
      - timings/gsnn.json
      - timings/dgqnn.json
      - timings/evaluation.json
      - timings/planner_benchmark.json
      - timings/profiles  # written by `make repro PROFILE=...` (the profiles' measured run times)
      - timings/stages/world.json
      - timings/stages/hand.json
      - timings/stages/generate_data.json
      - timings/stages/train_gsnn.json
      - timings/stages/train_dgqnn.json
      - timings/stages/planner_benchmark.json
      - timings/stages/evaluate.json
      - timings/stages/q1_comparison.json
      - timings/stages/hardware_twin.json
      - reports/00_world.ipynb
      - reports/00b_hand.ipynb
      - reports/01_generate_data.ipynb
      - reports/02_train_gsnn.ipynb
      - reports/03_train_dgqnn.ipynb
      - reports/04_evaluate.ipynb
      - reports/05_q1_comparison.ipynb
      - reports/07_hardware.ipynb
    params:
      - data
    outs:
      - timings/stages/figures.json:  # its wall time and peak memory when it computed (infra/stagerun)
          cache: false
      - reports/06_figures.ipynb:
          cache: false
      - RESULTS.md:
          cache: false
      - timings/stages.json:
          cache: false
      - figures/fig2_gestures.png:
          cache: false
      - figures/fig4c_quality_distribution.png:
          cache: false
      - figures/fig4e_heatmap.png:
          cache: false
      - figures/fig6_training_curves.png:
          cache: false
      - figures/fig7_grasps.png:
          cache: false
      - figures/fig9_q1_comparison.png:
          cache: false
      - figures/table3.md:
          cache: false
      - figures/table3.png:
          cache: false
