"""The inverse applications of ``tprf solve``: range finding, hidden interfaces (layer
peeling) and subsurface scattering.

Each solver takes a :class:`tprf.Measurement` (from :func:`tprf.measure` or
:meth:`tprf.Measurement.from_json`, e.g. a ``tprf measure`` file) or raw ``samples`` with the
sensor that took them (``bins``, ``pulse``, ``response``, ``ambient``), and returns a
dataclass with the estimate, its uncertainty (Cramér–Rao and likelihood-curvature standard
deviations), the stop reason and ``report``: the command line's report itself (the library's
typed ``tprf-solve/1`` report, serialised: ``report == json.load(tprf solve … output)`` for a
measurement file). ``fitted`` (the expected measurement at the estimate) is not part of it. The read-noise σ of the likelihood defaults to the measurement's Gaussian noise.

The geometries are those of ``tprf::inverse``: for ``range`` an emitter at 0 and the observer
at −1/1024 (depth = (t − 1/1024)/2); for ``layers`` the emitter at −1/2, the observer at −1/4
and a boundary at −1 (``tprf::inverse::layers::layered_world``).

Solvers run on a worker thread with the GIL released; Ctrl-C raises KeyboardInterrupt at once
(the worker finishes its current sweep in the background and its result is dropped).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _tprf
from ._tprf import Measurement, SolveError

__all__ = ["RangeReport", "LayersReport", "ExactLayers", "SssReport", "range", "layers",
           "layers_exact", "sss"]


@dataclass(frozen=True)
class RangeReport:
    """Range to the first surface.

    ``estimators`` maps ``"cfd"``, ``"gaussian_fit"`` and ``"matching"`` to
    ``{"depth": d}`` or ``{"error": why}``. ``estimate``/``uncertainty``/``stop`` are the
    matcher's (depth and reflectance); ``fitted`` is the expected measurement at the estimate.
    """

    estimators: Dict[str, Dict[str, Any]]
    estimate: Optional[Dict[str, float]]
    uncertainty: Optional[Dict[str, Any]]
    stop: Optional[str]
    fitted: Optional[np.ndarray]
    report: Dict[str, Any]


@dataclass(frozen=True)
class ExactLayers:
    """Every interface of a lossless stack, recovered exactly from its exact train."""

    positions: List[Fraction]
    reflectances: List[Fraction]
    horizon: Fraction
    recovered_world_equals_original: bool
    report: Dict[str, Any]


@dataclass(frozen=True)
class LayersReport:
    """Hidden interfaces from a noisy measurement: Gaussian deconvolution, approximate peeling
    (``initial``), then matching (``estimate``: ``{"positions": […], "reflectances": […]}``)."""

    estimate: Dict[str, List[float]]
    initial: Dict[str, List[float]]
    deconvolved_impulses: List[Tuple[float, float]]
    uncertainty: Dict[str, Any]
    stop: str
    fitted: np.ndarray
    report: Dict[str, Any]


@dataclass(frozen=True)
class SssReport:
    """Subsurface scattering: ``estimate`` = ``{"mu_a": …, "mu_b": …}`` of the 1D rod model."""

    estimate: Dict[str, float]
    uncertainty: Dict[str, Any]
    stop: str
    mean_free_path: float
    fitted: np.ndarray
    report: Dict[str, Any]


def _setup(measurement: Optional[Measurement], samples: Any, bins: Any, pulse: Optional[str],
           response: Optional[str], ambient: Any, noise_sigma: Optional[float]):
    if measurement is not None:
        if samples is not None:
            raise SolveError("give a measurement or samples, not both")
        if not isinstance(measurement, Measurement):
            raise SolveError(f"measurement: {measurement!r} is not a tprf.Measurement; pass "
                             "raw data as samples=… with bins=…, pulse=…")
        if measurement.bins is None:
            raise SolveError("this application needs uniform bins, not windows")
        sigma = noise_sigma if noise_sigma is not None else measurement.gaussian_sigma
        if sigma is None:
            raise SolveError("the measurement has no Gaussian read noise: give noise_sigma")
        return (list(measurement.noisy), measurement.bins, pulse or measurement.pulse,
                response or measurement.response,
                ambient if ambient is not None else measurement.ambient, sigma)
    if samples is None:
        raise SolveError("give a measurement or samples=…")
    if bins is None or pulse is None:
        raise SolveError("with samples=…, give bins=… and pulse=… (the sensor that took them)")
    if noise_sigma is None:
        raise SolveError("with samples=…, give noise_sigma=… (the read-noise σ)")
    arr = np.asarray(samples, dtype=np.float64)
    if arr.ndim != 1:
        raise SolveError(f"samples: expected a 1-D array, got shape {arr.shape}")
    return list(arr), bins, pulse, response or "dirac", ambient, noise_sigma


def range(measurement: Optional[Measurement] = None, *, samples: Any = None, bins: Any = None,
          pulse: Optional[str] = None, response: Optional[str] = None,
          noise_sigma: Optional[float] = None,
          depth_range: Tuple[float, float] = (0.1, 1.9),
          reflectance_range: Tuple[float, float] = (0.02, 1.0)) -> RangeReport:
    """Range to the first surface by constant-fraction timing, Gaussian decomposition and
    candidate matching over (depth, reflectance) (``tprf solve range``). Needs a Gaussian
    pulse and a Dirac response."""
    s, b, p, r, _, sigma = _setup(measurement, samples, bins, pulse, response, None, noise_sigma)
    d, fitted = _tprf.solve_range(s, b, p, float(sigma), r, tuple(depth_range),
                                  tuple(reflectance_range))
    return RangeReport(estimators=d["estimators"], estimate=d.get("estimate"),
                       uncertainty=d.get("uncertainty"), stop=d.get("stop"),
                       fitted=fitted, report=d)


def layers_exact(world: Any, *, interfaces: Optional[int] = None,
                 horizon: Any = None) -> ExactLayers:
    """Exact layer peeling (``tprf solve layers --exact``): renders ``world`` (a lossless
    stack in the layered geometry) exactly up to ``horizon`` (default: 3/4 + 2·last + 2) and
    peels its train back to every interface position and reflectance, as Fractions."""
    d, h = _tprf.solve_layers_exact(world, interfaces, horizon)
    return ExactLayers(positions=[Fraction(x) for x in d["estimate"]["positions"]],
                       reflectances=[Fraction(x) for x in d["estimate"]["reflectances"]],
                       horizon=h,
                       recovered_world_equals_original=d["recovered_world_equals_original"],
                       report=d)


def layers(measurement: Optional[Measurement] = None, *, interfaces: int,
           samples: Any = None, bins: Any = None, pulse: Optional[str] = None,
           response: Optional[str] = None, ambient: Any = None,
           noise_sigma: Optional[float] = None) -> LayersReport:
    """Hidden interfaces (1 to 8) from a noisy measurement (``tprf solve layers``)."""
    s, b, p, r, a, sigma = _setup(measurement, samples, bins, pulse, response, ambient,
                                  noise_sigma)
    d, fitted = _tprf.solve_layers(s, b, p, float(sigma), int(interfaces), r, a)
    return LayersReport(estimate=d["estimate"], initial=d["initial"],
                        deconvolved_impulses=[tuple(x) for x in d["deconvolved_impulses"]],
                        uncertainty=d["uncertainty"], stop=d["stop"], fitted=fitted,
                        report=d)


def sss(measurement: Optional[Measurement] = None, *, samples: Any = None, bins: Any = None,
        pulse: Optional[str] = None, response: Optional[str] = None, ambient: Any = None,
        noise_sigma: Optional[float] = None, energy: float = 1.0,
        delay: Optional[float] = None,
        mu_a: Tuple[float, float] = (0.0, 1.5), mu_b: Tuple[float, float] = (0.2, 5.0),
        steps: int = 11) -> SssReport:
    """(μa, μb) of a 1D rod from a single-pixel measurement (``tprf solve sss``): matching
    against the rod model R(t) = e^{−(μa+μb)t} I1(μb t)/t, binned by the sensor. ``energy``
    and ``delay`` are the known pulse energy and entry delay (default: that of the
    microgeometry worlds, ``tprf::inverse::sss::MICRO_DELAY``)."""
    s, b, p, r, a, sigma = _setup(measurement, samples, bins, pulse, response, ambient,
                                  noise_sigma)
    extra = {} if delay is None else {"delay": float(delay)}
    d, fitted = _tprf.solve_sss(s, b, p, float(sigma), r, a, energy=float(energy),
                                mu_a=tuple(mu_a), mu_b=tuple(mu_b), steps=int(steps), **extra)
    return SssReport(estimate=d["estimate"], uncertainty=d["uncertainty"], stop=d["stop"],
                     mean_free_path=d["mean_free_path"], fitted=fitted, report=d)
