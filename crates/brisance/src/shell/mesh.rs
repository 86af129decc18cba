//! Shell meshes: quads on nodes with a thickness per element, and flat-plate generators.

use crate::geometry::Vec3;
use serde::{Deserialize, Serialize};

/// A quadrilateral shell mesh in its reference configuration. The element normal follows the
/// right-hand rule of the node order.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ShellMesh {
    pub nodes: Vec<Vec3>,
    pub quads: Vec<[u32; 4]>,
    /// Thickness per element, m.
    pub thickness: Vec<f64>,
}

impl ShellMesh {
    /// Checks indices and thicknesses; the message names the element.
    pub fn validate(&self) -> Result<(), String> {
        if self.thickness.len() != self.quads.len() {
            return Err(format!(
                "shell mesh: {} thickness values for {} elements",
                self.thickness.len(),
                self.quads.len()
            ));
        }
        for (e, q) in self.quads.iter().enumerate() {
            for &n in q {
                if n as usize >= self.nodes.len() {
                    return Err(format!(
                        "shell mesh: element {e} refers to node {n}, but there are {} nodes",
                        self.nodes.len()
                    ));
                }
            }
            for i in 0..4 {
                for j in i + 1..4 {
                    if q[i] == q[j] {
                        return Err(format!(
                            "shell mesh: element {e} repeats node {} (triangles are not supported)",
                            q[i]
                        ));
                    }
                }
            }
            let t = self.thickness[e];
            if !(t.is_finite() && t > 0.0) {
                return Err(format!("shell mesh: element {e} has thickness {t}"));
            }
        }
        Ok(())
    }
}

/// Grid line coordinates from `lo` to `hi` with the window `[wlo, whi]` divided into `n`
/// equal elements and each border strip into about as many elements of the same size.
fn grid_lines(lo: f64, hi: f64, wlo: f64, whi: f64, n: usize) -> Vec<f64> {
    let h = (whi - wlo) / n as f64;
    let mut out = Vec::new();
    let strip = |a: f64, b: f64, out: &mut Vec<f64>| {
        let len = b - a;
        if len > 1e-9 * h {
            let m = ((len / h).round() as usize).max(1);
            for k in 0..m {
                out.push(a + len * k as f64 / m as f64);
            }
        }
    };
    strip(lo, wlo, &mut out);
    for k in 0..n {
        out.push(wlo + h * k as f64);
    }
    strip(whi, hi, &mut out);
    out.push(hi);
    out
}

/// In-plane axes (u, v) for a normal axis, cyclic so that u x v = +normal.
pub fn plane_axes(normal_axis: usize) -> (usize, usize) {
    ((normal_axis + 1) % 3, (normal_axis + 2) % 3)
}

/// Flat rectangular plate `[min, max]` in the plane `x[normal_axis] = offset` (in-plane
/// coordinates (u, v) are the axes after `normal_axis`, cyclically: for z normal, (x, y); for
/// x, (y, z); for y, (z, x)), normal along +normal_axis.
///
/// `window`: optional deformable window `(wmin, wmax)` inside the rectangle. Nodes outside it
/// or on one of its edges are clamped, except on window edges that coincide with the
/// rectangle's own edge: those are left free so that the caller can put symmetry planes
/// there (a quarter plate: `min` at the plate centre, `wmin == min`). Elements entirely
/// outside the window have only clamped nodes, so they are rigid.
/// `elements`: counts across the window (or the rectangle without one); the border strips
/// get elements of about the same size (the grid is a tensor product, spacing may differ).
/// Returns the mesh and, per node, whether the window clamps it.
#[allow(clippy::too_many_arguments)]
pub fn generate_plate_rect(
    min: [f64; 2],
    max: [f64; 2],
    offset: f64,
    normal_axis: usize,
    window: Option<([f64; 2], [f64; 2])>,
    elements: [usize; 2],
    thickness: f64,
) -> Result<(ShellMesh, Vec<bool>), String> {
    if normal_axis > 2 {
        return Err(format!(
            "plate: normal_axis must be 0, 1 or 2, got {normal_axis}"
        ));
    }
    if elements[0] == 0 || elements[1] == 0 {
        return Err("plate: element counts must be at least 1".into());
    }
    if !(max[0] > min[0] && max[1] > min[1]) {
        return Err(format!("plate: max {max:?} must exceed min {min:?}"));
    }
    if thickness.is_nan() || thickness <= 0.0 {
        return Err(format!(
            "plate: thickness must be positive, got {thickness}"
        ));
    }
    let (wmin, wmax) = window.unwrap_or((min, max));
    let tol = 1e-9 * (max[0] - min[0]).max(max[1] - min[1]);
    for i in 0..2 {
        if wmin[i] < min[i] - tol || wmax[i] > max[i] + tol || wmax[i] <= wmin[i] {
            return Err(format!(
                "plate: window {wmin:?}..{wmax:?} must lie inside {min:?}..{max:?}"
            ));
        }
    }
    let wmin = [wmin[0].max(min[0]), wmin[1].max(min[1])];
    let wmax = [wmax[0].min(max[0]), wmax[1].min(max[1])];
    let gu = grid_lines(min[0], max[0], wmin[0], wmax[0], elements[0]);
    let gv = grid_lines(min[1], max[1], wmin[1], wmax[1], elements[1]);
    let (iu, iv) = plane_axes(normal_axis);
    let mut nodes = Vec::with_capacity(gu.len() * gv.len());
    let mut clamped = Vec::with_capacity(gu.len() * gv.len());
    let has_window = window.is_some();
    let outside = |c: f64, k: usize| {
        (c <= wmin[k] + tol && wmin[k] > min[k] + tol)
            || (c >= wmax[k] - tol && wmax[k] < max[k] - tol)
    };
    for &v in &gv {
        for &u in &gu {
            let mut p = [0.0; 3];
            p[iu] = u;
            p[iv] = v;
            p[normal_axis] = offset;
            nodes.push(p);
            clamped.push(has_window && (outside(u, 0) || outside(v, 1)));
        }
    }
    let nu = gu.len();
    let mut quads = Vec::new();
    for j in 0..gv.len() - 1 {
        for i in 0..nu - 1 {
            let a = (j * nu + i) as u32;
            quads.push([a, a + 1, a + 1 + nu as u32, a + nu as u32]);
        }
    }
    let n = quads.len();
    Ok((
        ShellMesh {
            nodes,
            quads,
            thickness: vec![thickness; n],
        },
        clamped,
    ))
}

