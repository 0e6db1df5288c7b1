"""The relay: the world's side of the radio. Offers each message to each receiver's link,
holds delayed messages until their delivery step, and keeps the ground truth of every
message: per message (sender, receiver, seq, sent step, delivered step or drop reason) and
per directed link (counts, inter-arrival intervals, age of information)."""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

from uav_coop.comms.channels import DROP_REASONS, DROP_RECEIVER_LOST, Channel, CommsSpec, Transmission
from uav_coop.search.kinematics import Cell

Payload = TypeVar("Payload")


@dataclass
class LinkCounts:
    sent: int = 0
    delivered: int = 0
    dropped: dict[str, int] = field(default_factory=lambda: dict.fromkeys(DROP_REASONS, 0))

    @property
    def in_flight(self) -> int:
        return self.sent - self.delivered - sum(self.dropped.values())

    def to_dict(self) -> dict[str, Any]:
        return {
            "sent": self.sent,
            "delivered": self.delivered,
            **{f"dropped_{k}": v for k, v in self.dropped.items()},
            "in_flight": self.in_flight,
        }


@dataclass
class MessageRecord:
    """The fate of one message on one directed link. ``delivered_step`` and ``dropped`` are
    both ``None`` while it is in flight (delayed) or if the mission ended first."""

    sender: int
    receiver: int
    seq: int
    sent_step: int
    delivered_step: int | None = None
    dropped: str | None = None


