"""The real arm: a Kinova Gen3 / Gen3 Lite through Kinova's Kortex Python API (``kortex_api``).

``kortex_api`` is not on PyPI. A lab downloads Kinova's wheel (Kortex API 2.6.0:
``kortex_api-2.6.0.post3-py3-none-any.whl`` from Kinova's artifactory, linked from
github.com/Kinovarobotics/kortex, "api_python/examples/readme.md") and installs it into the
project's virtual environment with ``pip install --no-deps kortex_api-2.6.0.post3-py3-none-any.whl``
after ``pip install -e '.[hardware]'``: the wheel declares ``protobuf==3.5.1``, which does not
install on Python 3.11; the ``hardware`` extra pins ``protobuf==3.20.3`` (the newest 3.x the
generated Kortex messages load with), and ``--no-deps`` keeps pip from replacing it.

The code follows Kortex's documented pattern (its examples 102-Movement_high_level and
000-Getting_Started): a TCP transport and router on port 10000, a session
(``SessionManager.CreateSession``), ``BaseClient`` for actions and ``BaseCyclicClient`` for
feedback; single-level servoing; a ``reach_pose`` action (``ConstrainedPose``: the target
pose in metres and degrees, a ``CartesianSpeed`` constraint); a subscription to the action
notifications *before* ``ExecuteAction``, waiting for ``ACTION_END`` or ``ACTION_ABORT``; the
measured pose checked against the target when the action ends; ``Stop`` on any error or
interrupt, on a timeout, and when a guarded move feels more than its force
(``tool_external_wrench_force_*`` of the cyclic feedback, tared at the start of the move, over
several samples in a row); a move starts only in ``ARMSTATE_SERVOING_READY``; faults are only
cleared by an explicit :meth:`KortexArm.clear_faults`; whether a pose is reachable is asked of
Kortex's inverse kinematics (``ComputeInverseKinematics``, its example 111-kinematics).

Kortex's tool pose is the flange unless a tool transform is configured: keep the Web App's
tool configuration at zero and give the hand's mounting as ``T_flange_hand``; this module
converts between the hand frame (what the protocol commands) and the flange (what Kortex
moves). Orientations: Kortex's theta_x, theta_y, theta_z are extrinsic x-y-z Euler angles
in degrees (:func:`.transforms.euler_xyz_deg`).
"""
from __future__ import annotations

import threading
import time
from types import SimpleNamespace

import numpy as np

from . import transforms as tf
from .interfaces import Arm, ArmState, HardwareError, MoveResult, require

KORTEX_HOW = ("download Kinova's kortex_api wheel (Kortex API 2.6.0) and run "
              "`pip install -e '.[hardware]'` then `pip install --no-deps kortex_api-2.6.0.post3-py3-none-any.whl`")
TCP_PORT = 10000


def import_kortex() -> SimpleNamespace:
    """The Kortex modules this backend uses (lazily imported; MissingDependency if absent)."""
    require("kortex_api", "Kinova arm", KORTEX_HOW)
    from kortex_api.Exceptions.KServerException import KServerException
    from kortex_api.autogen.client_stubs.BaseClientRpc import BaseClient
    from kortex_api.autogen.client_stubs.BaseCyclicClientRpc import BaseCyclicClient
    from kortex_api.autogen.messages import Base_pb2, Common_pb2, Session_pb2
    from kortex_api.RouterClient import RouterClient, RouterClientSendOptions
    from kortex_api.SessionManager import SessionManager
    from kortex_api.TCPTransport import TCPTransport

    return SimpleNamespace(BaseClient=BaseClient, BaseCyclicClient=BaseCyclicClient, Base_pb2=Base_pb2,
                           Common_pb2=Common_pb2, Session_pb2=Session_pb2, RouterClient=RouterClient,
                           RouterClientSendOptions=RouterClientSendOptions, SessionManager=SessionManager,
                           TCPTransport=TCPTransport, KServerException=KServerException)


