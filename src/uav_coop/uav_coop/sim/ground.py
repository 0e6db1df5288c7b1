"""The ground station's radio: a store-and-forward repeater at a fixed cell.

Its links to the UAVs are a link class of their own (scenario ``ground.comms``): a ground
antenna may reach farther, or be as lossy as the UAVs' links. Every UAV report it hears it
repeats once, unchanged, in its next transmission to the whole team, so two UAVs out of
each other's range still learn each other's readings, state and plan when both reach the
station (one step later than a direct link would). Each transmission is one radio packet:
the channel keeps or drops it whole, and charges its whole size.

Per step ``k``: :meth:`GroundStation.transmit` (from step 1: at step 0 it has heard
nothing yet) is offered to the UAVs with their own reports; then the step's deliveries to
the station go to :meth:`GroundStation.receive`. The ROS ground node runs the same cycle.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Generic

from uav_coop.model import REPEAT_POLICIES
from uav_coop.search.kinematics import Cell
from uav_coop.sim.radio import GroundReport, R, ReceptionStats


@dataclass
class GroundStation(Generic[R]):
    """The repeater. ``station_id`` is its radio id (the team size), ``cell`` its place.

    ``repeat``: ``"once"`` repeats each heard report in the next transmission only.
    ``"freshest"`` (the default) also repeats, in every transmission, the freshest report
    heard from each UAV that sent nothing new: a UAV whose downlink lost the station's last
    packets gets every teammate's latest state and plan from the next packet that gets
    through, at the price of larger packets. Readings in superseded reports still travel
    only once; the senders' resend window covers them. With 50 % bursty loss and a
    12-step resend window, freshest takes PPP from 1.29x to 1.255x the steps of perfect
    links (``bench_olfo.py``).
    """

    station_id: int
    cell: Cell
    n_vehicles: int
    repeat: str = "freshest"
    seq: int = 0
    reception: dict[int, ReceptionStats] = field(default_factory=dict)
    repeated: int = 0  # UAV reports repeated so far
    _heard: list[R] = field(default_factory=list)
    _freshest: dict[int, R] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.repeat not in REPEAT_POLICIES:
            raise ValueError(f"repeat must be one of {', '.join(REPEAT_POLICIES)}, got {self.repeat!r}")
        if not self.reception:
            self.reception = {i: ReceptionStats() for i in range(self.n_vehicles)}

    def receive(self, report: R) -> bool:
        """A UAV report that reached the station. Returns ``False`` for a duplicate (a
        sequence number already heard from that sender), which is not repeated again."""
        sender, seq = int(report.sender), int(report.seq)
        if sender not in self.reception:
            raise ValueError(f"the ground station got a report from unknown sender {sender}")
        if not self.reception[sender].record(seq, int(report.step)):
            return False
        self._heard.append(report)
        freshest = self._freshest.get(sender)
        if freshest is None or int(report.step) > int(freshest.step):
            self._freshest[sender] = report
        return True

    def transmit(self, step: int) -> GroundReport[R]:
        """The station's transmission at ``step``: every report heard since the previous one
        (possibly none: it still beacons, which the UAVs' ground-link predictors count)."""
        relayed = list(self._heard)
        if self.repeat == "freshest":
            fresh = {int(r.sender) for r in self._heard}
            relayed += [r for sender, r in sorted(self._freshest.items()) if sender not in fresh]
        report = GroundReport(self.station_id, self.seq, step, self.cell, tuple(relayed))
        self.seq += 1
        self.repeated += len(relayed)
        self._heard = []
        return report

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.station_id,
            "cell": [self.cell[0] + 1, self.cell[1] + 1],
            "transmissions": self.seq,
            "repeated": self.repeated,
            "heard": {str(i): s.to_dict() for i, s in sorted(self.reception.items())},
        }
