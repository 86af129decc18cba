//! Reader for the shell part of an LS-DYNA keyword deck: *NODE, *ELEMENT_SHELL (and
//! *ELEMENT_SHELL_THICKNESS), *PART, *SECTION_SHELL (and _TITLE). Cards are fixed-width (the
//! standard columns of each keyword: 8/16 for nodes, 8 for elements, 10 for parts and
//! sections) or comma-separated; `$` starts a comment line; other keywords are skipped;
//! *END stops the reader. Only nodes used by shell elements are kept, in deck order.
//!
//! The file is read as bytes and a line is decoded as UTF-8 only where the reader reads it
//! (keyword lines and the cards of the four keywords), so comments, titles, part headings
//! and the cards of skipped keywords may hold any bytes (decks written in Latin-1 carry
//! them there). Node, element, part and section ids must each be unique.

use super::element::check_quality;
use super::mesh::ShellMesh;
use crate::geometry::Vec3;
use std::collections::HashMap;
use std::path::Path;

/// A parsed deck: the mesh with the deck's ids.
#[derive(Clone, Debug, PartialEq)]
pub struct KeywordDeck {
    pub mesh: ShellMesh,
    /// Deck id of each mesh node.
    pub node_ids: Vec<i64>,
    /// Deck id of each element.
    pub element_ids: Vec<i64>,
    /// Part id of each element.
    pub element_parts: Vec<i64>,
}

/// Reads a keyword file (see the module notes).
pub fn read_keyword(path: &Path) -> Result<ShellMesh, String> {
    read_keyword_deck(path).map(|d| d.mesh)
}

/// Reads a keyword file into a mesh with the deck's ids. A folder, a missing file and an
/// unreadable one are told apart in the message.
pub fn read_keyword_deck(path: &Path) -> Result<KeywordDeck, String> {
    let file = path.display().to_string();
    if path.is_dir() {
        return Err(format!("{file}: is a folder, not a keyword file"));
    }
    let bytes = std::fs::read(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => format!("{file}: not found"),
        _ => format!("{file}: cannot be read: {e}"),
    })?;
    parse_keyword_bytes(&bytes, &file)
}

/// Parses keyword text; `file` names it in error messages.
pub fn parse_keyword(text: &str, file: &str) -> Result<ShellMesh, String> {
    parse_keyword_deck(text, file).map(|d| d.mesh)
}

/// Parses keyword text into a mesh with the deck's ids.
pub fn parse_keyword_deck(text: &str, file: &str) -> Result<KeywordDeck, String> {
    parse_keyword_bytes(text.as_bytes(), file)
}

/// Parses the bytes of a keyword file into a mesh with the deck's ids (see the module notes
/// for which lines must be UTF-8).
pub fn parse_keyword_bytes(bytes: &[u8], file: &str) -> Result<KeywordDeck, String> {
    let mut r = Reader::default();
    let mut c = Ctx { file, line: 0 };
    for (ln, line) in deck_lines(bytes) {
        c.line = ln;
        if line.starts_with(b"$") {
            continue;
        }
        if line.starts_with(b"*") {
            match keyword_block(&c.text(line)?[1..], &c)? {
                Some(block) => r.enter(block),
                None => break,
            }
            continue;
        }
        r.card(line, &c)?;
    }
    r.assemble(file)
}

/// The lines of a file with their 1-based numbers, split like `str::lines` (at `\n`, no
/// empty line after a final one) and with trailing `\r` removed.
fn deck_lines(bytes: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    let body = bytes.strip_suffix(b"\n").unwrap_or(bytes);
    let empty = body.is_empty();
    body.split(|&b| b == b'\n')
        .filter(move |_| !empty)
        .enumerate()
        .map(|(i, l)| {
            let mut l = l;
            while let Some(s) = l.strip_suffix(b"\r") {
                l = s;
            }
            (i + 1, l)
        })
}

/// A line that decodes to whitespace only.
fn is_blank(line: &[u8]) -> bool {
    std::str::from_utf8(line).is_ok_and(|s| s.trim().is_empty())
}

