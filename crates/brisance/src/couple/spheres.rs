//! DEM spheres as the gas sees them: hard spheres whose centres move linearly from where
//! they were at the start of the gas step to where the DEM part has taken them by its end
//! (the DEM advances first, as the shells do), with the swept hit test of a particle
//! against such a sphere. The rebound (in `Surfaces`) is elastic in the sphere's frame and
//! through its centre: it carries no torque (docs/physics.md section 9).

use crate::geometry::{add, dot, scale, sub, Vec3};

/// The spheres of the DEM over one gas step.
#[derive(Debug, Clone, Default)]
pub struct SphereSet {
    /// Centres at the start of the gas step.
    pub x0: Vec<Vec3>,
    /// Mean velocity over the step, (x1 - x0) / dt.
    pub vel: Vec<Vec3>,
    /// Contact radius against a gas particle, m.
    pub radius: Vec<f64>,
    /// Inverse mass (0 for a fixed sphere).
    pub inv_mass: Vec<f64>,
}

impl SphereSet {
    pub fn len(&self) -> usize {
        self.x0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x0.is_empty()
    }

    /// The box sphere `i` sweeps over the step of length `dt`.
    pub fn swept_box(&self, i: usize, dt: f64) -> (Vec3, Vec3) {
        let a = self.x0[i];
        let b = add(a, scale(self.vel[i], dt));
        let r = self.radius[i];
        (
            [a[0].min(b[0]) - r, a[1].min(b[1]) - r, a[2].min(b[2]) - r],
            [a[0].max(b[0]) + r, a[1].max(b[1]) + r, a[2].max(b[2]) + r],
        )
    }

    /// First contact of the particle path `x + s d`, `s` in `[0, 1]`, spanning the step
    /// times `theta0 .. theta0 + tau`, with sphere `i`: (s, outward unit normal).
    pub fn swept_hit(
        &self,
        i: usize,
        x: Vec3,
        d: Vec3,
        theta0: f64,
        tau: f64,
    ) -> Option<(f64, Vec3)> {
        let c = add(self.x0[i], scale(self.vel[i], theta0));
        swept_sphere_hit(c, scale(self.vel[i], tau), self.radius[i], x, d)
    }

    /// Whether the point `x` lies inside sphere `i` at the end of a step of length `dt`.
    pub fn contains(&self, i: usize, x: Vec3, dt: f64) -> bool {
        let c = add(self.x0[i], scale(self.vel[i], dt));
        let r = sub(x, c);
        dot(r, r) < self.radius[i] * self.radius[i]
    }
}

/// First contact of the path `x + s d`, `s` in `[0, 1]`, with the sphere of radius `r`
/// whose centre moves from `c` by `b` over the same path: the smaller root of
/// |x - c + s (d - b)|^2 = r^2 while the two approach. A particle that starts inside
/// (round-off after a rebound) and moves inwards is caught at s = 0.
pub fn swept_sphere_hit(c: Vec3, b: Vec3, r: f64, x: Vec3, d: Vec3) -> Option<(f64, Vec3)> {
    let r0 = sub(x, c);
    let rd = sub(d, b);
    let bq = dot(r0, rd);
    if bq >= 0.0 {
        return None; // not approaching
    }
    let cq = dot(r0, r0) - r * r;
    let normal = |s: f64| {
        let p = add(r0, scale(rd, s));
        let l = dot(p, p).sqrt();
        (l > 0.0).then(|| scale(p, 1.0 / l))
    };
    if cq <= 0.0 {
        return normal(0.0).map(|n| (0.0, n));
    }
    let aq = dot(rd, rd);
    // roots of aq s^2 + 2 bq s + cq; the smaller one as cq / q (no cancellation)
    let disc = bq * bq - aq * cq;
    if disc < 0.0 {
        return None;
    }
    let q = -bq + disc.sqrt();
    let s = cq / q;
    if s > 1.0 {
        return None;
    }
    normal(s).map(|n| (s, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_on_path_meets_the_sphere_at_its_surface() {
        // a particle at x = -2 moving +3 against a unit sphere at the origin moving -1:
        // relative path -2 + 4 s reaches -1 at s = 1/4
        let (s, n) = swept_sphere_hit(
            [0.0; 3],
            [-1.0, 0.0, 0.0],
            1.0,
            [-2.0, 0.0, 0.0],
            [3.0, 0.0, 0.0],
        )
        .expect("hit");
        assert!((s - 0.25).abs() < 1e-15, "s = {s}");
        assert!((n[0] + 1.0).abs() < 1e-15 && n[1] == 0.0 && n[2] == 0.0);
    }

    #[test]
    fn grazing_miss_receding_and_short_paths_do_not_hit() {
        let c = [0.0; 3];
        // passes at distance 1.01 from the centre
        assert!(swept_sphere_hit(c, [0.0; 3], 1.0, [-2.0, 1.01, 0.0], [4.0, 0.0, 0.0]).is_none());
        // moving away
        assert!(swept_sphere_hit(c, [0.0; 3], 1.0, [-2.0, 0.0, 0.0], [-1.0, 0.0, 0.0]).is_none());
        // stops short of the surface
        assert!(swept_sphere_hit(c, [0.0; 3], 1.0, [-2.0, 0.0, 0.0], [0.9, 0.0, 0.0]).is_none());
        // a sphere overtaking a slower particle from behind still hits it
        let (s, n) = swept_sphere_hit(c, [4.0, 0.0, 0.0], 1.0, [2.0, 0.0, 0.0], [1.0, 0.0, 0.0])
            .expect("overtaken");
        assert!((s - 1.0 / 3.0).abs() < 1e-15 && (n[0] - 1.0).abs() < 1e-15);
    }
}
