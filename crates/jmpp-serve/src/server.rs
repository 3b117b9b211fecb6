//! The HTTP server: axum on a tokio runtime of its own thread, so that the engine's host
//! stays synchronous and only calls [`Server::publish`].
//!
//! Endpoints (docs/API.md gives an example response of each):
//!
//! | path | what |
//! |---|---|
//! | `/` | the map page |
//! | `/data/aircraft.json` | live tracks in the readsb/dump1090 layout, jmpp's fields under `jmpp` |
//! | `/data/receiver.json` | dump1090's receiver metadata (the origin as its position) |
//! | `/api/tracks` | every live track's summary |
//! | `/api/tracks/{key}` | one track whole |
//! | `/api/classes` | the classes, their live tracks, births and deaths |
//! | `/api/stats` | the engine's counters |
//! | `/api/events` | server-sent events, `Last-Event-ID` honoured |
//! | `/metrics` | Prometheus text format |
//! | `/basemap.geojson` | the basemap given with `--basemap` |

use crate::event_hub::{EventHub, StreamEvent};
use crate::metrics::Metrics;
use crate::view::LiveView;
use axum::extract::{Path, Query, Request, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::sse::{Event as SseEvent, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use jmpp_engine::event::{EventBody, Stats};
use jmpp_engine::Event;
use serde::Deserialize;
use std::convert::Infallible;
use std::net::SocketAddr;
use std::sync::{Arc, RwLock};
use std::time::{Duration, Instant};

/// The map page, with `/* JMPP_SNAPSHOT */` where a static report puts its data.
pub const MAP_PAGE: &str = include_str!("../page/map.html");

/// How the server runs.
#[derive(Clone, Debug)]
pub struct ServerSettings {
    /// Where to listen.
    pub address: SocketAddr,
    /// Events kept for clients that reconnect with `Last-Event-ID`.
    pub replay: usize,
    /// Events queued per event-stream client before it loses the oldest.
    pub client_queue: usize,
    /// A GeoJSON document drawn under the tracks.
    pub basemap: Option<String>,
}

impl ServerSettings {
    /// Defaults: a replay buffer of 16,384 events, client queues of 4,096.
    pub fn at(address: SocketAddr) -> Self {
        ServerSettings {
            address,
            replay: 16_384,
            client_queue: 4096,
            basemap: None,
        }
    }
}

/// What the handlers share with the engine's host.
struct Shared {
    view: RwLock<LiveView>,
    /// `aircraft.json` and `/api/tracks` as last rendered, with the view's revision then
    /// (polled by map clients, as readsb's is every second: rendered once per change).
    aircraft: DocumentCache,
    tracks: DocumentCache,
    hub: EventHub,
    metrics: Metrics,
    basemap: Option<String>,
    /// Events each client's queue holds (the channel's capacity: a power of two).
    client_queue: usize,
}

/// A running server.
pub struct Server {
    shared: Arc<Shared>,
    address: SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

/// The `kind` of an event as its JSON names it.
pub fn kind_name(body: &EventBody) -> &'static str {
    match body {
        EventBody::State(_) => "state",
        EventBody::Prediction(_) => "prediction",
        EventBody::Profile(_) => "profile",
        EventBody::Class(_) => "class",
        EventBody::ClassBirth(_) => "class_birth",
        EventBody::ClassDeath(_) => "class_death",
        EventBody::TrackEnd(_) => "track_end",
        EventBody::LinkUp(_) => "link_up",
        EventBody::LinkBreakPredicted(_) => "link_break_predicted",
        EventBody::LinkDown(_) => "link_down",
        EventBody::Stats(_) => "stats",
    }
}

impl Server {
    /// Bind `settings.address` and serve `view` from a thread of its own.
    pub fn start(settings: ServerSettings, view: LiveView) -> std::io::Result<Server> {
        let listener = std::net::TcpListener::bind(settings.address)?;
        listener.set_nonblocking(true)?;
        let address = listener.local_addr()?;
        let shared = Arc::new(Shared {
            view: RwLock::new(view),
            aircraft: DocumentCache::default(),
            tracks: DocumentCache::default(),
            hub: EventHub::new(settings.replay, settings.client_queue),
            metrics: Metrics::default(),
            basemap: settings.basemap,
            client_queue: settings.client_queue.max(1).next_power_of_two(),
        });
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .thread_name("jmpp-http")
            .enable_io()
            .enable_time()
            .build()?;
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let app = router(shared.clone());
        let thread = std::thread::Builder::new()
            .name("jmpp-http".into())
            .spawn(move || {
                runtime.block_on(async move {
                    let listener = match tokio::net::TcpListener::from_std(listener) {
                        Ok(l) => l,
                        Err(e) => {
                            eprintln!("http: {e}");
                            return;
                        }
                    };
                    tokio::select! {
                        result = axum::serve(listener, app) => {
                            if let Err(e) = result {
                                eprintln!("http: {e}");
                            }
                        }
                        _ = stopped => {}
                    }
                });
                // Event streams never end by themselves: do not wait for them.
                runtime.shutdown_timeout(Duration::from_millis(200));
            })?;
        Ok(Server {
            shared,
            address,
            stop: Some(stop),
            thread: Some(thread),
        })
    }

    /// The address bound (the port chosen when `:0` was asked).
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// The engine's new events, its counters after them (`None`: unchanged since the last
    /// call that gave them; they are cloned, so a host may give them less often), and when
    /// their observation arrived (for the latency histogram).
    pub fn publish(&self, events: &[Event], stats: Option<&Stats>, arrived: Option<Instant>) {
        let stream: Vec<StreamEvent> = events
            .iter()
            .map(|e| StreamEvent {
                seq: e.seq,
                kind: kind_name(&e.body),
                json: Arc::from(serde_json::to_string(e).expect("serialisable")),
            })
            .collect();
        if !events.is_empty() || stats.is_some() {
            let mut view = self.shared.view.write().expect("view lock");
            for e in events {
                view.apply(e);
            }
            if let Some(stats) = stats {
                view.set_stats(stats.clone());
                self.shared
                    .metrics
                    .observe_ingest(Instant::now(), stats.observations);
            }
        }
        if !events.is_empty() {
            // The view first, so that a client told of an event finds it in the API.
            self.shared.hub.publish(stream);
            if let Some(arrived) = arrived {
                self.shared.metrics.observe_latency(arrived.elapsed());
            }
        }
    }

    /// Change the view (a feed's first position sets the origin, say).
    pub fn with_view(&self, change: impl FnOnce(&mut LiveView)) {
        change(&mut self.shared.view.write().expect("view lock"));
    }

    /// Read the view.
    pub fn read_view<T>(&self, read: impl FnOnce(&LiveView) -> T) -> T {
        read(&self.shared.view.read().expect("view lock"))
    }

    /// Stop serving.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.shutdown();
    }
}

fn router(shared: Arc<Shared>) -> Router {
    Router::new()
        .route("/", get(page))
        .route("/index.html", get(page))
        .route("/data/aircraft.json", get(aircraft))
        .route("/data/receiver.json", get(receiver))
        .route("/api/tracks", get(tracks))
        .route("/api/tracks/{key}", get(track))
        .route("/api/classes", get(classes))
        .route("/api/stats", get(stats))
        .route("/api/events", get(events))
        .route("/metrics", get(metrics))
        .route("/basemap.geojson", get(basemap))
        .fallback(not_found)
        .layer(axum::middleware::from_fn_with_state(
            shared.clone(),
            count_rejected,
        ))
        .with_state(shared)
}

async fn count_rejected(
    State(shared): State<Arc<Shared>>,
    request: Request,
    next: Next,
) -> Response {
    let response = next.run(request).await;
    if response.status().is_client_error() {
        shared.metrics.count_rejected();
    }
    response
}

fn json(text: String) -> Response {
    (
        [
            (
                header::CONTENT_TYPE,
                HeaderValue::from_static("application/json"),
            ),
            (header::CACHE_CONTROL, HeaderValue::from_static("no-cache")),
        ],
        text,
    )
        .into_response()
}

fn error(status: StatusCode, message: &str) -> Response {
    let body = serde_json::json!({ "error": message }).to_string();
    (
        status,
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        body,
    )
        .into_response()
}

async fn not_found() -> Response {
    error(StatusCode::NOT_FOUND, "no such endpoint")
}

async fn page() -> Response {
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("text/html; charset=utf-8"),
        )],
        MAP_PAGE,
    )
        .into_response()
}

