//! Figures a reader can read, drawn with plotters and the DejaVu Sans font
//! the project ships (`pipeline/assets/`, so no system fonts are needed):
//! grouped bars with axes, a legend and 95% intervals as error bars; lines
//! with interval bands (both as PNG and, beside it, SVG for papers); top-down
//! maps with the navigable floor, room outlines and names, the goal
//! instances, every path, a legend and a scale bar (PNG).

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{Result, anyhow};
use homeseek_experiment::{Method, StoreyView, TrajectoryMap};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::render::write_png;

/// The shipped font (DejaVu Sans, Bitstream Vera licence beside it).
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The family every figure's text uses.
const SANS: &str = "sans-serif";

/// Registers the shipped font once per process.
fn fonts() -> Result<()> {
    static DONE: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(SANS, FontStyle::Normal, FONT)
            .map_err(|_| "the shipped font DejaVuSans.ttf does not parse".to_string())
    })
    .clone()
    .map_err(|e| anyhow!(e))
}

/// A method's colour in every figure.
pub fn colour(m: Method) -> [u8; 3] {
    match m {
        Method::IlShortestPath => [214, 39, 40],
        Method::IlExplorer => [31, 119, 180],
        Method::ShortestPathDemonstrator => [255, 127, 14],
        Method::ExplorerDemonstrator => [44, 160, 44],
    }
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// A plotters error as an error naming the figure.
fn drawing<T, E: std::fmt::Display>(r: std::result::Result<T, E>, path: &Path) -> Result<T> {
    r.map_err(|e| anyhow!("drawing {}: {e}", path.display()))
}

/// Fills `backend` white, draws on it and presents it; then makes sure
/// `path`'s folder exists for the caller to write into.
fn canvas<DB: DrawingBackend>(
    backend: DB,
    path: &Path,
    draw: impl FnOnce(&DrawingArea<DB, Shift>) -> Result<()>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    fonts()?;
    let root = backend.into_drawing_area();
    drawing(root.fill(&WHITE), path)?;
    draw(&root)?;
    drawing(root.present(), path)?;
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)
            .map_err(|e| anyhow!("creating {}: {e}", parent.display()))?;
    }
    Ok(())
}

