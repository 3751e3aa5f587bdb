//! The scaffolding every plot is drawn on: the bundled font, a chart's frame (size, title,
//! axes, legend), the series colours and the axes' spans.

use std::ops::Range;
use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// The font the plots' text is set in, bundled (assets/fonts), so that no system font is
/// needed.
pub(super) fn register_font() -> Result<(), String> {
    static FONT: &[u8] = include_bytes!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/fonts/DejaVuSans.ttf"
    ));
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT)
            .is_ok()
    });
    ok.then_some(())
        .ok_or_else(|| "the bundled plot font does not load".to_string())
}

/// A chart being drawn.
pub(super) type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A chart's frame: its size, title, axes and where its legend goes.
pub(super) struct Frame<'t> {
    pub size: (u32, u32),
    pub title: &'t str,
    pub x: (&'t str, Range<f64>),
    pub y: (&'t str, Range<f64>),
    /// Whole numbers on the x axis (counts).
    pub whole_x: bool,
    /// The legend's place, for a chart with labelled series.
    pub legend: Option<SeriesLabelPosition>,
    /// A thin line at y = 0 (contact, or failure).
    pub zero_line: bool,
    /// The fine grid between the labelled lines (off for a map, where it hides the cells).
    pub fine_grid: bool,
}

impl Frame<'_> {
    /// A 900 × 600 chart with its legend and no zero line.
    pub fn standard<'t>(
        title: &'t str,
        x: (&'t str, Range<f64>),
        y: (&'t str, Range<f64>),
        legend: SeriesLabelPosition,
    ) -> Frame<'t> {
        Frame {
            size: (900, 600),
            title,
            x,
            y,
            whole_x: false,
            legend: Some(legend),
            zero_line: false,
            fine_grid: true,
        }
    }
}

/// A drawing error's message for the plot at `path`.
pub(super) fn failed(path: &Path) -> impl Fn(&dyn std::fmt::Display) -> String + '_ {
    move |e| format!("cannot draw {}: {e}", path.display())
}

/// Draws a chart of `frame` to `path`: the axes, then what `draw` adds, then the legend.
/// The chart is drawn into memory and written as a PNG.
pub(super) fn chart(
    path: &Path,
    frame: &Frame<'_>,
    draw: impl FnOnce(&mut Chart<'_, '_>) -> Result<(), String>,
) -> Result<(), String> {
    register_font()?;
    let fail = failed(path);
    let (width, height) = frame.size;
    let mut pixels = vec![0u8; width as usize * height as usize * 3];
    {
        let area = BitMapBackend::with_buffer(&mut pixels, frame.size).into_drawing_area();
        area.fill(&WHITE).map_err(|e| fail(&e))?;
        let mut chart = ChartBuilder::on(&area)
            .caption(frame.title, ("sans-serif", 24))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(frame.x.1.clone(), frame.y.1.clone())
            .map_err(|e| fail(&e))?;
        let whole = |x: &f64| format!("{x:.0}");
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(frame.x.0).y_desc(frame.y.0);
        if frame.whole_x {
            mesh.x_label_formatter(&whole);
        }
        if !frame.fine_grid {
            mesh.light_line_style(WHITE);
        }
        mesh.draw().map_err(|e| fail(&e))?;
        if frame.zero_line {
            let (x0, x1) = (frame.x.1.start, frame.x.1.end);
            chart
                .draw_series(LineSeries::new([(x0, 0.0), (x1, 0.0)], BLACK.mix(0.4)))
                .map_err(|e| fail(&e))?;
        }
        draw(&mut chart)?;
        if let Some(position) = &frame.legend {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .position(position.clone())
                .draw()
                .map_err(|e| fail(&e))?;
        }
        area.present().map_err(|e| fail(&e))?;
    }
    image::save_buffer_with_format(
        path,
        &pixels,
        width,
        height,
        image::ColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| fail(&e))
}

/// A series' colour by its place.
pub(super) fn colour(k: usize) -> RGBAColor {
    Palette99::pick(k).to_rgba()
}

/// The smallest and largest of `values`.
pub(super) fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
        (l.min(v), h.max(v))
    })
}

/// A distance axis that holds `distances` and 0, padded.
pub(super) fn distance_axis(distances: &[f64]) -> Range<f64> {
    let (low, high) = span(distances.iter().copied());
    let pad = ((high - low) * 0.05).max(1e-3);
    (low.min(0.0) - pad)..(high + pad)
}
