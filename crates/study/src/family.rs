//! Scenario family files: a base scene, the quantities that vary and the methods compared.

use std::ops::Range;
use std::path::{Path, PathBuf};

use toml::de::DeValue;
use workcell_model::read_text_input;
use workcell_scene::reader::Table;
use workcell_scene::{
    Scene, SceneError, SceneErrors, parse_scene_with, read_document, scene_text_with,
};

use crate::approach::{self, Approach};
use crate::cell::BaseCell;
use crate::values::{Draw, Value};

/// How one quantity is drawn.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// Uniform in `[low, high]`.
    Uniform { low: f64, high: f64 },
    /// Uniform in log space between `low` and `high` (both > 0).
    LogUniform { low: f64, high: f64 },
    /// A whole number from `low` to `high`, each equally likely.
    Integer { low: i64, high: i64 },
    /// Normal with `mean` and `std`, redrawn until it falls in `[min, max]`.
    Normal {
        mean: f64,
        std: f64,
        min: f64,
        max: f64,
    },
    /// One of the items (TOML text), each equally likely.
    Choice(Vec<String>),
}

/// A scene key that varies, and how.
#[derive(Debug, Clone, PartialEq)]
pub struct Quantity {
    /// The key as `--set` takes it, e.g. `person.worker.walk.speed`.
    pub key: String,
    pub distribution: Distribution,
}

/// What a search minimises (docs/falsification.md, "Robustness"): a run's figure that is
/// negative exactly when the run fails.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Robustness {
    /// With the speed and separation supervisor on, `SsmMargin`; else `MinDistance`.
    Auto,
    /// The smallest robot–obstacle or robot–person distance (m; negative in contact).
    MinDistance,
    /// The smallest robot–person distance (m; negative when the robot touched a person):
    /// for cells whose fixtures stand close to the robot.
    PersonDistance,
    /// The smallest S − S_p at which the robot moved towards a person (m; negative when it
    /// moved towards someone inside S_p).
    SsmMargin,
    /// 1 minus the largest contact force with a person over its body region's limit, or,
    /// without a contact, 1 plus the smallest distance to a person (negative when a limit
    /// is exceeded).
    PflMargin,
    /// `at_most` minus the largest EE error (m; negative when the task strays further).
    EeError { at_most: f64 },
}

impl Robustness {
    pub fn as_str(&self) -> &'static str {
        match self {
            Robustness::Auto => "auto",
            Robustness::MinDistance => "min_distance",
            Robustness::PersonDistance => "person_distance",
            Robustness::SsmMargin => "ssm_margin",
            Robustness::PflMargin => "pfl_margin",
            Robustness::EeError { .. } => "ee_error",
        }
    }
}

/// A method compared on every draw: a name and the settings that make it.
#[derive(Debug, Clone, PartialEq)]
pub struct Method {
    pub name: String,
    /// `key=value` settings, as `--set` takes them.
    pub settings: Vec<String>,
}

/// A scenario family, validated: its base scene builds under every method, with the values
/// of any draw.
#[derive(Debug, Clone)]
pub struct Family {
    pub name: String,
    pub description: String,
    /// The family file.
    pub source: PathBuf,
    /// The base scene file and its text.
    pub base: PathBuf,
    base_text: String,
    /// The family seed: draw k is the same for the same seed and k.
    pub seed: u64,
    /// Runs a sweep makes when not told otherwise.
    pub runs: u64,
    pub quantities: Vec<Quantity>,
    /// Approach generators (`[[approach]]`): walk-ins and hand reaches of the base scene's
    /// people, approaches of its obstacles.
    pub approaches: Vec<Approach>,
    /// The methods in their order; at least one (a family without `[[method]]` has one,
    /// `base`, that changes nothing).
    pub methods: Vec<Method>,
    /// What a search of the family minimises (`[robustness]`).
    pub robustness: Robustness,
}

