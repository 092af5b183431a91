//! Plots of a run, each as SVG and PNG (plotters; the PNG text is drawn
//! with the bundled DejaVu Sans, so no system font is needed): line charts
//! (GH force against humeral elevation, the paper's Fig. 5; bundle forces
//! with and without activation dynamics, Fig. 6), an activation heat map
//! (bundles × time) and grouped bar charts (Fig. 4 and 7 of `compare`).

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::output::{write_atomic, write_atomic_bytes};

/// One rendered plot.
pub struct Plot {
    /// SVG document.
    pub svg: String,
    /// PNG file.
    pub png: Vec<u8>,
}

impl Plot {
    /// Writes `dir/stem.svg` and `dir/stem.png`, each completely or not at
    /// all.
    ///
    /// # Errors
    /// The I/O error, with the path.
    pub fn write(&self, dir: &Path, stem: &str) -> Result<(), String> {
        write_atomic(&dir.join(format!("{stem}.svg")), &self.svg)?;
        write_atomic_bytes(&dir.join(format!("{stem}.png")), &self.png)
    }
}

/// A named line: `(x, y)` points; `dashed` draws it dashed.
pub struct Line {
    /// Legend entry.
    pub name: String,
    /// Points in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Palette index (lines of one index share a colour).
    pub colour: usize,
    /// Dashed instead of solid.
    pub dashed: bool,
}

const SIZE: (u32, u32) = (960, 600);
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn font() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err("the bundled plot font did not load".into())
    }
}

/// A chart that draws itself on any plotters backend.
trait Chart {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Draws `chart` on an SVG and on a PNG canvas.
fn render(chart: &impl Chart) -> Result<Plot, String> {
    font()?;
    let mut svg = String::new();
    chart.draw(SVGBackend::with_string(&mut svg, SIZE).into_drawing_area())?;
    let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    chart.draw(BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area())?;
    let mut png = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png, SIZE.0, SIZE.1);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(|e| e.to_string())?;
        w.write_image_data(&rgb).map_err(|e| e.to_string())?;
    }
    Ok(Plot { svg, png })
}

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("plot: {e:?}")
}

/// Range of `values` padded by 5 %, never empty.
fn padded(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !(lo <= hi) {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * hi.abs().max(1.0));
    (lo - pad)..(hi + pad)
}

struct Lines<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    lines: &'a [Line],
}

impl Chart for Lines<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String> {
        let xr = padded(self.lines.iter().flat_map(|l| l.points.iter().map(|p| p.0)));
        let yr = padded(self.lines.iter().flat_map(|l| l.points.iter().map(|p| p.1)));
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(self.title, ("sans-serif", 24))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(xr, yr)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(err)?;
        for l in self.lines {
            let colour = Palette99::pick(l.colour).to_rgba();
            let style = colour.stroke_width(2);
            let series = if l.dashed {
                chart.draw_series(DashedLineSeries::new(l.points.iter().copied(), 8, 5, style))
            } else {
                chart.draw_series(LineSeries::new(l.points.iter().copied(), style))
            }
            .map_err(err)?;
            series.label(l.name.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        root.present().map_err(err)
    }
}

/// A line chart.
///
/// # Errors
/// A message when drawing or encoding fails.
pub fn lines(title: &str, x_label: &str, y_label: &str, lines: &[Line]) -> Result<Plot, String> {
    render(&Lines {
        title,
        x_label,
        y_label,
        lines,
    })
}

struct Heatmap<'a> {
    title: &'a str,
    rows: &'a [String],
    /// `(first time, last time, mean value per row)` per column.
    cols: Vec<(f64, f64, Vec<f64>)>,
    t0: f64,
    t1: f64,
    dt: f64,
}

impl Chart for Heatmap<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String> {
        let (rows, dt) = (self.rows, self.dt);
        let nrows = rows.len() as i32;
        // the darkest cell is the largest value of the map
        let top = self
            .cols
            .iter()
            .flat_map(|c| c.2.iter().copied())
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max);
        let scale = if top > 0.0 { 1.0 / top } else { 1.0 };
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{} (darkest = {top:.3})", self.title),
                ("sans-serif", 24),
            )
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(110)
            .build_cartesian_2d(self.t0..self.t1 + dt, 0..nrows)
            .map_err(err)?;
        let step = (nrows + 29) / 30;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("time (s)")
            .y_labels(nrows as usize + 1)
            .y_label_formatter(&|y| {
                if (0..nrows).contains(y) && y % step.max(1) == 0 {
                    rows[*y as usize].clone()
                } else {
                    String::new()
                }
            })
            .label_style(("sans-serif", 11))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(self.cols.iter().flat_map(|(a, b, mean)| {
                mean.iter().enumerate().map(move |(r, v)| {
                    let v = (v * scale).clamp(0.0, 1.0);
                    let shade = |full: f64| (255.0 - v * (255.0 - full)) as u8;
                    Rectangle::new(
                        [(*a, r as i32), (*b + dt, r as i32 + 1)],
                        RGBColor(shade(140.0), shade(0.0), shade(0.0)).filled(),
                    )
                })
            }))
            .map_err(err)?;
        root.present().map_err(err)
    }
}

