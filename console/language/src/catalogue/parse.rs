//! Line-oriented parsing of the catalogue files. Blank lines and lines starting with `#` are
//! skipped everywhere; every error names the file and the 1-based line.

use std::path::Path;

use super::{CatalogueError, Location, Task};

/// A file's text with the name errors should use.
#[derive(Debug, Clone)]
pub(crate) struct NamedText {
    pub name: String,
    pub text: String,
}

impl NamedText {
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        Self { name: name.into(), text: text.into() }
    }

    pub fn read(path: &Path) -> Result<Self, CatalogueError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| CatalogueError::Read { path: path.display().to_string(), source })?;
        Ok(Self::new(path.display().to_string(), text))
    }

    pub fn line_error(&self, line: usize, msg: impl Into<String>) -> CatalogueError {
        CatalogueError::Line { file: self.name.clone(), line, msg: msg.into() }
    }
}

/// The meaningful lines of a file: `(line number, trimmed text)`.
pub(crate) struct Lines<'a> {
    inner: std::iter::Enumerate<std::str::Lines<'a>>,
}

impl<'a> Lines<'a> {
    pub fn new(file: &'a NamedText) -> Self {
        Self { inner: file.text.lines().enumerate() }
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = (usize, &'a str);

    fn next(&mut self) -> Option<Self::Item> {
        self.inner
            .by_ref()
            .map(|(i, l)| (i + 1, l.trim()))
            .find(|(_, l)| !l.is_empty() && !l.starts_with('#'))
    }
}

/// Templates: one per line, each with exactly one `{}`, no repeats.
pub(crate) fn templates(file: &NamedText) -> Result<Vec<String>, CatalogueError> {
    let mut out: Vec<String> = Vec::new();
    for (line, text) in Lines::new(file) {
        let holes = text.matches("{}").count();
        if holes != 1 {
            return Err(file.line_error(
                line,
                format!("template `{text}` has {holes} `{{}}` placeholders; it needs exactly one (where the location goes)"),
            ));
        }
        if let Some(first) = out.iter().position(|t| t == text) {
            return Err(file.line_error(
                line,
                format!("template `{text}` repeats one given earlier (template {})", first + 1),
            ));
        }
        out.push(text.to_string());
    }
    non_empty(file, out, "templates")
}

/// Locations: `phrase<TAB>north<TAB>east`, no repeated phrases.
pub(crate) fn locations(file: &NamedText) -> Result<Vec<Location>, CatalogueError> {
    let mut out: Vec<Location> = Vec::new();
    for (line, text) in Lines::new(file) {
        let (phrase, direction) = phrase_and_pair(file, line, text, "phrase<TAB>north<TAB>east")?;
        if out.iter().any(|l| l.phrase == phrase) {
            return Err(file.line_error(line, format!("location `{phrase}` is given twice")));
        }
        out.push(Location { phrase, direction });
    }
    non_empty(file, out, "locations")
}

/// Read a task file of `command<TAB>goal_north_m<TAB>goal_east_m` lines, e.g. to score your
/// own sentences with `murmur probe --tasks FILE`.
pub fn load_tsv(path: &Path) -> Result<Vec<Task>, CatalogueError> {
    let file = NamedText::read(path)?;
    let tasks = Lines::new(&file)
        .map(|(line, text)| {
            phrase_and_pair(&file, line, text, "command<TAB>goal_north_m<TAB>goal_east_m")
                .map(|(command, goal)| Task { command, goal })
        })
        .collect::<Result<Vec<_>, _>>()?;
    non_empty(&file, tasks, "tasks")
}

/// `text<TAB>a<TAB>b` with finite numbers.
fn phrase_and_pair(
    file: &NamedText,
    line: usize,
    text: &str,
    format: &str,
) -> Result<(String, [f64; 2]), CatalogueError> {
    let fields: Vec<&str> = text.split('\t').map(str::trim).collect();
    let [phrase, a, b] = fields.as_slice() else {
        return Err(file.line_error(
            line,
            format!(
                "expected `{format}` (3 tab-separated fields), found {} field(s)",
                fields.len()
            ),
        ));
    };
    if phrase.is_empty() {
        return Err(file.line_error(line, "the text field is empty"));
    }
    let num = |s: &str, what: &str| {
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| file.line_error(line, format!("{what} `{s}` is not a finite number")))
    };
    Ok((phrase.to_string(), [num(a, "north")?, num(b, "east")?]))
}

fn non_empty<T>(file: &NamedText, v: Vec<T>, what: &str) -> Result<Vec<T>, CatalogueError> {
    if v.is_empty() {
        Err(CatalogueError::File {
            file: file.name.clone(),
            msg: format!("no {what} (only blank or # lines)"),
        })
    } else {
        Ok(v)
    }
}