#[derive(Clone, Copy, PartialEq)]
enum Block {
    None,
    Skip,
    Title,
    Node,
    Shell { thickness_card: bool },
    Part,
    Section { title: bool },
}

/// The block a keyword line (without its `*`) opens; None for *END.
fn keyword_block(kw: &str, c: &Ctx) -> Result<Option<Block>, String> {
    let name = kw
        .split(|ch: char| ch.is_whitespace() || ch == ',')
        .next()
        .unwrap_or("")
        .to_ascii_uppercase();
    let rest = kw[name.len()..].trim().to_ascii_uppercase();
    if name.ends_with('+') || rest.starts_with('+') || rest.contains("LONG=Y") {
        return Err(c.err("long-format cards (20 columns) are not supported"));
    }
    Ok(Some(match name.as_str() {
        "END" => return Ok(None),
        "KEYWORD" => Block::None,
        "TITLE" => Block::Title,
        "NODE" => Block::Node,
        "ELEMENT_SHELL" => Block::Shell {
            thickness_card: false,
        },
        "ELEMENT_SHELL_THICKNESS" => Block::Shell {
            thickness_card: true,
        },
        "PART" => Block::Part,
        "SECTION_SHELL" | "SECTION_SHELL_TITLE" => Block::Section {
            title: name.ends_with("_TITLE"),
        },
        "INCLUDE" => return Err(c.err("*INCLUDE is not supported: merge the files")),
        n if n.starts_with("ELEMENT_SHELL") || n.starts_with("PART_") => {
            return Err(c.err(format!("*{n} is not supported")));
        }
        n if n.starts_with("NODE") && n != "NODE" => {
            return Err(c.err(format!("*{n} is not supported (use *NODE)")));
        }
        _ => Block::Skip,
    }))
}

struct Elem {
    line: usize,
    id: i64,
    pid: i64,
    n: [i64; 4],
    thickness: Option<f64>,
}

/// Splits a card into fields: by commas when the line has one, else by the given widths.
fn fields(line: &str, widths: &[usize]) -> Vec<String> {
    if line.contains(',') {
        return line.split(',').map(|s| s.trim().to_string()).collect();
    }
    let chars: Vec<char> = line.chars().collect();
    let mut out = Vec::new();
    let mut at = 0;
    for &w in widths {
        if at >= chars.len() {
            break;
        }
        let end = (at + w).min(chars.len());
        out.push(chars[at..end].iter().collect::<String>().trim().to_string());
        at = end;
    }
    out
}

struct Ctx<'a> {
    file: &'a str,
    line: usize,
}

impl Ctx<'_> {
    fn err(&self, msg: impl std::fmt::Display) -> String {
        format!("{}:{}: {msg}", self.file, self.line)
    }
    /// The line as text: the cards the reader reads must be UTF-8 (ASCII in practice).
    fn text<'l>(&self, line: &'l [u8]) -> Result<&'l str, String> {
        std::str::from_utf8(line).map_err(|e| {
            let at = e.valid_up_to();
            let column = String::from_utf8_lossy(&line[..at]).chars().count() + 1;
            self.err(format!(
                "byte 0x{:02X} at column {column} is not UTF-8 text; only comment (`$`) \
                 lines, titles and the cards of skipped keywords may hold other bytes",
                line[at]
            ))
        })
    }
    fn int(&self, f: &[String], i: usize, what: &str) -> Result<i64, String> {
        match f.get(i).map(|s| s.as_str()).unwrap_or("") {
            "" => Ok(0),
            s => s
                .parse::<i64>()
                .map_err(|_| self.err(format!("{what}: '{s}' is not an integer"))),
        }
    }
    fn real(&self, f: &[String], i: usize, what: &str) -> Result<f64, String> {
        match f.get(i).map(|s| s.as_str()).unwrap_or("") {
            "" => Ok(0.0),
            s => s
                .replace(['d', 'D'], "e")
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| self.err(format!("{what}: '{s}' is not a number"))),
        }
    }
}