/// Draws on a white `w × h` canvas and writes it as an RGB PNG.
fn png(
    path: &Path,
    (w, h): (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<()>,
) -> Result<()> {
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    canvas(BitMapBackend::with_buffer(&mut buf, (w, h)), path, draw)?;
    write_png(path, w, h, png::ColorType::Rgb, png::BitDepth::Eight, &buf)
}

/// Draws on a white `w × h` canvas and writes it as SVG (text as text, in
/// the viewer's sans-serif).
fn svg(
    path: &Path,
    (w, h): (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<()>,
) -> Result<()> {
    let mut text = String::new();
    canvas(SVGBackend::with_string(&mut text, (w, h)), path, draw)?;
    // Written beside and renamed, so that a reader never sees half a file.
    let part = path.with_extension("svg.part");
    std::fs::write(&part, text).map_err(|e| anyhow!("writing {}: {e}", part.display()))?;
    std::fs::rename(&part, path).map_err(|e| anyhow!("writing {}: {e}", path.display()))
}

/// A chart drawn the same way on any plotters backend.
trait Chart {
    /// Draws on `root`; errors name `path`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, path: &Path) -> Result<()>
    where
        DB::ErrorType: 'static;
}

/// `chart` as a PNG at `path` and as SVG beside it (`.svg`).
fn save_chart(chart: &impl Chart, path: &Path, size: (u32, u32)) -> Result<()> {
    png(path, size, |root| chart.draw(root, path))?;
    svg(&path.with_extension("svg"), size, |root| {
        chart.draw(root, path)
    })
}

/// One series of a bar chart: a bar per group, each with an optional
/// interval drawn as an error bar.
pub struct BarSeries {
    /// The legend's label.
    pub label: String,
    /// Its colour.
    pub colour: [u8; 3],
    /// `(value, interval)` per group.
    pub values: Vec<(f64, Option<[f64; 2]>)>,
}

/// A grouped bar chart.
pub struct Bars {
    /// The title above the plot.
    pub title: String,
    /// The groups' names along the x axis.
    pub groups: Vec<String>,
    /// The x axis' name.
    pub x_label: String,
    /// The y axis' name, with its unit.
    pub y_label: String,
    /// The y axis' top (its bottom is 0).
    pub y_max: f64,
    /// The series, a bar each per group.
    pub series: Vec<BarSeries>,
}

impl Bars {
    /// Draws the chart into `path` (PNG, `size` pixels) and into the same
    /// name with `.svg`.
    pub fn save(&self, path: &Path, size: (u32, u32)) -> Result<()> {
        save_chart(self, path, size)
    }
}

impl Chart for Bars {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, path: &Path) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        {
            let n = self.groups.len().max(1) as f64;
            let k = self.series.len().max(1) as f64;
            let top = self.y_max.max(1e-9);
            let mut chart = drawing(
                ChartBuilder::on(root)
                    .caption(&self.title, (SANS, 18))
                    .margin(12)
                    .x_label_area_size(44)
                    .y_label_area_size(56)
                    // Headroom above the bars for the legend.
                    .build_cartesian_2d(0f64..n, 0f64..top * if k > 1.0 { 1.4 } else { 1.08 }),
                path,
            )?;
            drawing(
                chart
                    .configure_mesh()
                    .disable_x_mesh()
                    .light_line_style(WHITE)
                    .x_labels(0)
                    .x_desc(&self.x_label)
                    .y_desc(&self.y_label)
                    .label_style((SANS, 13))
                    .axis_desc_style((SANS, 14))
                    .draw(),
                path,
            )?;
            let width = 0.8 / k;
            for (s, series) in self.series.iter().enumerate() {
                let c = rgb(series.colour);
                let x0 = |g: usize| g as f64 + 0.1 + s as f64 * width;
                drawing(
                    chart.draw_series(series.values.iter().enumerate().map(|(g, (v, _))| {
                        Rectangle::new([(x0(g), 0.0), (x0(g) + width * 0.92, *v)], c.filled())
                    })),
                    path,
                )?
                .label(series.label.clone())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
                drawing(
                    chart.draw_series(series.values.iter().enumerate().filter_map(
                        |(g, (v, ci))| {
                            ci.map(|[lo, hi]| {
                                ErrorBar::new_vertical(
                                    x0(g) + width * 0.46,
                                    lo,
                                    *v,
                                    hi,
                                    BLACK.stroke_width(1),
                                    6,
                                )
                            })
                        },
                    )),
                    path,
                )?;
            }
            if self.series.len() > 1 {
                drawing(
                    chart
                        .configure_series_labels()
                        .position(SeriesLabelPosition::UpperRight)
                        .background_style(WHITE.mix(0.85))
                        .border_style(BLACK)
                        .label_font((SANS, 12))
                        .draw(),
                    path,
                )?;
            }
            // The groups' names under the axis, centred on each group.
            let style = TextStyle::from((SANS, 13).into_font())
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Top));
            for (g, name) in self.groups.iter().enumerate() {
                let (px, py) = chart.backend_coord(&(g as f64 + 0.5, 0.0));
                drawing(
                    root.draw(&Text::new(name.clone(), (px, py + 6), style.clone())),
                    path,
                )?;
            }
            Ok(())
        }
    }
}

/// One line of a line chart, with an optional interval band.
pub struct LineSeries {
    /// The legend's label.
    pub label: String,
    /// Its colour.
    pub colour: [u8; 3],
    /// `(x, y, interval)` in x order.
    pub points: Vec<(f64, f64, Option<[f64; 2]>)>,
}

/// A line chart (success against dataset size).
pub struct Lines {
    /// The title above the plot.
    pub title: String,
    /// The x axis' name, with its unit.
    pub x_label: String,
    /// The y axis' name, with its unit.
    pub y_label: String,
    /// The y axis' top (its bottom is 0).
    pub y_max: f64,
    /// The lines.
    pub series: Vec<LineSeries>,
}

