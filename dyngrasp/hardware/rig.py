"""Opening the devices of a backend: ``twin`` (the default, CI) or ``real`` (the lab's rig).

The notebook calls :func:`open_twin` or :func:`open_real` according to its ``backend``
parameter and then only uses the :class:`.protocol.Devices` it gets back.
"""
from __future__ import annotations

import time
from dataclasses import replace
from dataclasses import dataclass

import numpy as np

from dyngrasp.datasets import dataset
from . import transforms as tf
from .protocol import Devices
from .twin import Perturbation, RigGeometry, TwinRig

BACKENDS = ("twin", "real")


def check_backend(backend: str) -> str:
    if backend not in BACKENDS:
        raise ValueError(f"unknown hardware backend {backend!r}; expected one of {', '.join(BACKENDS)}")
    return backend


def open_twin(obj, xy, yaw: float, gen, geometry: RigGeometry = RigGeometry(),
              perturbation: Perturbation = Perturbation(), seed: int = 0) -> tuple[Devices, TwinRig]:
    """The twin's devices with ``obj`` settled on its table at ``xy``, ``yaw`` (``obj`` None: empty table)."""
    if obj is None:
        from dyngrasp.sim.scene import build_scene

        sc = build_scene(None, config=replace(gen.scene, timestep=gen.episode.timestep))
        d = sc.new_data()
    else:
        sc, d = dataset.settled_scene(obj, xy, yaw, gen)
    rig = TwinRig(sc, d, geometry, perturbation, rng=np.random.default_rng(seed))
    arm, hand, camera = rig.devices()
    return Devices(arm, hand, camera, sleep=rig.sleep, clock=lambda: rig.time), rig


@dataclass(frozen=True)
class RealRigConfig:
    """How to reach the lab's devices."""

    kinova_ip: str = "192.168.1.10"
    kinova_username: str = "admin"
    kinova_password: str = "admin"
    hand_port: str = "/dev/ttyACM0"
    hand_baudrate: int = 115200
    camera_serial: str = ""
    T_flange_hand: tuple | None = None  # 4 x 4: the hand's palm-centre frame on the Kinova flange (measured; required)


def open_real(cfg: RealRigConfig) -> Devices:
    """Connect to the Kinova arm, the serial hand and the RealSense camera (lazily imported
    backends; :class:`.interfaces.MissingDependency` names what is not installed)."""
    from .kortex import KortexArm
    from .realsense import RealSenseCamera
    from .serial_hand import SerialHand

    if cfg.T_flange_hand is None:
        raise ValueError("the real rig needs T_flange_hand (the notebook's flange_hand parameter): the hand's "
                         "palm-centre frame on the Kinova flange, measured on the mount")
    camera = RealSenseCamera(serial=cfg.camera_serial or None)
    hand = SerialHand(cfg.hand_port, baudrate=cfg.hand_baudrate)
    arm = KortexArm(cfg.kinova_ip, cfg.kinova_username, cfg.kinova_password,
                    T_flange_hand=tf.check(np.array(cfg.T_flange_hand, float), "T_flange_hand"))
    return Devices(arm, hand, camera, sleep=time.sleep, clock=time.monotonic)
