//! Sight coverage as Habitat-Web counts it, on maps small enough to count
//! by hand: the border left out of the floor, the drawn goals and the
//! trail, and the view through what is painted over a wall.

use homeseek_geometry::Aabb;
use homeseek_geometry::math::Point3;
use homeseek_tasks::*;

/// A map of `cols` × `rows` pixels of `cell` metres from the origin,
/// navigable where `nav` says (column, row).
fn map(cols: usize, rows: usize, cell: f32, nav: impl Fn(usize, usize) -> bool) -> HabitatMap {
    let mut navigable = vec![false; cols * rows];
    for r in 0..rows {
        for c in 0..cols {
            navigable[r * cols + c] = nav(c, r);
        }
    }
    HabitatMap::from_pixels(
        [0.0, 0.0],
        [cols as f32 * cell, rows as f32 * cell],
        cell,
        [cols, rows],
        navigable,
    )
    .unwrap()
}

/// The centre of pixel (column, row) of a map of `cell`-metre pixels.
fn centre(c: usize, r: usize, cell: f32) -> Point3 {
    Point3::new((c as f32 + 0.5) * cell, 0.0, (r as f32 + 0.5) * cell)
}

/// A corridor 3 pixels wide and 20 long (rows 4-6, columns 5-24): 60
/// navigable pixels, of which the border (both long sides and both ends)
/// is 42, leaving 18, less the 5 of them under the start's square (rows
/// 1-9, columns 2-10): 13. The fog sees 29 pixels (the golden value of
/// Habitat's `reveal_fog_of_war` at the same pixel and heading), border
/// pixels among them.
#[test]
fn the_border_and_the_start_are_left_out_of_the_floor_and_counted_seen() {
    let m = map(30, 11, 0.5, |c, r| {
        (5..25).contains(&c) && (4..7).contains(&r)
    });
    assert_eq!(m.navigable().iter().filter(|&&n| n).count(), 60);
    let start = StepInfo::at_rest(centre(6, 5, 0.5), -core::f32::consts::FRAC_PI_2);
    let mut habitat = HabitatSightCoverage::new(m, HabitatDrawing::default());
    habitat.reset(&start);
    assert_eq!(habitat.floor_cells(), 13);
    // Rows 4, 5 and 6 from column 7, 6 and 6 to column 15: Habitat's line
    // starts its error term off the middle, so the two sides differ.
    assert_eq!(habitat.seen_cells(), 9 + 10 + 10);
    assert_eq!(habitat.value(), 1.0, "29 of 13, capped");
    assert!(habitat.exhaustive());
}

/// `_draw_point` slices the map as NumPy does: a square that would start
/// above the first row (or left of the first column) starts that many
/// rows from the last instead, which on any map taller than the square is
/// after its end, so nothing is drawn; on a smaller one it paints rows at
/// the bottom.
#[test]
fn a_square_off_the_top_left_edge_wraps_as_numpy_slices() {
    let floor = |m: &HabitatMap, start: Point3| {
        let mut h = HabitatSightCoverage::new(m.clone(), HabitatDrawing::default());
        h.reset(&StepInfo::at_rest(start, 0.0));
        h.floor_cells()
    };
    // 20 × 10 navigable, a ring of 56 border pixels: 144 inside.
    let m = map(22, 12, 0.5, |c, r| {
        (1..21).contains(&c) && (1..11).contains(&r)
    });
    // At row 6, column 10: rows 2-10, columns 6-14, 8 × 9 inside the ring.
    assert_eq!(floor(&m, centre(10, 6, 0.5)), 144 - 72);
    // At row 2: rows `-2 .. 7` start at row 10, after their end.
    assert_eq!(floor(&m, centre(10, 2, 0.5)), 144);
    // At column 2: columns `-2 .. 7` start at column 20.
    assert_eq!(floor(&m, centre(2, 6, 0.5)), 144);
    // Six rows: rows 1-4 navigable, 2 and 3 inside the ring (columns 2-9,
    // 16 pixels). From row 1, rows `-3 .. 6` are rows 3-5: the square
    // paints row 3's columns 2-9, and none of row 2.
    let small = map(12, 6, 0.5, |c, r| {
        (1..11).contains(&c) && (1..5).contains(&r)
    });
    assert_eq!(floor(&small, centre(6, 1, 0.5)), 16 - 8);
}

