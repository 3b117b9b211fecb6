//! The standard normal distribution function `Φ` and density `φ` together, by W. J. Cody's
//! rational Chebyshev approximations ("Rational Chebyshev approximations for the error
//! function", *Math. Comp.* 23 (1969) 631–637; the coefficients of his ANORM, ACM TOMS
//! Algorithm 715, 1993).
//!
//! Beyond `|x| = 0.66291` the approximation is `e^{−x²/2} R(|x|)`, so `φ(x)` comes with `Φ(x)`
//! for the price of one exponential. The link probabilities need both at one argument
//! (the isotropic sphere's closed form), which is why this exists beside `statrs`' `erfc`,
//! which would need a second exponential for the density.
//!
//! Accuracy: the rational parts are Cody's, good to double precision. Up to `|x| = √32`
//! (`Φ(−x)` down to 1.3e-8) the exponential is of `x²` as rounded, a relative error within
//! `x² ε / 4 ≤ 1e-15`; beyond, `x²` is split as Cody splits it (`⌊16x⌋/16` and the rest), so
//! the far tail keeps its relative precision down to `Φ(−37.5) ≈ 5e-308`. A test holds both
//! functions within 1e-12 relative of reference values over that range.
//!
//! ```
//! use jmpp_core::numeric::normal_distribution::{cdf, cdf_and_density};
//! let (p, d) = cdf_and_density(-1.0);
//! assert!((p - 0.158_655_253_931_457_05).abs() < 1e-16);
//! assert!((d - 0.241_970_724_519_143_35).abs() < 1e-16);
//! assert_eq!(cdf(0.0), 0.5);
//! ```

// Cody's coefficients as he printed them, with more digits than a double holds.
#![allow(clippy::excessive_precision)]

/// `1/√(2π)`.
const INV_SQRT_2PI: f64 = 0.398_942_280_401_432_677_939_946_059_934;

/// `|x|` up to which `Φ(x) − ½` is one rational function of `x²`.
const CENTRE: f64 = 0.66291;

/// `√32`: beyond it the tail is a rational function of `1/x²`.
const SQRT_32: f64 = 5.656_854_249_492_380_195_206_754_896_838;

/// First interval, `Φ(x) − ½ = x A(x²)/B(x²)`.
const A: [f64; 5] = [
    2.235_252_035_460_683_928_7,
    161.028_231_068_555_878_81,
    1_067.689_485_460_370_958_2,
    18_154.981_253_343_561_249,
    0.065_682_337_918_207_449_113,
];
const B: [f64; 4] = [
    47.202_581_904_688_241_87,
    976.098_551_737_776_693_22,
    10_260.932_208_618_978_205,
    45_507.789_335_026_729_956,
];

/// Second interval, `Φ(−y) = e^{−y²/2} C(y)/D(y)`.
const C: [f64; 9] = [
    0.398_941_512_088_134_667_64,
    8.883_149_794_388_375_941_2,
    93.506_656_132_177_855_979,
    597.270_276_394_800_262_26,
    2_494.537_585_290_372_671_1,
    6_848.190_450_536_282_332_6,
    11_602.651_437_647_350_124,
    9_842.714_838_383_978_021_8,
    1.076_557_677_372_019_231_7e-8,
];
const D: [f64; 8] = [
    22.266_688_044_328_115_691,
    235.387_901_782_624_998_61,
    1_519.377_599_407_554_805,
    6_485.558_298_266_760_755,
    18_615.571_640_885_098_091,
    34_900.952_721_145_977_266,
    38_912.003_286_093_271_411,
    19_685.429_676_859_990_727,
];

/// Tail, `Φ(−y) = e^{−y²/2} (1/√(2π) − z P(z)/Q(z)) / y` with `z = 1/y²`.
const P: [f64; 6] = [
    0.215_898_534_057_956_99,
    0.127_401_161_160_247_363_9,
    0.022_235_277_870_649_807,
    0.001_421_619_193_227_893_466,
    2.911_287_495_116_879_2e-5,
    0.023_073_441_764_940_173_03,
];
const Q: [f64; 5] = [
    1.284_260_096_144_911_21,
    0.468_238_212_480_865_118,
    0.065_988_137_868_928_551_5,
    0.003_782_396_332_027_582_44,
    7.297_515_550_839_662_05e-5,
];

