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

2D scenes (segments in the plane: mirrors, dielectrics, cameras) go through the same calls::

    scene = tprf.Scene.from_json("examples/scenes/mirror-corner.json")
    r = tprf.render(scene, horizon=16, bounces=8)  # float weights, exact/certified times
    r["o"].times, r["o"].time_exact                # 4.0, …; '4', 'sqrt(29)', …
    r["cam"].pixels                                # the camera pixel of every term
    s = tprf.measure(scene, (0, "1/32", 512), observer="cam")
    s.noisy.shape                                  # (64, 512): the streak image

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
    Scene,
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
    "Scene",
    "Measurement",
    "StreakMeasurement",
    "Render",
    "Response",
    "Ledger",
    "Stop",
    "SteadyState",
    "render",
    "render_report",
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
    (``"interfaces[0]"``, ``"media[1]"``; ``"segments[0]"`` in 2D) to their energy, every
    element listed. 2D renders are float and their ledger balances to ``error_bound`` (the
    certified bound on the quadrature error and round-off): ``|imbalance| <= error_bound``;
    it is None for 1D renders.
    """

    emitted: Any
    absorbed: Any
    escaped: Any
    in_flight: Any
    imbalance: Any
    absorbed_by: Dict[str, Any]
    escaped_by: Dict[str, Any]
    error_bound: Optional[float] = None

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

    2D scenes (:class:`Scene`): one Response per scene observer; a camera's Response holds
    every pixel's terms, pixel by pixel, and ``pixels`` gives each term's pixel index
    (None for point observers; :meth:`of_pixel` picks one pixel). ``times`` are the nearest
    float64 of each exact time; ``time_exact`` is its exact text where the library has one
    (``"4"``, ``"sqrt(29)"``, ``"3/2+1/4*sqrt(5)"``; None for a time known only by a
    certified enclosure) and ``[time_lo, time_hi]`` its outward-rounded enclosure — the
    ``time`` fields of ``tprf render``'s report. ``definition`` names what the reading means
    (``"fluence"``, ``"cosine"``, ``"two_sided"``).
    """

    name: str
    pixel: Optional[int]
    times: np.ndarray
    weights: np.ndarray
    bounces: np.ndarray
    continuous: List[Dict[str, Any]] = field(default_factory=list)
    pixels: Optional[np.ndarray] = None
    time_exact: Optional[List[Optional[str]]] = None
    time_lo: Optional[np.ndarray] = None
    time_hi: Optional[np.ndarray] = None
    definition: Optional[str] = None

    def _subset(self, keep: np.ndarray, continuous: List[Dict[str, Any]]) -> "Response":
        def cut(a: Optional[np.ndarray]) -> Optional[np.ndarray]:
            return None if a is None else a[keep]

        text = None
        if self.time_exact is not None:
            text = [t for t, k in zip(self.time_exact, keep) if k]
        return Response(self.name, self.pixel, self.times[keep], self.weights[keep],
                        self.bounces[keep], continuous, cut(self.pixels), text,
                        cut(self.time_lo), cut(self.time_hi), self.definition)

    def of_pixel(self, pixel: int) -> "Response":
        """A camera pixel's terms (2D cameras only), with ``pixel`` set."""
        if self.pixels is None:
            raise TypeError(f"observer {self.name!r} is not a camera: it has no pixels")
        r = self._subset(self.pixels == pixel,
                         [c for c in self.continuous if c.get("pixel") == pixel])
        return Response(r.name, pixel, r.times, r.weights, r.bounces, r.continuous, r.pixels,
                        r.time_exact, r.time_lo, r.time_hi, r.definition)

    def __len__(self) -> int:
        return len(self.times)

    def total(self) -> Any:
        """The sum of the weights (a Fraction in exact mode)."""
        if self.weights.dtype == object:
            return sum(self.weights, Fraction(0))
        return float(np.sum(self.weights))

    def layer(self, bounces: int) -> "Response":
        """The terms of one bounce count (the ``bounces``-th Neumann term)."""
        return self._subset(self.bounces == bounces, [])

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

    ``mode`` is ``"exact"`` or ``"f64"``; ``dimension`` 1 (a :class:`World`) or 2 (a
    :class:`Scene`); ``time_quantum`` is the world's time quantum (every time is an integer
    multiple of it; None in 2D).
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
                pixel=o.get("pixel"),
                times=_array(o["times"]),
                weights=_array(o["weights"]),
                bounces=o["bounces"],
                continuous=o["continuous"],
                pixels=o.get("pixels"),
                time_exact=o.get("time_exact"),
                time_lo=o.get("time_lo"),
                time_hi=o.get("time_hi"),
                definition=o.get("definition"),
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


_MAX_MEMORY = 2 << 30
"""The command line's default memory budget (``--max-memory 2GiB``), for 2D scenes."""


def _error(kind: type, message: str, field_name: Optional[str]) -> Exception:
    e = kind(message)
    e.field = field_name
    return e


@dataclass(frozen=True)
class StreakMeasurement:
    """A camera of a 2D scene measured through the sensor: a streak image, ``pixels × bins``.

    ``expected``, ``expected_error`` and ``noisy`` are float64 arrays of shape
    ``(pixels, temporal_bins)``, row p being pixel p (whose noise uses the seed ``seed + p``),
    bin i covering ``[start + i*w, start + (i+1)*w)`` for ``bins == (start_opl,
    bin_width_opl, temporal_bins)``. They are bit-identical to ``tprf measure SCENE.json
    --observer CAM`` (its JSON ``expected``/``noisy``; ``noisy`` is its ``--format npy``).
    """

    scene: str
    camera: str
    definition: str
    mode: str
    stop: Dict[str, Any]
    train_terms: int
    pixels: int
    bins: Tuple[Fraction, Fraction, int]
    pulse: str
    response: str
    seed: int
    expected: np.ndarray
    expected_error: np.ndarray
    noisy: np.ndarray
    warnings: List[str] = field(default_factory=list)


