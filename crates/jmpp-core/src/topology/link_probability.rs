//! `P(link up)` for a separation `d ~ N(μ, Σ)` in 3D: the two nodes' predictive positions
//! taken independent, so `μ = μᵢ − μⱼ` and `Σ = Σᵢ + Σⱼ`.
//!
//! **Disk.** `P(‖d‖ ≤ r)`, the distribution function of a quadratic form in Gaussians (a
//! generalised non-central χ²). In the eigenbasis of `Σ` the components `cₖ ~ N(mₖ, σₖ²)`
//! are independent, so with the component of largest variance last,
//!
//! `P = ∫∫ φ₁(c₁) φ₂(c₂) [Φ((w − m₃)/σ₃) − Φ((−w − m₃)/σ₃)] dc₂ dc₁`, `w = √(r² − c₁² − c₂²)`,
//!
//! over the disk `c₁² + c₂² ≤ r²`. The substitutions `c₁ = r sin t₁` and
//! `c₂ = √(r² − c₁²) sin t₂` take away the square-root edges (`w = √(r² − c₁²) cos t₂`), the
//! ranges are cut to eight standard deviations about each mean, and each integral is a
//! Gauss–Legendre rule, doubled from 16 to 256 nodes until two rules agree within 1e-9.
//! Separations more than 9 σ_max from the sphere are 0 or 1 at once (a χ₃ tail below 1e-17).
//! A series (Ruben's, as in Farebrother's AS 204) was the other choice; its terms underflow
//! for the large non-centralities of far nodes and it needs thousands of terms for elongated
//! covariances, where the quadrature needs none of that.
//!
//! **Path loss.** The disk probability at the range `R(X)` of each shadowing draw
//! ([`crate::topology::link_model::PathLoss::range_at`]), averaged over `X ~ N(0, σ²)`. The
//! order is swapped: given the separation `ρ`, `P(up | ρ) = Φ(10 n log₁₀(R(0)/ρ) / σ)` is
//! smooth, and its expectation over the Gaussian separation is a tensor Gauss–Hermite rule.
//! Averaging the disk probability over `X` instead is rejected: as a function of `X` it is a
//! step as sharp as the separation is certain. A 40-node Gauss–Hermite rule over `X` is 7
//! standard errors off 10⁶ samples, and composite panels that get it right cost thousands of
//! disk integrals a pair.

use crate::topology::link_model::LinkModel;
use nalgebra::{DMatrix, Matrix3, SymmetricEigen, Vector3};
use statrs::function::erf::erfc;

/// Quadrature rules for link probabilities, made once (no global state).
#[derive(Clone, Debug)]
pub struct LinkQuadrature {
    /// Gauss–Legendre rules on [−1, 1] with 16, 32, 64, 128, 256 nodes.
    legendre: Vec<Vec<(f64, f64)>>,
    /// Gauss–Hermite rules for the standard normal with 8, 16, 32 nodes (weights sum to 1).
    hermite: Vec<Vec<(f64, f64)>>,
}

impl Default for LinkQuadrature {
    fn default() -> Self {
        Self::new()
    }
}

/// Nodes and weights of the Gauss rule whose Jacobi matrix has zero diagonal and
/// off-diagonal `beta(k)`, `k = 1..n−1` (Golub & Welsch, 1969), weights scaled by `mass`.
fn golub_welsch(n: usize, beta: impl Fn(usize) -> f64, mass: f64) -> Vec<(f64, f64)> {
    let mut j = DMatrix::<f64>::zeros(n, n);
    for k in 1..n {
        let b = beta(k);
        j[(k, k - 1)] = b;
        j[(k - 1, k)] = b;
    }
    let eig = SymmetricEigen::new(j);
    let mut rule: Vec<(f64, f64)> = (0..n)
        .map(|i| (eig.eigenvalues[i], mass * eig.eigenvectors[(0, i)].powi(2)))
        .collect();
    rule.sort_by(|a, b| a.0.total_cmp(&b.0));
    rule
}

