"""tprf: exact transient light transport, from Python.

If a scene is hit by an infinitely short pulse of light, what does an observer see over time?
tprf answers with the Transient Photometric Response Function (TPRF): an exact sum of weighted,
time-shifted Dirac terms, with rational times and weights. Time is optical path length
(c = 1), as in mitransient; histograms are ``(start_opl, bin_width_opl, temporal_bins)`` with
bin i covering ``[start + i*w, start + (i+1)*w)``.

Quick start::

    import tprf
    world = tprf.World.from_json("examples/worlds/seed-two-walls.json")
    r = tprf.render(world, horizon=9)              # float weights, exact times
    r["o"].times, r["o"].weights                   # NumPy arrays: 0.5, 2.5, …; 1, 0.5, …
    r.ledger.imbalance, r.stop.reason              # 0.0, 'horizon'
    x = tprf.render(world, horizon=9, exact=True)  # fractions.Fraction everywhere
    m = tprf.measure(world, bins=(0, 0.01, 1600), pulse="gaussian:0.05",
                     noise=["gaussian:0.0005"], seed=7)
    m.expected, m.noisy                            # bit-identical to `tprf measure`

Modules: :mod:`tprf.solve` (the inverse applications) and :mod:`tprf.mitsuba` (exact
references for mitransient). Bad input raises :class:`TprfError` subclasses whose ``field``
names the offending field. Long calls release the GIL and stop on Ctrl-C.
"""

from __future__ import annotations

import warnings as _warnings
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _tprf
from ._tprf import (
    BudgetError,
    ExportError,
    Measurement,
    SensorError,
    SolveError,
    TprfError,
    World,
    WorldError,
    __version__,
)

Number = Union[int, float, Fraction, str]
"""A number given to tprf: an int, a float (read as the shortest decimal that round-trips, so
0.1 is exactly 1/10), a :class:`fractions.Fraction`, a :class:`decimal.Decimal`, or a string
such as ``"41/2"``, ``"0.5"`` or ``"1e-9"``."""

Bins = Union[str, Tuple[Number, Number, int]]
"""A histogram: ``(start_opl, bin_width_opl, temporal_bins)`` or ``"START,WIDTH,COUNT"`` (the
string form accepts time units: ``"0,10ps,2000"``)."""

__all__ = [
    "World",
    "Measurement",
    "Render",
    "Response",
    "Ledger",
    "Stop",
    "SteadyState",
    "render",
    "steady_state",
    "measure",
    "TprfError",
    "WorldError",
    "BudgetError",
    "SensorError",
    "SolveError",
    "ExportError",
    "solve",
    "mitsuba",
    "__version__",
]


@dataclass(frozen=True)
class Stop:
    """Why and when a render stopped.

    ``reason`` is one of ``"exhausted"`` (nothing left in flight), ``"horizon"``,
    ``"bounce_limit"``, ``"energy_threshold"``, ``"event_limit"``, ``"term_limit"`` or
    ``"interrupted"``. Every term before ``complete_until`` is final (None: complete for all
    times, within the bounce limit).
    """

    reason: str
    events: int
    peak_live_wavefronts: int
    complete_until: Optional[Fraction]


@dataclass(frozen=True)
class Ledger:
    """Where the energy went: ``emitted == absorbed + escaped + in_flight``.

    In exact mode the values are :class:`~fractions.Fraction` and ``imbalance`` is exactly 0;
    in float mode they are floats. ``absorbed_by`` and ``escaped_by`` map elements
    (``"interfaces[0]"``, ``"media[1]"``) to their energy, every element listed.
    """

    emitted: Any
    absorbed: Any
    escaped: Any
    in_flight: Any
    imbalance: Any
    absorbed_by: Dict[str, Any]
    escaped_by: Dict[str, Any]

    @classmethod
    def _of(cls, d: Mapping[str, Any]) -> "Ledger":
        return cls(**d)


@dataclass(frozen=True)
class Response:
    """One observer's TPRF: Dirac terms ``weights[i] * δ(t - times[i])``, each with its
    bounce count (the Neumann order: scatterings at real interfaces).

    In float mode ``times`` and ``weights`` are float64 arrays; with ``exact=True`` they are
    object arrays of :class:`~fractions.Fraction`. Terms are sorted by time, then bounces; a
    time appears once per bounce count that reaches it. ``continuous`` lists the continuous
    terms (densities) as dicts (none for 1D renders).
    """

    name: str
    pixel: Optional[int]
    times: np.ndarray
    weights: np.ndarray
    bounces: np.ndarray
    continuous: List[Dict[str, Any]] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.times)

    def total(self) -> Any:
        """The sum of the weights (a Fraction in exact mode)."""
        if self.weights.dtype == object:
            return sum(self.weights, Fraction(0))
        return float(np.sum(self.weights))

    def layer(self, bounces: int) -> "Response":
        """The terms of one bounce count (the ``bounces``-th Neumann term)."""
        keep = self.bounces == bounces
        return Response(self.name, self.pixel, self.times[keep], self.weights[keep],
                        self.bounces[keep], [])

    def train(self) -> Tuple[np.ndarray, np.ndarray]:
        """(times, weights) summed over bounce counts: one term per distinct time."""
        if len(self.times) == 0:
            return self.times, self.weights
        out_t: List[Any] = []
        out_w: List[Any] = []
        for t, w in zip(self.times, self.weights):
            if out_t and out_t[-1] == t:
                out_w[-1] = out_w[-1] + w
            else:
                out_t.append(t)
                out_w.append(w)
        dtype = object if self.weights.dtype == object else np.float64
        tdtype = object if self.times.dtype == object else np.float64
        return np.array(out_t, dtype=tdtype), np.array(out_w, dtype=dtype)


