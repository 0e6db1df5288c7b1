"""Refused messages: counted per topic and reason, logged once per reason and then at most
every few seconds, so that a flood of bad messages can neither crash a node nor drown its
log. Anyone on a ROS domain can publish; every node treats what arrives as untrusted."""

from __future__ import annotations

import time
from collections import Counter
from typing import Any


def reason_of(exc: Exception | str) -> str:
    """The part of a conversion error that names what was wrong (its field), without the
    values: ``"TeamMessage.cell: (99, 3) is not a cell..."`` -> ``"TeamMessage.cell"``."""
    text = str(exc)
    head = text.split(":", 1)[0].strip()
    return head if head and len(head) <= 80 else text[:80]


class Refusals:
    """Per ``(topic, reason)`` counts of refused messages, with rate-limited logging through
    ``logger`` (an rclpy logger, or anything with ``warning``)."""

    def __init__(self, logger: Any, every_s: float = 5.0) -> None:
        self.logger = logger
        self.every_s = every_s
        self.counts: Counter[tuple[str, str]] = Counter()
        self._logged: dict[tuple[str, str], float] = {}

    def refuse(self, topic: str, why: Exception | str) -> None:
        key = (topic, reason_of(why))
        self.counts[key] += 1
        now = time.monotonic()
        last = self._logged.get(key)
        if last is None or now - last >= self.every_s:
            self._logged[key] = now
            n = self.counts[key]
            again = "" if n == 1 else f" ({n} so far)"
            self.logger.warning(f"refused a message on {topic}{again}: {why}")

    def take(self, effects: Any, logger: Any) -> None:
        """What a protocol object said (:class:`uav_coop.sim.nodes.effects.Effects`): its
        refusals counted here, its log lines said through ``logger`` at their level."""
        for topic, why in effects.refused:
            self.refuse(topic, why)
        # One call site per severity: rclpy refuses a call site whose severity changes.
        for level, text in effects.log:
            if level == "error":
                logger.error(text)
            elif level == "warning":
                logger.warning(text)
            else:
                logger.info(text)

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def summary(self) -> str:
        """One line for the end of a mission ('' when nothing was refused)."""
        if not self.counts:
            return ""
        parts = ", ".join(f"{n} on {topic} ({reason})" for (topic, reason), n in sorted(self.counts.items()))
        return f"refused {self.total} messages: {parts}"
