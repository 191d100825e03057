//! The text form of programs (grammar in `docs/dsl.md`): a small recursive
//! descent parser whose errors give the byte offset, and the printer
//! (`Display` on `Program`) whose output parses back to the same tree.

use thiserror::Error;

use crate::program::{Constraint, ConstraintKind, Direction, GapBand, Program, Reference};

#[derive(Debug, Error, PartialEq)]
#[error("program does not parse at byte {offset}: {message}")]
pub struct ParseError {
    pub offset: usize,
    pub message: String,
}

/// Deepest nesting accepted, so hostile input cannot overflow the stack.
const MAX_DEPTH: usize = 64;
/// Most constraints (leaves) in one program: far above what the model or
/// `fit` writes (tens), and each leaf is a pass over the grid.
pub const MAX_LEAVES: usize = 1024;

pub fn parse_program(text: &str) -> Result<Program, ParseError> {
    let mut p = Parser {
        text,
        pos: 0,
        leaves: 0,
    };
    let program = p.node(0)?;
    p.skip_ws();
    if p.pos != text.len() {
        return Err(p.error("unexpected text after the program"));
    }
    Ok(program)
}

struct Parser<'a> {
    text: &'a str,
    pos: usize,
    /// Leaves parsed so far.
    leaves: usize,
}