def _array(values: Any) -> np.ndarray:
    if isinstance(values, np.ndarray):
        return values
    out = np.empty(len(values), dtype=object)
    out[:] = values
    return out


@dataclass(frozen=True)
class Render:
    """The result of :func:`render`: one :class:`Response` per observer (in the world's
    order; index by name with ``r["name"]``), the :class:`Ledger` and the :class:`Stop`.

    ``mode`` is ``"exact"`` or ``"f64"``; ``time_quantum`` is the world's time quantum (every
    time is an integer multiple of it).
    """

    mode: str
    dimension: int
    time_quantum: Optional[Fraction]
    stop: Stop
    ledger: Ledger
    observers: Dict[str, Response]

    def __getitem__(self, name: str) -> Response:
        return self.observers[name]

    def __iter__(self) -> Iterator[Response]:
        return iter(self.observers.values())

    @classmethod
    def _of(cls, d: Mapping[str, Any]) -> "Render":
        observers = {}
        for o in d["observers"]:
            observers[o["name"]] = Response(
                name=o["name"],
                pixel=o["pixel"],
                times=_array(o["times"]),
                weights=_array(o["weights"]),
                bounces=o["bounces"],
                continuous=o["continuous"],
            )
        return cls(
            mode=d["mode"],
            dimension=d["dimension"],
            time_quantum=d["time_quantum"],
            stop=Stop(**d["stop"]),
            ledger=Ledger._of(d["ledger"]),
            observers=observers,
        )


@dataclass(frozen=True)
class SteadyState:
    """The exact steady state (the time integral of every TPRF): each observer's total, and
    where all the energy ends up (``in_flight`` is 0)."""

    observers: Dict[str, Fraction]
    ledger: Ledger


def render(
    world: World,
    *,
    horizon: Optional[Number] = None,
    bounces: Optional[int] = 64,
    energy_threshold: Optional[Number] = None,
    max_events: int = 10_000_000,
    max_terms: Optional[int] = None,
    exact: bool = False,
) -> Render:
    """Renders every observer's TPRF: the Neumann series summed in time order, with
    wavefronts merged on exact times, until a budget binds.

    Budgets (the command line's defaults): ``horizon`` (keep terms at times ≤ horizon),
    ``bounces`` (the bounce limit; None for none), ``energy_threshold`` (stop once the energy
    in flight is at most this), ``max_events``, ``max_terms``. ``exact=True`` computes
    weights as exact rationals and returns :class:`~fractions.Fraction` times and weights;
    otherwise weights are float64 (times are exact internally either way).

    The GIL is released while it runs, and Ctrl-C stops it (raising KeyboardInterrupt).

    >>> w = World.builtin("seed-two-walls")
    >>> r = render(w, horizon=5, exact=True)
    >>> [str(t) for t in r["o"].times], [str(x) for x in r["o"].weights]
    (['1/2', '5/2', '9/2'], ['1', '1/2', '1/4'])
    >>> r.ledger.imbalance
    Fraction(0, 1)
    """
    d = _tprf.render(world, horizon, bounces, energy_threshold, max_events, max_terms, exact)
    return Render._of(d)


def steady_state(world: World) -> SteadyState:
    """The exact steady state: solves (Id − G) R* = R0 with the delays dropped.

    Raises :class:`WorldError` when light is trapped without loss (no steady state).

    >>> steady_state(World.builtin("seed-two-walls")).observers["o"]
    Fraction(2, 1)
    """
    d = _tprf.steady_state(world)
    return SteadyState(observers=d["observers"], ledger=Ledger._of(d["ledger"]))


def measure(
    world: World,
    bins: Bins,
    *,
    pulse: str = "dirac",
    response: str = "dirac",
    ambient: Optional[Number] = None,
    noise: Sequence[str] = (),
    seed: int = 0,
    observer: Optional[str] = None,
    horizon: Optional[Number] = None,
    bounces: Optional[int] = 64,
    energy_threshold: Optional[Number] = None,
    max_events: int = 10_000_000,
    max_terms: Optional[int] = None,
    exact: bool = True,
) -> Measurement:
    """Measures one observer's TPRF with a simulated sensor, exactly as ``tprf measure``
    does (same options, same defaults, same numbers: the expected and noisy histograms are
    bit-identical to the command line's for the same seed).

    ``bins`` is ``(start_opl, bin_width_opl, temporal_bins)`` or ``"START,WIDTH,COUNT"``;
    ``pulse`` and ``response`` are envelope specs (``"dirac"``, ``"box:W"``,
    ``"gaussian:SIGMA"``, ``"exp:DECAY"``, also with time units such as ``"gaussian:50ps"``);
    ``ambient`` a flux per unit optical path length; ``noise`` a list of noise specs applied
    in order (``"gaussian:SIGMA"``, ``"shot:scale=K"``, ``"shot:wavelength=M"``,
    ``"dark:rate=R,scale=K"``, ``"quantise:bits=B,full_scale=F"``). Without ``horizon`` the
    train is rendered to the end of the last bin plus the kernel's reach. ``exact=False``
    computes the train in float64 (no exact expectations then).

    Returns a :class:`Measurement` (``expected``, ``noisy``, ``expected_exact``, …).

    >>> m = measure(World.builtin("seed-two-walls"), (0, 1, 4))
    >>> [str(x) for x in m.expected_exact]
    ['1', '0', '1/2', '0']
    """
    m = _tprf.measure(world, bins, pulse, response, ambient, list(noise), seed, observer,
                      horizon, bounces, energy_threshold, max_events, max_terms, exact)
    for w in m.warnings:
        _warnings.warn(w, stacklevel=2)
    return m


from . import mitsuba, solve  # noqa: E402  (they use the names above)