/// The fog of one look, cell by cell, against Habitat's own
/// `reveal_fog_of_war` (its supercover lines from the agent's cell, a ray
/// every 1/12 radian for a range of 12 cells) on a room with a pillar and
/// a post: `#` is not navigable, `o` what Habitat's fog revealed from the
/// start, row 4, column 16, facing -x.
#[test]
fn the_fog_of_one_look_is_habitats_cell_by_cell() {
    let golden = [
        "####################",
        "#....ooooooooo.....#",
        "#.....ooooooooo....#",
        "#.......##oooooo...#",
        "#.......##ooooooo..#",
        "#......ooooooooo...#",
        "#....oooooooooo....#",
        "#....ooooooo#o.....#",
        "#....ooooo..#......#",
        "#.....oo...........#",
        "#..................#",
        "#..................#",
        "#..................#",
        "####################",
    ];
    let at = |c: usize, r: usize| golden[r].as_bytes()[c];
    let m = map(20, 14, 0.25, |c, r| at(c, r) != b'#');
    let mut habitat = HabitatSightCoverage::new(m, HabitatDrawing::default());
    habitat.range = 3.0;
    habitat.reset(&StepInfo::at_rest(
        centre(16, 4, 0.25),
        core::f32::consts::FRAC_PI_2,
    ));
    let fog: Vec<String> = (0..14)
        .map(|r| {
            (0..20)
                .map(|c| match (at(c, r), habitat.fog()[r * 20 + c]) {
                    (b'#', _) => '#',
                    (_, true) => 'o',
                    (_, false) => '.',
                })
                .collect()
        })
        .collect();
    assert_eq!(fog, golden);
    assert_eq!(habitat.seen_cells(), 65);
}

/// The trail is drawn 4 pixels thick (along a row, as OpenCV draws it:
/// the pixels within 2 of the segment between the two pixels), over the start's square once the agent has
/// left it, and not while it stands on it; the pixels it paints are floor
/// again, and they are the occupancy coverage.
#[test]
fn the_trail_counts_the_pixels_it_crosses_as_floor() {
    // 28 × 28 navigable pixels of 0.1 m: a ring of 108 border pixels, 676
    // inside, less the start's square of 81: 595.
    let m = map(30, 30, 0.1, |c, r| {
        (1..29).contains(&c) && (1..29).contains(&r)
    });
    let mut habitat = HabitatSightCoverage::new(m, HabitatDrawing::default());
    let yaw = -core::f32::consts::FRAC_PI_2;
    let step = |n: u32, c: usize| StepInfo {
        step: n,
        action: Some(Action::MoveForward),
        ..StepInfo::at_rest(centre(c, 10, 0.1), yaw)
    };
    habitat.reset(&StepInfo::at_rest(centre(10, 10, 0.1), yaw));
    assert_eq!(habitat.floor_cells(), 595);
    // Still on the start's square (columns 6-14): no trail.
    habitat.update(&step(1, 12));
    assert_eq!((habitat.floor_cells(), habitat.occupancy()), (595, 0.0));
    // Off it, at column 18: the capsule from (10, 12) to (10, 18) of radius
    // 2 is 11 + 2 × 9 + 2 × 7 = 43 pixels, 19 of them on the start's square
    // (5 + 2 × 4 + 2 × 3), which count as floor again.
    habitat.update(&step(2, 18));
    assert_eq!(habitat.floor_cells(), 595 + 19);
    assert_eq!(habitat.occupancy(), 43.0 / 614.0);
}

/// View points and goal positions are squares of 9 pixels a side, drawn
/// for goals on the start's floor; a goal upstairs draws neither.
#[test]
fn goals_on_the_start_floor_are_squares_left_out_of_the_floor() {
    // 58 × 58 navigable pixels: 3,136 inside the border ring.
    let m = map(60, 60, 0.5, |c, r| {
        (1..59).contains(&c) && (1..59).contains(&r)
    });
    let start = StepInfo::at_rest(centre(10, 10, 0.5), 0.0);
    let upstairs = Point3::new(15.25, 3.0, 15.25);
    let drawing = HabitatDrawing {
        goals: vec![
            HabitatGoal {
                position: centre(40, 40, 0.5),
                view_points: vec![centre(30, 30, 0.5)],
                aabb: None,
            },
            HabitatGoal {
                position: Point3::new(upstairs.x, upstairs.y + 0.5, upstairs.z),
                view_points: vec![upstairs],
                aabb: None,
            },
        ],
        ..HabitatDrawing::default()
    };
    let mut habitat = HabitatSightCoverage::new(m, drawing);
    habitat.reset(&start);
    // The start's square, the view point's and the goal's: 81 each.
    assert_eq!(habitat.floor_cells(), 3136 - 3 * 81);
}

