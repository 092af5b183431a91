"""Many trials on a Dask cluster: each trial solved by :func:`wmido.solve`
on a worker and written into its folder exactly as ``wmido solve`` writes
it (the files of ``wmido batch``).

A trial is a dict of :func:`wmido.solve`'s keyword arguments plus ``out``
(its output folder, required, distinct per trial); :func:`read_manifest`
reads ``wmido batch``'s CSV manifest into such dicts. ::

    from dask.distributed import Client, LocalCluster
    import wmido.dask

    trials = wmido.dask.read_manifest("cohort.csv")
    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        outcomes = wmido.dask.run(trials, client)

As ``wmido batch``: a trial whose folder already holds a complete run of
its options is skipped (status ``"skipped"``), so rerunning a cohort solves
only what is missing; a trial that fails is reported (status ``"failed"``
and the error) and the others go on. Dask is imported only by :func:`run`.
"""

from __future__ import annotations

import csv
import io
import os
from typing import Any, Dict, List, Optional, Sequence

import wmido
from wmido import WmidoError, _wmido

__all__ = ["read_manifest", "solve_trial", "run", "run_serial"]

#: ``wmido batch``'s manifest columns and how a cell becomes a keyword
#: argument of :func:`wmido.solve`.
_COLUMNS = {
    "model": "path",
    "motion": "path",
    "method": "str",
    "window": "int",
    "step": "int",
    "criterion": "str",
    "activation-dynamics": "onoff",
    "out": "path",
    "plots": "onoff",
    "solver": "str",
    "reserves": "float",
    "muscle-model": "str",
    "cutoff-hz": "cutoff",
    "derivatives": "str",
    "external-loads": "path",
    "actuators": "path",
    "tendon": "str",
    "glenoid": "path",
    "min-activation": "float",
    "speeds": "str",
    "store": "str",
}


def _cell(kind: str, value: str, base: str) -> Any:
    if kind == "path":
        return value if os.path.isabs(value) else os.path.join(base, value)
    if kind == "int":
        return int(value)
    if kind == "float":
        return float(value)
    if kind == "onoff":
        if value not in ("on", "off"):
            raise ValueError(f"invalid value '{value}' (possible values: on, off)")
        return value == "on"
    if kind == "cutoff":
        return None if value.lower() == "off" else float(value)
    return value


def read_manifest(path: "os.PathLike[str] | str") -> List[Dict[str, Any]]:
    """The trials of a ``wmido batch`` manifest (CSV: a header of ``wmido
    solve``'s options without the dashes, ``_`` for ``-`` allowed, ``out``
    required; blank lines and ``#`` lines skipped; an empty cell is the
    default; relative paths relative to the manifest's folder), each a
    dict of :func:`wmido.solve` keyword arguments plus ``out`` and
    ``line`` (the manifest line, 1-based). Every row is checked as
    :func:`wmido.solve` checks its options before anything runs.

    Raises:
        WmidoError: ``FILE: line L: field `F`: problem``, as ``wmido batch``
            names a bad row.
    """
    name = os.fspath(path)
    base = os.path.dirname(name)
    with open(name, newline="", encoding="utf-8") as f:
        numbered = [
            (k + 1, line)
            for k, line in enumerate(f.read().splitlines())
            if line.strip() and not line.lstrip().startswith("#")
        ]
    if not numbered:
        raise WmidoError(f"{name}: no header line (an empty manifest)")
    rows = [(k, next(csv.reader(io.StringIO(line)))) for k, line in numbered]
    header_line, header = rows[0]
    columns = []
    for h in header:
        c = h.strip().replace("_", "-")
        if c not in _COLUMNS:
            raise WmidoError(
                f"{name}: line {header_line}: column `{h}`: not a `wmido solve` option "
                f"(known: {', '.join(_COLUMNS)})"
            )
        if c in columns:
            raise WmidoError(f"{name}: line {header_line}: column `{h}`: given twice")
        columns.append(c)
    if "out" not in columns:
        raise WmidoError(
            f"{name}: line {header_line}: no `out` column (each trial's output folder)"
        )
    trials: List[Dict[str, Any]] = []
    for line, fields in rows[1:]:
        if len(fields) != len(columns):
            raise WmidoError(
                f"{name}: line {line}: {len(fields)} fields, the header has {len(columns)}"
            )
        trial: Dict[str, Any] = {"line": line}
        for c, v in zip(columns, fields):
            v = v.strip()
            if not v:
                continue
            try:
                trial[c.replace("-", "_")] = _cell(_COLUMNS[c], v, base)
            except ValueError as e:
                raise WmidoError(f"{name}: line {line}: field `{c}`: {e}") from None
        if "out" not in trial:
            raise WmidoError(
                f"{name}: line {line}: field `out`: empty: each trial needs its output folder"
            )
        try:
            _options(trial)
        except WmidoError as e:
            raise WmidoError(f"{name}: line {line}: {e}") from None
        twin = next((t for t in trials if t["out"] == trial["out"]), None)
        if twin is not None:
            raise WmidoError(
                f"{name}: line {line}: field `out`: {trial['out']} is line "
                f"{twin['line']}'s output folder too"
            )
        trials.append(trial)
    return trials


