//! From a validated case to the model: species, particles, walls, sensors, grid.

pub mod rigid;
pub mod shell;
pub mod soil;

use crate::case::{
    fraction_in_domain, Auto, Case, Count, CpmFrame, ExchangeModel, FaceCondition, FACE_NAMES,
};
use crate::couple::{wall_touches, CellLists, RigidWall};
use crate::gas::collide::Exchange;
use crate::gas::part::{GasPart, GasState, Inflow, StepLimits};
use crate::gas::seed::{seed_air, seed_charge};
use crate::gas::{Particles, Pending, Species};
use crate::geometry::{on_gas_side, Shape, Vec3};
use crate::grid::Grid;
use crate::model::{Derived, Model};
use crate::part::rigid::RigidPart;
use crate::part::shell::ShellBody;
use crate::part::soil::{DemBody, SphereLookup};
use crate::part::{AnyPart, Structure};
use crate::sense::{FrontTracker, SensorDef, SensorTarget};

/// The exchange rule a case's `gas.model`, `gas.cpm_frame` and `gas.relaxation_number`
/// name.
fn exchange(model: ExchangeModel, frame: CpmFrame, z: f64) -> Exchange {
    match (model, frame) {
        (ExchangeModel::Pbm, _) => Exchange::LarsenBorgnakke { inverse_z: 1.0 / z },
        (ExchangeModel::Cpm, CpmFrame::Particle) => Exchange::CpmParticle,
        (ExchangeModel::Cpm, CpmFrame::Pair) => Exchange::CpmPair,
    }
}

/// The parts of a case besides the gas: the shells, the rigid bodies and the soil.
#[derive(Default)]
pub struct Structures {
    pub shells: Vec<ShellBody>,
    pub rigid: Vec<RigidPart>,
    pub soil: Option<DemBody>,
}

/// The model of a case and its parts at the start: the gas, the soil if the case has one,
/// then the shells and the rigid bodies.
pub fn build(case: &Case) -> Result<(Model, Vec<AnyPart>), String> {
    let s = structures(case)?;
    assemble(case, s)
}

/// The model of a case whose packing file may not be made yet (`brisance validate`): the
/// soil then has no sphere, and the packing it waits for is returned.
pub fn build_for_check(case: &Case) -> Result<(Model, Option<String>), String> {
    let waiting = case
        .dem
        .as_ref()
        .and_then(|d| d.packing.clone())
        .filter(|p| !std::path::Path::new(p).is_file());
    let (model, _) = match &waiting {
        None => build(case)?,
        Some(_) => {
            let mut shells = shells(case)?;
            let rigid = rigid::rigid_parts(case, &mut shells)?;
            let d = case
                .dem
                .as_ref()
                .map_or(1620.0, |d| d.bulk_density.unwrap_or(1620.0));
            let density = d / super::packing::TARGET_PACKING_FRACTION;
            let soil = soil::awaiting_packing(case, &as_structures(&shells, &rigid), density)?;
            let s = Structures {
                shells,
                rigid,
                soil: Some(soil),
            };
            assemble(case, s)?
        }
    };
    Ok((model, waiting))
}

/// The shells, rigid bodies and soil of a case, from their meshes and packing files.
pub fn structures(case: &Case) -> Result<Structures, String> {
    let mut shells = shells(case)?;
    let rigid = rigid::rigid_parts(case, &mut shells)?;
    let soil = match &case.dem {
        Some(_) => Some(soil::from_packing(case, &as_structures(&shells, &rigid))?),
        None => None,
    };
    Ok(Structures {
        shells,
        rigid,
        soil,
    })
}

/// The structures the soil meets: the shell parts, then the rigid bodies (the order of
/// the soil's structure walls, and of the schedule's).
fn as_structures<'a>(shells: &'a [ShellBody], rigid: &'a [RigidPart]) -> Vec<&'a dyn Structure> {
    let shells = shells.iter().map(|b| b as &dyn Structure);
    shells
        .chain(rigid.iter().map(|b| b as &dyn Structure))
        .collect()
}

/// The shell parts of a case, from their plates or meshes.
fn shells(case: &Case) -> Result<Vec<ShellBody>, String> {
    case.shells
        .iter()
        .enumerate()
        .map(|(i, s)| {
            // (a mesh file's own errors name its file and line)
            let key = if s.mesh.is_some() { "mesh" } else { "plate" };
            shell::shell_body(s, std::path::Path::new(""))
                .map_err(|e| format!("shells.{i}.{key}: shell `{}`: {e}", s.name))
        })
        .collect()
}

