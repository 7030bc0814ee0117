//! The contract table itself ([`CONTRACT`]): every variable of the gyro in the order of
//! the FMU's variables, with the reason for each range beside it, and the constants the
//! ranges are written with ([`TUNING_GAIN_MAX`], [`MAX_SEED`], the [`FIDELITY`]
//! enumeration).

use super::entry::{Entry, Enumeration, Kind};
use super::slot::{Calculated, Device, Electronic, Input, Noise, Numeric, Output, Slot};

/// The resonator models of the closed loop (`Fidelity`).
pub const FIDELITY: Enumeration = Enumeration {
    name: "Fidelity",
    description: "Resonator model of the closed loop",
    items: &["envelope", "carrier"],
    meanings: &[
        "averaged complex amplitudes in the NCO frame (fast; hours of simulated time)",
        "the full real model at the 3.15 MHz carrier (the reference; slow)",
    ],
};

/// The mode-matching servo (`ModeMatching`).
pub const MODE_MATCHING: Enumeration = Enumeration {
    name: "ModeMatching",
    description: "Mode-matching servo of the tuning gain",
    items: &["off", "servo"],
    meanings: &[
        "the tuning gain stays as calibrated (or as the input sets it)",
        "a pilot tone and a lock-in on the rate channel keep the modes matched (pilot-tone method, Ezekwe and Boser 2008)",
    ],
};

/// The device presets (`Preset`).
pub const PRESET: Enumeration = Enumeration {
    name: "Preset",
    description: "Device preset: the paper's simulated or measured device",
    items: &["paper_simulated", "paper_measured"],
    meanings: &[
        "the paper's simulated device: motional_resistance 1082 ohm (COMSOL), sense_coupling_ratio 2",
        "the measured device: motional_resistance 1300 ohm (Fig. 4's -23 dB), sense_coupling_ratio 2.3675 fitted to the measured 1.57 nA/(deg/s)",
    ],
};

/// The largest `|tuning gain|` (the `tuning_gain` input's range and the largest
/// `tuning_gain_limit`): a displacement feedback that softens or stiffens by more than
/// half of `k` is not a tuning.
pub const TUNING_GAIN_MAX: f64 = 0.5;

/// Largest `seed`: `2⁵³`, so that it travels exactly as an `f64`.
pub const MAX_SEED: f64 = 9_007_199_254_740_992.0;

/// The knowns the device figures depend on.
const DEVICE_KNOWNS: &[&str] = &[
    "f0",
    "quality_factor",
    "split_ppm",
    "misalignment_deg",
    "q_mismatch_ppm",
    "cross_damping_ppm",
    "angular_gain",
    "effective_mass",
    "motional_resistance",
    "sense_coupling_ratio",
    "electrode_pair_angle_deg",
    "tcf_ppm_per_K",
    "q_difference_pct",
    "feedthrough_pickoff",
    "feedthrough_sense",
    "auto_align",
    "alpha_resolution",
    "tuning_gain_resolution",
    "tuning_gain_limit",
];

const SPLIT_KNOWNS: &[&str] = &["alpha_in", "alpha_out", "tuning_gain", "temperature"];

/// What the closed-form eigenmode coefficients depend on (with `auto_align`).
const ALIGNMENT_KNOWNS: [&str; 6] = [
    "f0",
    "split_ppm",
    "misalignment_deg",
    "electrode_pair_angle_deg",
    "auto_align",
    "alpha_resolution",
];

/// `first`, then `rest`, as one array (`N` is their total length).
const fn join<const N: usize>(first: &[&'static str], rest: &[&'static str]) -> [&'static str; N] {
    assert!(first.len() + rest.len() == N);
    let mut out = [""; N];
    let mut i = 0;
    while i < N {
        out[i] = if i < first.len() {
            first[i]
        } else {
            rest[i - first.len()]
        };
        i += 1;
    }
    out
}

const APPLIED_ALPHA_IN_KNOWNS: [&str; 7] = join(&["alpha_in"], &ALIGNMENT_KNOWNS);

