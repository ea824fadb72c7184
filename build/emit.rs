//! The generated table `OUT_DIR/shaders.rs` that `src/gpu/shaders.rs` includes.

use super::Variant;
use super::reflect::Reflection;
use glslang::ShaderStage;
use std::fmt::Write as _;

pub(crate) fn emit_module(out: &mut String, variant: &Variant, words: &[u32], r: &Reflection) {
    let upper = variant.name.to_uppercase();
    let (stage, precision) = (
        match variant.stage {
            ShaderStage::Vertex => "Vertex",
            ShaderStage::Fragment => "Fragment",
            _ => "Compute",
        },
        if variant.f64 { "F64" } else { "F32" },
    );
    let w = out;
    writeln!(w).unwrap();
    writeln!(
        w,
        "/// `{}` with {} reals.",
        variant.source,
        precision.to_lowercase()
    )
    .unwrap();
    writeln!(
        w,
        "pub const {upper}: ShaderModuleInfo = ShaderModuleInfo {{"
    )
    .unwrap();
    writeln!(w, "    name: {:?},", variant.name).unwrap();
    writeln!(w, "    source: {:?},", variant.source).unwrap();
    let defines: Vec<String> = variant
        .defines
        .iter()
        .map(|(n, v)| format!("({n:?}, {v:?})"))
        .collect();
    writeln!(w, "    defines: &[{}],", defines.join(", ")).unwrap();
    writeln!(w, "    stage: ShaderStage::{stage},").unwrap();
    writeln!(w, "    precision: Precision::{precision},").unwrap();
    writeln!(w, "    spirv: {upper}_SPIRV,").unwrap();
    writeln!(w, "    entry_point: {:?},", r.entry_point).unwrap();
    writeln!(w, "    workgroup_size: {:?},", r.workgroup_size).unwrap();
    writeln!(w, "    bindings: &[").unwrap();
    for b in &r.bindings {
        let array = match &b.array {
            Some((element, stride)) => {
                format!("Some(ArrayInfo {{ element: {element:?}, stride: {stride} }})")
            }
            None => "None".into(),
        };
        writeln!(
            w,
            "        BindingInfo {{ set: {}, binding: {}, name: {:?}, kind: BindingKind::{}, fixed_size: {}, array: {array} }},",
            b.set, b.binding, b.name, b.kind, b.fixed_size
        )
        .unwrap();
    }
    writeln!(w, "    ],").unwrap();
    writeln!(w, "    push_constant_size: {},", r.push_constant_size).unwrap();
    writeln!(w, "    spec_constants: &[").unwrap();
    for (name, id) in &r.spec_constants {
        writeln!(
            w,
            "        SpecConstantInfo {{ name: {name:?}, id: {id} }},"
        )
        .unwrap();
    }
    writeln!(w, "    ],").unwrap();
    writeln!(w, "    structs: &[").unwrap();
    for (name, s) in &r.structs {
        writeln!(
            w,
            "        StructInfo {{ name: {name:?}, size: {}, members: &[",
            s.size
        )
        .unwrap();
        for (member, offset, size, ty) in &s.members {
            writeln!(
                w,
                "            MemberInfo {{ name: {member:?}, offset: {offset}, size: {size}, ty: {ty:?} }},"
            )
            .unwrap();
        }
        writeln!(w, "        ] }},").unwrap();
    }
    writeln!(w, "    ],").unwrap();
    writeln!(w, "}};").unwrap();
    writeln!(w, "\n/// SPIR-V of [`{upper}`] ({} words).", words.len()).unwrap();
    writeln!(w, "const {upper}_SPIRV: &[u32] = &[").unwrap();
    for chunk in words.chunks(8) {
        let line: Vec<String> = chunk.iter().map(|x| format!("0x{x:08x}")).collect();
        writeln!(w, "    {},", line.join(", ")).unwrap();
    }
    writeln!(w, "];").unwrap();
}
