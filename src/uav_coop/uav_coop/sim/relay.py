"""The relay: the world's side of the radio. Offers each message to each receiver's link
and keeps the ground truth of every delivery and drop, per directed link."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from uav_coop.comms.channels import DROP_REASONS, DROP_RECEIVER_LOST, Channel, CommsSpec, Transmission
from uav_coop.search.kinematics import Cell


@dataclass
class LinkCounts:
    sent: int = 0
    delivered: int = 0
    dropped: dict[str, int] = field(default_factory=lambda: dict.fromkeys(DROP_REASONS, 0))

    def to_dict(self) -> dict[str, Any]:
        return {"sent": self.sent, "delivered": self.delivered, **{f"dropped_{k}": v for k, v in self.dropped.items()}}


class Relay:
    """Delivers radio messages between ``n`` vehicles through per-link channels."""

    def __init__(self, spec: CommsSpec, seed: int, n_vehicles: int) -> None:
        self.spec = spec
        self.links: dict[tuple[int, int], Channel] = {
            (s, r): spec.link(seed, s, r) for s in range(n_vehicles) for r in range(n_vehicles) if s != r
        }
        self.counts: dict[tuple[int, int], LinkCounts] = {key: LinkCounts() for key in self.links}

    def offer(
        self,
        sender: int,
        step: int,
        positions: dict[int, Cell],
        receivers: Iterable[int],
        lost: frozenset[int] = frozenset(),
        size_bytes: int = 0,
    ) -> list[int]:
        """Offer one message of ``sender`` to each receiver; return the receivers it reached.
        ``positions`` holds every vehicle's cell at sending; ``lost`` vehicles receive nothing."""
        delivered = []
        src = positions[sender]
        for receiver in sorted(receivers):
            if receiver == sender:
                continue
            counts = self.counts[(sender, receiver)]
            counts.sent += 1
            if receiver in lost:
                counts.dropped[DROP_RECEIVER_LOST] += 1
                continue
            dst = positions[receiver]
            message = Transmission(sender, receiver, step, math.dist(src, dst), size_bytes)
            reason = self.links[(sender, receiver)].transmit(message)
            if reason is None:
                counts.delivered += 1
                delivered.append(receiver)
            else:
                counts.dropped[reason] += 1
        return delivered

    def totals(self) -> dict[str, int]:
        out = LinkCounts()
        for c in self.counts.values():
            out.sent += c.sent
            out.delivered += c.delivered
            for k, v in c.dropped.items():
                out.dropped[k] += v
        return out.to_dict()

    def to_dict(self) -> list[dict[str, Any]]:
        return [{"sender": s, "receiver": r, **c.to_dict()} for (s, r), c in sorted(self.counts.items())]
