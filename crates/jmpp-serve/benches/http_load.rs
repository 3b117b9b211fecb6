//! The server under load: 10,000 live tracks, 100 event-stream clients and one that never
//! reads. `cargo bench -p jmpp-serve --bench http_load` prints a Markdown table
//! (docs/BENCHMARKS.md has the figures).
//!
//! * `aircraft.json` and `/api/tracks` with 10,000 tracks of 10 predictions each: time from
//!   sending the request to the last byte of the answer, over 40 requests on loopback;
//! * publishing rounds of a state and a 10-step prediction for every track, in one run:
//!   events per second as fast as it goes with no client, then with one client that never
//!   reads (it must not slow publishing: its queue is bounded and it loses the oldest);
//!   then paced at 20,000 events/s (10,000 tracks at 1 Hz) with 100 clients following the
//!   state events and the stalled one: what the readers received, and what was dropped
//!   (counted in `/metrics`).

use jmpp_core::model::geodesy::Geodetic;
use jmpp_engine::event::{
    Estimate, EventBody, Prediction, PredictionEvent, StateEvent, Stats, TrackName,
};
use jmpp_engine::Event;
use jmpp_serve::server::{Server, ServerSettings};
use jmpp_serve::view::{LiveView, ViewSettings};
use rand::{Rng, SeedableRng};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

const TRACKS: usize = 10_000;
const HORIZONS: usize = 10;
const ROUNDS: usize = 30;
/// The paced phase's rate (events/s).
const PACED: f64 = 20_000.0;
/// The slower paced phase's rate (events/s): 1,000 tracks at 1 Hz.
const SLOW: f64 = 2_000.0;
const CLIENTS: usize = 100;

fn estimate(rng: &mut impl Rng) -> Estimate {
    let mut cov = [[0.0; 6]; 6];
    for (i, row) in cov.iter_mut().enumerate() {
        row[i] = rng.gen_range(1.0..100.0);
    }
    Estimate {
        mean: [
            rng.gen_range(-1e5..1e5),
            rng.gen_range(-1e5..1e5),
            rng.gen_range(0.0..1e4),
            rng.gen_range(-250.0..250.0),
            rng.gen_range(-250.0..250.0),
            rng.gen_range(-10.0..10.0),
        ],
        cov,
    }
}

/// One round: a state and its predictions for every track, at time `t`.
fn round(names: &[TrackName], t: f64, seq: &mut u64, rng: &mut impl Rng) -> Vec<Event> {
    let mut events = Vec::with_capacity(2 * names.len());
    for name in names {
        events.push(Event {
            v: 1,
            seq: *seq,
            t,
            body: EventBody::State(StateEvent {
                name: name.clone(),
                observed: true,
                estimate: estimate(rng),
            }),
        });
        *seq += 1;
        events.push(Event {
            v: 1,
            seq: *seq,
            t,
            body: EventBody::Prediction(PredictionEvent {
                name: name.clone(),
                predictions: (1..=HORIZONS)
                    .map(|h| Prediction {
                        horizon: h,
                        t: t + h as f64,
                        estimate: estimate(rng),
                    })
                    .collect(),
            }),
        });
        *seq += 1;
    }
    events
}

fn get(address: SocketAddr, path: &str) -> (Duration, usize) {
    let start = Instant::now();
    let mut s = TcpStream::connect(address).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut body = Vec::new();
    s.read_to_end(&mut body).unwrap();
    assert!(body.starts_with(b"HTTP/1.1 200"));
    (start.elapsed(), body.len())
}

fn quantiles(mut d: Vec<Duration>) -> (f64, f64, f64) {
    d.sort();
    let ms = |x: Duration| x.as_secs_f64() * 1e3;
    (
        ms(d[d.len() / 2]),
        ms(d[(d.len() * 95).div_ceil(100) - 1]),
        ms(*d.last().unwrap()),
    )
}

