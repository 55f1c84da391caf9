//! The default catalogue, compiled in from `configs/tasks/` so murmur needs no files at run
//! time.

use super::config::{CatalogueConfig, CATALOGUE_FILE};
use super::parse::NamedText;
use super::{Catalogue, CatalogueError};

const FILES: [(&str, &str); 5] = [
    (CATALOGUE_FILE, include_str!("../../../../configs/tasks/catalogue.toml")),
    ("templates.txt", include_str!("../../../../configs/tasks/templates.txt")),
    ("locations.tsv", include_str!("../../../../configs/tasks/locations.tsv")),
    ("train.txt", include_str!("../../../../configs/tasks/train.txt")),
    ("test.txt", include_str!("../../../../configs/tasks/test.txt")),
];

fn file(name: &str) -> Result<NamedText, CatalogueError> {
    FILES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(n, text)| NamedText::new(format!("builtin:configs/tasks/{n}"), *text))
        .ok_or_else(|| CatalogueError::File {
            file: format!("builtin:configs/tasks/{CATALOGUE_FILE}"),
            msg: format!("names `{name}`, which is not compiled in"),
        })
}

/// Parse and validate the compiled-in files.
pub(crate) fn load() -> Result<Catalogue, CatalogueError> {
    let cfg = CatalogueConfig::parse(&file(CATALOGUE_FILE)?)?;
    Catalogue::assemble("builtin", &cfg, file)
}
