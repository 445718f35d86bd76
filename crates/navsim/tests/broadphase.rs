//! The grid broad phase against the brute force: over many random worlds and rays the
//! readings, clearances and episodes must be the same bits, and the readings must agree
//! with an independent all-pairs reference (`Shape::ray_distance`) to within 1e-12 m.

use navsim::geometry::Vec2;
use navsim::{BroadPhase, Env, Lidar, Pose, Scenario, World};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// One obstacle as generated: kind, centre, size, angle.
#[derive(Clone, Debug)]
enum Ob {
    Disc([f64; 2], f64),
    Box([f64; 2], [f64; 2], f64),
    Wall([f64; 2], [f64; 2], f64),
}

/// Coordinates in the arena, half of them on a 0.25 m lattice (so that edges, centres and
/// ray origins fall on cell boundaries of many grids).
fn coord() -> impl Strategy<Value = f64> {
    prop_oneof![
        -5.5f64..5.5,
        (-22i32..=22).prop_map(|k| f64::from(k) * 0.25),
    ]
}

fn ob() -> impl Strategy<Value = Ob> {
    let p = || (coord(), coord()).prop_map(|(x, y)| [x, y]);
    let angle = prop_oneof![
        Just(0.0),
        Just(std::f64::consts::FRAC_PI_2),
        Just(std::f64::consts::FRAC_PI_4),
        -3.2f64..3.2
    ];
    prop_oneof![
        (p(), prop_oneof![0.02f64..0.6, Just(0.25), Just(0.5)]).prop_map(|(c, r)| Ob::Disc(c, r)),
        (p(), 0.05f64..1.5, 0.05f64..1.5, angle).prop_map(|(c, w, h, a)| Ob::Box(c, [w, h], a)),
        (p(), p(), prop_oneof![Just(0.15), 0.01f64..0.4]).prop_filter_map(
            "wall of length 0",
            |(a, b, t)| ((a[0] - b[0]).hypot(a[1] - b[1]) > 1e-3).then_some(Ob::Wall(a, b, t))
        ),
    ]
}

fn toml(obs: &[Ob], walls: bool, rays: usize, range_max: f64, fov_deg: f64) -> String {
    let mut s = format!(
        "[world]\nwidth = 10.0\nheight = 10.0\nboundary_walls = {walls}\n\
         [lidar]\nrays = {rays}\nsectors = 1\nrange_max = {range_max}\nrange_min = 0.0\nfov_deg = {fov_deg}\n"
    );
    for o in obs {
        s += &match o {
            Ob::Disc(c, r) => format!(
                "[[obstacles]]\nkind = \"disc\"\ncenter = [{}, {}]\nradius = {r}\n",
                c[0], c[1]
            ),
            Ob::Box(c, z, a) => format!(
                "[[obstacles]]\nkind = \"box\"\ncenter = [{}, {}]\nsize = [{}, {}]\nangle = {a}\n",
                c[0], c[1], z[0], z[1]
            ),
            Ob::Wall(a, b, t) => format!(
                "[[obstacles]]\nkind = \"wall\"\nfrom = [{}, {}]\nto = [{}, {}]\nthickness = {t}\n",
                a[0], a[1], b[0], b[1]
            ),
        };
    }
    s
}

/// Ray origins: anywhere in (and a little beyond) the arena, on the lattice, or at an
/// obstacle's centre (inside it); yaws anywhere or along the axes and diagonals.
fn pose(n_obs: usize) -> impl Strategy<Value = (Option<usize>, f64, f64, f64)> {
    let yaw = prop_oneof![
        -3.2f64..3.2,
        (-4i32..=4).prop_map(|k| f64::from(k) * std::f64::consts::FRAC_PI_4)
    ];
    let inside = if n_obs == 0 {
        Just(None).boxed()
    } else {
        prop_oneof![Just(None), (0..n_obs).prop_map(Some)].boxed()
    };
    (inside, prop_oneof![coord(), -6.0f64..6.0], coord(), yaw)
}

fn world_with(s: &Scenario, bp: BroadPhase) -> World {
    let mut w = World::new(s);
    w.set_broad_phase(bp);
    w
}