/// A document rendered from the view, kept until the view changes.
#[derive(Default)]
struct DocumentCache(std::sync::Mutex<Option<(u64, Arc<str>)>>);

impl DocumentCache {
    /// The document at the view's revision now: the kept one, or `render`ed and kept.
    fn get(&self, view: &RwLock<LiveView>, render: impl Fn(&LiveView) -> String) -> Response {
        let revision = view.read().expect("view lock").revision();
        let kept = self
            .0
            .lock()
            .expect("cache lock")
            .as_ref()
            .filter(|(r, _)| *r == revision)
            .map(|(_, text)| text.clone());
        let text = match kept {
            Some(text) => text,
            None => {
                let (revision, text) = {
                    let view = view.read().expect("view lock");
                    (view.revision(), Arc::<str>::from(render(&view)))
                };
                *self.0.lock().expect("cache lock") = Some((revision, text.clone()));
                text
            }
        };
        (
            [
                (
                    header::CONTENT_TYPE,
                    HeaderValue::from_static("application/json"),
                ),
                (header::CACHE_CONTROL, HeaderValue::from_static("no-cache")),
            ],
            axum::body::Body::from(axum::body::Bytes::from_owner(ArcText(text))),
        )
            .into_response()
    }
}

async fn aircraft(State(shared): State<Arc<Shared>>) -> Response {
    shared.aircraft.get(&shared.view, LiveView::aircraft_json)
}

