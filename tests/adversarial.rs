//! The binary against adversarial input, one test per class of issue 8: every failure is
//! exit code 2 with a message naming the cause, never a panic (101) or an abort (134); no
//! output path changes on failure and no temporary is left behind; devices and FIFOs at an
//! output path stay what they are.

use std::path::Path;
use std::process::{Command, Stdio};

mod cli_support;
use cli_support::*;

// ---------------------------------------------------------------------------------------
// 1. Output files.

#[test]
fn devices_are_written_through_and_stay_devices() {
    let (code, _, err) = run(&["steady", SEED, "-o", "/dev/null"]);
    assert_eq!(code, 0, "{err}");
    assert!(is_char_device(Path::new("/dev/null")));
    // A full device is a write error, exit 2, and the device is still a device.
    fails(
        &["measure", SEED, "--bins", "0,1,8", "-o", "/dev/full"],
        &["/dev/full", "No space left on device"],
    );
    assert!(is_char_device(Path::new("/dev/full")));
}

#[test]
fn a_fifo_is_written_through_and_stays_a_fifo() {
    use std::os::unix::fs::FileTypeExt;
    let d = dir("fifo");
    let fifo = d.join("pipe");
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let (code, _, err) = run(&["steady", SEED, "-o", s(&fifo)]);
    assert_eq!(code, 0, "{err}");
    let text = reader.join().unwrap();
    assert!(text.contains("tprf-steady/1"), "{text}");
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    assert_eq!(names(&d), ["pipe"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn links_are_followed_and_kept_and_dangling_links_refused() {
    let d = dir("links");
    let target = write(&d, "target.json", "old");
    std::os::unix::fs::symlink(&target, d.join("link.json")).unwrap();
    let (code, _, err) = run(&["steady", SEED, "-o", s(&d.join("link.json"))]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::symlink_metadata(d.join("link.json"))
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::read_to_string(&target)
        .unwrap()
        .contains("tprf-steady/1"));
    std::os::unix::fs::symlink(d.join("nowhere.json"), d.join("dangling.json")).unwrap();
    fails(
        &["steady", SEED, "-o", s(&d.join("dangling.json"))],
        &["symbolic link", "does not exist"],
    );
    assert!(!d.join("nowhere.json").exists());
    assert_eq!(names(&d), ["dangling.json", "link.json", "target.json"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_directory_or_the_input_is_refused_and_left_alone() {
    let d = dir("refused");
    fails(&["render", SEED, "-o", s(&d)], &["is a directory"]);
    let world = write(
        &d,
        "world.json",
        &std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(SEED)).unwrap(),
    );
    let before = std::fs::read(&world).unwrap();
    fails(
        &["render", s(&world), "-o", s(&world)],
        &["is the input file"],
    );
    // Through a link to it, too.
    std::os::unix::fs::symlink(&world, d.join("alias.json")).unwrap();
    fails(
        &["steady", s(&world), "-o", s(&d.join("alias.json"))],
        &["is the input file"],
    );
    fails(
        &[
            "measure",
            s(&world),
            "--bins",
            "0,1,4",
            "--plot",
            s(&d.join("alias.json.svg")),
            "-o",
            s(&world),
        ],
        &["is the input file"],
    );
    assert_eq!(std::fs::read(&world).unwrap(), before);
    assert_eq!(names(&d), ["alias.json", "world.json"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_failing_command_writes_none_of_its_outputs() {
    let d = dir("none");
    let plot = d.join("ok.svg");
    // The figure's path is fine, the data's is not: neither is written, nothing is left.
    fails(
        &[
            "measure",
            SEED,
            "--bins",
            "0,1,4",
            "--plot",
            s(&plot),
            "-o",
            "/proc/x.json",
        ],
        &["/proc/x.json"],
    );
    assert!(names(&d).is_empty(), "{:?}", names(&d));
    // An existing output is unchanged when the work fails (here: an invalid world), and
    // the folders created for a failed output are removed again.
    let old = write(&d, "old.json", "previous contents");
    let bad = write(&d, "bad.json", r#"{"interfaces": []}"#);
    fails(&["render", s(&bad), "-o", s(&old)], &["interfaces"]);
    fails(
        &["render", s(&bad), "-o", s(&d.join("new/deeper/r.json"))],
        &["interfaces"],
    );
    assert_eq!(std::fs::read_to_string(&old).unwrap(), "previous contents");
    assert_eq!(names(&d), ["bad.json", "old.json"]);
    // A data output under a regular file cannot be made: named, and nothing written.
    fails(
        &[
            "measure",
            SEED,
            "--bins",
            "0,1,4",
            "-o",
            s(&d.join("old.json/m.json")),
        ],
        &["is not a folder"],
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn outputs_create_missing_folders_everywhere() {
    // One policy for every output option: missing parent folders are created.
    let d = dir("folders");
    let data = d.join("a/b/m.json");
    let figure = d.join("c/d/m.svg");
    let (code, _, err) = run(&[
        "measure",
        SEED,
        "--bins",
        "0,1,4",
        "-o",
        s(&data),
        "--plot",
        s(&figure),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(data.is_file() && figure.is_file());
    assert!(std::fs::read_to_string(&figure)
        .unwrap()
        .starts_with("<svg"));
    assert!(names(&d.join("a/b")) == ["m.json"] && names(&d.join("c/d")) == ["m.svg"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn sigterm_removes_the_temporaries() {
    // A lossy stack whose exact steady state takes many seconds; the output's temporary
    // exists from the start. SIGTERM: exit 143, and no temporary or created folder is left.
    let d = dir("sigterm");
    let mut spec = String::from(r#"{"interfaces": [{"position": 0, "type": "virtual"}"#);
    for k in 1..=3000 {
        spec.push_str(&format!(
            r#", {{"position": {k}, "type": "partial", "from_left": {{"reflectance": "1/4", "transmittance": "1/2"}}}}"#
        ));
    }
    spec.push_str(r#"], "emitters": [{"position": "1/2", "to_right": 1}]}"#);
    let world = write(&d, "slow.json", &spec);
    let out = d.join("made/by/tprf/steady.json");
    let mut child = bin()
        .args([
            "steady",
            s(&world),
            "--max-digits",
            "1000000",
            "-o",
            s(&out),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let folder = d.join("made/by/tprf");
    let start = std::time::Instant::now();
    while !folder.is_dir() || names(&folder).is_empty() {
        assert!(start.elapsed().as_secs() < 30, "no temporary appeared");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert!(names(&folder)[0].starts_with(".steady.json."));
    let killed = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(143), "{status:?}");
    assert_eq!(names(&d), ["slow.json"], "temporary or folders left behind");
    std::fs::remove_dir_all(&d).unwrap();
}

// ---------------------------------------------------------------------------------------
// 2. Standard streams.

#[test]
fn a_closed_stdout_ends_quietly_and_a_full_one_is_an_error() {
    for args in [
        vec!["render", "examples/worlds/glass-slab.json"],
        vec![
            "solve",
            "range",
            "--simulate",
            SEED,
            "--noise",
            "gaussian:0.01",
        ],
    ] {
        // The reading end closes at once: a broken pipe, which ends quietly with exit 0.
        let mut child = bin()
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let (code, _, err) = summarise(&out);
        assert_eq!(code, 0, "{args:?}: {err}");
        // A full disk is exit 2 with a message.
        let full = std::fs::File::create("/dev/full").unwrap();
        let out = bin().args(&args).stdout(full).output().unwrap();
        let (code, _, err) = summarise(&out);
        assert_eq!(code, 2, "{args:?}");
        assert!(
            err.contains("standard output") && err.contains("No space"),
            "{err}"
        );
    }
    // A full stderr: the error cannot be told, but the exit code still says it.
    let full = std::fs::File::create("/dev/full").unwrap();
    let out = bin()
        .args(["render", "no/such/world.json"])
        .stderr(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

// ---------------------------------------------------------------------------------------
// 3. Sizes.

#[test]
fn endless_and_huge_inputs_are_refused_before_reading_them_whole() {
    fails(
        &["render", "/dev/zero"],
        &["/dev/zero", "larger than the limit"],
    );
    fails(
        &["solve", "range", "/dev/zero"],
        &["/dev/zero", "larger than the limit"],
    );
    fails(
        &["measure", SEED, "--bins", "0,1,100000000"],
        &["bins count = 100000000", "cap"],
    );
}

#[test]
fn the_steady_state_of_a_large_stack_and_its_budget() {
    let d = dir("steady");
    // 20 000 lossless plates (R = T = 1/2) behind a virtual interface: reflectance
    // n/(n + 1) by the pile-of-plates recursion (see tests/steady.rs).
    let mut spec = String::from(r#"{"interfaces": [{"position": 0, "type": "virtual"}"#);
    for k in 1..=20_000 {
        spec.push_str(&format!(
            r#", {{"position": {k}, "type": "partial", "from_left": {{"reflectance": "1/2", "transmittance": "1/2"}}}}"#
        ));
    }
    spec.push_str(r#"], "emitters": [{"position": "1/2", "to_right": 1}], "observers": [{"name": "back", "position": "1/4", "from_right": 1}]}"#);
    let world = write(&d, "plates.json", &spec);
    let (code, out, err) = run(&["steady", s(&world)]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["observers"][0][1]["exact"], "20000/20001");
    assert_eq!(v["ledger"]["imbalance"]["exact"], "0");
    // A lossy stack outgrows a small digit budget: a clear stop, not a long wait.
    let mut lossy = String::from(r#"{"interfaces": [{"position": 0, "type": "virtual"}"#);
    for k in 1..=400 {
        lossy.push_str(&format!(
            r#", {{"position": {k}, "type": "partial", "from_left": {{"reflectance": "1/4", "transmittance": "1/2"}}}}"#
        ));
    }
    lossy.push_str(r#"], "emitters": [{"position": "1/2", "to_right": 1}]}"#);
    let lossy = write(&d, "lossy.json", &lossy);
    fails(
        &["steady", s(&lossy), "--max-digits", "60"],
        &["outgrew 60 digits", "--max-digits"],
    );
    // An unreachable lossless cavity, or no emitter at all, has a steady state.
    let hidden = write(
        &d,
        "hidden.json",
        r#"{"interfaces": [{"position": 0, "type": "virtual"},
            {"position": 1, "type": "partial", "from_left": {"reflectance": "1/2", "transmittance": 0}},
            {"position": 2, "type": "partial", "from_left": {"reflectance": 1, "transmittance": 0}},
            {"position": 3, "type": "partial", "from_left": {"reflectance": 1, "transmittance": 0}}],
            "emitters": [{"position": "1/2", "to_right": 1}]}"#,
    );
    let (code, _, err) = run(&["steady", s(&hidden)]);
    assert_eq!(code, 0, "{err}");
    let dark = write(
        &d,
        "dark.json",
        r#"{"interfaces": [{"position": 0, "type": "partial", "from_left": {"reflectance": 1, "transmittance": 0}},
            {"position": 1, "type": "partial", "from_left": {"reflectance": 1, "transmittance": 0}}]}"#,
    );
    let (code, _, err) = run(&["steady", s(&dark)]);
    assert_eq!(code, 0, "{err}");
    // A reachable one is named.
    let trap = write(
        &d,
        "trap.json",
        r#"{"interfaces": [{"position": 0, "type": "partial", "from_left": {"reflectance": 1, "transmittance": 0}},
            {"position": 1, "type": "partial", "from_left": {"reflectance": 1, "transmittance": 0}}],
            "emitters": [{"position": "1/2", "to_right": 1}]}"#,
    );
    fails(&["steady", s(&trap)], &["lossless cavity", "interfaces[0]"]);
    std::fs::remove_dir_all(&d).unwrap();
}

// ---------------------------------------------------------------------------------------
// 4. Exact numbers and strict parsing.

fn one_wall(r: &str, t: &str, position: &str) -> String {
    format!(
        r#"{{"interfaces": [{{"position": 0, "type": "virtual"}},
            {{"position": {position}, "type": "partial", "from_left": {{"reflectance": {r}, "transmittance": {t}}}}}],
            "emitters": [{{"position": "1/1000000", "to_right": 1}}],
            "observers": [{{"name": "o", "position": "1/2000000", "from_right": 1}}]}}"#
    )
}

#[test]
fn json_numbers_are_read_exactly_from_their_text() {
    let d = dir("exact");
    // R + T = 1 + 10⁻¹⁸: through f64 both would be 0.5, exactly they create energy.
    let w = write(
        &d,
        "over.json",
        &one_wall("0.5", "0.500000000000000001", "1"),
    );
    fails(
        &["render", s(&w)],
        &["over.json", "interfaces[1].from_left", "> 1"],
    );
    // 2⁶⁴ as a position, 10⁻⁴⁰⁰ as a reflectance and 17 significant digits: exact.
    let w = write(
        &d,
        "exact.json",
        &one_wall("1e-400", "0.12345678901234567", "18446744073709551616"),
    );
    let (code, out, err) = run(&["render", s(&w), "--bounces", "1", "--no-steady"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let terms = v["observers"][0]["terms"].as_array().unwrap();
    // The one reflection: weight 10⁻⁴⁰⁰, after (2⁶⁴ − 1/10⁶) + (2⁶⁴ − 1/(2·10⁶)) of travel:
    // (2⁶⁵·2·10⁶ − 3)/(2·10⁶).
    let weight = terms[0]["weight"]["exact"].as_str().unwrap();
    assert_eq!(weight, format!("1/1{}", "0".repeat(400)));
    assert_eq!(
        terms[0]["time"]["exact"].as_str().unwrap(),
        "73786976294838206463999997/2000000"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn lenient_inputs_are_errors_that_name_the_thing() {
    let d = dir("strict");
    let good = one_wall("\"1/2\"", "0", "1");
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "trailing.json",
            format!("{good} {good}"),
            vec!["trailing data"],
        ),
        ("text.json", format!("{good} and more"), vec!["trailing data"]),
        (
            "array.json",
            r#"{"interfaces": [[0, "virtual"], [1, "virtual"]]}"#.into(),
            vec!["interfaces[0]", "expected a JSON object"],
        ),
        (
            "positional.json",
            r#"[[{"position": 0, "type": "virtual"}]]"#.into(),
            vec!["expected a JSON object"],
        ),
        (
            "names.json",
            r#"{"interfaces": [{"position": 0, "type": "virtual"}, {"position": 1, "type": "virtual"}],
                "observers": [{"name": "o", "position": "1/4"}, {"name": "o", "position": "1/2"}]}"#
                .into(),
            vec!["observers[1].name", "\"o\""],
        ),
        (
            "emitters.json",
            r#"{"interfaces": [{"position": 0, "type": "virtual"}, {"position": 1, "type": "virtual"}],
                "emitters": [{"position": "1/2", "to_left": 1}, {"position": 0.5, "to_right": 1}]}"#
                .into(),
            vec!["emitters[1].position", "coincides with emitters[0]"],
        ),
        (
            "observers.json",
            r#"{"interfaces": [{"position": 0, "type": "virtual"}, {"position": 1, "type": "virtual"}],
                "emitters": [{"position": "1/4", "to_right": 1}],
                "observers": [{"name": "a", "position": 0.25}]}"#
                .into(),
            vec!["observers[0].position", "coincides with emitters[0]"],
        ),
        (
            // Two observers at one point reading it the same way (0.5 is exactly 1/2, and
            // both take the default from_left/from_right): one reading twice.
            "duplicate-observers.json",
            r#"{"interfaces": [{"position": 0, "type": "virtual"}, {"position": 1, "type": "virtual"}],
                "observers": [{"name": "a", "position": "1/2"}, {"name": "b", "position": 0.5}]}"#
                .into(),
            vec![
                "observers[1].position",
                "coincides with observers[0]",
                "duplicate reading",
            ],
        ),
        (
            // (1, 0) and (2, 0): from_left/(from_left + from_right) = 1 for both, so the
            // second reads the point as the first does with twice the gain.
            "proportional-observers.json",
            r#"{"interfaces": [{"position": 0, "type": "virtual"}, {"position": 1, "type": "virtual"}],
                "observers": [{"name": "a", "position": "1/2", "from_left": 1, "from_right": 0},
                              {"name": "b", "position": "1/2", "from_left": 2, "from_right": 0}]}"#
                .into(),
            vec![
                "observers[1].position",
                "coincides with observers[0]",
                "same proportion",
                "duplicate reading",
            ],
        ),
        (
            // (1, 3) and (1/2, 3/2): shares 1/4 and (1/2)/2 = 1/4.
            "proportional-both-ways.json",
            r#"{"interfaces": [{"position": 0, "type": "virtual"}, {"position": 1, "type": "virtual"}],
                "observers": [{"name": "a", "position": "1/2", "from_left": 1, "from_right": 3},
                              {"name": "b", "position": "1/2", "from_left": "1/2", "from_right": 1.5}]}"#
                .into(),
            vec!["observers[1].position", "coincides with observers[0]", "same proportion"],
        ),
    ];
    for (name, text, needles) in &cases {
        let w = write(&d, name, text);
        let mut all = needles.clone();
        all.push(name);
        fails(&["render", s(&w)], &all);
    }
    // One point read both ways is two readings, and allowed (README): it renders.
    let pair = write(
        &d,
        "pair.json",
        r#"{"interfaces": [{"position": 0, "type": "virtual"}, {"position": 1, "type": "virtual"}],
            "emitters": [{"position": "1/4", "to_right": 1}],
            "observers": [{"name": "l", "position": "1/2", "from_left": 1, "from_right": 0},
                          {"name": "r", "position": "1/2", "from_left": 0, "from_right": 1}]}"#,
    );
    let (code, _, err) = run(&["render", s(&pair), "--bounces", "2"]);
    assert_eq!(code, 0, "{err}");
    // Three readings of one point in three proportions (left only, right only, both): none
    // is a multiple of another, so all three are allowed. The emitter at 1/4 sends 1 to the
    // right through virtual interfaces: the point 1/2 sees it once, from the left, so the
    // totals are 1, 0 and 1.
    let three = write(
        &d,
        "three.json",
        r#"{"interfaces": [{"position": 0, "type": "virtual"}, {"position": 1, "type": "virtual"}],
            "emitters": [{"position": "1/4", "to_right": 1}],
            "observers": [{"name": "l", "position": "1/2", "from_left": 1, "from_right": 0},
                          {"name": "r", "position": "1/2", "from_left": 0, "from_right": 1},
                          {"name": "both", "position": "1/2", "from_left": 1, "from_right": 1}]}"#,
    );
    let (code, out, err) = run(&["render", s(&three), "--bounces", "2"]);
    assert_eq!(code, 0, "{err}");
    let report: serde_json::Value = serde_json::from_str(&out).unwrap();
    let totals: Vec<String> = report["observers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["total"]["exact"].as_str().unwrap_or("?").to_string())
        .collect();
    assert_eq!(totals, ["1", "0", "1"], "{out}");
    fails(
        &[
            "measure",
            SEED,
            "--bins",
            "0,1,4",
            "--noise",
            "shot:scale=1e5,scale=2",
        ],
        &["`scale` is given twice"],
    );
    // Measurement files: unknown fields, at the top and inside, are named.
    let m = d.join("m.json");
    let (code, _, err) = run(&[
        "measure",
        SEED,
        "--bins",
        "0,0.01,300",
        "--pulse",
        "gaussian:0.05",
        "--noise",
        "gaussian:0.001",
        "-o",
        s(&m),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = run(&["solve", "range", s(&m)]);
    assert_eq!(code, 0, "tprf reads its own measurements: {err}");
    let text = std::fs::read_to_string(&m).unwrap();
    let extra = write(
        &d,
        "extra.json",
        &text.replacen('{', "{\"colour\": \"red\",", 1),
    );
    fails(
        &["solve", "range", s(&extra)],
        &["extra.json", "unknown field `colour`"],
    );
    let inner = write(
        &d,
        "inner.json",
        &text.replacen(
            "\"kind\": \"gaussian\"",
            "\"kind\": \"gaussian\", \"mean\": 0",
            1,
        ),
    );
    fails(
        &["solve", "range", s(&inner)],
        &["inner.json", "pulse", "unknown field `mean`"],
    );
    let two = write(&d, "two.json", &format!("{text}{text}"));
    fails(&["solve", "range", s(&two)], &["two.json", "trailing data"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn the_sensor_refuses_what_would_not_be_finite_and_is_stable_otherwise() {
    for (args, needles) in [
        (
            vec!["--noise", "gaussian:1e308"],
            vec!["gaussian noise sigma = 1e308", "at most 1e100"],
        ),
        (
            vec!["--ambient", "1e400"],
            vec!["--ambient", "ambient", "at most 1e100"],
        ),
        (
            vec!["--pulse", "gaussian:1e300"],
            vec!["gaussian sigma", "1e30"],
        ),
    ] {
        let mut all = vec!["measure", SEED, "--bins", "0,1,4"];
        all.extend(args);
        let err = fails(&all, &needles);
        // The 10⁴⁰⁰ is not echoed whole.
        assert!(err.len() < 600, "{err}");
    }
    fails(
        &["measure", SEED, "--bins", "1e400,1,4"],
        &["bins start", "1e100"],
    );
    // σ = 10¹⁰ τ: the exponentially modified Gaussian in its stable form; a finite report.
    let (code, out, err) = run(&[
        "measure",
        SEED,
        "--bins=-2,0.5,24",
        "--pulse",
        "gaussian:1/20",
        "--response",
        "exp:1/2000000000000",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in ["expected", "noisy"] {
        assert!(
            v[key].as_array().unwrap().iter().all(|x| x.is_number()),
            "{key}: {}",
            v[key]
        );
    }
    let total: f64 = v["expected"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .sum();
    // σ = 1/20 and τ = 1/(2·10¹²): λσ = 10¹¹. Bins [−2, 10): the seed's observer sees
    // 1 + 1/2 + 1/4 + 1/8 + 1/16 at 1/2, 5/2, …, 17/2 (REFERENCE.md §2), each at least 30σ
    // inside the window (the next, 1/32 at 21/2, is 10σ outside): 31/16 within 1e-9.
    assert!((total - 31.0 / 16.0).abs() < 1e-9, "{total}");
    // A huge σ for the kernel: the evaluation counter saturates instead of wrapping.
    let (code, out, err) = run(&[
        "measure",
        SEED,
        "--bins",
        "0,1,4",
        "--pulse",
        "gaussian:1e29",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(
        v["evaluations"].as_u64().unwrap() < 1_000,
        "{}",
        v["evaluations"]
    );
}

// ---------------------------------------------------------------------------------------
// 5. Messages.

#[test]
fn messages_name_the_cause_once() {
    let d = dir("messages");
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(SEED)).unwrap();
    // A byte-order mark is accepted.
    let bom = write(&d, "bom.json", &format!("\u{feff}{text}"));
    let (code, _, err) = run(&["steady", s(&bom)]);
    assert_eq!(code, 0, "{err}");
    // Negative option values reach validation, which names them.
    fails(
        &["render", SEED, "--horizon", "-1"],
        &["horizon", "-1", "negative"],
    );
    let err = fails(&["render", SEED, "--bounces", "-1"], &["--bounces", "-1"]);
    assert!(!err.contains("-- -1"), "{err}");
    // A derived horizon is never blamed on the user.
    let (code, _, err) = run(&["measure", SEED, "--bins=-5,1,3"]);
    assert_eq!(code, 0, "{err}");
    // A unit typo names the token typed.
    fails(
        &["measure", SEED, "--bins", "0,10xs,4"],
        &["\"10xs\" is not a time"],
    );
    // No internal type names.
    let err = fails(
        &["measure", SEED, "--bins", "0,1,4", "--pulse", "box:-1"],
        &["box width"],
    );
    assert!(!err.contains("Envelope::"), "{err}");
    // Validation errors name the file, and a location appears once.
    let bad = write(
        &d,
        "bad.json",
        &text.replace("\"reflectance\": \"1/2\"", "\"reflectance\": \"3/2\""),
    );
    fails(&["render", s(&bad)], &["bad.json", "interfaces[0]"]);
    let broken = write(&d, "broken.json", "{\"interfaces\": [}");
    let err = fails(&["render", s(&broken)], &["broken.json", "line 1 column"]);
    assert_eq!(err.matches("line 1").count(), 1, "{err}");
    assert!(!err.contains('?'), "{err}");
    // A 10,000-digit number is shortened.
    let long = write(
        &d,
        "long.json",
        &text.replacen(
            "\"position\": -1",
            &format!("\"position\": \"{}x\"", "9".repeat(10_000)),
            1,
        ),
    );
    let err = fails(&["render", s(&long)], &["long.json", "more characters"]);
    assert!(err.len() < 600, "{} characters", err.len());
    // solve: a σ taken from the measurement is not blamed on --sigma.
    let m = d.join("m.json");
    let (code, _, err) = run(&[
        "measure",
        SEED,
        "--bins",
        "0,0.01,300",
        "--pulse",
        "gaussian:0.05",
        "--noise",
        "gaussian:0",
        "-o",
        s(&m),
    ]);
    assert_eq!(code, 0, "{err}");
    let err = fails(
        &["solve", "range", s(&m)],
        &["measurement's Gaussian read noise", "give --sigma"],
    );
    assert!(!err.contains("--sigma = "), "{err}");
    std::fs::remove_dir_all(&d).unwrap();
}

// ---------------------------------------------------------------------------------------
// The commands of 2D scenes, closed forms, motion and export: the same rules.

const SCENE: &str = "examples/scenes/mirror-corner.json";

/// Runs `args` with the reading end of stdout closed at once (exit 0, quietly), then with
/// stdout on /dev/full (exit 2 naming standard output and the full disk).
fn closed_and_full_stdout(args: &[&str]) {
    let mut child = bin()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let (code, _, err) = summarise(&out);
    assert_eq!(code, 0, "{args:?} with a closed stdout: {err}");
    let full = std::fs::File::create("/dev/full").unwrap();
    let out = bin().args(args).stdout(full).output().unwrap();
    let (code, _, err) = summarise(&out);
    assert_eq!(code, 2, "{args:?} on /dev/full: {err}");
    assert!(
        err.contains("standard output") && err.contains("No space"),
        "{args:?}: {err}"
    );
}

#[test]
fn the_new_commands_end_quietly_on_a_closed_stdout_and_fail_on_a_full_one() {
    closed_and_full_stdout(&["closed-form", SEED, "--term", "9", "--tail", "9"]);
    closed_and_full_stdout(&["render", SEED, "--closed-form", "--horizon", "9"]);
    closed_and_full_stdout(&["render", SCENE, "--bounces", "2", "--horizon", "12"]);
    closed_and_full_stdout(&["tree", SCENE, "--bounces", "2"]);
    closed_and_full_stdout(&[
        "measure",
        SCENE,
        "--observer",
        "cam",
        "--bins",
        "0,1/4,64",
        "--bounces",
        "2",
        "--format",
        "csv",
    ]);
    closed_and_full_stdout(&["measure", SEED, "--bins", "0,1/2,16", "--complete"]);
    closed_and_full_stdout(&["solve", "velocity", "--returns", "2"]);
}

#[test]
fn a_streak_image_goes_through_devices_and_fails_as_a_whole() {
    // A .npy streak image written through /dev/null: still a device.
    let (code, _, err) = run(&[
        "measure",
        SCENE,
        "--observer",
        "cam",
        "--bins",
        "0,1/4,64",
        "--bounces",
        "2",
        "--format",
        "npy",
        "-o",
        "/dev/null",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(is_char_device(Path::new("/dev/null")));
    // A figure next to a data output that cannot be written: neither is written.
    let d = dir("streak-none");
    let plot = d.join("streak.png");
    fails(
        &[
            "measure",
            SCENE,
            "--observer",
            "cam",
            "--bins",
            "0,1/4,64",
            "--plot",
            s(&plot),
            "-o",
            "/proc/x.npy",
        ],
        &["/proc/x.npy"],
    );
    // solve velocity: the same with its figure.
    fails(
        &[
            "solve",
            "velocity",
            "--returns",
            "2",
            "--plot",
            s(&plot),
            "-o",
            "/proc/v.json",
        ],
        &["/proc/v.json"],
    );
    assert!(names(&d).is_empty(), "{:?}", names(&d));
    // On a full device the data fails and the figure (a regular file) is not written.
    fails(
        &[
            "measure",
            SCENE,
            "--observer",
            "cam",
            "--bins",
            "0,1/4,64",
            "--bounces",
            "2",
            "--plot",
            s(&plot),
            "-o",
            "/dev/full",
        ],
        &["/dev/full", "No space left on device"],
    );
    assert!(names(&d).is_empty(), "{:?}", names(&d));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn export_writes_its_four_files_all_or_nothing() {
    let d = dir("export");
    let out = d.join("stack");
    // One of the four paths is a folder: refused before anything is written.
    std::fs::create_dir_all(out.join("expected.npy")).unwrap();
    fails(
        &[
            "export",
            "mitsuba",
            "examples/worlds/mitsuba-stack.json",
            "--bins",
            "1.5625,0.25,40",
            "-o",
            s(&out),
        ],
        &["expected.npy", "is a directory"],
    );
    assert_eq!(names(&out), ["expected.npy"]);
    std::fs::remove_dir_all(out.join("expected.npy")).unwrap();
    let (code, _, err) = run(&[
        "export",
        "mitsuba",
        "examples/worlds/mitsuba-stack.json",
        "--bins",
        "1.5625,0.25,40",
        "-o",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        names(&out),
        [
            "README.md",
            "expected.npy",
            "expected_exact.json",
            "scene.xml"
        ]
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn scene_files_are_read_strictly_and_within_the_size_limit() {
    fails(
        &["tree", "/dev/zero"],
        &["/dev/zero", "larger than the limit"],
    );
    let d = dir("scene-strict");
    let text = std::fs::read_to_string(SCENE).unwrap();
    let trailing = write(&d, "trailing.json", &format!("{text} {{}}"));
    fails(
        &["render", s(&trailing)],
        &["trailing.json", "trailing data"],
    );
    let misplaced = write(
        &d,
        "misplaced.json",
        &text.replace(
            r#""definition": "fluence""#,
            r#""definition": "fluence", "pixels": 4"#,
        ),
    );
    fails(
        &["render", s(&misplaced)],
        &["misplaced.json", "observers[0]", "pixels"],
    );
    // A scene output never replaces the scene it reads.
    let copy = write(&d, "scene.json", &text);
    fails(&["render", s(&copy), "-o", s(&copy)], &["scene.json"]);
    assert_eq!(std::fs::read_to_string(&copy).unwrap(), text);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_2d_render_stops_at_its_memory_budget_with_a_valid_report() {
    // The mirror box at 64 bounces would trace millions of beams; at 1 MiB the render stops
    // with memory_limit, and its report is a valid tprf-render/2 document.
    let (code, out, err) = run(&[
        "render",
        "examples/scenes/mirror-box.json",
        "--bounces",
        "64",
        "--horizon",
        "1000",
        "--max-memory",
        "1MiB",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["format"], "tprf-render/2");
    assert_eq!(v["stop"]["reason"], "memory_limit", "{}", v["stop"]);
    // A beam tree too large for the budget is refused before the render.
    fails(
        &[
            "tree",
            SCENE,
            "--bounces",
            "2",
            "--max-nodes",
            "100000000",
            "--max-memory",
            "64MiB",
        ],
        &["--max-nodes 100000000", "memory budget"],
    );
}

#[test]
fn fits_refuse_bins_beyond_their_work_budget_before_any_work() {
    // `solve sss` with 10⁵ bins ran for minutes and `solve layers` with 4·10⁵ for ~30 s:
    // both now refuse bin counts beyond their work budget (--max-bins) before simulating or
    // fitting, naming the budget. The refusal comes before any rendering, so it is immediate.
    fails(
        &[
            "solve",
            "sss",
            "--rod",
            "0.3,1",
            "--noise",
            "gaussian:0.001",
            "--bins",
            "0,0.001,100000",
        ],
        &[
            "100000 bins",
            "work budget",
            "`solve sss`",
            "4000 bins",
            "--max-bins",
        ],
    );
    fails(
        &[
            "solve",
            "sss",
            "--rod",
            "0.3,1",
            "--noise",
            "gaussian:0.001",
            "--bins",
            "0,0.001,100000",
            "--max-bins",
            "50000",
        ],
        &["50000 bins", "--max-bins"],
    );
    let d = dir("layers-budget");
    let stack = write(
        &d,
        "stack.json",
        r#"{"interfaces": [{"position": -1, "type": "virtual"},
            {"position": 0, "type": "partial", "from_left": {"reflectance": "1/4", "transmittance": "3/4"}, "from_right": {"reflectance": "1/4", "transmittance": "3/4"}},
            {"position": 1, "type": "virtual"}],
            "emitters": [{"position": "-1/2", "to_right": 1}],
            "observers": [{"name": "o", "position": "-1/4", "from_right": 1}]}"#,
    );
    fails(
        &[
            "solve",
            "layers",
            "--simulate",
            s(&stack),
            "--interfaces",
            "1",
            "--noise",
            "gaussian:0.001",
            "--bins",
            "0,0.00001,400000",
        ],
        &["400000 bins", "`solve layers`", "40000 bins", "--max-bins"],
    );
    std::fs::remove_dir_all(&d).unwrap();
}
