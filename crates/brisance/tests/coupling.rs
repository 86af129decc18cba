//! Gas on shells: impacts on a facet, the load of gas at rest on a free plate, momentum
//! balance, and a plate in still air with the ambient balance on. Each test states its
//! reference value and tolerance.

use brisance::couple::{
    BodySet, CellLists, DomainFaces, DriftTally, FacetPart, FacetSet, SphereSet, SphereSurface,
    Surfaces, WallSet,
};
use brisance::grid::Grid;
use brisance::{load_str, Driver, Overrides};

fn run(text: &str, set: &[&str]) -> Driver {
    let ov = Overrides {
        set: set.iter().map(|s| s.to_string()).collect(),
        resolution: None,
    };
    let case = load_str(text, "case.toml", &ov).unwrap_or_else(|e| panic!("{e}"));
    let mut d = Driver::new(&case).expect("setup");
    d.run(&mut |_| {}).expect("run");
    d
}

/// The triangle of the facet tests, its nodes of inverse masses `inv_mass`, and the
/// particle (mass `PARTICLE_MASS`, velocity `PARTICLE_VELOCITY`) that hits it: the drift's
/// tally and the particle's velocity after.
fn hit_the_triangle(rigid: bool, inv_mass: Vec<f64>) -> (DriftTally, [f64; 3]) {
    let grid = Grid::new([0.0; 3], [1.0; 3], 0.25);
    let x0 = TRIANGLE.to_vec();
    let part = FacetPart {
        tris: vec![[0, 1, 2]],
        rigid: vec![rigid],
        x1: x0.clone(),
        x0,
        vel: vec![[0.0; 3]; 3],
        inv_mass,
        smoothing: None,
    };
    let ids = vec![(0u32, 0u32)];
    let boxes = vec![([0.2, 0.2, 0.5], [0.8, 0.9, 0.55])];
    let mut lists = CellLists::default();
    lists.build(&grid, boxes.iter().copied(), &|_, _, _| true);
    let parts = vec![part];
    let faces = [brisance::case::FaceCondition::Reflect; 6];
    let no_walls = CellLists::default();
    let no_spheres = SphereSet::default();
    let surfaces = Surfaces {
        grid: &grid,
        faces: DomainFaces {
            lo: [0.0; 3],
            hi: [1.0; 3],
            faces: &faces,
            sensors: &[],
        },
        walls: WallSet {
            walls: &[],
            lists: &no_walls,
            sensors: &[],
        },
        facets: FacetSet {
            grid: &grid,
            parts: &parts,
            lists: &lists,
            ids: &ids,
            boxes: &boxes,
            sensors: &[],
        },
        spheres: SphereSurface {
            grid: &grid,
            set: &no_spheres,
            lists: &no_walls,
            dt: 1.0,
        },
        rigid: &BodySet::default(),
        sensors: &[],
    };
    let mut x = PARTICLE_START;
    let mut v = PARTICLE_VELOCITY;
    let mut tally = DriftTally::default();
    let mut scratch = vec![];
    assert!(surfaces.move_particle(
        &mut x,
        &mut v,
        1e-3,
        1e-3,
        PARTICLE_MASS,
        &mut tally,
        &mut scratch
    ));
    (tally, v)
}

/// The impulse `j` a surface took is the test particle's momentum change, from
/// `PARTICLE_VELOCITY` to `v`, to round-off (1e-12 of its momentum).
fn assert_particle_momentum_change(j: [f64; 3], v: [f64; 3]) {
    for k in 0..3 {
        let dp = PARTICLE_MASS * (PARTICLE_VELOCITY[k] - v[k]);
        assert!(
            (j[k] - dp).abs() <= 1e-12 * (PARTICLE_MASS * 400.0),
            "axis {k}: {} vs {dp}",
            j[k]
        );
    }
}

const TRIANGLE: [[f64; 3]; 3] = [[0.2, 0.2, 0.5], [0.8, 0.25, 0.5], [0.3, 0.9, 0.55]];
const PARTICLE_MASS: f64 = 1.0e-4;
const PARTICLE_START: [f64; 3] = [0.4, 0.45, 0.2];
const PARTICLE_VELOCITY: [f64; 3] = [30.0, -20.0, 400.0];

