"""Channel models: whether one radio message on one directed link gets through.

Each directed link (sender → receiver) has its own channel object with its own random
generator, seeded by ``(seed, sender, receiver)``, so a link's fate depends only on the
messages offered to it, in order: the in-process runner and the ROS world relay, offering
the same messages, drop the same ones. Models compose: a message passes when every model
lets it through, and the first to refuse names the drop reason.

Implemented here: perfect, range-limited disk, Bernoulli loss. Bursty (Gilbert–Elliott)
and distance-dependent loss, delay and bandwidth come with the intermittent-communication
issue, behind the same :class:`Channel` interface.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

#: Drop reasons, as counted by the relay and reported in LinkStats.
DROP_RANGE = "range"
DROP_LOSS = "loss"
DROP_RECEIVER_LOST = "receiver_lost"
DROP_REASONS = (DROP_RANGE, DROP_LOSS, DROP_RECEIVER_LOST)


@dataclass(frozen=True)
class Transmission:
    """One message offered to one directed link."""

    sender: int
    receiver: int
    step: int
    distance: float  # between sender and receiver at sending, cells (Euclidean)
    size_bytes: int = 0


class Channel(ABC):
    """One directed link's model. ``transmit`` returns ``None`` (delivered) or a drop reason."""

    @abstractmethod
    def transmit(self, message: Transmission) -> str | None: ...


class PerfectChannel(Channel):
    """Every message arrives (seed 001's assumption)."""

    def transmit(self, message: Transmission) -> str | None:
        return None


class DiskChannel(Channel):
    """Range-limited disk: delivered iff the distance is at most ``radius`` cells."""

    def __init__(self, radius: float) -> None:
        self.radius = radius

    def transmit(self, message: Transmission) -> str | None:
        return None if message.distance <= self.radius else DROP_RANGE


class BernoulliChannel(Channel):
    """Independent loss with probability ``loss`` per message, from the link's own generator."""

    def __init__(self, loss: float, rng: np.random.Generator) -> None:
        self.loss = loss
        self.rng = rng

    def transmit(self, message: Transmission) -> str | None:
        return DROP_LOSS if self.rng.random() < self.loss else None


class ComposedChannel(Channel):
    """All models in order; the first refusal wins (later models are not consulted, so a
    loss model draws only for messages that reached it)."""

    def __init__(self, parts: list[Channel]) -> None:
        self.parts = parts

    def transmit(self, message: Transmission) -> str | None:
        for part in self.parts:
            reason = part.transmit(message)
            if reason is not None:
                return reason
        return None


@dataclass(frozen=True)
class CommsSpec:
    """The scenario's ``comms`` section: ``range`` in cells (``inf``: unlimited) and the
    Bernoulli ``loss`` probability. The default is perfect communication."""

    range: float = math.inf
    loss: float = 0.0

    @property
    def perfect(self) -> bool:
        return math.isinf(self.range) and self.loss == 0.0

    def link(self, seed: int, sender: int, receiver: int) -> Channel:
        """The channel of directed link ``sender → receiver``, seeded for that link only."""
        parts: list[Channel] = []
        if not math.isinf(self.range):
            parts.append(DiskChannel(self.range))
        if self.loss > 0.0:
            parts.append(BernoulliChannel(self.loss, np.random.default_rng([seed, sender, receiver])))
        if not parts:
            return PerfectChannel()
        return parts[0] if len(parts) == 1 else ComposedChannel(parts)
