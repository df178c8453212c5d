//! Where two paths meet: for every ordered pair of paths, the arc-length intervals on both
//! in which vehicles driving them would overlap. Computed once per task, so that leader
//! search and gap acceptance during a step are table lookups.

use crate::math::{Real, wrap_angle};
use crate::road::{PATH_DS, Path};

/// Centre-line distance below which two vehicles on two paths overlap laterally.
pub const CONFLICT_DIST: Real = 2.4;

/// How two paths meet inside one conflict zone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConflictKind {
    /// Same direction (shared lane, merge or diverge): positions map one to one.
    Follow,
    /// The paths cross at an angle.
    Cross,
    /// Opposite directions on the same strip (an oncoming lane used for passing).
    Opposite,
}

/// One zone where path A and path B overlap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conflict {
    /// Zone on A (arc lengths).
    pub a0: Real,
    /// End of the zone on A.
    pub a1: Real,
    /// Zone on B.
    pub b0: Real,
    /// End of the zone on B.
    pub b1: Real,
    /// A matched pair of arc lengths (on A, on B) where the paths are closest (for mapping
    /// positions in `Follow` zones).
    pub anchor: (Real, Real),
    /// Kind.
    pub kind: ConflictKind,
}

impl Conflict {
    /// For a `Follow` zone: the arc length on A of a vehicle at `s_b` on B.
    #[inline]
    pub fn map_b_to_a(&self, s_b: Real) -> Real {
        s_b - self.anchor.1 + self.anchor.0
    }
}

/// Conflict zones for every ordered pair of a fixed set of paths.
#[derive(Clone, Debug, Default)]
pub struct ConflictTable {
    n: usize,
    zones: Vec<Vec<Conflict>>,
}

impl ConflictTable {
    /// Computes the table for `paths`.
    pub fn new(paths: &[&Path]) -> Self {
        let n = paths.len();
        let mut zones = Vec::with_capacity(n * n);
        for a in paths {
            for b in paths {
                zones.push(zones_between(a, b));
            }
        }
        Self { n, zones }
    }

    /// Zones of path `a` against path `b` (intervals on `a` first).
    #[inline]
    pub fn get(&self, a: usize, b: usize) -> &[Conflict] {
        &self.zones[a * self.n + b]
    }

    /// Number of paths.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the table is empty.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
}

/// Sorts zones by start and merges those closer than `car_len + 2` m (a car cannot stop
/// between them without standing in one).
pub(crate) fn merge_zones(mut zones: Vec<(Real, Real)>, car_len: Real) -> Vec<(Real, Real)> {
    zones.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<(Real, Real)> = Vec::new();
    for (a0, a1) in zones {
        match out.last_mut() {
            Some(last) if a0 <= last.1 + car_len + 2.0 => last.1 = last.1.max(a1),
            _ => out.push((a0, a1)),
        }
    }
    out
}

/// Nearest sample of `b` to each sample of `a` within `CONFLICT_DIST`, using distance
/// bounds to skip ahead along `b` (samples are `PATH_DS` apart).
fn zones_between(a: &Path, b: &Path) -> Vec<Conflict> {
    let mut out = Vec::new();
    let mut open: Option<Open> = None;
    let step = 1; // every sample of a
    let mut i = 0;
    while i < a.len() {
        let p = a.sample(i);
        let mut j = 0;
        let mut best: Option<(usize, Real)> = None;
        let (mut jmin, mut jmax) = (usize::MAX, 0);
        while j < b.len() {
            let d = (b.sample(j) - p).norm();
            if d < CONFLICT_DIST {
                if best.is_none_or(|(_, bd)| d < bd) {
                    best = Some((j, d));
                }
                jmin = jmin.min(j);
                jmax = jmax.max(j);
                j += 1;
            } else {
                j += (((d - CONFLICT_DIST) / PATH_DS) as usize).max(1);
            }
        }
        let sa = i as Real * PATH_DS;
        match best {
            Some((j, d)) => {
                let sb = j as Real * PATH_DS;
                let (lo, hi) = (jmin as Real * PATH_DS, jmax as Real * PATH_DS);
                let dh = wrap_angle(a.heading_at(sa) - b.heading_at(sb)).abs();
                match &mut open {
                    Some(z) if (sb - z.last_b).abs() < 4.0 => {
                        z.a1 = sa;
                        z.b0 = z.b0.min(lo);
                        z.b1 = z.b1.max(hi);
                        z.last_b = sb;
                        z.count += 1;
                        z.sum_dh += dh;
                        if d < z.anchor_d - 0.05 {
                            z.anchor = (sa, sb);
                            z.anchor_d = d;
                        }
                    }
                    _ => {
                        if let Some(z) = open.take() {
                            out.push(close(z));
                        }
                        open = Some(Open {
                            a0: sa,
                            a1: sa,
                            b0: lo,
                            b1: hi,
                            last_b: sb,
                            count: 1,
                            sum_dh: dh,
                            anchor: (sa, sb),
                            anchor_d: d,
                        });
                    }
                }
            }
            None => {
                if let Some(z) = open.take() {
                    out.push(close(z));
                }
            }
        }
        i += step;
    }
    if let Some(z) = open.take() {
        out.push(close(z));
    }
    out
}

