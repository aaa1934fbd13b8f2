//! PNG figures for validation reports: line/point plots with labelled axes, and pictures of a
//! particle set coloured by a field. Drawn with plotters into an RGB buffer and written by the
//! `image` crate; text uses the Ubuntu Light font that egui ships (epaint_default_fonts).

use plotters::prelude::*;
use std::path::Path;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    Line,
    Points,
    LinePoints,
}

/// One labelled series of (x, y) points.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
}

impl Series {
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        Self {
            label: label.into(),
            points,
            style,
        }
    }
}

/// A 2-D plot: axis labels carry their units, e.g. "depth of cut (µm)".
#[derive(Debug, Clone, Default)]
pub struct Plot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub series: Vec<Series>,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The embedded font is a valid TrueType file; a failure here would be a build defect.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

fn save(buf: Vec<u8>, (w, h): (u32, u32), path: &Path) -> Result<(), String> {
    let img = image::RgbImage::from_raw(w, h, buf)
        .ok_or_else(|| format!("{}: image buffer has the wrong size", path.display()))?;
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    // Written next to the target and renamed, so a failed write leaves no half image.
    let partial = path.with_extension("png.partial");
    img.save_with_format(&partial, image::ImageFormat::Png)
        .map_err(|e| format!("{}: {e}", partial.display()))?;
    std::fs::rename(&partial, path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Whether a point can be placed on the plot's axes (finite, and x > 0 on a log axis).
fn plotted(plot: &Plot, p: &(f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite() && (!plot.log_x || p.0 > 0.0)
}

fn bounds(plot: &Plot) -> ((f64, f64), (f64, f64)) {
    let pts = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| plotted(plot, p));
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let pad = |a: f64, b: f64, log: bool| {
        if log {
            (a / 1.5, b * 1.5)
        } else if b - a <= 1e-300 {
            (a - 0.5 * a.abs().max(1e-12), b + 0.5 * b.abs().max(1e-12))
        } else {
            (a - 0.05 * (b - a), b + 0.05 * (b - a))
        }
    };
    (pad(x0, x1, plot.log_x), pad(y0.min(0.0), y1, false))
}

/// The corner of the plot area whose legend box would cover the fewest data: points, and
/// lines sampled along their segments (upper right first on a tie). The box's size is
/// estimated from the labels (about 8 px a character, 22 px a row) against the plot area.
fn legend_corner(
    plot: &Plot,
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
    size: (u32, u32),
) -> SeriesLabelPosition {
    let (area_w, area_h) = (
        (size.0 as f64 - 110.0).max(50.0),
        (size.1 as f64 - 110.0).max(50.0),
    );
    let longest = plot.series.iter().map(|s| s.label.chars().count()).max();
    let box_w = ((longest.unwrap_or(0) as f64 * 8.0 + 50.0) / area_w).min(0.9);
    let box_h = ((plot.series.len() as f64 * 22.0 + 14.0) / area_h).min(0.9);
    let u = |x: f64| {
        if plot.log_x {
            (x.ln() - x0.ln()) / (x1.ln() - x0.ln())
        } else {
            (x - x0) / (x1 - x0)
        }
    };
    let v = |y: f64| (y - y0) / (y1 - y0);
    let mut data = Vec::new();
    for s in &plot.series {
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter(|p| plotted(plot, p))
            .map(|&(x, y)| (u(x), v(y)))
            .collect();
        data.extend(pts.iter().copied());
        if matches!(s.style, Style::Line | Style::LinePoints) {
            for w in pts.windows(2) {
                data.extend((1..20).map(|k| {
                    let f = k as f64 / 20.0;
                    (
                        w[0].0 + f * (w[1].0 - w[0].0),
                        w[0].1 + f * (w[1].1 - w[0].1),
                    )
                }));
            }
        }
    }
    // Each corner's box (u and v ranges), in order of preference; the first with the fewest
    // data under it wins.
    let side = |far: bool, size: f64| if far { (1.0 - size, 1.0) } else { (0.0, size) };
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for (corner, right, upper) in [
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::LowerLeft, false, false),
    ] {
        let ((a, b), (c, d)) = (side(right, box_w), side(upper, box_h));
        let n = data
            .iter()
            .filter(|&&(x, y)| x >= a && x <= b && y >= c && y <= d)
            .count();
        if n < best.0 {
            best = (n, corner);
        }
    }
    best.1
}

/// Write `plot` as a PNG of `size` pixels.
pub fn write_plot(plot: &Plot, path: &Path, size: (u32, u32)) -> Result<(), String> {
    register_font();
    let mut buf = vec![255u8; (size.0 * size.1 * 3) as usize];
    let ((x0, x1), (y0, y1)) = bounds(plot);
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| format!("{}: drawing failed: {e}", path.display());
        root.fill(&WHITE).map_err(err)?;
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(plot.x_label.as_str())
                    .y_desc(plot.y_label.as_str())
                    .label_style(("sans-serif", 15))
                    .axis_desc_style(("sans-serif", 17))
                    .draw()
                    .map_err(err)?;
                for (k, s) in plot.series.iter().enumerate() {
                    let c = PALETTE[k % PALETTE.len()];
                    let pts: Vec<(f64, f64)> = s
                        .points
                        .iter()
                        .copied()
                        .filter(|p| p.0.is_finite() && p.1.is_finite())
                        .collect();
                    if matches!(s.style, Style::Line | Style::LinePoints) {
                        chart
                            .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                            .map_err(err)?
                            .label(s.label.as_str())
                            .legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                            });
                    }
                    if matches!(s.style, Style::Points | Style::LinePoints) {
                        let a = chart
                            .draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))
                            .map_err(err)?;
                        if s.style == Style::Points {
                            a.label(s.label.as_str())
                                .legend(move |(x, y)| Circle::new((x + 9, y), 4, c.filled()));
                        }
                    }
                }
                chart
                    .configure_series_labels()
                    .position(legend_corner(plot, ((x0, x1), (y0, y1)), size))
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 15))
                    .draw()
                    .map_err(err)?;
            }};
        }
        let mut builder = ChartBuilder::on(&root);
        builder
            .caption(plot.title.as_str(), ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(78);
        if plot.log_x {
            draw!(builder
                .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                .map_err(err)?);
        } else {
            draw!(builder.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?);
        }
        root.present().map_err(err)?;
    }
    save(buf, size, path)
}

