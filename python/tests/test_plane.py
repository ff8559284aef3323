"""2D scenes from Python against the command line, and one case derived by hand.

Expected values come from the `tprf` CLI run as a separate process on the same scene file
(`tprf render SCENE.json`, `tprf measure SCENE.json`), or from the image method and
flatland radiometry worked out in the comments.
"""

from __future__ import annotations

import json
import math
from fractions import Fraction

import numpy as np
import pytest

import tprf
from conftest import ROOT

SCENES = ROOT / "examples" / "scenes"
CORNER = SCENES / "mirror-corner.json"
ALL_SCENES = sorted(SCENES.glob("*.json"))


def _f64(x):
    """A report number: `{"f64": x}` (float mode) or a bare number."""
    return x["f64"] if isinstance(x, dict) else x


def _cli_entries(report, name):
    """The report's entries of one scene observer, in order (one per camera pixel)."""
    return [o for o in report["observers"] if o["observer"] == name]


@pytest.mark.parametrize("path", ALL_SCENES, ids=lambda p: p.stem)
def test_render_matches_cli_term_by_term(cli_json, path):
    report = cli_json("render", path, "--horizon", "16", "--bounces", "4")
    scene = tprf.Scene.from_json(path)
    r = tprf.render(scene, horizon=16, bounces=4)
    assert r.dimension == 2 and r.mode == report["mode"] == "f64"
    assert r.time_quantum is None
    assert r.stop.reason == report["stop"]["reason"]
    assert r.stop.events == report["stop"]["events"]
    assert list(r.observers) == scene.observers
    cameras = dict(scene.cameras)
    for name in scene.observers:
        resp = r[name]
        entries = _cli_entries(report, name)
        terms = [(o.get("pixel"), t) for o in entries for t in o["terms"]]
        assert len(resp) == len(terms), name
        # Bit-identical floats: JSON's shortest round-trip text reads back to the same f64.
        assert list(resp.times) == [t["time"]["f64"] for _, t in terms]
        assert list(resp.time_lo) == [t["time"]["lo"] for _, t in terms]
        assert list(resp.time_hi) == [t["time"]["hi"] for _, t in terms]
        assert resp.time_exact == [t["time"]["exact"] for _, t in terms]
        assert list(resp.weights) == [_f64(t["weight"]) for _, t in terms]
        assert list(resp.bounces) == [t["bounces"] for _, t in terms]
        assert resp.definition == entries[0]["definition"].split(":")[0]
        if name in cameras:
            assert list(resp.pixels) == [p for p, _ in terms]
            assert len(entries) == cameras[name]
            # One pixel's terms are that pixel's report entry (a camera that sees only
            # diffuse light, as in the toy scenes, has no Dirac terms in any pixel).
            p = next((o["pixel"] for o in entries if o["terms"]), None)
            if p is None:
                assert len(resp) == 0
            else:
                one = resp.of_pixel(p)
                want = next(o for o in entries if o["pixel"] == p)["terms"]
                assert one.pixel == p and list(one.weights) == [_f64(t["weight"]) for t in want]
        else:
            assert resp.pixels is None and len(entries) == 1
            assert float(resp.total()) == pytest.approx(_f64(entries[0]["total"]), rel=1e-12)
    led = report["ledger"]
    for key in ("emitted", "absorbed", "escaped", "in_flight", "imbalance"):
        assert getattr(r.ledger, key) == _f64(led[key]), key
    assert r.ledger.error_bound == led["error_bound"]


# The library's own claim, `|imbalance| <= error_bound`, checked through the bindings. It used
# to fail for mirror-box at this budget (imbalance -9.95e-12 against error_bound 1.49e-12: the
# horizon 16 touches a beam's time minimum exactly, and parent and child beams decided the
# rounding-noise window independently); fixed in the library, with a Rust regression test
# (tests/plane_properties.rs, mirror_box_horizon_tangent_to_a_beam_balances_the_ledger).
@pytest.mark.parametrize("path", ALL_SCENES, ids=lambda p: p.stem)
def test_ledger_balances_to_its_bound(path):
    r = tprf.render(tprf.Scene.from_json(path), horizon=16, bounces=4)
    assert abs(r.ledger.imbalance) <= r.ledger.error_bound


def test_render_report_is_the_cli_text(cli):
    text = cli("render", CORNER, "--horizon", "16", "--bounces", "8").stdout
    got = tprf.render_report(tprf.Scene.from_json(CORNER), horizon=16, bounces=8)
    assert got == text


