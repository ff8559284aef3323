"""The Python API against the command line: the same numbers for the same inputs.

Every expected value here comes from an independent computation: the `tprf` CLI run as a
separate process on the same world file, or a value derived by hand (said where).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from fractions import Fraction

import numpy as np
import pytest

import tprf
from conftest import ROOT, WORLDS

SEED = WORLDS / "seed-two-walls.json"
GLASS = WORLDS / "glass-slab.json"
ABSORBING = WORLDS / "absorbing-stack.json"


def _exact(x):
    return Fraction(x["exact"])


@pytest.mark.parametrize("path", [SEED, GLASS, ABSORBING])
def test_render_exact_matches_cli(cli_json, path):
    report = cli_json("render", path, "--horizon", "12", "--bounces", "16", "--no-steady")
    r = tprf.render(tprf.World.from_json(path), horizon=12, bounces=16, exact=True)
    assert r.mode == "exact"
    assert r.stop.reason == report["stop"]["reason"]
    assert r.stop.events == report["stop"]["events"]
    assert len(r.observers) == len(report["observers"])
    for o in report["observers"]:
        resp = r[o["observer"]]
        assert list(resp.times) == [Fraction(t["time"]["exact"]) for t in o["terms"]]
        assert list(resp.weights) == [Fraction(t["weight"]["exact"]) for t in o["terms"]]
        assert list(resp.bounces) == [t["bounces"] for t in o["terms"]]
        assert all(isinstance(t, Fraction) for t in resp.times)
    led = report["ledger"]
    for key in ("emitted", "absorbed", "escaped", "in_flight", "imbalance"):
        assert getattr(r.ledger, key) == _exact(led[key]), key
    # Exact mode: the ledger balances exactly.
    assert r.ledger.imbalance == 0
    assert r.ledger.emitted == r.ledger.absorbed + r.ledger.escaped + r.ledger.in_flight
    names = {"interface": "interfaces", "medium": "media"}
    for key in ("absorbed_by", "escaped_by"):
        want = {f"{names[a['element']['kind']]}[{a['element']['index']}]": _exact(a["energy"])
                for a in led[key]}
        assert getattr(r.ledger, key) == want


def test_render_f64_matches_cli(cli_json):
    report = cli_json("render", GLASS, "--horizon", "12", "--f64", "--no-steady")
    r = tprf.render(tprf.World.from_json(GLASS), horizon=12)
    assert r.mode == "f64"
    for o in report["observers"]:
        resp = r[o["observer"]]
        assert resp.times.dtype == np.float64 and resp.weights.dtype == np.float64
        # serde_json writes the shortest round-trip decimal: parsing gives the same f64.
        assert resp.weights.tolist() == [t["weight"]["f64"] for t in o["terms"]]
        assert resp.times.tolist() == [t["time"]["f64"] for t in o["terms"]]


def test_seed_world_by_hand():
    # Seed world (REFERENCE.md §2): walls at ±1 with R = 1/2, a unit pulse each way from 0, the
    # observer at 1/2 reading right-travelling light: the right-going pulse arrives at t = 1/2;
    # every later arrival has gone once more around (2 units of path: left wall, back) with
    # one more reflection, so TPRF = Σ_k 2^-k δ(t − 1/2 − 2k).
    r = tprf.render(tprf.World.from_json(SEED), horizon=5, exact=True)
    assert list(r["o"].times) == [Fraction(1, 2), Fraction(5, 2), Fraction(9, 2)]
    assert list(r["o"].weights) == [1, Fraction(1, 2), Fraction(1, 4)]
    assert r.stop.reason == "horizon"


def test_steady_state_matches_cli(cli_json):
    report = cli_json("render", SEED, "--horizon", "1")
    s = tprf.steady_state(tprf.World.from_json(SEED))
    for o in report["observers"]:
        assert s.observers[o["observer"]] == _exact(o["steady_total"])
    # By hand: 1 + 1/2 + 1/4 + … = 2 (the geometric series of the seed world).
    assert s.observers["o"] == 2
    assert s.ledger.in_flight == 0 and s.ledger.imbalance == 0


@pytest.mark.parametrize("extra", [
    [],
    ["--pulse", "gaussian:0.05", "--noise", "gaussian:0.0005"],
    ["--pulse", "box:0.1", "--ambient", "1/100", "--noise", "shot:scale=1e5",
     "--noise", "gaussian:0.0005"],
])
def test_measure_is_bit_identical_to_cli(cli_json, extra):
    report = cli_json("measure", SEED, "--bins", "0,0.01,1600", "--seed", "7", "--format",
                      "json", *extra)
    kw = {"pulse": "dirac", "noise": [], "ambient": None}
    args = list(extra)
    while args:
        flag, value = args.pop(0), args.pop(0)
        if flag == "--noise":
            kw["noise"].append(value)
        else:
            kw[flag[2:]] = value
    m = tprf.measure(tprf.World.from_json(SEED), (0, Fraction(1, 100), 1600), seed=7, **kw)
    assert isinstance(m.expected, np.ndarray) and m.expected.dtype == np.float64
    assert m.expected.shape == (1600,)
    # Bit-identical: compare the IEEE bit patterns, not within a tolerance.
    assert np.array_equal(m.expected.view(np.uint64),
                          np.array(report["expected"], dtype=np.float64).view(np.uint64))
    assert np.array_equal(m.noisy.view(np.uint64),
                          np.array(report["noisy"], dtype=np.float64).view(np.uint64))
    if report.get("expected_exact") is None:  # a Gaussian pulse has no exact bin values
        assert m.expected_exact is None
    else:
        assert [Fraction(x) for x in report["expected_exact"]] == m.expected_exact


def test_measure_npy_file_matches(cli, tmp_path):
    out = tmp_path / "m.npy"
    cli("measure", SEED, "--bins", "0,0.5,16", "--noise", "gaussian:0.01", "--seed", "3",
        "--format", "npy", "-o", out)
    m = tprf.measure(tprf.World.from_json(SEED), "0,0.5,16", noise=["gaussian:0.01"], seed=3)
    saved = np.load(out)
    # The CLI's .npy has one row per bin: window start, window end, expected, noisy.
    assert saved.dtype == np.float64 and saved.shape == (16, 4)
    assert np.array_equal(saved[:, 0], 0.5 * np.arange(16))
    assert np.array_equal(saved[:, 2], m.expected)
    assert np.array_equal(saved[:, 3], m.noisy)


def test_solve_range_matches_cli(cli_json, tmp_path):
    world = WORLDS / "single-interface.json"
    meas = tmp_path / "m.json"
    m = tprf.measure(tprf.World.from_json(world), (0, 0.01, 400), pulse="gaussian:0.02",
                     noise=["gaussian:0.001"], seed=7)
    m.save(meas)
    report = cli_json("solve", "range", meas)
    py = tprf.solve.range(tprf.Measurement.from_json(meas))
    # The same typed tprf-solve/1 report, field for field (floats bit for bit).
    assert py.report == report
    assert report["format"] == "tprf-solve/1" and report["application"] == "range"
    for name in ("cfd", "gaussian_fit", "matching"):
        assert py.estimators[name] == report["estimators"][name], name
    assert py.estimate == report["estimate"] and py.stop == report["stop"]
    assert py.fitted.shape == (400,)


# The layered geometry of tprf::inverse::layers (boundary at −1, emitter at −1/2, observer at
# −1/4) with two hidden lossless interfaces.
LAYERED = {"interfaces": [
    {"position": -1, "type": "boundary"},
    {"position": 0, "type": "partial",
     "from_left": {"reflectance": "1/4", "transmittance": "3/4"}},
    {"position": "1/2", "type": "partial",
     "from_left": {"reflectance": "1/2", "transmittance": "1/2"}}],
    "emitters": [{"position": "-1/2", "to_right": 1}],
    "observers": [{"name": "probe", "position": "-1/4", "from_right": 1}]}


def test_solve_layers_and_sss_match_cli(cli_json, tmp_path):
    meas = tmp_path / "m.json"
    m = tprf.measure(tprf.World.from_dict(LAYERED), (0, 0.01, 300), pulse="gaussian:0.02",
                     noise=["gaussian:0.001"], seed=11)
    m.save(meas)
    report = cli_json("solve", "layers", meas, "--interfaces", "2")
    py = tprf.solve.layers(tprf.Measurement.from_json(meas), interfaces=2)
    assert py.report == report
    assert report["application"] == "layers" and "truth" in report and report["truth"] is None
    assert py.estimate == report["estimate"] and py.fitted.shape == (300,)
    report = cli_json("solve", "sss", meas)
    py = tprf.solve.sss(tprf.Measurement.from_json(meas))
    assert py.report == report
    assert report["application"] == "sss" and py.mean_free_path == report["mean_free_path"]


def test_solve_layers_exact_matches_cli(cli_json, tmp_path):
    # Two hidden lossless interfaces in the layered geometry (boundary at −1, emitter at −1/2,
    # observer at −1/4): exact peeling recovers the world's own positions and reflectances.
    spec = {"interfaces": [
        {"position": -1, "type": "boundary"},
        {"position": 0, "type": "partial",
         "from_left": {"reflectance": "1/4", "transmittance": "3/4"}},
        {"position": "1/2", "type": "partial",
         "from_left": {"reflectance": "1/2", "transmittance": "1/2"}}],
        "emitters": [{"position": "-1/2", "to_right": 1}],
        "observers": [{"name": "probe", "position": "-1/4", "from_right": 1}]}
    path = tmp_path / "layers.json"
    path.write_text(json.dumps(spec))
    report = cli_json("solve", "layers", "--simulate", path, "--exact", "--interfaces", "2")
    py = tprf.solve.layers_exact(tprf.World.from_dict(spec), interfaces=2)
    assert py.positions == [Fraction(x) for x in report["estimate"]["positions"]]
    assert py.reflectances == [Fraction(x) for x in report["estimate"]["reflectances"]]
    assert py.positions == [0, Fraction(1, 2)] and py.reflectances == [Fraction(1, 4),
                                                                       Fraction(1, 2)]
    assert py.recovered_world_equals_original is report["recovered_world_equals_original"]
    # The whole report is the CLI's (truth included: the world's own stack).
    assert py.report == report
    assert report["truth"] == {"positions": [0.0, 0.5], "reflectances": [0.25, 0.5]}
    assert py.horizon == Fraction(3, 4) + 2 * Fraction(1, 2) + 2


def test_world_round_trip_and_properties():
    w = tprf.World.from_json(SEED)
    assert w == tprf.World.from_dict(json.loads(SEED.read_text()))
    assert w == tprf.World.from_json(SEED.read_text())
    assert w == tprf.World.from_dict(w.to_dict())
    assert w.observers == ["o"]
    assert w.positions == [-1, 1]


def test_help_shows_docstrings():
    assert "horizon" in tprf.render.__doc__
    assert "bit-identical" in tprf.measure.__doc__
    assert tprf.World.from_json.__doc__
    assert "start_opl" in tprf.mitsuba.scene.__doc__


# Bad input: exceptions with the field, the same message as the CLI, never a crash.

def test_bad_world_same_message_as_cli(cli, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"interfaces": [{"position": "x", "type": "virtual"}]}')
    r = cli("render", bad, check=False)
    assert r.returncode != 0
    with pytest.raises(tprf.WorldError) as e:
        tprf.World.from_json(bad)
    assert e.value.field == "interfaces[0].position"
    assert str(e.value) in r.stderr
    with pytest.raises(tprf.WorldError) as e:
        tprf.World.from_dict({"interfaces": [{"position": "x", "type": "virtual"}]})
    assert e.value.field == "interfaces[0].position"
    assert "is not a rational number" in str(e.value)


@pytest.mark.parametrize("spec,field", [
    ({"interfaces": 3}, "interfaces"),
    ({"interfaces": [{"position": 0, "type": "warp"}]}, "interfaces[0].type"),
    ({"interfaces": [{"position": 0, "type": "partial",
                      "from_left": {"reflectance": 2, "transmittance": 0}}],
      "emitters": [{"position": 1, "to_left": 1}]}, "interfaces[0].from_left"),
])
def test_bad_worlds_name_their_field(spec, field):
    with pytest.raises(tprf.WorldError) as e:
        tprf.World.from_dict(spec)
    assert e.value.field is not None and e.value.field.startswith(field), e.value.field


def test_bad_budgets_and_sensors():
    w = tprf.World.from_json(SEED)
    with pytest.raises(tprf.BudgetError) as e:
        tprf.render(w, horizon=-1)
    assert e.value.field == "horizon"
    with pytest.raises(tprf.BudgetError) as e:
        tprf.render(w, horizon="abc")
    assert e.value.field == "horizon"
    with pytest.raises(tprf.SensorError) as e:
        tprf.measure(w, (0, 0, 4))
    assert e.value.field == "bins"
    with pytest.raises(tprf.SensorError) as e:
        tprf.measure(w, (0, 1, 4), noise=["bogus:1"])
    assert e.value.field == "noise[0]"
    with pytest.raises(tprf.TprfError):
        tprf.measure(w, (0, 1, 4), observer="nobody")
    with pytest.raises(tprf.WorldError):
        tprf.World.from_json(ROOT / "no-such-world.json")
    with pytest.raises(tprf.ExportError) as e:
        tprf.mitsuba.reference(tprf.World.from_json(ABSORBING), bins=(0.0625, 0.125, 8))
    assert e.value.field is not None


def test_bad_input_in_subprocess_does_not_crash():
    # A hostile mix of inputs in a fresh interpreter: every one must raise, none may abort.
    code = """
