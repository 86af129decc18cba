//! Piles of spheres: the contact history through a re-sort and a checkpoint, the thread
//! count, and the energy ledger of damped runs (docs/dem-model.md reports the numbers). The
//! single-contact physics is in `dem_physics.rs`. Run with
//! `cargo test --release -p brisance --test dem_piles -- --nocapture`.

use brisance::dem::*;
use brisance::geometry::Vec3;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

mod dem_support;
use dem_support::*;

/// Spheres of radius `r` (within 5%) on a jittered cubic lattice `n`, 5 to 15% of a radius
/// apart, in a box open at the top, random velocities up to `v` m/s, under gravity;
/// `floor_mesh`: the box floor is a two-triangle mesh.
fn pile(
    n: [usize; 3],
    r: f64,
    v: f64,
    seed: u64,
    model: ContactModel,
    floor_mesh: bool,
) -> DemPart {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut p = DemPart::new(GRAIN, model, [0.0, 0.0, -9.81]).unwrap();
    let a = 2.15 * r;
    let size = [n[0] as f64 * a, n[1] as f64 * a, n[2] as f64 * a];
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let mut x = [
                    (i as f64 + 0.5) * a,
                    (j as f64 + 0.5) * a,
                    (k as f64 + 0.5) * a,
                ];
                for c in x.iter_mut() {
                    *c += (rng.gen::<f64>() - 0.5) * 0.04 * r;
                }
                let u: Vec3 = [
                    v * (rng.gen::<f64>() - 0.5),
                    v * (rng.gen::<f64>() - 0.5),
                    v * (rng.gen::<f64>() - 0.5),
                ];
                let rr = r * (0.95 + 0.1 * rng.gen::<f64>());
                p.add_sphere(x, u, rr);
            }
        }
    }
    let faces = [true, true, true, true, !floor_mesh, false];
    p.add_wall(Wall::rigid(
        "box",
        WallShape::Box(BoxWall {
            min: [0.0; 3],
            max: [size[0], size[1], 2.0 * size[2]],
            faces,
        }),
        model,
    ))
    .unwrap();
    if floor_mesh {
        let (x, y) = (size[0], size[1]);
        p.add_wall(Wall::rigid(
            "floor",
            WallShape::Mesh(TriangleMesh::rigid(
                vec![[0.0, 0.0, 0.0], [x, 0.0, 0.0], [x, y, 0.0], [0.0, y, 0.0]],
                vec![[0, 1, 2], [0, 2, 3]],
            )),
            model,
        ))
        .unwrap();
    }
    p
}

/// The dry-sand law with a soft direct stiffness (1e3 N/m instead of about 2e5), so that a
/// pile settles within a few thousand steps.
fn soft_sand() -> ContactModel {
    ContactModel {
        normal: Normal::Linear(LinearStiffness::Direct { stiffness: 1e3 }),
        ..sand_dry().contact
    }
}

/// Everything of the state, by sphere id, as bits.
fn fingerprint(p: &DemPart) -> Vec<(u64, Vec<u64>)> {
    let mut out: Vec<(u64, Vec<u64>)> = (0..p.len())
        .map(|i| {
            let mut b: Vec<u64> = vec![];
            for v in [p.x[i], p.v[i], p.omega[i], p.force[i], p.torque[i]] {
                b.extend(v.iter().map(|c| c.to_bits()));
            }
            for e in p.history.sphere(i) {
                b.push(e.key);
                b.extend(e.spring.displacement.iter().map(|c| c.to_bits()));
                b.push(e.spring.energy_tangential.to_bits());
            }
            let t = p.tally[i];
            for c in [t.stored, t.damping, t.friction, t.rolling] {
                b.push(c.to_bits());
            }
            (p.id[i], b)
        })
        .collect();
    out.sort_by_key(|e| e.0);
    out
}

fn mesh_impulse_bits(p: &DemPart) -> Vec<u64> {
    p.walls
        .iter()
        .filter_map(|w| match &w.shape {
            WallShape::Mesh(m) => Some(m.impulse.iter().flatten().map(|c| c.to_bits())),
            _ => None,
        })
        .flatten()
        .collect()
}