/// Shared text as a response body without copying it.
struct ArcText(Arc<str>);

impl AsRef<[u8]> for ArcText {
    fn as_ref(&self) -> &[u8] {
        self.0.as_bytes()
    }
}

async fn receiver(State(shared): State<Arc<Shared>>) -> Response {
    json(shared.view.read().expect("view lock").receiver_json())
}

async fn tracks(State(shared): State<Arc<Shared>>) -> Response {
    shared.tracks.get(&shared.view, LiveView::tracks_json)
}

async fn track(State(shared): State<Arc<Shared>>, Path(key): Path<String>) -> Response {
    match shared.view.read().expect("view lock").track_json(&key) {
        Some(text) => json(text),
        None => error(StatusCode::NOT_FOUND, "no live track with this key"),
    }
}

async fn classes(State(shared): State<Arc<Shared>>) -> Response {
    json(shared.view.read().expect("view lock").classes_json())
}

async fn stats(State(shared): State<Arc<Shared>>) -> Response {
    json(shared.view.read().expect("view lock").stats_json())
}

async fn metrics(State(shared): State<Arc<Shared>>) -> Response {
    let (stats, live) = {
        let view = shared.view.read().expect("view lock");
        (view.stats().clone(), view.live_tracks())
    };
    let text = shared
        .metrics
        .render(&stats, live, shared.hub.clients(), shared.hub.next_seq());
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("text/plain; version=0.0.4"),
        )],
        text,
    )
        .into_response()
}

async fn basemap(State(shared): State<Arc<Shared>>) -> Response {
    match &shared.basemap {
        Some(text) => (
            [(
                header::CONTENT_TYPE,
                HeaderValue::from_static("application/geo+json"),
            )],
            text.clone(),
        )
            .into_response(),
        None => error(
            StatusCode::NOT_FOUND,
            "no basemap was given (--basemap FILE.geojson)",
        ),
    }
}

/// `/api/events` query: where to start (for clients that cannot set `Last-Event-ID`, such as
/// a first `EventSource` after a snapshot), and which kinds to send.
#[derive(Deserialize)]
struct EventsQuery {
    last_event_id: Option<u64>,
    /// Comma-separated kinds (`state,class`); all when absent.
    kinds: Option<String>,
}

