//! A typed reader over a spanned TOML tree that collects every error with its position.
//!
//! serde stops at the first problem and forgets where keys were; scene authors want all
//! problems at once, each as `file:line:column: context: message`. The reader walks
//! `toml::de::DeTable` (which keeps spans), converts values, records errors, and reports
//! keys nobody asked for as unknown.

use std::cell::RefCell;
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

use nalgebra::{Rotation3, Translation3, Vector3};
use toml::de::{DeTable, DeValue};
use workcell_model::Pose;

/// One problem in a scene file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneError {
    pub source: PathBuf,
    /// 1-based line (0 for a problem in a `--set` setting).
    pub line: usize,
    /// 1-based column in characters (0 for a problem in a `--set` setting).
    pub column: usize,
    /// What the problem belongs to, e.g. `obstacle "box"` or `[robot]`; may be empty.
    pub context: String,
    pub message: String,
    /// The `--set key=value` argument the problem is in, when it is not in the file.
    pub setting: Option<String>,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.setting {
            // A setting's line breaks (refused) are shown, not made.
            Some(setting) => write!(
                f,
                "{}: --set {}: ",
                self.source.display(),
                setting.replace('\n', "\\n").replace('\r', "\\r")
            )?,
            None => write!(
                f,
                "{}:{}:{}: ",
                self.source.display(),
                self.line,
                self.column
            )?,
        }
        if !self.context.is_empty() {
            write!(f, "{}: ", self.context)?;
        }
        write!(f, "{}", self.message)
    }
}

/// Every problem found in a scene file, in file order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneErrors(pub Vec<SceneError>);

impl fmt::Display for SceneErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{e}")?;
        }
        Ok(())
    }
}

impl std::error::Error for SceneErrors {}

/// Converts byte offsets into lines and columns and collects errors.
/// Collects the errors of one TOML document, each placed at its line and column (or at the
/// `--set` argument it came from).
pub struct Reader<'t> {
    source: PathBuf,
    text: &'t str,
    /// Regions after the text that hold `--set` arguments, with the argument.
    settings: Vec<(Range<usize>, String)>,
    errors: RefCell<Vec<SceneError>>,
}

impl<'t> Reader<'t> {
    /// A reader of `text`, which `source` names in messages.
    pub fn new(text: &'t str, source: &Path) -> Self {
        Reader {
            source: source.to_path_buf(),
            text,
            settings: Vec::new(),
            errors: RefCell::new(Vec::new()),
        }
    }

    /// Names `argument` in errors whose position falls in `region` (after the text).
    pub fn add_setting(&mut self, region: Range<usize>, argument: String) {
        self.settings.push((region, argument));
    }

    fn position(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        (line, before[line_start..].chars().count() + 1)
    }

    /// Records an error at `span` of the text, in `context` (e.g. `obstacle "box"`).
    pub fn error(&self, span: &Range<usize>, context: &str, message: impl Into<String>) {
        let setting = self
            .settings
            .iter()
            .find(|(region, _)| region.contains(&span.start))
            .map(|(_, argument)| argument.clone());
        let (line, column) = match setting {
            Some(_) => (0, 0),
            None => self.position(span.start),
        };
        self.errors.borrow_mut().push(SceneError {
            source: self.source.clone(),
            line,
            column,
            context: context.to_string(),
            message: message.into(),
            setting,
        });
    }

    /// Whether any error was recorded.
    pub fn has_errors(&self) -> bool {
        !self.errors.borrow().is_empty()
    }

    /// The errors in file order, then those of `--set` arguments.
    pub fn into_errors(self) -> Vec<SceneError> {
        let mut errors = self.errors.into_inner();
        // File order, then the settings' problems in the order found.
        errors.sort_by_key(|e| (e.setting.is_some(), e.line, e.column));
        errors.dedup();
        errors
    }
}

/// The TOML type name of a value, for messages.
fn type_name(value: &DeValue<'_>) -> &'static str {
    match value {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) => "an integer",
        DeValue::Float(_) => "a float",
        DeValue::Boolean(_) => "a boolean",
        DeValue::Datetime(_) => "a date-time",
        DeValue::Array(_) => "an array",
        DeValue::Table(_) => "a table",
    }
}