/// A client reading the stream, counting `data:` lines until `stop`.
fn reader(address: SocketAddr, received: Arc<AtomicU64>, stop: Arc<AtomicBool>) {
    let mut s = TcpStream::connect(address).unwrap();
    s.set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    write!(
        s,
        "GET /api/events?kinds=state HTTP/1.1\r\nHost: localhost\r\n\r\n"
    )
    .unwrap();
    let mut r = BufReader::new(s);
    let mut line = String::new();
    while !stop.load(Ordering::Relaxed) {
        line.clear();
        match r.read_line(&mut line) {
            Ok(0) => break,
            Ok(_) => {
                if line.starts_with("data:") {
                    received.fetch_add(1, Ordering::Relaxed);
                }
            }
            Err(_) => continue,
        }
    }
}

/// Publish `rounds`, a track's two events at a time, at `pace` events/s (`None`: as fast as
/// it goes); the rate achieved.
fn publish_rate(server: &Server, rounds: &[Vec<Event>], pace: Option<f64>) -> f64 {
    let stats = Stats::default();
    let start = Instant::now();
    let mut n = 0;
    for r in rounds {
        for chunk in r.chunks(2) {
            server.publish(chunk, None, None);
            n += chunk.len();
            if let Some(pace) = pace {
                let due = start + Duration::from_secs_f64(n as f64 / pace);
                if let Some(wait) = due.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                }
            }
        }
    }
    server.publish(&[], Some(&stats), None);
    n as f64 / start.elapsed().as_secs_f64()
}

fn metric(address: SocketAddr, name: &str) -> f64 {
    let mut s = TcpStream::connect(address).unwrap();
    write!(
        s,
        "GET /metrics HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut text = String::new();
    s.read_to_string(&mut text).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("{name} ")))
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN)
}

/// Wait (at most 30 s) until `n` event-stream clients are connected.
fn wait_for_clients(address: SocketAddr, n: f64) {
    let deadline = Instant::now() + Duration::from_secs(30);
    while metric(address, "jmpp_stream_clients") < n && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Wait (at most 30 s) until the readers' count stops growing: they have drained what was
/// queued for them.
fn wait_until_drained(received: &AtomicU64) {
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut last = 0;
    while Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(500));
        let now = received.load(Ordering::Relaxed);
        if now == last && now > 0 {
            break;
        }
        last = now;
    }
}

