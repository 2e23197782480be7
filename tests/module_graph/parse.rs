//! Reads the module paths out of one Rust source file: a small lexer (comments, strings and
//! character literals dropped, lifetimes told apart), the `use` trees expanded, the paths
//! written in code that start at `crate`, `super`, `self` or a child module, the items the
//! file defines at its top level and the ones it re-exports.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// A module's path from its crate root (`[]` is `lib.rs`).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Default)]
pub struct ModPath(pub Vec<String>);

impl ModPath {
    pub fn parent(&self) -> Option<ModPath> {
        let (_, rest) = self.0.split_last()?;
        Some(ModPath(rest.to_vec()))
    }

    pub fn child(&self, name: &str) -> ModPath {
        let mut v = self.0.clone();
        v.push(name.to_owned());
        ModPath(v)
    }

    /// This module and every module above it.
    pub fn ancestors_and_self(&self) -> Vec<ModPath> {
        (0..=self.0.len())
            .map(|n| ModPath(self.0[..n].to_vec()))
            .collect()
    }

    /// The segments below `level`, if this module is `level` or inside it.
    pub fn strip_prefix(&self, level: &ModPath) -> Option<&[String]> {
        self.0.strip_prefix(level.0.as_slice())
    }
}

impl std::fmt::Display for ModPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0.join("::"))
    }
}

/// A path written in a file: the module it is written in (with inline modules) and its
/// segments, the first of them `crate`, `super`, `self` or a name.
#[derive(Debug, Clone)]
pub struct RawPath {
    pub scope: ModPath,
    pub segments: Vec<String>,
}

/// What one file says about its imports.
#[derive(Debug)]
pub struct SourceFile {
    /// Its path relative to the crate's `src/`, with `/`.
    pub file: String,
    pub module: ModPath,
    /// Every path it writes that may lead into its own crate.
    pub paths: Vec<RawPath>,
    /// Items it defines at its top level.
    pub defines: BTreeSet<String>,
    /// `pub use` at its top level: name → the path it re-exports.
    pub reexports: BTreeMap<String, RawPath>,
    /// `pub use path::*` at its top level.
    pub glob_reexports: Vec<RawPath>,
}

#[derive(Debug, Clone, PartialEq, Eq)]
enum Token {
    Ident(String),
    PathSep,
    Punct(char),
}

/// Tokens of `text` with comments, strings, characters, lifetimes and numbers left out.
fn lex(text: &str) -> Vec<Token> {
    let c: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        let ch = c[i];
        let next = c.get(i + 1).copied();
        if ch == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && next == Some('*') {
            let mut depth = 0usize;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if ch == '"' {
            i = skip_string(&c, i + 1);
        } else if (ch == 'r' || ch == 'b')
            && let Some(end) = raw_string_end(&c, i)
        {
            i = end;
        } else if ch == '\'' {
            // A character literal ('x', '\n', '\u{..}') or a lifetime ('a).
            if next == Some('\\') {
                i += 2;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
            } else if c.get(i + 2) == Some(&'\'') {
                i += 3;
            } else {
                i += 1;
                while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                    i += 1;
                }
            }
        } else if ch.is_alphabetic() || ch == '_' {
            let start = i;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            out.push(Token::Ident(c[start..i].iter().collect()));
        } else if ch.is_ascii_digit() {
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_' || c[i] == '.') {
                if c[i] == '.' && c.get(i + 1) == Some(&'.') {
                    break;
                }
                i += 1;
            }
        } else if ch == ':' && next == Some(':') {
            out.push(Token::PathSep);
            i += 2;
        } else {
            if !ch.is_whitespace() {
                out.push(Token::Punct(ch));
            }
            i += 1;
        }
    }
    out
}

/// The index after the closing quote of a string whose body starts at `i`.
fn skip_string(c: &[char], mut i: usize) -> usize {
    while i < c.len() {
        match c[i] {
            '\\' => i += 2,
            '"' => return i + 1,
            _ => i += 1,
        }
    }
    i
}

/// If a raw or byte string starts at `i` (`r"`, `r#"`, `b"`, `br#"`), the index after it.
fn raw_string_end(c: &[char], i: usize) -> Option<usize> {
    if i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_') {
        return None;
    }
    let mut j = i;
    if c.get(j) == Some(&'b') {
        j += 1;
        if c.get(j) == Some(&'"') {
            return Some(skip_string(c, j + 1));
        }
    }
    if c.get(j) != Some(&'r') {
        return None;
    }
    j += 1;
    let hashes = c[j..].iter().take_while(|&&h| h == '#').count();
    j += hashes;
    if c.get(j) != Some(&'"') {
        return None;
    }
    j += 1;
    while j < c.len() {
        if c[j] == '"'
            && c[j + 1..]
                .iter()
                .take(hashes)
                .filter(|&&h| h == '#')
                .count()
                == hashes
        {
            return Some(j + 1 + hashes);
        }
        j += 1;
    }
    Some(j)
}

