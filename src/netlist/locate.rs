//! Finds where things are in RON text, so that errors found after parsing (a width mismatch, an
//! unknown port) can name a line and column. serde keeps no positions, so this is a small
//! tokenizer of its own: strings, identifiers, brackets and comments are all it needs to know.

use crate::error::Pos;

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Ident(String),
    Str(String),
    Open(char),
    Close,
    Colon,
    Comma,
    Other,
}

/// One step of a path into a RON value: a struct's field or a list's element.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step<'a> {
    /// The value of field `name`.
    Field(&'a str),
    /// Element `index` (from 0) of a list.
    Index(usize),
}

/// A struct-like item with a `name: "…"` field: its name, kind and token range.
#[derive(Clone, Debug)]
struct Named {
    name: String,
    open: usize,
    close: usize,
    depth: usize,
}

/// Positions of named items and their fields in one RON text.
#[derive(Clone, Debug, Default)]
pub struct Locator {
    toks: Vec<(Tok, Pos, usize)>,
    named: Vec<Named>,
}

impl Locator {
    /// Tokenizes `text`; never fails (text serde rejects is located by serde itself).
    pub fn new(text: &str) -> Locator {
        let toks = tokenize(text);
        let mut named = Vec::new();
        let mut stack: Vec<usize> = Vec::new();
        for (i, (tok, _, depth)) in toks.iter().enumerate() {
            match tok {
                Tok::Open(_) => stack.push(i),
                Tok::Close => {
                    stack.pop();
                }
                Tok::Ident(id) if id == "name" => {
                    if let (Some(Tok::Colon), Some(Tok::Str(s)), Some(&open)) = (
                        toks.get(i + 1).map(|t| &t.0),
                        toks.get(i + 2).map(|t| &t.0),
                        stack.last(),
                    ) {
                        named.push(Named {
                            name: s.clone(),
                            open,
                            close: matching_close(&toks, open),
                            depth: *depth,
                        });
                    }
                }
                _ => {}
            }
        }
        Locator { toks, named }
    }

    /// Named items other than the file's outermost struct, in text order.
    fn items(&self, name: &str) -> impl Iterator<Item = &Named> {
        let name = name.to_string();
        self.named
            .iter()
            .filter(move |n| n.name == name && self.toks[n.open].2 > 0)
    }

    fn item(&self, name: &str) -> Option<&Named> {
        self.items(name).next()
    }

    /// Where the item called `name` starts (its kind, e.g. `Mul(`).
    pub fn item_pos(&self, name: &str) -> Option<Pos> {
        self.item_pos_nth(name, 0)
    }

    /// Where the `nth` item called `name` starts, counting from 0 (for names defined twice).
    pub fn item_pos_nth(&self, name: &str, nth: usize) -> Option<Pos> {
        let item = self.items(name).nth(nth)?;
        let start = if item.open > 0 && matches!(self.toks[item.open - 1].0, Tok::Ident(_)) {
            item.open - 1
        } else {
            item.open
        };
        Some(self.toks[start].1)
    }

    /// Where field `field` of the file's outermost struct has its value.
    pub fn root_field_pos(&self, field: &str) -> Option<Pos> {
        let root = self.named.iter().find(|n| self.toks[n.open].2 == 0)?;
        self.field_value_index(root, field).map(|i| self.toks[i].1)
    }

    /// Where field `field` of the item called `name` has its value.
    pub fn field_pos(&self, name: &str, field: &str) -> Option<Pos> {
        let item = self.item(name)?;
        self.field_value_index(item, field).map(|i| self.toks[i].1)
    }

    /// Where the `index`-th element of list field `field` of item `name` starts.
    pub fn element_pos(&self, name: &str, field: &str, index: usize) -> Option<Pos> {
        let item = self.item(name)?;
        let open = self.field_value_index(item, field)?;
        let depth = self.toks[open].2 + 1;
        let mut seen = 0;
        let mut at_start = true;
        for i in open + 1..self.toks.len() {
            let (tok, pos, d) = &self.toks[i];
            if *d < depth {
                break;
            }
            if *d == depth {
                match tok {
                    Tok::Comma => {
                        seen += 1;
                        at_start = true;
                        continue;
                    }
                    Tok::Close => break,
                    _ if at_start && seen == index => return Some(*pos),
                    _ => {}
                }
            }
            at_start = false;
        }
        None
    }

