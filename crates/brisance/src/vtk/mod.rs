//! VTK XML PolyData files (`.vtp`) for ParaView and the `vtk` package: points with vertex
//! cells (gas particles) or quadrilaterals (a shell mesh), with point and cell fields.
//!
//! Every array goes to the appended section as raw binary, compressed with zlib in blocks
//! of [`BLOCK_SIZE`] bytes, each array preceded by VTK's compression header of UInt64 words
//! `[number of blocks, block size, size of the last block, compressed size of each block]`
//! (the last block's size is 0 when it is full). Points are written as Float32: a snapshot
//! is for looking at and post-processing, not for restarting (`checkpoint.bin` holds the
//! exact state), and Float32's relative precision of 6e-8 resolves 0.1 micrometre at 2 m,
//! four orders below the particle spacing, for half the bytes of the least compressible array.
//!
//! The writers here know nothing of the engine: [`write_points`] and [`write_quads`] take
//! plain slices. What each part writes (gas particles, shells, spheres) is in `parts.rs`.

mod parts;
pub use parts::{
    write_particle_piece, write_particle_pieces, write_particles, write_shell, write_spheres,
};

use flate2::{write::ZlibEncoder, Compression};
use rayon::prelude::*;
use std::io::{self, Write};

/// Uncompressed bytes per compressed block (VTK's own default).
pub const BLOCK_SIZE: usize = 1 << 15;