def test_single_mirror_by_the_image_method():
    # A point pulse (energy 1) at the origin, a mirror with R = 1/2 along y = 3 for
    # x in [-5, 5], a fluence observer at (1, 0).
    #
    # Direct light: distance 1, so time 1 (c = 1). Flatland (REFERENCE §5): the isotropic
    # point has intensity I = 1/(2π) per radian; a fluence observer reads I·ΠR / w with
    # w the ray tube's width, the unfolded length from the source; directly w = 1, so the
    # weight is 1/(2π).
    #
    # Reflection: the mirrored source is (0, 6); the path from it to (1, 0) crosses y = 3
    # at x = 1/2, on the mirror. Time = |(1, 0) − (0, 6)| = √37 (exact text "sqrt(37)").
    # The unfolded tube width is √37, so the weight is (1/2)·(1/(2π))/√37.
    #
    # Ledger: the mirror subtends 2·atan(5/3) radians from the source, so it receives
    # 2·atan(5/3)/(2π) and absorbs half of that (R = 1/2, no transmission): atan(5/3)/(2π).
    scene = tprf.Scene.from_dict({
        "dimension": 2, "name": "one mirror",
        "segments": [{"name": "m", "from": [-5, 3], "to": [5, 3],
                      "material": {"type": "mirror", "reflectance": Fraction(1, 2)}}],
        "emitters": [{"type": "point", "name": "e", "position": [0, 0]}],
        "observers": [{"type": "point", "name": "o", "position": [1, 0],
                       "definition": "fluence"}],
    })
    r = tprf.render(scene, bounces=1)
    o = r["o"]
    assert o.time_exact == ["1", "sqrt(37)"]
    assert list(o.bounces) == [0, 1]
    assert o.times[0] == 1.0
    assert o.times[1] == pytest.approx(math.sqrt(37), rel=1e-15)
    assert o.time_lo[1] <= math.sqrt(37) <= o.time_hi[1]
    assert o.weights[0] == pytest.approx(1 / (2 * math.pi), rel=1e-12)
    assert o.weights[1] == pytest.approx(0.5 / (2 * math.pi * math.sqrt(37)), rel=1e-12)
    assert o.definition == "fluence" and o.pixels is None
    assert r.ledger.emitted == pytest.approx(1.0)
    absorbed = math.atan(5 / 3) / (2 * math.pi)
    assert r.ledger.absorbed == pytest.approx(absorbed, abs=r.ledger.error_bound + 1e-12)
    assert abs(r.ledger.imbalance) <= r.ledger.error_bound


@pytest.mark.parametrize("noise", [[], ["gaussian:0.001"]])
def test_measure_camera_streak_matches_cli(cli, tmp_path, noise):
    args = ["--bins", "0,1/32,512", "--observer", "cam", "--seed", "11", "--pulse",
            "gaussian:0.05"]
    for n in noise:
        args += ["--noise", n]
    out = tmp_path / "streak.json"
    npy = tmp_path / "streak.npy"
    cli("measure", CORNER, *args, "-o", out)
    cli("measure", CORNER, *args, "--format", "npy", "-o", npy)
    want = json.loads(out.read_text())
    scene = tprf.Scene.from_json(CORNER)
    m = tprf.measure(scene, (0, Fraction(1, 32), 512), observer="cam", seed=11,
                     pulse="gaussian:0.05", noise=noise)
    assert isinstance(m, tprf.StreakMeasurement)
    assert m.expected.shape == m.noisy.shape == (64, 512)
    assert m.pixels == want["pixels"] == 64
    assert m.bins == (Fraction(0), Fraction(1, 32), 512)
    assert (want["bins"]["start_opl"], want["bins"]["temporal_bins"]) == ("0", 512)
    assert np.array_equal(m.expected, np.array(want["expected"]))
    assert np.array_equal(m.expected_error, np.array(want["expected_error"]))
    assert np.array_equal(m.noisy, np.array(want["noisy"]))
    assert np.array_equal(m.noisy, np.load(npy))
    assert m.train_terms == want["train_terms"]
    assert m.stop["reason"] == want["stop"]["reason"]
    assert (m.pulse, m.response, m.seed) == (want["pulse"], want["response"], 11)
    if noise:
        assert not np.array_equal(m.noisy, m.expected)
    else:
        assert np.array_equal(m.noisy, m.expected)
    assert m.expected.sum() > 0


