//! Every malformed scenario or map is an error naming the file and the key, never a panic.

use navsim::geometry::Vec2;
use navsim::{Env, Pose, Scenario};
use std::path::Path;

const BASE: &str = "[world]\nwidth = 10.0\nheight = 10.0\n";

/// Writes `text` as a scenario file and loads it; returns the error message.
fn load_err(dir: &Path, text: &str) -> String {
    let f = dir.join("bad.toml");
    std::fs::write(&f, text).unwrap();
    let e = Scenario::from_file(&f).expect_err(text).to_string();
    assert!(e.contains("bad.toml"), "message should name the file: {e}");
    e
}

fn expect(text: &str, needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let e = load_err(dir.path(), text);
    for n in needles {
        assert!(e.contains(n), "message {e:?} should contain {n:?}");
    }
}

#[test]
fn syntax_error() {
    expect("[world\nwidth = 10", &["syntax"]);
}

#[test]
fn unknown_key_and_kind() {
    expect(&format!("{BASE}colour = 3\n"), &["colour"]);
    expect(
        "[world]\nwidth = 10.0\nheight = 10.0\nwalls = true\n",
        &["walls"],
    );
    expect(
        &format!("{BASE}[[obstacles]]\nkind = \"triangle\"\ncenter = [0.0, 0.0]\n"),
        &["triangle"],
    );
    expect(
        &format!(
            "{BASE}[[obstacles]]\nkind = \"disc\"\ncenter = [0.0, 0.0]\nradius = 1.0\nheight = 2.0\n"
        ),
        &["height"],
    );
    expect(&format!("{BASE}[lidar]\nbeams = 10\n"), &["beams"]);
}

#[test]
fn negative_or_zero_sizes() {
    expect(
        "[world]\nwidth = -10.0\nheight = 10.0\n",
        &["world.width", "> 0"],
    );
    expect(
        &format!("{BASE}[[obstacles]]\nkind = \"box\"\ncenter = [0.0, 0.0]\nsize = [0.0, 1.0]\n"),
        &["obstacles[0].size"],
    );
    expect(
        &format!("{BASE}[[obstacles]]\nkind = \"disc\"\ncenter = [0.0, 0.0]\nradius = -0.5\n"),
        &["obstacles[0].radius"],
    );
    expect(
        &format!(
            "{BASE}[[obstacles]]\nkind = \"wall\"\nfrom = [0.0, 0.0]\nto = [1.0, 0.0]\nthickness = 0.0\n"
        ),
        &["obstacles[0].thickness"],
    );
    expect(
        &format!(
            "{BASE}[[obstacles]]\nkind = \"wall\"\nfrom = [1.0, 0.0]\nto = [1.0, 0.0]\nthickness = 0.1\n"
        ),
        &["obstacles[0].to"],
    );
    expect(
        &format!("{BASE}[random_boxes]\nsize = 0.0\n"),
        &["random_boxes.size"],
    );
    expect(
        &format!("{BASE}[[dynamic]]\nradius = 0.0\nwaypoints = [[0.0, 0.0]]\n"),
        &["dynamic[0].radius"],
    );
    expect(
        &format!("{BASE}[[dynamic]]\nradius = 0.2\nwaypoints = []\n"),
        &["dynamic[0].waypoints"],
    );
    expect(&format!("{BASE}[robot]\nradius = 0.0\n"), &["robot.radius"]);
    expect(&format!("{BASE}[robot]\ndt = -0.1\n"), &["robot.dt"]);
}

#[test]
fn rays_not_divisible_by_sectors() {
    expect(
        &format!("{BASE}[lidar]\nrays = 100\nsectors = 30\n"),
        &["lidar.sectors", "divide"],
    );
}

#[test]
fn tolerance_not_positive() {
    expect(
        &format!("{BASE}[robot]\ngoal_tolerance = 0.0\n"),
        &["robot.goal_tolerance"],
    );
    expect(
        &format!("{BASE}[robot]\ncollision_distance = -1.0\n"),
        &["robot.collision_distance"],
    );
}

#[test]
fn lidar_ranges() {
    expect(
        &format!("{BASE}[lidar]\nrange_min = 5.0\nrange_max = 2.0\n"),
        &["lidar.range_min"],
    );
    expect(
        &format!("{BASE}[lidar]\nfov_deg = 400.0\n"),
        &["lidar.fov_deg"],
    );
    expect(
        &format!("{BASE}[lidar]\nnoise_std = -0.1\n"),
        &["lidar.noise_std"],
    );
}

