//! Errors of the pure core. The bindings map every variant to the pure-Python
//! `sdaas_fast.errors.InputError` (a `ValueError`), with [`CoreError::arg`] and
//! [`CoreError::index`] as its `arg` and `index`.

use std::fmt;

/// Everything the core can reject. Each variant names the argument ([`CoreError::arg`]) and, for
/// arrays, the first offending index ([`CoreError::index`]), so the user can find the bad row.
/// The `Display` text is the message users see (and tests match on).
#[derive(Debug, Clone, PartialEq)]
pub enum CoreError {
    /// A per-element array value is out of its domain: `arg[index] = value: rule`.
    BadValue {
        arg: &'static str,
        index: usize,
        value: f64,
        rule: &'static str,
    },
    /// A direction code outside `0..n`: `arg[index] = code: direction codes must be in 0..n ...`.
    BadCode {
        arg: &'static str,
        index: usize,
        code: i64,
        n: usize,
    },
    /// Arrays that must have the same length do not: `arg` has `len`, `other` has `expected`.
    LengthMismatch {
        arg: &'static str,
        len: usize,
        expected: usize,
        other: &'static str,
    },
    /// A node index outside `0..n_nodes`: element `index` of the array `arg` (`u`, `v`), or the
    /// scalar `arg` (`source`, `target`) when `index` is None.
    BadNode {
        arg: &'static str,
        index: Option<usize>,
        node: i64,
        n_nodes: usize,
    },
    /// Request `index` of a batch (`pairs`, i.e. `sources[index]`, `targets[index]`) has a node
    /// index outside `0..n_nodes`.
    BadPair {
        index: usize,
        /// As the user gave them (wide enough for any `i64` or `usize` input).
        source: i128,
        target: i128,
        n_nodes: usize,
    },
    /// A string option that is not one of its choices: `arg: expected <expected>, got "got"`.
    BadOption {
        arg: &'static str,
        /// The choices, as shown: `'fixed' or 'adaptive'`.
        expected: &'static str,
        got: String,
    },
    /// A count that must be at least `min`: `arg: must be >= min` (`or None` when `or_none`).
    TooSmall {
        arg: &'static str,
        min: usize,
        or_none: bool,
    },
    /// An integer argument above its documented maximum: `arg: must be <= max, got got`
    /// (`got` None: an integer too large to show, beyond 2^127).
    TooLarge {
        arg: &'static str,
        max: u128,
        got: Option<i128>,
    },
    /// The call was cancelled through its [`Cancel`] token (the bindings raise
    /// `KeyboardInterrupt`); nothing of its work is kept.
    Cancelled,
    /// An array the core reads in place is not C-contiguous.
    NotContiguous { arg: &'static str },
    /// A scalar or table parameter is invalid, in free form: `arg[index]: message`
    /// (`arg: message` without an index).
    BadParameter {
        arg: &'static str,
        index: Option<usize>,
        message: String,
    },
}

impl CoreError {
    /// The argument the error is about (`"length_m"`, `"swarm.reserve"`, `"pairs"`, ...).
    pub fn arg(&self) -> &'static str {
        match self {
            CoreError::BadValue { arg, .. }
            | CoreError::BadCode { arg, .. }
            | CoreError::LengthMismatch { arg, .. }
            | CoreError::BadNode { arg, .. }
            | CoreError::BadOption { arg, .. }
            | CoreError::TooSmall { arg, .. }
            | CoreError::TooLarge { arg, .. }
            | CoreError::NotContiguous { arg }
            | CoreError::BadParameter { arg, .. } => arg,
            CoreError::BadPair { .. } => "pairs",
            CoreError::Cancelled => "",
        }
    }

    /// The first offending element of the argument, where there is one.
    pub fn index(&self) -> Option<usize> {
        match self {
            CoreError::BadValue { index, .. }
            | CoreError::BadCode { index, .. }
            | CoreError::BadPair { index, .. } => Some(*index),
            CoreError::BadNode { index, .. } | CoreError::BadParameter { index, .. } => *index,
            CoreError::LengthMismatch { .. }
            | CoreError::BadOption { .. }
            | CoreError::TooSmall { .. }
            | CoreError::TooLarge { .. }
            | CoreError::Cancelled
            | CoreError::NotContiguous { .. } => None,
        }
    }

