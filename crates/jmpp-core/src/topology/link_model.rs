//! When a radio link is up.
//!
//! * [`LinkModel::Disk`]: the nodes are at most `range` metres apart (3D).
//! * [`LinkModel::PathLoss`]: log-distance path loss with log-normal shadowing (Rappaport,
//!   *Wireless Communications: Principles and Practice*, 2nd ed., 2002, §4.9):
//!   `PL(d) = PL(d₀) + 10 n log₁₀(d / d₀) + X`, `X ~ N(0, σ²)` in dB, and the link is up when
//!   the received SNR `P_tx − PL(d) − N` is at least `snr_min`. For one draw of `X` that is a
//!   disk of radius `R(X) = d₀ · 10^((P_tx − N − snr_min − PL(d₀) − X) / (10 n))`, so the link
//!   probability is that of the disk averaged over the shadowing
//!   ([`crate::topology::link_probability::LinkQuadrature::link_probability`]). The shadowing is drawn
//!   independently at each horizon and for each pair.

/// Log-distance path loss with log-normal shadowing; powers in dBm, losses and SNR in dB.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PathLoss {
    /// Transmit power (dBm).
    pub transmit_power: f64,
    /// Noise power at the receiver (dBm).
    pub noise_power: f64,
    /// Least SNR for the link to be up (dB).
    pub snr_min: f64,
    /// Path loss at the reference distance (dB).
    pub reference_loss: f64,
    /// Reference distance `d₀` (m).
    pub reference_distance: f64,
    /// Path-loss exponent `n` (2 in free space; 2.7–3.5 urban; Rappaport Table 4.2).
    pub exponent: f64,
    /// Shadowing standard deviation `σ` (dB).
    pub shadowing: f64,
}

impl PathLoss {
    /// The range (m) at which the SNR equals `snr_min` for a shadowing draw `x` (dB).
    pub fn range_at(&self, x: f64) -> f64 {
        let margin =
            self.transmit_power - self.noise_power - self.snr_min - self.reference_loss - x;
        self.reference_distance * 10f64.powf(margin / (10.0 * self.exponent))
    }

    /// Check the settings: finite, positive distances, exponent and spread.
    pub fn validate(&self) -> Result<(), String> {
        let all = [
            self.transmit_power,
            self.noise_power,
            self.snr_min,
            self.reference_loss,
            self.reference_distance,
            self.exponent,
            self.shadowing,
        ];
        if all.iter().any(|v| !v.is_finite()) {
            return Err("path-loss settings must be finite".into());
        }
        if self.reference_distance <= 0.0 || self.exponent <= 0.0 || self.shadowing < 0.0 {
            return Err(
                "the reference distance and exponent must be positive, the shadowing ≥ 0".into(),
            );
        }
        Ok(())
    }
}

/// When a link is up.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum LinkModel {
    /// Within `range` metres (3D).
    Disk {
        /// Range (m).
        range: f64,
    },
    /// Received SNR above a threshold.
    PathLoss(PathLoss),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_range_is_where_the_snr_meets_the_threshold() {
        let p = PathLoss {
            transmit_power: 20.0,
            noise_power: -95.0,
            snr_min: 10.0,
            reference_loss: 40.0,
            reference_distance: 1.0,
            exponent: 2.0,
            shadowing: 6.0,
        };
        let r = p.range_at(0.0);
        let snr = p.transmit_power
            - (p.reference_loss + 10.0 * p.exponent * (r / p.reference_distance).log10())
            - p.noise_power;
        assert!((snr - p.snr_min).abs() < 1e-9, "{snr}");
        // 65 dB of margin at n = 2: 10^(65/20) m.
        assert!((r - 10f64.powf(3.25)).abs() < 1e-6);
        assert!(p.range_at(6.0) < r);
        assert!(p.validate().is_ok());
    }
}
