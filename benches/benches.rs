//! The criterion suite. Throughput is in pixels (criterion prints Melem/s = Mpix/s).
//! Module tree:
//! - `conv`: 3x3 zero-padded convolution (asymmetric kernel), `gaussian3`, `gaussian(2.0)`.
//! - `features`: smoothing, fused gradient magnitude, Harris response, corner detection.
//! - `estimate`: conditioning on 1000 stacked measurements, dense and information form.
//! - `ransac`: the kit's 10,000-point line case (throughput in trials), a plane in 100,000
//!   3-D points.
//! - `kalman`: the kit's 100,000-step constant-velocity run (throughput in steps), and a
//!   64-state system on the general path.
//! - `bank`: the filter bank on many constant-velocity targets (throughput in
//!   filter-steps), against `FixedKalman` looped over them.
//! - `nonlinear`: the extended and unscented filters on a unicycle robot with range and
//!   bearing to two landmarks (throughput in steps).
//! - `twins`: every allocating image call beside its `_into` twin (`twin_<operation>`).
//! - `bytes`: the image operations on 8-bit input, read directly and converted first.
mod bank;
mod bytes;
mod conv;
mod estimate;
mod features;
mod kalman;
mod nonlinear;
mod ransac;
mod twins;

criterion::criterion_main!(
    conv::benches,
    features::benches,
    estimate::benches,
    kalman::benches,
    bank::benches,
    nonlinear::benches,
    ransac::benches,
    twins::benches,
    bytes::benches
);
