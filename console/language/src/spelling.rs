//! Spelling helpers shared by the readers that match words by hand (site place names,
//! relation words): a sentence's words, and the edit distance a typing slip is measured by.

/// The sentence's words, lowercased, without possessives ("battery's" -> "battery").
pub(crate) fn words(s: &str) -> Vec<String> {
    s.split(|c: char| !(c.is_alphanumeric() || c == '\'' || c == '\u{2019}'))
        .map(|w| w.trim_matches(|c| c == '\'' || c == '\u{2019}').to_lowercase())
        .map(|w| {
            w.strip_suffix("'s")
                .or_else(|| w.strip_suffix("\u{2019}s"))
                .map_or(w.clone(), str::to_string)
        })
        .filter(|w| !w.is_empty())
        .collect()
}

/// Optimal string alignment distance (Levenshtein with adjacent transpositions).
pub(crate) fn edits(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let mut d = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (d[i - 1][j] + 1).min(d[i][j - 1] + 1).min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = v;
        }
    }
    d[a.len()][b.len()]
}

/// Whether `typed` is `word` or `word` with one slip (a letter added, dropped, changed or two
/// swapped), the slip forgiven only in words of five letters or more.
pub(crate) fn is_or_slip_of(typed: &str, word: &str) -> bool {
    typed == word || (typed.len().min(word.len()) >= 5 && edits(typed, word) <= 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slips_are_one_edit_in_long_words() {
        assert_eq!(edits("chrager", "charger"), 1);
        assert_eq!(edits("kitten", "sitting"), 3);
        assert!(is_or_slip_of("oposite", "opposite"));
        assert!(!is_or_slip_of("rack", "track"), "short words are exact");
        assert!(!is_or_slip_of("opposed", "opposite"));
        assert_eq!(words("Battery's low, robot’s bay"), vec!["battery", "low", "robot", "bay"]);
    }
}