/// One particle on one triangle: the impulse goes to the three nodes in proportion to the
/// barycentric weights of the hit (the linear shape functions), the nodes' momentum change
/// equals the particle's exactly, and the particle's energy loss equals the energy the
/// nodes gain (momentum-consistent rule: exact for a single hit on nodes at rest).
#[test]
fn one_particle_on_a_facet_splits_its_impulse_by_the_shape_functions() {
    let masses = [2.0e-3, 3.0e-3, 5.0e-3];
    let (tally, v) = hit_the_triangle(false, masses.iter().map(|m| 1.0 / m).collect());
    let (m, v0) = (PARTICLE_MASS, PARTICLE_VELOCITY);
    assert_eq!(tally.node_impulses.len(), 3, "one hit, three nodes");
    // momentum: nodes gain what the particle lost, to round-off
    let mut jn = [0.0; 3];
    for (_, _, j) in &tally.node_impulses {
        for k in 0..3 {
            jn[k] += j[k];
        }
    }
    assert_particle_momentum_change(jn, v);
    // the split follows the barycentric weights of the hit point, found independently:
    // the hit point lies on the particle's straight path to the triangle's plane
    let p = TRIANGLE;
    let e1 = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
    let e2 = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
    let n = brisance::geometry::cross(e1, e2);
    let start = PARTICLE_START;
    let dot = brisance::geometry::dot;
    let s = dot(
        n,
        [p[0][0] - start[0], p[0][1] - start[1], p[0][2] - start[2]],
    ) / dot(n, v0);
    let hit = [
        start[0] + s * v0[0],
        start[1] + s * v0[1],
        start[2] + s * v0[2],
    ];
    let area2 = dot(n, n);
    let sub = brisance::geometry::sub;
    let w1 = dot(brisance::geometry::cross(sub(hit, p[0]), e2), n) / area2;
    let w2 = dot(brisance::geometry::cross(e1, sub(hit, p[0])), n) / area2;
    let w = [1.0 - w1 - w2, w1, w2];
    let total = dot(jn, jn).sqrt();
    for (a, (_, node, j)) in tally.node_impulses.iter().enumerate() {
        assert_eq!(*node as usize, a);
        let share = dot(*j, *j).sqrt() / total;
        assert!(
            (share - w[a]).abs() < 1e-9,
            "node {a}: share {share} vs weight {}",
            w[a]
        );
    }
    // energy: particle loss = sum |J_a|^2 / (2 M_a) for nodes at rest
    let e_particle = 0.5 * m * (dot(v0, v0) - dot(v, v));
    let e_nodes: f64 = tally
        .node_impulses
        .iter()
        .map(|(_, i, j)| dot(*j, *j) / (2.0 * masses[*i as usize]))
        .sum();
    assert!(
        (e_particle - e_nodes).abs() < 1e-12 * e_particle.abs().max(1e-30),
        "energy: particle lost {e_particle}, nodes gained {e_nodes}"
    );
    assert!((tally.work_on_shells.to_f64() - e_particle).abs() < 1e-12 * e_particle.abs());
}

/// One particle on a rigid triangle (all its nodes fixed): a specular rebound, no load on
/// the nodes, and the impulse, the particle's momentum change exactly, booked as the part's
/// held impulse (decision D31).
#[test]
fn a_hit_on_a_held_facet_is_booked_as_the_parts_held_impulse() {
    let (tally, v) = hit_the_triangle(true, vec![0.0; 3]);
    let v0 = PARTICLE_VELOCITY;
    let dot = brisance::geometry::dot;
    assert!(tally.node_impulses.is_empty(), "a held facet moves nothing");
    assert_eq!(tally.held_impulses.len(), 1, "one hit");
    let (p, j) = tally.held_impulses[0];
    assert_eq!(p, 0);
    assert_particle_momentum_change(j, v);
    // specular: the speed is kept and the impulse is along the normal
    assert!((dot(v, v) / dot(v0, v0) - 1.0).abs() < 1e-12);
    assert!(dot(j, j) > 0.0 && tally.work_on_shells.to_f64() == 0.0);
}

