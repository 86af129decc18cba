//! Contact history: the tangential spring of every touching contact. A key names the
//! partner by its stable id (a sphere) or by surface and element (a wall face, a triangle),
//! never by an index, so re-sorting the spheres does not lose it. A pair's spring is kept by
//! the sphere of smaller id, which evaluates the pair for both (`pass.rs`); the partner's
//! side would be its exact negative.
//!
//! A contact with a surface also keeps the force it last applied to the sphere: the work
//! the sphere does on a moving surface is booked per contact from it. Sphere pairs need no
//! force in the store, since their work on the two spheres is booked per sphere from its
//! total contact force of the last and this step (`pass.rs`).
//!
//! Two forms, as LIGGGHTS keeps its springs beside the neighbour list (`fix
//! contact/history`): while the spheres step, the sphere pairs' springs lie in the slots of
//! the Verlet list's half list (one per candidate pair, in the order the contact pass meets
//! them, so it reads and writes them in place with no search), and are moved by key only
//! when the list is rebuilt. Between a list and the next (a re-sort, a new sphere, a loaded
//! checkpoint) they are *parked*: each sphere's entries sorted by key, its pairs' and its
//! surfaces' together, which is also the form a checkpoint stores. The surface contacts are
//! always kept by key, few per sphere, and merged at every step.
//!
//! The entries lie in one array per block of `BLOCK` consecutive spheres, in sphere order,
//! so that the contact pass, which runs block by block, reads and writes them as streams
//! (a vector per sphere scattered them over the heap).

use super::contact::Spring;
use super::neighbours::{split_by_start, Verlet};
use super::pass::book_released;
use super::Tally;
use crate::geometry::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize, Serializer};

/// Keys at or above this are surfaces; below it, sphere ids.
pub const SURFACE_BIT: u64 = 1 << 63;

/// Key of a contact with the sphere whose id is `id` (ids must stay below 2^63).
#[inline]
pub fn sphere_key(id: u64) -> u64 {
    debug_assert!(id < SURFACE_BIT);
    id
}

/// Key of a contact with element `element` (box face, triangle; 0 for a plane) of wall
/// `wall`.
#[inline]
pub fn surface_key(wall: u32, element: u32) -> u64 {
    SURFACE_BIT | ((wall as u64) << 32) | element as u64
}

/// (wall, element) of a surface key; `None` for a sphere key.
#[inline]
pub fn surface_of(key: u64) -> Option<(u32, u32)> {
    (key & SURFACE_BIT != 0).then_some((((key >> 32) as u32) & 0x7fff_ffff, key as u32))
}

/// One touching contact of a sphere.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    pub key: u64,
    pub spring: Spring,
}

/// One sphere's contacts as a checkpoint stores them: the entries sorted by key, and the
/// forces of its surface contacts (the entries with surface keys, which sort last), in the
/// same order.
pub type SphereContacts = (Vec<Entry>, Vec<Vec3>);

/// Spheres per block of the store; the contact pass runs over the same blocks.
pub const BLOCK: usize = 256;

/// The entries of the spheres `BLOCK * b ..` of block `b`: sphere `m` of the block owns
/// `entries[start[m]..start[m + 1]]`, and the forces of its surface contacts
/// `surface_force[surface_start[m]..surface_start[m + 1]]` (those of the last entries).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Block {
    pub start: Vec<u32>,
    pub entries: Vec<Entry>,
    pub surface_start: Vec<u32>,
    pub surface_force: Vec<Vec3>,
}

impl Block {
    /// Empty, ready for `push`.
    pub fn clear(&mut self) {
        self.start.clear();
        self.start.push(0);
        self.entries.clear();
        self.surface_start.clear();
        self.surface_start.push(0);
        self.surface_force.clear();
    }

    /// Close the entries and surface forces pushed since the last call as the next sphere's.
    #[inline]
    pub fn close_sphere(&mut self) {
        let entries = self.entries.len() - self.start[self.start.len() - 1] as usize;
        let forces =
            self.surface_force.len() - self.surface_start[self.surface_start.len() - 1] as usize;
        debug_assert!(forces <= entries, "a surface force without its entry");
        self.start.push(self.entries.len() as u32);
        self.surface_start.push(self.surface_force.len() as u32);
    }

    #[inline]
    pub fn sphere(&self, m: usize) -> &[Entry] {
        &self.entries[self.start[m] as usize..self.start[m + 1] as usize]
    }