async fn events(
    State(shared): State<Arc<Shared>>,
    headers: HeaderMap,
    query: Result<Query<EventsQuery>, axum::extract::rejection::QueryRejection>,
) -> Response {
    let Ok(Query(query)) = query else {
        return error(
            StatusCode::BAD_REQUEST,
            "bad query: last_event_id is a sequence number, kinds a comma-separated list",
        );
    };
    let header_id = match headers.get("last-event-id") {
        None => None,
        Some(v) => match v.to_str().ok().and_then(|s| s.trim().parse::<u64>().ok()) {
            Some(id) => Some(id),
            None => {
                return error(
                    StatusCode::BAD_REQUEST,
                    "Last-Event-ID is not a sequence number",
                )
            }
        },
    };
    // The header (a reconnection) wins over the query (the first connection).
    let last_id = header_id.or(query.last_event_id);
    let kinds: Option<Vec<String>> = query
        .kinds
        .map(|k| k.split(',').map(|s| s.trim().to_string()).collect());
    if let Some(kinds) = &kinds {
        if let Some(bad) = kinds.iter().find(|k| !KINDS.contains(&k.as_str())) {
            return error(
                StatusCode::BAD_REQUEST,
                &format!("unknown event kind {bad:?}; kinds are {}", KINDS.join(", ")),
            );
        }
    }
    let subscription = shared.hub.subscribe(last_id);
    // Sent so far, for `/metrics`: what the client had, or everything before now.
    let start = match last_id {
        Some(id) => (id + 1).min(subscription.next_seq),
        None => subscription.next_seq,
    };
    let (client, delivered) = shared.metrics.client_connected(start);
    let state = StreamState {
        backlog: subscription.backlog.into_iter(),
        missed: subscription.missed,
        live: subscription.live,
        kinds,
        shared: shared.clone(),
        client,
        delivered,
        queue: shared.client_queue,
    };
    let stream = futures_util::stream::unfold(state, |mut s| async move {
        let e = s.next().await?;
        Some((Ok::<_, Infallible>(e), s))
    });
    Sse::new(stream)
        .keep_alive(KeepAlive::new().interval(Duration::from_secs(15)))
        .into_response()
}

/// Every event kind.
const KINDS: [&str; 11] = [
    "state",
    "prediction",
    "profile",
    "class",
    "class_birth",
    "class_death",
    "track_end",
    "link_up",
    "link_break_predicted",
    "link_down",
    "stats",
];

struct StreamState {
    backlog: std::vec::IntoIter<Arc<StreamEvent>>,
    missed: u64,
    live: tokio::sync::broadcast::Receiver<Arc<StreamEvent>>,
    kinds: Option<Vec<String>>,
    shared: Arc<Shared>,
    client: u64,
    /// One past the last event sent, for `/metrics`.
    delivered: Arc<std::sync::atomic::AtomicU64>,
    /// The queue's length (what the channel holds per receiver).
    queue: usize,
}

impl Drop for StreamState {
    fn drop(&mut self) {
        // What was published beyond the queue while the client was not reading is lost.
        let lost = self.live.len().saturating_sub(self.queue) as u64;
        self.shared.metrics.client_gone(self.client, lost);
    }
}

impl StreamState {
    fn wanted(&self, e: &StreamEvent) -> bool {
        self.kinds
            .as_ref()
            .is_none_or(|k| k.iter().any(|k| k == e.kind))
    }

    /// The next SSE event: first a `resync` if events were missed (the client should fetch
    /// `/api/tracks` again), then the backlog, then the live events.
    async fn next(&mut self) -> Option<SseEvent> {
        use tokio::sync::broadcast::error::RecvError;
        loop {
            if self.missed > 0 {
                let missed = std::mem::take(&mut self.missed);
                return Some(
                    SseEvent::default()
                        .event("resync")
                        .data(format!("{{\"missed\":{missed}}}")),
                );
            }
            let e = match self.backlog.next() {
                Some(e) => e,
                None => match self.live.recv().await {
                    Ok(e) => e,
                    Err(RecvError::Lagged(n)) => {
                        self.shared.metrics.count_dropped(self.client, n);
                        self.missed = n;
                        continue;
                    }
                    Err(RecvError::Closed) => return None,
                },
            };
            self.delivered
                .store(e.seq + 1, std::sync::atomic::Ordering::Relaxed);
            if self.wanted(&e) {
                return Some(
                    SseEvent::default()
                        .id(e.seq.to_string())
                        .event(e.kind)
                        .data(&*e.json),
                );
            }
        }
    }
}
