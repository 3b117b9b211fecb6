//! The link expiration time (LET) of Su, Lee & Gerla, *Mobility prediction and routing in ad
//! hoc wireless networks* (Int. J. Network Management, 2001): two nodes at positions `pᵢ`,
//! `pⱼ` moving at constant velocities `vᵢ`, `vⱼ` stay within range `r` of each other for
//!
//! `t = [−(Δp·Δv) + √((Δp·Δv)² − |Δv|²(|Δp|² − r²))] / |Δv|²`,
//!
//! with `Δp = pᵢ − pⱼ` and `Δv = vᵢ − vⱼ`. Their paper writes the 2D form with `a, b, c, d`
//! for the coordinate differences; this is the same root in 3D, as the disk link model of
//! [`crate::topology::link_model`] is a 3D disk.

use nalgebra::Vector3;

/// Seconds until nodes at relative position `dp` (m) and relative velocity `dv` (m/s) are more
/// than `range` apart: 0 when they are already, infinite when they never will be (equal
/// velocities within range).
pub fn link_expiration_time(dp: &Vector3<f64>, dv: &Vector3<f64>, range: f64) -> f64 {
    let c = dp.norm_squared() - range * range;
    if c > 0.0 {
        return 0.0;
    }
    let a = dv.norm_squared();
    if a == 0.0 {
        return f64::INFINITY;
    }
    let b = dp.dot(dv);
    // c ≤ 0, so the discriminant is at least b² and the larger root is ≥ 0.
    (-b + (b * b - a * c).sqrt()) / a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_on_parallel_and_out_of_range() {
        // 100 m apart, closing at 20 m/s then parting: in range until 300 m past, 20 s.
        let t = link_expiration_time(
            &Vector3::new(-100.0, 0.0, 0.0),
            &Vector3::new(20.0, 0.0, 0.0),
            300.0,
        );
        assert!((t - 20.0).abs() < 1e-12, "{t}");
        let parallel = link_expiration_time(&Vector3::new(10.0, 0.0, 0.0), &Vector3::zeros(), 50.0);
        assert_eq!(parallel, f64::INFINITY);
        let apart = link_expiration_time(&Vector3::new(60.0, 0.0, 0.0), &Vector3::zeros(), 50.0);
        assert_eq!(apart, 0.0);
        // The distance at the expiration time is the range.
        let (dp, dv) = (Vector3::new(3.0, -40.0, 7.0), Vector3::new(-2.0, 5.0, 1.5));
        let t = link_expiration_time(&dp, &dv, 120.0);
        assert!(((dp + dv * t).norm() - 120.0).abs() < 1e-9);
    }
}
