"""The transit phase (seed 000 §4): offline Pareto reference paths, online foraging
refinement by Dubins cars, and a pop-up threat that appears in flight, is detected only
when a UAV comes within its detection range, enters what the team knows and triggers a
replan of the remaining paths.

Three parts, like the search side's: :mod:`.world` (:class:`~.world.TransitWorld`, the truth;
the mission engine), :mod:`.agent` (:class:`~.agent.TransitAgent`, one UAV; the UAV node and
the in-process team) and :mod:`.station` (:class:`~.station.TransitStation`, the replan; the
ground node); :mod:`.planning` holds what they share (the known hazard, the offline plan,
the configurations), :mod:`.result` the record. Each UAV flies its
reference path smoothed into a Dubins-feasible curve (:mod:`uav_coop.planning.smoothing`).

The UAVs plan on what they know: the known hostile areas plus the pop-up areas' expected
hazard, and the pop-up threat once detected. They survive by the truth: the hostile areas
plus the threat from the step it appears.

Teammates: each UAV radios its pose every step through the scenario's channel models
(:class:`uav_coop.sim.relay.Relay`); in the foraging sums a UAV uses, for each teammate,
its last received pose (naive) or that pose flown on at constant speed and heading for
the steps since (OLFO's constant-velocity prediction, at most ``OLFO_MAX_STEPS``).

The pop-up threat, once detected: without a ground station (scenario ``ground:``) it is
known to all at once and every reference is replanned at once. With a station, the news
travels: the detecting UAV knows it at once (its J_i takes it), every UAV reports its pose
and what it knows to the station over its uplink, the station replans from the poses it
has when the first report of the threat reaches it, and from the next step on it sends the
current plan to every UAV in each packet (lost packets are made good by the next ones); a
UAV that receives a newer plan takes its own path and the threat. All over the links'
channel models.

Cells 0-based inside; results in the paper's 1-based coordinates, headings in degrees.
"""
