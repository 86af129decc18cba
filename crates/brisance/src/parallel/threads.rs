//! Ranks as threads of one process: the communicator of the engine's own tests of what the
//! ranks split (the soil's ghosts and migration), which run without MPI. Each collective
//! leaves every rank's messages in a shared table and takes its own after a barrier.

use super::{Comm, CommStats};
use std::cell::Cell;
use std::sync::{Arc, Barrier, Mutex};

/// What the ranks of a group share: `slots[from][to]`, the message of a collective.
struct Shared {
    barrier: Barrier,
    slots: Mutex<Vec<Vec<Vec<u8>>>>,
}

/// One rank of a group of threads.
pub struct ThreadRank {
    rank: usize,
    size: usize,
    shared: Arc<Shared>,
    collectives: Cell<u64>,
}

impl ThreadRank {
    /// A group of `size` ranks, one for each thread that will run one.
    pub fn group(size: usize) -> Vec<ThreadRank> {
        let shared = Arc::new(Shared {
            barrier: Barrier::new(size),
            slots: Mutex::new(vec![vec![vec![]; size]; size]),
        });
        (0..size)
            .map(|rank| ThreadRank {
                rank,
                size,
                shared: shared.clone(),
                collectives: Cell::new(0),
            })
            .collect()
    }
}

impl Comm for ThreadRank {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.size
    }

    fn all_gather(&self, bytes: &[u8]) -> Vec<Vec<u8>> {
        self.all_to_all(vec![bytes.to_vec(); self.size()])
    }

    fn all_to_all(&self, to: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        self.collectives.set(self.collectives.get() + 1);
        let s = &self.shared;
        s.slots.lock().expect("a rank's thread panicked")[self.rank] = to;
        s.barrier.wait();
        let got = {
            let mut slots = s.slots.lock().expect("a rank's thread panicked");
            slots
                .iter_mut()
                .map(|from| std::mem::take(&mut from[self.rank]))
                .collect()
        };
        // (no rank writes the next collective's messages before all have taken these)
        s.barrier.wait();
        got
    }

    fn stats(&self) -> CommStats {
        CommStats {
            collectives: self.collectives.get(),
            ..CommStats::default()
        }
    }

    fn abort(&self, code: i32) -> ! {
        std::process::exit(code)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parallel::{exchange, gather_all};

    #[test]
    fn collectives_of_threads_deliver_in_rank_order() {
        let got: Vec<(Vec<usize>, Vec<usize>)> = std::thread::scope(|sc| {
            let handles: Vec<_> = ThreadRank::group(3)
                .into_iter()
                .map(|c| {
                    sc.spawn(move || {
                        let me = c.rank();
                        let all = gather_all(&c, &me);
                        let to: Vec<usize> = (0..3).map(|r| 10 * me + r).collect();
                        let back = exchange(&c, &to);
                        (all, back)
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (r, (all, back)) in got.iter().enumerate() {
            assert_eq!(all, &vec![0, 1, 2]);
            assert_eq!(back, &vec![r, 10 + r, 20 + r]);
        }
    }
}