impl Parser<'_> {
    fn error(&self, message: impl Into<String>) -> ParseError {
        ParseError {
            offset: self.pos,
            message: message.into(),
        }
    }

    fn skip_ws(&mut self) {
        let rest = &self.text[self.pos..];
        self.pos += rest.len() - rest.trim_start().len();
    }

    fn word(&mut self) -> &str {
        self.skip_ws();
        let rest = &self.text[self.pos..];
        let n = rest
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        self.pos += n;
        &rest[..n]
    }

    fn expect(&mut self, c: char) -> Result<(), ParseError> {
        self.skip_ws();
        if self.text[self.pos..].starts_with(c) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.error(format!("expected '{c}'")))
        }
    }

    fn peek(&mut self, c: char) -> bool {
        self.skip_ws();
        self.text[self.pos..].starts_with(c)
    }

    fn node(&mut self, depth: usize) -> Result<Program, ParseError> {
        if depth > MAX_DEPTH {
            return Err(self.error(format!("nested deeper than {MAX_DEPTH}")));
        }
        self.skip_ws();
        let start = self.pos;
        let word = self.word().to_string();
        let kind = match word.as_str() {
            "and" | "or" => {
                self.expect('(')?;
                let a = self.node(depth + 1)?;
                self.expect(',')?;
                let b = self.node(depth + 1)?;
                self.expect(')')?;
                return Ok(if word == "and" {
                    Program::and(a, b)
                } else {
                    Program::or(a, b)
                });
            }
            "" => {
                let kinds: Vec<&str> = ConstraintKind::ALL.iter().map(|k| k.name()).collect();
                return Err(self.error(format!("expected a node (and, or, {})", kinds.join(", "))));
            }
            other => match ConstraintKind::from_name(other) {
                Some(kind) => kind,
                None => {
                    self.pos = start;
                    return Err(self.error(format!("unknown node '{other}'")));
                }
            },
        };
        self.leaves += 1;
        if self.leaves > MAX_LEAVES {
            self.pos = start;
            return Err(self.error(format!("more than {MAX_LEAVES} constraints")));
        }
        self.expect('(')?;
        let reference = self.reference()?;
        if kind.takes_band() {
            let band = self.band()?;
            self.expect(')')?;
            return Ok(Program::Leaf(Constraint::gap(reference, band)));
        }
        let direction = if kind.takes_side() {
            self.expect(',')?;
            let at = self.pos;
            let d = self.direction()?;
            if d == Direction::Null {
                self.pos = at;
                self.skip_ws();
                return Err(self.error(format!(
                    "{} needs a side (up, down, left, right)",
                    kind.name()
                )));
            }
            d
        } else {
            if self.peek(',') {
                self.expect(',')?;
                let at = self.pos;
                if self.direction()? != Direction::Null {
                    self.pos = at;
                    self.skip_ws();
                    return Err(self.error(format!("{} takes no side, only null", kind.name())));
                }
            }
            Direction::Null
        };
        self.expect(')')?;
        Ok(Program::Leaf(Constraint::new(kind, reference, direction)))
    }

    fn reference(&mut self) -> Result<Reference, ParseError> {
        self.skip_ws();
        let start = self.pos;
        let word = self.word().to_string();
        let (make, digits): (fn(usize) -> Reference, &str) =
            if let Some(d) = word.strip_prefix("wall") {
                (Reference::Wall, d)
            } else if let Some(d) = word.strip_prefix("obj") {
                (Reference::Object, d)
            } else {
                self.pos = start;
                return Err(self.error("expected a reference (wallN or objN)"));
            };
        if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
            self.pos = start;
            return Err(self.error(format!("bad reference '{word}'")));
        }
        let index = digits.parse::<usize>().map_err(|_| {
            let mut e = self.error(format!("reference index too large '{word}'"));
            e.offset = start;
            e
        })?;
        Ok(make(index))
    }

    /// `, lo, hi` of a `gap` leaf: metres with at most two decimals, `hi`
    /// above `lo` or `inf`.
    fn band(&mut self) -> Result<GapBand, ParseError> {
        self.expect(',')?;
        self.skip_ws();
        let at = self.pos;
        let Some(lo) = self.metres()? else {
            self.pos = at;
            return Err(self.error("gap: the lower bound cannot be inf"));
        };
        self.expect(',')?;
        self.skip_ws();
        let at = self.pos;
        let hi = self.metres()?;
        if hi.is_some_and(|h| h <= lo) {
            self.pos = at;
            return Err(self.error("gap: the upper bound must be above the lower"));
        }
        Ok(GapBand {
            lo_cm: lo,
            hi_cm: hi,
        })
    }

    /// A distance in whole centimetres from `[-]D[.D[D]]` metres, or `None`
    /// for `inf`.
    fn metres(&mut self) -> Result<Option<i16>, ParseError> {
        self.skip_ws();
        let rest = &self.text[self.pos..];
        let n = rest
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '-'))
            .unwrap_or(rest.len());
        let word = &rest[..n];
        if word == "inf" {
            self.pos += n;
            return Ok(None);
        }
        let (negative, unsigned) = match word.strip_prefix('-') {
            Some(u) => (true, u),
            None => (false, word),
        };
        let (whole, frac) = unsigned.split_once('.').unwrap_or((unsigned, ""));
        let digits = |s: &str| s.bytes().all(|b| b.is_ascii_digit());
        let cm = if !whole.is_empty()
            && whole.len() <= 3
            && frac.len() <= 2
            && digits(whole)
            && digits(frac)
        {
            let frac: i32 = format!("{frac:0<2}").parse().unwrap_or(0);
            (whole.parse::<i32>().ok()).map(|w| {
                if negative {
                    -(w * 100 + frac)
                } else {
                    w * 100 + frac
                }
            })
        } else {
            None
        };
        match cm.and_then(|cm| i16::try_from(cm).ok()) {
            Some(cm) => {
                self.pos += n;
                Ok(Some(cm))
            }
            None => Err(self.error(format!(
                "expected a distance in metres (-327.67 to 327.67, two decimals) or inf, got '{word}'"
            ))),
        }
    }

    fn direction(&mut self) -> Result<Direction, ParseError> {
        self.skip_ws();
        let start = self.pos;
        let word = self.word();
        let Some(d) = Direction::from_name(word) else {
            self.pos = start;
            let words: Vec<&str> = Direction::ALL.iter().map(|d| d.name()).collect();
            return Err(self.error(format!("expected a direction ({})", words.join(", "))));
        };
        Ok(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A balanced `and` tree of `2^depth` copies of `leaf`.
    fn balanced(depth: usize, leaf: &str) -> String {
        if depth == 0 {
            leaf.to_string()
        } else {
            let half = balanced(depth - 1, leaf);
            format!("and({half},{half})")
        }
    }

    #[test]
    fn a_program_of_too_many_constraints_is_refused() {
        let ok = parse_program(&balanced(10, "attach(wall0,up)")).unwrap();
        assert_eq!(ok.num_leaves(), MAX_LEAVES);
        let e = parse_program(&balanced(17, "attach(wall0,up)")).unwrap_err();
        assert!(e.message.contains("more than 1024"), "{e}");
    }

    #[test]
    fn print_parse_round_trip() {
        let texts = [
            "attach(wall0,up)",
            "and(attach(wall0,up),face(obj2))",
            "or(and(reachable_by_arm(obj1,left),align(wall3)),or(face(wall1),attach(obj0,down)))",
            "and(gap(wall2,0.80,1.25),align(wall2))",
            "gap(obj3,0.05,inf)",
            "and(gap(obj1,-0.35,0.00),face(obj1))",
            "gap(obj0,-1.05,-0.50)",
        ];
        for t in texts {
            let p = parse_program(t).unwrap();
            assert_eq!(p.to_string(), t);
            assert_eq!(parse_program(&p.to_string()).unwrap(), p);
        }
        let spaced = parse_program(" and( attach( wall0 , up ) , face( obj2 , null ) ) ").unwrap();
        assert_eq!(spaced.to_string(), "and(attach(wall0,up),face(obj2))");
    }

    #[test]
    fn errors_give_the_offset() {
        let e = parse_program("and(attach(wall0,up),").unwrap_err();
        assert_eq!(e.offset, 21);
        let e = parse_program("attach(wall0,sideways)").unwrap_err();
        assert_eq!(e.offset, 13);
        let e = parse_program("attach(wall0)").unwrap_err();
        assert_eq!(e.offset, 12);
        let e = parse_program("align(wall0,up)").unwrap_err();
        assert_eq!(e.offset, 12);
        let e = parse_program("hover(obj1)").unwrap_err();
        assert_eq!(e.offset, 0);
        let e = parse_program("face(chair1)").unwrap_err();
        assert_eq!(e.offset, 5);
        let e = parse_program("face(obj1) extra").unwrap_err();
        assert_eq!(e.offset, 11);
        assert!(parse_program("").is_err());
        let e = parse_program("gap(wall0,1.5,0.8)").unwrap_err();
        assert_eq!(e.offset, 14);
        let e = parse_program("gap(wall0,0.805,1)").unwrap_err();
        assert_eq!(e.offset, 10);
        let e = parse_program("gap(wall0,inf,1)").unwrap_err();
        assert!(e.message.contains("lower bound") && e.offset == 10, "{e}");
        let e = parse_program("gap(wall0,1,700)").unwrap_err();
        assert_eq!(e.offset, 12);
        let e = parse_program("gap(wall0,-400,2)").unwrap_err();
        assert_eq!(e.offset, 10);
        let e = parse_program("gap(wall0,--1,2)").unwrap_err();
        assert_eq!(e.offset, 10);
        let e = parse_program("gap(wall0,-0.1,-0.2)").unwrap_err();
        assert_eq!(e.offset, 15);
        assert!(parse_program("gap(wall0)").is_err());
        assert!(parse_program("gap(wall0,-inf,2)").is_err());
        assert_eq!(
            parse_program("gap(wall0,-1,-0.5)").unwrap().to_string(),
            "gap(wall0,-1.00,-0.50)"
        );
        assert_eq!(
            parse_program(" gap( wall1 , 1.5 , 2 ) ")
                .unwrap()
                .to_string(),
            "gap(wall1,1.50,2.00)"
        );
        let deep = "and(".repeat(100);
        assert!(parse_program(&deep).is_err());
    }
}