/// The largest magnitude a number in a scene may have (a thousand kilometres, a million
/// newtons or N/m): beyond it a value is a slip of the keyboard, and arithmetic on it
/// overflows into infinities and NaNs far from the key that caused them.
pub const MAX_MAGNITUDE: f64 = 1e6;

/// A number from an integer or float value (TOML integers count as numbers; one beyond
/// 64 bits is read as the float it is closest to).
fn number(value: &DeValue<'_>) -> Option<f64> {
    match value {
        DeValue::Integer(i) => {
            let digits = i.as_str().replace('_', "");
            match i64::from_str_radix(&digits, i.radix()) {
                Ok(v) => Some(v as f64),
                Err(_) if i.radix() == 10 => digits.parse::<f64>().ok(),
                Err(_) => u128::from_str_radix(digits.trim_start_matches(['+', '-']), i.radix())
                    .ok()
                    .map(|v| v as f64),
            }
        }
        DeValue::Float(f) => f.as_str().replace('_', "").parse::<f64>().ok(),
        _ => None,
    }
}

/// Why a number read from a scene cannot be used, if it cannot.
fn number_problem(v: f64) -> Option<String> {
    if !v.is_finite() {
        Some(format!("must be a finite number (got {})", shown(v)))
    } else if v.abs() > MAX_MAGNITUDE {
        Some(format!(
            "is implausibly large (got {}; scene numbers are at most {} in size)",
            shown(v),
            shown(MAX_MAGNITUDE)
        ))
    } else {
        None
    }
}

pub(crate) use workcell_model::shown_number as shown;

