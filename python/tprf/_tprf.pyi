"""Type stubs of tprf's native core (PyO3). The public API is the ``tprf`` package; these are
the functions it calls. ``python/tests/test_stubs.py`` checks that this file names exactly
what the extension defines."""

import os
from fractions import Fraction
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Number = Union[int, float, Fraction, str]
_Bins = Union[str, Tuple[_Number, _Number, int], Sequence[Any]]

class TprfError(ValueError):
    """Bad input to tprf; ``field`` names the offending field (or None)."""

    field: Optional[str]

class WorldError(TprfError): ...
class BudgetError(TprfError): ...
class SensorError(TprfError): ...
class SolveError(TprfError): ...
class ExportError(TprfError): ...

class World:
    """A validated 1D world."""

    @staticmethod
    def from_json(source: Union[str, os.PathLike[str]]) -> World: ...
    @staticmethod
    def from_dict(spec: Dict[str, Any]) -> World: ...
    @staticmethod
    def builtin(name: str) -> World: ...
    @staticmethod
    def builtin_names() -> List[str]: ...
    @property
    def name(self) -> str: ...
    @property
    def observers(self) -> List[str]: ...
    @property
    def positions(self) -> List[Fraction]: ...
    @property
    def emitted_energy(self) -> Fraction: ...
    def to_json(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def __eq__(self, other: object) -> bool: ...

class Scene:
    """A validated 2D scene."""

    @staticmethod
    def from_json(source: Union[str, os.PathLike[str]]) -> Scene: ...
    @staticmethod
    def from_dict(spec: Dict[str, Any]) -> Scene: ...
    @staticmethod
    def builtin(name: str) -> Scene: ...
    @staticmethod
    def builtin_names() -> List[str]: ...
    @property
    def name(self) -> str: ...
    @property
    def observers(self) -> List[str]: ...
    @property
    def cameras(self) -> List[Tuple[str, int]]: ...
    @property
    def segments(self) -> List[str]: ...
    def to_json(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def __eq__(self, other: object) -> bool: ...

class Measurement:
    """A simulated or loaded sensor measurement."""

    @staticmethod
    def from_json(source: Union[str, os.PathLike[str]]) -> Measurement: ...
    @property
    def expected(self) -> npt.NDArray[np.float64]: ...
    @property
    def noisy(self) -> npt.NDArray[np.float64]: ...
    @property
    def expected_exact(self) -> Optional[List[Fraction]]: ...
    @property
    def expected_error(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def windows(self) -> npt.NDArray[np.float64]: ...
    @property
    def bins(self) -> Optional[Tuple[Fraction, Fraction, int]]: ...
    @property
    def pulse(self) -> str: ...
    @property
    def response(self) -> str: ...
    @property
    def ambient(self) -> Fraction: ...
    @property
    def noise(self) -> List[Dict[str, Any]]: ...
    @property
    def gaussian_sigma(self) -> Optional[float]: ...
    @property
    def seed(self) -> int: ...
    @property
    def world(self) -> Optional[str]: ...
    @property
    def observer(self) -> Optional[str]: ...
    @property
    def mode(self) -> Optional[str]: ...
    @property
    def stop(self) -> Optional[Dict[str, Any]]: ...
    @property
    def train_terms(self) -> Optional[int]: ...
    @property
    def warnings(self) -> List[str]: ...
    def to_json(self) -> str: ...
    def save(self, path: Union[str, os.PathLike[str]], format: Optional[str] = None) -> None: ...
    def __len__(self) -> int: ...

def render(
    world: World,
    horizon: Optional[_Number] = None,
    bounces: Optional[int] = 64,
    energy_threshold: Optional[_Number] = None,
    max_events: int = 10_000_000,
    max_terms: Optional[int] = None,
    exact: bool = False,
) -> Dict[str, Any]: ...
def steady_state(world: World) -> Dict[str, Any]: ...
def parse_number(value: _Number) -> Fraction: ...
def measure(
    world: World,
    bins: _Bins,
    pulse: str = "dirac",
    response: str = "dirac",
    ambient: Optional[_Number] = None,
    noise: List[str] = ...,
    seed: int = 0,
    observer: Optional[str] = None,
    horizon: Optional[_Number] = None,
    bounces: Optional[int] = 64,
    energy_threshold: Optional[_Number] = None,
    max_events: int = 10_000_000,
    max_terms: Optional[int] = None,
    exact: bool = True,
) -> Measurement: ...
def render_scene(
    scene: Scene,
    horizon: Optional[_Number] = None,
    bounces: Optional[int] = 64,
    energy_threshold: Optional[_Number] = None,
    max_events: int = 10_000_000,
    max_terms: Optional[int] = None,
    max_memory: Optional[int] = 2147483648,
) -> Dict[str, Any]: ...
def render_scene_report(
    scene: Scene,
    horizon: Optional[_Number] = None,
    bounces: Optional[int] = 64,
    energy_threshold: Optional[_Number] = None,
    max_events: int = 10_000_000,
    max_terms: Optional[int] = None,
    max_memory: Optional[int] = 2147483648,
) -> str: ...
def measure_scene(
    scene: Scene,
    bins: _Bins,
    pulse: str = "dirac",
    response: str = "dirac",
    ambient: Optional[_Number] = None,
    noise: List[str] = ...,
    seed: int = 0,
    observer: Optional[str] = None,
    horizon: Optional[_Number] = None,
    bounces: Optional[int] = 64,
    energy_threshold: Optional[_Number] = None,
    max_events: int = 10_000_000,
    max_terms: Optional[int] = None,
    max_memory: Optional[int] = 2147483648,
) -> Union[Measurement, Dict[str, Any]]: ...
def solve_range(
    samples: Sequence[float],
    bins: _Bins,
    pulse: str,
    noise_sigma: float,
    response: str = "dirac",
    depth_range: Tuple[float, float] = (0.1, 1.9),
    reflectance_range: Tuple[float, float] = (0.02, 1.0),
) -> Tuple[Dict[str, Any], Optional[np.ndarray]]: ...
def solve_layers_exact(
    world: World, interfaces: Optional[int] = None, horizon: Optional[_Number] = None
) -> Tuple[Dict[str, Any], Fraction]: ...
def solve_layers(
    samples: Sequence[float],
    bins: _Bins,
    pulse: str,
    noise_sigma: float,
    interfaces: int,
    response: str = "dirac",
    ambient: Optional[_Number] = None,
) -> Tuple[Dict[str, Any], np.ndarray]: ...
def solve_sss(
    samples: Sequence[float],
    bins: _Bins,
    pulse: str,
    noise_sigma: float,
    response: str = "dirac",
    ambient: Optional[_Number] = None,
    energy: float = 1.0,
    delay: float = 0.75,
    mu_a: Tuple[float, float] = (0.0, 1.5),
    mu_b: Tuple[float, float] = (0.2, 5.0),
    steps: int = 11,
) -> Tuple[Dict[str, Any], np.ndarray]: ...
def mitsuba_export(
    world: World,
    bins: _Bins,
    spp: int = 1024,
    observer: Optional[str] = None,
    pixels: int = 8,
    max_depth: Optional[int] = None,
    max_events: int = 10_000_000,
) -> Dict[str, Any]: ...
def chi2_sf(x: float, dof: float) -> float: ...
def binomial_tails(k: int, n: int, p: float) -> Tuple[float, float]: ...