impl Lines {
    /// Draws the chart into `path` (PNG, `size` pixels) and into the same
    /// name with `.svg`.
    pub fn save(&self, path: &Path, size: (u32, u32)) -> Result<()> {
        save_chart(self, path, size)
    }
}

impl Chart for Lines {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, path: &Path) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        {
            let xs = self
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0));
            let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
            let (lo, hi) = if lo < hi {
                (lo, hi)
            } else {
                (0.0, lo.max(1.0))
            };
            let pad = 0.05 * (hi - lo);
            let mut chart = drawing(
                ChartBuilder::on(root)
                    .caption(&self.title, (SANS, 18))
                    .margin(12)
                    .x_label_area_size(44)
                    .y_label_area_size(56)
                    .build_cartesian_2d(lo - pad..hi + pad, 0f64..self.y_max.max(1e-9) * 1.08),
                path,
            )?;
            drawing(
                chart
                    .configure_mesh()
                    .light_line_style(WHITE)
                    .x_desc(&self.x_label)
                    .y_desc(&self.y_label)
                    .label_style((SANS, 13))
                    .axis_desc_style((SANS, 14))
                    .draw(),
                path,
            )?;
            for s in &self.series {
                let c = rgb(s.colour);
                let band: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .filter_map(|(x, _, ci)| ci.map(|[_, hi]| (*x, hi)))
                    .chain(
                        s.points
                            .iter()
                            .rev()
                            .filter_map(|(x, _, ci)| ci.map(|[lo, _]| (*x, lo))),
                    )
                    .collect();
                if band.len() >= 4 {
                    drawing(
                        chart
                            .draw_series(std::iter::once(Polygon::new(band, c.mix(0.18).filled()))),
                        path,
                    )?;
                }
                drawing(
                    chart.draw_series(plotters::series::LineSeries::new(
                        s.points.iter().map(|(x, y, _)| (*x, *y)),
                        c.stroke_width(2),
                    )),
                    path,
                )?
                .label(s.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 14, y)], c.stroke_width(2))
                });
                drawing(
                    chart.draw_series(
                        s.points
                            .iter()
                            .map(|(x, y, _)| Circle::new((*x, *y), 3, c.filled())),
                    ),
                    path,
                )?;
            }
            drawing(
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperLeft)
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .label_font((SANS, 12))
                    .draw(),
                path,
            )?;
            Ok(())
        }
    }
}

/// A top-down map of one episode: the navigable floor (grey), each room's
/// outline and name, the goals (gold squares, named in the legend by
/// `goals`), the start (black circle), every path in its colour (the first
/// widest, under the others), a legend, axes in metres and a 1 m scale bar.
/// A home of several storeys gets a panel per storey the episode reaches,
/// the start's first, each with what lies on that storey.
pub fn top_down_map(
    path: &Path,
    m: &TrajectoryMap,
    paths: &[(Method, [u8; 3])],
    goals: &str,
) -> Result<()> {
    let panel = |v: &StoreyView| {
        let map = &v.map;
        let (wm, hm) = (map.size[0] as f32 * map.cell, map.size[1] as f32 * map.cell);
        // Pixels per metre chosen so that the map is about 640 pixels wide.
        let ppm = (640.0 / wm.max(1.0)).clamp(20.0, 120.0);
        ((wm * ppm) as u32 + 90, (hm * ppm) as u32 + 110)
    };
    let (w, h) = m
        .storeys
        .iter()
        .map(panel)
        .fold((0, 0), |(a, b), (c, d)| (a.max(c), b.max(d)));
    let n = m.storeys.len().max(1);
    // The storey each point is on: the highest floor at most 0.5 m above it.
    let floors: Vec<f32> = m.storeys.iter().map(|v| v.map.floors[0]).collect();
    let on = move |y: f32| {
        (0..floors.len())
            .filter(|&i| floors[i] - 0.5 <= y)
            .max_by(|&a, &b| floors[a].total_cmp(&floors[b]))
            .unwrap_or(0)
    };
    png(path, (w * n as u32, h), |root| {
        for (i, (area, view)) in root.split_evenly((1, n)).iter().zip(&m.storeys).enumerate() {
            storey_panel(area, m, view, i, &on, paths, goals, path)?;
        }
        Ok(())
    })
}

