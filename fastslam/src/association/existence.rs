//! Tentative landmarks and negative evidence inside the sensor's field of view.
//!
//! A landmark is *tentative* until it has been observed `confirm_after` times. After each scan,
//! every landmark of the particle's map that the scan did not observe although it lies inside
//! the sensor's field of view ([`PerceptualRange`]) and is not occluded (no observation of the
//! scan nearer to the sensor within the sensor's occlusion radius of the line of sight) is
//! *missed*: a tentative landmark missed once is removed (it was not seen again consistently: a
//! spurious detection or a failed association); a confirmed one loses one existence count when
//! negative evidence is on, and is removed below zero.

use nalgebra::Vector2;

use super::super::config::PerceptualRange;
use super::super::filter::Particle;
use super::super::geometry::{box_dist2, wrap_angle};
use super::super::map::{Landmark, ParticleMap};

/// How existence is tracked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rules {
    /// Observations that confirm a landmark (1: confirmed at birth).
    pub confirm_after: u32,
    /// Whether confirmed landmarks lose existence when missed.
    pub negative_evidence: bool,
    /// The occlusion radius of an observed landmark (0: nothing occludes).
    pub occlusion_radius: f64,
}

impl Rules {
    /// Whether a miss can change anything.
    pub fn active(&self) -> bool {
        self.confirm_after > 1 || self.negative_evidence
    }
}

/// Whether a landmark at predicted `(range, bearing)` is hidden behind one of the scan's
/// observations (`(range, bearing)` pairs): an observation nearer by more than `radius` whose
/// line of sight passes within `radius` of the landmark's.
pub(crate) fn occluded(range: f64, bearing: f64, observed: &[Vector2<f64>], radius: f64) -> bool {
    radius > 0.0
        && observed.iter().any(|z| {
            z.x + radius < range && {
                let half_width = (radius / z.x.max(radius)).asin();
                wrap_angle(bearing - z.y).abs() <= half_width
            }
        })
}

/// The ids of a particle's tentative landmarks while they are at most [`TENTATIVE_IDS`], so
/// that without negative evidence (where only a tentative landmark's miss changes anything) a
/// scan's misses test those instead of walking the map. More of them switch the particle to the
/// walk for good.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tentative {
    ids: [u32; TENTATIVE_IDS],
    len: u8,
    overflow: bool,
}

/// The most tentative landmarks a particle lists (ids up to `u32::MAX`: the particles stay
/// small).
const TENTATIVE_IDS: usize = 8;

impl Tentative {
    /// The tentative landmarks of `map` (at most [`TENTATIVE_IDS`] listed).
    pub fn of(map: &ParticleMap, confirm_after: u32) -> Self {
        let mut t = Self {
            ids: [0; TENTATIVE_IDS],
            len: 0,
            overflow: false,
        };
        for (id, lm) in map.iter() {
            if lm.observed < confirm_after {
                t.push(id);
            }
        }
        t
    }

    /// Switches to the walk for good, as an overflow does (for tests comparing both).
    #[cfg(test)]
    pub fn walk_only(&mut self) {
        self.overflow = true;
    }

    fn push(&mut self, id: usize) {
        match u32::try_from(id) {
            Ok(id) if usize::from(self.len) < TENTATIVE_IDS => {
                self.ids[usize::from(self.len)] = id;
                self.len += 1;
            }
            _ => self.overflow = true,
        }
    }

    /// The listed ids.
    fn ids(&mut self) -> &mut [u32] {
        &mut self.ids[..usize::from(self.len)]
    }

    /// Keeps the listed landmarks still in `map` and tentative, then adds the tentative ones of
    /// `seen` (the scan's landmarks, new ones among them).
    fn refresh(&mut self, map: &ParticleMap, seen: &[usize], confirm_after: u32) {
        let tentative = |id: usize| map.get(id).is_some_and(|lm| lm.observed < confirm_after);
        let mut kept = 0;
        for k in 0..usize::from(self.len) {
            let id = self.ids[k];
            if tentative(id as usize) {
                self.ids[kept] = id;
                kept += 1;
            }
        }
        self.len = kept as u8;
        for &id in seen {
            if tentative(id) && !self.ids().iter().any(|&t| t as usize == id) {
                self.push(id);
            }
        }
    }
}

