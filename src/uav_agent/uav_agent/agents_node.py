"""Several UAV nodes in one process, on one executor (the ``agents_node`` console script)."""

from __future__ import annotations

import sys
from collections.abc import Callable

from rclpy.parameter import Parameter

from uav_agent.agent_node import USER_ERRORS, AgentNode
from uav_agent.parameters import parse_uav_ids
from uav_coop.search.planner_api import SharedNegotiation
from uav_coop_ros.node_tools import run_nodes


def main_many(args: list[str] | None = None) -> int:
    """Several UAV nodes (``uav<ID>``) in one process, on one executor:
    ``agents_node --uav-ids IDS --ros-args ...``; every other parameter is shared."""
    from rclpy.utilities import remove_ros_args

    argv = remove_ros_args(args if args is not None else sys.argv)[1:]
    if len(argv) != 2 or argv[0] != "--uav-ids":
        print(f"agents_node: expected --uav-ids IDS before --ros-args, got {argv}", file=sys.stderr)
        return 2
    try:
        ids = parse_uav_ids(argv[1])
    except ValueError as exc:
        print(f"agents_node: {exc}", file=sys.stderr)
        return 2

    # Every parameter but the id is shared, the planner's too: UAVs of this process whose
    # team views agree share one negotiation, as in process (the same plans, less work).
    negotiation = SharedNegotiation()

    def make(uav_id: int) -> Callable[[], AgentNode]:
        overrides = [Parameter("uav_id", value=uav_id)]
        return lambda: AgentNode(f"uav{uav_id}", negotiation=negotiation, parameter_overrides=overrides)

    return run_nodes("uav_agent", [make(i) for i in ids], lambda node: node.finished, USER_ERRORS, args, 0.5)


if __name__ == "__main__":
    sys.exit(main_many())