/// Flat rectangular plate centred at `center`, normal along `normal_axis`, in-plane `size`
/// (along the axes of [`plane_axes`]), with an optional centred deformable `window` (see
/// [`generate_plate_rect`]; here every window edge is inside the plate or on it, and a
/// window as large as the plate clamps nothing). Panics on invalid arguments; use
/// [`generate_plate_rect`] for a `Result`.
pub fn generate_plate(
    center: Vec3,
    normal_axis: usize,
    size: [f64; 2],
    window: Option<[f64; 2]>,
    elements: [usize; 2],
    thickness: f64,
) -> (ShellMesh, Vec<bool>) {
    let (iu, iv) = plane_axes(normal_axis.min(2));
    let c = [center[iu], center[iv]];
    let min = [c[0] - 0.5 * size[0], c[1] - 0.5 * size[1]];
    let max = [c[0] + 0.5 * size[0], c[1] + 0.5 * size[1]];
    let w = window.map(|w| {
        (
            [c[0] - 0.5 * w[0], c[1] - 0.5 * w[1]],
            [c[0] + 0.5 * w[0], c[1] + 0.5 * w[1]],
        )
    });
    generate_plate_rect(
        min,
        max,
        center[normal_axis.min(2)],
        normal_axis,
        w,
        elements,
        thickness,
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_and_border() {
        // 613 mm plate, 406 mm window, 10 elements across the window.
        let (m, cl) = generate_plate(
            [0.0; 3],
            2,
            [0.613, 0.613],
            Some([0.406, 0.406]),
            [10, 10],
            0.005,
        );
        m.validate().unwrap();
        // Border strips of 103.5 mm with elements of about 40.6 mm: 3 each side.
        assert_eq!(m.quads.len(), 16 * 16);
        let free = cl.iter().filter(|c| !**c).count();
        assert_eq!(free, 9 * 9);
        // Normal along +z.
        let q = m.quads[0];
        let p = |i: u32| m.nodes[i as usize];
        let d1 = crate::geometry::sub(p(q[2]), p(q[0]));
        let d2 = crate::geometry::sub(p(q[3]), p(q[1]));
        assert!(d1[0] * d2[1] - d1[1] * d2[0] > 0.0);
    }

    #[test]
    fn quarter_plate_leaves_symmetry_edges_free() {
        let (m, cl) = generate_plate_rect(
            [0.0, 0.0],
            [0.3065, 0.3065],
            0.0,
            0,
            Some(([0.0, 0.0], [0.203, 0.203])),
            [8, 8],
            0.005,
        )
        .unwrap();
        m.validate().unwrap();
        for (p, c) in m.nodes.iter().zip(&cl) {
            let inside = p[1] < 0.203 - 1e-9 && p[2] < 0.203 - 1e-9;
            assert_eq!(*c, !inside, "{p:?}");
            assert_eq!(p[0], 0.0);
        }
    }
}
