//! No import circles among the modules of `src/` (the core) and `actors/src/` (the runtime).
//!
//! Every source file's `use crate::…`, `use super::…`, `self::…` and child-module paths are
//! parsed into a graph of files (a path to an item re-exported by a `pub use` is followed to
//! the file that defines it, so a facade `mod.rs` is not a circle by itself). The graph is then
//! read at every level of the module tree: the units of a folder are its children, each with
//! its whole subtree, and they must not import each other in a circle (a strongly connected
//! component of more than one unit). That finds a circle among the files of one folder
//! (`recorder/active.rs` → `columns.rs` → `active.rs`) and one between two top-level modules
//! whatever files carry it (`commands.rs` ↔ `sweep/`).
//!
//! A folder's own file (`mod.rs`, `lib.rs`) is not a unit of its own level: it is the folder's
//! interface, which its children may use (the options and error types they share) while it
//! declares and re-exports them. At the level above, it belongs to its folder's unit like any
//! file inside.
//!
//! No circle is allowed: the last one, `scenario` ↔ `mission` (the scenario validated into the
//! mission's setup types while `mission::setup` built itself from a `Scenario`), went when the
//! file started validating straight into the `MissionSetup` (issue 29, step 1); the test
//! fails if it comes back.

#[path = "module_graph/parse.rs"]
mod parse;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use parse::{ModPath, SourceFile, parse_file};

/// One circle: the crate, the level (the parent module's path), its units (the names of the
/// level's children) and the file-level imports that make it.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Circle {
    krate: String,
    level: String,
    units: Vec<String>,
    imports: Vec<(String, String)>,
}

impl std::fmt::Display for Circle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let level = if self.level.is_empty() {
            "the crate root".to_owned()
        } else {
            format!("`{}`", self.level)
        };
        writeln!(
            f,
            "{}: at {level}: {}",
            self.krate,
            self.units.join(" <-> ")
        )?;
        for (from, to) in &self.imports {
            writeln!(f, "    {from} imports {to}")?;
        }
        Ok(())
    }
}

/// The `.rs` files under `dir`, as (path relative to `dir`, text), sorted by path.
fn read_tree(dir: &Path) -> Vec<(PathBuf, String)> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<(PathBuf, String)>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("reading {}: {e}", dir.display()))
            .map(|e| e.expect("a directory entry").path())
            .collect();
        entries.sort();
        for path in entries {
            if path.is_dir() {
                walk(root, &path, out);
            } else if path.extension().is_some_and(|x| x == "rs") {
                let text = std::fs::read_to_string(&path)
                    .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
                let rel = path.strip_prefix(root).expect("under root").to_path_buf();
                out.push((rel, text));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out
}

/// The circles of one crate, given its files as (path relative to its `src/`, text). A binary
/// root (`main.rs`) is its own crate and is left out.
fn circles(krate: &str, files: &[(PathBuf, String)]) -> Vec<Circle> {
    let parsed: Vec<SourceFile> = files
        .iter()
        .filter(|(p, _)| p != Path::new("main.rs"))
        .map(|(p, text)| parse_file(p, text))
        .collect();
    let modules: BTreeMap<&ModPath, &SourceFile> = parsed.iter().map(|f| (&f.module, f)).collect();
    // File-level imports, re-exports followed to the defining file.
    let mut edges: BTreeSet<(ModPath, ModPath)> = BTreeSet::new();
    for file in &parsed {
        for path in &file.paths {
            if let Some(target) = parse::resolve(&modules, path)
                && target != file.module
            {
                edges.insert((file.module.clone(), target));
            }
        }
    }
    // Every module that has children is a level.
    let levels: BTreeSet<ModPath> = modules
        .keys()
        .filter_map(|m| m.parent())
        .flat_map(|p| p.ancestors_and_self())
        .collect();
    let mut found = Vec::new();
    for level in &levels {
        let unit_of = |m: &ModPath| -> Option<String> {
            m.strip_prefix(level).and_then(|rest| rest.first()).cloned()
        };
        let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        let mut why: BTreeMap<(String, String), Vec<(String, String)>> = BTreeMap::new();
        for (from, to) in &edges {
            if let (Some(a), Some(b)) = (unit_of(from), unit_of(to))
                && a != b
            {
                graph.entry(a.clone()).or_default().insert(b.clone());
                graph.entry(b.clone()).or_default();
                why.entry((a, b))
                    .or_default()
                    .push((modules[from].file.clone(), modules[to].file.clone()));
            }
        }
        for component in strongly_connected(&graph) {
            if component.len() < 2 {
                continue;
            }
            let members: BTreeSet<&String> = component.iter().collect();
            let imports = why
                .iter()
                .filter(|((a, b), _)| members.contains(a) && members.contains(b))
                .flat_map(|(_, files)| files.iter().cloned())
                .collect();
            found.push(Circle {
                krate: krate.to_owned(),
                level: level.to_string(),
                units: component,
                imports,
            });
        }
    }
    found
}

/// Tarjan's strongly connected components of `graph`, each sorted, in a fixed order.
fn strongly_connected(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct State<'a> {
        graph: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on_stack: BTreeSet<&'a str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(s: &mut State<'a>, v: &'a str) {
        let i = s.index.len();
        s.index.insert(v, i);
        s.low.insert(v, i);
        s.stack.push(v);
        s.on_stack.insert(v);
        for w in &s.graph[v] {
            let w = w.as_str();
            if !s.index.contains_key(w) {
                visit(s, w);
                let lw = s.low[w];
                let lv = s.low.get_mut(v).expect("visited");
                *lv = (*lv).min(lw);
            } else if s.on_stack.contains(w) {
                let iw = s.index[w];
                let lv = s.low.get_mut(v).expect("visited");
                *lv = (*lv).min(iw);
            }
        }
        if s.low[v] == s.index[v] {
            let mut component = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on_stack.remove(w);
                component.push(w.to_owned());
                if w == v {
                    break;
                }
            }
            component.sort();
            s.out.push(component);
        }
    }
    let mut s = State {
        graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in graph.keys() {
        if !s.index.contains_key(v.as_str()) {
            visit(&mut s, v);
        }
    }
    s.out.sort();
    s.out
}

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_core_has_no_import_circle() {
    let found = circles("skyrelay", &read_tree(&workspace().join("src")));
    let text: String = found.iter().map(ToString::to_string).collect();
    assert!(found.is_empty(), "import circles in src/:\n{text}");
}

