//! Scene errors that name the file, the field and the line.

use std::fmt;
use std::path::{Path, PathBuf};

/// A problem with a scene file: where it is and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// The scene file (or `<string>` for scenes parsed from memory).
    pub file: PathBuf,
    /// 1-based line of the offending field, when it can be located.
    pub line: Option<usize>,
    /// Dotted path of the field, e.g. `block[1].max` (empty when the whole file is at fault).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if self.field.is_empty() {
            write!(f, ": {}", self.message)
        } else {
            write!(f, ": field `{}`: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for SceneError {}

/// Finds the line of a dotted field path (`block[1].max`) in a scene's text.
pub struct Locator<'a> {
    file: &'a Path,
    text: &'a str,
    doc: Option<toml_edit::ImDocument<&'a str>>,
}

impl<'a> Locator<'a> {
    pub fn new(file: &'a Path, text: &'a str) -> Self {
        Self {
            file,
            text,
            doc: toml_edit::ImDocument::parse(text).ok(),
        }
    }

    /// 1-based line of byte offset `at`.
    pub fn line_of_offset(&self, at: usize) -> usize {
        self.text.as_bytes()[..at.min(self.text.len())]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }

    /// Line of the deepest part of `path` present in the file.
    pub fn line_of(&self, path: &str) -> Option<usize> {
        let doc = self.doc.as_ref()?;
        let mut item = doc.as_item();
        let mut span = None;
        for seg in path.split('.').filter(|s| !s.is_empty()) {
            let (key, indices) = match seg.find('[') {
                Some(b) => (&seg[..b], &seg[b..]),
                None => (seg, ""),
            };
            let table_key_span = item
                .as_table_like()
                .and_then(|t| t.get_key_value(key))
                .and_then(|(k, _)| k.span());
            match item.get(key) {
                Some(next) => {
                    item = next;
                    span = next.span().or(table_key_span).or(span);
                }
                None => break,
            }
            for idx in indices.split(['[', ']']).filter(|s| !s.is_empty()) {
                let Ok(i) = idx.parse::<usize>() else { break };
                match item.get(i) {
                    Some(next) => {
                        item = next;
                        span = next.span().or(span);
                    }
                    None => break,
                }
            }
        }
        span.map(|s| self.line_of_offset(s.start))
    }

    /// An error at `field`, located in the file.
    pub fn error(&self, field: &str, message: impl Into<String>) -> SceneError {
        SceneError {
            file: self.file.to_path_buf(),
            line: self.line_of(field),
            field: field.to_string(),
            message: message.into(),
        }
    }

    /// The dotted path of the table whose header is the last one before byte offset `at`
    /// (`block[1]` for the second `[[block]]`), or `None` at the top level.
    fn table_before(&self, at: usize) -> Option<String> {
        let before = &self.text[..at.min(self.text.len())];
        let is_header = |l: &&str| {
            l.starts_with('[')
                && l.split(']').next().is_some_and(|n| {
                    let n = n.trim_start_matches('[').trim();
                    !n.is_empty()
                        && n.chars()
                            .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
                })
        };
        let header = before.lines().map(str::trim).rfind(is_header)?;
        let array = header.starts_with("[[");
        let name = header
            .split(']')
            .next()
            .unwrap_or("")
            .trim_start_matches('[')
            .trim()
            .to_string();
        if !array {
            return Some(name);
        }
        let index = before
            .lines()
            .map(str::trim)
            .filter(is_header)
            .filter(|l| l.starts_with("[["))
            .filter(|l| {
                l.trim_start_matches('[')
                    .split(']')
                    .next()
                    .is_some_and(|n| n.trim() == name)
            })
            .count();
        Some(format!("{name}[{}]", index.saturating_sub(1)))
    }

    /// Convert a deserialisation error from `toml`, which carries a byte span.
    pub fn from_toml(&self, e: &toml::de::Error) -> SceneError {
        let line = e.span().map(|s| self.line_of_offset(s.start));
        let field = e
            .span()
            .map(|s| {
                // The text of the offending line names the field for the reader.
                let start = self.text[..s.start.min(self.text.len())]
                    .rfind('\n')
                    .map_or(0, |p| p + 1);
                let end = self.text[start..]
                    .find('\n')
                    .map_or(self.text.len(), |p| start + p);
                let line_text = self.text[start..end].trim();
                let key = line_text
                    .split('=')
                    .next()
                    .unwrap_or("")
                    .trim()
                    .trim_matches(|c| c == '[' || c == ']');
                // A key inside a table is named with its table: `mac.poisson`, `block[1].box`.
                match (line_text.starts_with('['), self.table_before(start)) {
                    (false, Some(table)) if !key.is_empty() => format!("{table}.{key}"),
                    _ => key.to_string(),
                }
            })
            .unwrap_or_default();
        SceneError {
            file: self.file.to_path_buf(),
            line,
            field,
            message: e.message().trim().to_string(),
        }
    }
}
