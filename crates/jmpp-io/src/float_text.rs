//! Numbers as CSV text, fast and byte for byte what Rust's `Display` writes: an `f64` in its
//! shortest round-trip digits without an exponent (`1e-7` is `0.0000001`, `1.0` is `1`), so
//! that a file read back gives the same `f64` bit for bit.
//!
//! The digits come from `zmij` (Schubfach, Giulietti 2020, with the xjb refinements), laid out
//! here as `Display` lays out the shortest digits that `core` finds with Grisu and Dragon4.
//! Both are the shortest digits that round-trip, the nearest to the value among them; they
//! differ only in how an exact tie between two nearest candidates is broken, which this module
//! leaves to `core` ([`write_f64`]). The tests check the two agree on millions of values.
//! A `jmpp track` run spent 55 % of its time formatting numbers through `write!`; here a
//! number costs about a sixth (docs/BENCHMARKS.md).

use std::io::{self, Write};

/// Zeros to pad with (an `f64` has at most 324 of them before or after its digits).
const ZEROS: [u8; 330] = [b'0'; 330];

/// Whether two shortest decimal candidates can be equally near `v` (finite). A tie needs
/// `v`'s exact decimal expansion to end one digit past the shortest candidate's 17 at most, so
/// in at most 18 significant digits. With `v = m · 2^−f`, `m` odd, those digits are the
/// digits of `m · 5^f`, at least `0.699 f + 1` of them: at most 18 only when `f ≤ 25`.
/// An integer (`f ≤ 0`) below 2^53 is its own shortest candidate.
#[inline]
fn may_tie(v: f64) -> bool {
    let bits = v.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1u64 << 52) - 1);
    let (mantissa, exponent) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1u64 << 52), biased - 1075)
    };
    if mantissa == 0 {
        return false;
    }
    let fractional_bits = -(exponent + mantissa.trailing_zeros() as i32);
    if fractional_bits <= 0 {
        v.abs() >= 9_007_199_254_740_992.0
    } else {
        fractional_bits <= 25
    }
}

/// Write `v` as `format!("{v}")` does.
#[inline]
pub fn write_f64(w: &mut impl Write, v: f64) -> io::Result<()> {
    if !v.is_finite() {
        return w.write_all(if v.is_nan() {
            b"NaN"
        } else if v > 0.0 {
            b"inf"
        } else {
            b"-inf"
        });
    }
    // Where two shortest candidates are equally near, the tie may be broken otherwise than
    // `core` breaks it; such values take `core`'s path.
    if may_tie(v) {
        return write!(w, "{v}");
    }
    let mut buffer = zmij::Buffer::new();
    let text = buffer.format_finite(v).as_bytes();
    // Without an exponent zmij writes what `Display` writes, but for the `.0` of an integer.
    // It writes one only outside [1e-5, 1e16), so well inside that there is nothing to look
    // for (looking cost a third of the time: the bytes were just stored one by one).
    if (1e-4..1e15).contains(&v.abs()) || !text.contains(&b'e') {
        return w.write_all(text.strip_suffix(b".0").unwrap_or(text));
    }
    // With one (large and small magnitudes): `-`, then `d[.ddd]e±x` with `d` not 0. Read off
    // the significant digits; the decimal point falls after the first, moved by the exponent.
    let (negative, text) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    let e = text
        .iter()
        .position(|&b| b == b'e')
        .expect("zmij writes an exponent outside [1e-5, 1e16)");
    let mut digits = [0u8; 24];
    let mut n = 0;
    for &d in text[..e].iter().filter(|&&d| d != b'.') {
        digits[n] = d;
        n += 1;
    }
    while n > 0 && digits[n - 1] == b'0' {
        n -= 1;
    }
    if negative {
        w.write_all(b"-")?;
    }
    let point = 1 + parse_exponent(&text[e + 1..]);
    let digits = &digits[..n];
    if point <= 0 {
        w.write_all(b"0.")?;
        w.write_all(&ZEROS[..(-point) as usize])?;
        w.write_all(digits)
    } else if point as usize >= n {
        w.write_all(digits)?;
        w.write_all(&ZEROS[..point as usize - n])
    } else {
        let (whole, fraction) = digits.split_at(point as usize);
        w.write_all(whole)?;
        w.write_all(b".")?;
        w.write_all(fraction)
    }
}

/// The exponent after the `e`: an optional sign and decimal digits.
fn parse_exponent(text: &[u8]) -> i32 {
    let (sign, digits) = match text.split_first() {
        Some((b'-', rest)) => (-1, rest),
        Some((b'+', rest)) => (1, rest),
        _ => (1, text),
    };
    sign * digits
        .iter()
        .fold(0i32, |e, d| e * 10 + i32::from(d - b'0'))
}

/// Write an unsigned integer as `Display` does.
#[inline]
pub fn write_u64(w: &mut impl Write, v: u64) -> io::Result<()> {
    w.write_all(itoa::Buffer::new().format(v).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn text(v: f64) -> String {
        let mut out = Vec::new();
        write_f64(&mut out, v).unwrap();
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn edge_cases_read_as_display_writes_them() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            10.0,
            100.0,
            123.456,
            1e-7,
            1.5e-7,
            1e15,
            1e16,
            1.2345e16,
            1e21,
            1e22,
            1e23,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            0.1 + 0.2,
            1.0 / 3.0,
            9007199254740993.0,
            -2071254452146181.2,
            562_949_953_421_311.9,
            562_949_953_421_312.0,
            2_251_799_813_685_247.5,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e-5,
            1.0001e-5,
            0.000123,
        ] {
            assert_eq!(text(v), format!("{v}"), "{v:e}");
        }
    }

    /// A million random bit patterns (every exponent, every sign), a million values of the
    /// magnitudes the writers see (metres, seconds, variances) and a million about 2^49.
    #[test]
    fn random_values_read_as_display_writes_them() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for _ in 0..1_000_000 {
            let v = f64::from_bits(rng.gen::<u64>());
            assert_eq!(text(v), format!("{v}"), "{:#x}", v.to_bits());
        }
        for _ in 0..1_000_000 {
            let v: f64 = rng.gen_range(-1e6..1e6) * 10f64.powi(rng.gen_range(-8..8));
            assert_eq!(text(v), format!("{v}"), "{:#x}", v.to_bits());
        }
        // Short expansions, where ties live: m · 2^−f for odd m of every length and f up to 60
        // (the fast path takes f > 25), and integers up to 2^63.
        for _ in 0..1_000_000 {
            let m = (rng.gen::<u64>() >> rng.gen_range(11..64)) | 1;
            let v = m as f64 * 2f64.powi(-rng.gen_range(0..60));
            assert_eq!(text(v), format!("{v}"), "{:#x}", v.to_bits());
            let n = (rng.gen::<u64>() >> rng.gen_range(1..64)) as f64;
            assert_eq!(text(n), format!("{n}"), "{:#x}", n.to_bits());
        }
        // Every binade near 2^49, densely.
        for _ in 0..1_000_000 {
            let v = rng.gen_range(1.0..2.0) * 2f64.powi(rng.gen_range(40..60));
            assert_eq!(text(v), format!("{v}"), "{:#x}", v.to_bits());
        }
    }

    #[test]
    fn integers_read_as_display_writes_them() {
        for v in [0u64, 7, 10, 1234567890, u64::MAX] {
            let mut out = Vec::new();
            write_u64(&mut out, v).unwrap();
            assert_eq!(String::from_utf8(out).unwrap(), v.to_string());
        }
    }
}