#[test]
fn missing_arena_size() {
    expect("[world]\nwidth = 10.0\n", &["world.height"]);
}

#[test]
fn task_start_or_goal_outside_or_inside_obstacle() {
    expect(
        &format!("{BASE}[task]\nstart = [6.0, 0.0, 0.0]\ngoal = [1.0, 1.0]\n"),
        &["task.start", "outside"],
    );
    expect(
        &format!(
            "{BASE}[[obstacles]]\nkind = \"disc\"\ncenter = [1.0, 1.0]\nradius = 0.5\n[task]\nstart = [0.0, -2.0, 0.0]\ngoal = [1.0, 1.2]\n"
        ),
        &["task.goal", "inside"],
    );
}

#[test]
fn start_or_goal_outside_or_inside_obstacle_at_reset() {
    let s = Scenario::from_toml(
        &format!("{BASE}[[obstacles]]\nkind = \"box\"\ncenter = [1.0, 1.0]\nsize = [1.0, 1.0]\n"),
        "s.toml",
        None,
    )
    .unwrap();
    let mut env = Env::new(s, 0);
    let e = env
        .reset_to(Pose::new(-7.0, 0.0, 0.0), Vec2::new(0.0, 0.0), false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("start") && e.contains("outside"), "{e}");
    let e = env
        .reset_to(Pose::new(0.0, -2.0, 0.0), Vec2::new(1.2, 1.1), false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("goal") && e.contains("inside"), "{e}");
    let e = env
        .reset_to(Pose::new(1.0, 1.0, 0.0), Vec2::new(-3.0, 0.0), false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("start") && e.contains("inside"), "{e}");
}

/// Writes a map YAML (and optionally its image) and returns the scenario load error.
fn map_err(yaml: &str, image: Option<&[u8]>) -> String {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.yaml"), yaml).unwrap();
    if let Some(img) = image {
        std::fs::write(dir.path().join("m.pgm"), img).unwrap();
    }
    load_err(dir.path(), "[world]\nmap = \"m.yaml\"\n")
}

const GOOD_YAML: &str = "image: m.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

#[test]
fn map_files() {
    let pgm = b"P5\n2 2\n255\n\x00\xff\xff\xff".as_slice();
    // Missing map file.
    let dir = tempfile::tempdir().unwrap();
    let e = load_err(dir.path(), "[world]\nmap = \"nowhere.yaml\"\n");
    assert!(e.contains("nowhere.yaml"), "{e}");
    // Missing image.
    let e = map_err(GOOD_YAML, None);
    assert!(e.contains("m.pgm"), "{e}");
    // Corrupt image.
    let e = map_err(GOOD_YAML, Some(b"P5\n2 2\n255\n\x00"));
    assert!(e.contains("m.pgm") && e.contains("image"), "{e}");
    let e = map_err(GOOD_YAML, Some(b"hello"));
    assert!(e.contains("m.pgm"), "{e}");
    // Bad YAML values and keys.
    let e = map_err(&GOOD_YAML.replace("0.1", "-0.1"), Some(pgm));
    assert!(e.contains("m.yaml") && e.contains("resolution"), "{e}");
    let e = map_err(&GOOD_YAML.replace("negate: 0", "negate: 2"), Some(pgm));
    assert!(e.contains("negate"), "{e}");
    let e = map_err(&format!("{GOOD_YAML}colour: red\n"), Some(pgm));
    assert!(e.contains("colour"), "{e}");
    let e = map_err(
        &GOOD_YAML.replace("free_thresh: 0.196", "free_thresh: 0.9"),
        Some(pgm),
    );
    assert!(e.contains("free_thresh"), "{e}");
    let e = map_err("image: [unclosed\n", Some(pgm));
    assert!(e.contains("m.yaml"), "{e}");
    // A good one loads, P5 and P2 alike, with the top-left pixel in the top row.
    for img in [pgm, b"P2\n2 2\n255\n0 255\n255 255\n".as_slice()] {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("m.yaml"), GOOD_YAML).unwrap();
        std::fs::write(d.path().join("m.pgm"), img).unwrap();
        let g = navsim::load_ros_map(&d.path().join("m.yaml")).unwrap();
        assert_eq!((g.width, g.height, g.occupied_count()), (2, 2, 1));
        assert!(g.occupied(0, 1) && !g.occupied(0, 0));
    }
}
