//! Draws a task at one moment into an RGB image: the map (drivable area, lanes, the ego's
//! forward and return routes, numbered initial states, the goal, vehicles), with the BEV
//! mask beside it. Encoding to a file is the caller's business.

use crate::env::{Env, FORWARD, RETURN};
use crate::math::{Point2, Real, Vec2, unit, vec2};
use crate::obs::{BEV_CHANNELS, BEV_LEN, BEV_SIZE};
use crate::vehicle::corners;

/// An RGB8 image.
#[derive(Clone, Debug)]
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Row-major RGB bytes.
    pub rgb: Vec<u8>,
}

impl Image {
    fn new(width: usize, height: usize, bg: [u8; 3]) -> Self {
        let mut rgb = vec![0; width * height * 3];
        for px in rgb.chunks_mut(3) {
            px.copy_from_slice(&bg);
        }
        Self { width, height, rgb }
    }

    #[inline]
    fn put(&mut self, x: isize, y: isize, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = (y as usize * self.width + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    fn dot(&mut self, x: Real, y: Real, r: isize, c: [u8; 3]) {
        let (cx, cy) = (x.round() as isize, y.round() as isize);
        for dy in -r..=r {
            for dx in -r..=r {
                if dx * dx + dy * dy <= r * r {
                    self.put(cx + dx, cy + dy, c);
                }
            }
        }
    }

    fn polygon(&mut self, pts: &[(Real, Real); 4], c: [u8; 3]) {
        let ymin = pts
            .iter()
            .map(|p| p.1)
            .fold(Real::INFINITY, Real::min)
            .floor() as isize;
        let ymax = pts
            .iter()
            .map(|p| p.1)
            .fold(-Real::INFINITY, Real::max)
            .ceil() as isize;
        let xmin = pts
            .iter()
            .map(|p| p.0)
            .fold(Real::INFINITY, Real::min)
            .floor() as isize;
        let xmax = pts
            .iter()
            .map(|p| p.0)
            .fold(-Real::INFINITY, Real::max)
            .ceil() as isize;
        for y in ymin..=ymax {
            for x in xmin..=xmax {
                let (px, py) = (x as Real + 0.5, y as Real + 0.5);
                let inside = (0..4).all(|k| {
                    let (ax, ay) = pts[k];
                    let (bx, by) = pts[(k + 1) % 4];
                    (bx - ax) * (py - ay) - (by - ay) * (px - ax) >= 0.0
                }) || (0..4).all(|k| {
                    let (ax, ay) = pts[k];
                    let (bx, by) = pts[(k + 1) % 4];
                    (bx - ax) * (py - ay) - (by - ay) * (px - ax) <= 0.0
                });
                if inside {
                    self.put(x, y, c);
                }
            }
        }
    }

    fn text(&mut self, x: isize, y: isize, s: &str, scale: isize, c: [u8; 3]) {
        let mut cx = x;
        for ch in s.chars() {
            if let Some(d) = ch.to_digit(10) {
                let glyph = DIGITS[d as usize];
                for (row, bits) in glyph.iter().enumerate() {
                    for col in 0..3 {
                        if bits >> (2 - col) & 1 == 1 {
                            for sy in 0..scale {
                                for sx in 0..scale {
                                    self.put(
                                        cx + col * scale + sx,
                                        y + row as isize * scale + sy,
                                        c,
                                    );
                                }
                            }
                        }
                    }
                }
            }
            cx += 4 * scale;
        }
    }
}

/// 3×5 bitmap digits.
const DIGITS: [[u8; 5]; 10] = [
    [7, 5, 5, 5, 7],
    [2, 6, 2, 2, 7],
    [7, 1, 7, 4, 7],
    [7, 1, 7, 1, 7],
    [5, 5, 7, 1, 1],
    [7, 4, 7, 1, 7],
    [7, 4, 7, 5, 7],
    [7, 1, 2, 2, 2],
    [7, 5, 7, 5, 7],
    [7, 5, 7, 1, 7],
];

const ROAD: [u8; 3] = [70, 70, 78];
const OFFROAD: [u8; 3] = [32, 40, 32];
const LANE: [u8; 3] = [120, 120, 130];
const FWD: [u8; 3] = [60, 140, 255];
const RET: [u8; 3] = [90, 210, 120];
const INIT: [u8; 3] = [255, 170, 40];
const GOAL: [u8; 3] = [240, 60, 60];
const NPC: [u8; 3] = [240, 220, 60];
const OBST: [u8; 3] = [170, 60, 40];
const EGO: [u8; 3] = [40, 230, 240];
const CENTRE: [u8; 3] = [230, 200, 90];

/// Renders the map panel (`map_px` wide) and the BEV panel (BEV scaled by `bev_scale`).
pub fn render(env: &Env, map_px: usize, bev_scale: usize) -> Image {
    let (lo, w, h) = env.raster.extent();
    let side = w.max(h);
    let px_per_m = map_px as Real / side;
    let bev_px = BEV_SIZE * bev_scale;
    let pad = 12;
    let width = map_px + pad * 3 + bev_px;
    let height = map_px.max(bev_px) + pad * 2;
    let mut img = Image::new(width, height, [18, 18, 22]);
    let to_px = |p: Point2| -> (Real, Real) {
        (
            pad as Real + (p.x - lo.x) * px_per_m,
            pad as Real + (lo.y + side - p.y) * px_per_m,
        )
    };
    // Drivable area.
    for y in 0..map_px {
        for x in 0..map_px {
            let wx = lo.x + (x as Real + 0.5) / px_per_m;
            let wy = lo.y + side - (y as Real + 0.5) / px_per_m;
            let c = if env.raster.at(wx, wy) != 0 {
                ROAD
            } else {
                OFFROAD
            };
            img.put((pad + x) as isize, (pad + y) as isize, c);
        }
    }
    // Lane centre lines and painted centre lines.
    for lane in &env.spec.map.lanes {
        for seg in &lane.segments {
            let n = (seg.length() * px_per_m).ceil() as usize + 1;
            for i in 0..=n {
                let (p, _) = seg.pose_at(seg.length() * i as Real / n as Real);
                let (x, y) = to_px(p);
                img.put(x as isize, y as isize, LANE);
            }
        }
    }
    for cl in &env.spec.map.centre_lines {
        let d: Vec2 = cl.b - cl.a;
        let n = (d.norm() * px_per_m) as usize;
        for i in (0..n).filter(|i| i % 6 < 3) {
            let (x, y) = to_px(cl.a + d * (i as Real / n as Real));
            img.put(x as isize, y as isize, CENTRE);
        }
    }
    // Routes: the return route dashed under the forward route.
    for (k, color, dash) in [(RETURN, RET, true), (FORWARD, FWD, false)] {
        let path = &env.paths[k];
        let mut s = 0.0;
        while s < path.length() {
            if !dash || ((s / 2.0) as usize).is_multiple_of(2) {
                let (x, y) = to_px(path.point_at(s));
                img.dot(x, y, 1, color);
            }
            s += 0.25;
        }
    }
    // Initial states (numbered) and the goal.
    for (i, st) in env.spec.initial_states.iter().enumerate() {
        let p = env.paths[FORWARD].point_at(st.s);
        let hd = env.paths[FORWARD].heading_at(st.s);
        let (x, y) = to_px(p);
        img.dot(x, y, 3, INIT);
        let side_off = to_px(p + unit(hd - std::f32::consts::FRAC_PI_2) * 5.0);
        img.text(
            side_off.0 as isize - 2,
            side_off.1 as isize - 5,
            &i.to_string(),
            2,
            INIT,
        );
    }
    let (gx, gy) = to_px(env.paths[FORWARD].point_at(env.goal_s));
    for d in -5..=5 {
        for e in -5..=5 {
            if d == -5 || d == 5 || e == -5 || e == 5 {
                img.put(gx as isize + d, gy as isize + e, GOAL);
            }
        }
    }
    img.dot(gx, gy, 2, GOAL);
    // Vehicles.
    let mut boxes: Vec<(Point2, Real, Vec2, [u8; 3])> = env
        .traffic()
        .map(|v| (v.centre, v.heading, env.traffic.half, NPC))
        .collect();
    boxes.extend(
        env.spec
            .map
            .obstacles
            .iter()
            .map(|o| (o.centre, o.heading, o.half, OBST)),
    );
    let (ec, eh) = env.ego_pose();
    boxes.push((ec, eh, env.cfg.car.half_extents(), EGO));
    for (c, hd, half, color) in boxes {
        let cs = corners(c, hd, half + vec2(0.2, 0.2));
        let pts = cs.map(to_px);
        img.polygon(&pts, color);
    }
    // BEV panel.
    let mut bev = vec![0u8; BEV_LEN];
    if env.write_bev(&mut bev).is_ok() {
        let x0 = map_px + pad * 2;
        for r in 0..BEV_SIZE {
            for c in 0..BEV_SIZE {
                let p =
                    &bev[(r * BEV_SIZE + c) * BEV_CHANNELS..(r * BEV_SIZE + c + 1) * BEV_CHANNELS];
                let color = if p[3] != 0 {
                    EGO
                } else if p[2] != 0 {
                    NPC
                } else if p[1] != 0 {
                    FWD
                } else if p[0] != 0 {
                    ROAD
                } else {
                    OFFROAD
                };
                for dy in 0..bev_scale {
                    for dx in 0..bev_scale {
                        img.put(
                            (x0 + c * bev_scale + dx) as isize,
                            (pad + r * bev_scale + dy) as isize,
                            color,
                        );
                    }
                }
            }
        }
    }
    img
}
