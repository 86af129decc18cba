//! The one interface of everything a gas particle can hit: the domain faces, rigid walls,
//! shell facets and DEM spheres each implement [`Surface`]. A surface says where a path
//! first meets one of its items (swept over the step, so that no step length lets a
//! particle pass through), how fast and how heavy it is at that point, and books what the
//! rebound exchanged for its owner (a node, a sphere, the support, a sensor). The rebound
//! itself is one rule for all of them, [`rebound`].

use super::{CellLists, DriftTally};
use crate::geometry::{add, dot, scale, sub, Vec3};
use crate::grid::Grid;

/// A particle's straight path over what is left of the gas step: from `x` by `d`, spanning
/// the step times `theta0 .. theta0 + tau`; `lo..hi` is its bounding box.
#[derive(Debug, Clone, Copy)]
pub struct Path {
    pub x: Vec3,
    pub d: Vec3,
    pub theta0: f64,
    pub tau: f64,
    pub lo: Vec3,
    pub hi: Vec3,
}

/// Where a path meets one item of a surface.
#[derive(Debug, Clone, Copy)]
pub struct Contact {
    /// Fraction of the path at the contact.
    pub s: f64,
    /// The item hit (a face, a wall, a facet, a sphere), as the surface numbers them.
    pub item: u32,
    /// Unit normal at the contact, pointing to the side the particle comes from.
    pub normal: Vec3,
    /// Barycentric weights of the contact point on a facet (unused by other items).
    pub weights: [f64; 3],
}

/// The surface at a contact as the particle meets it.
#[derive(Debug, Clone, Copy)]
pub struct Meeting {
    /// Velocity of the surface point, m/s.
    pub velocity: Vec3,
    /// Inverse effective mass of the surface point along the normal, 1/kg (0: immovable).
    pub inv_mass: f64,
}

impl Meeting {
    /// A surface that does not move and takes any impulse (a wall, a face, a support).
    pub const FIXED: Meeting = Meeting {
        velocity: [0.0; 3],
        inv_mass: 0.0,
    };
}

/// What one rebound exchanged, for the surface to book for its owner.
#[derive(Debug, Clone, Copy)]
pub struct Exchange {
    /// Particle velocity before and after the rebound.
    pub v_pre: Vec3,
    pub v_post: Vec3,
    /// Impulse on the surface, N s.
    pub impulse: Vec3,
    /// Its component along the contact normal, into the surface: what a pressure sensor
    /// reads, N s.
    pub normal_impulse: f64,
    /// Kinetic energy the particle gave the surface, J.
    pub work: f64,
}

/// What the surface does with a particle that reaches it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arrival {
    Rebound,
    /// The particle leaves the gas (through a free face).
    Leaves,
}

/// Everything a gas particle can hit.
pub trait Surface {
    /// The items listed by the cells of the gas grid that their swept boxes touch (`None`:
    /// the surface finds its contacts without lists, as the domain faces do).
    fn lists(&self) -> Option<&CellLists>;

    /// The first contact of `path` with item `item`, if any.
    fn hit(&self, item: u32, path: &Path) -> Option<Contact>;

    /// The earliest contact of `path` before the fraction `best_s` among the items listed in
    /// `cells` (ties: the first listed).
    #[inline]
    fn first_hit(
        &self,
        grid: &Grid,
        cells: ([usize; 3], [usize; 3]),
        path: &Path,
        scratch: &mut Vec<u32>,
        best_s: f64,
    ) -> Option<Contact> {
        let lists = self.lists()?;
        lists.gather_cells(grid, cells, scratch);
        let mut best: Option<Contact> = None;
        let mut best_s = best_s;
        for &item in scratch.iter() {
            if let Some(c) = self.hit(item, path) {
                if c.s < best_s {
                    best_s = c.s;
                    best = Some(c);
                }
            }
        }
        best
    }

    /// Put the particle, now at the contact, where its rebound starts (exactly on a face,
    /// just off a facet or sphere); say whether the surface takes the particle out instead.
    #[inline]
    fn arrive(&self, _c: &Contact, _x: &mut Vec3) -> Arrival {
        Arrival::Rebound
    }

    /// The surface at the contact as the particle meets it. `path_start` is where this
    /// particle's hits of the step begin in `tally` (a sphere it hit before in this step
    /// moves as those hits left it).
    fn meet(&self, c: &Contact, tally: &mut DriftTally, path_start: usize) -> Meeting;

    /// Book what a rebound at `x` of a particle of mass `m` exchanged, for the surface's
    /// owner.
    fn book(&self, c: &Contact, x: Vec3, m: f64, e: &Exchange, tally: &mut DriftTally);

    /// Whether the point `x` lies inside the surface's solid, where no gas can be.
    #[inline]
    fn blocks(&self, _x: Vec3) -> bool {
        false
    }

    /// Whether the straight move `from -> to`, within one instant, crosses the surface.
    #[inline]
    fn crosses(&self, _from: Vec3, _to: Vec3, _scratch: &mut Vec<u32>) -> bool {
        false
    }
}

/// The particle at the contact `c` of surface `s` rebounds. With `w` its normal approach
/// speed relative to the surface point (velocity `u`, effective mass `M`), it leaves with
/// `v' = v - 2 M/(m + M) w n` and the surface receives `I = m (v - v')`: momentum and kinetic
/// energy of the pair are conserved exactly (an immovable surface, `1/M = 0`, reflects the
/// particle specularly and gains no energy). A particle that does not approach is left as
/// it is. Returns false if the surface took the particle out.
#[inline]
pub fn rebound<S: Surface>(
    s: &S,
    c: &Contact,
    x: &mut Vec3,
    v: &mut Vec3,
    m: f64,
    tally: &mut DriftTally,
    path_start: usize,
) -> bool {
    if s.arrive(c, x) == Arrival::Leaves {
        return false;
    }
    let meeting = s.meet(c, tally, path_start);
    let n = c.normal;
    let w = dot(sub(*v, meeting.velocity), n);
    if w >= 0.0 {
        return true;
    }
    let factor = 2.0 / (1.0 + m * meeting.inv_mass);
    let v_pre = *v;
    let e0 = 0.5 * m * dot(*v, *v);
    *v = add(*v, scale(n, -factor * w));
    let e1 = 0.5 * m * dot(*v, *v);
    let e = Exchange {
        v_pre,
        v_post: *v,
        impulse: scale(n, m * factor * w),
        normal_impulse: -m * factor * w,
        work: e0 - e1,
    };
    s.book(c, *x, m, &e, tally);
    true
}
