"""Running the planner on a rig: a Kinova Gen3 arm, the underactuated hand and an RGB-D camera,
or their MuJoCo twin (paper section 4.2, Figures 1 and 8; README "Running on the real robot").

Modules, one job each:

* :mod:`.interfaces`: the arm, hand and depth-camera interfaces and their readings;
* :mod:`.twin`: the simulated twin of each device (the default backend, what CI runs);
* :mod:`.kortex`, :mod:`.serial_hand`, :mod:`.realsense`: the real backends (lazily imported,
  optional: the ``hardware`` extra);
* :mod:`.rig`: opening a backend's devices;
* :mod:`.calibration`: ChArUco camera-to-table and camera-to-arm-base calibration;
* :mod:`.reprojection`: the real camera's depth into the planner's virtual overhead camera;
* :mod:`.safety`: workspace box, table floor, speed cap, dry run, confirmation, stop on error;
* :mod:`.protocol`: the real-robot protocol, step by step, with its run log;
* :mod:`.robustness`: the twin as a sim-to-real rehearsal (the ``hardware_twin`` stage);
* :mod:`.transforms`: rigid transforms and Kortex's angle convention.
"""