/// A picture of particles (positions in metres, drawn in µm) coloured by `values` over
/// `range`, each a square of side `dx`, with a colour bar labelled `field_label` (unit included).
pub struct ParticlePicture<'a> {
    pub title: String,
    pub field_label: String,
    pub positions: &'a [(f64, f64)],
    pub values: &'a [f64],
    pub range: (f64, f64),
    /// Scale from the field's SI value to the printed one (e.g. 1e-6 for Pa → MPa).
    pub print_scale: f64,
    pub dx: f64,
    /// Window in metres: ((x0, x1), (y0, y1)).
    pub window: ((f64, f64), (f64, f64)),
    /// Tool triangles projected on the picture plane (m), drawn grey over the particles.
    pub tool: Vec<[(f64, f64); 3]>,
}

/// Write a particle picture as a PNG of `size` pixels (the window keeps its aspect ratio).
pub fn write_particles(pic: &ParticlePicture, path: &Path, size: (u32, u32)) -> Result<(), String> {
    register_font();
    let mut buf = vec![255u8; (size.0 * size.1 * 3) as usize];
    let um = 1e6;
    let ((wx0, wx1), (wy0, wy1)) = pic.window;
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| format!("{}: drawing failed: {e}", path.display());
        root.fill(&WHITE).map_err(err)?;
        let (main, bar) = root.split_horizontally(size.0.saturating_sub(110));
        let mut chart = ChartBuilder::on(&main)
            .caption(pic.title.as_str(), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(wx0 * um..wx1 * um, wy0 * um..wy1 * um)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (µm)")
            .y_desc("y (µm)")
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        let (lo, hi) = pic.range;
        let span = (hi - lo).max(1e-300);
        let h = 0.5 * pic.dx * um;
        let mut order: Vec<usize> = (0..pic.positions.len()).collect();
        // Draw low values first so that bands (high values) stay visible where squares overlap.
        order.sort_by(|&a, &b| pic.values[a].total_cmp(&pic.values[b]));
        chart
            .draw_series(order.into_iter().filter_map(|i| {
                let (x, y) = pic.positions[i];
                let (x, y) = (x * um, y * um);
                if x < wx0 * um || x > wx1 * um || y < wy0 * um || y > wy1 * um {
                    return None;
                }
                let [r, g, b] = crate::workbench::fields::colour((pic.values[i] - lo) / span);
                Some(Rectangle::new(
                    [(x - h, y - h), (x + h, y + h)],
                    RGBColor(r, g, b).filled(),
                ))
            }))
            .map_err(err)?;
        chart
            .draw_series(pic.tool.iter().map(|t| {
                Polygon::new(
                    t.iter().map(|&(x, y)| (x * um, y * um)).collect::<Vec<_>>(),
                    RGBColor(150, 150, 160).filled(),
                )
            }))
            .map_err(err)?;
        // Colour bar with its range and the field's unit.
        let (_, bh) = bar.dim_in_pixel();
        let top = 40i32;
        let bottom = bh as i32 - 50;
        let steps = (bottom - top).max(1);
        for k in 0..steps {
            let t = 1.0 - k as f64 / steps as f64;
            let [r, g, b] = crate::workbench::fields::colour(t);
            bar.draw(&Rectangle::new(
                [(10, top + k), (34, top + k + 1)],
                RGBColor(r, g, b).filled(),
            ))
            .map_err(err)?;
        }
        let style = ("sans-serif", 14).into_font();
        let fmt = |v: f64| format!("{:.3}", v * pic.print_scale);
        bar.draw_text(&fmt(hi), &style.color(&BLACK), (38, top - 6))
            .map_err(err)?;
        bar.draw_text(&fmt(lo), &style.color(&BLACK), (38, bottom - 8))
            .map_err(err)?;
        for (k, line) in pic.field_label.split(' ').enumerate() {
            bar.draw_text(line, &style.color(&BLACK), (4, bottom + 8 + 15 * k as i32))
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    save(buf, size, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The legend goes to a corner free of data: the forces-against-depth plot of the seed 001
    /// report put it over the deepest cut's normal force (upper right).
    #[test]
    fn the_legend_goes_where_it_covers_no_data() {
        let series = |pts: Vec<(f64, f64)>| Plot {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            log_x: false,
            series: vec![
                Series::new("F_n swarf", pts, Style::LinePoints),
                Series::new(
                    "F_c seed 001 SPH",
                    vec![(200.0, 0.0), (1500.0, 0.14)],
                    Style::LinePoints,
                ),
            ],
        };
        let corner = |p: &Plot| format!("{:?}", legend_corner(p, bounds(p), (800, 520)));
        let rising = series(vec![
            (200.0, 0.42),
            (500.0, 1.33),
            (1000.0, 3.18),
            (1500.0, 3.01),
        ]);
        assert_eq!(corner(&rising), "UpperLeft");
        let falling = series(vec![
            (200.0, 3.0),
            (500.0, 1.3),
            (1000.0, 0.4),
            (1500.0, 0.2),
        ]);
        assert_eq!(corner(&falling), "UpperRight");
    }

    #[test]
    fn a_plot_and_a_picture_are_written_and_not_blank() {
        let dir = crate::io::scratch_dir::ScratchDir::new("plot");
        let plot = Plot {
            title: "test".into(),
            x_label: "x (m)".into(),
            y_label: "y (N)".into(),
            log_x: true,
            series: vec![
                Series::new(
                    "a",
                    vec![(0.1, 1.0), (1.0, 2.0), (10.0, 1.5)],
                    Style::LinePoints,
                ),
                Series::new("b", vec![(0.5, 0.5)], Style::Points),
            ],
        };
        let p = dir.join("plot.png");
        write_plot(&plot, &p, (400, 300)).unwrap();
        let img = image::open(&p).unwrap().to_rgb8();
        let coloured = img
            .pixels()
            .filter(|px| px.0 == [31, 119, 180] || px.0 == [214, 39, 40])
            .count();
        assert!(coloured > 50, "series not drawn: {coloured} pixels");
        let pos: Vec<(f64, f64)> = (0..100)
            .map(|i| ((i % 10) as f64 * 1e-6, (i / 10) as f64 * 1e-6))
            .collect();
        let vals: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let pic = ParticlePicture {
            title: "particles".into(),
            field_label: "plastic strain (-)".into(),
            positions: &pos,
            values: &vals,
            range: (0.0, 99.0),
            print_scale: 1.0,
            dx: 1e-6,
            window: ((-1e-6, 10e-6), (-1e-6, 10e-6)),
            tool: vec![[(0.0, 0.0), (2e-6, 0.0), (0.0, 2e-6)]],
        };
        let q = dir.join("pic.png");
        write_particles(&pic, &q, (500, 400)).unwrap();
        let img = image::open(&q).unwrap().to_rgb8();
        let red = img
            .pixels()
            .filter(|px| px.0[0] > 180 && px.0[1] < 60)
            .count();
        assert!(red > 100, "high values not drawn: {red} pixels");
        assert!(!dir.join("pic.png.partial").exists());
    }
}
