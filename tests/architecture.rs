//! The module graph: reads every `src/**/*.rs`, collects the top-level
//! modules each one names through `crate::…` (`firehair::…` in the binary,
//! `$crate::…` in macros; `use crate::{a, b::c}` groups too; comments and
//! string literals are skipped), and checks that the graph follows the
//! layers documented in `src/lib.rs` (the table is read from there): no
//! module names a module of its own or a higher layer, so there is no
//! cycle, and no stage sees `scene`. Inside each module, the files name
//! each other (`super::x`, `crate::m::x::…`) without a loop either.
//!
//! ```text
//! cargo test --release --test architecture
//! ```

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers of `src/lib.rs`'s table (`//! | N | modules | what |`),
/// lowest first: the backquoted module names of each row. A module may use
/// only modules of strictly lower layers.
fn layers() -> Vec<Vec<String>> {
    let lib = std::fs::read_to_string(src_dir().join("lib.rs")).expect("src/lib.rs");
    let mut out: Vec<Vec<String>> = Vec::new();
    for line in lib.lines() {
        let Some(row) = line.strip_prefix("//! | ") else {
            continue;
        };
        let mut cells = row.split(" | ");
        let (Some(n), Some(modules)) = (cells.next(), cells.next()) else {
            continue;
        };
        let Ok(n) = n.trim().parse::<usize>() else {
            continue;
        };
        assert_eq!(n, out.len(), "src/lib.rs: layer rows in order");
        let names = modules
            .split('`')
            .skip(1)
            .step_by(2)
            .map(str::to_string)
            .collect();
        out.push(names);
    }
    assert!(out.len() > 5, "src/lib.rs has its layer table: {out:?}");
    out
}

/// The pipeline stages: none of them may see the scene aggregator.
const STAGES: &[&str] = &["body", "hair", "control", "source", "pyro"];

/// Edges `from → to` with the files that make them.
type Graph = BTreeMap<(String, String), BTreeSet<String>>;

