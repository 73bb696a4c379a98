//! Sight coverage as Habitat-Web counts it, on maps small enough to count
//! by hand: the border left out of the floor, the drawn goals and the
//! trail, and the view through what is painted over a wall.

use homeseek_geometry::Aabb;
use homeseek_geometry::math::Point3;
use homeseek_tasks::*;

/// A map of `cols` × `rows` cells of `cell` metres, navigable where `nav`
/// says (column, row).
fn map(cols: usize, rows: usize, cell: f32, nav: impl Fn(usize, usize) -> bool) -> TopDownMap {
    let mut navigable = vec![false; cols * rows];
    for r in 0..rows {
        for c in 0..cols {
            navigable[r * cols + c] = nav(c, r);
        }
    }
    TopDownMap {
        cell,
        origin: [0.0, 0.0],
        size: [cols, rows],
        navigable_cells: navigable.iter().filter(|&&n| n).count(),
        navigable,
        floors: vec![0.0],
        heights: Vec::new(),
    }
}

/// The centre of cell (column, row) of a map of `cell`-metre cells.
fn centre(c: usize, r: usize, cell: f32) -> Point3 {
    Point3::new((c as f32 + 0.5) * cell, 0.0, (r as f32 + 0.5) * cell)
}

/// A corridor 3 cells wide and 20 long: 60 navigable cells, of which the
/// border (both long sides and both ends) is 42, leaving 18, less the
/// start's own cell, which Habitat paints: 17. The fog sees 29 cells (the
/// golden value of Habitat's `reveal_fog_of_war` at the same cell and
/// heading), border cells among them.
#[test]
fn the_border_and_the_start_are_left_out_of_the_floor_and_counted_seen() {
    let m = map(22, 5, 0.5, |c, r| {
        (1..21).contains(&c) && (1..4).contains(&r)
    });
    assert_eq!(m.navigable_cells, 60);
    let start = StepInfo::at_rest(centre(2, 2, 0.5), -core::f32::consts::FRAC_PI_2);
    let mut exact = SightCoverage::new(&m);
    let mut habitat = HabitatSightCoverage::new(&m, HabitatDrawing::default());
    exact.reset(&start);
    habitat.reset(&start);
    assert_eq!(habitat.floor_cells(), 17);
    // Rows 1, 2 and 3 from column 3, 2 and 2 to column 11: Habitat's line
    // starts its error term off the middle, so the two sides differ.
    assert_eq!(habitat.seen_cells(), 9 + 10 + 10);
    assert_eq!(habitat.value(), 1.0, "29 of 17, capped");
    assert!(habitat.exhaustive() && !exhaustive_search(exact.value()));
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
    let mut habitat = HabitatSightCoverage::new(&m, HabitatDrawing::default());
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

/// The trail makes the cells it crosses floor again: a step along the
/// corridor's edge turns two border cells into trail, and those are the
/// occupancy coverage.
#[test]
fn the_trail_counts_the_cells_it_crosses_as_floor() {
    let m = map(22, 5, 0.5, |c, r| {
        (1..21).contains(&c) && (1..4).contains(&r)
    });
    let mut habitat = HabitatSightCoverage::new(&m, HabitatDrawing::default());
    // Facing along the corridor, on its edge row.
    let yaw = -core::f32::consts::FRAC_PI_2;
    habitat.reset(&StepInfo::at_rest(centre(5, 1, 0.5), yaw));
    // The start's cell was border, so painting it changed nothing.
    assert_eq!(habitat.floor_cells(), 18);
    assert_eq!(habitat.occupancy(), 0.0);
    habitat.update(&StepInfo {
        step: 1,
        action: Some(Action::MoveForward),
        ..StepInfo::at_rest(centre(6, 1, 0.5), yaw)
    });
    // Cells (5, 1) and (6, 1) are trail now: Habitat-Web's occupancy
    // coverage is their share of that floor.
    assert_eq!(habitat.floor_cells(), 20);
    assert_eq!(habitat.occupancy(), 2.0 / 20.0);
}

/// A view point is a square of 9 of Habitat's pixels; on a map whose pixel
/// (the shorter side over 256) is a quarter of a cell, that covers the 3×3
/// cells around it. One on another storey is not drawn.
#[test]
fn view_points_on_the_start_floor_are_squares_left_out_of_the_floor() {
    // 60 × 60 cells of 0.5 m: the navmesh's span is 58 cells, 29 m, so
    // Habitat's pixel is 29 / 256 m and 4.5 pixels are 0.51 m: the cells
    // whose centres lie within it are the 3 × 3 around the view point.
    let m = map(60, 60, 0.5, |c, r| {
        (1..59).contains(&c) && (1..59).contains(&r)
    });
    let interior = 56 * 56;
    let start = StepInfo::at_rest(centre(10, 10, 0.5), 0.0);
    let drawing = HabitatDrawing {
        view_points: vec![centre(30, 30, 0.5), Point3::new(15.25, 3.0, 15.25)],
        ..HabitatDrawing::default()
    };
    let mut habitat = HabitatSightCoverage::new(&m, drawing);
    habitat.reset(&start);
    // The start's square and the view point's, 9 cells each.
    assert_eq!(habitat.floor_cells(), interior - 9 - 9);
}

/// Two rooms side by side with a wall between: a goal's box outline drawn
/// across the wall lets Habitat's fog through it, so it counts cells of the
/// other room that cannot be seen.
#[test]
fn a_box_drawn_over_a_wall_lets_the_view_through() {
    // Columns 1-9 and 11-19 are floor, column 10 the wall.
    let m = map(21, 12, 0.5, |c, r| {
        c != 10 && (1..20).contains(&c) && (1..11).contains(&r)
    });
    let yaw = -core::f32::consts::FRAC_PI_2; // facing the wall, +x
    let start = StepInfo::at_rest(centre(7, 5, 0.5), yaw);
    let look = StepInfo {
        step: 1,
        action: Some(Action::TurnLeft),
        ..start
    };
    let beyond_the_wall =
        |h: &HabitatSightCoverage| (0..12 * 21).filter(|&k| h.fog()[k] && k % 21 > 10).count();
    let mut plain = HabitatSightCoverage::new(&m, HabitatDrawing::default());
    plain.reset(&start);
    plain.update(&look);
    assert_eq!(beyond_the_wall(&plain), 0);
    // A box whose outline runs down the wall's column.
    let b = Aabb::new(Point3::new(5.25, 0.0, 0.5), Point3::new(8.0, 1.0, 5.5));
    let drawing = HabitatDrawing {
        goal_boxes: vec![b],
        ..HabitatDrawing::default()
    };
    let mut habitat = HabitatSightCoverage::new(&m, drawing);
    habitat.reset(&start);
    // The first look comes before anything is drawn, as in Habitat.
    assert_eq!(beyond_the_wall(&habitat), 0);
    habitat.update(&look);
    assert!(
        beyond_the_wall(&habitat) > 0,
        "through the painted wall: {} cells",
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

/// 120 looks over a 60 × 80 map of scattered obstacles and two long walls,
/// each revealing exactly the cells habitat-lab's own `reveal_fog_of_war`
/// revealed from the same cell and heading (`tests/data/habitat_fog_golden.txt`
/// says how it was produced): the count and a checksum of the cells.
#[test]
fn the_fog_matches_habitat_lab_on_a_hundred_and_twenty_looks() {
    let text = include_str!("data/habitat_fog_golden.txt");
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let dims: Vec<usize> = lines
        .next()
        .unwrap()
        .split(' ')
        .map(|v| v.parse().unwrap())
        .collect();
    let (rows, cols) = (dims[0], dims[1]);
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
        let mut habitat = HabitatSightCoverage::new(&m, HabitatDrawing::default());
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