/// The gas as the charges and the air seed it: its species and particles, with what
/// the model derives from them.
struct Seeded {
    species: Vec<Species>,
    /// Explosive particles waiting for the burn front, in activation order.
    pending: Vec<Pending>,
    particles: Particles,
    air_energy: f64,
    inflows: Vec<Inflow>,
    next_id: u64,
}

/// The model of a case around its shells, rigid bodies and soil, and its parts with the
/// gas seeded.
pub fn assemble(case: &Case, s: Structures) -> Result<(Model, Vec<AnyPart>), String> {
    let Structures {
        shells,
        rigid,
        soil: dem,
    } = s;
    let d = &case.domain;
    let faces = [
        d.faces.x_min,
        d.faces.x_max,
        d.faces.y_min,
        d.faces.y_max,
        d.faces.z_min,
        d.faces.z_max,
    ];
    let walls: Vec<RigidWall> = case
        .walls
        .iter()
        .map(|w| RigidWall {
            name: w.name.clone(),
            shape: w.geometry.clone(),
            gas_side: w.gas_side,
        })
        .collect();
    let mut derived = Derived::default();
    let gas = seed_gas(case, &faces, &walls, dem.as_ref(), &mut derived)?;
    if let Some(b) = &dem {
        soil_notes(b, &gas.species, &mut derived);
    }
    let grid = gas_grid(case, derived.n_explosive + derived.n_air);
    let mut wall_lists = CellLists::default();
    wall_lists.build(&grid, walls.iter().map(|_| (d.min, d.max)), &|w, lo, hi| {
        wall_touches(&walls[w as usize], lo, hi)
    });
    derived.cell_size_m = grid.min_edge();
    derived.cells = grid.n;
    derived.species = gas
        .species
        .iter()
        .map(|s| (s.name.clone(), s.mass, s.diameter))
        .collect();
    let sensors = sensors(case, &walls, &shells)?;
    let front = front_tracker(case, &faces, &gas.species, &derived);
    let exchange = exchange(
        case.gas.model,
        case.gas.cpm_frame,
        case.gas.relaxation_number,
    );
    let parts = parts(
        case,
        gas.particles,
        gas.pending,
        gas.air_energy,
        gas.next_id,
        shells,
        rigid,
        dem,
    );
    let model = Model {
        case: case.clone(),
        species: gas.species,
        exchange,
        domain_lo: d.min,
        domain_hi: d.max,
        faces,
        walls,
        wall_lists,
        inflows: gas.inflows,
        sensors,
        grid,
        front,
        derived,
    };
    Ok((model, parts))
}

/// The list of parts: the gas with its particles, the soil, the shells, then the rigid
/// bodies.
#[allow(clippy::too_many_arguments)]
fn parts(
    case: &Case,
    particles: Particles,
    pending: Vec<Pending>,
    air_energy: f64,
    next_id: u64,
    shells: Vec<ShellBody>,
    rigid: Vec<RigidPart>,
    dem: Option<DemBody>,
) -> Vec<AnyPart> {
    let run = &case.run;
    let mut gas = GasPart::new(
        GasState {
            particles,
            pending,
            initial_energy: air_energy,
            next_id,
            ..Default::default()
        },
        StepLimits {
            cell_courant: run.cell_courant,
            max_dt: run.max_dt,
            collision_courant: run.collision_courant,
        },
    );
    gas.touches_shells = !shells.is_empty();
    gas.touches_soil = dem.is_some();
    let mut parts = vec![AnyPart::Gas(gas)];
    let sand = dem.is_some();
    parts.extend(dem.map(AnyPart::Soil));
    parts.extend(shells.into_iter().map(|mut b| {
        b.sand_contact = sand;
        AnyPart::Shell(b)
    }));
    parts.extend(rigid.into_iter().map(AnyPart::Rigid));
    parts
}

