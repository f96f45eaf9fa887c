//! The one error type of the core. The Python bindings map it to exception
//! classes (`InvalidInputError(ValueError)`, `SimulationDiverged(RuntimeError)`).
//!
//! An invalid argument is its name and a typed [`InvalidKind`]; the kind's
//! `Display` is the one place its message is worded, and the bindings hand
//! the same kind to Python as `.kind` (its [`InvalidKind::kind_name`]) and
//! `.facts` (its [`InvalidKind::facts`]).

use std::fmt;
use thiserror::Error;

/// Everything that can go wrong in the core, reported instead of panicking.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BomacError {
    /// An argument has the wrong shape or a value outside its domain:
    /// "{name}: {kind}".
    #[error("{name}: {kind}")]
    InvalidArgument { name: String, kind: InvalidKind },
    /// The integrated state became non-finite or left the divergence bound,
    /// or the plant reached a physical limit it stops at (surge, flame-out:
    /// then the message says "stopped", with the limit named first).
    #[error("simulation {} at t = {} s (step {step}): {reason}", verb(reason), short_time(*t))]
    Diverged { step: usize, t: f64, reason: String },
    /// The caller asked the run to stop (e.g. Ctrl-C), at this step.
    #[error("interrupted at t = {} s (step {step})", short_time(*t))]
    Interrupted { step: usize, t: f64 },
}

/// One end of an allowed interval ([`InvalidKind::OutOfRange`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// No limit on this side.
    Unbounded,
    /// The end itself is excluded: `(a` or `b)`, `> a`, `< b`.
    Open(f64),
    /// The end itself is allowed: `[a` or `b]`, `>= a`, `<= b`.
    Closed(f64),
}

impl Bound {
    fn value(self) -> Option<f64> {
        match self {
            Bound::Unbounded => None,
            Bound::Open(v) | Bound::Closed(v) => Some(v),
        }
    }
}

