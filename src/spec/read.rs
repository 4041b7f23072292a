//! Walking the raw TOML table: typed reads that record a [`Problem`] instead of failing, so a spec
//! with five mistakes gets five messages in one run.
//!
//! Hand-written rather than `#[serde(deny_unknown_fields)]`: serde stops at the first error and
//! cannot say "did you mean" across sections.

use clap::ValueEnum;
use toml::{Table, Value};

use crate::num::shortest;

/// One thing wrong with a spec: the dotted key, the offending value (if any) and what to do.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub key: String,
    pub value: Option<String>,
    pub message: String,
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.value {
            Some(v) => write!(f, "{} = {}: {}", self.key, v, self.message),
            None => write!(f, "{}: {}", self.key, self.message),
        }
    }
}

/// The keys a section accepts (used for unknown-key detection and suggestions).
pub struct SectionKeys {
    pub name: &'static str,
    pub keys: &'static [&'static str],
}

/// Collects problems while reading values out of one spec document.
pub struct Reader<'a> {
    root: &'a Table,
    sections: &'a [SectionKeys],
    pub problems: Vec<Problem>,
}

fn fmt_value(v: &Value) -> String {
    match v {
        Value::String(s) => format!("{s:?}"),
        other => other.to_string(),
    }
}

impl<'a> Reader<'a> {
    pub fn new(root: &'a Table, sections: &'a [SectionKeys]) -> Self {
        let mut r = Self { root, sections, problems: Vec::new() };
        r.check_unknown();
        r
    }

    pub fn problem(&mut self, key: &str, value: Option<String>, message: impl Into<String>) {
        self.problems.push(Problem { key: key.to_string(), value, message: message.into() });
    }

    /// Reject keys and sections the spec does not know, suggesting the closest known one.
    fn check_unknown(&mut self) {
        let mut found = Vec::new();
        for (k, v) in self.root {
            if self.root_keys().contains(&k.as_str()) {
                continue;
            }
            match self.sections.iter().find(|s| !s.name.is_empty() && s.name == k.as_str()) {
                Some(sec) => match v {
                    Value::Table(t) => {
                        for (kk, vv) in t {
                            if !sec.keys.contains(&kk.as_str()) {
                                found.push((format!("{k}.{kk}"), Some(fmt_value(vv)), self.suggest(Some(k), kk)));
                            }
                        }
                    }
                    other => found.push((
                        k.clone(),
                        Some(fmt_value(other)),
                        "must be a table: write it as a [section]".into(),
                    )),
                },
                None => found.push((k.clone(), None, self.suggest(None, k))),
            }
        }
        for (key, value, msg) in found {
            self.problem(&key, value, msg);
        }
    }

