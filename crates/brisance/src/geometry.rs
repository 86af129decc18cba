//! Shapes shared by charges, air regions, exclusions and rigid walls, with the
//! segment tests that the gas drift uses to reflect particles off walls within a step.

use serde::{Deserialize, Serialize};

pub type Vec3 = [f64; 3];

#[inline]
pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
pub fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline]
pub fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}
#[inline]
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub fn normalized(a: Vec3) -> Vec3 {
    let n = norm(a);
    scale(a, 1.0 / n)
}

/// A solid shape. Charges, air regions and exclusions use `contains` and `volume`;
/// rigid walls use the surface tests below.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum Shape {
    Sphere {
        #[serde(deserialize_with = "crate::units::de_length3")]
        center: Vec3,
        #[serde(deserialize_with = "crate::units::de_length")]
        radius: f64,
    },
    /// Finite circular cylinder; `center` is the middle of its axis.
    Cylinder {
        #[serde(deserialize_with = "crate::units::de_length3")]
        center: Vec3,
        axis: Vec3,
        #[serde(deserialize_with = "crate::units::de_length")]
        radius: f64,
        #[serde(deserialize_with = "crate::units::de_length")]
        length: f64,
    },
    Box {
        #[serde(deserialize_with = "crate::units::de_length3")]
        min: Vec3,
        #[serde(deserialize_with = "crate::units::de_length3")]
        max: Vec3,
    },
    /// Half-space `(x - point) . normal <= 0`; only meaningful for walls.
    Plane {
        #[serde(deserialize_with = "crate::units::de_length3")]
        point: Vec3,
        normal: Vec3,
    },
}

/// `x` in a cylinder's coordinates about the axis through `center` along `axis`: its
/// height along the axis from `center`, and the square of its distance from the axis.
fn along_axis(center: Vec3, axis: Vec3, x: Vec3) -> (f64, f64) {
    let a = normalized(axis);
    let d = sub(x, center);
    let h = dot(d, a);
    let r = sub(d, scale(a, h));
    (h, dot(r, r))
}

impl Shape {
    pub fn contains(&self, x: Vec3) -> bool {
        match *self {
            Shape::Sphere { center, radius } => {
                let d = sub(x, center);
                dot(d, d) < radius * radius
            }
            Shape::Cylinder {
                center,
                axis,
                radius,
                length,
            } => {
                let (h, r2) = along_axis(center, axis, x);
                h.abs() < 0.5 * length && r2 < radius * radius
            }
            Shape::Box { min, max } => (0..3).all(|k| x[k] > min[k] && x[k] < max[k]),
            Shape::Plane { point, normal } => dot(sub(x, point), normal) < 0.0,
        }
    }

    /// Distance from `x` to the solid, 0 inside it.
    pub fn distance(&self, x: Vec3) -> f64 {
        match *self {
            Shape::Sphere { center, radius } => (norm(sub(x, center)) - radius).max(0.0),
            Shape::Cylinder {
                center,
                axis,
                radius,
                length,
            } => {
                let (h, r2) = along_axis(center, axis, x);
                let axial = (h.abs() - 0.5 * length).max(0.0);
                let radial = (r2.sqrt() - radius).max(0.0);
                axial.hypot(radial)
            }
            Shape::Box { min, max } => (0..3)
                .map(|k| (min[k] - x[k]).max(x[k] - max[k]).max(0.0))
                .fold(0.0, f64::hypot),
            Shape::Plane { point, normal } => (dot(sub(x, point), normal) / norm(normal)).max(0.0),
        }
    }

