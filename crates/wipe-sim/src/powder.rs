//! The powder map: the target region as a grid of cells, with contact coverage and a
//! Preston-law removal model.

use crate::{Error, Result};
use nalgebra::{Point2, Vector2};
use tamp_core::Pose;

/// Preston's law of wear: the dirt in a cell under the pad decays as
/// `d' = -k p |v| d` (pressure `p`, sliding speed `|v|`), so one pass of a pad of length
/// `L` (along the motion) at force `F` over area `A` leaves `exp(-k F L / A)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preston {
    /// Wear coefficient `k` (1 / (Pa m)).
    pub k: f64,
}

impl Preston {
    /// The `k` for which one pass at `force` (N) of a pad of `area` (m^2) and `length`
    /// along the motion (m) removes the fraction `removal` (e.g. 0.97).
    pub fn calibrated(force: f64, area: f64, length: f64, removal: f64) -> Self {
        Self {
            k: -(1.0 - removal).ln() * area / (force * length),
        }
    }
}

/// A footprint on the surface: a rectangle of half extents `half` rotated by `yaw`
/// about its `centre` (world x, y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    /// Centre (world x, y).
    pub centre: Point2<f64>,
    /// Half extents along the rectangle's own axes.
    pub half: Vector2<f64>,
    /// Rotation about the surface normal (rad).
    pub yaw: f64,
}

impl Footprint {
    /// The footprint of a flat face whose frame is `pose` (its x, y axes span the face),
    /// projected onto a horizontal surface.
    pub fn of_pose(pose: &Pose, half: [f64; 2]) -> Self {
        let x = pose.rotation * nalgebra::Vector3::x();
        Self {
            centre: Point2::new(pose.translation.x, pose.translation.y),
            half: Vector2::new(half[0], half[1]),
            yaw: x.y.atan2(x.x),
        }
    }
    /// Whether the world point `p` lies in the footprint.
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        let d = p - self.centre;
        let (s, c) = self.yaw.sin_cos();
        let u = c * d.x + s * d.y;
        let v = -s * d.x + c * d.y;
        u.abs() <= self.half.x && v.abs() <= self.half.y
    }
    fn radius(&self) -> f64 {
        self.half.norm()
    }
}

/// The target region as a grid of square cells on a horizontal surface. A cell counts
/// as wiped when the pad passes over it in contact with a normal force at or above
/// `threshold` (default 2 N); its dirt (1 at the start) decays by [`Preston`]'s law
/// while the pad presses and slides over it. Blocked cells (under an obstacle's
/// footprint) are never touched.
#[derive(Debug, Clone)]
pub struct PowderMap {
    centre: Point2<f64>,
    yaw: f64,
    size: [f64; 2],
    cell: f64,
    nx: usize,
    ny: usize,
    wiped: Vec<bool>,
    blocked: Vec<bool>,
    dirt: Vec<f64>,
    /// Normal force (N) at which a pass counts as wiping.
    pub threshold: f64,
    /// The wear model.
    pub preston: Preston,
}

impl PowderMap {
    /// A region of `size` (m, along the region's x and y) centred at `centre`, rotated by
    /// `yaw`, with square cells of at most `cell` m, and the wear model `preston`.
    pub fn new(
        centre: Point2<f64>,
        size: [f64; 2],
        yaw: f64,
        cell: f64,
        preston: Preston,
    ) -> Result<Self> {
        if !(cell > 0.0
            && size[0] > 0.0
            && size[1] > 0.0
            && cell.is_finite()
            && size.iter().all(|s| s.is_finite()))
        {
            return Err(Error::InvalidConfig(
                "powder map needs positive finite size and cell".into(),
            ));
        }
        let nx = (size[0] / cell - 1e-9).ceil() as usize;
        let ny = (size[1] / cell - 1e-9).ceil() as usize;
        if nx.saturating_mul(ny) > 50_000_000 {
            return Err(Error::InvalidConfig(format!(
                "powder map of {nx} x {ny} cells is too large"
            )));
        }
        Ok(Self {
            centre,
            yaw,
            size,
            cell: (size[0] / nx as f64).max(size[1] / ny as f64),
            nx,
            ny,
            wiped: vec![false; nx * ny],
            blocked: vec![false; nx * ny],
            dirt: vec![1.0; nx * ny],
            threshold: 2.0,
            preston,
        })
    }

    /// Grid dimensions `(nx, ny)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }
    /// Cell edge (m); the larger of the two spacings when they differ.
    pub fn cell_size(&self) -> f64 {
        self.cell
    }

    /// World x, y of the centre of cell `(i, j)`.
    pub fn cell_centre(&self, i: usize, j: usize) -> Point2<f64> {
        let dx = self.size[0] / self.nx as f64;
        let dy = self.size[1] / self.ny as f64;
        let u = -0.5 * self.size[0] + (i as f64 + 0.5) * dx;
        let v = -0.5 * self.size[1] + (j as f64 + 0.5) * dy;
        let (s, c) = self.yaw.sin_cos();
        Point2::new(self.centre.x + c * u - s * v, self.centre.y + s * u + c * v)
    }

