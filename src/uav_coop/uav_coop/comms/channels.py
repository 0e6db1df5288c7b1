"""Channel models: whether one radio message on one directed link gets through, and when.

Each directed link (sender → receiver) has its own channel object with its own random
generators, seeded by ``(seed, sender, receiver[, model])``, so a link's fate depends only
on the messages offered to it, in order: the in-process runner and the ROS world relay,
offering the same messages, drop and delay the same ones. Models compose in a fixed order
(:meth:`CommsSpec.link`): range, bandwidth, the loss models, delay. A message passes when
every model lets it through, the first to refuse names the drop reason, and the delays add.

Models: perfect; range-limited disk; Bernoulli loss; Gilbert–Elliott bursty loss;
log-distance path loss with log-normal shadowing → packet error rate over the message
size; fixed or uniformly random delay in steps (messages may then arrive out of order);
a per-link bandwidth cap in bytes per step.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Drop reasons, as counted by the relay and reported in LinkStats.
DROP_RANGE = "range"
DROP_LOSS = "loss"
DROP_BANDWIDTH = "bandwidth"
DROP_RECEIVER_LOST = "receiver_lost"
DROP_REASONS = (DROP_RANGE, DROP_LOSS, DROP_BANDWIDTH, DROP_RECEIVER_LOST)


@dataclass(frozen=True)
class Transmission:
    """One message offered to one directed link."""

    sender: int
    receiver: int
    step: int
    distance: float  # between sender and receiver at sending, cells (Euclidean)
    size_bytes: int = 0


@dataclass(frozen=True)
class Verdict:
    """A link's decision on one message: dropped (``dropped`` names why) or delivered
    ``delay`` steps after the step it was sent in (0: in the same step)."""

    dropped: str | None = None
    delay: int = 0

    @property
    def delivered(self) -> bool:
        return self.dropped is None


DELIVERED = Verdict()


class Channel(ABC):
    """One directed link's model."""

    @abstractmethod
    def transmit(self, message: Transmission) -> Verdict: ...


class PerfectChannel(Channel):
    """Every message arrives at once (seed 001's assumption)."""

    def transmit(self, message: Transmission) -> Verdict:
        return DELIVERED


class DiskChannel(Channel):
    """Range-limited disk: delivered iff the distance is at most ``radius`` cells."""

    def __init__(self, radius: float) -> None:
        self.radius = radius

    def transmit(self, message: Transmission) -> Verdict:
        return DELIVERED if message.distance <= self.radius else Verdict(DROP_RANGE)


class BernoulliChannel(Channel):
    """Independent loss with probability ``loss`` per message, from the link's own generator."""

    def __init__(self, loss: float, rng: np.random.Generator) -> None:
        self.loss = loss
        self.rng = rng

    def transmit(self, message: Transmission) -> Verdict:
        return Verdict(DROP_LOSS) if self.rng.random() < self.loss else DELIVERED


@dataclass(frozen=True)
class GilbertElliottSpec:
    """Two-state bursty loss (Gilbert–Elliott). Per step, the link goes good → bad with
    probability ``p_good_to_bad`` and bad → good with ``p_bad_to_good``; a message is lost
    with ``loss_good`` or ``loss_bad`` depending on the state at its step. The long-run
    loss rate is ``π_g·loss_good + π_b·loss_bad`` with ``π_b = p_gb / (p_gb + p_bg)``; the
    mean burst (bad-state run) lasts ``1 / p_bad_to_good`` steps."""

    p_good_to_bad: float
    p_bad_to_good: float
    loss_good: float = 0.0
    loss_bad: float = 1.0

    @property
    def stationary_bad(self) -> float:
        return self.p_good_to_bad / (self.p_good_to_bad + self.p_bad_to_good)

    @property
    def mean_loss(self) -> float:
        bad = self.stationary_bad
        return (1.0 - bad) * self.loss_good + bad * self.loss_bad


class GilbertElliottChannel(Channel):
    """:class:`GilbertElliottSpec` on one link. The state runs on simulated steps, not on
    messages: between two messages ``g`` steps apart it makes ``g`` transitions (drawn in
    one go from the ``g``-step transition probability). The first message's state is
    drawn from the stationary distribution."""

    def __init__(self, spec: GilbertElliottSpec, rng: np.random.Generator) -> None:
        self.spec = spec
        self.rng = rng
        self.bad: bool | None = None
        self.step = 0

    def _advance_to(self, step: int) -> None:
        s = self.spec
        pi_bad = s.stationary_bad
        if self.bad is None:
            self.bad = bool(self.rng.random() < pi_bad)
        elif step > self.step:
            # P(bad after g steps | now) = π_b + (1{bad} − π_b)·(1 − p_gb − p_bg)^g
            decay = (1.0 - s.p_good_to_bad - s.p_bad_to_good) ** (step - self.step)
            p_bad = pi_bad + ((1.0 if self.bad else 0.0) - pi_bad) * decay
            self.bad = bool(self.rng.random() < p_bad)
        self.step = max(self.step, step)

    def transmit(self, message: Transmission) -> Verdict:
        self._advance_to(message.step)
        loss = self.spec.loss_bad if self.bad else self.spec.loss_good
        return Verdict(DROP_LOSS) if self.rng.random() < loss else DELIVERED


