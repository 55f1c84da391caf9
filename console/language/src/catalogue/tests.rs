use std::path::{Path, PathBuf};

use super::*;

fn configs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/tasks")
}

/// A copy of the default catalogue in a temp dir, with `files` (name, text) replaced.
pub(crate) fn catalogue_dir_with(files: &[(&str, &str)]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for entry in std::fs::read_dir(configs_dir()).unwrap() {
        let p = entry.unwrap().path();
        std::fs::copy(&p, dir.path().join(p.file_name().unwrap())).unwrap();
    }
    for (file, text) in files {
        std::fs::write(dir.path().join(file), text).unwrap();
    }
    dir
}

/// A copy of the default catalogue in a temp dir, with one file replaced.
fn catalogue_with(
    file: &str,
    text: &str,
) -> (tempfile::TempDir, Result<Catalogue, CatalogueError>) {
    let dir = catalogue_dir_with(&[(file, text)]);
    let cat = Catalogue::from_dir(dir.path());
    (dir, cat)
}

fn err_text(r: Result<Catalogue, CatalogueError>) -> String {
    r.unwrap_err().to_string()
}

#[test]
fn builtin_has_the_papers_split() {
    let c = Catalogue::builtin();
    assert_eq!(c.templates().len(), 12);
    assert_eq!(c.locations().len(), 37);
    assert_eq!(c.train().len(), 396);
    assert_eq!(c.test().len(), 8);
    assert_eq!(c.goal_offset(), 1.1);
    assert!(c.train().iter().chain(c.test()).all(|t| t.command.starts_with("Agent, ")));
    // The held-out template and location never appear in training.
    assert!(c.train().iter().all(|t| !t.command.contains("go to the ")));
    assert!(c.train().iter().all(|t| !t.command.contains("north east corner")));
    // Every train task is a distinct (template, location) pair: 11 x 36.
    let mut pairs = c.train_origins().to_vec();
    pairs.sort_by_key(|o| (o.template, o.location));
    pairs.dedup();
    assert_eq!(pairs.len(), 396);
}

#[test]
fn goals_are_direction_times_offset() {
    let c = Catalogue::builtin();
    let goal =
        |cmd: &str| c.train().iter().chain(c.test()).find(|t| t.command == cmd).unwrap().goal;
    assert_eq!(goal("Agent, navigate to the west edge"), [0.0, -1.1]);
    assert_eq!(goal("Agent, the top right corner is your target"), [1.1, 1.1]);
    assert_eq!(goal("Agent, go to the upper left corner"), [1.1, -1.1]);
    assert_eq!(goal("Agent, go to the right lower corner"), [-1.1, 1.1]);
    assert_eq!(goal("Agent, reach the north east corner"), [1.1, 1.1]);
    assert_eq!(c.goal_of("Agent, go to the lower edge"), Some([-1.1, 0.0]));
    assert_eq!(c.goal_of("Agent, dance"), None);
    let c2 = c.with_goal_offset(1.5).unwrap();
    assert_eq!(c2.goal_of("Agent, go to the SE corner"), Some([-1.5, 1.5]));
    assert_eq!(c2.test()[1].goal, [0.0, -1.5]);
    assert!(Catalogue::builtin().with_goal_offset(-1.0).is_err());
}

#[test]
fn the_configs_directory_loads_the_same_catalogue() {
    let d = Catalogue::from_dir(&configs_dir()).unwrap();
    let b = Catalogue::builtin();
    assert_eq!(d.train(), b.train());
    assert_eq!(d.test(), b.test());
    assert_eq!(d.prefix(), b.prefix());
}

#[test]
fn a_missing_settings_file_means_defaults() {
    let (dir, _) = catalogue_with("templates.txt", "navigate to the {}\n");
    std::fs::remove_file(dir.path().join(CATALOGUE_FILE)).unwrap();
    std::fs::write(dir.path().join("train.txt"), "Agent, navigate to the west edge\n").unwrap();
    std::fs::write(dir.path().join("test.txt"), "# none\n").unwrap();
    let c = Catalogue::from_dir(dir.path()).unwrap();
    assert_eq!(c.train().len(), 1);
    assert!(c.test().is_empty());
}