def test_measure_point_observer_matches_cli(cli, tmp_path):
    out = tmp_path / "o.json"
    cli("measure", CORNER, "--bins", "0,1/8,128", "--seed", "3", "--noise", "gaussian:0.01",
        "-o", out)
    want = json.loads(out.read_text())
    m = tprf.measure(tprf.Scene.from_json(CORNER), "0,1/8,128", seed=3,
                     noise=["gaussian:0.01"])
    assert isinstance(m, tprf.Measurement)
    assert m.observer == want["observer"] == "o"
    assert list(m.expected) == want["expected"]
    assert list(m.noisy) == want["noisy"]
    assert m.train_terms == want["train_terms"]
    # The JSON is the command line's file, byte for byte (its 2D header included).
    assert m.to_json() + "\n" == out.read_text()
    assert m.world == want["scene"] and want["definition"] == "fluence"


def test_scene_from_dict_equals_from_json_and_round_trips():
    a = tprf.Scene.from_json(CORNER)
    b = tprf.Scene.from_dict(json.loads(CORNER.read_text()))
    c = tprf.Scene.from_json(CORNER.read_text())
    assert a == b == c == tprf.Scene.builtin("mirror-corner")
    assert tprf.Scene.from_dict(a.to_dict()) == a
    assert tprf.Scene.from_json(a.to_json()) == a
    assert a.observers == ["o", "cam"] and a.cameras == [("cam", 64)]
    assert "mirror-corner" in tprf.Scene.builtin_names()


def _corner_with(**changes):
    spec = json.loads(CORNER.read_text())
    spec.update(changes)
    return spec


@pytest.mark.parametrize("spec, field", [
    (_corner_with(segments=[{"name": "wall", "from": [0, 6], "to": [0, 0],
                             "material": {"type": "mirror", "reflectance": "3/2"}}]),
     "segments[0].material.from_front"),
    (_corner_with(segments=[{"name": "wall", "from": [1, 1], "to": [1, 1],
                             "material": {"type": "mirror", "reflectance": "1/2"}}]),
     "segments[0]"),
    (_corner_with(dimension=3), "dimension"),
    (_corner_with(colour="red"), "colour"),
], ids=["reflectance", "zero-length", "dimension", "unknown-field"])
def test_bad_scenes_raise_the_cli_message(cli, tmp_path, spec, field):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(spec))
    r = cli("render", path, check=False)
    assert r.returncode != 0
    message = r.stderr.strip().removeprefix("error: ")
    # From the same file: the command line's message, word for word.
    with pytest.raises(tprf.WorldError) as e:
        tprf.Scene.from_json(path)
    assert str(e.value) == message
    assert e.value.field == field
    # From text and from a dict: the same field (the text has no file name to give).
    with pytest.raises(tprf.WorldError) as t:
        tprf.Scene.from_json(json.dumps(spec))
    with pytest.raises(tprf.WorldError) as d:
        tprf.Scene.from_dict(spec)
    assert t.value.field == d.value.field == field
    assert message.endswith(str(t.value).split(" (line ")[-1])


def test_bad_arguments_raise_not_crash():
    scene = tprf.Scene.builtin("mirror-corner")
    with pytest.raises(tprf.BudgetError) as e:
        tprf.render(scene, exact=True)
    assert e.value.field == "exact"
    with pytest.raises(tprf.BudgetError) as e:
        tprf.render(scene, horizon=-1)
    assert e.value.field == "horizon"
    with pytest.raises(tprf.SensorError) as e:
        tprf.measure(scene, (0, 1, 4), observer="nobody")
    assert e.value.field == "observer" and "o, cam" in str(e.value)
    with pytest.raises(tprf.SensorError):
        tprf.measure(scene, (0, 0, 4))
    with pytest.raises(tprf.WorldError):
        tprf.Scene.from_dict([1, 2])
    with pytest.raises(tprf.WorldError):
        tprf.Scene.builtin("nope")
    with pytest.raises(tprf.WorldError):
        tprf.Scene.from_json(str(ROOT / "no-such-scene.json"))


def test_memory_budget_stops_with_a_reason():
    # A tiny memory budget binds: the render stops early and says why (no crash).
    r = tprf.render(tprf.Scene.builtin("mirror-box"), horizon=40, bounces=8, max_memory=1)
    assert r.stop.reason == "memory_limit"
