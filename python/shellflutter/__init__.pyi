"""shellflutter: vibration and supersonic flutter of thin circular cylindrical shells.

Keyword names are the study file's keys; result attributes are the record's
fields (docs/python.md, docs/analyses.md). Every value is checked by the study
file's own validation: bad input raises ValueError with the command line's
message, naming the key and the value. Analyses that run but give no result
(a buckled shell, no Hopf point in range) raise AnalysisFailed with the message
an error record would hold. Every call releases the GIL (threads run analyses in
parallel); Ctrl-C interrupts the long ones (nonlinear analyses, run_study)
within 50 ms and modes or flutter as they return (KeyboardInterrupt).
"""

from collections.abc import Sequence
from os import PathLike
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

__version__: str

EndCondition = Literal["clamped", "simply-supported", "free"]
Number = float | int

class AnalysisFailed(RuntimeError):
    """An analysis ran but gave no result; the message is the error record's."""

class Shell:
    """A thin circular cylindrical shell: the study file's ``[shell]`` section.

    E, nu, h, L, R, rho: Young's modulus, Poisson's ratio, thickness, length,
    radius, density (any consistent units; the seed's are lbf-in-s).
    ends: end conditions at x = 0 and x = L (default both "simply-supported").
    elements: a whole number of equal elements, or "auto" (default): refined
    until the reported quantities converge to mesh_tolerance (relative; default
    1e-4; only with "auto"). damping_ratio: modal viscous damping ζ of the
    in-vacuo modes, one number or a list per mode (flutter; nonlinear analyses
    take one number).
    """

    def __init__(
        self,
        E: Number,
        nu: Number,
        h: Number,
        L: Number,
        R: Number,
        rho: Number,
        ends: Sequence[EndCondition] = ("simply-supported", "simply-supported"),
        elements: int | Literal["auto"] = "auto",
        mesh_tolerance: float | None = None,
        damping_ratio: float | Sequence[float] | None = None,
    ) -> None: ...
    @property
    def section(self) -> dict[str, Any]:
        """The ``[shell]`` keys given (with the defaults of ends and elements)."""
    @property
    def elements(self) -> str:
        """The mesh: an element count, or "auto (mesh_tolerance …)"."""

class Flow:
    """Supersonic flow and piston theory: the study file's ``[flow]`` section.

    a_inf: free-stream speed of sound; gamma: ratio of specific heats (1.4);
    piston_order: 1 or 3 (3); piston_model: "classical" (default) or "modified"
    (Krumhaar's, M > √2). The Mach number is a condition of each call.
    """

    def __init__(
        self,
        a_inf: Number,
        gamma: Number | None = None,
        piston_order: int | None = None,
        piston_model: Literal["classical", "modified"] | None = None,
    ) -> None: ...
    @property
    def section(self) -> dict[str, Any]:
        """The ``[flow]`` keys given."""

class _Result:
    @property
    def record(self) -> dict[str, Any]:
        """The job's record as ``shellflutter run`` writes it (without ``plan`` and the seal)."""
    @property
    def n(self) -> int: ...
    @property
    def pm(self) -> float: ...
    @property
    def px(self) -> float: ...
    @property
    def mach(self) -> float | None: ...
    @property
    def elements_used(self) -> int | None:
        """Elements of the mesh the result was computed on."""
    @property
    def mesh_error(self) -> float | None:
        """Estimated relative error of the reported quantities under "auto" (None on a fixed mesh)."""

class Modes(_Result):
    """Natural frequencies of the prestressed shell (``analysis = "modes"``)."""

    @property
    def freqs_hz(self) -> npt.NDArray[np.float64]:
        """The 10 lowest natural frequencies (Hz), ascending."""
    @property
    def converged(self) -> bool: ...
    @property
    def unconverged(self) -> list[str]:
        """Why the mesh is not converged (empty when it is)."""

