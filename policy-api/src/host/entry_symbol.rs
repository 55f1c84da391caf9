//! Whether a library's entry symbol is code, read from its symbol table before anything is
//! called: a library that exports the name as data would be "called" into memory that holds
//! no instructions, and the host would crash instead of refusing it.

use std::path::Path;

use object::{Object, ObjectSymbol, SymbolKind};

use super::LoadError;
use crate::abi::ENTRY_SYMBOL;

/// The entry's name without the C string's NUL.
fn entry_name() -> &'static [u8] {
    ENTRY_SYMBOL.strip_suffix(b"\0").unwrap_or(ENTRY_SYMBOL)
}

/// `Ok` when the library at `path` exports the entry as a function.
pub(crate) fn check_entry_is_code(path: &Path) -> Result<(), LoadError> {
    let unreadable = |reason: String| LoadError::NotALibrary { path: path.to_path_buf(), reason };
    let bytes = std::fs::read(path).map_err(|e| unreadable(format!("cannot read it: {e}")))?;
    let file = object::File::parse(&*bytes)
        .map_err(|e| unreadable(format!("cannot read its symbol table: {e}")))?;
    entry_kind(&file).map_or(Err(LoadError::NoEntry { path: path.to_path_buf() }), |kind| {
        if kind == SymbolKind::Text {
            Ok(())
        } else {
            Err(LoadError::EntryNotCode { path: path.to_path_buf(), kind: format!("{kind:?}") })
        }
    })
}

/// The kind of the defined symbol named like the entry (Mach-O prefixes an underscore).
fn entry_kind(file: &object::File<'_>) -> Option<SymbolKind> {
    let name = entry_name();
    let named = |s: &object::Symbol<'_, '_>| {
        s.is_definition()
            && s.name_bytes().is_ok_and(|n| n == name || n.strip_prefix(b"_") == Some(name))
    };
    file.dynamic_symbols().find(named).or_else(|| file.symbols().find(named)).map(|s| s.kind())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_entry_name_has_no_nul() {
        assert_eq!(entry_name(), b"murmur_plugin_entry");
    }

    #[test]
    fn a_file_that_is_no_object_is_refused_with_the_reason() {
        let dir = std::env::temp_dir().join(format!("murmur-entry-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("libnotes.so");
        std::fs::write(&path, "just text").unwrap();
        let e = check_entry_is_code(&path).unwrap_err().to_string();
        assert!(e.contains("cannot read its symbol table"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
