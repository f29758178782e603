//! The layering: the solver crate (`crates/solver`) depends on no viewer, network, async or
//! image crate, read from `Cargo.lock`; and in each crate the modules stand in a line: no
//! module imports, directly or through others, a module that imports it back. Read from the
//! source: every `crate::a::…` path outside comments is an edge from the file's top-level
//! module to `a`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

mod common;

/// Top-level module of a file under `src/` (`sph/grid.rs` → `sph`), `None` for the crate roots.
fn top_module(rel: &Path) -> Option<String> {
    let first = rel.components().next()?.as_os_str().to_str()?.to_string();
    let name = first.strip_suffix(".rs").unwrap_or(&first).to_string();
    (name != "lib" && name != "main").then_some(name)
}

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src is readable") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The text of a source file without its comments (line, doc and block comments); string
/// literals are kept, so a `//` inside one does not end the line's code.
fn code(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let (mut in_string, mut in_block) = (false, false);
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if in_block {
            if c == '*' && chars.peek() == Some(&'/') {
                chars.next();
                in_block = false;
            }
            continue;
        }
        if in_string {
            out.push(c);
            if c == '\\' {
                out.extend(chars.next());
            } else if c == '"' {
                in_string = false;
            }
            continue;
        }
        match (c, chars.peek()) {
            ('/', Some('/')) => {
                for d in chars.by_ref() {
                    if d == '\n' {
                        out.push('\n');
                        break;
                    }
                }
            }
            ('/', Some('*')) => {
                chars.next();
                in_block = true;
            }
            ('"', _) => {
                in_string = true;
                out.push(c);
            }
            _ => out.push(c),
        }
    }
    out
}

/// `crate::name` references in `code`.
fn crate_paths(code: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        let before = rest[..i].chars().last();
        rest = &rest[i + "crate::".len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        if let Some(group) = rest.strip_prefix('{') {
            // `crate::{a::X, b}`: the first name of each item at the group's own depth.
            let mut depth = 0;
            let mut item_start = true;
            for (k, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => item_start = true,
                    c if item_start && (c.is_ascii_alphanumeric() || c == '_') => {
                        out.insert(ident(&group[k..]));
                        item_start = false;
                    }
                    _ => {}
                }
            }
            continue;
        }
        let name = ident(rest);
        if !name.is_empty() {
            out.insert(name);
        }
    }
    out
}

fn ident(text: &str) -> String {
    text.chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect()
}

/// The import graph of the crate whose sources are under `src`.
fn module_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let src = src.to_path_buf();
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let modules: BTreeSet<String> = files
        .iter()
        .filter_map(|f| top_module(f.strip_prefix(&src).expect("under src")))
        .collect();
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in &files {
        let Some(from) = top_module(f.strip_prefix(&src).expect("under src")) else {
            continue;
        };
        let text = std::fs::read_to_string(f).expect("source is readable");
        let edges = graph.entry(from.clone()).or_default();
        for to in crate_paths(&code(&text)) {
            if to != from && modules.contains(&to) {
                edges.insert(to);
            }
        }
    }
    graph
}

/// A cycle through `start`, if one exists: the modules in order, `start` first and last.
fn cycle_from(graph: &BTreeMap<String, BTreeSet<String>>, start: &str) -> Option<Vec<String>> {
    fn walk(
        graph: &BTreeMap<String, BTreeSet<String>>,
        start: &str,
        at: &str,
        path: &mut Vec<String>,
        seen: &mut BTreeSet<String>,
    ) -> bool {
        for next in graph.get(at).into_iter().flatten() {
            if next == start {
                path.push(next.clone());
                return true;
            }
            if seen.insert(next.clone()) {
                path.push(next.clone());
                if walk(graph, start, next, path, seen) {
                    return true;
                }
                path.pop();
            }
        }
        false
    }
    let mut path = vec![start.to_string()];
    let mut seen = BTreeSet::new();
    walk(graph, start, start, &mut path, &mut seen).then_some(path)
}