    /// The forces of sphere `m`'s surface contacts, those of its last entries.
    #[inline]
    pub fn surface_forces(&self, m: usize) -> &[Vec3] {
        &self.surface_force[self.surface_start[m] as usize..self.surface_start[m + 1] as usize]
    }

    pub fn spheres(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    fn push_sphere(&mut self, entries: &[Entry], forces: &[Vec3]) {
        self.entries.extend_from_slice(entries);
        self.surface_force.extend_from_slice(forces);
        self.close_sphere();
    }
}

/// Every sphere's touching contacts, in blocks, with the sphere pairs' springs in the slots
/// of the Verlet list's half list while the spheres step (`slots`).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(from = "Vec<SphereContacts>")]
pub struct History {
    pub blocks: Vec<Block>,
    len: usize,
    slots: Slots,
}

/// The sphere pairs' springs in the half list's order: sphere `i` owns the slots
/// `start[i]..start[i + 1]` (the list's `pair_start`), each with its partner's id. A slot
/// of a pair apart holds the default spring.
#[derive(Debug, Clone, Default)]
struct Slots {
    /// Whether the pairs are in the slots (false: parked in the blocks).
    active: bool,
    start: Vec<u32>,
    partner: Vec<u64>,
    springs: Vec<Spring>,
}

impl PartialEq for History {
    /// The same contacts of the same spheres, whichever the form.
    fn eq(&self, other: &History) -> bool {
        self.len == other.len
            && (0..self.len).all(|i| {
                self.sphere(i) == other.sphere(i)
                    && self.surface_forces(i) == other.surface_forces(i)
            })
    }
}

impl Serialize for History {
    /// Parked, sphere by sphere (`SphereContacts`), whichever the form in memory.
    fn serialize<S: Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        ser.collect_seq((0..self.len).map(|i| (self.sphere(i), self.surface_forces(i).to_vec())))
    }
}

