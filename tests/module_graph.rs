//! No import circles between sibling modules (issue 8): among the files of
//! `src/gui/`, of `src/gui/model/` and `src/gui/panels/`, and between the
//! core's `sim` and `evaluate` (they used to import each other).
//! Each `crate::…` or `super::…` path in a file is an edge from its module to
//! the module it names; an edge between two modules is counted between the
//! children of their lowest common ancestor that contain them (a module
//! naming its own ancestor or descendant is a facade, not a circle).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

type ModPath = Vec<String>;

fn module_of(rel: &Path) -> ModPath {
    let mut parts: Vec<String> = rel
        .with_extension("")
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

fn collect(dir: &Path, root: &Path, out: &mut BTreeMap<ModPath, String>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            collect(&path, root, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            let rel = path.strip_prefix(root).unwrap();
            if rel == Path::new("main.rs") || rel.starts_with("cli") {
                continue; // the binary's own crate
            }
            out.insert(module_of(rel), std::fs::read_to_string(&path).unwrap());
        }
    }
}

/// Paths like `crate::a::b` or `super::super::x` in `text`.
fn paths(text: &str) -> Vec<Vec<String>> {
    let mut found = Vec::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let starts =
            |w: &str| bytes[i..].starts_with(w.as_bytes()) && (i == 0 || !is_ident(bytes[i - 1]));
        if starts("crate::") || starts("super::") {
            let mut end = i;
            while end < bytes.len() && (is_ident(bytes[end]) || bytes[end] == b':') {
                end += 1;
            }
            found.push(
                text[i..end]
                    .split("::")
                    .filter(|s| !s.is_empty())
                    .map(String::from)
                    .collect(),
            );
            i = end;
        } else {
            i += 1;
        }
    }
    found
}

fn is_ident(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

fn resolve(from: &ModPath, path: &[String]) -> ModPath {
    let mut base: ModPath = if path[0] == "crate" {
        Vec::new()
    } else {
        // `super` is the parent of the module (a file, or a directory's mod.rs).
        let mut b = from.clone();
        b.pop();
        b
    };
    for seg in &path[1..] {
        if seg == "super" {
            base.pop();
        } else {
            base.push(seg.clone());
        }
    }
    base
}

#[test]
fn sibling_modules_do_not_import_each_other_in_a_circle() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = BTreeMap::new();
    collect(&root, &root, &mut files);
    let modules: BTreeSet<ModPath> = files.keys().cloned().collect();
    // parent -> (child -> children it names)
    let mut graphs: BTreeMap<ModPath, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    for (from, text) in &files {
        for p in paths(text) {
            let mut target = resolve(from, &p);
            while !target.is_empty() && !modules.contains(&target) {
                target.pop();
            }
            let common = from.iter().zip(&target).take_while(|(a, b)| a == b).count();
            if common >= from.len() || common >= target.len() {
                continue; // an ancestor or a descendant
            }
            graphs
                .entry(from[..common].to_vec())
                .or_default()
                .entry(from[common].clone())
                .or_default()
                .insert(target[common].clone());
        }
    }
    let mut circles = Vec::new();
    for (parent, graph) in &graphs {
        let top = parent.is_empty();
        if !(top || parent[0] == "gui") {
            continue; // the core's own layering is not this test's subject
        }
        // At the top, only `sim` and `evaluate` with each other.
        let pair = |m: &str| !top || m == "sim" || m == "evaluate";
        for (a, targets) in graph.iter().filter(|(a, _)| pair(a)) {
            for b in targets.iter().filter(|b| pair(b)) {
                // A path b -> … -> a closes a circle.
                let mut seen = BTreeSet::new();
                let mut stack = vec![b.clone()];
                while let Some(n) = stack.pop() {
                    if n == *a {
                        circles.push(format!("{}: {a} -> {b} -> … -> {a}", parent.join("::")));
                        break;
                    }
                    if seen.insert(n.clone()) {
                        stack.extend(
                            graph
                                .get(&n)
                                .into_iter()
                                .flatten()
                                .filter(|m| pair(m))
                                .cloned(),
                        );
                    }
                }
            }
        }
    }
    assert!(
        circles.is_empty(),
        "import circles:\n{}",
        circles.join("\n")
    );
    // The graph was built at all (the test would pass vacuously otherwise).
    assert!(graphs
        .get(&vec!["gui".to_string()])
        .is_some_and(|g| g.contains_key("panels")));
}