/// The import circles of `graph`, one line each.
fn cycles(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<String> {
    graph
        .keys()
        .filter_map(|m| cycle_from(graph, m))
        .map(|c| c.join(" → "))
        .collect()
}

#[test]
fn no_module_of_the_solver_imports_one_that_imports_it_back() {
    let graph = module_graph(&common::repo("crates/solver/src"));
    for m in [
        "world", "pipeline", "sph", "mac", "coupling", "control", "scene", "run",
    ] {
        assert!(
            graph.contains_key(m),
            "module `{m}` was not read from crates/solver/src/: {:?}",
            graph.keys()
        );
    }
    let found = cycles(&graph);
    assert!(found.is_empty(), "import circles:\n{}", found.join("\n"));
}

#[test]
fn no_module_of_the_application_imports_one_that_imports_it_back() {
    let graph = module_graph(&common::repo("src"));
    for m in ["stream", "export", "panel", "study"] {
        assert!(
            graph.contains_key(m),
            "module `{m}` was not read from src/: {:?}",
            graph.keys()
        );
    }
    let found = cycles(&graph);
    assert!(found.is_empty(), "import circles:\n{}", found.join("\n"));
}

/// Each package of a `Cargo.lock` and the names of the packages it depends on.
fn lock_graph(text: &str) -> BTreeMap<String, BTreeSet<String>> {
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for block in text.split("[[package]]").skip(1) {
        let mut name = None;
        let mut deps = BTreeSet::new();
        let mut in_deps = false;
        for line in block.lines().map(str::trim) {
            if let Some(n) = line.strip_prefix("name = ") {
                name = Some(n.trim_matches('"').to_string());
            } else if line.starts_with("dependencies = [") {
                in_deps = !line.ends_with(']');
            } else if in_deps && line == "]" {
                in_deps = false;
            } else if in_deps {
                // `"name"` or `"name version"` (two versions of one crate in the lock).
                let dep = line.trim_end_matches(',').trim_matches('"');
                deps.insert(dep.split(' ').next().unwrap_or(dep).to_string());
            }
        }
        if let Some(n) = name {
            graph.entry(n).or_default().extend(deps);
        }
    }
    graph
}

/// Every package `root` depends on, directly or through others.
fn closure(graph: &BTreeMap<String, BTreeSet<String>>, root: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut todo = vec![root.to_string()];
    while let Some(p) = todo.pop() {
        for d in graph.get(&p).into_iter().flatten() {
            if seen.insert(d.clone()) {
                todo.push(d.clone());
            }
        }
    }
    seen
}

/// Crates the solver must not depend on: the viewer, HTTP, async runtimes, image codecs.
const NOT_IN_THE_SOLVER: [&str; 7] = [
    "rerun", "re_sdk", "hyper", "tokio", "png", "image", "reqwest",
];

#[test]
fn the_solver_depends_on_no_viewer_network_async_or_image_crate() {
    let lock = std::fs::read_to_string(common::repo("Cargo.lock")).expect("Cargo.lock");
    let graph = lock_graph(&lock);
    assert!(
        graph.get("macsph").is_some_and(|d| d.contains("rerun")),
        "the lock was not read: macsph should depend on rerun"
    );
    let deps = closure(&graph, "macsph-solver");
    assert!(
        deps.contains("rayon"),
        "the solver's dependencies were not read: {deps:?}"
    );
    let bad: Vec<&str> = NOT_IN_THE_SOLVER
        .into_iter()
        .filter(|c| deps.contains(*c))
        .collect();
    assert!(bad.is_empty(), "the solver's tree holds {bad:?}");
}

#[test]
fn the_reader_sees_a_circle_it_is_given() {
    let mut graph = BTreeMap::new();
    graph.insert("a".to_string(), BTreeSet::from(["b".to_string()]));
    graph.insert("b".to_string(), BTreeSet::from(["c".to_string()]));
    graph.insert("c".to_string(), BTreeSet::from(["a".to_string()]));
    assert_eq!(
        cycle_from(&graph, "a"),
        Some(
            vec!["a", "b", "c", "a"]
                .into_iter()
                .map(String::from)
                .collect()
        )
    );
    let paths = crate_paths(&code(
        "use crate::world::World; // crate::ignored\nlet x = crate::sph::f(); notcrate::y\n\
         use crate::{mac::{A, B}, run}; /* crate::hidden */ let u = \"http://x\"; crate::scene::f();",
    ));
    assert_eq!(
        paths,
        ["mac", "run", "scene", "sph", "world"]
            .into_iter()
            .map(String::from)
            .collect::<BTreeSet<_>>()
    );
}

#[test]
fn the_lock_reader_follows_dependencies_through_others() {
    let lock = "version = 4\n\n[[package]]\nname = \"a\"\nversion = \"1.0.0\"\ndependencies = [\n \
                \"b 0.2.0\",\n]\n\n[[package]]\nname = \"b\"\nversion = \"0.2.0\"\n\
                dependencies = [\n \"c\",\n]\n\n[[package]]\nname = \"c\"\nversion = \"3.0.0\"\n\n\
                [[package]]\nname = \"d\"\nversion = \"1.0.0\"\ndependencies = [\n \"a\",\n]\n";
    let graph = lock_graph(lock);
    assert_eq!(
        closure(&graph, "a"),
        BTreeSet::from(["b".to_string(), "c".to_string()])
    );
    assert!(closure(&graph, "c").is_empty());
}