fn scan(lidar: &Lidar, world: &World, p: Pose) -> Vec<f64> {
    let mut l = lidar.clone();
    let mut out = vec![0.0; l.rays];
    l.scan(world, p, &mut ChaCha8Rng::seed_from_u64(0), &mut out);
    out
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn grid_scan_and_clearance_equal_brute_force(
        obs in prop::collection::vec(ob(), 0..60),
        walls in any::<bool>(),
        rays in prop_oneof![Just(1usize), Just(3), Just(8), Just(180), 2usize..400],
        range_max in prop_oneof![Just(10.0f64), Just(3.0), 0.5f64..20.0],
        // 180° and below skip shapes behind the robot; wider fields test every direction.
        fov_deg in prop_oneof![Just(180.0f64), Just(360.0), Just(90.0), 1.0f64..360.0],
        poses in prop::collection::vec(pose(60), 1..8),
        turns in prop_oneof![Just(0.0f64), -3.0f64..3.0],
        limits in prop::collection::vec(prop_oneof![0.0f64..2.0, Just(0.2), Just(f64::INFINITY)], 1..4),
    ) {
        let s = Scenario::from_toml(&toml(&obs, walls, rays, range_max, fov_deg), "<prop>", None).unwrap();
        let lidar = Lidar::new(&s.spec.lidar);
        let brute = world_with(&s, BroadPhase::BruteForce);
        let others = [BroadPhase::Grid, BroadPhase::Culled, BroadPhase::Auto]
            .map(|bp| world_with(&s, bp));
        for &(at, x, y, yaw) in &poses {
            // At an obstacle's centre the rays start inside it.
            let (x, y) = match at.and_then(|k| obs.get(k)) {
                Some(Ob::Disc(c, _) | Ob::Box(c, _, _)) => (c[0], c[1]),
                Some(Ob::Wall(a, b, _)) => ((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0),
                None => (x, y),
            };
            // A pose's yaw is wrapped to [−π, π] by `Pose::new`, but the field is public:
            // whole turns added to it must change nothing but rounding.
            let p = Pose { yaw: yaw + (turns * 10.0).round() * std::f64::consts::TAU, ..Pose::new(x, y, yaw) };
            let yaw = p.yaw;
            let want = scan(&lidar, &brute, p);
            for w in &others {
                prop_assert_eq!(bits(&scan(&lidar, w, p)), bits(&want), "{:?} at {:?}", w.broad_phase(), p);
            }
            // An independent all-pairs reference through the public per-shape ray cast.
            let (sn, cs) = yaw.sin_cos();
            for (i, &got) in want.iter().enumerate() {
                let d = Vec2::from_angle(lidar.ray_angle(i)).rotate(cs, sn);
                let t = brute
                    .shapes()
                    .iter()
                    .filter_map(|sh| sh.ray_distance(p.position(), d))
                    .fold(f64::INFINITY, f64::min);
                let t = t.min(range_max).clamp(lidar.range_min, range_max);
                // Known, older than the grid: a ray exactly along a face line of an
                // axis-aligned box, from a point on that line, misses it in the LiDAR's
                // reciprocal slab test (0·∞ = NaN) but touches it in `ray_distance`.
                let grazing = brute.shapes().iter().any(|sh| match sh {
                    navsim::geometry::Shape::Rect(r) if r.is_axis_aligned() => {
                        let o = r.to_local(p.position());
                        (d.x == 0.0 && o.x.abs() == r.half.x) || (d.y == 0.0 && o.y.abs() == r.half.y)
                    }
                    _ => false,
                });
                if grazing {
                    continue;
                }
                prop_assert!((got - t).abs() <= 1e-12, "ray {} at {:?}: {} vs {}", i, p, got, t);
            }
            for &lim in &limits {
                let c = brute.clearance(p.position(), lim);
                for w in &others {
                    prop_assert_eq!(w.clearance(p.position(), lim).to_bits(), c.to_bits());
                }
            }
        }
    }
}

/// A forest of `n` small discs on a jittered lattice plus a few walls and moving discs.
fn forest(n: usize) -> Scenario {
    let mut s = String::from(
        "[world]\nwidth = 10.0\nheight = 10.0\nboundary_walls = true\n\
         [random_boxes]\ncount = 3\nsize = 0.4\nclearance = 0.8\n\
         [episode]\nmax_steps = 120\nstart_clearance = 0.3\ngoal_clearance = 0.3\n\
         [[dynamic]]\nradius = 0.2\nwaypoints = [[-3.0, 0.5], [3.0, 0.5]]\nspeed = 0.4\n\
         [[obstacles]]\nkind = \"wall\"\nfrom = [-4.0, -2.0]\nto = [1.0, -2.0]\nthickness = 0.15\n",
    );
    let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
    use rand::Rng;
    for _ in 0..n {
        let (x, y): (f64, f64) = (rng.random_range(-4.8..4.8), rng.random_range(-4.8..4.8));
        s += &format!("[[obstacles]]\nkind = \"disc\"\ncenter = [{x}, {y}]\nradius = 0.06\n");
    }
    Scenario::from_toml(&s, "<forest>", None).unwrap()
}

#[test]
fn episodes_are_the_same_with_and_without_the_grid() {
    use rand::Rng;
    for n in [5, 80, 300] {
        let run = |bp: BroadPhase| {
            let mut env = Env::new(forest(n), 3);
            env.set_broad_phase(bp);
            let mut rng = ChaCha8Rng::seed_from_u64(9);
            let mut log = Vec::new();
            let mut collisions = 0;
            env.reset().unwrap();
            for _ in 0..1500 {
                let a = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
                let out = env.step(a);
                collisions += usize::from(out.collided);
                log.push((
                    bits(env.obs()),
                    out.reward.to_bits(),
                    out.terminated,
                    out.collided,
                ));
                if out.done() {
                    env.reset().unwrap();
                }
            }
            (log, collisions)
        };
        let (want, collisions) = run(BroadPhase::Culled);
        assert!(
            collisions > 3,
            "{n} discs: the check needs collisions ({collisions})"
        );
        assert!(
            run(BroadPhase::Grid) == (want.clone(), collisions),
            "{n} discs, grid"
        );
        assert!(
            run(BroadPhase::BruteForce) == (want, collisions),
            "{n} discs, brute force"
        );
    }
}
