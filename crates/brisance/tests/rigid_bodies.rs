//! Rigid bodies in the run: one particle's hit, a piston driven by gas, a body at rest in
//! still gas, a plate carried by its module, and the momentum and energy of a module under
//! a charge. Each test states its reference value and tolerance.

mod sand_support;
use brisance::couple::{
    BodyFacets, BodySet, CellLists, DomainFaces, DriftTally, FacetSet, SphereSet, SphereSurface,
    Surfaces, WallSet,
};
use brisance::geometry::{cross, dot, norm, scale, sub, Vec3};
use brisance::grid::Grid;
use brisance::part::rigid::RigidPart;
use brisance::rigid::{build, Dofs, Geometry, MassInput};
use brisance::{load_str, Driver, Overrides};
use sand_support::write_sand_pile;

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

/// A column of the run's `rigid.csv` (the last row's value with `last`).
fn rigid_column(d: &Driver, name: &str) -> Vec<(f64, f64)> {
    let cols = brisance::output::part_file_columns(&d.sim, "rigid.csv");
    let c = cols
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name} in {cols:?}"));
    d.hist
        .part_file_rows("rigid.csv")
        .iter()
        .map(|r| (r[0], r[c]))
        .collect()
}

fn body(d: &Driver) -> &RigidPart {
    d.sim.rigid_bodies().next().expect("a rigid body")
}

/// One particle on a free box, away from its centre: the body takes exactly the
/// particle's momentum change `J`, and, after its kick, its momentum has changed by `J`
/// and its angular momentum by `r x J` about its centre, to round-off.
#[test]
fn one_particle_gives_the_body_its_momentum_change_and_its_moment() {
    let model = build(
        &Geometry::Box {
            min: [0.4, 0.3, 0.5],
            max: [0.6, 0.8, 0.6],
        },
        &MassInput::Density(500.0),
        Dofs::FREE,
        [0.0; 3],
        [0.0; 3],
    )
    .unwrap();
    let mut part = RigidPart::new("box", model.body, model.surface, vec![], [0.0; 3]);
    let grid = Grid::new([0.0; 3], [1.0; 3], 0.1);
    let x = part.vertices.clone();
    let mut bodies = BodySet {
        bodies: vec![BodyFacets::new(
            &part.body,
            &part.surface.triangles,
            x.clone(),
            x,
            1e-3,
        )],
        ..Default::default()
    };
    bodies.list(&grid);
    let faces = [brisance::case::FaceCondition::Reflect; 6];
    let none = CellLists::default();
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
            set: &no_spheres,
            lists: &none,
            dt: 1e-3,
        },
        rigid: &bodies,
        sensors: &[],
    };
    // a heavy particle (a tenth of the body) so that the body's recoil is far from round-off
    let m = 0.1 * part.body.mass();
    let v0: Vec3 = [30.0, -20.0, 400.0];
    let (mut x, mut v) = ([0.45, 0.7, 0.2], v0);
    let mut tally = DriftTally::default();
    assert!(surfaces.move_particle(&mut x, &mut v, 1e-3, 1e-3, m, &mut tally, &mut vec![]));
    assert_eq!(
        tally.rigid_hits.len(),
        1,
        "one hit on the box's bottom face"
    );
    let hit = tally.rigid_hits[0];
    let dp = scale(sub(v0, v), m);
    let p_scale = m * norm(v0);
    for k in 0..3 {
        assert!(
            (hit.impulse[k] - dp[k]).abs() <= 1e-12 * p_scale,
            "axis {k}: impulse {:?} against the particle's loss {dp:?}",
            hit.impulse
        );
    }
    assert!(
        (hit.point[2] - 0.5).abs() < 1e-12,
        "hit on z = 0.5: {:?}",
        hit.point
    );
    let (p0, l0, c) = (
        part.body.momentum(),
        part.body.angular_momentum(),
        part.body.position(),
    );
    part.take_gas_hit(&hit);
    part.advance(1e-9);
    let r_j = cross(sub(hit.point, c), hit.impulse);
    let (p1, l1) = (part.body.momentum(), part.body.angular_momentum());
    let l_scale = norm(r_j);
    for k in 0..3 {
        assert!((p1[k] - p0[k] - hit.impulse[k]).abs() <= 1e-12 * p_scale);
        assert!(
            (l1[k] - l0[k] - r_j[k]).abs() <= 1e-12 * l_scale,
            "axis {k}: angular momentum change {:?} against r x J {r_j:?}",
            sub(l1, l0)
        );
    }
    // the rebound is elastic: the particle's loss is the body's gain
    let lost = 0.5 * m * (dot(v0, v0) - dot(v, v));
    let gained = part.body.kinetic_energy();
    assert!(
        (lost - gained).abs() <= 1e-9 * lost,
        "energy lost {lost} J, gained {gained} J"
    );
}

