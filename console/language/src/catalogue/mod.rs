//! The task catalogue: the sentences the policy trains and is evaluated on, each with the goal
//! it points at. A task is `<prefix><template with a location phrase>`; its goal is the
//! location's direction times the goal offset k (default 1.1 m). The default catalogue (the
//! paper's 12 templates x 37 locations, 396 train and 8 test tasks) is compiled in from
//! `configs/tasks/`; [`Catalogue::from_dir`] loads a user's own arena and vocabulary.

mod builtin;
mod config;
mod error;
mod parse;

use std::collections::HashMap;
use std::path::Path;

pub use config::CATALOGUE_FILE;
pub use error::CatalogueError;
pub use parse::load_tsv;

use config::CatalogueConfig;
use parse::{Lines, NamedText};

/// One task: a sentence and its goal position (north, east) in metres from the arena centre.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// The full sentence, e.g. `Agent, navigate to the west edge`.
    pub command: String,
    /// Goal `[north, east]`, metres.
    pub goal: [f64; 2],
}

/// A location phrase and its goal direction (multiplied by the goal offset to give the goal).
#[derive(Debug, Clone, PartialEq)]
pub struct Location {
    /// The phrase put into a template, e.g. `north west corner`.
    pub phrase: String,
    /// `[north, east]` direction, e.g. `[1, -1]`.
    pub direction: [f64; 2],
}

/// Which template and location a catalogue task is made of (indices into
/// [`Catalogue::templates`] and [`Catalogue::locations`]): what validation folds such as
/// leave-one-template-out are built from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Origin {
    /// Index into [`Catalogue::templates`].
    pub template: usize,
    /// Index into [`Catalogue::locations`].
    pub location: usize,
}

/// A validated task catalogue.
#[derive(Debug, Clone)]
pub struct Catalogue {
    source: String,
    prefix: String,
    goal_offset: f64,
    templates: Vec<String>,
    locations: Vec<Location>,
    train: Vec<Task>,
    train_origins: Vec<Origin>,
    test: Vec<Task>,
    test_origins: Vec<Origin>,
}

impl Catalogue {
    /// The default catalogue compiled into murmur (the facts in `configs/tasks/`).
    pub fn builtin() -> Self {
        // The compiled-in files are checked by this module's tests, so this cannot fail at
        // run time unless the build itself is broken.
        builtin::load().expect("the compiled-in task catalogue (configs/tasks) is valid")
    }

    /// Load a catalogue directory: `catalogue.toml` (optional: defaults as in
    /// `configs/tasks/catalogue.toml`) and the files it names.
    pub fn from_dir(dir: &Path) -> Result<Self, CatalogueError> {
        let toml_path = dir.join(CATALOGUE_FILE);
        let cfg = if toml_path.is_file() {
            CatalogueConfig::parse(&NamedText::read(&toml_path)?)?
        } else if dir.is_dir() {
            CatalogueConfig::default()
        } else {
            return Err(CatalogueError::File {
                file: dir.display().to_string(),
                msg: "not a directory (a catalogue directory holds catalogue.toml, templates, \
                      locations, train and test files; see configs/tasks)"
                    .into(),
            });
        };
        Self::assemble(&dir.display().to_string(), &cfg, |name| NamedText::read(&dir.join(name)))
    }

    /// Read `command<TAB>goal_north_m<TAB>goal_east_m` lines (see [`load_tsv`]).
    pub fn load_tsv(path: &Path) -> Result<Vec<Task>, CatalogueError> {
        load_tsv(path)
    }

    fn assemble(
        source: &str,
        cfg: &CatalogueConfig,
        read: impl Fn(&str) -> Result<NamedText, CatalogueError>,
    ) -> Result<Self, CatalogueError> {
        let templates = parse::templates(&read(&cfg.templates)?)?;
        let locations = parse::locations(&read(&cfg.locations)?)?;
        let grid =
            Grid::build(&cfg.prefix, &templates, &locations, &cfg.templates, &cfg.locations)?;
        let train_file = read(&cfg.train)?;
        let train_origins = grid.split(&train_file, &cfg.prefix)?;
        if train_origins.is_empty() {
            return Err(CatalogueError::File { file: train_file.name, msg: "no tasks".into() });
        }
        let test_file = read(&cfg.test)?;
        let test_origins = grid.split(&test_file, &cfg.prefix)?;
        check_disjoint(&train_file, &train_origins, &test_file, &test_origins)?;
        let mut cat = Self {
            source: source.to_string(),
            prefix: cfg.prefix.clone(),
            goal_offset: cfg.goal_offset,
            templates,
            locations,
            train: Vec::new(),
            train_origins,
            test: Vec::new(),
            test_origins,
        };
        cat.rebuild_tasks();
        Ok(cat)
    }

    fn rebuild_tasks(&mut self) {
        self.train = self.train_origins.iter().map(|o| self.task(*o)).collect();
        self.test = self.test_origins.iter().map(|o| self.task(*o)).collect();
    }

    /// The task made of a template and a location.
    fn task(&self, o: Origin) -> Task {
        let loc = &self.locations[o.location];
        Task {
            command: compose(&self.prefix, &self.templates[o.template], &loc.phrase),
            goal: self.goal(loc),
        }
    }

    fn goal(&self, loc: &Location) -> [f64; 2] {
        [loc.direction[0] * self.goal_offset, loc.direction[1] * self.goal_offset]
    }

