//! Tests of the plot module: files are written, SVGs hold the expected labels, odd input
//! gives a figure or a clear error, never a panic.

use std::path::PathBuf;
use tprf::line::plot::{
    plot_streak, plot_wavefront_tree, plot_wavefront_tree_abstract, plot_world,
};
use tprf::line::{render, wavefront_tree, Emitter, Interface, Observer, World, WorldSpec};
use tprf::plot::{plot_bounce_layers, plot_tprf, Overlay, PlotError, YScale};
use tprf::{parse_exact, Budget, Exact, ImpulseTrain, LayeredTrain};

fn q(s: &str) -> Exact {
    parse_exact(s).unwrap()
}

/// A fresh directory under the system temp dir, unique to this test.
fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tprf-plot-test-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn seed_world() -> World {
    WorldSpec::new("two walls")
        .interface(Interface::partial(q("-1"), q("1/2"), q("0")))
        .interface(Interface::partial(q("1"), q("1/2"), q("0")))
        .emitter(Emitter::new(q("0"), q("1"), q("1")))
        .observer(Observer::new("seer", q("1/2"), q("1"), q("0")))
        .build()
        .unwrap()
}

fn read(path: &PathBuf) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(
        text.starts_with("<svg"),
        "not an SVG: {}",
        &text[..text.len().min(80)]
    );
    assert!(text.trim_end().ends_with("</svg>"));
    text
}