/// The values of a field, components interleaved (x0 y0 z0 x1 ...).
#[derive(Debug, Clone, Copy)]
pub enum Data<'a> {
    F32(&'a [f32]),
    F64(&'a [f64]),
    I32(&'a [i32]),
    I64(&'a [i64]),
    U32(&'a [u32]),
    U64(&'a [u64]),
    U8(&'a [u8]),
}

impl Data<'_> {
    /// VTK's name of the element type.
    pub fn type_name(&self) -> &'static str {
        match self {
            Data::F32(_) => "Float32",
            Data::F64(_) => "Float64",
            Data::I32(_) => "Int32",
            Data::I64(_) => "Int64",
            Data::U32(_) => "UInt32",
            Data::U64(_) => "UInt64",
            Data::U8(_) => "UInt8",
        }
    }

    /// Number of values (tuples times components).
    pub fn len(&self) -> usize {
        match self {
            Data::F32(d) => d.len(),
            Data::F64(d) => d.len(),
            Data::I32(d) => d.len(),
            Data::I64(d) => d.len(),
            Data::U32(d) => d.len(),
            Data::U64(d) => d.len(),
            Data::U8(d) => d.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The values as little-endian bytes.
    pub fn to_le_bytes(&self) -> Vec<u8> {
        fn le<T: Copy, const N: usize>(d: &[T], f: fn(T) -> [u8; N]) -> Vec<u8> {
            let mut out = Vec::with_capacity(d.len() * N);
            for &x in d {
                out.extend_from_slice(&f(x));
            }
            out
        }
        match self {
            Data::F32(d) => le(d, f32::to_le_bytes),
            Data::F64(d) => le(d, f64::to_le_bytes),
            Data::I32(d) => le(d, i32::to_le_bytes),
            Data::I64(d) => le(d, i64::to_le_bytes),
            Data::U32(d) => le(d, u32::to_le_bytes),
            Data::U64(d) => le(d, u64::to_le_bytes),
            Data::U8(d) => d.to_vec(),
        }
    }
}

/// A named point or cell field: `components` values per point (or cell).
#[derive(Debug, Clone, Copy)]
pub struct Field<'a> {
    pub name: &'a str,
    pub components: usize,
    pub data: Data<'a>,
}

impl<'a> Field<'a> {
    pub fn new(name: &'a str, components: usize, data: Data<'a>) -> Field<'a> {
        Field {
            name,
            components,
            data,
        }
    }

    /// One value per point (or cell).
    pub fn scalar(name: &'a str, data: Data<'a>) -> Field<'a> {
        Field::new(name, 1, data)
    }

    /// Three components per point (or cell).
    pub fn vector(name: &'a str, data: &'a [[f32; 3]]) -> Field<'a> {
        Field::new(name, 3, Data::F32(data.as_flattened()))
    }
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

/// `bytes` as VTK's compressed appended block: the UInt64 header, then the zlib streams of
/// the blocks (compressed in parallel; the output does not depend on the thread count).
/// zlib's fastest level: on particle data, whose floats barely compress, the default level
/// made the flagship's snapshots only 0.1-0.2% smaller and was slower (BENCHMARKS.md).
pub fn compress_blocks(bytes: &[u8]) -> Vec<u8> {
    let blocks: Vec<Vec<u8>> = bytes
        .par_chunks(BLOCK_SIZE)
        .map(|chunk| {
            let mut z = ZlibEncoder::new(Vec::with_capacity(chunk.len() / 2), Compression::fast());
            z.write_all(chunk).expect("writing to memory");
            z.finish().expect("writing to memory")
        })
        .collect();
    let mut out =
        Vec::with_capacity(8 * (3 + blocks.len()) + blocks.iter().map(Vec::len).sum::<usize>());
    for word in [blocks.len(), BLOCK_SIZE, bytes.len() % BLOCK_SIZE] {
        out.extend_from_slice(&(word as u64).to_le_bytes());
    }
    for b in &blocks {
        out.extend_from_slice(&(b.len() as u64).to_le_bytes());
    }
    for b in &blocks {
        out.extend_from_slice(b);
    }
    out
}

/// Attribute text with XML's special characters escaped.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The XML part and the appended blobs of one file, in the order the arrays appear.
struct Doc {
    xml: String,
    blobs: Vec<Vec<u8>>,
    offset: usize,
}

impl Doc {
    fn array(&mut self, indent: &str, ty: &str, name: Option<&str>, attrs: &str, raw: &[u8]) {
        let blob = compress_blocks(raw);
        let name = name.map_or(String::new(), |n| format!(" Name=\"{}\"", escape(n)));
        self.xml += &format!(
            "{indent}<DataArray type=\"{ty}\"{name}{attrs} format=\"appended\" offset=\"{}\"/>\n",
            self.offset
        );
        self.offset += blob.len();
        self.blobs.push(blob);
    }

    fn fields(&mut self, tag: &str, fields: &[Field], count: usize) -> io::Result<()> {
        if fields.is_empty() {
            return Ok(());
        }
        self.xml += &format!("      <{tag}>\n");
        for f in fields {
            if f.components == 0 || f.data.len() != f.components * count {
                return Err(invalid(format!(
                    "VTK field {}: {} values for {count} tuples of {} components",
                    f.name,
                    f.data.len(),
                    f.components
                )));
            }
            let attrs = format!(" NumberOfComponents=\"{}\"", f.components);
            self.array(
                "        ",
                f.data.type_name(),
                Some(f.name),
                &attrs,
                &f.data.to_le_bytes(),
            );
        }
        self.xml += &format!("      </{tag}>\n");
        Ok(())
    }

    /// A cell block (`Verts`, `Polys`): connectivity and offsets as Int32 when they fit.
    fn cells(&mut self, tag: &str, connectivity: &[u64], offsets: &[u64]) {
        let narrow = offsets.last().copied().unwrap_or(0) <= i32::MAX as u64
            && connectivity.iter().all(|&c| c <= i32::MAX as u64);
        let ty = if narrow { "Int32" } else { "Int64" };
        let bytes = |v: &[u64]| -> Vec<u8> {
            if narrow {
                v.iter().flat_map(|&x| (x as i32).to_le_bytes()).collect()
            } else {
                v.iter().flat_map(|&x| (x as i64).to_le_bytes()).collect()
            }
        };
        self.xml += &format!("      <{tag}>\n");
        self.array(
            "        ",
            ty,
            Some("connectivity"),
            "",
            &bytes(connectivity),
        );
        self.array("        ", ty, Some("offsets"), "", &bytes(offsets));
        self.xml += &format!("      </{tag}>\n");
    }
}

/// Which cells a PolyData piece holds.
enum Cells<'a> {
    /// One vertex per point.
    Verts,
    Quads(&'a [[u32; 4]]),
}

fn write_polydata<W: Write>(
    mut w: W,
    t: f64,
    points: &[[f64; 3]],
    cells: Cells,
    point_fields: &[Field],
    cell_fields: &[Field],
) -> io::Result<()> {
    let n = points.len();
    let (tag, ncells) = match cells {
        Cells::Verts => ("Verts", n),
        Cells::Quads(q) => ("Polys", q.len()),
    };
    let mut doc = Doc {
        xml: String::new(),
        blobs: vec![],
        offset: 0,
    };
    doc.xml += "<?xml version=\"1.0\"?>\n";
    doc.xml += "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\">\n";
    doc.xml += "  <PolyData>\n    <FieldData>\n";
    doc.array(
        "      ",
        "Float64",
        Some("TimeValue"),
        " NumberOfTuples=\"1\"",
        &t.to_le_bytes(),
    );
    doc.xml += "    </FieldData>\n";
    let (nv, np) = if tag == "Verts" { (n, 0) } else { (0, ncells) };
    doc.xml += &format!(
        "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{nv}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"{np}\">\n"
    );
    doc.fields("PointData", point_fields, n)?;
    doc.fields("CellData", cell_fields, ncells)?;
    doc.xml += "      <Points>\n";
    let xyz: Vec<f32> = points.iter().flatten().map(|&x| x as f32).collect();
    doc.array(
        "        ",
        "Float32",
        None,
        " NumberOfComponents=\"3\"",
        &Data::F32(&xyz).to_le_bytes(),
    );
    doc.xml += "      </Points>\n";
    match cells {
        Cells::Verts => {
            let conn: Vec<u64> = (0..n as u64).collect();
            let offs: Vec<u64> = (1..=n as u64).collect();
            doc.cells("Verts", &conn, &offs);
        }
        Cells::Quads(q) => {
            if let Some(bad) = q.iter().flatten().find(|&&i| i as usize >= n) {
                return Err(invalid(format!(
                    "VTK quad refers to point {bad} of {n} points"
                )));
            }
            let conn: Vec<u64> = q.iter().flatten().map(|&i| i as u64).collect();
            let offs: Vec<u64> = (1..=q.len() as u64).map(|k| 4 * k).collect();
            doc.cells("Polys", &conn, &offs);
        }
    }
    doc.xml += "    </Piece>\n  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _";
    w.write_all(doc.xml.as_bytes())?;
    for b in &doc.blobs {
        w.write_all(b)?;
    }
    w.write_all(b"\n  </AppendedData>\n</VTKFile>\n")?;
    w.flush()
}

/// A point cloud at time `t` (one vertex cell per point), with point fields.
pub fn write_points<W: Write>(
    w: W,
    t: f64,
    points: &[[f64; 3]],
    fields: &[Field],
) -> io::Result<()> {
    write_polydata(w, t, points, Cells::Verts, fields, &[])
}

/// A surface of quadrilaterals (indices into `points`, counter-clockwise seen from the
/// side the normal points to) at time `t`, with point and cell fields.
pub fn write_quads<W: Write>(
    w: W,
    t: f64,
    points: &[[f64; 3]],
    quads: &[[u32; 4]],
    point_fields: &[Field],
    cell_fields: &[Field],
) -> io::Result<()> {
    write_polydata(w, t, points, Cells::Quads(quads), point_fields, cell_fields)
}

/// A partitioned PolyData file (`.pvtp`) over `pieces` (file names relative to it), whose
/// point arrays are those of `piece`, the text of one piece's `.vtp` (its `<DataArray>`
/// declarations of points and point data are copied, as `<PDataArray>`).
pub fn write_ppolydata<W: Write>(mut w: W, piece: &str, pieces: &[String]) -> io::Result<()> {
    let section = |open: &str, close: &str| -> Vec<String> {
        let Some(a) = piece.find(open) else {
            return vec![];
        };
        let b = piece[a..].find(close).map_or(piece.len(), |b| a + b);
        piece[a..b]
            .lines()
            .filter_map(|l| {
                let l = l.trim();
                let rest = l.strip_prefix("<DataArray")?;
                // the declaration without its place in the appended data
                let attrs: Vec<&str> = rest
                    .trim_end_matches("/>")
                    .split_whitespace()
                    .filter(|a| !a.starts_with("format=") && !a.starts_with("offset="))
                    .collect();
                Some(format!("<PDataArray {}/>", attrs.join(" ")))
            })
            .collect()
    };
    let points = section("<Points>", "</Points>");
    let point_data = section("<PointData", "</PointData>");
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PPolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PPolyData GhostLevel=\"0\">\n    <PPointData>\n",
    );
    for a in point_data {
        s += &format!("      {a}\n");
    }
    s += "    </PPointData>\n    <PPoints>\n";
    for a in points {
        s += &format!("      {a}\n");
    }
    s += "    </PPoints>\n";
    for p in pieces {
        s += &format!("    <Piece Source=\"{p}\"/>\n");
    }
    s += "  </PPolyData>\n</VTKFile>\n";
    w.write_all(s.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use flate2::read::ZlibDecoder;
    use std::io::Read;

    /// The arrays of a written file, in order: (the XML tag of the array, inflated bytes).
    fn read_back(file: &[u8]) -> Vec<(String, Vec<u8>)> {
        let marker = b"<AppendedData encoding=\"raw\">";
        let start = file
            .windows(marker.len())
            .position(|w| w == marker)
            .expect("appended section");
        let xml = std::str::from_utf8(&file[..start]).unwrap();
        let underscore = start + file[start..].iter().position(|&b| b == b'_').unwrap();
        let data = &file[underscore + 1..];
        let word = |b: &[u8], k: usize| {
            u64::from_le_bytes(b[8 * k..8 * k + 8].try_into().unwrap()) as usize
        };
        xml.lines()
            .filter(|l| l.contains("<DataArray"))
            .map(|line| {
                let off: usize = line
                    .split("offset=\"")
                    .nth(1)
                    .unwrap()
                    .split('"')
                    .next()
                    .unwrap()
                    .parse()
                    .unwrap();
                let blob = &data[off..];
                let (nblocks, block, last) = (word(blob, 0), word(blob, 1), word(blob, 2));
                assert_eq!(block, BLOCK_SIZE);
                let mut at = 8 * (3 + nblocks);
                let mut out = vec![];
                for k in 0..nblocks {
                    let size = word(blob, 3 + k);
                    let mut inflated = vec![];
                    ZlibDecoder::new(&blob[at..at + size])
                        .read_to_end(&mut inflated)
                        .unwrap();
                    let expected = if k + 1 == nblocks && last > 0 {
                        last
                    } else {
                        block
                    };
                    assert_eq!(inflated.len(), expected, "block {k} of {line}");
                    out.extend(inflated);
                    at += size;
                }
                (line.trim().to_string(), out)
            })
            .collect()
    }

    #[test]
    fn compressed_blocks_inflate_to_the_original_bytes() {
        // 5000 points: the positions (60 kB) span two blocks, the last one partial
        let n: usize = 5000;
        let points: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let x = i as f64;
                [x.sin(), 0.001 * x, (0.37 * x).cos()]
            })
            .collect();
        let speed: Vec<f32> = (0..n).map(|i| (i as f32).sqrt()).collect();
        let id: Vec<u32> = (0..n as u32).rev().collect();
        let fields = [
            Field::scalar("speed", Data::F32(&speed)),
            Field::scalar("id", Data::U32(&id)),
        ];
        let mut file = vec![];
        write_points(&mut file, 1.25e-4, &points, &fields).unwrap();
        let arrays = read_back(&file);
        let xyz: Vec<f32> = points.iter().flatten().map(|&x| x as f32).collect();
        let conn: Vec<i32> = (0..n as i32).collect();
        let offs: Vec<i32> = (1..=n as i32).collect();
        let expected: Vec<(&str, Vec<u8>)> = vec![
            ("TimeValue", 1.25e-4f64.to_le_bytes().to_vec()),
            ("speed", Data::F32(&speed).to_le_bytes()),
            ("\"id\"", Data::U32(&id).to_le_bytes()),
            ("Float32", Data::F32(&xyz).to_le_bytes()),
            ("connectivity", Data::I32(&conn).to_le_bytes()),
            ("offsets", Data::I32(&offs).to_le_bytes()),
        ];
        assert_eq!(arrays.len(), expected.len());
        for ((line, bytes), (key, want)) in arrays.iter().zip(&expected) {
            assert!(line.contains(key), "{line} should be {key}");
            assert!(
                bytes == want,
                "{line}: inflated bytes differ from the original"
            );
        }
        // 60,000 bytes of positions: one full block and a partial one
        assert_eq!(arrays[3].1.len(), 60_000);
        let text = String::from_utf8_lossy(&file);
        assert!(text.contains("<VTKFile type=\"PolyData\""));
        assert!(text.contains("NumberOfPoints=\"5000\" NumberOfVerts=\"5000\""));
    }

    #[test]
    fn quads_and_cell_fields() {
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
        ];
        let quads = [[0, 1, 2, 3], [1, 4, 5, 2]];
        let thickness = [3.4e-3f64, 3.3e-3];
        let disp = [[0.0f32; 3]; 6];
        let mut file = vec![];
        write_quads(
            &mut file,
            0.0,
            &points,
            &quads,
            &[Field::vector("displacement", &disp)],
            &[Field::scalar("thickness", Data::F64(&thickness))],
        )
        .unwrap();
        let arrays = read_back(&file);
        let conn = arrays
            .iter()
            .find(|(l, _)| l.contains("connectivity"))
            .unwrap();
        assert_eq!(conn.1, Data::I32(&[0, 1, 2, 3, 1, 4, 5, 2]).to_le_bytes());
        let offs = arrays.iter().find(|(l, _)| l.contains("offsets")).unwrap();
        assert_eq!(offs.1, Data::I32(&[4, 8]).to_le_bytes());
        let th = arrays
            .iter()
            .find(|(l, _)| l.contains("thickness"))
            .unwrap();
        assert_eq!(th.1, Data::F64(&thickness).to_le_bytes());
        assert!(String::from_utf8_lossy(&file).contains("NumberOfPolys=\"2\""));
        // an index past the points and a field of the wrong length are refused
        assert!(write_quads(vec![], 0.0, &points, &[[0, 1, 2, 6]], &[], &[]).is_err());
        let short = [1.0f32; 5];
        assert!(write_points(
            vec![],
            0.0,
            &points,
            &[Field::scalar("s", Data::F32(&short))]
        )
        .is_err());
    }

    #[test]
    fn empty_array_has_no_blocks() {
        let blob = compress_blocks(&[]);
        assert_eq!(
            blob,
            [0u64, BLOCK_SIZE as u64, 0]
                .iter()
                .flat_map(|w| w.to_le_bytes())
                .collect::<Vec<u8>>()
        );
    }
}