impl History {
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Whether the sphere pairs' springs are parked by key (not in a Verlet list's slots).
    pub fn is_parked(&self) -> bool {
        !self.slots.active
    }

    /// The contacts of sphere `i`, sorted by key: the pairs it owns that touch, then its
    /// surfaces.
    pub fn sphere(&self, i: usize) -> Vec<Entry> {
        let block = &self.blocks[i / BLOCK];
        let mut out = self.slot_entries(i).collect::<Vec<_>>();
        out.extend_from_slice(block.sphere(i % BLOCK));
        out
    }

    /// The entries of the pairs sphere `i` owns in the slots (none while parked).
    fn slot_entries(&self, i: usize) -> impl Iterator<Item = Entry> + '_ {
        let t = &self.slots;
        let range = if t.active {
            t.start[i] as usize..t.start[i + 1] as usize
        } else {
            0..0
        };
        range
            .filter(|&q| t.springs[q] != Spring::default())
            .map(|q| Entry {
                key: sphere_key(t.partner[q]),
                spring: t.springs[q],
            })
    }

    /// The forces of sphere `i`'s surface contacts.
    #[inline]
    pub fn surface_forces(&self, i: usize) -> &[Vec3] {
        self.blocks[i / BLOCK].surface_forces(i % BLOCK)
    }

    /// Append a sphere with the given contacts and the forces of its surface contacts.
    pub fn push(&mut self, entries: &[Entry], forces: &[Vec3]) {
        self.park();
        if self.len.is_multiple_of(BLOCK) {
            let mut b = Block::default();
            b.clear();
            self.blocks.push(b);
        }
        let b = self.blocks.last_mut().expect("a block");
        b.push_sphere(entries, forces);
        self.len += 1;
    }

    /// Keep the first `n` spheres' contacts (parked).
    pub fn truncate(&mut self, n: usize) {
        self.park();
        if n >= self.len {
            return;
        }
        self.blocks.truncate(n.div_ceil(BLOCK));
        if let Some(b) = self.blocks.last_mut() {
            let m = n - (n - 1) / BLOCK * BLOCK;
            b.start.truncate(m + 1);
            b.entries.truncate(b.start[m] as usize);
            b.surface_start.truncate(m + 1);
            b.surface_force.truncate(b.surface_start[m] as usize);
        }
        self.len = n;
    }

    /// Each sphere's number of acting contacts (partners and surfaces), `id` the spheres'
    /// ids: a pair's entry lies with the sphere of smaller id only, and counts for both.
    pub fn contacts_per_sphere(&self, id: &[u64]) -> Vec<u32> {
        let index: std::collections::HashMap<u64, usize> =
            id.iter().enumerate().map(|(k, &i)| (i, k)).collect();
        let mut n = vec![0u32; self.len];
        for i in 0..self.len {
            let entries = self.sphere(i);
            n[i] += entries.len() as u32;
            for e in entries.iter().filter(|e| surface_of(e.key).is_none()) {
                n[index[&e.key]] += 1;
            }
        }
        n
    }

    /// The store with sphere `k` taken from sphere `order[k]`, built into `out` (parked).
    pub fn permuted(&mut self, order: &[u32], out: &mut History) {
        self.park();
        out.park();
        out.len = 0;
        for b in &mut out.blocks {
            b.clear();
        }
        let nb = order.len().div_ceil(BLOCK);
        out.blocks.truncate(nb);
        for (k, &i) in order.iter().enumerate() {
            if k % BLOCK == 0 && out.blocks.len() <= k / BLOCK {
                let mut b = Block::default();
                b.clear();
                out.blocks.push(b);
            }
            let b = &self.blocks[i as usize / BLOCK];
            let m = i as usize % BLOCK;
            out.blocks[k / BLOCK].push_sphere(b.sphere(m), b.surface_forces(m));
            out.len += 1;
        }
    }

    /// Park the sphere pairs' springs: each touching pair's entry put before its owner's
    /// surface entries, by key. Nothing to do when parked.
    pub fn park(&mut self) {
        if !self.slots.active {
            return;
        }
        let parked: Vec<Block> = self
            .blocks
            .par_iter()
            .enumerate()
            .map(|(b, block)| {
                let mut out = Block::default();
                out.clear();
                for m in 0..block.spheres() {
                    out.entries.extend(self.slot_entries(b * BLOCK + m));
                    out.push_sphere(block.sphere(m), block.surface_forces(m));
                }
                out
            })
            .collect();
        self.blocks = parked;
        self.slots.active = false;
    }

    /// Move the parked pairs' springs into the slots of the Verlet list `verlet` (built at
    /// the spheres' current order; `id` their ids). A parked pair the list no longer holds
    /// ended beyond the search: its spring's energy is booked as released in its owner's
    /// tally. Nothing to do when the springs are already in slots.
    pub(super) fn unpark(&mut self, verlet: &Verlet, id: &[u64], tally: &mut [Tally]) {
        if self.slots.active {
            return;
        }
        let n = self.len;
        let total = verlet.pair_start[n] as usize;
        let t = &mut self.slots;
        t.start.clear();
        t.start.extend_from_slice(&verlet.pair_start[..=n]);
        t.springs.clear();
        t.springs.resize(total, Spring::default());
        t.partner.clear();
        t.partner.resize(total, 0);
        let springs = split_by_start(&mut t.springs, &verlet.pair_start, BLOCK);
        let partner = split_by_start(&mut t.partner, &verlet.pair_start, BLOCK);
        self.blocks
            .par_iter_mut()
            .zip(springs.into_par_iter().zip(partner.into_par_iter()))
            .zip(tally.par_chunks_mut(BLOCK))
            .enumerate()
            .for_each(|(b, ((block, (mut springs, mut partner)), ts))| {
                let mut rest = Block::default();
                rest.clear();
                for (m, tally) in ts.iter_mut().enumerate() {
                    let i = b * BLOCK + m;
                    let owned = &verlet.nbr[verlet.own[i] as usize..verlet.start[i + 1] as usize];
                    let (s, s_rest) = springs.split_at_mut(owned.len());
                    let (p, p_rest) = partner.split_at_mut(owned.len());
                    (springs, partner) = (s_rest, p_rest);
                    let entries = block.sphere(m);
                    let pairs = entries.partition_point(|e| surface_of(e.key).is_none());
                    let mut k = 0;
                    for ((slot, pid), &j) in s.iter_mut().zip(p.iter_mut()).zip(owned) {
                        *pid = id[j as usize];
                        let key = sphere_key(*pid);
                        while k < pairs && entries[k].key < key {
                            book_released(tally, &entries[k].spring);
                            k += 1;
                        }
                        if k < pairs && entries[k].key == key {
                            *slot = entries[k].spring;
                            k += 1;
                        }
                    }
                    for e in &entries[k..pairs] {
                        book_released(tally, &e.spring);
                    }
                    rest.push_sphere(&entries[pairs..], block.surface_forces(m));
                }
                *block = rest;
            });
        t.active = true;
    }

    /// The blocks, and beside each the springs of the pairs its spheres own (in the half
    /// list's order), for the contact pass.
    pub(super) fn blocks_and_slots(&mut self) -> (&mut [Block], Vec<&mut [Spring]>) {
        debug_assert!(self.slots.active, "the pairs' springs are parked");
        let t = &mut self.slots;
        (
            &mut self.blocks,
            split_by_start(&mut t.springs, &t.start, BLOCK),
        )
    }
}

