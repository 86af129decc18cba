//! What each part puts in its snapshot: the gas particles, a shell's mesh and the DEM
//! spheres, with their fields, written through the format of `mod.rs`.

use super::{write_points, write_quads, Data, Field};
use crate::gas::part::GasState;
use crate::gas::Species;
use crate::geometry::dot;
use std::io::{self, Write};

/// The gas particles: active particles, then explosive still waiting for the burn front
/// (velocity and energies zero, `active` = 0). Fields: velocity (m/s, Float32 x 3),
/// translational_energy and spin_energy (J, Float32), species (index into the model's
/// species, UInt8), id (UInt64), active (UInt8).
pub fn write_particles<W: Write>(
    w: W,
    species: &[Species],
    state: &GasState,
    t: f64,
) -> io::Result<()> {
    write_particle_piece(w, species, state, t, true)
}

/// One rank's piece of the gas particles of a partitioned snapshot: its particles, and the
/// explosive still waiting if `waiting` (one piece carries it). The fields of
/// [`write_particles`].
pub fn write_particle_piece<W: Write>(
    w: W,
    species: &[Species],
    state: &GasState,
    t: f64,
    waiting: bool,
) -> io::Result<()> {
    let p = &state.particles;
    let waiting = if waiting {
        &state.pending[state.next_pending..]
    } else {
        &[]
    };
    let points: Vec<[f64; 3]> = p
        .pos
        .iter()
        .copied()
        .chain(waiting.iter().map(|q| q.pos))
        .collect();
    let zeros = std::iter::repeat_n(0.0f32, waiting.len());
    let velocity: Vec<[f32; 3]> = p
        .vel
        .iter()
        .map(|v| v.map(|x| x as f32))
        .chain(std::iter::repeat_n([0.0; 3], waiting.len()))
        .collect();
    let translational: Vec<f32> = p
        .vel
        .iter()
        .zip(&p.species)
        .map(|(v, &s)| (0.5 * species[s as usize].mass * dot(*v, *v)) as f32)
        .chain(zeros.clone())
        .collect();
    let spin: Vec<f32> = p.spin.iter().map(|&e| e as f32).chain(zeros).collect();
    let species: Vec<u8> = p
        .species
        .iter()
        .copied()
        .chain(waiting.iter().map(|q| q.species))
        .collect();
    let id: Vec<u64> =
        p.id.iter()
            .copied()
            .chain(waiting.iter().map(|q| q.id))
            .collect();
    let active: Vec<u8> = std::iter::repeat_n(1u8, p.len())
        .chain(std::iter::repeat_n(0u8, waiting.len()))
        .collect();
    let fields = [
        Field::vector("velocity", &velocity),
        Field::scalar("translational_energy", Data::F32(&translational)),
        Field::scalar("spin_energy", Data::F32(&spin)),
        Field::scalar("species", Data::U8(&species)),
        Field::scalar("id", Data::U64(&id)),
        Field::scalar("active", Data::U8(&active)),
    ];
    write_points(w, t, &points, &fields)
}

/// The partitioned snapshot of the gas particles (`.pvtp`) over the pieces `pieces` (file
/// names relative to it), each written by [`write_particle_piece`].
pub fn write_particle_pieces<W: Write>(w: W, pieces: &[String]) -> io::Result<()> {
    // the fields' names and types, from a piece of no particles
    let mut empty = Vec::new();
    write_particle_piece(&mut empty, &[], &GasState::default(), 0.0, false)?;
    super::write_ppolydata(w, &String::from_utf8_lossy(&empty), pieces)
}

/// A shell part on its current configuration: displacement and velocity at the nodes;
/// effective plastic strain and temperature (both the largest over the thickness) and
/// thickness per element.
pub fn write_shell<W: Write>(w: W, part: &crate::shell::ShellPart, t: f64) -> io::Result<()> {
    let disp: Vec<[f32; 3]> = part
        .x
        .iter()
        .zip(&part.mesh.nodes)
        .map(|(x, x0)| [0, 1, 2].map(|k| (x[k] - x0[k]) as f32))
        .collect();
    let vel: Vec<[f32; 3]> = part.v.iter().map(|v| v.map(|c| c as f32)).collect();
    let eps: Vec<f32> = part
        .element_plastic_strain()
        .iter()
        .map(|&e| e as f32)
        .collect();
    let temp: Vec<f32> = part
        .element_temperature()
        .iter()
        .map(|&e| e as f32)
        .collect();
    let thick: Vec<f32> = part.element_thickness().iter().map(|&e| e as f32).collect();
    write_quads(
        w,
        t,
        &part.x,
        &part.mesh.quads,
        &[
            Field::vector("displacement", &disp),
            Field::vector("velocity", &vel),
        ],
        &[
            Field::scalar("effective_plastic_strain", Data::F32(&eps)),
            Field::scalar("temperature", Data::F32(&temp)),
            Field::scalar("thickness", Data::F32(&thick)),
        ],
    )
}

/// The DEM spheres at time `t` as a point cloud: radius (m), velocity (m/s), angular
/// velocity (rad/s), contact count (touching partners and walls) and id. In ParaView,
/// the Glyph filter with a sphere scaled by `radius` draws them at their size.
pub fn write_spheres<W: Write>(w: W, part: &crate::dem::DemPart, t: f64) -> io::Result<()> {
    let f32s = |v: &[[f64; 3]]| -> Vec<[f32; 3]> {
        v.iter()
            .map(|a| [a[0] as f32, a[1] as f32, a[2] as f32])
            .collect()
    };
    let radius: Vec<f32> = part.radius.iter().map(|&r| r as f32).collect();
    let velocity = f32s(&part.v);
    let omega = f32s(&part.omega);
    let contacts = part.history.contacts_per_sphere(&part.id);
    let id: Vec<u32> = part.id.iter().map(|&i| i as u32).collect();
    write_points(
        w,
        t,
        &part.x,
        &[
            Field::scalar("radius", Data::F32(&radius)),
            Field::vector("velocity", &velocity),
            Field::vector("angular_velocity", &omega),
            Field::scalar("contacts", Data::U32(&contacts)),
            Field::scalar("id", Data::U32(&id)),
        ],
    )
}
