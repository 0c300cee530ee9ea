//! Cross-field rules, checked after parsing. Each rule records a message at a field path; the
//! loader turns the path into a file, line and column.

use super::locate::{FieldPath, Segment};

/// One broken rule: where, and how to fix it.
#[derive(Debug, Clone, PartialEq)]
pub struct Issue {
    /// The field.
    pub path: FieldPath,
    /// What is wrong, and how to fix it.
    pub message: String,
}

/// Collects issues while walking a config value.
#[derive(Debug, Default)]
pub struct Validator {
    path: FieldPath,
    issues: Vec<Issue>,
}

impl Validator {
    /// A validator at the top level, with no issues.
    pub fn new() -> Self {
        Self::default()
    }

    /// Runs `check` one field deeper.
    pub fn field(&mut self, name: &str, check: impl FnOnce(&mut Self)) {
        self.descend(Segment::Field(name.to_string()), check);
    }

    /// Runs `check` on one list element.
    pub fn index(&mut self, index: usize, check: impl FnOnce(&mut Self)) {
        self.descend(Segment::Index(index), check);
    }

    fn descend(&mut self, segment: Segment, check: impl FnOnce(&mut Self)) {
        self.path.0.push(segment);
        check(self);
        self.path.0.pop();
    }

    /// Records an issue at the current path.
    pub fn error(&mut self, message: impl Into<String>) {
        self.issues.push(Issue { path: self.path.clone(), message: message.into() });
    }

    /// Records an issue at the current path unless `ok`.
    pub fn ensure(&mut self, ok: bool, message: impl FnOnce() -> String) {
        if !ok {
            self.error(message());
        }
    }

    /// A strictly positive, finite quantity.
    pub fn positive(&mut self, name: &str, value: f64, unit: &str) {
        self.field(name, |v| {
            v.ensure(value.is_finite() && value > 0.0, || format!("must be a positive number of {unit}, got {value}"))
        });
    }

    /// A finite quantity that is zero or more.
    pub fn non_negative(&mut self, name: &str, value: f64, unit: &str) {
        self.field(name, |v| {
            v.ensure(value.is_finite() && value >= 0.0, || {
                format!("must be zero or a positive number of {unit}, got {value}")
            })
        });
    }

    /// A finite number.
    pub fn finite(&mut self, name: &str, value: f64) {
        self.field(name, |v| v.ensure(value.is_finite(), || format!("must be a finite number, got {value}")));
    }

    /// A count of at least one.
    pub fn at_least_one(&mut self, name: &str, value: u64) {
        self.field(name, |v| v.ensure(value >= 1, || format!("must be at least 1, got {value}")));
    }

    /// A count in 1..=`max`: a larger one would take more memory or time than any machine has
    /// (`why` says what it would take).
    pub fn count(&mut self, name: &str, value: u64, max: u64, why: &str) {
        self.field(name, |v| {
            v.ensure(value >= 1, || format!("must be at least 1, got {value}"));
            v.ensure(value <= max, || format!("must be at most {max}, got {value}: {why}"));
        });
    }

    /// A fraction in [0, 1].
    pub fn fraction(&mut self, name: &str, value: f64) {
        self.field(name, |v| v.ensure((0.0..=1.0).contains(&value), || format!("must lie in [0, 1], got {value}")));
    }

    /// The issues found.
    pub fn into_issues(self) -> Vec<Issue> {
        self.issues
    }
}

/// A config value that can check its own cross-field rules.
pub trait Validate {
    /// Records every broken rule of this value in `v`, at paths relative to `v`'s.
    fn validate(&self, v: &mut Validator);

    /// All issues of this value, paths relative to it.
    fn issues(&self) -> Vec<Issue> {
        let mut v = Validator::new();
        self.validate(&mut v);
        v.into_issues()
    }
}

impl<T: Validate> Validate for Vec<T> {
    fn validate(&self, v: &mut Validator) {
        for (i, item) in self.iter().enumerate() {
            v.index(i, |v| item.validate(v));
        }
    }
}