/// A free plate closing a box of still air, vacuum behind it. Over 40 us (the plate moves
/// by well under 1% of a cell and at a few m/s, so the gas pressure against it drops by
/// rho c v / p0 < 1%), its mean force is the ideal-gas pressure times its area, p0 A,
/// within 3% (shot noise of about 8,000 impacts: about 1.2%). The impulse the gas gave the
/// plate equals the plate's momentum change plus the impulse still pending, within 0.5%
/// (it is exact to round-off: the nodal impulses are summed and applied as they are).
#[test]
fn gas_at_rest_accelerates_a_free_plate_by_p0_a() {
    let text = r#"
[run]
end_time = "40 us"
seed = 7
[domain]
min = [0, 0, 0]
max = [0.1, 0.1, 0.1]
faces = { x_min = "reflect", x_max = "reflect", y_min = "reflect", y_max = "reflect", z_min = "reflect", z_max = "free" }
[air]
density = 1.275
n_particles = 200000
region = { shape = "box", min = [0, 0, 0], max = [0.1, 0.1, 0.08] }
[[shells]]
name = "lid"
thickness = "1 mm"
material = { model = "elastic", density = 2700, youngs_modulus = "70 GPa", poisson_ratio = 0.3 }
plate = { normal = "z", position = 0.08, min = [0, 0], max = [0.1, 0.1], elements = [10, 10] }
[output]
history_interval = "10 us"
vtk = false
"#;
    let d = run(text, &[]);
    let b = &d.sim.shell(0);
    let p = &b.part;
    let mass: f64 = p.mass.iter().sum();
    let momentum: f64 = p.v.iter().zip(&p.mass).map(|(v, m)| v[2] * m).sum();
    let pending: f64 = b.pending_impulse.iter().map(|j| j[2]).sum();
    let t = d.sim.t();
    let p0 = d.sim.model.derived.air_pressure;
    let area = 0.1 * 0.1;
    let force = (momentum + pending) / t;
    println!(
        "plate mass {mass:.4e} kg, mean force {force:.2} N against p0 A = {:.2} N, impulse {:.4e} N s, momentum {momentum:.4e} + pending {pending:.4e}",
        p0 * area,
        b.impulse[2]
    );
    assert!(
        (force / (p0 * area) - 1.0).abs() < 0.03,
        "mean force {force} N against p0 A = {} N",
        p0 * area
    );
    assert!(
        ((momentum + pending) / b.impulse[2] - 1.0).abs() < 0.005,
        "impulse {} against momentum change {momentum} + pending {pending}",
        b.impulse[2]
    );
}

/// The air-blast example without its charge: still air below the plate. With the ambient
/// balance (inflow on the open faces, back pressure p0 on the shielded side) the mean centre
/// displacement over 2-10 ms stays within 1% of the 150 mm case's permanent deflection (test:
/// 17.0 mm), 0.17 mm, and the air keeps its ambient amount within 3%; without the back
/// pressure the same plate is bowed by the unbalanced 0.1 MPa of the air by more than 1 mm
/// (the linear clamped-plate estimate for p0 is 4.9 mm). The instantaneous
/// displacement also carries the shot noise of the particle impacts, which at this
/// resolution moves the centre by about a millimetre around its mean (docs/shell-coupling.md).
#[test]
fn plate_in_still_air_stays_at_rest_with_the_ambient_balance() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/airblast_al6xn_150mm.toml"
    ))
    .unwrap();
    let start = text.find("[[charges]]").unwrap();
    let end = text[start..].find("\n\n").unwrap() + start;
    let text = format!("{}{}", &text[..start], &text[end..]);
    let common = [
        "domain.faces.x_max=ambient",
        "domain.faces.y_max=ambient",
        "domain.faces.z_min=ambient",
        "domain.faces.z_max=ambient",
        "shells.0.back_pressure=0.1e6",
        "air.n_particles=60000",
        "run.end_time=10e-3",
        "run.particle_end_time=0",
        "shells.0.plate.elements=[25, 25]",
        "output.vtk=false",
        "output.history_interval=0.1e-3",
    ];
    let mean_deflection = |d: &Driver| {
        let rows: Vec<&Vec<f64>> = d
            .hist
            .part_file_rows("nodes.csv")
            .iter()
            .filter(|r| r[0] >= 2e-3)
            .collect();
        rows.iter().map(|r| r[4]).sum::<f64>() / rows.len() as f64
    };
    let on = run(&text, &common);
    let mut off_set = common.to_vec();
    off_set.push("shells.0.back_pressure=0");
    let off = run(&text, &off_set);
    let (w_on, w_off) = (mean_deflection(&on), mean_deflection(&off));
    let n_end = on.sim.gas().state.particles.len() as f64;
    let n0 = on.sim.model.derived.n_air as f64;
    println!(
        "still air: mean centre displacement over 2-10 ms {w_on:.3e} m with the balance ({:.3e} m largest), {w_off:.3e} m without; air particles {n0} -> {n_end}",
        on.sim.shell(0).max_deflection
    );
    assert!(
        w_on.abs() < 0.01 * 17.0e-3,
        "balanced: mean displacement {w_on} m"
    );
    assert!(
        w_off > 1.0e-3,
        "unbalanced: mean displacement only {w_off} m"
    );
    assert!(
        (n_end / n0 - 1.0).abs() < 0.03,
        "air particles {n0} -> {n_end}"
    );
}