    pub fn volume(&self) -> f64 {
        match *self {
            Shape::Sphere { radius, .. } => 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3),
            Shape::Cylinder { radius, length, .. } => {
                std::f64::consts::PI * radius * radius * length
            }
            Shape::Box { min, max } => (0..3).map(|k| max[k] - min[k]).product(),
            Shape::Plane { .. } => f64::INFINITY,
        }
    }

    /// Axis-aligned bounding box (min, max).
    pub fn bounding_box(&self) -> (Vec3, Vec3) {
        match *self {
            Shape::Sphere { center, radius } => (
                [center[0] - radius, center[1] - radius, center[2] - radius],
                [center[0] + radius, center[1] + radius, center[2] + radius],
            ),
            Shape::Cylinder {
                center,
                axis,
                radius,
                length,
            } => {
                let a = normalized(axis);
                let mut lo = [0.0; 3];
                let mut hi = [0.0; 3];
                for k in 0..3 {
                    // extent of a disc of radius r with normal a along axis k: r*sqrt(1-a_k^2)
                    let e =
                        0.5 * length * a[k].abs() + radius * (1.0 - a[k] * a[k]).max(0.0).sqrt();
                    lo[k] = center[k] - e;
                    hi[k] = center[k] + e;
                }
                (lo, hi)
            }
            Shape::Box { min, max } => (min, max),
            Shape::Plane { .. } => ([f64::NEG_INFINITY; 3], [f64::INFINITY; 3]),
        }
    }

    /// A point of the shape about which it is mirror-symmetric along every axis it is cut by.
    pub fn center(&self) -> Vec3 {
        match *self {
            Shape::Sphere { center, .. } | Shape::Cylinder { center, .. } => center,
            Shape::Box { min, max } => scale(add(min, max), 0.5),
            Shape::Plane { point, .. } => point,
        }
    }

    /// Whether reflecting the shape in the plane `x_k = center_k` maps it onto itself.
    pub fn mirror_symmetric(&self, k: usize) -> bool {
        match *self {
            Shape::Sphere { .. } | Shape::Box { .. } => true,
            Shape::Cylinder { axis, .. } => {
                // symmetric if the axis lies in the plane or is normal to it
                let a = normalized(axis);
                a[k].abs() < 1e-12 || (a[k].abs() - 1.0).abs() < 1e-12
            }
            Shape::Plane { .. } => false,
        }
    }

    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Sphere { .. } => "sphere",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Box { .. } => "box",
            Shape::Plane { .. } => "plane",
        }
    }

    /// Surface area (for sensors covering a whole wall).
    pub fn surface_area(&self) -> f64 {
        match *self {
            Shape::Sphere { radius, .. } => 4.0 * std::f64::consts::PI * radius * radius,
            Shape::Cylinder { radius, length, .. } => {
                2.0 * std::f64::consts::PI * radius * (radius + length)
            }
            Shape::Box { min, max } => {
                let d = sub(max, min);
                2.0 * (d[0] * d[1] + d[1] * d[2] + d[0] * d[2])
            }
            Shape::Plane { .. } => f64::INFINITY,
        }
    }
}

/// Where the gas is relative to a wall's shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GasSide {
    /// Gas inside the shape: a closed vessel.
    Inside,
    /// Gas outside the shape: an obstacle.
    Outside,
}

/// First crossing of the wall surface by the segment `x0 + s d`, `s` in `(0, 1]`,
/// going from the gas side into the wall. Returns `(s, unit normal into the gas)`.
///
/// Convex vessels (gas inside) are crossed at most once by a segment that starts inside,
/// so the end point decides. Obstacles (gas outside) can be passed through within a step,
/// so their entry is solved for exactly: this is the swept test that lets a step be longer
/// than a wall is thick.
pub fn first_hit(shape: &Shape, side: GasSide, x0: Vec3, d: Vec3) -> Option<(f64, Vec3)> {
    match (shape, side) {
        (Shape::Plane { point, normal }, _) => plane_hit(*point, *normal, side, x0, d),
        (Shape::Sphere { center, radius }, GasSide::Inside) => sphere_exit(*center, *radius, x0, d),
        (Shape::Sphere { center, radius }, GasSide::Outside) => {
            sphere_entry(*center, *radius, x0, d)
        }
        (Shape::Box { min, max }, GasSide::Inside) => box_exit(*min, *max, x0, d),
        (Shape::Box { min, max }, GasSide::Outside) => box_entry(*min, *max, x0, d),
        (Shape::Cylinder { .. }, _) => None, // rejected for walls by validation
    }
}