/// Test 5: the contact history survives a re-sort and a checkpoint. A pile of 512 spheres
/// (the soft sand law: friction, rolling resistance, damping) is run 600 steps straight; again with the spheres put in a random order at step 310;
/// again through a bincode round trip at step 310. All three end bit for bit alike
/// (positions, velocities, spins, forces, springs, energy tallies), and contacts with
/// springs exist at the moment of the permutation.
#[test]
fn history_survives_resort_and_checkpoint() {
    let model = soft_sand();
    let make = || pile([8, 8, 8], 1e-3, 0.3, 11, model, true);
    let mut a = make();
    let h = a.stable_dt();
    for _ in 0..600 {
        a.step(h);
    }
    let mut b = make();
    let mut c = make();
    for _ in 0..310 {
        b.step(h);
        c.step(h);
    }
    let (pairs, walls) = b.contact_count();
    let mut order: Vec<u32> = (0..b.len() as u32).collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    for i in (1..order.len()).rev() {
        order.swap(i, rng.gen_range(0..=i));
    }
    b.permute(&order);
    let bytes = bincode::serialize(&c).unwrap();
    let mut c: DemPart = bincode::deserialize(&bytes).unwrap();
    for _ in 310..600 {
        b.step(h);
        c.step(h);
    }
    println!(
        "at the permutation: {pairs} sphere pairs and {walls} wall contacts touching; \
         checkpoint {} bytes",
        bytes.len()
    );
    assert!(pairs > 50 && walls > 10);
    let fa = fingerprint(&a);
    assert!(fa == fingerprint(&b), "re-sort changed the run");
    assert!(fa == fingerprint(&c), "checkpoint changed the run");
    assert_eq!(mesh_impulse_bits(&a), mesh_impulse_bits(&c));
    assert_eq!(a.energies(), b.energies());
}

/// Test 6: the same pile of 2,048 spheres settling (the soft sand law, a mesh floor and box
/// walls), run in rayon pools of 1 and 2 threads, ends bit for bit alike, mesh reactions
/// included.
#[test]
fn thread_count_does_not_change_the_run() {
    let model = soft_sand();
    let mut runs = vec![];
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let p = pool.install(|| {
            let mut p = pile([16, 16, 8], 1e-3, 0.3, 7, model, true);
            let h = p.stable_dt();
            for _ in 0..1500 {
                p.advance(h, h);
            }
            p
        });
        let (pairs, walls) = p.contact_count();
        println!("{threads} thread(s): {pairs} pairs, {walls} wall contacts touching");
        assert!(pairs > 1000 && walls > 200);
        runs.push((fingerprint(&p), mesh_impulse_bits(&p), p.energies()));
    }
    assert!(
        runs[0].0 == runs[1].0,
        "state differs between 1 and 2 threads"
    );
    assert_eq!(runs[0].1, runs[1].1);
    assert_eq!(runs[0].2, runs[1].2);
}