/// A heat map of `values[t][row] >= 0` (white to dark red at the map's
/// largest value, given in the title), rows
/// labelled by `rows`, columns at `time[t]`; at most `max_columns` columns
/// (frames averaged in groups).
///
/// # Errors
/// A message when drawing or encoding fails.
pub fn heatmap(
    title: &str,
    rows: &[String],
    time: &[f64],
    values: &[Vec<f64>],
    max_columns: usize,
) -> Result<Plot, String> {
    let group = time.len().div_ceil(max_columns.max(1)).max(1);
    let cols = time
        .chunks(group)
        .zip(values.chunks(group))
        .map(|(t, v)| {
            let mut mean = vec![0.0; rows.len()];
            for frame in v {
                for (m, x) in mean.iter_mut().zip(frame) {
                    *m += x / v.len() as f64;
                }
            }
            (t[0], t[t.len() - 1], mean)
        })
        .collect();
    let (t0, t1) = (
        time.first().copied().unwrap_or(0.0),
        time.last().copied().unwrap_or(1.0),
    );
    let dt = if time.len() > 1 {
        (t1 - t0) / (time.len() - 1) as f64
    } else {
        1.0
    };
    render(&Heatmap {
        title,
        rows,
        cols,
        t0,
        t1,
        dt,
    })
}

struct Bars<'a> {
    title: &'a str,
    y_label: &'a str,
    groups: &'a [String],
    series: &'a [(String, Vec<f64>)],
}

impl Chart for Bars<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String> {
        let groups = self.groups;
        let ymax = self
            .series
            .iter()
            .flat_map(|s| s.1.iter().copied())
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max)
            * 1.1;
        let ymax = if ymax > 0.0 { ymax } else { 1.0 };
        let ns = self.series.len().max(1);
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(self.title, ("sans-serif", 24))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(0.0..groups.len() as f64, 0.0..ymax)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(groups.len() * 2 + 1)
            .x_label_formatter(&|x| {
                let i = x.floor() as usize;
                let centred = (x - x.floor() - 0.5).abs() < 1e-6;
                if i < groups.len() && centred {
                    groups[i].clone()
                } else {
                    String::new()
                }
            })
            .y_desc(self.y_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        let width = 0.8 / ns as f64;
        for (k, (name, values)) in self.series.iter().enumerate() {
            let colour = Palette99::pick(k).to_rgba();
            chart
                .draw_series(values.iter().enumerate().map(|(g, v)| {
                    let x0 = g as f64 + 0.1 + k as f64 * width;
                    Rectangle::new([(x0, 0.0), (x0 + width, *v)], colour.filled())
                }))
                .map_err(err)?
                .label(name.clone())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled())
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        root.present().map_err(err)
    }
}

/// Grouped bars: for each group (x label) one bar per series, with the
/// series names in the legend.
///
/// # Errors
/// A message when drawing or encoding fails.
pub fn bars(
    title: &str,
    y_label: &str,
    groups: &[String],
    series: &[(String, Vec<f64>)],
) -> Result<Plot, String> {
    render(&Bars {
        title,
        y_label,
        groups,
        series,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png_size(png: &[u8]) -> (u32, u32) {
        let dec = png::Decoder::new(std::io::Cursor::new(png));
        let reader = dec.read_info().unwrap();
        let info = reader.info();
        (info.width, info.height)
    }

    #[test]
    fn line_chart_has_its_text_and_a_valid_png() {
        let p = lines(
            "GH force",
            "elevation (deg)",
            "force (N)",
            &[Line {
                name: "wmido".into(),
                points: vec![(0.0, 1.0), (90.0, 500.0), (150.0, 700.0)],
                colour: 0,
                dashed: false,
            }],
        )
        .unwrap();
        assert!(p.svg.starts_with("<svg"));
        for text in ["GH force", "elevation (deg)", "force (N)", "wmido"] {
            assert!(p.svg.contains(text), "{text}");
        }
        assert_eq!(png_size(&p.png), SIZE);
        // not a blank canvas: the PNG holds more than white
        let dec = png::Decoder::new(std::io::Cursor::new(&p.png[..]));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        reader.next_frame(&mut buf).unwrap();
        let dark = buf.chunks(3).filter(|c| c.iter().all(|v| *v < 100)).count();
        assert!(dark > 1000, "{dark} dark pixels");
    }

    #[test]
    fn heatmap_averages_into_at_most_max_columns() {
        let rows = vec!["a".to_string(), "b".to_string()];
        let time: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
        let values: Vec<Vec<f64>> = (0..100).map(|i| vec![i as f64 / 99.0, 0.5]).collect();
        let p = heatmap("activations", &rows, &time, &values, 10).unwrap();
        // 10 columns × 2 rows of cells, plus the frame and background
        let cells = p.svg.matches("<rect").count();
        assert!((20..=24).contains(&cells), "{cells} rects");
        assert_eq!(png_size(&p.png), SIZE);
    }

    #[test]
    fn bars_label_groups_and_series() {
        let p = bars(
            "Fig. 4",
            "relative to EID",
            &["cost".into(), "time".into()],
            &[
                ("SO".into(), vec![1.0, 0.1]),
                ("WMIDO".into(), vec![1.0, 0.3]),
            ],
        )
        .unwrap();
        for text in ["Fig. 4", "cost", "time", "SO", "WMIDO"] {
            assert!(p.svg.contains(text), "{text}");
        }
    }
}
