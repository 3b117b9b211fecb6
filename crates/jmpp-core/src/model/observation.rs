//! The one observation type that flows from every source (simulator, CSV, ADS-B) into the
//! filters: a time, and a position measurement that may be missing (intermittent observations,
//! the paper's rate `r`) or horizontal only (AIS reports no altitude).

use crate::model::geodesy::FrameChange;
use nalgebra::Vector3;

/// Which position axes a measurement observes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ObservedAxes {
    /// x, y and z.
    All,
    /// x and y only: z is not measured (e.g. AIS ships, 2D scenarios).
    Horizontal,
}

/// A position measurement `z(k) = H x(k) + ζ(k)` in the local East-North-Up frame (m).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Measurement {
    /// Measured position; `position.z` is ignored when `axes` is [`ObservedAxes::Horizontal`].
    pub position: Vector3<f64>,
    /// Which axes are observed.
    pub axes: ObservedAxes,
}

impl Measurement {
    /// A full 3D position measurement.
    pub fn full(x: f64, y: f64, z: f64) -> Self {
        Measurement {
            position: Vector3::new(x, y, z),
            axes: ObservedAxes::All,
        }
    }

    /// A horizontal-only measurement.
    pub fn horizontal(x: f64, y: f64) -> Self {
        Measurement {
            position: Vector3::new(x, y, 0.0),
            axes: ObservedAxes::Horizontal,
        }
    }

    /// The same measurement in another ENU frame ([`FrameChange`]). A horizontal-only
    /// measurement is moved as the point at height 0 of its frame, and stays horizontal-only.
    pub fn in_frame(&self, change: &FrameChange) -> Measurement {
        let z = match self.axes {
            ObservedAxes::All => self.position.z,
            ObservedAxes::Horizontal => 0.0,
        };
        let p = change.position(&[self.position.x, self.position.y, z]);
        Measurement {
            position: Vector3::new(p[0], p[1], p[2]),
            axes: self.axes,
        }
    }

    /// Number of measured axes (3 or 2).
    #[inline]
    pub fn observed_axis_count(&self) -> usize {
        match self.axes {
            ObservedAxes::All => 3,
            ObservedAxes::Horizontal => 2,
        }
    }
}

/// One row of a track: a time and, when the sensor delivered one, a measurement.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Observation {
    /// Time (s).
    pub t: f64,
    /// The measurement, `None` when the observation is missing.
    pub measurement: Option<Measurement>,
}

/// The rows of one recorded track, in time order, with the attributes its source gave it.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// The track id as written in the file.
    pub id: String,
    /// Its rows.
    pub rows: Vec<Observation>,
    /// Extra columns (beyond the position columns) of the track's first row, e.g. a label.
    pub attributes: Vec<(String, String)>,
    /// The WGS-84 origin of the East-North-Up frame the rows are in, when they came from
    /// geodetic data (one origin for a whole run, or the track's own); `None` for data recorded
    /// in a local frame.
    pub frame_origin: Option<crate::model::geodesy::Geodetic>,
}

impl Track {
    /// Whether every measured row is horizontal-only (no height: a 2D track, e.g. AIS).
    pub fn is_horizontal_only(&self) -> bool {
        self.rows
            .iter()
            .filter_map(|r| r.measurement)
            .all(|m| m.axes == ObservedAxes::Horizontal)
    }
}

/// The typical interval between consecutive rows: the higher median of the intervals
/// ([`crate::numeric::median::median_high`]); 1 s for a track of fewer than two rows.
pub fn median_interval(rows: &[Observation]) -> f64 {
    let mut d: Vec<f64> = rows.windows(2).map(|w| w[1].t - w[0].t).collect();
    crate::numeric::median::median_high(&mut d).unwrap_or(1.0)
}