def reach_pose_action(Base_pb2, T_base_flange: np.ndarray, speed: float, name: str = "dyngrasp move"):
    """The Kortex ``Action`` that moves the tool (flange) to ``T_base_flange`` at ``speed`` m/s."""
    if not (np.isfinite(speed) and speed > 0):
        raise ValueError(f"speed must be positive, got {speed}")
    x, y, z, tx, ty, tz = tf.euler_xyz_deg(tf.check(T_base_flange, "target"))
    action = Base_pb2.Action()
    action.name = name
    action.application_data = ""
    pose = action.reach_pose.target_pose
    pose.x, pose.y, pose.z = x, y, z  # metres
    pose.theta_x, pose.theta_y, pose.theta_z = tx, ty, tz  # degrees
    action.reach_pose.constraint.speed.translation = float(speed)  # m/s
    return action


def feedback_pose(base_feedback) -> np.ndarray:
    """The tool (flange) pose of a ``BaseCyclic`` feedback's ``base`` part, as a transform."""
    b = base_feedback
    return tf.from_euler_xyz_deg(b.tool_pose_x, b.tool_pose_y, b.tool_pose_z, b.tool_pose_theta_x,
                                 b.tool_pose_theta_y, b.tool_pose_theta_z)


def feedback_wrench(base_feedback) -> np.ndarray:
    b = base_feedback
    return np.array([b.tool_external_wrench_force_x, b.tool_external_wrench_force_y, b.tool_external_wrench_force_z,
                     b.tool_external_wrench_torque_x, b.tool_external_wrench_torque_y, b.tool_external_wrench_torque_z],
                    float)


