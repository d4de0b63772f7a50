"""The cases on Dask distributed: a cluster, the code and the FMU on its workers, and the loop over the cases.

- :func:`open_client`: a ``LocalCluster`` (one single-threaded worker process per
  core) or the scheduler at an address.
- :func:`ship_package`: the ``cosim`` package, ``modelDescription.xml``, the native
  foot contact library and the FMU to the scheduler (which unpickles the tasks) and every worker of a remote
  cluster (Dask's ``UploadDirectory`` plugin: the nannies unpack it, put it on
  ``sys.path`` and restart their workers; a worker that joins later gets it too).
- :class:`DaskRunner`: submits the cases (as many in flight as the cluster has
  threads), yields each finished row, enforces each case's time limit (from
  the moment its task starts, which the task announces through a Dask event)
  by cancelling it and restarting its worker, and retries a case that raised,
  timed out or whose worker died, once. It writes nothing: the caller owns the
  loop and the results (:func:`cosim.sweep.study.run_study`).
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import shutil
import tempfile
import threading
import time
import uuid
import warnings
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator, Optional

from .case import UNFINISHED_STATUSES, Case, ResultRow
from .task import START_TOPIC, FmuRef, check_worker, run_case

#: s, a worker that dies this long after the runner restarted it (for another case's time limit) is not the
#: fault of the cases it held: they are resubmitted without using their retry
RESTART_GRACE_S = 120.0


@contextlib.contextmanager
def open_client(scheduler: Optional[str] = None, n_workers: Optional[int] = None, fmu: Optional[FmuRef] = None,
                ship: Optional[bool] = None):
    """A Dask client: on ``scheduler`` (an address such as ``tcp://127.0.0.1:8786``), else on a new LocalCluster
    of ``n_workers`` (default: the cores) single-threaded worker processes. ``ship`` (default: with a scheduler)
    uploads the package and the FMU to the workers."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        client = Client(scheduler, timeout=30)
        try:
            if ship is not False:
                ship_package(client, fmu)
            client.wait_for_workers(1, timeout=300)
            yield client
        finally:
            client.close()
        return
    n = n_workers or os.cpu_count() or 1
    # A worker death fails its task at once (KilledWorker): the runner records it and retries it once.
    # (The scheduler's HTTP routes move to a free port when 8787 is taken: no need to say so.)
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Port .* is already in use")
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR)
    client = Client(cluster)
    try:
        if ship:
            ship_package(client, fmu)
        yield client
    finally:
        client.close()
        cluster.close()


class WorkerEnvironmentError(RuntimeError):
    """Workers that cannot run a case, and why: said once, before any case runs."""


def check_workers(client, fmu: FmuRef) -> None:
    """WorkerEnvironmentError naming the workers of ``client`` that cannot run a case (:func:`check_worker`) and
    their reasons, each reason once; nothing when every worker can."""
    hint = ("; ship the package and the FMU to the workers (--ship, the default with --scheduler) or install "
            "cosim there with its native library (make native)")
    try:
        answers = client.run(check_worker, fmu, on_error="return")
    except Exception as e:  # the check itself did not reach them
        raise WorkerEnvironmentError(f"the workers cannot run a case: {type(e).__name__}: {e}{hint}") from e
    bad = {address: a for address, a in answers.items() if isinstance(a, BaseException)}
    if bad:
        reasons = sorted({f"{type(e).__name__}: {e}" for e in bad.values()})
        raise WorkerEnvironmentError(f"{len(bad)} of {len(answers)} workers cannot run a case "
                                     f"({', '.join(sorted(bad))}): {'; '.join(reasons)}{hint}")


def package_files(fmu: Optional[FmuRef] = None) -> dict[str, Path]:
    """What a worker needs, by the path it gets in the upload: the package's sources and data (the planner's
    excursion table), the model description
    (read by :mod:`cosim.fmi.contract`), the native foot contact (the default solver's; it goes where the
    shipped package looks for it, relative to its root: the workers must be of the client's platform) and
    the FMU as ``fmu/<sha>.fmu``."""
    from ..fmi.description import MODEL_DESCRIPTION, REPO_ROOT
    from ..plant.foot_contact import LIBRARY

    root = Path(__file__).resolve().parents[1]
    files = {str(Path("cosim") / p.relative_to(root)): p for p in sorted([*root.rglob("*.py"), *root.rglob("*.json")])
             if "__pycache__" not in p.parts}
    files["modelDescription.xml"] = MODEL_DESCRIPTION
    if LIBRARY.is_file():  # else a worker says what to build, as a local run does
        files[str(LIBRARY.relative_to(REPO_ROOT))] = LIBRARY
    if fmu is not None:
        files[f"fmu/{fmu.shipped_name()}"] = Path(fmu.path)
    return files


def ship_package(client, fmu: Optional[FmuRef] = None) -> str:
    """Uploads :func:`package_files` to every worker (restarting them); returns the folder's name there."""
    from distributed.diagnostics.plugin import UploadDirectory

    files = package_files(fmu)
    h = hashlib.sha256()
    for name, path in files.items():
        h.update(name.encode())
        h.update(path.read_bytes())
    name = f"cosim-pkg-{h.hexdigest()[:12]}"
    with tempfile.TemporaryDirectory(prefix="cosim-ship-") as tmp:
        stage = Path(tmp) / name
        for rel, src in files.items():
            dst = stage / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, dst)
        # mode "all": the scheduler unpickles the tasks too, so it must import cosim as well
        plugin = UploadDirectory(str(stage), restart_workers=True, update_path=True,
                                 skip_words=(".git", "__pycache__"), mode="all")
    client.register_plugin(plugin)
    return name


