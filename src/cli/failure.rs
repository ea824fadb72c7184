//! How a failure leaves the command line: its exit code, its message, and the hints that
//! name the flag that helps (the library's messages name only what is wrong).

use curvetess::gpu::GpuError;
use curvetess::output::OutputError;
use curvetess::scene::SceneError;
use curvetess::tessellate::TessellateError;

/// A failure with its exit code.
pub(crate) enum Failure {
    /// Exit 2: the input is wrong.
    Input(String),
    /// Exit 1: anything else.
    Other(String),
}

impl From<SceneError> for Failure {
    fn from(e: SceneError) -> Self {
        if e.is_invalid_input() {
            Failure::Input(e.to_string())
        } else {
            Failure::Other(e.to_string())
        }
    }
}

impl From<TessellateError> for Failure {
    fn from(e: TessellateError) -> Self {
        match e {
            // Not the input's fault: the machine has less memory than the budget allows.
            TessellateError::OutOfMemory { .. } => Failure::Other(e.to_string()),
            _ => Failure::Input(e.to_string()),
        }
    }
}

impl From<OutputError> for Failure {
    fn from(e: OutputError) -> Self {
        match e {
            OutputError::UnknownFormat { .. } | OutputError::FormatDisabled { .. } => {
                Failure::Input(e.to_string())
            }
            OutputError::Io { .. } => Failure::Other(e.to_string()),
        }
    }
}

/// What the user can do about a packing refusal, where there is something: a value that
/// f32 cannot hold but f64 can.
pub(crate) fn pack_hint(e: &curvetess::packing::batch::PackError) -> &'static str {
    use curvetess::packing::batch::PackError;
    match e {
        PackError::OutOfRange {
            value, precision, ..
        } if *precision == "f32" && value.is_finite() => " (use --precision f64)",
        PackError::DegreeTooHigh { .. } => " (use --backend cpu)",
        PackError::CurveTooLarge { .. } => " (give it fewer samples)",
        // A bound, not the value: f64 holds far more, the f64 reference evaluates exactly.
        PackError::DerivativeOutOfRange { precision, .. } if *precision == "f32" => {
            " (use --precision f64)"
        }
        PackError::DerivativeOutOfRange { .. } => " (use --backend cpu)",
        // The f64 reference evaluates the kind in its own basis.
        PackError::ConversionInaccurate { .. } => " (use --backend cpu)",
        PackError::CollapsedKnots { precision, .. }
        | PackError::WeightRange { precision, .. }
        | PackError::BelowRange { precision, .. }
            if *precision == "f32" =>
        {
            " (use --precision f64)"
        }
        _ => "",
    }
}

/// What the user can do about an adaptive refusal: a larger tolerance, or f64 where the
/// refusal was f32's.
pub(crate) fn adaptive_hint(e: &curvetess::adaptive::AdaptiveError) -> &'static str {
    match e {
        curvetess::adaptive::AdaptiveError::OutOfRange { precision, .. } if *precision == "f32" => {
            " (use --precision f64)"
        }
        curvetess::adaptive::AdaptiveError::BelowPrecision { precision, .. } => {
            if *precision == "f32" {
                " (use --precision f64 or a larger tolerance)"
            } else {
                " (use a larger tolerance)"
            }
        }
        _ => "",
    }
}

impl From<curvetess::adaptive::AdaptiveError> for Failure {
    fn from(e: curvetess::adaptive::AdaptiveError) -> Self {
        Failure::Input(format!("{e}{}", adaptive_hint(&e)))
    }
}

impl From<curvetess::packing::batch::PackError> for Failure {
    fn from(e: curvetess::packing::batch::PackError) -> Self {
        match e {
            curvetess::packing::batch::PackError::OutOfMemory { .. } => {
                Failure::Other(e.to_string())
            }
            _ => Failure::Input(format!("{e}{}", pack_hint(&e))),
        }
    }
}

impl From<GpuError> for Failure {
    fn from(e: GpuError) -> Self {
        Failure::Other(e.to_string())
    }
}

impl From<curvetess::gpu::Error> for Failure {
    fn from(e: curvetess::gpu::Error) -> Self {
        match e {
            curvetess::gpu::Error::Pack(p) => p.into(),
            curvetess::gpu::Error::Adaptive(a) => a.into(),
            curvetess::gpu::Error::Device(d) => d.into(),
        }
    }
}

impl From<curvetess::Error> for Failure {
    fn from(e: curvetess::Error) -> Self {
        use curvetess::Error;
        match e {
            Error::Scene(e) => e.into(),
            Error::Curve(e) => Failure::Input(e.to_string()),
            Error::Tessellate(e) => e.into(),
            Error::Pack(e) => e.into(),
            Error::Adaptive(e) => e.into(),
            Error::Gpu(e) => e.into(),
            Error::Output(e) => e.into(),
            Error::Engine(e) => Failure::Input(format!("--{e}")),
            e @ Error::Render(_) if e.is_input() => Failure::Input(e.to_string()),
            e => Failure::Other(e.to_string()),
        }
    }
}
