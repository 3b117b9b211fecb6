//! Byte mutations in the manner of AFL's havoc stage: bit flips, random bytes, deletions,
//! duplications, splices with another seed, and tokens that readers and settings get wrong
//! (extreme numbers, invalid UTF-8, separators, quotes). Seeded: the same seed gives the same
//! inputs in the same order.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Strings that reach the corners of number parsing, text decoding and CSV splitting.
pub const TOKENS: &[&[u8]] = &[
    b"1e308",
    b"-1e308",
    b"1e-200",
    b"nan",
    b"inf",
    b"-inf",
    b"0",
    b"-0",
    b"-1",
    b"18446744073709551615",
    b"9223372036854775807",
    b"4294967296",
    b"1e12",
    b"1e13",
    b"99999",
    b"\xff",
    b"\xc3",
    b"\n",
    b"\r\n",
    b",",
    b"\"",
    b"=",
    b"[",
    b"]",
    b"{",
    b"}",
    b"\x1a",
    b"\x1a\x1a",
    b"\x00",
    b"*",
    b";",
    b"MSG,3,",
    b"#",
];

/// Make one mutated input from `seed` (and, for splices, `other`) into `out`.
pub fn mutate(rng: &mut ChaCha8Rng, seed: &[u8], other: &[u8], out: &mut Vec<u8>) {
    out.clear();
    out.extend_from_slice(seed);
    let rounds = 1 << rng.gen_range(0..5);
    for _ in 0..rounds {
        mutate_once(rng, other, out);
    }
    // Keep inputs small enough for many runs a second.
    out.truncate(1 << 18);
}

fn mutate_once(rng: &mut ChaCha8Rng, other: &[u8], out: &mut Vec<u8>) {
    let len = out.len();
    let at = |rng: &mut ChaCha8Rng| if len == 0 { 0 } else { rng.gen_range(0..=len) };
    match rng.gen_range(0..9) {
        0 if len > 0 => {
            let i = rng.gen_range(0..len);
            out[i] ^= 1 << rng.gen_range(0..8);
        }
        1 if len > 0 => {
            let i = rng.gen_range(0..len);
            out[i] = rng.gen();
        }
        2 => {
            let i = at(rng);
            out.insert(i, rng.gen());
        }
        3 if len > 0 => {
            let i = rng.gen_range(0..len);
            let n = rng.gen_range(1..=(len - i).min(64));
            out.drain(i..i + n);
        }
        4 if len > 0 => {
            // Duplicate a range, sometimes many times (long lines, repeated records).
            let i = rng.gen_range(0..len);
            let n = rng.gen_range(1..=(len - i).min(256));
            let copies = if rng.gen_bool(0.1) {
                rng.gen_range(2..200)
            } else {
                1
            };
            let piece: Vec<u8> = out[i..i + n].to_vec();
            let j = at(rng);
            for _ in 0..copies {
                out.splice(j..j, piece.iter().copied());
            }
        }
        5 | 6 => {
            // A token, in place of a run of number characters when there is one.
            let token = TOKENS[rng.gen_range(0..TOKENS.len())];
            let i = at(rng);
            let mut end = i;
            while end < out.len() && (out[end].is_ascii_digit() || b".-+e".contains(&out[end])) {
                end += 1;
            }
            out.splice(i..end, token.iter().copied());
        }
        7 if !other.is_empty() => {
            // Splice: a piece of another seed.
            let i = rng.gen_range(0..other.len());
            let n = rng.gen_range(1..=(other.len() - i).min(512));
            let j = at(rng);
            out.splice(j..j, other[i..i + n].iter().copied());
        }
        _ if len > 1 => {
            // Truncate: inputs that end mid-record.
            let n = rng.gen_range(1..len);
            out.truncate(n);
        }
        _ => out.push(rng.gen()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_same_seed_gives_the_same_inputs() {
        let run = |seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut out = Vec::new();
            (0..200)
                .map(|_| {
                    mutate(
                        &mut rng,
                        b"track_id,t,x,y,z\na,0,1,2,3\n",
                        b"b,1,2,3,4",
                        &mut out,
                    );
                    out.clone()
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(1), run(1));
        assert_ne!(run(1), run(2));
        assert!(run(1)
            .iter()
            .any(|v| v.as_slice() != b"track_id,t,x,y,z\na,0,1,2,3\n"));
    }
}
