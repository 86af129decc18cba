//! The communicator over MPI (rsmpi over the system's Open MPI), for `mpirun -np N
//! brisance run`. Only the thread that owns the run calls it (MPI initialised as
//! "funneled"); the rayon threads inside a rank never do.

use super::{Comm, CommStats};
use mpi::datatype::{Partition, PartitionMut};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use mpi::Count;
use std::cell::Cell;

/// The world of an `mpirun` job. Holding the universe keeps MPI initialised until the
/// run ends; dropping it finalises.
pub struct MpiComm {
    _universe: mpi::environment::Universe,
    world: SimpleCommunicator,
    stats: Cell<CommStats>,
}

// The communicator is used by one thread at a time (the one that owns the run), as MPI's
// "funneled" threading level allows; it only moves with the run that owns it.
unsafe impl Send for MpiComm {}

impl MpiComm {
    /// MPI initialised for this process, or None when it already was.
    pub fn init() -> Option<MpiComm> {
        let (universe, _level) = mpi::initialize_with_threading(mpi::Threading::Funneled)?;
        let world = universe.world();
        Some(MpiComm {
            _universe: universe,
            world,
            stats: Cell::new(CommStats::default()),
        })
    }

    fn count(&self, bytes: u64, messages: u64) {
        let mut s = self.stats.get();
        s.bytes_sent += bytes;
        s.messages += messages;
        s.collectives += 1;
        self.stats.set(s);
    }
}

fn displacements(counts: &[Count]) -> Vec<Count> {
    counts
        .iter()
        .scan(0, |acc, &c| {
            let d = *acc;
            *acc += c;
            Some(d)
        })
        .collect()
}

fn split(buf: &[u8], counts: &[Count]) -> Vec<Vec<u8>> {
    let mut out = Vec::with_capacity(counts.len());
    let mut at = 0usize;
    for &c in counts {
        out.push(buf[at..at + c as usize].to_vec());
        at += c as usize;
    }
    out
}

fn message_len(len: usize) -> Count {
    Count::try_from(len).expect("a message under 2 GiB (MPI's count)")
}

impl Comm for MpiComm {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    fn size(&self) -> usize {
        self.world.size() as usize
    }

    fn all_gather(&self, bytes: &[u8]) -> Vec<Vec<u8>> {
        let n = self.size();
        let mine = message_len(bytes.len());
        let mut counts = vec![0 as Count; n];
        self.world.all_gather_into(&mine, &mut counts[..]);
        let displs = displacements(&counts);
        let total: usize = counts.iter().map(|&c| c as usize).sum();
        let mut buf = vec![0u8; total];
        {
            let mut part = PartitionMut::new(&mut buf[..], &counts[..], &displs[..]);
            self.world.all_gather_varcount_into(bytes, &mut part);
        }
        let others = (n - 1) as u64;
        self.count(
            bytes.len() as u64 * others,
            if bytes.is_empty() { 0 } else { others },
        );
        split(&buf, &counts)
    }

    fn all_to_all(&self, to: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        let n = self.size();
        assert_eq!(to.len(), n, "one message per rank");
        let send_counts: Vec<Count> = to.iter().map(|m| message_len(m.len())).collect();
        let mut recv_counts = vec![0 as Count; n];
        self.world
            .all_to_all_into(&send_counts[..], &mut recv_counts[..]);
        let send: Vec<u8> = to.concat();
        let send_displs = displacements(&send_counts);
        let recv_displs = displacements(&recv_counts);
        let total: usize = recv_counts.iter().map(|&c| c as usize).sum();
        let mut buf = vec![0u8; total];
        {
            let out = Partition::new(&send[..], &send_counts[..], &send_displs[..]);
            let mut part = PartitionMut::new(&mut buf[..], &recv_counts[..], &recv_displs[..]);
            self.world.all_to_all_varcount_into(&out, &mut part);
        }
        let me = self.rank();
        let (bytes, messages) = to
            .iter()
            .enumerate()
            .filter(|(r, m)| *r != me && !m.is_empty())
            .fold((0u64, 0u64), |(b, k), (_, m)| (b + m.len() as u64, k + 1));
        self.count(bytes, messages);
        split(&buf, &recv_counts)
    }

    fn stats(&self) -> CommStats {
        self.stats.get()
    }

    fn abort(&self, code: i32) -> ! {
        self.world.abort(code)
    }
}
