//! Math types behind aliases (the rest of the crate never names nalgebra directly), angle
//! helpers and the crate's deterministic random number generator.

/// Scalar type of the simulator (parry2d's default build is f32).
pub type Real = f32;
/// A 2-D vector in metres.
pub type Vec2 = nalgebra::Vector2<Real>;
/// A 2-D point in world coordinates (metres, x east, y north).
pub type Point2 = nalgebra::Point2<Real>;
/// A rigid transform (translation + rotation).
pub type Iso2 = nalgebra::Isometry2<Real>;

/// Builds a vector.
#[inline]
pub fn vec2(x: Real, y: Real) -> Vec2 {
    Vec2::new(x, y)
}

/// Builds a point.
#[inline]
pub fn pt(x: Real, y: Real) -> Point2 {
    Point2::new(x, y)
}

/// Unit vector of a heading (radians, counter-clockwise from +x).
#[inline]
pub fn unit(heading: Real) -> Vec2 {
    let (s, c) = heading.sin_cos();
    Vec2::new(c, s)
}

/// Left normal of a vector.
#[inline]
pub fn perp(v: Vec2) -> Vec2 {
    Vec2::new(-v.y, v.x)
}

/// 2-D cross product `a × b` (z component).
#[inline]
pub fn cross(a: Vec2, b: Vec2) -> Real {
    a.x * b.y - a.y * b.x
}

/// Wraps an angle to `(-π, π]`.
#[inline]
pub fn wrap_angle(a: Real) -> Real {
    let two_pi = std::f32::consts::TAU;
    let mut a = a % two_pi;
    if a > std::f32::consts::PI {
        a -= two_pi;
    } else if a <= -std::f32::consts::PI {
        a += two_pi;
    }
    a
}

/// Heading of a vector.
#[inline]
pub fn heading_of(v: Vec2) -> Real {
    v.y.atan2(v.x)
}

/// Degrees to radians.
#[inline]
pub fn deg(d: Real) -> Real {
    d.to_radians()
}

/// Rotates a world-frame offset into a frame with the given heading (x forward, y left).
#[inline]
pub fn to_local(offset: Vec2, heading: Real) -> Vec2 {
    let (s, c) = heading.sin_cos();
    Vec2::new(c * offset.x + s * offset.y, -s * offset.x + c * offset.y)
}

/// Deterministic pseudo-random generator (xoshiro256**, seeded through splitmix64).
///
/// The simulator never touches global randomness: every draw comes from one of these,
/// seeded explicitly by the caller.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// Seeds the generator; different seeds give independent streams.
    pub fn new(seed: u64) -> Self {
        let mut z = seed;
        let mut next = || {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            x ^ (x >> 31)
        };
        Self {
            s: [next(), next(), next(), next()],
        }
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let result = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }

    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> Real {
        (self.next_u64() >> 40) as Real / (1u64 << 24) as Real
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: Real, hi: Real) -> Real {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform integer in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (((self.next_u64() >> 32) * n as u64) >> 32) as usize
    }
}

/// Mixes several words into one seed (for per-episode, per-initial-state streams).
pub fn mix_seed(parts: &[u64]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &p in parts {
        for b in p.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_stays_in_range() {
        for k in -20..20 {
            let a = wrap_angle(k as f32 * 1.3);
            assert!(a > -std::f32::consts::PI - 1e-6 && a <= std::f32::consts::PI + 1e-6);
        }
        assert!((wrap_angle(3.0 * std::f32::consts::PI) - std::f32::consts::PI).abs() < 1e-5);
    }

    #[test]
    fn local_frame_rotation() {
        let v = to_local(vec2(0.0, 1.0), std::f32::consts::FRAC_PI_2);
        assert!((v.x - 1.0).abs() < 1e-6 && v.y.abs() < 1e-6);
    }

    #[test]
    fn rng_is_deterministic_and_uniformish() {
        let mut a = Rng::new(7);
        let mut b = Rng::new(7);
        let mut sum = 0.0;
        for _ in 0..10_000 {
            let x = a.uniform();
            assert_eq!(x, b.uniform());
            assert!((0.0..1.0).contains(&x));
            sum += x;
        }
        assert!((sum / 10_000.0 - 0.5).abs() < 0.02);
        assert_ne!(Rng::new(1).next_u64(), Rng::new(2).next_u64());
        for _ in 0..1000 {
            assert!(a.below(5) < 5);
        }
    }
}
