//! The plain reading on whole files: no catalogue sentence changes, so a fitted stage reads
//! its catalogue as before.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

use murmur_language::catalogue::Catalogue;
use murmur_language::plain::plain;

#[test]
fn no_catalogue_sentence_changes() {
    let cat = Catalogue::builtin();
    let changed: Vec<String> = cat
        .train()
        .iter()
        .chain(cat.test())
        .filter(|t| plain(&t.command) != t.command)
        .map(|t| format!("{:?} -> {:?}", t.command, plain(&t.command)))
        .collect();
    assert!(cat.train().len() > 300, "the built-in catalogue is missing");
    assert!(changed.is_empty(), "{changed:#?}");
}
