//! A fixed raster of the map's drivable area, built once per task, which the BEV samples
//! with a rotation per pixel instead of rasterising road polygons every step.

use super::{LANE_WIDTH, RoadMap};
use crate::math::{Point2, Real};

/// Drivable-area bitmap in world coordinates.
#[derive(Clone, Debug, Default)]
pub struct MapRaster {
    origin: Point2,
    res: Real,
    width: usize,
    height: usize,
    data: Vec<u8>,
}

impl MapRaster {
    /// Rasterises `map` at `res` metres per cell.
    pub fn new(map: &RoadMap, res: Real) -> Self {
        let (lo, hi) = map.bounds(10.0);
        let width = ((hi.x - lo.x) / res).ceil() as usize + 1;
        let height = ((hi.y - lo.y) / res).ceil() as usize + 1;
        let mut r = Self {
            origin: lo,
            res,
            width,
            height,
            data: vec![0; width * height],
        };
        for (c, rad) in &map.paved_discs {
            r.disc(*c, *rad, 1);
        }
        let half = LANE_WIDTH / 2.0 + 0.15;
        for lane in &map.lanes {
            for seg in &lane.segments {
                let n = (seg.length() / (res * 2.0)).ceil() as usize;
                for i in 0..=n {
                    let (p, _) = seg.pose_at(seg.length() * i as Real / n.max(1) as Real);
                    r.disc(p, half, 1);
                }
            }
        }
        for (c, rad) in &map.islands {
            r.disc(*c, *rad, 0);
        }
        r
    }

    fn disc(&mut self, c: Point2, rad: Real, value: u8) {
        let x0 = ((c.x - rad - self.origin.x) / self.res).floor().max(0.0) as usize;
        let x1 = (((c.x + rad - self.origin.x) / self.res).ceil() as usize).min(self.width - 1);
        let y0 = ((c.y - rad - self.origin.y) / self.res).floor().max(0.0) as usize;
        let y1 = (((c.y + rad - self.origin.y) / self.res).ceil() as usize).min(self.height - 1);
        let r2 = rad * rad;
        for y in y0..=y1 {
            let wy = self.origin.y + (y as Real + 0.5) * self.res - c.y;
            for x in x0..=x1 {
                let wx = self.origin.x + (x as Real + 0.5) * self.res - c.x;
                if wx * wx + wy * wy <= r2 {
                    self.data[y * self.width + x] = value;
                }
            }
        }
    }

    /// Value at a world point (0 outside the raster).
    #[inline]
    pub fn at(&self, x: Real, y: Real) -> u8 {
        let fx = (x - self.origin.x) / self.res;
        let fy = (y - self.origin.y) / self.res;
        if fx < 0.0 || fy < 0.0 {
            return 0;
        }
        let (ix, iy) = (fx as usize, fy as usize);
        if ix >= self.width || iy >= self.height {
            return 0;
        }
        self.data[iy * self.width + ix]
    }

    /// Samples a regular grid of `rows × cols` world points, `p(r, c) = start + r·row_step +
    /// c·col_step`, calling `f(r, c)` where the map is drivable. Works in cell units so the
    /// inner loop is two additions, two conversions and one load.
    #[inline]
    pub fn sample_grid(
        &self,
        start: Point2,
        row_step: crate::math::Vec2,
        col_step: crate::math::Vec2,
        rows: usize,
        cols: usize,
        mut f: impl FnMut(usize, usize),
    ) {
        let inv = 1.0 / self.res;
        let (w, h) = (self.width as i32, self.height as i32);
        let mut rx = (start.x - self.origin.x) * inv;
        let mut ry = (start.y - self.origin.y) * inv;
        let (drx, dry) = (row_step.x * inv, row_step.y * inv);
        let (dcx, dcy) = (col_step.x * inv, col_step.y * inv);
        for r in 0..rows {
            let (mut x, mut y) = (rx, ry);
            for c in 0..cols {
                // Truncation toward zero would map (-1, 0) to cell 0: floor via an offset.
                let ix = (x + 1.0) as i32 - 1;
                let iy = (y + 1.0) as i32 - 1;
                if ix >= 0
                    && iy >= 0
                    && ix < w
                    && iy < h
                    && self.data[iy as usize * self.width + ix as usize] != 0
                {
                    f(r, c);
                }
                x += dcx;
                y += dcy;
            }
            rx += drx;
            ry += dry;
        }
    }

    /// Bounds (origin, width and height in metres).
    pub(crate) fn extent(&self) -> (Point2, Real, Real) {
        (
            self.origin,
            self.width as Real * self.res,
            self.height as Real * self.res,
        )
    }
}
