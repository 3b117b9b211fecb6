//! MPO: movement-parameter profiles after Dodge, Weibel & Forootan, "Revealing the physics of
//! movement: comparing the similarity of movement characteristics of different types of
//! moving objects" (Computers, Environment and Urban Systems 33, 2009).
//!
//! From the (filtered) fixes of a trajectory in the horizontal plane, four movement parameters
//! per fix: speed `|Δp|/dt`, acceleration `Δspeed/dt`, turning angle (the wrapped change of
//! the direction of `Δp`) and sinuosity (path length over a window of
//! [`SINUOSITY_WINDOW`] fixes divided by the straight distance across it). Each parameter's
//! profile is summarised by mean, median, minimum, maximum, standard deviation and skewness —
//! the global descriptors of Dodge et al. — giving 24 features per trajectory. Dodge et al.
//! classify the descriptors with a supervised learner; the paper does not say which, so we use
//! multinomial logistic regression ([`crate::logistic`]).

use jmpp_core::profile::acceleration::wrap_angle;

/// Fixes per sinuosity window.
pub const SINUOSITY_WINDOW: usize = 10;

fn describe(v: &[f64], out: &mut Vec<f64>) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let median = jmpp_core::numeric::median::median(v).unwrap_or(0.0);
    let min = v.iter().copied().min_by(f64::total_cmp).unwrap_or(0.0);
    let max = v.iter().copied().max_by(f64::total_cmp).unwrap_or(0.0);
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    let sd = var.sqrt();
    let skew = if sd > 0.0 {
        v.iter().map(|x| ((x - mean) / sd).powi(3)).sum::<f64>() / n
    } else {
        0.0
    };
    out.extend([mean, median, min, max, sd, skew]);
}

/// The 24 MPO features of a trajectory given as horizontal fixes `(t, x, y)`.
pub fn features(fixes: &[(f64, f64, f64)]) -> Vec<f64> {
    let mut speed = Vec::new();
    let mut heading = Vec::new();
    let mut step_len = Vec::new();
    for w in fixes.windows(2) {
        let (dt, dx, dy) = (w[1].0 - w[0].0, w[1].1 - w[0].1, w[1].2 - w[0].2);
        let d = dx.hypot(dy);
        step_len.push(d);
        speed.push(d / dt);
        heading.push(dy.atan2(dx));
    }
    let acceleration: Vec<f64> = speed
        .windows(2)
        .zip(fixes.windows(3))
        .map(|(s, f)| (s[1] - s[0]) / (f[2].0 - f[1].0))
        .collect();
    let turning: Vec<f64> = heading
        .windows(2)
        .map(|h| wrap_angle(h[1] - h[0]))
        .collect();
    let sinuosity: Vec<f64> = fixes
        .windows(SINUOSITY_WINDOW + 1)
        .enumerate()
        .map(|(i, w)| {
            let path: f64 = step_len[i..i + SINUOSITY_WINDOW].iter().sum();
            let straight = (w[SINUOSITY_WINDOW].1 - w[0].1).hypot(w[SINUOSITY_WINDOW].2 - w[0].2);
            path / straight.max(1e-9 * path.max(1e-9))
        })
        .map(|s: f64| s.ln()) // heavy-tailed ratio: its logarithm (≥ 0) is what is summarised
        .collect();
    let mut out = Vec::with_capacity(24);
    describe(&speed, &mut out);
    describe(&acceleration, &mut out);
    describe(&turning, &mut out);
    describe(&sinuosity, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_line_has_unit_sinuosity_and_no_turning() {
        let fixes: Vec<(f64, f64, f64)> =
            (0..50).map(|k| (k as f64, 2.0 * k as f64, 0.0)).collect();
        let f = features(&fixes);
        assert_eq!(f.len(), 24);
        assert!((f[0] - 2.0).abs() < 1e-12); // mean speed
        assert!(f[12].abs() < 1e-12 && f[15].abs() < 1e-12); // turning mean and max
        assert!(f[18].abs() < 1e-12); // mean log sinuosity
    }
}
