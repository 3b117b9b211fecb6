//! What a live source has delivered so far: bytes, frames (lines or Mode S frames, bad ones
//! included) and positions, counted by the readers as they go, for a progress display while a
//! command listens to a feed.

use std::sync::atomic::{AtomicU64, Ordering};

/// Counters shared between a reader and whoever shows them (relaxed atomics: a display needs
/// no ordering).
#[derive(Debug, Default)]
pub struct Received {
    bytes: AtomicU64,
    frames: AtomicU64,
    positions: AtomicU64,
}

impl Received {
    /// Bytes received so far.
    pub fn bytes(&self) -> u64 {
        self.bytes.load(Ordering::Relaxed)
    }

    /// Frames or lines read so far (0 for a layout the readers do not count frames of, such as
    /// CSV).
    pub fn frames(&self) -> u64 {
        self.frames.load(Ordering::Relaxed)
    }

    /// Positions decoded so far.
    pub fn positions(&self) -> u64 {
        self.positions.load(Ordering::Relaxed)
    }

    /// `n` more bytes arrived.
    pub fn add_bytes(&self, n: u64) {
        self.bytes.fetch_add(n, Ordering::Relaxed);
    }

    /// A reader's running totals: frames read and positions used.
    pub fn set_counts(&self, frames: u64, positions: u64) {
        self.frames.store(frames, Ordering::Relaxed);
        self.positions.store(positions, Ordering::Relaxed);
    }
}
