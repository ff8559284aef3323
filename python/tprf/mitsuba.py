"""Exact references for mitransient (transient Mitsuba 3).

A 1D layered world is exactly a 3D stack of infinite slabs seen at normal incidence. For such
a world and a histogram, :func:`scene` returns a dict for ``mi.load_dict`` (a
``transient_path`` integrator, an orthographic camera with a ``transient_hdr_film`` of
``start_opl`` / ``bin_width_opl`` / ``temporal_bins``, one plane per interface, a planar area
light) **and** the exact histogram a render converges to, shaped like mitransient's output.
:func:`compare` tests a render against it; :func:`render` renders in passes (mitransient's
film accumulates in float32) and averages in float64.

The mapping, the variance model and what cannot be exported are described in the Rust docs
of ``tprf::export::mitsuba`` and in the notes (``Reference.notes``). In short: every
scattering is analog, Russian roulette is off and no path ending inside the histogram is
truncated, so each camera sample adds 0 or exactly ``sample_weight`` C to one bin, and after
N samples bin b has mean μ_b and variance μ_b (C − μ_b) / N.

mitsuba and mitransient are imported only when needed (``pip install mitsuba mitransient``).
Dr.Jit's LLVM backend needs a system libLLVM: on Debian ``apt-get install libllvm19`` and
``DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so``.

>>> import tprf
>>> w = tprf.World.from_dict({
...     "interfaces": [{"position": -1, "type": "virtual"},
...                    {"position": 1, "type": "partial",
...                     "from_left": {"reflectance": "1/2", "transmittance": 0}}],
...     "emitters": [{"position": 0, "to_right": 1}],
...     "observers": [{"name": "o", "position": "1/4", "from_right": 1}]})
>>> ref = tprf.mitsuba.reference(w, bins=(1.5, 0.5, 2))
>>> ref.histogram.tolist(), ref.expected.shape
([0.5, 0.0], (8, 8, 2, 1))
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _tprf
from ._tprf import ExportError, TprfError, World

__all__ = ["DEFAULT_VARIANT", "Reference", "Rendered", "Comparison", "Disagreement",
           "reference", "scene", "render", "compare", "expected_l1", "load_mitsuba"]

DEFAULT_VARIANT = "llvm_ad_mono"
"""The Mitsuba variant set when none is (monochrome, CPU through Dr.Jit's LLVM backend)."""


DEBIAN_LIBLLVM = "/usr/lib/x86_64-linux-gnu/libLLVM-19.so"
"""Debian's libLLVM 19 (``apt-get install libllvm19``): used for Dr.Jit's LLVM backend when
``DRJIT_LIBLLVM_PATH`` is not set (older LLVM versions crash or are refused)."""


def load_mitsuba(variant: Optional[str] = None):
    """Imports mitsuba and mitransient, setting ``variant`` (or :data:`DEFAULT_VARIANT` when
    no variant is set yet), and returns the ``mitsuba`` module. Points Dr.Jit at
    :data:`DEBIAN_LIBLLVM` when ``DRJIT_LIBLLVM_PATH`` is unset and that file exists."""
    if "DRJIT_LIBLLVM_PATH" not in os.environ and os.path.isfile(DEBIAN_LIBLLVM):
        os.environ["DRJIT_LIBLLVM_PATH"] = DEBIAN_LIBLLVM
    try:
        import mitsuba as mi
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("tprf.mitsuba needs mitsuba and mitransient: "
                          "pip install mitsuba mitransient") from e
    if variant is not None:
        if mi.variant() != variant:
            mi.set_variant(variant)
    elif mi.variant() is None:
        mi.set_variant(DEFAULT_VARIANT)
    try:
        import mitransient  # noqa: F401  (registers transient_path, transient_hdr_film)
    except ImportError as e:  # pragma: no cover
        raise ImportError("tprf.mitsuba needs mitransient: pip install mitransient") from e
    return mi


def _transform(mi, ops: Sequence[Dict[str, Any]]):
    T = mi.ScalarTransform4f
    m = T()
    for op in ops:
        (kind, arg), = op.items()
        if kind == "scale":
            step = T().scale(arg)
        elif kind == "translate":
            step = T().translate(arg)
        elif kind == "rotate":
            step = T().rotate(arg["axis"], arg["angle"])
        elif kind == "look_at":
            step = T().look_at(origin=arg["origin"], target=arg["target"], up=arg["up"])
        else:  # pragma: no cover - the Rust side writes only these
            raise TprfError(f"unknown transform step {kind!r}")
        m = step @ m
    return m


def _to_mi(mi, tree: Any) -> Any:
    if isinstance(tree, dict):
        if set(tree) == {"__transform__"}:
            return _transform(mi, tree["__transform__"])
        return {k: _to_mi(mi, v) for k, v in tree.items()}
    return tree


@dataclass(frozen=True)
class Reference:
    """A world exported for mitransient, with its exact answer.

    ``scene`` is the dict for ``mi.load_dict`` (None when made without mitsuba: see
    :func:`reference`); ``tree`` the same with transforms as plain data. ``expected`` is the
    exact histogram shaped like mitransient's transient output ``(pixels, pixels, bins, 1)``
    (float64; every pixel sees the same histogram), ``histogram`` the same as a 1-D array,
    ``expected_exact`` its exact values. ``sample_weight`` is what one camera sample adds to
    the bin it lands in. Unpacks as ``scene, expected = tprf.mitsuba.scene(...)``.
    """

    scene: Optional[Dict[str, Any]]
    expected: np.ndarray
    histogram: np.ndarray
    expected_exact: List[Fraction]
    sample_weight: Fraction
    bins: Tuple[Fraction, Fraction, int]
    spp: int
    pixels: int
    max_depth: int
    observer: str
    world: str
    impulses: int
    mapping: List[str]
    notes: str
    xml: str
    tree: Dict[str, Any] = field(repr=False)

    def __iter__(self):
        yield self.scene
        yield self.expected

    @property
    def edges(self) -> np.ndarray:
        """The bin edges (float64), ``bins + 1`` of them."""
        start, width, count = self.bins
        return float(start) + float(width) * np.arange(count + 1)

    def variance(self, samples: int) -> np.ndarray:
        """The Monte Carlo variance of each bin after ``samples`` camera samples:
        μ_b (C − μ_b) / N."""
        c = float(self.sample_weight)
        return self.histogram * (c - self.histogram) / samples


def reference(world: World, bins: Any, spp: int = 1024, *, observer: Optional[str] = None,
              pixels: int = 8, max_depth: Optional[int] = None,
              max_events: int = 10_000_000) -> Reference:
    """Like :func:`scene` but without importing mitsuba: ``scene`` is None, ``tree`` holds
    the dict with transforms as data (``{"__transform__": [{"scale": …}, …]}``)."""
    d = _tprf.mitsuba_export(world, bins, spp, observer, pixels, max_depth, max_events)
    hist = np.asarray(d["expected"], dtype=np.float64)
    p = d["pixels"]
    expected = np.broadcast_to(hist[None, None, :, None], (p, p, hist.size, 1)).copy()
    return Reference(scene=None, expected=expected, histogram=hist,
                     expected_exact=d["expected_exact"], sample_weight=d["sample_weight"],
                     bins=tuple(d["bins"]), spp=d["spp"], pixels=p, max_depth=d["max_depth"],
                     observer=d["observer"], world=d["world"], impulses=d["impulses"],
                     mapping=d["mapping"], notes=d["notes"], xml=d["xml"], tree=d["scene"])


def scene(world: World, bins: Any, spp: int = 1024, *, observer: Optional[str] = None,
          pixels: int = 8, max_depth: Optional[int] = None, max_events: int = 10_000_000,
          variant: Optional[str] = None) -> Reference:
    """Exports ``world`` as a mitransient scene and computes the exact histogram a render of
    it converges to.

    ``bins`` is ``(start_opl, bin_width_opl, temporal_bins)`` (or ``"START,WIDTH,COUNT"``);
    ``spp`` the sampler's sample count per pixel; ``observer`` the observer that becomes the
    camera (default: the first); the film is ``pixels`` × ``pixels``; ``max_depth`` defaults
    to the smallest that truncates no path ending inside the histogram (smaller is refused).
    Imports mitsuba (setting ``variant``, or :data:`DEFAULT_VARIANT` if none is set) to build
    the transforms.

    Raises :class:`tprf.ExportError` (with ``field``) for what has no exact counterpart:
    absorbing media, index changes across non-Fresnel interfaces, an observer or emitter in a
    medium of index ≠ 1, several emitters, two-way emitters or observers, a partial interface
    whose transmittance differs by side, and impulses within float32 reach of a bin edge.

    >>> scene_dict, expected = tprf.mitsuba.scene(world, bins=(0, 0.25, 40), spp=4096)
    ... # doctest: +SKIP
    >>> steady, transient = mi.render(mi.load_dict(scene_dict))  # doctest: +SKIP
    """
    ref = reference(world, bins, spp, observer=observer, pixels=pixels, max_depth=max_depth,
                    max_events=max_events)
    mi = load_mitsuba(variant)
    return Reference(**{**ref.__dict__, "scene": _to_mi(mi, ref.tree)})


@dataclass(frozen=True)
class Rendered:
    """A mitransient render averaged over pixels and passes: ``histogram`` (float64, one value
    per bin), ``samples`` = spp × pixels² camera samples in all, the wall-clock ``seconds``
    (``first_pass_seconds`` includes Dr.Jit's kernel compilation)."""

    histogram: np.ndarray
    samples: int
    spp: int
    pixels: int
    passes: int
    seconds: float
    first_pass_seconds: float
    variant: str


def render(ref: Reference, spp: Optional[int] = None, *, seed: int = 0,
           spp_per_pass: int = 4096, variant: Optional[str] = None) -> Rendered:
    """Renders ``ref`` with mitransient at ``spp`` samples per pixel (default ``ref.spp``), in
    passes of at most ``spp_per_pass`` (seeds ``seed``, ``seed + 1``, …), averaging the
    passes in float64: mitransient's film accumulates in float32, which shows at the 10⁻³
    level beyond ~10⁴ samples per pixel in one call."""
    mi = load_mitsuba(variant)
    spp = ref.spp if spp is None else int(spp)
    if spp <= 0:
        raise TprfError(f"spp: {spp} must be ≥ 1")
    if spp_per_pass <= 0:
        raise TprfError(f"spp_per_pass: {spp_per_pass} must be ≥ 1")
    scene_obj = mi.load_dict(_to_mi(mi, ref.tree))
    total = np.zeros(ref.histogram.size, dtype=np.float64)
    done = 0
    passes = 0
    t0 = time.perf_counter()
    first = 0.0
    while done < spp:
        k = min(spp_per_pass, spp - done)
        _, transient = mi.render(scene_obj, spp=k, seed=seed + passes)
        a = np.asarray(transient, dtype=np.float64)
        total += k * a.reshape(a.shape[0] * a.shape[1], a.shape[2], -1)[:, :, 0].mean(axis=0)
        done += k
        passes += 1
        if passes == 1:
            first = time.perf_counter() - t0
    seconds = time.perf_counter() - t0
    return Rendered(histogram=total / spp, samples=spp * ref.pixels * ref.pixels, spp=spp,
                    pixels=ref.pixels, passes=passes, seconds=seconds,
                    first_pass_seconds=first, variant=mi.variant())


@dataclass(frozen=True)
class Disagreement:
    """A bin whose rendered value is beyond k·σ of the exact one: the exact binomial
    two-sided tail probability ``p`` is below that of k σ of a Gaussian."""

    bin: int
    expected: float
    rendered: float
    z: float
    p: float


@dataclass(frozen=True)
class Comparison:
    """The result of :func:`compare`.

    ``l1`` is Σ|rendered − expected| / Σ expected. ``chi2`` / ``dof`` / ``p_value`` are
    Pearson's goodness-of-fit test of the sample counts (bins with fewer than 5 expected
    samples pooled, plus the samples that landed in no bin). ``disagreeing`` lists the bins
    beyond ``k``·σ (σ² = μ (C − μ) / N), judged by exact binomial tails; ``p_k`` is the
    two-sided Gaussian probability of k σ.
    """

    l1: float
    samples: int
    sample_weight: float
    k: float
    p_k: float
    chi2: float
    dof: int
    p_value: float
    sigma: np.ndarray
    z: np.ndarray
    disagreeing: List[Disagreement]

    def ok(self, alpha: float = 1e-4) -> bool:
        """No bin beyond k·σ and the χ² test passes at level ``alpha``."""
        return not self.disagreeing and self.p_value >= alpha

    def summary(self) -> str:
        """One line: L1, χ², p and the disagreeing bins."""
        bad = ", ".join(f"{d.bin} (z = {d.z:+.1f})" for d in self.disagreeing) or "none"
        return (f"L1 = {self.l1:.3e} at N = {self.samples}; chi2 = {self.chi2:.1f} on "
                f"{self.dof} dof (p = {self.p_value:.3g}); bins beyond {self.k:g} sigma: {bad}")


def _histogram(x: Any) -> Tuple[np.ndarray, int]:
    """A 1-D float64 histogram and the number of pixels it averages."""
    if isinstance(x, Reference):
        return x.histogram, 1
    if isinstance(x, Rendered):
        return x.histogram, x.pixels * x.pixels
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 1:
        return a, 1
    if a.ndim == 4:  # (width, height, bins, channels)
        return a[..., 0].reshape(-1, a.shape[2]).mean(axis=0), a.shape[0] * a.shape[1]
    if a.ndim == 3:  # (width, height, bins)
        return a.reshape(-1, a.shape[2]).mean(axis=0), a.shape[0] * a.shape[1]
    raise TprfError(f"expected a histogram of shape (bins,) or mitransient's "
                    f"(width, height, bins, channels), got shape {a.shape}")


def compare(expected: Any, rendered: Any, spp: Optional[int] = None, *, k: float = 5.0,
            sample_weight: Optional[float] = None) -> Comparison:
    """Compares a mitransient render with the exact histogram.

    ``expected`` is a :class:`Reference` or an array (``(bins,)`` or mitransient's shape);
    ``rendered`` mitransient's transient output ``(width, height, bins, channels)``, a 1-D
    histogram or a :class:`Rendered`; ``spp`` the samples per pixel of the render (not needed
    for a :class:`Rendered`), so N = spp × pixels samples in all. ``sample_weight`` C is what
    one sample adds to its bin (taken from a :class:`Reference`; default 1).

    Returns a :class:`Comparison` with the L1 relative error, Pearson's χ² test with the
    Monte Carlo variance μ (C − μ) / N, and the bins beyond ``k``·σ.
    """
    mu, _ = _histogram(expected)
    r, pixels = _histogram(rendered)
    if isinstance(rendered, Rendered):
        if spp is not None and spp != rendered.spp:
            raise TprfError(f"spp: {spp} disagrees with the render's {rendered.spp}")
        n = rendered.samples
    else:
        if spp is None:
            raise TprfError("spp: give the render's samples per pixel")
        n = int(spp) * pixels
    if n <= 0:
        raise TprfError(f"spp: {spp} must be ≥ 1")
    if mu.shape != r.shape:
        raise TprfError(f"the histograms differ in length: {mu.size} expected bins, "
                        f"{r.size} rendered")
    if sample_weight is None:
        sample_weight = float(expected.sample_weight) if isinstance(expected, Reference) else 1.0
    c = float(sample_weight)
    if not c > 0:
        raise TprfError(f"sample_weight: {sample_weight} must be > 0")
    if np.any(mu < 0) or np.any(mu > c * (1 + 1e-12)):
        raise TprfError("expected: every bin must lie in [0, sample_weight] (a bin's mean is "
                        "the sample weight times the probability of landing in it)")
    total = float(mu.sum())
    l1 = float(np.abs(r - mu).sum() / total) if total > 0 else (0.0 if not r.any() else math.inf)
    var = mu * (c - mu) / n
    sigma = np.sqrt(np.maximum(var, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(sigma > 0, (r - mu) / np.where(sigma > 0, sigma, 1.0),
                     np.where(r == mu, 0.0, np.inf * np.sign(r - mu)))

    # Pearson's χ² on counts: bins with ≥ 5 expected samples, the rest pooled, and the samples
    # that landed in no bin; cells under 5 are merged into the largest.
    e_counts = n * mu / c
    o_counts = n * r / c
    cells_e: List[float] = []
    cells_o: List[float] = []
    rest_e = rest_o = 0.0
    for e, o in zip(e_counts, o_counts):
        if e >= 5:
            cells_e.append(float(e))
            cells_o.append(float(o))
        else:
            rest_e += float(e)
            rest_o += float(o)
    miss_e = n - float(e_counts.sum())
    miss_o = n - float(o_counts.sum())
    for e, o in ((rest_e, rest_o), (miss_e, miss_o)):
        if e >= 5:
            cells_e.append(e)
            cells_o.append(o)
        elif cells_e:
            j = int(np.argmax(cells_e))
            cells_e[j] += e
            cells_o[j] += o
    if len(cells_e) >= 2:
        ce, co = np.array(cells_e), np.array(cells_o)
        chi2 = float(((co - ce) ** 2 / ce).sum())
        dof = len(cells_e) - 1
        p_value = _tprf.chi2_sf(chi2, float(dof))
    else:
        chi2, dof, p_value = 0.0, 0, 1.0

    p_k = math.erfc(k / math.sqrt(2.0))
    bad: List[Disagreement] = []
    for b in range(mu.size):
        count = int(round(o_counts[b]))
        if mu[b] == 0:
            p = 1.0 if r[b] == 0 else 0.0
        else:
            below, above = _tprf.binomial_tails(max(count, 0), n, min(mu[b] / c, 1.0))
            p = min(1.0, 2.0 * min(below, above))
        if p < p_k:
            bad.append(Disagreement(bin=b, expected=float(mu[b]), rendered=float(r[b]),
                                    z=float(z[b]), p=p))
    return Comparison(l1=l1, samples=n, sample_weight=c, k=float(k), p_k=p_k, chi2=chi2,
                      dof=dof, p_value=p_value, sigma=sigma, z=z, disagreeing=bad)


def expected_l1(expected: Any, samples: int, sample_weight: Optional[float] = None) -> float:
    """The mean L1 relative error of an unbiased render after ``samples`` camera samples,
    under the binomial model (each bin's count is Binomial(N, μ_b / C); Gaussian mean absolute
    deviation σ·√(2/π) for bins with ≥ 30 expected samples, the exact Poisson one below)."""
    mu, _ = _histogram(expected)
    if sample_weight is None:
        sample_weight = float(expected.sample_weight) if isinstance(expected, Reference) else 1.0
    c = float(sample_weight)
    n = int(samples)
    total = 0.0
    for m in mu:
        lam = n * m / c
        if lam <= 0:
            continue
        if lam >= 30:
            mad = math.sqrt(lam * (1 - m / c)) * math.sqrt(2 / math.pi)
        else:  # E|X − λ| for X ~ Poisson(λ): 2 e^{−λ} λ^{⌊λ⌋+1} / ⌊λ⌋!
            f = math.floor(lam)
            mad = 2 * math.exp(-lam + (f + 1) * math.log(lam) - math.lgamma(f + 1))
        total += mad * c / n
    s = float(mu.sum())
    return total / s if s > 0 else 0.0