/// Two rooms side by side with a wall between: a goal's box outline drawn
/// across the wall lets Habitat's fog through it, so it counts pixels of
/// the other room that cannot be seen.
#[test]
fn a_box_drawn_over_a_wall_lets_the_view_through() {
    // Columns 1-24 and 26-49 are floor, column 25 the wall; 0.1 m pixels.
    let m = map(51, 30, 0.1, |c, r| {
        c != 25 && (1..50).contains(&c) && (1..29).contains(&r)
    });
    let yaw = -core::f32::consts::FRAC_PI_2; // facing the wall, +x
    let start = StepInfo::at_rest(centre(15, 15, 0.1), yaw);
    let look = StepInfo {
        step: 1,
        action: Some(Action::TurnLeft),
        ..start
    };
    let beyond_the_wall =
        |h: &HabitatSightCoverage| (0..30 * 51).filter(|&k| h.fog()[k] && k % 51 > 25).count();
    let mut plain = HabitatSightCoverage::new(m.clone(), HabitatDrawing::default());
    plain.reset(&start);
    plain.update(&look);
    assert_eq!(beyond_the_wall(&plain), 0);
    // A box whose outline runs down the wall's column (x = 2.55 m).
    let b = Aabb::new(Point3::new(2.55, 0.0, 0.5), Point3::new(3.5, 1.0, 2.5));
    let drawing = HabitatDrawing {
        goals: vec![HabitatGoal {
            position: b.center(),
            view_points: Vec::new(),
            aabb: Some(b),
        }],
        ..HabitatDrawing::default()
    };
    let mut habitat = HabitatSightCoverage::new(m, drawing);
    habitat.reset(&start);
    // The first look comes before anything is drawn, as in Habitat.
    assert_eq!(beyond_the_wall(&habitat), 0);
    habitat.update(&look);
    assert!(
        beyond_the_wall(&habitat) > 0,
        "through the painted wall: {} pixels",
        habitat.seen_cells()
    );
}