/// Air at 1e5 Pa below a free piston spanning a closed box, vacuum above: the piston
/// starts at `a = p A / m` (1,000 m/s^2 for 1 kg on 0.01 m^2). Over 0.5 ms it has moved
/// 0.12 mm and the expansion wave it sends down has lowered the pressure on it by
/// `rho c u`, about 0.2% at 0.5 m/s; the mean acceleration must be within 3% of `p A / m`.
#[test]
fn a_free_piston_accelerates_at_p_a_over_m() {
    let d = run(PISTON, &[]);
    let p = d.sim.model.derived.air_pressure;
    let expected = p * 0.01 / 1.0;
    let (t, v) = *rigid_column(&d, "piston_v_m_s_z").last().unwrap();
    let a = v / t;
    assert!(
        (a - expected).abs() <= 0.03 * expected,
        "mean acceleration {a:.1} m/s^2 over {t:.2e} s against p A / m = {expected:.1}"
    );
    assert!(
        d.hist.max_ledger_residual < 1e-4,
        "ledger residual {:.2e}",
        d.hist.max_ledger_residual
    );
}

const PISTON: &str = r#"
[run]
end_time = "0.5 ms"
[domain]
min = [0, 0, 0]
max = [0.1, 0.1, 0.2]
faces = { x_min = "reflect", x_max = "reflect", y_min = "reflect", y_max = "reflect", z_min = "reflect", z_max = "reflect" }
[air]
n_particles = 40000
region = { shape = "box", min = [0, 0, 0], max = [0.1, 0.1, 0.1] }
[[rigid_bodies]]
name = "piston"
geometry = { shape = "box", min = [0, 0, 0.1], max = [0.1, 0.1, 0.11] }
mass = 1.0
fixed = ["x", "y", "rx", "ry", "rz"]
gravity = false
[output]
history_interval = "0.05 ms"
vtk = false
"#;

/// A free 2 cm steel cube at rest in the middle of still air: the net impulse of the hits
/// on it is their shot noise alone. Each component of the impulse received over the run
/// must lie within 4 standard deviations of zero, the deviation of the sum of the hits on
/// the two faces normal to it: `sqrt(N <j^2>)`, with `N = 2 (n vbar / 4) A t` hits of
/// `<j^2> = 8 m^2 kT/m` (the flux-weighted mean square of `2 m v_n`). With 60,000
/// particles that is 5.5% of one face's load `p A t`: a face the gas missed would show as
/// 18 deviations.
#[test]
fn a_body_at_rest_in_still_gas_stays_at_rest() {
    let d = run(CUBE_IN_AIR, &[]);
    let b = body(&d);
    let m_d = &d.sim.model.derived;
    let species = &d.sim.model.species[0];
    let m = species.mass;
    let kt_over_m = m_d.air_pressure / (m / m_d.air_spacing_m.powi(3)) / 1.0;
    let n = 1.0 / m_d.air_spacing_m.powi(3);
    let sigma2 = kt_over_m;
    let vbar = (8.0 * sigma2 / std::f64::consts::PI).sqrt();
    let (area, t) = (0.02 * 0.02, d.sim.t());
    let hits = 2.0 * 0.25 * n * vbar * area * t;
    let sd = (hits * 8.0 * m * m * sigma2).sqrt();
    let one_sided = m_d.air_pressure * area * t;
    for (k, j) in b.body.impulse_received().iter().enumerate() {
        assert!(
            j.abs() <= 4.0 * sd,
            "axis {k}: net impulse {j:.3e} N s, shot noise {sd:.3e} N s ({hits:.0} hits; \
             one face's load {one_sided:.3e} N s)"
        );
    }
    assert!(
        sd < 0.1 * one_sided,
        "the noise {sd:.2e} against {one_sided:.2e}"
    );
    let v = norm(b.body.velocity());
    assert!(
        v <= 4.0 * sd * 3f64.sqrt() / b.body.mass(),
        "speed {v:.3e} m/s"
    );
}