#[test]
fn the_actor_runtime_has_no_import_circle() {
    let found = circles(
        "skyrelay_actors",
        &read_tree(&workspace().join("actors/src")),
    );
    let text: String = found.iter().map(ToString::to_string).collect();
    assert!(found.is_empty(), "import circles in actors/src/:\n{text}");
}

fn tree(files: &[(&str, &str)]) -> Vec<(PathBuf, String)> {
    files
        .iter()
        .map(|(p, t)| (PathBuf::from(p), (*t).to_owned()))
        .collect()
}

#[test]
fn two_files_of_one_folder_that_import_each_other_are_a_circle() {
    let files = tree(&[
        ("lib.rs", "pub mod room;"),
        ("room/mod.rs", "mod a;\nmod b;\n"),
        ("room/a.rs", "use super::b::Thing;\npub struct Other;\n"),
        (
            "room/b.rs",
            "pub struct Thing;\nfn f() -> super::a::Other { todo!() }\n",
        ),
    ]);
    let found = circles("x", &files);
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].level, "room");
    assert_eq!(found[0].units, ["a", "b"]);
}

#[test]
fn a_child_may_use_its_folders_own_file() {
    let files = tree(&[
        ("lib.rs", "pub mod room;"),
        (
            "room/mod.rs",
            "mod a;\nuse a::Thing;\npub struct Options;\n",
        ),
        ("room/a.rs", "use super::Options;\npub struct Thing;\n"),
    ]);
    assert_eq!(circles("x", &files), []);
}

#[test]
fn an_item_imported_through_a_re_export_counts_where_it_is_defined() {
    // `a` takes `Thing` from the folder's file, which only re-exports it from `b`; `b` uses
    // `a`: a circle between `a` and `b`.
    let files = tree(&[
        ("lib.rs", "pub mod room;"),
        ("room/mod.rs", "mod a;\nmod b;\npub use b::Thing;\n"),
        ("room/a.rs", "use super::Thing;\npub struct Other;\n"),
        ("room/b.rs", "pub struct Thing;\nuse super::a::Other;\n"),
    ]);
    let found = circles("x", &files);
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].units, ["a", "b"]);
}

#[test]
fn two_top_level_modules_in_a_circle_are_found_whatever_files_carry_it() {
    let files = tree(&[
        ("lib.rs", "pub mod commands;\npub mod sweep;"),
        (
            "commands.rs",
            "pub fn load() {}\npub fn go() { crate::sweep::run::execute(); }\n",
        ),
        ("sweep/mod.rs", "pub mod run;\n"),
        (
            "sweep/run.rs",
            "// use crate::commands::nothing;\nconst S: &str = \"crate::commands::x\";\n\
             pub fn execute() { crate::commands::load(); }\n",
        ),
    ]);
    let found = circles("x", &files);
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].level, "");
    assert_eq!(found[0].units, ["commands", "sweep"]);
    assert_eq!(
        found[0].imports,
        [
            ("commands.rs".to_owned(), "sweep/run.rs".to_owned()),
            ("sweep/run.rs".to_owned(), "commands.rs".to_owned())
        ]
    );
}

#[test]
fn comments_strings_and_a_files_own_tests_are_not_imports() {
    let files = tree(&[
        ("lib.rs", "pub mod a;\npub mod b;"),
        (
            "a.rs",
            "//! See [`b`](crate::b::f).\n/* crate::b::f */\npub fn g() -> char { '\"' }\n\
             pub fn h<'x>(s: &'x str) -> &'x str { s }\n\
             #[cfg(test)]\nmod tests { use super::*; }\n",
        ),
        ("b.rs", "pub fn f() { crate::a::g(); }\n"),
    ]);
    assert_eq!(circles("x", &files), []);
}

/// Issue 29: no source file over 600 lines, no test file over 800 (a file under a `tests/`
/// folder, or one whose name starts with `tests`), in either crate, its tests and examples.
#[test]
fn no_source_file_is_over_600_lines_nor_a_test_file_over_800() {
    let mut over = Vec::new();
    let dirs = [
        "src",
        "actors/src",
        "tests",
        "actors/tests",
        "examples",
        "actors/examples",
        "benches",
    ];
    for dir in dirs {
        let root = workspace().join(dir);
        if !root.is_dir() {
            continue;
        }
        for (path, text) in read_tree(&root) {
            let named_tests = path
                .file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("tests"));
            let limit = if dir.ends_with("tests") || named_tests {
                800
            } else {
                600
            };
            let lines = text.lines().count();
            if lines > limit {
                over.push(format!(
                    "{dir}/{}: {lines} lines, at most {limit}",
                    path.display()
                ));
            }
        }
    }
    assert!(over.is_empty(), "files too long:\n{}", over.join("\n"));
}