/// The gas-at-rest box of `gas_at_rest_accelerates_a_free_plate_by_p0_a` on a finer lid
/// (80 x 80 elements of h = 1.25 mm), for the load smoothing options.
fn lid_case(smooth_radius: f64, impulse_decay_time: f64, extra: &[&str]) -> Driver {
    let text = r#"
[run]
end_time = "40 us"
seed = 11
[domain]
min = [0, 0, 0]
max = [0.1, 0.1, 0.1]
faces = { x_min = "reflect", x_max = "reflect", y_min = "reflect", y_max = "reflect", z_min = "reflect", z_max = "free" }
[air]
density = 1.275
n_particles = 200000
region = { shape = "box", min = [0, 0, 0], max = [0.1, 0.1, 0.08] }
[[shells]]
name = "lid"
thickness = "1 mm"
material = { model = "elastic", density = 2700, youngs_modulus = "70 GPa", poisson_ratio = 0.3 }
plate = { normal = "z", position = 0.08, min = [0, 0], max = [0.1, 0.1], elements = [80, 80] }
[output]
history_interval = "10 us"
vtk = false
"#;
    run(
        text,
        &[
            format!("shells.0.smooth_radius={smooth_radius}"),
            format!("shells.0.impulse_decay_time={impulse_decay_time}"),
        ]
        .iter()
        .map(|s| s.as_str())
        .chain(extra.iter().copied())
        .collect::<Vec<_>>(),
    )
}

/// Load smoothing, both options on (radius 3 h, decay time 5 us): the mean force on the
/// free lid is still p0 A within 3% (shot noise about 1.2%), and the impulse the gas gave
/// equals the lid's momentum plus what its reservoir still holds within 0.5% (exact to
/// round-off: the smoothed weights sum to one and the reservoir only delays). A steady load
/// of rate r leaves r tau (1 - exp(-T / tau)) = r tau in the reservoir, plus the last gas
/// step's impulses, which arrive after the shell's advance (a few per cent here): the held
/// impulse is asserted within 10% of r tau. The energy ledger, counting the reservoir's
/// energy as stored, closes within 1e-3.
#[test]
fn smoothed_load_keeps_the_force_and_the_impulse() {
    let d = lid_case(3.75e-3, 5e-6, &[]);
    let b = &d.sim.shell(0);
    let p = &b.part;
    let momentum: f64 = p.v.iter().zip(&p.mass).map(|(v, m)| v[2] * m).sum();
    let held: f64 = b.pending_impulse.iter().map(|j| j[2]).sum();
    let p0a = d.sim.model.derived.air_pressure * 0.1 * 0.1;
    let force = (momentum + held) / d.sim.t();
    println!(
        "smoothed: mean force {force:.2} N against p0 A = {p0a:.2} N; impulse {:.6e} N s against momentum {momentum:.6e} + held {held:.6e}; ledger residual {:.2e}",
        b.impulse[2], d.hist.max_ledger_residual
    );
    assert!(
        (force / p0a - 1.0).abs() < 0.03,
        "force {force} N, p0 A {p0a} N"
    );
    assert!(
        ((momentum + held) / b.impulse[2] - 1.0).abs() < 0.005,
        "impulse {} against momentum {momentum} + held {held}",
        b.impulse[2]
    );
    let steady = b.impulse[2] / d.sim.t() * 5e-6;
    assert!(
        (held / steady - 1.0).abs() < 0.1,
        "held {held} N s against r tau = {steady} N s"
    );
    assert!(
        d.hist.max_ledger_residual < 1e-3,
        "ledger residual {}",
        d.hist.max_ledger_residual
    );
}