class Flutter(_Result):
    """Linear flutter onset (``analysis = "flutter"``)."""

    @property
    def p_inf_crit(self) -> float | None:
        """Lowest p∞ of flutter; None when nothing flutters up to p_inf_max (see ``note``)."""
    @property
    def flutter_freq_hz(self) -> float | None: ...
    @property
    def note(self) -> str | None: ...
    @property
    def participating_modes(self) -> list[int]:
        """In-vacuo modes (1-based) taking part in the unstable eigenvector."""
    @property
    def basis_size(self) -> int: ...
    @property
    def check_basis_size(self) -> int | None: ...
    @property
    def check_p_inf_crit(self) -> float | None: ...
    @property
    def basis_change(self) -> float | None:
        """Relative change of p_inf_crit in the larger check basis."""
    @property
    def converged(self) -> bool:
        """False where the mesh error or the basis change exceeds its tolerance."""
    @property
    def unconverged(self) -> list[str]: ...

class FrequencyPoint(_Result):
    """omega_NL/omega at A/h (``analysis = "nonlinear"``)."""

    @property
    def p_inf(self) -> float:
        """The p∞ used: the one given, or the linear onset of the basis."""
    @property
    def amplitude(self) -> float | None:
        """A/h."""
    @property
    def omega_linear_hz(self) -> float: ...
    @property
    def omega_ratio(self) -> float:
        """omega_NL / omega_linear."""
    @property
    def omega_nl_hz(self) -> float: ...
    @property
    def omega_spread(self) -> float | None: ...
    @property
    def basis_size(self) -> int: ...
    @property
    def model(self) -> str | None: ...

class LimitCycle(_Result):
    """A limit cycle by time simulation (``lco = true``)."""

    @property
    def p_inf(self) -> float: ...
    @property
    def lco_status(self) -> str:
        """How the run ended (the record's lco_status)."""
    @property
    def lco_amplitude(self) -> float:
        """Amplitude of the lead coordinate at the end (A/h)."""
    @property
    def lco_freq_hz(self) -> float: ...
    @property
    def lco_periods(self) -> float: ...
    @property
    def lco_last_change(self) -> float: ...
    @property
    def beyond_linear_structure(self) -> bool: ...
    @property
    def peak_coordinates(self) -> npt.NDArray[np.float64]:
        """Peak |q_j| / h of every basis coordinate."""
    @property
    def disturbance(self) -> float | None:
        """The A/h the run started from."""

class Branch(_Result):
    """A branch of periodic orbits continued from the Hopf point (``lco = "continuation"``)."""

    @property
    def hopf_p_inf(self) -> float: ...
    @property
    def hopf_freq_hz(self) -> float: ...
    @property
    def hopf_type(self) -> Literal["supercritical", "subcritical", "unknown"]: ...
    @property
    def basis_size(self) -> int: ...
    @property
    def orbits(self) -> dict[str, npt.NDArray[Any]]:
        """The orbits in continuation order, one array per field: p_inf, amplitude,
        q_max, q_min, lco_freq_hz, floquet_max (float), stable (bool), harmonics
        (int; 0 for shooting)."""
    @property
    def fold(self) -> list[dict[str, Any]]:
        """The folds: orbit, p_inf, amplitude, refined (and refine_error)."""

class RunSummary:
    """What ``run_study`` did."""

    out: str
    planned: int
    ok: int
    errors: int
    skipped: int
    threads: int
    wall_seconds: float
    plan: str
    line: str

def modes(shell: Shell, n: int, pm: Number = 0.0, px: Number = 0.0) -> Modes:
    """Natural frequencies of the shell for wave number n at internal pressure pm
    and axial compressive force px (the 10 lowest, Hz)."""

def flutter(
    shell: Shell,
    flow: Flow,
    n: int,
    mach: Number,
    pm: Number = 0.0,
    px: Number = 0.0,
    flutter_modes: int = 10,
    p_inf_max: Number = 20.0,
    check_modes: int | None = None,
    basis_tolerance: float = 1e-3,
) -> Flutter:
    """Linear flutter onset at (n, pm, px, mach): the lowest p∞ in (0, p_inf_max] at
    which the aeroelastic system turns unstable, in the basis of the lowest
    flutter_modes in-vacuo modes (0: the full FE system), checked in a basis of
    check_modes (default ⌈1.5 flutter_modes⌉; 0: no check)."""

