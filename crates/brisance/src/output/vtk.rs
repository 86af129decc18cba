//! ParaView-readable VTK XML unstructured grids of the gas particles (one vertex cell per
//! particle), with inline base64 binary arrays and a UInt64 byte-count header.

use crate::gas::part::GasState;
use crate::gas::Species;
use crate::geometry::dot;
use base64::Engine;
use std::io::Write;

fn array<W: Write>(
    w: &mut W,
    ty: &str,
    name: &str,
    comps: usize,
    bytes: &[u8],
) -> std::io::Result<()> {
    let mut buf = Vec::with_capacity(8 + bytes.len());
    buf.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
    buf.extend_from_slice(bytes);
    let enc = base64::engine::general_purpose::STANDARD.encode(&buf);
    let name = if name.is_empty() {
        String::new()
    } else {
        format!(" Name=\"{name}\"")
    };
    writeln!(w, "        <DataArray type=\"{ty}\"{name} NumberOfComponents=\"{comps}\" format=\"binary\">{enc}</DataArray>")
}

fn f64s(v: impl Iterator<Item = f64>) -> Vec<u8> {
    v.flat_map(|x| x.to_le_bytes()).collect()
}

/// Active particles, then explosive still waiting for the burn front (velocity zero,
/// `active` = 0).
pub fn write_particles<W: Write>(
    mut w: W,
    species: &[Species],
    state: &GasState,
    t: f64,
) -> std::io::Result<()> {
    let p = &state.particles;
    let waiting = &state.pending[state.next_pending..];
    let n = p.len() + waiting.len();
    let pos = f64s(
        p.pos
            .iter()
            .chain(waiting.iter().map(|q| &q.pos))
            .flat_map(|x| x.iter().copied()),
    );
    let vel = f64s(
        p.vel
            .iter()
            .flat_map(|v| v.iter().copied())
            .chain(std::iter::repeat_n(0.0, 3 * waiting.len())),
    );
    let et = f64s(
        p.vel
            .iter()
            .zip(&p.species)
            .map(|(v, &s)| 0.5 * species[s as usize].mass * dot(*v, *v))
            .chain(std::iter::repeat_n(0.0, waiting.len())),
    );
    let es = f64s(
        p.spin
            .iter()
            .copied()
            .chain(std::iter::repeat_n(0.0, waiting.len())),
    );
    let species: Vec<u8> = p
        .species
        .iter()
        .copied()
        .chain(waiting.iter().map(|q| q.species))
        .flat_map(|s| (s as i32).to_le_bytes())
        .collect();
    let ids: Vec<u8> =
        p.id.iter()
            .copied()
            .chain(waiting.iter().map(|q| q.id))
            .flat_map(|i| (i as i64).to_le_bytes())
            .collect();
    let active: Vec<u8> = std::iter::repeat_n(1u8, p.len())
        .chain(std::iter::repeat_n(0u8, waiting.len()))
        .collect();
    let conn: Vec<u8> = (0..n as i64).flat_map(|i| i.to_le_bytes()).collect();
    let offs: Vec<u8> = (1..=n as i64).flat_map(|i| i.to_le_bytes()).collect();
    let types: Vec<u8> = vec![1u8; n];
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(w, "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">")?;
    writeln!(w, "  <UnstructuredGrid>")?;
    writeln!(w, "    <FieldData>")?;
    array(&mut w, "Float64", "TimeValue", 1, &t.to_le_bytes())?;
    writeln!(w, "    </FieldData>")?;
    writeln!(
        w,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
    )?;
    writeln!(w, "      <Points>")?;
    array(&mut w, "Float64", "", 3, &pos)?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Cells>")?;
    array(&mut w, "Int64", "connectivity", 1, &conn)?;
    array(&mut w, "Int64", "offsets", 1, &offs)?;
    array(&mut w, "UInt8", "types", 1, &types)?;
    writeln!(w, "      </Cells>")?;
    writeln!(
        w,
        "      <PointData Scalars=\"species\" Vectors=\"velocity\">"
    )?;
    array(&mut w, "Float64", "velocity", 3, &vel)?;
    array(&mut w, "Float64", "translational_energy", 1, &et)?;
    array(&mut w, "Float64", "spin_energy", 1, &es)?;
    array(&mut w, "Int32", "species", 1, &species)?;
    array(&mut w, "Int64", "id", 1, &ids)?;
    array(&mut w, "UInt8", "active", 1, &active)?;
    writeln!(w, "      </PointData>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")?;
    w.flush()
}
