//! The bird's-eye-view segmentation mask: ego-centred, heading up, `BEV_SIZE`² pixels,
//! `BEV_CHANNELS` u8 channels (0 or 255), channels interleaved (HWC):
//! 0 drivable area, 1 the ego's planned route, 2 other vehicles and obstacles, 3 the ego.

use crate::env::Env;
use crate::error::SimError;
use crate::math::{Point2, Real, Rng, Vec2, mix_seed, unit, vec2};
use crate::road::Path;

/// Pixels per side.
pub const BEV_SIZE: usize = 84;
/// Channels per pixel.
pub const BEV_CHANNELS: usize = 4;
/// Bytes of one mask.
pub const BEV_LEN: usize = BEV_SIZE * BEV_SIZE * BEV_CHANNELS;

const CH_ROAD: usize = 0;
const CH_ROUTE: usize = 1;
const CH_VEH: usize = 2;
const CH_EGO: usize = 3;

/// Maps world points to BEV pixels and back.
#[derive(Clone, Copy, Debug)]
struct View {
    centre: Point2,
    fwd: Vec2,
    left: Vec2,
    res: Real,
}

impl View {
    const C: Real = BEV_SIZE as Real / 2.0;

    /// World point at the centre of pixel (row, col).
    #[inline]
    fn world(&self, row: Real, col: Real) -> Point2 {
        let f = (Self::C - row - 0.5) * self.res;
        let l = (Self::C - col - 0.5) * self.res;
        self.centre + self.fwd * f + self.left * l
    }

    /// Pixel coordinates (row, col) of a world point.
    #[inline]
    fn pixel(&self, p: Point2) -> (Real, Real) {
        let d = p - self.centre;
        (
            Self::C - 0.5 - d.dot(&self.fwd) / self.res,
            Self::C - 0.5 - d.dot(&self.left) / self.res,
        )
    }
}

impl Env {
    /// Writes the BEV mask of the current state into `out` (`BEV_LEN` bytes, HWC).
    pub fn write_bev(&self, out: &mut [u8]) -> Result<(), SimError> {
        self.write_bev_ahead(out, 0.0, 0.0)
    }

    /// Writes the BEV mask of the state with the ego moved `ahead` metres further along its
    /// route, standing still there (its lateral offset from the route and its heading
    /// relative to it kept), and every other vehicle moved on along its route at its
    /// present speed for `traffic_s` seconds (obstacles stay). `(0, 0)` is
    /// [`Self::write_bev`]. The abort preview (`rnd.abort-preview-decel`) judges the state at
    /// the ego's stopping point this way.
    pub fn write_bev_ahead(
        &self,
        out: &mut [u8],
        ahead: Real,
        traffic_s: Real,
    ) -> Result<(), SimError> {
        if out.len() != BEV_LEN {
            return Err(SimError::BufferLength {
                what: "BEV",
                expected: BEV_LEN,
                got: out.len(),
            });
        }
        if !(ahead.is_finite() && ahead >= 0.0) {
            return Err(SimError::BadAhead(ahead));
        }
        if !(traffic_s.is_finite() && traffic_s >= 0.0) {
            return Err(SimError::BadAhead(traffic_s));
        }
        out.fill(0);
        let path = &self.paths[self.ego_path];
        let (mut centre, mut heading) = self.ego_pose();
        let mut ego_s = self.ego_s;
        let mut v = self.ego.v.max(0.0);
        if ahead > 0.0 {
            let s = (ego_s + ahead).min(path.length());
            centre += path.point_at(s) - path.point_at(ego_s);
            heading += path.heading_at(s) - path.heading_at(ego_s);
            (ego_s, v) = (s, 0.0);
        }
        let fwd = unit(heading);
        let view = View {
            centre,
            fwd,
            left: vec2(-fwd.y, fwd.x),
            res: self.cfg.bev_resolution,
        };
        // Drivable area: sample the map raster under every pixel (incremental rotation).
        let row_step = -view.fwd * view.res;
        let col_step = -view.left * view.res;
        self.raster.sample_grid(
            view.world(0.0, 0.0),
            row_step,
            col_step,
            BEV_SIZE,
            BEV_SIZE,
            |r, c| {
                out[(r * BEV_SIZE + c) * BEV_CHANNELS + CH_ROAD] = 255;
            },
        );
        // Route ahead.
        let route_end = (ego_s + 40.0).min(path.length());
        route_dots(
            out,
            &view,
            path,
            (ego_s - 5.0).max(0.0),
            route_end,
            CH_ROUTE,
        );
        // Vehicles and obstacles, then the ego.
        let reach = BEV_SIZE as Real * view.res * 0.75 + 5.0;
        for n in self.traffic.npcs.iter().filter(|n| n.active) {
            let (c, h) = if traffic_s > 0.0 {
                let p = &self.paths[n.path];
                let s = (n.s + n.v.max(0.0) * traffic_s).min(p.length());
                (p.point_at(s), p.heading_at(s))
            } else {
                (self.npc_centre(n), self.npc_heading(n))
            };
            if (c - centre).norm() < reach {
                fill_box(out, &view, c, h, self.traffic.half, CH_VEH);
            }
        }
        for o in &self.spec.map.obstacles {
            if (o.centre - centre).norm() < reach {
                fill_box(out, &view, o.centre, o.heading, o.half, CH_VEH);
            }
        }
        fill_box(
            out,
            &view,
            centre,
            heading,
            self.cfg.car.half_extents(),
            CH_EGO,
        );
        // Where the ego would come to a stop braking at `bev-stopping-decel`: its route from
        // the car's centre to the stopping point (the stopping distance past its front), 3 px
        // wide, in the ego channel.
        let decel = self.cfg.bev_stopping_decel;
        if decel > 0.0 {
            let end =
                (ego_s + self.cfg.car.half_extents().x + v * v / (2.0 * decel)).min(path.length());
            route_dots(out, &view, path, ego_s, end, CH_EGO);
        }
        if !self.informative {
            shuffle_pixels(out, mix_seed(&[self.step_count, self.initial_state as u64]));
        }
        Ok(())
    }
}

