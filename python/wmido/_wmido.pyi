"""Type stubs of the native module (python/src/lib.rs); use the functions of
:mod:`wmido`, which give the defaults and the arrays."""

from typing import List, Optional, Tuple

class WmidoError(Exception):
    """A run's error: the command line's one-line message (file, line, field)."""

class Options:
    """A solve's options, checked."""

class Run:
    """Every file a solve wrote, and its four tables parsed."""

    def files(self) -> List[Tuple[str, bytes]]: ...
    def tables(self) -> List[Tuple[str, List[str], int, bytes]]: ...
    def write(self, dir: str) -> List[str]: ...

def options(
    model: Optional[str],
    motion: Optional[str],
    method_name: str,
    window: Optional[int],
    step: Optional[int],
    criterion: Optional[str],
    activation_dynamics: Optional[bool],
    plots: bool,
    solver: str,
    reserves: Optional[float],
    muscle_model: str,
    cutoff_hz: Optional[float],
    derivatives: str,
    quiet: bool,
    external_loads: Optional[str],
    actuators: Optional[str],
    tendon: str,
    glenoid: Optional[str],
    min_activation: Optional[float],
    speeds: str,
    store: str,
) -> Options: ...
def solve(
    options: Options,
    motion: Optional[Tuple[str, List[str], List[float], List[float], bool]] = None,
) -> Run: ...
def motion_text(names: List[str], time: List[float], values: List[float], in_degrees: bool) -> str: ...
def complete(options: Options, out: str) -> bool: ...
def verify(model: Optional[str], seed: int, repeats: int) -> str: ...
def compare(model: Optional[str], out: Optional[str]) -> str: ...