impl Family {
    /// Largest family file read.
    pub const MAX_FILE_BYTES: u64 = 1 << 20;
    /// Runs when the family does not say.
    pub const DEFAULT_RUNS: u64 = 100;
    /// The most runs a family (or `--runs`) may ask for: a billion draws is more than any
    /// sweep makes, and run indices stay far from overflow.
    pub const MAX_RUNS: u64 = 1_000_000_000;

    /// The method called `name`.
    pub fn method(&self, name: &str) -> Option<&Method> {
        self.methods.iter().find(|m| m.name == name)
    }

    /// The scene of run `run` under `method`: the base scene with the draw's settings, then
    /// the method's.
    pub fn scene(&self, run: u64, method: &Method) -> Result<Scene, SceneErrors> {
        self.scene_of(&self.draw(run), method)
    }

    /// [`Family::scene`] of a draw already made.
    pub fn scene_of(&self, draw: &Draw, method: &Method) -> Result<Scene, SceneErrors> {
        self.scene_with(draw.settings(), method)
    }

    /// The settings of `draw` under `method`: the draw's, then the method's.
    fn settings(mut draw_settings: Vec<String>, method: &Method) -> Vec<String> {
        draw_settings.extend(method.settings.iter().cloned());
        draw_settings
    }

    /// The scene of run `run` under `method` as the text of an ordinary scene file (the
    /// base scene's with the draw's and the method's settings written in): it loads to the
    /// scene [`Family::scene`] builds.
    pub fn scene_text(&self, run: u64, method: &Method) -> Result<String, SceneErrors> {
        self.scene_text_of(&self.draw(run), method)
    }

    /// [`Family::scene_text`] of a draw already made (a search's point, say).
    pub fn scene_text_of(&self, draw: &Draw, method: &Method) -> Result<String, SceneErrors> {
        let settings = Family::settings(draw.settings(), method);
        scene_text_with(&self.base_text, &self.base, &settings)
    }

    fn scene_with(
        &self,
        draw_settings: Vec<String>,
        method: &Method,
    ) -> Result<Scene, SceneErrors> {
        let settings = Family::settings(draw_settings, method);
        parse_scene_with(&self.base_text, &self.base, &settings)
    }
}

/// Reads and validates a family file.
pub fn load_family(path: impl AsRef<Path>) -> Result<Family, SceneErrors> {
    let path = path.as_ref();
    let text = read_text_input(path, Family::MAX_FILE_BYTES)
        .map_err(|why| at_start(path, format!("cannot read family file: {why}")))?;
    parse_family(&text, path)
}

/// Validates family text; `source` names it in messages and anchors the base scene's path.
pub fn parse_family(text: &str, source: &Path) -> Result<Family, SceneErrors> {
    read_document(text, source, |root| build(root, source))
}

fn at_start(path: &Path, message: String) -> SceneErrors {
    SceneErrors(vec![SceneError {
        source: path.to_path_buf(),
        line: 1,
        column: 1,
        context: String::new(),
        message,
        setting: None,
    }])
}

/// Where each setting a draw or method makes came from, for its errors.
struct Origins {
    /// Per quantity: the span of its `key` (its table's, without one).
    quantities: Vec<Range<usize>>,
    /// Per method: the span of each of its settings.
    methods: Vec<Vec<Range<usize>>>,
    /// Per approach: its table's span.
    approaches: Vec<Range<usize>>,
}

/// Whether `name` (the `key` of `table`) can be a plain file name, as it names `what`;
/// when it cannot, an error at the key says why.
fn plain_name(table: &Table<'_, '_>, key: &str, name: &str, what: &str) -> bool {
    let Some(problem) = workcell_scene::reader::file_name_problem(name) else {
        return true;
    };
    let span = table.raw(key).map_or(table.span(), |(_, span)| span);
    table.error(
        &span,
        format!("`{key}` = {name:?} {problem}: it names {what}"),
    );
    false
}

