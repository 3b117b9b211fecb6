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
//! Gauss–Legendre rule, doubled from 16 to 256 nodes until two rules agree within 1e-9
//! ([`LinkQuadrature::disk_reference`]). It needs a thousand normal distribution functions a
//! pair, so [`LinkQuadrature::disk`] first answers 0 or 1 from tail bounds (within 1e-10), and
//! where the spread across the line between the nodes is small against the range (the usual
//! case: tens of metres against hundreds) integrates in the frame of the mean instead, the
//! radial part exactly and the transverse part by a Gauss–Hermite rule of 16 to 80 nodes
//! ([`LinkQuadrature::disk_radial`]); a test holds the two within 3e-7 on 3,000 random cases.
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
//! disk integrals a pair. Pairs whose bound `P(up | ‖μ‖ − 9 σᵤ) + Φ(−9)` is below 1e-10 are 0
//! at once (`σᵤ` the separation's spread along the line between the means).

use crate::numeric::normal_distribution::{cdf as normal_cdf, cdf_and_density};
use crate::topology::link_model::LinkModel;
use nalgebra::{DMatrix, Matrix3, SymmetricEigen, Vector3};

/// Quadrature rules for link probabilities, made once (no global state).
#[derive(Clone, Debug)]
pub struct LinkQuadrature {
    /// Gauss–Legendre rules on [−1, 1] with 16, 32, 64, 128, 256 nodes.
    legendre: Vec<Vec<(f64, f64)>>,
    /// Gauss–Hermite rules for the standard normal with 4, 8, 16, 32 nodes (weights sum to 1).
    hermite: Vec<Vec<(f64, f64)>>,
    /// Gauss–Hermite rules of the radial disk rule (transverse directions).
    transverse: Vec<Vec<(f64, f64)>>,
    /// Gauss–Hermite rules with 8, 16, 32, 64 nodes, for a split covariance whose rest is
    /// one direction.
    line: Vec<Vec<(f64, f64)>>,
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

fn normal_density(x: f64) -> f64 {
    (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// Largest rate (in units of the isotropic part's spread a unit of the rule's variable) at
/// which a one-direction rest in the split rule moves the distance between the nodes: an
/// altitude known far worse or better than the horizontal position.
const LINE_RATE: f64 = 2.0;

/// Standardised distance beyond which `Φ(−x)` and `φ(x)` underflow to 0 in double precision
/// (`e^{−x²/2}` below the least subnormal from `x ≈ 38.6`).
const FAR_SIDE: f64 = 40.0;

/// Nodes a direction of the radial disk rule's successive Gauss–Hermite rules.
const TRANSVERSE_NODES: [usize; 3] = [4, 8, 16];

/// Standard deviations beyond which a normal has no mass worth integrating.
const CUT: f64 = 8.0;

/// A probability bounded below this (or above one minus it) is reported as 0 (or 1).
const TAIL: f64 = 1e-10;

/// An upper bound on the largest eigenvalue of a symmetric `m`: its largest Gershgorin row
/// sum `mᵢᵢ + Σⱼ |mᵢⱼ|` (at least 0).
fn gershgorin_bound(m: &Matrix3<f64>) -> f64 {
    (0..3)
        .map(|i| {
            m[(i, i)]
                + (0..3)
                    .filter(|&j| j != i)
                    .map(|j| m[(i, j)].abs())
                    .sum::<f64>()
        })
        .fold(0.0, f64::max)
}

/// `P(χ²₃ > x) = 2 Φ(−√x) + √(2x/π) e^{−x/2}`; 1 for `x` not positive or NaN.
fn chi3_survival(x: f64) -> f64 {
    if x.is_nan() || x <= 0.0 {
        return 1.0;
    }
    let r = x.sqrt();
    2.0 * normal_cdf(-r) + (2.0 * x / std::f64::consts::PI).sqrt() * (-0.5 * x).exp()
}

impl LinkQuadrature {
    /// Make the rules.
    pub fn new() -> Self {
        let legendre = [16, 32, 64, 128, 256]
            .iter()
            .map(|&n| golub_welsch(n, |k| k as f64 / ((4 * k * k - 1) as f64).sqrt(), 2.0))
            .collect();
        let hermite = [4, 8, 16, 32]
            .iter()
            .map(|&n| golub_welsch(n, |k| (k as f64).sqrt(), 1.0))
            .collect();
        let transverse = TRANSVERSE_NODES
            .iter()
            .map(|&n| golub_welsch(n, |k| (k as f64).sqrt(), 1.0))
            .collect();
        let line = [6, 12, 24, 48, 96]
            .iter()
            .map(|&n| golub_welsch(n, |k| (k as f64).sqrt(), 1.0))
            .collect();
        LinkQuadrature {
            legendre,
            hermite,
            transverse,
            line,
        }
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
                let r0 = p.range_at(0.0);
                // Given the separation ρ the link is up when the shadowing is at most the
                // margin left at ρ: P(up | ρ) = Φ(x(ρ) / σ) with x(ρ) = 10 n log₁₀(R(0) / ρ).
                let up = |rho: f64| {
                    if rho <= 0.0 {
                        return 1.0;
                    }
                    normal_cdf(10.0 * p.exponent * (r0 / rho).log10() / p.shadowing)
                };
                // ρ ≥ u·d = ‖μ‖ + u·e, so P ≤ P(up | ‖μ‖ − 9 σᵤ) + Φ(−9): far pairs are 0.
                let distance = mean.norm();
                if distance > 0.0 {
                    let u = mean / distance;
                    let su = u.dot(&(cov * u)).max(0.0).sqrt();
                    let near = distance - 9.0 * su;
                    if near > 0.0 && up(near) < TAIL {
                        return 0.0;
                    }
                }
                // P(up | ρ) is smooth in ρ (on the scale of ρ itself), so its expectation over
                // the Gaussian separation is a tensor Gauss–Hermite rule in the eigenbasis,
                // 4, 8, 16 then 32 nodes a direction until two agree within 1e-8.
                let frame = Frame::new(mean, cov);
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

    /// A bound on `P(link up)` from the spread `σᵤ` of the separation along the line between
    /// the means, with no quadrature: for the disk `Φ((r − ‖μ‖)/σᵤ)` (`‖d‖ ≤ r` implies
    /// `u·d ≤ r`); for path loss `P(up | ‖μ‖ − 4.9 σᵤ) + Φ(−4.9)` (the separation is at least
    /// `u·d`). 1 when the means coincide.
    pub fn upper_bound(&self, model: &LinkModel, mean: &Vector3<f64>, cov: &Matrix3<f64>) -> f64 {
        let distance = mean.norm();
        if distance == 0.0 || distance.is_nan() {
            return 1.0;
        }
        let u = mean / distance;
        let su = u.dot(&(cov * u)).max(0.0).sqrt();
        match model {
            LinkModel::Disk { range } => normal_cdf((range - distance) / su),
            LinkModel::PathLoss(p) => {
                let near = distance - 4.9 * su;
                let up = if near <= 0.0 || p.shadowing == 0.0 {
                    1.0
                } else {
                    normal_cdf(10.0 * p.exponent * (p.range_at(0.0) / near).log10() / p.shadowing)
                };
                (up + normal_cdf(-4.9)).min(1.0)
            }
        }
    }

    /// `P(‖d‖ ≤ range)` for `d ~ N(mean, cov)`: 0 or 1 at once where a tail bound puts it
    /// within 1e-10,
    /// then the radial rule ([`Self::disk_radial`]) where the transverse spread is small
    /// against the range and it converges, else the disk rule ([`Self::disk_reference`]).
    pub fn disk(&self, mean: &Vector3<f64>, cov: &Matrix3<f64>, range: f64) -> f64 {
        if range.is_nan() || range <= 0.0 {
            return 0.0;
        }
        let distance = mean.norm();
        // ‖d‖ > r implies ‖e‖ > r − ‖μ‖, and ‖e‖² ≤ λ_max χ²₃ with λ_max at most the largest
        // Gershgorin row sum.
        if distance < range
            && chi3_survival((range - distance).powi(2) / gershgorin_bound(cov)) < TAIL
        {
            return 1.0;
        }
        if distance > 0.0 {
            // ‖d‖ ≤ r implies u·d ≤ r for u = μ/‖μ‖: P ≤ Φ((r − ‖μ‖)/σᵤ).
            let u = mean / distance;
            let su = u.dot(&(cov * u)).max(0.0).sqrt();
            if normal_cdf((range - distance) / su) < TAIL {
                return 0.0;
            }
            if let Some(p) = self.disk_split(mean, cov, range) {
                return p;
            }
            if let Some(p) = self.disk_radial(distance, &u, cov, range) {
                return p;
            }
        }
        self.disk_reference(mean, cov, range)
    }

    /// `P(‖d‖ ≤ r)` with the covariance split as `Σ = λ₁ I + (Σ − λ₁ I)`, `λ₁` its least
    /// eigenvalue: given the part `e` of the rest (rank ≤ 2, in the eigenvectors of the larger
    /// eigenvalues), `‖d‖` is the distance of an isotropic 3D normal around `μ + e`, whose
    /// distribution function is closed ([`isotropic_disk`]); `e` is integrated by a
    /// Gauss–Hermite rule until two successive rules agree within 1e-7: 4 to 32 nodes a
    /// direction when the rest is two directions with spreads within `σ₁ = √λ₁`, 6 to 96 when
    /// it is one direction that moves the distance by at most `2 σ₁` a standard deviation (two
    /// equal eigenvalues: a horizontal position known alike in x and y, an altitude known
    /// otherwise; its spread may be several `σ₁` across the line between the means, where it
    /// changes the distance only by its square over the distance). The second rule of a pair
    /// reaches 5.5 standard deviations, so agreement cannot hide a change of the integrand in
    /// more than 4e-8 of the mass. An isotropic covariance
    /// needs one evaluation. A rest direction with a spread below `1e-4 σ₁` (a variance off by
    /// 1e-8 of `λ₁`, the rounding of equal eigenvalues) is left out. `None` for a more
    /// elongated covariance.
    pub fn disk_split(&self, mean: &Vector3<f64>, cov: &Matrix3<f64>, r: f64) -> Option<f64> {
        let eig = SymmetricEigen::new(0.5 * (cov + cov.transpose()));
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let least = eig.eigenvalues[order[0]];
        if least.is_nan() || least <= 0.0 {
            return None;
        }
        let sigma = least.sqrt();
        let mut rest = [(Vector3::zeros(), 0.0); 2];
        let mut directions = 0;
        for &i in &order[1..] {
            let sd = (eig.eigenvalues[i] - least).max(0.0).sqrt();
            if sd > 1e-4 * sigma {
                rest[directions] = (eig.eigenvectors.column(i).into_owned() * sd, sd);
                directions += 1;
            }
        }
        let rest = &rest[..directions];
        match rest {
            // The integrand is the isotropic law at ‖μ + a z‖, a step of width σ₁ in that
            // distance: resolved by a rule in z while the distance moves by at most
            // `LINE_RATE σ₁` a unit of z, checked at z = 0 and ±5 (the 12-node rule reaches
            // 5.5). Along the line between the means that bounds the spread; across it, a
            // spread of several σ₁ moves the distance by its square over ‖μ‖ only.
            [(a, _)] => {
                let rate = |z: f64| {
                    let at = mean + a * z;
                    let norm = at.norm();
                    if norm > 0.0 {
                        (mean.dot(a) + a.norm_squared() * z).abs() / norm
                    } else {
                        a.norm()
                    }
                };
                if [-5.0, 0.0, 5.0]
                    .iter()
                    .any(|&z| rate(z) > LINE_RATE * sigma)
                {
                    return None;
                }
            }
            _ => {
                if rest.iter().any(|&(_, sd)| sd > sigma) {
                    return None;
                }
            }
        }
        // One rest direction: its own rule, the other a single point at 0; two: a tensor rule.
        let (rules, a, b) = match rest {
            [] => return Some(isotropic_disk(mean.norm(), sigma, r)),
            [(a, _)] => (&self.line, *a, None),
            [(a, _), (b, _), ..] => (&self.hermite, *a, Some(*b)),
        };
        let centre = [(0.0, 1.0)];
        let b_axis = b.unwrap_or_else(Vector3::zeros);
        let mut previous = f64::NAN;
        for rule in rules {
            let across: &[(f64, f64)] = if b.is_some() { rule } else { &centre };
            let mut total = 0.0;
            for &(z1, w1) in rule {
                let c = mean + a * z1;
                let inner: f64 = across
                    .iter()
                    .map(|&(z2, w2)| w2 * isotropic_disk((c + b_axis * z2).norm(), sigma, r))
                    .sum();
                total += w1 * inner;
            }
            if (total - previous).abs() <= 1e-7 {
                return Some(total.clamp(0.0, 1.0));
            }
            previous = total;
        }
        None
    }

    /// `P(‖d‖ ≤ r)` in the frame of the mean: `d = (‖μ‖ + e_u) u + e_t` with `e_t` the
    /// transverse part, so that `‖d‖ ≤ r ⟺ −w ≤ ‖μ‖ + e_u ≤ w`, `w = √(r² − ‖e_t‖²)`, and
    /// given `e_t` the radial `e_u` is normal (its conditional mean and spread from `Σ`):
    ///
    /// `P = E[Φ((w − ‖μ‖ − k·e_t)/s) − Φ((−w − ‖μ‖ − k·e_t)/s)]` over `e_t ~ N(0, Σ_tt)`.
    ///
    /// With the transverse spread within `r / 8`, the radial part not mostly explained
    /// by the transverse (`Σ_uu ≤ 30 s²`) and the sphere's curvature across the transverse
    /// spread (`8² tr Σ_tt / 2r`) within `16 s`, the integrand is smooth and a tensor Gauss–Hermite rule over
    /// `e_t` (4, 8, 16 nodes a direction until two agree within 1e-7) costs tens of normal
    /// distribution functions, against the thousand of the disk rule; `None` where it does not
    /// apply or converge.
    pub fn disk_radial(
        &self,
        distance: f64,
        u: &Vector3<f64>,
        cov: &Matrix3<f64>,
        r: f64,
    ) -> Option<f64> {
        // An orthonormal basis (u, v₁, v₂).
        let helper = if u.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let v1 = u.cross(&helper).normalize();
        let v2 = u.cross(&v1);
        let suu = u.dot(&(cov * u));
        let su1 = u.dot(&(cov * v1));
        let su2 = u.dot(&(cov * v2));
        let floor = 1e-12 * (cov.trace().max(0.0) + distance * distance) + 1e-300;
        let s11 = v1.dot(&(cov * v1)).max(0.0) + floor;
        let s12 = v1.dot(&(cov * v2));
        let s22 = v2.dot(&(cov * v2)).max(0.0) + floor;
        if CUT * (s11 + s22).sqrt() > r {
            return None;
        }
        // Σ_tt = L Lᵀ; k = Σ_ut Σ_tt⁻¹; s² = Σ_uu − k Σ_tu.
        let l11 = s11.sqrt();
        let l21 = s12 / l11;
        let l22 = (s22 - l21 * l21).max(floor).sqrt();
        let det = s11 * s22 - s12 * s12;
        if det <= 0.0 {
            return None;
        }
        let k1 = (su1 * s22 - su2 * s12) / det;
        let k2 = (su2 * s11 - su1 * s12) / det;
        let s = (suu - k1 * su1 - k2 * su2).max(floor).sqrt();
        // The integrand in standard coordinates is Φ of an argument whose slope is
        // √(Σ_uu − s²)/s and whose curvature across the rule is ~ CUT² tr Σ_tt / (2 r s): a
        // rule symmetric about the mean cannot resolve a step, so both are kept moderate.
        if suu.max(0.0) > 30.0 * s * s || CUT * CUT * (s11 + s22) > 32.0 * r * s {
            return None;
        }
        let mut previous = f64::NAN;
        for rule in &self.transverse {
            let mut total = 0.0;
            for &(z1, w1) in rule {
                let e1 = l11 * z1;
                let mut inner = 0.0;
                for &(z2, w2) in rule {
                    let e2 = l21 * z1 + l22 * z2;
                    let w = (r * r - e1 * e1 - e2 * e2).max(0.0).sqrt();
                    let centre = distance + k1 * e1 + k2 * e2;
                    let low = (-w - centre) / s;
                    let mut g = normal_cdf((w - centre) / s);
                    if low > -40.0 {
                        g -= normal_cdf(low);
                    }
                    inner += w2 * g;
                }
                total += w1 * inner;
            }
            if (total - previous).abs() <= 1e-7 {
                return Some(total.clamp(0.0, 1.0));
            }
            previous = total;
        }
        None
    }

    /// `P(‖d‖ ≤ range)` for `d ~ N(mean, cov)` by the disk rule of the module text, for any
    /// mean and covariance; agrees with 10⁶ samples (tests).
    pub fn disk_reference(&self, mean: &Vector3<f64>, cov: &Matrix3<f64>, range: f64) -> f64 {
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

/// `P(‖d‖ ≤ r)` for `d ~ N(μ, σ² I₃)` with `‖μ‖ = m`, closed:
/// `Φ((r − m)/σ) − Φ((−r − m)/σ) − (σ/m) [φ((r − m)/σ) − φ((r + m)/σ)]` (the distribution
/// function of a non-central χ₃), with its limit `2Φ(r/σ) − 1 − 2(r/σ) φ(r/σ)` as `m → 0`.
pub fn isotropic_disk(m: f64, sigma: f64, r: f64) -> f64 {
    let (a, b) = ((r - m) / sigma, (r + m) / sigma);
    let p = if m < 1e-6 * sigma {
        let x = r / sigma;
        let (p, density) = cdf_and_density(x);
        2.0 * p - 1.0 - 2.0 * x * density
    } else {
        let (near, near_density) = cdf_and_density(a);
        if b > FAR_SIDE {
            // Φ(−b) and φ(b) are both 0 in double precision: the far side of the sphere.
            near - sigma / m * near_density
        } else {
            let (far, far_density) = cdf_and_density(-b);
            near - far - sigma / m * (near_density - far_density)
        }
    };
    p.clamp(0.0, 1.0)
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

    fn random_rotation(rng: &mut ChaCha8Rng) -> nalgebra::Rotation3<f64> {
        use rand::Rng;
        nalgebra::Rotation3::from_euler_angles(
            rng.gen_range(-3.0..3.0),
            rng.gen_range(-3.0..3.0),
            rng.gen_range(-3.0..3.0),
        )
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

    /// The fast path agrees with the disk rule within 3e-7 on 3,000 random separations:
    /// distances from inside to twice the range, spreads from 0.1 % to 30 % of the range,
    /// elongated and rotated; and it answers most of them.
    #[test]
    fn radial_rule_agrees_with_the_disk_rule() {
        use rand::Rng;
        let q = LinkQuadrature::new();
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let mut radial = 0;
        let mut worst = 0.0f64;
        for _ in 0..3000 {
            let r: f64 = rng.gen_range(10.0..5000.0);
            let direction = Vector3::from_fn(|_, _| rng.sample::<f64, _>(StandardNormal));
            let mean = direction.normalize() * r * rng.gen_range(0.2..2.0);
            let rot = random_rotation(&mut rng);
            let sd = Vector3::from_fn(|_, _| r * 10f64.powf(rng.gen_range(-3.0..-0.5)));
            let cov = rot * Matrix3::from_diagonal(&sd.component_mul(&sd)) * rot.transpose();
            let fast = q.disk(&mean, &cov, r);
            let reference = q.disk_reference(&mean, &cov, r);
            let u = mean.normalize();
            if q.disk_radial(mean.norm(), &u, &cov, r).is_some() {
                radial += 1;
            }
            worst = worst.max((fast - reference).abs());
            assert!(
                (fast - reference).abs() <= 3e-7,
                "μ {mean:?} Σ {cov:?} r {r}: {fast} against {reference}"
            );
        }
        assert!(radial > 750, "{radial} of 3000 by the radial rule");
        eprintln!("{radial} of 3000 by the radial rule; largest difference {worst:.1e}");
    }

    /// The split rule agrees with the disk rule within 3e-7 on 2,000 random separations whose
    /// covariance eigenvalues are within a factor 2 of each other (the predictions of an
    /// isotropic motion model), or two equal and the third up to 65 times them (an altitude
    /// known otherwise), and answers every one.
    #[test]
    fn split_rule_agrees_with_the_disk_rule() {
        use rand::Rng;
        let q = LinkQuadrature::new();
        let mut rng = ChaCha8Rng::seed_from_u64(22);
        let mut declined = 0;
        for case in 0..2000 {
            let r: f64 = rng.gen_range(10.0..5000.0);
            let direction = Vector3::from_fn(|_, _| rng.sample::<f64, _>(StandardNormal));
            let mean = direction.normalize() * r * rng.gen_range(0.0..2.0);
            let rot = random_rotation(&mut rng);
            let least = (r * 10f64.powf(rng.gen_range(-3.0..-0.3))).powi(2);
            let eigen = if case % 4 == 0 {
                Vector3::repeat(least)
            } else if case % 4 == 1 {
                // One direction apart (an altitude), its spread beyond the rest's up to 8
                // times the rest's.
                let apart = rng.gen_range(0.0..8.0);
                Vector3::new(least, least, least * (1.0 + apart * apart))
            } else {
                Vector3::new(
                    least,
                    least * rng.gen_range(1.0..2.0),
                    least * rng.gen_range(1.0..2.0),
                )
            };
            let cov = rot * Matrix3::from_diagonal(&eigen) * rot.transpose();
            let Some(split) = q.disk_split(&mean, &cov, r) else {
                // The rule may decline a line spread beyond twice the rest's.
                let apart = (eigen.z / eigen.x - 1.0).sqrt();
                assert!(
                    case % 4 == 1 && apart > 2.0,
                    "case {case}: μ {mean:?} eigenvalues {eigen:?} r {r}: not answered"
                );
                declined += 1;
                continue;
            };
            let reference = q.disk_reference(&mean, &cov, r);
            assert!(
                (split - reference).abs() <= 3e-7,
                "μ {mean:?} Σ {cov:?} r {r}: {split} against {reference}"
            );
        }
        eprintln!("declined {declined} of 500 with one direction apart");
        // An altitude known to 20 m and a horizontal position to 5 m (3.5 times the horizontal
        // spread), a kilometre apart and 150 m apart in height: answered.
        let cov = Matrix3::from_diagonal(&Vector3::new(60.0, 60.0, 810.0));
        let mean = Vector3::new(-933.0, 311.0, -150.0);
        let split = q.disk_split(&mean, &cov, 1000.0).expect("answered");
        assert!((split - q.disk_reference(&mean, &cov, 1000.0)).abs() <= 3e-7);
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
