"""Running a study's tasks: in local worker processes or on a Dask cluster, with every
finished task journalled to disk so that a killed sweep resumes where it stopped.

A task is ``(key, args)``: ``key`` a short JSON-able tuple naming it (``(config, level)``
for the Figure 6 study), ``args`` what the task function takes. A task returns its rows
(a list of flat dicts of numbers, strings and booleans). Rows never depend on where a task
ran, in which order tasks finished, or whether the sweep was resumed: every random choice
is seeded from the key, and rows go through JSON losslessly (floats by ``repr``).

The journal (:class:`Journal`) is one JSON line per finished task, appended and fsynced
as it finishes, under a first line naming the study by a fingerprint of everything that
decides its rows (the base scenario and the study's configuration, never the number of
workers or the scheduler). A sweep started locally can be resumed on a cluster and back.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import socket
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from uav_coop.model import Scenario

#: First line of a journal: ``{"format": JOURNAL_FORMAT, "study": <fingerprint>, ...}``.
JOURNAL_FORMAT = "uav_coop.sweep-journal/1"

Rows = list[dict[str, Any]]
TaskKey = tuple[Any, ...]


class SweepError(Exception):
    """A sweep cannot start or go on: a journal of another study, a cluster out of reach."""


def study_fingerprint(base: Scenario, config: Any, kind: str) -> str:
    """SHA-256 of what decides a study's rows: its kind, the base scenario (not where it was
    read from) and the configuration dataclass."""
    digest = hashlib.sha256(kind.encode())
    digest.update(pickle.dumps(replace(base, source="<memory>"), protocol=4))
    digest.update(json.dumps(asdict(config), sort_keys=True, default=repr).encode())
    return digest.hexdigest()


def _key(raw: Any) -> TaskKey:
    return tuple(raw)


@dataclass
class Journal:
    """``path``: the journal of study ``fingerprint`` (see the module docstring)."""

    path: Path
    fingerprint: str
    label: str = "study"

    def load(self) -> dict[TaskKey, Rows]:
        """The tasks a previous run of this study finished, by key ({} if there is no journal).

        A last line cut short (the run was killed while writing it) is dropped; any other
        damage, or a journal of another study, is a :class:`SweepError`: the journal is left
        as it is, never overwritten.
        """
        try:
            text = self.path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return {}
        except (OSError, UnicodeDecodeError) as exc:
            raise SweepError(f"{self.path}: cannot read this partial sweep ({exc})") from None
        complete = text.split("\n")[:-1]  # what follows the last newline is a cut line, or ""
        if not complete:
            return {}
        try:
            head = json.loads(complete[0])
        except json.JSONDecodeError:
            head = None
        if not isinstance(head, dict) or head.get("format") != JOURNAL_FORMAT:
            raise SweepError(
                f"{self.path}: line 1 is not a {JOURNAL_FORMAT} header; this file is not a partial "
                "sweep of uav_coop: move it away or give another --out"
            )
        if head.get("study") != self.fingerprint:
            raise SweepError(
                f"{self.path}: holds a partial {head.get('label', 'study')} of different settings "
                f"(scenario, configurations, levels, planners, options, seed or transport differ); to resume "
                "it, run the command that started it again; to start this one, give another --out or "
                "delete the file"
            )
        done: dict[TaskKey, Rows] = {}
        for number, line in enumerate(complete[1:], start=2):
            try:
                entry = json.loads(line)
                key, rows = _key(entry["task"]), entry["rows"]
                if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
                    raise TypeError("rows is not a list of objects")
            except (json.JSONDecodeError, KeyError, TypeError) as exc:
                raise SweepError(
                    f"{self.path}: line {number} is damaged ({exc}); delete the file to start over"
                ) from None
            done[key] = rows
        return done

    def start(self) -> None:
        """Ready the journal for appending: write the header if there is none yet, and cut
        off a line a killed run left half-written, so the next entry starts on its own line."""
        data = self.path.read_bytes() if self.path.exists() else b""
        whole = data[: data.rfind(b"\n") + 1]
        if not whole:
            head = {"format": JOURNAL_FORMAT, "study": self.fingerprint, "label": self.label}
            self._write(json.dumps(head) + "\n", mode="w")
        elif len(whole) < len(data):
            with self.path.open("r+b") as fh:
                fh.truncate(len(whole))
                os.fsync(fh.fileno())

    def append(self, key: TaskKey, rows: Rows) -> None:
        """One finished task, on disk before this returns."""
        self._write(json.dumps({"task": list(key), "rows": rows}) + "\n", mode="a")

    def _write(self, line: str, mode: str) -> None:
        with self.path.open(mode, encoding="utf-8") as fh:
            fh.write(line)
            fh.flush()
            os.fsync(fh.fileno())

    def remove(self) -> None:
        """The sweep is complete and its outputs are written: the journal is not needed."""
        self.path.unlink(missing_ok=True)


def scheduler_endpoint(address: str) -> tuple[str, int]:
    """``(host, port)`` of a scheduler address, ``tcp://host:port`` or ``host:port``;
    :class:`SweepError` naming what is wrong with it."""
    scheme, sep, rest = address.partition("://")
    if not sep:
        scheme, rest = "tcp", address
    if scheme != "tcp":
        raise SweepError(f"--scheduler {address}: expected tcp://HOST:PORT (Dask's default protocol), got {scheme}://")
    host, colon, port_text = rest.rpartition(":")
    host = host.strip("[]")  # an IPv6 host is written [::1]:8786
    if not colon or not host or not port_text.isdigit() or not 0 < int(port_text) < 65536:
        raise SweepError(f"--scheduler {address}: expected tcp://HOST:PORT with a port in 1-65535")
    return host, int(port_text)


def connect(address: str, timeout: float = 10.0) -> Any:
    """A ``distributed.Client`` of the scheduler at ``address`` (see :func:`scheduler_endpoint`);
    :class:`SweepError` naming the address if nothing answers there."""
    host, port = scheduler_endpoint(address)
    # A TCP probe first: it fails in milliseconds with the reason, where a Client retries
    # until its timeout and then, being collected, waits again to close.
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        raise SweepError(f"--scheduler {address}: nothing answers there ({exc.strerror or exc})") from None
    from distributed import Client

    try:
        target = f"tcp://{host}:{port}" if ":" not in host else f"tcp://[{host}]:{port}"
        return Client(target, timeout=f"{timeout}s", set_as_default=False)  # type: ignore[no-untyped-call]
    except (OSError, TimeoutError, ValueError) as exc:
        raise SweepError(f"--scheduler {address}: no Dask scheduler answers there ({exc})") from None


def run_tasks(
    function: Callable[..., Rows],
    tasks: Sequence[tuple[TaskKey, tuple[Any, ...]]],
    on_done: Callable[[TaskKey, Rows], None],
    workers: int = 1,
    client: Any = None,
    shared: tuple[Any, ...] = (),
) -> None:
    """``function(*shared, *args)`` for every task, ``on_done(key, rows)`` as each finishes
    (in the caller's process, in completion order).

    ``client``: a ``distributed.Client``; the ``shared`` arguments are scattered to its
    workers once. Else ``workers`` local processes (1: in this process).
    """
    if client is not None:
        from distributed import as_completed as dask_completed

        handles = client.scatter(list(shared), broadcast=True) if shared else []
        futures = {}
        for key, args in tasks:
            future = client.submit(function, *handles, *args, pure=False)
            futures[future] = key
        for future in dask_completed(list(futures), loop=client.loop):  # type: ignore[no-untyped-call]
            on_done(futures.pop(future), future.result())  # popped: the cluster may forget it
        return
    if workers == 1:
        for key, args in tasks:
            on_done(key, function(*shared, *args))
        return
    with ProcessPoolExecutor(max_workers=workers) as pool:
        local = {pool.submit(function, *shared, *args): key for key, args in tasks}
        for done in as_completed(local):
            on_done(local[done], done.result())


class Progress:
    """A progress line on stderr: redrawn in place on a terminal, every 10 % otherwise."""

    def __init__(self, total: int, label: str, enabled: bool = True) -> None:
        self.total, self.label, self.enabled = total, label, enabled
        self.done = 0
        self.start = time.perf_counter()
        self.tty = sys.stderr.isatty()
        self._last_decile = -1

    def advance(self, n: int = 1) -> None:
        self.done += n
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        eta = elapsed / self.done * (self.total - self.done) if self.done else 0.0
        width = 30
        filled = round(width * self.done / self.total)
        line = (
            f"{self.label} [{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} "
            f"{elapsed:5.1f}s elapsed, ~{eta:4.0f}s left"
        )
        if self.tty:
            print("\r" + line, end="" if self.done < self.total else "\n", file=sys.stderr, flush=True)
        else:
            decile = 10 * self.done // self.total
            if decile != self._last_decile:
                self._last_decile = decile
                print(line, file=sys.stderr, flush=True)


def run_journaled(
    function: Callable[..., Rows],
    keys: Sequence[TaskKey],
    missions_per_task: int,
    *,
    shared: tuple[Any, ...],
    journal: Journal | None,
    progress: bool,
    workers: int,
    client: Any = None,
) -> Rows:
    """``function(*shared, *key)`` for every key of a sweep (see :func:`run_tasks`), with a
    progress line over its missions; ``journal``: the keys it holds already are not run
    again (their rows are taken from it), and every finished task is appended to it. Rows
    in completion order: callers sort them."""
    done = journal.load() if journal is not None else {}
    wanted = set(keys)
    rows: Rows = [r for key, got in done.items() if key in wanted for r in got]
    bar = Progress(len(keys) * missions_per_task, "missions", progress)
    if rows and progress and journal is not None:
        print(f"resuming: {len(rows)} missions already in {journal.path}", file=sys.stderr)
        bar.advance(len(rows))
    if journal is not None:
        journal.start()

    def finished(key: TaskKey, got: Rows) -> None:
        if journal is not None:
            journal.append(key, got)
        rows.extend(got)
        bar.advance(len(got))

    todo = [(key, key) for key in keys if key not in done]
    try:
        run_tasks(function, todo, finished, workers=workers, client=client, shared=shared)
    except KeyboardInterrupt:
        if journal is not None:
            print(f"\nthe finished missions are in {journal.path}; the same command resumes the sweep", file=sys.stderr)
        raise
    return rows


def cluster_workers(client: Any) -> int:
    """How many tasks the cluster runs at once (its worker threads)."""
    return int(sum(client.nthreads().values())) or 1