    /// Visits the cells whose centre lies in `fp`, row by row (rows of constant `j` are
    /// contiguous): for each row the cells inside form one interval of `i`, found in
    /// closed form, so the cost is the number of cells touched, not of a bounding box.
    fn for_cells_in(&mut self, fp: &Footprint, mut f: impl FnMut(&mut Self, usize)) {
        let dx = self.size[0] / self.nx as f64;
        let dy = self.size[1] / self.ny as f64;
        let (sr, cr) = self.yaw.sin_cos();
        let (sf, cf) = fp.yaw.sin_cos();
        // cell (i, j) centre in world: o + i ex + j ey
        let o = Point2::new(
            self.centre.x + cr * (-0.5 * self.size[0] + 0.5 * dx)
                - sr * (-0.5 * self.size[1] + 0.5 * dy),
            self.centre.y
                + sr * (-0.5 * self.size[0] + 0.5 * dx)
                + cr * (-0.5 * self.size[1] + 0.5 * dy),
        );
        let ex = Vector2::new(cr * dx, sr * dx);
        let ey = Vector2::new(-sr * dy, cr * dy);
        // footprint coordinates (u, v) of a world point p: u = (p - c) . a, v = (p - c) . b
        let a = Vector2::new(cf, sf);
        let b = Vector2::new(-sf, cf);
        let d0 = o - fp.centre;
        let (u0, ui, uj) = (d0.dot(&a), ex.dot(&a), ey.dot(&a));
        let (v0, vi, vj) = (d0.dot(&b), ex.dot(&b), ey.dot(&b));
        // j range from the footprint's extent along ey
        let r = fp.radius();
        let dc = fp.centre - self.centre;
        let vc = -sr * dc.x + cr * dc.y + 0.5 * self.size[1];
        let j_lo = ((vc - r) / dy - 0.5).floor().max(0.0) as usize;
        let j_hi = (((vc + r) / dy - 0.5).ceil().min(self.ny as f64 - 1.0)).max(-1.0);
        if j_hi < 0.0 {
            return;
        }
        // the interval of i with |c0 + i ci| <= h, intersected with [lo, hi]
        let clip = |c0: f64, ci: f64, h: f64, lo: f64, hi: f64| -> (f64, f64) {
            if ci.abs() < 1e-15 {
                return if c0.abs() <= h { (lo, hi) } else { (1.0, 0.0) };
            }
            let (t0, t1) = ((-h - c0) / ci, (h - c0) / ci);
            let (t0, t1) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
            (lo.max(t0), hi.min(t1))
        };
        let eps = 1e-12;
        for j in j_lo..=(j_hi as usize) {
            let jf = j as f64;
            let (lo, hi) = clip(u0 + jf * uj, ui, fp.half.x + eps, 0.0, self.nx as f64 - 1.0);
            let (lo, hi) = clip(v0 + jf * vj, vi, fp.half.y + eps, lo, hi);
            if lo > hi {
                continue;
            }
            let (i0, i1) = (lo.ceil() as usize, hi.floor());
            if i1 < i0 as f64 {
                continue;
            }
            let row = j * self.nx;
            for i in i0..=(i1 as usize) {
                f(self, row + i);
            }
        }
    }

    /// Marks the cells under `fp` as blocked (an obstacle stands there).
    pub fn block(&mut self, fp: &Footprint) {
        self.for_cells_in(fp, |m, k| m.blocked[k] = true);
    }
    /// Blocks exactly the cells under the resting obstacles (held ones are lifted off
    /// the surface and block nothing); call after obstacles move.
    pub fn block_resting(&mut self, obstacles: &crate::Obstacles) {
        self.clear_blocked();
        for fp in obstacles.resting_footprints() {
            self.block(&fp);
        }
    }

    /// Unblocks every cell.
    pub fn clear_blocked(&mut self) {
        self.blocked.fill(false);
    }

    /// Applies one interval `dt` of the pad with footprint `fp` pressing with
    /// `normal_force` (N) while sliding at `slide_speed` (m/s).
    pub fn update(&mut self, fp: &Footprint, normal_force: f64, slide_speed: f64, dt: f64) {
        if normal_force <= 0.0 {
            return;
        }
        let area = 4.0 * fp.half.x * fp.half.y;
        let pressure = normal_force / area;
        let keep = (-self.preston.k * pressure * slide_speed.abs() * dt).exp();
        let wipes = normal_force >= self.threshold;
        self.for_cells_in(fp, |m, k| {
            if !m.blocked[k] {
                m.dirt[k] *= keep;
                if wipes {
                    m.wiped[k] = true;
                }
            }
        });
    }