fn build(root: &Table<'_, '_>, source: &Path) -> Option<Family> {
    let header = root.opt_table("family", "[family]");
    if header.is_none() && !root.contains("family") {
        root.error(&(0..0), "missing the [family] table (name, base)");
    }
    let header = header?;
    let name = header.str("name", "the family's name").filter(|name| {
        plain_name(
            &header,
            "name",
            name,
            "its sweep's files (out/sweeps/<name>/…)",
        )
    });
    let description = header
        .opt_str("description")
        .map_or(String::new(), |(d, _)| d.to_string());
    let base = header.str("base", "the base scene file, relative to this file");
    let base_span = header.raw("base").map(|(_, span)| span);
    let seed = header.opt_u64("seed").map_or(0, |(s, _)| s);
    let runs = match header.opt_u64("runs") {
        Some((0, span)) => {
            header.error(&span, "`runs` must be at least 1");
            None
        }
        Some((runs, span)) if runs > Family::MAX_RUNS => {
            header.error(
                &span,
                format!(
                    "`runs` = {runs}: a family makes at most {} runs",
                    Family::MAX_RUNS
                ),
            );
            None
        }
        Some((runs, _)) => Some(runs),
        None => Some(Family::DEFAULT_RUNS),
    };
    header.finish();
    let robustness = robustness(root);
    // The base scene, read once: its robot gives the reaches' targets, its text every
    // draw's scene.
    let base = base.and_then(|base| {
        let path = source
            .parent()
            .map_or_else(|| PathBuf::from(base), |dir| dir.join(base));
        match read_text_input(&path, Scene::MAX_FILE_BYTES) {
            Ok(text) => Some((path, text)),
            Err(why) => {
                let span = base_span.unwrap_or(0..0);
                let message = format!("cannot read the base scene {}: {why}", path.display());
                root.reader.error(&span, "[family]", message);
                None
            }
        }
    });

    let mut origins = Origins {
        quantities: Vec::new(),
        methods: Vec::new(),
        approaches: Vec::new(),
    };
    let quantities: Vec<Option<Quantity>> = root
        .tables("vary", "[[vary]]")
        .iter()
        .map(|table| {
            let key_span = table.raw("key").map_or(table.span(), |(_, span)| span);
            origins.quantities.push(key_span);
            let quantity = quantity(table);
            table.finish();
            quantity
        })
        .collect();
    // What the approaches aim at and keep clear of; the base scene's own errors are reported
    // when the family is validated.
    let cell = base
        .as_ref()
        .and_then(|(path, text)| workcell_scene::parse_scene(text, path).ok())
        .map(|scene| BaseCell::of(&scene));
    let approaches: Vec<Option<Approach>> = root
        .tables("approach", "[[approach]]")
        .iter()
        .map(|table| {
            origins.approaches.push(table.span());
            approach::read(table, cell.as_ref())
        })
        .collect();
    let mut methods = Vec::new();
    for table in root.tables("method", "[[method]]") {
        let name = table
            .str("name", "the method's name")
            .filter(|name| plain_name(&table, "name", name, "files (falsify's folder, metrics)"))
            .map(str::to_string);
        let mut spans = Vec::new();
        let mut settings = Vec::new();
        if let Some((items, _)) = table.opt_array("set") {
            for (item, span) in items {
                match item {
                    DeValue::String(text) if text.contains('=') => {
                        settings.push(text.to_string());
                        spans.push(span);
                    }
                    _ => table.error(&span, "each `set` item is a \"key=value\" string"),
                }
            }
        }
        table.finish();
        if let Some(name) = name {
            if methods.iter().any(|m: &Method| m.name == name) {
                table.error(&table.span(), format!("a second method called \"{name}\""));
            }
            methods.push(Method { name, settings });
            origins.methods.push(spans);
        }
    }
    if methods.is_empty() && !root.contains("method") {
        methods.push(Method {
            name: "base".to_string(),
            settings: Vec::new(),
        });
        origins.methods.push(Vec::new());
    }

    let (name, (base_path, base_text), runs, robustness) = (name?, base?, runs?, robustness?);
    let quantities: Option<Vec<Quantity>> = quantities.into_iter().collect();
    let quantities = quantities?;
    let approaches: Option<Vec<Approach>> = approaches.into_iter().collect();
    let approaches = approaches?;
    let family = Family {
        name: name.to_string(),
        description,
        source: source.to_path_buf(),
        base: base_path,
        base_text,
        seed,
        runs,
        quantities,
        approaches,
        methods,
        robustness,
    };
    validate(root, &family, &origins);
    Some(family)
}