/// [`first_hit`] on a plane, gas on the +normal side for `side = Outside` (the plane's
/// solid is behind it).
fn plane_hit(point: Vec3, normal: Vec3, side: GasSide, x0: Vec3, d: Vec3) -> Option<(f64, Vec3)> {
    let n = normalized(normal);
    let n = if side == GasSide::Outside {
        n
    } else {
        scale(n, -1.0)
    };
    let s0 = dot(sub(x0, point), n);
    let s1 = s0 + dot(d, n);
    if s1 < 0.0 && s0 >= 0.0 {
        Some((s0 / (s0 - s1), n))
    } else if s1 < 0.0 {
        // started (numerically) behind the plane: reflect at the start
        Some((0.0, n))
    } else {
        None
    }
}

/// [`first_hit`] on a spherical vessel: where the segment leaves it, decided by its end.
fn sphere_exit(center: Vec3, radius: f64, x0: Vec3, d: Vec3) -> Option<(f64, Vec3)> {
    let p = sub(x0, center);
    let e = add(p, d);
    if dot(e, e) <= radius * radius {
        return None;
    }
    // largest root of |p + s d|^2 = R^2
    let a = dot(d, d);
    let b = dot(p, d);
    let c = dot(p, p) - radius * radius;
    let disc = (b * b - a * c).max(0.0);
    let s = ((-b + disc.sqrt()) / a).clamp(0.0, 1.0);
    let hit = add(p, scale(d, s));
    Some((s, scale(normalized(hit), -1.0)))
}

/// [`first_hit`] on a spherical obstacle: where the segment enters it, solved for exactly.
fn sphere_entry(center: Vec3, radius: f64, x0: Vec3, d: Vec3) -> Option<(f64, Vec3)> {
    let p = sub(x0, center);
    let a = dot(d, d);
    let b = dot(p, d);
    let c = dot(p, p) - radius * radius;
    if b >= 0.0 && c >= 0.0 {
        return None; // moving away and outside
    }
    if c < 0.0 {
        // numerically inside the obstacle: push out at the start
        return Some((0.0, normalized(p)));
    }
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let s = (-b - disc.sqrt()) / a;
    if s > 1.0 {
        return None;
    }
    let s = s.max(0.0);
    Some((s, normalized(add(p, scale(d, s)))))
}

/// [`first_hit`] on a box vessel: the first face the segment's end lies beyond.
fn box_exit(min: Vec3, max: Vec3, x0: Vec3, d: Vec3) -> Option<(f64, Vec3)> {
    let e = add(x0, d);
    let mut best: Option<(f64, Vec3)> = None;
    for k in 0..3 {
        let (s, n) = if e[k] < min[k] {
            ((min[k] - x0[k]) / d[k], unit(k, 1.0))
        } else if e[k] > max[k] {
            ((max[k] - x0[k]) / d[k], unit(k, -1.0))
        } else {
            continue;
        };
        let s = if s.is_finite() {
            s.clamp(0.0, 1.0)
        } else {
            0.0
        };
        if best.is_none_or(|(b, _)| s < b) {
            best = Some((s, n));
        }
    }
    best
}

/// [`first_hit`] on a box obstacle: the segment's entry point by the slab method.
fn box_entry(min: Vec3, max: Vec3, x0: Vec3, d: Vec3) -> Option<(f64, Vec3)> {
    let mut s_in = 0.0f64;
    let mut s_out = 1.0f64;
    let mut axis = usize::MAX;
    let mut sign = 0.0;
    for k in 0..3 {
        if d[k] == 0.0 {
            if x0[k] <= min[k] || x0[k] >= max[k] {
                return None;
            }
            continue;
        }
        let inv = 1.0 / d[k];
        let (mut t0, mut t1) = ((min[k] - x0[k]) * inv, (max[k] - x0[k]) * inv);
        let mut sg = -1.0; // entering through the min face: normal -e_k
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
            sg = 1.0;
        }
        if t0 > s_in {
            s_in = t0;
            axis = k;
            sign = sg;
        }
        s_out = s_out.min(t1);
        if s_in > s_out {
            return None;
        }
    }
    if axis == usize::MAX {
        // started inside: push out through the nearest face
        let mut best = (f64::INFINITY, 0usize, 0.0);
        for k in 0..3 {
            let dm = x0[k] - min[k];
            let dp = max[k] - x0[k];
            if dm < best.0 {
                best = (dm, k, -1.0);
            }
            if dp < best.0 {
                best = (dp, k, 1.0);
            }
        }
        return Some((0.0, unit(best.1, best.2)));
    }
    Some((s_in, unit(axis, sign)))
}

