//! Which key a "duplicate key" is, and where it was first defined. TOML's
//! parser reports only those two words, at the second definition; the
//! parse of the text before that line knows the table the line is in and
//! the first definition's place.

use toml::de::{DeTable, DeValue};

/// A key never written in a problem file: placed at the end of the text
/// before the duplicate, it lands in the table the duplicate's line is in.
const PROBE: &str = "__flexarm_probe__";

/// The key or table header defined a second time at byte `at` of `text`:
/// its dotted name as errors name keys (list entries 1-based) and the byte
/// offset of its first definition. `None` for what this does not read (a
/// key inside an inline table, a quoted key): the parser's words stand.
pub(super) fn first_definition(text: &str, at: usize) -> Option<(String, usize)> {
    let line_start = text.get(..at)?.rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next()?;
    let code = line.split('#').next()?.trim();
    let before = &text[..line_start];
    if let Some(header) = code.strip_prefix('[') {
        let name = header.trim_start_matches('[').trim_end_matches(']');
        let root = parse(before)?;
        return find(&root, &segments(name)?, String::new());
    }
    let (key, _) = code.split_once('=')?;
    // The duplicate must be this line's key, not a key of an inline table on it.
    if at >= line_start + line.find('=')? {
        return None;
    }
    // Offsets into the probed text are offsets into `text`: the prefix is the same.
    let probed = format!("{before}{PROBE} = 0\n");
    let root = parse(&probed)?;
    let (table, name) = probe(&root, String::new())?;
    find(table, &segments(key)?, name)
}

fn parse(text: &str) -> Option<DeTable<'_>> {
    DeTable::parse(text).ok().map(toml::Spanned::into_inner)
}

/// The bare keys of a dotted key; quoted keys are not read.
fn segments(key: &str) -> Option<Vec<&str>> {
    let segments: Vec<&str> = key.split('.').map(str::trim).collect();
    let bare = |s: &&str| {
        !s.is_empty()
            && s.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    };
    segments.iter().all(bare).then_some(segments)
}

/// `name` joined to its parent's.
fn joined(parent: &str, name: &str) -> String {
    if parent.is_empty() {
        name.to_string()
    } else {
        format!("{parent}.{name}")
    }
}

/// The first definition of `path` below `table` (named `name`): a header
/// through a list of tables means its last entry, as in TOML.
fn find(table: &DeTable<'_>, path: &[&str], name: String) -> Option<(String, usize)> {
    let (first, rest) = path.split_first()?;
    let (key, value) = table.iter().find(|(k, _)| k.get_ref() == first)?;
    let name = joined(&name, first);
    if rest.is_empty() {
        return Some((name, key.span().start));
    }
    match value.get_ref() {
        DeValue::Table(t) => find(t, rest, name),
        DeValue::Array(entries) => {
            let last = entries.last()?;
            let DeValue::Table(t) = last.get_ref() else {
                return None;
            };
            find(t, rest, format!("{name}[{}]", entries.len()))
        }
        _ => None,
    }
}

/// The table holding [`PROBE`], and its name.
fn probe<'t, 'a>(table: &'t DeTable<'a>, name: String) -> Option<(&'t DeTable<'a>, String)> {
    if table.iter().any(|(k, _)| k.get_ref() == PROBE) {
        return Some((table, name));
    }
    table.iter().find_map(|(k, v)| {
        let name = joined(&name, k.get_ref());
        match v.get_ref() {
            DeValue::Table(t) => probe(t, name),
            DeValue::Array(entries) => entries.iter().enumerate().find_map(|(i, e)| match e.get_ref() {
                DeValue::Table(t) => probe(t, format!("{name}[{}]", i + 1)),
                _ => None,
            }),
            _ => None,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The second definition's offset, by the parser's span.
    fn at(text: &str) -> usize {
        let e = DeTable::parse(text).expect_err("a duplicate");
        assert_eq!(e.message(), "duplicate key");
        e.span().expect("a span").start
    }

    fn named(text: &str) -> Option<(String, usize)> {
        first_definition(text, at(text))
    }

    #[test]
    fn names_the_key_and_its_first_definition() {
        let text = "name = \"a\"\n[[links]]\nx = 1\n[[links]]\nx = 1\ny = 2\nx = 3\n";
        assert_eq!(
            named(text),
            Some(("links[2].x".into(), text.find("x = 1\ny").unwrap()))
        );
        let text = "[hub]\nr = 1\n[payload]\nm = 1\n[hub]\n";
        assert_eq!(named(text), Some(("hub".into(), 1)));
        let text = "[simulation]\nrayleigh.alpha = 0\nrayleigh.alpha = 1\n";
        assert_eq!(
            named(text),
            Some((
                "simulation.rayleigh.alpha".into(),
                text.find("alpha = 0").unwrap()
            ))
        );
        let text = "[study]\n[[study.parameters]]\npath = \"a\"\npath = \"b\"\n";
        assert_eq!(named(text), Some(("study.parameters[1].path".into(), 29)));
        let text = "a = 1\na = 2 # again\n";
        assert_eq!(named(text), Some(("a".into(), 0)));
    }

    #[test]
    fn leaves_what_it_does_not_read() {
        assert_eq!(named("[s]\nn = { beta = 1, beta = 2 }\n"), None);
        assert_eq!(named("\"a\" = 1\n\"a\" = 2\n"), None);
    }
}