/// Spatial smoothing cuts the shot noise of the nodal load as the kernel predicts. When
/// hits land at independent uniform points (Poisson), a node's impulse has a variance
/// proportional to the mean over hit points of the sum of its squared weights: 1/2 for the
/// linear shape functions of the triangles, and 3 h^2 / (pi rho^2) of that for the kernel
/// (1 - d / rho) normalised, in the continuum limit (a sum over this mesh's nodes agrees to
/// 1e-4). The coefficient of variation of the impulse over the interior nodes therefore
/// falls by rho / h sqrt(pi / 3) = 2.047 at rho = 2 h. The hits are independent only in a
/// gas without collisions: with them, a rebounding particle's momentum comes back to the
/// wall nearby, and over patches wider than the mean free path the impulse is smoother than
/// Poisson (the ratio then comes out 10-17% higher; docs/shell-coupling.md). So the gas
/// here is nearly collisionless (mean free path 100 spacings, 0.16 m, against 18 mm of
/// travel in the 40 us). A reservoir of decay time 1 s keeps nearly the whole run's impulse
/// (released fraction 4e-5). Over four seeds the ratio came out within -1.3% and +2.0% of
/// the theory; the tolerance is 8%.
#[test]
fn spatial_smoothing_cuts_the_nodal_shot_noise_as_the_kernel_predicts() {
    let h = 1.25e-3;
    let rho = 2.0 * h;
    let scatter = |d: &Driver| {
        let b = &d.sim.shell(0);
        let nodes = &b.part.mesh.nodes;
        // interior nodes: more than rho + h from the lid's edges
        let q: Vec<f64> = (0..nodes.len())
            .filter(|&i| {
                let [x, y, _] = nodes[i];
                let m = rho + h + 1e-9;
                x > m && x < 0.1 - m && y > m && y < 0.1 - m
            })
            .map(|i| b.pending_impulse[i][2])
            .collect();
        let n = q.len() as f64;
        let mean = q.iter().sum::<f64>() / n;
        let var = q.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
        (var.sqrt() / mean, q.len())
    };
    let collisionless = ["gas.air_mean_free_path=100"];
    let (cv_off, n) = scatter(&lid_case(0.0, 1.0, &collisionless));
    let (cv_on, _) = scatter(&lid_case(rho, 1.0, &collisionless));
    let ratio = cv_off / cv_on;
    let theory = rho / h * (std::f64::consts::PI / 3.0).sqrt();
    println!(
        "nodal impulse scatter over {n} interior nodes: {cv_off:.4} unsmoothed, {cv_on:.4} with rho = 2 h; ratio {ratio:.3} against {theory:.3}"
    );
    assert!(
        (ratio / theory - 1.0).abs() < 0.08,
        "scatter ratio {ratio} against {theory}"
    );
}

/// One particle on one moving sphere, through the surfaces' interface: the particle leaves
/// at the sphere's surface, the sphere takes the impulse the particle lost (momentum exact
/// to round-off), and the kinetic energy of the pair is conserved to round-off.
#[test]
fn one_particle_on_a_moving_sphere_conserves_momentum_and_energy() {
    let dt = 1e-3;
    let big_m = 2.0e-3;
    let spheres = SphereSet {
        x0: vec![[0.5, 0.5, 0.5]],
        vel: vec![[-20.0, 5.0, 0.0]],
        // the velocity the impulse meets differs from the step's mean (the sphere is
        // being accelerated): the energy balance is against it
        v_end: vec![[-18.0, 5.5, 1.0]],
        radius: vec![0.05],
        inv_mass: vec![1.0 / big_m],
        id: vec![0],
    };
    let m = 5.0e-4;
    let mut x = [0.2, 0.52, 0.49];
    let v0 = [300.0, 0.0, 10.0];
    let mut v = v0;
    let tally = move_among_spheres(&spheres, dt, &mut x, &mut v, m);
    assert_eq!(tally.sphere_hits.len(), 1, "one hit");
    let (i, j) = (tally.sphere_hits[0].sphere, tally.sphere_hits[0].impulse);
    assert_eq!(i, 0);
    let lost = [m * (v0[0] - v[0]), m * (v0[1] - v[1]), m * (v0[2] - v[2])];
    for k in 0..3 {
        assert!(
            (j[k] - lost[k]).abs() <= 1e-12 * m * 300.0,
            "momentum {k}: {j:?} vs {lost:?}"
        );
    }
    // energy: the particle's loss is the sphere's gain, v . I + |I|^2 / 2M, with v the
    // end-of-step velocity the impulse is given to
    let vs = spheres.v_end[0];
    let gain = vs[0] * j[0]
        + vs[1] * j[1]
        + vs[2] * j[2]
        + (j[0] * j[0] + j[1] * j[1] + j[2] * j[2]) / (2.0 * big_m);
    let e = |v: [f64; 3]| 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    assert!(
        ((e(v0) - e(v)) - gain).abs() <= 1e-12 * e(v0),
        "energy lost {} against gained {gain}",
        e(v0) - e(v)
    );
    assert!((tally.work_on_spheres.to_f64() - gain).abs() <= 1e-12 * e(v0));
    println!("sphere hit: impulse {j:?}, particle {v0:?} -> {v:?}");
}

