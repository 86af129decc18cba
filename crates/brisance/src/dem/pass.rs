//! The contact pass, in two passes over chunks of spheres, in parallel. First, each sphere
//! finds the contacts it owns (the Verlet-list partners of larger id, walls, mesh
//! triangles), evaluates them with the one law of `contact.rs` against their springs (a
//! pair's in its slot of the half list, `Verlet::pair_start`; a surface's matched by key in
//! the sphere's old history) and books their energy in its tally; a pair's result is kept
//! in its slot too. Second, each sphere sums its contacts' forces in key order, its
//! partners of smaller id contributing the exact negative of their own result, which is
//! what its own evaluation would give bit for bit (`contact.rs`): nothing depends on the
//! thread count or the sphere order, and each pair's law is evaluated once. `step.rs` calls
//! it at step 3 of the integrator.

use super::cells::Cells;
use super::contact::{
    evaluate_with, Body, ContactEnergy, Grain, Kinematics, Outcome, Pair, Spring,
};
use super::history::{surface_key, surface_of, Block, Entry, BLOCK};
use super::neighbours::Verlet;
use super::walls::{
    filter_mesh_hits, sphere_box_face, sphere_plane, sphere_triangle, TriangleHit, Wall, WallShape,
};
use super::{ContactModel, SphereMaterial, Tally};
use crate::geometry::{add, cross, dot, scale, sub, Vec3};
use serde::{Deserialize, Serialize};

/// Spheres per chunk of the contact pass: the history's blocks (results do not depend on
/// it).
pub(super) const CHUNK: usize = BLOCK;
const NO_SLOT: u32 = u32::MAX;

/// The surface a sphere touches.
#[derive(Debug, Clone, Copy)]
enum Surface {
    /// A plane or a box face.
    Wall(u32),
    Mesh {
        wall: u32,
        tri: u32,
        weights: [f64; 3],
    },
}

/// A surface contact of one sphere found by the search.
#[derive(Debug, Clone, Copy)]
struct Geo {
    key: u64,
    surface: Surface,
    normal: Vec3,
    overlap: f64,
    /// Index of its spring in the sphere's old history (`NO_SLOT`: a new contact).
    slot: u32,
}

/// A sphere pair's result, evaluated once by the sphere of smaller id (the owner): the
/// force and torque on the owner and the torque on the partner (whose force is the
/// negative of the owner's). The half list holds one per pair, zero for a pair apart.
pub(super) type Record = [Vec3; 3];

/// A sphere's force on a triangle, for the nodes' reaction impulses.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub(super) struct Hit {
    pub(super) wall: u32,
    pub(super) tri: u32,
    pub(super) id: u64,
    pub(super) weights: [f64; 3],
    pub(super) force: Vec3,
}

#[derive(Debug, Default, Clone)]
pub(super) struct ChunkScratch {
    geo: Vec<Geo>,
    /// The force and torque of each wall contact on the chunk's spheres, in key order, and
    /// where each sphere's begin (`walls_start[m]..walls_start[m + 1]`).
    pub(super) walls_out: Vec<(Vec3, Vec3)>,
    pub(super) walls_start: Vec<u32>,
    /// The block's new history, swapped with the old one after the pass.
    pub(super) next: Block,
    used: Vec<bool>,
    tri_hits: Vec<TriangleHit>,
    keep: Vec<bool>,
    pub(super) hits: Vec<Hit>,
}

#[inline]
fn neg(a: Vec3) -> Vec3 {
    [-a[0], -a[1], -a[2]]
}

pub(super) fn wall_body(w: &Wall, mass: f64) -> Body {
    Body {
        radius: f64::INFINITY,
        mass,
        inertia: f64::INFINITY,
        youngs_modulus: w.youngs_modulus,
        poisson_ratio: w.poisson_ratio,
    }
}