/// FNV-1a (64 bits) of the indices, each as four little-endian bytes: the
/// fixture's checksum of a fog mask.
fn fnv1a(indices: impl Iterator<Item = usize>) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325_u64;
    for i in indices {
        for b in (i as u32).to_le_bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// A golden fixture's size line (rows, then columns) and the lines after
/// it, comments left out.
fn fixture(text: &str) -> (usize, usize, impl Iterator<Item = &str>) {
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let dims: Vec<usize> = lines
        .next()
        .unwrap()
        .split(' ')
        .map(|v| v.parse().unwrap())
        .collect();
    (dims[0], dims[1], lines)
}

/// 120 looks over a 60 × 80 map of scattered obstacles and two long walls,
/// each revealing exactly the cells habitat-lab's own `reveal_fog_of_war`
/// revealed from the same cell and heading (`tests/data/habitat_fog_golden.txt`
/// says how it was produced): the count and a checksum of the cells.
#[test]
fn the_fog_matches_habitat_lab_on_a_hundred_and_twenty_looks() {
    let text = include_str!("data/habitat_fog_golden.txt");
    let (rows, cols, mut lines) = fixture(text);
    let picture: Vec<&[u8]> = (0..rows)
        .map(|_| lines.next().unwrap().as_bytes())
        .collect();
    let cell = 0.05;
    let m = map(cols, rows, cell, |c, r| picture[r][c] == b'1');
    let mut looks = 0;
    for line in lines {
        let v: Vec<&str> = line.split(' ').collect();
        let (r, c): (usize, usize) = (v[0].parse().unwrap(), v[1].parse().unwrap());
        let yaw = v[2].parse::<f64>().unwrap() as f32;
        let (count, sum): (usize, u64) = (
            v[3].parse().unwrap(),
            u64::from_str_radix(v[4], 16).unwrap(),
        );
        let mut habitat = HabitatSightCoverage::new(m.clone(), HabitatDrawing::default());
        habitat.reset(&StepInfo::at_rest(centre(c, r, cell), yaw));
        let fogged = || (0..rows * cols).filter(|&k| habitat.fog()[k]);
        assert_eq!(
            (fogged().count(), fnv1a(fogged())),
            (count, sum),
            "the look from row {r}, column {c}, yaw {yaw}"
        );
        looks += 1;
    }
    assert_eq!(looks, 120);
}

/// 240 segments (trail steps, long lines, axis-aligned ones, points,
/// diagonals, ends off the map) paint exactly the pixels OpenCV 4.5's own
/// `cv2.line` painted 4 pixels thick (`tests/data/cv2_line_golden.txt` says
/// how it was produced): the count and a checksum of the pixels.
#[test]
fn the_lines_are_opencvs_pixel_for_pixel() {
    let text = include_str!("data/cv2_line_golden.txt");
    let (rows, cols, lines) = fixture(text);
    let mut segments = 0;
    for line in lines {
        let v: Vec<&str> = line.split(' ').collect();
        let n: Vec<i64> = v[..5].iter().map(|s| s.parse().unwrap()).collect();
        let sum = u64::from_str_radix(v[5], 16).unwrap();
        let pixels = habitat_line((n[0], n[1]), (n[2], n[3]), 4, [cols, rows]);
        assert_eq!(
            (pixels.len() as i64, fnv1a(pixels.into_iter())),
            (n[4], sum),
            "the line from row {}, column {} to row {}, column {}",
            n[0],
            n[1],
            n[2],
            n[3]
        );
        segments += 1;
    }
    assert_eq!(segments, 240);
}

/// `HabitatMap::new` lays the navmesh out as habitat-sim's
/// `get_topdown_view`: the shorter side 256 pixels, pixel (row, column)
/// the navmesh sampled at the lower corner plus that many pixels, and
/// `to_grid` of a point inside a pixel that pixel or, where its scale's
/// drift adds up, the one before.
#[test]
fn the_map_samples_the_navmesh_at_its_pixels_corners() {
    use homeseek_geometry::procgen::{HomeParams, generate_home};
    use homeseek_nav::{NavMesh, NavMeshSettings};
    let home = generate_home(
        &HomeParams {
            rooms: 4,
            ..HomeParams::default()
        },
        11,
    )
    .unwrap();
    let nav = NavMesh::build(&home.mesh, &NavMeshSettings::objectnav()).unwrap();
    let y = home.levels[0].floor_y;
    let m = HabitatMap::new(&nav, y).unwrap();
    let b = nav.bounds();
    let (xspan, zspan) = (b.max.x - b.min.x, b.max.z - b.min.z);
    assert_eq!(m.meters_per_pixel(), xspan.min(zspan) / 256.0);
    assert_eq!(
        m.size(),
        [
            (xspan / m.meters_per_pixel()) as usize,
            (zspan / m.meters_per_pixel()) as usize
        ]
    );
    assert!((255..=256).contains(&m.size()[0].min(m.size()[1])));
    let [cols, rows] = m.size();
    let (mut compared, mut navigable) = (0, 0);
    for r in (0..rows).step_by(3) {
        for c in (0..cols).step_by(3) {
            let mpp = f64::from(m.meters_per_pixel());
            let x = (f64::from(b.min.x) + c as f64 * mpp) as f32;
            let z = (f64::from(b.min.z) + r as f64 * mpp) as f32;
            let expected = nav.is_navigable(&Point3::new(x, y, z), 0.5).unwrap();
            // The map adds a pixel at a time in f32; on this home the sum
            // and the product fall on the same side of every edge.
            assert_eq!(
                m.navigable()[r * cols + c],
                expected,
                "pixel ({r}, {c}) at x {x}, z {z}"
            );
            compared += 1;
            navigable += usize::from(expected);
            // `to_grid` divides by the span over the pixel count, a little
            // more than the pixel the samples step by (the count was
            // truncated), so toward the far edges it may place a point a
            // pixel short, as Habitat's does.
            let inside = (
                x + 0.5 * m.meters_per_pixel(),
                z + 0.5 * m.meters_per_pixel(),
            );
            let (gr, gc) = m.to_grid(inside.0, inside.1).unwrap();
            assert!(
                r - gr <= 1 && c - gc <= 1 && gr <= r && gc <= c,
                "({r}, {c}) placed at ({gr}, {gc})"
            );
        }
    }
    assert!(
        navigable > compared / 4,
        "{navigable} of {compared} navigable"
    );
    assert_eq!(m.to_grid(b.min.x - 1.0, b.min.z), None);
    assert!(HabitatMap::new(&nav, f32::NAN).is_err());
}

/// A map built from parts that do not fit is an error naming the part.
#[test]
fn a_map_of_parts_that_do_not_fit_is_an_error() {
    let err = |lower: [f32; 2], mpp: f32, n: usize| {
        HabitatMap::from_pixels(lower, [1.0, 1.0], mpp, [2, 2], vec![false; n])
            .unwrap_err()
            .to_string()
    };
    assert!(err([f32::NAN, 0.0], 0.5, 4).contains("bounds"));
    assert!(err([2.0, 0.0], 0.5, 4).contains("ordered"));
    assert!(err([0.0, 0.0], 0.0, 4).contains("pixel of 0 m"));
    assert!(err([0.0, 0.0], 0.5, 3).contains("3 pixels do not fill 2 columns by 2 rows"));
}