    /// The same error about argument `arg` (e.g. `objective` parsed for `formation_objective`).
    pub(crate) fn for_arg(self, name: &'static str) -> CoreError {
        match self {
            CoreError::BadOption { expected, got, .. } => CoreError::BadOption {
                arg: name,
                expected,
                got,
            },
            other => other,
        }
    }
}

impl fmt::Display for CoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CoreError::BadValue {
                arg,
                index,
                value,
                rule,
            } => write!(f, "{arg}[{index}] = {value}: {rule}"),
            CoreError::BadCode { arg, index, code, n } => write!(
                f,
                "{arg}[{index}] = {code}: direction codes must be in 0..{n} (indices into table.directions)"
            ),
            CoreError::LengthMismatch {
                arg,
                len,
                expected,
                other,
            } => write!(
                f,
                "{arg} has length {len} but {other} has length {expected}; they must match"
            ),
            CoreError::BadNode {
                arg,
                index: Some(i),
                node,
                n_nodes,
            } => write!(f, "{arg}[{i}]: = {node}: node indices must be in 0..{n_nodes}"),
            CoreError::BadNode {
                arg,
                index: None,
                node,
                n_nodes,
            } => write!(f, "{arg}: node index {node} out of range 0..{n_nodes}"),
            CoreError::BadPair {
                index,
                source,
                target,
                n_nodes,
            } => write!(
                f,
                "pairs[{index}]: ({source}, {target}): node indices must be in 0..{n_nodes}"
            ),
            CoreError::BadOption { arg, expected, got } => {
                write!(f, "{arg}: expected {expected}, got {got:?}")
            }
            CoreError::TooSmall { arg, min, or_none } => {
                write!(f, "{arg}: must be >= {min}")?;
                if *or_none {
                    write!(f, " or None")?;
                }
                Ok(())
            }
            CoreError::TooLarge { arg, max, got } => match got {
                Some(g) => write!(f, "{arg}: must be <= {max}, got {g}"),
                None => write!(f, "{arg}: must be <= {max}, got a larger integer"),
            },
            CoreError::Cancelled => write!(f, "cancelled"),
            CoreError::NotContiguous { arg } => write!(f, "{arg}: array must be C-contiguous"),
            CoreError::BadParameter {
                arg,
                index: Some(i),
                message,
            } => write!(f, "{arg}[{i}]: {message}"),
            CoreError::BadParameter {
                arg,
                index: None,
                message,
            } => write!(f, "{arg}: {message}"),
        }
    }
}

impl std::error::Error for CoreError {}

/// A free-form [`CoreError::BadParameter`] about the whole argument `arg`.
pub(crate) fn bad_param(arg: &'static str, message: impl Into<String>) -> CoreError {
    CoreError::BadParameter {
        arg,
        index: None,
        message: message.into(),
    }
}

/// A free-form [`CoreError::BadParameter`] about element `index` of the argument `arg`.
pub(crate) fn bad_element(
    arg: &'static str,
    index: usize,
    message: impl Into<String>,
) -> CoreError {
    CoreError::BadParameter {
        arg,
        index: Some(index),
        message: message.into(),
    }
}

/// Largest `threads` a call accepts: a pool of more threads than this is refused (it would
/// only oversubscribe the machine, and a huge count would start that many OS threads).
pub const MAX_THREADS: usize = 256;

/// Checks a thread count: `None` (rayon's global pool) or `1..=MAX_THREADS`.
pub fn check_threads(threads: Option<usize>) -> Result<Option<usize>, CoreError> {
    match threads {
        Some(0) => Err(CoreError::TooSmall {
            arg: "threads",
            min: 1,
            or_none: true,
        }),
        Some(k) if k > MAX_THREADS => Err(CoreError::TooLarge {
            arg: "threads",
            max: MAX_THREADS as u128,
            got: Some(k as i128),
        }),
        t => Ok(t),
    }
}

