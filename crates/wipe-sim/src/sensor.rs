//! The wrist force/torque sensor: bias, white noise and a first-order low-pass.

use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// A force sensor reading the contact force with bias, Gaussian noise and a
/// first-order low-pass (`cutoff_hz`, default 100 Hz), sampled at the control rate.
/// Seeded: two sensors with the same seed read the same sequence.
#[derive(Debug, Clone)]
pub struct FtSensor {
    /// Standard deviation of the noise per axis (N).
    pub noise_std: f64,
    /// Constant bias (N), world axes.
    pub bias: Vector3<f64>,
    /// Low-pass cut-off (Hz); infinite for none.
    pub cutoff_hz: f64,
    /// Zero offset subtracted from every reading (N), set by taring: the reading of a
    /// sensor with nothing touching it (see [`FtSensor::tare`]).
    pub offset: Vector3<f64>,
    rng: Pcg64Mcg,
    state: Vector3<f64>,
    primed: bool,
}

impl FtSensor {
    /// A sensor with `noise_std` N noise, no bias, 100 Hz low-pass, seeded by `seed`.
    pub fn new(noise_std: f64, seed: u64) -> Self {
        Self {
            noise_std,
            bias: Vector3::zeros(),
            cutoff_hz: 100.0,
            offset: Vector3::zeros(),
            rng: Pcg64Mcg::seed_from_u64(seed),
            state: Vector3::zeros(),
            primed: false,
        }
    }

    /// An ideal sensor: no noise, no bias, no filter.
    pub fn ideal() -> Self {
        Self {
            cutoff_hz: f64::INFINITY,
            ..Self::new(0.0, 0)
        }
    }

    fn gaussian(&mut self) -> f64 {
        // Box-Muller; u1 in (0, 1]
        let u1: f64 = 1.0 - self.rng.random::<f64>();
        let u2: f64 = self.rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// One sample of the true force `force` after a period `dt`; returns the filtered
    /// reading.
    pub fn measure(&mut self, force: &Vector3<f64>, dt: f64) -> Vector3<f64> {
        let noise = if self.noise_std > 0.0 {
            Vector3::new(self.gaussian(), self.gaussian(), self.gaussian()) * self.noise_std
        } else {
            Vector3::zeros()
        };
        let raw = force + self.bias + noise;
        if !self.primed || !self.cutoff_hz.is_finite() {
            self.state = raw;
            self.primed = true;
        } else {
            let a = dt / (dt + 1.0 / (std::f64::consts::TAU * self.cutoff_hz));
            self.state += (raw - self.state) * a;
        }
        self.state - self.offset
    }

    /// The last filtered reading, less the offset.
    pub fn reading(&self) -> Vector3<f64> {
        self.state - self.offset
    }

    /// Tares the sensor: `mean` (the average of readings taken with nothing touching the
    /// tool, offset included) becomes the new zero.
    pub fn tare(&mut self, mean: &Vector3<f64>) {
        self.offset += mean;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_filter_tracks_a_step_with_its_time_constant_and_is_seeded() {
        let mut s = FtSensor::new(0.0, 1);
        s.measure(&Vector3::zeros(), 1e-3);
        let tau = 1.0 / (std::f64::consts::TAU * 100.0);
        let mut t = 0.0;
        let mut y = Vector3::zeros();
        while t < tau - 1e-12 {
            y = s.measure(&Vector3::new(0.0, 0.0, 10.0), 1e-4);
            t += 1e-4;
        }
        // one time constant: 63 % of the step (discrete filter, 1e-4 steps)
        assert!((y.z - 6.32).abs() < 0.1, "{y}");
        let mut a = FtSensor::new(0.1, 7);
        let mut b = FtSensor::new(0.1, 7);
        let f = Vector3::new(1.0, 2.0, 3.0);
        for _ in 0..10 {
            assert_eq!(a.measure(&f, 1e-3), b.measure(&f, 1e-3));
        }
    }

    #[test]
    fn taring_removes_the_bias_up_to_the_noise_of_the_average() {
        let mut s = FtSensor::new(0.05, 2);
        s.bias = Vector3::new(0.5, -0.3, 0.8);
        let mut sum = Vector3::zeros();
        for _ in 0..200 {
            sum += s.measure(&Vector3::zeros(), 1e-3);
        }
        s.tare(&(sum / 200.0));
        let mut after = Vector3::zeros();
        for _ in 0..200 {
            after += s.measure(&Vector3::new(0.0, 0.0, 10.0), 1e-3);
        }
        let mean = after / 200.0;
        // the 100 Hz filter is still rising for the first ~10 ms of the step
        assert!((mean - Vector3::new(0.0, 0.0, 10.0)).norm() < 0.6, "{mean}");
        let last = s.reading();
        assert!((last - Vector3::new(0.0, 0.0, 10.0)).norm() < 0.1, "{last}");
        assert!(s.reading().x.abs() < 0.1 && s.reading().y.abs() < 0.1);
    }

    #[test]
    fn noise_has_the_stated_deviation() {
        let mut s = FtSensor {
            cutoff_hz: f64::INFINITY,
            ..FtSensor::new(0.5, 3)
        };
        let n = 20000;
        let mut sum2 = 0.0;
        for _ in 0..n {
            sum2 += s.measure(&Vector3::zeros(), 1e-3).x.powi(2);
        }
        let std = (sum2 / n as f64).sqrt();
        assert!((std - 0.5).abs() < 0.02, "{std}");
    }
}
