//! `brisance repose` on a small, soft pile: the angle responds to friction as a sand pile
//! must, and the pour is the same for any thread count. (The angle fit itself is tested
//! exactly on synthetic cones in `src/repose/fit.rs`.)
//!
//! 300 spheres of the buried case's size, the sand_dry law with NORMK 1e-4 instead of 0.01
//! (a 10 times longer step, so the test takes seconds; the angle of a pile at rest depends
//! on friction, not on the stiffness, to first order).

use brisance::repose::{pour, ReposeOptions, ReposeReport};

fn small(friction: Option<f64>, rolling: Option<f64>) -> ReposeOptions {
    ReposeOptions {
        spheres: 300,
        normk: Some(1e-4),
        friction,
        rolling,
        ..Default::default()
    }
}

fn run(o: &ReposeOptions, threads: usize) -> (Vec<(u64, [u64; 3])>, ReposeReport) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let (part, r) = pool.install(|| pour(o, &mut |_, _, _| {})).unwrap();
    let mut state: Vec<(u64, [u64; 3])> = (0..part.len())
        .map(|i| (part.id[i], part.x[i].map(f64::to_bits)))
        .collect();
    state.sort_unstable();
    (state, r)
}

/// A pile of the preset's friction (0.5, rolling friction 0.3) stands clearly steeper than
/// one of nearly frictionless spheres (0.05, no rolling friction), which spreads into a
/// low mound, and both come to rest.
/// Tolerances: the small pile's sector scatter is several degrees, so the band is wide.
#[test]
fn friction_makes_the_pile_steep_and_the_pour_is_deterministic() {
    let rough = small(None, None);
    let (s1, r1) = run(&rough, 1);
    let (s2, r2) = run(&rough, 2);
    assert!(s1 == s2, "the pile differs between 1 and 2 threads");
    assert_eq!(r1.fit.angle_deg.to_bits(), r2.fit.angle_deg.to_bits());
    let (_, smooth) = run(&small(Some(0.05), Some(0.0)), 2);
    for (name, r) in [("rough", &r1), ("smooth", &smooth)] {
        println!(
            "{name}: {:.2} deg (sd {:.2} over {} sectors), radius {:.3} m, height {:.3} m, {} off the floor, settled {} after {:.3} s",
            r.fit.angle_deg,
            r.fit.sector_sd_deg,
            r.fit.sectors.len(),
            r.pile_radius,
            r.height,
            r.off_floor,
            r.settled,
            r.settling_time
        );
        assert!(r.settled, "{name}: not at rest");
    }
    assert!(
        r1.fit.angle_deg > smooth.fit.angle_deg + 5.0,
        "rough {:.2} deg against smooth {:.2} deg",
        r1.fit.angle_deg,
        smooth.fit.angle_deg
    );
    assert!(
        smooth.fit.angle_deg < 12.0,
        "smooth {:.2} deg",
        smooth.fit.angle_deg
    );
    assert!(
        r1.pile_radius < smooth.pile_radius,
        "the rough pile spread as far"
    );
}
