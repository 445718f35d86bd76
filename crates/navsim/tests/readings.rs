//! LiDAR readings against hand-computed distances and against parry2d's exact ray casts.

use navsim::geometry::Vec2;
use navsim::{Env, Pose, Scenario};
use parry2d_f64::math::{Pose as PPose, Vector};
use parry2d_f64::query::{Ray, RayCast};
use parry2d_f64::shape::{Ball, Cuboid};
use proptest::prelude::*;

fn scenario(extra: &str) -> Scenario {
    let text = format!("[world]\nwidth = 10.0\nheight = 10.0\nboundary_walls = true\n{extra}");
    Scenario::from_toml(&text, "<test>", None).unwrap()
}

/// Readings of a robot at `pose` (goal far away so nothing terminates the reset).
fn readings(s: Scenario, pose: Pose) -> Vec<f64> {
    let mut env = Env::new(s, 0);
    env.reset_to(pose, Vec2::new(4.5, 4.5), false).unwrap();
    env.readings().to_vec()
}

fn ray_angle(i: usize) -> f64 {
    // 180 rays over 180°: ray i at −90° + (i + ½)°.
    (-90.0 + i as f64 + 0.5).to_radians()
}

#[test]
fn facing_a_wall_at_known_distance_and_angle() {
    // Robot at the centre heading +x; the east boundary's inner face is x = 5.
    let r = readings(scenario(""), Pose::new(0.0, 0.0, 0.0));
    for (i, &d) in r.iter().enumerate() {
        let a = ray_angle(i);
        // Ray i meets x = 5 at 5/cos(a) unless it first meets y = ±5 at 5/|sin(a)|.
        let expect = (5.0 / a.cos().abs()).min(5.0 / a.sin().abs()).min(10.0);
        assert!((d - expect).abs() < 1e-9, "ray {i}: {d} vs {expect}");
    }
    // Turned 30° towards the wall from 2 m away: the middle rays read 2/cos(30°±½°).
    let r = readings(scenario(""), Pose::new(3.0, 0.0, 30f64.to_radians()));
    let a = 30f64.to_radians() + ray_angle(90);
    assert!((r[90] - 2.0 / a.cos()).abs() < 1e-9, "{}", r[90]);
}

#[test]
fn disc_reading() {
    // Disc of radius 0.5 at (3, 0): ray at angle a from the origin meets it at
    // 3cos a − sqrt(0.25 − 9 sin² a).
    let s = scenario("[[obstacles]]\nkind = \"disc\"\ncenter = [3.0, 0.0]\nradius = 0.5\n");
    let r = readings(s, Pose::new(0.0, 0.0, 0.0));
    for (i, &reading) in r.iter().enumerate().take(95).skip(85) {
        let a = ray_angle(i);
        let disc = 0.25 - 9.0 * a.sin().powi(2);
        if disc >= 0.0 {
            let expect = 3.0 * a.cos() - disc.sqrt();
            assert!(
                (reading - expect).abs() < 1e-9,
                "ray {i}: {reading} vs {expect}"
            );
        }
    }
    assert!(
        (r[89]
            - (3.0 * 0.5f64.to_radians().cos()
                - (0.25 - 9.0 * 0.5f64.to_radians().sin().powi(2)).sqrt()))
        .abs()
            < 1e-9
    );
}

#[test]
fn rotated_box_reading() {
    // A 1 m square at (2, 0) turned 45°: its near corner points at the robot, at x = 2 − √½.
    let s = scenario(
        "[[obstacles]]\nkind = \"box\"\ncenter = [2.0, 0.0]\nsize = [1.0, 1.0]\nangle = 0.7853981633974483\n",
    );
    let r = readings(s, Pose::new(0.0, 0.0, 0.0));
    // Ray 90 at +0.5° meets the upper-left face, the line x − y = c through that corner
    // and (2, √½); ray 89 at −0.5° meets the lower-left face x + y = c.
    let c = 2.0 - 0.5f64.sqrt();
    let a = ray_angle(90);
    let expect = c / (a.cos() - a.sin());
    assert!((r[90] - expect).abs() < 1e-9, "{} vs {expect}", r[90]);
    let a = ray_angle(89);
    let expect = c / (a.cos() + a.sin());
    assert!((r[89] - expect).abs() < 1e-9, "{} vs {expect}", r[89]);
}

