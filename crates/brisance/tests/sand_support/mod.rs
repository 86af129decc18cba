//! What the tests of sand on a plate share (tests/storage_order.rs, tests/rigid_bodies.rs,
//! and the command line's tests/cli_ranks.rs): the piles of spheres their cases load, and
//! the case of a charge buried in them.

// each test uses some of them
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// A 4 x 4 x 4 block of touching 4 mm spheres resting 2 mm above a plate at z = 0 (the
/// soil box `[-0.02, 0.02]^2 x [0.002, 0.04]`), each layer shifted by 0.1 mm, written as
/// `dir/pile.csv`; returns the file.
pub fn write_sand_pile(dir: &Path) -> PathBuf {
    let r = 4e-3;
    let mut packing = String::from("x_m,y_m,z_m,radius_m\n");
    for k in 0..64 {
        let (i, j, l) = (k % 4, (k / 4) % 4, k / 16);
        let x = [
            -0.0123 + 2.05 * r * i as f64,
            -0.0123 + 2.05 * r * j as f64 + 1e-4 * l as f64,
            0.001 + 0.002 + r + 2.05 * r * l as f64,
        ];
        packing += &format!("{:e},{:e},{:e},{:e}\n", x[0], x[1], x[2], r);
    }
    std::fs::create_dir_all(dir).unwrap();
    let file = dir.join("pile.csv");
    std::fs::write(&file, packing).unwrap();
    file
}

/// 4 mm spheres of wet sand on a lattice in the box of `BURIED_CASE`, less those that would
/// reach into the charge, as `dir/sand.csv`.
pub fn write_buried_sand(dir: &Path) {
    let r = 4e-3;
    let pitch = 2.05 * r;
    let mut packing = String::from("x_m,y_m,z_m,radius_m\n");
    for l in 0..3 {
        for j in 0..6 {
            for i in 0..6 {
                let x = [
                    -0.0205 + pitch * i as f64,
                    -0.0205 + pitch * j as f64,
                    -r - 1e-4 - pitch * l as f64,
                ];
                let to_charge = (x[0] * x[0] + x[1] * x[1] + (x[2] + 0.012).powi(2)).sqrt();
                if to_charge > 0.005 + r + 1e-3 {
                    packing += &format!("{:e},{:e},{:e},{:e}\n", x[0], x[1], x[2], r);
                }
            }
        }
    }
    std::fs::write(dir.join("sand.csv"), packing).unwrap();
}

pub const BURIED_CASE: &str = r#"
[run]
end_time = "0.8 ms"
seed = 3
[domain]
min = [-0.05, -0.05, -0.05]
max = [0.05, 0.05, 0.07]
faces = { x_min = "free", x_max = "free", y_min = "free", y_max = "free", z_min = "reflect", z_max = "free" }
[[charges]]
explosive = "M46"
geometry = { shape = "sphere", center = [0, 0, -0.012], radius = "5 mm" }
n_particles = 4000
[air]
n_particles = 6000
[[shells]]
name = "plate"
thickness = "2 mm"
material = { model = "elastic", density = 7850, youngs_modulus = "210 GPa", poisson_ratio = 0.3 }
plate = { normal = "z", position = 0.03, min = [-0.04, -0.04], max = [0.04, 0.04], elements = [8, 8] }
[[shells.constraints]]
region = { shape = "box", min = [-0.05, -0.05, 0.02], max = [0.05, -0.039, 0.04] }
fix = "clamped"
[dem]
preset = "sand_wet"
packing = "sand.csv"
soil = { min = [-0.025, -0.025, -0.025], max = [0.025, 0.025, 0] }
radius = "4 mm"
box_walls = false
[output]
history_interval = "0.02 ms"
vtk = false
"#;