/// What the contact pass reads.
pub(super) struct View<'a> {
    pub(super) id: &'a [u64],
    pub(super) x: &'a [Vec3],
    pub(super) v: &'a [Vec3],
    pub(super) w: &'a [Vec3],
    pub(super) v_pred: &'a [Vec3],
    pub(super) w_pred: &'a [Vec3],
    pub(super) radius: &'a [f64],
    pub(super) mass: &'a [f64],
    pub(super) inertia: &'a [f64],
    pub(super) cells: &'a Cells,
    /// Whether `cells` lists meshes' triangles (and is built at the current positions).
    pub(super) meshes: bool,
    pub(super) walls: &'a [Wall],
    pub(super) contact: &'a ContactModel,
    pub(super) material: SphereMaterial,
    pub(super) grain: Grain,
    /// Damping ratios of the sphere law and of each wall's.
    pub(super) zeta: (f64, f64),
    pub(super) zeta_walls: &'a [(f64, f64)],
    /// Largest gap a sphere-pair contact acts across.
    pub(super) reach: f64,
    /// The spheres before this index are the part's own; those after, ghosts of other
    /// ranks' spheres, evaluate only their pairs with own spheres (`ranks.rs`).
    pub(super) owned: usize,
    pub(super) h: f64,
}

impl View<'_> {
    #[inline]
    fn body(&self, i: usize) -> Body {
        Body {
            radius: self.radius[i],
            mass: self.mass[i],
            inertia: self.inertia[i],
            youngs_modulus: self.material.youngs_modulus,
            poisson_ratio: self.material.poisson_ratio,
        }
    }
}

/// Book the energy of a contact over a step (a sphere pair's by its owner), exactly as the
/// integrator moves it: the change of the stored energy not caused by a stiffness change,
/// and, on a moving surface, the trapezoidal work of the contact's force on the surface
/// (`wall`: the sum of the force on the sphere at the last and this step, and the
/// surface's displacement at the contact over the step). With the work of the forces on
/// the sphere, which `book_body` books for all its contacts at once, the rest is
/// dissipated: the friction, rolling and cohesion estimates of the law as they are, the
/// damping what remains.
fn book(t: &mut Tally, prev: &Spring, now: &Spring, e: &ContactEnergy, wall: Option<(Vec3, Vec3)>) {
    let w_wall = wall.map_or(0.0, |(f, d)| -0.5 * dot(f, d));
    let u_old = prev.energy_normal + prev.energy_tangential;
    let u_new = now.energy_normal + now.energy_tangential;
    let d = -w_wall - (u_new - u_old - e.stiffness_change);
    let est = e.friction + e.rolling + e.cohesion;
    t.friction += e.friction;
    t.rolling += e.rolling;
    t.cohesion += e.cohesion;
    t.damping += d - est;
    t.stiffness_change += e.stiffness_change;
    t.surface_work += w_wall;
}

/// Book the release of the spring of a contact that ended beyond the search (apart by more
/// than the reach): its energy goes to the dashpots' share.
pub(super) fn book_released(t: &mut Tally, spring: &Spring) {
    book(
        t,
        spring,
        &Spring::default(),
        &ContactEnergy::default(),
        None,
    );
}

/// Book the trapezoidal work of a sphere's contact forces and torques over a step (`force`
/// and `torque`: their totals of the last step plus this step's; `dx`, `dth`: the sphere's
/// displacement and rotation) as dissipation. The sphere moves as one, so the sum over its
/// contacts of each one's work is the work of their total: booked once per sphere, it
/// needs no force per contact in the history.
#[inline]
fn book_body(t: &mut Tally, force: Vec3, torque: Vec3, dx: Vec3, dth: Vec3) {
    t.damping -= 0.5 * (dot(force, dx) + dot(torque, dth));
}

/// The sphere a first pass is at: what its contacts read of it. The phases take it by
/// value and are `#[inline(always)]`: by reference, or left to the inliner, it stayed a
/// struct on the stack, copied and reloaded per sphere (4% more instructions in
/// `bench dem`).
#[derive(Clone, Copy)]
struct Owner<'a> {
    i: usize,
    x: Vec3,
    radius: f64,
    /// Its side of a contact (a local of the pass, not copied into each use).
    body: &'a Body,
    /// Mid-step and predicted velocity and spin.
    v: Vec3,
    w: Vec3,
    v_pred: Vec3,
    w_pred: Vec3,
}

