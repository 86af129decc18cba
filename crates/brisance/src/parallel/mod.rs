//! Runs over several processes (MPI ranks): the communicator the engine talks through, the
//! decomposition of the cell grid among the ranks, and the reductions built on the
//! communicator's two collectives (docs/parallel.md).
//!
//! The engine needs only two collectives, both on bytes: every rank's buffer on every rank
//! (`all_gather`), and a buffer from each rank to each rank (`all_to_all`). Every reduction
//! is made from them on the receiving rank, in rank order, with the engine's own exact sums
//! (`Fixed`, integers, maxima), so the result is the same bits on every rank and for every
//! rank count: MPI's own reduction operators would leave the order of a float sum to the
//! library. The build without MPI uses [`Serial`], one rank, whose collectives copy.

#[cfg(feature = "mpi")]
pub mod mpi;
pub mod rcb;
pub mod threads;

use serde::{de::DeserializeOwned, Serialize};
use std::cell::Cell;

/// What the communicator carried: counted by the code itself, for `--comm-stats` and the
/// scaling model of docs/parallel.md.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct CommStats {
    /// Bytes this rank sent to other ranks.
    pub bytes_sent: u64,
    /// Point-to-point messages this rank sent to other ranks (a collective's non-empty
    /// parts, one per destination).
    pub messages: u64,
    /// Collective calls (every rank takes part in each).
    pub collectives: u64,
}

impl CommStats {
    pub fn add(&mut self, o: &CommStats) {
        self.bytes_sent += o.bytes_sent;
        self.messages += o.messages;
        self.collectives += o.collectives;
    }
}

impl std::ops::Sub for CommStats {
    type Output = CommStats;
    fn sub(self, o: CommStats) -> CommStats {
        CommStats {
            bytes_sent: self.bytes_sent - o.bytes_sent,
            messages: self.messages - o.messages,
            collectives: self.collectives - o.collectives,
        }
    }
}

/// What each phase of a run sent, by phase, in the order the phases were first named.
#[derive(Debug, Clone, Default, Serialize, serde::Deserialize)]
pub struct CommLog {
    pub phases: Vec<(String, CommStats)>,
}

impl CommLog {
    /// Add what `comm` sent since its counts were `before` to `phase`.
    pub fn since(&mut self, phase: &str, comm: &dyn Comm, before: CommStats) {
        self.add(phase, comm.stats() - before);
    }

    pub fn add(&mut self, phase: &str, d: CommStats) {
        match self.phases.iter_mut().find(|(n, _)| n == phase) {
            Some((_, s)) => s.add(&d),
            None => self.phases.push((phase.to_string(), d)),
        }
    }
}

/// A group of ranks that run one case together. Calls are collective: every rank makes
/// the same calls in the same order.
pub trait Comm: Send {
    fn rank(&self) -> usize;
    fn size(&self) -> usize;
    /// Every rank's `bytes`, in rank order, on every rank.
    fn all_gather(&self, bytes: &[u8]) -> Vec<Vec<u8>>;
    /// `to[r]` sent to rank `r`; returns what each rank sent to this one, in rank order.
    fn all_to_all(&self, to: Vec<Vec<u8>>) -> Vec<Vec<u8>>;
    /// Counts so far.
    fn stats(&self) -> CommStats;
    /// End every rank of the job now with `code`, after this rank has said why (a rank
    /// that stops alone would leave the others waiting in their next collective).
    fn abort(&self, code: i32) -> !;
}

/// One rank: the build without MPI, and `brisance run` outside `mpirun`.
#[derive(Debug, Default)]
pub struct Serial {
    collectives: Cell<u64>,
}

impl Comm for Serial {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn all_gather(&self, bytes: &[u8]) -> Vec<Vec<u8>> {
        self.collectives.set(self.collectives.get() + 1);
        vec![bytes.to_vec()]
    }
    fn all_to_all(&self, to: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        self.collectives.set(self.collectives.get() + 1);
        to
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

/// `value` on every rank, in rank order.
pub fn gather_all<T: Serialize + DeserializeOwned>(comm: &dyn Comm, value: &T) -> Vec<T> {
    gather_as(comm, value)
}

/// `value` on every rank, read back as `T` (for a value of borrowed parts that arrives
/// owned), in rank order.
pub fn gather_as<S: Serialize, T: DeserializeOwned>(comm: &dyn Comm, value: &S) -> Vec<T> {
    let bytes = bincode::serialize(value).expect("a message serialises");
    comm.all_gather(&bytes)
        .iter()
        .map(|b| bincode::deserialize(b).expect("a message from a rank of this build"))
        .collect()
}

/// `to[r]` to rank `r`; what each rank sent here, in rank order.
pub fn exchange<T: Serialize + DeserializeOwned>(comm: &dyn Comm, to: &[T]) -> Vec<T> {
    let out = to
        .iter()
        .map(|t| bincode::serialize(t).expect("a message serialises"))
        .collect();
    comm.all_to_all(out)
        .iter()
        .map(|b| bincode::deserialize(b).expect("a message from a rank of this build"))
        .collect()
}

/// Element-wise sums of counts over the ranks.
pub fn sum_u64(comm: &dyn Comm, v: &mut [u64]) {
    if comm.size() == 1 {
        return;
    }
    let all = gather_all(comm, &v.to_vec());
    for (k, x) in v.iter_mut().enumerate() {
        *x = all.iter().map(|r| r[k]).sum();
    }
}

/// Whether any rank says yes.
pub fn any(comm: &dyn Comm, yes: bool) -> bool {
    let mut v = [yes as u64];
    sum_u64(comm, &mut v);
    v[0] > 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_rank_reductions_are_the_values() {
        let c = Serial::default();
        let mut n = [3u64, 5];
        sum_u64(&c, &mut n);
        assert_eq!(n, [3, 5]);
        let back: Vec<Vec<u32>> = exchange(&c, &[vec![1u32, 2, 3]]);
        assert_eq!(back, vec![vec![1, 2, 3]]);
        assert!(any(&c, true) && !any(&c, false));
    }
}
