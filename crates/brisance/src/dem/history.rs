//! Contact history: the tangential spring of every touching contact, kept per sphere in a
//! small vector sorted by the key of the other body. A key names the partner by its stable
//! id (a sphere) or by surface and element (a wall face, a triangle), never by an index, so
//! re-sorting the spheres does not lose it; the vectors are plain data, serialized with the
//! part. Both spheres of a pair keep their own copy of the pair's spring; the two copies
//! are exact negatives of each other (see `contact.rs`).

use super::contact::Spring;
use serde::{Deserialize, Serialize};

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
}
