//! The one error type of the library, grouped by who is at fault.
//!
//! Every variant names the input (a file, or the command-line option) and the
//! place in it (line, key, point ID), says what is wrong and, where it can, what
//! to do about it. `main.rs` prints it once; nothing in the library panics on bad
//! input.

use std::path::{Path, PathBuf};

/// Where in an input a problem sits: a file (or an option) and a place inside it.
#[derive(Debug, Clone, PartialEq)]
pub struct Place {
    /// The file, or a pseudo-name such as `--set` for command-line values.
    pub file: PathBuf,
    /// Line and column, a key, a point ID… empty when the whole file is meant.
    pub at: String,
}

impl Place {
    pub fn new(file: impl AsRef<Path>, at: impl Into<String>) -> Self {
        Place {
            file: file.as_ref().to_path_buf(),
            at: at.into(),
        }
    }
}

impl std::fmt::Display for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.at.is_empty() {
            write!(f, "{}", self.file.display())
        } else {
            write!(f, "{}: {}", self.file.display(), self.at)
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The input is readable but wrong: the user can fix it.
    #[error("{place}: {what}{}", hint_suffix(.hint))]
    BadInput { place: Place, what: String, hint: String },
    /// The input asks for something mien does not do.
    #[error("{place}: unsupported: {what}{}", hint_suffix(.hint))]
    Unsupported { place: Place, what: String, hint: String },
    /// A resource limit was reached (image size, frame count …).
    #[error("{place}: {what} exceeds the limit of {limit}{}", hint_suffix(.hint))]
    Limit {
        place: Place,
        what: String,
        limit: String,
        hint: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {action}: {source}", .file.display())]
    Io {
        file: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// An image could not be decoded or encoded.
    #[error("{}: {action}: {source}", .file.display())]
    Image {
        file: PathBuf,
        action: &'static str,
        #[source]
        source: image::ImageError,
    },
}

fn hint_suffix(hint: &str) -> String {
    if hint.is_empty() {
        String::new()
    } else {
        format!("\n  hint: {hint}")
    }
}

impl Error {
    /// A bad-input error at `place`.
    pub fn bad(place: Place, what: impl Into<String>, hint: impl Into<String>) -> Self {
        Error::BadInput {
            place,
            what: what.into(),
            hint: hint.into(),
        }
    }

    pub fn io(file: impl AsRef<Path>, action: &'static str, source: std::io::Error) -> Self {
        Error::Io {
            file: file.as_ref().to_path_buf(),
            action,
            source,
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Parses TOML into `T`; a syntax or schema error names the file, line and
/// column.
pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, file: &Path) -> Result<T> {
    toml::from_str(text).map_err(|e| {
        let at = match e.span() {
            Some(span) => {
                // Byte positions: count bytes, so a span inside a multi-byte
                // character cannot panic.
                let before = &text.as_bytes()[..span.start.min(text.len())];
                let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
                let col = before.len() - before.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1) + 1;
                format!("line {line}, column {col}")
            }
            None => String::new(),
        };
        Error::bad(Place::new(file, at), e.message().trim_end().to_string(), "")
    })
}

/// Parses JSON into `T`; an error names the file, line and column.
pub fn parse_json<T: serde::de::DeserializeOwned>(text: &str, file: &Path) -> Result<T> {
    serde_json::from_str(text).map_err(|e| {
        let what = e.to_string();
        // serde_json appends " at line L column C"; the place says it already.
        let what = what.split(" at line ").next().unwrap_or(&what).to_string();
        Error::bad(
            Place::new(file, format!("line {}, column {}", e.line(), e.column())),
            what,
            "",
        )
    })
}

/// The known name closest to `name` (edit distance), for "did you mean" hints.
pub fn closest<'a>(name: &str, known: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    known
        .into_iter()
        .map(|k| (edit_distance(name, k), k))
        .filter(|(d, k)| *d <= (k.len().max(name.len()) / 2).max(2) && *d < name.chars().count())
        .min_by_key(|(d, _)| *d)
        .map(|(_, k)| k)
}

/// Levenshtein distance over chars.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let up = row[j + 1];
            row[j + 1] = (diag + usize::from(ca != *cb)).min(row[j] + 1).min(up + 1);
            diag = up;
        }
    }
    row[b.len()]
}

/// A hint that names the closest known name, or lists them all.
pub fn unknown_name_hint(name: &str, known: &[&str]) -> String {
    match closest(name, known.iter().copied()) {
        Some(c) if known.len() > 16 => format!("did you mean `{c}`? (`mien profiles` lists all {})", known.len()),
        Some(c) => format!("did you mean `{c}`? known: {}", known.join(", ")),
        None => format!("known: {}", known.join(", ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_finds_typos_and_rejects_strangers() {
        let known = ["smile", "sadness", "surprise"];
        assert_eq!(closest("simle", known), Some("smile"));
        assert_eq!(closest("suprise", known), Some("surprise"));
        assert_eq!(closest("xylophone", known), None);
        // A one-letter name is never "close" to another letter.
        assert_eq!(closest("Q", ["A", "B"]), None);
    }
}