/// Dots every 0.5 m along `path` from arc length `from` to `to`, 3 px wide, in channel `ch`.
fn route_dots(out: &mut [u8], view: &View, path: &Path, from: Real, to: Real, ch: usize) {
    let mut s = from;
    while s <= to {
        let (pr, pc) = view.pixel(path.point_at(s));
        let (pr, pc) = (pr.round() as isize, pc.round() as isize);
        for dr in -1..=1 {
            for dc in -1..=1 {
                put(out, pr + dr, pc + dc, ch);
            }
        }
        s += 0.5;
    }
}

#[inline]
fn put(out: &mut [u8], r: isize, c: isize, ch: usize) {
    if r >= 0 && c >= 0 && (r as usize) < BEV_SIZE && (c as usize) < BEV_SIZE {
        out[(r as usize * BEV_SIZE + c as usize) * BEV_CHANNELS + ch] = 255;
    }
}

/// Fills the pixels whose centres lie inside a rotated rectangle.
fn fill_box(out: &mut [u8], view: &View, centre: Point2, heading: Real, half: Vec2, ch: usize) {
    let f = unit(heading);
    let l = vec2(-f.y, f.x);
    let mut rmin = Real::INFINITY;
    let mut rmax = -Real::INFINITY;
    let mut cmin = Real::INFINITY;
    let mut cmax = -Real::INFINITY;
    for (a, b) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        let (r, c) = view.pixel(centre + f * (a * half.x) + l * (b * half.y));
        rmin = rmin.min(r);
        rmax = rmax.max(r);
        cmin = cmin.min(c);
        cmax = cmax.max(c);
    }
    let r0 = rmin.floor().max(0.0) as usize;
    let r1 = (rmax.ceil().max(-1.0) as isize).min(BEV_SIZE as isize - 1);
    let c0 = cmin.floor().max(0.0) as usize;
    let c1 = (cmax.ceil().max(-1.0) as isize).min(BEV_SIZE as isize - 1);
    if r1 < 0 || c1 < 0 {
        return;
    }
    for r in r0..=r1 as usize {
        for c in c0..=c1 as usize {
            let d = view.world(r as Real, c as Real) - centre;
            if d.dot(&f).abs() <= half.x && d.dot(&l).abs() <= half.y {
                out[(r * BEV_SIZE + c) * BEV_CHANNELS + ch] = 255;
            }
        }
    }
}

