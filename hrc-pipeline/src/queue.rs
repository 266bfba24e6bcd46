//! Bounded queues between the stages.
//!
//! A queue ([`queue`]) has a fixed capacity. [`Sender::push`] never blocks: when the queue is full
//! it drops the oldest message and counts it, which is what a camera needs (a late frame is
//! worth less than the newest one). [`Sender::push_wait`] waits for room instead; the
//! simulated camera uses it in `--fast` mode, where the "camera" is the simulation itself and
//! a lossless, deterministic run is wanted. Receivers block with an optional timeout.
//!
//! Written by hand: `std::sync::mpsc` and `crossbeam-channel` offer bounded channels that
//! block or fail when full, but none drops the oldest message, and a separate drop counter
//! per queue is needed for the report. It is a `Mutex<VecDeque>` with two condition
//! variables; at the pipeline's rates (thousands of messages per second) the lock is never
//! contended long.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

#[derive(Debug)]
struct State<T> {
    items: VecDeque<T>,
    senders: usize,
    receiver_alive: bool,
}

#[derive(Debug)]
struct Shared<T> {
    name: &'static str,
    capacity: usize,
    state: Mutex<State<T>>,
    not_empty: Condvar,
    not_full: Condvar,
    dropped: AtomicU64,
    pushed: AtomicU64,
    high_water: AtomicU64,
}

impl<T> Shared<T> {
    fn lock(&self) -> MutexGuard<'_, State<T>> {
        // A panic while holding this lock leaves a consistent VecDeque, so the poison flag
        // carries no information here.
        self.state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// A queue's counters, for the report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct QueueStats {
    /// The queue's name.
    pub name: &'static str,
    /// Its capacity.
    pub capacity: usize,
    /// Messages pushed (dropped ones included).
    pub pushed: u64,
    /// Messages dropped because the queue was full.
    pub dropped: u64,
    /// The most messages it held at once.
    pub high_water: u64,
}

/// Creates a queue of `capacity` (at least 1) messages.
pub fn queue<T>(name: &'static str, capacity: usize) -> (Sender<T>, Receiver<T>) {
    let capacity = capacity.max(1);
    let shared = Arc::new(Shared {
        name,
        capacity,
        state: Mutex::new(State {
            items: VecDeque::with_capacity(capacity),
            senders: 1,
            receiver_alive: true,
        }),
        not_empty: Condvar::new(),
        not_full: Condvar::new(),
        dropped: AtomicU64::new(0),
        pushed: AtomicU64::new(0),
        high_water: AtomicU64::new(0),
    });
    (
        Sender {
            shared: Arc::clone(&shared),
        },
        Receiver { shared },
    )
}

/// The sending end; clone it for several producers. The queue closes when every sender is
/// dropped.
#[derive(Debug)]
pub struct Sender<T> {
    shared: Arc<Shared<T>>,
}

impl<T> Clone for Sender<T> {
    fn clone(&self) -> Self {
        self.shared.lock().senders += 1;
        Self {
            shared: Arc::clone(&self.shared),
        }
    }
}

impl<T> Drop for Sender<T> {
    fn drop(&mut self) {
        let mut st = self.shared.lock();
        st.senders = st.senders.saturating_sub(1);
        if st.senders == 0 {
            drop(st);
            self.shared.not_empty.notify_all();
        }
    }
}

/// What a push did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pushed {
    /// The message is queued.
    Queued,
    /// The message is queued; the oldest one was dropped to make room.
    DroppedOldest,
    /// The receiver is gone; the message was discarded.
    Closed,
}

impl<T> Sender<T> {
    fn record(&self, st: &State<T>) {
        self.shared.pushed.fetch_add(1, Ordering::Relaxed);
        self.shared
            .high_water
            .fetch_max(st.items.len() as u64, Ordering::Relaxed);
    }

    /// Queues `item` without blocking; a full queue drops its oldest message (counted).
    pub fn push(&self, item: T) -> Pushed {
        let mut st = self.shared.lock();
        if !st.receiver_alive {
            return Pushed::Closed;
        }
        let mut result = Pushed::Queued;
        if st.items.len() >= self.shared.capacity {
            st.items.pop_front();
            self.shared.dropped.fetch_add(1, Ordering::Relaxed);
            result = Pushed::DroppedOldest;
        }
        st.items.push_back(item);
        self.record(&st);
        drop(st);
        self.shared.not_empty.notify_one();
        result
    }

