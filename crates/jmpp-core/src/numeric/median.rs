//! Medians, in the two conventions the stages use: [`median`] (the mean of the middle two
//! values for an even count), for summaries over repetitions; and [`median_high`] (the
//! larger of the middle two, always one of the values, like Python's
//! `statistics.median_high`), for a track's typical interval and speed, where the answer must
//! be a value the data took; and [`quantile_high`], its form at any rank.

/// The median of `v`, the mean of the middle two for an even count; `None` when empty.
pub fn median(v: &[f64]) -> Option<f64> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(s[n / 2]),
        _ => Some(0.5 * (s[n / 2 - 1] + s[n / 2])),
    }
}

/// The higher median of `v` (the element of rank `⌊n/2⌋` in sorted order); `None` when
/// empty. Sorts `v` in place.
pub fn median_high(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// The element of rank `⌊p·n⌋` (at most `n − 1`) of `v` in sorted order, a value the data
/// took (`p = 0.5` is [`median_high`]); `None` when empty. Sorts `v` in place.
pub fn quantile_high(v: &mut [f64], p: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let rank = ((p.clamp(0.0, 1.0) * v.len() as f64).floor() as usize).min(v.len() - 1);
    Some(v[rank])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conventions() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median_high(&mut [4.0, 1.0, 2.0, 3.0]), Some(3.0));
        assert_eq!(median(&[]), None);
        assert_eq!(median_high(&mut []), None);
        let mut ten: Vec<f64> = (1..=10).rev().map(f64::from).collect();
        assert_eq!(quantile_high(&mut ten, 0.9), Some(10.0));
        assert_eq!(quantile_high(&mut ten, 0.5), median_high(&mut ten));
        assert_eq!(quantile_high(&mut ten, 0.0), Some(1.0));
        assert_eq!(quantile_high(&mut ten, 1.0), Some(10.0));
    }
}