import tprf
bad = [lambda: tprf.World.from_dict(None), lambda: tprf.World.from_dict({"interfaces": [[]]}),
       lambda: tprf.World.from_json("{"), lambda: tprf.measure(None, (0, 1, 2)),
       lambda: tprf.measure(tprf.World.builtin("seed-two-walls"), (0, 1)),
       lambda: tprf.measure(tprf.World.builtin("seed-two-walls"), (0, 1, -2)),
       lambda: tprf.render(tprf.World.builtin("seed-two-walls"), bounces=-1),
       lambda: tprf.mitsuba.reference(tprf.World.builtin("seed-two-walls"), bins="x")]
n = 0
for f in bad:
    try:
        f()
    except (tprf.TprfError, TypeError, ValueError, OverflowError):
        n += 1
print(n)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "8"


def test_render_releases_the_gil():
    # While a render runs on another thread, this thread keeps running: no gap between two
    # iterations of the loop is anywhere near the render's own duration.
    w = tprf.World.from_json(SEED)
    done = threading.Event()
    took = []

    def work():
        t0 = time.perf_counter()
        # Exact weights 2^-k: no underflow ends the series early (f64 weights reach 0 and
        # the run is exhausted after ~2000 events).
        tprf.render(w, horizon=None, bounces=None, max_events=3000, exact=True)
        took.append(time.perf_counter() - t0)
        done.set()

    th = threading.Thread(target=work)
    stamps = [time.perf_counter()]
    th.start()
    while not done.is_set():
        stamps.append(time.perf_counter())
    th.join()
    gap = max(np.diff(stamps))
    assert took[0] > 0.05, "the render is too short to tell"
    assert gap < took[0] / 2, (gap, took[0])


