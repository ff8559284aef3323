"""Exact references for mitransient: the export, the statistics of `compare`, and a real
render with the real renderer.

The tests marked `mitransient` need `mitsuba` and `mitransient` from PyPI and a system
libLLVM (Debian: `apt-get install libllvm19`); `.ci/run` installs them. Where they cannot be
imported these tests FAIL with the reason: a comparison that did not run must not pass.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from fractions import Fraction

import numpy as np
import pytest

import tprf
import tprf.mitsuba as tm
from conftest import WORLDS

STACK = WORLDS / "mitsuba-stack.json"
BINS = (Fraction(25, 16), Fraction(1, 4), 40)

# The agreement threshold of the real comparison: no bin may be beyond K σ (judged by exact
# binomial tails), and Pearson's χ² p-value must be at least ALPHA. With 40 bins, the chance
# that an unbiased render fails either is below 10⁻³.
K = 5.0
ALPHA = 1e-4


@pytest.fixture(scope="module")
def ref():
    return tm.reference(tprf.World.from_json(STACK), bins=BINS, spp=4096)


def test_stack_reference_by_hand(ref):
    # Bin i covers [25/16 + i/4, 25/16 + (i+1)/4). Derived by hand (see the world's notes):
    # t = 7/4: the partial reflector's R = 3/10 (bin 0);
    # t = 11/4: T·R_glass·T = (3/5)(1/25)(3/5) = 9/625 (bin 4);
    # t = 15/4 and 19/4: one and two more round trips between the glass's front face (R = 1/25)
    #        and the reflector's back (R = 3/10): (3/5)²(1/25)²(3/10) (bin 8) and
    #        (3/5)²(1/25)³(3/10)² (bin 12);
    # t = 5: through the glass (n = 3/2, optical thickness 9/8) and back off its far face:
    #        (3/5)(24/25)(1/25)(24/25)(3/5) = 5184/390625, alone in bin 13.
    f = Fraction
    assert ref.expected_exact[0] == f(3, 10)
    assert ref.expected_exact[1:4] == [0, 0, 0]
    assert ref.expected_exact[4] == f(9, 625)
    assert ref.expected_exact[8] == f(3, 5) ** 2 * f(1, 25) ** 2 * f(3, 10)
    assert ref.expected_exact[12] == f(3, 5) ** 2 * f(1, 25) ** 3 * f(3, 10) ** 2
    assert ref.expected_exact[13] == f(5184, 390625)
    assert ref.sample_weight == 1
    assert ref.expected.shape == (8, 8, 40, 1)  # mitransient's (width, height, bins, channels)
    assert np.array_equal(ref.histogram, [float(x) for x in ref.expected_exact])
    assert ref.edges[0] == 1.5625 and ref.edges[-1] == 1.5625 + 10


def test_cli_export_matches_python(cli, tmp_path, ref):
    out = tmp_path / "stack"
    cli("export", "mitsuba", STACK, "--bins", "1.5625,0.25,40", "--spp", "4096", "-o", out)
    assert sorted(p.name for p in out.iterdir()) == [
        "README.md", "expected.npy", "expected_exact.json", "scene.xml"]
    npy = np.load(out / "expected.npy")
    assert npy.shape == ref.expected.shape and np.array_equal(npy, ref.expected)
    exact = json.loads((out / "expected_exact.json").read_text())
    assert [Fraction(x) for x in exact["expected"]] == ref.expected_exact
    assert exact["bins"] == {"start_opl": "25/16", "bin_width_opl": "1/4", "temporal_bins": 40}
    assert (out / "scene.xml").read_text() == ref.xml
    notes = (out / "README.md").read_text()
    assert "[start + i·w, start + (i + 1)·w)" in notes


def test_exported_xml_is_a_mitsuba_scene(ref):
    root = ET.fromstring(ref.xml)
    assert root.tag == "scene" and root.get("version") == "3.0.0"
    integrator = root.find("integrator")
    assert integrator.get("type") == "transient_path"
    ints = {e.get("name"): int(e.get("value")) for e in integrator.findall("integer")}
    assert ints == {"max_depth": ref.max_depth, "rr_depth": ref.max_depth}
    sensor = root.find("sensor")
    assert sensor.get("type") == "orthographic"
    near = float(sensor.find("float[@name='near_clip']").get("value"))
    assert 0 < near <= 1e-3
    film = sensor.find("film")
    assert film.get("type") == "transient_hdr_film"
    floats = {e.get("name"): float(e.get("value")) for e in film.findall("float")}
    assert floats == {"start_opl": 1.5625, "bin_width_opl": 0.25}
    assert film.find("integer[@name='temporal_bins']").get("value") == "40"
    shapes = root.findall("shape")
    emitters = [s for s in shapes if s.find("emitter") is not None]
    assert len(emitters) == 1
    # The emitter plane has an explicitly black BSDF (a grey one biases the render).
    bsdf = emitters[0].find("bsdf")
    assert bsdf.get("type") == "diffuse"
    assert bsdf.find("float[@name='reflectance']").get("value") == "0"
    # One plane per interface that does something: the reflector, two glass faces, the wall.
    assert len(shapes) == 1 + 4
    assert sum(s.find("bsdf").get("type") == "dielectric" for s in shapes) == 2


def test_scene_tree_matches_xml(ref):
    t = ref.tree
    assert t["type"] == "scene"
    film = t["sensor"]["film"]
    assert film["type"] == "transient_hdr_film"
    assert (film["start_opl"], film["bin_width_opl"], film["temporal_bins"]) == (1.5625, 0.25, 40)
    assert t["integrator"] == {"type": "transient_path", "max_depth": ref.max_depth,
                               "rr_depth": ref.max_depth}


@pytest.mark.parametrize("world,field", [
    ("absorbing-stack.json", "media"),
    ("seed-two-walls.json", "emitters[0].to_left, emitters[0].to_right"),
])
def test_unexportable_worlds_are_refused(world, field):
    with pytest.raises(tprf.ExportError) as e:
        tm.reference(tprf.World.from_json(WORLDS / world), bins=(0.0625, 0.125, 8))
    assert e.value.field is not None and e.value.field.startswith(field), e.value.field


def test_edge_impulse_is_refused():
    # The stack's first impulse is at t = 7/4: bins starting there put it on an edge, where
    # float32 path lengths can land it in either bin.
    with pytest.raises(tprf.ExportError) as e:
        tm.reference(tprf.World.from_json(STACK), bins=(Fraction(7, 4), Fraction(1, 4), 8))
    assert "bin edge" in str(e.value)


def _analog_render(ref, samples, rng, scale=1.0):
    """A synthetic render with the exported scene's statistics: each of N samples lands in
    bin b with probability μ_b / C (or in no bin) and adds C there."""
    p = ref.histogram / float(ref.sample_weight) * scale
    counts = rng.multinomial(samples, np.append(p, 1 - p.sum()))[:-1]
    return counts * float(ref.sample_weight) / samples


def test_compare_accepts_an_unbiased_render(ref):
    rng = np.random.default_rng(1)
    n = 8 * 8 * 1024
    fails = 0
    for _ in range(20):
        c = tm.compare(ref, _analog_render(ref, n, rng), spp=n)
        fails += not c.ok(ALPHA)
        assert c.samples == n and c.dof > 5
    # 20 unbiased renders: each fails with probability < 10⁻³.
    assert fails == 0
    # The L1 error is what the binomial model predicts, within the run-to-run scatter.
    l1 = [tm.compare(ref, _analog_render(ref, n, rng), spp=n).l1 for _ in range(50)]
    assert abs(np.mean(l1) / tm.expected_l1(ref, n) - 1) < 0.1


def test_compare_rejects_a_biased_render(ref):
    # A render 3% too bright (the size of a grey emitter plane's bias or worse) at 10⁶
    # samples: the strong bins are tens of σ off.
    rng = np.random.default_rng(2)
    n = 1_000_000
    c = tm.compare(ref, _analog_render(ref, n, rng, scale=1.03), spp=n)
    assert not c.ok(ALPHA)
    assert 0 in [d.bin for d in c.disagreeing]
    # A render with one bin's mass moved to the next bin (a bin-convention error).
    r = _analog_render(ref, n, rng)
    r[1], r[0] = r[0], 0.0
    c = tm.compare(ref, r, spp=n)
    assert {0, 1} <= {d.bin for d in c.disagreeing}


def test_compare_shapes_and_errors(ref):
    r4 = np.broadcast_to(ref.histogram[None, None, :, None], (8, 8, 40, 1))
    c = tm.compare(ref, r4, spp=16)
    # The mean over 64 identical pixels rounds at the 10⁻¹⁶ level.
    assert c.l1 < 1e-12 and not c.disagreeing and c.samples == 16 * 64
    with pytest.raises(tprf.TprfError):
        tm.compare(ref, ref.histogram[:-1], spp=16)
    with pytest.raises(tprf.TprfError):
        tm.compare(ref, ref.histogram)  # no spp
    with pytest.raises(tprf.TprfError):
        tm.compare(ref, np.zeros((2, 2)), spp=1)


# The real renderer.

@pytest.fixture(scope="module")
def mi():
    try:
        return tm.load_mitsuba()
    except Exception as e:  # an ImportError, or Dr.Jit refusing its LLVM
        pytest.fail(f"MITRANSIENT COMPARISON NOT RUN: cannot load mitsuba + mitransient "
                    f"({type(e).__name__}: {e}). Install them (`pip install mitsuba "
                    f"mitransient`, `apt-get install libllvm19`); this test fails rather "
                    f"than pass without the real renderer.", pytrace=False)


@pytest.mark.mitransient
def test_mitransient_render_agrees(mi, ref):
    # 4096 spp × 64 pixels = 262144 samples of the exported stack, seeds 0 and 1 (two passes).
    rendered = tm.render(ref, spp=4096, seed=0, spp_per_pass=2048)
    c = tm.compare(ref, rendered)
    print(c.summary())
    assert c.samples == 4096 * 64
    assert not c.disagreeing, c.summary()
    assert c.p_value >= ALPHA, c.summary()
    # The global scale factor, within K σ of its binomial spread √((1 − P)/(P N)), where P is
    # the probability that a sample lands in a bin (Σμ / C).
    p = ref.histogram.sum() / float(ref.sample_weight)
    scale = rendered.histogram.sum() / ref.histogram.sum()
    assert abs(scale - 1) < K * np.sqrt((1 - p) / (p * c.samples)), scale


@pytest.mark.mitransient
def test_mitransient_loads_the_cli_xml(mi, cli, tmp_path):
    # The scene file written by `tprf export mitsuba`, loaded with mi.load_file and rendered
    # as a user would, against the .npy written beside it. The bins start half a bin later
    # than above: every impulse time is a multiple of 1/4, so here each sits 1/16 after its
    # bin's start, above 1/16 before its bin's end. A render that binned differently from
    # [start + i·w, start + (i+1)·w) by more than 1/16 (e.g. bins centred on start + i·w)
    # would move whole impulses to a neighbouring bin in one of the two tests.
    import mitransient  # noqa: F401

    out = tmp_path / "stack"
    cli("export", "mitsuba", STACK, "--bins", "1.6875,0.25,36", "--spp", "2048", "-o", out)
    scene = mi.load_file(str(out / "scene.xml"))
    _, transient = mi.render(scene, seed=5)
    rendered = np.asarray(transient, dtype=np.float64)
    expected = np.load(out / "expected.npy")
    assert rendered.shape == expected.shape
    c = tm.compare(expected, rendered, spp=2048)
    print(c.summary())
    assert not c.disagreeing, c.summary()
    assert c.p_value >= ALPHA, c.summary()