/// A sphere pair's geometry at the owner: the unit normal towards the partner and the
/// overlap (negative: a gap).
struct PairGeometry {
    normal: Vec3,
    overlap: f64,
    radius_j: f64,
}

/// A surface contact evaluated against its old spring: what booking it needs.
struct Evaluated {
    prev: Spring,
    spring: Spring,
    o: Outcome,
}

/// The first pass for sphere `i`: find the contacts it owns (sphere pairs with a partner
/// of larger id, walls, triangles), evaluate them in key order against their springs (the
/// pairs' in `springs`, its slots of the half list; the surfaces' in its old history `old`,
/// with `old_forces` their forces), advance the pairs' springs in place and push its
/// surfaces' onto `sc.next`, put the pairs' results into `records` (its part of the half
/// list: one per pair it owns, zero for a pair apart) and the walls' onto `sc.walls_out`,
/// and book the contacts' energies in its tally. The sphere pairs come straight from the
/// Verlet list, already in key order (sphere keys sort before surface keys); the surfaces
/// through a short list of their own.
///
/// Its phases, as LAMMPS GRANULAR separates them: the candidates of each kind, each one's
/// geometry (`pair_geometry`, `surface_motion`), the law (`pair_law`, `surface_law`), and
/// the booking of forces, energy and history (`book_pair`, `book_surface`, `book_ended`).
#[allow(clippy::too_many_arguments)]
pub(super) fn sphere_contacts(
    i: usize,
    s: &View,
    verlet: &Verlet,
    sc: &mut ChunkScratch,
    (old, old_forces): (&[Entry], &[Vec3]),
    (springs, records): (&mut [Spring], &mut [Record]),
    tally: &mut Tally,
) {
    debug_assert_eq!(old.len(), old_forces.len(), "a sphere pair parked by key");
    let bi = s.body(i);
    let me = Owner {
        i,
        x: s.x[i],
        radius: s.radius[i],
        body: &bi,
        v: s.v[i],
        w: s.w[i],
        v_pred: s.v_pred[i],
        w_pred: s.w_pred[i],
    };
    sc.used.clear();
    sc.used.resize(old.len(), false);
    let mut stored = 0.0;
    own_pairs(me, s, verlet, (springs, records), tally, &mut stored);
    // a ghost's surfaces are its own rank's
    if i < s.owned {
        find_surfaces(me, s, sc);
        match_surface_springs(s, sc, old);
        surface_contacts(me, s, sc, (old, old_forces), tally, &mut stored);
        if s.h > 0.0 {
            book_ended(s, (old, old_forces), &sc.used, tally);
        }
    }
    tally.stored = stored;
    sc.next.close_sphere();
    sc.walls_start.push(sc.walls_out.len() as u32);
}

/// The sphere pairs `me` owns: the Verlet-list candidates of larger id, in id order (the
/// key order), each evaluated against the spring in its slot (`springs`, advanced in
/// place) and booked, its result into its record (`records`, one per candidate). A pair
/// apart beyond the reach whose slot holds a spring has ended: its spring is released.
#[inline(always)]
fn own_pairs(
    me: Owner,
    s: &View,
    verlet: &Verlet,
    (springs, records): (&mut [Spring], &mut [Record]),
    tally: &mut Tally,
    stored: &mut f64,
) {
    let (a, b) = (verlet.own[me.i] as usize, verlet.start[me.i + 1] as usize);
    let slots = records.iter_mut().zip(springs.iter_mut());
    for ((rec, spring), &j) in slots.zip(&verlet.nbr[a..b]) {
        let j = j as usize;
        let Some(g) = pair_geometry(me, s, j) else {
            *rec = [[0.0; 3]; 3];
            if *spring != Spring::default() {
                if s.h > 0.0 {
                    book_released(tally, spring);
                }
                *spring = Spring::default();
            }
            continue;
        };
        let prev = *spring;
        let o = pair_law(me, s, j, &g, spring);
        *rec = [o.force, o.torque, o.torque_other];
        book_pair(s.h, (&prev, spring), &o, tally, stored);
    }
}

