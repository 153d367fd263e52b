//! The moving things of a scene besides the robots: balls and cylinders, their physical
//! parameters, and [`Among`], the surroundings one robot sees (walls plus every other body).

use crate::world::{
    RoundObject, Surroundings, Walls, BALL_GREY, BALL_RADIUS_MM, CYLINDER_GREY, CYLINDER_RADIUS_MM,
};

/// Grey level of a robot's body as another robot's sensors see it (KiKS: 120).
pub const ROBOT_GREY: u8 = 120;

/// Masses and floor friction of the bodies (SI-ish units: grams, mm/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyParams {
    /// A Khepera II's mass, g (the manual: 80 g).
    pub robot_mass_g: f64,
    /// A ball's mass, g (a light 64 mm ball).
    pub ball_mass_g: f64,
    /// A cylinder's mass, g.
    pub cylinder_mass_g: f64,
    /// A ball's rolling deceleration on the floor, mm/s² (μ ≈ 0.03: it rolls on a while).
    pub ball_deceleration: f64,
    /// A cylinder's sliding deceleration, mm/s² (μ ≈ 0.4: it stops almost at once).
    pub cylinder_deceleration: f64,
    /// Speed limit of an object, mm/s (no body outruns it: nothing tunnels).
    pub max_speed: f64,
}

impl Default for BodyParams {
    fn default() -> Self {
        BodyParams {
            robot_mass_g: 80.0,
            ball_mass_g: 30.0,
            cylinder_mass_g: 20.0,
            ball_deceleration: 300.0,
            cylinder_deceleration: 4000.0,
            max_speed: 2000.0,
        }
    }
}

/// What an object is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ObjectKind {
    /// ARENA code 3: a 32 mm ball that rolls on.
    Ball,
    /// ARENA code 4: a 16 mm cylinder that slides and stops.
    Cylinder,
}

/// A ball or cylinder where it is now, and how fast it moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovingObject {
    /// Ball or cylinder.
    pub kind: ObjectKind,
    /// Centre x, mm.
    pub x: f64,
    /// Centre y, mm.
    pub y: f64,
    /// Velocity, mm/s.
    pub vx: f64,
    /// Velocity, mm/s.
    pub vy: f64,
    /// Radius, mm.
    pub radius: f64,
    /// Grey level.
    pub grey: u8,
    /// Mass, g.
    pub mass_g: f64,
    /// Floor friction deceleration, mm/s².
    pub deceleration: f64,
}

impl MovingObject {
    /// The object an ARENA round object starts as, at rest.
    pub fn from_round(o: &RoundObject, params: &BodyParams) -> MovingObject {
        let ball = o.radius == BALL_RADIUS_MM && o.grey == BALL_GREY;
        let cylinder = o.radius == CYLINDER_RADIUS_MM && o.grey == CYLINDER_GREY;
        let kind = if ball || !cylinder {
            ObjectKind::Ball
        } else {
            ObjectKind::Cylinder
        };
        let (mass_g, deceleration) = match kind {
            ObjectKind::Ball => (params.ball_mass_g, params.ball_deceleration),
            ObjectKind::Cylinder => (params.cylinder_mass_g, params.cylinder_deceleration),
        };
        MovingObject {
            kind,
            x: o.x,
            y: o.y,
            vx: 0.0,
            vy: 0.0,
            radius: o.radius,
            grey: o.grey,
            mass_g,
            deceleration,
        }
    }

    /// True when the object does not move.
    pub fn at_rest(&self) -> bool {
        self.vx == 0.0 && self.vy == 0.0
    }

    /// Slows the object by floor friction over `dt` seconds (to rest, never backwards) and caps
    /// its speed at `max_speed`.
    pub(crate) fn apply_friction(&mut self, dt: f64, max_speed: f64) {
        let speed = self.vx.hypot(self.vy);
        if speed == 0.0 {
            return;
        }
        let slowed = (speed - self.deceleration * dt).clamp(0.0, max_speed);
        if slowed == 0.0 {
            self.vx = 0.0;
            self.vy = 0.0;
        } else {
            self.vx *= slowed / speed;
            self.vy *= slowed / speed;
        }
    }
}

/// A disc another robot's sensors and body meet: a robot or an object, where it is now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disc {
    /// Centre x, mm.
    pub x: f64,
    /// Centre y, mm.
    pub y: f64,
    /// Radius, mm.
    pub radius: f64,
    /// Grey level.
    pub grey: u8,
}

impl Disc {
    fn contains(&self, x: f64, y: f64) -> bool {
        (self.x - x).powi(2) + (self.y - y).powi(2) <= self.radius * self.radius
    }

    fn clear_of(&self, x: f64, y: f64, radius: f64) -> bool {
        let reach = self.radius + radius;
        (self.x - x).powi(2) + (self.y - y).powi(2) > reach * reach
    }
}

/// One robot's surroundings in a scene: the walls and the discs near it (the other robots and
/// the objects within reach of its sensors).
#[derive(Debug, Clone)]
pub struct Among<'a> {
    walls: Walls<'a>,
    discs: Vec<Disc>,
}

impl<'a> Among<'a> {
    /// The walls plus those of `discs` whose edge comes within `reach` of (x, y).
    pub fn near(
        walls: Walls<'a>,
        discs: impl IntoIterator<Item = Disc>,
        (x, y): (f64, f64),
        reach: f64,
    ) -> Among<'a> {
        let discs = discs
            .into_iter()
            .filter(|d| {
                let r = reach + d.radius;
                (d.x - x).powi(2) + (d.y - y).powi(2) <= r * r
            })
            .collect();
        Among { walls, discs }
    }
}

impl Surroundings for Among<'_> {
    fn colour_at(&self, x: f64, y: f64) -> u8 {
        match self.walls.colour_at(x, y) {
            0 => self
                .discs
                .iter()
                .find(|d| d.contains(x, y))
                .map_or(0, |d| d.grey),
            wall => wall,
        }
    }

    fn disc_is_free(&self, x: f64, y: f64, radius: f64) -> bool {
        self.walls.disc_is_free(x, y, radius) && self.discs.iter().all(|d| d.clear_of(x, y, radius))
    }

    fn clear_within(&self, x: f64, y: f64, radius: f64) -> bool {
        self.walls.clear_within(x, y, radius) && self.discs.iter().all(|d| d.clear_of(x, y, radius))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn friction_brings_an_object_to_rest_and_never_reverses_it() {
        let round = RoundObject {
            x: 0.0,
            y: 0.0,
            radius: BALL_RADIUS_MM,
            grey: BALL_GREY,
        };
        let mut ball = MovingObject::from_round(&round, &BodyParams::default());
        assert_eq!(ball.kind, ObjectKind::Ball);
        ball.vx = 60.0;
        ball.vy = -80.0; // 100 mm/s, slowing at 300 mm/s²: at rest after 1/3 s
        let mut steps = 0;
        while !ball.at_rest() {
            let before = ball.vx;
            ball.apply_friction(0.01, 2000.0);
            assert!(ball.vx <= before && ball.vx >= 0.0);
            steps += 1;
        }
        assert_eq!(steps, 34);
    }
}
