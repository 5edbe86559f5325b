"""The real hand over a serial link: a small, versioned command protocol and its host side.

The code speaks only this protocol; a lab's hand firmware implements it (the
:class:`ReferenceFirmware` here is an executable reference, and what the tests talk to).

Protocol version 1 (binary, big-endian)
---------------------------------------
Every message, both ways, is one frame::

    0xA5 | version (1) | command | length N | payload (N bytes) | CRC-16 (2 bytes)

The CRC is CRC-16/CCITT-FALSE (polynomial 0x1021, initial 0xFFFF) over ``version`` through
the payload. Motors are always listed in the order ``index, middle, ring, little, thumb_aa,
thumb_fe`` (the model's six actuators). A position is a ``uint16``: 0 is the motor's open end,
65535 its closed end (the firmware maps it to its encoder range).

======= ================ ===================================== =================================
command name             payload (host -> hand)                reply (hand -> host)
======= ================ ===================================== =================================
0x01    HELLO            none                                  0x81: version u8, motors u8, name
0x02    SET              6 x u16 target, u16 ramp (ms)         0x82: status u8 (0 = accepted)
0x03    READ             none                                  0x83: 6 x u16 position, 6 x i16
                                                               current (mA), flags u8
0x04    STOP             none                                  0x84: status u8; motors hold
======= ================ ===================================== =================================

``flags``: bit 0 moving, bit 1 fault (over-current or over-temperature; the firmware stops and
holds until the next SET). Any bad frame is answered ``0xEE`` with one byte: 1 bad CRC,
2 unknown command, 3 bad length, 4 bad version. A host never sends a SET before a HELLO has
returned version 1.
"""
from __future__ import annotations

import socket
import struct
import threading
import time

import numpy as np

from .interfaces import HAND_ACTUATORS, Hand, HandReading, HardwareError, require