/// The geometry of the pair (`me`, `j`): `None` when they are apart by the reach or more
/// (or coincide, with no normal).
#[inline(always)]
fn pair_geometry(me: Owner, s: &View, j: usize) -> Option<PairGeometry> {
    let d = sub(s.x[j], me.x);
    let d2 = dot(d, d);
    let rj = s.radius[j];
    let rr = me.radius + rj;
    let cut = rr + s.reach;
    if d2 >= cut * cut || d2 == 0.0 {
        return None;
    }
    let dist = d2.sqrt();
    Some(PairGeometry {
        normal: scale(d, 1.0 / dist),
        overlap: rr - dist,
        radius_j: rj,
    })
}

/// The sphere-sphere law on the pair (`me`, `j`) at its relative motion, its spring
/// advanced in place.
#[inline(always)]
fn pair_law(me: Owner, s: &View, j: usize, g: &PairGeometry, spring: &mut Spring) -> Outcome {
    let (n, ri, rj) = (g.normal, me.radius, g.radius_j);
    // relative velocity at the contact: (v_i - v_j) + (R_i w_i + R_j w_j) x n, both
    // mid-step and predicted (exactly the negative of the partner's)
    let arm_half = add(scale(me.w, ri), scale(s.w[j], rj));
    let arm = add(scale(me.w_pred, ri), scale(s.w_pred[j], rj));
    let kin = Kinematics {
        velocity_half: add(sub(me.v, s.v[j]), cross(arm_half, n)),
        velocity: add(sub(me.v_pred, s.v_pred[j]), cross(arm, n)),
        spin_half: sub(me.w, s.w[j]),
        spin: sub(me.w_pred, s.w_pred[j]),
    };
    let pair = Pair::spheres(&s.grain, me.body, &s.body(j));
    evaluate_with(s.contact, s.zeta, &pair, n, g.overlap, &kin, spring, s.h)
}

/// Book a sphere pair: its energy over the step (from the spring `prev` to `now`) and,
/// while it acts, what it stores.
#[inline(always)]
fn book_pair(
    h: f64,
    (prev, now): (&Spring, &Spring),
    o: &Outcome,
    tally: &mut Tally,
    stored: &mut f64,
) {
    if h > 0.0 {
        book(tally, prev, now, &o.energy, None);
    }
    if o.acting {
        *stored += o.energy.stored;
    }
}

/// The surfaces `me` touches onto `sc.geo`, in key order: planes, box faces and mesh
/// triangles.
#[inline(always)]
fn find_surfaces(me: Owner, s: &View, sc: &mut ChunkScratch) {
    sc.geo.clear();
    wall_surfaces(me, s, &mut sc.geo);
    let tris = if s.meshes {
        s.cells.triangles(s.cells.cell[me.i] as usize)
    } else {
        &[]
    };
    mesh_surfaces(me, s, tris, sc);
    // the planes' and box faces' keys come in order (walls by index, faces by number); the
    // triangles' need the sort (keys are unique: the order is fixed)
    if !tris.is_empty() {
        sc.geo.sort_unstable_by_key(|g| g.key);
    }
    debug_assert!(sc.geo.is_sorted_by_key(|g| g.key));
}

/// The planes and box faces `me` touches.
#[inline(always)]
fn wall_surfaces(me: Owner, s: &View, geo: &mut Vec<Geo>) {
    let (xi, ri, bi) = (me.x, me.radius, me.body);
    for (w, wall) in s.walls.iter().enumerate() {
        let range = |m: f64| wall.contact.range(bi, &wall_body(wall, m));
        match &wall.shape {
            WallShape::Plane(p) => {
                if let Some(t) = sphere_plane(xi, ri, range(f64::INFINITY), p) {
                    geo.push(Geo {
                        key: surface_key(w as u32, 0),
                        surface: Surface::Wall(w as u32),
                        normal: t.normal,
                        overlap: t.overlap,
                        slot: NO_SLOT,
                    });
                }
            }
            WallShape::Box(b) => {
                let r = range(f64::INFINITY);
                for f in (0..6).filter(|&f| b.faces[f]) {
                    if let Some(t) = sphere_box_face(xi, ri, r, b, f) {
                        geo.push(Geo {
                            key: surface_key(w as u32, f as u32),
                            surface: Surface::Wall(w as u32),
                            normal: t.normal,
                            overlap: t.overlap,
                            slot: NO_SLOT,
                        });
                    }
                }
            }
            WallShape::Mesh(_) => {}
        }
    }
}