const CUBE_IN_AIR: &str = r#"
[run]
end_time = "0.3 ms"
seed = 3
[domain]
min = [0, 0, 0]
max = [0.1, 0.1, 0.1]
faces = { x_min = "reflect", x_max = "reflect", y_min = "reflect", y_max = "reflect", z_min = "reflect", z_max = "reflect" }
[air]
n_particles = 60000
[[rigid_bodies]]
name = "cube"
geometry = { shape = "box", min = [0.04, 0.04, 0.04], max = [0.06, 0.06, 0.06] }
density = 7850
gravity = false
[output]
history_interval = "0.05 ms"
vtk = false
"#;

/// A plate tied at its four corners to a module moving up at 5 m/s, the plate given the
/// same velocity: nothing loads it, so it moves with the module without strain. After
/// 2 ms every node has moved 10 mm up (to 1e-9 m), the strain energy is nil (below
/// 1e-9 of the plate's kinetic energy) and the module's velocity is unchanged.
#[test]
fn a_tied_plate_moves_with_its_module_without_strain() {
    let d = run(TIED_PLATE, &[]);
    let plate = d.sim.shell(0);
    let e = plate.part.energies();
    for (x, x0) in plate.part.x.iter().zip(&plate.part.mesh.nodes) {
        let u = sub(*x, *x0);
        assert!(
            u[0].abs() < 1e-9 && u[1].abs() < 1e-9 && (u[2] - 0.01).abs() < 1e-9,
            "node moved by {u:?}"
        );
    }
    assert!(
        e.internal.abs() <= 1e-9 * e.kinetic,
        "strain energy {:.3e} J against kinetic {:.3e} J",
        e.internal,
        e.kinetic
    );
    let v = body(&d).body.velocity();
    assert!((v[2] - 5.0).abs() < 1e-12, "module velocity {v:?}");
}

const TIED_PLATE: &str = r#"
[run]
end_time = "2 ms"
[domain]
min = [-0.2, -0.2, -0.1]
max = [0.2, 0.2, 0.2]
[[shells]]
name = "plate"
thickness = "2 mm"
initial_velocity = [0, 0, 5]
material = { model = "elastic", density = 7850, youngs_modulus = "210 GPa", poisson_ratio = 0.3 }
plate = { normal = "z", position = 0, min = [-0.1, -0.1], max = [0.1, 0.1], elements = [10, 10] }
[[rigid_bodies]]
name = "module"
geometry = { shape = "box", min = [-0.15, -0.15, 0.05], max = [0.15, 0.15, 0.1] }
mass = 200
fixed = ["x", "y", "rx", "ry", "rz"]
initial_velocity = [0, 0, 5]
gravity = false
ties = [
  { shell = "plate", region = { min = [-0.101, -0.101, -0.001], max = [-0.079, -0.079, 0.001] } },
  { shell = "plate", region = { min = [0.079, -0.101, -0.001], max = [0.101, -0.079, 0.001] } },
  { shell = "plate", region = { min = [-0.101, 0.079, -0.001], max = [-0.079, 0.101, 0.001] } },
  { shell = "plate", region = { min = [0.079, 0.079, -0.001], max = [0.101, 0.101, 0.001] } },
]
[output]
history_interval = "0.1 ms"
vtk = false
"#;