/// The module of a file at `rel` (relative to the crate's `src/`).
fn module_of(rel: &Path) -> ModPath {
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap_or_default();
    match last.as_str() {
        "mod.rs" | "lib.rs" => {}
        name => parts.push(name.trim_end_matches(".rs").to_owned()),
    }
    ModPath(parts)
}

/// One leaf of an expanded `use` tree.
enum UseLeaf {
    /// `a::b` or `a::b as c` (the name it binds) or `a::{self}`.
    Name(Vec<String>, String),
    /// `a::*`.
    Glob(Vec<String>),
}

/// Parses the `use` tree starting at `tokens[*i]` into leaves, prefixed by `prefix`.
fn use_tree(tokens: &[Token], i: &mut usize, prefix: &[String], out: &mut Vec<UseLeaf>) {
    let mut path = prefix.to_vec();
    loop {
        match tokens.get(*i) {
            Some(Token::Ident(name)) if name == "self" && !path.is_empty() => {
                *i += 1;
                let bound =
                    alias(tokens, i).unwrap_or_else(|| path.last().cloned().unwrap_or_default());
                out.push(UseLeaf::Name(path, bound));
                return;
            }
            Some(Token::Ident(name)) => {
                path.push(name.clone());
                *i += 1;
                if tokens.get(*i) == Some(&Token::PathSep) {
                    *i += 1;
                    continue;
                }
                let bound = alias(tokens, i).unwrap_or_else(|| name.clone());
                out.push(UseLeaf::Name(path, bound));
                return;
            }
            Some(Token::Punct('*')) => {
                *i += 1;
                out.push(UseLeaf::Glob(path));
                return;
            }
            Some(Token::Punct('{')) => {
                *i += 1;
                loop {
                    match tokens.get(*i) {
                        Some(Token::Punct('}')) | None => {
                            *i += 1;
                            return;
                        }
                        Some(Token::Punct(',')) => *i += 1,
                        _ => use_tree(tokens, i, &path, out),
                    }
                }
            }
            Some(Token::PathSep) => {
                // `use ::std::…`: another crate.
                *i += 1;
                path.push("::".to_owned());
            }
            _ => return,
        }
    }
}

/// `as name` after a use leaf, if there is one.
fn alias(tokens: &[Token], i: &mut usize) -> Option<String> {
    if tokens.get(*i) == Some(&Token::Ident("as".to_owned()))
        && let Some(Token::Ident(name)) = tokens.get(*i + 1)
    {
        *i += 2;
        return Some(name.clone());
    }
    None
}

/// Whether the item keyword at `tokens[at]` is public (`pub`, `pub(crate)`, `pub(super)`).
fn is_public(tokens: &[Token], at: usize) -> bool {
    match at.checked_sub(1).map(|j| &tokens[j]) {
        Some(Token::Ident(p)) if p == "pub" => true,
        Some(Token::Punct(')')) => {
            let open = tokens[..at].iter().rposition(|t| *t == Token::Punct('('));
            open.and_then(|o| o.checked_sub(1))
                .is_some_and(|p| tokens[p] == Token::Ident("pub".to_owned()))
        }
        _ => false,
    }
}

const ITEM_KEYWORDS: &[&str] = &[
    "fn", "struct", "enum", "trait", "type", "static", "union", "mod",
];