/// The triangles `me` touches of those listed in its cell (`tris`), mesh by mesh.
#[inline(always)]
fn mesh_surfaces(me: Owner, s: &View, tris: &[(u32, u32)], sc: &mut ChunkScratch) {
    let (xi, ri) = (me.x, me.radius);
    let mut k = 0;
    while k < tris.len() {
        let w = tris[k].0;
        let mut e = k;
        while e < tris.len() && tris[e].0 == w {
            e += 1;
        }
        let wall = &s.walls[w as usize];
        let WallShape::Mesh(mesh) = &wall.shape else {
            unreachable!("triangles are listed for meshes only")
        };
        let range = wall.contact.range(me.body, &wall_body(wall, f64::INFINITY));
        sc.tri_hits.clear();
        for &(_, t) in &tris[k..e] {
            if let Some(hit) = sphere_triangle(xi, ri, range, mesh, t) {
                sc.tri_hits.push(hit);
            }
        }
        filter_mesh_hits(&sc.tri_hits, &mesh.tris, ri, &mut sc.keep);
        for (hit, &keep) in sc.tri_hits.iter().zip(&sc.keep) {
            if keep {
                sc.geo.push(Geo {
                    key: surface_key(w, hit.triangle),
                    surface: Surface::Mesh {
                        wall: w,
                        tri: hit.triangle,
                        weights: hit.weights,
                    },
                    normal: hit.touch.normal,
                    overlap: hit.touch.overlap,
                    slot: NO_SLOT,
                });
            }
        }
        k = e;
    }
}

/// Springs from the old history's surface contacts `old` for the surfaces of `sc.geo`:
/// both sorted by key, a merge.
#[inline]
fn match_surface_springs(s: &View, sc: &mut ChunkScratch, old: &[Entry]) {
    let mut k = 0;
    for g in sc.geo.iter_mut() {
        while k < old.len() && old[k].key < g.key {
            k += 1;
        }
        if k < old.len() && old[k].key == g.key {
            g.slot = k as u32;
            sc.used[k] = true;
        }
    }
    take_over_across_edges(s, sc, old);
}

/// A triangle contact new to its triangle takes over the spring of a triangle of the same
/// mesh, sharing a node with it, that the sphere has left (rolling across an edge).
fn take_over_across_edges(s: &View, sc: &mut ChunkScratch, old: &[Entry]) {
    for g in sc.geo.iter_mut() {
        let Surface::Mesh { wall, tri, .. } = g.surface else {
            continue;
        };
        if g.slot != NO_SLOT {
            continue;
        }
        let WallShape::Mesh(mesh) = &s.walls[wall as usize].shape else {
            continue;
        };
        let nodes = mesh.tris[tri as usize];
        for (k, e) in old.iter().enumerate() {
            if sc.used[k] {
                continue;
            }
            if let Some((w2, t2)) = surface_of(e.key) {
                let shares = w2 == wall
                    && mesh
                        .tris
                        .get(t2 as usize)
                        .is_some_and(|n2| n2.iter().any(|a| nodes.contains(a)));
                if shares {
                    g.slot = k as u32;
                    sc.used[k] = true;
                    break;
                }
            }
        }
    }
}

