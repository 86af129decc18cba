//! Reader for the shell part of an LS-DYNA keyword deck: *NODE, *ELEMENT_SHELL (and
//! *ELEMENT_SHELL_THICKNESS), *PART, *SECTION_SHELL (and _TITLE). Cards are fixed-width (the
//! standard columns of each keyword: 8/16 for nodes, 8 for elements, 10 for parts and
//! sections) or comma-separated; `$` starts a comment line; other keywords are skipped;
//! *END stops the reader. Only nodes used by shell elements are kept, in deck order.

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
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse_keyword(&text, &path.display().to_string())
}

/// Parses keyword text; `file` names it in error messages.
pub fn parse_keyword(text: &str, file: &str) -> Result<ShellMesh, String> {
    parse_keyword_deck(text, file).map(|d| d.mesh)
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

/// Parses keyword text into a mesh with the deck's ids.
pub fn parse_keyword_deck(text: &str, file: &str) -> Result<KeywordDeck, String> {
    let mut nodes: Vec<(i64, Vec3)> = Vec::new();
    let mut node_index: HashMap<i64, (usize, usize)> = HashMap::new();
    let mut elems: Vec<Elem> = Vec::new();
    // pid -> (section id, line); section id -> (mean thickness, line)
    let mut parts: HashMap<i64, (String, usize)> = HashMap::new();
    let mut sections: HashMap<String, f64> = HashMap::new();
    let mut block = Block::None;
    let mut part_heading = true;
    let mut sec_card = 0usize;
    let mut sec_id = String::new();
    let mut sec_skip = 0usize;
    let mut c = Ctx { file, line: 0 };
    for (ln, raw) in text.lines().enumerate() {
        c.line = ln + 1;
        let line = raw.trim_end_matches('\r');
        if line.starts_with('$') {
            continue;
        }
        if let Some(kw) = line.strip_prefix('*') {
            let name = kw
                .split(|ch: char| ch.is_whitespace() || ch == ',')
                .next()
                .unwrap_or("")
                .to_ascii_uppercase();
            let rest = kw[name.len()..].trim().to_ascii_uppercase();
            if name.ends_with('+') || rest.starts_with('+') || rest.contains("LONG=Y") {
                return Err(c.err("long-format cards (20 columns) are not supported"));
            }
            block = match name.as_str() {
                "END" => break,
                "KEYWORD" => Block::None,
                "TITLE" => Block::Title,
                "NODE" => Block::Node,
                "ELEMENT_SHELL" => Block::Shell {
                    thickness_card: false,
                },
                "ELEMENT_SHELL_THICKNESS" => Block::Shell {
                    thickness_card: true,
                },
                "PART" => {
                    part_heading = true;
                    Block::Part
                }
                "SECTION_SHELL" | "SECTION_SHELL_TITLE" => {
                    sec_card = 0;
                    Block::Section {
                        title: name.ends_with("_TITLE"),
                    }
                }
                "INCLUDE" => return Err(c.err("*INCLUDE is not supported: merge the files")),
                n if n.starts_with("ELEMENT_SHELL") || n.starts_with("PART_") => {
                    return Err(c.err(format!("*{n} is not supported")));
                }
                n if n.starts_with("NODE") && n != "NODE" => {
                    return Err(c.err(format!("*{n} is not supported (use *NODE)")));
                }
                _ => Block::Skip,
            };
            continue;
        }
        if line.trim().is_empty() && !matches!(block, Block::Part | Block::Title) {
            continue;
        }
        match block {
            Block::None | Block::Skip => {}
            Block::Title => block = Block::None,
            Block::Node => {
                let f = fields(line, &[8, 16, 16, 16, 8, 8]);
                let id = c.int(&f, 0, "node id")?;
                let p = [
                    c.real(&f, 1, "x")?,
                    c.real(&f, 2, "y")?,
                    c.real(&f, 3, "z")?,
                ];
                if let Some((_, l)) = node_index.get(&id) {
                    return Err(c.err(format!("node {id} is defined twice (first on line {l})")));
                }
                node_index.insert(id, (nodes.len(), c.line));
                nodes.push((id, p));
            }
            Block::Shell { thickness_card } => {
                if thickness_card && elems.last().is_some_and(|e| e.thickness.is_none()) {
                    let f = fields(line, &[16, 16, 16, 16, 16]);
                    let mut t = [0.0; 4];
                    for (i, ti) in t.iter_mut().enumerate() {
                        *ti = c.real(&f, i, "element thickness")?;
                    }
                    let e = elems.last_mut().unwrap();
                    e.thickness = Some(mean_thickness(t).ok_or_else(|| {
                        c.err(format!("element {}: thickness must be positive", e.id))
                    })?);
                    continue;
                }
                let f = fields(line, &[8; 10]);
                let id = c.int(&f, 0, "element id")?;
                let pid = c.int(&f, 1, "part id")?;
                let mut n = [0i64; 4];
                for (i, ni) in n.iter_mut().enumerate() {
                    *ni = c.int(&f, 2 + i, "node id")?;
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
                elems.push(Elem {
                    line: c.line,
                    id,
                    pid,
                    n,
                    thickness: if thickness_card { None } else { Some(-1.0) },
                });
            }
            Block::Part => {
                if part_heading {
                    part_heading = false;
                    continue;
                }
                let f = fields(line, &[10; 8]);
                let pid = c.int(&f, 0, "part id")?;
                let secid = f.get(1).cloned().unwrap_or_default();
                if let Some((_, l)) = parts.get(&pid) {
                    return Err(c.err(format!("part {pid} is defined twice (first on line {l})")));
                }
                parts.insert(pid, (secid, c.line));
                part_heading = true;
            }
            Block::Section { title } => {
                if title && sec_card == 0 {
                    sec_card = 1;
                    continue;
                }
                if sec_skip > 0 {
                    sec_skip -= 1;
                    continue;
                }
                let f = fields(line, &[10; 8]);
                if sec_card <= 1 {
                    sec_id = f.first().cloned().unwrap_or_default();
                    let nip = c.int(&f, 3, "NIP")?;
                    let icomp = c.int(&f, 6, "ICOMP")?;
                    if icomp == 1 {
                        sec_skip = (nip.max(1) as usize).div_ceil(8);
                    }
                    sec_card = 2;
                } else {
                    let mut t = [0.0; 4];
                    for (i, ti) in t.iter_mut().enumerate() {
                        *ti = c.real(&f, i, "section thickness")?;
                    }
                    let tm = mean_thickness(t).ok_or_else(|| {
                        c.err(format!("section {sec_id}: thickness T1 must be positive"))
                    })?;
                    sections.insert(sec_id.clone(), tm);
                    sec_card = if title { 0 } else { 1 };
                }
            }
        }
    }
    if elems.is_empty() {
        return Err(format!("{file}: no *ELEMENT_SHELL elements"));
    }
    // Assemble: nodes used by elements, in deck order.
    let mut used = vec![false; nodes.len()];
    for e in &elems {
        for &id in &e.n {
            match node_index.get(&id) {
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
    let mut new_index = vec![u32::MAX; nodes.len()];
    let mut mesh = ShellMesh {
        nodes: Vec::new(),
        quads: Vec::new(),
        thickness: Vec::new(),
    };
    let mut node_ids = Vec::new();
    for (i, (id, p)) in nodes.iter().enumerate() {
        if used[i] {
            new_index[i] = mesh.nodes.len() as u32;
            mesh.nodes.push(*p);
            node_ids.push(*id);
        }
    }
    let mut element_ids = Vec::new();
    let mut element_parts = Vec::new();
    for e in &elems {
        let here = |m: String| format!("{file}:{}: element {}: {m}", e.line, e.id);
        let q = e.n.map(|id| new_index[node_index[&id].0]);
        let t = match e.thickness {
            Some(t) if t > 0.0 => t,
            None => return Err(here("thickness card missing".into())),
            _ => {
                let (sec, pl) = parts
                    .get(&e.pid)
                    .ok_or_else(|| here(format!("part {} is not defined by any *PART", e.pid)))?;
                *sections.get(sec).ok_or_else(|| {
                    format!(
                        "{file}:{pl}: part {}: section {sec} is not defined by any *SECTION_SHELL",
                        e.pid
                    )
                })?
            }
        };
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