    /// Where map key `key` sits in map field `field` of item `name`; the first such key unless
    /// `nth` says which repetition.
    pub fn key_pos(&self, name: &str, field: &str, key: &str, nth: usize) -> Option<Pos> {
        let item = self.item(name)?;
        let open = self.field_value_index(item, field)?;
        let depth = self.toks[open].2 + 1;
        let close = matching_close(&self.toks, open);
        (open + 1..close)
            .filter(|&i| {
                self.toks[i].2 == depth
                    && self.toks[i].0 == Tok::Str(key.to_string())
                    && self.toks.get(i + 1).map(|t| &t.0) == Some(&Tok::Colon)
            })
            .nth(nth)
            .map(|i| self.toks[i].1)
    }

    /// The innermost named item whose text contains `pos`.
    pub fn enclosing(&self, pos: Pos) -> Option<&str> {
        self.named
            .iter()
            .filter(|n| {
                let start = self.toks[n.open].1;
                let end = self.toks.get(n.close).map_or(
                    Pos {
                        line: usize::MAX,
                        column: 0,
                    },
                    |t| t.1,
                );
                start <= pos && pos <= end
            })
            .max_by_key(|n| n.depth)
            .map(|n| n.name.as_str())
    }

    /// Where the value at `path` starts, from the file's outermost value down: a field of a
    /// struct, or an element of a list; a value written `Kind(…)` is found at its kind.
    pub fn path_pos(&self, path: &[Step]) -> Option<Pos> {
        let mut at = 0;
        self.toks.first()?;
        for step in path {
            let open = self.open_of(at)?;
            let depth = self.toks[open].2 + 1;
            let close = matching_close(&self.toks, open);
            at = match *step {
                Step::Field(field) => (open + 1..close)
                    .find(|&i| {
                        self.toks[i].2 == depth
                            && self.toks[i].0 == Tok::Ident(field.to_string())
                            && self.toks.get(i + 1).map(|t| &t.0) == Some(&Tok::Colon)
                    })
                    .map(|i| i + 2)
                    .filter(|&i| i < close)?,
                Step::Index(index) => {
                    let mut seen = 0;
                    let mut start = None;
                    let mut at_start = true;
                    for i in open + 1..close {
                        if self.toks[i].2 != depth {
                            at_start = false;
                            continue;
                        }
                        if self.toks[i].0 == Tok::Comma {
                            seen += 1;
                            at_start = true;
                            continue;
                        }
                        if at_start && seen == index {
                            start = Some(i);
                            break;
                        }
                        at_start = false;
                    }
                    start?
                }
            };
        }
        Some(self.toks[at].1)
    }

    /// The bracket a value starting at token `at` opens: `(` itself, or the one after a kind.
    fn open_of(&self, at: usize) -> Option<usize> {
        match (&self.toks.get(at)?.0, self.toks.get(at + 1).map(|t| &t.0)) {
            (Tok::Open(_), _) => Some(at),
            (Tok::Ident(_), Some(Tok::Open(_))) => Some(at + 1),
            _ => None,
        }
    }

    fn field_value_index(&self, item: &Named, field: &str) -> Option<usize> {
        let depth = self.toks[item.open].2 + 1;
        (item.open + 1..item.close)
            .find(|&i| {
                self.toks[i].2 == depth
                    && self.toks[i].0 == Tok::Ident(field.to_string())
                    && self.toks.get(i + 1).map(|t| &t.0) == Some(&Tok::Colon)
            })
            .map(|i| i + 2)
            .filter(|&i| i < self.toks.len())
    }
}

fn matching_close(toks: &[(Tok, Pos, usize)], open: usize) -> usize {
    let depth = toks[open].2;
    (open + 1..toks.len())
        .find(|&i| toks[i].0 == Tok::Close && toks[i].2 == depth)
        .unwrap_or(toks.len())
}

