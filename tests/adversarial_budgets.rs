//! The binary against inputs that would exhaust memory or give silently wrong answers
//! (issue 8, parts 3 and 4): the memory budget and its stop reason, trees refused before
//! they are grown, measurements that say how much energy their bins may miss and solvers
//! that refuse them, solver ranges outside physics, "no signal", and `--f64` reports.

mod cli_support;
use cli_support::*;

/// A closed lossless cavity: mirrors (R = 1) at 0 and 2, a half-silvered plate (R = T = 1/2)
/// at 1, a unit pulse at 1/3 sent right and an observer at 1/7. Nothing is absorbed and
/// nothing escapes, so the series never ends: only a budget stops it.
const CAVITY: &str = r#"{"interfaces": [
    {"position": 0, "type": "partial", "from_left": {"reflectance": 1, "transmittance": 0}, "from_right": {"reflectance": 1, "transmittance": 0}},
    {"position": 1, "type": "partial", "from_left": {"reflectance": "1/2", "transmittance": "1/2"}, "from_right": {"reflectance": "1/2", "transmittance": "1/2"}},
    {"position": 2, "type": "partial", "from_left": {"reflectance": 1, "transmittance": 0}, "from_right": {"reflectance": 1, "transmittance": 0}}],
    "emitters": [{"position": "1/3", "to_right": 1}],
    "observers": [{"name": "o", "position": "1/7", "from_right": 1}]}"#;

fn render_json(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = run(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).expect("a valid report")
}

