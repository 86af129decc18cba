//! Where a key is in a case file's text, and how `--set KEY=VALUE` edits it: the line
//! numbers of the messages about bad input come from here.

pub(super) fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())]
        .bytes()
        .filter(|&b| b == b'\n')
        .count()
        + 1
}

/// The key written at the start of the line holding `offset`, for messages of the TOML
/// reader that point at a value.
pub(super) fn key_on_line(text: &str, offset: usize) -> String {
    let start = text[..offset.min(text.len())]
        .rfind('\n')
        .map_or(0, |p| p + 1);
    let line = text[start..].lines().next().unwrap_or("");
    match line.split_once('=') {
        Some((k, _)) => k.trim().to_string(),
        None => line
            .trim()
            .trim_matches(|c| c == '[' || c == ']')
            .to_string(),
    }
}

/// For each line of the text as `--set` edited it, the line of the original file it came
/// from (1-based), or None for a line that `--set` wrote or changed. The edits only change
/// values in place and add keys and tables, and toml_edit keeps every other line as it was,
/// so the lines are matched in order: a line that differs from the next original line is a
/// changed one if the lines after both agree, and an added one otherwise.
pub(super) fn line_map(original: &str, edited: &str) -> Vec<Option<usize>> {
    let a: Vec<&str> = original.lines().collect();
    let b: Vec<&str> = edited.lines().collect();
    let mut map = Vec::with_capacity(b.len());
    let mut j = 0;
    for i in 0..b.len() {
        if j < a.len() && b[i] == a[j] {
            map.push(Some(j + 1));
            j += 1;
        } else if j < a.len() && (i + 1 == b.len() || j + 1 == a.len() || b[i + 1] == a[j + 1]) {
            map.push(None); // changed in place
            j += 1;
        } else {
            map.push(None); // added
        }
    }
    map
}

/// The key a message starts with (`dem.packing: ...`, as the checks made while the initial
/// state is built write them) and the line of that key, or of its nearest parent, in the
/// case's text; None when the message does not start with a key of the file.
pub fn locate_message<'a>(text: &str, message: &'a str) -> Option<(usize, &'a str)> {
    let (key, _) = message.split_once(": ")?;
    let is_path = !key.is_empty()
        && key
            .split('.')
            .all(|s| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'));
    if !is_path {
        return None;
    }
    Some((locate(text, key)?, key))
}

/// Line of the key at a dotted path (`charges.0.density`), or of the nearest existing parent.
pub fn locate(text: &str, path: &str) -> Option<usize> {
    let doc = toml_edit::ImDocument::parse(text.to_string()).ok()?;
    let segs: Vec<&str> = path.split('.').collect();
    let mut best = None;
    walk_table(text, doc.as_table(), &segs, &mut best);
    best
}

fn walk_table(text: &str, t: &dyn toml_edit::TableLike, segs: &[&str], best: &mut Option<usize>) {
    let Some((seg, rest)) = segs.split_first() else {
        return;
    };
    let Some(it) = t.get(seg) else { return };
    if let Some(s) = t.key(seg).and_then(|k| k.span()).or_else(|| it.span()) {
        *best = Some(line_of(text, s.start));
    }
    walk_item(text, it, rest, best);
}

fn walk_item(text: &str, it: &toml_edit::Item, segs: &[&str], best: &mut Option<usize>) {
    let Some((seg, rest)) = segs.split_first() else {
        return;
    };
    if let Ok(i) = seg.parse::<usize>() {
        match it {
            toml_edit::Item::ArrayOfTables(a) => {
                if let Some(t) = a.get(i) {
                    if let Some(s) = t.span() {
                        *best = Some(line_of(text, s.start));
                    }
                    walk_table(text, t, rest, best);
                }
            }
            toml_edit::Item::Value(toml_edit::Value::Array(a)) => {
                if let Some(v) = a.get(i) {
                    if let Some(s) = v.span() {
                        *best = Some(line_of(text, s.start));
                    }
                    if let toml_edit::Value::InlineTable(t) = v {
                        walk_table(text, t, rest, best);
                    }
                }
            }
            _ => {}
        }
    } else if let Some(t) = it.as_table_like() {
        walk_table(text, t, segs, best);
    }
}

/// Most levels of a `--set` key.
pub const MAX_SET_DEPTH: usize = 32;

pub(super) fn apply_set(doc: &mut toml_edit::DocumentMut, assignment: &str) -> Result<(), String> {
    let (key, value) = assignment.split_once('=').ok_or("expected KEY=VALUE")?;
    let key = key.trim();
    let value = value.trim();
    let parsed: toml_edit::Value = value
        .parse()
        .unwrap_or_else(|_| toml_edit::Value::from(value.to_string()));
    // bounded before the walk: each level of a new key adds a table, and the text of the
    // edited case repeats the path in every table header, so that its size grows with the
    // square of the depth (10,000 levels took more than 6 GB)
    let depth = key.split('.').count();
    if depth > MAX_SET_DEPTH {
        return Err(format!(
            "the key has {depth} levels: at most {MAX_SET_DEPTH} are allowed (the deepest key \
             of a case, such as `shells.0.constraints.0.region.min`, has 6)"
        ));
    }
    let segs: Vec<&str> = key.split('.').collect();
    if segs.iter().any(|s| s.is_empty()) {
        return Err(format!("`{key}` is not a dotted key path"));
    }
    let mut item: &mut toml_edit::Item = doc.as_item_mut();
    for (n, seg) in segs.iter().enumerate() {
        let last = n + 1 == segs.len();
        if let Ok(i) = seg.parse::<usize>() {
            match item {
                toml_edit::Item::ArrayOfTables(a) => {
                    let len = a.len();
                    let t = a
                        .get_mut(i)
                        .ok_or(format!("index {i} out of range (there are {len})"))?;
                    if last {
                        return Err("cannot replace a whole table".into());
                    }
                    // continue inside the table: remaining segments
                    let rest = segs[n + 1..].join(".");
                    return set_in_table(t, &rest, parsed);
                }
                toml_edit::Item::Value(toml_edit::Value::Array(a)) => {
                    let len = a.len();
                    if last {
                        let slot = a
                            .get_mut(i)
                            .ok_or(format!("index {i} out of range (there are {len})"))?;
                        *slot = parsed;
                        return Ok(());
                    }
                    return Err("cannot descend into an array value".into());
                }
                _ => return Err(format!("`{seg}`: not an array")),
            }
        } else if last {
            let tl = item
                .as_table_like_mut()
                .ok_or(format!("`{seg}`: parent is not a table"))?;
            tl.insert(seg, toml_edit::Item::Value(parsed));
            return Ok(());
        } else {
            let tl = item
                .as_table_like_mut()
                .ok_or(format!("`{seg}`: parent is not a table"))?;
            if tl.get(seg).is_none() {
                tl.insert(seg, toml_edit::Item::Table(toml_edit::Table::new()));
            }
            item = tl.get_mut(seg).unwrap();
        }
    }
    Ok(())
}

fn set_in_table(t: &mut toml_edit::Table, rest: &str, v: toml_edit::Value) -> Result<(), String> {
    let mut doc = toml_edit::DocumentMut::new();
    std::mem::swap(doc.as_table_mut(), t);
    let r = apply_set(&mut doc, &format!("{rest}={v}"));
    std::mem::swap(doc.as_table_mut(), t);
    r
}