class KortexArm(Arm):
    """A Kinova Gen3 (or Gen3 Lite) over Kortex. ``modules`` replaces :func:`import_kortex` (tests)."""

    def __init__(self, ip: str = "192.168.1.10", username: str = "admin", password: str = "admin",
                 T_flange_hand: np.ndarray | None = None, action_timeout_s: float = 30.0, poll_s: float = 0.01,
                 position_tolerance: float = 0.005, angle_tolerance_deg: float = 2.0, force_samples: int = 3,
                 modules: SimpleNamespace | None = None, connect: bool = True):
        if T_flange_hand is None:
            raise ValueError("KortexArm needs T_flange_hand, the hand's palm-centre frame on the arm's flange "
                             "(measure the mount; identity would command the flange as if it were the palm)")
        self.k = modules or import_kortex()
        self.T_flange_hand = tf.check(T_flange_hand, "T_flange_hand")
        self.timeout, self.poll, self.tol = float(action_timeout_s), float(poll_s), float(position_tolerance)
        self.angle_tol = np.deg2rad(float(angle_tolerance_deg))
        self.force_samples = int(force_samples)
        self.ip = ip
        self._credentials = (username, password)
        self.transport = self.router = self.session = self.base = self.cyclic = None
        if connect:
            self.connect()

    def connect(self) -> None:
        k = self.k
        self.transport = k.TCPTransport()
        self.router = k.RouterClient(self.transport, k.RouterClient.basicErrorCallback)
        self.transport.connect(self.ip, TCP_PORT)
        info = k.Session_pb2.CreateSessionInfo()
        info.username, info.password = self._credentials
        info.session_inactivity_timeout = 10000  # ms
        info.connection_inactivity_timeout = 2000  # ms
        self.session = k.SessionManager(self.router)
        self.session.CreateSession(info)
        self.base = k.BaseClient(self.router)
        self.cyclic = k.BaseCyclicClient(self.router)
        mode = k.Base_pb2.ServoingModeInformation()
        mode.servoing_mode = k.Base_pb2.SINGLE_LEVEL_SERVOING
        self.base.SetServoingMode(mode)

    def close(self) -> None:
        if self.session is not None:
            opts = self.k.RouterClientSendOptions()
            opts.timeout_ms = 1000
            self.session.CloseSession(opts)
            self.session = None
        if self.transport is not None:
            self.transport.disconnect()
            self.transport = None

    # -- state
    def _fault(self) -> str:
        """"" when the arm is ready to move (``ARMSTATE_SERVOING_READY``), else its state's name."""
        st = self.base.GetArmState().active_state
        if st == self.k.Common_pb2.ARMSTATE_SERVOING_READY:
            return ""
        name = getattr(getattr(self.k.Common_pb2, "ArmState", None), "Name", None)
        return name(st) if name else f"arm state {st}"

    def state(self) -> ArmState:
        fb = self.cyclic.RefreshFeedback()
        T = feedback_pose(fb.base) @ self.T_flange_hand
        return ArmState(pose=T, fault=self._fault(), wrench=feedback_wrench(fb.base), timestamp=time.monotonic())

    def clear_faults(self) -> None:
        self.base.ClearFaults()

    def stop(self) -> None:
        self.base.Stop()

    def reachable(self, pose) -> bool:
        """Kortex's inverse kinematics for the flange pose, from the current joint angles."""
        x, y, z, tx, ty, tz = tf.euler_xyz_deg(tf.check(pose, "pose") @ tf.inv(self.T_flange_hand))
        ik = self.k.Base_pb2.IKData()
        p = ik.cartesian_pose
        p.x, p.y, p.z, p.theta_x, p.theta_y, p.theta_z = x, y, z, tx, ty, tz
        for a in self.base.GetMeasuredJointAngles().joint_angles:
            ik.guess.joint_angles.add().value = a.value
        try:
            self.base.ComputeInverseKinematics(ik)
        except self.k.KServerException:
            return False
        return True

    # -- motion
    def move_to(self, pose, speed: float, stop_force: float | None = None) -> MoveResult:
        k = self.k
        fault = self._fault()
        if fault:
            raise HardwareError(f"the arm is not ready to move ({fault}); if it is a fault, check why and clear "
                                "it explicitly with clear_faults()")
        T_target = tf.check(pose, "target")
        action = reach_pose_action(k.Base_pb2, T_target @ tf.inv(self.T_flange_hand), speed)
        done, events = threading.Event(), []

        def on_action(notification):
            ev = notification.action_event
            if ev == k.Base_pb2.ACTION_START:
                events.append(ev)
            elif events and ev in (k.Base_pb2.ACTION_END, k.Base_pb2.ACTION_ABORT):  # only after this action's start
                events.append(ev)
                events.append(getattr(notification, "abort_details", 0))
                done.set()

        t0 = time.monotonic()
        f0 = feedback_wrench(self.cyclic.RefreshFeedback().base)[:3]  # tare: payload and model bias
        handle = self.base.OnNotificationActionTopic(on_action, k.Base_pb2.NotificationOptions())
        stopped, over = False, 0
        try:
            self.base.ExecuteAction(action)
            while not done.wait(self.poll):
                if stop_force is not None:
                    f = feedback_wrench(self.cyclic.RefreshFeedback().base)[:3]
                    over = over + 1 if np.linalg.norm(f - f0) > stop_force else 0
                    if over >= self.force_samples:  # several samples in a row: not a sensor spike
                        self.base.Stop()
                        stopped = True
                        done.wait(1.0)  # the action ends (END or ABORT) before the pose is read
                        break
                if time.monotonic() - t0 > self.timeout:
                    self.base.Stop()
                    raise HardwareError(f"no end of the move after {self.timeout} s: stopped")
        except BaseException:
            self.base.Stop()  # any error, Ctrl-C or a notebook interrupt stops the arm
            raise
        finally:
            self.base.Unsubscribe(handle)
        if not stopped and len(events) >= 2 and events[-2] == k.Base_pb2.ACTION_ABORT:
            raise HardwareError(f"the arm aborted the move (ACTION_ABORT, abort details {events[-1]}): see the "
                                "Web App for the reason")
        Tm = self.state().pose
        err, ang = tf.error(Tm, T_target)
        if not stopped and (err > self.tol or ang > self.angle_tol):
            raise HardwareError(f"the move ended {1000 * err:.1f} mm and {np.rad2deg(ang):.1f} deg from its target "
                                f"(tolerance {1000 * self.tol:.0f} mm, {np.rad2deg(self.angle_tol):.0f} deg)")
        return MoveResult(reached=not stopped, stopped_by_force=stopped, pose=Tm, duration_s=time.monotonic() - t0)