/// What the cards read so far hold, and where in its keyword the reader is.
struct Reader {
    nodes: Vec<(i64, Vec3)>,
    /// node id -> (index in `nodes`, line)
    node_index: HashMap<i64, (usize, usize)>,
    elems: Vec<Elem>,
    /// element id -> line
    elem_lines: HashMap<i64, usize>,
    /// part id -> (section id, line)
    parts: HashMap<i64, (String, usize)>,
    /// section id -> (mean thickness, line of its id card)
    sections: HashMap<String, (f64, usize)>,
    block: Block,
    /// The next *PART card is its heading.
    part_heading: bool,
    /// Next card of a *SECTION_SHELL: 0 the title (of _TITLE), 1 the id card, 2 thicknesses.
    sec_card: usize,
    sec_id: String,
    sec_line: usize,
    /// Angle cards (icomp = 1) still to skip.
    sec_skip: usize,
}

impl Default for Reader {
    fn default() -> Self {
        Reader {
            nodes: Vec::new(),
            node_index: HashMap::new(),
            elems: Vec::new(),
            elem_lines: HashMap::new(),
            parts: HashMap::new(),
            sections: HashMap::new(),
            block: Block::None,
            part_heading: true,
            sec_card: 0,
            sec_id: String::new(),
            sec_line: 0,
            sec_skip: 0,
        }
    }
}

impl Reader {
    fn enter(&mut self, block: Block) {
        match block {
            Block::Part => self.part_heading = true,
            Block::Section { .. } => self.sec_card = 0,
            _ => {}
        }
        self.block = block;
    }

    /// One card of the current keyword. Blank lines are skipped, except in *TITLE and *PART,
    /// where every line is a card (a title or a part heading may be blank).
    fn card(&mut self, line: &[u8], c: &Ctx) -> Result<(), String> {
        match self.block {
            Block::None | Block::Skip => Ok(()),
            Block::Title => {
                self.block = Block::None;
                Ok(())
            }
            Block::Part => self.part_card(line, c),
            _ if is_blank(line) => Ok(()),
            Block::Node => self.node_card(c.text(line)?, c),
            Block::Shell { thickness_card } => self.shell_card(c.text(line)?, thickness_card, c),
            Block::Section { title } => self.section_card(line, title, c),
        }
    }

    fn node_card(&mut self, line: &str, c: &Ctx) -> Result<(), String> {
        let f = fields(line, &[8, 16, 16, 16, 8, 8]);
        let id = c.int(&f, 0, "node id")?;
        let p = [
            c.real(&f, 1, "x")?,
            c.real(&f, 2, "y")?,
            c.real(&f, 3, "z")?,
        ];
        if let Some((_, l)) = self.node_index.get(&id) {
            return Err(c.err(format!("node {id} is defined twice (first on line {l})")));
        }
        self.node_index.insert(id, (self.nodes.len(), c.line));
        self.nodes.push((id, p));
        Ok(())
    }

