"""Seeded chaos for a node's callbacks: each message waits a random delay before its
callback runs (parameters ``chaos_ms`` and ``chaos_seed``), so that a chaos mission tests
the protocol under timings a calm machine never shows. Off (``chaos_ms`` 0) it adds nothing.

A delayed message waits on a steady-clock timer, never in the callback (nothing blocks);
messages of one subscription keep their order, as a reliable DDS reader gives them, while
subscriptions overtake one another.
"""

from __future__ import annotations

import heapq
import random
import zlib
from collections.abc import Callable
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from uav_coop_ros.node_tools import Param

CHAOS_PARAMETERS = (
    Param("chaos_ms", 0.0, "delay each callback by a random 0..chaos_ms milliseconds (tests; 0: off)", 0.0, 10000.0),
    Param("chaos_seed", 0, "seed of the chaos delays (with chaos_ms)", 0, 2**31 - 1),
)
#: How often the node looks for delayed messages that are due (seconds).
POLL_S = 0.002


class CallbackChaos:
    """``later(callback)`` wraps a subscription's callback in the node's chaos."""

    def __init__(self, node: Node) -> None:
        self.max_s = float(node.get_parameter("chaos_ms").value) / 1e3
        # Each node its own stream of the one seed (its name tells them apart, in any process).
        seed = int(node.get_parameter("chaos_seed").value)
        self.rng = random.Random(seed * 1_000_003 + zlib.crc32(node.get_fully_qualified_name().encode()))
        self._clock = Clock(clock_type=ClockType.STEADY_TIME)
        self._due: list[tuple[int, int, Callable[[Any], None], Any]] = []
        self._seq = 0
        self._free: dict[int, int] = {}  # per callback: when its last message runs (ns)
        if self.max_s > 0:
            node.create_timer(POLL_S, self._run_due, clock=self._clock)

    def later(self, callback: Callable[[Any], None]) -> Callable[[Any], None]:
        if self.max_s <= 0:
            return callback

        def delayed(msg: Any) -> None:
            now = self._clock.now().nanoseconds
            at = max(now + int(self.rng.uniform(0.0, self.max_s) * 1e9), self._free.get(id(callback), 0))
            self._free[id(callback)] = at
            self._seq += 1
            heapq.heappush(self._due, (at, self._seq, callback, msg))

        return delayed

    def _run_due(self) -> None:
        now = self._clock.now().nanoseconds
        while self._due and self._due[0][0] <= now:
            _, _, callback, msg = heapq.heappop(self._due)
            callback(msg)
