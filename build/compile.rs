//! GLSL → SPIR-V with glslang: includes resolved next to the including file, then in
//! `shaders/include/`; errors and warnings name the real files.

use super::{INCLUDE_DIR, SHADER_DIR, Variant};
use glslang::include::{IncludeHandler, IncludeResult, IncludeType};
use glslang::{
    Compiler, CompilerOptions, Shader, ShaderInput, ShaderSource, SourceLanguage, SpirvVersion,
    Target, VulkanVersion,
};
use std::fs;
use std::path::Path;

/// Resolves `#include "x"` next to the including file, then in [`INCLUDE_DIR`]; and the
/// two includes it generates: `point_lists.glsl` for the module's `MAX_POINTS`
/// ([`super::point_lists`]) and `constants.glsl` (`src/shader_constants.rs`). Names handed back to glslang are paths from the crate root, so
/// its messages name the real file.
pub(crate) struct Includer {
    /// The generated `point_lists.glsl` of this module.
    pub(crate) point_lists: String,
}

impl IncludeHandler for Includer {
    fn include(
        &mut self,
        _ty: IncludeType,
        header_name: &str,
        includer_name: &str,
        _include_depth: usize,
    ) -> Option<IncludeResult> {
        if header_name == POINT_LISTS {
            return Some(IncludeResult {
                name: format!("(generated) {POINT_LISTS}"),
                data: self.point_lists.clone(),
            });
        }
        if header_name == CONSTANTS {
            return Some(IncludeResult {
                name: format!("(generated from src/shader_constants.rs) {CONSTANTS}"),
                data: crate::shader_constants::glsl(),
            });
        }
        let beside = Path::new(includer_name)
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new(SHADER_DIR));
        [beside, Path::new(INCLUDE_DIR)]
            .iter()
            .map(|dir| dir.join(header_name))
            .find(|path| path.is_file())
            .and_then(|path| {
                let data = fs::read_to_string(&path).ok()?;
                let name = path.to_string_lossy().replace('\\', "/");
                Some(IncludeResult { name, data })
            })
    }
}

/// The includes the build generates.
const POINT_LISTS: &str = "point_lists.glsl";
const CONSTANTS: &str = "constants.glsl";

/// The module's `MAX_POINTS` define, or [`super::point_lists::MAX_POINTS`].
fn max_points(variant: &Variant) -> Result<u32, String> {
    match variant.defines.iter().find(|(d, _)| d == "MAX_POINTS") {
        None => Ok(super::point_lists::MAX_POINTS),
        Some((_, v)) => v
            .parse()
            .map_err(|_| format!("{}: MAX_POINTS={v} is not a number", variant.name)),
    }
}

/// GLSL → SPIR-V words; errors carry glslang's log with file names and lines.
pub(crate) fn compile(compiler: &Compiler, variant: &Variant) -> Result<Vec<u32>, String> {
    let text = fs::read_to_string(&variant.source)
        .map_err(|e| format!("reading {}: {e}", variant.source))?;
    let source = ShaderSource::from(text);
    let options = CompilerOptions {
        source_language: SourceLanguage::GLSL,
        target: Target::Vulkan {
            version: VulkanVersion::Vulkan1_2,
            spirv_version: SpirvVersion::SPIRV1_5,
        },
        ..Default::default()
    };
    let defines: Vec<(&str, Option<&str>)> = variant
        .defines
        .iter()
        .map(|(name, value)| (name.as_str(), Some(value.as_str())))
        .collect();
    let mut includer = Includer {
        point_lists: super::point_lists::point_lists(max_points(variant)?)
            .map_err(|e| format!("{}: {e}", variant.name))?,
    };
    let fail = |error: glslang::error::GlslangError| {
        format!(
            "error: shader {} ({}) failed to compile:\n{}",
            variant.source,
            variant.name,
            glslang_log(&error, &variant.source)
        )
    };
    let input = ShaderInput::new(
        &source,
        variant.stage,
        &options,
        Some(&defines),
        Some(&mut includer),
    )
    .map_err(fail)?;
    let shader = Shader::new(compiler, input).parse().map_err(fail)?;
    let words = shader.compile().map_err(fail)?;
    let log = shader.get_log();
    if !log.trim().is_empty() {
        for line in name_main_file(&log, &variant.source).lines() {
            println!("cargo:warning={}: {line}", variant.name);
        }
    }
    Ok(words)
}

/// glslang's info log of an error, with source string 0 named by its file.
pub(crate) fn glslang_log(error: &glslang::error::GlslangError, source: &str) -> String {
    use glslang::error::GlslangError as E;
    match error {
        E::PreprocessError(log) | E::ParseError(log) | E::MapIoError(log) | E::LinkError(log) => {
            name_main_file(&log.log, source)
        }
        other => other.to_string(),
    }
}

/// glslang names the top-level source "0" (`ERROR: 0:12: ...`); name it by its path.
pub(crate) fn name_main_file(log: &str, source: &str) -> String {
    log.lines()
        .map(|line| {
            for level in ["ERROR: ", "WARNING: "] {
                if let Some(rest) = line.strip_prefix(level).and_then(|r| r.strip_prefix("0:")) {
                    return format!("{level}{source}:{rest}");
                }
            }
            line.to_string()
        })
        .collect::<Vec<_>>()
        .join("\n")
}
