//! The typed keys of the contract ([`Slot`] and its groups [`Input`], [`Output`],
//! [`Device`], [`Electronic`], [`Numeric`], [`Noise`], [`Calculated`]): where an entry's
//! value lives, what the accessors of the configuration structs take. Their names,
//! ranges and start values are in the table ([`lookup`](super::lookup) gives each its
//! entry).

/// An enum of keys (copyable, comparable, hashable) and `ALL`, its variants in
/// declaration order: the variant list is written once.
macro_rules! keys {
    ($(#[$m:meta])* pub enum $ty:ident { $($(#[$vm:meta])* $v:ident,)+ }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $ty {
            $($(#[$vm])* $v,)+
        }

        impl $ty {
            /// Every member, in declaration order.
            pub const ALL: [$ty; [$($ty::$v),+].len()] = [$($ty::$v),+];
        }
    };
}

keys! {
    /// The inputs, in table order.
    pub enum Input {
        /// `rate`.
        Rate,
        /// `alpha_in`.
        AlphaIn,
        /// `alpha_out`.
        AlphaOut,
        /// `tuning_gain`.
        TuningGain,
        /// `temperature`.
        Temperature,
        /// `drive_voltage`.
        DriveVoltage,
    }
}

keys! {
    /// The outputs of the closed loop (fields of `Outputs`).
    pub enum Output {
        /// `rate_estimate`.
        RateEstimate,
        /// `quadrature_estimate`.
        QuadratureEstimate,
        /// `i_drive`.
        IDrive,
        /// `i_sense`.
        ISense,
        /// `i_drive_amplitude`.
        IDriveAmplitude,
        /// `i_sense_inphase`.
        ISenseInphase,
        /// `i_sense_quadrature`.
        ISenseQuadrature,
        /// `drive_frequency`.
        DriveFrequency,
        /// `frequency_split`.
        FrequencySplit,
        /// `pll_locked`.
        PllLocked,
        /// `rate_estimate_mean`.
        RateEstimateMean,
        /// `servo_state`.
        ServoState,
        /// `servo_tuning_gain`.
        ServoTuningGain,
        /// `servo_error`.
        ServoError,
    }
}

keys! {
    /// The device parameters (fields of `DeviceParams`).
    pub enum Device {
        /// `f0`.
        F0,
        /// `quality_factor`.
        QualityFactor,
        /// `split_ppm`.
        SplitPpm,
        /// `misalignment_deg`.
        MisalignmentDeg,
        /// `q_mismatch_ppm`.
        QMismatchPpm,
        /// `cross_damping_ppm`.
        CrossDampingPpm,
        /// `angular_gain`.
        AngularGain,
        /// `effective_mass`.
        EffectiveMass,
        /// `motional_resistance`.
        MotionalResistance,
        /// `sense_coupling_ratio`.
        SenseCouplingRatio,
        /// `electrode_pair_angle_deg`.
        ElectrodePairAngleDeg,
        /// `tcf_ppm_per_K`.
        TcfPpmPerK,
        /// `tcf2_ppm_per_K2`.
        Tcf2PpmPerK2,
        /// `split_tc_ppm_per_K`.
        SplitTcPpmPerK,
        /// `split_tc2_ppm_per_K2`.
        SplitTc2PpmPerK2,
        /// `q_tc_ppm_per_K`.
        QTcPpmPerK,
        /// `q_difference_pct`.
        QDifferencePct,
        /// `damping_axis_offset_deg`.
        DampingAxisOffsetDeg,
        /// `static_capacitance`.
        StaticCapacitance,
        /// `feedthrough_sense`.
        FeedthroughSense,
        /// `feedthrough_pickoff`.
        FeedthroughPickoff,
    }
}

keys! {
    /// The electronics parameters (fields of `Electronics`).
    pub enum Electronic {
        /// `pll_bandwidth_hz`.
        PllBandwidthHz,
        /// `lpf_cutoff_hz`.
        LpfCutoffHz,
        /// `sense_phase_deg`.
        SensePhaseDeg,
        /// `start_locked`.
        StartLocked,
        /// `auto_align`.
        AutoAlign,
        /// `alpha_resolution`.
        AlphaResolution,
        /// `tuning_gain_resolution`.
        TuningGainResolution,
        /// `tuning_gain_limit`.
        TuningGainLimit,
    }
}

keys! {
    /// The numerics of the closed loop (fields of `GyroConfig`).
    pub enum Numeric {
        /// `fidelity`.
        Fidelity,
        /// `rtol`.
        Rtol,
        /// `preset` (writes `motional_resistance` and `sense_coupling_ratio`).
        Preset,
        /// `mode_matching`.
        ModeMatching,
        /// `servo_pilot_hz`.
        ServoPilotHz,
        /// `servo_pilot_amplitude`.
        ServoPilotAmplitude,
        /// `servo_bandwidth_hz`.
        ServoBandwidthHz,
    }
}

keys! {
    /// The noise parameters (fields of `NoiseConfig`).
    pub enum Noise {
        /// `noise`.
        Enabled,
        /// `seed`.
        Seed,
        /// `brownian_noise`.
        Brownian,
        /// `sense_current_noise`.
        SenseCurrentNoise,
        /// `bias_instability`.
        BiasInstability,
        /// `nco_phase_noise`.
        NcoPhaseNoise,
        /// `noise_sample_rate`.
        SampleRate,
    }
}

keys! {
    /// What initialization computes (from the gyro's calibration).
    pub enum Calculated {
        /// `applied_alpha_in`.
        AppliedAlphaIn,
        /// `applied_alpha_out`.
        AppliedAlphaOut,
        /// `applied_tuning_gain`.
        AppliedTuningGain,
        /// `scale_factor`.
        ScaleFactor,
    }
}

/// Where an entry's value lives: the typed key of the accessors (`Inputs::get`,
/// `Outputs::get`, `DeviceParams::get`, `Electronics::get`, `NoiseConfig::get`,
/// `GyroConfig::get`, `Calibrated::get`, and `Config::get`/`Config::set` over them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Slot {
    /// An input.
    Input(Input),
    /// An output.
    Output(Output),
    /// A device parameter.
    Device(Device),
    /// An electronics parameter.
    Electronics(Electronic),
    /// A numerics parameter.
    Numerics(Numeric),
    /// A noise parameter.
    Noise(Noise),
    /// A calculated parameter.
    Calculated(Calculated),
}
