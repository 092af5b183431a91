"""wmido from Python: muscle and joint reaction forces from motion.

The same runs as the ``wmido`` command line, in process::

    import wmido
    r = wmido.solve("models/arm2d", method="so")
    r.summary["total_cost"]      # summary.json as a dict
    r.activations                # numpy array, frames x bundles
    r.activations_df()           # pandas DataFrame, the CSV's columns
    r.write("out/arm2d-so")      # exactly the files `wmido solve` writes

- :func:`solve` is ``wmido solve`` (its options as keyword arguments, with
  its defaults), :func:`verify` is ``wmido verify`` and :func:`compare` is
  ``wmido compare``; :mod:`wmido.dask` maps many trials over a Dask
  cluster.
- Every error of a run is a :class:`WmidoError` whose message is the one the
  command line prints (the file, the line and the field, or the option).
- The GIL is released while a run works, so threads run solves in
  parallel; Ctrl-C stops a solve between windows and raises
  ``KeyboardInterrupt`` (nothing is kept of it).
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Mapping
from typing import Any, Dict, List, Optional, Union

import numpy as np

from . import _wmido
from ._wmido import WmidoError

__all__ = ["solve", "verify", "compare", "Result", "WmidoError", "motion_text"]
__version__ = "0.1.0"

#: The output tables, each written as ``<name>.sto`` and ``<name>.csv``.
TABLES = ("activations", "excitations", "muscle_forces", "reactions")

#: The reaction table's GH columns (a model with a glenoid), in order.
GH_COLUMNS = (
    "gh_magnitude",
    "gh_normal",
    "gh_anterior",
    "gh_posterior",
    "gh_superior",
    "gh_inferior",
    "gh_ratio_anterior",
    "gh_ratio_posterior",
    "gh_ratio_superior",
    "gh_ratio_inferior",
)

PathLike = Union[str, "os.PathLike[str]"]


class Result:
    """What one solve wrote, in memory.

    The arrays are the values of the CSV tables the solve wrote (as
    ``wmido solve`` writes them: time to 8 decimals, every other value to 11
    significant digits), parsed, read-only (copy to change them); ``n`` is
    the number of frames.

    Attributes:
        time: ``(n,)`` frame times, s.
        bundles: the bundle (and reserve, actuator) names, the columns of
            ``activations``, ``excitations`` and ``muscle_forces``.
        activations: ``(n, bundles)`` activations (controls), 0..1 for
            muscles.
        excitations: ``(n, bundles)`` neural excitations.
        muscle_forces: ``(n, bundles)`` forces, N (a reserve's torque, N·m).
        reaction_labels: the columns of ``reactions`` (the CSV's, without
            ``time``): the joints' reaction components (N, N·m), then the
            GH columns when the model has a glenoid, then ``status``,
            ``iterations``, ``window``.
        reactions: ``(n, reaction_labels)`` the reaction table.
        gh_force: ``(n, 10)`` the GH columns (:data:`GH_COLUMNS`: magnitude,
            normal and the four shears in N, the four shear-to-compression
            ratios), or ``None`` without a glenoid.
        status: ``(n,)`` int, 0 where the frame's window ended solved, 1
            where not.
        iterations: ``(n,)`` int, the interior-point iterations of the
            frame's window.
        window: ``(n,)`` int, the index of the frame's window.
        summary: ``summary.json`` as a dict.
        files: every file the solve wrote, ``{name: bytes}``.
    """

    def __init__(self, run: Any) -> None:
        self._run = run
        self.files: Dict[str, bytes] = dict(run.files())
        self.summary: Dict[str, Any] = json.loads(self.files["summary.json"])
        self._labels: Dict[str, List[str]] = {}
        self._tables: Dict[str, np.ndarray] = {}
        for name, labels, rows, data in run.tables():
            a = np.frombuffer(data, dtype=np.float64).reshape(rows, len(labels))
            a.setflags(write=False)
            self._labels[name] = list(labels)
            self._tables[name] = a
        self.time: np.ndarray = self._tables["activations"][:, 0]
        self.bundles: List[str] = self._labels["activations"][1:]
        self.activations: np.ndarray = self._tables["activations"][:, 1:]
        self.excitations: np.ndarray = self._tables["excitations"][:, 1:]
        self.muscle_forces: np.ndarray = self._tables["muscle_forces"][:, 1:]
        self.reaction_labels: List[str] = self._labels["reactions"][1:]
        self.reactions: np.ndarray = self._tables["reactions"][:, 1:]
        col = {c: k for k, c in enumerate(self.reaction_labels)}
        self.gh_force: Optional[np.ndarray] = (
            self.reactions[:, [col[c] for c in GH_COLUMNS]]
            if "gh_magnitude" in col
            else None
        )
        self.status: np.ndarray = self.reactions[:, col["status"]].astype(np.int64)
        self.iterations: np.ndarray = self.reactions[:, col["iterations"]].astype(np.int64)
        self.window: np.ndarray = self.reactions[:, col["window"]].astype(np.int64)

    def table(self, name: str) -> np.ndarray:
        """The table ``name`` (one of :data:`TABLES`) as its CSV holds it:
        ``(n, 1 + columns)``, time first."""
        return self._tables[name]

    def columns(self, name: str) -> List[str]:
        """The CSV header of the table ``name``: ``time``, then its columns."""
        return list(self._labels[name])

    def dataframe(self, name: str):
        """The table ``name`` as a pandas DataFrame whose columns are the
        CSV's (``time`` first, then the labels; ``pandas.read_csv`` of the
        file gives the same frame). Needs pandas."""
        import pandas as pd

        return pd.DataFrame(np.array(self._tables[name]), columns=self.columns(name))

    def activations_df(self):
        """``activations.csv`` as a DataFrame: ``time``, one column per bundle."""
        return self.dataframe("activations")

    def excitations_df(self):
        """``excitations.csv`` as a DataFrame: ``time``, one column per bundle."""
        return self.dataframe("excitations")

    def muscle_forces_df(self):
        """``muscle_forces.csv`` as a DataFrame: ``time``, one column per
        bundle, N."""
        return self.dataframe("muscle_forces")

    def reactions_df(self):
        """``reactions.csv`` as a DataFrame: ``time``, the reaction
        components, the GH columns (with a glenoid), ``status``,
        ``iterations``, ``window``."""
        return self.dataframe("reactions")

    def write(self, out: PathLike) -> List[str]:
        """Writes every file of the solve into the folder ``out`` (created if
        missing): byte for byte what ``wmido solve --out OUT`` writes with
        the same options (the host's own bytes; ``summary.json`` differs in
        its wall time only), ``summary.json`` last (so ``wmido batch`` takes
        the folder as complete). Returns the file names."""
        return self._run.write(os.fspath(out))

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"<wmido.Result {s['method']} ({s['criterion']}): {s['frames']} frames, "
            f"{len(self.bundles)} bundles, total cost {s['total_cost']:.6e}>"
        )


def _motion_arrays(motion: Any, in_degrees: bool, name: str):
    """A motion in memory as ``(name, names, time, values, in_degrees)``."""
    try:
        import pandas as pd
    except ImportError:  # pragma: no cover - pandas is optional
        pd = None
    if pd is not None and isinstance(motion, pd.DataFrame):
        cols = {str(c): motion[c].to_numpy() for c in motion.columns}
        if "time" not in cols and motion.index.name == "time":
            cols = {"time": motion.index.to_numpy(), **cols}
    elif isinstance(motion, Mapping):
        cols = {str(k): v for k, v in motion.items()}
    elif isinstance(motion, np.ndarray) and motion.dtype.names:
        cols = {n: motion[n] for n in motion.dtype.names}
    else:
        raise TypeError(
            "motion: a file path, a pandas DataFrame, a mapping of column names "
            "to 1-D arrays or a structured numpy array (with 'time'), not "
            f"{type(motion).__name__}"
        )
    if "time" not in cols:
        raise WmidoError(f"{name}: no `time` column")
    time = np.ascontiguousarray(cols.pop("time"), dtype=np.float64)
    if time.ndim != 1:
        raise WmidoError(f"{name}: column `time`: not one-dimensional")
    names = list(cols)
    values = np.empty((time.shape[0], len(names)), dtype=np.float64)
    for k, c in enumerate(names):
        v = np.asarray(cols[c], dtype=np.float64)
        if v.shape != time.shape:
            raise WmidoError(
                f"{name}: column `{c}`: {v.shape[0] if v.ndim else 0} values "
                f"for {time.shape[0]} times"
            )
        values[:, k] = v
    return (name, names, time.tolist(), values.ravel().tolist(), bool(in_degrees))


def _cutoff(cutoff_hz: Union[float, str, None]) -> Optional[float]:
    if cutoff_hz is None or (isinstance(cutoff_hz, str) and cutoff_hz.lower() == "off"):
        return None
    return float(cutoff_hz)


def _path(p: Optional[PathLike]) -> Optional[str]:
    return None if p is None else os.fspath(p)


def solve(
    model: Optional[PathLike] = None,
    motion: Any = None,
    *,
    method: str = "wmido",
    window: Optional[int] = None,
    step: Optional[int] = None,
    criterion: Optional[str] = None,
    activation_dynamics: Optional[bool] = None,
    plots: bool = True,
    solver: str = "core",
    reserves: Optional[float] = None,
    muscle_model: str = "hill",
    cutoff_hz: Union[float, str, None] = 6.0,
    derivatives: str = "differences",
    external_loads: Optional[PathLike] = None,
    actuators: Optional[PathLike] = None,
    tendon: str = "rigid",
    glenoid: Optional[PathLike] = None,
    min_activation: Optional[float] = None,
    speeds: str = "rates",
    store: Optional[str] = None,
    quiet: bool = False,
    in_degrees: bool = False,
    motion_name: str = "<array>",
    out: Optional[PathLike] = None,
) -> Result:
    """Solves a recording for muscle and joint reaction forces, as
    ``wmido solve`` does (the same pipeline and the same defaults).

    Args:
        model: a model file (``.toml``), a folder holding one and its default
            motion (e.g. ``models/arm2d``), or an OpenSim ``.osim``; ``None``:
            the embedded upper-limb model and its 701-frame abduction.
        motion: ``None`` (the model's own motion), a motion file (``.mot``,
            ``.sto``, ``.csv``), or a motion in memory: a pandas DataFrame
            (a ``time`` column, or an index named ``time``, and one column
            per coordinate, named as in a ``.mot``), a mapping of column
            names to 1-D arrays (``"time"`` among them) or a structured numpy
            array of such fields (``numpy.genfromtxt(..., names=True)``). An array motion is
            written as the text of a CSV motion (every value in the shortest
            decimal that reads back to its own bits) and read by the file
            reader itself, in memory: the result equals that of a file of
            the same values, bit for bit; an error names ``motion_name`` and
            the line of that text (row ``i``, from 0, is line ``i + 3``).
        method: ``"wmido"``, ``"so"``, ``"mso"`` or ``"eid"``.
        window: WMIDO's window k, frames (wmido only) [10].
        step: WMIDO's step l, 1 <= l <= k (wmido only) [5].
        criterion: ``"j1"``, ``"j2"``, ``"sumsq"``, or ``None`` (the model's).
        activation_dynamics: rate rows between frames (eid and wmido; so has
            none, mso always has them) [on].
        plots: write the SVG/PNG plots too (in :attr:`Result.files`).
        solver: ``"core"``, or ``"clarabel"`` (the reference).
        reserves: reserve actuators of this strength, N·m, one per
            rotational degree of freedom [none].
        muscle_model: ``"hill"``, ``"ideal"`` or ``"physiological"``.
        cutoff_hz: low-pass cut-off of the coordinates, Hz, or ``None`` /
            ``"off"`` (unfiltered).
        derivatives: ``"differences"`` or ``"spline"``.
        external_loads: an OpenSim ExternalLoads file (.xml).
        actuators: an OpenSim actuator file (a ForceSet).
        tendon: ``"rigid"`` (OpenSim's SO), or ``"equilibrium"``: a Millard
            muscle whose tendon the model says is compliant takes the fibre
            length of its static equilibrium at its default_activation.
        glenoid: a glenoid sidecar (TOML) giving the model GH stability
            (see ``models/thoracoscapular/glenoid.toml``).
        min_activation: every muscle's lower activation bound, in place of
            its min_control [each muscle's].
        speeds: ``"rates"`` (the coordinates' rates, as OpenSim's tools) or
            ``"mobilizers"`` (u = N(q)⁻¹ q̇ for ball, free and
            scapulothoracic joints).
        store: where EID with activation dynamics keeps its Riccati
            factors and window data, the bulk of its memory: ``"disk"`` (an
            anonymous temporary file) or ``"memory"``; the same results, bit
            for bit (the other methods ignore it) [disk].
        quiet: no notes on stderr (what an ``.osim`` import ignores, the
            units a motion file was read in).
        in_degrees: an array motion's angles are in degrees.
        motion_name: what an array motion is called in messages and in
            ``summary.json``'s ``motion``.
        out: also write the files into this folder (:meth:`Result.write`).

    Returns:
        The :class:`Result`.

    Raises:
        WmidoError: bad options or input, with the command line's message.
        KeyboardInterrupt: Ctrl-C during the solve (nothing is written).
    """
    if not quiet:
        # what `wmido solve` notes on stderr
        ignored = []
        if method != "wmido":
            ignored += [n for n, v in (("window", window), ("step", step)) if v is not None]
        if method in ("so", "mso") and activation_dynamics is not None:
            ignored.append("activation_dynamics")
        if method != "eid" and store is not None:
            ignored.append("store")
        if ignored:
            warnings.warn(
                f"{', '.join(ignored)} ignored: method {method} does not use it",
                stacklevel=2,
            )
    in_memory = motion is not None and not isinstance(motion, (str, os.PathLike))
    options = _wmido.options(
        _path(model),
        None if in_memory else _path(motion),
        method,
        window,
        step,
        criterion,
        activation_dynamics,
        plots,
        solver,
        reserves,
        muscle_model,
        _cutoff(cutoff_hz),
        derivatives,
        quiet,
        _path(external_loads),
        _path(actuators),
        tendon,
        _path(glenoid),
        min_activation,
        speeds,
        "disk" if store is None else store,
    )
    arrays = _motion_arrays(motion, in_degrees, motion_name) if in_memory else None
    result = Result(_wmido.solve(options, arrays))
    if out is not None:
        result.write(out)
    return result


def motion_text(motion: Any, *, in_degrees: bool = False) -> str:
    """The CSV text :func:`solve` reads for a motion in memory (a DataFrame
    or a mapping of arrays, as there)."""
    _, names, time, values, deg = _motion_arrays(motion, in_degrees, "<array>")
    return _wmido.motion_text(names, time, values, deg)


def verify(model: Optional[PathLike] = None, *, seed: int = 1, repeats: int = 3) -> Dict[str, Any]:
    """``wmido verify``: the core against clarabel 0.11.

    Without ``model``: on the seeded synthetic windows of paper size (k = 1
    to 20); returns ``{"rows": [...], "agree": bool}``, a row per window
    (``frames``, ``coupled``, ``status``, ``iterations``, ``backend``,
    ``reference_iterations``, ``objective_rel``, ``x_diff``, ``core_s``,
    ``reference_s``, ``agrees``: solved and objective to 1e-7).

    With ``model``: on every window of a WMIDO run (k = 10, l = 5,
    activation dynamics on) of its default motion; returns ``windows``,
    ``max_objective_rel``, ``max_activation_diff``, ``core_s``,
    ``reference_s``, ``unsolved``, ``reference_unsolved`` and ``agree``
    (every window solved, objectives to 1e-6). Disagreement is reported in
    ``agree``, not raised (the command line exits with status 1).
    """
    return json.loads(_wmido.verify(_path(model), seed, repeats))


def compare(model: Optional[PathLike] = None, *, out: Optional[PathLike] = None) -> Dict[str, Any]:
    """``wmido compare``: the paper's Fig. 4 (SO, EID, WMIDO with and
    without activation dynamics, J1 and J2) and Fig. 7 (window and step
    sweeps) on a model's default motion (``None``: the embedded one).

    Returns ``{"fig4": [...], "fig7": [...], "fig4_reference": ...,
    "fig7_reference": ...}``, a row per run (``label``, ``criterion``,
    ``window``, ``step``, ``activation_dynamics``, ``cost``, ``seconds``,
    ``failed``, ``max_activation_step``). With ``out``, the command line's
    files (``fig4.csv``, ``fig7.csv``, the charts) are written there.
    """
    return json.loads(_wmido.compare(_path(model), _path(out)))