/// The `[robustness]` table (`kind`, and `at_most` for `ee_error`); `auto` without one.
fn robustness(root: &Table<'_, '_>) -> Option<Robustness> {
    let Some(table) = root.opt_table("robustness", "[robustness]") else {
        return (!root.contains("robustness")).then_some(Robustness::Auto);
    };
    #[derive(Clone, Copy)]
    enum Kind {
        Auto,
        MinDistance,
        PersonDistance,
        SsmMargin,
        PflMargin,
        EeError,
    }
    let kind = table.choice(
        "kind",
        Some(Kind::Auto),
        &[
            ("auto", Kind::Auto),
            ("min_distance", Kind::MinDistance),
            ("person_distance", Kind::PersonDistance),
            ("ssm_margin", Kind::SsmMargin),
            ("pfl_margin", Kind::PflMargin),
            ("ee_error", Kind::EeError),
        ],
    );
    let at_most = match kind {
        Some(Kind::EeError) => table.checked_f64(
            "at_most",
            None,
            |x| x.is_finite() && x > 0.0,
            "> 0 (m), the largest EE error the task allows",
        ),
        _ => Some(0.0),
    };
    table.finish();
    Some(match (kind?, at_most?) {
        (Kind::Auto, _) => Robustness::Auto,
        (Kind::MinDistance, _) => Robustness::MinDistance,
        (Kind::PersonDistance, _) => Robustness::PersonDistance,
        (Kind::SsmMargin, _) => Robustness::SsmMargin,
        (Kind::PflMargin, _) => Robustness::PflMargin,
        (Kind::EeError, at_most) => Robustness::EeError { at_most },
    })
}

/// The distribution of a `[[vary]]` table: exactly one of its kinds.
fn quantity(table: &Table<'_, '_>) -> Option<Quantity> {
    let key = table.str("key", "the scene key that varies, as --set takes it");
    const KINDS: [&str; 5] = ["uniform", "log_uniform", "integer", "normal", "choice"];
    let given: Vec<&str> = KINDS
        .iter()
        .copied()
        .filter(|k| table.contains(k))
        .collect();
    let distribution = match given.as_slice() {
        [] => {
            table.error(
                &table.span(),
                format!(
                    "missing how the value is drawn: one of {}",
                    KINDS.join(", ")
                ),
            );
            None
        }
        [kind] => distribution(table, kind),
        _ => {
            table.error(
                &table.span(),
                format!(
                    "give one way of drawing the value, not {}",
                    given.join(" and ")
                ),
            );
            None
        }
    };
    if let Some(key) = key
        && (key.is_empty() || key.contains('='))
    {
        let span = table.raw("key").map_or(table.span(), |(_, span)| span);
        table.error(
            &span,
            "`key` is a dotted scene key, e.g. controller.stiffness",
        );
        return None;
    }
    Some(Quantity {
        key: key?.to_string(),
        distribution: distribution?,
    })
}

