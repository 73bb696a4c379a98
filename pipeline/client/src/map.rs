//! The top-down map beside a replay: the navigable floor, the goals, the
//! path walked so far and the agent as an arrow.

use homeseek_geometry::math::Point3;
use homeseek_tasks::TopDownMap;

/// An RGBA image.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major RGBA, top row first.
    pub rgba: Vec<u8>,
}

const FLOOR: [u8; 3] = [236, 232, 222];
const WALL: [u8; 3] = [58, 63, 74];
const PATH: [u8; 3] = [37, 99, 235];
const GOAL: [u8; 3] = [22, 163, 74];
const AGENT: [u8; 3] = [220, 38, 38];

/// Draws `map` (one pixel per cell, +x right, +z down as Habitat's maps;
/// of a map of several storeys, the layer of the agent's) with the
/// `goals`, the `path` and the agent at `agent` facing `yaw`.
///
/// ```
/// use homeseek_client::map_image;
/// use homeseek_geometry::math::Point3;
/// use homeseek_tasks::TopDownMap;
/// let map = TopDownMap { cell: 0.1, origin: [0.0, 0.0], size: [20, 10],
///     navigable: vec![true; 200], navigable_cells: 200, floors: vec![0.0], heights: vec![] };
/// let img = map_image(&map, &[], &[Point3::new(0.5, 0.0, 0.5)], (Point3::new(1.0, 0.0, 0.5), 0.0));
/// assert_eq!((img.width, img.height), (20, 10));
/// assert_eq!(img.rgba.len(), 20 * 10 * 4);
/// // Two storeys, floor only upstairs: the agent's storey is drawn.
/// let two = TopDownMap {
///     navigable: [vec![false; 200], vec![true; 200]].concat(),
///     floors: vec![0.0, 3.0],
///     heights: vec![3.0; 400],
///     ..map.clone()
/// };
/// let up = map_image(&two, &[], &[], (Point3::new(1.0, 3.0, 0.5), 0.0));
/// let down = map_image(&two, &[], &[], (Point3::new(1.0, 0.0, 0.5), 0.0));
/// assert_eq!((up.rgba.len(), down.rgba.len()), (800, 800));
/// assert_eq!(up.rgba[..4], img.rgba[..4]);
/// assert_ne!(up.rgba[..4], down.rgba[..4]);
/// ```
pub fn map_image(
    map: &TopDownMap,
    goals: &[Point3],
    path: &[Point3],
    agent: (Point3, f32),
) -> Image {
    let [w, h] = map.size;
    // A map of several storeys: the layer of the storey the agent is on.
    let layer = map.layer_at_height(agent.0.y);
    let cells = map
        .navigable
        .get(layer * w * h..(layer + 1) * w * h)
        .unwrap_or(&map.navigable);
    let mut px: Vec<[u8; 3]> = cells
        .iter()
        .map(|&n| if n { FLOOR } else { WALL })
        .collect();
    let dot = |px: &mut Vec<[u8; 3]>, x: f32, z: f32, r: i64, c: [u8; 3]| {
        let Some((cx, cz)) = map.cell_of(x, z) else {
            return;
        };
        for dz in -r..=r {
            for dx in -r..=r {
                if dx * dx + dz * dz > r * r {
                    continue;
                }
                let (x, z) = (cx as i64 + dx, cz as i64 + dz);
                if (0..w as i64).contains(&x) && (0..h as i64).contains(&z) {
                    px[z as usize * w + x as usize] = c;
                }
            }
        }
    };
    for g in goals {
        dot(&mut px, g.x, g.z, 1, GOAL);
    }
    // The path as line segments sampled every half cell.
    for seg in path.windows(2) {
        let (a, b) = (seg[0], seg[1]);
        let len = ((b.x - a.x).powi(2) + (b.z - a.z).powi(2)).sqrt();
        let n = ((len / (map.cell * 0.5)).ceil() as usize).clamp(1, 10_000);
        for k in 0..=n {
            let t = k as f32 / n as f32;
            dot(
                &mut px,
                a.x + t * (b.x - a.x),
                a.z + t * (b.z - a.z),
                1,
                PATH,
            );
        }
    }
    // The agent: a disc and a nose along its heading (−Z at yaw 0).
    let (p, yaw) = agent;
    dot(&mut px, p.x, p.z, 4, AGENT);
    for k in 1..=8 {
        let d = k as f32 * map.cell;
        dot(&mut px, p.x - d * yaw.sin(), p.z - d * yaw.cos(), 1, AGENT);
    }
    Image {
        width: w as u32,
        height: h as u32,
        rgba: px.iter().flat_map(|c| [c[0], c[1], c[2], 255]).collect(),
    }
}