/// `x` without the last bits of rounding noise (0.433, not 0.43300000000000005).
pub(crate) fn rounded(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

/// A raw value with its position.
/// A raw TOML value and its place in the text.
pub type SpannedValue<'r, 'i> = (&'r DeValue<'i>, Range<usize>);

/// A view of one TOML table that remembers which keys were read, so that [`Table::finish`]
/// can report the keys nobody asked for.
pub struct Table<'r, 'i> {
    pub reader: &'r Reader<'r>,
    table: &'r DeTable<'i>,
    span: Range<usize>,
    /// Names the table in messages, e.g. `obstacle "box"`.
    pub context: String,
    seen: RefCell<Vec<String>>,
    /// Set when the table's keys cannot be judged (e.g. an unknown `shape`).
    skip_unknown: std::cell::Cell<bool>,
}

impl<'r, 'i> Table<'r, 'i> {
    /// Do not report unknown keys: the table's kind is itself in error.
    pub fn skip_unknown_keys(&self) {
        self.skip_unknown.set(true);
    }

    /// A view of `table`, at `span` of the text, named `context` in messages.
    pub fn new(
        reader: &'r Reader<'r>,
        table: &'r DeTable<'i>,
        span: Range<usize>,
        context: impl Into<String>,
    ) -> Self {
        Table {
            reader,
            table,
            span,
            context: context.into(),
            seen: RefCell::new(Vec::new()),
            skip_unknown: std::cell::Cell::new(false),
        }
    }

    /// The table's own position (for errors about missing keys).
    pub fn span(&self) -> Range<usize> {
        self.span.clone()
    }

    /// Records an error at `span`, in this table's context.
    pub fn error(&self, span: &Range<usize>, message: impl Into<String>) {
        self.reader.error(span, &self.context, message);
    }

    /// Renames the table in later messages (once its name is known).
    pub fn set_context(&mut self, context: impl Into<String>) {
        self.context = context.into();
    }

    /// The raw value of `key`, marking it as read.
    pub fn raw(&self, key: &str) -> Option<(&'r DeValue<'i>, Range<usize>)> {
        self.seen.borrow_mut().push(key.to_string());
        self.table.get(key).map(|v| (v.get_ref(), v.span()))
    }

    /// Whether the table has `key` (without marking it as read).
    pub fn contains(&self, key: &str) -> bool {
        self.table.contains_key(key)
    }

    fn missing(&self, key: &str, what: &str) {
        self.error(&self.span, format!("missing required key `{key}` ({what})"));
    }

    fn wrong_type(&self, key: &str, span: &Range<usize>, want: &str, got: &DeValue<'_>) {
        self.error(
            span,
            format!("`{key}` must be {want}, not {}", type_name(got)),
        );
    }

    /// An optional number; a value of another type is an error.
    pub fn opt_f64(&self, key: &str) -> Option<(f64, Range<usize>)> {
        let (value, span) = self.raw(key)?;
        match number(value) {
            Some(v) => match number_problem(v) {
                None => Some((v, span)),
                Some(problem) => {
                    self.error(&span, format!("`{key}` {problem}"));
                    None
                }
            },
            None => {
                self.wrong_type(key, &span, "a number", value);
                None
            }
        }
    }

    /// A required number.
    pub fn f64(&self, key: &str, what: &str) -> Option<f64> {
        if !self.contains(key) {
            self.raw(key);
            self.missing(key, what);
            return None;
        }
        self.opt_f64(key).map(|(v, _)| v)
    }

    /// A number with a default.
    pub fn f64_or(&self, key: &str, default: f64) -> f64 {
        self.opt_f64(key).map_or(default, |(v, _)| v)
    }

    /// A number that must satisfy `ok`, else the error `requirement` (e.g. "must be > 0").
    pub fn checked_f64(
        &self,
        key: &str,
        default: Option<f64>,
        ok: impl Fn(f64) -> bool,
        requirement: &str,
    ) -> Option<f64> {
        let value = match (self.contains(key), default) {
            (false, Some(d)) => {
                self.raw(key);
                return Some(d);
            }
            (false, None) => {
                self.raw(key);
                self.missing(key, requirement);
                return None;
            }
            _ => self.opt_f64(key)?,
        };
        if ok(value.0) {
            Some(value.0)
        } else {
            self.error(
                &value.1,
                format!("{key} {requirement} (got {})", shown(value.0)),
            );
            None
        }
    }

    /// A positive number.
    pub fn positive(&self, key: &str, default: Option<f64>) -> Option<f64> {
        self.checked_f64(key, default, |v| v > 0.0, "must be > 0")
    }

    /// A number in `[lo, hi]`.
    pub fn in_range(&self, key: &str, default: Option<f64>, lo: f64, hi: f64) -> Option<f64> {
        self.checked_f64(
            key,
            default,
            |v| (lo..=hi).contains(&v),
            &format!("must be between {} and {}", shown(lo), shown(hi)),
        )
    }

    /// An optional non-negative integer.
    pub fn opt_u64(&self, key: &str) -> Option<(u64, Range<usize>)> {
        let (value, span) = self.raw(key)?;
        match value {
            DeValue::Integer(i) => {
                let digits = i.as_str().replace('_', "");
                match u64::from_str_radix(&digits, i.radix()) {
                    Ok(v) => Some((v, span)),
                    Err(_) => {
                        self.error(
                            &span,
                            format!(
                                "`{key}` must be a whole number from 0 to {} (got {})",
                                u64::MAX,
                                i.as_str()
                            ),
                        );
                        None
                    }
                }
            }
            other => {
                self.wrong_type(key, &span, "a non-negative integer", other);
                None
            }
        }
    }

    /// An optional string.
    pub fn opt_str(&self, key: &str) -> Option<(&'r str, Range<usize>)> {
        let (value, span) = self.raw(key)?;
        match value {
            DeValue::String(s) => Some((s.as_ref(), span)),
            other => {
                self.wrong_type(key, &span, "a string", other);
                None
            }
        }
    }

    /// A required string.
    pub fn str(&self, key: &str, what: &str) -> Option<&'r str> {
        if !self.contains(key) {
            self.raw(key);
            self.missing(key, what);
            return None;
        }
        self.opt_str(key).map(|(s, _)| s)
    }

    /// The choice that decides which other keys a table may have (its `kind` or `shape`).
    /// When it is missing or unknown, the table's other keys are not reported as unknown:
    /// there is no telling which would be valid.
    pub fn kind_choice<T: Copy>(
        &self,
        key: &str,
        default: Option<T>,
        choices: &[(&str, T)],
    ) -> Option<T> {
        let kind = self.choice(key, default, choices);
        if kind.is_none() {
            self.skip_unknown_keys();
        }
        kind
    }

    /// A string from a fixed set of choices.
    pub fn choice<T: Copy>(
        &self,
        key: &str,
        default: Option<T>,
        choices: &[(&str, T)],
    ) -> Option<T> {
        let names: Vec<&str> = choices.iter().map(|c| c.0).collect();
        let Some((text, span)) = self.opt_str(key) else {
            if default.is_none() && !self.contains(key) {
                self.missing(key, &format!("one of {}", names.join(", ")));
            }
            return if self.contains(key) { None } else { default };
        };
        match choices.iter().find(|c| c.0 == text) {
            Some(c) => Some(c.1),
            None => {
                self.error(
                    &span,
                    format!("`{key}` = \"{text}\" is not one of: {}", names.join(", ")),
                );
                None
            }
        }
    }

    /// A boolean with a default.
    pub fn bool_or(&self, key: &str, default: bool) -> bool {
        match self.raw(key) {
            None => default,
            Some((DeValue::Boolean(b), _)) => *b,
            Some((other, span)) => {
                self.wrong_type(key, &span, "true or false", other);
                default
            }
        }
    }

    /// An optional array of numbers, any length.
    pub fn opt_numbers(&self, key: &str) -> Option<(Vec<f64>, Range<usize>)> {
        let (value, span) = self.raw(key)?;
        let DeValue::Array(items) = value else {
            self.wrong_type(key, &span, "an array of numbers", value);
            return None;
        };
        let mut out = Vec::with_capacity(items.len());
        for item in items.iter() {
            match number(item.get_ref()) {
                Some(v) => match number_problem(v) {
                    None => out.push(v),
                    Some(problem) => {
                        self.error(&item.span(), format!("an entry of `{key}` {problem}"));
                        return None;
                    }
                },
                None => {
                    self.error(
                        &item.span(),
                        format!(
                            "`{key}` must hold numbers only, not {}",
                            type_name(item.get_ref())
                        ),
                    );
                    return None;
                }
            }
        }
        Some((out, span))
    }

    /// An optional array of exactly `n` numbers.
    pub fn opt_fixed(&self, key: &str, n: usize) -> Option<(Vec<f64>, Range<usize>)> {
        let (values, span) = self.opt_numbers(key)?;
        if values.len() != n {
            self.error(
                &span,
                format!("`{key}` must have {n} numbers (got {})", values.len()),
            );
            return None;
        }
        Some((values, span))
    }

    /// An optional 3-vector.
    pub fn opt_vec3(&self, key: &str) -> Option<(Vector3<f64>, Range<usize>)> {
        self.opt_fixed(key, 3)
            .map(|(v, s)| (Vector3::new(v[0], v[1], v[2]), s))
    }

    /// A required 3-vector.
    pub fn vec3(&self, key: &str, what: &str) -> Option<Vector3<f64>> {
        if !self.contains(key) {
            self.raw(key);
            self.missing(key, what);
            return None;
        }
        self.opt_vec3(key).map(|(v, _)| v)
    }

    /// An optional sub-table.
    pub fn opt_table(&self, key: &str, context: impl Into<String>) -> Option<Table<'r, 'i>> {
        let (value, span) = self.raw(key)?;
        match value {
            DeValue::Table(t) => Some(Table::new(self.reader, t, span, context)),
            other => {
                self.wrong_type(key, &span, "a table", other);
                None
            }
        }
    }

    /// An optional array of tables (`[[key]]` or `key = [{..}, ..]`), each with its index.
    pub fn tables(&self, key: &str, context: &str) -> Vec<Table<'r, 'i>> {
        let Some((value, span)) = self.raw(key) else {
            return Vec::new();
        };
        let DeValue::Array(items) = value else {
            self.wrong_type(key, &span, "an array of tables", value);
            return Vec::new();
        };
        let mut out = Vec::new();
        for (i, item) in items.iter().enumerate() {
            match item.get_ref() {
                DeValue::Table(t) => out.push(Table::new(
                    self.reader,
                    t,
                    item.span(),
                    format!("{context} #{}", i + 1),
                )),
                other => self.error(
                    &item.span(),
                    format!("`{key}` entries must be tables, not {}", type_name(other)),
                ),
            }
        }
        out
    }

    /// Raw array items of `key`, for arrays of arrays.
    pub fn opt_array(&self, key: &str) -> Option<(Vec<SpannedValue<'r, 'i>>, Range<usize>)> {
        let (value, span) = self.raw(key)?;
        let DeValue::Array(items) = value else {
            self.wrong_type(key, &span, "an array", value);
            return None;
        };
        Some((
            items.iter().map(|i| (i.get_ref(), i.span())).collect(),
            span,
        ))
    }

    /// A number or a per-joint list of numbers, each >= 0 (`Some(None)` when absent, `None`
    /// on errors); with `dof`, a list must have one value per joint.
    pub fn per_joint(&self, key: &str, dof: Option<usize>) -> Option<Option<Vec<f64>>> {
        let Some((value, span)) = self.raw(key) else {
            return Some(None);
        };
        let values = match value {
            DeValue::Array(_) => self.opt_numbers(key).map(|v| v.0),
            _ => self.opt_f64(key).map(|v| vec![v.0; dof.unwrap_or(1)]),
        }?;
        if values.iter().any(|v| *v < 0.0) {
            self.error(&span, format!("`{key}` must be >= 0"));
            return None;
        }
        if let Some(n) = dof
            && values.len() != n
        {
            self.error(
                &span,
                format!(
                    "`{key}` has {} values but the robot has {n} joints",
                    values.len()
                ),
            );
            return None;
        }
        Some(Some(values))
    }

    /// A number for all three axes or one per axis, each >= 0.
    pub fn per_axis(&self, key: &str, default: [f64; 3]) -> Option<[f64; 3]> {
        let Some((value, span)) = self.raw(key) else {
            return Some(default);
        };
        let values = match value {
            DeValue::Array(_) => self.opt_fixed(key, 3).map(|v| [v.0[0], v.0[1], v.0[2]]),
            _ => self.opt_f64(key).map(|v| [v.0; 3]),
        }?;
        if values.iter().any(|v| *v < 0.0) {
            self.error(&span, format!("`{key}` must be >= 0"));
            return None;
        }
        Some(values)
    }

    /// An optional sub-table `key` (named `context` in errors) read by `read` (`Some(None)`
    /// when absent, `None` on errors); its unread keys are reported.
    pub fn sub_table<T>(
        &self,
        key: &str,
        context: &str,
        read: impl FnOnce(&Table<'r, 'i>) -> Option<T>,
    ) -> Option<Option<T>> {
        match self.opt_table(key, context) {
            Some(sub) => {
                let value = read(&sub);
                sub.finish();
                value.map(Some)
            }
            None => Some(None),
        }
    }

    /// `colour` as [r, g, b] in 0..1, or `default`.
    pub fn colour(&self, default: [f64; 3]) -> [f64; 3] {
        match self.opt_fixed("colour", 3) {
            Some((c, span)) => {
                if c.iter().any(|v| !(0.0..=1.0).contains(v)) {
                    self.error(
                        &span,
                        format!("colour components must be between 0 and 1 (got {c:?})"),
                    );
                }
                [c[0], c[1], c[2]]
            }
            None => default,
        }
    }

    /// `position` and `rpy_deg` as a pose (both optional: the origin, no rotation).
    pub fn pose(&self) -> Pose {
        self.pose_of("position", "rpy_deg")
    }

    /// The pose of a position key and a roll-pitch-yaw key in degrees (both optional: the
    /// origin, no rotation).
    pub fn pose_of(&self, position: &str, rpy_deg: &str) -> Pose {
        let position = self.opt_vec3(position).map_or(Vector3::zeros(), |v| v.0);
        let rpy = self.opt_vec3(rpy_deg).map_or(Vector3::zeros(), |v| v.0);
        Pose::from_parts(Translation3::from(position), rotation_from_rpy_deg(&rpy))
    }

    /// An optional number >= 0, `default` when absent.
    pub fn non_negative(&self, key: &str, default: f64) -> Option<f64> {
        self.checked_f64(key, Some(default), |v| v >= 0.0, "must be >= 0")
    }

    /// Reports keys that were never read as unknown; call after reading everything.
    pub fn finish(&self) {
        if self.skip_unknown.get() {
            return;
        }
        let seen = self.seen.borrow();
        let mut expected: Vec<&str> = seen.iter().map(String::as_str).collect();
        expected.sort_unstable();
        expected.dedup();
        for (key, _) in self.table.iter() {
            if !seen.iter().any(|s| s == key.get_ref().as_ref()) {
                self.error(
                    &key.span(),
                    format!(
                        "unknown key `{}` (expected one of: {})",
                        key.get_ref(),
                        expected.join(", ")
                    ),
                );
            }
        }
    }
}

