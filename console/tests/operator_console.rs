//! `murmur console --script`: the operator's session headless, with the real plugins and
//! encoder on a small checkpoint. Bad lines are refused with what to type and change nothing;
//! the e-stop stops everything and refuses tasks until released; a task moves only its robot.
//! (That a trained policy brings robots to their goals, simulated and over Zenoh, is checked
//! in pipeline_e2e.rs, which trains one.)
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

mod common;
use common::*;

fn small_run(dir: &std::path::Path) -> std::path::PathBuf {
    let data = collect(dir, "5");
    let cfg = tiny_config(dir, 100);
    let run = dir.join("run");
    ok(&["train", "--config", s(&cfg), "--dataset", s(&data), "--out", s(&run), "--quiet"]);
    run
}

fn notes(report: &serde_json::Value, line: usize) -> Vec<(String, String)> {
    report["lines"][line]["notes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| {
            (n["level"].as_str().unwrap().to_string(), n["text"].as_str().unwrap().to_string())
        })
        .collect()
}

fn positions(report: &serde_json::Value, line: usize) -> Vec<[f64; 2]> {
    report["lines"][line]["positions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
        .collect()
}

fn moved(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[test]
fn bad_lines_are_refused_and_the_estop_holds_until_released() {
    require_plugins();
    let dir = tempfile::tempdir().unwrap();
    let run = small_run(dir.path());
    let script = "\
wait 1
robot 4, navigate to the NE corner
navigate to the NE corner
robot two, navigate to the NE corner
wait 5
estop
robot 1, navigate to the NE corner
wait 3
release
";
    let (success, r, err) = console(&run, script, &[]);
    assert!(!success, "refused lines make the exit status fail");
    assert!(err.contains("4 script line(s) were refused"), "{err}");
    assert_eq!(r["refused"], 4, "{r}");
    let first = notes(&r, 1);
    assert_eq!(first[0].0, "error");
    assert!(first[0].1.contains("there is no robot 4: the fleet has 3"), "{first:?}");
    assert!(
        notes(&r, 2)[0].1.contains("say which robot: \"robot 2, navigate"),
        "{:?}",
        notes(&r, 2)
    );
    assert!(notes(&r, 3)[0].1.contains("\"two\" is not a robot number"));
    assert!(notes(&r, 6)[0].1.contains("the e-stop is engaged"), "{:?}", notes(&r, 6));
    // Nothing moved: no line was accepted, so every robot is where it started.
    let start = positions(&r, 0);
    let end = positions(&r, 8);
    for (i, (a, b)) in start.iter().zip(&end).enumerate() {
        assert!(moved(*a, *b) < 0.05, "robot {} moved {} m", i + 1, moved(*a, *b));
    }
    assert!(r["robots"].as_array().unwrap().iter().all(|x| x["task"].is_null()), "{r}");
    // A limit on unseen words needs a stage that counts them; this run has no stage.
    let file = dir.path().join("one.txt");
    std::fs::write(&file, "wait 1\n").unwrap();
    let out =
        murmur(&["console", "--checkpoint", s(&run), "--script", s(&file), "--flag-unseen", "0.3"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--flag-unseen needs a stage whose pool keeps its vocabulary"), "{err}");
}

#[test]
fn a_task_moves_only_its_robot_and_stop_and_estop_stop_it() {
    require_plugins();
    let dir = tempfile::tempdir().unwrap();
    let run = small_run(dir.path());
    // After a stop, the first wait lets the robot coast to rest; the second must see no motion.
    let script = "\
robot 2, travel to the south west corner
wait 6
robot 2, stop
wait 2
wait 2
all, travel to the south west corner
wait 2
estop
wait 2
wait 2
status
";
    let (success, r, err) = console(&run, script, &[]);
    assert!(success, "{err}\n{r}");
    assert_eq!(r["refused"], 0);
    let said = notes(&r, 0);
    let seen = "robot 2 \"travel to the south west corner\" -> SW corner (";
    assert!(said[0].1.starts_with(seen), "the place by its name: {said:?}");
    assert!(said[0].1.ends_with("(path on the map)"), "the plan is said: {said:?}");
    assert!(said[0].1.contains("as the training task"), "ci.toml has no goal stage: {said:?}");
    assert!(
        said[0].1.contains("(-1.10 N, -1.10 E)"),
        "a training sentence is its own nearest task: {said:?}"
    );
    let (t0, t1) = (positions(&r, 0), positions(&r, 1));
    assert!(moved(t0[1], t1[1]) > 0.3, "robot 2 was not moved by its task: {t0:?} -> {t1:?}");
    assert!(
        moved(t0[0], t1[0]) < 0.05 && moved(t0[2], t1[2]) < 0.05,
        "only robot 2 moves: {t0:?} {t1:?}"
    );
    let (s0, s1) = (positions(&r, 3), positions(&r, 4));
    // Positions are the measured ones (a few centimetres of noise); moving is 0.3 m/s.
    assert!(moved(s0[1], s1[1]) < 0.05, "robot 2 moves after stop: {s0:?} -> {s1:?}");
    let (a0, a1) = (positions(&r, 5), positions(&r, 6));
    let moving = (0..3).filter(|i| moved(a0[*i], a1[*i]) > 0.3).count();
    assert!(moving >= 2, "\"all\" set the robots going: {a0:?} -> {a1:?}");
    let (e0, e1) = (positions(&r, 8), positions(&r, 9));
    for i in 0..3 {
        assert!(
            moved(e0[i], e1[i]) < 0.05,
            "robot {} moves after the e-stop: {e0:?} -> {e1:?}",
            i + 1
        );
    }
    assert!(notes(&r, 7).iter().any(|n| n.1.contains("E-STOP engaged")), "{:?}", notes(&r, 7));
    let status = notes(&r, 10);
    assert_eq!(status.len(), 4, "a line per robot and the e-stop: {status:?}");
    assert!(
        status[0].1.starts_with("robot 1 (sim_1): e-stopped, at (")
            && status[0].1.ends_with("no task"),
        "{status:?}"
    );
    assert_eq!(status[3], ("warn".to_string(), "the e-stop is engaged".to_string()));
    // The same script with the same seed gives the same run.
    let (_, again, _) = console(&run, script, &[]);
    assert_eq!(again["robots"], r["robots"]);
}

#[test]
fn without_a_goal_stage_a_new_sentence_drives_as_its_nearest_training_task_only_if_allowed() {
    require_plugins();
    let dir = tempfile::tempdir().unwrap();
    let run = small_run(dir.path());
    let script = "robot 1, please head over to the top right corner\nwait 3\n";
    let (success, r, _) = console(&run, script, &[]);
    assert!(!success, "a script refuses a sentence it would only guess at");
    let said = notes(&r, 0);
    assert_eq!(said[0].0, "error", "{said:?}");
    assert!(
        said[0].1.contains("was not trained on this sentence: it would drive as \""),
        "{said:?}"
    );
    let (p0, p1) = (positions(&r, 0), positions(&r, 1));
    assert!(moved(p0[0], p1[0]) < 0.05, "robot 1 moved on a refused line");
    let (success, r, err) = console(&run, script, &["--unsure", "go"]);
    assert!(success, "{err}");
    let said = notes(&r, 0);
    assert!(said[0].1.contains("moving anyway"), "{said:?}");
    assert!(said[1].1.contains("as the training task \""), "{said:?}");
    // The goal shown is a training task's goal, one of the eight the catalogue has.
    let g = &r["robots"][0]["goal"];
    for c in [g[0].as_f64().unwrap(), g[1].as_f64().unwrap()] {
        assert!([-1.1, 0.0, 1.1].iter().any(|k| (c - k).abs() < 1e-9), "{g}");
    }
}

#[test]
fn the_console_refuses_what_it_cannot_do_before_anything_moves() {
    require_plugins();
    let dir = tempfile::tempdir().unwrap();
    let run = small_run(dir.path());
    let bad = dir.path().join("bad.txt");
    std::fs::write(&bad, "robot 1, navigate to the NE corner\nwait soon\n").unwrap();
    let e = fails(&["console", "--checkpoint", s(&run), "--script", s(&bad)]);
    assert!(e.contains("script line 2") && e.contains("wait takes seconds"), "{e}");
    // Without a terminal and without a script there is nobody to type.
    let e = fails(&["console", "--checkpoint", s(&run)]);
    assert!(e.contains("needs a terminal") && e.contains("--script"), "{e}");
    let ok_script = dir.path().join("ok.txt");
    std::fs::write(&ok_script, "wait 1\n").unwrap();
    let e =
        fails(&["console", "--checkpoint", s(&run), "--script", s(&ok_script), "--unsure", "ask"]);
    assert!(e.contains("--unsure ask needs an operator"), "{e}");
    let e =
        fails(&["console", "--checkpoint", s(&run), "--script", s(&ok_script), "--robots", "12"]);
    assert!(e.contains("--robots must be 1 to 9"), "{e}");
    let e =
        fails(&["console", "--checkpoint", s(&dir.path().join("nope")), "--script", s(&ok_script)]);
    assert!(e.contains("nope"), "{e}");
    // A policy that reads sentence vectors takes no coordinates and no random goals.
    let (success, r, _) = console(&run, "robot 1, go to 0.5, -0.3\nwait 1\n", &[]);
    assert!(!success && r["robots"][0]["task"].is_null(), "{r}");
    assert!(notes(&r, 0)[0].1.contains("reads sentence vectors, not goals"), "{r}");
    let e = fails(&["eval", "--checkpoint", s(&run), "--episodes", "1", "--goals", "random"]);
    assert!(e.contains("needs a policy that reads goals"), "{e}");
}

#[test]
fn goals_stated_outright_go_where_they_say_and_what_cannot_be_done_changes_nothing() {
    require_plugins();
    let dir = tempfile::tempdir().unwrap();
    let stage = "decoder = { lr = 3e-3, epochs = 20, seeds = 2 }\n";
    let run = goal_stage_run_with(dir.path(), stage, "random_goals = { share = 0.5 }");
    // Training scored the random goals too, and `eval --goals random` scores only them.
    let evals: Vec<serde_json::Value> = std::fs::read_to_string(run.join("metrics.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .filter(|v: &serde_json::Value| v["kind"] == "eval")
        .collect();
    assert!(evals.last().unwrap()["random_success"].is_number(), "{evals:?}");
    let args = ["eval", "--checkpoint", s(&run), "--episodes", "3", "--json", "--goals", "random"];
    let v: serde_json::Value = serde_json::from_str(&ok(&args)).unwrap();
    assert_eq!(v["splits"].as_array().unwrap().len(), 1, "{v}");
    assert_eq!(v["splits"][0]["split"], "random", "{v}");
    let goals = v["episodes"][0][0]["agents"].as_array().unwrap();
    assert!(goals.iter().all(|a| a["goal"][0].as_f64().unwrap().abs() <= 1.6 + 1e-9), "{v}");
    let script = "\
robot 1, go to 0.5, -0.3
robot 2, move 0.4 m north
robot 3, follow robot 1
wait 4
robot 1, go to 5, 0
robot 2, follow robot 2
robot 3, go to corner 2
places
robot 2, come back
wait 1
";
    let (success, r, err) = console(&run, script, &[]);
    assert!(!success, "three lines are refused: {err}");
    assert_eq!(r["refused"], 3, "{r}");
    let first = &notes(&r, 0)[0];
    assert!(first.0 == "info" && first.1.contains("(+0.50 N, -0.30 E), as typed"), "{first:?}");
    assert!(notes(&r, 1)[0].1.contains("0.40 m north of where it was"), "{:?}", notes(&r, 1));
    assert!(notes(&r, 2)[0].1.contains("following robot 1"), "{:?}", notes(&r, 2));
    // Refused: outside the arena, a robot following itself, a number in no stated form.
    for (line, why) in [
        (4, "outside the arena"),
        (5, "cannot go to or follow itself"),
        (6, "cannot read as a goal"),
    ] {
        let said = notes(&r, line);
        assert!(said[0].0 == "error" && said[0].1.contains(why), "line {line}: {said:?}");
    }
    let places = notes(&r, 7);
    assert!(
        places[0].1.contains("NW corner") && places[1].1.contains("follow robot 2"),
        "{places:?}"
    );
    // Robot 1 kept its goal; robot 2 went back to where its move started.
    assert_eq!(r["robots"][0]["goal"], serde_json::json!([0.5, -0.3]), "{r}");
    let start = positions(&r, 0)[1];
    let back = r["robots"][1]["goal"].as_array().unwrap();
    let back = [back[0].as_f64().unwrap(), back[1].as_f64().unwrap()];
    assert!(moved(back, start) < 0.35, "robot 2 went back from {start:?} to {back:?}");
    // The follower's goal moved with robot 1: 0.5 m from where robot 1 was at its last
    // decision (robot 1 moves at most ~0.35 m a period).
    let goal = r["robots"][2]["goal"].as_array().unwrap();
    let goal = [goal[0].as_f64().unwrap(), goal[1].as_f64().unwrap()];
    let leader = r["robots"][0]["position"].as_array().unwrap();
    let leader = [leader[0].as_f64().unwrap(), leader[1].as_f64().unwrap()];
    let d = moved(goal, leader);
    assert!((0.1..0.9).contains(&d), "follower's goal {goal:?}, leader at {leader:?}");
    // When robot 1 went somewhere, the follower's goal went along.
    let at_assign = notes(&r, 2)[0].1.clone();
    if moved(positions(&r, 0)[0], leader) > 0.5 {
        let shown = format!("({:+.2} N, {:+.2} E)", goal[0], goal[1]);
        assert!(!at_assign.contains(&shown), "{at_assign} still {shown}");
    }
    team_orders_sequences_and_undo(&run);
    site_places_by_name(&run);
}

#[test]
fn with_a_goal_stage_it_shows_the_decoded_goal_and_refuses_or_warns_when_unsure() {
    require_plugins();
    let dir = tempfile::tempdir().unwrap();
    let stage = "decoder = { lr = 3e-3, epochs = 20, seeds = 2 }\nflags = { folds = 2 }\n";
    let run = goal_stage_run(dir.path(), stage);
    let script = "robot 1, travel to the south west corner\nwait 2\n";
    // A threshold nobody passes: a script refuses the sentence and nothing moves.
    let (success, r, _) = console(&run, script, &["--flag-spread", "0"]);
    assert!(!success);
    let said = notes(&r, 0);
    assert_eq!(said[0].0, "error", "{said:?}");
    assert!(said[0].1.contains("not moved, the decoders disagree by"), "{said:?}");
    assert!(r["robots"][0]["task"].is_null());
    // --unsure go moves anyway and says so; the goal shown is the decoders' (with a spread).
    let (success, r, err) = console(&run, script, &["--flag-spread", "0", "--unsure", "go"]);
    assert!(success, "{err}");
    let said = notes(&r, 0);
    assert_eq!(said[0].0, "warn", "{said:?}");
    assert!(said[0].1.contains("moving anyway"), "{said:?}");
    assert!(
        said[1].1.contains(" m") && said[1].1.contains("+- "),
        "decoded, with its spread: {said:?}"
    );
    assert_eq!(r["robots"][0]["task"], "travel to the south west corner");
    // A generous threshold: understood and moved without a question.
    let (success, r, err) = console(&run, script, &["--flag-spread", "50"]);
    assert!(success, "{err}");
    assert_eq!(notes(&r, 0).len(), 1, "{r}");
    // A sentence that names no place is refused, even under --unsure go: nothing moves.
    let empty = "robot 1, the
robot 2, .
wait 1
";
    let (success, r, _) = console(&run, empty, &["--flag-spread", "50", "--unsure", "go"]);
    assert!(!success);
    for line in 0..2 {
        let said = notes(&r, line);
        assert_eq!(said.len(), 1, "{said:?}");
        assert_eq!(said[0].0, "error", "{said:?}");
        assert!(said[0].1.contains("not moved, it names no place this stage knows"), "{said:?}");
    }
    assert!(r["robots"][0]["task"].is_null() && r["robots"][1]["task"].is_null(), "{r}");
    // By default the threshold is the one the stage chose on its folds when it was fitted,
    // saved in the checkpoint: a sentence is asked about when its spread exceeds it, and
    // otherwise only when its place words doubt it (and the note says so).
    let saved = std::fs::read_to_string(stage_file(&run)).unwrap();
    let saved: serde_json::Value = serde_json::from_str(&saved).unwrap();
    let threshold = saved["flags"]["threshold_m"].as_f64().unwrap();
    assert!(saved["flags"]["validation"]["good"].as_u64().unwrap() > 0, "{saved}");
    let lines = "robot 1, travel to the south west corner\nrobot 2, go to the middle of the wall on the left\n\
                 robot 3, proceed to the north east corner\nwait 1\n";
    let (_, r, _) = console(&run, lines, &[]);
    for line in 0..3 {
        let said = notes(&r, line);
        let refused = said[0].0 == "error";
        let shown = said.iter().find(|n| n.1.contains("+- ")).map_or(&said[0].1, |n| &n.1);
        let spread: f64 =
            shown.split("+- ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
        if (spread - threshold).abs() < 0.006 {
            continue; // shown to 2 decimals: too close to call
        }
        let by_words = said[0].1.contains("place words") || said[0].1.contains("read without");
        assert_eq!(refused, spread > threshold || by_words, "threshold {threshold}: {said:?}");
        if refused && !by_words {
            assert!(said[0].1.contains("the stage's calibrated threshold"), "{said:?}");
        }
    }
    // `murmur eval` reports, per split, how the stage read the sentences and what it flagged.
    let v: serde_json::Value =
        serde_json::from_str(&ok(&["eval", "--checkpoint", s(&run), "--episodes", "2", "--json"]))
            .unwrap();
    let u = v["understanding"].as_array().unwrap();
    assert_eq!(u.len(), 2, "{u:?}");
    let counted =
        |i: usize| u[i]["flags"]["bad"].as_u64().unwrap() + u[i]["flags"]["good"].as_u64().unwrap();
    assert_eq!((counted(0), counted(1)), (396, 8), "{u:?}");
    assert_eq!(u[0]["threshold_m"].as_f64(), Some(threshold));
    assert!(u[0]["mean_error_m"].as_f64().unwrap() < 0.5, "the training sentences decode: {u:?}");
    // Per sentence: what was flagged is what the counts say, at the saved threshold.
    let test = u[1]["sentences"].as_array().unwrap();
    assert_eq!(test.len(), 8);
    let flagged = test.iter().filter(|r| r["flagged"] == true).count() as u64;
    assert_eq!(
        flagged,
        u[1]["flags"]["bad_flagged"].as_u64().unwrap()
            + u[1]["flags"]["good_flagged"].as_u64().unwrap()
    );
    for r in test {
        let by_words = r["place_doubt"].is_string();
        let over = r["spread_m"].as_f64().unwrap() > threshold;
        assert_eq!(r["flagged"] == true, over || by_words, "{r}");
    }
    // A task file is read the same way, under its own name.
    let tsv = dir.path().join("mine.tsv");
    std::fs::write(
        &tsv,
        "Agent, go to the north west corner\t1.1\t-1.1\nAgent, drive to the south edge\t-1.1\t0\nAgent, head to the east edge\t0\t1.1\n",
    )
    .unwrap();
    let args = ["eval", "--checkpoint", s(&run), "--episodes", "2", "--json", "--tasks", s(&tsv)];
    let v: serde_json::Value = serde_json::from_str(&ok(&args)).unwrap();
    let u = &v["understanding"][0];
    assert_eq!(
        (u["split"].as_str(), u["sentences"].as_array().map(Vec::len)),
        (Some("mine"), Some(3)),
        "{u}"
    );
    assert_eq!(u["threshold_m"].as_f64(), Some(threshold));
}

#[test]
fn with_a_pool_that_keeps_its_vocabulary_words_it_never_saw_are_asked_about() {
    require_plugins();
    let dir = tempfile::tempdir().unwrap();
    let stage = "encoder = { layers = [0], attention = { epochs = 2, hidden = 16, gate = true, blocks = 0, unseen_weight = 0 } }\ndecoder = { lr = 3e-3, epochs = 20, seeds = 2, blocks = 0 }\n";
    let run = goal_stage_run(dir.path(), stage);
    // The spread never asks here (50 m); the unseen share alone decides.
    let flags = ["--flag-spread", "50", "--flag-unseen", "0.2"];
    let taught = "robot 1, travel to the south west corner\nwait 1\n";
    let (success, r, err) = console(&run, taught, &flags);
    assert!(success, "catalogue words only: {err}");
    assert_eq!(notes(&r, 0).len(), 1, "moved without a question: {r}");
    assert!(notes(&r, 0)[0].1.contains("0 % unseen words"), "{:?}", notes(&r, 0));
    let strange = "robot 1, zebra giraffe platypus travel to the south west corner\nwait 1\n";
    let (success, r, _) = console(&run, strange, &flags);
    assert!(!success);
    let said = notes(&r, 0);
    assert_eq!(said[0].0, "error", "{said:?}");
    assert!(
        said[0].1.contains("words this stage never saw carry")
            && said[0].1.contains("--flag-unseen"),
        "{said:?}"
    );
    assert!(r["robots"][0]["task"].is_null(), "nothing moved: {r}");
    // A limit of 1 never asks.
    let (success, _, err) = console(&run, strange, &["--flag-spread", "50", "--flag-unseen", "1"]);
    assert!(success, "{err}");
    let file = dir.path().join("one.txt");
    std::fs::write(&file, taught).unwrap();
    let out =
        murmur(&["console", "--checkpoint", s(&run), "--script", s(&file), "--flag-unseen", "1.5"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr)
        .contains("--flag-unseen must be a share between 0 and 1"));
    // `murmur eval` reports each sentence's share: every training sentence was taught.
    let v: serde_json::Value =
        serde_json::from_str(&ok(&["eval", "--checkpoint", s(&run), "--episodes", "2", "--json"]))
            .unwrap();
    let train = v["understanding"][0]["sentences"].as_array().unwrap();
    assert_eq!(train.len(), 396);
    assert!(train.iter().all(|r| r["unseen_share"].as_f64() == Some(0.0)), "{:?}", &train[..2]);
    assert!(v["understanding"][0]["unseen_share_limit"].is_null(), "no [flags], no limit");
}

#[test]
fn with_the_sense_check_eval_bench_and_console_say_what_was_read_again() {
    require_plugins();
    let dir = tempfile::tempdir().unwrap();
    // As console/tests/representation.rs's stage with the check, so the same sentences.
    let stage = "encoder = { layers = [0], attention = { epochs = 5, hidden = 16, gate = true, blocks = 0, unseen_weight = 0 } }\n\
                 decoder = { lr = 3e-3, epochs = 40, seeds = 2, blocks = 0, bounded = true }\n\
                 flags = { folds = 2 }\nsense = { layer = 3 }\n";
    let run = goal_stage_run(dir.path(), stage);
    let said = SENSE_SENTENCES;
    let tsv = dir.path().join("mine.tsv");
    let rows: Vec<String> = said.iter().map(|s| format!("{s}\t0\t0\n")).collect();
    std::fs::write(&tsv, rows.concat()).unwrap();
    let args = ["eval", "--checkpoint", s(&run), "--episodes", "2", "--json", "--tasks", s(&tsv)];
    let v: serde_json::Value = serde_json::from_str(&ok(&args)).unwrap();
    let read = v["understanding"][0]["sentences"].as_array().unwrap();
    let again: Vec<&str> = read
        .iter()
        .filter(|r| r["reread"] == true)
        .map(|r| r["command"].as_str().unwrap())
        .collect();
    assert!(!again.is_empty(), "none read again: {read:?}");
    // Each with the words it was read without, and only those.
    for r in read {
        let aside = r.get("set_aside").and_then(|w| w.as_array()).map_or(0, Vec::len);
        assert_eq!(aside > 0, r["reread"] == true, "{r}");
    }
    // The text line counts them and names the words, as the JSON does.
    let text = ok(&["eval", "--checkpoint", s(&run), "--episodes", "2", "--tasks", s(&tsv)]);
    let counted = format!("; {} read again without a word used in another sense: ", again.len());
    assert!(text.contains(&counted), "{text}");
    for w in read.iter().filter_map(|r| r.get("set_aside")).flat_map(|w| w.as_array().unwrap()) {
        assert!(text.contains(&format!("{w} (")), "{w} not named: {text}");
    }
    // The bench times the second reading on the calls the flags doubt.
    let b = ok(&[
        "bench",
        "representation",
        "--checkpoint",
        s(&run),
        "--repeats",
        "1",
        "--json",
        "--tasks",
        s(&tsv),
    ]);
    let b: serde_json::Value = serde_json::from_str(&b).unwrap();
    let r = &b["reread"];
    let (doubted, differently) =
        (r["doubted_calls"].as_u64().unwrap(), r["read_differently_calls"].as_u64().unwrap());
    assert_eq!(differently, again.len() as u64, "{b}");
    assert!(doubted >= differently && r["p50_ms"].as_f64().unwrap() > 0.0, "{b}");
    // The console says so beside the goal it shows.
    let instruction = again[0].strip_prefix("Agent, ").unwrap();
    let script = format!("robot 1, {instruction}\nwait 1\n");
    let (_, r, err) = console(&run, &script, &["--unsure", "go"]);
    let shown = notes(&r, 0);
    assert!(
        shown
            .iter()
            .any(|n| n.1.contains("read without \"") && n.1.contains("(used in another sense)")),
        "{shown:?} {err}"
    );
}

/// The shipped site's places are read by name, alias, form or a word only one has; two
/// places, or a word two share, are refused; a bad site is refused by file and line.
fn site_places_by_name(run: &std::path::Path) {
    let site = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/site.toml");
    let script = "robot 1, head over to the Charger please\nrobot 2, roll over to the bay\n\
                  robot 3, go to the dock\nrobot 3, go from the charger to the tool rack\n\
                  robot 2, the spot opposite the charger\nwait 1\n";
    let (success, r, _) = console(run, script, &["--site", s(&site)]);
    assert!(!success && r["refused"] == 3, "{r}");
    assert_eq!(r["robots"][0]["goal"], serde_json::json!([0.5, -1.5]), "{r}");
    // A site place said through another is asked about (a script refuses it): robot 2 keeps
    // the bay.
    assert_eq!(r["robots"][1]["goal"], serde_json::json!([-1.5, 0.5]), "{r}");
    let (dock, two, opposite) = (notes(&r, 2), notes(&r, 3), notes(&r, 4));
    assert!(dock[0].1.contains("\"dock\" could be \"charger\" or \"loading bay\""), "{dock:?}");
    assert!(two[0].1.contains("names two places"), "{two:?}");
    assert!(
        opposite.iter().any(|n| n.1.contains("relates to another (\"opposite\")")),
        "{opposite:?}"
    );
    let bad = run.with_extension("site.toml");
    let text =
        std::fs::read_to_string(&site).unwrap().replace("at = [0.5, 0.5]", "at = [0.5, 2.5]");
    std::fs::write(&bad, text).unwrap();
    let e = fails(&["console", "--checkpoint", s(run), "--site", s(&bad), "--script", s(&site)]);
    assert!(
        e.contains("site.toml:") && e.contains("\"parking\" at (0.5, 2.5) is outside the arena"),
        "{e}"
    );
}

/// Team orders, sequences and `undo` through a headless session (the tiny policy does not
/// reach goals: what is checked is what each robot was given).
fn team_orders_sequences_and_undo(run: &std::path::Path) {
    let script = "\
robots 1 and 2: go to 0.5, 0.5
all, spread out
robots 1-3, line up along the north edge
robot 1, go to 0.5, 0.5, then wait 2 s, then -0.5, -0.5
robot 2, patrol between the NW corner and the SE corner
swap robots 3 and 3
robot 3, patrol the NE corner
robot 3, go to the SW corner then
robot 2, cancel
robot 3, go to -0.5, 0.5
undo
wait 1
";
    let (success, r, err) = console(run, script, &["--flag-spread", "50"]);
    assert!(!success, "three lines are refused: {err}");
    assert_eq!(r["refused"], 3, "{r}");
    // One place, two robots: the log says so and each gets its own spot, 0.5 m apart.
    let said = notes(&r, 0);
    assert!(said[0].1.contains("2 robots told one place"), "{said:?}");
    assert!(said[1].1.contains("robot 1") && said[1].1.contains("robot 2"), "{said:?}");
    // Spread out: three distinct catalogue places.
    let spread = &notes(&r, 1)[0].1;
    assert_eq!(spread.matches("one place each").count(), 3, "{spread}");
    // Line up: three spots on the north edge.
    let line = &notes(&r, 2)[0].1;
    assert_eq!(line.matches("on the edge").count(), 3, "{line}");
    // A sequence is legs, never one averaged goal; its first leg is the first place.
    let seq = notes(&r, 3);
    assert!(seq[0].1.contains("a sequence of 3 legs"), "{seq:?}");
    assert!(
        seq[1].1.contains("(+0.50 N, +0.50 E), as typed") && seq[1].1.contains("(leg 1/3)"),
        "{seq:?}"
    );
    let patrol = notes(&r, 4);
    assert!(
        patrol[0].1.contains("a patrol between")
            && patrol.last().is_some_and(|n| n.1.contains("(lap 1, leg 1/2)")),
        "{patrol:?}"
    );
    for (line, why) in [
        (5, "cannot swap with itself"),
        (6, "a patrol needs two places"),
        (7, "\"then\" with nothing after it"),
    ] {
        let said = notes(&r, line);
        assert!(said[0].0 == "error" && said[0].1.contains(why), "line {line}: {said:?}");
    }
    assert!(notes(&r, 8)[0].1.contains("queue dropped for robot 2"), "{:?}", notes(&r, 8));
    // Undo puts robot 3 back on the line-up spot it had before its last command.
    assert!(notes(&r, 10)[0].1.contains("undone: robots 3"), "{:?}", notes(&r, 10));
    assert_eq!(r["robots"][2]["task"], "line up along the north edge", "{r}");
    assert!(r["robots"][0]["task"].as_str().unwrap().starts_with("[leg "), "queued: {r}");
    // One record per task given: nine assignments (the refused lines gave none).
    let tasks = r["tasks"].as_array().unwrap();
    assert_eq!(tasks.len(), 2 + 3 + 3 + 1 + 1 + 1, "{tasks:?}");
    for t in tasks {
        assert!(
            t["robot"].is_u64() && t["reached"].is_boolean() && t["collisions"].is_u64(),
            "{t}"
        );
        assert!(t["final_distance"].is_number(), "every task ended somewhere: {t}");
    }
    assert_eq!(tasks[2]["instruction"], "spread out");
    // Two robots told one sequence: the second takes a spot beside the place the first holds.
    let (_, r, err) = console(
        run,
        "robots 1 and 2: go to the NE corner, then the SW corner\nwait 1\n",
        &["--flag-spread", "50"],
    );
    let goal = |k: usize| {
        let g = r["robots"][k]["goal"].as_array().unwrap();
        [g[0].as_f64().unwrap(), g[1].as_f64().unwrap()]
    };
    let (a, b) = (goal(0), goal(1));
    assert!((a[0] - b[0]).hypot(a[1] - b[1]) >= 0.5 - 1e-9, "{a:?} {b:?} {err}");
    let said = notes(&r, 0);
    assert!(
        said.iter().any(|n| n.1.starts_with("robot 2: another robot's task holds that place")),
        "{said:?}"
    );
    // --min-success gates a script on the share of its tasks reached.
    // (0.67 m from robot 1's start: out of reach in 1 s at 0.3 m/s.)
    let (success, _, err) =
        console(run, "robot 1, go to 0.5, 0.5\nwait 1\n", &["--min-success", "1"]);
    assert!(!success && err.contains("0 of 1 tasks reached (0 %), below --min-success 1"), "{err}");
}

/// A small run in `dir` trained with a goal stage (`[tasks.representation]` with
/// `output = "goal"` and the keys in `stage`), on 5 minutes of collected driving.
fn goal_stage_run(dir: &std::path::Path, stage: &str) -> std::path::PathBuf {
    goal_stage_run_with(dir, stage, "")
}

/// [`goal_stage_run`] with `batch` appended to the `[batch]` table.
fn goal_stage_run_with(dir: &std::path::Path, stage: &str, batch: &str) -> std::path::PathBuf {
    let data = collect(dir, "5");
    let tiny = std::fs::read_to_string(tiny_config(dir, 100)).unwrap();
    let tiny = tiny.replace("[batch]\n", &format!("[batch]\n{batch}\n"));
    let stage = format!("\n[tasks.representation]\noutput = \"goal\"\n{stage}");
    let cfg = dir.join("goal.toml");
    std::fs::write(&cfg, format!("{}{stage}", set(&tiny, "task_dim", "3"))).unwrap();
    let run = dir.join("run");
    ok(&["train", "--config", s(&cfg), "--dataset", s(&data), "--out", s(&run), "--quiet"]);
    run
}

/// The stage file of a run's newest checkpoint.
fn stage_file(run: &std::path::Path) -> std::path::PathBuf {
    let mut ckpts: Vec<_> = std::fs::read_dir(run.join("checkpoints"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("representation").join("representation.json").is_file())
        .collect();
    ckpts.sort();
    ckpts.pop().unwrap().join("representation").join("representation.json")
}

/// Waits up to `secs` for `done`, polling.
fn wait_until(secs: u64, what: &str, mut done: impl FnMut() -> bool) {
    let end = std::time::Instant::now() + std::time::Duration::from_secs(secs);
    while !done() {
        assert!(std::time::Instant::now() < end, "timed out waiting for {what}");
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
}

#[test]
fn the_tui_runs_in_a_real_terminal_stops_on_esc_and_gives_the_terminal_back() {
    use std::io::{Read, Write};
    use std::process::{Command, Stdio};
    use std::sync::{Arc, Mutex};
    require_plugins();
    let dir = tempfile::tempdir().unwrap();
    let run = small_run(dir.path());
    let journal = dir.path().join("journal.jsonl");
    // util-linux `script` gives the console a real pseudo-terminal of 80x24.
    let cmd = format!(
        "stty rows 24 cols 80; exec {BIN} console --checkpoint {} --journal {}",
        s(&run),
        s(&journal)
    );
    let mut child = Command::new("script")
        .args(["-qefc", &cmd, "/dev/null"])
        .env("TERM", "xterm")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("util-linux `script` (apt-get install bsdutils)");
    let mut keys = child.stdin.take().unwrap();
    let screen = Arc::new(Mutex::new(Vec::<u8>::new()));
    let mut stdout = child.stdout.take().unwrap();
    let sink = screen.clone();
    let reader = std::thread::spawn(move || {
        let mut buf = [0u8; 4096];
        while let Ok(n) = stdout.read(&mut buf) {
            if n == 0 {
                break;
            }
            sink.lock().unwrap().extend_from_slice(&buf[..n]);
        }
    });
    let shown = |s: &str| String::from_utf8_lossy(&screen.lock().unwrap()).contains(s);
    let said = |s: &str| std::fs::read_to_string(&journal).is_ok_and(|j| j.contains(s));
    wait_until(180, "the first screen", || shown("E-STOP"));
    keys.write_all(b"robot 1, navigate to the NE corner\r").unwrap();
    wait_until(60, "the task", || {
        said(r#"robot 1 \"navigate to the NE corner\" -> NE corner (+1.10 N, +1.10 E)"#)
    });
    keys.write_all(b"robot 4, go\r").unwrap();
    wait_until(60, "the refusal", || said("there is no robot 4: the fleet has 3"));
    keys.write_all(b"\x1b").unwrap();
    wait_until(60, "the e-stop", || said("E-STOP engaged") && shown("ENGAGED"));
    keys.write_all(b"q").unwrap();
    let status = child.wait().unwrap();
    reader.join().unwrap();
    assert!(status.success(), "{status}");
    assert!(shown("\x1b[?1049l"), "the alternate screen was left");
    assert!(said("shutdown: every robot commanded to zero"));
    let j = std::fs::read_to_string(&journal).unwrap();
    let typed: Vec<serde_json::Value> = j
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|e| e["kind"] == "typed")
        .collect();
    assert_eq!(typed.len(), 2, "two lines typed (Esc and q are keys):\n{j}");
}
