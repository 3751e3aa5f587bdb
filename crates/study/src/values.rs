//! What a draw is: the values of one run of a family, as `--set` settings.

use crate::approach::ApproachDraw;

/// A drawn value, as it goes into a `--set` setting.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Number(f64),
    Integer(i64),
    /// A `choice`'s item, as TOML text.
    Toml(String),
}

impl Value {
    /// The value as TOML text.
    pub fn to_toml(&self) -> String {
        match self {
            // Debug keeps a decimal point or an exponent: TOML reads it as a float.
            Value::Number(x) => format!("{x:?}"),
            Value::Integer(k) => k.to_string(),
            Value::Toml(text) => text.clone(),
        }
    }
}

/// One quantity's value in a draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Drawn {
    /// The scene key it sets (a `--set` key).
    pub key: String,
    pub value: Value,
}

/// Everything that varies in one run of a family.
#[derive(Debug, Clone, PartialEq)]
pub struct Draw {
    /// The run index.
    pub run: u64,
    /// The scene's seed for this run (sensor and encoder noise), the same under every method.
    pub seed: u64,
    /// The family's quantities in their order.
    pub values: Vec<Drawn>,
    /// The family's approaches in their order.
    pub approaches: Vec<ApproachDraw>,
}

impl Draw {
    /// The draw as `--set` settings: the scene's seed, every quantity, then every approach.
    pub fn settings(&self) -> Vec<String> {
        std::iter::once(format!("scene.seed={}", self.seed))
            .chain(
                self.values
                    .iter()
                    .map(|d| format!("{}={}", d.key, d.value.to_toml())),
            )
            .chain(self.approaches.iter().flat_map(ApproachDraw::settings))
            .collect()
    }
}
