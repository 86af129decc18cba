//! Measurements: the free-field shock-front tracker (docs/validation/free-air.md section 4),
//! and the sensors, patches of the surfaces that sum the particles' impacts (defined with
//! the surfaces, `couple::sensors`).

pub use crate::couple::sensors::{SensorDef, SensorTarget};
use crate::fixed::Fixed;
use crate::gas::{Particles, Pending, Species};
use crate::geometry::{dot, sub, Vec3};
use serde::{Deserialize, Serialize};

/// Shock-front tracker on the air around a centre.
///
/// The air is binned in spherical shells of width `shell_width`. In each shell the air
/// partial pressure is the kinetic estimator `sum m |v - u_r r_hat|^2 / (3 V)`, relative to
/// the shell's mean radial air velocity `u_r` (air is ideal here, so there is no virial
/// term). The front is the largest shell radius where that pressure is at least
/// `threshold` times ambient, among the shells large enough to measure it
/// (`MIN_SHELL_PARTICLES`); radius 0 means no front found. Shell volumes are those of the shell parts inside the domain,
/// measured once with a fixed set of directions; shells reaching beyond the nearest face
/// that is not a mirror through the centre are ignored.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FrontTracker {
    pub center: Vec3,
    pub shell_width: f64,
    pub threshold: f64,
    pub ambient_pressure: f64,
    pub air_species: u8,
    pub shell_volume: Vec<f64>,
    /// Whether a shell holds at least `MIN_SHELL_PARTICLES` air particles at ambient density.
    pub measurable: Vec<bool>,
}

/// Shells that hold fewer air particles than this at ambient density are too small (near the
/// centre) or too sparse (a coarse run) to measure: they neither mark the front nor give the
/// peak density. A shell's pressure estimate from n ambient particles varies by
/// sqrt(5/(3n)) (count and speeds together), so at n = 42 an excess of one ambient pressure
/// (the default threshold of 2) is 5 standard deviations. Production runs hold thousands of
/// particles per shell at the front.
pub const MIN_SHELL_PARTICLES: f64 = 42.0;

/// The front tracker's sums over a set of particles: per shell the air's mass, radial
/// momentum and `m v^2`, and each explosive particle's (radius, mass). Sums over parts of
/// the gas add up exactly (`add`), whatever the parts.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct FrontTally {
    pub mass: Vec<Fixed>,
    pub mom_r: Vec<Fixed>,
    pub sum_v2: Vec<Fixed>,
    pub he: Vec<(f64, f64)>,
}

impl FrontTally {
    pub fn add(&mut self, o: &FrontTally) {
        for (a, b) in [
            (&mut self.mass, &o.mass),
            (&mut self.mom_r, &o.mom_r),
            (&mut self.sum_v2, &o.sum_v2),
        ] {
            for (x, y) in a.iter_mut().zip(b) {
                *x += *y;
            }
        }
        // (the reading sorts them: their order here does not matter)
        self.he.extend_from_slice(&o.he);
    }
}

#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct FrontReading {
    pub radius: f64,
    pub peak_air_density: f64,
    pub peak_air_density_radius: f64,
    pub peak_air_pressure: f64,
    pub he_99_radius: f64,
}