/// The source text with comments removed and string and character
/// literals emptied, so only code remains.
fn code_only(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    while i < b.len() {
        let rest = &b[i..];
        if rest.starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if rest.starts_with(b"/*") {
            let mut depth = 0;
            while i < b.len() {
                if b[i..].starts_with(b"/*") {
                    depth += 1;
                    i += 2;
                } else if b[i..].starts_with(b"*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if b[i] == b'r'
            && (i == 0 || !ident(b[i - 1]))
            && matches!(b.get(i + 1), Some(b'"' | b'#'))
        {
            // Raw string r"…" or r#"…"#.
            let mut j = i + 1;
            while j < b.len() && b[j] == b'#' {
                j += 1;
            }
            if b.get(j) != Some(&b'"') {
                out.push('r');
                i += 1;
                continue;
            }
            let hashes = j - i - 1;
            let close = format!("\"{}", "#".repeat(hashes)).into_bytes();
            j += 1;
            while j < b.len() && !b[j..].starts_with(&close) {
                j += 1;
            }
            out.push_str("\"\"");
            i = j + close.len();
        } else if b[i] == b'"' {
            let mut j = i + 1;
            while j < b.len() && b[j] != b'"' {
                j += if b[j] == b'\\' { 2 } else { 1 };
            }
            out.push_str("\"\"");
            i = j + 1;
        } else if b[i] == b'\'' {
            // A character literal ('x', '\n', '"'); a lifetime has no closing quote.
            if b.get(i + 1) == Some(&b'\\') {
                let mut j = i + 2;
                while j < b.len() && b[j] != b'\'' {
                    j += 1;
                }
                out.push_str("' '");
                i = j + 1;
            } else if b.get(i + 2) == Some(&b'\'') {
                out.push_str("' '");
                i += 3;
            } else {
                out.push('\'');
                i += 1;
            }
        } else {
            // Multi-byte characters are copied whole.
            let c = text[i..].chars().next().expect("in bounds");
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

/// The first names of the paths after each `crate::` (also `$crate::` and
/// `firehair::`): `crate::a::b` names `a`, `crate::{a::b, c}` names `a`, `c`.
fn crate_names(code: &str) -> Vec<String> {
    let b = code.as_bytes();
    let ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut names = Vec::new();
    for root in ["crate", "firehair"] {
        let mut from = 0;
        while let Some(k) = code[from..].find(root) {
            let at = from + k;
            from = at + root.len();
            if at > 0 && ident(b[at - 1]) || b.get(from).is_some_and(|&c| ident(c)) {
                continue;
            }
            let after = code[from..].trim_start();
            let Some(path) = after.strip_prefix("::") else {
                continue;
            };
            let path = path.trim_start();
            if let Some(group) = path.strip_prefix('{') {
                // The top-level items of the group, up to its closing brace.
                let (mut depth, mut item, mut end) = (0, String::new(), false);
                for c in group.chars() {
                    match c {
                        '{' => depth += 1,
                        '}' if depth == 0 => end = true,
                        '}' => depth -= 1,
                        ',' if depth == 0 => {
                            names.push(first_ident(&item));
                            item.clear();
                        }
                        _ if depth == 0 => item.push(c),
                        _ => {}
                    }
                    if end {
                        break;
                    }
                }
                names.push(first_ident(&item));
            } else {
                names.push(first_ident(path));
            }
        }
    }
    names.retain(|n| !n.is_empty());
    names
}

fn first_ident(s: &str) -> String {
    s.trim_start()
        .chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect()
}

/// The `#[macro_export]` macros of a file's code: exported at the crate
/// root, they belong to the module that defines them.
fn exported_macros(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(k) = rest.find("#[macro_export]") {
        rest = &rest[k + 15..];
        if let Some(body) = rest.trim_start().strip_prefix("macro_rules!") {
            out.push(first_ident(body));
        }
    }
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The top-level module a file belongs to (`None` for the crate root).
fn module_of(rel: &Path) -> Option<String> {
    let first = rel.components().next()?.as_os_str().to_string_lossy();
    let first = first.trim_end_matches(".rs");
    match first {
        "lib" => None,
        "main" => Some("cli".to_string()),
        m => Some(m.to_string()),
    }
}

/// The module graph of the tree under `src`.
fn graph(src: &Path) -> Graph {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let sources: Vec<(String, Option<String>, String)> = files
        .iter()
        .map(|p| {
            let rel = p.strip_prefix(src).expect("under src");
            let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{rel:?}: {e}"));
            (rel.display().to_string(), module_of(rel), code_only(&text))
        })
        .collect();
    let modules: BTreeSet<String> = sources.iter().filter_map(|s| s.1.clone()).collect();
    let mut owner = BTreeMap::new();
    for (_, module, code) in &sources {
        for m in exported_macros(code) {
            owner.insert(m, module.clone().unwrap_or_default());
        }
    }
    let mut edges = Graph::new();
    for (file, module, code) in &sources {
        let Some(from) = module else { continue };
        for name in crate_names(code) {
            let to = match owner.get(&name) {
                Some(m) => m.clone(),
                None if modules.contains(&name) => name,
                None => continue,
            };
            if to != *from && !to.is_empty() {
                edges
                    .entry((from.clone(), to))
                    .or_default()
                    .insert(file.clone());
            }
        }
    }
    edges
}

/// The module path of a file under `src` (`hair/rod.rs` → `[hair, rod]`,
/// `hair/mod.rs` → `[hair]`, `pipeline.rs` → `[pipeline]`).
fn module_path(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| {
            c.as_os_str()
                .to_string_lossy()
                .trim_end_matches(".rs")
                .to_string()
        })
        .collect();
    if parts.last().is_some_and(|p| p == "mod") {
        parts.pop();
    }
    parts
}

/// The file (relative to `src`) of the longest prefix of `path` that is a
/// module with a file of its own: `m/a/b.rs` or `m/a/b/mod.rs`, else
/// shorter. `None` if only the crate root matches.
fn file_of(src: &Path, path: &[String]) -> Option<String> {
    (1..=path.len()).rev().find_map(|n| {
        let base = path[..n].join("/");
        [format!("{base}.rs"), format!("{base}/mod.rs")]
            .into_iter()
            .find(|f| src.join(f).is_file())
    })
}

/// The identifier paths after each `root::` of `code` (`super`, `self` or
/// `crate`): `super::a::b::{c, d}` gives `[a, b, c]` and `[a, b, d]`.
fn paths_after(code: &str, root: &str) -> Vec<Vec<String>> {
    let b = code.as_bytes();
    let ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(k) = code[from..].find(root) {
        let at = from + k;
        from = at + root.len();
        if at > 0 && (ident(b[at - 1]) || b[at - 1] == b'$')
            || b.get(from).is_some_and(|&c| ident(c))
        {
            continue;
        }
        let mut rest = &code[from..];
        let mut path = Vec::new();
        // `super::super::` climbs: kept as segments for the caller.
        while let Some(r) = rest.trim_start().strip_prefix("::") {
            let r = r.trim_start();
            if let Some(group) = r.strip_prefix('{') {
                let end = group.find('}').unwrap_or(group.len());
                for item in group[..end].split(',') {
                    let mut p = path.clone();
                    p.push(first_ident(item));
                    out.push(p);
                }
                path.clear();
                break;
            }
            let id = first_ident(r);
            if id.is_empty() {
                break;
            }
            rest = &r[id.len()..];
            path.push(id);
        }
        if !path.is_empty() {
            out.push(path);
        }
    }
    out.retain(|p| p.iter().all(|s| !s.is_empty()));
    out
}

/// Edges between files inside one top-level module: `a.rs → b.rs` when `a`
/// names `b` by `super::…`, `self::…` or `crate::…`. A module's own root
/// file (`m/mod.rs`, `m.rs`: its public face, which names its children) is
/// neither end of an edge, and unit-test modules (from `#[cfg(test)]` on)
/// are left out.
fn file_graph(src: &Path) -> Graph {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let mut edges = Graph::new();
    for p in &files {
        let rel = p.strip_prefix(src).expect("under src");
        let name = rel.display().to_string();
        let here = module_path(rel);
        if here.len() < 2 {
            continue; // a module root or the crate root
        }
        let text = std::fs::read_to_string(p).expect("readable");
        let code = code_only(&text);
        let code = code.split("#[cfg(test)]").next().unwrap_or("");
        let mut targets: Vec<Vec<String>> = Vec::new();
        for path in paths_after(code, "super") {
            let mut base = here[..here.len() - 1].to_vec();
            let mut segs = path.as_slice();
            while segs.first().is_some_and(|s| s == "super") {
                base.pop();
                segs = &segs[1..];
            }
            base.extend(segs.iter().cloned());
            targets.push(base);
        }
        for path in paths_after(code, "crate") {
            targets.push(path);
        }
        for t in targets {
            let Some(to) = file_of(src, &t) else { continue };
            let to_module = module_path(Path::new(&to));
            if to != name && to_module.len() >= 2 && to_module[0] == here[0] {
                edges
                    .entry((name.clone(), to))
                    .or_default()
                    .insert(name.clone());
            }
        }
    }
    edges
}

fn layer_of(module: &str) -> Option<usize> {
    thread_local! {
        static LAYERS: Vec<Vec<String>> = layers();
    }
    LAYERS.with(|l| l.iter().position(|l| l.iter().any(|m| m == module)))
}

/// A cycle of the graph, if there is one, as its modules in order.
fn find_cycle(edges: &Graph) -> Option<Vec<String>> {
    let mut next: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for (a, b) in edges.keys() {
        next.entry(a).or_default().push(b);
    }
    fn visit<'a>(
        m: &'a str,
        next: &BTreeMap<&'a str, Vec<&'a str>>,
        path: &mut Vec<&'a str>,
        done: &mut BTreeSet<&'a str>,
    ) -> Option<Vec<String>> {
        if let Some(k) = path.iter().position(|p| *p == m) {
            let mut cycle: Vec<String> = path[k..].iter().map(|s| s.to_string()).collect();
            cycle.push(m.to_string());
            return Some(cycle);
        }
        if !done.insert(m) {
            return None;
        }
        path.push(m);
        for n in next.get(m).into_iter().flatten() {
            if let Some(c) = visit(n, next, path, done) {
                return Some(c);
            }
        }
        path.pop();
        None
    }
    let mut done = BTreeSet::new();
    for m in next.keys() {
        if let Some(c) = visit(m, &next, &mut Vec::new(), &mut done) {
            return Some(c);
        }
    }
    None
}

/// Everything wrong with a graph, one line per offending edge or module.
fn problems(edges: &Graph) -> Vec<String> {
    let mut out = Vec::new();
    let show = |(a, b): &(String, String)| {
        let files: Vec<_> = edges[&(a.clone(), b.clone())].iter().cloned().collect();
        format!("{a} -> {b} (in {})", files.join(", "))
    };
    if let Some(cycle) = find_cycle(edges) {
        out.push(format!("cycle: {}", cycle.join(" -> ")));
    }
    for (a, b) in edges.keys() {
        let edge = (a.clone(), b.clone());
        if STAGES.contains(&a.as_str()) && b == "scene" {
            out.push(format!("a stage uses the scene: {}", show(&edge)));
        }
        match (layer_of(a), layer_of(b)) {
            (Some(la), Some(lb)) if lb >= la => {
                out.push(format!(
                    "not downward (layer {la} -> {lb}): {}",
                    show(&edge)
                ));
            }
            (None, _) | (_, None) => {
                let m = if layer_of(a).is_none() { a } else { b };
                out.push(format!(
                    "module `{m}` is in no layer (add it to src/lib.rs's table): {}",
                    show(&edge)
                ));
            }
            _ => {}
        }
    }
    out
}

fn src_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

#[test]
fn the_module_graph_follows_the_layers() {
    let edges = graph(&src_dir());
    // Sanity: the extraction sees the edges everyone knows are there.
    for (a, b) in [("scene", "pyro"), ("pyro", "grid"), ("hair", "params")] {
        assert!(
            edges.contains_key(&(a.to_string(), b.to_string())),
            "{a} -> {b} not found"
        );
    }
    let p = problems(&edges);
    assert!(
        p.is_empty(),
        "the module graph breaks the layers:\n{}",
        p.join("\n")
    );
}

#[test]
fn no_loops_between_the_files_of_a_module() {
    let edges = file_graph(&src_dir());
    // Sanity: the extraction sees edges everyone knows are there.
    for (a, b) in [
        (
            "hair/kugelstadt2016_cosserat.rs",
            "hair/deul2018_direct_rod.rs",
        ),
        ("hair/deul2018_direct_rod.rs", "hair/rod.rs"),
        ("render/sheet.rs", "render/font.rs"),
        (
            "pyro/advection/selle2008_maccormack.rs",
            "pyro/advection/lanes.rs",
        ),
    ] {
        assert!(
            edges.contains_key(&(a.to_string(), b.to_string())),
            "{a} -> {b} not found"
        );
    }
    if let Some(cycle) = find_cycle(&edges) {
        panic!("a loop between files: {}", cycle.join(" -> "));
    }
}

#[test]
fn a_loop_between_two_files_of_a_module_is_found() {
    let dir = std::env::temp_dir().join(format!("fh-arch-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("m/inner")).unwrap();
    let write = |f: &str, text: &str| std::fs::write(dir.join(f), text).unwrap();
    write(
        "m/mod.rs",
        "pub mod a;\npub mod b;\npub mod inner;\nuse self::a::A;\n",
    );
    write("m/a.rs", "use super::b::B; // uses b\npub struct A;\n");
    write(
        "m/b.rs",
        "pub struct B;\nfn f() { crate::m::inner::c::C; }\n",
    );
    write("m/inner/mod.rs", "pub mod c;\n");
    write(
        "m/inner/c.rs",
        "use super::super::{a::A, b};\n#[cfg(test)]\nmod tests { use super::*; }\n",
    );
    let edges = file_graph(&dir);
    let keys: Vec<_> = edges.keys().cloned().collect();
    let want = |a: &str, b: &str| (a.to_string(), b.to_string());
    assert!(keys.contains(&want("m/a.rs", "m/b.rs")), "{keys:?}");
    assert!(keys.contains(&want("m/b.rs", "m/inner/c.rs")), "{keys:?}");
    assert!(keys.contains(&want("m/inner/c.rs", "m/a.rs")), "{keys:?}");
    let cycle = find_cycle(&edges).expect("a -> b -> c -> a");
    assert_eq!(cycle.len(), 4, "{cycle:?}");
    // Without c's use of a there is none.
    write("m/inner/c.rs", "pub struct C;\n");
    assert_eq!(find_cycle(&file_graph(&dir)), None);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_module_is_in_a_layer_and_in_the_lib_doc() {
    let lib = std::fs::read_to_string(src_dir().join("lib.rs")).expect("src/lib.rs");
    let mut files = Vec::new();
    rust_files(&src_dir(), &mut files);
    let modules: BTreeSet<String> = files
        .iter()
        .filter_map(|p| module_of(p.strip_prefix(src_dir()).expect("under src")))
        .collect();
    for m in &modules {
        let layer = layer_of(m).unwrap_or_else(|| panic!("module `{m}` is in no layer"));
        let row = lib
            .lines()
            .find(|l| l.starts_with(&format!("//! | {layer} |")))
            .unwrap_or_else(|| panic!("src/lib.rs has no row for layer {layer}"));
        assert!(
            row.contains(&format!("`{m}`")),
            "layer {layer} of src/lib.rs lacks `{m}`: {row}"
        );
    }
}

#[test]
fn extraction_reads_groups_macros_and_skips_comments_and_strings() {
    let code = code_only(
        "//! use crate::scene::Scene;\n\
         /* crate::io */ use crate::{\n    grid::Transform,\n    tools::{a, b},\n    parameters,\n};\n\
         let s = \"crate::render\"; let r = r#\"crate::usd\"#; let c = '\"';\n\
         fn f<'a>(x: &'a str) { $crate::params::check(); firehair::hair::X; }\n",
    );
    let names = crate_names(&code);
    assert_eq!(names, ["grid", "tools", "parameters", "params", "hair"]);
    let mut edges = Graph::new();
    for (a, b) in [("pyro", "scene"), ("scene", "pyro")] {
        edges
            .entry((a.into(), b.into()))
            .or_default()
            .insert(format!("{a}/x.rs"));
    }
    let p = problems(&edges).join("\n");
    assert!(p.contains("cycle: pyro -> scene -> pyro"), "{p}");
    assert!(
        p.contains("a stage uses the scene: pyro -> scene (in pyro/x.rs)"),
        "{p}"
    );
    assert!(p.contains("not downward (layer 5 -> 8)"), "{p}");
}