    /// An element card, or the thickness card that follows one in *ELEMENT_SHELL_THICKNESS.
    fn shell_card(&mut self, line: &str, thickness_card: bool, c: &Ctx) -> Result<(), String> {
        if thickness_card && self.elems.last().is_some_and(|e| e.thickness.is_none()) {
            let f = fields(line, &[16, 16, 16, 16, 16]);
            let mut t = [0.0; 4];
            for (i, ti) in t.iter_mut().enumerate() {
                *ti = c.real(&f, i, "element thickness")?;
            }
            let e = self.elems.last_mut().unwrap();
            e.thickness =
                Some(mean_thickness(t).ok_or_else(|| {
                    c.err(format!("element {}: thickness must be positive", e.id))
                })?);
            return Ok(());
        }
        let f = fields(line, &[8; 10]);
        let id = c.int(&f, 0, "element id")?;
        let pid = c.int(&f, 1, "part id")?;
        let mut n = [0i64; 4];
        for (i, ni) in n.iter_mut().enumerate() {
            *ni = c.int(&f, 2 + i, "node id")?;
        }
        if let Some(l) = self.elem_lines.get(&id) {
            return Err(c.err(format!("element {id} is defined twice (first on line {l})")));
        }
        if n[2] == n[3] && n[0] != n[2] && n[1] != n[2] {
            return Err(c.err(format!(
                "element {id}: a triangle (n3 == n4) is not supported, only 4-node shells"
            )));
        }
        for i in 0..4 {
            for j in i + 1..4 {
                if n[i] == n[j] {
                    return Err(c.err(format!(
                        "element {id}: degenerate, node {} appears twice",
                        n[i]
                    )));
                }
            }
        }
        self.elem_lines.insert(id, c.line);
        self.elems.push(Elem {
            line: c.line,
            id,
            pid,
            n,
            thickness: if thickness_card { None } else { Some(-1.0) },
        });
        Ok(())
    }

    /// A *PART card: the heading (any text), then pid, secid, mid.
    fn part_card(&mut self, line: &[u8], c: &Ctx) -> Result<(), String> {
        if self.part_heading {
            self.part_heading = false;
            return Ok(());
        }
        let f = fields(c.text(line)?, &[10; 8]);
        let pid = c.int(&f, 0, "part id")?;
        let secid = f.get(1).cloned().unwrap_or_default();
        if let Some((_, l)) = self.parts.get(&pid) {
            return Err(c.err(format!("part {pid} is defined twice (first on line {l})")));
        }
        self.parts.insert(pid, (secid, c.line));
        self.part_heading = true;
        Ok(())
    }

    /// A *SECTION_SHELL card: the title of _TITLE (any text), the id card (secid, elform,
    /// shrf, nip, ..., icomp), the angle cards of icomp = 1 (skipped), the thickness card.
    fn section_card(&mut self, line: &[u8], title: bool, c: &Ctx) -> Result<(), String> {
        if title && self.sec_card == 0 {
            self.sec_card = 1;
            return Ok(());
        }
        if self.sec_skip > 0 {
            self.sec_skip -= 1;
            return Ok(());
        }
        let f = fields(c.text(line)?, &[10; 8]);
        if self.sec_card <= 1 {
            self.sec_id = f.first().cloned().unwrap_or_default();
            self.sec_line = c.line;
            if let Some((_, l)) = self.sections.get(&self.sec_id) {
                return Err(c.err(format!(
                    "section {} is defined twice (first on line {l})",
                    self.sec_id
                )));
            }
            let nip = c.int(&f, 3, "NIP")?;
            let icomp = c.int(&f, 6, "ICOMP")?;
            if icomp == 1 {
                self.sec_skip = (nip.max(1) as usize).div_ceil(8);
            }
            self.sec_card = 2;
        } else {
            let mut t = [0.0; 4];
            for (i, ti) in t.iter_mut().enumerate() {
                *ti = c.real(&f, i, "section thickness")?;
            }
            let tm = mean_thickness(t).ok_or_else(|| {
                c.err(format!(
                    "section {}: thickness T1 must be positive",
                    self.sec_id
                ))
            })?;
            self.sections
                .insert(self.sec_id.clone(), (tm, self.sec_line));
            self.sec_card = if title { 0 } else { 1 };
        }
        Ok(())
    }

