//! Lines of a text file read as bytes, each at most [`MAX_LINE`] bytes: the file readers' form
//! of what `crate::stream` does for live streams. An endless line takes no more memory than
//! the bound and is one [`Problem::LineTooLong`]; a line that is not UTF-8 is one
//! [`Problem::NotUtf8`]; both are bad rows the caller rejects or counts (`--skip-bad`), and
//! the lines after them are read as usual.

use crate::error::Problem;
use std::io::BufRead;

/// The longest text line kept (bytes).
pub const MAX_LINE: usize = 64 * 1024;

/// At most 100 bytes of `text`, on a character boundary, with an ellipsis when cut.
pub fn quote(text: &str) -> String {
    if text.len() <= 100 {
        return text.to_string();
    }
    let mut end = 100;
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    format!("{}…", &text[..end])
}

/// A reader's lines, numbered from 1.
pub(crate) struct ByteLines<R> {
    reader: R,
    line: Vec<u8>,
    line_no: u64,
}

/// One line: its text (without the line end, not trimmed), or why it has none.
pub(crate) type Line<'a> = Result<&'a str, (Problem, String)>;

impl<R: BufRead> ByteLines<R> {
    pub(crate) fn new(reader: R) -> Self {
        ByteLines {
            reader,
            line: Vec::new(),
            line_no: 0,
        }
    }

    /// The next line and its number; `None` at the end of the input.
    pub(crate) fn next_line(&mut self) -> std::io::Result<Option<(u64, Line<'_>)>> {
        self.line.clear();
        let mut overflow = false;
        let mut any = false;
        loop {
            let buffer = match self.reader.fill_buf() {
                Ok(b) => b,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            };
            if buffer.is_empty() {
                break;
            }
            any = true;
            let (part, end) = match buffer.iter().position(|&b| b == b'\n') {
                Some(i) => (&buffer[..i], Some(i + 1)),
                None => (buffer, None),
            };
            if !overflow {
                if self.line.len() + part.len() > MAX_LINE {
                    overflow = true;
                    self.line.clear();
                } else {
                    self.line.extend_from_slice(part);
                }
            }
            let used = end.unwrap_or(buffer.len());
            self.reader.consume(used);
            if end.is_some() {
                break;
            }
        }
        if !any {
            return Ok(None);
        }
        self.line_no += 1;
        if overflow {
            return Ok(Some((
                self.line_no,
                Err((
                    Problem::LineTooLong,
                    format!("a line longer than {MAX_LINE} bytes"),
                )),
            )));
        }
        if self.line.last() == Some(&b'\r') {
            self.line.pop();
        }
        let line = match std::str::from_utf8(&self.line) {
            Ok(text) => Ok(text),
            Err(e) => Err((
                Problem::NotUtf8,
                format!("byte {} of the line is not UTF-8", e.valid_up_to() + 1),
            )),
        };
        Ok(Some((self.line_no, line)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lines split at every chunking of the input give the same lines; an endless line and
    /// invalid UTF-8 are one bad line each, and the lines after them are read.
    #[test]
    fn bounded_lines_with_bad_ones_between() {
        let mut data = b"first\r\nsecond\n".to_vec();
        data.extend(std::iter::repeat_n(b'x', MAX_LINE + 10));
        data.extend(b"\nbad \xff byte\nlast");
        for capacity in [1, 7, 4096, 1 << 20] {
            let reader = std::io::BufReader::with_capacity(capacity, data.as_slice());
            let mut lines = ByteLines::new(reader);
            let mut got = Vec::new();
            while let Some((n, line)) = lines.next_line().unwrap() {
                got.push((n, line.map(str::to_string).map_err(|e| e.0)));
            }
            assert_eq!(
                got,
                vec![
                    (1, Ok("first".to_string())),
                    (2, Ok("second".to_string())),
                    (3, Err(Problem::LineTooLong)),
                    (4, Err(Problem::NotUtf8)),
                    (5, Ok("last".to_string())),
                ],
                "capacity {capacity}"
            );
        }
    }
}