/// Tokens with their position and bracket depth (an opening bracket has the depth outside it,
/// and so does its closing bracket).
fn tokenize(text: &str) -> Vec<(Tok, Pos, usize)> {
    let chars: Vec<char> = text.chars().collect();
    let mut toks = Vec::new();
    let (mut i, mut line, mut col, mut depth) = (0usize, 1usize, 1usize, 0usize);
    let advance = |i: &mut usize, line: &mut usize, col: &mut usize, n: usize| {
        for _ in 0..n {
            if *i < chars.len() {
                if chars[*i] == '\n' {
                    *line += 1;
                    *col = 1;
                } else {
                    *col += 1;
                }
                *i += 1;
            }
        }
    };
    while i < chars.len() {
        let c = chars[i];
        let pos = Pos { line, column: col };
        if c.is_whitespace() {
            advance(&mut i, &mut line, &mut col, 1);
        } else if c == '/' && chars.get(i + 1) == Some(&'/') {
            while i < chars.len() && chars[i] != '\n' {
                advance(&mut i, &mut line, &mut col, 1);
            }
        } else if c == '/' && chars.get(i + 1) == Some(&'*') {
            let mut nest = 0usize;
            while i < chars.len() {
                if chars[i] == '/' && chars.get(i + 1) == Some(&'*') {
                    nest += 1;
                    advance(&mut i, &mut line, &mut col, 2);
                } else if chars[i] == '*' && chars.get(i + 1) == Some(&'/') {
                    nest -= 1;
                    advance(&mut i, &mut line, &mut col, 2);
                    if nest == 0 {
                        break;
                    }
                } else {
                    advance(&mut i, &mut line, &mut col, 1);
                }
            }
        } else if c == '"' {
            let mut s = String::new();
            advance(&mut i, &mut line, &mut col, 1);
            while i < chars.len() && chars[i] != '"' {
                if chars[i] == '\\' && i + 1 < chars.len() {
                    s.push(chars[i + 1]);
                    advance(&mut i, &mut line, &mut col, 2);
                } else {
                    s.push(chars[i]);
                    advance(&mut i, &mut line, &mut col, 1);
                }
            }
            advance(&mut i, &mut line, &mut col, 1);
            toks.push((Tok::Str(s), pos, depth));
        } else if c.is_alphabetic() || c == '_' {
            let mut s = String::new();
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                s.push(chars[i]);
                advance(&mut i, &mut line, &mut col, 1);
            }
            toks.push((Tok::Ident(s), pos, depth));
        } else {
            let tok = match c {
                '(' | '[' | '{' => Tok::Open(c),
                ')' | ']' | '}' => Tok::Close,
                ':' => Tok::Colon,
                ',' => Tok::Comma,
                _ => Tok::Other,
            };
            if tok == Tok::Close {
                depth = depth.saturating_sub(1);
            }
            let tok_depth = depth;
            if matches!(tok, Tok::Open(_)) {
                depth += 1;
            }
            // Numbers and other punctuation are one token per character; only their presence
            // matters for element counting.
            toks.push((tok, pos, tok_depth));
            advance(&mut i, &mut line, &mut col, 1);
        }
    }
    toks
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"Pipeline(
    name: "top", // a comment with "quotes"
    components: [
        Mul(name: "mul", a: "x", b: "rom"),
        Mux(name: "mux", sel: "s",
            inputs: ["a", "b", "c"]),
        /* Gone(name: "gone") */
        Instance(name: "i", inputs: {"x": "a", "x": "b"}),
    ],
)"#;

    fn p(line: usize, column: usize) -> Option<Pos> {
        Some(Pos { line, column })
    }

    #[test]
    fn finds_items_fields_and_elements() {
        let loc = Locator::new(TEXT);
        assert_eq!(loc.item_pos("mul"), p(4, 9));
        assert_eq!(loc.field_pos("mul", "b"), p(4, 37));
        assert_eq!(loc.element_pos("mux", "inputs", 0), p(6, 22));
        assert_eq!(loc.element_pos("mux", "inputs", 2), p(6, 32));
        assert_eq!(loc.element_pos("mux", "inputs", 3), None);
        assert_eq!(loc.item_pos("gone"), None);
        assert_eq!(loc.key_pos("i", "inputs", "x", 1), p(8, 48));
        assert_eq!(
            loc.enclosing(Pos {
                line: 4,
                column: 30
            }),
            Some("mul")
        );
        assert_eq!(loc.enclosing(Pos { line: 3, column: 5 }), Some("top"));
        assert_eq!(loc.item_pos("top"), None);
        assert_eq!(loc.root_field_pos("components"), p(3, 17));
        use Step::{Field, Index};
        assert_eq!(loc.path_pos(&[Field("components"), Index(1)]), p(5, 9));
        assert_eq!(
            loc.path_pos(&[Field("components"), Index(1), Field("inputs"), Index(2)]),
            p(6, 32)
        );
        assert_eq!(loc.path_pos(&[Field("components"), Index(9)]), None);
    }
}