    /// Queues `item`, waiting for room while the queue is full.
    pub fn push_wait(&self, item: T) -> Pushed {
        let mut st = self.shared.lock();
        while st.receiver_alive && st.items.len() >= self.shared.capacity {
            st = self
                .shared
                .not_full
                .wait(st)
                .unwrap_or_else(std::sync::PoisonError::into_inner);
        }
        if !st.receiver_alive {
            return Pushed::Closed;
        }
        st.items.push_back(item);
        self.record(&st);
        drop(st);
        self.shared.not_empty.notify_one();
        Pushed::Queued
    }

    /// The queue's counters.
    pub fn stats(&self) -> QueueStats {
        stats(&self.shared)
    }
}

fn stats<T>(shared: &Shared<T>) -> QueueStats {
    QueueStats {
        name: shared.name,
        capacity: shared.capacity,
        pushed: shared.pushed.load(Ordering::Relaxed),
        dropped: shared.dropped.load(Ordering::Relaxed),
        high_water: shared.high_water.load(Ordering::Relaxed),
    }
}

/// Why a receive returned no message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecvError {
    /// Every sender is gone and the queue is empty.
    Closed,
    /// The timeout passed first.
    Timeout,
}

/// The receiving end (one consumer).
#[derive(Debug)]
pub struct Receiver<T> {
    shared: Arc<Shared<T>>,
}

impl<T> Drop for Receiver<T> {
    fn drop(&mut self) {
        let mut st = self.shared.lock();
        st.receiver_alive = false;
        st.items.clear();
        drop(st);
        self.shared.not_full.notify_all();
    }
}

impl<T: Send + 'static> Receiver<T> {
    /// A function that reads the queue's counters at any time, also after both ends are
    /// gone (it keeps no end alive).
    pub fn probe(&self) -> impl Fn() -> QueueStats + Send + 'static {
        let shared = Arc::clone(&self.shared);
        move || stats(&shared)
    }
}

impl<T> Receiver<T> {
    /// Waits for the next message; `Closed` once every sender is gone and the queue is empty.
    pub fn recv(&self) -> Result<T, RecvError> {
        self.recv_deadline(None)
    }

    /// Waits at most `timeout` for the next message.
    pub fn recv_timeout(&self, timeout: Duration) -> Result<T, RecvError> {
        self.recv_deadline(Instant::now().checked_add(timeout))
    }

    /// Waits until `deadline` (forever for `None`) for the next message.
    pub fn recv_deadline(&self, deadline: Option<Instant>) -> Result<T, RecvError> {
        let mut st = self.shared.lock();
        loop {
            if let Some(item) = st.items.pop_front() {
                drop(st);
                self.shared.not_full.notify_one();
                return Ok(item);
            }
            if st.senders == 0 {
                return Err(RecvError::Closed);
            }
            st = match deadline {
                None => self
                    .shared
                    .not_empty
                    .wait(st)
                    .unwrap_or_else(std::sync::PoisonError::into_inner),
                Some(d) => {
                    let now = Instant::now();
                    if now >= d {
                        return Err(RecvError::Timeout);
                    }
                    self.shared
                        .not_empty
                        .wait_timeout(st, d - now)
                        .unwrap_or_else(std::sync::PoisonError::into_inner)
                        .0
                }
            };
        }
    }

    /// The queue's counters.
    pub fn stats(&self) -> QueueStats {
        stats(&self.shared)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_queue_drops_the_oldest_and_counts() {
        let (tx, rx) = queue("frames", 2);
        assert_eq!(tx.push(1), Pushed::Queued);
        assert_eq!(tx.push(2), Pushed::Queued);
        assert_eq!(tx.push(3), Pushed::DroppedOldest);
        assert_eq!(rx.recv(), Ok(2));
        assert_eq!(rx.recv(), Ok(3));
        let s = rx.stats();
        assert_eq!((s.pushed, s.dropped, s.high_water), (3, 1, 2));
        drop(tx);
        assert_eq!(rx.recv(), Err(RecvError::Closed));
    }

    #[test]
    fn push_wait_is_lossless_and_closes() {
        let (tx, rx) = queue("q", 1);
        let producer = std::thread::spawn(move || {
            for i in 0..1000 {
                assert_eq!(tx.push_wait(i), Pushed::Queued);
            }
        });
        let got: Vec<i32> = std::iter::from_fn(|| rx.recv().ok()).collect();
        assert!(producer.join().is_ok());
        assert_eq!(got, (0..1000).collect::<Vec<_>>());
        assert_eq!(rx.stats().dropped, 0);
    }

    #[test]
    fn timeout_and_receiver_gone() {
        let (tx, rx) = queue::<u8>("q", 1);
        assert_eq!(
            rx.recv_timeout(Duration::from_millis(5)),
            Err(RecvError::Timeout)
        );
        drop(rx);
        assert_eq!(tx.push(1), Pushed::Closed);
        assert_eq!(tx.push_wait(1), Pushed::Closed);
    }
}
