//! Maps a field path (`eval.robots[2]`) back to a line and column in RON text.
//!
//! serde and ron report positions only for errors they find while parsing. Cross-field rules are
//! checked after parsing, on typed values that carry no spans, so this module re-reads the
//! (already well-formed) text and records where every field, element and map entry starts.
//! Enum variant names and one-element wrappers (`Some(x)`, newtype variants) are transparent,
//! exactly as they are to serde.

use std::fmt;

/// One step of a path into a config value.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Segment {
    /// A struct field or map key.
    Field(String),
    /// A list element.
    Index(usize),
}

/// A path into a config value, printed as `eval.robots[2]`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash)]
pub struct FieldPath(pub Vec<Segment>);

impl FieldPath {
    /// The path of the whole value.
    pub fn root() -> Self {
        Self(Vec::new())
    }

    /// Parses a dotted override key (`experts.ppo.iterations`) into a path of fields.
    pub fn from_dotted(key: &str) -> Self {
        Self(key.split('.').map(|s| Segment::Field(s.to_string())).collect())
    }

    /// This path, one segment deeper.
    pub fn join(&self, segment: Segment) -> Self {
        let mut next = self.clone();
        next.0.push(segment);
        next
    }

    /// Whether `prefix` is this path or one of its ancestors.
    pub fn starts_with(&self, prefix: &FieldPath) -> bool {
        self.0.len() >= prefix.0.len() && self.0[..prefix.0.len()] == prefix.0[..]
    }

    /// Whether this is the path of the whole value.
    pub fn is_root(&self) -> bool {
        self.0.is_empty()
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str("(top level)");
        }
        for (i, seg) in self.0.iter().enumerate() {
            match seg {
                Segment::Field(name) if i == 0 => write!(f, "{name}")?,
                Segment::Field(name) => write!(f, ".{name}")?,
                Segment::Index(index) => write!(f, "[{index}]")?,
            }
        }
        Ok(())
    }
}

/// A 1-based line and column (in characters).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Position {
    /// The line, from 1.
    pub line: usize,
    /// The column, from 1, in characters.
    pub column: usize,
}

impl fmt::Display for Position {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Token {
    Ident(String),
    Str(String),
    Literal,
    Open(char),
    Close(char),
    Colon,
    Comma,
}

struct Lexer<'a> {
    chars: std::iter::Peekable<std::str::Chars<'a>>,
    position: Position,
}

impl<'a> Lexer<'a> {
    fn new(text: &'a str) -> Self {
        Self { chars: text.chars().peekable(), position: Position { line: 1, column: 1 } }
    }

    fn bump(&mut self) -> Option<char> {
        let c = self.chars.next()?;
        if c == '\n' {
            self.position.line += 1;
            self.position.column = 1;
        } else {
            self.position.column += 1;
        }
        Some(c)
    }

    fn skip_trivia(&mut self) {
        loop {
            match self.chars.peek() {
                Some(c) if c.is_whitespace() => {
                    self.bump();
                }
                Some('/') => {
                    let mut ahead = self.chars.clone();
                    ahead.next();
                    match ahead.next() {
                        Some('/') => {
                            while let Some(c) = self.bump() {
                                if c == '\n' {
                                    break;
                                }
                            }
                        }
                        Some('*') => {
                            self.bump();
                            self.bump();
                            let mut depth = 1;
                            while depth > 0 {
                                match self.bump() {
                                    Some('*') if self.chars.peek() == Some(&'/') => {
                                        self.bump();
                                        depth -= 1;
                                    }
                                    Some('/') if self.chars.peek() == Some(&'*') => {
                                        self.bump();
                                        depth += 1;
                                    }
                                    Some(_) => {}
                                    None => return,
                                }
                            }
                        }
                        _ => return,
                    }
                }
                // `#![enable(...)]` attributes carry no values.
                Some('#') => {
                    let mut depth = 0;
                    while let Some(c) = self.bump() {
                        match c {
                            '[' => depth += 1,
                            ']' => {
                                depth -= 1;
                                if depth == 0 {
                                    break;
                                }
                            }
                            _ => {}
                        }
                    }
                }
                _ => return,
            }
        }
    }