    fn root_keys(&self) -> &'static [&'static str] {
        self.sections.iter().find(|s| s.name.is_empty()).map(|s| s.keys).unwrap_or(&[])
    }

    /// "unknown key; did you mean `mold.tolerance`?" — searched in the same section first, then across
    /// all sections (a known key put in the wrong section is the common slip).
    fn suggest(&self, section: Option<&str>, key: &str) -> String {
        let mut best: Option<(f64, String)> = None;
        for sec in self.sections {
            for cand in sec.keys {
                let mut score = strsim::jaro_winkler(key, cand);
                if Some(sec.name) == section {
                    score += 0.05;
                }
                let full = if sec.name.is_empty() { (*cand).to_string() } else { format!("{}.{}", sec.name, cand) };
                if best.as_ref().is_none_or(|(b, _)| score > *b) {
                    best = Some((score, full));
                }
            }
            let score = strsim::jaro_winkler(key, sec.name);
            if section.is_none() && !sec.name.is_empty() && best.as_ref().is_none_or(|(b, _)| score > *b) {
                best = Some((score, format!("[{}]", sec.name)));
            }
        }
        match best {
            Some((s, name)) if s >= 0.8 => format!("unknown key; did you mean `{name}`?"),
            _ => "unknown key; run `lensmold spec` to see every key with its default".into(),
        }
    }

    fn table(&self, section: &str) -> Option<&'a Table> {
        if section.is_empty() {
            return Some(self.root);
        }
        self.root.get(section).and_then(Value::as_table)
    }

    pub fn has_section(&self, section: &str) -> bool {
        self.table(section).is_some()
    }

    fn dotted(section: &str, key: &str) -> String {
        if section.is_empty() {
            key.to_string()
        } else {
            format!("{section}.{key}")
        }
    }

    fn raw(&self, section: &str, key: &str) -> Option<&'a Value> {
        self.table(section).and_then(|t| t.get(key))
    }

    /// A number (integers accepted); `None` if absent or of the wrong type (then a problem is recorded).
    pub fn opt_f64(&mut self, section: &str, key: &str) -> Option<f64> {
        let v = self.raw(section, key)?;
        match v {
            Value::Float(f) => Some(*f),
            Value::Integer(i) => Some(*i as f64),
            other => {
                self.problem(&Self::dotted(section, key), Some(fmt_value(other)), "must be a number");
                None
            }
        }
    }

    /// A required number: records "missing" when absent.
    pub fn req_f64(&mut self, section: &str, key: &str, hint: &str) -> f64 {
        if self.raw(section, key).is_none() {
            self.problem(
                &Self::dotted(section, key),
                None,
                format!("is required: add `{key} = ...` under [{section}] ({hint})"),
            );
            return f64::NAN;
        }
        self.opt_f64(section, key).unwrap_or(f64::NAN)
    }

    pub fn f64_or(&mut self, section: &str, key: &str, default: f64) -> f64 {
        if self.raw(section, key).is_none() {
            return default;
        }
        self.opt_f64(section, key).unwrap_or(f64::NAN)
    }

    /// A required count (a positive integer); 0 on any problem.
    pub fn req_count(&mut self, section: &str, key: &str, hint: &str) -> u32 {
        let dotted = Self::dotted(section, key);
        match self.raw(section, key) {
            None => {
                self.problem(&dotted, None, format!("is required: add `{key} = ...` under [{section}] ({hint})"));
                0
            }
            Some(Value::Integer(i)) if *i >= 1 && *i <= u32::MAX as i64 => *i as u32,
            Some(Value::Integer(i)) => {
                self.problem(&dotted, Some(i.to_string()), "must be a whole number of at least 1");
                0
            }
            Some(other) => {
                self.problem(&dotted, Some(fmt_value(other)), "must be a whole number (e.g. 33)");
                0
            }
        }
    }

    /// A list of numbers (integers accepted); `default` if absent. A value that is not an array, or an
    /// element that is not a number, records a problem (the element by index) and yields `None`.
    pub fn f64_list_or(&mut self, section: &str, key: &str, default: &[f64], hint: &str) -> Option<Vec<f64>> {
        let dotted = Self::dotted(section, key);
        match self.raw(section, key) {
            None => Some(default.to_vec()),
            Some(Value::Array(items)) => {
                let mut out = Vec::with_capacity(items.len());
                for (i, v) in items.iter().enumerate() {
                    match v {
                        Value::Float(f) => out.push(*f),
                        Value::Integer(n) => out.push(*n as f64),
                        other => {
                            self.problem(&format!("{dotted}[{i}]"), Some(fmt_value(other)), "must be a number");
                            return None;
                        }
                    }
                }
                Some(out)
            }
            Some(other) => {
                self.problem(
                    &dotted,
                    Some(fmt_value(other)),
                    format!("must be a list of numbers in brackets ({hint})"),
                );
                None
            }
        }
    }

    /// A whole number `>= min`; `default` if absent, `None` (with a problem) if mistyped or too small.
    pub fn u64_or(&mut self, section: &str, key: &str, default: u64, min: u64, hint: &str) -> Option<u64> {
        let dotted = Self::dotted(section, key);
        match self.raw(section, key) {
            None => Some(default),
            Some(Value::Integer(i)) if *i >= 0 && *i as u64 >= min => Some(*i as u64),
            Some(other) => {
                self.problem(&dotted, Some(fmt_value(other)), format!("must be a whole number >= {min} ({hint})"));
                None
            }
        }
    }

    /// The raw value of a key, for keys that accept more than one type (a number or a keyword).
    pub fn value(&self, section: &str, key: &str) -> Option<&'a Value> {
        self.raw(section, key)
    }

    pub fn fmt_value(v: &Value) -> String {
        fmt_value(v)
    }

    pub fn bool_or(&mut self, section: &str, key: &str, default: bool) -> bool {
        match self.raw(section, key) {
            None => default,
            Some(Value::Boolean(b)) => *b,
            Some(other) => {
                self.problem(&Self::dotted(section, key), Some(fmt_value(other)), "must be true or false (no quotes)");
                default
            }
        }
    }

    pub fn string_or(&mut self, section: &str, key: &str, default: &str) -> String {
        match self.raw(section, key) {
            None => default.to_string(),
            Some(Value::String(s)) => s.clone(),
            Some(other) => {
                self.problem(&Self::dotted(section, key), Some(fmt_value(other)), "must be a string (in quotes)");
                default.to_string()
            }
        }
    }

    /// A keyword naming a variant of `E` — one of its clap value names, the words its CLI flag takes —
    /// or `default` if absent. A string naming no variant records `message`; another type, "must be a
    /// string".
    pub fn keyword_or<E: ValueEnum>(&mut self, section: &str, key: &str, default: E, message: &str) -> E {
        match self.raw(section, key) {
            None => default,
            Some(Value::String(s)) => E::from_str(s, false).unwrap_or_else(|_| {
                self.problem(&Self::dotted(section, key), Some(format!("{s:?}")), message);
                default
            }),
            Some(other) => {
                self.problem(&Self::dotted(section, key), Some(fmt_value(other)), "must be a string (in quotes)");
                default
            }
        }
    }

    /// Record a problem unless `ok(value)`; NaN values (already reported as missing/mistyped) pass.
    pub fn check(&mut self, section: &str, key: &str, value: f64, ok: bool, message: impl Into<String>) {
        if value.is_nan() && self.problems.iter().any(|p| p.key == Self::dotted(section, key)) {
            return;
        }
        if !ok {
            self.problem(&Self::dotted(section, key), Some(shortest(value)), message);
        }
    }
}

/// The words `E` accepts (its clap value names), quoted and comma-separated: `"a", "b"`.
pub fn quoted_names<E: ValueEnum>() -> String {
    let names: Vec<String> =
        E::value_variants().iter().filter_map(E::to_possible_value).map(|v| format!("{:?}", v.get_name())).collect();
    names.join(", ")
}