/// Panel `index` of [`top_down_map`]: storey `view`, with the points that
/// `on` puts on it; the legend goes in the start's panel.
#[allow(clippy::too_many_arguments)]
fn storey_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    m: &TrajectoryMap,
    view: &StoreyView,
    index: usize,
    on: &dyn Fn(f32) -> usize,
    paths: &[(Method, [u8; 3])],
    goals: &str,
    path: &Path,
) -> Result<()> {
    let map = &view.map;
    let [cols, rows] = map.size;
    let (x0, z0) = (map.origin[0], map.origin[1]);
    let (x1, z1) = (x0 + cols as f32 * map.cell, z0 + rows as f32 * map.cell);
    let caption = if m.storeys.len() > 1 {
        format!(
            "{} episode {}: {}",
            m.scene,
            m.episode,
            storey_name(view.level)
        )
    } else {
        format!("{} episode {}", m.scene, m.episode)
    };
    let mut chart = drawing(
        ChartBuilder::on(root)
            .caption(caption, (SANS, 16))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(44)
            // z grows downward, as Habitat's top-down maps show it.
            .build_cartesian_2d(x0..x1, z1..z0),
        path,
    )?;
    drawing(
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("z (m)")
            .label_style((SANS, 11))
            .axis_desc_style((SANS, 12))
            .draw(),
        path,
    )?;
    let floor = RGBColor(222, 222, 222);
    let cells = (0..rows).flat_map(|r| (0..cols).map(move |q| (r, q)));
    drawing(
        chart.draw_series(
            cells
                .filter(|&(r, q)| map.navigable[r * cols + q])
                .map(|(r, q)| {
                    let (x, z) = (x0 + q as f32 * map.cell, z0 + r as f32 * map.cell);
                    Rectangle::new([(x, z), (x + map.cell, z + map.cell)], floor.filled())
                }),
        ),
        path,
    )?;
    let wall = RGBColor(90, 90, 90);
    drawing(
        chart.draw_series(view.rooms.iter().map(|room| {
            Rectangle::new(
                [(room.min[0], room.min[1]), (room.max[0], room.max[1])],
                wall.stroke_width(2),
            )
        })),
        path,
    )?;
    let label = TextStyle::from((SANS, 12).into_font())
        .color(&RGBColor(70, 70, 70))
        .pos(Pos::new(HPos::Center, VPos::Center));
    drawing(
        chart.draw_series(view.rooms.iter().map(|room| {
            let c = (
                0.5 * (room.min[0] + room.max[0]),
                0.5 * (room.min[1] + room.max[1]),
            );
            Text::new(room.name.clone(), c, label.clone())
        })),
        path,
    )?;
    let legend = index == 0;
    for (k, (method, c)) in paths.iter().enumerate() {
        let c = rgb(*c);
        let width = if k == 0 { 5 } else { 2 };
        // The path's stretches on this storey, each drawn on its own.
        let points = &m.paths[*method];
        let mut runs: Vec<Vec<(f32, f32)>> = Vec::new();
        let mut was_here = false;
        for p in points {
            let here = on(p[1]) == index;
            if here {
                if !was_here {
                    runs.push(Vec::new());
                }
                runs.last_mut().expect("pushed").push((p[0], p[2]));
            }
            was_here = here;
        }
        for (r, run) in runs.into_iter().enumerate() {
            let series = drawing(
                chart.draw_series(plotters::series::LineSeries::new(
                    run,
                    c.stroke_width(width),
                )),
                path,
            )?;
            if legend && r == 0 {
                series.label(method.label()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 14, y)], c.stroke_width(3))
                });
            }
        }
    }
    let gold = RGBColor(230, 180, 0);
    let series = drawing(
        chart.draw_series(m.goals.iter().filter(|g| on(g[1]) == index).map(|g| {
            Rectangle::new(
                [(g[0] - 0.12, g[2] - 0.12), (g[0] + 0.12, g[2] + 0.12)],
                gold.filled(),
            )
        })),
        path,
    )?;
    if legend {
        series
            .label(goals)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], gold.filled()));
    }
    if index == 0 {
        drawing(
            chart.draw_series(std::iter::once(Circle::new(
                (m.start[0], m.start[2]),
                6,
                BLACK.filled(),
            ))),
            path,
        )?
        .label("start")
        .legend(|(x, y)| Circle::new((x + 5, y), 5, BLACK.filled()));
        drawing(
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((SANS, 11))
                .draw(),
            path,
        )?;
    }
    // A 1 m scale bar in the lower left corner.
    let (bx, bz) = (x0 + 0.3, z1 - 0.3);
    drawing(
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(bx, bz), (bx + 1.0, bz)],
            BLACK.stroke_width(3),
        ))),
        path,
    )?;
    // The chart's pixel, in the panel's own coordinates.
    let (px, py) = chart.backend_coord(&(bx + 0.5, bz));
    let (ox, oy) = root.get_base_pixel();
    drawing(
        root.draw(&Text::new(
            "1 m",
            (px - ox, py - oy - 6),
            TextStyle::from((SANS, 12).into_font())
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Bottom)),
        )),
        path,
    )?;
    Ok(())
}

