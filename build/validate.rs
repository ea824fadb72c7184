//! naga validation of every module, as shipped and specialised the way a driver
//! specialises it ([`super::specialise`]), and reflection at the defaults.

use super::Variant;
use super::reflect::{Reflection, reflect};
use super::specialise::{SpirvInfo, lower_for_naga};
use naga::valid::{Capabilities, ValidationFlags, Validator};
use std::fmt::Write as _;

/// What Vulkan 1.2 with the features the host requests allows: push constants (naga's
/// "immediates") always, `shaderFloat64` for the f64 variants.
pub(crate) fn capabilities(variant: &Variant) -> Capabilities {
    let mut caps = Capabilities::IMMEDIATES;
    if variant.f64 {
        caps |= Capabilities::FLOAT64;
    }
    caps
}

/// Validates the module at its default specialisation and at each of [`SPECIALIZATIONS`];
/// reflects it at the defaults.
pub(crate) fn validate_and_reflect(variant: &Variant, words: &[u32]) -> Result<Reflection, String> {
    let spv = SpirvInfo::scan(words).map_err(|e| format!("{}: {e}", variant.name))?;
    let fail = |what: &str, message: String| {
        format!(
            "error: shader {} ({}) {what}:\n{message}",
            variant.source, variant.name
        )
    };

    // The module as shipped, specialisation constants and all, where naga can read it.
    match parse(words) {
        Ok(module) => {
            validate(&module, variant).map_err(|e| fail("failed naga validation", e))?;
        }
        // Known gaps of naga's frontend; the lowered module is validated below.
        Err(_) if spv.needs_lowering => {}
        Err(e) => return Err(fail("could not be read by naga", e)),
    }

    // The module as a driver sees it after specialisation.
    let mut reflected = None;
    for values in spv.specializations() {
        let specialised = lower_for_naga(words, &spv, &values).map_err(|e| {
            fail(
                "could not be specialised",
                format!("{e} (at {})", spv.describe(&values)),
            )
        })?;
        let module = parse(&specialised).map_err(|e| {
            fail(
                "could not be read by naga",
                format!("{e} (specialised at {})", spv.describe(&values)),
            )
        })?;
        validate(&module, variant).map_err(|e| {
            fail(
                "failed naga validation",
                format!("{e}\n(specialised at {})", spv.describe(&values)),
            )
        })?;
        if reflected.is_none() {
            reflected = Some(reflect(&module, &spv).map_err(|e| fail("reflection failed", e))?);
        }
    }
    Ok(reflected.expect("the defaults are always validated"))
}

pub(crate) fn parse(words: &[u32]) -> Result<naga::Module, String> {
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    naga::front::spv::parse_u8_slice(&bytes, &Default::default()).map_err(|e| format!("{e}"))
}

pub(crate) fn validate(
    module: &naga::Module,
    variant: &Variant,
) -> Result<naga::valid::ModuleInfo, String> {
    Validator::new(ValidationFlags::all(), capabilities(variant))
        .validate(module)
        .map_err(|e| {
            // Spans index the SPIR-V binary, not GLSL text, so print the error chain (which
            // names functions and expressions) and the labelled spans as word offsets.
            let mut message = error_chain(&e);
            for (span, label) in e.spans() {
                if let Some(range) = span.to_range() {
                    write!(message, "\n  {label} (SPIR-V bytes {range:?})").unwrap();
                } else {
                    write!(message, "\n  {label}").unwrap();
                }
            }
            // glslang leaves interface blocks' variables unnamed: say which is which.
            if message.contains("Global variable [") {
                message.push_str("\n  where:");
                for (handle, global) in module.global_variables.iter() {
                    let ty = module.types[global.ty].name.as_deref().unwrap_or("?");
                    let at = global
                        .binding
                        .as_ref()
                        .map(|b| format!("set {} binding {}", b.group, b.binding))
                        .unwrap_or_else(|| format!("{:?}", global.space));
                    write!(
                        message,
                        "\n    Global variable [{}] = {ty} ({at})",
                        handle.index()
                    )
                    .unwrap();
                }
            }
            message
        })
}

pub(crate) fn error_chain(error: &dyn std::error::Error) -> String {
    let mut message = error.to_string();
    let mut source = error.source();
    while let Some(inner) = source {
        write!(message, "\n  caused by: {inner}").unwrap();
        source = inner.source();
    }
    message
}
