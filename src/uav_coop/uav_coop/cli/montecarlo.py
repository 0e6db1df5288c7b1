"""``uavcoop montecarlo``: the seed-001 Figure 6 study, or with ``--ranges``/``--losses`` the
communication sweep."""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time
from collections.abc import Iterator
from dataclasses import asdict
from typing import Any

from uav_coop.cli.common import UsageError, parse_numbers, parse_option, seed, workers
from uav_coop.outputs import out_lock, prepare_out
from uav_coop.scenario import load_scenario
from uav_coop.search.planners import available_planners, create_planner
from uav_coop.studies import sweep

#: The journal of a sweep in progress in ``--out`` (removed once its outputs are written).
JOURNAL_NAME = "runs.partial.jsonl"
COMMS_JOURNAL_NAME = "comms_runs.partial.jsonl"


def _workers(args: argparse.Namespace, missions: int) -> int:
    # More processes than cores or missions only costs forks; results never depend on it.
    cores = os.cpu_count() or 1
    return max(1, min(args.workers or cores, cores, missions))


@contextlib.contextmanager
def _executor(args: argparse.Namespace, missions: int) -> Iterator[tuple[int, Any, str]]:
    """(worker count, Dask client or None, a phrase for the banner) for this sweep."""
    if not args.scheduler:
        pool = _workers(args, missions)
        yield pool, None, f"{pool} local worker process(es)"
        return
    if args.workers:
        raise UsageError("--workers: the cluster decides how many; give --workers or --scheduler, not both")
    try:
        client = sweep.connect(args.scheduler)
    except sweep.SweepError as exc:
        raise UsageError(str(exc)) from None
    try:
        pool = sweep.cluster_workers(client)
        yield pool, client, f"the Dask cluster at {args.scheduler} ({pool} worker thread(s))"
    finally:
        client.close()