    /// The mesh of the elements read: their nodes in deck order, each element's thickness
    /// (its own card, else its part's section), and the shape checks of `ShellPart::new`.
    fn assemble(self, file: &str) -> Result<KeywordDeck, String> {
        if self.elems.is_empty() {
            return Err(format!("{file}: no *ELEMENT_SHELL elements"));
        }
        let (new_index, mut mesh, node_ids) = self.used_nodes(file)?;
        let mut element_ids = Vec::new();
        let mut element_parts = Vec::new();
        for e in &self.elems {
            let here = |m: String| format!("{file}:{}: element {}: {m}", e.line, e.id);
            let q = e.n.map(|id| new_index[self.node_index[&id].0]);
            let t = self.thickness(e, file)?;
            let xs = q.map(|n| mesh.nodes[n as usize]);
            check_quality(&xs).map_err(|m| here(format!("degenerate element: {m}")))?;
            mesh.quads.push(q);
            mesh.thickness.push(t);
            element_ids.push(e.id);
            element_parts.push(e.pid);
        }
        Ok(KeywordDeck {
            mesh,
            node_ids,
            element_ids,
            element_parts,
        })
    }

    /// The nodes the elements use, in deck order: the mesh index of each deck node
    /// (u32::MAX when unused), a mesh with those nodes and no elements yet, and their ids.
    fn used_nodes(&self, file: &str) -> Result<(Vec<u32>, ShellMesh, Vec<i64>), String> {
        let mut used = vec![false; self.nodes.len()];
        for e in &self.elems {
            for &id in &e.n {
                match self.node_index.get(&id) {
                    Some(&(i, _)) => used[i] = true,
                    None => {
                        return Err(format!(
                            "{file}:{}: element {}: unknown node id {id}",
                            e.line, e.id
                        ))
                    }
                }
            }
        }
        let mut new_index = vec![u32::MAX; self.nodes.len()];
        let mut mesh = ShellMesh {
            nodes: Vec::new(),
            quads: Vec::new(),
            thickness: Vec::new(),
        };
        let mut node_ids = Vec::new();
        for (i, (id, p)) in self.nodes.iter().enumerate() {
            if used[i] {
                new_index[i] = mesh.nodes.len() as u32;
                mesh.nodes.push(*p);
                node_ids.push(*id);
            }
        }
        Ok((new_index, mesh, node_ids))
    }

    /// An element's thickness: from its own card, else from its part's section.
    fn thickness(&self, e: &Elem, file: &str) -> Result<f64, String> {
        let here = |m: String| format!("{file}:{}: element {}: {m}", e.line, e.id);
        match e.thickness {
            Some(t) if t > 0.0 => Ok(t),
            None => Err(here("thickness card missing".into())),
            _ => {
                let (sec, pl) = self
                    .parts
                    .get(&e.pid)
                    .ok_or_else(|| here(format!("part {} is not defined by any *PART", e.pid)))?;
                let (t, _) = self.sections.get(sec).ok_or_else(|| {
                    format!(
                        "{file}:{pl}: part {}: section {sec} is not defined by any *SECTION_SHELL",
                        e.pid
                    )
                })?;
                Ok(*t)
            }
        }
    }
}

/// Mean of T1..T4 where T2..T4 default to T1 when zero; None unless T1 > 0.
fn mean_thickness(t: [f64; 4]) -> Option<f64> {
    if t[0].is_nan() || t[0] <= 0.0 {
        return None;
    }
    let t: Vec<f64> = t.iter().map(|&v| if v > 0.0 { v } else { t[0] }).collect();
    Some(t.iter().sum::<f64>() / 4.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_fixed_and_comma() {
        assert_eq!(fields("       1     2.5", &[8, 8]), vec!["1", "2.5"]);
        assert_eq!(fields("1, 2.5 ,", &[8, 8]), vec!["1", "2.5", ""]);
        assert_eq!(fields("  7", &[8, 8]), vec!["7"]);
        assert_eq!(mean_thickness([0.004, 0.0, 0.0, 0.0]), Some(0.004));
        assert_eq!(mean_thickness([0.0, 1.0, 1.0, 1.0]), None);
    }

    #[test]
    fn long_format_refused() {
        let e = parse_keyword("*KEYWORD LONG=Y\n*END\n", "a.k").unwrap_err();
        assert!(e.starts_with("a.k:1:") && e.contains("long-format"), "{e}");
        let e = parse_keyword("*NODE +\n", "a.k").unwrap_err();
        assert!(e.contains("long-format"), "{e}");
    }
}