/// What is wrong with an invalid argument. Each variant's doc gives its
/// rendering (after "{name}: ") and its `kind_name`; its fields are its
/// facts, by the same names.
#[derive(Debug, Clone, PartialEq)]
pub enum InvalidKind {
    /// `shape`: "expected shape (r, c), got (r', c')", with " (note)" after
    /// the expected shape when there is a note.
    Shape {
        expected: (usize, usize),
        got: (usize, usize),
        note: Option<&'static str>,
    },
    /// `length`: "expected {expected} values, got {got}", or "expected
    /// {expected} values (one per {each}), got {got}".
    Length {
        expected: usize,
        got: usize,
        each: Option<&'static str>,
    },
    /// `columns`: "expected {expected} columns (one per {each}), got {got}".
    Columns {
        expected: usize,
        got: usize,
        each: &'static str,
    },
    /// `samples`: a flat buffer of samples of `width` values: "expected
    /// samples of {width} values, got {got} values", or, when the number of
    /// samples is fixed by the command r, "expected {samples} samples of
    /// {width} values (as many as r), got {got} values".
    Samples {
        width: usize,
        samples: Option<usize>,
        got: usize,
    },
    /// `too_few`: "needs at least {min} {what}, got {got}".
    TooFew {
        min: usize,
        got: usize,
        what: &'static str,
    },
    /// `not_finite`: "contains NaN or infinite values" (an array), or "must be
    /// finite, got {got}" (a scalar).
    NotFinite { got: Option<f64> },
    /// `nan`: "contains NaN" (where ±inf means "no limit").
    Nan,
    /// `not_positive`: "must be a finite number > 0, got {got}".
    NotPositive { got: f64 },
    /// `negative`: negative or not finite: "must be a finite number >= 0,
    /// got {got}".
    Negative { got: f64 },
    /// `out_of_range`: "[{what} ]must be in [a, b][ {unit}], got {got}" with
    /// `(`/`)` for an open end, or "must be > a" / ">= a" / "< b" / "<= b"
    /// when one side is unbounded. Facts: `min`, `max` (None when
    /// unbounded), `min_closed`, `max_closed`, `got`, `unit`, `what`.
    OutOfRange {
        low: Bound,
        high: Bound,
        got: f64,
        unit: Option<&'static str>,
        what: Option<&'static str>,
    },
    /// `order`: "{low.0} = {low.1} must be < {high.0} = {high.1}".
    Order {
        low: (&'static str, f64),
        high: (&'static str, f64),
    },
    /// `not_increasing`: "must be increasing".
    NotIncreasing,
    /// `choice`: "must be 'a', 'b' or 'c', got \"x\"".
    Choice {
        allowed: &'static [&'static str],
        got: String,
    },
    /// `type`: "must be {expected}, got {got}".
    Type { expected: String, got: String },
    /// `return_type`: a callback's return value: "must return {expected},
    /// got {got}".
    ReturnType { expected: String, got: String },
    /// `mismatch`: sizes that disagree with another object's: "has n = 2,
    /// m = 1 but {other} has n = 3, m = 1". Facts `ours` and `theirs` are
    /// dicts of the sizes.
    Mismatch {
        ours: Vec<(&'static str, usize)>,
        other: &'static str,
        theirs: Vec<(&'static str, usize)>,
    },
    /// `index`: an index into the plant's channels: "{what} {index} but
    /// the plant has {count}".
    Index {
        what: &'static str,
        index: usize,
        count: usize,
    },
    /// `singular`: "is singular", or "{what} is singular".
    Singular { what: Option<&'static str> },
    /// `rank`: "is not of full {side} rank".
    NotFullRank { side: &'static str },
    /// `too_large`: a recording too large to allocate: "recording {samples}
    /// samples needs {gib:.1} GiB, more than can be allocated: record every
    /// k-th step, or use bomac.sweep for indices only".
    TooLarge { samples: usize, gib: f64 },
    /// `cpu_unsupported`: "this CPU does not run the {build} build of the
    /// lane kernel".
    CpuUnsupported { build: String },
    /// `infeasible`: a well-formed input at which the model has no solution
    /// (the engine cannot run or be linearised there): "{what}", or
    /// "{what}: {why}" with the model's reason.
    Infeasible { what: String, why: Option<String> },
    /// `not_converged`: the trim's continuation stalled: "trim did not
    /// converge at {percent:.0} % of the way from the design point
    /// ({iterations} iterations, residual {residual:.3e}): {target} may be
    /// outside the engine's range".
    NotConverged {
        percent: f64,
        iterations: usize,
        residual: f64,
        target: String,
    },
    /// A part of the argument (a channel, a limiter, a case of a sweep):
    /// "{at}: {kind}". Its `kind_name` and facts are the inner kind's, with
    /// the path of parts, outermost first, as the fact `at`.
    At { at: String, kind: Box<InvalidKind> },
    /// `custom`: a fact stated once, in words, at the one site it applies
    /// to; each site says why it is one. Rendered as is.
    Custom(String),
}

/// A fact's value, for the bindings to convert (see [`InvalidKind::facts`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Fact {
    None,
    Bool(bool),
    Int(usize),
    Real(f64),
    Text(String),
    /// A tuple of ints (a shape).
    Ints(Vec<usize>),
    /// A tuple of strings (allowed values, a path of parts).
    Texts(Vec<String>),
    /// A dict of named sizes.
    Sizes(Vec<(&'static str, usize)>),
}

fn opt_text(s: Option<&str>) -> Fact {
    s.map_or(Fact::None, |s| Fact::Text(s.to_string()))
}

fn opt_real(v: Option<f64>) -> Fact {
    v.map_or(Fact::None, Fact::Real)
}

/// A computed bound for a message: 12 significant digits, so 0.3·14000
/// prints as 4200, not 4200.000000000001.
fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let rounded: f64 = format!("{v:.11e}").parse().unwrap_or(v);
    format!("{rounded}")
}

/// "n = 2, m = 1"
fn sizes(s: &[(&'static str, usize)]) -> String {
    let parts: Vec<String> = s.iter().map(|(k, v)| format!("{k} = {v}")).collect();
    parts.join(", ")
}

/// "'a'", "'a' or 'b'", "'a', 'b' or 'c'"
pub(crate) fn choices(allowed: &[&str]) -> String {
    let quoted: Vec<String> = allowed.iter().map(|a| format!("'{a}'")).collect();
    match quoted.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
    }
}

impl fmt::Display for InvalidKind {
    // long: one arm per kind, the one place a message is worded.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use InvalidKind as K;
        match self {
            K::Shape {
                expected,
                got,
                note,
            } => {
                write!(f, "expected shape ({}, {})", expected.0, expected.1)?;
                if let Some(note) = note {
                    write!(f, " ({note})")?;
                }
                write!(f, ", got ({}, {})", got.0, got.1)
            }
            K::Length {
                expected,
                got,
                each,
            } => match each {
                Some(each) => write!(f, "expected {expected} values (one per {each}), got {got}"),
                None => write!(f, "expected {expected} values, got {got}"),
            },
            K::Columns {
                expected,
                got,
                each,
            } => write!(f, "expected {expected} columns (one per {each}), got {got}"),
            K::Samples {
                width,
                samples,
                got,
            } => match samples {
                Some(s) => write!(
                    f,
                    "expected {s} samples of {width} values (as many as r), got {got} values"
                ),
                None => write!(f, "expected samples of {width} values, got {got} values"),
            },
            K::TooFew { min, got, what } => write!(f, "needs at least {min} {what}, got {got}"),
            K::NotFinite { got: None } => f.write_str("contains NaN or infinite values"),
            K::NotFinite { got: Some(v) } => write!(f, "must be finite, got {v}"),
            K::Nan => f.write_str("contains NaN"),
            K::NotPositive { got } => write!(f, "must be a finite number > 0, got {got}"),
            K::Negative { got } => write!(f, "must be a finite number >= 0, got {got}"),
            K::OutOfRange {
                low,
                high,
                got,
                unit,
                what,
            } => {
                if let Some(what) = what {
                    write!(f, "{what} ")?;
                }
                match (low, high) {
                    (Bound::Unbounded, Bound::Unbounded) => f.write_str("must be a number")?,
                    (lo, Bound::Unbounded) => {
                        let op = if matches!(lo, Bound::Closed(_)) {
                            ">="
                        } else {
                            ">"
                        };
                        write!(f, "must be {op} {}", num(lo.value().unwrap_or(f64::NAN)))?
                    }
                    (Bound::Unbounded, hi) => {
                        let op = if matches!(hi, Bound::Closed(_)) {
                            "<="
                        } else {
                            "<"
                        };
                        write!(f, "must be {op} {}", num(hi.value().unwrap_or(f64::NAN)))?
                    }
                    (lo, hi) => {
                        let l = if matches!(lo, Bound::Closed(_)) {
                            '['
                        } else {
                            '('
                        };
                        let r = if matches!(hi, Bound::Closed(_)) {
                            ']'
                        } else {
                            ')'
                        };
                        write!(
                            f,
                            "must be in {l}{}, {}{r}",
                            num(lo.value().unwrap_or(f64::NAN)),
                            num(hi.value().unwrap_or(f64::NAN))
                        )?
                    }
                }
                if let Some(unit) = unit {
                    write!(f, " {unit}")?;
                }
                write!(f, ", got {got}")
            }
            K::Order { low, high } => {
                write!(f, "{} = {} must be < {} = {}", low.0, low.1, high.0, high.1)
            }
            K::NotIncreasing => f.write_str("must be increasing"),
            K::Choice { allowed, got } => write!(f, "must be {}, got {got:?}", choices(allowed)),
            K::Type { expected, got } => write!(f, "must be {expected}, got {got}"),
            K::ReturnType { expected, got } => write!(f, "must return {expected}, got {got}"),
            K::Mismatch {
                ours,
                other,
                theirs,
            } => write!(f, "has {} but {other} has {}", sizes(ours), sizes(theirs)),
            K::Index { what, index, count } => {
                write!(f, "{what} {index} but the plant has {count}")
            }
            K::Singular { what: None } => f.write_str("is singular"),
            K::Singular { what: Some(what) } => write!(f, "{what} is singular"),
            K::NotFullRank { side } => write!(f, "is not of full {side} rank"),
            K::TooLarge { samples, gib } => write!(
                f,
                "recording {samples} samples needs {gib:.1} GiB, more than can be allocated: \
                 record every k-th step, or use bomac.sweep for indices only"
            ),
            K::CpuUnsupported { build } => {
                write!(
                    f,
                    "this CPU does not run the {build} build of the lane kernel"
                )
            }
            K::Infeasible { what, why: None } => f.write_str(what),
            K::Infeasible {
                what,
                why: Some(why),
            } => write!(f, "{what}: {why}"),
            K::NotConverged {
                percent,
                iterations,
                residual,
                target,
            } => write!(
                f,
                "trim did not converge at {percent:.0} % of the way from the design point \
                 ({iterations} iterations, residual {residual:.3e}): {target} may be outside \
                 the engine's range"
            ),
            K::At { at, kind } => write!(f, "{at}: {kind}"),
            K::Custom(text) => f.write_str(text),
        }
    }
}

impl InvalidKind {
    /// This kind about the part `at` of the argument (see [`InvalidKind::At`]).
    pub fn at(self, at: impl Into<String>) -> Self {
        InvalidKind::At {
            at: at.into(),
            kind: Box::new(self),
        }
    }

    /// A [`InvalidKind::Custom`] (the call site says why it is one).
    pub fn custom(text: impl Into<String>) -> Self {
        InvalidKind::Custom(text.into())
    }

    /// The kind under its parts, and the path of parts outermost first.
    pub fn leaf(&self) -> (&InvalidKind, Vec<&str>) {
        let mut kind = self;
        let mut path = Vec::new();
        while let InvalidKind::At { at, kind: inner } = kind {
            path.push(at.as_str());
            kind = inner;
        }
        (kind, path)
    }

    /// The short snake_case name of the kind (Python's `.kind`); an
    /// [`InvalidKind::At`] has its inner kind's.
    pub fn kind_name(&self) -> &'static str {
        use InvalidKind as K;
        match self.leaf().0 {
            K::Shape { .. } => "shape",
            K::Length { .. } => "length",
            K::Columns { .. } => "columns",
            K::Samples { .. } => "samples",
            K::TooFew { .. } => "too_few",
            K::NotFinite { .. } => "not_finite",
            K::Nan => "nan",
            K::NotPositive { .. } => "not_positive",
            K::Negative { .. } => "negative",
            K::OutOfRange { .. } => "out_of_range",
            K::Order { .. } => "order",
            K::NotIncreasing => "not_increasing",
            K::Choice { .. } => "choice",
            K::Type { .. } => "type",
            K::ReturnType { .. } => "return_type",
            K::Mismatch { .. } => "mismatch",
            K::Index { .. } => "index",
            K::Singular { .. } => "singular",
            K::NotFullRank { .. } => "rank",
            K::TooLarge { .. } => "too_large",
            K::CpuUnsupported { .. } => "cpu_unsupported",
            K::Infeasible { .. } => "infeasible",
            K::NotConverged { .. } => "not_converged",
            K::Custom(_) => "custom",
            K::At { .. } => unreachable!("leaf() unwraps every At"),
        }
    }

    /// The kind's fields by name (Python's `.facts`); under parts, the inner
    /// kind's plus `at`, the path of parts.
    // long: one arm per kind (the fields of each, by name).
    pub fn facts(&self) -> Vec<(&'static str, Fact)> {
        use Fact as F;
        use InvalidKind as K;
        let (leaf, path) = self.leaf();
        let mut out = match leaf {
            K::Shape {
                expected,
                got,
                note,
            } => vec![
                ("expected", F::Ints(vec![expected.0, expected.1])),
                ("got", F::Ints(vec![got.0, got.1])),
                ("note", opt_text(*note)),
            ],
            K::Length {
                expected,
                got,
                each,
            } => vec![
                ("expected", F::Int(*expected)),
                ("got", F::Int(*got)),
                ("each", opt_text(*each)),
            ],
            K::Columns {
                expected,
                got,
                each,
            } => vec![
                ("expected", F::Int(*expected)),
                ("got", F::Int(*got)),
                ("each", F::Text(each.to_string())),
            ],
            K::Samples {
                width,
                samples,
                got,
            } => vec![
                ("width", F::Int(*width)),
                ("samples", samples.map_or(F::None, F::Int)),
                ("got", F::Int(*got)),
            ],
            K::TooFew { min, got, what } => vec![
                ("min", F::Int(*min)),
                ("got", F::Int(*got)),
                ("what", F::Text(what.to_string())),
            ],
            K::NotFinite { got } => vec![("got", opt_real(*got))],
            K::Nan | K::NotIncreasing => vec![],
            K::NotPositive { got } | K::Negative { got } => vec![("got", F::Real(*got))],
            K::OutOfRange {
                low,
                high,
                got,
                unit,
                what,
            } => vec![
                ("min", opt_real(low.value())),
                ("max", opt_real(high.value())),
                ("min_closed", F::Bool(matches!(low, Bound::Closed(_)))),
                ("max_closed", F::Bool(matches!(high, Bound::Closed(_)))),
                ("got", F::Real(*got)),
                ("unit", opt_text(*unit)),
                ("what", opt_text(*what)),
            ],
            K::Order { low, high } => vec![
                ("low_name", F::Text(low.0.to_string())),
                ("low", F::Real(low.1)),
                ("high_name", F::Text(high.0.to_string())),
                ("high", F::Real(high.1)),
            ],
            K::Choice { allowed, got } => vec![
                (
                    "allowed",
                    F::Texts(allowed.iter().map(|a| a.to_string()).collect()),
                ),
                ("got", F::Text(got.clone())),
            ],
            K::Type { expected, got } | K::ReturnType { expected, got } => vec![
                ("expected", F::Text(expected.clone())),
                ("got", F::Text(got.clone())),
            ],
            K::Mismatch {
                ours,
                other,
                theirs,
            } => vec![
                ("ours", F::Sizes(ours.clone())),
                ("other", F::Text(other.to_string())),
                ("theirs", F::Sizes(theirs.clone())),
            ],
            K::Index { what, index, count } => vec![
                ("what", F::Text(what.to_string())),
                ("index", F::Int(*index)),
                ("count", F::Int(*count)),
            ],
            K::Singular { what } => vec![("what", opt_text(*what))],
            K::NotFullRank { side } => vec![("side", F::Text(side.to_string()))],
            K::TooLarge { samples, gib } => {
                vec![("samples", F::Int(*samples)), ("gib", F::Real(*gib))]
            }
            K::CpuUnsupported { build } => vec![("build", F::Text(build.clone()))],
            K::Infeasible { what, why } => vec![
                ("what", F::Text(what.clone())),
                ("why", opt_text(why.as_deref())),
            ],
            K::NotConverged {
                percent,
                iterations,
                residual,
                target,
            } => vec![
                ("percent", F::Real(*percent)),
                ("iterations", F::Int(*iterations)),
                ("residual", F::Real(*residual)),
                ("target", F::Text(target.clone())),
            ],
            K::Custom(_) => vec![],
            K::At { .. } => unreachable!("leaf() unwraps every At"),
        };
        if !path.is_empty() {
            out.push((
                "at",
                F::Texts(path.into_iter().map(str::to_string).collect()),
            ));
        }
        out
    }
}

/// Reasons a plant gives for a physical limit it stops at, not a divergence
/// (the engine's surge and flame-out messages begin with one of these).
pub const LIMIT_STOPS: [&str; 3] = ["fan surge:", "HPC surge:", "lean flame-out:"];

/// "stopped" for a physical limit, "diverged" otherwise.
fn verb(reason: &str) -> &'static str {
    if LIMIT_STOPS.iter().any(|p| reason.starts_with(p)) {
        "stopped"
    } else {
        "diverged"
    }
}

/// A time for a message: as is when short, in exponent form when huge (a
/// divergence at dt = 1e300 would otherwise print 300 digits).
pub(crate) fn short_time(t: f64) -> String {
    if t.abs() < 1e9 {
        // Nine decimals: a time on a step grid (k·dt) prints as the grid
        // point, not with the last bit of its rounding (20.336, not
        // 20.336000000000002).
        let s = format!("{t:.9}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{t:e}")
    }
}

impl BomacError {
    /// An [`BomacError::InvalidArgument`] naming `name`.
    pub fn invalid(name: &str, kind: InvalidKind) -> Self {
        BomacError::InvalidArgument {
            name: name.to_string(),
            kind,
        }
    }

    /// This error about a part of the argument `name`: an invalid argument
    /// `a` becomes `name` at `at`, then `a` ("cases: case 3: A: …"); other
    /// errors are returned as they are.
    pub fn within(self, name: &str, at: impl Into<String>) -> Self {
        match self {
            BomacError::InvalidArgument { name: inner, kind } => {
                BomacError::invalid(name, kind.at(inner).at(at))
            }
            other => other,
        }
    }

    /// The kind of an invalid argument (None for the other errors).
    pub fn invalid_kind(&self) -> Option<&InvalidKind> {
        match self {
            BomacError::InvalidArgument { kind, .. } => Some(kind),
            _ => None,
        }
    }
}

pub type Result<T> = std::result::Result<T, BomacError>;

#[cfg(test)]
mod tests {
    use super::*;

    fn says(kind: InvalidKind) -> String {
        BomacError::invalid("x", kind).to_string()
    }

    #[test]
    // long: a table, one case per kind.
    fn each_kind_renders_as_documented() {
        use InvalidKind as K;
        let cases: Vec<(K, &str, &str)> = vec![
            (
                K::Shape {
                    expected: (2, 3),
                    got: (3, 2),
                    note: None,
                },
                "shape",
                "x: expected shape (2, 3), got (3, 2)",
            ),
            (
                K::Shape {
                    expected: (5, 1),
                    got: (4, 1),
                    note: Some("as many samples as r"),
                },
                "shape",
                "x: expected shape (5, 1) (as many samples as r), got (4, 1)",
            ),
            (
                K::Length {
                    expected: 2,
                    got: 3,
                    each: None,
                },
                "length",
                "x: expected 2 values, got 3",
            ),
            (
                K::Length {
                    expected: 2,
                    got: 1,
                    each: Some("tracked output"),
                },
                "length",
                "x: expected 2 values (one per tracked output), got 1",
            ),
            (
                K::Columns {
                    expected: 2,
                    got: 1,
                    each: "command",
                },
                "columns",
                "x: expected 2 columns (one per command), got 1",
            ),
            (
                K::Samples {
                    width: 2,
                    samples: None,
                    got: 5,
                },
                "samples",
                "x: expected samples of 2 values, got 5 values",
            ),
            (
                K::Samples {
                    width: 2,
                    samples: Some(3),
                    got: 4,
                },
                "samples",
                "x: expected 3 samples of 2 values (as many as r), got 4 values",
            ),
            (
                K::TooFew {
                    min: 2,
                    got: 1,
                    what: "samples (one step)",
                },
                "too_few",
                "x: needs at least 2 samples (one step), got 1",
            ),
            (
                K::NotFinite { got: None },
                "not_finite",
                "x: contains NaN or infinite values",
            ),
            (
                K::NotFinite {
                    got: Some(f64::INFINITY),
                },
                "not_finite",
                "x: must be finite, got inf",
            ),
            (K::Nan, "nan", "x: contains NaN"),
            (
                K::NotPositive { got: -1.5 },
                "not_positive",
                "x: must be a finite number > 0, got -1.5",
            ),
            (
                K::Negative { got: f64::NAN },
                "negative",
                "x: must be a finite number >= 0, got NaN",
            ),
            (
                K::OutOfRange {
                    low: Bound::Closed(1.0),
                    high: Bound::Closed(64.0),
                    got: 0.0,
                    unit: None,
                    what: None,
                },
                "out_of_range",
                "x: must be in [1, 64], got 0",
            ),
            (
                K::OutOfRange {
                    low: Bound::Open(0.3 * 14000.0),
                    high: Bound::Open(1.3 * 14000.0),
                    got: 100.0,
                    unit: Some("rpm"),
                    what: Some("fan speed"),
                },
                "out_of_range",
                "x: fan speed must be in (4200, 18200) rpm, got 100",
            ),
            (
                K::OutOfRange {
                    low: Bound::Open(1.0),
                    high: Bound::Unbounded,
                    got: 0.5,
                    unit: None,
                    what: None,
                },
                "out_of_range",
                "x: must be > 1, got 0.5",
            ),
            (
                K::OutOfRange {
                    low: Bound::Closed(1.0),
                    high: Bound::Unbounded,
                    got: 0.0,
                    unit: None,
                    what: None,
                },
                "out_of_range",
                "x: must be >= 1, got 0",
            ),
            (
                K::OutOfRange {
                    low: Bound::Unbounded,
                    high: Bound::Open(1.0),
                    got: 1.0,
                    unit: None,
                    what: None,
                },
                "out_of_range",
                "x: must be < 1, got 1",
            ),
            (
                K::OutOfRange {
                    low: Bound::Unbounded,
                    high: Bound::Closed(1.0),
                    got: 2.0,
                    unit: Some("m"),
                    what: None,
                },
                "out_of_range",
                "x: must be <= 1 m, got 2",
            ),
            (
                K::Order {
                    low: ("u_min", 1.0),
                    high: ("u_max", 0.5),
                },
                "order",
                "x: u_min = 1 must be < u_max = 0.5",
            ),
            (K::NotIncreasing, "not_increasing", "x: must be increasing"),
            (
                K::Choice {
                    allowed: &["linear", "zero"],
                    got: "cubic".into(),
                },
                "choice",
                "x: must be 'linear' or 'zero', got \"cubic\"",
            ),
            (
                K::Choice {
                    allowed: &["a", "b", "c"],
                    got: "d".into(),
                },
                "choice",
                "x: must be 'a', 'b' or 'c', got \"d\"",
            ),
            (
                K::Type {
                    expected: "a 1-D sequence of real numbers".into(),
                    got: "str".into(),
                },
                "type",
                "x: must be a 1-D sequence of real numbers, got str",
            ),
            (
                K::ReturnType {
                    expected: "2 real numbers".into(),
                    got: "None".into(),
                },
                "return_type",
                "x: must return 2 real numbers, got None",
            ),
            (
                K::Mismatch {
                    ours: vec![("n", 3), ("m", 2)],
                    other: "the controller",
                    theirs: vec![("n", 2), ("m", 2)],
                },
                "mismatch",
                "x: has n = 3, m = 2 but the controller has n = 2, m = 2",
            ),
            (
                K::Index {
                    what: "input",
                    index: 2,
                    count: 2,
                },
                "index",
                "x: input 2 but the plant has 2",
            ),
            (K::Singular { what: None }, "singular", "x: is singular"),
            (
                K::Singular {
                    what: Some("Lyapunov operator"),
                },
                "singular",
                "x: Lyapunov operator is singular",
            ),
            (
                K::NotFullRank { side: "column" },
                "rank",
                "x: is not of full column rank",
            ),
            (
                K::TooLarge {
                    samples: 10,
                    gib: 1.25,
                },
                "too_large",
                "x: recording 10 samples needs 1.2 GiB, more than can be allocated: record \
                 every k-th step, or use bomac.sweep for indices only",
            ),
            (
                K::CpuUnsupported {
                    build: "avx512".into(),
                },
                "cpu_unsupported",
                "x: this CPU does not run the avx512 build of the lane kernel",
            ),
            (
                K::Infeasible {
                    what: "cannot linearise here".into(),
                    why: Some("fan surge".into()),
                },
                "infeasible",
                "x: cannot linearise here: fan surge",
            ),
            (
                K::Infeasible {
                    what: "the design cycle does not close".into(),
                    why: None,
                },
                "infeasible",
                "x: the design cycle does not close",
            ),
            (
                K::NotConverged {
                    percent: 42.4,
                    iterations: 7,
                    residual: 1.5e-3,
                    target: "FuelFlow(0.5)".into(),
                },
                "not_converged",
                "x: trim did not converge at 42 % of the way from the design point (7 \
                 iterations, residual 1.500e-3): FuelFlow(0.5) may be outside the engine's range",
            ),
            (
                K::NotPositive { got: -1.0 }.at("gain").at("fan"),
                "not_positive",
                "x: fan: gain: must be a finite number > 0, got -1",
            ),
            (K::custom("as is"), "custom", "x: as is"),
        ];
        for (kind, name, text) in cases {
            assert_eq!(kind.kind_name(), name, "{kind:?}");
            assert_eq!(says(kind), text);
        }
    }

    #[test]
    fn facts_name_the_fields_and_the_path_of_parts() {
        let kind = InvalidKind::Length {
            expected: 2,
            got: 3,
            each: None,
        }
        .at("A")
        .at("case 3");
        assert_eq!(
            kind.facts(),
            vec![
                ("expected", Fact::Int(2)),
                ("got", Fact::Int(3)),
                ("each", Fact::None),
                ("at", Fact::Texts(vec!["case 3".into(), "A".into()])),
            ]
        );
        let range = InvalidKind::OutOfRange {
            low: Bound::Open(0.0),
            high: Bound::Unbounded,
            got: -1.0,
            unit: None,
            what: None,
        };
        let facts = range.facts();
        assert_eq!(facts[0], ("min", Fact::Real(0.0)));
        assert_eq!(facts[1], ("max", Fact::None));
        assert_eq!(facts[2], ("min_closed", Fact::Bool(false)));
        assert!(InvalidKind::custom("x").facts().is_empty());
    }

    #[test]
    fn within_locates_an_argument_error_under_another_name() {
        let inner = BomacError::invalid("A", InvalidKind::Singular { what: None });
        let outer = inner.within("cases", "case 3");
        assert_eq!(outer.to_string(), "cases: case 3: A: is singular");
        assert_eq!(
            outer.invalid_kind().map(|k| k.kind_name()),
            Some("singular")
        );
        let other = BomacError::Interrupted { step: 1, t: 0.5 };
        assert_eq!(other.clone().within("cases", "case 3"), other);
    }
}
