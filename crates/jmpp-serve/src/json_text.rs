//! JSON written by hand for the one hot document, `aircraft.json` (10,000 tracks with 10-step
//! predictions are about 800,000 numbers): numbers rounded to a fixed number of decimals are
//! written from integers, several times faster than shortest-round-trip formatting of the
//! `f64` (docs/BENCHMARKS.md has the figures). Strings go through serde_json's escaping.

/// A JSON document being written (bytes, all of them UTF-8: checked once at the end).
pub struct JsonText {
    out: Vec<u8>,
}

/// Powers of ten up to 10⁹.
const POW10: [u64; 10] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
    1_000_000_000,
];

/// "00" to "99".
const PAIRS: &[u8; 200] = b"\
0001020304050607080910111213141516171819\
2021222324252627282930313233343536373839\
4041424344454647484950515253545556575859\
6061626364656667686970717273747576777879\
8081828384858687888990919293949596979899";

impl JsonText {
    /// An empty document with room for `capacity` bytes.
    pub fn with_capacity(capacity: usize) -> Self {
        JsonText {
            out: Vec::with_capacity(capacity),
        }
    }

    /// The text written.
    pub fn finish(self) -> String {
        String::from_utf8(self.out).expect("only UTF-8 text is written")
    }

    /// Append another document's text.
    pub fn append(&mut self, other: &JsonText) {
        self.out.extend_from_slice(&other.out);
    }

    /// Bytes written.
    pub fn len(&self) -> usize {
        self.out.len()
    }

    /// Whether nothing was written.
    pub fn is_empty(&self) -> bool {
        self.out.is_empty()
    }

    /// Raw text (punctuation, keys known to need no escaping).
    pub fn raw(&mut self, s: &str) {
        self.out.extend_from_slice(s.as_bytes());
    }

    /// A JSON string.
    pub fn string(&mut self, s: &str) {
        if s.bytes()
            .all(|b| b >= 0x20 && b != b'"' && b != b'\\' && b < 0x7f)
        {
            self.out.push(b'"');
            self.out.extend_from_slice(s.as_bytes());
            self.out.push(b'"');
        } else {
            serde_json::to_writer(&mut self.out, s).expect("a string serialises");
        }
    }

    /// An unsigned integer.
    pub fn unsigned(&mut self, n: u64) {
        self.digits(n, 0);
    }

    /// `n` in decimal, zero-padded to `width` digits (at most 20).
    fn digits(&mut self, mut n: u64, width: usize) {
        let mut buffer = [b'0'; 20];
        let mut i = buffer.len();
        // Two digits at a time.
        while n >= 100 {
            let pair = (n % 100) as usize * 2;
            n /= 100;
            i -= 2;
            buffer[i..i + 2].copy_from_slice(&PAIRS[pair..pair + 2]);
        }
        if n >= 10 {
            let pair = n as usize * 2;
            i -= 2;
            buffer[i..i + 2].copy_from_slice(&PAIRS[pair..pair + 2]);
        } else {
            i -= 1;
            buffer[i] = b'0' + n as u8;
        }
        let start = i.min(buffer.len() - width.min(20));
        self.out.extend_from_slice(&buffer[start..]);
    }

    /// `x` rounded to `decimals` (at most 9) places, half away from zero, trailing zeros
    /// dropped but one kept ("52.306124", "90.0"); `null` when not finite. Values too large
    /// for the integer form are written in full.
    pub fn fixed(&mut self, x: f64, decimals: usize) {
        if !x.is_finite() {
            self.raw("null");
            return;
        }
        let decimals = decimals.min(9);
        let scale = POW10[decimals];
        let v = x * scale as f64;
        if v.abs() >= 9.0e15 {
            self.raw(&format!("{x:?}"));
            return;
        }
        // Round half away from zero, as `f64::round`, without the libm call.
        let n = if v >= 0.0 {
            (v + 0.5) as i64
        } else {
            -((0.5 - v) as i64)
        };
        if n < 0 {
            self.out.push(b'-');
        }
        let n = n.unsigned_abs();
        // Constant divisors for the decimals the documents use (a multiply, not a divide).
        let (whole, mut fraction) = match decimals {
            0 => (n, 0),
            1 => (n / 10, n % 10),
            3 => (n / 1_000, n % 1_000),
            6 => (n / 1_000_000, n % 1_000_000),
            _ => (n / scale, n % scale),
        };
        self.digits(whole, 0);
        self.out.push(b'.');
        if fraction == 0 {
            self.out.push(b'0');
            return;
        }
        let mut digits = decimals;
        while fraction % 10 == 0 {
            fraction /= 10;
            digits -= 1;
        }
        self.digits(fraction, digits);
    }

    /// `Some(x)` as [`JsonText::fixed`], `None` as `null`.
    pub fn fixed_or_null(&mut self, x: Option<f64>, decimals: usize) {
        match x {
            Some(x) => self.fixed(x, decimals),
            None => self.raw("null"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixed(x: f64, d: usize) -> String {
        let mut j = JsonText::with_capacity(16);
        j.fixed(x, d);
        j.finish()
    }

    /// The text parses back to the value rounded to the decimals, for values of every sign
    /// and size the document carries.
    #[test]
    fn fixed_decimals_read_back_as_the_rounded_value() {
        assert_eq!(fixed(52.3061244, 6), "52.306124");
        assert_eq!(fixed(90.0, 1), "90.0");
        assert_eq!(fixed(-0.04, 1), "0.0");
        assert_eq!(fixed(-0.06, 1), "-0.1");
        assert_eq!(fixed(0.000105, 6), "0.000105");
        assert_eq!(fixed(3281.0, 0), "3281.0");
        assert_eq!(fixed(f64::NAN, 3), "null");
        assert_eq!(fixed(1e300, 1), "1e300");
        let mut rng = 12345u64;
        for _ in 0..10_000 {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let x = ((rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2e5;
            for d in [0, 1, 3, 6] {
                let text = fixed(x, d);
                let back: f64 = serde_json::from_str(&text).unwrap();
                let p = 10f64.powi(d as i32);
                assert!(
                    (back - (x * p).round() / p).abs() <= 1e-9 * x.abs().max(1.0),
                    "{x} {d} {text}"
                );
            }
        }
    }

    /// Strings are escaped as serde_json escapes them.
    #[test]
    fn strings_are_escaped() {
        let mut j = JsonText::with_capacity(16);
        j.string("a\"b\\c\nd é");
        assert_eq!(j.finish(), serde_json::to_string("a\"b\\c\nd é").unwrap());
    }
}
