//! Synthetic BEV states shared by the integration tests: two road families with vehicle
//! boxes, varying with the RNG.

use novelty::{Rng64, SplitMix64};

pub const SIDE: usize = 84;

/// A crossing of a horizontal and a vertical road (a "four-way" family) with a few vehicle
/// boxes; position jitter and vehicles vary with the RNG.
pub fn crossing(channels: usize, rng: &mut SplitMix64) -> Vec<u8> {
    let mut s = vec![0u8; SIDE * SIDE * channels];
    let (cy, cx) = (36 + rng.below(12), 36 + rng.below(12));
    let cars: Vec<(usize, usize)> = (0..3).map(|_| (rng.below(78), rng.below(80))).collect();
    for y in 0..SIDE {
        for x in 0..SIDE {
            let road = y.abs_diff(cy) < 8 || x.abs_diff(cx) < 8;
            let car = cars
                .iter()
                .any(|&(a, b)| (a..a + 6).contains(&y) && (b..b + 4).contains(&x));
            let ego = (40..46).contains(&y) && (40..44).contains(&x);
            paint(&mut s, channels, y, x, [road, false, car, ego]);
        }
    }
    s
}

/// A ring road around a central island (a "roundabout" family), the same kinds of vehicles.
pub fn ring(channels: usize, rng: &mut SplitMix64) -> Vec<u8> {
    let mut s = vec![0u8; SIDE * SIDE * channels];
    let (cy, cx) = (36.0 + rng.below(12) as f32, 36.0 + rng.below(12) as f32);
    let cars: Vec<(usize, usize)> = (0..3).map(|_| (rng.below(78), rng.below(80))).collect();
    for y in 0..SIDE {
        for x in 0..SIDE {
            let r = ((y as f32 - cy).powi(2) + (x as f32 - cx).powi(2)).sqrt();
            let road = (14.0..30.0).contains(&r);
            let car = cars
                .iter()
                .any(|&(a, b)| (a..a + 6).contains(&y) && (b..b + 4).contains(&x));
            let ego = (40..46).contains(&y) && (40..44).contains(&x);
            paint(
                &mut s,
                channels,
                y,
                x,
                [road, (21.0..23.0).contains(&r), car, ego],
            );
        }
    }
    s
}

fn paint(s: &mut [u8], channels: usize, y: usize, x: usize, v: [bool; 4]) {
    let px = &mut s[(y * SIDE + x) * channels..][..channels];
    for (c, p) in px.iter_mut().enumerate() {
        let on = if channels == 1 {
            v[0] || v[2] || v[3]
        } else {
            v[c % 4]
        };
        *p = if on { 255 } else { 0 };
    }
}