fn distribution(table: &Table<'_, '_>, kind: &str) -> Option<Distribution> {
    let pair = |what: &str| -> Option<(f64, f64, Range<usize>)> {
        let (values, span) = table.opt_fixed(kind, 2)?;
        let (low, high) = (values[0], values[1]);
        if !low.is_finite() || !high.is_finite() {
            table.error(&span, format!("`{kind}` takes finite numbers"));
            return None;
        }
        if low >= high {
            table.error(
                &span,
                format!("`{kind}` = [low, high] needs low < high ({what})"),
            );
            return None;
        }
        Some((low, high, span))
    };
    match kind {
        "uniform" => pair("the interval").map(|(low, high, _)| Distribution::Uniform { low, high }),
        "log_uniform" => {
            let (low, high, span) = pair("the interval")?;
            if low <= 0.0 {
                table.error(&span, "`log_uniform` needs 0 < low");
                return None;
            }
            Some(Distribution::LogUniform { low, high })
        }
        "integer" => {
            let (low, high, span) = pair("the whole numbers from low to high")?;
            let whole = |x: f64| x.fract() == 0.0 && x.abs() < 9.0e15;
            if !whole(low) || !whole(high) {
                table.error(&span, "`integer` = [low, high] takes whole numbers");
                return None;
            }
            Some(Distribution::Integer {
                low: low as i64,
                high: high as i64,
            })
        }
        "normal" => {
            let normal = table.opt_table("normal", format!("{} normal", table.context))?;
            let mean = normal.checked_f64("mean", None, f64::is_finite, "finite");
            let std = normal.checked_f64("std", None, |s| s.is_finite() && s > 0.0, "> 0");
            let min = normal.opt_f64("min").map_or(f64::NEG_INFINITY, |v| v.0);
            let max = normal.opt_f64("max").map_or(f64::INFINITY, |v| v.0);
            normal.finish();
            let (mean, std) = (mean?, std?);
            if !(min <= mean && mean <= max && max - min >= 0.1 * std) {
                normal.error(
                    &normal.span(),
                    "the bounds must hold the mean and lie at least 0.1 std apart",
                );
                return None;
            }
            Some(Distribution::Normal {
                mean,
                std,
                min,
                max,
            })
        }
        "choice" => {
            let (items, span) = table.opt_array("choice")?;
            if items.is_empty() {
                table.error(&span, "`choice` needs at least one item");
                return None;
            }
            let count = items.len();
            let mut texts = Vec::new();
            for (item, span) in items {
                match toml_text(item) {
                    Some(text) => texts.push(text),
                    None => table.error(
                        &span,
                        "a `choice` item is a number, string, boolean or array of them",
                    ),
                }
            }
            (texts.len() == count).then_some(Distribution::Choice(texts))
        }
        _ => unreachable!("a kind of KINDS"),
    }
}

/// A TOML value written back as TOML text (numbers, strings, booleans and arrays of them).
fn toml_text(value: &DeValue<'_>) -> Option<String> {
    Some(match value {
        DeValue::Integer(i) => i.to_string(),
        DeValue::Float(f) => f.to_string(),
        DeValue::Boolean(b) => b.to_string(),
        DeValue::String(s) => toml::Value::String(s.to_string()).to_string(),
        DeValue::Array(items) => {
            let parts: Option<Vec<String>> =
                items.iter().map(|item| toml_text(item.get_ref())).collect();
            format!("[{}]", parts?.join(", "))
        }
        _ => return None,
    })
}

/// The values at the ends of a distribution's range (for a choice, every item).
fn extremes(distribution: &Distribution) -> Vec<Value> {
    match distribution {
        Distribution::Uniform { low, high } | Distribution::LogUniform { low, high } => {
            vec![Value::Number(*low), Value::Number(*high)]
        }
        Distribution::Integer { low, high } => vec![Value::Integer(*low), Value::Integer(*high)],
        Distribution::Normal {
            mean,
            std,
            min,
            max,
        } => vec![
            Value::Number(min.max(mean - 4.0 * std)),
            Value::Number(max.min(mean + 4.0 * std)),
        ],
        Distribution::Choice(items) => items.iter().cloned().map(Value::Toml).collect(),
    }
}

