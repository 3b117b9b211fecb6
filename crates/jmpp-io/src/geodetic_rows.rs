//! Geodetic rows as the readers produce them, before conversion to a local frame: the
//! shape shared by the geodetic CSV reader and the ADS-B decoders.

/// One geodetic row before conversion to the local frame: time, and latitude, longitude
/// (degrees) and height (m, `None` when unknown), or no position (a missing observation).
#[derive(Debug)]
pub(crate) struct GeodeticRow {
    pub(crate) t: f64,
    pub(crate) position: Option<(f64, f64, Option<f64>)>,
}

/// A track of geodetic rows, from a geodetic CSV or an ADS-B decoder.
#[derive(Debug)]
pub(crate) struct GeodeticTrack {
    pub(crate) id: String,
    pub(crate) rows: Vec<GeodeticRow>,
    pub(crate) attributes: Vec<(String, String)>,
}
