//! Live feeds: standard input and TCP clients of dump1090/readsb-style servers (Beast 30005,
//! AVR 30002, SBS-1 30003, or any stream [`crate::stream`] reads), each read on its own thread
//! and decoded as it arrives; what they give goes into one bounded channel
//! ([`FeedMessage`]), so a slow consumer slows the readers instead of growing memory.
//!
//! A TCP feed that cannot connect, or whose peer closes, reconnects after a backoff that starts
//! at [`FeedOptions::backoff`] and doubles up to [`FeedOptions::max_backoff`]; every connection
//! and loss is a message (the consumer reports the gap). Each connection gets a fresh decoder:
//! a stream joined again is joined mid-line or mid-frame, and its partial start is counted as
//! one bad row.

use crate::adsb::AdsbOptions;
use crate::error::Problem;
use crate::stream::{StreamDecoder, StreamFix};
use std::collections::BTreeMap;
use std::io::Read;
use std::net::{TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::SyncSender;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// What a feed says.
#[derive(Debug)]
pub enum FeedMessage {
    /// Fixes decoded from one chunk, and what the chunk held that was skipped, by kind.
    Fixes {
        /// The feed's index.
        feed: usize,
        /// The fixes, in stream order.
        fixes: Vec<StreamFix>,
        /// Rows skipped in this chunk, per kind.
        skipped: Vec<(Problem, u64)>,
    },
    /// Connected (TCP).
    Connected {
        /// The feed's index.
        feed: usize,
    },
    /// The connection was lost, or could not be made (TCP).
    Disconnected {
        /// The feed's index.
        feed: usize,
        /// Why.
        reason: String,
    },
    /// The feed ended (end of input, or asked to stop) and will say nothing more.
    Ended {
        /// The feed's index.
        feed: usize,
    },
}

/// How feeds read.
#[derive(Clone, Copy, Debug)]
pub struct FeedOptions {
    /// ADS-B decoding: receiver reference and start time.
    pub adsb: AdsbOptions,
    /// Reconnect a TCP feed that closes or cannot connect.
    pub reconnect: bool,
    /// First wait before reconnecting.
    pub backoff: Duration,
    /// Longest wait.
    pub max_backoff: Duration,
}

impl Default for FeedOptions {
    fn default() -> Self {
        FeedOptions {
            adsb: AdsbOptions::default(),
            reconnect: true,
            backoff: Duration::from_millis(250),
            max_backoff: Duration::from_secs(30),
        }
    }
}

/// The skipped counts of `decoder` beyond `before`, and `before` brought up to them.
fn skipped_since(
    decoder: &StreamDecoder,
    before: &mut BTreeMap<Problem, usize>,
) -> Vec<(Problem, u64)> {
    skipped_beyond(decoder.report().skipped, before)
}

/// The counts of `now` beyond `before`, and `before` brought up to `now`.
fn skipped_beyond(
    now: BTreeMap<Problem, usize>,
    before: &mut BTreeMap<Problem, usize>,
) -> Vec<(Problem, u64)> {
    let mut out = Vec::new();
    for (p, &n) in &now {
        let old = before.get(p).copied().unwrap_or(0);
        if n > old {
            out.push((*p, (n - old) as u64));
        }
    }
    *before = now;
    out
}

/// Send what a read gave, when it gave anything; `false` when the consumer is gone.
fn send_fixes(
    tx: &SyncSender<FeedMessage>,
    feed: usize,
    fixes: Vec<StreamFix>,
    skipped: Vec<(Problem, u64)>,
) -> bool {
    (fixes.is_empty() && skipped.is_empty())
        || tx
            .send(FeedMessage::Fixes {
                feed,
                fixes,
                skipped,
            })
            .is_ok()
}

/// Decode `reader` to its end (or until `stop`) into `tx`; `false` when the consumer is gone.
fn pump(
    feed: usize,
    mut reader: impl Read,
    decoder: &mut StreamDecoder,
    tx: &SyncSender<FeedMessage>,
    stop: &AtomicBool,
) -> Result<bool, std::io::Error> {
    let mut buf = vec![0u8; 64 * 1024];
    let mut seen = BTreeMap::new();
    loop {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        let n = match reader.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock
                        | std::io::ErrorKind::TimedOut
                        | std::io::ErrorKind::Interrupted
                ) =>
            {
                continue
            }
            Err(e) => return Err(e),
        };
        let mut fixes = Vec::new();
        decoder.push(&buf[..n], &mut fixes);
        let skipped = skipped_since(decoder, &mut seen);
        if !send_fixes(tx, feed, fixes, skipped) {
            return Ok(false);
        }
    }
    let mut fixes = Vec::new();
    decoder.finish(&mut fixes);
    let skipped = skipped_since(decoder, &mut seen);
    Ok(send_fixes(tx, feed, fixes, skipped))
}

/// Read standard input as feed `feed`.
pub fn spawn_stdin(
    feed: usize,
    options: FeedOptions,
    tx: SyncSender<FeedMessage>,
    stop: Arc<AtomicBool>,
) -> JoinHandle<()> {
    std::thread::spawn(move || {
        let mut decoder = StreamDecoder::new(None, &options.adsb, true);
        let reason = match pump(feed, std::io::stdin().lock(), &mut decoder, &tx, &stop) {
            Ok(_) => None,
            Err(e) => Some(e.to_string()),
        };
        if let Some(reason) = reason {
            let _ = tx.send(FeedMessage::Disconnected { feed, reason });
        }
        let _ = tx.send(FeedMessage::Ended { feed });
    })
}