/// Builds, under every method, the scene of run 0 and of run 0 with each quantity at each
/// end of its range (an approach with all its quantities at their lows, then highs), so that a key the base scene does not have, or a value it refuses, is
/// reported at the family's line that makes it.
fn validate(root: &Table<'_, '_>, family: &Family, origins: &Origins) {
    let draw = family.draw(0);
    let mut probes = vec![draw.clone()];
    for (k, quantity) in family.quantities.iter().enumerate() {
        for value in extremes(&quantity.distribution) {
            let mut probe = draw.clone();
            probe.values[k].value = value;
            probes.push(probe);
        }
    }
    for (j, approach) in family.approaches.iter().enumerate() {
        for high in [false, true] {
            let mut probe = draw.clone();
            probe.approaches[j] = approach.extreme(high);
            probes.push(probe);
        }
    }
    // One report per place and problem, whichever probe found it first.
    let mut reported = std::collections::HashSet::new();
    for (method, spans) in family.methods.iter().zip(&origins.methods) {
        for probe in &probes {
            let Err(errors) = family.scene_with(probe.settings(), method) else {
                continue;
            };
            report(
                root,
                family,
                origins,
                (method, spans),
                errors,
                &mut reported,
            );
        }
    }
}

/// Reports the scene's `errors` at the family's lines that made them (the quantity's key, or
/// the method's setting), once per place and message.
fn report(
    root: &Table<'_, '_>,
    family: &Family,
    origins: &Origins,
    (method, spans): (&Method, &[Range<usize>]),
    errors: SceneErrors,
    reported: &mut std::collections::HashSet<(usize, String)>,
) {
    for error in errors.0 {
        let Some(setting) = &error.setting else {
            // The base scene itself: its own place.
            if reported.insert((usize::MAX, error.to_string())) {
                root.reader.error(
                    &(0..0),
                    "",
                    format!("the base scene does not load: {error}"),
                );
            }
            continue;
        };
        let from_quantity = family
            .quantities
            .iter()
            .position(|q| setting.split_once('=').is_some_and(|(k, _)| k == q.key));
        let from_method = method.settings.iter().position(|s| s == setting);
        // A method's setting that cannot go in because a quantity made a table of the base
        // scene a plain value is the quantity's doing.
        let key = setting.split_once('=').map_or(setting.as_str(), |(k, _)| k);
        let replaced = from_method.and_then(|_| {
            (family.quantities.iter()).position(|q| key.starts_with(&format!("{}.", q.key)))
        });
        if let Some(k) = replaced {
            let span = origins.quantities[k].clone();
            let message = format!(
                "`{}` makes a value of what the base scene has as a table, so method \"{}\"'s \
                 `{setting}` has no table to go into ({})",
                family.quantities[k].key, method.name, error.message
            );
            if reported.insert((span.start, message.clone())) {
                root.reader
                    .error(&span, &format!("[[vary]] #{}", k + 1), message);
            }
            continue;
        }
        let from_approach = family
            .approaches
            .iter()
            .position(|a| setting.starts_with(&a.key_prefix()));
        let (span, context) = match (from_method, from_quantity, from_approach) {
            (Some(k), _, _) => (spans[k].clone(), format!("method \"{}\"", method.name)),
            (None, Some(k), _) => (
                origins.quantities[k].clone(),
                format!("[[vary]] #{}", k + 1),
            ),
            (None, None, Some(k)) => (
                origins.approaches[k].clone(),
                format!("[[approach]] #{}", k + 1),
            ),
            (None, None, None) => (0..0, "[family]".to_string()),
        };
        if !reported.insert((span.start, error.message.clone())) {
            continue;
        }
        root.reader.error(
            &span,
            &context,
            format!(
                "{}: {} (in {})",
                shortened(setting),
                error.message,
                family.base.display()
            ),
        );
    }
}

/// `setting` as an error shows it: its first 160 characters when it is longer (a generated
/// path of waypoints, say).
fn shortened(setting: &str) -> String {
    const SHOWN: usize = 160;
    match setting.char_indices().nth(SHOWN) {
        Some((cut, _)) => format!("{}…", &setting[..cut]),
        None => setting.to_string(),
    }
}
