//! What the tests of sand on a plate share (tests/storage_order.rs, tests/rigid_bodies.rs):
//! the pile of spheres their cases load.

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