/// Evaluate and book the surface contacts of `sc.geo` in key order, against the old
/// history's springs and forces `old`.
#[inline(always)]
fn surface_contacts(
    me: Owner,
    s: &View,
    sc: &mut ChunkScratch,
    (old, old_forces): (&[Entry], &[Vec3]),
    tally: &mut Tally,
    stored: &mut f64,
) {
    for gi in 0..sc.geo.len() {
        let g = sc.geo[gi];
        let (w, vs, pair) = surface_motion(me, s, &g.surface);
        let (prev, prev_force) = if g.slot == NO_SLOT {
            (Spring::default(), [0.0; 3])
        } else {
            let k = g.slot as usize;
            (old[k].spring, old_forces[k])
        };
        let mut spring = prev;
        let o = surface_law(me, s, (w, vs, &pair), &g, &mut spring);
        let e = Evaluated { prev, spring, o };
        book_surface(me, s, sc, (&g, vs, prev_force), &e, tally, stored);
    }
}

/// The surface's velocity at the contact and the law's pair, for a wall or a triangle
/// (whose nodes' motion and inverse masses are weighted at the contact point).
#[inline(always)]
fn surface_motion(me: Owner, s: &View, surface: &Surface) -> (u32, Vec3, Pair) {
    let bi = me.body;
    match *surface {
        Surface::Wall(w) => {
            let wall = &s.walls[w as usize];
            let vs = match &wall.shape {
                WallShape::Plane(p) => p.velocity,
                _ => [0.0; 3],
            };
            (w, vs, Pair::new(bi, &wall_body(wall, f64::INFINITY)))
        }
        Surface::Mesh {
            wall: w,
            tri,
            weights,
        } => {
            let wall = &s.walls[w as usize];
            let WallShape::Mesh(mesh) = &wall.shape else {
                unreachable!()
            };
            let nodes = mesh.tris[tri as usize];
            let mut vs = [0.0; 3];
            let mut inv = 0.0;
            for (&a, &wk) in nodes.iter().zip(&weights) {
                vs = add(vs, scale(mesh.v[a as usize], wk));
                inv += wk * wk * mesh.inverse_mass[a as usize];
            }
            (w, vs, Pair::new(bi, &wall_body(wall, 1.0 / inv)))
        }
    }
}

/// Wall `w`'s law on the contact `g` with a surface moving at `vs`, its spring advanced in
/// place.
#[inline(always)]
fn surface_law(
    me: Owner,
    s: &View,
    (w, vs, pair): (u32, Vec3, &Pair),
    g: &Geo,
    spring: &mut Spring,
) -> Outcome {
    let n = g.normal;
    let (wall, zeta) = (&s.walls[w as usize], s.zeta_walls[w as usize]);
    let (vi, wi, vpi, wpi, ri) = (me.v, me.w, me.v_pred, me.w_pred, me.radius);
    // relative velocity at the contact: (v_i - v_s) + R_i w_i x n, mid-step and predicted
    let kin = Kinematics {
        velocity_half: add(sub(vi, vs), cross(scale(wi, ri), n)),
        velocity: add(sub(vpi, vs), cross(scale(wpi, ri), n)),
        spin_half: wi,
        spin: wpi,
    };
    evaluate_with(&wall.contact, zeta, pair, n, g.overlap, &kin, spring, s.h)
}

/// Book a surface contact (its force on the sphere at the last step `prev_force`, the
/// surface's velocity `vs`): its force and torque for the second pass, its energy over the
/// step with the work on the moving surface, its spring and force while it acts, and a
/// triangle's reaction on its mesh.
#[inline(always)]
fn book_surface(
    me: Owner,
    s: &View,
    sc: &mut ChunkScratch,
    (g, vs, prev_force): (&Geo, Vec3, Vec3),
    e: &Evaluated,
    tally: &mut Tally,
    stored: &mut f64,
) {
    let o = &e.o;
    let h = s.h;
    sc.walls_out.push((o.force, o.torque));
    if h > 0.0 {
        let work = (add(prev_force, o.force), scale(vs, h));
        book(tally, &e.prev, &e.spring, &o.energy, Some(work));
    }
    if o.acting {
        *stored += o.energy.stored;
        sc.next.entries.push(Entry {
            key: g.key,
            spring: e.spring,
        });
        sc.next.surface_force.push(o.force);
    }
    if let Surface::Mesh { wall, tri, weights } = g.surface {
        if o.force != [0.0; 3] {
            sc.hits.push(Hit {
                wall,
                tri,
                id: s.id[me.i],
                weights,
                force: neg(o.force),
            });
        }
    }
}

