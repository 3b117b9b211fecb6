//! `jmpp live --http`: the engine's events into the live map and API of `jmpp-serve`
//! (feature `http`).

use jmpp_core::model::geodesy::Geodetic;
use jmpp_engine::event::Stats;
use jmpp_engine::Event;
use std::net::SocketAddr;
use std::path::Path;
use std::time::{Duration, Instant};

/// The counters go to the view at most this often (they are cloned each time).
const STATS_EVERY: Duration = Duration::from_millis(50);

/// What the server is started with.
pub struct HttpSettings<'a> {
    pub address: SocketAddr,
    pub basemap: Option<&'a Path>,
    pub replay: usize,
    pub client_queue: usize,
    pub sources: Vec<String>,
    pub origin: Option<Geodetic>,
    pub library: Vec<String>,
}

/// A running server, or nothing when the feature is off.
pub struct Http {
    #[cfg(feature = "http")]
    server: jmpp_serve::server::Server,
    #[cfg(feature = "http")]
    stats_at: Option<Instant>,
}

/// Read and check a `--basemap` file: GeoJSON, as text.
pub fn read_basemap(path: &Path) -> anyhow::Result<String> {
    use anyhow::Context;
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading the basemap {}", path.display()))?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        anyhow::anyhow!(
            "{}: line {}, column {}: not JSON: {e}",
            path.display(),
            e.line(),
            e.column()
        )
    })?;
    let kind = value.get("type").and_then(|t| t.as_str()).unwrap_or("");
    anyhow::ensure!(
        [
            "FeatureCollection",
            "Feature",
            "Point",
            "MultiPoint",
            "LineString",
            "MultiLineString",
            "Polygon",
            "MultiPolygon",
            "GeometryCollection"
        ]
        .contains(&kind),
        "{}: field type: {kind:?} is not a GeoJSON type (FeatureCollection, Feature or a geometry)",
        path.display()
    );
    Ok(text)
}

impl Http {
    /// Start serving.
    #[cfg(feature = "http")]
    pub fn start(settings: HttpSettings) -> anyhow::Result<Http> {
        use jmpp_serve::server::{Server, ServerSettings};
        use jmpp_serve::view::{LiveView, ViewSettings};
        let basemap = settings.basemap.map(read_basemap).transpose()?;
        let view = LiveView::new(
            ViewSettings::default(),
            settings.sources,
            settings.origin,
            settings.library,
        );
        let server = Server::start(
            ServerSettings {
                address: settings.address,
                replay: settings.replay,
                client_queue: settings.client_queue,
                basemap,
            },
            view,
        )
        .map_err(|e| anyhow::anyhow!("--http {}: {e}", settings.address))?;
        eprintln!("serving the map on http://{}/", server.address());
        Ok(Http {
            server,
            stats_at: None,
        })
    }

    #[cfg(not(feature = "http"))]
    pub fn start(settings: HttpSettings) -> anyhow::Result<Http> {
        let _ = settings;
        anyhow::bail!("--http needs jmpp built with the `http` feature")
    }

    /// New events, and the engine's counters (`stats` is called at most every 50 ms, and
    /// when `force`).
    #[cfg_attr(not(feature = "http"), allow(unused_variables))]
    pub fn publish(
        &mut self,
        events: &[Event],
        stats: impl FnOnce() -> Stats,
        arrived: Option<Instant>,
        force: bool,
    ) {
        #[cfg(feature = "http")]
        {
            let due = force || self.stats_at.is_none_or(|t| t.elapsed() >= STATS_EVERY);
            let stats = due.then(|| {
                self.stats_at = Some(Instant::now());
                stats()
            });
            self.server.publish(events, stats.as_ref(), arrived);
        }
    }

    /// A track's callsign from its source (ADS-B identification), for `flight`.
    #[cfg_attr(not(feature = "http"), allow(unused_variables))]
    pub fn set_callsign(&self, source: &str, track: &str, callsign: &str) {
        #[cfg(feature = "http")]
        self.server
            .with_view(|v| v.set_callsign(source, track, callsign));
    }

    /// A feed's first position set the ENU origin.
    #[cfg_attr(not(feature = "http"), allow(unused_variables))]
    pub fn set_origin(&self, origin: Geodetic) {
        #[cfg(feature = "http")]
        self.server.with_view(|v| v.set_origin(origin));
    }
}