def test_ctrl_c_interrupts_a_render():
    # An endless render in a fresh interpreter that sends itself SIGINT after 0.3 s:
    # KeyboardInterrupt must come out of tprf.render promptly. The world is a lossless cavity
    # (two mirrors): the series never decays, so without the interrupt the render would run
    # until max_events = 10^15. (The engine polls every 4096 events; turning the terms found
    # so far into the result is not interruptible, which is what the 10 s allow for.)
    code = """
import os, signal, threading, time, tprf
mirror = {"reflectance": 1, "transmittance": 0}
w = tprf.World.from_dict({"interfaces": [
        {"position": -1, "type": "partial", "from_left": mirror},
        {"position": 1, "type": "partial", "from_left": mirror}],
    "emitters": [{"position": 0, "to_right": 1}],
    "observers": [{"name": "o", "position": "1/2", "from_left": 1}]})
threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
t0 = time.perf_counter()
try:
    tprf.render(w, horizon=None, bounces=None, max_events=10**15)
    print("finished", time.perf_counter() - t0)
except KeyboardInterrupt:
    print("interrupted", time.perf_counter() - t0)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "PYTHONUNBUFFERED": "1"})
    assert r.returncode == 0, r.stderr
    word, seconds = r.stdout.split()
    assert word == "interrupted"
    assert float(seconds) < 10