const APPLIED_ALPHA_OUT_KNOWNS: [&str; 7] = join(&["alpha_out"], &ALIGNMENT_KNOWNS);

const APPLIED_GAIN_KNOWNS: [&str; 9] = join(
    &join::<7>(&["tuning_gain"], &ALIGNMENT_KNOWNS),
    &["tuning_gain_resolution", "tuning_gain_limit"],
);

use Device as D;
use Electronic as E;
use Noise as N;

/// The table, in the order of the FMU's variables (its value references are numbered per
/// type in this order: append, never reorder). Each range's reason is beside it.
pub const CONTRACT: &[Entry] = &[
    // ±1000 rad/s (57 000 deg/s) is beyond any gyro's full scale; the bound keeps the
    // Coriolis term far from overflow.
    Entry::input("rate", Input::Rate)
        .unit("rad/s")
        .display("deg/s")
        .start(0.0)
        .range(-1000.0, 1000.0)
        .describe("rotation rate about the sensitive axis"),
    // Eigenmode coefficients of the virtual electrodes: the closed form stays within a
    // few units for any device of the table's ranges; ±1000 is a potentiometer's whole
    // span many times over and keeps u(alpha) normalizable.
    Entry::input("alpha_in", Input::AlphaIn)
        .start(1.0)
        .range(-1000.0, 1000.0)
        .describe("eigenmode coefficient, drive pair (ignored with auto_align)"),
    Entry::input("alpha_out", Input::AlphaOut)
        .start(1.0)
        .range(-1000.0, 1000.0)
        .describe("eigenmode coefficient, pickoff and sense pairs (ignored with auto_align)"),
    // A feedback that changes k by more than half is not a tuning.
    Entry::input("tuning_gain", Input::TuningGain)
        .start(0.0)
        .range(-TUNING_GAIN_MAX, TUNING_GAIN_MAX)
        .describe("displacement-feedback coefficient relative to k; positive softens (ignored with auto_align)"),
    // 1 K to 1000 K: with |tcf_ppm_per_K| <= 1000 the frequency factor stays in [0.3, 1.7].
    Entry::input("temperature", Input::Temperature)
        .unit("K")
        .display("degC")
        .start(300.0)
        .range(1.0, 1000.0)
        .describe("die temperature"),
    // 0 V (drive off) to 100 V, beyond any MEMS drive; > 0 at initialization (a rule:
    // the scale factor is calibrated with the drive on).
    Entry::input("drive_voltage", Input::DriveVoltage)
        .unit("V")
        .start(0.09)
        .range(0.0, 100.0)
        .describe("NCO drive amplitude (peak); > 0 at initialization"),
    Entry::output("rate_estimate", Output::RateEstimate, Kind::Real)
        .unit("rad/s")
        .display("deg/s")
        .describe("calibrated rate output: in-phase sense current over the scale factor"),
    Entry::output("quadrature_estimate", Output::QuadratureEstimate, Kind::Real)
        .unit("rad/s")
        .display("deg/s")
        .describe("quadrature sense current in rate units"),
    Entry::output("i_drive", Output::IDrive, Kind::Real)
        .unit("A")
        .display("nA")
        .describe("instantaneous pickoff current at the communication point"),
    Entry::output("i_sense", Output::ISense, Kind::Real)
        .unit("A")
        .display("nA")
        .describe("instantaneous sense current at the communication point"),
    Entry::output("i_drive_amplitude", Output::IDriveAmplitude, Kind::Real)
        .unit("A")
        .display("nA")
        .describe("demodulated, filtered pickoff current amplitude"),
    Entry::output("i_sense_inphase", Output::ISenseInphase, Kind::Real)
        .unit("A")
        .display("nA")
        .describe("demodulated, filtered in-phase sense current"),
    Entry::output("i_sense_quadrature", Output::ISenseQuadrature, Kind::Real)
        .unit("A")
        .display("nA")
        .describe("demodulated, filtered quadrature sense current"),
    Entry::output("drive_frequency", Output::DriveFrequency, Kind::Real)
        .unit("Hz")
        .describe("NCO (drive) frequency"),
    Entry::output("frequency_split", Output::FrequencySplit, Kind::Real)
        .unit("Hz")
        .depends_on(SPLIT_KNOWNS)
        .describe("drive-sense natural frequency split of the tuned device (modal analysis)"),
    Entry::output("pll_locked", Output::PllLocked, Kind::Boolean).describe(
        "drive loop locked (phase error below 0.1 rad, amplitude above half its calibrated value)",
    ),
    // 1 kHz (the slowest tuning-fork gyros are ~5 kHz) to 100 MHz (above any bulk-acoustic
    // gyro): k = m (2 pi f0)^2 stays finite and positive over the mass range.
    Entry::parameter("f0", Slot::Device(D::F0), Kind::Real)
        .unit("Hz")
        .start(3.15e6)
        .range(1e3, 1e8)
        .describe("nominal resonance frequency at 300 K"),
    // 10 (a resonator in air; the averaged envelope needs Q >> 1) to 1e6 (a vacuum-packaged
    // MEMS): above a few 1e6 the default coefficient grid's avoided crossing (0.03 ppm of
    // split) exceeds the half-bandwidth and the drive loop has no lock point.
    Entry::parameter("quality_factor", Slot::Device(D::QualityFactor), Kind::Real)
        .start(6300.0)
        .range(10.0, 1e6)
        .describe("mean quality factor of the two modes at 300 K"),
    // 0 to 1e4 ppm (1 %): beyond that the device is not a mode-matched gyro (2e6 ppm would
    // put mode 1 at zero frequency), and the matching gain (≈ 2 split) fed through the
    // default pickoff feedthrough leaves the drive loop no lock point near 1e5 ppm.
    Entry::parameter("split_ppm", Slot::Device(D::SplitPpm), Kind::Real)
        .start(107.0)
        .range(0.0, 1e4)
        .describe("as-fabricated frequency split (f2-f1)/f0 in ppm"),
    // A mode's angle is defined modulo 180 deg: [-90, 90] covers every orientation.
    Entry::parameter("misalignment_deg", Slot::Device(D::MisalignmentDeg), Kind::Real)
        .unit("deg")
        .start(10.0)
        .range(-90.0, 90.0)
        .describe("angle of eigenmode 1 from electrode axis e_a (modal plane)"),
    // +-1e6 ppm: the two modes' damping differ by up to a factor 3; with cross_damping_ppm
    // the damping matrix must stay definite (a rule).
    Entry::parameter("q_mismatch_ppm", Slot::Device(D::QMismatchPpm), Kind::Real)
        .start(0.0)
        .range(-1e6, 1e6)
        .describe("damping mismatch 2 dc/c along the electrode axes in ppm (positive: axis a has the higher Q)"),
    // +-5e5 ppm: c12 up to half of c; alone it keeps the damping definite.
    Entry::parameter("cross_damping_ppm", Slot::Device(D::CrossDampingPpm), Kind::Real)
        .start(0.0)
        .range(-5e5, 5e5)
        .describe("cross-damping c12/c in ppm"),
    // 1e-3 (a Coriolis coupling too weak to sense) to 1 (the lumped-mass ideal).
    Entry::parameter("angular_gain", Slot::Device(D::AngularGain), Kind::Real)
        .start(0.876)
        .range(1e-3, 1.0)
        .describe("angular gain A_g of the Coriolis coupling"),
    // 1e-15 kg (a 1 pg resonator) to 1e-2 kg (a macroscopic hemispherical resonator):
    // stiffness, damping and transduction stay far from underflow and overflow.
    Entry::parameter("effective_mass", Slot::Device(D::EffectiveMass), Kind::Real)
        .unit("kg")
        .start(20e-9)
        .range(1e-15, 1e-2)
        .describe("effective modal mass"),
    // 1 Ohm to 1 GOhm spans piezoelectric (~1 kOhm) and capacitive (~1 MOhm) transducers.
    Entry::parameter("motional_resistance", Slot::Device(D::MotionalResistance), Kind::Real)
        .unit("Ohm")
        .start(1082.0)
        .range(1.0, 1e9)
        .describe("motional resistance of one electrode pair"),
    // 1e-3 to 1e3: the sense pairs' transduction relative to the drive pair's.
    Entry::parameter("sense_coupling_ratio", Slot::Device(D::SenseCouplingRatio), Kind::Real)
        .start(2.0)
        .range(1e-3, 1e3)
        .describe("sense to drive transduction ratio eta_s/eta_d"),
    // 1 to 179 deg: the two electrodes of a pair must span the modal plane.
    Entry::parameter(
        "electrode_pair_angle_deg",
        Slot::Device(D::ElectrodePairAngleDeg),
        Kind::Real,
    )
    .unit("deg")
    .start(90.0)
    .range(1.0, 179.0)
    .describe("angle between the electrodes of a pair (modal plane)"),
    // +-1000 ppm/K, 30 times silicon's: over the temperature range the natural frequency
    // stays positive.
    Entry::parameter("tcf_ppm_per_K", Slot::Device(D::TcfPpmPerK), Kind::Real)
        .unit("ppm/K")
        .start(-12.0)
        .range(-1000.0, 1000.0)
        .describe("temperature coefficient of frequency"),
    // 0.01 Hz to 10 kHz: a drive loop slower than 0.01 Hz never locks in a run, one
    // faster than 10 kHz is beyond the envelope's averaging (and DBL_MAX gave an infinite
    // drive frequency).
    Entry::parameter(
        "pll_bandwidth_hz",
        Slot::Electronics(E::PllBandwidthHz),
        Kind::Real,
    )
    .unit("Hz")
    .start(50.0)
    .range(0.01, 1e4)
    .describe("closed-loop bandwidth of the drive PLL"),
    // 0.01 Hz to 1 MHz; at most 5 % of f0 (a rule: the demodulators must filter 2 f0).
    Entry::parameter("lpf_cutoff_hz", Slot::Electronics(E::LpfCutoffHz), Kind::Real)
        .unit("Hz")
        .start(1000.0)
        .range(0.01, 1e6)
        .describe("cutoff of the demodulator low-pass filters (2nd-order Butterworth), at most 5 % of f0"),
    // A phase is defined modulo 360 deg.
    Entry::parameter("sense_phase_deg", Slot::Electronics(E::SensePhaseDeg), Kind::Real)
        .unit("deg")
        .start(0.0)
        .range(-180.0, 180.0)
        .describe("phase shift of the sense demodulation"),
    Entry::parameter("start_locked", Slot::Electronics(E::StartLocked), Kind::Boolean)
        .start(1.0)
        .describe("start at the steady operating point (PLL locked, envelopes settled)"),
    Entry::parameter("auto_align", Slot::Electronics(E::AutoAlign), Kind::Boolean)
        .start(1.0)
        .describe("apply the closed-form eigenmode coefficients and tuning gain at initialization"),
    // A coefficient step beyond 1 cannot approach alpha ~ 1. The start, 1/200, is fitted:
    // the default device's quadrature reduction (RMS over the quantization cell) is then
    // 35.7 dB, the paper's ~35 dB (the potentiometers' resolution is not given).
    Entry::parameter(
        "alpha_resolution",
        Slot::Electronics(E::AlphaResolution),
        Kind::Real,
    )
    .start(0.005)
    .range(0.0, 1.0)
    .describe("step of the eigenmode coefficients (0 = exact), like the paper's potentiometers; the default 1/200 is fitted to the paper's ~35 dB quadrature reduction"),
    Entry::parameter("fidelity", Slot::Numerics(Numeric::Fidelity), Kind::Enumeration(&FIDELITY))
        .start(0.0)
        .describe("resonator model: envelope (averaged, fast) or carrier (full 3.15 MHz)"),
    // The integrators' usable tolerances in double precision.
    Entry::parameter("rtol", Slot::Numerics(Numeric::Rtol), Kind::Real)
        .start(1e-8)
        .range(1e-14, 1e-2)
        .describe("relative tolerance of the integration (the importer's tolerance overrides it when given)"),
    Entry::parameter("noise", Slot::Noise(N::Enabled), Kind::Boolean)
        .start(0.0)
        .describe("noise sources on: Brownian force, sense current, flicker bias, NCO phase noise"),
    // Exact as an f64 (the FMU's Integer narrows it to [0, 2^31 - 1]).
    Entry::parameter("seed", Slot::Noise(N::Seed), Kind::Integer)
        .start(1.0)
        .range(0.0, MAX_SEED)
        .describe("seed of every noise source (the same seed gives the same output bit for bit)"),
    Entry::parameter("brownian_noise", Slot::Noise(N::Brownian), Kind::Boolean)
        .start(1.0)
        .describe("Brownian (thermomechanical) force noise 4 k_B T C on the modes (with noise on)"),
    // 0 (off) to 1 uA/sqrt(Hz), a million times a good transimpedance amplifier's.
    Entry::parameter(
        "sense_current_noise",
        Slot::Noise(N::SenseCurrentNoise),
        Kind::Real,
    )
    // A/sqrt(Hz) has no SI base-unit form with whole exponents (what an FMU declares), so
    // the unit is in the description.
    .start(2.185e-11)
    .range(0.0, 1e-6)
    .describe("sense-amplifier input current noise density in A/sqrt(Hz), one-sided (0 = off; the default gives the paper's ARW of 0.86 deg/sqrt(h))"),
    // 0 (off) to 1 rad/s (2e5 deg/h, no gyro's).
    Entry::parameter("bias_instability", Slot::Noise(N::BiasInstability), Kind::Real)
        .unit("rad/s")
        .display("deg/h")
        .start(125.0 / 3600.0 * (std::f64::consts::PI / 180.0))
        .range(0.0, 1.0)
        .describe("flicker (1/f) bias of the sense channel as an IEEE 952 bias-instability coefficient (0 = off; default 125 deg/h)"),
    // 0 (off) to 1 rad^2/Hz at 1 Hz (0 dBc/Hz, no oscillator's).
    Entry::parameter("nco_phase_noise", Slot::Noise(N::NcoPhaseNoise), Kind::Real)
        .unit("rad2/Hz")
        .start(1e-10)
        .range(0.0, 1.0)
        .describe("1/f demodulation phase noise: one-sided phase PSD at 1 Hz offset (0 = off)"),
    // The flicker band's top (100 Hz) needs ten samples per period; the grid must stay far
    // below the carrier (a band-limited envelope).
    Entry::parameter("noise_sample_rate", Slot::Noise(N::SampleRate), Kind::Real)
        .unit("Hz")
        .start(1e4)
        .range(1e3, 1e6)
        .describe("sampling rate of the white noise sources (the PSD is exact well below it)"),
    Entry::calculated("applied_alpha_in", Calculated::AppliedAlphaIn)
        .depends_on(&APPLIED_ALPHA_IN_KNOWNS)
        .describe("drive-pair coefficient in use (closed form with auto_align)"),
    Entry::calculated("applied_alpha_out", Calculated::AppliedAlphaOut)
        .depends_on(&APPLIED_ALPHA_OUT_KNOWNS)
        .describe("pickoff/sense-pair coefficient in use (closed form with auto_align)"),
    Entry::calculated("applied_tuning_gain", Calculated::AppliedTuningGain)
        .depends_on(&APPLIED_GAIN_KNOWNS)
        .describe("tuning gain in use (closed form with auto_align)"),
    Entry::calculated("scale_factor", Calculated::ScaleFactor)
        .unit("A.s/rad")
        .display("nA/(deg/s)")
        .depends_on(DEVICE_KNOWNS)
        .describe("in-phase sense current per rad/s, calibrated at initialization at the operating point"),
    // Appended after the first release's variables, so their value references stay.
    // A gain step beyond the gain's range cannot be applied.
    Entry::parameter(
        "tuning_gain_resolution",
        Slot::Electronics(E::TuningGainResolution),
        Kind::Real,
    )
    // The start, 2^-27, is a stated level: a 28-bit signed coefficient over the +-0.5 of
    // the input, at most 0.002 ppm of split (the paper's FPGA word length is not given).
    .start(1.0 / 134_217_728.0)
    .range(0.0, TUNING_GAIN_MAX)
    .describe("step of the tuning gain the interface applies (0 = exact): the closed-form gain, an input gain and the servo's are rounded to multiples of it; default 2^-27, a stated level"),
    Entry::parameter(
        "tuning_gain_limit",
        Slot::Electronics(E::TuningGainLimit),
        Kind::Real,
    )
    .start(TUNING_GAIN_MAX)
    .range(0.0, TUNING_GAIN_MAX)
    .describe("largest |tuning gain| the interface can apply with auto_align: the rounded gain is clipped to the largest multiple of the step within it"),
    // The second wave (issue 13), appended. Temperature curves per eigenmode: over the
    // input's 1..1000 K the frequency and Q factors must stay positive (a rule at each
    // temperature); the bounds are 100 times Fig. 6's fitted values.
    Entry::parameter("tcf2_ppm_per_K2", Slot::Device(D::Tcf2PpmPerK2), Kind::Real)
        .unit("ppm/K2")
        .start(0.0)
        .range(-1.0, 1.0)
        .describe("mean quadratic temperature coefficient of frequency (the paper gives a linear TCF only)"),
    Entry::parameter("split_tc_ppm_per_K", Slot::Device(D::SplitTcPpmPerK), Kind::Real)
        .unit("ppm/K")
        .start(0.0)
        .range(-100.0, 100.0)
        .describe("linear temperature coefficient of the split (ppm of f0 per K)"),
    // Fitted to Fig. 6: the split largest at 300 K (107 ppm, the paper's maximum) and 6 ppm
    // smaller at +100 degC (the paper's 6 ppm variation): -6/73.15^2.
    Entry::parameter("split_tc2_ppm_per_K2", Slot::Device(D::SplitTc2PpmPerK2), Kind::Real)
        .unit("ppm/K2")
        .start(-6.0 / (73.15 * 73.15))
        .range(-1.0, 1.0)
        .describe("quadratic temperature coefficient of the split (default fitted to Fig. 6: 6 ppm over -40..+100 degC)"),
    // Fitted to Fig. 6: 2.2 % over the 140 K of -40..+100 degC; the paper gives the size,
    // not the sign (Q falling with temperature is this model's assumption).
    Entry::parameter("q_tc_ppm_per_K", Slot::Device(D::QTcPpmPerK), Kind::Real)
        .unit("ppm/K")
        .start(-2.2e4 / 140.0)
        .range(-1000.0, 1000.0)
        .describe("temperature coefficient of both modes' Q (default fitted to Fig. 6: 2.2 % over -40..+100 degC)"),
    // Fitted to Fig. 6's largest difference (3.2 %); +-100 % keeps both Q positive (a
    // factor 3 between them).
    Entry::parameter("q_difference_pct", Slot::Device(D::QDifferencePct), Kind::Real)
        .start(3.2)
        .range(-100.0, 100.0)
        .describe("(Q1 - Q2)/Q of the eigenmodes in percent (default fitted to Fig. 6's 3.2 %; eigenmode 1, the drive mode, the higher)"),
    // An axis is defined modulo 180 deg.
    Entry::parameter("damping_axis_offset_deg", Slot::Device(D::DampingAxisOffsetDeg), Kind::Real)
        .unit("deg")
        .start(0.0)
        .range(-90.0, 90.0)
        .describe("angle of the modal damping axes from the eigen axes (0: the damping follows the eigenmodes; non-zero: a cross-damping study)"),
    // 0 to 1 nF, beyond any MEMS electrode pair. The start is an estimate from the paper's
    // geometry (AlN 1.3 um, eps_r 10, 0.21 mm^2), not a measured value.
    Entry::parameter("static_capacitance", Slot::Device(D::StaticCapacitance), Kind::Real)
        .unit("F")
        .start(14e-12)
        .range(0.0, 1e-9)
        .describe("BVD static capacitance C0 of one electrode pair (an estimate from the paper's geometry)"),
    // 0 to 10 pF; stated levels (the paper gives none). With the pickoff feedthrough the
    // tuning loop must keep a positive return difference (a rule).
    Entry::parameter("feedthrough_sense", Slot::Device(D::FeedthroughSense), Kind::Real)
        .unit("F")
        .start(1e-15)
        .range(0.0, 1e-11)
        .describe("drive-to-sense feedthrough capacitance (a stated level; zero-rate output in quadrature, and in phase through the tuning feedback voltage)"),
    Entry::parameter("feedthrough_pickoff", Slot::Device(D::FeedthroughPickoff), Kind::Real)
        .unit("F")
        .start(10e-15)
        .range(0.0, 1e-11)
        .describe("drive-to-pickoff feedthrough capacitance (a stated level)"),
    Entry::parameter("preset", Slot::Numerics(Numeric::Preset), Kind::Enumeration(&PRESET))
        .start(0.0)
        .describe("device preset; setting it writes motional_resistance and sense_coupling_ratio (set those after it to override)"),
    Entry::parameter(
        "mode_matching",
        Slot::Numerics(Numeric::ModeMatching),
        Kind::Enumeration(&MODE_MATCHING),
    )
    .start(0.0)
    .describe("mode-matching servo: off, or servo (pilot tone, lock-in on the rate channel, integrator on the tuning gain; envelope fidelity)"),
    // Inside the output filter's and the rate band; the servo bandwidth below a quarter of
    // it (a rule).
    Entry::parameter("servo_pilot_hz", Slot::Numerics(Numeric::ServoPilotHz), Kind::Real)
        .unit("Hz")
        .start(20.0)
        .range(0.1, 250.0)
        .describe("modulation frequency of the servo's pilot tone"),
    Entry::parameter(
        "servo_pilot_amplitude",
        Slot::Numerics(Numeric::ServoPilotAmplitude),
        Kind::Real,
    )
    .start(1e-7)
    .range(1e-10, 1e-5)
    .describe("amplitude of the servo's pilot stiffness relative to k (1e-7: 65 deg/s in the quadrature channel)"),
    Entry::parameter(
        "servo_bandwidth_hz",
        Slot::Numerics(Numeric::ServoBandwidthHz),
        Kind::Real,
    )
    .unit("Hz")
    .start(2.0)
    .range(0.01, 50.0)
    .describe("closed-loop bandwidth of the mode-matching servo (below a quarter of the pilot frequency)"),
    Entry::output("rate_estimate_mean", Output::RateEstimateMean, Kind::Real)
        .unit("rad/s")
        .display("deg/s")
        .describe("mean of rate_estimate over the last communication step (exact integral: no aliasing of the filter band when sampled once per step)"),
    Entry::output("servo_state", Output::ServoState, Kind::Real)
        .describe("mode-matching servo state: its correction to the tuning gain (0 when off)"),
    Entry::output("servo_tuning_gain", Output::ServoTuningGain, Kind::Real)
        .describe("tuning gain in use (calibrated or input, plus the servo's correction, on the tuning-gain grid)"),
    Entry::output("servo_error", Output::ServoError, Kind::Real)
        .unit("rad/s")
        .display("deg/s")
        .describe("servo lock-in output over the last step in rate units, proportional to the drive-sense detuning (0 when off)"),
];