/// A small charge over a block of sand on a plate whose corners are tied to a 5 kg module
/// below it, free to move vertically (gravity on the module left out, so that the blast's
/// impulse is all it receives). The vertical momentum of
/// module and plate (the tied nodes counted once, in the plate), with the impulses still
/// waiting to be applied, must equal the impulse the gas and the sand gave them plus
/// gravity's on the module, within 0.5% of the impulse received; and the energy ledger
/// must close within the coupled tolerance (the run stops otherwise).
#[test]
fn the_module_and_its_plate_take_the_impulse_they_receive() {
    let dir = std::env::temp_dir().join(format!("brisance-module-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    write_sand_pile(&dir);
    let text = SAND_MODULE.replace("pile.csv", &dir.join("pile.csv").display().to_string());
    let d = run(&text, &[]);
    let plate = d.sim.shell(0);
    let module = body(&d);
    let b = &module.body;
    let plate_momentum: f64 = (0..plate.part.x.len())
        .filter(|&i| !plate.tied[i])
        .map(|i| plate.part.mass[i] * plate.part.v[i][2])
        .sum();
    let pending_plate: f64 = plate.pending_impulse.iter().map(|j| j[2]).sum();
    let momentum = b.momentum()[2] + plate_momentum + pending_plate + b.pending_impulse().0[2];
    let received =
        plate.impulse[2] + plate.dem_impulse[2] + module.gas_impulse[2] + module.soil_impulse[2];
    let gravity = b.mass() * module.gravity[2] * d.sim.t();
    assert!(
        received.abs() > 1e-3,
        "the charge loads the plate: {received:.3e} N s"
    );
    assert!(
        (momentum - received - gravity).abs() <= 5e-3 * received.abs(),
        "momentum {momentum:.6e} N s against received {received:.6e} and gravity {gravity:.6e}"
    );
    assert!(
        b.velocity()[2] < 0.0,
        "the module is thrown down: {:?}",
        b.velocity()
    );
    let tol = d.sim.ledger_tolerance();
    assert!(
        d.hist.max_ledger_residual < tol,
        "ledger residual {:.2e} above {tol:.0e}",
        d.hist.max_ledger_residual
    );
    std::fs::remove_dir_all(&dir).ok();
}

const SAND_MODULE: &str = r#"
[run]
end_time = "2 ms"
[domain]
min = [-0.05, -0.05, -0.05]
max = [0.05, 0.05, 0.1]
[[charges]]
explosive = "M46"
geometry = { shape = "sphere", center = [0, 0, 0.07], radius = "5 mm" }
n_particles = 2000
[[shells]]
name = "plate"
thickness = "2 mm"
material = { model = "elastic", density = 7850, youngs_modulus = "210 GPa", poisson_ratio = 0.3 }
plate = { normal = "z", position = 0, min = [-0.04, -0.04], max = [0.04, 0.04], elements = [8, 8] }
[[rigid_bodies]]
name = "module"
geometry = { shape = "box", min = [-0.045, -0.045, -0.045], max = [0.045, 0.045, -0.02] }
mass = 5
fixed = ["x", "y", "rx", "ry", "rz"]
gravity = false
ties = [
  { shell = "plate", region = { min = [-0.041, -0.041, -0.001], max = [-0.029, -0.029, 0.001] } },
  { shell = "plate", region = { min = [0.029, -0.041, -0.001], max = [0.041, -0.029, 0.001] } },
  { shell = "plate", region = { min = [-0.041, 0.029, -0.001], max = [-0.029, 0.041, 0.001] } },
  { shell = "plate", region = { min = [0.029, 0.029, -0.001], max = [0.041, 0.041, 0.001] } },
]
[dem]
preset = "sand_dry"
packing = "pile.csv"
soil = { min = [-0.02, -0.02, 0.002], max = [0.02, 0.02, 0.04] }
radius = "4 mm"
box_walls = false
gravity = [0, 0, -981]
[output]
history_interval = "0.05 ms"
vtk = false
"#;