/// `(Φ(x), φ(x))`: 0 and 1 (density 0) beyond the range of doubles, NaN for NaN.
pub fn cdf_and_density(x: f64) -> (f64, f64) {
    let y = x.abs();
    if y <= CENTRE {
        let z = x * x;
        let mut num = A[4] * z;
        let mut den = z;
        for i in 0..3 {
            num = (num + A[i]) * z;
            den = (den + B[i]) * z;
        }
        return (
            0.5 + x * (num + A[3]) / (den + B[3]),
            INV_SQRT_2PI * (-0.5 * z).exp(),
        );
    }
    let (gauss, ratio) = if y <= SQRT_32 {
        let mut num = C[8] * y;
        let mut den = y;
        for i in 0..7 {
            num = (num + C[i]) * y;
            den = (den + D[i]) * y;
        }
        ((-0.5 * y * y).exp(), (num + C[7]) / (den + D[7]))
    } else {
        let z = 1.0 / (x * x);
        let mut num = P[5] * z;
        let mut den = z;
        for i in 0..4 {
            num = (num + P[i]) * z;
            den = (den + Q[i]) * z;
        }
        let ratio = (INV_SQRT_2PI - z * (num + P[4]) / (den + Q[4])) / y;
        // e^{−y²/2} with y = s + t, s = ⌊16 y⌋/16 exact in s², so the rounding of y² does not
        // cost the tail its relative precision.
        let s = (16.0 * y).trunc() / 16.0;
        let rest = (y - s) * (y + s);
        ((-0.5 * s * s).exp() * (-0.5 * rest).exp(), ratio)
    };
    let lower = gauss * ratio;
    let density = INV_SQRT_2PI * gauss;
    if x > 0.0 {
        (1.0 - lower, density)
    } else {
        (lower, density)
    }
}

/// `Φ(x)`.
pub fn cdf(x: f64) -> f64 {
    cdf_and_density(x).0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values: `0.5 erfc(−x/√2)` and `e^{−x²/2}/√(2π)` in 50-digit arithmetic.
    #[test]
    fn matches_reference_values_to_1e_12() {
        let cases: [(f64, f64, f64); 10] = [
            (-0.5, 0.308_537_538_725_986_9, 0.352_065_326_764_299_48),
            (-1.0, 0.158_655_253_931_457_05, 0.241_970_724_519_143_35),
            (-2.5, 0.006_209_665_325_776_135_2, 0.017_528_300_493_568_537),
            (-5.0, 2.866_515_718_791_939_1e-7, 1.486_719_514_734_297_7e-6),
            (-5.7, 5.990_371_401_063_534_4e-9, 3.513_955_094_820_437_2e-8),
            (
                -10.0,
                7.619_853_024_160_526_1e-24,
                7.694_598_626_706_419_3e-23,
            ),
            (
                -20.0,
                2.753_624_118_606_233_7e-89,
                5.520_948_362_159_763_2e-88,
            ),
            (
                -30.0,
                4.906_713_927_148_187_1e-198,
                1.473_646_134_878_547_5e-196,
            ),
            (
                -37.5,
                4.605_353_009_581_954_8e-308,
                1.728_233_732_284_105_2e-306,
            ),
            (0.3, 0.617_911_422_188_952_64, 0.381_387_815_460_524_09),
        ];
        for (x, p, d) in cases {
            let (cp, cd) = cdf_and_density(x);
            assert!((cp / p - 1.0).abs() < 1e-12, "Φ({x}) = {cp:e}, not {p:e}");
            assert!((cd / d - 1.0).abs() < 1e-12, "φ({x}) = {cd:e}, not {d:e}");
            let (up, ud) = cdf_and_density(-x);
            assert!(((1.0 - up) - p).abs() <= 1e-16 + 1e-12 * p, "Φ({})", -x);
            assert_eq!(ud, cd, "φ is even");
        }
    }

    /// Against statrs' `erfc` on a dense grid, where both are good (statrs to about 1e-10
    /// relative in the far tail), and monotone.
    #[test]
    fn agrees_with_statrs_and_is_monotone() {
        let mut previous = 0.0;
        for k in 0..=80_000 {
            let x = -40.0 + 1e-3 * k as f64;
            let (p, d) = cdf_and_density(x);
            let reference = 0.5 * statrs::function::erf::erfc(-x / std::f64::consts::SQRT_2);
            let density = (-0.5 * x * x).exp() * INV_SQRT_2PI;
            assert!(
                (p - reference).abs() <= 1e-15 + 1e-9 * reference,
                "{x}: {p:e} {reference:e}"
            );
            assert!((d - density).abs() <= 1e-300 + 1e-12 * density, "{x}");
            assert!(p >= previous, "{x}: Φ fell");
            previous = p;
        }
        assert_eq!(cdf(-1e3), 0.0);
        assert_eq!(cdf(1e3), 1.0);
        assert!(cdf(f64::NAN).is_nan());
    }
}