    /// The same catalogue with another goal offset k (metres); every goal is rescaled.
    pub fn with_goal_offset(mut self, k: f64) -> Result<Self, CatalogueError> {
        config::check_goal_offset(k, &self.source)?;
        self.goal_offset = k;
        self.rebuild_tasks();
        Ok(self)
    }

    /// Where the catalogue came from (`builtin` or its directory).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The sentence prefix (`Agent, `).
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The goal offset k in metres.
    pub fn goal_offset(&self) -> f64 {
        self.goal_offset
    }

    /// Templates, each with one `{}`.
    pub fn templates(&self) -> &[String] {
        &self.templates
    }

    /// Location phrases with their directions.
    pub fn locations(&self) -> &[Location] {
        &self.locations
    }

    /// Each place once, with its shortest phrase and goal `[north, east]`, metres.
    pub fn places(&self) -> Vec<(String, [f64; 2])> {
        let k = self.goal_offset();
        let mut places: Vec<(String, [f64; 2])> = Vec::new();
        for l in self.locations() {
            let goal = [l.direction[0] * k, l.direction[1] * k];
            match places.iter_mut().find(|(_, g)| (g[0] - goal[0]).hypot(g[1] - goal[1]) < 1e-9) {
                Some((name, _)) if l.phrase.len() < name.len() => *name = l.phrase.clone(),
                Some(_) => {}
                None => places.push((l.phrase.clone(), goal)),
            }
        }
        places
    }

    /// The training tasks (396 in the default catalogue).
    pub fn train(&self) -> &[Task] {
        &self.train
    }

    /// The template and location of each training task, in [`Catalogue::train`] order.
    pub fn train_origins(&self) -> &[Origin] {
        &self.train_origins
    }

    /// The test tasks, never seen in training (8 in the default catalogue).
    pub fn test(&self) -> &[Task] {
        &self.test
    }

    /// The template and location of each test task, in [`Catalogue::test`] order.
    pub fn test_origins(&self) -> &[Origin] {
        &self.test_origins
    }

    /// The goal of any sentence made of this catalogue's prefix, a template and a location
    /// (train, test or neither), or `None`.
    pub fn goal_of(&self, command: &str) -> Option<[f64; 2]> {
        let phrase_goal = |t: &String, l: &Location| {
            (compose(&self.prefix, t, &l.phrase) == command).then(|| self.goal(l))
        };
        self.templates.iter().find_map(|t| self.locations.iter().find_map(|l| phrase_goal(t, l)))
    }
}

/// `<prefix><template with {} replaced by phrase>`.
fn compose(prefix: &str, template: &str, phrase: &str) -> String {
    format!("{prefix}{}", template.replacen("{}", phrase, 1))
}

/// Every sentence the templates and locations can make, for checking the split files.
struct Grid(HashMap<String, Origin>);

impl Grid {
    fn build(
        prefix: &str,
        templates: &[String],
        locations: &[Location],
        templates_file: &str,
        locations_file: &str,
    ) -> Result<Self, CatalogueError> {
        let mut map = HashMap::new();
        for (ti, t) in templates.iter().enumerate() {
            for (li, l) in locations.iter().enumerate() {
                let cmd = compose(prefix, t, &l.phrase);
                let origin = Origin { template: ti, location: li };
                if let Some(prev) = map.insert(cmd.clone(), origin) {
                    return Err(CatalogueError::File {
                        file: format!("{templates_file} + {locations_file}"),
                        msg: format!(
                            "`{cmd}` can be made two ways (template {} with location `{}`, and template {} \
                             with location `{}`): make the phrases unambiguous",
                            prev.template + 1,
                            locations[prev.location].phrase,
                            ti + 1,
                            l.phrase
                        ),
                    });
                }
            }
        }
        Ok(Self(map))
    }

    /// The origins of a split file's sentences, in file order; duplicates and sentences the
    /// grid cannot make are errors naming the line.
    fn split(&self, file: &NamedText, prefix: &str) -> Result<Vec<Origin>, CatalogueError> {
        let mut seen: HashMap<&str, usize> = HashMap::new();
        let mut out = Vec::new();
        for (line, text) in Lines::new(file) {
            let Some(origin) = self.0.get(text) else {
                let msg = if text.starts_with(prefix) {
                    format!(
                        "`{text}` is not one of the templates with one of the location phrases \
                         (check both files of this catalogue)"
                    )
                } else {
                    format!("`{text}` does not start with the prefix `{prefix}`")
                };
                return Err(file.line_error(line, msg));
            };
            if let Some(first) = seen.insert(text, line) {
                return Err(file.line_error(line, format!("`{text}` repeats line {first}")));
            }
            out.push(*origin);
        }
        Ok(out)
    }
}

fn check_disjoint(
    train: &NamedText,
    train_origins: &[Origin],
    test: &NamedText,
    test_origins: &[Origin],
) -> Result<(), CatalogueError> {
    let test_lines: Vec<(usize, &str)> = Lines::new(test).collect();
    for (i, o) in test_origins.iter().enumerate() {
        if let Some(j) = train_origins.iter().position(|t| t == o) {
            let (line, text) = test_lines[i];
            let train_line = Lines::new(train).nth(j).map_or(0, |(l, _)| l);
            return Err(test.line_error(
                line,
                format!("`{text}` is also a training task ({} line {train_line})", train.name),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests;
