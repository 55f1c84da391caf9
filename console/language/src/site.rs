//! The site: the arena and its named places (`configs/site.toml`). The default site is the
//! paper's arena with the catalogue's eight places. Places the catalogue does not name
//! ("charger", "loading bay") are read by name or alias before the sentence encoder
//! ([`crate::site_names`]: forms, compounds, slips, a part only one place has): a sentence
//! naming one of them goes to that place; a sentence naming two is refused. The catalogue's
//! own places stay the encoder's to read.

use std::path::Path;

use serde::Deserialize;

use crate::site_names::{named, Named};

/// A site file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct SiteFile {
    arena: ArenaFile,
    #[serde(default)]
    places: Vec<SitePlace>,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct ArenaFile {
    /// Side of the square arena centred on the origin, metres.
    size: f64,
}

/// A named place.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SitePlace {
    /// Its name, as the console shows it.
    pub name: String,
    /// Other names operators use for it.
    #[serde(default)]
    pub aliases: Vec<String>,
    /// Where it is, `[north, east]` metres.
    pub at: [f64; 2],
}

/// The arena and its places.
#[derive(Debug, Clone, PartialEq)]
pub struct Site {
    /// Side of the square arena, metres.
    pub arena_size: f64,
    /// The catalogue's places (read by the encoder), then the site's own.
    pub places: Vec<SitePlace>,
    /// How many of `places` are the catalogue's.
    catalogue: usize,
}

/// Why a site file was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SiteError {
    /// Unreadable.
    #[error("{file}: {why}")]
    Read { file: String, why: String },
    /// A value that is not allowed, with the line it is on.
    #[error("{file}:{line}: {why}")]
    Invalid { file: String, line: usize, why: String },
}

impl Site {
    /// The catalogue's `places` in an arena of side `arena_size`, with no places of its own.
    pub fn of_catalogue(arena_size: f64, places: &[(String, [f64; 2])]) -> Self {
        let places: Vec<SitePlace> = places
            .iter()
            .map(|(n, g)| SitePlace { name: n.clone(), aliases: Vec::new(), at: *g })
            .collect();
        Self { arena_size, catalogue: places.len(), places }
    }

    /// Read `path`, adding its places to the catalogue's (`catalogue`: name and goal of each).
    pub fn load(path: &Path, catalogue: &[(String, [f64; 2])]) -> Result<Self, SiteError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| SiteError::Read { file: file.clone(), why: e.to_string() })?;
        Self::parse(&text, &file, catalogue)
    }

    /// [`Self::load`] from text (`file` names it in errors).
    pub fn parse(
        text: &str,
        file: &str,
        catalogue: &[(String, [f64; 2])],
    ) -> Result<Self, SiteError> {
        let parsed: SiteFile = toml::from_str(text).map_err(|e| {
            let line =
                e.span().map_or(0, |s| text[..s.start.min(text.len())].matches('\n').count() + 1);
            SiteError::Invalid { file: file.into(), line, why: e.message().to_string() }
        })?;
        let bad = |needle: &str, why: String| SiteError::Invalid {
            file: file.into(),
            line: line_of(text, needle),
            why,
        };
        let size = parsed.arena.size;
        if !(0.5..=1000.0).contains(&size) {
            return Err(bad("size", format!("arena size {size} m: use 0.5 to 1000")));
        }
        let mut site = Self::of_catalogue(size, catalogue);
        let half = size / 2.0;
        for p in parsed.places {
            let quoted = format!("\"{}\"", p.name);
            if p.name.trim().is_empty() {
                return Err(bad("name", "a place has an empty name".into()));
            }
            if p.at.iter().any(|x| !x.is_finite() || x.abs() > half) {
                let why = format!(
                    "place \"{}\" at ({}, {}) is outside the arena (+-{half} m north and east)",
                    p.name, p.at[0], p.at[1]
                );
                return Err(bad(&quoted, why));
            }
            for name in std::iter::once(&p.name).chain(&p.aliases) {
                if let Some(other) = site.named(name) {
                    let why = format!(
                        "\"{name}\" names two places (\"{}\" and \"{}\")",
                        other.name, p.name
                    );
                    return Err(bad(&format!("\"{name}\""), why));
                }
            }
            site.places.push(p);
        }
        Ok(site)
    }

    /// The place called `name` (or with it as an alias), any case.
    pub fn named(&self, name: &str) -> Option<&SitePlace> {
        self.places.iter().find(|p| {
            std::iter::once(&p.name).chain(&p.aliases).any(|n| n.eq_ignore_ascii_case(name))
        })
    }

    /// The site's own places (not the catalogue's).
    pub fn own(&self) -> &[SitePlace] {
        &self.places[self.catalogue..]
    }

    /// Every place by name and coordinates.
    pub fn names(&self) -> Vec<(String, [f64; 2])> {
        self.places.iter().map(|p| (p.name.clone(), p.at)).collect()
    }

    /// The site's own place `sentence` names (`crate::site_names` says how names are
    /// read). `Err`: it names two, or only by a word two of them share.
    pub fn find(&self, sentence: &str) -> Result<Option<&SitePlace>, String> {
        let (catalogue, own) = self.places.split_at(self.catalogue);
        match named(sentence, own, catalogue) {
            Named::None => Ok(None),
            Named::One(p) => Ok(Some(p)),
            Named::Unclear(why) => Err(why),
        }
    }
}

