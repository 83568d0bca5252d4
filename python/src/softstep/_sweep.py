"""Parameter sweeps: a grid over scenes, scene overrides, integrators and steps, one table row a
cell (the spec format ``softstep-sweep/1`` of ``softstep sweep``; see ``docs/python.md``).

The engine's cell runner (``softstep::lab::sweep``) runs every cell; this module only hands out
chunks of cell indices: to local threads (the engine's own thread pool, the GIL released), to
local processes, to a Dask cluster (``client=``) or to Ray (``backend="ray"``), where each worker
parses the spec once.
"""

from __future__ import annotations

import csv
import functools
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any, Dict, Iterable, List, Optional, Sequence, Union

from . import _softstep

Spec = Union[Dict[str, Any], str, "os.PathLike[str]"]


class Table:
    """The results of a sweep: one row per cell, in grid order, as columns.

    ``columns`` maps each column name (``Table.names`` order: index, scene, integrator, dt,
    duration, one per override path, mode, verdict, exploded_at, failed_at,
    largest_stable_step, energy_error, steps, force_evaluations, wall_seconds) to a list; an
    absent value is None. ``wall_seconds`` (the attribute) is the whole sweep's.
    """

    def __init__(self, names: List[str], columns: Dict[str, list], wall_seconds: float):
        self.names = names
        self.columns = columns
        self.wall_seconds = wall_seconds

    def __len__(self) -> int:
        return len(self.columns[self.names[0]])

    def __getitem__(self, name: str) -> list:
        return self.columns[name]

    def rows(self) -> Iterable[Dict[str, Any]]:
        """The rows as dicts."""
        for i in range(len(self)):
            yield {n: self.columns[n][i] for n in self.names}

    def to_arrow(self):
        """A ``pyarrow.Table`` (needs pyarrow)."""
        import pyarrow as pa

        return pa.table({n: self.columns[n] for n in self.names})

    def to_pandas(self):
        """A ``pandas.DataFrame`` (needs pyarrow and pandas)."""
        return self.to_arrow().to_pandas()

    def write_csv(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Writes the table as CSV (absent values empty), atomically."""
        _atomic(path, "w", lambda f: _csv(self, f))

    def write_parquet(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Writes the table as Parquet (needs pyarrow), atomically."""
        import pyarrow.parquet as pq

        _atomic(path, "wb", lambda f: pq.write_table(self.to_arrow(), f))

    def __repr__(self) -> str:
        verdicts: Dict[str, int] = {}
        for v in self.columns["verdict"]:
            verdicts[v] = verdicts.get(v, 0) + 1
        return f"Table({len(self)} rows, {verdicts}, {self.wall_seconds:.3f} s)"


def _csv(table: Table, f) -> None:
    w = csv.writer(f, lineterminator="\n")
    w.writerow(table.names)
    # The csv module writes None as an empty field: the rows go out as they are.
    w.writerows(zip(*(table.columns[n] for n in table.names)))


def _atomic(path, mode: str, write) -> None:
    """Writes to a temporary sibling, renamed into place only when complete."""
    path = Path(path)
    temp = path.with_name(f".{path.name}.partial-{os.getpid()}")
    try:
        with open(temp, mode, **({"newline": ""} if "b" not in mode else {})) as f:
            write(f)
        os.replace(temp, path)
    finally:
        if temp.exists():
            temp.unlink()


def _error(origin: str, path: str, problem: str) -> _softstep.SceneError:
    """A :class:`softstep.SceneError` with its fields, as the engine's."""
    e = _softstep.SceneError(f"{origin}: {path + ': ' if path else ''}{problem}")
    e.origin, e.path, e.problem = origin, path, problem
    return e


def _load(spec: Spec) -> _softstep.Sweep:
    """The checked spec: a dict (scenes may be :class:`softstep.Scene` objects) or a file."""
    if isinstance(spec, dict):
        d = dict(spec)
        d["scenes"] = [s.to_dict() if isinstance(s, _softstep.Scene) else s for s in d.get("scenes", [])]
        try:
            text = json.dumps(d)
        except (TypeError, ValueError) as e:
            raise _error("the sweep spec", "", f"not JSON data: {e}") from None
        return _softstep.Sweep(text, "the sweep spec", os.getcwd())
    path = Path(spec)
    try:
        text = path.read_text()
    except OSError as e:
        raise _error(str(path), "", f"cannot read: {e}") from None
    return _softstep.Sweep(text, str(path), str(path.parent))


@functools.lru_cache(maxsize=4)
def _parsed(text: str) -> _softstep.Sweep:
    return _softstep.Sweep(text)


def run_chunk(spec_json: str, indices: Sequence[int]) -> Dict[str, list]:
    """The rows of cells ``indices`` of the inline spec ``spec_json``: the task a process or a
    Dask worker runs (the spec is parsed once per process)."""
    return _parsed(spec_json).rows(list(indices), 1)


def _chunks(n: int, size: int) -> List[range]:
    return [range(i, min(i + size, n)) for i in range(0, n, size)]


def _merge(names: List[str], parts: Iterable[Dict[str, list]]) -> Dict[str, list]:
    out: Dict[str, list] = {n: [] for n in names}
    for p in parts:
        for n in names:
            out[n].extend(p[n])
    return out


def sweep(
    spec: Spec,
    *,
    client: Any = None,
    backend: str = "threads",
    workers: Optional[int] = None,
    chunk: Optional[int] = None,
    progress: bool = False,
    out: Union[str, "os.PathLike[str]", None] = None,
) -> Table:
    """Runs every cell of a sweep spec and returns the :class:`Table`.

    ``spec``: a dict in the ``softstep-sweep/1`` format (its ``scenes`` may hold preset names,
    scene files or :class:`softstep.Scene` objects) or the path of a spec file; a bad spec
    raises :class:`softstep.SceneError` naming the field before anything runs.

    Where the cells run: ``client`` (a ``dask.distributed.Client``) sends chunks of ``chunk``
    cells (default: two chunks a worker) to its workers; otherwise ``backend="threads"``
    (default: the engine's thread pool, ``workers`` threads, default every core),
    ``"processes"`` (a local process pool) or ``"ray"`` (Ray tasks, when Ray is installed: the
    cluster ``ray.init`` connected to, else a local one of ``workers`` CPUs started here).
    Ctrl-C stops a local sweep between chunks. ``progress=True`` shows a tqdm bar. ``out``: also
    write the table, as Parquet for a ``.parquet`` name, else CSV.
    """
    s = _load(spec)
    n = len(s)
    names = s.columns
    started = time.perf_counter()
    if client is not None:
        nworkers = max(1, len(client.scheduler_info().get("workers", {})))
        # Two chunks a worker (default): each task costs the scheduler a round trip and its rows
        # a transfer back; on a 2-worker LocalCluster 10,000 box-good cells take 0.39 s in 2 or 4
        # chunks against 0.41 in 8 and 0.43 in 16, and two still let a fast worker take over.
        size = chunk or max(1, -(-n // (2 * nworkers)))
        text = s.to_json()
        shared = client.scatter(text, broadcast=True)
        futures = client.map(run_chunk, [shared] * len(_chunks(n, size)), _chunks(n, size), pure=False)
        parts = _collect(futures, n, progress, client=client)
    elif backend == "processes":
        nworkers = workers or os.cpu_count() or 1
        size = chunk or max(1, -(-n // (4 * nworkers)))
        text = s.to_json()
        with ProcessPoolExecutor(nworkers) as pool:
            parts = _collect(
                [pool.submit(run_chunk, text, c) for c in _chunks(n, size)], n, progress
            )
    elif backend == "threads":
        threads = workers or os.cpu_count() or 1
        size = chunk or max(threads, min(1000, -(-n // 8)))
        bar = _bar(n, progress)
        parts = []
        try:
            for c in _chunks(n, size):
                parts.append(s.rows(list(c), threads))
                if bar is not None:
                    bar.update(len(c))
        finally:
            if bar is not None:
                bar.close()
    elif backend == "ray":
        parts = _ray(s.to_json(), n, workers, chunk, progress)
    else:
        raise _error(
            "argument", "backend", f'expected "threads", "processes" or "ray" (or a Dask client=), got {backend!r}'
        )
    table = Table(names, _merge(names, parts), time.perf_counter() - started)
    if out is not None:
        if str(out).endswith(".parquet"):
            table.write_parquet(out)
        else:
            table.write_csv(out)
    return table


def _ray(text: str, n: int, workers: Optional[int], chunk: Optional[int], progress: bool) -> List[Dict[str, list]]:
    """Chunks of cells as Ray tasks: the spec put in the object store once, the rows in order."""
    try:
        import ray
    except ImportError:
        raise _error("argument", "backend", 'backend="ray" needs Ray installed (pip install "softstep[ray]")') from None
    if not ray.is_initialized():
        ray.init(num_cpus=workers or os.cpu_count() or 1, include_dashboard=False, log_to_driver=False)
    nworkers = max(1, int(ray.cluster_resources().get("CPU", 1)))
    size = chunk or max(1, -(-n // (4 * nworkers)))
    task = ray.remote(run_chunk)
    shared = ray.put(text)
    refs = [task.remote(shared, list(c)) for c in _chunks(n, size)]
    bar = _bar(n, progress)
    try:
        if bar is not None:
            pending = list(refs)
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                bar.update(len(ray.get(done[0])["index"]))
        return ray.get(refs)
    finally:
        if bar is not None:
            bar.close()


def _bar(n: int, progress: bool):
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=n, unit="cell")


def _collect(futures: list, n: int, progress: bool, client: Any = None) -> List[Dict[str, list]]:
    """The futures' results in submission order (a progress bar counting cells as they finish)."""
    bar = _bar(n, progress)
    try:
        if bar is not None:
            if client is not None:
                from dask.distributed import as_completed
            else:
                from concurrent.futures import as_completed
            for f in as_completed(futures):
                bar.update(len(f.result()["index"]))
        if client is not None:
            return client.gather(futures)
        return [f.result() for f in futures]
    finally:
        if bar is not None:
            bar.close()