/// The explosive of the charges and the air, seeded inside the domain, on the gas side of
/// the walls and (the air) outside the soil's spheres.
fn seed_gas(
    case: &Case,
    faces: &[FaceCondition; 6],
    walls: &[RigidWall],
    dem: Option<&DemBody>,
    derived: &mut Derived,
) -> Result<Seeded, String> {
    let d = &case.domain;
    let in_gas = |x: Vec3| {
        (0..3).all(|k| x[k] > d.min[k] && x[k] < d.max[k])
            && walls.iter().all(|w| on_gas_side(&w.shape, w.gas_side, x))
    };
    let mut gas = Seeded {
        species: vec![],
        pending: vec![],
        particles: Particles::default(),
        air_energy: 0.0,
        inflows: vec![],
        next_id: 0,
    };
    let (particle_mass, charge_volumes) = seed_charges(case, &in_gas, &mut gas, derived)?;
    // activation order: antiparallel pairs of consecutive particles of one charge, by time
    gas.pending = interleave_by_time(std::mem::take(&mut gas.pending));
    if let Some(a) = &case.air {
        let spheres = dem.map(|d| SphereLookup::new(&d.part));
        let place = AirPlace {
            in_gas: &in_gas,
            spheres: spheres.as_ref(),
            charge_volumes: &charge_volumes,
            walls,
            faces,
            bodies: &rigid::body_volumes(case),
        };
        seed_air_region(case, a, &place, particle_mass, &mut gas, derived)?;
    }
    if faces.contains(&FaceCondition::Ambient) && gas.inflows.is_empty() {
        return Err(
            "domain.faces: an `ambient` face needs an [air] table: it lets in the ambient air"
                .into(),
        );
    }
    if gas.species.len() > 8 {
        return Err(format!(
            "charges: {} gas species (charges and air): at most 8 are supported in one case",
            gas.species.len()
        ));
    }
    derived.particle_mass_kg = if particle_mass > 0.0 {
        particle_mass
    } else {
        gas.species.first().map_or(0.0, |s| s.mass)
    };
    Ok(gas)
}

/// Each charge's species and its explosive particles, waiting for the burn. Returns the
/// particle mass of the first charge (which the air's count follows) and each charge's
/// volume inside the domain.
fn seed_charges(
    case: &Case,
    in_gas: &(dyn Fn(Vec3) -> bool + Sync),
    gas: &mut Seeded,
    derived: &mut Derived,
) -> Result<(f64, Vec<f64>), String> {
    let d = &case.domain;
    let mut particle_mass = 0.0;
    let mut charge_volumes = vec![];
    for (ci, c) in case.charges.iter().enumerate() {
        let rho0 = c.density.unwrap();
        let vol = c.geometry.volume() * fraction_in_domain(&c.geometry, d)?;
        charge_volumes.push(vol);
        let mut n = match c.n_particles {
            Some(n) => n,
            None => (rho0 * vol / particle_mass).round().max(2.0) as u64,
        };
        n += n % 2; // detonation activates antiparallel pairs
        let mass = rho0 * vol / n as f64;
        if ci == 0 {
            particle_mass = mass;
        }
        let mut sp = Species::new(&c.name, false, mass, c.gamma.unwrap());
        sp.set_co_volume(c.co_volume.unwrap(), rho0);
        sp.activation_energy = mass * c.energy_density.unwrap() / rho0;
        if sp.co_volume == 0.0 {
            // an ideal explosive still needs a collision rate: hard spheres at the mean spacing
            sp.diameter = 0.5 * (vol / n as f64).cbrt();
        }
        let (lo, hi) = clip_box(c.geometry.bounding_box(), d.min, d.max);
        let si = gas.species.len() as u8;
        let mut pts = seed_charge(
            case.run.seed,
            ci as u64,
            si,
            &c.geometry,
            n as usize,
            &c.detonation.points,
            c.detonation.time,
            c.detonation_velocity.unwrap(),
            lo,
            hi,
            in_gas,
            gas.next_id,
        )?;
        gas.next_id += n;
        gas.pending.append(&mut pts);
        derived.n_explosive += n;
        derived.explosive_energy += c.energy_density.unwrap() * vol;
        gas.species.push(sp);
    }
    Ok((particle_mass, charge_volumes))
}

/// Where air may be seeded: in the gas, outside the charges and the soil's spheres.
struct AirPlace<'a> {
    in_gas: &'a (dyn Fn(Vec3) -> bool + Sync),
    spheres: Option<&'a SphereLookup>,
    charge_volumes: &'a [f64],
    walls: &'a [RigidWall],
    faces: &'a [FaceCondition; 6],
    /// The rigid bodies' volumes.
    bodies: &'a [Shape],
}

