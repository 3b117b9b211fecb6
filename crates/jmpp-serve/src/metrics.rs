//! `/metrics`: the server's and the engine's counters in the Prometheus text exposition
//! format (version 0.0.4).
//!
//! Ingest rate and event latency are measured on the wall clock (they describe the host, not
//! the data); everything else comes from the engine's counters.

use jmpp_engine::event::Stats;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// One sample of a metric: its labels (`{k="v"}`, or empty) and its value.
type Sample = (String, f64);

/// Upper bounds (s) of the event latency histogram's buckets.
pub const LATENCY_BUCKETS: [f64; 10] = [1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 1.0];

/// The window over which the ingest rate is measured.
const RATE_WINDOW: Duration = Duration::from_secs(10);

#[derive(Default)]
struct Latency {
    buckets: [u64; LATENCY_BUCKETS.len()],
    count: u64,
    sum: f64,
}

/// The server's own counters.
#[derive(Default)]
pub struct Metrics {
    latency: Mutex<Latency>,
    /// `(when, observations)` samples for the ingest rate, oldest first.
    ingest: Mutex<Vec<(Instant, u64)>>,
    /// Events dropped for slow clients, over the run.
    dropped_total: AtomicU64,
    /// Requests answered 4xx.
    rejected: AtomicU64,
    /// Event-stream clients connected over the run.
    clients_total: AtomicU64,
    /// The connected clients, by number.
    clients: Mutex<BTreeMap<u64, Client>>,
}

/// A connected event-stream client.
struct Client {
    /// One past the sequence number of the last event sent to it (its stream stores it).
    delivered: Arc<AtomicU64>,
    /// Events it lost so far.
    dropped: u64,
}

impl Metrics {
    /// The time from an observation's arrival to its events' publication.
    pub fn observe_latency(&self, latency: Duration) {
        let s = latency.as_secs_f64();
        let mut l = self.latency.lock().expect("metrics lock");
        for (bucket, bound) in l.buckets.iter_mut().zip(LATENCY_BUCKETS) {
            if s <= bound {
                *bucket += 1;
            }
        }
        l.count += 1;
        l.sum += s;
    }

    /// The engine's observation count now, for the ingest rate.
    pub fn observe_ingest(&self, now: Instant, observations: u64) {
        let mut samples = self.ingest.lock().expect("metrics lock");
        // One sample per 100 ms is enough for a 10 s window.
        if samples
            .last()
            .is_some_and(|(t, _)| now.duration_since(*t) < Duration::from_millis(100))
        {
            return;
        }
        samples.push((now, observations));
        let keep_from = samples
            .iter()
            .position(|(t, _)| now.duration_since(*t) <= RATE_WINDOW)
            .unwrap_or(samples.len() - 1);
        // Keep one sample older than the window, so the rate spans all of it.
        samples.drain(..keep_from.saturating_sub(1));
    }

    fn ingest_rate(&self) -> f64 {
        let samples = self.ingest.lock().expect("metrics lock");
        match (samples.first(), samples.last()) {
            (Some((t0, n0)), Some((t1, n1))) if t1 > t0 => {
                (n1 - n0) as f64 / t1.duration_since(*t0).as_secs_f64()
            }
            _ => 0.0,
        }
    }

    /// A request was refused (4xx).
    pub fn count_rejected(&self) {
        self.rejected.fetch_add(1, Ordering::Relaxed);
    }

    /// A new event-stream client that has been sent everything before `next_seq`: its number,
    /// and where its stream records how far it has been sent.
    pub fn client_connected(&self, next_seq: u64) -> (u64, Arc<AtomicU64>) {
        let n = self.clients_total.fetch_add(1, Ordering::Relaxed);
        let delivered = Arc::new(AtomicU64::new(next_seq));
        self.clients.lock().expect("metrics lock").insert(
            n,
            Client {
                delivered: delivered.clone(),
                dropped: 0,
            },
        );
        (n, delivered)
    }

    /// Client `client` lost `n` events.
    pub fn count_dropped(&self, client: u64, n: u64) {
        self.dropped_total.fetch_add(n, Ordering::Relaxed);
        if let Some(c) = self.clients.lock().expect("metrics lock").get_mut(&client) {
            c.dropped += n;
        }
    }

