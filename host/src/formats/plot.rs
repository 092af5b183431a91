//! Plots of a run, each as SVG and PNG (plotters; the PNG text is drawn
//! with the bundled DejaVu Sans, so no system font is needed): line charts
//! (GH force against humeral elevation, the paper's Fig. 5; bundle forces
//! with and without activation dynamics, Fig. 6), an activation heat map
//! (bundles × time) and grouped bar charts (Fig. 4 and 7 of `compare`).

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::formats::output::{write_atomic, write_atomic_bytes};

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
const FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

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

/// A named envelope: its upper and lower edges, drawn as two solid
/// one-pixel lines of one colour at `opacity` (0 to 1; one legend entry).
pub struct Band {
    /// Legend entry.
    pub name: String,
    /// Upper edge, `(x, y)` in drawing order.
    pub upper: Vec<(f64, f64)>,
    /// Lower edge, in the same order.
    pub lower: Vec<(f64, f64)>,
    /// Palette index.
    pub colour: usize,
    /// Opacity, 0 to 1.
    pub opacity: f64,
}

struct Lines<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    lines: &'a [Line],
    bands: &'a [Band],
}

/// A chart on `root` with `title` and room for the axes' labels.
fn frame<'a, 'b, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    title: &str,
) -> ChartBuilder<'a, 'b, DB> {
    let mut builder = ChartBuilder::on(root);
    builder
        .caption(title, ("sans-serif", 24))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(72);
    builder
}

/// The series' legend, in the upper right corner on a pale background.
fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(err)
}

impl Chart for Lines<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String> {
        let points = || {
            let bands = self
                .bands
                .iter()
                .flat_map(|b| b.upper.iter().chain(&b.lower));
            self.lines.iter().flat_map(|l| l.points.iter()).chain(bands)
        };
        let xr = padded(points().map(|p| p.0));
        let yr = padded(points().map(|p| p.1));
        root.fill(&WHITE).map_err(err)?;
        let mut chart = frame(&root, self.title)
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
        for b in self.bands {
            let colour = Palette99::pick(b.colour).mix(b.opacity);
            // one pixel: the edges of a long recording zigzag at acute
            // angles, where a wider stroke's joins spike off the chart
            let style = colour.stroke_width(1);
            chart
                .draw_series(LineSeries::new(b.upper.iter().copied(), style))
                .map_err(err)?
                .label(b.name.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            chart
                .draw_series(LineSeries::new(b.lower.iter().copied(), style))
                .map_err(err)?;
        }
        legend(&mut chart)?;
        root.present().map_err(err)
    }
}

/// A line chart.
///
/// # Errors
/// A message when drawing or encoding fails.
pub fn lines(title: &str, x_label: &str, y_label: &str, lines: &[Line]) -> Result<Plot, String> {
    lines_and_bands(title, x_label, y_label, lines, &[])
}

