//! The real-time plant's receive path: zenoh's callback copies each
//! command into a fixed ring ([`Inbox`]) with the instant it arrived, and
//! the loop thread drains the ring when it wakes (at the tick or the
//! watchdog's deadline). No channel, no hand-off to another thread, no
//! wake-up of the loop per message, no allocation after start.

use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use crate::msg::MAX_MESSAGE;

/// Commands the ring holds between two drains (one period at most in real
/// time: one or two come per period; a flood beyond this overwrites the
/// oldest, counted).
pub(super) const SLOTS: usize = 16;

/// One message: its first `MAX_MESSAGE + 1` bytes (an oversized one still
/// reads as oversized) and when it arrived.
struct Slot {
    bytes: Box<[u8; MAX_MESSAGE + 1]>,
    len: usize,
    at: Instant,
}

struct Ring {
    slots: Vec<Slot>,
    /// Index of the oldest message.
    head: usize,
    /// Messages held.
    n: usize,
    overwritten: u64,
}

/// The loop's copy of what one drain took (allocated once).
pub(super) struct Batch {
    bytes: Box<[u8]>,
    spans: Box<[(usize, usize, Instant); SLOTS]>,
    n: usize,
}

impl Batch {
    pub(super) fn new() -> Self {
        Self {
            bytes: vec![0u8; SLOTS * (MAX_MESSAGE + 1)].into_boxed_slice(),
            spans: Box::new([(0, 0, Instant::now()); SLOTS]),
            n: 0,
        }
    }
}

/// The shared ring: the callback pushes, the loop drains.
#[derive(Clone)]
pub(super) struct Inbox(Arc<Mutex<Ring>>);

impl std::fmt::Debug for Inbox {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Inbox")
    }
}

impl Inbox {
    pub(super) fn new() -> Self {
        let now = Instant::now();
        let slots = (0..SLOTS)
            .map(|_| Slot {
                bytes: Box::new([0u8; MAX_MESSAGE + 1]),
                len: 0,
                at: now,
            })
            .collect();
        Self(Arc::new(Mutex::new(Ring {
            slots,
            head: 0,
            n: 0,
            overwritten: 0,
        })))
    }

    /// Copies a message (its slices, as zenoh gives them) in, stamped now.
    pub(super) fn push<'a>(&self, slices: impl Iterator<Item = &'a [u8]>) {
        let at = Instant::now();
        // a panic elsewhere cannot leave the ring inconsistent: every write
        // below completes before the counts move
        let mut r = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        if r.n == SLOTS {
            r.head = (r.head + 1) % SLOTS;
            r.n -= 1;
            r.overwritten += 1;
        }
        let i = (r.head + r.n) % SLOTS;
        let slot = &mut r.slots[i];
        let mut len = 0;
        for s in slices {
            let room = slot.bytes.len() - len;
            let k = s.len().min(room);
            slot.bytes[len..len + k].copy_from_slice(&s[..k]);
            len += k;
        }
        slot.len = len;
        slot.at = at;
        r.n += 1;
    }

    /// Hands every message held, oldest first, to `f` with its arrival
    /// instant; returns how many. The ring is locked only while the
    /// messages are copied into `batch` (a few hundred bytes): the callback
    /// never waits for `f`.
    pub(super) fn drain(&self, batch: &mut Batch, mut f: impl FnMut(&[u8], Instant)) -> usize {
        batch.n = 0;
        {
            let mut r = self.0.lock().unwrap_or_else(PoisonError::into_inner);
            let mut used = 0;
            while r.n > 0 {
                let i = r.head;
                let slot = &r.slots[i];
                let (start, end) = (used, used + slot.len);
                batch.bytes[start..end].copy_from_slice(&slot.bytes[..slot.len]);
                batch.spans[batch.n] = (start, end, slot.at);
                batch.n += 1;
                used = end;
                r.head = (i + 1) % SLOTS;
                r.n -= 1;
            }
        }
        for &(start, end, at) in &batch.spans[..batch.n] {
            f(&batch.bytes[start..end], at);
        }
        batch.n
    }

    /// Messages overwritten before they were drained.
    pub(super) fn overwritten(&self) -> u64 {
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .overwritten
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn in_order_whole_and_the_oldest_overwritten_when_full() {
        let inbox = Inbox::new();
        let mut batch = Batch::new();
        inbox.push([&b"ab"[..], &b"c"[..]].into_iter());
        inbox.push([&b"d"[..]].into_iter());
        let mut got = Vec::new();
        assert_eq!(inbox.drain(&mut batch, |b, _| got.push(b.to_vec())), 2);
        assert_eq!(got, [b"abc".to_vec(), b"d".to_vec()]);
        assert_eq!(inbox.drain(&mut batch, |_, _| panic!("empty")), 0);
        for k in 0..SLOTS + 3 {
            inbox.push([&[k as u8][..]].into_iter());
        }
        let mut first = None;
        let n = inbox.drain(&mut batch, |b, _| {
            first.get_or_insert(b[0]);
        });
        assert_eq!((n, first, inbox.overwritten()), (SLOTS, Some(3), 3));
    }

    #[test]
    fn an_oversized_message_stays_oversized() {
        let inbox = Inbox::new();
        let big = vec![7u8; MAX_MESSAGE + 100];
        inbox.push([&big[..]].into_iter());
        inbox.drain(&mut Batch::new(), |b, _| {
            assert_eq!(b.len(), MAX_MESSAGE + 1)
        });
    }
}