@dataclass
class Attempt:
    case: Case
    number: int  #: 1 for the first attempt
    dask_key: str
    first_error: str = ""
    requeued: int = 0  #: times resubmitted as a bystander of a deliberate restart


@dataclass
class RunnerEvent:
    """A row from the runner: ``final`` once the case is done, else an attempt that will be retried."""

    row: ResultRow
    final: bool


class DaskRunner:
    """Runs cases on ``client``'s cluster (see the module's docstring)."""

    def __init__(self, client, fmu: FmuRef, time_limit: Callable[[Case], float], retries: int = 1,
                 keep_dir: Optional[Path] = None, poll_s: float = 0.5):
        self.client = client
        self.fmu = fmu
        self.time_limit = time_limit
        self.retries = retries
        self.keep_dir = keep_dir
        self.poll_s = poll_s
        self._started: dict[str, tuple[str, float]] = {}  # dask key -> (worker, client time of the start)
        self._restarted: dict[str, float] = {}  # worker -> client time of a deliberate restart
        self._restarts: list[threading.Thread] = []

    def _on_start(self, event) -> None:
        _, msg = event
        self._started[msg["key"]] = (msg["worker"], time.time())

    def _capacity(self) -> int:
        try:
            return max(1, sum(self.client.nthreads().values()))
        except Exception:
            return 1

    def _submit(self, attempt: Attempt):
        keep = str(self.keep_dir / attempt.case.key) if self.keep_dir else None
        return self.client.submit(run_case, attempt.case, self.fmu, attempt.dask_key, keep,
                                  key=attempt.dask_key, pure=False)

    def run(self, cases: list[Case]) -> Iterator[RunnerEvent]:
        from distributed import wait

        self.client.subscribe_topic(START_TOPIC, self._on_start)
        pending = deque(Attempt(c, 1, _dask_key(c, 1)) for c in cases)
        inflight: dict = {}
        try:
            while pending or inflight:
                capacity = self._capacity()
                while pending and len(inflight) < capacity:
                    a = pending.popleft()
                    inflight[self._submit(a)] = a
                try:
                    done, _ = wait(list(inflight), timeout=self.poll_s, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    done = set()
                for f in done:
                    a = inflight.pop(f)
                    row = self._row_of(f, a)
                    if row is None:  # a bystander of a deliberate restart: again, same attempt
                        pending.appendleft(Attempt(a.case, a.number, _dask_key(a.case, a.number), a.first_error,
                                                   a.requeued + 1))
                        continue
                    yield from self._settle(a, row, pending)
                now = time.time()
                for f, a in list(inflight.items()):
                    start = self._started.get(a.dask_key)
                    limit = self.time_limit(a.case)
                    if start is None or f.done() or now - start[1] <= limit:
                        continue
                    del inflight[f]
                    f.cancel()
                    self._restart(start[0])
                    row = ResultRow(a.case.key, a.case.as_dict(), "timeout",
                                    reason=f"ran past its time limit of {limit:g} s (worker {start[0]} restarted)",
                                    computing_s=now - start[1], worker=start[0])
                    yield from self._settle(a, row, pending)
        finally:
            for f in inflight:
                f.cancel()
            for t in self._restarts:
                t.join(timeout=150)
            with contextlib.suppress(Exception):
                self.client.unsubscribe_topic(START_TOPIC)

    def _restart(self, worker: str) -> None:
        """Restarts ``worker`` through its nanny, in a thread: the loop goes on meanwhile (other cases' time
        limits, finished rows)."""
        self._restarted[worker] = time.time()

        def restart():
            try:
                self.client.restart_workers([worker], timeout=120, raise_for_error=False)
            except Exception as e:  # no nanny (a worker started with --no-nanny): it stays busy
                logging.getLogger(__name__).warning("could not restart worker %s: %s", worker, e)

        t = threading.Thread(target=restart, name=f"restart {worker}", daemon=True)
        t.start()
        self._restarts.append(t)

    def _row_of(self, f, a: Attempt) -> Optional[ResultRow]:
        if f.status == "finished":
            return ResultRow.from_json(f.result())
        exc = f.exception() if f.status == "error" else None
        worker = self._started.get(a.dask_key, ("", 0.0))[0]
        if type(exc).__name__ == "KilledWorker":
            recent = [w for w, t in self._restarted.items() if time.time() - t < RESTART_GRACE_S]
            if a.requeued < 2 and (worker in recent or (not worker and recent)):
                return None
            return ResultRow(a.case.key, a.case.as_dict(), "worker-died",
                             reason=f"its worker process died ({worker or 'before it started'}): {exc}",
                             worker=worker)
        return ResultRow(a.case.key, a.case.as_dict(), "error",
                         reason=f"{type(exc).__name__}: {exc}" if exc else f"task {f.status}", worker=worker)

    def _settle(self, a: Attempt, row: ResultRow, pending: deque) -> Iterator[RunnerEvent]:
        row.attempts = a.number
        row.first_error = a.first_error
        if row.status in UNFINISHED_STATUSES and a.number <= self.retries:
            yield RunnerEvent(row, final=False)
            pending.append(Attempt(a.case, a.number + 1, _dask_key(a.case, a.number + 1),
                                   a.first_error or row.reason))
            return
        yield RunnerEvent(row, final=True)


def _dask_key(case: Case, attempt: int) -> str:
    return f"cosim-case-{case.key}-a{attempt}-{uuid.uuid4().hex[:8]}"