    fn next_token(&mut self) -> Option<(Token, Position)> {
        self.skip_trivia();
        let start = self.position;
        let c = *self.chars.peek()?;
        let token = match c {
            '(' | '[' | '{' => {
                self.bump();
                Token::Open(c)
            }
            ')' | ']' | '}' => {
                self.bump();
                Token::Close(c)
            }
            ':' => {
                self.bump();
                Token::Colon
            }
            ',' => {
                self.bump();
                Token::Comma
            }
            '"' => Token::Str(self.quoted()),
            '\'' => {
                self.bump();
                while let Some(c) = self.bump() {
                    match c {
                        '\\' => {
                            self.bump();
                        }
                        '\'' => break,
                        _ => {}
                    }
                }
                Token::Literal
            }
            'r' if self.raw_string_ahead() => Token::Str(self.raw_string()),
            c if c.is_alphabetic() || c == '_' => {
                let mut ident = String::new();
                while let Some(&c) = self.chars.peek() {
                    if c.is_alphanumeric() || c == '_' || c == '#' {
                        ident.push(c);
                        self.bump();
                    } else {
                        break;
                    }
                }
                Token::Ident(ident.trim_start_matches("r#").to_string())
            }
            _ => {
                // Numbers and anything else up to the next delimiter.
                while let Some(&c) = self.chars.peek() {
                    if c.is_whitespace() || matches!(c, '(' | ')' | '[' | ']' | '{' | '}' | ':' | ',') {
                        break;
                    }
                    self.bump();
                }
                Token::Literal
            }
        };
        Some((token, start))
    }

    fn quoted(&mut self) -> String {
        self.bump();
        let mut out = String::new();
        while let Some(c) = self.bump() {
            match c {
                '\\' => {
                    if let Some(escaped) = self.bump() {
                        out.push(escaped);
                    }
                }
                '"' => break,
                c => out.push(c),
            }
        }
        out
    }

    fn raw_string_ahead(&self) -> bool {
        let mut ahead = self.chars.clone();
        ahead.next();
        loop {
            match ahead.next() {
                Some('#') => continue,
                Some('"') => return true,
                _ => return false,
            }
        }
    }

    fn raw_string(&mut self) -> String {
        self.bump();
        let mut hashes = 0;
        while self.chars.peek() == Some(&'#') {
            hashes += 1;
            self.bump();
        }
        self.bump();
        let mut out = String::new();
        while let Some(c) = self.bump() {
            if c == '"' {
                let mut seen = 0;
                while seen < hashes && self.chars.peek() == Some(&'#') {
                    self.bump();
                    seen += 1;
                }
                if seen == hashes {
                    break;
                }
                out.push('"');
                out.extend(std::iter::repeat_n('#', seen));
            } else {
                out.push(c);
            }
        }
        out
    }
}

#[derive(Debug, Clone)]
enum Node {
    Scalar,
    Fields(Vec<(String, Position, Located)>),
    Elements(Vec<Located>),
}

#[derive(Debug, Clone)]
struct Located {
    position: Position,
    node: Node,
}

struct Parser {
    tokens: Vec<(Token, Position)>,
    at: usize,
}

impl Parser {
    fn peek(&self, ahead: usize) -> Option<&Token> {
        self.tokens.get(self.at + ahead).map(|(t, _)| t)
    }

    fn next(&mut self) -> Option<(Token, Position)> {
        let item = self.tokens.get(self.at).cloned();
        self.at += 1;
        item
    }

    fn value(&mut self) -> Option<Located> {
        let (token, position) = self.next()?;
        let node = match token {
            Token::Ident(_) => {
                if self.peek(0) == Some(&Token::Open('(')) {
                    self.next();
                    self.group(')')?
                } else {
                    Node::Scalar
                }
            }
            Token::Open('(') => self.group(')')?,
            Token::Open('[') => self.group(']')?,
            Token::Open('{') => self.group('}')?,
            _ => Node::Scalar,
        };
        Some(Located { position, node })
    }

    /// Reads the inside of a bracket pair: `name: value` pairs (struct), `key: value` pairs (map),
    /// or a list of values (tuple or sequence).
    fn group(&mut self, close: char) -> Option<Node> {
        let mut fields = Vec::new();
        let mut elements = Vec::new();
        loop {
            match self.peek(0)? {
                Token::Close(c) if *c == close => {
                    self.next();
                    break;
                }
                Token::Comma => {
                    self.next();
                    continue;
                }
                _ => {}
            }
            let keyed = match (self.peek(0), self.peek(1)) {
                (Some(Token::Ident(_)), Some(Token::Colon)) => close == ')',
                _ => false,
            } || (close == '}');
            if keyed {
                let (key_token, key_position) = self.next()?;
                let key = match key_token {
                    Token::Ident(s) | Token::Str(s) => s,
                    _ => String::new(),
                };
                if self.peek(0) == Some(&Token::Colon) {
                    self.next();
                }
                let value = self.value()?;
                fields.push((key, key_position, value));
            } else {
                elements.push(self.value()?);
            }
        }
        Some(if !fields.is_empty() { Node::Fields(fields) } else { Node::Elements(elements) })
    }
}

