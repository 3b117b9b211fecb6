//! Multinomial logistic regression (softmax) with an L2 penalty on standardised features,
//! fitted by gradient descent with backtracking (Bishop, PRML sec. 4.3.4) — the classifier
//! of the supervised baselines.

/// A fitted classifier.
#[derive(Clone, Debug)]
pub struct Logistic {
    mean: Vec<f64>,
    sd: Vec<f64>,
    /// `weights[class]`: bias then one weight per feature.
    weights: Vec<Vec<f64>>,
}

fn softmax_scores(w: &[Vec<f64>], x: &[f64]) -> Vec<f64> {
    let z: Vec<f64> = w
        .iter()
        .map(|wc| wc[0] + wc[1..].iter().zip(x).map(|(a, b)| a * b).sum::<f64>())
        .collect();
    let m = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let e: Vec<f64> = z.iter().map(|v| (v - m).exp()).collect();
    let s: f64 = e.iter().sum();
    e.into_iter().map(|v| v / s).collect()
}

impl Logistic {
    /// Fit on `features` (rows) with `labels` in `0..classes`, penalty `l2` on the weights.
    pub fn train(features: &[Vec<f64>], labels: &[usize], classes: usize, l2: f64) -> Self {
        let d = features.first().map_or(0, Vec::len);
        let n = features.len().max(1) as f64;
        let mean: Vec<f64> = (0..d)
            .map(|j| features.iter().map(|f| f[j]).sum::<f64>() / n)
            .collect();
        let sd: Vec<f64> = (0..d)
            .map(|j| {
                let v = features
                    .iter()
                    .map(|f| (f[j] - mean[j]).powi(2))
                    .sum::<f64>()
                    / n;
                if v > 0.0 {
                    v.sqrt()
                } else {
                    1.0
                }
            })
            .collect();
        let xs: Vec<Vec<f64>> = features
            .iter()
            .map(|f| (0..d).map(|j| (f[j] - mean[j]) / sd[j]).collect())
            .collect();
        let loss = |w: &[Vec<f64>]| -> f64 {
            let mut l = 0.0;
            for (x, &y) in xs.iter().zip(labels) {
                l -= softmax_scores(w, x)[y].max(1e-300).ln();
            }
            l / n + 0.5 * l2 * w.iter().flat_map(|wc| &wc[1..]).map(|v| v * v).sum::<f64>()
        };
        let mut w = vec![vec![0.0; d + 1]; classes];
        let mut current = loss(&w);
        let mut step = 1.0;
        for _ in 0..2000 {
            let mut g = vec![vec![0.0; d + 1]; classes];
            for (x, &y) in xs.iter().zip(labels) {
                let p = softmax_scores(&w, x);
                for c in 0..classes {
                    let r = p[c] - f64::from(u8::from(c == y));
                    g[c][0] += r / n;
                    for j in 0..d {
                        g[c][j + 1] += r * x[j] / n;
                    }
                }
            }
            for c in 0..classes {
                for j in 1..=d {
                    g[c][j] += l2 * w[c][j];
                }
            }
            let gnorm: f64 = g.iter().flatten().map(|v| v * v).sum();
            if gnorm < 1e-16 {
                break;
            }
            loop {
                let trial: Vec<Vec<f64>> = w
                    .iter()
                    .zip(&g)
                    .map(|(wc, gc)| wc.iter().zip(gc).map(|(a, b)| a - step * b).collect())
                    .collect();
                let l = loss(&trial);
                if l <= current - 0.5 * step * gnorm {
                    w = trial;
                    current = l;
                    step *= 1.5;
                    break;
                }
                step *= 0.5;
                if step < 1e-12 {
                    return Logistic {
                        mean,
                        sd,
                        weights: w,
                    };
                }
            }
        }
        Logistic {
            mean,
            sd,
            weights: w,
        }
    }

    /// Class probabilities of one feature vector.
    pub fn probabilities(&self, features: &[f64]) -> Vec<f64> {
        let x: Vec<f64> = features
            .iter()
            .enumerate()
            .map(|(j, v)| (v - self.mean[j]) / self.sd[j])
            .collect();
        softmax_scores(&self.weights, &x)
    }

    /// The most probable class.
    pub fn predict(&self, features: &[f64]) -> usize {
        let p = self.probabilities(features);
        (0..p.len())
            .max_by(|&a, &b| p[a].total_cmp(&p[b]))
            .unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separates_separable_classes() {
        let features: Vec<Vec<f64>> = (0..90)
            .map(|i| {
                vec![
                    (i % 3) as f64 * 10.0 + (i as f64 * 0.37).sin(),
                    (i as f64).cos(),
                ]
            })
            .collect();
        let labels: Vec<usize> = (0..90).map(|i| i % 3).collect();
        let m = Logistic::train(&features, &labels, 3, 1e-3);
        let correct = features
            .iter()
            .zip(&labels)
            .filter(|(f, &l)| m.predict(f) == l)
            .count();
        assert_eq!(correct, 90);
    }
}
