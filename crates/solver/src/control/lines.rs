//! Lines from a byte stream with a length cap: a line longer than [`MAX_LINE`] bytes is reported
//! as soon as it passes the cap and its remaining bytes are skipped up to the next newline, so a
//! client cannot make the reader hold more than one cap's worth of bytes.

use std::io::{self, Read};

/// The longest command line, bytes (newline excluded).
pub const MAX_LINE: usize = 4096;

/// What the reader found.
#[derive(Debug, PartialEq, Eq)]
pub enum Line {
    /// A complete line, without its newline (and `\r`); invalid UTF-8 is replaced.
    Text(String),
    /// A line passed [`MAX_LINE`] bytes; the rest of it, up to its newline, will be skipped.
    TooLong,
}

pub struct LineReader<R> {
    inner: R,
    chunk: Box<[u8; 4096]>,
    /// Unread bytes of `chunk`: `chunk[at..len]`.
    at: usize,
    len: usize,
    line: Vec<u8>,
    skipping: bool,
}

impl<R: Read> LineReader<R> {
    pub fn new(inner: R) -> Self {
        Self {
            inner,
            chunk: Box::new([0; 4096]),
            at: 0,
            len: 0,
            line: Vec::with_capacity(256),
            skipping: false,
        }
    }

    /// The next line, or `None` at the end of the stream (a last line without a newline is
    /// dropped: a client that disconnects mid-line sent no command).
    pub fn next_line(&mut self) -> io::Result<Option<Line>> {
        loop {
            if self.at == self.len {
                let n = match self.inner.read(&mut self.chunk[..]) {
                    Ok(n) => n,
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                    Err(e) => return Err(e),
                };
                if n == 0 {
                    return Ok(None);
                }
                self.at = 0;
                self.len = n;
            }
            let bytes = &self.chunk[self.at..self.len];
            let (seg, newline) = match bytes.iter().position(|&b| b == b'\n') {
                Some(k) => (&bytes[..k], true),
                None => (bytes, false),
            };
            self.at += seg.len() + newline as usize;
            if self.skipping {
                if newline {
                    self.skipping = false;
                }
                continue;
            }
            if self.line.len() + seg.len() > MAX_LINE {
                self.line.clear();
                self.skipping = !newline;
                return Ok(Some(Line::TooLong));
            }
            self.line.extend_from_slice(seg);
            if newline {
                if self.line.last() == Some(&b'\r') {
                    self.line.pop();
                }
                let text = String::from_utf8_lossy(&self.line).into_owned();
                self.line.clear();
                return Ok(Some(Line::Text(text)));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_split_capped_and_partial_tail_dropped() {
        let mut input = b"pause\r\nresume\n".to_vec();
        input.extend(std::iter::repeat_n(b'x', 3 * MAX_LINE));
        input.extend(b"\nstep\nhalf");
        let mut r = LineReader::new(&input[..]);
        assert_eq!(r.next_line().unwrap(), Some(Line::Text("pause".into())));
        assert_eq!(r.next_line().unwrap(), Some(Line::Text("resume".into())));
        assert_eq!(r.next_line().unwrap(), Some(Line::TooLong));
        assert_eq!(r.next_line().unwrap(), Some(Line::Text("step".into())));
        assert_eq!(r.next_line().unwrap(), None);
        assert!(r.line.capacity() <= 2 * MAX_LINE);
    }
}
