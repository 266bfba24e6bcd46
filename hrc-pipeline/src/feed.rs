//! Side channels keyed by frame index: what a simulated source hands to the simulated
//! perception (its observation of each frame) and to the recorder (the ground truth of each
//! frame), beside the frames themselves.
//!
//! A source sends an item for every frame it makes, before the frame leaves it; a frame the
//! camera queue drops never asks for its item, so [`FeedReceiver::take`] skips items of
//! older frames. The channel is unbounded, and short: the source is ahead of a receiver by
//! the messages the pipeline holds between them (at most the queues' capacities) plus the
//! frames the camera queue dropped since the receiver's last frame, which the next `take`
//! discards. A bounded drop-oldest queue would need that total as its capacity, which
//! depends on the configuration. Only a consumer that stops taking while the source runs on
//! (a stalled stage in real time, its frames dropped at the camera) lets it grow, by the
//! dropped frames' items, like the event log writer's unbounded channel.

use std::sync::mpsc;

/// Sends items, one per frame, in frame order.
#[derive(Debug)]
pub struct FeedSender<T>(mpsc::Sender<(u64, T)>);

impl<T> FeedSender<T> {
    /// Sends the item of frame `index`. Returns `false` when the receiver is gone (nobody
    /// asks any more, which is not an error for the source).
    pub fn send(&self, index: u64, item: T) -> bool {
        self.0.send((index, item)).is_ok()
    }
}

/// Receives items by frame index.
#[derive(Debug)]
pub struct FeedReceiver<T> {
    rx: mpsc::Receiver<(u64, T)>,
    /// An item of a later frame than the one last asked for.
    ahead: Option<(u64, T)>,
}

impl<T> FeedReceiver<T> {
    /// The item of frame `index`, waiting for it if the sender has not sent it yet. Items of
    /// earlier frames are dropped. `None` when the sender skipped this frame or is gone.
    pub fn take(&mut self, index: u64) -> Option<T> {
        loop {
            let (i, item) = match self.ahead.take() {
                Some(next) => next,
                None => self.rx.recv().ok()?,
            };
            match i.cmp(&index) {
                std::cmp::Ordering::Less => continue,
                std::cmp::Ordering::Equal => return Some(item),
                std::cmp::Ordering::Greater => {
                    self.ahead = Some((i, item));
                    return None;
                }
            }
        }
    }
}

/// A connected sender and receiver.
pub fn channel<T>() -> (FeedSender<T>, FeedReceiver<T>) {
    let (tx, rx) = mpsc::channel();
    (FeedSender(tx), FeedReceiver { rx, ahead: None })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn take_skips_older_frames_and_keeps_later_ones() {
        let (tx, mut rx) = channel();
        for i in [0_u64, 1, 2, 4] {
            assert!(tx.send(i, i * 10));
        }
        assert_eq!(rx.take(1), Some(10));
        assert_eq!(rx.take(3), None);
        assert_eq!(rx.take(4), Some(40));
        drop(tx);
        assert_eq!(rx.take(5), None);
    }
}
