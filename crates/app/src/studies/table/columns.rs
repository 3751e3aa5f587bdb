//! The figure columns of the table, listed once: each a field of [`Row`] by name and type,
//! written from a row and read back into one.

use arrow_schema::DataType;

use super::row::Row;

/// One figure's value in a row, as a table cell.
pub(super) enum Cell {
    Float(Option<f64>),
    Count(Option<u64>),
    Flag(bool),
    Text(Option<String>),
}

/// A row field's type as a column: its Arrow type, its cell, and its value from a cell
/// read back (a null where the field cannot be null reads as 0 or false).
trait Column: Sized {
    const KIND: DataType;
    fn cell(&self) -> Cell;
    fn from_cell(cell: Cell) -> Option<Self>;
}

impl Column for f64 {
    const KIND: DataType = DataType::Float64;
    fn cell(&self) -> Cell {
        Cell::Float(Some(*self))
    }
    fn from_cell(cell: Cell) -> Option<Self> {
        Option::<f64>::from_cell(cell).map(|v| v.unwrap_or(0.0))
    }
}

impl Column for Option<f64> {
    const KIND: DataType = DataType::Float64;
    fn cell(&self) -> Cell {
        Cell::Float(*self)
    }
    fn from_cell(cell: Cell) -> Option<Self> {
        match cell {
            Cell::Float(v) => Some(v),
            _ => None,
        }
    }
}

impl Column for u64 {
    const KIND: DataType = DataType::UInt64;
    fn cell(&self) -> Cell {
        Cell::Count(Some(*self))
    }
    fn from_cell(cell: Cell) -> Option<Self> {
        Option::<u64>::from_cell(cell).map(|v| v.unwrap_or(0))
    }
}

impl Column for Option<u64> {
    const KIND: DataType = DataType::UInt64;
    fn cell(&self) -> Cell {
        Cell::Count(*self)
    }
    fn from_cell(cell: Cell) -> Option<Self> {
        match cell {
            Cell::Count(v) => Some(v),
            _ => None,
        }
    }
}

impl Column for bool {
    const KIND: DataType = DataType::Boolean;
    fn cell(&self) -> Cell {
        Cell::Flag(*self)
    }
    fn from_cell(cell: Cell) -> Option<Self> {
        match cell {
            Cell::Flag(v) => Some(v),
            _ => None,
        }
    }
}

impl Column for Option<String> {
    const KIND: DataType = DataType::Utf8;
    fn cell(&self) -> Cell {
        Cell::Text(self.clone())
    }
    fn from_cell(cell: Cell) -> Option<Self> {
        match cell {
            Cell::Text(v) => Some(v),
            _ => None,
        }
    }
}

/// A figure column: its name and type, how a row gives its value, and how a row read back
/// takes it.
pub(super) struct Figure {
    pub name: &'static str,
    pub kind: DataType,
    pub get: fn(&Row) -> Cell,
    pub set: fn(&mut Row, Cell),
    /// Tables written before the column existed lack it (their rows keep the blank value).
    pub newer: bool,
}

/// The figure of the row field `$field` of type `$type`.
macro_rules! figure {
    ($field:ident: $type:ty) => {
        figure!($field: $type, false)
    };
    ($field:ident: $type:ty, $newer:expr) => {
        Figure {
            name: stringify!($field),
            kind: <$type as Column>::KIND,
            get: |r| r.$field.cell(),
            set: |r, c| {
                if let Some(v) = <$type as Column>::from_cell(c) {
                    r.$field = v;
                }
            },
            newer: $newer,
        }
    };
}

/// The figure columns, in order, after `run`, `method`, `seed` and the parameters. A new
/// column is a field of [`Row`], its value in [`Row::of_run`], and a line here.
pub(super) fn figures() -> Vec<Figure> {
    vec![
        figure!(error: Option<String>),
        figure!(completed: bool),
        figure!(passed: bool),
        figure!(sim_time_s: f64),
        figure!(wall_time_s: f64),
        figure!(real_time_factor: f64),
        figure!(min_distance_m: Option<f64>),
        figure!(min_distance_time_s: Option<f64>),
        figure!(min_person_distance_m: Option<f64>, true),
        figure!(contacts: u64),
        figure!(first_contact_s: Option<f64>),
        figure!(fixture_depth_m: Option<f64>, true),
        figure!(pfl_failures: u64),
        figure!(pfl_max_speed_m_s: Option<f64>, true),
        figure!(robot_contacts: Option<u64>, true),
        figure!(ssm_violation_s: Option<f64>),
        figure!(ssm_min_margin_m: Option<f64>),
        figure!(ssm_stops: Option<u64>),
        figure!(ssm_pushed_s: Option<f64>, true),
        figure!(ssm_stopped_s: Option<f64>, true),
        figure!(ssm_stopped_unseen_s: Option<f64>, true),
        figure!(ssm_mean_speed_scale: Option<f64>, true),
        figure!(task_completed_s: Option<f64>, true),
        figure!(safe_stop_s: f64),
        figure!(max_torque_ratio: f64),
        // Written for readers of the table; a row read back derives it.
        Figure {
            name: "failed",
            kind: DataType::Boolean,
            get: |r| Cell::Flag(r.failed()),
            set: |_, _| {},
            newer: false,
        },
    ]
}