START = 0xA5
VERSION = 1
HELLO, SET, READ, STOP = 0x01, 0x02, 0x03, 0x04
ERROR = 0xEE
REPLY = 0x80  # reply command = request | 0x80
N_MOTORS = len(HAND_ACTUATORS)
ERRORS = {1: "bad CRC", 2: "unknown command", 3: "bad length", 4: "bad version"}
PYSERIAL_HOW = "pip install pyserial (pinned in environment.lock: `make venv` installs it)"


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE."""
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def encode(command: int, payload: bytes = b"", version: int = VERSION) -> bytes:
    if len(payload) > 255:
        raise ValueError("payload longer than 255 bytes")
    body = bytes([version, command, len(payload)]) + payload
    return bytes([START]) + body + struct.pack(">H", crc16(body))


class ProtocolError(HardwareError):
    pass


def read_frame(read) -> tuple[int, int, bytes]:
    """One frame from ``read(n) -> bytes``: (version, command, payload); ProtocolError if bad."""
    b = read(1)
    while b and b[0] != START:  # resynchronise on the start byte
        b = read(1)
    if not b:
        raise ProtocolError("no answer from the hand (timeout)")
    head = read(3)
    if len(head) < 3:
        raise ProtocolError("truncated frame header")
    version, command, n = head
    rest = read(n + 2)
    if len(rest) < n + 2:
        raise ProtocolError("truncated frame")
    payload, (crc,) = rest[:n], struct.unpack(">H", rest[n:])
    if crc16(head + payload) != crc:
        raise ProtocolError("bad CRC in the hand's answer")
    return version, command, payload


def set_payload(targets: np.ndarray, ramp_s: float) -> bytes:
    t = np.asarray(targets, float)
    if t.shape != (N_MOTORS,) or not np.all(np.isfinite(t)) or t.min() < 0 or t.max() > 1:
        raise ValueError(f"SET needs {N_MOTORS} targets in [0, 1], got {t}")
    ramp_ms = int(round(1000 * ramp_s))
    if not 0 <= ramp_ms <= 65535:
        raise ValueError(f"ramp {ramp_s} s outside [0, 65.535] s")
    return struct.pack(f">{N_MOTORS}HH", *np.round(t * 65535).astype(int), ramp_ms)


def parse_read(payload: bytes) -> tuple[np.ndarray, np.ndarray, int]:
    """(positions [0, 1], currents [A], flags) of a READ reply."""
    fmt = f">{N_MOTORS}H{N_MOTORS}hB"
    if len(payload) != struct.calcsize(fmt):
        raise ProtocolError(f"READ reply of {len(payload)} bytes, expected {struct.calcsize(fmt)}")
    v = struct.unpack(fmt, payload)
    return np.array(v[:N_MOTORS]) / 65535.0, np.array(v[N_MOTORS:2 * N_MOTORS]) / 1000.0, int(v[-1])


class SerialHand(Hand):
    """The hand's firmware over a serial port (any pyserial URL: ``/dev/ttyACM0``, ``socket://host:port``)."""

    def __init__(self, port: str, baudrate: int = 115200, timeout_s: float = 0.5, port_factory=None):
        if port_factory is None:
            serial = require("serial", "serial hand", PYSERIAL_HOW)
            port_factory = lambda: serial.serial_for_url(port, baudrate=baudrate, timeout=timeout_s)  # noqa: E731
        self.port = port_factory()
        self.lock = threading.Lock()
        self.last = None
        version, payload = self._request(HELLO)
        if version != VERSION or not payload or payload[0] != VERSION or payload[1] != N_MOTORS:
            raise ProtocolError(f"the hand speaks protocol {payload[0] if payload else '?'} with "
                                f"{payload[1] if len(payload) > 1 else '?'} motors; this host speaks version "
                                f"{VERSION} with {N_MOTORS}")
        self.name = payload[2:].decode("ascii", "replace")
        self.last = self.read().positions

    def _request(self, command: int, payload: bytes = b"") -> tuple[int, bytes]:
        with self.lock:
            self.port.write(encode(command, payload))
            version, reply, data = read_frame(self.port.read)
        if version != VERSION:
            raise ProtocolError(f"the hand answered in protocol version {version}, this host speaks {VERSION}")
        if reply == ERROR:
            raise ProtocolError(f"the hand refused command 0x{command:02x}: "
                                f"{ERRORS.get(data[0] if data else 0, 'unknown error')}")
        if reply != command | REPLY:
            raise ProtocolError(f"answer 0x{reply:02x} to command 0x{command:02x}")
        return version, data

    def set_targets(self, targets: dict[str, float], duration_s: float) -> None:
        t = np.array(self.last, float)
        for a, v in targets.items():
            if a not in HAND_ACTUATORS:
                raise ValueError(f"unknown hand actuator {a!r}")
            t[HAND_ACTUATORS.index(a)] = v
        _, status = self._request(SET, set_payload(t, duration_s))
        if status != b"\x00":
            raise ProtocolError(f"the hand did not accept the set-points (status {status!r})")
        self.last = t
        deadline = time.monotonic() + duration_s + 2.0
        time.sleep(duration_s)
        while True:  # wait for the motors to settle (or a fault)
            pos, cur, flags = parse_read(self._request(READ)[1])
            if flags & 2:
                raise HardwareError("hand fault (over-current or over-temperature): the motors hold")
            if not flags & 1:
                return
            if time.monotonic() > deadline:
                self.stop()
                raise HardwareError(f"the hand's motors still move {duration_s + 2:.1f} s after the command: stopped")
            time.sleep(0.02)

    def read(self) -> HandReading:
        pos, cur, flags = parse_read(self._request(READ)[1])
        if flags & 2:
            raise HardwareError("hand fault (over-current or over-temperature)")
        return HandReading(positions=pos, efforts=cur, effort_unit="A", timestamp=time.monotonic())

    def stop(self) -> None:
        reset = getattr(self.port, "reset_input_buffer", None)
        if reset is not None:  # drop a reply an interrupt left half read
            reset()
        _, status = self._request(STOP)
        if status != b"\x00":
            raise ProtocolError(f"the hand did not confirm STOP (status {status!r})")

    def close(self) -> None:
        self.port.close()