/// A line chart with envelopes (drawn after the lines).
///
/// # Errors
/// A message when drawing or encoding fails.
pub fn lines_and_bands(
    title: &str,
    x_label: &str,
    y_label: &str,
    lines: &[Line],
    bands: &[Band],
) -> Result<Plot, String> {
    render(&Lines {
        title,
        x_label,
        y_label,
        lines,
        bands,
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
        let title = format!("{} (darkest = {top:.3})", self.title);
        let mut chart = frame(&root, &title)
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

/// A heat map of values `>= 0` per row and frame (white to dark red at the
/// map's largest value, given in the title), built frame by frame
/// ([`HeatmapBins::push`]): at most `max_columns` columns, the frames
/// averaged in groups of `ceil(frames / max_columns)` consecutive ones, so
/// it holds `max_columns × rows` values whatever the recording's length.
pub struct HeatmapBins {
    rows: usize,
    frames: usize,
    group: usize,
    /// `(first time, last time, mean value per row)` per finished column.
    cols: Vec<(f64, f64, Vec<f64>)>,
    /// The column being filled: its first time and its sums.
    open: Option<(f64, Vec<f64>)>,
    pushed: usize,
    first: f64,
    last: f64,
}

impl HeatmapBins {
    /// For `frames` frames (the groups' sizes come from it) of `rows`
    /// values each.
    pub fn new(rows: usize, frames: usize, max_columns: usize) -> HeatmapBins {
        HeatmapBins {
            rows,
            frames,
            group: frames.div_ceil(max_columns.max(1)).max(1),
            cols: Vec::new(),
            open: None,
            pushed: 0,
            first: 0.0,
            last: 1.0,
        }
    }

    /// Adds the next frame at time `t` (s).
    pub fn push(&mut self, t: f64, values: &[f64]) {
        let i = self.pushed;
        let (g, start) = (self.group, i - i % self.group);
        // the column's size: a group, or what the recording leaves
        let len = g.min(self.frames.saturating_sub(start)).max(1);
        let (_, mean) = self.open.get_or_insert_with(|| (t, vec![0.0; self.rows]));
        for (m, x) in mean.iter_mut().zip(values) {
            *m += x / len as f64;
        }
        if i == 0 {
            self.first = t;
        }
        self.last = t;
        self.pushed += 1;
        if self.pushed - start == len {
            self.close();
        }
    }

    fn close(&mut self) {
        if let Some((a, mean)) = self.open.take() {
            self.cols.push((a, self.last, mean));
        }
    }

    /// The plot, rows labelled by `rows`.
    ///
    /// # Errors
    /// A message when drawing or encoding fails.
    pub fn plot(mut self, title: &str, rows: &[String]) -> Result<Plot, String> {
        self.close();
        let (t0, t1) = (self.first, self.last);
        let dt = if self.pushed > 1 {
            (t1 - t0) / (self.pushed - 1) as f64
        } else {
            1.0
        };
        render(&Heatmap {
            title,
            rows,
            cols: self.cols,
            t0,
            t1,
            dt,
        })
    }
}

/// A heat map of `values[t][row] >= 0` at `time[t]`, rows labelled by
/// `rows`, at most `max_columns` columns: [`HeatmapBins`] given every
/// frame.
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
    let mut bins = HeatmapBins::new(rows.len(), time.len(), max_columns);
    for (t, v) in time.iter().zip(values) {
        bins.push(*t, v);
    }
    bins.plot(title, rows)
}

/// What an [`Envelope`] draws.
#[derive(Clone, Debug, PartialEq)]
pub enum Trace {
    /// Every point, `(t, y)`.
    Line(Vec<(f64, f64)>),
    /// The envelope of a long line: each bucket's highest and lowest point.
    Band {
        /// The highest points.
        upper: Vec<(f64, f64)>,
        /// The lowest points.
        lower: Vec<(f64, f64)>,
    },
}

/// A line `y(t)` given point by point and kept for drawing in memory
/// bounded by `2 × buckets` points, whatever its length: while the line
/// has at most `buckets` points (its announced length) every point is
/// kept and drawn; a longer line is cut into buckets of `ceil(points /
/// buckets)` consecutive points and drawn as its envelope, two lines
/// through each bucket's highest and lowest point, so the chart keeps
/// every extreme the full line reaches (and stays small: a line
/// oscillating hundreds of times across the chart would be drawn as
/// hundreds of strokes, a dashed one as tens of thousands of dashes).
pub struct Envelope {
    bucket: usize,
    /// Every point (one bucket per point), or the buckets' highest.
    high: Vec<(f64, f64)>,
    /// The buckets' lowest (when a bucket has several points).
    low: Vec<(f64, f64)>,
    /// The open bucket's highest and lowest.
    open: Option<((f64, f64), (f64, f64))>,
    pushed: usize,
}

impl Envelope {
    /// For a line of `points` points (the bucket size comes from it),
    /// drawn from at most `2 × buckets`.
    pub fn new(points: usize, buckets: usize) -> Envelope {
        Envelope {
            bucket: points.div_ceil(buckets.max(1)).max(1),
            high: Vec::new(),
            low: Vec::new(),
            open: None,
            pushed: 0,
        }
    }

    /// Adds the next point.
    pub fn push(&mut self, t: f64, y: f64) {
        self.pushed += 1;
        if self.bucket == 1 {
            self.high.push((t, y));
            return;
        }
        let (hi, lo) = self.open.get_or_insert(((t, y), (t, y)));
        if y > hi.1 {
            *hi = (t, y);
        }
        if y < lo.1 {
            *lo = (t, y);
        }
        if self.pushed % self.bucket == 0 {
            self.close();
        }
    }

    fn close(&mut self) {
        if let Some((hi, lo)) = self.open.take() {
            self.high.push(hi);
            self.low.push(lo);
        }
    }

    /// What to draw: every point, or the envelope.
    pub fn finish(mut self) -> Trace {
        self.close();
        if self.bucket == 1 {
            Trace::Line(self.high)
        } else {
            Trace::Band {
                upper: self.high,
                lower: self.low,
            }
        }
    }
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
        let mut chart = frame(&root, self.title)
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
        legend(&mut chart)?;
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

    /// The frame-by-frame heat map averages exactly as the whole-series one
    /// did (the same sums in the same order): the columns' means are
    /// checked bit for bit against `x / group` summed chunk by chunk,
    /// including a short last column.
    #[test]
    fn heatmap_bins_average_like_chunks() {
        let n = 701;
        let values: Vec<Vec<f64>> = (0..n)
            .map(|i| vec![(i as f64 * 0.37).sin().abs(), 1.0 / (1.0 + i as f64)])
            .collect();
        let mut bins = HeatmapBins::new(2, n, 240);
        for (i, v) in values.iter().enumerate() {
            bins.push(0.01 * i as f64, v);
        }
        bins.close();
        let group = n.div_ceil(240);
        assert_eq!(bins.cols.len(), n.div_ceil(group));
        for (j, chunk) in values.chunks(group).enumerate() {
            let mut mean = [0.0; 2];
            for frame in chunk {
                for (m, x) in mean.iter_mut().zip(frame) {
                    *m += x / chunk.len() as f64;
                }
            }
            let (a, b, got) = &bins.cols[j];
            assert_eq!(*a, 0.01 * (j * group) as f64);
            assert_eq!(*b, 0.01 * (j * group + chunk.len() - 1) as f64);
            assert!(got
                .iter()
                .zip(&mean)
                .all(|(x, y)| x.to_bits() == y.to_bits()));
        }
    }

    /// Short lines are kept whole; long ones become an envelope of
    /// `buckets` points a side, through every bucket's highest and lowest
    /// point, so the global maximum and minimum survive; a band draws.
    #[test]
    fn envelope_keeps_short_lines_and_the_extremes_of_long_ones() {
        let mut e = Envelope::new(500, 1000);
        for i in 0..500 {
            e.push(i as f64, (i as f64).sqrt());
        }
        let Trace::Line(line) = e.finish() else {
            panic!("a short line is drawn whole")
        };
        assert_eq!(line.len(), 500);
        assert!(line
            .iter()
            .enumerate()
            .all(|(i, p)| *p == (i as f64, (i as f64).sqrt())));
        let n = 360_000;
        let y = |i: usize| (i as f64 * 0.009).sin() + if i == 123_457 { 5.0 } else { 0.0 };
        let mut e = Envelope::new(n, 1000);
        for i in 0..n {
            e.push(i as f64, y(i));
        }
        let Trace::Band {
            upper: high,
            lower: low,
        } = e.finish()
        else {
            panic!("a long line is drawn as its envelope")
        };
        assert_eq!((high.len(), low.len()), (1000, 1000));
        // every bucket of 360 points: its highest and lowest, at their times
        for b in 0..1000 {
            let chunk = b * 360..(b + 1) * 360;
            let hi = chunk
                .clone()
                .max_by(|i, j| y(*i).total_cmp(&y(*j)))
                .unwrap();
            let lo = chunk.min_by(|i, j| y(*i).total_cmp(&y(*j))).unwrap();
            assert_eq!(high[b].1, y(hi), "bucket {b}");
            assert_eq!(low[b].1, y(lo), "bucket {b}");
        }
        assert!(high.iter().any(|p| *p == (123_457.0, y(123_457))));
        let band = Band {
            name: "envelope".into(),
            upper: high,
            lower: low,
            colour: 0,
            opacity: 0.4,
        };
        let p = lines_and_bands("long", "time (s)", "y", &[], &[band]).unwrap();
        assert!(
            p.svg.contains("envelope") && p.svg.len() < 200_000,
            "{} bytes",
            p.svg.len()
        );
    }
}
