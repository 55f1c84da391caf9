//! A sentence in the catalogue's own words before it is read: words the catalogue uses in one
//! sense only, said by operators in another, are put the catalogue's way. "right" that means
//! "exactly" or is a discourse word is left out ([`right`]); a motion that names two axes ("up
//! and to the left") becomes the corner's words ([`motion`]). No training sentence holds
//! either, so a fitted stage reads its catalogue as before. The sentence shown and logged is
//! the one typed.

use std::borrow::Cow;

pub mod motion;
pub mod right;

/// `sentence` in the catalogue's words; unchanged (and not copied) when nothing applies.
pub fn plain(sentence: &str) -> Cow<'_, str> {
    match right::plain(sentence) {
        Cow::Borrowed(s) => motion::plain(s),
        Cow::Owned(s) => Cow::Owned(motion::plain(&s).into_owned()),
    }
}

/// A token's letters, lowercased ("Right," -> "right").
fn bare(token: &str) -> String {
    token.trim_matches(|c: char| !c.is_alphanumeric()).to_lowercase()
}
