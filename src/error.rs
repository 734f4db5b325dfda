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

impl Place {
    /// The same place with its `at` cut to a printable length.
    pub fn shortened(mut self) -> Self {
        self.at = shorten(&self.at, 200);
        self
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
        action: String,
        #[source]
        source: std::io::Error,
    },
    /// A signal (Ctrl-C, SIGTERM, SIGHUP) asked mien to stop; nothing was
    /// written and the previous output is intact.
    #[error("stopped by {} before the end; nothing was written", signal_name(*.signal))]
    Cancelled { signal: i32 },
    /// An encoder refused the frames (not a file-system error).
    #[error("{}: {what}: {source}", .file.display())]
    Encode {
        file: PathBuf,
        what: &'static str,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// mien itself is broken: an embedded model did not load or run.
    #[error("internal error: {0}; this build of mien is broken, please report it")]
    Internal(String),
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
        format!("\n  hint: {}", shorten(hint, MAX_MESSAGE))
    }
}

/// The usual name of a signal number.
pub fn signal_name(signal: i32) -> String {
    match signal {
        0 => "the caller".into(),
        1 => "SIGHUP".into(),
        2 => "Ctrl-C (SIGINT)".into(),
        15 => "SIGTERM".into(),
        n => format!("signal {n}"),
    }
}

/// Longest message part printed whole (a hint listing every FAP name fits).
const MAX_MESSAGE: usize = 2000;
/// Longest user-written name quoted in a message.
pub const MAX_QUOTE: usize = 60;

/// `text` cut to `max` characters, with "…" where it was cut.
pub fn shorten(text: &str, max: usize) -> String {
    match text.char_indices().nth(max) {
        None => text.to_string(),
        Some((cut, _)) => format!("{}…", &text[..cut]),
    }
}

/// A number for a message, short: as written up to six significant digits,
/// in scientific form (`1e308`, `2.5e-7`) when it is huge or tiny, so a
/// `1e308` in a file is not printed as 309 digits.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    if a != 0.0 && !(1e-4..1e9).contains(&a) {
        let s = format!("{x:.5e}");
        let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        return format!("{mantissa}e{exp}");
    }
    let digits = if a == 0.0 {
        0
    } else {
        (5 - a.log10().floor() as i32).clamp(0, 9) as usize
    };
    let s = format!("{x:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A user-written name or value for a message: Debug-quoted and cut to
/// [`MAX_QUOTE`] characters, so a 20 MB name does not become 20 MB of stderr.
pub fn quote(text: &str) -> String {
    match text.char_indices().nth(MAX_QUOTE) {
        None => format!("{text:?}"),
        Some((cut, _)) => format!("{:?}… ({} characters)", &text[..cut], text.chars().count()),
    }
}

impl Error {
    /// A bad-input error at `place`.
    pub fn bad(place: Place, what: impl Into<String>, hint: impl Into<String>) -> Self {
        Error::BadInput {
            place: place.shortened(),
            what: shorten(&what.into(), MAX_MESSAGE),
            hint: hint.into(),
        }
    }

    /// [`Error::bad`] at `at` in `file`: a key, a line, a point — or "" for
    /// the whole file. The one shape of bad-input error the readers use.
    pub fn bad_at(
        file: impl AsRef<Path>,
        at: impl Into<String>,
        what: impl Into<String>,
        hint: impl Into<String>,
    ) -> Self {
        Error::bad(Place::new(file, at), what, hint)
    }

    /// An unknown name at `place`: "unknown {what} "name"", with the closest
    /// known name as the hint ("did you mean"), or the list of known ones.
    /// The one place such errors are made.
    pub fn unknown<'a>(place: Place, what: &str, name: &str, known: impl IntoIterator<Item = &'a str>) -> Self {
        let known: Vec<&str> = known.into_iter().collect();
        Error::bad(place, format!("unknown {what} {}", quote(name)), suggest(name, &known))
    }

    /// A limit error: `what` exceeds `limit`; raise it with `flag`.
    pub fn limit(place: Place, what: impl Into<String>, limit: impl Into<String>, flag: &str) -> Self {
        Error::Limit {
            place: place.shortened(),
            what: what.into(),
            limit: limit.into(),
            hint: if flag.is_empty() {
                String::new()
            } else {
                format!("raise it with {flag} if you mean it")
            },
        }
    }

    pub fn io(file: impl AsRef<Path>, action: impl Into<String>, source: std::io::Error) -> Self {
        Error::Io {
            file: file.as_ref().to_path_buf(),
            action: action.into(),
            source,
        }
    }

    /// A write error, naming the file; a full disk or a file-size limit
    /// (`ulimit -f`) says so.
    pub fn write(file: impl AsRef<Path>, source: std::io::Error) -> Self {
        use std::io::ErrorKind as K;
        let action = match source.kind() {
            K::StorageFull | K::QuotaExceeded => "cannot write the output: the disk is full",
            K::FileTooLarge => {
                "cannot write the output: the file is too large (a file-size limit such as `ulimit -f`, or the disk is full)"
            }
            _ => "cannot write the output",
        };
        Error::io(file, action, source)
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// `x` as an `f32`, if it is finite and within `f32`'s range (1e39 and
/// 1e308 are refused at `place`, as NaN is).
pub fn finite_f32(x: f64, place: Place, hint: &str) -> Result<f32> {
    if x.is_finite() && x.abs() <= f64::from(f32::MAX) {
        Ok(x as f32)
    } else {
        Err(Error::bad(
            place,
            format!("{} is not a finite number within ±3.4e38", num(x)),
            hint,
        ))
    }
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

/// A hint that names the closest known name ("did you mean"), or lists them
/// all; used by [`Error::unknown`].
pub fn suggest(name: &str, known: &[&str]) -> String {
    if name.chars().count() > MAX_QUOTE {
        return format!("known: {}", known.join(", "));
    }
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

#[cfg(test)]
mod num_tests {
    use super::num;

    #[test]
    fn numbers_in_messages_are_short() {
        for (x, want) in [
            (25.0, "25"),
            (0.5, "0.5"),
            (1.6, "1.6"),
            (1.0 / 3.0, "0.333333"),
            (123456.789, "123457"),
            (1e308, "1e308"),
            (2.5e301, "2.5e301"),
            (-1e39, "-1e39"),
            (2.5e-7, "2.5e-7"),
            (0.0, "0"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(num(x), want, "{x}");
        }
    }
}