@dataclass(frozen=True)
class PathLossSpec:
    """Log-distance path loss with log-normal shadowing, and the packet error rate it
    implies. At distance ``d`` metres (``d`` cells × ``cell_size_m``, at least ``d0`` =
    ``reference_distance_m``):

    ``PL(d) = reference_loss_db + 10·exponent·log10(d / d0) + X``, ``X ~ N(0, shadowing_sigma_db²)``
    drawn per message; ``SNR = tx_power_dbm − PL(d) − noise_floor_dbm`` (dB);
    bit error rate of BPSK over AWGN ``BER = ½·erfc(√SNR_linear)``;
    ``PER = 1 − (1 − BER)^(8·size_bytes)``.

    The defaults (20 dBm, 40 dB at 1 m, exponent 2.7, σ 4 dB, −95 dBm noise, 10 m cells)
    put the 50 % loss of a 150-byte message near 52 cells."""

    tx_power_dbm: float = 20.0
    reference_loss_db: float = 40.0
    reference_distance_m: float = 1.0
    exponent: float = 2.7
    shadowing_sigma_db: float = 4.0
    noise_floor_dbm: float = -95.0
    cell_size_m: float = 10.0

    def snr_db(self, distance_cells: float, shadowing_db: float = 0.0) -> float:
        d = max(distance_cells * self.cell_size_m, self.reference_distance_m)
        path_loss = self.reference_loss_db + 10.0 * self.exponent * math.log10(d / self.reference_distance_m)
        return self.tx_power_dbm - path_loss - shadowing_db - self.noise_floor_dbm

    def packet_error_rate(self, distance_cells: float, size_bytes: int, shadowing_db: float = 0.0) -> float:
        snr = 10.0 ** (self.snr_db(distance_cells, shadowing_db) / 10.0)
        ber = 0.5 * math.erfc(math.sqrt(snr))
        return 1.0 - (1.0 - ber) ** (8 * max(size_bytes, 1))


class PathLossChannel(Channel):
    """:class:`PathLossSpec` on one link: one shadowing draw and one loss draw per message."""

    def __init__(self, spec: PathLossSpec, rng: np.random.Generator) -> None:
        self.spec = spec
        self.rng = rng

    def transmit(self, message: Transmission) -> Verdict:
        shadowing = float(self.rng.normal(0.0, self.spec.shadowing_sigma_db)) if self.spec.shadowing_sigma_db else 0.0
        per = self.spec.packet_error_rate(message.distance, message.size_bytes, shadowing)
        return Verdict(DROP_LOSS) if self.rng.random() < per else DELIVERED


@dataclass(frozen=True)
class DelaySpec:
    """Delivery delay in steps: uniform on the integers ``min_steps..max_steps`` (equal
    bounds: a fixed delay). With ``max_steps > min_steps`` messages can overtake each other."""

    min_steps: int = 0
    max_steps: int = 0


class DelayChannel(Channel):
    def __init__(self, spec: DelaySpec, rng: np.random.Generator) -> None:
        self.spec = spec
        self.rng = rng

    def transmit(self, message: Transmission) -> Verdict:
        lo, hi = self.spec.min_steps, self.spec.max_steps
        return Verdict(delay=lo if hi == lo else int(self.rng.integers(lo, hi + 1)))


class BandwidthChannel(Channel):
    """At most ``bytes_per_step`` bytes per step on this link: a message that would exceed
    what is left of its step's budget is dropped (a message larger than the budget always is)."""

    def __init__(self, bytes_per_step: int) -> None:
        self.bytes_per_step = bytes_per_step
        self.step = -1
        self.used = 0

    def transmit(self, message: Transmission) -> Verdict:
        if message.step != self.step:
            self.step, self.used = message.step, 0
        if self.used + message.size_bytes > self.bytes_per_step:
            return Verdict(DROP_BANDWIDTH)
        self.used += message.size_bytes
        return DELIVERED