/// Sleep `d` in short steps; `false` if asked to stop meanwhile.
fn sleep_unless_stopped(d: Duration, stop: &AtomicBool) -> bool {
    let until = Instant::now() + d;
    while Instant::now() < until {
        if stop.load(Ordering::Relaxed) {
            return false;
        }
        std::thread::sleep(Duration::from_millis(20).min(until - Instant::now()));
    }
    !stop.load(Ordering::Relaxed)
}

/// Read `address` (`HOST:PORT`) as a TCP client, as feed `feed`.
pub fn spawn_tcp(
    feed: usize,
    address: String,
    options: FeedOptions,
    tx: SyncSender<FeedMessage>,
    stop: Arc<AtomicBool>,
) -> JoinHandle<()> {
    std::thread::spawn(move || {
        let mut backoff = options.backoff;
        let mut was_down = false;
        loop {
            if stop.load(Ordering::Relaxed) {
                break;
            }
            let connected = address
                .to_socket_addrs()
                .map_err(|e| e.to_string())
                .and_then(|mut a| a.next().ok_or_else(|| "no address".to_string()))
                .and_then(|a| {
                    TcpStream::connect_timeout(&a, Duration::from_secs(2))
                        .map_err(|e| e.to_string())
                });
            match connected {
                Ok(stream) => {
                    was_down = false;
                    backoff = options.backoff;
                    if tx.send(FeedMessage::Connected { feed }).is_err() {
                        return;
                    }
                    let _ = stream.set_read_timeout(Some(Duration::from_millis(100)));
                    let mut decoder = StreamDecoder::new(None, &options.adsb, true);
                    let reason = match pump(feed, &stream, &mut decoder, &tx, &stop) {
                        Ok(false) => return,
                        Ok(true) => "closed by the peer".to_string(),
                        Err(e) => e.to_string(),
                    };
                    if stop.load(Ordering::Relaxed) {
                        break;
                    }
                    if tx.send(FeedMessage::Disconnected { feed, reason }).is_err() {
                        return;
                    }
                }
                Err(reason) => {
                    if !was_down {
                        was_down = true;
                        let reason = format!("cannot connect: {reason}");
                        if tx.send(FeedMessage::Disconnected { feed, reason }).is_err() {
                            return;
                        }
                    }
                }
            }
            if !options.reconnect || !sleep_unless_stopped(backoff, &stop) {
                break;
            }
            backoff = (backoff * 2).min(options.max_backoff);
        }
        let _ = tx.send(FeedMessage::Ended { feed });
    })
}

/// Wall-clock Unix seconds: the receipt time of messages that carry none.
#[cfg(feature = "mavlink")]
fn now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// Read a MAVLink link (`udpin:HOST:PORT`, `udpout:HOST:PORT`, `tcpout:HOST:PORT`, as the
/// `mavlink` crate connects) as feed `feed`: positions of the vehicle (`GLOBAL_POSITION_INT`,
/// or `LOCAL_POSITION_NED` without one) and of the traffic it hears (`ADSB_VEHICLE`), stamped
/// on receipt ([`crate::mavlink`]). On an outgoing link a heartbeat is sent first, as a ground
/// station does, so that the other end learns where to send.
#[cfg(feature = "mavlink")]
pub fn spawn_mavlink(
    feed: usize,
    address: String,
    tx: SyncSender<FeedMessage>,
    stop: Arc<AtomicBool>,
) -> JoinHandle<()> {
    use ::mavlink::dialects::common::{MavMessage, HEARTBEAT_DATA};
    use ::mavlink::MavConnection;
    std::thread::spawn(move || {
        let connection = match ::mavlink::connect::<MavMessage>(&address) {
            Ok(c) => c,
            Err(e) => {
                let reason = format!("cannot connect: {e}");
                let _ = tx.send(FeedMessage::Disconnected { feed, reason });
                let _ = tx.send(FeedMessage::Ended { feed });
                return;
            }
        };
        if tx.send(FeedMessage::Connected { feed }).is_err() {
            return;
        }
        if !address.starts_with("udpin:") {
            let header = ::mavlink::MavHeader {
                system_id: 255,
                component_id: 190,
                sequence: 0,
            };
            let _ = connection.send(&header, &MavMessage::HEARTBEAT(HEARTBEAT_DATA::DEFAULT));
        }
        let mut decoder = crate::mavlink::MavlinkDecoder::new();
        let mut seen = BTreeMap::new();
        while !stop.load(Ordering::Relaxed) {
            let message = match connection.recv() {
                Ok(m) => m,
                Err(::mavlink::error::MessageReadError::Io(e))
                    if e.kind() != std::io::ErrorKind::UnexpectedEof =>
                {
                    let reason = e.to_string();
                    let _ = tx.send(FeedMessage::Disconnected { feed, reason });
                    break;
                }
                Err(::mavlink::error::MessageReadError::Io(_)) => break,
                Err(_) => {
                    if !send_fixes(&tx, feed, Vec::new(), vec![(Problem::Undecodable, 1)]) {
                        return;
                    }
                    continue;
                }
            };
            let fixes: Vec<_> = decoder
                .message(now(), &message.0, &message.1)
                .into_iter()
                .collect();
            let skipped = skipped_beyond(decoder.report.skipped.clone(), &mut seen);
            if !send_fixes(&tx, feed, fixes, skipped) {
                return;
            }
        }
        let _ = tx.send(FeedMessage::Ended { feed });
    })
}