def _options(trial: Dict[str, Any]):
    """The checked options of a trial (its ``out`` and ``line`` aside)."""
    kw = {k: v for k, v in trial.items() if k not in ("out", "line")}
    cutoff = kw.get("cutoff_hz", 6.0)
    return _wmido.options(
        kw.get("model"),
        kw.get("motion"),
        kw.get("method", "wmido"),
        kw.get("window"),
        kw.get("step"),
        kw.get("criterion"),
        kw.get("activation_dynamics"),
        kw.get("plots", True),
        kw.get("solver", "core"),
        kw.get("reserves"),
        kw.get("muscle_model", "hill"),
        None if cutoff is None or cutoff == "off" else float(cutoff),
        kw.get("derivatives", "differences"),
        True,
        kw.get("external_loads"),
        kw.get("actuators"),
        kw.get("tendon", "rigid"),
        kw.get("glenoid"),
        kw.get("min_activation"),
        kw.get("speeds", "rates"),
        kw.get("store", "disk"),
    )


def solve_trial(trial: Dict[str, Any]) -> Dict[str, Any]:
    """Solves one trial and writes its folder ``trial["out"]`` (what a Dask
    worker runs). Returns ``{"line", "out", "status", "summary", "error"}``:
    status ``"solved"``, ``"skipped"`` (complete already; ``summary`` is
    the folder's) or ``"failed"`` (``error``: the message; nothing written,
    as ``wmido solve`` promises)."""
    kw = {k: v for k, v in trial.items() if k not in ("out", "line")}
    kw.setdefault("quiet", True)
    out = os.fspath(trial["out"])
    outcome: Dict[str, Any] = {
        "line": trial.get("line"),
        "out": out,
        "status": "solved",
        "summary": None,
        "error": None,
    }
    try:
        if _wmido.complete(_options(trial), out):
            import json

            with open(os.path.join(out, "summary.json"), encoding="utf-8") as f:
                outcome.update(status="skipped", summary=json.load(f))
            return outcome
        outcome["summary"] = wmido.solve(**kw, out=out).summary
    except WmidoError as e:
        outcome.update(status="failed", error=str(e))
    return outcome


def run_serial(trials: Sequence[Dict[str, Any]]) -> List[Dict[str, Any]]:
    """The trials one after another in this process (what :func:`run`
    spreads over a cluster)."""
    return [solve_trial(t) for t in trials]


def run(trials: Sequence[Dict[str, Any]], client: Optional[Any] = None) -> List[Dict[str, Any]]:
    """Solves every trial on the Dask cluster of ``client`` (default: the
    current client, ``distributed.get_client()``), one task per trial, and
    returns their outcomes (:func:`solve_trial`) in the trials' order.

    The folders are written by the workers: on a cluster of several
    machines, ``out`` (and the model and motion paths) must be on a file
    system they share. Use processes (``LocalCluster(processes=True)``, the
    default) or threads; the GIL is released while solving.
    """
    if client is None:
        from distributed import get_client

        client = get_client()
    futures = client.map(solve_trial, list(trials), pure=False)
    return client.gather(futures)