#[test]
fn seed_world_figures_hold_their_labels() {
    let dir = temp_dir("seed");
    let world = seed_world();
    let run = render::<Exact>(&world, &Budget::new().with_horizon(q("8"))).unwrap();
    let terms = &run.tprfs[0].terms;

    let path = dir.join("world.svg");
    plot_world(&path, &world).unwrap();
    let svg = read(&path);
    for label in [
        "R = 1/2",
        "T = 0",
        "seer",
        "from left: 1",
        "from right: 0",
        "x = -1",
        "n = 1",
    ] {
        assert!(svg.contains(label), "world diagram lacks {label:?}");
    }

    let path = dir.join("tprf.svg");
    plot_tprf(&path, "TPRF at seer", terms, None).unwrap();
    let svg = read(&path);
    // The seed's TPRF: δ(t − 1/2) + 1/2 δ(t − 5/2) + 1/4 δ(t − 9/2) + 1/8 δ(t − 13/2).
    for label in [
        "TPRF at seer",
        "1/2",
        "1/4",
        "1/8",
        "time (optical path length)",
        "energy",
    ] {
        assert!(svg.contains(label), "TPRF plot lacks {label:?}");
    }

    let path = dir.join("layers.svg");
    plot_bounce_layers(&path, "layers", terms, 2, YScale::Linear).unwrap();
    let svg = read(&path);
    assert!(svg.contains("k = 0") && svg.contains("k = 1"));
    assert!(
        svg.contains("k ≥ 2  (Σw = 3/8)"),
        "layers 2 and 3 grouped: 1/4 + 1/8"
    );

    let tree = wavefront_tree(&world, 2, 1000).unwrap();
    let path = dir.join("spacetime.svg");
    plot_wavefront_tree(&path, &tree, &world).unwrap();
    let svg = read(&path);
    assert!(svg.contains("seer") && svg.contains("1/4") && svg.contains("I1"));

    let path = dir.join("tree.svg");
    plot_wavefront_tree_abstract(&path, &tree, &world, 3).unwrap();
    let svg = read(&path);
    assert!(svg.contains("R@1") && svg.contains("R@-1") && svg.contains("seen by seer"));
    assert!(svg.contains("t=1, w=1/2"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn png_files_are_png() {
    let dir = temp_dir("png");
    let world = seed_world();
    let train = LayeredTrain::from_triples([(0.5, 0, 1.0), (2.5, 1, 0.5)]);
    let tree = wavefront_tree(&world, 1, 1000).unwrap();
    let paths = [
        dir.join("a.png"),
        dir.join("b.PNG"),
        dir.join("c.png"),
        dir.join("d.png"),
    ];
    plot_tprf(&paths[0], "t", &train, None).unwrap();
    plot_bounce_layers(&paths[1], "t", &train, 4, YScale::Log).unwrap();
    plot_world(&paths[2], &world).unwrap();
    plot_wavefront_tree(&paths[3], &tree, &world).unwrap();
    for p in &paths {
        let bytes = std::fs::read(p).unwrap();
        assert!(bytes.len() > 1000, "{p:?} is too small");
        assert_eq!(&bytes[1..4], b"PNG", "{p:?} is not a PNG");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn empty_and_single_term_trains_give_figures() {
    let dir = temp_dir("odd");
    let empty = ImpulseTrain::<f64>::empty();
    let path = dir.join("empty.svg");
    plot_tprf(&path, "nothing", &empty, None).unwrap();
    assert!(read(&path).contains("empty train: no impulses"));

    let empty_layers = LayeredTrain::<Exact>::default();
    for scale in [YScale::Linear, YScale::Log] {
        plot_bounce_layers(
            dir.join("empty_layers.svg"),
            "nothing",
            &empty_layers,
            3,
            scale,
        )
        .unwrap();
        assert!(read(&dir.join("empty_layers.svg")).contains("empty train"));
    }

    // Zero weights are dropped by the canonical form: also an empty figure.
    let zero = ImpulseTrain::from_pairs([(1.0, 0.0)]);
    plot_tprf(dir.join("zero.svg"), "zero", &zero, None).unwrap();
    assert!(read(&dir.join("zero.svg")).contains("empty train"));

    let one = ImpulseTrain::from_pairs([(q("3"), q("3/8"))]);
    let path = dir.join("one.svg");
    plot_tprf(&path, "one", &one, None).unwrap();
    let svg = read(&path);
    assert!(svg.contains("3/8") && !svg.contains("empty train"));
    // Layers at the same time are summed in the TPRF plot: 1/4 + 1/8 = 3/8 at t = 3.
    let layered = LayeredTrain::from_triples([(q("3"), 1, q("1/4")), (q("3"), 2, q("1/8"))]);
    plot_tprf(dir.join("summed.svg"), "summed", &layered, None).unwrap();
    let svg = read(&dir.join("summed.svg"));
    assert!(
        svg.contains("3/8") && !svg.contains("1/8"),
        "layers not summed"
    );
    // Tiny weights are printed compactly.
    plot_tprf(
        dir.join("tiny.svg"),
        "tiny",
        &ImpulseTrain::impulse(1.0, 3.1e-5),
        None,
    )
    .unwrap();
    assert!(read(&dir.join("tiny.svg")).contains("3.1e-5"));
    // A single term at t = 0 and a negative weight.
    let odd = ImpulseTrain::from_pairs([(0.0, -0.5)]);
    plot_tprf(dir.join("neg.svg"), "neg", &odd, None).unwrap();
    let one_layer = LayeredTrain::from_triples([(0.0, 7, 1e-9)]);
    plot_bounce_layers(
        dir.join("one_layer.svg"),
        "deep",
        &one_layer,
        3,
        YScale::Log,
    )
    .unwrap();
    assert!(read(&dir.join("one_layer.svg")).contains("k ≥ 3"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn overlays_are_drawn_on_a_second_axis() {
    let dir = temp_dir("overlay");
    let train = ImpulseTrain::from_pairs([(1.0, 1.0), (2.0, 0.5)]);
    let curve: Vec<(f64, f64)> = (0..50)
        .map(|i| (i as f64 * 0.06, (i as f64 * 0.3).sin().abs()))
        .collect();
    let both = Overlay::curve("my sensor", curve.clone())
        .with_bins("0,0.5,5".parse().unwrap(), vec![0.0, 2.0, 0.2, 1.0, 0.0]);
    let path = dir.join("both.svg");
    plot_tprf(&path, "overlay", &train, Some(&both)).unwrap();
    let svg = read(&path);
    assert!(svg.contains("my sensor: density (right axis)"));
    assert!(svg.contains("my sensor: bin values (right axis)"));
    assert!(svg.contains("density / bin value"));
    let bins_only = Overlay::bins("histogram", "0,1,1".parse().unwrap(), vec![1.0]);
    plot_tprf(dir.join("bins.svg"), "bins", &train, Some(&bins_only)).unwrap();
    assert!(!read(&dir.join("bins.svg")).contains("density (right axis)"));
    // An empty overlay is no overlay; an overlay over an empty train still works.
    plot_tprf(
        dir.join("blank.svg"),
        "blank",
        &train,
        Some(&Overlay::default()),
    )
    .unwrap();
    assert!(!read(&dir.join("blank.svg")).contains("right axis"));
    let empty = ImpulseTrain::<f64>::empty();
    plot_tprf(
        dir.join("only.svg"),
        "only",
        &empty,
        Some(&Overlay::curve("c", curve)),
    )
    .unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_and_bad_paths_are_errors() {
    let dir = temp_dir("bad");
    let train = ImpulseTrain::from_pairs([(1.0, 1.0)]);
    let missing = dir.join("no such dir").join("x.svg");
    let e = plot_tprf(&missing, "t", &train, None).unwrap_err();
    assert!(matches!(e, PlotError::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("no such dir"), "{e}");
    let e = plot_tprf(dir.join("no such dir").join("x.png"), "t", &train, None).unwrap_err();
    assert!(matches!(e, PlotError::Io { .. }), "{e:?}");

    let e = plot_tprf(dir.join("x.jpg"), "t", &train, None).unwrap_err();
    assert!(
        matches!(&e, PlotError::UnsupportedFormat { extension, .. } if extension == "jpg"),
        "{e:?}"
    );
    assert!(matches!(
        plot_world(dir.join("noext"), &seed_world()),
        Err(PlotError::UnsupportedFormat { .. })
    ));

    let nan = ImpulseTrain::from_pairs([(f64::NAN, 1.0)]);
    let e = plot_tprf(dir.join("nan.svg"), "t", &nan, None).unwrap_err();
    assert!(matches!(e, PlotError::InvalidInput { .. }), "{e:?}");
    // Bins of zero width cannot be made (the sensor's Bins reject them); values that do not
    // match the bins, or are not finite, are errors naming the field.
    assert!("0,0,1".parse::<tprf::sensor::Bins>().is_err());
    let bad_bins = Overlay::bins("b", "0,1,2".parse().unwrap(), vec![1.0]);
    let e = plot_tprf(dir.join("bins.svg"), "t", &train, Some(&bad_bins)).unwrap_err();
    assert!(e.to_string().contains("overlay.bin_values"), "{e}");
    let nan_bins = Overlay::bins("b", "0,1,1".parse().unwrap(), vec![f64::NAN]);
    let e = plot_tprf(dir.join("bins.svg"), "t", &train, Some(&nan_bins)).unwrap_err();
    assert!(e.to_string().contains("overlay.bin_values[0]"), "{e}");
    let bad_curve = Overlay::curve("c", vec![(0.0, f64::INFINITY)]);
    assert!(plot_tprf(dir.join("c.svg"), "t", &train, Some(&bad_curve)).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn one_interface_world_and_empty_tree() {
    let dir = temp_dir("lonely");
    let world = WorldSpec::new("lonely")
        .interface(Interface::virtual_at(q("0")))
        .build()
        .unwrap();
    let path = dir.join("world.svg");
    plot_world(&path, &world).unwrap();
    assert!(read(&path).contains("virtual"));
    let tree = wavefront_tree(&world, 3, 100).unwrap();
    assert!(tree.nodes.is_empty());
    let path = dir.join("st.svg");
    plot_wavefront_tree(&path, &tree, &world).unwrap();
    assert!(read(&path).contains("empty tree"));
    let path = dir.join("tree.svg");
    plot_wavefront_tree_abstract(&path, &tree, &world, 3).unwrap();
    assert!(read(&path).contains("empty tree"));
    // A boundary, a Fresnel face and an asymmetric wall, with an absorbing glass layer.
    let world = WorldSpec::new("stack")
        .interface(Interface::boundary(q("0")))
        .interface(Interface::fresnel(q("1")))
        .interface(Interface::fresnel(q("2")))
        .interface(Interface::asymmetric(
            q("3"),
            tprf::line::Coefficients::new(q("1/2"), q("1/4")),
            tprf::line::Coefficients::new(q("1/3"), q("2/3")),
        ))
        .medium(tprf::line::Medium::vacuum())
        .medium(tprf::line::Medium {
            index: q("3/2"),
            transmittance: q("9/10"),
        })
        .medium(tprf::line::Medium::vacuum())
        .emitter(Emitter::new(q("1/2"), q("0"), q("1")))
        .build()
        .unwrap();
    let path = dir.join("stack.svg");
    plot_world(&path, &world).unwrap();
    let svg = read(&path);
    for label in [
        "boundary",
        "Fresnel",
        "R = 1/25",
        "→ R = 1/2, T = 1/4",
        "← R = 1/3, T = 2/3",
        "n = 3/2",
        "a = 9/10",
    ] {
        assert!(svg.contains(label), "stack diagram lacks {label:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn streak_images() {
    let dir = temp_dir("streak");
    let world = seed_world();
    let tree = wavefront_tree(&world, 5, 10_000).unwrap();
    let path = dir.join("streak.svg");
    plot_streak(&path, &tree, &world, (60, 40)).unwrap();
    let svg = read(&path);
    // Both pulses leave x = 0 together: the brightest cell holds 1 + 1.
    assert!(svg.contains("streak image") && svg.contains("max = 2"));
    // Lit cells are drawn as rectangles: more than the background and the colour bar frame.
    assert!(svg.matches("<rect").count() > 40, "too few lit cells");
    plot_streak(dir.join("streak.png"), &tree, &world, (0, usize::MAX)).unwrap();
    let lonely = WorldSpec::new("lonely")
        .interface(Interface::virtual_at(q("0")))
        .build()
        .unwrap();
    let empty = wavefront_tree(&lonely, 3, 100).unwrap();
    plot_streak(dir.join("empty.svg"), &empty, &lonely, (10, 10)).unwrap();
    assert!(read(&dir.join("empty.svg")).contains("no light in flight"));
    std::fs::remove_dir_all(&dir).unwrap();
}
