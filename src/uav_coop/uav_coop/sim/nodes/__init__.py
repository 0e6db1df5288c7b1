"""Each node's protocol as a plain object, without I/O (DESIGN.md §7, the "sans-I/O" style).

A protocol object takes an event (a message its node received, converted and checked; a
timer's expiry with the time it fired) and returns :class:`~uav_coop.sim.nodes.effects.Effects`:
the messages to send, on which topic, what it refused and why, what to log. It never reads a
clock, sleeps or publishes. The ROS nodes are the I/O around these objects; the in-process
runner (:mod:`uav_coop.sim.runner`) and the test scheduler (:mod:`uav_coop.sim.schedule`)
carry their messages between them in process.

- :class:`~uav_coop.sim.nodes.uav.UavProtocol`: one UAV (``uav_agent``);
- :class:`~uav_coop.sim.nodes.station.StationProtocol`: the ground station (``ground_planner``);
- :class:`~uav_coop.sim.nodes.world.WorldProtocol`: the world's side of the engine
  (``world_sim``): when a step begins, relays and ends, the deadlines, the pace.
"""