impl FrontTracker {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        center: Vec3,
        w: f64,
        threshold: f64,
        p0: f64,
        air: u8,
        air_number_density: f64,
        lo: Vec3,
        hi: Vec3,
        mirrors: [bool; 6],
    ) -> Self {
        // usable radius: distance to the nearest face that does not pass through the centre
        let mut rmax = f64::INFINITY;
        for k in 0..3 {
            for (side, b) in [(0, lo[k]), (1, hi[k])] {
                let dist = (center[k] - b).abs();
                let mirror = mirrors[2 * k + side] && dist < 1e-12;
                if !mirror {
                    rmax = rmax.min(dist);
                }
            }
        }
        let nshell = ((rmax / w).floor() as usize).max(1);
        // fraction of each shell inside the domain from a Fibonacci set of directions
        const NDIR: usize = 20_000;
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let dirs: Vec<Vec3> = (0..NDIR)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / NDIR as f64;
                let r = (1.0 - z * z).sqrt();
                let phi = golden * i as f64;
                [r * phi.cos(), r * phi.sin(), z]
            })
            .collect();
        let shell_volume: Vec<f64> = (0..nshell)
            .map(|s| {
                let (r0, r1) = (s as f64 * w, (s + 1) as f64 * w);
                let rm = 0.5 * (r0 + r1);
                let inside = dirs
                    .iter()
                    .filter(|d| {
                        (0..3).all(|k| {
                            let x = center[k] + rm * d[k];
                            x >= lo[k] && x <= hi[k]
                        })
                    })
                    .count();
                inside as f64 / NDIR as f64 * 4.0 / 3.0
                    * std::f64::consts::PI
                    * (r1.powi(3) - r0.powi(3))
            })
            .collect();
        let measurable = shell_volume
            .iter()
            .map(|v| v * air_number_density >= MIN_SHELL_PARTICLES)
            .collect();
        FrontTracker {
            center,
            shell_width: w,
            threshold,
            ambient_pressure: p0,
            air_species: air,
            shell_volume,
            measurable,
        }
    }

    pub fn measure(
        &self,
        p: &Particles,
        pending: &[Pending],
        species: &[Species],
        removed_he_mass: f64,
    ) -> FrontReading {
        self.reading(self.tally(p, species), pending, species, removed_he_mass)
    }

    /// The shells' sums over the particles `p` (one rank's, or the whole gas), and the
    /// explosive particles' (radius, mass).
    pub fn tally(&self, p: &Particles, species: &[Species]) -> FrontTally {
        let ns = self.shell_volume.len();
        // the shells' sums in fixed point: the same for any storage order of the particles
        let mut mass = vec![Fixed::ZERO; ns];
        let mut mom_r = vec![Fixed::ZERO; ns];
        let mut sum_v2 = vec![Fixed::ZERO; ns];
        let mut he: Vec<(f64, f64)> = Vec::with_capacity(p.len() / 4);
        for i in 0..p.len() {
            let s = p.species[i];
            if s as usize >= species.len() {
                continue;
            }
            let d = sub(p.pos[i], self.center);
            let r = dot(d, d).sqrt();
            let m = species[s as usize].mass;
            if s == self.air_species {
                let b = (r / self.shell_width) as usize;
                if b < ns && r > 0.0 {
                    let v = p.vel[i];
                    let vr = dot(v, d) / r;
                    mass[b] += m;
                    mom_r[b] += m * vr;
                    sum_v2[b] += m * dot(v, v);
                }
            } else {
                he.push((r, m));
            }
        }
        FrontTally {
            mass,
            mom_r,
            sum_v2,
            he,
        }
    }

    /// The reading from the sums over the whole gas, with the explosive still waiting and
    /// the explosive mass that left the domain.
    pub fn reading(
        &self,
        t: FrontTally,
        pending: &[Pending],
        species: &[Species],
        removed_he_mass: f64,
    ) -> FrontReading {
        let ns = self.shell_volume.len();
        let FrontTally {
            mass,
            mom_r,
            sum_v2,
            mut he,
        } = t;
        for q in pending {
            let d = sub(q.pos, self.center);
            let m = species[q.species as usize].mass;
            he.push((dot(d, d).sqrt(), m));
        }
        let [mass, mom_r, sum_v2] =
            [mass, mom_r, sum_v2].map(|v| v.into_iter().map(Fixed::to_f64).collect::<Vec<_>>());
        // pressure relative to the mean radial velocity: sum m|v|^2 - M u_r^2 with u_r = P/M
        let mut reading = FrontReading::default();
        let mut front_bin = None;
        let mut pressure = vec![0.0; ns];
        for b in 0..ns {
            if mass[b] > 0.0 {
                let thermal = sum_v2[b] - mom_r[b] * mom_r[b] / mass[b];
                pressure[b] = thermal / (3.0 * self.shell_volume[b]);
            }
            if self.measurable[b] && pressure[b] >= self.threshold * self.ambient_pressure {
                front_bin = Some(b);
            }
        }
        if let Some(fb) = front_bin {
            reading.radius = (fb as f64 + 0.5) * self.shell_width;
            for b in (0..=fb).filter(|&b| self.measurable[b]) {
                let rho = mass[b] / self.shell_volume[b];
                if rho > reading.peak_air_density {
                    reading.peak_air_density = rho;
                    reading.peak_air_density_radius = (b as f64 + 0.5) * self.shell_width;
                }
                reading.peak_air_pressure = reading.peak_air_pressure.max(pressure[b]);
            }
        }
        // radius holding 99% of the explosive mass (mass that left the domain counts
        // outside). Float sums over the (radius, mass) pairs in sorted order: an order of
        // the particles themselves, not of their storage. Not fixed point: where the float
        // sums' rounding decided which particle crosses 99% (equal masses, a count a
        // multiple of 100), exact sums would move the reading by one particle.
        he.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let target = 0.99 * he.iter().fold(removed_he_mass, |a, &(_, m)| a + m);
        let mut acc = 0.0;
        reading.he_99_radius = f64::INFINITY;
        for (r, m) in he {
            acc += m;
            if acc >= target {
                reading.he_99_radius = r;
                break;
            }
        }
        reading
    }
}