/// The air of the case in its region, at its ambient state, and the inflow of ambient air
/// through each `ambient` face.
fn seed_air_region(
    case: &Case,
    a: &crate::case::Air,
    place: &AirPlace,
    particle_mass: f64,
    gas: &mut Seeded,
    derived: &mut Derived,
) -> Result<(), String> {
    let d = &case.domain;
    let rho = a.density.unwrap();
    let e0 = a.energy_density.unwrap();
    let region = a.region.clone().unwrap_or(Shape::Box {
        min: d.min,
        max: d.max,
    });
    let mut vol = region.volume() * fraction_in_domain(&region, d)?;
    for v in place.charge_volumes {
        vol -= v;
    }
    for e in &a.exclude {
        vol -= e.volume() * fraction_in_domain(e, d).unwrap_or(1.0);
    }
    for b in place.bodies {
        vol -= rigid::volume_in(b, &region, d.min, d.max);
    }
    if !place.walls.is_empty() {
        vol *= gas_side_fraction(&region, d.min, d.max, place.walls);
    }
    if vol <= 0.0 {
        return Err(
            "air: the air region has no volume left after the charges and exclusions".into(),
        );
    }
    let n = match &a.n_particles {
        Count::Number(n) => *n,
        Count::Rule(_) => (rho * vol / particle_mass).round().max(1.0) as u64,
    };
    let mut sp = Species::new("air", true, rho * vol / n as f64, a.gamma.unwrap());
    // Air is an ideal gas: no co-volume. Its collision diameter sets the mean free path
    // lambda = 1/(sqrt(2) n sigma) to `air_mean_free_path` ambient spacings.
    let n0 = n as f64 / vol;
    let spacing = n0.powf(-1.0 / 3.0);
    let lambda = case.gas.air_mean_free_path * spacing;
    sp.diameter = (1.0 / (std::f64::consts::SQRT_2 * std::f64::consts::PI * n0 * lambda)).sqrt();
    gas.air_energy = e0 * vol;
    derived.n_air = n;
    derived.air_volume_m3 = vol;
    derived.air_energy = gas.air_energy;
    derived.air_pressure = (sp.gamma - 1.0) * e0;
    derived.air_spacing_m = spacing;
    let charges: Vec<Shape> = case.charges.iter().map(|c| c.geometry.clone()).collect();
    let accept = |x: Vec3| {
        region.contains(x)
            && (place.in_gas)(x)
            && !charges.iter().any(|c| c.contains(x))
            && !a.exclude.iter().any(|e| e.contains(x))
            && !place.bodies.iter().any(|b| b.contains(x))
            && !place.spheres.is_some_and(|l| l.inside(x))
    };
    let (lo, hi) = clip_box(region.bounding_box(), d.min, d.max);
    let si = gas.species.len() as u8;
    seed_air(
        &mut gas.particles,
        case.run.seed,
        si,
        &sp,
        n as usize,
        gas.air_energy,
        lo,
        hi,
        &accept,
        gas.next_id,
    )?;
    gas.next_id += n;
    for (f, cond) in place.faces.iter().enumerate() {
        if *cond == FaceCondition::Ambient {
            gas.inflows.push(Inflow {
                face: f,
                species: si,
                number_density: n0,
                thermal_speed: ((sp.gamma - 1.0) * e0 / rho).sqrt(),
            });
        }
    }
    gas.species.push(sp);
    Ok(())
}