class ReferenceFirmware:
    """The protocol's other end, in Python: motors that ramp linearly to their set-points.

    ``handle(frame) -> reply`` answers one frame; :meth:`serve` answers a TCP client (so that
    :class:`SerialHand` can talk to it through pyserial's ``socket://`` URL). A lab checks its
    firmware against the same tests.
    """

    name = b"dyngrasp-reference"

    def __init__(self, stall_current_a: float = 1.2):
        self.fault = False  # set it to play an over-current: READ reports the fault flag
        self.pos = np.zeros(N_MOTORS)
        self.start, self.target, self.t0, self.ramp = np.zeros(N_MOTORS), np.zeros(N_MOTORS), 0.0, 0.0
        self.stall = stall_current_a
        self.received: list[int] = []  # commands, in order (tests read it)

    def _now_pos(self) -> tuple[np.ndarray, bool]:
        s = 1.0 if self.ramp <= 0 else min(1.0, (time.monotonic() - self.t0) / self.ramp)
        return self.start + s * (self.target - self.start), s < 1.0

    def handle(self, frame: bytes) -> bytes:
        if len(frame) < 6 or frame[0] != START:
            return encode(ERROR, bytes([3]))
        version, command, n = frame[1], frame[2], frame[3]
        if len(frame) != 6 + n:
            return encode(ERROR, bytes([3]))
        payload, (crc,) = frame[4:4 + n], struct.unpack(">H", frame[4 + n:])
        if crc16(frame[1:4 + n]) != crc:
            return encode(ERROR, bytes([1]))
        if version != VERSION:
            return encode(ERROR, bytes([4]))
        self.received.append(command)
        if command == HELLO:
            return encode(HELLO | REPLY, bytes([VERSION, N_MOTORS]) + self.name)
        if command == SET:
            if n != 2 * N_MOTORS + 2:
                return encode(ERROR, bytes([3]))
            v = struct.unpack(f">{N_MOTORS}HH", payload)
            self.start, _ = self._now_pos()
            self.target, self.ramp, self.t0 = np.array(v[:N_MOTORS]) / 65535.0, v[-1] / 1000.0, time.monotonic()
            return encode(SET | REPLY, bytes([0]))
        if command == READ:
            pos, moving = self._now_pos()
            cur = np.where(moving, 0.3, 0.05) + self.stall * np.clip(self.target - pos, 0, 1)
            return encode(READ | REPLY, struct.pack(f">{N_MOTORS}H{N_MOTORS}hB",
                                                    *np.round(pos * 65535).astype(int),
                                                    *np.round(cur * 1000).astype(int),
                                                    int(moving) | (2 if self.fault else 0)))
        if command == STOP:
            self.start, _ = self._now_pos()
            self.target, self.ramp = self.start.copy(), 0.0
            return encode(STOP | REPLY, bytes([0]))
        return encode(ERROR, bytes([2]))

    def serve(self, host: str = "127.0.0.1", port: int = 0) -> tuple[int, threading.Thread]:
        """Answer one TCP client in a thread; returns (port, thread)."""
        srv = socket.socket()
        srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        srv.bind((host, port))
        srv.listen(1)

        def run():
            conn, _ = srv.accept()
            f = conn.makefile("rb")
            try:
                while True:
                    head = f.read(4)
                    if len(head) < 4:
                        return
                    rest = f.read(head[3] + 2)
                    conn.sendall(self.handle(head + rest))
            finally:
                conn.close()
                srv.close()

        th = threading.Thread(target=run, daemon=True)
        th.start()
        return srv.getsockname()[1], th
