"""The real depth camera: an Intel RealSense (D400 series) through ``pyrealsense2``.

``pyrealsense2`` (Intel's wheel, pinned in the ``hardware`` extra: 2.59.1.11053) has wheels for
CPython 3.10 to 3.14 on Linux x86_64 and on Windows x86_64 only; on an ARM computer (a Jetson)
or a Mac a lab builds librealsense from source with ``-DBUILD_PYTHON_BINDINGS=ON``. On Linux
the camera also needs Intel's udev rules (librealsense's ``scripts/setup_udev_rules.sh``).

The stream set-up follows librealsense's examples: depth (z16) and colour (rgb8) at 640 x 480,
30 fps; each depth frame goes through the library's post-processing chain in the documented
order (depth to disparity, spatial filter, temporal filter, disparity to depth, hole filling)
and is then aligned to the colour stream (``rs.align``), so the depth image has the colour
camera's intrinsics, read from the stream profile. Depth units come from the device's depth
scale. The returned depth is metric (metres), 0 where the sensor has no value.
"""
from __future__ import annotations

import numpy as np

from .interfaces import DepthCamera, DepthFrame, Intrinsics, require

REALSENSE_HOW = "pip install -e '.[hardware]' (pyrealsense2; Linux/Windows x86_64, CPython 3.10-3.14)"


def intrinsics_from_profile(rs_intrinsics, brown_conrady=None) -> Intrinsics:
    """Our :class:`Intrinsics` from an ``rs2_intrinsics`` (width, height, fx, fy, ppx, ppy, model,
    coeffs). Non-zero distortion is kept only in OpenCV's model (librealsense's
    ``distortion.brown_conrady``); another model with non-zero coefficients is refused."""
    i = rs_intrinsics
    coeffs = tuple(float(c) for c in getattr(i, "coeffs", (0.0,) * 5))
    if any(coeffs) and (brown_conrady is None or getattr(i, "model", None) != brown_conrady):
        raise ValueError(f"camera distortion model {getattr(i, 'model', '?')} with coefficients {coeffs} is not "
                         "OpenCV's (Brown-Conrady): use a stream without distortion or undistort it first")
    return Intrinsics(width=int(i.width), height=int(i.height), fx=float(i.fx), fy=float(i.fy),
                      cx=float(i.ppx), cy=float(i.ppy), distortion=coeffs)


class RealSenseCamera(DepthCamera):
    def __init__(self, serial: str | None = None, width: int = 640, height: int = 480, fps: int = 30,
                 warmup_frames: int = 30, rs=None):
        rs = rs or require("pyrealsense2", "RealSense camera", REALSENSE_HOW)
        self.rs = rs
        self.pipeline = rs.pipeline()
        cfg = rs.config()
        if serial:
            cfg.enable_device(serial)
        cfg.enable_stream(rs.stream.depth, width, height, rs.format.z16, fps)
        cfg.enable_stream(rs.stream.color, width, height, rs.format.rgb8, fps)
        profile = self.pipeline.start(cfg)
        self.depth_scale = float(profile.get_device().first_depth_sensor().get_depth_scale())
        self.align = rs.align(rs.stream.color)
        self.filters = [rs.disparity_transform(True), rs.spatial_filter(), rs.temporal_filter(),
                        rs.disparity_transform(False), rs.hole_filling_filter()]
        color = profile.get_stream(rs.stream.color).as_video_stream_profile()
        self.intrinsics = intrinsics_from_profile(color.get_intrinsics(), rs.distortion.brown_conrady)
        for _ in range(warmup_frames):  # auto-exposure settles; the temporal filter fills
            self._frames()

    def _frames(self):
        """The next frame set, depth post-processed (filters act on its depth), aligned to colour."""
        frames = self.pipeline.wait_for_frames()
        for f in self.filters:
            frames = f.process(frames).as_frameset()
        return self.align.process(frames)

    def capture(self) -> DepthFrame:
        frames = self._frames()
        depth = frames.get_depth_frame()
        z = np.asanyarray(depth.get_data()).astype(np.float32) * self.depth_scale
        return DepthFrame(depth=z, intrinsics=self.intrinsics, timestamp=frames.get_timestamp() / 1000.0)

    def capture_color(self) -> tuple[np.ndarray, Intrinsics]:
        c = np.asanyarray(self._frames().get_color_frame().get_data())
        grey = (0.299 * c[..., 0] + 0.587 * c[..., 1] + 0.114 * c[..., 2]).astype(np.uint8)
        return grey, self.intrinsics

    def close(self) -> None:
        self.pipeline.stop()