/// Fisher–Yates shuffle of whole pixels (the ablation's non-informative input).
fn shuffle_pixels(out: &mut [u8], seed: u64) {
    let mut rng = Rng::new(seed);
    let n = BEV_SIZE * BEV_SIZE;
    for i in (1..n).rev() {
        let j = rng.below(i + 1);
        for ch in 0..BEV_CHANNELS {
            out.swap(i * BEV_CHANNELS + ch, j * BEV_CHANNELS + ch);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::EnvConfig;
    use crate::tasks::Task;

    fn channel_count(bev: &[u8], ch: usize) -> usize {
        bev.chunks(BEV_CHANNELS).filter(|p| p[ch] == 255).count()
    }

    #[test]
    fn ego_is_centred_heading_up_and_roads_are_drawn() {
        let mut env = Env::new(Task::FourWay, EnvConfig::default());
        env.reset(3, 1).unwrap_or_default();
        let mut bev = vec![0u8; BEV_LEN];
        env.write_bev(&mut bev).unwrap_or_default();
        let car = env.config().car;
        let res = env.config().bev_resolution;
        let ego_px = channel_count(&bev, CH_EGO) as Real;
        let expected = car.length * car.width / (res * res);
        assert!(
            (ego_px - expected).abs() / expected < 0.2,
            "ego pixels {ego_px} vs {expected}"
        );
        // Heading up: the ego's pixels span more rows than columns.
        let rows: Vec<usize> = (0..BEV_SIZE * BEV_SIZE)
            .filter(|i| bev[i * BEV_CHANNELS + CH_EGO] == 255)
            .map(|i| i / BEV_SIZE)
            .collect();
        let cols: Vec<usize> = (0..BEV_SIZE * BEV_SIZE)
            .filter(|i| bev[i * BEV_CHANNELS + CH_EGO] == 255)
            .map(|i| i % BEV_SIZE)
            .collect();
        let span = |v: &[usize]| v.iter().max().unwrap_or(&0) - v.iter().min().unwrap_or(&0);
        assert!(span(&rows) > span(&cols));
        let mid = BEV_SIZE / 2;
        assert!(
            rows.contains(&mid) && cols.contains(&mid),
            "ego covers the centre"
        );
        // The ego stands on the road, and the route leads up (ahead) from it.
        assert_eq!(bev[(mid * BEV_SIZE + mid) * BEV_CHANNELS + CH_ROAD], 255);
        assert_eq!(
            bev[(5 * BEV_SIZE + mid) * BEV_CHANNELS + CH_ROUTE],
            255,
            "route ahead"
        );
        assert_eq!(
            bev[((BEV_SIZE - 5) * BEV_SIZE + mid) * BEV_CHANNELS + CH_ROUTE],
            0,
            "no route far behind"
        );
        // Off-road pixels exist to the sides of an approach road.
        let road = channel_count(&bev, CH_ROAD);
        assert!(
            road > 500 && road < BEV_SIZE * BEV_SIZE - 500,
            "road {road}"
        );
    }

    /// The stopping-distance overlay: off, or at a standstill, the ego channel is the car
    /// alone; moving, it reaches ahead of the car by the stopping distance at the set
    /// deceleration, and the other channels are those of the plain mask.
    #[test]
    fn the_stopping_overlay_reaches_ahead_by_the_stopping_distance() {
        let decel = 3.0;
        let cfg = EnvConfig {
            bev_stopping_decel: decel,
            ..EnvConfig::default()
        };
        let mut plain = Env::new(Task::FourWay, EnvConfig::default());
        let mut over = Env::new(Task::FourWay, cfg);
        let mut a = vec![0u8; BEV_LEN];
        let mut b = vec![0u8; BEV_LEN];
        let top = |bev: &[u8]| {
            (0..BEV_SIZE * BEV_SIZE)
                .filter(|i| bev[i * BEV_CHANNELS + CH_EGO] == 255)
                .map(|i| i / BEV_SIZE)
                .min()
                .unwrap_or(BEV_SIZE)
        };
        let mut moving = false;
        for t in 0..40 {
            plain.reset(3, 1).unwrap_or_default();
            over.reset(3, 1).unwrap_or_default();
            for _ in 0..t {
                plain.step(crate::Action::Go);
                over.step(crate::Action::Go);
            }
            plain.write_bev(&mut a).unwrap_or_default();
            over.write_bev(&mut b).unwrap_or_default();
            let v = over.ego_speed();
            for (pa, pb) in a.chunks(BEV_CHANNELS).zip(b.chunks(BEV_CHANNELS)) {
                assert_eq!(pa[..CH_EGO], pb[..CH_EGO], "only the ego channel changes");
                assert!(pb[CH_EGO] >= pa[CH_EGO], "the car itself is kept");
            }
            let res = over.config().bev_resolution;
            let ahead = (top(&a) as Real - top(&b) as Real) * res;
            let expected = v * v / (2.0 * decel);
            if v < 0.5 {
                assert!(ahead <= 1.5, "standstill: {ahead} m ahead at {v} m/s");
            } else {
                moving = true;
                // A straight approach: the overlay's tip lies the stopping distance ahead of
                // the car's front, to a pixel and the route dots' 0.5 m spacing and width.
                assert!(
                    (ahead - expected).abs() <= 1.5,
                    "{ahead} m ahead at {v} m/s, expected {expected}"
                );
            }
        }
        assert!(moving, "the car never moved");
    }

    /// The BEV ahead of the ego: at 0 m the plain mask; `d` m ahead, the road, route and ego
    /// channels of the state the car reaches when it has driven `d` m on (to the pixel
    /// rounding and the car's small lateral drift), and not those of the car where it is.
    #[test]
    fn the_bev_ahead_is_the_mask_where_the_car_will_be() {
        let mut env = Env::new(Task::FourWay, EnvConfig::default());
        env.reset(3, 1).unwrap_or_default();
        for _ in 0..20 {
            env.step(crate::Action::Go);
        }
        let now = env.clone();
        for _ in 0..15 {
            env.step(crate::Action::Go);
        }
        let d = env.ego_progress().0 - now.ego_progress().0;
        assert!(d > 5.0, "the car drove {d} m");
        let mut plain = vec![0u8; BEV_LEN];
        let mut ahead = vec![0u8; BEV_LEN];
        let mut later = vec![0u8; BEV_LEN];
        now.write_bev(&mut plain).unwrap_or_default();
        now.write_bev_ahead(&mut ahead, 0.0, 0.0)
            .unwrap_or_default();
        assert_eq!(plain, ahead, "0 m ahead is the plain mask");
        now.write_bev_ahead(&mut ahead, d, 0.0).unwrap_or_default();
        env.write_bev(&mut later).unwrap_or_default();
        let differ = |a: &[u8], b: &[u8], ch: usize| {
            let (mut diff, mut set) = (0usize, 0usize);
            for (pa, pb) in a.chunks(BEV_CHANNELS).zip(b.chunks(BEV_CHANNELS)) {
                diff += usize::from(pa[ch] != pb[ch]);
                set += usize::from(pa[ch] == 255 || pb[ch] == 255);
            }
            diff as Real / set.max(1) as Real
        };
        for ch in [CH_ROAD, CH_ROUTE, CH_EGO] {
            let near = differ(&ahead, &later, ch);
            let far = differ(&plain, &later, ch);
            // The route is 3 px wide: half a pixel of lateral drift moves it by a column.
            assert!(near < 0.15, "channel {ch}: {near} of the pixels differ");
            if ch == CH_ROAD {
                assert!(
                    far > 2.0 * near,
                    "channel {ch}: {far} without the shift, {near} with"
                );
            }
        }
        // Traffic moved on by the time the car took: its vehicles lie nearer those of the
        // later state than the vehicles where they are now (when any are in view).
        let t = 15.0 * now.config().dt;
        let mut moved = vec![0u8; BEV_LEN];
        now.write_bev_ahead(&mut moved, d, t).unwrap_or_default();
        if channel_count(&later, CH_VEH) > 0 {
            let (still, on) = (
                differ(&ahead, &later, CH_VEH),
                differ(&moved, &later, CH_VEH),
            );
            assert!(
                on < still,
                "vehicles: {on} of the pixels differ moved on, {still} not"
            );
        }
        assert!(now.write_bev_ahead(&mut ahead, -1.0, 0.0).is_err());
        assert!(now.write_bev_ahead(&mut ahead, Real::NAN, 0.0).is_err());
        assert!(now.write_bev_ahead(&mut ahead, 0.0, -1.0).is_err());
    }

    /// The ablation's non-informative initial states: no traffic, and a BEV whose pixels are
    /// the same as the informative mask's (whole pixels, every channel kept together) but in
    /// an order that changes from step to step, so the predictor cannot learn it.
    #[test]
    fn non_informative_states_have_no_traffic_and_a_reshuffled_mask() {
        let plain_cfg = EnvConfig::default();
        let cfg = EnvConfig {
            non_informative: vec![2],
            ..EnvConfig::default()
        };
        let (mut plain, mut shuffled) = (
            Env::new(Task::FiveWay, plain_cfg),
            Env::new(Task::FiveWay, cfg),
        );
        plain.reset(2, 5).unwrap_or_default();
        shuffled.reset(2, 5).unwrap_or_default();
        assert_eq!(shuffled.traffic().count(), 0, "no surrounding vehicles");
        let (mut a, mut b, mut c) = (vec![0u8; BEV_LEN], vec![0u8; BEV_LEN], vec![0u8; BEV_LEN]);
        shuffled.write_bev(&mut b).unwrap_or_default();
        // The same mask without the shuffle: the plain env with its traffic removed is not
        // available, so compare the static channels (road, route, ego), which traffic does
        // not touch, as multisets of whole pixels.
        plain.write_bev(&mut a).unwrap_or_default();
        let in_order = |m: &[u8]| -> Vec<[u8; 3]> {
            m.chunks(BEV_CHANNELS)
                .map(|p| [p[CH_ROAD], p[CH_ROUTE], p[CH_EGO]])
                .collect()
        };
        let sorted = |mut v: Vec<[u8; 3]>| {
            v.sort_unstable();
            v
        };
        assert_eq!(
            sorted(in_order(&a)),
            sorted(in_order(&b)),
            "the same pixels"
        );
        assert_ne!(in_order(&a), in_order(&b), "in another order");
        let mid = BEV_SIZE / 2;
        let ego_at_centre = |m: &[u8]| m[(mid * BEV_SIZE + mid) * BEV_CHANNELS + CH_EGO] == 255;
        assert!(ego_at_centre(&a) && !ego_at_centre(&b));
        // Another step, another order.
        shuffled.step(crate::Action::Stop);
        shuffled.write_bev(&mut c).unwrap_or_default();
        assert_ne!(b, c, "reshuffled every step");
        // Informative states of the same env are untouched.
        shuffled.reset(3, 5).unwrap_or_default();
        shuffled.write_bev(&mut c).unwrap_or_default();
        assert!(
            ego_at_centre(&c),
            "an informative state's mask is not shuffled"
        );
    }

    #[test]
    fn box_rasterisation_area_matches_geometry() {
        let mut out = vec![0u8; BEV_LEN];
        let view = View {
            centre: Point2::origin(),
            fwd: vec2(1.0, 0.0),
            left: vec2(0.0, 1.0),
            res: 0.5,
        };
        fill_box(
            &mut out,
            &view,
            Point2::new(5.0, 3.0),
            0.7,
            vec2(2.3, 0.95),
            CH_VEH,
        );
        let n = channel_count(&out, CH_VEH) as Real;
        let area = 4.6 * 1.9 / 0.25;
        assert!((n - area).abs() / area < 0.15, "{n} vs {area}");
        // A box entirely outside the view draws nothing and does not panic.
        let mut out2 = vec![0u8; BEV_LEN];
        fill_box(
            &mut out2,
            &view,
            Point2::new(500.0, -300.0),
            0.0,
            vec2(2.3, 0.95),
            CH_VEH,
        );
        assert_eq!(channel_count(&out2, CH_VEH), 0);
    }

    #[test]
    fn wrong_buffer_is_refused() {
        let env = Env::new(Task::Detour, EnvConfig::default());
        let mut small = vec![0u8; 10];
        assert!(matches!(
            env.write_bev(&mut small),
            Err(SimError::BufferLength { .. })
        ));
    }
}