    /// Client `client` went away, `lost` events beyond its queue never sent to it.
    pub fn client_gone(&self, client: u64, lost: u64) {
        self.dropped_total.fetch_add(lost, Ordering::Relaxed);
        self.clients.lock().expect("metrics lock").remove(&client);
    }

    /// Events dropped for slow clients so far.
    pub fn dropped_total(&self) -> u64 {
        self.dropped_total.load(Ordering::Relaxed)
    }

    /// The exposition text: the engine's `stats`, the live tracks, the stream's clients and
    /// the next sequence number it will publish (for how far behind each client is).
    pub fn render(
        &self,
        stats: &Stats,
        live_tracks: usize,
        clients: usize,
        next_seq: u64,
    ) -> String {
        let mut out = String::with_capacity(4096);
        let one = |v: f64| vec![(String::new(), v)];
        write_metric(
            &mut out,
            "jmpp_observations_total",
            "counter",
            "Observations pushed into the engine.",
            &one(stats.observations as f64),
        );
        write_metric(
            &mut out,
            "jmpp_ingest_observations_per_second",
            "gauge",
            "Observations per second of wall-clock time over the last 10 s.",
            &one(self.ingest_rate()),
        );
        write_metric(
            &mut out,
            "jmpp_states_total",
            "counter",
            "Filtered states made.",
            &one(stats.states as f64),
        );
        write_metric(
            &mut out,
            "jmpp_live_tracks",
            "gauge",
            "Tracks live now.",
            &one(live_tracks as f64),
        );
        write_metric(
            &mut out,
            "jmpp_tracks_started_total",
            "counter",
            "Tracks started.",
            &one(stats.tracks_started as f64),
        );
        let mut dropped_rows = vec![
            (r#"{reason="late"}"#.to_string(), stats.late as f64),
            (
                r#"{reason="exact_duplicate"}"#.to_string(),
                stats.exact_duplicates as f64,
            ),
            (
                r#"{reason="duplicate_time"}"#.to_string(),
                stats.duplicate_times as f64,
            ),
            (
                r#"{reason="non_finite"}"#.to_string(),
                stats.non_finite as f64,
            ),
            (
                r#"{reason="evicted"}"#.to_string(),
                stats.rows_evicted as f64,
            ),
        ];
        dropped_rows.sort_by(|a, b| a.0.cmp(&b.0));
        write_metric(
            &mut out,
            "jmpp_rows_dropped_total",
            "counter",
            "Observations the engine did not filter, by reason.",
            &dropped_rows,
        );
        write_metric(
            &mut out,
            "jmpp_skipped_input_total",
            "counter",
            "Input the sources skipped (bad frames and rows, frames without a position), by kind.",
            &labelled("kind", &stats.skipped_input),
        );
        write_metric(
            &mut out,
            "jmpp_feed_events_total",
            "counter",
            "Feed connections and disconnections.",
            &labelled("event", &stats.feeds),
        );
        {
            let l = self.latency.lock().expect("metrics lock");
            let _ = writeln!(
                out,
                "# HELP jmpp_event_latency_seconds From an observation's arrival to its events' \
                 publication on the stream."
            );
            let _ = writeln!(out, "# TYPE jmpp_event_latency_seconds histogram");
            for (bound, n) in LATENCY_BUCKETS.iter().zip(l.buckets) {
                let _ = writeln!(
                    out,
                    "jmpp_event_latency_seconds_bucket{{le=\"{bound}\"}} {n}"
                );
            }
            let _ = writeln!(
                out,
                "jmpp_event_latency_seconds_bucket{{le=\"+Inf\"}} {}",
                l.count
            );
            let _ = writeln!(out, "jmpp_event_latency_seconds_sum {}", l.sum);
            let _ = writeln!(out, "jmpp_event_latency_seconds_count {}", l.count);
        }
        write_metric(
            &mut out,
            "jmpp_stream_clients",
            "gauge",
            "Event-stream clients connected now.",
            &[(String::new(), clients as f64)],
        );
        write_metric(
            &mut out,
            "jmpp_stream_clients_total",
            "counter",
            "Event-stream clients connected over the run.",
            &[(
                String::new(),
                self.clients_total.load(Ordering::Relaxed) as f64,
            )],
        );
        write_metric(
            &mut out,
            "jmpp_stream_dropped_events_total",
            "counter",
            "Events dropped for event-stream clients that fell behind their queue.",
            &[(String::new(), self.dropped_total() as f64)],
        );
        let (behind, dropping): (Vec<Sample>, Vec<Sample>) = self
            .clients
            .lock()
            .expect("metrics lock")
            .iter()
            .map(|(n, c)| {
                let label = format!("{{client=\"{n}\"}}");
                let sent = c.delivered.load(Ordering::Relaxed);
                (
                    (label.clone(), next_seq.saturating_sub(sent) as f64),
                    (label, c.dropped as f64),
                )
            })
            .unzip();
        write_metric(
            &mut out,
            "jmpp_stream_client_behind_events",
            "gauge",
            "Events published and not yet sent, per connected client (beyond its queue they are lost).",
            &behind,
        );
        write_metric(
            &mut out,
            "jmpp_stream_client_dropped_events",
            "gauge",
            "Events each connected client has lost so far (counted when it next reads).",
            &dropping,
        );
        write_metric(
            &mut out,
            "jmpp_http_rejected_total",
            "counter",
            "HTTP requests answered with a 4xx status.",
            &[(String::new(), self.rejected.load(Ordering::Relaxed) as f64)],
        );
        out
    }
}

/// One metric family: its HELP and TYPE lines, then a line per sample.
fn write_metric(out: &mut String, name: &str, kind: &str, help: &str, samples: &[Sample]) {
    let _ = writeln!(out, "# HELP {name} {help}");
    let _ = writeln!(out, "# TYPE {name} {kind}");
    for (labels, value) in samples {
        let _ = writeln!(out, "{name}{labels} {value}");
    }
}

/// A counter map as samples labelled `key="…"`.
fn labelled(key: &str, counts: &BTreeMap<String, u64>) -> Vec<Sample> {
    counts
        .iter()
        .map(|(k, v)| (format!("{{{key}=\"{}\"}}", label_value(k)), *v as f64))
        .collect()
}

/// A label value with `\`, `"` and newlines escaped, as the format requires.
fn label_value(v: &str) -> String {
    v.replace('\\', r"\\")
        .replace('"', "\\\"")
        .replace('\n', r"\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every sample line is `name{labels} value` with a finite value, every metric has HELP
    /// and TYPE, histogram buckets are cumulative and end at the count.
    #[test]
    fn the_exposition_is_well_formed() {
        let m = Metrics::default();
        for us in [5, 50, 500, 5000] {
            m.observe_latency(Duration::from_micros(us));
        }
        let (client, sent) = m.client_connected(0);
        sent.store(3, Ordering::Relaxed);
        m.count_dropped(client, 7);
        let mut stats = Stats {
            observations: 12,
            ..Default::default()
        };
        stats.skipped_input.insert("bad \"frame\"".into(), 3);
        let text = m.render(&stats, 2, 1, 10);
        let mut typed = std::collections::BTreeSet::new();
        for line in text.lines() {
            if let Some(rest) = line.strip_prefix("# TYPE ") {
                typed.insert(rest.split(' ').next().unwrap().to_string());
                continue;
            }
            if line.starts_with("# HELP ") {
                continue;
            }
            let (name, value) = line.rsplit_once(' ').unwrap();
            assert!(value.parse::<f64>().unwrap().is_finite(), "{line}");
            let base = name.split('{').next().unwrap();
            let family = base
                .trim_end_matches("_bucket")
                .trim_end_matches("_sum")
                .trim_end_matches("_count");
            assert!(typed.contains(family), "{line} has no TYPE");
        }
        assert!(text.contains("jmpp_observations_total 12\n"));
        assert!(text.contains(r#"jmpp_skipped_input_total{kind="bad \"frame\""} 3"#));
        assert!(text.contains("jmpp_event_latency_seconds_bucket{le=\"0.0001\"} 2\n"));
        assert!(text.contains("jmpp_event_latency_seconds_bucket{le=\"+Inf\"} 4\n"));
        assert!(text.contains("jmpp_stream_client_dropped_events{client=\"0\"} 7\n"));
        assert!(text.contains("jmpp_stream_dropped_events_total 7\n"));
        assert!(text.contains("jmpp_stream_client_behind_events{client=\"0\"} 7\n"));
    }
}
