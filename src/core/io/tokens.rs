//! Whitespace-separated words of the ASCII formats (STL, PLY bodies), with the line each is on, and the
//! one-line form of a bad word for error messages; shared so that every parser reports alike.

use super::FormatError;

/// A whitespace-separated word of the text with the line it is on.
pub(super) struct Token<'a> {
    /// The word.
    pub text: &'a [u8],
    /// Its line (1-based).
    pub line: usize,
}

/// Splits text into whitespace-separated words, counting lines.
pub(super) struct Tokens<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Tokens<'a> {
    /// The words of `bytes`, the first line being line 1.
    pub fn new(bytes: &'a [u8]) -> Self {
        Self::at_line(bytes, 1)
    }

    /// The words of `bytes`, which start on line `line` of the file (a body after a header).
    pub fn at_line(bytes: &'a [u8], line: usize) -> Self {
        Self { bytes, pos: 0, line }
    }

    /// Skips whitespace; returns the next word, or `None` at the end.
    pub fn next_token(&mut self) -> Option<Token<'a>> {
        while let Some(&b) = self.bytes.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        if self.pos >= self.bytes.len() {
            return None;
        }
        let start = self.pos;
        while self.bytes.get(self.pos).is_some_and(|b| !b.is_ascii_whitespace()) {
            self.pos += 1;
        }
        Some(Token { text: &self.bytes[start..self.pos], line: self.line })
    }

    /// Skips the words left on the current line (the name after `solid` / `endsolid`), stopping early at
    /// a keyword of `stop` so a file written on one line still parses.
    pub fn skip_name(&mut self, stop: &[&[u8]]) {
        let line = self.line;
        loop {
            let before = (self.pos, self.line);
            match self.next_token() {
                Some(t) if t.line == line && !stop.iter().any(|k| t.text.eq_ignore_ascii_case(k)) => {}
                Some(_) => {
                    (self.pos, self.line) = before;
                    return;
                }
                None => return,
            }
        }
    }

    /// The next word, which must be the keyword `want` (any case).
    pub fn expect(&mut self, want: &str, context: &str) -> Result<(), FormatError> {
        match self.next_token() {
            Some(t) if t.text.eq_ignore_ascii_case(want.as_bytes()) => Ok(()),
            Some(t) => Err(FormatError::Malformed(format!(
                "line {}: expected '{want}' {context}, found '{}'",
                t.line,
                shown(t.text)
            ))),
            None => Err(FormatError::Malformed(format!(
                "the file ends {context}, where '{want}' was expected (truncated?)"
            ))),
        }
    }

    /// The next word as a number.
    pub fn number(&mut self, what: &str, context: &str) -> Result<f64, FormatError> {
        match self.next_token() {
            Some(t) => std::str::from_utf8(t.text).ok().and_then(|s| s.parse::<f64>().ok()).ok_or_else(|| {
                FormatError::Malformed(format!(
                    "line {}: {what} {context} is not a number: '{}'",
                    t.line,
                    shown(t.text)
                ))
            }),
            None => Err(FormatError::Malformed(format!("the file ends inside {context} (truncated?)"))),
        }
    }
}

/// A word as it may appear in a one-line message: lossy UTF-8, control characters escaped, at most 40 characters.
pub(super) fn shown(text: &[u8]) -> String {
    let s: String = String::from_utf8_lossy(text).chars().flat_map(char::escape_default).collect();
    if s.chars().count() > 40 {
        format!("{}...", s.chars().take(40).collect::<String>())
    } else {
        s
    }
}