fn main() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let names: Vec<TrackName> = (0..TRACKS)
        .map(|i| TrackName {
            source: Arc::from("bench"),
            track: Arc::from(format!("{i:06x}")),
        })
        .collect();
    let view = LiveView::new(
        ViewSettings::default(),
        vec!["bench".into()],
        Some(Geodetic {
            lat: 52.3,
            lon: 4.76,
            alt: 0.0,
        }),
        Vec::new(),
    );
    let server = Server::start(ServerSettings::at("127.0.0.1:0".parse().unwrap()), view).unwrap();
    let address = server.address();
    let mut seq = 0;
    let mut table = Vec::new();
    // The first round fills the view: states only, then with their predictions.
    let first = round(&names, 0.0, &mut seq, &mut rng);
    let (states, predictions): (Vec<Event>, Vec<Event>) = first
        .into_iter()
        .partition(|e| matches!(e.body, EventBody::State(_)));
    for (what, events) in [
        ("states only", states),
        ("10-step predictions", predictions),
    ] {
        server.publish(&events, Some(&Stats::default()), None);
        for path in ["/data/aircraft.json", "/api/tracks"] {
            // A change before every request: each one renders the document anew (a live
            // view changes all the time).
            let mut times = Vec::new();
            let mut size = 0;
            for k in 0..20 {
                let one = round(&names[k..k + 1], 0.5, &mut seq, &mut rng);
                server.publish(&one[..1], None, None);
                let (t, n) = get(address, path);
                times.push(t);
                size = n;
            }
            let (median, p95, max) = quantiles(times);
            // No change between requests: the document rendered once is sent.
            let unchanged: Vec<Duration> = (0..20).map(|_| get(address, path).0).collect();
            let (u_median, ..) = quantiles(unchanged);
            table.push(format!(
                "| GET {path}, {TRACKS} tracks, {what} ({:.1} MB) | {median:.1} ms median, {p95:.1} ms p95, {max:.1} ms max; unchanged since the last request {u_median:.1} ms |",
                size as f64 / 1e6
            ));
        }
    }

    let rounds: Vec<Vec<Event>> = (1..=ROUNDS)
        .map(|k| round(&names, k as f64, &mut seq, &mut rng))
        .collect();
    let third = ROUNDS / 3;
    let alone = publish_rate(&server, &rounds[..third], None);
    // The stalled client: asks for the stream and never reads.
    let mut stalled = TcpStream::connect(address).unwrap();
    write!(
        stalled,
        "GET /api/events HTTP/1.1\r\nHost: localhost\r\n\r\n"
    )
    .unwrap();
    wait_for_clients(address, 1.0);
    let with_stalled = publish_rate(&server, &rounds[third..2 * third], None);
    let dropped_stalled = metric(address, "jmpp_stream_dropped_events_total");

    let stop = Arc::new(AtomicBool::new(false));
    let received = Arc::new(AtomicU64::new(0));
    let readers: Vec<_> = (0..CLIENTS)
        .map(|_| {
            let (r, s) = (received.clone(), stop.clone());
            std::thread::spawn(move || reader(address, r, s))
        })
        .collect();
    wait_for_clients(address, (CLIENTS + 1) as f64);
    let paced_rounds = &rounds[2 * third..];
    let paced = publish_rate(&server, paced_rounds, Some(PACED));
    let sent_states = (paced_rounds.len() * TRACKS) as u64;
    // Let the readers drain what is queued.
    wait_until_drained(&received);
    let got = received.load(Ordering::Relaxed);
    let dropped = metric(address, "jmpp_stream_dropped_events_total");
    // The slower phase: 10,000 events (5,000 states) at 2,000 events/s.
    received.store(0, Ordering::Relaxed);
    let slow_round = vec![round(
        &names[..5_000],
        (ROUNDS + 1) as f64,
        &mut seq,
        &mut rng,
    )];
    let slow = publish_rate(&server, &slow_round, Some(SLOW));
    wait_until_drained(&received);
    let got_slow = received.load(Ordering::Relaxed);
    stop.store(true, Ordering::Relaxed);
    for r in readers {
        let _ = r.join();
    }
    drop(stalled);

    table.push(format!(
        "| publish as fast as it goes, no client | {alone:.0} events/s |"
    ));
    table.push(format!(
        "| the same, one client that never reads | {with_stalled:.0} events/s ({:.2}× of no client); {dropped_stalled} events dropped for it |",
        with_stalled / alone
    ));
    table.push(format!(
        "| paced at {PACED:.0} events/s, {CLIENTS} clients following the states + the stalled one | {paced:.0} events/s achieved |"
    ));
    table.push(format!(
        "| state events the {CLIENTS} clients received | {got} of {} ({:.1} %) |",
        sent_states * CLIENTS as u64,
        100.0 * got as f64 / (sent_states * CLIENTS as u64) as f64
    ));
    table.push(format!(
        "| events dropped by then (`jmpp_stream_dropped_events_total`) | {dropped} |"
    ));
    table.push(format!(
        "| paced at {SLOW:.0} events/s ({slow:.0} achieved), the same clients: state events received | {got_slow} of {} ({:.1} %) |",
        5_000 * CLIENTS,
        100.0 * got_slow as f64 / (5_000 * CLIENTS) as f64
    ));
    println!("| workload | result |\n|---|---|");
    for row in table {
        println!("{row}");
    }
    server.stop();
}