/// The standard normal distribution function.
fn normal_cdf(x: f64) -> f64 {
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

fn normal_density(x: f64) -> f64 {
    (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// Standard deviations beyond which a normal has no mass worth integrating.
const CUT: f64 = 8.0;

impl LinkQuadrature {
    /// Make the rules.
    pub fn new() -> Self {
        let legendre = [16, 32, 64, 128, 256]
            .iter()
            .map(|&n| golub_welsch(n, |k| k as f64 / ((4 * k * k - 1) as f64).sqrt(), 2.0))
            .collect();
        let hermite = [8, 16, 32]
            .iter()
            .map(|&n| golub_welsch(n, |k| (k as f64).sqrt(), 1.0))
            .collect();
        LinkQuadrature { legendre, hermite }
    }

    /// `P(link up)` under `model` for a separation `d ~ N(mean, cov)`.
    pub fn link_probability(
        &self,
        model: &LinkModel,
        mean: &Vector3<f64>,
        cov: &Matrix3<f64>,
    ) -> f64 {
        match model {
            LinkModel::Disk { range } => self.disk(mean, cov, *range),
            LinkModel::PathLoss(p) => {
                if p.shadowing == 0.0 {
                    return self.disk(mean, cov, p.range_at(0.0));
                }
                // Given the separation ρ the link is up when the shadowing is at most the
                // margin left at ρ: P(up | ρ) = Φ(x(ρ) / σ) with x(ρ) = 10 n log₁₀(R(0) / ρ),
                // smooth in ρ (on the scale of ρ itself), so its expectation over the
                // Gaussian separation is a tensor Gauss–Hermite rule in the eigenbasis,
                // 8 then 16 then 32 nodes a direction until two agree within 1e-8.
                let frame = Frame::new(mean, cov);
                let r0 = p.range_at(0.0);
                let up = |rho: f64| {
                    if rho <= 0.0 {
                        return 1.0;
                    }
                    normal_cdf(10.0 * p.exponent * (r0 / rho).log10() / p.shadowing)
                };
                let mut previous = f64::NAN;
                for rule in &self.hermite {
                    let mut total = 0.0;
                    for &(x, wx) in rule {
                        let cx = frame.m[0] + frame.s[0] * x;
                        for &(y, wy) in rule {
                            let cy = frame.m[1] + frame.s[1] * y;
                            let mut inner = 0.0;
                            for &(z, wz) in rule {
                                let cz = frame.m[2] + frame.s[2] * z;
                                inner += wz * up((cx * cx + cy * cy + cz * cz).sqrt());
                            }
                            total += wx * wy * inner;
                        }
                    }
                    if (total - previous).abs() <= 1e-8 {
                        return total.clamp(0.0, 1.0);
                    }
                    previous = total;
                }
                previous.clamp(0.0, 1.0)
            }
        }
    }

    /// `P(‖d‖ ≤ range)` for `d ~ N(mean, cov)`.
    pub fn disk(&self, mean: &Vector3<f64>, cov: &Matrix3<f64>, range: f64) -> f64 {
        self.disk_in(&Frame::new(mean, cov), range)
    }

    fn disk_in(&self, f: &Frame, range: f64) -> f64 {
        if range.is_nan() || range <= 0.0 {
            return 0.0;
        }
        let distance = f.m.norm();
        let spread = f.s[2];
        if distance - range > 9.0 * spread {
            return 0.0;
        }
        if range - distance > 9.0 * spread {
            return 1.0;
        }
        let mut previous = f64::NAN;
        for rule in &self.legendre {
            let p = self.disk_rule(f, range, rule);
            if (p - previous).abs() <= 1e-9 {
                return p.clamp(0.0, 1.0);
            }
            previous = p;
        }
        previous.clamp(0.0, 1.0)
    }

    fn disk_rule(&self, f: &Frame, r: f64, rule: &[(f64, f64)]) -> f64 {
        let (m, s) = (&f.m, &f.s);
        let Some((a1, b1)) = angle_range(m[0], s[0], r) else {
            return 0.0;
        };
        let mut total = 0.0;
        for &(x1, w1) in rule {
            let t1 = 0.5 * (a1 + b1) + 0.5 * (b1 - a1) * x1;
            let c1 = r * t1.sin();
            let rho = r * t1.cos();
            let outer = normal_density((c1 - m[0]) / s[0]) / s[0] * rho;
            if outer == 0.0 {
                continue;
            }
            let Some((a2, b2)) = angle_range(m[1], s[1], rho) else {
                continue;
            };
            let mut inner = 0.0;
            for &(x2, w2) in rule {
                let t2 = 0.5 * (a2 + b2) + 0.5 * (b2 - a2) * x2;
                let c2 = rho * t2.sin();
                let w = rho * t2.cos();
                let g = normal_cdf((w - m[2]) / s[2]) - normal_cdf((-w - m[2]) / s[2]);
                inner += w2 * normal_density((c2 - m[1]) / s[1]) / s[1] * w * g;
            }
            total += w1 * outer * inner * 0.5 * (b2 - a2);
        }
        total * 0.5 * (b1 - a1)
    }
}

/// The angles `t` with `c = radius · sin t` within `CUT` standard deviations of `mean`.
fn angle_range(mean: f64, sd: f64, radius: f64) -> Option<(f64, f64)> {
    if radius <= 0.0 {
        return None;
    }
    let lo = ((mean - CUT * sd) / radius).max(-1.0);
    let hi = ((mean + CUT * sd) / radius).min(1.0);
    (lo < hi).then(|| (lo.asin(), hi.asin()))
}

/// The separation in the eigenbasis of its covariance: means `m` and standard deviations `s`
/// of independent components, the largest last.
struct Frame {
    m: Vector3<f64>,
    s: Vector3<f64>,
}

impl Frame {
    fn new(mean: &Vector3<f64>, cov: &Matrix3<f64>) -> Self {
        let eig = SymmetricEigen::new(0.5 * (cov + cov.transpose()));
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let largest = eig.eigenvalues.max().max(0.0);
        // A degenerate direction (a position known exactly) gets a spread far below any
        // distance the rules resolve, so that the integrals stay defined.
        let floor = (1e-12 * (largest + mean.norm_squared())).max(1e-300);
        let mut m = Vector3::zeros();
        let mut s = Vector3::zeros();
        for (k, &i) in order.iter().enumerate() {
            m[k] = eig.eigenvectors.column(i).dot(mean);
            s[k] = eig.eigenvalues[i].max(floor).sqrt();
        }
        Frame { m, s }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topology::link_model::PathLoss;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    /// `P(‖d‖ ≤ r)` by 10⁶ samples, and its standard error.
    fn monte_carlo(
        mean: &Vector3<f64>,
        cov: &Matrix3<f64>,
        radius: impl Fn(&mut ChaCha8Rng) -> f64,
    ) -> (f64, f64) {
        let l = cov.cholesky().expect("positive definite").l();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let n = 1_000_000;
        let mut inside = 0usize;
        for _ in 0..n {
            let z = Vector3::from_fn(|_, _| StandardNormal.sample(&mut rng));
            let d = mean + l * z;
            if d.norm() <= radius(&mut rng) {
                inside += 1;
            }
        }
        let p = inside as f64 / n as f64;
        (p, (p * (1.0 - p) / n as f64).sqrt().max(1.0 / n as f64))
    }

    fn cases() -> Vec<(Vector3<f64>, Matrix3<f64>, f64)> {
        let rot = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1);
        let elongated =
            rot * Matrix3::from_diagonal(&Vector3::new(400.0, 25.0, 1.0)) * rot.transpose();
        vec![
            (
                Vector3::new(0.0, 0.0, 0.0),
                Matrix3::identity() * 100.0,
                15.0,
            ),
            (
                Vector3::new(90.0, 40.0, -5.0),
                Matrix3::identity() * 400.0,
                100.0,
            ),
            (Vector3::new(120.0, 0.0, 0.0), elongated, 100.0),
            (Vector3::new(30.0, -20.0, 10.0), elongated, 40.0),
            (
                Vector3::new(999.0, 5.0, 0.0),
                Matrix3::from_diagonal(&Vector3::new(9.0, 9.0, 1.0)),
                1000.0,
            ),
            (
                Vector3::new(2.0, 1.0, 0.5),
                Matrix3::from_diagonal(&Vector3::new(1e4, 1e4, 1e2)),
                50.0,
            ),
        ]
    }

    /// The quadrature agrees with 10⁶ samples within 4.5 standard errors in every case:
    /// inside, outside, at the boundary, isotropic, elongated and rotated, small and large
    /// spreads against the range.
    #[test]
    fn disk_probability_matches_a_million_samples() {
        let q = LinkQuadrature::new();
        for (mean, cov, r) in cases() {
            let p = q.disk(&mean, &cov, r);
            let (mc, se) = monte_carlo(&mean, &cov, |_| r);
            assert!(
                (p - mc).abs() <= 4.5 * se,
                "μ {mean:?} r {r}: quadrature {p}, Monte Carlo {mc} ± {se}"
            );
        }
    }

    #[test]
    fn path_loss_probability_matches_a_million_samples() {
        let q = LinkQuadrature::new();
        let p = PathLoss {
            transmit_power: 20.0,
            noise_power: -95.0,
            snr_min: 10.0,
            reference_loss: 40.0,
            reference_distance: 1.0,
            exponent: 3.0,
            shadowing: 6.0,
        };
        let model = LinkModel::PathLoss(p);
        let r0 = p.range_at(0.0);
        for mean in [
            Vector3::new(0.5 * r0, 0.0, 0.0),
            Vector3::new(r0, 10.0, 0.0),
            Vector3::new(1.6 * r0, 0.0, 0.0),
        ] {
            let cov = Matrix3::identity() * (0.05 * r0).powi(2);
            let got = q.link_probability(&model, &mean, &cov);
            let (mc, se) = monte_carlo(&mean, &cov, |rng| {
                let x: f64 = StandardNormal.sample(rng);
                p.range_at(p.shadowing * x)
            });
            assert!(
                (got - mc).abs() <= 4.5 * se,
                "{mean:?}: {got} against {mc} ± {se}"
            );
        }
    }

    #[test]
    fn far_certain_and_degenerate_separations() {
        let q = LinkQuadrature::new();
        let cov = Matrix3::identity();
        assert_eq!(q.disk(&Vector3::new(100.0, 0.0, 0.0), &cov, 50.0), 0.0);
        assert_eq!(q.disk(&Vector3::new(1.0, 0.0, 0.0), &cov, 50.0), 1.0);
        // A position known exactly: the indicator, up to the rule.
        let exact = Matrix3::zeros();
        assert!(q.disk(&Vector3::new(10.0, 0.0, 0.0), &exact, 20.0) > 1.0 - 1e-9);
        assert!(q.disk(&Vector3::new(30.0, 0.0, 0.0), &exact, 20.0) < 1e-9);
        assert_eq!(q.disk(&Vector3::zeros(), &cov, 0.0), 0.0);
    }
}