/// An integer argument as the caller gave it, before the checked conversion to `usize`: any
/// value of `i128`, or one beyond (`Huge`, with its sign), as Python ints can be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntArg {
    Int(i128),
    Huge { negative: bool },
}

impl IntArg {
    /// The checked conversion of argument `arg` to a count `>= min` (and `<= max`, which is at
    /// most `usize::MAX`): too small is [`CoreError::TooSmall`] (`or_none`: the message adds
    /// "or None"), too large (for `max` or for this platform) is [`CoreError::TooLarge`].
    pub fn to_count(
        self,
        arg: &'static str,
        min: usize,
        max: usize,
        or_none: bool,
    ) -> Result<usize, CoreError> {
        let small = CoreError::TooSmall { arg, min, or_none };
        let large = |got| CoreError::TooLarge {
            arg,
            max: max as u128,
            got,
        };
        match self {
            IntArg::Huge { negative: true } => Err(small),
            IntArg::Huge { negative: false } => Err(large(None)),
            IntArg::Int(v) if v < min as i128 => Err(small),
            IntArg::Int(v) if v > max as i128 => Err(large(Some(v))),
            IntArg::Int(v) => Ok(v as usize),
        }
    }
}

impl IntArg {
    /// A node index (argument `arg`, e.g. `source`): out of `0..n_nodes` is
    /// [`CoreError::BadNode`] with the value as given (when it fits `i64`).
    pub fn to_node(self, arg: &'static str, n_nodes: usize) -> Result<usize, CoreError> {
        match self {
            IntArg::Int(v) if (0..n_nodes as i128).contains(&v) => Ok(v as usize),
            IntArg::Int(v) if (i64::MIN as i128..=i64::MAX as i128).contains(&v) => {
                Err(CoreError::BadNode {
                    arg,
                    index: None,
                    node: v as i64,
                    n_nodes,
                })
            }
            other => other
                .to_count(arg, 0, n_nodes.saturating_sub(1), false)
                .and(Err(CoreError::TooSmall {
                    arg,
                    min: 0,
                    or_none: false,
                })),
        }
    }
}

/// The `threads` argument: None (rayon's global pool) or a count `1..=MAX_THREADS`, checked.
pub fn threads_arg(threads: Option<IntArg>) -> Result<Option<usize>, CoreError> {
    threads
        .map(|t| t.to_count("threads", 1, MAX_THREADS, true))
        .transpose()
}

impl From<usize> for IntArg {
    fn from(v: usize) -> IntArg {
        IntArg::Int(v as i128)
    }
}

/// A cancellation token shared by a long call and whoever may stop it: the workers check it
/// between chunks (or rows, or requests) and return [`CoreError::Cancelled`] once it is set.
/// Knows nothing of signals; the bindings set it on Ctrl-C.
#[derive(Debug, Clone, Default)]
pub struct Cancel(std::sync::Arc<std::sync::atomic::AtomicBool>);