/// What the listing says of the soil: its packing's notes, its spheres, and a warning for
/// gas particles far lighter or heavier than a sphere.
fn soil_notes(b: &DemBody, species: &[Species], derived: &mut Derived) {
    derived.notes.extend(b.packing_notes.notes.iter().cloned());
    derived
        .warnings
        .extend(b.packing_notes.warnings.iter().cloned());
    if b.part.is_empty() {
        return;
    }
    let p = &b.part;
    let n = p.len().max(1) as f64;
    let mean_mass = p.mass.iter().sum::<f64>() / n;
    let mean_radius = p.radius.iter().sum::<f64>() / n;
    derived.notes.push(format!(
        "dem: {} spheres, mean radius {mean_radius:.4e} m, sphere density {:.1} kg/m^3 (soil mass {:.4e} kg), stable step {:.3e} s",
        p.len(),
        b.sphere_density,
        mean_mass * n,
        p.stable_dt()
    ));
    // docs/soil-coupling.md: a hit moves a sphere by 2 m / M of the particle's
    // velocity; far below 1e-3 the sphere hardly feels single hits, far above 10 the
    // particle barely rebounds
    for sp in species {
        let ratio = sp.mass / mean_mass;
        if !(1e-3..=10.0).contains(&ratio) {
            derived.warnings.push(format!(
                "the {} particles are {ratio:.2e} of a sphere's mass, outside 1e-3 .. 10: a single hit {} (docs/soil-coupling.md)",
                sp.name,
                if ratio < 1e-3 {
                    "barely moves a sphere; the load on the sand is then a fine-grained average"
                } else {
                    "throws a sphere; the particles barely rebound"
                }
            ));
        }
    }
}

/// The collision cells: `gas.cell_size`, or `gas.cell_factor` mean particle spacings.
fn gas_grid(case: &Case, particles: u64) -> Grid {
    let d = &case.domain;
    let vdom: f64 = (0..3).map(|k| d.max[k] - d.min[k]).product();
    let h = match case.gas.cell_size {
        Auto::Value(v) => v,
        // no gas: one cell for the whole domain
        Auto::Word(_) if particles == 0 => vdom.cbrt(),
        Auto::Word(_) => case.gas.cell_factor * (vdom / particles as f64).cbrt(),
    };
    Grid::new(d.min, d.max, h)
}

/// The sensors: each on a domain face, a wall or a shell part, with its patch's area.
fn sensors(
    case: &Case,
    walls: &[RigidWall],
    shells: &[ShellBody],
) -> Result<Vec<SensorDef>, String> {
    let d = &case.domain;
    let mut sensors = vec![];
    for (si, s) in case.sensors.iter().enumerate() {
        let target = if let Some(face) = s.wall.strip_prefix("domain.") {
            SensorTarget::Face(FACE_NAMES.iter().position(|f| *f == face).unwrap())
        } else if let Some(w) = walls.iter().position(|w| w.name == s.wall) {
            SensorTarget::Wall(w)
        } else {
            SensorTarget::Part(shells.iter().position(|b| b.name == s.wall).unwrap())
        };
        let area = match (&s.patch, target) {
            (Some(p), SensorTarget::Part(b)) => shells[b].area_within(p.center, p.radius),
            (Some(p), SensorTarget::Face(f)) => {
                let mut n = [0.0; 3];
                n[f / 2] = 1.0;
                disc_area_in_domain(p.center, n, p.radius, d.min, d.max)
            }
            (Some(p), SensorTarget::Wall(w)) => match walls[w].shape {
                Shape::Plane { normal, .. } => {
                    disc_area_in_domain(p.center, normal, p.radius, d.min, d.max)
                }
                _ => std::f64::consts::PI * p.radius * p.radius,
            },
            (None, SensorTarget::Part(b)) => shells[b].area_within([0.0; 3], f64::INFINITY),
            (None, SensorTarget::Face(f)) => {
                let k = f / 2;
                (0..3)
                    .filter(|&a| a != k)
                    .map(|a| d.max[a] - d.min[a])
                    .product()
            }
            (None, SensorTarget::Wall(w)) => walls[w].shape.surface_area(),
        };
        if !area.is_finite() {
            return Err(format!(
                "sensors.{si}.patch: sensor `{}`: a plane wall needs a patch to have an area",
                s.name
            ));
        }
        sensors.push(SensorDef {
            name: s.name.clone(),
            target,
            patch: s.patch.as_ref().map(|p| (p.center, p.radius)),
            area,
        });
    }
    Ok(sensors)
}

/// The shock-front tracker, if the case asks for one.
fn front_tracker(
    case: &Case,
    faces: &[FaceCondition; 6],
    species: &[Species],
    derived: &Derived,
) -> Option<FrontTracker> {
    let d = &case.domain;
    case.front.as_ref().map(|f| {
        let center = f
            .center
            .unwrap_or_else(|| case.charges[0].detonation.points[0]);
        let air = species.iter().position(|s| s.is_air).unwrap() as u8;
        FrontTracker::new(
            center,
            f.shell_width,
            f.threshold,
            derived.air_pressure,
            air,
            derived.n_air as f64 / derived.air_volume_m3,
            d.min,
            d.max,
            faces.map(|f| f.reflects()),
        )
    })
}