def render(
    world: Union[World, Scene],
    *,
    horizon: Optional[Number] = None,
    bounces: Optional[int] = 64,
    energy_threshold: Optional[Number] = None,
    max_events: int = 10_000_000,
    max_terms: Optional[int] = None,
    exact: bool = False,
    max_memory: Optional[int] = _MAX_MEMORY,
) -> Render:
    """Renders every observer's TPRF: the Neumann series summed in time order, with
    wavefronts merged on exact times, until a budget binds.

    Budgets (the command line's defaults): ``horizon`` (keep terms at times ≤ horizon),
    ``bounces`` (the bounce limit; None for none), ``energy_threshold`` (stop once the energy
    in flight is at most this), ``max_events``, ``max_terms``. ``exact=True`` computes
    weights as exact rationals and returns :class:`~fractions.Fraction` times and weights;
    otherwise weights are float64 (times are exact internally either way).

    The GIL is released while it runs, and Ctrl-C stops it (raising KeyboardInterrupt).

    A 2D :class:`Scene` is beam-traced as ``tprf render SCENE.json`` does (same budgets,
    same numbers): weights are float64 (``exact=True`` raises :class:`BudgetError`), times
    are exact or certified (``time_exact``, ``time_lo``, ``time_hi``), cameras give one
    Response with a pixel index per term, and the ledger carries its ``error_bound``.
    ``max_memory`` (bytes, None for no limit; default 2 GiB as on the command line) applies
    to 2D scenes only.

    >>> w = World.builtin("seed-two-walls")
    >>> r = render(w, horizon=5, exact=True)
    >>> [str(t) for t in r["o"].times], [str(x) for x in r["o"].weights]
    (['1/2', '5/2', '9/2'], ['1', '1/2', '1/4'])
    >>> r.ledger.imbalance
    Fraction(0, 1)
    """
    if isinstance(world, Scene):
        if exact:
            raise _error(BudgetError, "exact: 2D renders have float64 weights (their times are "
                         "exact or certified); use exact=False", "exact")
        d = _tprf.render_scene(world, horizon, bounces, energy_threshold, max_events,
                               max_terms, max_memory)
        return Render._of(d)
    d = _tprf.render(world, horizon, bounces, energy_threshold, max_events, max_terms, exact)
    return Render._of(d)


def render_report(
    scene: Scene,
    *,
    horizon: Optional[Number] = None,
    bounces: Optional[int] = 64,
    energy_threshold: Optional[Number] = None,
    max_events: int = 10_000_000,
    max_terms: Optional[int] = None,
    max_memory: Optional[int] = _MAX_MEMORY,
) -> str:
    """The ``tprf-render/2`` report of a 2D scene as JSON text: the text ``tprf render
    SCENE.json`` writes for the same budget (every pixel its own entry, times with their
    exact text and enclosure, the ledger with its error bound).

    >>> import json
    >>> rep = json.loads(render_report(Scene.builtin("mirror-corner"), horizon=16, bounces=8))
    >>> rep["format"], rep["dimension"], rep["observers"][0]["terms"][0]["time"]["exact"]
    ('tprf-render/2', 2, 'sqrt(5)')
    """
    if not isinstance(scene, Scene):
        raise _error(TprfError, f"render_report takes a 2D Scene, not {scene!r}", "scene")
    return _tprf.render_scene_report(scene, horizon, bounces, energy_threshold, max_events,
                                     max_terms, max_memory)


def steady_state(world: World) -> SteadyState:
    """The exact steady state: solves (Id − G) R* = R0 with the delays dropped.

    Raises :class:`WorldError` when light is trapped without loss (no steady state).

    >>> steady_state(World.builtin("seed-two-walls")).observers["o"]
    Fraction(2, 1)
    """
    d = _tprf.steady_state(world)
    return SteadyState(observers=d["observers"], ledger=Ledger._of(d["ledger"]))


def measure(
    world: Union[World, Scene],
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
    max_memory: Optional[int] = _MAX_MEMORY,
) -> Union[Measurement, StreakMeasurement]:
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

    A 2D :class:`Scene` is measured as ``tprf measure SCENE.json`` does: a point observer
    gives a :class:`Measurement`, a camera a :class:`StreakMeasurement` (``pixels × bins``
    arrays, pixel p's noise seeded with ``seed + p``). 2D trains are float64 whatever
    ``exact`` says; ``max_memory`` (bytes, default 2 GiB as on the command line) applies to
    2D scenes only.

    >>> m = measure(World.builtin("seed-two-walls"), (0, 1, 4))
    >>> [str(x) for x in m.expected_exact]
    ['1', '0', '1/2', '0']
    """
    if isinstance(world, Scene):
        out = _tprf.measure_scene(world, bins, pulse, response, ambient, list(noise), seed,
                                  observer, horizon, bounces, energy_threshold, max_events,
                                  max_terms, max_memory)
        if isinstance(out, dict):
            for w in out["warnings"]:
                _warnings.warn(w, stacklevel=2)
            return StreakMeasurement(**out)
        m = out
    else:
        m = _tprf.measure(world, bins, pulse, response, ambient, list(noise), seed, observer,
                          horizon, bounces, energy_threshold, max_events, max_terms, exact)
    for w in m.warnings:
        _warnings.warn(w, stacklevel=2)
    return m


from . import mitsuba, solve  # noqa: E402  (they use the names above)