/// Keeps the particle's list of tentative landmarks up to date after a scan that gave no
/// misses (no field of view at the moment, e.g. after `set_sensor`).
pub(crate) fn note_tentative(particle: &mut Particle, seen: &[usize], rules: &Rules) {
    if !particle.tentative.overflow {
        particle
            .tentative
            .refresh(&particle.map, seen, rules.confirm_after);
    }
}

/// Applies one scan's misses to the particle's map seen from its pose: `seen` are the landmarks
/// the scan observed, `observed` the scan's `(range, bearing)` values; `missed` is a buffer
/// (cleared first) that keeps its capacity across scans.
pub(crate) fn apply_misses(
    particle: &mut Particle,
    seen: &[usize],
    observed: &[Vector2<f64>],
    fov: &PerceptualRange,
    rules: &Rules,
    missed: &mut Vec<(usize, bool)>,
) {
    let (map, pose) = (&mut particle.map, &particle.pose);
    missed.clear();
    let pos = pose.xy();
    let reach2 = fov.max_range * fov.max_range;
    // The bearing test by the component along the heading (sin/cos of the heading once per
    // particle): a landmark whose component is below `range·cos(half_fov)` by a margin far
    // above rounding is outside the field of view, one above it by the margin inside, with the
    // outcome of the exact test (`atan2`), which decides only the landmarks in between. A
    // subtree whose box lies wholly behind the least component a visible landmark can have is
    // skipped.
    let (sin_t, cos_t) = pose.theta.sin_cos();
    let margin = 1e-9;
    let cos_half = (fov.half_fov < std::f64::consts::PI).then(|| fov.half_fov.cos());
    let least_ahead = cos_half.map(|ch| {
        let least = if ch >= 0.0 {
            fov.min_range
        } else {
            fov.max_range
        } * ch;
        least - margin * fov.max_range
    });
    let out_of_view = |min: &Vector2<f64>, max: &Vector2<f64>, _: f64| {
        let corner_x = if cos_t >= 0.0 { max.x } else { min.x };
        let corner_y = if sin_t >= 0.0 { max.y } else { min.y };
        let most_ahead = cos_t * (corner_x - pos.x) + sin_t * (corner_y - pos.y);
        box_dist2(min, max, &pos) > reach2 || least_ahead.is_some_and(|l| most_ahead < l)
    };
    // Beyond this squared distance the range (its square root) is beyond the maximum: the factor
    // is far above the rounding of either.
    let far2 = reach2 * (1.0 + 1e-12);
    let mut test = |id: usize, lm: &Landmark| {
        let tentative = lm.observed < rules.confirm_after;
        if !tentative && !rules.negative_evidence {
            // Missing a confirmed landmark changes nothing without negative evidence.
            return;
        }
        let d = lm.mean - pos;
        if d.norm_squared() > far2 {
            return;
        }
        let range = d.norm();
        if !(fov.min_range..=fov.max_range).contains(&range) || seen.contains(&id) {
            return;
        }
        let ahead = cos_t * d.x + sin_t * d.y;
        let inside = match cos_half {
            Some(ch) if ahead < range * (ch - margin) => return,
            Some(ch) => ahead > range * (ch + margin),
            None => true,
        };
        if inside && rules.occlusion_radius <= 0.0 {
            missed.push((id, tentative));
            return;
        }
        let bearing = wrap_angle(d.y.atan2(d.x) - pose.theta);
        if fov.contains(range, bearing)
            && !occluded(range, bearing, observed, rules.occlusion_radius)
        {
            missed.push((id, tentative));
        }
    };
    let listed = !rules.negative_evidence && !particle.tentative.overflow;
    if listed {
        // The tentative landmarks the walk would visit, in its (id) order.
        let ids = particle.tentative.ids();
        ids.sort_unstable();
        for &id in ids.iter() {
            if let Some(lm) = map.get_unpruned(id as usize, out_of_view) {
                test(id as usize, lm);
            }
        }
    } else {
        map.visit_boxes(out_of_view, test);
    }
    for &(id, tentative) in missed.iter() {
        if tentative {
            map.remove(id);
        } else if rules.negative_evidence {
            let mut dead = false;
            map.update(id, |lm| {
                lm.count -= 1;
                dead = lm.count < 0;
            });
            if dead {
                map.remove(id);
            }
        }
    }
    if listed {
        particle
            .tentative
            .refresh(&particle.map, seen, rules.confirm_after);
    }
}