#[test]
fn map_cell_reading() {
    let dir = tempfile::tempdir().unwrap();
    // 20 × 20 cells of 0.5 m from (−5, −5); one occupied cell at column 14, image row 9
    // (grid row 10 from the bottom): it spans x ∈ [2, 2.5], y ∈ [0, 0.5].
    let mut px = vec![254u8; 400];
    px[9 * 20 + 14] = 0;
    let mut pgm = b"P5\n20 20\n255\n".to_vec();
    pgm.extend_from_slice(&px);
    std::fs::write(dir.path().join("m.pgm"), pgm).unwrap();
    std::fs::write(
        dir.path().join("m.yaml"),
        "image: m.pgm\nresolution: 0.5\norigin: [-5.0, -5.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("s.toml"),
        "[world]\nmap = \"m.yaml\"\nboundary_walls = false\n",
    )
    .unwrap();
    let s = Scenario::from_file(dir.path().join("s.toml")).unwrap();
    // Robot at (0, 0.25) heading +x: the straight-ahead rays meet the cell face x = 2.
    let r = readings(s, Pose::new(0.0, 0.25, 0.0));
    let a = ray_angle(90);
    assert!((r[90] - 2.0 / a.cos()).abs() < 1e-9, "{}", r[90]);
    // Rays that miss the cell see nothing (no boundary walls): range_max.
    assert_eq!(r[0], 10.0);
}

#[test]
fn clipping_and_sectors() {
    let s = scenario("[[obstacles]]\nkind = \"disc\"\ncenter = [0.3, 0.0]\nradius = 0.25\n");
    let mut env = Env::new(s, 0);
    env.reset_to(Pose::new(0.0, 0.0, 0.0), Vec2::new(4.0, 4.0), false)
        .unwrap();
    // The disc's surface is 0.05 m ahead: clipped up to range_min = 0.1.
    assert_eq!(env.readings()[90], 0.1);
    // Sector j is the minimum of rays 9j..9j+9.
    for j in 0..20 {
        let m = env.readings()[9 * j..9 * j + 9]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        assert_eq!(env.obs()[j], m);
    }
}

#[test]
fn sectors_skip_nan_readings() {
    let spec = navsim::LidarSpec {
        rays: 6,
        sectors: 3,
        ..Default::default()
    };
    let lidar = navsim::Lidar::new(&spec);
    // Sector 0: a NaN, then 2; sector 1: only NaNs (+∞, nothing read); sector 2: 4, then 0.5.
    let readings = [f64::NAN, 2.0, f64::NAN, f64::NAN, 4.0, 0.5];
    let mut out = [7.0; 3];
    lidar.reduce_sectors(&readings, &mut out);
    assert_eq!(out, [2.0, f64::INFINITY, 0.5]);
}

/// parry2d's exact distance along a ray to a rotated cuboid or a ball (the reference).
fn parry_ray(shape: &navsim::geometry::Shape, o: Vec2, d: Vec2) -> Option<f64> {
    let ray = Ray::new(Vector::new(o.x, o.y), Vector::new(d.x, d.y));
    match shape {
        navsim::geometry::Shape::Rect(r) => {
            let c = Cuboid::new(Vector::new(r.half.x, r.half.y));
            c.cast_ray(
                &PPose::new(Vector::new(r.center.x, r.center.y), r.angle),
                &ray,
                1e9,
                false,
            )
        }
        navsim::geometry::Shape::Disc(b) => {
            let s = Ball::new(b.radius);
            s.cast_ray(
                &PPose::new(Vector::new(b.center.x, b.center.y), 0.0),
                &ray,
                1e9,
                false,
            )
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    /// Every reading equals the nearest parry2d hit over all shapes, clipped, for random
    /// worlds of boxes, walls and discs and random robot poses.
    #[test]
    fn readings_match_parry(seed in 0u64..10_000, x in -4.0f64..4.0, y in -4.0f64..4.0, yaw in -3.2f64..3.2) {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/arena.toml")).unwrap();
        let s = Scenario::from_toml(&text, "arena", None).unwrap();
        let mut env = Env::new(s, seed);
        let pose = Pose::new(x, y, yaw);
        if env.reset_to(pose, Vec2::new(4.6, 4.6), true).is_err() {
            return Ok(()); // start inside an obstacle: not a valid pose
        }
        let shapes = env.world().shapes().to_vec();
        for (i, &r) in env.readings().iter().enumerate() {
            let d = Vec2::from_angle(yaw + env.lidar().ray_angle(i));
            let best = shapes.iter().filter_map(|s| parry_ray(s, pose.position(), d)).fold(10.0f64, f64::min);
            let expect = best.clamp(0.1, 10.0);
            prop_assert!((r - expect).abs() < 1e-9, "ray {}: ours {} parry {}", i, r, expect);
        }
    }
}