impl From<Vec<SphereContacts>> for History {
    fn from(v: Vec<SphereContacts>) -> History {
        let mut h = History::default();
        for (e, f) in &v {
            h.push(e, f);
        }
        h
    }
}

impl From<History> for Vec<SphereContacts> {
    fn from(h: History) -> Vec<SphereContacts> {
        (0..h.len())
            .map(|i| (h.sphere(i), h.surface_forces(i).to_vec()))
            .collect()
    }
}

/// Index of `key` in `entries` (sorted by key).
#[inline]
pub fn find(entries: &[Entry], key: u64) -> Option<usize> {
    // short lists: a linear scan beats a binary search
    if entries.len() <= 16 {
        entries.iter().position(|e| e.key == key)
    } else {
        entries.binary_search_by_key(&key, |e| e.key).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_ordered_and_decoded() {
        assert!(sphere_key(SURFACE_BIT - 1) < surface_key(0, 0));
        assert!(surface_key(0, 7) < surface_key(1, 0));
        assert_eq!(surface_of(surface_key(3, 12345)), Some((3, 12345)));
        assert_eq!(surface_of(sphere_key(42)), None);
        let e: Vec<Entry> = [2u64, 5, 9]
            .iter()
            .map(|&key| Entry {
                key,
                ..Default::default()
            })
            .collect();
        assert_eq!(find(&e, 5), Some(1));
        assert_eq!(find(&e, 4), None);
    }

    /// A pair's entry, kept by one sphere, counts for both.
    #[test]
    fn contacts_count_for_both_spheres_of_a_pair() {
        let e = |key| Entry {
            key,
            ..Default::default()
        };
        let h = History::from(vec![
            (
                vec![e(sphere_key(30)), e(surface_key(0, 0))],
                vec![[0.0; 3]],
            ),
            (vec![], vec![]),
            (vec![e(sphere_key(30))], vec![]),
        ]);
        // ids 10, 30, 20: the sphere of id 30 touches both others
        assert_eq!(h.contacts_per_sphere(&[10, 30, 20]), vec![2, 2, 1]);
    }

    /// The blocks hold each sphere's entries and surface forces in order, across block
    /// boundaries, through a permutation and the per-sphere form of a checkpoint.
    #[test]
    fn store_keeps_every_sphere_in_order() {
        let n = 2 * BLOCK + 7;
        // sphere i: i % 4 sphere contacts, then i % 3 surface contacts with forces
        let per_sphere: Vec<SphereContacts> = (0..n)
            .map(|i| {
                let mut e: Vec<Entry> = (0..i % 4)
                    .map(|k| Entry {
                        key: (i * 10 + k) as u64,
                        ..Default::default()
                    })
                    .collect();
                e.extend((0..i % 3).map(|k| Entry {
                    key: surface_key(k as u32, i as u32),
                    ..Default::default()
                }));
                let f = (0..i % 3).map(|k| [i as f64, k as f64, 0.5]).collect();
                (e, f)
            })
            .collect();
        let h = History::from(per_sphere.clone());
        assert_eq!(h.len(), n);
        assert_eq!(h.blocks.len(), 3);
        for (i, (e, f)) in per_sphere.iter().enumerate() {
            assert_eq!(&h.sphere(i)[..], &e[..]);
            assert_eq!(h.surface_forces(i), &f[..]);
        }
        let order: Vec<u32> = (0..n as u32).rev().collect();
        let mut p = History::default();
        let mut h = h;
        h.permuted(&order, &mut p);
        for (k, &i) in order.iter().enumerate() {
            assert_eq!(&p.sphere(k)[..], &per_sphere[i as usize].0[..]);
            assert_eq!(p.surface_forces(k), &per_sphere[i as usize].1[..]);
        }
        assert_eq!(Vec::<SphereContacts>::from(h.clone()), per_sphere);
        // a smaller permutation into a used store
        let small: Vec<u32> = (0..=BLOCK as u32).rev().collect();
        h.permuted(&small, &mut p);
        assert_eq!(p.len(), BLOCK + 1);
        assert_eq!(p.blocks.len(), 2);
        assert_eq!(&p.sphere(0)[..], &per_sphere[BLOCK].0[..]);
        assert_eq!(p.surface_forces(0), &per_sphere[BLOCK].1[..]);
    }
}