#[test]
fn a_run_over_its_memory_budget_stops_with_a_valid_partial_report() {
    let d = dir("memory");
    let world = write(&d, "cavity.json", CAVITY);
    let args = |memory: &'static str| {
        vec![
            "render",
            s(&world),
            "--bounces",
            "4000000000",
            "--max-events",
            "1000000000",
            "--no-steady",
            "--max-memory",
            memory,
        ]
    };
    let small = render_json(&args("64MiB"));
    let large = render_json(&args("128MiB"));
    for r in [&small, &large] {
        assert_eq!(r["stop"]["reason"], "memory_limit");
        // The partial result is exact and balanced: the cavity loses nothing, so the whole
        // unit pulse is still in flight (hand-derived) and the imbalance is exactly zero.
        assert_eq!(r["ledger"]["imbalance"]["exact"], "0");
        assert_eq!(r["ledger"]["in_flight"]["exact"], "1");
    }
    // Twice the budget goes further, and agrees with the smaller run on every term before
    // the smaller run's complete_until (those are final: a valid prefix, not another answer).
    let until = tprf::parse_exact(small["stop"]["complete_until"].as_str().unwrap()).unwrap();
    let final_terms = |r: &serde_json::Value| -> Vec<serde_json::Value> {
        r["observers"][0]["terms"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|t| tprf::parse_exact(t["time"]["exact"].as_str().unwrap()).unwrap() < until)
            .cloned()
            .collect()
    };
    let (a, b) = (final_terms(&small), final_terms(&large));
    assert!(a.len() > 100, "{}", a.len());
    assert_eq!(a, b);
    let all = |r: &serde_json::Value| r["observers"][0]["terms"].as_array().unwrap().len();
    assert!(all(&large) > all(&small));
    assert_eq!(small["budget"]["max_memory"], 64u64 << 20);
    // The f64 path obeys the same budget.
    let f64_args: Vec<&str> = args("64MiB").into_iter().chain(["--f64"]).collect();
    let r = render_json(&f64_args);
    assert_eq!(r["stop"]["reason"], "memory_limit");
    // The bins are checked against the same budget before they are allocated: 10⁶ bins at
    // 256 bytes each exceed 64 MiB (and are within the bin cap of 10⁷).
    fails(
        &[
            "measure",
            SEED,
            "--bins",
            "0,1,1000000",
            "--max-memory",
            "64MiB",
        ],
        &["--bins: 1000000 bins", "memory budget of 67108864 bytes"],
    );
    // Sizes are checked: a unit typo or zero is an error naming the option.
    fails(
        &["render", s(&world), "--max-memory", "12XB"],
        &["--max-memory = 12XB", "unknown unit `XB`"],
    );
    fails(
        &["render", s(&world), "--max-memory", "0"],
        &["--max-memory = 0", "at least 1 byte"],
    );
    fails(
        &["render", s(&world), "--max-memory", "-5MiB"],
        &["--max-memory = -5MiB"],
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_tree_over_its_memory_budget_is_refused_before_it_is_grown() {
    let d = dir("tree");
    let world = write(&d, "cavity.json", CAVITY);
    let out = d.join("tree.json");
    // Every hit on the plate doubles the tree: 60 bounces would need ~2³⁰ nodes. A raised
    // node cap no longer means "until memory runs out".
    fails(
        &[
            "tree",
            s(&world),
            "--bounces",
            "60",
            "--max-nodes",
            "100000000000",
            "--max-memory",
            "16MiB",
            "-o",
            s(&out),
        ],
        &[
            "wavefront tree",
            "memory budget of 16777216 bytes",
            "--max-memory",
        ],
    );
    assert_eq!(names(&d), ["cavity.json"]);
    // A small tree fits.
    let (code, _, err) = run(&["tree", s(&world), "--bounces", "3", "--max-memory", "16MiB"]);
    assert_eq!(code, 0, "{err}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn measurements_record_the_energy_missing_from_their_bins_and_solve_refuses_them() {
    let d = dir("complete");
    let m = d.join("m.json");
    // The default budget renders the absorbing stack complete to the end of the bins (the
    // horizon binds, so nothing that reaches a bin is missing).
    let (code, _, err) = run(&[
        "measure",
        "examples/worlds/absorbing-stack.json",
        "--bins",
        "0,0.05,400",
        "--pulse",
        "gaussian:0.1",
        "--noise",
        "gaussian:0.001",
        "-o",
        s(&m),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
    assert_eq!(v["completeness"]["missing_energy"], "0", "{v}");
    assert_eq!(v["completeness"]["stop"], "horizon");
    // Three bounces stop inside the bins: the file says how much may be missing (the energy
    // still in flight, exactly: the ledger's in_flight of the same run) and solve refuses it.
    let (code, _, err) = run(&[
        "measure",
        "examples/worlds/absorbing-stack.json",
        "--bins",
        "0,0.05,400",
        "--pulse",
        "gaussian:0.1",
        "--noise",
        "gaussian:0.001",
        "--bounces",
        "3",
        "-o",
        s(&m),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("may be missing"), "{err}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
    assert_eq!(v["completeness"]["stop"], "bounce_limit");
    let r = render_json(&[
        "render",
        "examples/worlds/absorbing-stack.json",
        "--bounces",
        "3",
        "--no-steady",
    ]);
    assert_eq!(
        v["completeness"]["missing_energy"],
        r["ledger"]["in_flight"]["exact"]
    );
    fails(
        &["solve", "range", s(&m)],
        &[
            "stopped early (\"bounce_limit\")",
            "missing_energy",
            "larger budget",
        ],
    );
    // A hand-edited negative bound is an error naming the field.
    let text = std::fs::read_to_string(&m).unwrap();
    let bad = text.replacen(
        &format!(
            "\"missing_energy\": \"{}\"",
            v["completeness"]["missing_energy"].as_str().unwrap()
        ),
        "\"missing_energy\": \"-1\"",
        1,
    );
    assert_ne!(bad, text);
    let bad = write(&d, "bad.json", &bad);
    fails(
        &["solve", "range", s(&bad)],
        &["bad.json", "completeness.missing_energy", "-1"],
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn solvers_check_their_assumptions() {
    let d = dir("assumptions");
    // A world with nothing to reflect: the measurement is noise only. "no signal", not a
    // depth with a small standard deviation.
    let empty = write(
        &d,
        "empty.json",
        r#"{"interfaces": [{"position": -1, "type": "virtual"}, {"position": 3, "type": "virtual"}],
            "emitters": [{"position": 0, "to_right": 1}],
            "observers": [{"name": "o", "position": "-1/1024", "from_right": 1}]}"#,
    );
    for noise in [
        &["--sigma", "0.001"][..],
        &["--noise", "gaussian:0.001"][..],
    ] {
        let mut args = vec!["solve", "range", "--simulate", s(&empty)];
        args.extend_from_slice(noise);
        fails(&args, &["no signal"]);
    }
    // A surface at depth 1/4 (R = 1/2) is found by the same command.
    let surface = write(
        &d,
        "surface.json",
        r#"{"interfaces": [{"position": -1, "type": "virtual"},
            {"position": "1/4", "type": "partial", "from_left": {"reflectance": "1/2", "transmittance": "1/2"}},
            {"position": 3, "type": "virtual"}],
            "emitters": [{"position": 0, "to_right": 1}],
            "observers": [{"name": "o", "position": "-1/1024", "from_right": 1}]}"#,
    );
    let r = render_json(&[
        "solve",
        "range",
        "--simulate",
        s(&surface),
        "--noise",
        "gaussian:0.001",
    ]);
    let depth = r["estimate"]["depth"].as_f64().unwrap();
    assert!((depth - 0.25).abs() < 0.01, "{depth}");
    // Ranges outside physics are refused up front, named by their options.
    for (args, needles) in [
        (
            vec!["--depth-range=-1,2"],
            vec!["--depth-range = -1,2", "0 ≤ lo"],
        ),
        (
            vec!["--reflectance-range=0,1.5"],
            vec!["--reflectance-range = 0,1.5", "[0, 1]"],
        ),
    ] {
        let mut all = vec![
            "solve",
            "range",
            "--simulate",
            s(&surface),
            "--sigma",
            "0.001",
        ];
        all.extend(args);
        fails(&all, &needles);
    }
    for (arg, needle) in [
        ("--mu-a=-1,2", "--mu-a = -1,2"),
        ("--mu-b=0,1e300", "--mu-b = 0,1000"),
        ("--delay=-1", "--delay = -1"),
    ] {
        let err = fails(
            &["solve", "sss", "--rod", "0.3,1", "--sigma", "0.001", arg],
            &[needle],
        );
        assert!(err.len() < 400, "the number is shortened: {err}");
    }
    // Exact peeling of a lossy stack (R + T < 1 at both interfaces) detects that the train
    // is inconsistent with a lossless stack and refuses, instead of "uncertainty: none".
    let lossy = write(
        &d,
        "lossy.json",
        r#"{"interfaces": [{"position": -1, "type": "virtual"},
            {"position": 0, "type": "partial", "from_left": {"reflectance": "1/4", "transmittance": "1/2"}, "from_right": {"reflectance": "1/4", "transmittance": "1/2"}},
            {"position": 1, "type": "partial", "from_left": {"reflectance": "1/3", "transmittance": "1/3"}, "from_right": {"reflectance": "1/3", "transmittance": "1/3"}},
            {"position": 3, "type": "virtual"}],
            "emitters": [{"position": "-1/2", "to_right": 1}],
            "observers": [{"name": "o", "position": "-1/4", "from_right": 1}]}"#,
    );
    fails(
        &[
            "solve",
            "layers",
            "--simulate",
            s(&lossy),
            "--exact",
            "--interfaces",
            "2",
        ],
        &["inconsistent", "lossy"],
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn f64_reports_hold_no_exact_weights() {
    // In --f64 mode every weight-derived number (terms, totals, steady totals, ledger) is
    // written as its f64 only; times are exact in both modes (README).
    let r = render_json(&["render", SEED, "--f64", "--bounces", "2"]);
    let o = &r["observers"][0];
    assert!(o["steady_total"]["exact"].is_null(), "{o}");
    assert_eq!(o["steady_total"]["f64"], 2.0);
    assert!(o["total"]["exact"].is_null());
    for t in o["terms"].as_array().unwrap() {
        assert!(t["weight"]["exact"].is_null(), "{t}");
        assert!(t["time"]["exact"].is_string());
    }
    for k in ["emitted", "absorbed", "escaped", "in_flight", "imbalance"] {
        assert!(r["ledger"][k]["exact"].is_null(), "{k}: {}", r["ledger"][k]);
    }
    let v1 = render_json(&["render", SEED, "--f64", "--report-format", "1"]);
    assert!(v1["observers"][0]["steady_total"]["exact"].is_null());
    assert!(v1["budget"]["max_memory"].is_null());
}

/// A 2D beam limit reached exactly at the end of a batch of beams used to panic on the next
/// (empty) batch: on the mirror box the first batch is the emitter's launches, and
/// `--max-events` 4 and 16 hit such ends (found by a scan of 1..40, exit 101 before the
/// fix). The run must stop at the limit: reason `event_limit`, exactly N beams traced.
#[test]
fn a_2d_beam_limit_met_exactly_at_a_batch_end_stops_cleanly() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/scenes/mirror-box.json"
    );
    for n in ["4", "16", "17"] {
        let r = render_json(&[
            "render",
            scene,
            "--horizon",
            "20",
            "--bounces",
            "6",
            "--max-events",
            n,
        ]);
        assert_eq!(r["stop"]["reason"], "event_limit", "--max-events {n}");
        assert_eq!(r["stop"]["events"].to_string(), n, "--max-events {n}");
    }
}

/// A collimated beam between two lossless mirrors, seen by one observer: its k-th arrival
/// (and k-th tree leg) carries a chain of about k events, so B bounces hold about B²/2 of
/// them. The memory budget counts them (`PLANE_EVENT_BYTES` each).
const DEEP: &str = r#"{"dimension": 2, "name": "deep chains",
    "segments": [
        {"name": "left", "from": [0, -10], "to": [0, 10], "material": {"type": "mirror", "reflectance": 1}},
        {"name": "right", "from": [1, -10], "to": [1, 10], "material": {"type": "mirror", "reflectance": 1}}],
    "emitters": [{"type": "collimated", "from": ["1/2", -1], "to": ["1/2", 1], "direction": [1, 0]}],
    "observers": [{"type": "point", "name": "o", "position": ["1/3", "1/7"], "definition": "fluence"}]}"#;

#[test]
fn deep_2d_chains_count_against_the_memory_budget() {
    let d = dir("deep");
    let scene = write(&d, "deep.json", DEEP);
    // 64 MiB: arrival k costs PLANE_ARRIVAL_BYTES + k·PLANE_EVENT_BYTES = 1536 + 96k, so
    // the budget is spent after K arrivals with 1536K + 48K² = 2²⁶, K ≈ 1167 (one live beam
    // of 10 KiB beside them). Before the events were counted it ran to K ≈ 65,000, where
    // its chains alone take ~130 GB (64 bytes per event, measured).
    let r = render_json(&[
        "render",
        s(&scene),
        "--bounces",
        "100000",
        "--max-memory",
        "64MiB",
    ]);
    assert_eq!(r["stop"]["reason"], "memory_limit", "{}", r["stop"]);
    let events = r["stop"]["events"].as_u64().unwrap();
    assert!((1100..=1250).contains(&events), "{events} beams");
    // A tree of 10⁵ legs of up to 10⁵ events: 10⁵·(1024 + 96·10⁵) bytes ≈ 960 GB, refused
    // up front at the default 2 GiB (it used to pass and grow to 12 GiB).
    fails(
        &[
            "tree",
            s(&scene),
            "--bounces",
            "100000",
            "--max-nodes",
            "100000",
        ],
        &[
            "--max-nodes 100000",
            "up to 100000 bounces",
            "memory budget",
        ],
    );
    std::fs::remove_dir_all(&d).unwrap();
}