class Relay(Generic[Payload]):
    """Delivers radio messages between ``n`` vehicles (and a ground station) through
    per-link channels.

    Per step: :meth:`offer` each message sent in that step, then :meth:`collect` what is
    due at that step (delay 0 included). Messages due in the same step come in the order
    (sent step, sender), the order they were offered in.

    With ``ground`` (the ground links' model), node ``n_vehicles`` is the ground station:
    its links to and from every vehicle follow ``ground``, a link class of their own.
    """

    def __init__(self, spec: CommsSpec, seed: int, n_vehicles: int, ground: CommsSpec | None = None) -> None:
        self.spec = spec
        self.ground_spec = ground
        self.n_vehicles = n_vehicles
        self.ground_id: int | None = None if ground is None else n_vehicles
        self.links: dict[tuple[int, int], Channel] = {
            (s, r): spec.link(seed, s, r) for s in range(n_vehicles) for r in range(n_vehicles) if s != r
        }
        self.nodes = range(n_vehicles + (0 if ground is None else 1))
        if ground is not None:
            for v in range(n_vehicles):
                self.links[(v, n_vehicles)] = ground.link(seed, v, n_vehicles)
                self.links[(n_vehicles, v)] = ground.link(seed, n_vehicles, v)
        self.counts: dict[tuple[int, int], LinkCounts] = {key: LinkCounts() for key in self.links}
        self.records: list[MessageRecord] = []
        self._pending: list[tuple[int, int, int, int, MessageRecord, Payload]] = []  # heap
        self._order = 0
        self._arrivals: dict[tuple[int, int], list[tuple[int, int]]] = {key: [] for key in self.links}

    def offer(
        self,
        sender: int,
        step: int,
        positions: dict[int, Cell],
        receivers: Iterable[int],
        payload: Payload,
        lost: frozenset[int] = frozenset(),
        size_bytes: int = 0,
        seq: int = -1,
    ) -> list[int]:
        """Offer one message of ``sender``, sent at ``step``, to each receiver. Returns the
        receivers whose link accepted it (it arrives now or later, see :meth:`collect`).
        ``positions`` holds every node's cell at sending (the ground station's too);
        ``lost`` nodes receive nothing."""
        accepted = []
        src = positions[sender]
        for receiver in sorted(receivers):
            if receiver == sender:
                continue
            if (sender, receiver) not in self.links:
                raise ValueError(f"no radio link {sender} -> {receiver} (nodes 0..{len(self.nodes) - 1})")
            counts = self.counts[(sender, receiver)]
            counts.sent += 1
            record = MessageRecord(sender, receiver, seq, step)
            self.records.append(record)
            if receiver in lost:
                counts.dropped[DROP_RECEIVER_LOST] += 1
                record.dropped = DROP_RECEIVER_LOST
                continue
            message = Transmission(sender, receiver, step, math.dist(src, positions[receiver]), size_bytes)
            verdict = self.links[(sender, receiver)].transmit(message)
            if verdict.dropped is not None:
                counts.dropped[verdict.dropped] += 1
                record.dropped = verdict.dropped
                continue
            heapq.heappush(self._pending, (step + verdict.delay, step, sender, self._order, record, payload))
            self._order += 1
            accepted.append(receiver)
        return accepted

    def collect(self, step: int, lost: frozenset[int] = frozenset()) -> dict[int, list[Payload]]:
        """The messages due at ``step`` (or earlier and not yet collected), per receiver. A
        receiver lost by now gets nothing: its messages count as dropped, ``receiver_lost``."""
        due: dict[int, list[Payload]] = {}
        while self._pending and self._pending[0][0] <= step:
            _, sent, sender, _, record, payload = heapq.heappop(self._pending)
            counts = self.counts[(sender, record.receiver)]
            if record.receiver in lost:
                counts.dropped[DROP_RECEIVER_LOST] += 1
                record.dropped = DROP_RECEIVER_LOST
                continue
            counts.delivered += 1
            record.delivered_step = step
            self._arrivals[(sender, record.receiver)].append((step, sent))
            due.setdefault(record.receiver, []).append(payload)
        return due

    def totals(self) -> dict[str, int]:
        out = LinkCounts()
        for c in self.counts.values():
            out.sent += c.sent
            out.delivered += c.delivered
            for k, v in c.dropped.items():
                out.dropped[k] += v
        return out.to_dict()

    def link_timing(self, sender: int, receiver: int, end_step: int) -> dict[str, float | None]:
        """Inter-arrival intervals (steps between deliveries) and age of information (steps
        since the freshest delivered message was sent, over steps ``0..end_step`` once the
        first message arrived) of one directed link."""
        arrivals = [a for a in self._arrivals[(sender, receiver)] if a[0] <= end_step]
        if not arrivals:
            return {"intervals_mean": None, "intervals_max": None, "aoi_mean": None, "aoi_max": None}
        steps = sorted({a for a, _ in arrivals})
        gaps = [b - a for a, b in itertools.pairwise(steps)]
        freshest: dict[int, int] = {}
        for at, sent in arrivals:
            freshest[at] = max(freshest.get(at, sent), sent)
        ages, newest = [], None
        for k in range(steps[0], end_step + 1):
            if k in freshest:
                newest = freshest[k] if newest is None else max(newest, freshest[k])
            assert newest is not None
            ages.append(k - newest)
        return {
            "intervals_mean": round(sum(gaps) / len(gaps), 3) if gaps else None,
            "intervals_max": max(gaps) if gaps else None,
            "aoi_mean": round(sum(ages) / len(ages), 3),
            "aoi_max": max(ages),
        }

    def to_dict(self, end_step: int | None = None) -> list[dict[str, Any]]:
        rows = []
        for (s, r), c in sorted(self.counts.items()):
            row: dict[str, Any] = {"sender": s, "receiver": r, **c.to_dict()}
            if end_step is not None:
                row.update(self.link_timing(s, r, end_step))
            rows.append(row)
        return rows

    def records_to_dict(self) -> dict[str, list[Any]]:
        """Every message's record, as columns (compact in JSON)."""
        cols: dict[str, list[Any]] = {
            k: [] for k in ("sender", "receiver", "seq", "sent_step", "delivered_step", "dropped")
        }
        for rec in self.records:
            for k in cols:
                cols[k].append(getattr(rec, k))
        return cols