#[inline]
fn unit(k: usize, s: f64) -> Vec3 {
    let mut u = [0.0; 3];
    u[k] = s;
    u
}

/// Whether a point is on the gas side of a wall.
pub fn on_gas_side(shape: &Shape, side: GasSide, x: Vec3) -> bool {
    match side {
        GasSide::Inside => shape.contains(x),
        GasSide::Outside => !shape.contains(x),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distances to a sphere, a cylinder (off its side, its face and its rim) and a box, by
    /// Pythagoras; 0 inside.
    #[test]
    fn distance_to_the_solids() {
        let sphere = Shape::Sphere {
            center: [1.0, 0.0, 0.0],
            radius: 0.5,
        };
        assert!((sphere.distance([1.0, 2.0, 0.0]) - 1.5).abs() < 1e-15);
        assert_eq!(sphere.distance([1.2, 0.0, 0.0]), 0.0);
        let cylinder = Shape::Cylinder {
            center: [0.0; 3],
            axis: [0.0, 0.0, 2.0],
            radius: 1.0,
            length: 2.0,
        };
        assert!((cylinder.distance([3.0, 0.0, 0.5]) - 2.0).abs() < 1e-15);
        assert!((cylinder.distance([0.0, 0.5, -4.0]) - 3.0).abs() < 1e-15);
        // beyond the rim by 3 radially and 4 axially
        assert!((cylinder.distance([0.0, 4.0, 5.0]) - 5.0).abs() < 1e-14);
        assert_eq!(cylinder.distance([0.5, 0.0, 0.9]), 0.0);
        let b = Shape::Box {
            min: [0.0; 3],
            max: [1.0; 3],
        };
        assert!((b.distance([4.0, 5.0, 0.5]) - 5.0).abs() < 1e-15);
        assert_eq!(b.distance([0.5; 3]), 0.0);
    }

    #[test]
    fn fast_particle_does_not_tunnel_through_thin_box() {
        // 1 mm thick plate, particle crossing 1 m in one step
        let plate = Shape::Box {
            min: [-1.0, -1.0, 0.0],
            max: [1.0, 1.0, 0.001],
        };
        let hit = first_hit(&plate, GasSide::Outside, [0.0, 0.0, -0.5], [0.0, 0.0, 1.0]).unwrap();
        assert!((hit.0 - 0.5).abs() < 1e-12);
        assert_eq!(hit.1, [0.0, 0.0, -1.0]);
    }

    #[test]
    fn sphere_vessel_exit_point() {
        let s = Shape::Sphere {
            center: [0.0; 3],
            radius: 1.0,
        };
        let (t, n) = first_hit(&s, GasSide::Inside, [0.0; 3], [2.0, 0.0, 0.0]).unwrap();
        assert!((t - 0.5).abs() < 1e-12);
        assert!((n[0] + 1.0).abs() < 1e-12);
        assert!(first_hit(&s, GasSide::Inside, [0.0; 3], [0.5, 0.0, 0.0]).is_none());
    }

    #[test]
    fn sphere_obstacle_passed_through_in_one_step() {
        let s = Shape::Sphere {
            center: [0.0; 3],
            radius: 0.01,
        };
        let (t, n) = first_hit(&s, GasSide::Outside, [-1.0, 0.0, 0.0], [2.0, 0.0, 0.0]).unwrap();
        assert!((t - 0.495).abs() < 1e-12);
        assert!((n[0] + 1.0).abs() < 1e-12);
    }

    #[test]
    fn cylinder_bbox_and_volume() {
        let c = Shape::Cylinder {
            center: [0.0; 3],
            axis: [0.0, 0.0, 2.0],
            radius: 1.0,
            length: 2.0,
        };
        let (lo, hi) = c.bounding_box();
        assert!((lo[0] + 1.0).abs() < 1e-12 && (hi[2] - 1.0).abs() < 1e-12);
        assert!((c.volume() - 2.0 * std::f64::consts::PI).abs() < 1e-12);
        assert!(c.contains([0.5, 0.0, 0.9]) && !c.contains([0.0, 0.0, 1.1]));
    }
}