/// The 1-based line of the first `needle` in `text` (0 when absent).
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).map_or(0, |i| i + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn catalogue() -> Vec<(String, [f64; 2])> {
        vec![("NE corner".into(), [1.1, 1.1]), ("north edge".into(), [1.1, 0.0])]
    }

    const SITE: &str = "[arena]\nsize = 3.8\n\n[[places]]\nname = \"charger\"\naliases = [\"charging dock\"]\nat = [1.2, -0.6]\n\n[[places]]\nname = \"loading bay\"\nat = [-1.0, 1.2]\n";

    #[test]
    fn places_are_found_by_name_or_alias_as_whole_words() {
        let s = Site::parse(SITE, "site.toml", &catalogue()).unwrap();
        assert_eq!(s.places.len(), 4);
        assert_eq!(s.own().len(), 2);
        let at = |t: &str| s.find(t).unwrap().map(|p| p.at);
        assert_eq!(at("head over to the Charger please"), Some([1.2, -0.6]));
        assert_eq!(at("go to the charging dock"), Some([1.2, -0.6]));
        assert_eq!(at("drive to the loading bay"), Some([-1.0, 1.2]));
        assert_eq!(at("go to the NE corner"), None, "the catalogue's places are the encoder's");
        assert_eq!(at("superb"), None);
        assert!(s.find("from the charger to the loading bay").unwrap_err().contains("two places"));
        assert_eq!(s.named("NORTH EDGE").map(|p| p.at), Some([1.1, 0.0]));
    }

    #[test]
    fn bad_sites_name_the_file_and_line() {
        let e = |t: &str| Site::parse(t, "site.toml", &catalogue()).unwrap_err().to_string();
        let unknown = e(&SITE.replace("aliases", "nicknames"));
        assert!(unknown.starts_with("site.toml:6:") && unknown.contains("nicknames"), "{unknown}");
        let outside = e(&SITE.replace("[-1.0, 1.2]", "[-1.0, 2.5]"));
        assert!(
            outside.starts_with("site.toml:10:") && outside.contains("outside the arena"),
            "{outside}"
        );
        let dup = e(&SITE.replace("\"loading bay\"", "\"charging dock\""));
        assert!(dup.contains("names two places"), "{dup}");
        let cat = e(&SITE.replace("\"charger\"", "\"north edge\""));
        assert!(cat.contains("names two places"), "{cat}");
        assert!(e("[arena]\nsize = 0\n").contains("arena size 0"), "size");
    }
}
