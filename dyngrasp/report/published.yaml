# The paper's published numbers: the one place they are written down. Everything that compares a
# result with the paper (notebooks, Table 3, RESULTS.md, the README summary) reads this file through
# dyngrasp.published. SI units (the paper's cm are converted to m, its rates are fractions).
# Paper: "Deep learning-based control framework for dynamic contact processes in humanoid grasping"
# (full text in shared/paper/); `where` names the section, figure or table.
claims:
  gsnn_test_accuracy: {value: 0.99, where: "3.3.1", text: "the GSNN attained 99% accuracy on the test dataset"}
  gsnn_parameters: {value: null, where: "3.3.1, Figure 5", text: "LeNet-5 style network; its size is not stated"}
  dgqnn_parameters: {value: 60000, approx: true, where: "3.3.3", text: "approximately 60,000 parameters"}
  dgqnn_training_time_s: {value: 600, approx: true, where: "3.3.3, Figure 6",
                          text: "training can be completed in about 10 min (Torch, NVIDIA GTX 1080Ti)"}
  n_grasps: {value: 300000, approx: true, where: "3.3.2, Figure 4D", text: "nearly 300,000 entries"}
  n_gesture_images: {value: 60000, approx: true, where: "3.3.1", text: "approximately 60,000 data"}
  heatmap_best_cell_m: {value: [-0.028, 0.010], where: "3.3.2, Figure 4E",
                        text: "highest success near (x, y) = (-2.8 cm, 1 cm), not near the centroid"}
  heatmap_step_m: {value: 0.002, where: "3.3.2", text: "success rate tested every 2 mm"}
  heatmap_trials: {value: 20, where: "3.3.2", text: "each case undergoes 20 trials"}
  planning_time_s: {value: 0.41, where: "4.1, Table 3", text: "the entire process requires a total of 0.41 s"}
  gesture_selection_s: {value: 0.02, where: "4.1", text: "0.02 s allocated to gesture selection"}
  action_selection_s: {value: 0.39, where: "4.1", text: "0.39 s to grasp action selection"}
  unseen_success_rate: {value: 0.934, where: "4.1", text: "success rate of 93.4% on objects not encountered in training"}
  ycb_success_rate: {value: 0.92, where: "4.1, Table 3", text: "92% in a test involving 50 (YCB) objects"}
  thin_success_rate: {value: 1.0, where: "Table 3", text: "thin object success rate 100%"}
  q1_ours: {value: 0.31, where: "Table 3", text: "Q1 of the predicted grasps on the 50 YCB objects"}
  prism_static_force_closure_mu: {value: 0.57735, where: "4.3, Figure 9A",
                                  text: "the static grasp is not force closure when the friction coefficient is below sqrt(3)/3"}
  prism_dynamic_q1: {value: 0.1, where: "4.3, Figure 9B", text: "the dynamic grasp has a grasp quality of 0.1"}
  prism_resting_face_contact: {value: null, where: "4.3, Figure 9B",
                               text: "contact points placed on the face the object rests on, through the dynamic process"}
  real_robot: {value: null, where: "4.2, Figure 8",
               text: "six objects grasped on a Kinova Gen3 with the custom hand; all gestures used (qualitative)"}
# Table 3's published rows (the paper's method and its two baselines, not re-run here)
table3:
  - {method: "paper (ours)", q1: 0.31, planning_time_s: 0.41, ycb_success_rate: 0.92, thin_success_rate: 1.0}
  - {method: "Liu et al. (2019)", q1: 0.23, planning_time_s: 3.0, ycb_success_rate: 0.66, thin_success_rate: 0.0}
  - {method: "Liu et al. (2020)", q1: 0.11, planning_time_s: null, ycb_success_rate: 0.54, thin_success_rate: 0.0}
