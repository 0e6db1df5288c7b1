"""What a protocol object returns for one event: messages to send, refusals, log lines."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

#: Log levels a protocol speaks in (a ROS node maps them to its logger's).
INFO, WARNING, ERROR = "info", "warning", "error"


@dataclass(frozen=True)
class Send:
    """One message to publish: on ``topic`` (a name of :mod:`uav_coop.protocol`, relative to
    the team's namespace), ``payload`` a core object its node converts to the ROS message."""

    topic: str
    payload: Any


@dataclass
class Effects:
    """The outcome of one event, in the order it happened."""

    sends: list[Send] = field(default_factory=list)
    #: ``(topic, why)``: a message refused, on the topic it came on (its node counts and logs it).
    refused: list[tuple[str, str]] = field(default_factory=list)
    #: ``(level, text)``: what the node says in its log.
    log: list[tuple[str, str]] = field(default_factory=list)

    def send(self, topic: str, payload: Any) -> None:
        self.sends.append(Send(topic, payload))

    def refuse(self, topic: str, why: object) -> None:
        self.refused.append((topic, str(why)))

    def say(self, level: str, text: str) -> None:
        self.log.append((level, text))

    def merge(self, other: Effects) -> Effects:
        self.sends += other.sends
        self.refused += other.refused
        self.log += other.log
        return self

    def on(self, topic: str) -> list[Any]:
        """The payloads sent on ``topic``, in order."""
        return [s.payload for s in self.sends if s.topic == topic]