def frequency_point(
    shell: Shell,
    flow: Flow,
    n: int,
    mach: Number,
    amplitude: Number,
    pm: Number = 0.0,
    px: Number = 0.0,
    p_inf: Number | None = None,
    model: Literal["uncoupled", "coupled"] = "uncoupled",
    axial_modes: int | None = None,
    structure: Literal["linear", "donnell", "sanders-koiter"] | None = None,
    axisymmetric_modes: int | None = None,
    double_modes: int | None = None,
    inplane_degree: int | None = None,
    start: Literal["lead-only", "quasi-static"] | None = None,
    steps_per_period: int | None = None,
    flutter_modes: int = 10,
    p_inf_max: Number = 20.0,
) -> FrequencyPoint:
    """A frequency-amplitude point (seed Eq. 22-24): omega_NL/omega of the lead mode
    at A/h = amplitude, at p_inf (default: the linear onset of the basis)."""

def limit_cycle(
    shell: Shell,
    flow: Flow,
    n: int,
    mach: Number,
    pm: Number = 0.0,
    px: Number = 0.0,
    p_inf: Number | None = None,
    amplitude: Number | None = None,
    model: Literal["coupled"] = "coupled",
    axial_modes: int | None = None,
    structure: Literal["linear", "donnell", "sanders-koiter"] | None = None,
    axisymmetric_modes: int | None = None,
    double_modes: int | None = None,
    inplane_degree: int | None = None,
    steps_per_period: int | None = None,
    p_inf_max: Number = 20.0,
) -> LimitCycle:
    """A limit cycle by time simulation (``lco = true``): the coupled model from a
    disturbance of A/h = amplitude (default 0.1) at p_inf (default: the onset of
    the basis), integrated until its envelope settles or diverges."""

def lco_branch(
    shell: Shell,
    flow: Flow,
    n: int,
    mach: Number,
    pm: Number = 0.0,
    px: Number = 0.0,
    model: Literal["coupled"] = "coupled",
    axial_modes: int | None = None,
    structure: Literal["linear", "donnell", "sanders-koiter"] | None = None,
    axisymmetric_modes: int | None = None,
    double_modes: int | None = None,
    inplane_degree: int | None = None,
    steps_per_period: int | None = None,
    continuation_orbits: int = 40,
    continuation_step: float | None = None,
    continuation_axisymmetric: Literal["dynamic", "quasi-static"] | None = None,
    periodic_solver: Literal["harmonic-balance", "shooting"] | None = None,
    p_inf_max: Number = 20.0,
) -> Branch:
    """A branch of periodic orbits (``lco = "continuation"``): the Hopf point of the
    basis in (0, p_inf_max], then continuation_orbits orbits continued in p∞ with
    their Floquet stability, the folds refined."""

def run_study(
    path: str | PathLike[str],
    out: str | PathLike[str] | None = None,
    threads: int | None = None,
    fresh: bool = False,
) -> RunSummary:
    """Run (or resume) a study file exactly as ``shellflutter run``: resume, lock,
    meta, progress. Ctrl-C stops taking jobs, lets those in flight finish, writes
    out, releases the lock and raises KeyboardInterrupt; call again to resume."""

def read_results(
    path: str | PathLike[str] | Sequence[str | PathLike[str]], as_frame: bool = False
) -> Any:
    """The records of a result file (or of several: the shards of a study) as a
    list of dicts, or a pandas DataFrame with as_frame=True."""

def nonlinear_critical(
    path: str | PathLike[str] | Sequence[str | PathLike[str]],
) -> list[dict[str, Any]]:
    """The nonlinear critical n of each (pm, px, mach) of the boundary records: n,
    p_inf, p_over_pc, p_c, wave, amplitude, lco_freq_hz, established, why."""
