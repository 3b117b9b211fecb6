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
        let Some(BoundedLine { overflow, .. }) =
            read_bounded_line(&mut self.reader, &mut self.line)?
        else {
            return Ok(None);
        };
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

/// What [`read_bounded_line`] found.
struct BoundedLine {
    /// The line was longer than [`MAX_LINE`]; the buffer is empty.
    overflow: bool,
    /// The line ended with `\n` (not at the end of the input).
    ended: bool,
}

/// Read one line into `line` (cleared first, without its `\n`), keeping at most [`MAX_LINE`]
/// bytes: a longer line is read to its end and dropped. `None` at the end of the input.
fn read_bounded_line<R: BufRead>(
    reader: &mut R,
    line: &mut Vec<u8>,
) -> std::io::Result<Option<BoundedLine>> {
    line.clear();
    let mut overflow = false;
    let mut any = false;
    loop {
        let buffer = match reader.fill_buf() {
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
            if line.len() + part.len() > MAX_LINE {
                overflow = true;
                line.clear();
            } else {
                line.extend_from_slice(part);
            }
        }
        let used = end.unwrap_or(buffer.len());
        reader.consume(used);
        if end.is_some() {
            return Ok(Some(BoundedLine {
                overflow,
                ended: true,
            }));
        }
    }
    Ok(any.then_some(BoundedLine {
        overflow,
        ended: false,
    }))
}

/// A reader that passes its input on line by line, each line at most [`MAX_LINE`] bytes: a
/// longer line is passed on as an empty line (so line numbers stay right) and its number kept,
/// for the CSV readers, whose parser would otherwise buffer a line of any length. The memory
/// held is one line.
pub(crate) struct BoundedReader<R> {
    reader: R,
    line: Vec<u8>,
    sent: usize,
    line_no: u64,
    overlong: std::collections::VecDeque<u64>,
}

impl<R: BufRead> BoundedReader<R> {
    pub(crate) fn new(reader: R) -> Self {
        BoundedReader {
            reader,
            line: Vec::new(),
            sent: 0,
            line_no: 0,
            overlong: std::collections::VecDeque::new(),
        }
    }

    /// The number of the first overlong line before line `before` not yet taken, taken.
    pub(crate) fn take_overlong_before(&mut self, before: u64) -> Option<u64> {
        match self.overlong.front() {
            Some(&n) if n < before => self.overlong.pop_front(),
            _ => None,
        }
    }
}

impl<R: BufRead> std::io::Read for BoundedReader<R> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        if self.sent == self.line.len() {
            self.sent = 0;
            let Some(found) = read_bounded_line(&mut self.reader, &mut self.line)? else {
                self.line.clear();
                return Ok(0);
            };
            self.line_no += 1;
            if found.overflow {
                self.overlong.push_back(self.line_no);
            }
            if found.ended || found.overflow {
                self.line.push(b'\n');
            }
        }
        let n = out.len().min(self.line.len() - self.sent);
        out[..n].copy_from_slice(&self.line[self.sent..self.sent + n]);
        self.sent += n;
        Ok(n)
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

    /// The bounded reader passes short lines on unchanged and an endless one as an empty
    /// line, remembering its number.
    #[test]
    fn bounded_reader_empties_overlong_lines() {
        use std::io::Read;
        let mut data = b"a,b\r\n1,2\n".to_vec();
        data.extend(std::iter::repeat_n(b'x', MAX_LINE + 10));
        data.extend(b"\n3,4");
        for capacity in [1, 7, 4096, 1 << 20] {
            let reader = std::io::BufReader::with_capacity(capacity, data.as_slice());
            let mut bounded = BoundedReader::new(reader);
            let mut out = Vec::new();
            bounded.read_to_end(&mut out).unwrap();
            assert_eq!(out, b"a,b\r\n1,2\n\n3,4", "capacity {capacity}");
            assert_eq!(bounded.take_overlong_before(3), None);
            assert_eq!(bounded.take_overlong_before(4), Some(3));
            assert_eq!(bounded.take_overlong_before(9), None);
        }
    }
}
