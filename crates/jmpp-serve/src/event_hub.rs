//! The event stream's hub: every published event goes to a bounded replay buffer and to the
//! clients following the stream, each through a bounded queue.
//!
//! A client that reconnects with `Last-Event-ID: N` gets the buffered events after `N`, then
//! the live ones, without a gap or a repeat (the buffer is read and the client subscribed
//! under one lock, the one publishing takes). Events older than the buffer are gone: the
//! client is told how many it missed. A client that stops reading falls behind its queue and
//! loses the oldest events (counted), and publishing never waits for it
//! (`tokio::sync::broadcast`, whose receivers lag instead of blocking the sender).

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use tokio::sync::broadcast;

/// One event as the stream sends it: its sequence number, its kind (for filtering) and its
/// JSON text (the line `jmpp live` writes).
#[derive(Clone, Debug, PartialEq)]
pub struct StreamEvent {
    /// The engine's sequence number, the SSE `id`.
    pub seq: u64,
    /// The event's `kind` (`state`, `class`, …).
    pub kind: &'static str,
    /// The event as JSON.
    pub json: Arc<str>,
}

/// Where a new client starts.
#[derive(Debug)]
pub struct Subscription {
    /// One past the newest event published when the client subscribed.
    pub next_seq: u64,
    /// Buffered events after the client's last id, oldest first.
    pub backlog: Vec<Arc<StreamEvent>>,
    /// Events the client asked for that are no longer buffered.
    pub missed: u64,
    /// The live events after the backlog.
    pub live: broadcast::Receiver<Arc<StreamEvent>>,
}

struct Buffer {
    events: VecDeque<Arc<StreamEvent>>,
    capacity: usize,
    /// One past the newest sequence number published.
    next_seq: u64,
}

/// The hub.
pub struct EventHub {
    buffer: Mutex<Buffer>,
    sender: broadcast::Sender<Arc<StreamEvent>>,
}

impl EventHub {
    /// A hub keeping the newest `replay` events for reconnecting clients, each client's queue
    /// holding at most `client_queue` events (both at least 1).
    pub fn new(replay: usize, client_queue: usize) -> Self {
        let (sender, _) = broadcast::channel(client_queue.max(1));
        EventHub {
            buffer: Mutex::new(Buffer {
                events: VecDeque::with_capacity(replay.clamp(1, 1 << 16)),
                capacity: replay.max(1),
                next_seq: 0,
            }),
            sender,
        }
    }

    /// Publish events, in sequence order.
    pub fn publish(&self, events: impl IntoIterator<Item = StreamEvent>) {
        let mut buffer = self.buffer.lock().expect("hub lock");
        for e in events {
            let e = Arc::new(e);
            if buffer.events.len() == buffer.capacity {
                buffer.events.pop_front();
            }
            buffer.next_seq = e.seq + 1;
            buffer.events.push_back(e.clone());
            // No receivers is not an error: nobody is following the stream.
            let _ = self.sender.send(e);
        }
    }

    /// Follow the stream after `last_id` (`None`: from the next event on).
    pub fn subscribe(&self, last_id: Option<u64>) -> Subscription {
        let buffer = self.buffer.lock().expect("hub lock");
        let live = self.sender.subscribe();
        let Some(last) = last_id else {
            return Subscription {
                next_seq: buffer.next_seq,
                backlog: Vec::new(),
                missed: 0,
                live,
            };
        };
        let backlog: Vec<Arc<StreamEvent>> = buffer
            .events
            .iter()
            .filter(|e| e.seq > last)
            .cloned()
            .collect();
        let first_kept = buffer.events.front().map(|e| e.seq);
        let missed = match first_kept {
            Some(first) if first > last + 1 => first - last - 1,
            _ => 0,
        };
        Subscription {
            next_seq: buffer.next_seq,
            backlog,
            missed,
            live,
        }
    }

    /// One past the newest sequence number published (0 before any).
    pub fn next_seq(&self) -> u64 {
        self.buffer.lock().expect("hub lock").next_seq
    }

    /// Clients following the stream now.
    pub fn clients(&self) -> usize {
        self.sender.receiver_count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn event(seq: u64) -> StreamEvent {
        StreamEvent {
            seq,
            kind: "state",
            json: Arc::from(format!("{{\"seq\":{seq}}}")),
        }
    }

    /// A client reconnecting with its last id gets what followed, from the buffer then live,
    /// each event once; one asking for more than the buffer holds is told how many it missed.
    #[test]
    fn a_reconnecting_client_misses_nothing_still_buffered() {
        let hub = EventHub::new(4, 16);
        hub.publish((0..6).map(event)); // the buffer keeps 2..=5
        let mut s = hub.subscribe(Some(3));
        assert_eq!(
            s.backlog.iter().map(|e| e.seq).collect::<Vec<_>>(),
            vec![4, 5]
        );
        assert_eq!(s.missed, 0);
        hub.publish([event(6)]);
        assert_eq!(s.live.try_recv().unwrap().seq, 6);
        assert!(s.live.try_recv().is_err());

        // The buffer now keeps 3..=6: events 1 and 2 are gone.
        let s = hub.subscribe(Some(0));
        assert_eq!(s.backlog.first().unwrap().seq, 3);
        assert_eq!(s.missed, 2);
        let s = hub.subscribe(None);
        assert!(s.backlog.is_empty());
    }

    /// A client that does not read loses the oldest events beyond its queue, and publishing
    /// goes on; the loss is reported as a count.
    #[test]
    fn a_slow_client_loses_events_and_never_blocks_publishing() {
        let hub = EventHub::new(8, 4);
        let mut s = hub.subscribe(None);
        hub.publish((0..1000).map(event));
        match s.live.try_recv() {
            Err(broadcast::error::TryRecvError::Lagged(n)) => assert_eq!(n, 996),
            other => panic!("expected a lag, got {other:?}"),
        }
        assert_eq!(s.live.try_recv().unwrap().seq, 996);
    }
}