/// A particle rattling in the closing gap between a reflecting face and a sphere that moves
/// towards it hits the sphere several times in one step. Each hit meets the sphere as the
/// particle's earlier hits left it (one binary collision after the other), so the
/// particle's loss of kinetic energy is exactly what the sphere gains when kicked by the
/// summed impulse, `J . u + |J|^2 / 2M`. Against the same velocity every time the hits
/// would make the cross terms `j_a . j_b / M` from nothing.
#[test]
fn a_particle_rattling_against_one_sphere_makes_no_energy() {
    let dt = 1e-3;
    let big_m = 0.1;
    let u = [-20.0, 0.0, 0.0];
    let spheres = SphereSet {
        x0: vec![[0.1, 0.5, 0.5]],
        vel: vec![u],
        v_end: vec![u],
        radius: vec![0.05],
        inv_mass: vec![1.0 / big_m],
        id: vec![0],
    };
    let m = 5.0e-4;
    let mut x = [0.02, 0.5, 0.5];
    let v0 = [-300.0, 0.0, 0.0];
    let mut v = v0;
    let tally = move_among_spheres(&spheres, dt, &mut x, &mut v, m);
    let hits = &tally.sphere_hits;
    assert!(hits.len() >= 3, "rattles: {} hits", hits.len());
    println!("{} hits on the sphere", hits.len());
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let j = hits.iter().fold([0.0; 3], |a, h| {
        [
            a[0] + h.impulse[0],
            a[1] + h.impulse[1],
            a[2] + h.impulse[2],
        ]
    });
    let gain = dot(u, j) + dot(j, j) / (2.0 * big_m);
    let e = |v: [f64; 3]| 0.5 * m * dot(v, v);
    let lost = e(v0) - e(v);
    let cross: f64 = (0..hits.len())
        .flat_map(|a| (a + 1..hits.len()).map(move |b| (a, b)))
        .map(|(a, b)| dot(hits[a].impulse, hits[b].impulse) / big_m)
        .sum();
    assert!(
        cross > 1e-3 * lost,
        "the cross terms matter: {cross} of {lost}"
    );
    assert!(
        (lost - gain).abs() <= 1e-12 * e(v0),
        "energy lost {lost} against gained {gain}"
    );
    assert!((tally.work_on_spheres.to_f64() - gain).abs() <= 1e-12 * e(v0));
}

/// Move one particle of mass `m` for a step `dt` in the unit box with reflecting faces,
/// among `spheres` (each listed with its swept box); returns the drift's tally.
fn move_among_spheres(
    spheres: &SphereSet,
    dt: f64,
    x: &mut [f64; 3],
    v: &mut [f64; 3],
    m: f64,
) -> DriftTally {
    let grid = Grid::new([0.0; 3], [1.0; 3], 0.25);
    let mut lists = CellLists::default();
    lists.build(
        &grid,
        (0..spheres.len()).map(|i| spheres.swept_box(i, dt)),
        &|_, _, _| true,
    );
    let faces = [brisance::case::FaceCondition::Reflect; 6];
    let none = CellLists::default();
    let surfaces = Surfaces {
        grid: &grid,
        faces: DomainFaces {
            lo: [0.0; 3],
            hi: [1.0; 3],
            faces: &faces,
            sensors: &[],
        },
        walls: WallSet {
            walls: &[],
            lists: &none,
            sensors: &[],
        },
        facets: FacetSet {
            grid: &grid,
            parts: &[],
            lists: &none,
            ids: &[],
            boxes: &[],
            sensors: &[],
        },
        spheres: SphereSurface {
            grid: &grid,
            set: spheres,
            lists: &lists,
            dt,
        },
        rigid: &BodySet::default(),
        sensors: &[],
    };
    let mut tally = DriftTally::default();
    let mut scratch = vec![];
    assert!(surfaces.move_particle(x, v, dt, dt, m, &mut tally, &mut scratch));
    tally
}