/// Positions of every value in one RON document.
#[derive(Debug, Clone)]
pub struct SourceMap {
    root: Option<Located>,
}

impl SourceMap {
    /// The map of `text`'s values to their positions.
    pub fn new(text: &str) -> Self {
        let mut lexer = Lexer::new(text);
        let mut tokens = Vec::new();
        while let Some(token) = lexer.next_token() {
            tokens.push(token);
        }
        let mut parser = Parser { tokens, at: 0 };
        Self { root: parser.value() }
    }

    /// The position of the value at `path`, or of its nearest written ancestor when the value
    /// itself was not written (a defaulted field).
    pub fn locate(&self, path: &FieldPath) -> Option<Position> {
        let mut current = self.root.as_ref()?;
        let mut position = current.position;
        for segment in &path.0 {
            // One-element wrappers (`Some(x)`, newtype variants) are transparent.
            while let (Node::Elements(items), Segment::Field(_)) = (&current.node, segment) {
                if items.len() != 1 {
                    break;
                }
                current = &items[0];
            }
            let next = match (&current.node, segment) {
                (Node::Fields(fields), Segment::Field(name)) => {
                    fields.iter().find(|(key, _, _)| key == name).map(|(_, key_position, value)| (*key_position, value))
                }
                (Node::Elements(items), Segment::Index(i)) => items.get(*i).map(|value| (value.position, value)),
                _ => None,
            };
            match next {
                Some((found_position, value)) => {
                    position = found_position;
                    current = value;
                }
                None => return Some(position),
            }
        }
        Some(position)
    }
}

/// Finds the first occurrence of a quoted string literal, for errors about override keys.
pub fn find_string_literal(text: &str, literal: &str) -> Option<Position> {
    let mut lexer = Lexer::new(text);
    while let Some((token, position)) = lexer.next_token() {
        if token == Token::Str(literal.to_string()) {
            return Some(position);
        }
    }
    None
}

/// The first identifier of a document: the name of its top-level struct or enum variant.
pub fn top_level_name(text: &str) -> Option<String> {
    match Lexer::new(text).next_token()? {
        (Token::Ident(name), _) => Some(name),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(segments: &[Segment]) -> FieldPath {
        FieldPath(segments.to_vec())
    }

    fn field(name: &str) -> Segment {
        Segment::Field(name.to_string())
    }

    const TEXT: &str = r#"#![enable(unwrap_variant_newtypes)]
// a comment with ( brackets [
Experiment(
    description: "a (tricky) string",
    eval: (
        robots: ["go2", "a1",
            "jackal"],
        inner: Some((x: 1.0e-3)),
    ),
    map: {"a.b": 3, "c": [1, 2]},
    /* block /* nested */ comment */ last: Quadruped(trunk: (mass: -1.0)),
)
"#;

    #[test]
    fn locates_fields_elements_and_map_entries() {
        let map = SourceMap::new(TEXT);
        assert_eq!(map.locate(&path(&[field("description")])), Some(Position { line: 4, column: 5 }));
        assert_eq!(
            map.locate(&path(&[field("eval"), field("robots"), Segment::Index(2)])),
            Some(Position { line: 7, column: 13 })
        );
        assert_eq!(
            map.locate(&path(&[field("eval"), field("inner"), field("x")])),
            Some(Position { line: 8, column: 22 })
        );
        assert_eq!(map.locate(&path(&[field("map"), field("a.b")])), Some(Position { line: 10, column: 11 }));
        assert_eq!(
            map.locate(&path(&[field("last"), field("trunk"), field("mass")])),
            Some(Position { line: 11, column: 62 })
        );
    }

    #[test]
    fn missing_field_falls_back_to_the_nearest_written_ancestor() {
        let map = SourceMap::new(TEXT);
        assert_eq!(map.locate(&path(&[field("eval"), field("not_written")])), Some(Position { line: 5, column: 5 }));
    }

    #[test]
    fn finds_top_level_name_and_literals() {
        assert_eq!(top_level_name(TEXT).as_deref(), Some("Experiment"));
        assert_eq!(find_string_literal(TEXT, "jackal"), Some(Position { line: 7, column: 13 }));
        assert_eq!(find_string_literal(TEXT, "absent"), None);
    }

    #[test]
    fn paths_print_like_override_keys() {
        let p = path(&[field("eval"), field("robots"), Segment::Index(2)]);
        assert_eq!(p.to_string(), "eval.robots[2]");
        assert!(p.starts_with(&FieldPath::from_dotted("eval.robots")));
        assert!(!p.starts_with(&FieldPath::from_dotted("eval.suite")));
    }
}