    /// Fraction of all cells wiped, in percent.
    pub fn coverage_pct(&self) -> f64 {
        100.0 * self.wiped.iter().filter(|w| **w).count() as f64 / self.wiped.len() as f64
    }
    /// Fraction of the unblocked cells wiped, in percent.
    pub fn coverage_free_pct(&self) -> f64 {
        let free = self.blocked.iter().filter(|b| !**b).count();
        if free == 0 {
            return 0.0;
        }
        100.0
            * self
                .wiped
                .iter()
                .zip(&self.blocked)
                .filter(|(w, b)| **w && !**b)
                .count() as f64
            / free as f64
    }
    /// Mean dirt removed over all cells, in percent.
    pub fn removal_pct(&self) -> f64 {
        100.0 * (1.0 - self.dirt.iter().sum::<f64>() / self.dirt.len() as f64)
    }
    /// Number of blocked cells.
    pub fn blocked_cells(&self) -> usize {
        self.blocked.iter().filter(|b| **b).count()
    }
    /// Whether cell `(i, j)` was wiped.
    /// `None` outside the grid.
    pub fn is_wiped(&self, i: usize, j: usize) -> Option<bool> {
        (i < self.nx && j < self.ny).then(|| self.wiped[j * self.nx + i])
    }
    /// Remaining dirt of cell `(i, j)` in `[0, 1]`.
    /// `None` outside the grid.
    pub fn dirt(&self, i: usize, j: usize) -> Option<f64> {
        (i < self.nx && j < self.ny).then(|| self.dirt[j * self.nx + i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    fn pad_at(x: f64, y: f64) -> Footprint {
        let pose = Pose::from_parts(
            Translation3::new(x, y, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        );
        Footprint::of_pose(&pose, [0.07, 0.025])
    }

    /// One pass of the 140 x 50 mm pad at 10 N along y over a 10 cm strip.
    fn one_pass(map: &mut PowderMap, force: f64) {
        let v = 0.1;
        let dt = 1e-3;
        let mut y = -0.3;
        while y <= 0.3 {
            map.update(&pad_at(0.0, y), force, v, dt);
            y += v * dt;
        }
    }

    #[test]
    fn one_pass_at_ten_newtons_removes_the_calibrated_fraction() {
        let pre = Preston::calibrated(10.0, 0.14 * 0.05, 0.05, 0.97);
        let mut map = PowderMap::new(Point2::origin(), [0.10, 0.50], 0.0, 0.002, pre).unwrap();
        assert_eq!(map.shape(), (50, 250));
        one_pass(&mut map, 10.0);
        assert!((map.coverage_pct() - 100.0).abs() < 1e-12);
        assert!(
            (map.removal_pct() - 97.0).abs() < 0.1,
            "{}",
            map.removal_pct()
        );
        // below the threshold nothing counts as wiped, but some dirt goes
        let mut light = PowderMap::new(Point2::origin(), [0.10, 0.50], 0.0, 0.002, pre).unwrap();
        one_pass(&mut light, 1.5);
        assert_eq!(light.coverage_pct(), 0.0);
        assert!(light.removal_pct() > 10.0);
    }

    #[test]
    fn the_row_scan_visits_exactly_the_cells_inside() {
        let pre = Preston { k: 1.0 };
        for (k, yaw_map) in [0.0, 0.4, -1.2].into_iter().enumerate() {
            for m in 0..12 {
                let mut map =
                    PowderMap::new(Point2::new(0.1, -0.05), [0.12, 0.3], yaw_map, 0.003, pre)
                        .unwrap();
                let x = m as f64;
                let fp = Footprint {
                    centre: Point2::new(
                        0.1 + 0.05 * (x * 1.7).sin(),
                        -0.05 + 0.16 * (x * 0.9 + k as f64).cos(),
                    ),
                    half: Vector2::new(0.01 + 0.005 * x, 0.03),
                    yaw: 0.37 * x - 1.0,
                };
                map.block(&fp);
                let (nx, ny) = map.shape();
                for i in 0..nx {
                    for j in 0..ny {
                        let inside = fp.contains(&map.cell_centre(i, j));
                        assert_eq!(
                            map.blocked[j * nx + i],
                            inside,
                            "cell {i} {j}, case {k} {m}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn blocked_cells_stay_dirty() {
        let pre = Preston::calibrated(10.0, 0.14 * 0.05, 0.05, 0.97);
        let mut map = PowderMap::new(Point2::origin(), [0.10, 0.50], 0.0, 0.002, pre).unwrap();
        map.block(&Footprint {
            centre: Point2::new(0.0, 0.1),
            half: Vector2::new(0.025, 0.025),
            yaw: 0.3,
        });
        let blocked = map.blocked_cells();
        // a 5 x 5 cm square is 625 cells of 2 mm
        assert!((blocked as f64 - 625.0).abs() < 40.0, "{blocked}");
        one_pass(&mut map, 10.0);
        let total = 50.0 * 250.0;
        assert!((map.coverage_pct() - 100.0 * (total - blocked as f64) / total).abs() < 1e-9);
        assert!((map.coverage_free_pct() - 100.0).abs() < 1e-9);
        let c = map.cell_centre(25, 175); // (0.001, 0.101): under the obstacle
        assert!(c.y > 0.09 && c.y < 0.11);
        assert_eq!(map.dirt(25, 175), Some(1.0));
        assert_eq!(map.dirt(50, 0), None);
        assert_eq!(map.is_wiped(25, 175), Some(false));
    }
}