/// The rotation of roll, pitch, yaw in degrees (about fixed x, y, z, in that order).
/// Parses the TOML `text` (which `source` names in messages) and hands its root table to
/// `build`: the value it builds, or every error found, each at its place. Keys `build` never
/// read are reported as unknown. For files in the scene format's style (scenario families).
pub fn read_document<T>(
    text: &str,
    source: &Path,
    build: impl FnOnce(&Table<'_, '_>) -> Option<T>,
) -> Result<T, SceneErrors> {
    read_with(
        Reader::new(text, source),
        text,
        |_, _| {},
        build,
        "the file",
    )
}

/// The path every document takes: the first syntax error alone (after it the parser's
/// recovery guesses), then `prepare` on the parsed tree (the scene's `--set` settings),
/// then `build` on the root and the unknown keys; `what` names the document when `build`
/// fails without saying why.
pub(crate) fn read_with<'d, T>(
    reader: Reader<'_>,
    text: &'d str,
    prepare: impl FnOnce(&mut DeTable<'d>, &Reader<'_>),
    build: impl FnOnce(&Table<'_, '_>) -> Option<T>,
    what: &str,
) -> Result<T, SceneErrors> {
    let (mut document, syntax_errors) = DeTable::parse_recoverable(text);
    if let Some(first) = syntax_errors
        .iter()
        .min_by_key(|e| e.span().map_or(0, |s| s.start))
    {
        let span = first.span().unwrap_or(0..0);
        reader.error(
            &span,
            "",
            format!("invalid TOML: {}", first.message().trim()),
        );
        return Err(SceneErrors(reader.into_errors()));
    }
    prepare(document.get_mut(), &reader);
    if reader.has_errors() {
        return Err(SceneErrors(reader.into_errors()));
    }
    let root = Table::new(&reader, document.get_ref(), 0..0, "");
    let built = build(&root);
    root.finish();
    match built {
        Some(value) if !reader.has_errors() => Ok(value),
        None if !reader.has_errors() => {
            // Every part that fails reports why; this is a guard against one that does not.
            reader.error(
                &(0..0),
                "",
                format!(
                    "{what} is incomplete, but no part of it reported why (please report this)"
                ),
            );
            Err(SceneErrors(reader.into_errors()))
        }
        _ => Err(SceneErrors(reader.into_errors())),
    }
}

