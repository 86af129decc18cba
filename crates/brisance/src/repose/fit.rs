//! The angle of a pile from its spheres (decision D28): per azimuthal sector, the top of
//! the highest sphere in radial bins one diameter wide, at that sphere's own radius, fitted
//! by a straight line over a band of the pile radius.

use crate::geometry::Vec3;
use std::f64::consts::PI;

/// The straight-line fit of one sector's profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectorFit {
    /// Angle of the fitted slope, degrees.
    pub angle_deg: f64,
    /// Pile radius in this sector (outer edge of the last bin of the unbroken run of
    /// occupied bins from the axis), m.
    pub radius: f64,
    /// Bins in the band that were fitted.
    pub points: usize,
}

/// The angle of a pile's surface.
#[derive(Debug, Clone, PartialEq)]
pub struct AngleFit {
    /// Mean of the sectors' angles, degrees.
    pub angle_deg: f64,
    /// Sample standard deviation of the sectors' angles, degrees.
    pub sector_sd_deg: f64,
    pub sectors: Vec<SectorFit>,
    /// Horizontal position of the axis: the centroid of the spheres measured.
    pub axis: [f64; 2],
    /// Highest sphere top, m.
    pub top: f64,
}

/// Fit the angle of the surface of a pile of spheres (centres `x`, radii `r`) about the
/// vertical axis through their centroid: in each of `sectors` equal azimuthal sectors, the
/// highest sphere top in radial bins of width `bin`, and a least-squares line of those tops
/// against their spheres' distances from the axis, over the spheres within `band`
/// (fractions) of that sector's pile radius. The pile
/// radius stops at the first empty bin beyond the third, so spheres that rolled away alone
/// are not part of the pile (the inner bins of a sector are small wedges and may be empty).
pub fn fit_angle(
    x: &[Vec3],
    r: &[f64],
    bin: f64,
    sectors: usize,
    band: (f64, f64),
) -> Result<AngleFit, String> {
    if x.is_empty() || x.len() != r.len() {
        return Err("no spheres to measure".into());
    }
    if bin.is_nan() || bin <= 0.0 || sectors == 0 {
        return Err("bin width and sector count must be > 0".into());
    }
    let n = x.len() as f64;
    let cx = x.iter().map(|p| p[0]).sum::<f64>() / n;
    let cy = x.iter().map(|p| p[1]).sum::<f64>() / n;
    let extent = x
        .iter()
        .map(|p| ((p[0] - cx).powi(2) + (p[1] - cy).powi(2)).sqrt())
        .fold(0.0, f64::max);
    let bins = (extent / bin).floor() as usize + 1;
    // per sector and bin, the highest sphere top and that sphere's own distance from the
    // axis: taking the bin's centre instead would bias the slope, as the highest sphere sits
    // near a bin's inner edge and the inner bins, small wedges, hold fewer spheres
    let mut top = vec![vec![(f64::NAN, f64::NEG_INFINITY); bins]; sectors];
    for (p, &ri) in x.iter().zip(r) {
        let (dx, dy) = (p[0] - cx, p[1] - cy);
        let rho = (dx * dx + dy * dy).sqrt();
        let phi = dy.atan2(dx).rem_euclid(2.0 * PI);
        let s = ((phi / (2.0 * PI) * sectors as f64) as usize).min(sectors - 1);
        let k = ((rho / bin) as usize).min(bins - 1);
        let t = &mut top[s][k];
        // (ties go to the nearer sphere, so the choice does not depend on the order)
        if p[2] + ri > t.1 || (p[2] + ri == t.1 && rho < t.0) {
            *t = (rho, p[2] + ri);
        }
    }
    let mut fits = vec![];
    for (s, h) in top.iter().enumerate() {
        let mut last = None;
        for (k, v) in h.iter().enumerate() {
            if v.1.is_finite() {
                last = Some(k);
            } else if k >= 3 {
                break;
            }
        }
        let Some(last) = last else {
            return Err(format!("sector {s} of the profile is empty"));
        };
        let radius = (last + 1) as f64 * bin;
        let pts: Vec<(f64, f64)> = h[..=last]
            .iter()
            .copied()
            .filter(|v| v.1.is_finite())
            .filter(|&(rho, _)| rho >= band.0 * radius && rho <= band.1 * radius)
            .collect();
        if pts.len() < 3 {
            return Err(format!(
                "sector {s}: {} bins in the fit band (pile radius {:.4} m, bin {:.4} m): the pile is too small to fit a slope",
                pts.len(),
                radius,
                bin
            ));
        }
        let m = pts.len() as f64;
        let (sx, sy) = pts
            .iter()
            .fold((0.0, 0.0), |(a, b), &(u, v)| (a + u, b + v));
        let (mx, my) = (sx / m, sy / m);
        let (mut sxx, mut sxy) = (0.0, 0.0);
        for &(u, v) in &pts {
            sxx += (u - mx) * (u - mx);
            sxy += (u - mx) * (v - my);
        }
        let slope = sxy / sxx;
        fits.push(SectorFit {
            angle_deg: (-slope).atan().to_degrees(),
            radius,
            points: pts.len(),
        });
    }
    let m = fits.len() as f64;
    let mean = fits.iter().map(|f| f.angle_deg).sum::<f64>() / m;
    let var = fits
        .iter()
        .map(|f| (f.angle_deg - mean).powi(2))
        .sum::<f64>()
        / (m - 1.0).max(1.0);
    let top = x
        .iter()
        .zip(r)
        .map(|(p, ri)| p[2] + ri)
        .fold(f64::NEG_INFINITY, f64::max);
    Ok(AngleFit {
        angle_deg: mean,
        sector_sd_deg: var.sqrt(),
        sectors: fits,
        axis: [cx, cy],
        top,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Stream};
    use rand::Rng;

    /// Spheres of radius `r` (+-10%) whose tops lie on a cone of angle `theta_deg` and base
    /// radius `base` (uniform in the disc, by a fixed stream), and as many again buried
    /// below it; in sets of four turned by 90 degrees, so that the centroid is the apex's.
    fn cone(theta_deg: f64, base: f64, r: f64, n: usize) -> (Vec<Vec3>, Vec<f64>) {
        let tan = theta_deg.to_radians().tan();
        let (mut x, mut radii) = (vec![], vec![]);
        for k in 0..n / 4 {
            let mut g = stream(7, Stream::Repose, u64::MAX, k as u64);
            let rho = base * g.gen_range(0.0f64..1.0).sqrt();
            let phi = g.gen_range(0.0..2.0 * PI);
            let ri = r * g.gen_range(0.9..=1.1);
            let top = (base - rho) * tan;
            let depth = if k % 2 == 0 {
                0.0
            } else {
                g.gen_range(0.0..=1.0) * top
            };
            let (u, v) = (rho * phi.cos(), rho * phi.sin());
            for (a, b) in [(u, v), (-v, u), (-u, -v), (v, -u)] {
                x.push([a, b, top - ri - depth]);
                radii.push(ri);
            }
        }
        (x, radii)
    }

    /// On an exact cone the fit returns the cone's angle to round-off: the highest top in a
    /// bin is a surface sphere's, and each is fitted at its own distance from the axis, so
    /// every fitted point lies on the cone's line. (Fitting the bin centres instead gave
    /// 31.65 deg for this 32 deg cone: the bias the method avoids.)
    #[test]
    fn fit_returns_the_angle_of_a_synthetic_cone() {
        let r = 5.5e-3;
        for theta in [20.0, 32.0, 45.0] {
            let (x, radii) = cone(theta, 0.2, r, 4000);
            let f = fit_angle(&x, &radii, 2.0 * r, 8, (0.2, 0.8)).unwrap();
            assert!(
                (f.angle_deg - theta).abs() < 1e-9,
                "cone of {theta} deg: fitted {:.3} deg",
                f.angle_deg
            );
            assert!(f.sector_sd_deg < 1e-9, "{theta}: sd {}", f.sector_sd_deg);
            for s in &f.sectors {
                // the pile radius is the cone's, to within the one bin it ends in
                assert!((s.radius - 0.2).abs() <= 2.0 * r + 1e-12, "{s:?}");
                assert!(s.points >= 8, "{s:?}");
            }
        }
    }

    /// Spheres that rolled away alone, beyond an empty bin, are not part of the pile: the
    /// pile radius and the angle stay those of the cone.
    #[test]
    fn strays_beyond_the_pile_are_left_out() {
        let r = 5.5e-3;
        let (mut x, mut radii) = cone(32.0, 0.2, r, 4000);
        let clean = fit_angle(&x, &radii, 2.0 * r, 8, (0.2, 0.8)).unwrap();
        // three strays at 0.3 m, symmetric so that the centroid stays put
        for k in 0..3 {
            let phi = 2.0 * PI * k as f64 / 3.0 + 0.1;
            x.push([0.3 * phi.cos(), 0.3 * phi.sin(), r]);
            radii.push(r);
        }
        let f = fit_angle(&x, &radii, 2.0 * r, 8, (0.2, 0.8)).unwrap();
        assert!((f.angle_deg - clean.angle_deg).abs() < 0.05, "{f:?}");
        assert!(f.sectors.iter().all(|s| s.radius < 0.22), "{f:?}");
        // a band with too few bins is refused, not fitted
        assert!(fit_angle(&x, &radii, 2.0 * r, 8, (0.5, 0.55)).is_err());
    }
}