#[test]
fn errors_name_file_and_line() {
    let e =
        err_text(catalogue_with("locations.tsv", "# header\nwest edge\t0\t-1\neast edge 0 1\n").1);
    assert!(e.contains("locations.tsv:3:") && e.contains("3 tab-separated fields"), "{e}");
    let e = err_text(catalogue_with("locations.tsv", "west edge\t0\tleft\n").1);
    assert!(e.contains("locations.tsv:1:") && e.contains("`left` is not a finite number"), "{e}");
    let e = err_text(catalogue_with("locations.tsv", "west edge\t0\t-1\nwest edge\t0\t1\n").1);
    assert!(e.contains("locations.tsv:2:") && e.contains("given twice"), "{e}");
    let e = err_text(catalogue_with("templates.txt", "navigate to the {}\ngo somewhere\n").1);
    assert!(e.contains("templates.txt:2:") && e.contains("0 `{}` placeholders"), "{e}");
    let e = err_text(
        catalogue_with("train.txt", "Agent, navigate to the west edge\nAgent, fly to the moon\n").1,
    );
    assert!(e.contains("train.txt:2:") && e.contains("`Agent, fly to the moon`"), "{e}");
    let e = err_text(catalogue_with("train.txt", "navigate to the west edge\n").1);
    assert!(e.contains("train.txt:1:") && e.contains("prefix `Agent, `"), "{e}");
    let e = err_text(
        catalogue_with("train.txt", "Agent, reach the SW corner\n\nAgent, reach the SW corner\n").1,
    );
    assert!(e.contains("train.txt:3:") && e.contains("repeats line 1"), "{e}");
    let e = err_text(
        catalogue_with("test.txt", "Agent, go to the west edge\nAgent, reach the SW corner\n").1,
    );
    assert!(
        e.contains("test.txt:2:")
            && e.contains("also a training task")
            && e.contains("train.txt line"),
        "{e}"
    );
    let e = err_text(catalogue_with("train.txt", "# nothing\n").1);
    assert!(e.contains("train.txt") && e.contains("no tasks"), "{e}");
    let e = err_text(catalogue_with(CATALOGUE_FILE, "goal_ofset = 2.0\n").1);
    assert!(e.contains("catalogue.toml") && e.contains("goal_ofset"), "{e}");
    let e = err_text(catalogue_with(CATALOGUE_FILE, "goal_offset = 0.0\n").1);
    assert!(e.contains("goal_offset 0"), "{e}");
    let e = err_text(catalogue_with(CATALOGUE_FILE, "train = \"nope.txt\"\n").1);
    assert!(e.contains("nope.txt: cannot read"), "{e}");
    let e = err_text(Catalogue::from_dir(Path::new("/nonexistent/catalogue")));
    assert!(e.contains("/nonexistent/catalogue: not a directory"), "{e}");
}

#[test]
fn ambiguous_vocabularies_are_refused() {
    // "go {}" + "to a" and "go to {}" + "a" make the same sentence with different goals.
    let (dir, _) = catalogue_with("locations.tsv", "to a\t0\t1\na\t1\t0\n");
    std::fs::write(dir.path().join("templates.txt"), "go {}\ngo to {}\n").unwrap();
    let e = err_text(Catalogue::from_dir(dir.path()));
    assert!(
        e.contains("templates.txt + locations.tsv")
            && e.contains("`Agent, go to a` can be made two ways"),
        "{e}"
    );
}

#[test]
fn tsv_task_files() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("mine.tsv");
    std::fs::write(
        &p,
        "# command\tnorth\teast\nAgent, head north\t1.1\t0\n\nAgent, go left\t0\t-1.1\n",
    )
    .unwrap();
    let t = load_tsv(&p).unwrap();
    assert_eq!(
        t,
        vec![
            Task { command: "Agent, head north".into(), goal: [1.1, 0.0] },
            Task { command: "Agent, go left".into(), goal: [0.0, -1.1] },
        ]
    );
    std::fs::write(&p, "Agent, head north\t1.1\n").unwrap();
    let e = load_tsv(&p).unwrap_err().to_string();
    assert!(
        e.contains("mine.tsv:1:") && e.contains("command<TAB>goal_north_m<TAB>goal_east_m"),
        "{e}"
    );
    std::fs::write(&p, "Agent, x\tNaN\t0\n").unwrap();
    assert!(load_tsv(&p).unwrap_err().to_string().contains("not a finite number"));
    std::fs::write(&p, "\n# only comments\n").unwrap();
    assert!(load_tsv(&p).unwrap_err().to_string().contains("no tasks"));
    assert!(load_tsv(&dir.path().join("absent.tsv"))
        .unwrap_err()
        .to_string()
        .contains("cannot read"));
}