pub(crate) fn rotation_from_rpy_deg(rpy: &Vector3<f64>) -> Rotation3<f64> {
    Rotation3::from_euler_angles(rpy.x.to_radians(), rpy.y.to_radians(), rpy.z.to_radians())
}

/// A number out of a raw value (for arrays of arrays), if it is a usable one.
/// A TOML integer or float as a number.
pub fn raw_number(value: &DeValue<'_>) -> Option<f64> {
    number(value).filter(|v| number_problem(*v).is_none())
}

/// An array of `n` numbers out of a raw value.
pub(crate) fn raw_fixed(value: &DeValue<'_>, n: usize) -> Option<Vec<f64>> {
    let DeValue::Array(items) = value else {
        return None;
    };
    let values: Option<Vec<f64>> = items.iter().map(|i| raw_number(i.get_ref())).collect();
    values.filter(|v| v.len() == n)
}

/// Why `name` cannot be a plain file name (it names output files), if it cannot: empty,
/// with a path separator or a control character, starting with a dot, or over 128
/// characters.
pub fn file_name_problem(name: &str) -> Option<&'static str> {
    if name.trim().is_empty() {
        Some("is empty")
    } else if name.contains(['/', '\\']) || name.chars().any(char::is_control) {
        Some("holds a path separator or a control character")
    } else if name.starts_with('.') {
        Some("starts with a dot")
    } else if name.chars().count() > 128 {
        Some("is longer than 128 characters")
    } else {
        None
    }
}