pub fn parse_file(rel: &Path, text: &str) -> SourceFile {
    let module = module_of(rel);
    let tokens = lex(text);
    let mut file = SourceFile {
        file: rel.to_string_lossy().replace('\\', "/"),
        module: module.clone(),
        paths: Vec::new(),
        defines: BTreeSet::new(),
        reexports: BTreeMap::new(),
        glob_reexports: Vec::new(),
    };
    // Inline modules open at brace depth d: (name, d).
    let mut inline: Vec<(String, usize)> = Vec::new();
    let mut depth = 0usize;
    let scope_of = |inline: &[(String, usize)]| {
        let mut m = module.clone();
        for (name, _) in inline {
            m = m.child(name);
        }
        m
    };
    let mut i = 0;
    while i < tokens.len() {
        match &tokens[i] {
            Token::Punct('{') => depth += 1,
            Token::Punct('}') => {
                depth = depth.saturating_sub(1);
                if inline.last().is_some_and(|(_, d)| *d == depth) {
                    inline.pop();
                }
            }
            Token::Ident(kw) if kw == "use" => {
                let top = inline.is_empty() && depth == 0;
                let public = is_public(&tokens, i);
                let scope = scope_of(&inline);
                let mut j = i + 1;
                let mut leaves = Vec::new();
                use_tree(&tokens, &mut j, &[], &mut leaves);
                for leaf in leaves {
                    let (segments, bound) = match leaf {
                        UseLeaf::Name(s, b) => (s, Some(b)),
                        UseLeaf::Glob(s) => (s, None),
                    };
                    let raw = RawPath {
                        scope: scope.clone(),
                        segments,
                    };
                    if top && public {
                        match bound {
                            Some(b) => {
                                file.reexports.insert(b, raw.clone());
                            }
                            None => file.glob_reexports.push(raw.clone()),
                        }
                    }
                    file.paths.push(raw);
                }
                i = j;
                continue;
            }
            Token::Ident(kw) if ITEM_KEYWORDS.contains(&kw.as_str()) || kw == "const" => {
                if let Some(Token::Ident(name)) = tokens.get(i + 1) {
                    if kw == "mod" && tokens.get(i + 2) == Some(&Token::Punct('{')) {
                        inline.push((name.clone(), depth));
                    }
                    if inline.is_empty() && depth == 0 && name != "fn" {
                        file.defines.insert(name.clone());
                    }
                }
            }
            Token::Ident(kw) if kw == "macro_rules" => {
                if let (Some(Token::Punct('!')), Some(Token::Ident(name))) =
                    (tokens.get(i + 1), tokens.get(i + 2))
                    && inline.is_empty()
                    && depth == 0
                {
                    file.defines.insert(name.clone());
                }
            }
            Token::Ident(first)
                if tokens.get(i + 1) == Some(&Token::PathSep)
                    && !matches!(i.checked_sub(1).map(|j| &tokens[j]), Some(Token::PathSep)) =>
            {
                let mut segments = vec![first.clone()];
                let mut j = i + 1;
                while tokens.get(j) == Some(&Token::PathSep) {
                    match tokens.get(j + 1) {
                        Some(Token::Ident(s)) => {
                            segments.push(s.clone());
                            j += 2;
                        }
                        _ => break,
                    }
                }
                file.paths.push(RawPath {
                    scope: scope_of(&inline),
                    segments,
                });
                i = j;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    file
}

/// The file module a path leads to: the deepest module it names, and where that module only
/// re-exports the item, the module that defines it. `None` for a path into another crate.
pub fn resolve(modules: &BTreeMap<&ModPath, &SourceFile>, path: &RawPath) -> Option<ModPath> {
    resolve_at(modules, path, 0)
}

fn resolve_at(
    modules: &BTreeMap<&ModPath, &SourceFile>,
    path: &RawPath,
    hops: usize,
) -> Option<ModPath> {
    if hops > 16 {
        return None;
    }
    // The scope may be an inline module: start from the file that holds it.
    let mut scope = path.scope.clone();
    while !modules.contains_key(&scope) {
        scope = scope.parent()?;
    }
    let mut segments = path.segments.iter().peekable();
    let mut at = match segments.peek()?.as_str() {
        "crate" => {
            segments.next();
            ModPath::default()
        }
        "self" => {
            segments.next();
            path.scope.clone()
        }
        "super" => {
            let mut m = path.scope.clone();
            while segments.peek().is_some_and(|s| *s == "super") {
                segments.next();
                m = m.parent()?;
            }
            m
        }
        first if modules.contains_key(&path.scope.child(first)) => path.scope.clone(),
        first if modules.contains_key(&scope.child(first)) => scope.clone(),
        _ => return None,
    };
    while !modules.contains_key(&at) {
        at = at.parent()?;
    }
    while let Some(next) = segments.peek() {
        let child = at.child(next);
        if !modules.contains_key(&child) {
            break;
        }
        at = child;
        segments.next();
    }
    let Some(item) = segments.next() else {
        return Some(at);
    };
    let file = modules[&at];
    if file.defines.contains(item) {
        return Some(at);
    }
    if let Some(target) = file.reexports.get(item) {
        return resolve_at(modules, target, hops + 1).or(Some(at));
    }
    for glob in &file.glob_reexports {
        let Some(source) = resolve_at(modules, glob, hops + 1) else {
            continue;
        };
        let s = modules[&source];
        if s.defines.contains(item) || s.reexports.contains_key(item) {
            let through = RawPath {
                scope: source.clone(),
                segments: vec!["self".to_owned(), item.clone()],
            };
            return resolve_at(modules, &through, hops + 1).or(Some(source));
        }
    }
    Some(at)
}