struct Open {
    a0: Real,
    a1: Real,
    b0: Real,
    b1: Real,
    last_b: Real,
    count: usize,
    sum_dh: Real,
    anchor: (Real, Real),
    anchor_d: Real,
}

fn close(z: Open) -> Conflict {
    let mean_dh = z.sum_dh / z.count as Real;
    let kind = if mean_dh < 35f32.to_radians() {
        ConflictKind::Follow
    } else if mean_dh > 145f32.to_radians() {
        ConflictKind::Opposite
    } else {
        ConflictKind::Cross
    };
    Conflict {
        a0: z.a0,
        a1: z.a1,
        b0: z.b0,
        b1: z.b1,
        anchor: z.anchor,
        kind,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::pt;
    use crate::road::{Segment, SpeedProfile};

    fn path(a: (f32, f32), b: (f32, f32)) -> Path {
        Path::from_segments(
            &[Segment::line(pt(a.0, a.1), pt(b.0, b.1))],
            0.0,
            1e9,
            SpeedProfile {
                v_limit: 10.0,
                a_lat: 2.5,
                decel: 2.0,
            },
        )
    }

    #[test]
    fn crossing_paths_meet_in_one_zone_around_the_crossing_point() {
        let a = path((-20.0, 0.0), (20.0, 0.0));
        let b = path((0.0, -20.0), (0.0, 20.0));
        let t = ConflictTable::new(&[&a, &b]);
        let z = t.get(0, 1);
        assert_eq!(z.len(), 1);
        assert_eq!(z[0].kind, ConflictKind::Cross);
        assert!(
            z[0].a0 > 17.0 && z[0].a0 < 18.5 && z[0].a1 > 21.5 && z[0].a1 < 23.0,
            "{z:?}"
        );
        assert!(
            z[0].b0 > 17.0 && z[0].b0 < 18.5 && z[0].b1 > 21.5 && z[0].b1 < 23.0,
            "{z:?}"
        );
        // A path against itself is one follow zone with the identity mapping.
        let s = t.get(0, 0);
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].kind, ConflictKind::Follow);
        assert!((s[0].map_b_to_a(13.0) - 13.0).abs() < 1e-4);
    }

    #[test]
    fn parallel_lanes_do_not_conflict_but_oncoming_overlap_does() {
        let east = path((-20.0, -1.75), (20.0, -1.75));
        let west = path((20.0, 1.75), (-20.0, 1.75));
        let west_on_east = path((20.0, -1.5), (-20.0, -1.5));
        let t = ConflictTable::new(&[&east, &west, &west_on_east]);
        assert!(t.get(0, 1).is_empty());
        assert_eq!(t.get(0, 2)[0].kind, ConflictKind::Opposite);
    }

    #[test]
    fn merging_paths_map_positions() {
        let main = path((-30.0, 0.0), (30.0, 0.0));
        let joining = path((0.0, 0.0), (30.0, 0.0));
        let t = ConflictTable::new(&[&main, &joining]);
        let z = t.get(0, 1)[0];
        assert_eq!(z.kind, ConflictKind::Follow);
        assert!((z.map_b_to_a(10.0) - 40.0).abs() < 0.6);
    }
}
