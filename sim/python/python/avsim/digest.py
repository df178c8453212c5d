"""The trajectory digest of ``sim drive`` recomputed in Python.

Per step: the action (u8), the reward (f32), the event bits, terminated and truncated (u8
each), then the 128 policy floats (f32), all little-endian, hashed with 64-bit FNV-1a.
Written independently of the Rust code (``sim::digest::TrajectoryDigest``) so that a
trajectory driven through Gymnasium can be checked against the Rust loop.
"""

from __future__ import annotations

import struct

import numpy as np

_OFFSET = 0xCBF29CE484222325
_PRIME = 0x100000001B3
_MASK = (1 << 64) - 1


class TrajectoryDigest:
    """Running FNV-1a 64 digest of a trajectory."""

    def __init__(self) -> None:
        self.value = _OFFSET

    def update(self, data: bytes) -> None:
        """Hashes raw bytes."""
        h = self.value
        for b in data:
            h ^= b
            h = (h * _PRIME) & _MASK
        self.value = h

    def push(
        self,
        action: int,
        reward: float,
        events: int,
        terminated: bool,
        truncated: bool,
        policy: np.ndarray,
    ) -> None:
        """Adds one step as the Rust digest does."""
        head = struct.pack(
            "<BfBBB", int(action), reward, int(events), int(terminated), int(truncated)
        )
        self.update(head + np.ascontiguousarray(policy, dtype="<f4").tobytes())