/// Merge the per-charge activation queues (each sorted by time, pairs kept together)
/// into one queue sorted by pair activation time.
fn interleave_by_time(mut v: Vec<Pending>) -> Vec<Pending> {
    // within each species block sort by time; then order pairs by the later time
    let mut blocks: Vec<Vec<Pending>> = vec![];
    for p in v.drain(..) {
        match blocks.last_mut() {
            Some(b) if b[0].species == p.species => b.push(p),
            _ => blocks.push(vec![p]),
        }
    }
    let mut pairs: Vec<[Pending; 2]> = vec![];
    for mut b in blocks {
        b.sort_by(|a, c| {
            a.activation_time
                .total_cmp(&c.activation_time)
                .then(a.id.cmp(&c.id))
        });
        for ch in b.chunks(2) {
            pairs.push([ch[0], ch[1]]);
        }
    }
    pairs.sort_by(|a, b| {
        a[1].activation_time
            .total_cmp(&b[1].activation_time)
            .then(a[0].id.cmp(&b[0].id))
    });
    pairs.into_iter().flatten().collect()
}

/// Fraction of the region (inside the domain) on the gas side of every wall, counted on a
/// fixed 256^3 lattice of cell centres over the region's bounding box: exact for walls that
/// coincide with the region or lie outside it; otherwise each wall surface crossing the
/// region misplaces at most half a lattice layer, 1/512 of the region's extent.
fn gas_side_fraction(region: &Shape, lo: Vec3, hi: Vec3, walls: &[RigidWall]) -> f64 {
    use rayon::prelude::*;
    const N: usize = 256;
    let (a, b) = clip_box(region.bounding_box(), lo, hi);
    let (inside, gas) = (0..N)
        .into_par_iter()
        .map(|k| {
            let mut c = (0u64, 0u64);
            for j in 0..N {
                for i in 0..N {
                    let x = [
                        a[0] + (i as f64 + 0.5) / N as f64 * (b[0] - a[0]),
                        a[1] + (j as f64 + 0.5) / N as f64 * (b[1] - a[1]),
                        a[2] + (k as f64 + 0.5) / N as f64 * (b[2] - a[2]),
                    ];
                    if region.contains(x) {
                        c.0 += 1;
                        c.1 += walls.iter().all(|w| on_gas_side(&w.shape, w.gas_side, x)) as u64;
                    }
                }
            }
            c
        })
        .reduce(|| (0, 0), |p, q| (p.0 + q.0, p.1 + q.1));
    if inside == 0 {
        1.0
    } else {
        gas as f64 / inside as f64
    }
}

/// Area of the disc (centre, unit normal direction `n`, radius) inside the domain box,
/// counted on a fixed polar lattice of 256 x 256 equal-area cells: a patch centred on the
/// corner of two symmetry planes has a quarter of its area in the model.
fn disc_area_in_domain(c: Vec3, n: Vec3, r: f64, lo: Vec3, hi: Vec3) -> f64 {
    use crate::geometry::{cross, normalized, scale};
    const N: usize = 256;
    let n = normalized(n);
    let helper = if n[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let e1 = normalized(cross(n, helper));
    let e2 = cross(n, e1);
    let tol = 1e-12 * r;
    let mut inside = 0usize;
    for i in 0..N {
        // equal-area rings
        let rho = r * ((i as f64 + 0.5) / N as f64).sqrt();
        for j in 0..N {
            let phi = std::f64::consts::TAU * (j as f64 + 0.5) / N as f64;
            let x = crate::geometry::add(
                c,
                crate::geometry::add(scale(e1, rho * phi.cos()), scale(e2, rho * phi.sin())),
            );
            if (0..3).all(|k| x[k] >= lo[k] - tol && x[k] <= hi[k] + tol) {
                inside += 1;
            }
        }
    }
    std::f64::consts::PI * r * r * inside as f64 / (N * N) as f64
}

fn clip_box((lo, hi): (Vec3, Vec3), dlo: Vec3, dhi: Vec3) -> (Vec3, Vec3) {
    let mut a = lo;
    let mut b = hi;
    for k in 0..3 {
        a[k] = a[k].max(dlo[k]);
        b[k] = b[k].min(dhi[k]);
    }
    (a, b)
}
