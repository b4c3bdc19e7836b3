//! The house rules a machine can check (docs/architecture.md): imports follow the layer
//! drawing, the files of `gpu/` import each other one way, no schedule imports another,
//! functions stay short, `main.rs` only dispatches, and no document names an issue.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every file under `dir` whose name ends with one of `endings`, sorted.
fn files(dir: &Path, endings: &[&str]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if endings.iter().any(|e| path.to_string_lossy().ends_with(e)) {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// Rust source without its comments, and with every string and character literal
/// emptied; line breaks stay where they were, so line numbers still hold.
fn code_only(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let next = chars.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            i += 2;
            while i < chars.len() && !(chars[i] == '*' && chars.get(i + 1) == Some(&'/')) {
                if chars[i] == '\n' {
                    out.push('\n');
                }
                i += 1;
            }
            i += 2;
        } else if c == 'r'
            && matches!(next, Some('"') | Some('#'))
            && !chars[..i]
                .last()
                .is_some_and(|p| p.is_alphanumeric() || *p == '_')
        {
            // A raw string: r"..." or r#"..."#.
            let mut j = i + 1;
            let mut hashes = 0;
            while chars.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if chars.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            j += 1;
            out.push_str("\"\"");
            loop {
                if j >= chars.len() {
                    break;
                }
                if chars[j] == '"' && (0..hashes).all(|h| chars.get(j + 1 + h) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                if chars[j] == '\n' {
                    out.push('\n');
                }
                j += 1;
            }
            i = j;
        } else if c == '"' {
            out.push_str("\"\"");
            i += 1;
            while i < chars.len() && chars[i] != '"' {
                if chars[i] == '\\' {
                    i += 1;
                }
                if chars.get(i) == Some(&'\n') {
                    out.push('\n');
                }
                i += 1;
            }
            i += 1;
        } else if c == '\'' {
            // A character literal ('x', '\n', '\u{..}'), or a lifetime ('a).
            let end = if next == Some('\\') {
                (i + 2..chars.len()).find(|&j| chars[j] == '\'')
            } else if chars.get(i + 2) == Some(&'\'') {
                Some(i + 2)
            } else {
                None
            };
            match end {
                Some(e) => {
                    out.push_str("' '");
                    i = e + 1;
                }
                None => {
                    out.push(c);
                    i += 1;
                }
            }
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

/// The code of a source file before its unit tests (`#[cfg(test)] mod tests`, at the
/// end of a file by this code's convention), which may use anything.
fn library_code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let code = code_only(&text);
    match code.find("#[cfg(test)]\nmod tests") {
        Some(at) => code[..at].to_owned(),
        None => code,
    }
}

/// Every identifier that follows `prefix` (such as `crate::`) in `code`.
fn names_after<'c>(code: &'c str, prefix: &str) -> Vec<&'c str> {
    code.match_indices(prefix)
        .filter(|(at, _)| {
            !code[..*at]
                .chars()
                .last()
                .is_some_and(|c| c.is_alphanumeric() || c == '_')
        })
        .map(|(at, _)| {
            let rest = &code[at + prefix.len()..];
            let end = rest
                .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                .unwrap_or(rest.len());
            &rest[..end]
        })
        .filter(|name| !name.is_empty())
        .collect()
}

/// The layers of a drawing in `doc` (the fenced block after the line that starts with
/// `marker`), top first: on each line, the names before the first gap of two spaces.
/// Indented lines continue the line above.
fn layers(doc: &str, marker: &str) -> Vec<Vec<String>> {
    let start = doc
        .find(marker)
        .unwrap_or_else(|| panic!("no {marker:?} in docs/architecture.md"));
    let block = &doc[start..];
    let open = block.find("```text\n").expect("a text block") + "```text\n".len();
    let close = block[open..].find("```").expect("the block's end") + open;
    block[open..close]
        .lines()
        .filter(|l| !l.starts_with(' ') && !l.trim().is_empty())
        .map(|l| {
            let names = l.split("  ").next().unwrap_or("");
            names
                .split_whitespace()
                .map(|n| n.trim_end_matches('/').to_owned())
                .collect()
        })
        .collect()
}

fn layer_of(layers: &[Vec<String>], name: &str) -> Option<usize> {
    layers.iter().position(|l| l.iter().any(|n| n == name))
}

/// The edges `from -> to` (with a file of each) that go against `layers`: to a module on
/// the same line or above.
fn against(
    layers: &[Vec<String>],
    edges: &BTreeMap<(String, String), PathBuf>,
    what: &str,
) -> Vec<String> {
    let mut wrong = Vec::new();
    for ((from, to), file) in edges {
        match (layer_of(layers, from), layer_of(layers, to)) {
            (Some(a), Some(b)) if a < b => {}
            (None, _) => wrong.push(format!("{what} `{from}` is not in the drawing")),
            (_, None) => wrong.push(format!("{what} `{to}` is not in the drawing")),
            _ => wrong.push(format!(
                "{} uses `{to}`, which is not below `{from}` in the drawing",
                file.display()
            )),
        }
    }
    wrong
}

fn architecture_doc() -> String {
    std::fs::read_to_string(root().join("docs/architecture.md")).unwrap()
}

/// The top-level module a source file belongs to: `cli` for the command line.
fn top_module(relative: &Path) -> Option<String> {
    let first = relative.components().next()?.as_os_str().to_string_lossy();
    match first.as_ref() {
        "lib.rs" => None,
        "main.rs" => Some("cli".into()),
        name => Some(name.trim_end_matches(".rs").to_owned()),
    }
}

#[test]
fn imports_follow_the_layer_drawing() {
    let doc = architecture_doc();
    let layers = layers(&doc, "<!-- layers");
    let src = root().join("src");
    let known: BTreeSet<String> = files(&src, &[".rs"])
        .iter()
        .filter_map(|p| top_module(p.strip_prefix(&src).unwrap()))
        .collect();
    let mut edges = BTreeMap::new();
    for path in files(&src, &[".rs"]) {
        let Some(from) = top_module(path.strip_prefix(&src).unwrap()) else {
            continue;
        };
        let code = library_code(&path);
        // The command line is its own crate: it uses the library as `paprsek::`.
        let prefix = if from == "cli" {
            "paprsek::"
        } else {
            "crate::"
        };
        for to in names_after(&code, prefix) {
            if to != from && known.contains(to) {
                edges.insert((from.clone(), to.to_owned()), path.clone());
            }
        }
    }
    let drawn: BTreeSet<&String> = layers.iter().flatten().collect();
    let mut wrong = against(&layers, &edges, "module");
    wrong.extend(
        known
            .iter()
            .filter(|m| !drawn.contains(m))
            .map(|m| format!("module `{m}` is not in the drawing")),
    );
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// A file's module path below `src/` (`gpu/schedule/mod.rs`: gpu, schedule).
fn module_path(relative: &Path) -> Vec<String> {
    let mut parts: Vec<String> = relative
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap();
    if last != "mod.rs" {
        parts.push(last.trim_end_matches(".rs").to_owned());
    }
    parts
}

/// The paths, below `src/`, that `code` of the module at `path` names with `crate::` and
/// `super::` (resolved), as far as their first three parts.
fn named_paths(code: &str, path: &[String]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for (at, _) in code.match_indices("crate::") {
        out.push(path_at(&code[at + "crate::".len()..], Vec::new()));
    }
    for (at, _) in code.match_indices("super::") {
        if code[..at].ends_with("super::") {
            continue; // counted from the first `super::` of a chain
        }
        let mut base = path.to_vec();
        let mut rest = &code[at..];
        while let Some(r) = rest.strip_prefix("super::") {
            base.pop();
            rest = r;
        }
        out.push(path_at(rest, base));
    }
    out
}

/// `base` extended by the `::`-separated identifiers at the start of `rest`.
fn path_at(rest: &str, mut base: Vec<String>) -> Vec<String> {
    let mut rest = rest;
    while base.len() < 3 {
        let end = rest
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        if end == 0 {
            break;
        }
        base.push(rest[..end].to_owned());
        match rest[end..].strip_prefix("::") {
            Some(r) => rest = r,
            None => break,
        }
    }
    base
}

#[test]
fn the_files_of_gpu_follow_their_drawing_and_no_schedule_imports_another() {
    let doc = architecture_doc();
    let layers = layers(&doc, "## Inside `gpu`");
    let src = root().join("src");
    let mut edges = BTreeMap::new();
    let mut wrong = Vec::new();
    for path in files(&src.join("gpu"), &[".rs"]) {
        let module = module_path(path.strip_prefix(&src).unwrap());
        // gpu/mod.rs only declares and re-exports.
        let Some(unit) = module.get(1).cloned() else {
            continue;
        };
        let code = library_code(&path);
        for named in named_paths(&code, &module) {
            if named.first().map(String::as_str) != Some("gpu") || named.len() < 2 {
                continue;
            }
            let to = &named[1];
            let is_unit = src.join("gpu").join(format!("{to}.rs")).exists()
                || src.join("gpu").join(to).is_dir();
            if is_unit && *to != unit {
                edges.insert((unit.clone(), to.clone()), path.clone());
            }
            // One schedule's folder names no other schedule.
            if unit == "schedules" && *to == "schedules" && module.len() > 2 {
                if let Some(other) = named.get(2) {
                    let is_schedule = src.join("gpu/schedules").join(other).is_dir();
                    if is_schedule && *other != module[2] {
                        wrong.push(format!("{} uses schedule `{other}`", path.display()));
                    }
                }
            }
        }
    }
    wrong.extend(against(&layers, &edges, "gpu file"));
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// Every function in `code` as (name, first line, lines).
fn functions(code: &str) -> Vec<(String, usize, usize)> {
    let lines: Vec<&str> = code.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let mut words = line.split_whitespace().peekable();
        while let Some(&w) = words.peek() {
            let modifier = w.starts_with("pub")
                || matches!(w, "const" | "unsafe" | "async" | "extern" | "\"\"");
            if !modifier {
                break;
            }
            words.next();
        }
        if words.next() != Some("fn") {
            continue;
        }
        let name: String = words
            .next()
            .unwrap_or("")
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let (mut depth, mut opened) = (0i64, false);
        for (j, l) in lines.iter().enumerate().skip(i) {
            for c in l.chars() {
                match c {
                    '{' => {
                        depth += 1;
                        opened = true;
                    }
                    '}' => depth -= 1,
                    ';' if !opened && depth == 0 => break,
                    _ => {}
                }
            }
            if opened && depth == 0 {
                out.push((name.clone(), i + 1, j - i + 1));
                break;
            }
            if !opened && l.trim_end().ends_with(';') {
                break;
            }
        }
    }
    out
}

#[test]
fn functions_are_short_and_main_only_dispatches() {
    let src = root().join("src");
    let mut long = Vec::new();
    for path in files(&src, &[".rs"]) {
        let code = code_only(&std::fs::read_to_string(&path).unwrap());
        for (name, line, length) in functions(&code) {
            if length > 80 {
                long.push((length, format!("{}:{line} {name}", path.display())));
            }
        }
    }
    long.sort();
    let listed = || {
        long.iter()
            .map(|(n, f)| format!("{n} lines: {f}"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert!(
        long.iter().all(|(n, _)| *n <= 120),
        "functions over 120 lines:\n{}",
        listed()
    );
    assert!(
        long.len() <= 5,
        "more than 5 functions over 80 lines:\n{}",
        listed()
    );
    let main = std::fs::read_to_string(src.join("main.rs")).unwrap();
    assert!(
        main.lines().count() <= 300,
        "src/main.rs has {} lines",
        main.lines().count()
    );
}

/// Whether `line` names an issue by its number ("issue 14", "issues 3 and 4", "issue #7")
/// or as the one being worked on ("this issue").
fn names_an_issue(line: &str) -> bool {
    let lower = line.to_lowercase();
    lower.contains("this issue")
        || lower.match_indices("issue").any(|(at, _)| {
            let rest = lower[at + "issue".len()..].trim_start_matches('s');
            let rest = rest.trim_start().trim_start_matches('#');
            rest.starts_with(|c: char| c.is_ascii_digit())
        })
}

#[test]
fn no_document_names_an_issue() {
    let root = root();
    let mut docs = vec![root.join("README.md")];
    docs.extend(files(&root.join("docs"), &[".md"]));
    docs.extend(files(&root.join("glsl"), &[".md", ".glsl", ".comp"]));
    let mut found = Vec::new();
    for path in docs {
        let text = std::fs::read_to_string(&path).unwrap();
        for (i, line) in text.lines().enumerate() {
            if names_an_issue(line) {
                found.push(format!("{}:{}: {line}", path.display(), i + 1));
            }
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn the_checks_see_what_they_look_for() {
    // The scanner keeps code and drops comments and literals.
    let code = code_only("let a = \"crate::gpu\"; // crate::trace\nuse crate::scene::X;\n");
    assert_eq!(names_after(&code, "crate::"), ["scene"]);
    let code = code_only("fn f() {\n    let s = \"}\";\n    x();\n}\nfn g();\n");
    assert_eq!(functions(&code), [("f".to_owned(), 1, 4)]);
    assert_eq!(
        named_paths(
            "super::super::layout::Binding",
            &["gpu".into(), "schedules".into(), "thesis".into()]
        ),
        [["gpu", "layout", "Binding"]]
    );
    assert!(names_an_issue("The BVH (issue 14)") && names_an_issue("issues #3"));
    assert!(names_an_issue("the last of this issue's builds"));
    assert!(!names_an_issue("an issue with numbers 2 and 3"));
    let drawing = "<!-- layers\n```text\ntop  what it is\n  more\nmid low\n```\n";
    assert_eq!(
        layers(drawing, "<!-- layers"),
        [vec!["top"], vec!["mid", "low"]]
    );
}
