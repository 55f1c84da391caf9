//! The site's place names read on whole files: the development file of site-place commands
//! (`configs/eval/site-places-dev.tsv`) goes to its places, and the catalogue's paraphrase
//! files (every one names a corner or an edge) go to none of the site's places.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

use std::path::{Path, PathBuf};

use murmur_language::catalogue::Catalogue;
use murmur_language::site::Site;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn site() -> Site {
    Site::load(&repo().join("configs/site.toml"), &Catalogue::builtin().places()).unwrap()
}

fn eval_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(repo().join("configs/eval"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "tsv"))
        .collect();
    files.sort();
    files
}

#[test]
fn the_development_file_goes_to_its_places() {
    let site = site();
    let tasks = Catalogue::load_tsv(&repo().join("configs/eval/site-places-dev.tsv")).unwrap();
    let mut wrong = Vec::new();
    for t in &tasks {
        let got = site.find(&t.command);
        let right = matches!(&got, Ok(Some(p)) if p.at == t.goal);
        if !right {
            wrong.push(format!("{:?} -> {:?}", t.command, got.map(|p| p.map(|p| p.name.clone()))));
        }
    }
    println!("{} of {} read to their place: {wrong:#?}", tasks.len() - wrong.len(), tasks.len());
    assert!(wrong.len() * 20 <= tasks.len(), "more than 5 % missed: {wrong:#?}");
}

#[test]
fn the_catalogues_paraphrases_name_no_site_place() {
    let site = site();
    let mut taken = Vec::new();
    let mut n = 0;
    for f in eval_files().iter().filter(|f| !f.to_string_lossy().contains("site-places")) {
        for t in Catalogue::load_tsv(f).unwrap() {
            n += 1;
            if let Ok(Some(p)) = site.find(&t.command) {
                taken.push(format!("{}: {:?} -> {}", f.display(), t.command, p.name));
            }
        }
    }
    println!("{} of {n} catalogue paraphrases taken for a site place: {taken:#?}", taken.len());
    assert!(n > 1000, "the paraphrase files were not found ({n} lines)");
    assert!(taken.len() * 500 <= n, "more than 0.2 % taken: {taken:#?}");
}