impl Cancel {
    pub fn new() -> Cancel {
        Cancel::default()
    }
    /// Asks every holder of the token to stop.
    pub fn cancel(&self) {
        self.0.store(true, std::sync::atomic::Ordering::Relaxed);
    }
    #[inline]
    pub fn is_cancelled(&self) -> bool {
        self.0.load(std::sync::atomic::Ordering::Relaxed)
    }
    /// `Err(Cancelled)` once cancelled.
    #[inline]
    pub fn check(&self) -> Result<(), CoreError> {
        if self.is_cancelled() {
            Err(CoreError::Cancelled)
        } else {
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_and_arg_index() {
        let e = CoreError::BadNode {
            arg: "u",
            index: Some(3),
            node: 7,
            n_nodes: 4,
        };
        assert_eq!(e.to_string(), "u[3]: = 7: node indices must be in 0..4");
        assert_eq!((e.arg(), e.index()), ("u", Some(3)));
        let e = CoreError::BadNode {
            arg: "target",
            index: None,
            node: 9,
            n_nodes: 4,
        };
        assert_eq!(e.to_string(), "target: node index 9 out of range 0..4");
        let e = CoreError::BadPair {
            index: 1,
            source: 7,
            target: 0,
            n_nodes: 4,
        };
        assert_eq!(
            e.to_string(),
            "pairs[1]: (7, 0): node indices must be in 0..4"
        );
        assert_eq!((e.arg(), e.index()), ("pairs", Some(1)));
        let e = CoreError::BadOption {
            arg: "mode",
            expected: "'fixed' or 'adaptive'",
            got: "x".into(),
        };
        assert_eq!(
            e.to_string(),
            "mode: expected 'fixed' or 'adaptive', got \"x\""
        );
        assert_eq!(
            check_threads(Some(0)).unwrap_err().to_string(),
            "threads: must be >= 1 or None"
        );
        assert_eq!(
            check_threads(Some(1_000_000)).unwrap_err().to_string(),
            "threads: must be <= 256, got 1000000"
        );
        assert_eq!(check_threads(Some(MAX_THREADS)).unwrap(), Some(256));
        let e = bad_element("swarm.reserve", 2, "must be in [0, 1)");
        assert_eq!(e.to_string(), "swarm.reserve[2]: must be in [0, 1)");
        assert_eq!((e.arg(), e.index()), ("swarm.reserve", Some(2)));
    }

    #[test]
    fn integer_arguments_convert_checked() {
        let big = IntArg::Int(1i128 << 64);
        let e = big
            .to_count("max_labels", 1, usize::MAX, false)
            .unwrap_err();
        assert_eq!(e.arg(), "max_labels");
        assert_eq!(
            e.to_string(),
            "max_labels: must be <= 18446744073709551615, got 18446744073709551616"
        );
        let e = IntArg::Huge { negative: false }
            .to_count("pads", 1, usize::MAX, false)
            .unwrap_err();
        assert!(e.to_string().starts_with("pads: must be <= "), "{e}");
        let e = IntArg::Huge { negative: true }
            .to_count("threads", 1, MAX_THREADS, true)
            .unwrap_err();
        assert_eq!(e.to_string(), "threads: must be >= 1 or None");
        let e = IntArg::Int(-3)
            .to_count("source", 0, usize::MAX, false)
            .unwrap_err();
        assert_eq!(
            (e.arg(), e.to_string()),
            ("source", "source: must be >= 0".into())
        );
        assert_eq!(IntArg::Int(7).to_count("pads", 1, 9, false).unwrap(), 7);
        assert_eq!(
            IntArg::from(usize::MAX)
                .to_count("x", 0, usize::MAX, false)
                .unwrap(),
            usize::MAX
        );
    }

    #[test]
    fn node_and_thread_arguments() {
        assert_eq!(IntArg::Int(3).to_node("source", 4).unwrap(), 3);
        assert_eq!(
            IntArg::Int(-1)
                .to_node("source", 4)
                .unwrap_err()
                .to_string(),
            "source: node index -1 out of range 0..4"
        );
        let e = IntArg::Int(1 << 64).to_node("target", 4).unwrap_err();
        assert_eq!(
            e.to_string(),
            "target: must be <= 3, got 18446744073709551616"
        );
        let e = IntArg::Huge { negative: true }
            .to_node("target", 4)
            .unwrap_err();
        assert_eq!(e.arg(), "target");
        assert_eq!(threads_arg(None).unwrap(), None);
        assert_eq!(threads_arg(Some(IntArg::Int(8))).unwrap(), Some(8));
        let e = threads_arg(Some(IntArg::Int(1 << 64))).unwrap_err();
        assert_eq!(
            e.to_string(),
            "threads: must be <= 256, got 18446744073709551616"
        );
        let e = threads_arg(Some(IntArg::Int(0))).unwrap_err();
        assert_eq!(e.to_string(), "threads: must be >= 1 or None");
    }

    #[test]
    fn cancel_token_is_shared() {
        let c = Cancel::new();
        let d = c.clone();
        assert!(c.check().is_ok());
        d.cancel();
        assert!(c.is_cancelled());
        assert_eq!(c.check().unwrap_err(), CoreError::Cancelled);
        assert_eq!(CoreError::Cancelled.index(), None);
    }
}