/// "ground floor", "first floor", ... for storey `level`.
fn storey_name(level: usize) -> String {
    match level {
        0 => "ground floor".into(),
        1 => "first floor".into(),
        2 => "second floor".into(),
        n => format!("storey {n}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The PNG's pixels, `(width, height, rgb)`.
    fn read(path: &Path) -> (usize, usize, Vec<u8>) {
        let decoder =
            png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        (info.width as usize, info.height as usize, buf)
    }

    /// Dark pixels in rows `rows` (text and lines are drawn in black or grey).
    fn dark(img: &(usize, usize, Vec<u8>), rows: std::ops::Range<usize>) -> usize {
        let (w, _, px) = img;
        rows.flat_map(|y| (0..*w).map(move |x| (y, x)))
            .filter(|(y, x)| px[(y * w + x) * 3..][..3].iter().all(|c| *c < 100))
            .count()
    }

    #[test]
    fn bars_draw_text_axes_and_bars_in_their_colours() {
        let dir = std::env::temp_dir().join(format!("homeseek-figures-{}", std::process::id()));
        let path = dir.join("bars.png");
        Bars {
            title: "Success on unseen homes".into(),
            groups: vec!["success".into(), "SPL".into()],
            x_label: "measure".into(),
            y_label: "share".into(),
            y_max: 1.0,
            series: vec![BarSeries {
                label: "IL on explorer demonstrations".into(),
                colour: colour(Method::IlExplorer),
                values: vec![(0.5, Some([0.3, 0.7])), (0.25, None)],
            }],
        }
        .save(&path, (400, 300))
        .unwrap();
        let img = read(&path);
        assert_eq!((img.0, img.1), (400, 300));
        // The SVG beside it: the same chart, its text as text.
        let svg = std::fs::read_to_string(path.with_extension("svg")).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        let texts: Vec<&str> = svg
            .split("<text")
            .skip(1)
            .filter_map(|t| t.split_once('>')?.1.split_once("</text>"))
            .map(|(inner, _)| inner.trim())
            .collect();
        for text in ["Success on unseen homes", "SPL", "share", "measure"] {
            assert!(texts.contains(&text), "no {text:?} among {texts:?}");
        }
        assert!(svg.contains("#1F77B4"), "no bar in the series' colour");
        // The title's glyphs: dark pixels in the top band, where nothing
        // but the title is drawn.
        assert!(dark(&img, 0..28) > 50, "no title text");
        // The bar's colour fills part of the plot.
        let blue = img.2.chunks(3).filter(|p| *p == [31, 119, 180]).count();
        assert!(blue > 1000, "{blue} blue pixels");
        std::fs::remove_dir_all(&dir).ok();
    }

    /// Pixels of exactly colour `c` in columns `cols`.
    fn coloured(img: &(usize, usize, Vec<u8>), c: [u8; 3], cols: std::ops::Range<usize>) -> usize {
        let (w, h, px) = img;
        (0..*h)
            .flat_map(|y| cols.clone().map(move |x| (y, x)))
            .filter(|(y, x)| px[(y * w + x) * 3..][..3] == c)
            .count()
    }

    #[test]
    fn a_map_of_two_storeys_has_a_panel_per_storey_with_what_is_on_it() {
        use homeseek_experiment::PerMethod;
        use homeseek_geometry::procgen::{HomeParams, generate_home};
        use homeseek_tasks::{SceneContext, TaskConfig};
        let params = HomeParams {
            rooms: 4,
            storeys: 2,
            ..HomeParams::default()
        };
        let mut config = TaskConfig::objectnav();
        config.sensor.rgb = false;
        config.sensor.depth = false;
        let ctx = SceneContext::new(generate_home(&params, 8).unwrap(), &config).unwrap();
        let (down, up) = (ctx.scene.levels[0].floor_y, ctx.scene.levels[1].floor_y);
        let room = |level: u32| {
            let r = ctx.scene.rooms.iter().find(|r| r.level == level).unwrap();
            r.aabb.center()
        };
        let (a, b) = (room(0), room(1));
        // The shortest-path demonstrator's path walks downstairs only, the
        // explorer's goes on upstairs.
        let below = vec![[a.x, down, a.z], [a.x + 1.0, down, a.z]];
        let mut above = below.clone();
        above.extend([[b.x, up, b.z], [b.x + 1.0, up, b.z + 0.5]]);
        let paths = PerMethod::from_fn(|m| {
            if m == Method::ExplorerDemonstrator {
                above.clone()
            } else {
                below.clone()
            }
        });
        let heights = paths.iter().flat_map(|(_, p)| p.iter().map(|q| q[1]));
        let m = TrajectoryMap {
            figure: String::new(),
            scene: "two".into(),
            episode: "0".into(),
            storeys: StoreyView::of_episode(&ctx, down, heights).unwrap(),
            start: [a.x, down, a.z],
            goals: vec![[b.x, up + 0.5, b.z]],
            paths,
        };
        assert_eq!(
            m.storeys.iter().map(|v| v.level).collect::<Vec<_>>(),
            [0, 1]
        );
        let dir = std::env::temp_dir().join(format!("homeseek-storeys-{}", std::process::id()));
        let path = dir.join("map.png");
        let sp = colour(Method::ShortestPathDemonstrator);
        let ex = colour(Method::ExplorerDemonstrator);
        let gold = [230, 180, 0];
        top_down_map(
            &path,
            &m,
            &[
                (Method::ShortestPathDemonstrator, sp),
                (Method::ExplorerDemonstrator, ex),
            ],
            "goals",
        )
        .unwrap();
        let img = read(&path);
        let half = img.0 / 2;
        // Downstairs: both paths (and the legend); upstairs: the explorer's
        // path and the goal, never the other path.
        assert!(coloured(&img, sp, 0..half) > 20);
        assert_eq!(coloured(&img, sp, half..img.0), 0);
        assert!(coloured(&img, ex, half..img.0) > 20);
        assert!(coloured(&img, gold, half..img.0) > 20);
        // One storey: one panel, half as wide.
        let one = TrajectoryMap {
            storeys: StoreyView::of_episode(&ctx, down, std::iter::once(down)).unwrap(),
            ..m
        };
        top_down_map(
            &path,
            &one,
            &[(Method::ShortestPathDemonstrator, sp)],
            "goals",
        )
        .unwrap();
        assert_eq!(read(&path).0, half);
        std::fs::remove_dir_all(&dir).ok();
    }
}