/// Test 6b: the same kind of pile split among 3 ranks (threads of one process), each owning
/// the spheres whose centres lie in its block of a grid over the box, with ghost copies of
/// the others' spheres across the cuts, spheres moving between the ranks as they fly and
/// the mesh floor's reactions summed over the ranks: after 1,200 steps the pile gathered
/// from the ranks is the pile of one process bit for bit (state, springs, energy tallies),
/// and so are the mesh reactions and the energies summed over the ranks.
#[test]
fn a_pile_split_among_ranks_is_the_pile_of_one_process() {
    use brisance::dem::ranks;
    use brisance::grid::Grid;
    use brisance::parallel::rcb::Decomposition;
    use brisance::parallel::threads::ThreadRank;
    use brisance::parallel::Comm;

    let model = soft_sand();
    let make = || pile([12, 12, 6], 1e-3, 3.0, 3, model, true);
    let steps = 1200;
    let mut one = make();
    let h = one.stable_dt();
    for _ in 0..steps {
        one.advance(h, h);
    }
    let a = 2.15e-3;
    let grid = Grid::new([0.0; 3], [12.0 * a, 12.0 * a, 12.0 * a], 2e-3);
    // (the gas's cut, which decides what each rank's gas would see: the soil cuts the grid
    // by its own spheres)
    let cut = Decomposition::bisect(grid.n, 3, &mut |b, axis| vec![1; b.hi[axis] - b.lo[axis]]);
    let runs: Vec<_> = std::thread::scope(|sc| {
        let handles: Vec<_> = ThreadRank::group(3)
            .into_iter()
            .map(|comm| {
                let (grid, cut, make) = (&grid, &cut, &make);
                sc.spawn(move || {
                    let mut p = make();
                    ranks::split(&mut p, grid, cut, comm.rank(), 1.1);
                    let start: Vec<u64> = p.id[..p.len()].to_vec();
                    for _ in 0..steps {
                        p.advance_on(h, h, &comm);
                    }
                    let end: Vec<u64> = p.id[..p.len()].to_vec();
                    let energies = ranks::energies_on(&p, &comm);
                    let whole = ranks::gather_whole(&p, &comm);
                    let moved = start.iter().filter(|i| !end.contains(i)).count();
                    let state = (p.ghosts(), ranks::cuts(&p));
                    (moved, state, mesh_impulse_bits(&p), energies, whole)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let whole = runs[0].4.as_ref().expect("rank 0 gathers the pile");
    assert_eq!(whole.len(), one.len());
    // the spheres that end on another rank than they started on
    let moved: usize = runs.iter().map(|r| r.0).sum();
    let ghosts: Vec<usize> = runs.iter().map(|r| r.1 .0).collect();
    let cuts = runs[0].1 .1;
    println!(
        "{moved} spheres changed rank, the pile was cut again {cuts} times; ghosts per rank \
         at the end {ghosts:?}"
    );
    assert!(
        moved > 20,
        "too few spheres moved between the ranks to test it"
    );
    assert!(ghosts.iter().all(|&g| g > 0));
    assert!(
        fingerprint(whole) == fingerprint(&one),
        "the split changed the run"
    );
    for (r, run) in runs.iter().enumerate() {
        assert_eq!(run.2, mesh_impulse_bits(&one), "mesh reactions on rank {r}");
        assert_eq!(run.3, one.energies(), "energies on rank {r}");
    }
}

/// Test 7: the energy ledger closes for damped runs with friction and rolling resistance:
/// 512 spheres thrown into a box under gravity for 0.01 s at the stable step, with the sand
/// preset (linear), with Hertz-Mindlin contacts (restitution 0.5, whose tangential
/// stiffness changes with the overlap: booked as `stiffness_change`), with the sand preset
/// plus a liquid bridge, and with the sand preset driven as the gas will drive it: advances
/// of random length (1 to 3 stable steps, in whole sub-steps) with upward impulses on a
/// random 5% of the spheres before each. Kinetic + springs + gravity potential + dissipated
/// minus external work stays at its initial value within 1e-8 of the energy dissipated or
/// received by then, at every advance. Every contact books the trapezoidal work of its
/// forces, which is what velocity Verlet gives the spheres up to a telescoping
/// `h^2 |F|^2 / 8M` per sphere that the balance subtracts (`verlet`; docs/dem-model.md
/// section 7), so what is left is round-off; a wrong lever arm, a missing reaction or a
/// force not booked would show at the percent level.
#[test]
fn energy_ledger_closes() {
    let sand = sand_dry().contact;
    let hertz = ContactModel {
        normal: Normal::Hertz,
        damping: Damping::Restitution { restitution: 0.5 },
        tangential: Tangential::History {
            stiffness: TangentialStiffness::Mindlin,
            friction_static: 0.5,
            friction_dynamic: 0.3,
            decay: 1.0,
        },
        rolling: Rolling::ConstantTorque { coefficient: 0.1 },
        ..Default::default()
    };
    let wet = ContactModel {
        cohesion: Cohesion::Capillary {
            surface_tension: 0.072,
            contact_angle: 0.2,
            volume_fraction: 1e-3,
            max_gap: f64::INFINITY,
        },
        ..sand
    };
    let cases = [
        ("sand_dry", sand, false),
        ("hertz", hertz, false),
        ("capillary", wet, false),
        ("sand_dry, impulses", sand, true),
    ];
    for (name, model, kicked) in cases {
        let mut p = pile([8, 8, 8], 1e-3, 1.0, 3, model, false);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let h = p.stable_dt();
        let e0 = p.energies();
        let b0 = e0.balance();
        let ke0 = e0.translational + e0.rotational;
        let mut worst = 0.0f64;
        while p.time < 0.01 {
            let dt = if kicked {
                for i in 0..p.len() {
                    if rng.gen::<f64>() < 0.05 {
                        let m = p.mass[i];
                        p.add_impulse(i, [0.0, 0.0, m * 0.2 * rng.gen::<f64>()]);
                    }
                }
                h * (1.0 + 2.0 * rng.gen::<f64>())
            } else {
                h
            };
            p.advance(dt, h);
            let e = p.energies();
            let scale = e.dissipated() + e.external_work.abs();
            if scale > 0.01 * ke0 {
                worst = worst.max((e.balance() - b0).abs() / scale);
            }
        }
        let e = p.energies();
        println!(
            "ledger {name}: {} steps of {h:.3e} s or shorter; kinetic {:.4e} + {:.4e}, springs \
             {:.4e}, gravity {:.4e} (from {:.4e}), damping {:.4e}, friction {:.4e}, rolling \
             {:.4e}, cohesion {:.4e}, stiffness change {:.4e}, external work {:.4e}, verlet \
             {:.3e}; residual {:.3e} J (worst over the run {worst:.3e} of dissipated + received)",
            p.steps,
            e.translational,
            e.rotational,
            e.spring,
            e.gravity_potential,
            e0.gravity_potential,
            e.damping,
            e.friction,
            e.rolling,
            e.cohesion,
            e.stiffness_change,
            e.external_work,
            e.verlet,
            e.balance() - b0,
        );
        assert!(e.friction > 0.0 && e.rolling > 0.0 && e.damping > 0.0);
        assert!(worst < 1e-8, "ledger residual {worst}");
    }
}
