"""A ROS domain of one's own on this machine, claimed as ROS 2's own tests claim one.

``domain_coordinator`` (the package launch_testing and ament use) holds domain ``d`` by
binding TCP port ``domain_coordinator.impl.PORT_BASE + d`` for as long as the claim lives;
nothing is sent. This module makes the same claim, on the loopback address only (a port
bound on any address conflicts with it both ways), so run_mission.sh, the tests, the benches
and any launch_testing run on this machine never pick one another's domain.

``python -m uav_coop_ros.domains`` claims one for a shell script: it prints the domain and
holds it until its standard input closes (the script exits, however it exits).

``python -m uav_coop_ros.domains --exec CMD ARGS...`` claims one and runs CMD in its place
with the claiming socket inherited (its descriptor in ``UAV_COOP_DOMAIN_FD``, the domain in
``UAV_COOP_DOMAIN`` and ``ROS_DOMAIN_ID``): every process CMD starts inherits it too, so the
domain stays claimed while any of them runs, even after CMD itself was killed (``kill -9``
of run_mission.sh leaves its nodes flying on the domain), and is free once the last ends.
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import socket
import sys
import time

from domain_coordinator.impl import PORT_BASE

#: domain_coordinator's range (its selector yields 1..100).
DOMAINS = range(1, 101)


def _bind(domain: int) -> socket.socket | None:
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        sock.bind(("127.0.0.1", PORT_BASE + domain))
    except OSError:
        sock.close()
        return None
    return sock


def claim_domain() -> tuple[int, socket.socket]:
    """A domain nobody else on this machine holds, and the socket that holds it (close it,
    or end the process, to give it back). Tried in a random order: claims made at once by
    many processes rarely meet."""
    for domain in random.Random(os.getpid() ^ time.monotonic_ns()).sample(DOMAINS, len(DOMAINS)):
        sock = _bind(domain)
        if sock is not None:
            return domain, sock
    raise RuntimeError(f"no free ROS domain in {DOMAINS.start}..{DOMAINS.stop - 1} (all claimed on this machine)")


def domain_is_claimed(domain: int) -> bool:
    """Whether someone on this machine holds ``domain`` (a test's or a mission's)."""
    sock = _bind(domain)
    if sock is None:
        return True
    sock.close()
    return False


def main(argv: list[str] | None = None) -> int:
    # A Ctrl-C before the command runs (run_mission.sh's re-run under the claim) ends it as
    # the shell would, with 130 and no traceback; exec resets the handler for the command.
    signal.signal(signal.SIGINT, lambda *_: os._exit(130))
    parser = argparse.ArgumentParser(
        prog="python -m uav_coop_ros.domains",
        description="Claim a free ROS domain on this machine (domain_coordinator's claim, on loopback): "
        "print it, then hold it until standard input closes; or, with --exec, run a command in this "
        "process's place that holds it, with every process it starts, until the last of them ends.",
    )
    parser.add_argument("--exec", dest="command", nargs=argparse.REMAINDER, help="CMD ARGS...: the command to run")
    args = parser.parse_args(argv)
    if args.command is not None and not args.command:
        parser.error("--exec: name the command to run")
    try:
        domain, sock = claim_domain()
    except RuntimeError as exc:
        print(f"uav_coop_ros.domains: {exc}", file=sys.stderr)
        return 1
    if args.command:
        sock.set_inheritable(True)
        env = {**os.environ, "UAV_COOP_DOMAIN": str(domain), "UAV_COOP_DOMAIN_FD": str(sock.fileno())}
        env["ROS_DOMAIN_ID"] = str(domain)
        try:
            os.execvpe(args.command[0], args.command, env)
        except OSError as exc:
            print(f"uav_coop_ros.domains: --exec {args.command[0]}: {exc.strerror or exc}", file=sys.stderr)
            return 127
    print(domain, flush=True)
    try:
        while sys.stdin.buffer.read(4096):
            pass  # whatever comes; the end of input is the signal
    except KeyboardInterrupt:
        pass
    sock.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