def comms_sweep(args: argparse.Namespace) -> int:
    from uav_coop.studies import comms_study as cs
    from uav_coop.studies import montecarlo as mc

    base = load_scenario("default" if args.scenario is None else args.scenario)
    try:
        planners = tuple(
            a
            for a in ("es,ppp,mppp" if args.planners is None else args.planners).split(",")
            if a.strip() and a.strip().lower() != "es"
        )
        planners = mc.check_planners(planners or ("ppp", "mppp"), available_planners())
        config = cs.CommsStudyConfig(
            n_configs=args.configs,
            level=args.level,
            ranges=parse_numbers(args.ranges, "--ranges") if args.ranges else cs.DEFAULT_RANGES,
            losses=parse_numbers(args.losses, "--losses") if args.losses else cs.DEFAULT_LOSSES,
            burst=args.burst,
            planners=planners,
            policies=tuple(p.strip() for p in args.teammates.split(",") if p.strip()),
            seed=args.seed,
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    n = config.n_configs * len(config.ranges) * len(config.losses) * len(config.planners) * len(config.policies)
    out = prepare_out(args.out)
    with out_lock(out), _executor(args, n) as (pool, client, where):
        journal = sweep.Journal(
            out / COMMS_JOURNAL_NAME, sweep.study_fingerprint(base, config, "comms"), "communication sweep"
        )
        journal.load()  # a journal of another study stops the run here, before any work
        print(
            f"Communication sweep: {config.n_configs} configurations x {len(config.ranges)} ranges x "
            f"{len(config.losses)} loss levels x {len(config.planners)} planners x {len(config.policies)} "
            f"policies = {n} missions on {where}",
            file=sys.stderr,
        )
        t0 = time.perf_counter()
        # Ctrl-C: run_journaled says where the finished missions are and how to resume
        rows = cs.run_comms_study(base, config, workers=pool, progress=not args.quiet, journal=journal, client=client)
        meta = {
            "scenario": base.name,
            "workers": pool,
            "scheduler": args.scheduler,
            "wall_seconds": round(time.perf_counter() - t0, 2),
            "missions": n,
        }
        written = cs.write_outputs(out, rows, config, meta, plots=not args.no_plots)
        journal.remove()
    print(cs.summary_markdown(cs.summarise(rows), asdict(config)))
    for path in written:
        print(f"wrote {path}")
    return 0


def planner_option_map(texts: list[str], planners: tuple[str, ...]) -> dict[str, dict[str, Any]]:
    """``--option`` values per planner: ``KEY=VALUE`` goes to every planner of the study but
    ES (which takes none), ``PLANNER.KEY=VALUE`` to that planner only."""
    out: dict[str, dict[str, Any]] = {}
    for text in texts:
        key, value = parse_option(text)
        prefix, dot, name = key.partition(".")
        if dot:
            if prefix.lower() not in planners:
                raise UsageError(
                    f"--option {text}: {prefix!r} is not one of this study's planners ({', '.join(planners)})"
                )
            out.setdefault(prefix.lower(), {})[name] = value
        else:
            for a in planners:
                if a != "es":
                    out.setdefault(a, {})[key] = value
    return out


def _study_config(
    args: argparse.Namespace,
    base: Any,
    levels: tuple[float, ...],
    planners: tuple[str, ...],
    per_planner: dict[str, dict[str, Any]],
    seed_value: int,
    min_separation: float,
) -> Any:
    """The study's :class:`~uav_coop.studies.montecarlo.MonteCarloConfig`, once ``--configs``
    and every planner's options have been checked on ``base`` (a bad option fails here, before
    any mission)."""
    from uav_coop.studies import montecarlo as mc

    if args.configs < 1:
        raise UsageError(f"--configs: must be at least 1, got {args.configs}")
    for a in planners:
        create_planner(a, base.public, **per_planner.get(a, {}))
    return mc.MonteCarloConfig(
        n_configs=args.configs,
        levels=levels,
        planners=planners,
        seed=seed_value,
        min_separation=min_separation,
        planner_options=per_planner,
    )


def family_study(args: argparse.Namespace) -> int:
    """``--family``: the Figure 6 study over named families (:mod:`uav_coop.studies.families`),
    one folder per family in ``--out`` and the table of them all."""
    import json

    from uav_coop.outputs import write_text
    from uav_coop.studies import families as fam
    from uav_coop.studies import montecarlo as mc

    for flag, given in (("--ranges/--losses", args.ranges or args.losses), ("--scenario", args.scenario is not None)):
        if given:
            raise UsageError(f"--family: each family has its own scenario and levels; {flag} does not apply")
    if args.transport == "ros" or args.scheduler:
        raise UsageError("--family runs in process on this machine (no --transport ros, no --scheduler)")
    try:
        families = fam.parse_families(args.family)
        levels = fam.FAMILY_LEVELS if args.levels is None else mc.parse_levels(args.levels)
        planners = mc.check_planners(
            (",".join(FAMILY_PLANNERS) if args.planners is None else args.planners).split(","), available_planners()
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    per_planner = planner_option_map(args.option, planners)
    seed_value = fam.SEED_SETS[args.seed_set]
    against = [p for p in ("es", "mppp") if p in planners]
    studies = []  # checked whole before --out is touched
    for family in families:
        base = fam.family_scenario(family)
        studies.append(
            (family, base, _study_config(args, base, levels, planners, per_planner, seed_value, family.min_separation))
        )
    out = prepare_out(args.out)
    rows: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    with out_lock(out):
        for n, (family, base, config) in enumerate(studies, 1):
            missions = args.configs * len(levels) * len(planners)
            pool = _workers(args, missions)
            folder = out / family.name
            folder.mkdir(parents=True, exist_ok=True)
            journal = sweep.Journal(
                folder / JOURNAL_NAME, sweep.study_fingerprint(base, config, "family"), "Monte Carlo"
            )
            journal.load()
            print(
                f"family {family.name} ({n}/{len(families)}, {args.seed_set} seeds): {family.description}; "
                f"{missions} missions on {pool} worker process(es)",
                file=sys.stderr,
            )
            f0 = time.perf_counter()
            family_runs = mc.run_montecarlo(base, config, workers=pool, progress=not args.quiet, journal=journal)
            summary = mc.summarise(family_runs, seed=config.seed)
            meta = mc.config_meta(base, config, pool, time.perf_counter() - f0, missions, family_runs)
            mc.write_outputs(folder, family_runs, summary, meta, plots=False)
            journal.remove()
            rows.extend(fam.family_rows(family, summary, meta["paired"], against))
        doc = {
            "format": "uav_coop.families/1",
            "seed_set": args.seed_set,
            "seed": seed_value,
            "configs": args.configs,
            "levels": list(levels),
            "planners": list(planners),
            "families": {f.name: asdict(f) | {"k_max": base.public.k_max} for f, base, _ in studies},
            "wall_seconds": round(time.perf_counter() - t0, 1),
            "rows": rows,
        }
        write_text(out / "families.json", json.dumps(doc, indent=1) + "\n")
        table = fam.families_markdown(rows, against)
        write_text(out / "families.md", table)
    print(table)
    print(f"wrote {out / 'families.json'} and {out / 'families.md'}")
    return 0


#: The planners of a family study unless --planners says otherwise.
FAMILY_PLANNERS = ("es", "mppp", "horizon", "guarded")


def command(args: argparse.Namespace) -> int:
    from uav_coop.studies import montecarlo as mc

    if args.family:
        return family_study(args)
    if args.seed_set != "test":
        raise UsageError("--seed-set chooses the seeds of a --family study; give --seed for another study")
    if args.ranges or args.losses:
        if args.transport == "ros":
            raise UsageError("--transport ros flies the Figure 6 study; the communication sweep runs in process")
        return comms_sweep(args)
    base = load_scenario("default" if args.scenario is None else args.scenario)
    try:
        levels = mc.parse_levels("0.5,1,1.5,2,2.5,3" if args.levels is None else args.levels)
        planners = mc.check_planners(
            ("es,ppp,mppp" if args.planners is None else args.planners).split(","), available_planners()
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    per_planner = planner_option_map(args.option, planners)
    config = _study_config(args, base, levels, planners, per_planner, args.seed, args.min_separation)
    mc.peak_centres(base.public, config, 0)  # fails fast if the peaks cannot be placed
    missions = args.configs * len(levels) * len(planners)
    task: Any = None  # the in-process run_task
    task_args: tuple[str, ...] = ()
    kind = "montecarlo"
    if args.transport == "ros":
        from uav_coop.studies import ros_transport

        if args.scheduler:
            raise UsageError("--transport ros runs its missions on this machine; it takes no --scheduler")
        try:
            script = ros_transport.find_run_mission()
        except sweep.SweepError as exc:
            raise UsageError(str(exc)) from None
        task, task_args, kind = ros_transport.run_task_ros, (str(script),), "montecarlo-ros"
    out = prepare_out(args.out)
    with out_lock(out), _executor(args, missions) as (pool, client, where):
        if args.transport == "ros":
            where += ", each mission a multi-process ROS mission (run_mission.sh) on its own domain"
        fingerprint = sweep.study_fingerprint(base, config, kind)
        journal = sweep.Journal(out / JOURNAL_NAME, fingerprint, "Monte Carlo")
        journal.load()  # a journal of another study stops the run here, before any work
        print(
            f"Monte Carlo: {args.configs} configurations x {len(levels)} levels x {len(planners)} planners "
            f"= {missions} missions on {where}",
            file=sys.stderr,
        )
        t0 = time.perf_counter()
        rows = mc.run_montecarlo(  # Ctrl-C: run_journaled says how to resume
            base,
            config,
            workers=pool,
            progress=not args.quiet,
            journal=journal,
            client=client,
            task=task,
            task_args=task_args,
        )
        wall = time.perf_counter() - t0
        summary = mc.summarise(rows, seed=config.seed)
        meta = mc.config_meta(base, config, pool, wall, missions, rows)
        meta["scheduler"] = args.scheduler
        meta["transport"] = args.transport
        written = mc.write_outputs(out, rows, summary, meta, plots=not args.no_plots)
        journal.remove()
    print(mc.summary_markdown(summary, meta))
    for path in written:
        print(f"wrote {path}")
    return 0


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def _finite_at_least(minimum: float) -> Any:
    """An argparse type: a finite number at least ``minimum``."""

    def check(text: str) -> float:
        value = _finite_float(text)
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum:g}, got {text!r}")
        return value

    return check


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    mcp = sub.add_parser(
        "montecarlo",
        help="the seed-001 Figure 6 Monte Carlo study",
        description="Run N random target configurations x uncertainty levels x planners in parallel worker "
        "processes (seed 001 §4.2). Each configuration draws peak centres at random (at least "
        "--min-separation apart) and one direction per target; at level u each true target is "
        "u peak widths from its centre. Writes runs.csv, summary.json, summary.md and "
        "Figure-6-style PNGs to --out. Every finished mission is journalled in --out/runs.partial.jsonl: "
        "run the same command again after an interruption and the sweep resumes where it stopped.",
    )
    mcp.add_argument(
        "--scenario",
        default=None,
        help="base scenario: grid, team, peak heights/widths, k_max (default: default)",
    )
    mcp.add_argument("--configs", type=int, default=50, help="random target configurations (default: %(default)s)")
    mcp.add_argument(
        "--levels",
        default=None,
        help="uncertainty levels u, comma-separated multiples of the peak width v (default: 0.5,1,1.5,2,2.5,3; "
        "with --family 0.5,1.5,3)",
    )
    mcp.add_argument(
        "--planners",
        "--algorithms",
        dest="planners",
        default=None,
        help="planners to compare (default: es,ppp,mppp; with --family es,mppp,horizon,guarded; "
        "`uavcoop planners` lists them)",
    )
    families = mcp.add_argument_group(
        "families",
        "With --family: the study over named families of missions (grid, team, starts, targets, peak width, "
        "links; docs/planners.md describes them), each in a folder of its own in --out, with families.json and "
        "families.md comparing every planner with ES and MPPP per family and level.",
    )
    from uav_coop.studies.families import FAMILIES

    families.add_argument(
        "--family", metavar="NAME[,NAME]", help=f"families to fly, comma-separated ({', '.join(FAMILIES)}), or all"
    )
    families.add_argument(
        "--seed-set",
        choices=("tune", "test"),
        default="test",
        help="tune: the configurations to choose options on; test: the ones to judge on (default: %(default)s)",
    )
    mcp.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="option for every non-ES planner, e.g. assignment=fixed, or for one planner, "
        "e.g. horizon.sharpness=8; repeatable",
    )
    mcp.add_argument("--seed", type=seed, default=0, help="seed of every random choice (default: %(default)s)")
    mcp.add_argument(
        "--min-separation",
        type=_finite_at_least(0.0),
        default=16.0,
        help="minimum distance between peak centres, cells (default: %(default)s)",
    )
    mcp.add_argument(
        "--workers",
        type=workers,
        default=None,
        help="worker processes (default: one per core, at most one per mission); results do not depend on it",
    )
    mcp.add_argument(
        "--transport",
        choices=("inprocess", "ros"),
        default="inprocess",
        help="inprocess (default): each mission in a worker process, no ROS; ros: each mission a real "
        "multi-process ROS mission (ros2_ws/run_mission.sh, a domain of its own, --workers at once); "
        "the rows are the same but for the planner timing column",
    )
    mcp.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the missions on the Dask cluster whose scheduler listens at ADDRESS (e.g. tcp://10.0.0.5:8786; "
        "start one with `dask scheduler` and `dask worker ADDRESS` where uav_coop is installed); "
        "the rows are the same as a local run's",
    )
    sweep = mcp.add_argument_group(
        "communication sweep",
        "With --ranges or --losses: the agents fly every configuration at one uncertainty level (--level) "
        "under each range and bursty loss level, with each teammate policy; writes comms_runs.csv, "
        "comms_summary.{json,md} and detection/steps-vs-range PNGs. ES is left out (it does not use the radio).",
    )
    sweep.add_argument(
        "--ranges", help="communication ranges, cells, comma-separated; inf: unlimited (e.g. 5,10,15,25,50,inf)"
    )
    sweep.add_argument("--losses", help="mean bursty loss levels in [0, 1), comma-separated (e.g. 0,0.25,0.5)")
    sweep.add_argument(
        "--burst", type=_finite_float, default=5.0, help="mean loss burst length, steps (default: %(default)s)"
    )
    sweep.add_argument(
        "--level", type=_finite_float, default=1.0, help="uncertainty level u of the sweep (default: %(default)s)"
    )
    sweep.add_argument("--teammates", default="naive,olfo", help="teammate policies to compare (default: %(default)s)")
    mcp.add_argument("--out", default="out/montecarlo", help="output folder (default: %(default)s)")
    mcp.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    mcp.add_argument("--quiet", action="store_true", help="no progress bar")
    mcp.set_defaults(func=command)
