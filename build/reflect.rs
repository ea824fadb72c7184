//! What naga's module says about bindings, push constants, spec constants and interface
//! structs: the content of `OUT_DIR/shaders.rs`.

use super::specialise::SpirvInfo;
use std::collections::BTreeMap;

/// What `OUT_DIR/shaders.rs` says about one module.
pub(crate) struct Reflection {
    pub(crate) entry_point: String,
    pub(crate) workgroup_size: [u32; 3],
    pub(crate) bindings: Vec<Binding>,
    pub(crate) push_constant_size: u32,
    pub(crate) spec_constants: Vec<(String, u32)>,
    pub(crate) structs: BTreeMap<String, Struct>,
}

pub(crate) struct Binding {
    pub(crate) set: u32,
    pub(crate) binding: u32,
    pub(crate) name: String,
    pub(crate) kind: &'static str,
    pub(crate) fixed_size: u32,
    pub(crate) array: Option<(String, u32)>,
}

#[derive(PartialEq)]
pub(crate) struct Struct {
    pub(crate) size: u32,
    pub(crate) members: Vec<(String, u32, u32, String)>,
}

pub(crate) fn reflect(module: &naga::Module, spv: &SpirvInfo) -> Result<Reflection, String> {
    use naga::{AddressSpace, ArraySize, StorageAccess, TypeInner};
    let [entry] = module.entry_points.as_slice() else {
        return Err(format!(
            "expected one entry point, found {}",
            module.entry_points.len()
        ));
    };
    let mut layouter = naga::proc::Layouter::default();
    layouter
        .update(module.to_ctx())
        .map_err(|e| format!("layout: {e}"))?;
    let size_of = |ty: naga::Handle<naga::Type>| layouter[ty].size;

    let mut bindings = Vec::new();
    let mut push_constant_size = 0;
    let mut structs = BTreeMap::new();
    for (_, global) in module.global_variables.iter() {
        let interface = match global.space {
            AddressSpace::Storage { access } => Some(if access.contains(StorageAccess::STORE) {
                "StorageReadWrite"
            } else {
                "StorageReadOnly"
            }),
            AddressSpace::Uniform => Some("Uniform"),
            AddressSpace::Immediate => {
                push_constant_size = size_of(global.ty);
                None
            }
            AddressSpace::Handle => match module.types[global.ty].inner {
                TypeInner::Image {
                    class: naga::ImageClass::Sampled { .. },
                    ..
                } => Some("SampledImage"),
                _ => {
                    return Err(format!(
                        "binding {:?}: only sampled images are in the table, no samplers or storage images",
                        global.name
                    ));
                }
            },
            _ => continue,
        };
        // The structs inside the block (not the block itself).
        match &module.types[global.ty].inner {
            TypeInner::Struct { members, .. } => {
                for member in members {
                    collect_structs(module, member.ty, &size_of, &mut structs)?;
                }
            }
            _ => collect_structs(module, global.ty, &size_of, &mut structs)?,
        }
        let Some(kind) = interface else { continue };
        let rb = global
            .binding
            .as_ref()
            .ok_or(format!("buffer {:?} without a binding", global.name))?;
        let ty = &module.types[global.ty];
        // Blocks are named by their type, images by their variable.
        let block_name = match ty.inner {
            TypeInner::Image { .. } => global.name.clone(),
            _ => ty.name.clone(),
        }
        .unwrap_or_default();
        let (fixed_size, array) = match &ty.inner {
            TypeInner::Image { .. } => (0, None),
            TypeInner::Struct { members, span } => match members.last() {
                Some(last) => match module.types[last.ty].inner {
                    TypeInner::Array {
                        base,
                        size: ArraySize::Dynamic,
                        stride,
                    } => (last.offset, Some((type_name(module, base), stride))),
                    _ => (*span, None),
                },
                None => (*span, None),
            },
            TypeInner::Array {
                base,
                size: ArraySize::Dynamic,
                stride,
            } => (0, Some((type_name(module, *base), *stride))),
            _ => (size_of(global.ty), None),
        };
        bindings.push(Binding {
            set: rb.group,
            binding: rb.binding,
            name: block_name,
            kind,
            fixed_size,
            array,
        });
    }
    bindings.sort_by_key(|b| (b.set, b.binding));
    Ok(Reflection {
        entry_point: entry.name.clone(),
        workgroup_size: entry.workgroup_size,
        bindings,
        push_constant_size,
        spec_constants: spv
            .spec_constants
            .iter()
            .map(|c| (c.name.clone(), c.spec_id))
            .collect(),
        structs,
    })
}

/// Adds the named structs reachable from an interface type (the ones with explicit layout).
pub(crate) fn collect_structs(
    module: &naga::Module,
    ty: naga::Handle<naga::Type>,
    size_of: &dyn Fn(naga::Handle<naga::Type>) -> u32,
    structs: &mut BTreeMap<String, Struct>,
) -> Result<(), String> {
    use naga::TypeInner;
    match &module.types[ty].inner {
        TypeInner::Struct { members, span } => {
            for member in members {
                collect_structs(module, member.ty, size_of, structs)?;
            }
            let Some(name) = module.types[ty].name.clone().filter(|n| !n.is_empty()) else {
                return Ok(());
            };
            let info = Struct {
                size: *span,
                members: members
                    .iter()
                    .map(|m| {
                        (
                            m.name.clone().unwrap_or_default(),
                            m.offset,
                            size_of(m.ty),
                            type_name(module, m.ty),
                        )
                    })
                    .collect(),
            };
            match structs.get(&name) {
                Some(existing) if *existing != info => {
                    return Err(format!("struct {name} has two different layouts"));
                }
                _ => {
                    structs.insert(name, info);
                }
            }
        }
        TypeInner::Array { base, .. } | TypeInner::BindingArray { base, .. } => {
            collect_structs(module, *base, size_of, structs)?;
        }
        _ => {}
    }
    Ok(())
}

/// A short name of a type: the struct's name, or WGSL-like `f32`, `vec4<f64>`, `array<u32, 2>`.
pub(crate) fn type_name(module: &naga::Module, ty: naga::Handle<naga::Type>) -> String {
    use naga::TypeInner;
    let t = &module.types[ty];
    match &t.inner {
        TypeInner::Scalar(s) => scalar_name(*s),
        TypeInner::Vector { size, scalar } => {
            format!("vec{}<{}>", *size as u8, scalar_name(*scalar))
        }
        TypeInner::Matrix {
            columns,
            rows,
            scalar,
        } => format!(
            "mat{}x{}<{}>",
            *columns as u8,
            *rows as u8,
            scalar_name(*scalar)
        ),
        TypeInner::Array { base, size, .. } => match size {
            naga::ArraySize::Constant(n) => format!("array<{}, {n}>", type_name(module, *base)),
            _ => format!("array<{}>", type_name(module, *base)),
        },
        TypeInner::Struct { .. } => t.name.clone().unwrap_or_else(|| "struct".into()),
        other => format!("{other:?}"),
    }
}

pub(crate) fn scalar_name(scalar: naga::Scalar) -> String {
    use naga::ScalarKind;
    let kind = match scalar.kind {
        ScalarKind::Sint => "i",
        ScalarKind::Uint => "u",
        ScalarKind::Float => "f",
        ScalarKind::Bool => return "bool".into(),
        _ => "?",
    };
    format!("{kind}{}", u32::from(scalar.width) * 8)
}