class ComposedChannel(Channel):
    """All models in order; the first refusal wins (later models are not consulted, so a
    loss model draws only for messages that reached it); delays add."""

    def __init__(self, parts: list[Channel]) -> None:
        self.parts = parts

    def transmit(self, message: Transmission) -> Verdict:
        delay = 0
        for part in self.parts:
            verdict = part.transmit(message)
            if verdict.dropped is not None:
                return verdict
            delay += verdict.delay
        return Verdict(delay=delay) if delay else DELIVERED


@dataclass(frozen=True)
class CommsSpec:
    """The scenario's ``comms`` section. ``range`` in cells (``inf``: unlimited),
    ``loss`` the Bernoulli probability; the optional models as their specs;
    ``bandwidth_bytes_per_step`` ``None``: unlimited. The default is perfect communication."""

    range: float = math.inf
    loss: float = 0.0
    gilbert_elliott: GilbertElliottSpec | None = None
    path_loss: PathLossSpec | None = None
    delay: DelaySpec | None = None
    bandwidth_bytes_per_step: int | None = None

    @property
    def perfect(self) -> bool:
        return math.isinf(self.range) and self.loss == 0.0 and self.extras_absent

    @property
    def extras_absent(self) -> bool:
        return (
            self.gilbert_elliott is None
            and self.path_loss is None
            and (self.delay is None or self.delay.max_steps == 0)
            and self.bandwidth_bytes_per_step is None
        )

    @property
    def max_delay(self) -> int:
        return 0 if self.delay is None else self.delay.max_steps

    def link(self, seed: int, sender: int, receiver: int) -> Channel:
        """The channel of directed link ``sender → receiver``, seeded for that link only
        (one generator per model, so that adding a model does not shift another's draws)."""

        def rng(model: int) -> np.random.Generator:
            # The Bernoulli stream keeps its original seeding: (seed, sender, receiver).
            key = [seed, sender, receiver] if model == 0 else [seed, sender, receiver, model]
            return np.random.default_rng(key)

        parts: list[Channel] = []
        if not math.isinf(self.range):
            parts.append(DiskChannel(self.range))
        if self.bandwidth_bytes_per_step is not None:
            parts.append(BandwidthChannel(self.bandwidth_bytes_per_step))
        if self.loss > 0.0:
            parts.append(BernoulliChannel(self.loss, rng(0)))
        if self.gilbert_elliott is not None:
            parts.append(GilbertElliottChannel(self.gilbert_elliott, rng(1)))
        if self.path_loss is not None:
            parts.append(PathLossChannel(self.path_loss, rng(2)))
        if self.delay is not None and self.delay.max_steps > 0:
            parts.append(DelayChannel(self.delay, rng(3)))
        if not parts:
            return PerfectChannel()
        return parts[0] if len(parts) == 1 else ComposedChannel(parts)

    def describe(self) -> str:
        """One line for summaries, e.g. ``range 15 cells, Gilbert–Elliott loss 50 %``."""
        if self.perfect:
            return "perfect"
        parts = []
        if not math.isinf(self.range):
            parts.append(f"range {self.range:g} cells")
        if self.loss > 0:
            parts.append(f"Bernoulli loss {100 * self.loss:g} %")
        if self.gilbert_elliott is not None:
            ge = self.gilbert_elliott
            parts.append(
                f"Gilbert–Elliott loss {100 * ge.mean_loss:.3g} % (bursts of {1 / ge.p_bad_to_good:.3g} steps)"
            )
        if self.path_loss is not None:
            parts.append(
                f"path loss (exponent {self.path_loss.exponent:g}, σ {self.path_loss.shadowing_sigma_db:g} dB)"
            )
        if self.delay is not None and self.delay.max_steps > 0:
            lo, hi = self.delay.min_steps, self.delay.max_steps
            parts.append(f"delay {lo} steps" if lo == hi else f"delay {lo}-{hi} steps")
        if self.bandwidth_bytes_per_step is not None:
            parts.append(f"{self.bandwidth_bytes_per_step} bytes/step per link")
        return ", ".join(parts)

    def to_dict(self) -> dict[str, Any]:
        """The scenario-file form (see :func:`uav_coop.scenario.parse_scenario`)."""
        doc: dict[str, Any] = {"range": None if math.isinf(self.range) else self.range, "loss": self.loss}
        if self.gilbert_elliott is not None:
            doc["gilbert_elliott"] = dict(vars(self.gilbert_elliott))
        if self.path_loss is not None:
            doc["path_loss"] = dict(vars(self.path_loss))
        if self.delay is not None:
            doc["delay"] = {"min_steps": self.delay.min_steps, "max_steps": self.delay.max_steps}
        if self.bandwidth_bytes_per_step is not None:
            doc["bandwidth_bytes_per_step"] = self.bandwidth_bytes_per_step
        return doc
