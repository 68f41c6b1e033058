//! Tokenizer of the pbrt-v4 scene language.
//!
//! Works on bytes and hands out byte ranges: no allocation per token (numbers are parsed
//! from slices by the consumer; strings are decoded only when escapes are present).
//! Lines and columns are 1-based; columns count characters (UTF-8 code points).

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TokKind {
    /// `"..."`; the range excludes the quotes. `escaped`: contains backslash escapes.
    Str {
        escaped: bool,
    },
    LBracket,
    RBracket,
    /// Anything else up to whitespace, a quote or a bracket: directive names, numbers,
    /// `true` / `false`.
    Word,
}

#[derive(Clone, Copy, Debug)]
pub struct Token {
    pub kind: TokKind,
    /// Index of the source the token came from.
    pub src: u32,
    pub start: usize,
    pub end: usize,
    pub line: u32,
    pub col: u32,
}

/// Why the tokenizer stopped.
#[derive(Debug)]
pub struct LexError {
    pub line: u32,
    pub col: u32,
    pub message: String,
}

/// The scanning state of one source (a file or a string).
pub struct Lexer {
    pub src: u32,
    pos: usize,
    line: u32,
    col: u32,
}

impl Lexer {
    pub fn new(src: u32) -> Lexer {
        Lexer {
            src,
            pos: 0,
            line: 1,
            col: 1,
        }
    }

    /// The current line and column.
    pub fn position(&self) -> (u32, u32) {
        (self.line, self.col)
    }

    #[inline]
    fn bump(&mut self, b: u8) {
        self.pos += 1;
        if b == b'\n' {
            self.line += 1;
            self.col = 1;
        } else if b & 0xC0 != 0x80 {
            self.col += 1;
        }
    }

    /// The next token of `text`, `None` at the end.
    pub fn next(&mut self, text: &[u8]) -> Result<Option<Token>, LexError> {
        loop {
            let Some(&b) = text.get(self.pos) else {
                return Ok(None);
            };
            let (line, col) = (self.line, self.col);
            match b {
                b' ' | b'\t' | b'\r' | b'\n' | 0x0b | 0x0c => self.bump(b),
                b'#' => {
                    while let Some(&c) = text.get(self.pos) {
                        if c == b'\n' {
                            break;
                        }
                        self.bump(c);
                    }
                }
                b'[' | b']' => {
                    let start = self.pos;
                    self.bump(b);
                    let kind = if b == b'[' {
                        TokKind::LBracket
                    } else {
                        TokKind::RBracket
                    };
                    return Ok(Some(self.tok(kind, start, start + 1, line, col)));
                }
                b'"' => {
                    self.bump(b);
                    let start = self.pos;
                    let mut escaped = false;
                    loop {
                        let Some(&c) = text.get(self.pos) else {
                            return Err(LexError {
                                line,
                                col,
                                message: "unterminated string: end of file before the closing '\"'"
                                    .into(),
                            });
                        };
                        match c {
                            b'"' => {
                                let end = self.pos;
                                self.bump(c);
                                return Ok(Some(self.tok(
                                    TokKind::Str { escaped },
                                    start,
                                    end,
                                    line,
                                    col,
                                )));
                            }
                            b'\n' => {
                                return Err(LexError {
                                    line,
                                    col,
                                    message:
                                        "unterminated string: end of line before the closing '\"'"
                                            .into(),
                                })
                            }
                            b'\\' => {
                                escaped = true;
                                self.bump(c);
                                let (el, ec) = (self.line, self.col);
                                match text.get(self.pos) {
                                    None => {
                                        return Err(LexError {
                                            line,
                                            col,
                                            message: "unterminated string: end of file after '\\'"
                                                .into(),
                                        })
                                    }
                                    Some(&e) => {
                                        if unescape(e).is_none() {
                                            return Err(LexError {
                                                line: el,
                                                col: ec.saturating_sub(1).max(1),
                                                message: format!(
                                                    "unknown escape sequence '\\{}' in string",
                                                    (e as char).escape_default()
                                                ),
                                            });
                                        }
                                        self.bump(e);
                                    }
                                }
                            }
                            _ => self.bump(c),
                        }
                    }
                }
                _ => {
                    let start = self.pos;
                    while let Some(&c) = text.get(self.pos) {
                        if matches!(
                            c,
                            b' ' | b'\t' | b'\r' | b'\n' | 0x0b | 0x0c | b'"' | b'[' | b']' | b'#'
                        ) {
                            break;
                        }
                        self.bump(c);
                    }
                    return Ok(Some(self.tok(TokKind::Word, start, self.pos, line, col)));
                }
            }
        }
    }

    #[inline]
    fn tok(&self, kind: TokKind, start: usize, end: usize, line: u32, col: u32) -> Token {
        Token {
            kind,
            src: self.src,
            start,
            end,
            line,
            col,
        }
    }
}

/// The character an escape `\c` stands for (pbrt-v4's set).
pub fn unescape(c: u8) -> Option<u8> {
    Some(match c {
        b'b' => 8,
        b'f' => 12,
        b'n' => b'\n',
        b'r' => b'\r',
        b't' => b'\t',
        b'\\' => b'\\',
        b'\'' => b'\'',
        b'"' => b'"',
        _ => return None,
    })
}

/// Decodes the escapes of a string token's contents (validated by the lexer).
pub fn decode_string(raw: &[u8], escaped: bool) -> String {
    if !escaped {
        return String::from_utf8_lossy(raw).into_owned();
    }
    let mut out = Vec::with_capacity(raw.len());
    let mut i = 0;
    while i < raw.len() {
        if raw[i] == b'\\' && i + 1 < raw.len() {
            out.push(unescape(raw[i + 1]).unwrap_or(raw[i + 1]));
            i += 2;
        } else {
            out.push(raw[i]);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Parses a number token: decimal integers and floats with optional sign, fraction and
/// exponent (no `inf` / `nan`, like pbrt-v4).
#[inline]
pub fn parse_number(s: &[u8]) -> Option<f64> {
    if s.is_empty()
        || !s
            .iter()
            .all(|&c| c.is_ascii_digit() || matches!(c, b'+' | b'-' | b'.' | b'e' | b'E'))
        || !s.iter().any(|c| c.is_ascii_digit())
    {
        return None;
    }
    // Fast path for small plain integers.
    if s.len() <= 9 && s.iter().all(|c| c.is_ascii_digit()) {
        let mut v: u32 = 0;
        for &c in s {
            v = v * 10 + (c - b'0') as u32;
        }
        return Some(v as f64);
    }
    // The check above makes it ASCII.
    std::str::from_utf8(s).ok()?.parse::<f64>().ok()
}

/// Parses an integer token (optional sign, decimal digits) in i32 range.
#[inline]
pub fn parse_int(s: &[u8]) -> Option<i64> {
    let (neg, digits) = match s.first() {
        Some(b'-') => (true, &s[1..]),
        Some(b'+') => (false, &s[1..]),
        _ => (false, s),
    };
    if digits.is_empty() || digits.len() > 18 || !digits.iter().all(|c| c.is_ascii_digit()) {
        return None;
    }
    let mut v: i64 = 0;
    for &c in digits {
        v = v * 10 + (c - b'0') as i64;
    }
    Some(if neg { -v } else { v })
}