/// Book the surface contacts of the old history `old` not `used` this step, which ended
/// beyond the search (apart by more than the reach): their springs' energy released and
/// the last half of the trapezoid of their work on the surface, with the wall's motion at
/// the triangle's centroid for a mesh (their work on the sphere is in its total force of
/// the last step).
fn book_ended(s: &View, (old, old_forces): (&[Entry], &[Vec3]), used: &[bool], tally: &mut Tally) {
    let h = s.h;
    for ((e, &force), &used) in old.iter().zip(old_forces).zip(used) {
        if used {
            continue;
        }
        let Some((w, el)) = surface_of(e.key) else {
            unreachable!("a sphere pair's spring is in its slot")
        };
        let vs = match &s.walls[w as usize].shape {
            WallShape::Plane(p) => p.velocity,
            WallShape::Box(_) => [0.0; 3],
            WallShape::Mesh(m) => m.tris.get(el as usize).map_or([0.0; 3], |t| {
                let sum = add(
                    add(m.v[t[0] as usize], m.v[t[1] as usize]),
                    m.v[t[2] as usize],
                );
                scale(sum, 1.0 / 3.0)
            }),
        };
        // the springs' energy is released: the dashpots' share (by the remainder rule)
        let released = ContactEnergy::default();
        book(
            tally,
            &e.spring,
            &Spring::default(),
            &released,
            Some((force, scale(vs, h))),
        );
    }
}

/// What the second pass reads: the first pass's results.
pub(super) struct Results<'a> {
    /// Each pair's result, in the half list's order (`Verlet::pair_start`).
    pub(super) records: &'a [Record],
    pub(super) chunks: &'a [ChunkScratch],
}

/// The second pass for sphere `i`, the `m`-th of chunk `chunk`: sum its contacts' forces and
/// torques in key order (the sphere pairs by the partner's id, each from the record of its
/// owner, then the walls), book their work on the sphere (mid-step velocity and spin `v`,
/// `w`, step `h`) against its contact force and torque of the last step `last`, and return
/// the sums.
///
/// The sums are those a sphere evaluating all its pairs itself would make, bit for bit: a
/// partner's side is the exact negative of the owner's (`contact.rs`), and the contacts
/// are added in the same order. A pair apart adds its record's zeros, which leave a sum as
/// it is: a sum that starts at +0 is never -0, and adding +0 or -0 to anything else
/// changes nothing.
pub(super) fn sum_contacts(
    (i, chunk, m): (usize, usize, usize),
    verlet: &Verlet,
    r: &Results,
    (v, w, h): (Vec3, Vec3, f64),
    last: (Vec3, Vec3),
    tally: &mut Tally,
) -> (Vec3, Vec3) {
    let mut force = [0.0; 3];
    let mut torque = [0.0; 3];
    // the partners of smaller id first, then those the sphere owns (its list's order)
    let (a, o) = (verlet.start[i] as usize, verlet.own[i] as usize);
    for &p in &verlet.pair_of[a..o] {
        let rec = &r.records[p as usize];
        force = add(force, neg(rec[0]));
        torque = add(torque, rec[2]);
    }
    let (pa, pb) = (
        verlet.pair_start[i] as usize,
        verlet.pair_start[i + 1] as usize,
    );
    for rec in &r.records[pa..pb] {
        force = add(force, rec[0]);
        torque = add(torque, rec[1]);
    }
    let sc = &r.chunks[chunk];
    let (wa, wb) = (sc.walls_start[m] as usize, sc.walls_start[m + 1] as usize);
    for &(f, t) in &sc.walls_out[wa..wb] {
        force = add(force, f);
        torque = add(torque, t);
    }
    if h > 0.0 {
        let (dx, dth) = (scale(v, h), scale(w, h));
        book_body(tally, add(last.0, force), add(last.1, torque), dx, dth);
    }
    (force, torque)
}
