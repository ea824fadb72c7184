//! The shader table that `build.rs` reflects with naga agrees with the Rust side of the
//! interface (`curvetess::packing::interface`): struct sizes and field offsets, push-constant
//! size, binding numbers and kinds, array strides per precision, spec constant ids.

use std::mem::{offset_of, size_of};
use std::ops::Range;

use curvetess::gpu::shaders::{
    self, ALL, BindingKind, Precision, ShaderModuleInfo, ShaderStage, StructInfo,
};
use curvetess::packing::interface::{CurveRecord, DispatchParams, spec};

/// One field of a Rust struct: (name, offset, size).
type Field = (&'static str, u32, u32);

/// The fields of a `#[repr(C)]` struct, in declaration order, with offsets and sizes.
macro_rules! fields {
    ($ty:ty { $($field:ident),* $(,)? }) => {{
        let value = <$ty>::default();
        let fields: Vec<Field> = vec![$((
            stringify!($field),
            offset_of!($ty, $field) as u32,
            std::mem::size_of_val(&value.$field) as u32,
        )),*];
        let covered: u32 = fields.iter().map(|f| f.2).sum();
        assert_eq!(covered as usize, size_of::<$ty>(), "field list of {} is incomplete", stringify!($ty));
        fields
    }};
}

fn curve_record_fields() -> Vec<Field> {
    fields!(CurveRecord {
        first_control,
        first_knot,
        span_count,
        samples,
        first_vertex,
        sample_offset,
        flags,
        curve,
    })
}

fn dispatch_params_fields() -> Vec<Field> {
    fields!(DispatchParams {
        first_record,
        record_count,
        flags,
        vertex_base,
        record_base,
        control_base,
        knot_base,
        layout_word_base,
        vertex_capacity,
    })
}

/// Padding members (`reserved*`) may be split differently on the two sides (Rust
/// `reserved: [u32; 2]`, GLSL `reserved0, reserved1`): only the bytes they cover must agree.
fn is_padding(name: &str) -> bool {
    name.starts_with("reserved")
}

/// Merged byte ranges covered by the given (offset, size) pairs.
fn coverage(parts: impl Iterator<Item = (u32, u32)>) -> Vec<Range<u32>> {
    let mut ranges: Vec<Range<u32>> = parts.map(|(o, s)| o..o + s).collect();
    ranges.sort_by_key(|r| r.start);
    let mut merged: Vec<Range<u32>> = Vec::new();
    for r in ranges {
        match merged.last_mut() {
            Some(last) if last.end == r.start => last.end = r.end,
            _ => merged.push(r),
        }
    }
    merged
}

/// Asserts that the reflected struct has the Rust struct's size, and the same fields with
/// the same names, offsets and sizes in the same order (padding by the bytes it covers).
fn assert_layout(module: &ShaderModuleInfo, name: &str, rust_size: usize, rust: &[Field]) {
    let reflected: &StructInfo = module
        .struct_info(name)
        .unwrap_or_else(|| panic!("{}: no struct {name} reflected", module.name));
    let ctx = format!("{} / {name}", module.name);
    assert_eq!(reflected.size as usize, rust_size, "{ctx}: size");

    let glsl: Vec<Field> = reflected
        .members
        .iter()
        .map(|m| (m.name, m.offset, m.size))
        .collect();
    for side in [&glsl[..], rust] {
        assert!(
            side.windows(2).all(|w| w[0].1 + w[0].2 <= w[1].1),
            "{ctx}: fields out of order or overlapping: {side:?}"
        );
    }
    let named = |fields: &[Field]| -> Vec<Field> {
        fields
            .iter()
            .copied()
            .filter(|f| !is_padding(f.0))
            .collect()
    };
    assert_eq!(
        named(&glsl),
        named(rust),
        "{ctx}: (name, offset, size) of each field, GLSL left, Rust right"
    );
    let padding = |fields: &[Field]| {
        coverage(
            fields
                .iter()
                .filter(|f| is_padding(f.0))
                .map(|f| (f.1, f.2)),
        )
    };
    assert_eq!(padding(&glsl), padding(rust), "{ctx}: padding bytes");
}

fn kernels() -> impl Iterator<Item = &'static ShaderModuleInfo> {
    ALL.iter().filter(|m| m.stage == ShaderStage::Compute)
}

/// The uniform tessellation kernels (bindings 0–5: records, controls, knots, 3 outputs).
fn uniform_kernels() -> impl Iterator<Item = &'static ShaderModuleInfo> {
    kernels().filter(|m| m.source == "shaders/bezier.comp" || m.source == "shaders/bspline.comp")
}

/// Kernels that read curve records: the uniform ones and the adaptive ones.
fn record_kernels() -> impl Iterator<Item = &'static ShaderModuleInfo> {
    kernels().filter(|m| {
        [
            "shaders/bezier.comp",
            "shaders/bspline.comp",
            "shaders/adaptive.comp",
        ]
        .contains(&m.source)
    })
}

/// Kernels whose push constants are DispatchParams.
fn dispatch_kernels() -> impl Iterator<Item = &'static ShaderModuleInfo> {
    kernels().filter(|m| {
        [
            "shaders/bezier.comp",
            "shaders/bspline.comp",
            "shaders/adaptive.comp",
            "shaders/scan.comp",
        ]
        .contains(&m.source)
    })
}

#[test]
fn table_lists_both_precisions_of_every_kernel() {
    assert!(
        kernels().count() >= 4,
        "expected bezier and bspline in f32 and f64"
    );
    for name in ["bezier_f32", "bezier_f64", "bspline_f32", "bspline_f64"] {
        assert!(shaders::by_name(name).is_some(), "{name} missing from ALL");
    }
    assert_eq!(shaders::BEZIER_F32.name, "bezier_f32");
    assert_eq!(shaders::BSPLINE_F64.precision, Precision::F64);
    // The scan (over u32) and the renderer's stroke expansion and resolve (which draw
    // f32) exist in f32 only; every tessellation kernel exists in both precisions.
    let f32_only = [
        "shaders/scan.comp",
        "shaders/stroke_expand.comp",
        "shaders/resolve.comp",
    ];
    for module in kernels().filter(|m| !f32_only.contains(&m.source)) {
        let suffix = match module.precision {
            Precision::F32 => "_f32",
            Precision::F64 => "_f64",
        };
        assert!(module.name.ends_with(suffix), "{}", module.name);
        let twin = module
            .name
            .replace(suffix, if suffix == "_f32" { "_f64" } else { "_f32" });
        let twin = shaders::by_name(&twin).unwrap_or_else(|| panic!("{twin} missing"));
        assert_eq!(twin.source, module.source);
        assert_eq!(twin.bindings.len(), module.bindings.len());
    }
    let mut names: Vec<&str> = ALL.iter().map(|m| m.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), ALL.len(), "module names are unique");
}

#[test]
fn every_module_is_spirv_1_5() {
    for module in ALL {
        assert!(module.spirv.len() > 5, "{}: empty module", module.name);
        assert_eq!(
            module.spirv[0], 0x0723_0203,
            "{}: magic number",
            module.name
        );
        assert_eq!(
            module.spirv[1], 0x0001_0500,
            "{}: SPIR-V version",
            module.name
        );
        assert_eq!(
            module.spirv.as_ptr() as usize % 4,
            0,
            "{}: alignment",
            module.name
        );
        assert!(!module.entry_point.is_empty());
    }
}

#[test]
fn curve_record_matches_rust() {
    let rust = curve_record_fields();
    assert_eq!(
        record_kernels().count(),
        20,
        "bezier, bezier_small, bezier_floor, bspline, bspline_small, bspline_floor, adaptive, adaptive_small, adaptive_low, adaptive_cubic in f32 and f64"
    );
    for module in record_kernels() {
        assert_layout(module, "CurveRecord", size_of::<CurveRecord>(), &rust);
    }
}

#[test]
fn dispatch_params_match_rust_and_fill_the_push_constants() {
    let rust = dispatch_params_fields();
    for module in dispatch_kernels() {
        assert_layout(module, "DispatchParams", size_of::<DispatchParams>(), &rust);
        assert_eq!(
            module.push_constant_size as usize,
            size_of::<DispatchParams>(),
            "{}: push-constant size",
            module.name
        );
    }
}

#[test]
fn kernels_bind_inputs_read_only_and_outputs_read_write() {
    use BindingKind::{StorageReadOnly, StorageReadWrite};
    let expected = [
        (0, StorageReadOnly),
        (1, StorageReadOnly),
        (2, StorageReadOnly),
        (3, StorageReadWrite),
        (4, StorageReadWrite),
        (5, StorageReadWrite),
    ];
    for module in uniform_kernels() {
        for (binding, kind) in expected {
            let info = module
                .binding(0, binding)
                .unwrap_or_else(|| panic!("{}: no set 0 binding {binding}", module.name));
            assert_eq!(info.kind, kind, "{}: binding {binding}", module.name);
            assert!(info.kind.is_storage());
        }
        assert!(
            module
                .bindings
                .windows(2)
                .all(|w| (w[0].set, w[0].binding) < (w[1].set, w[1].binding)),
            "{}: bindings sorted and unique",
            module.name
        );
        assert_eq!(module.set_count(), 1, "{}", module.name);
    }
}

#[test]
fn record_stride_is_the_rust_record_size() {
    for module in record_kernels() {
        let records = module.binding(0, 0).unwrap();
        let array = records.array.expect("records are a runtime array");
        assert_eq!(array.element, "CurveRecord", "{}", module.name);
        assert_eq!(
            array.stride as usize,
            size_of::<CurveRecord>(),
            "{}",
            module.name
        );
        assert_eq!(records.fixed_size, 0);
        assert_eq!(records.size_for(10), 10 * size_of::<CurveRecord>() as u64);
    }
}

#[test]
fn real_buffers_follow_the_precision() {
    for module in uniform_kernels() {
        let (real, stride) = match module.precision {
            Precision::F32 => ("f32", 4),
            Precision::F64 => ("f64", 8),
        };
        let array = |binding| module.binding(0, binding).unwrap().array.unwrap();
        assert_eq!(array(1).stride, 4 * stride, "{}: controls", module.name);
        assert_eq!(array(1).element, format!("vec4<{real}>"), "{}", module.name);
        assert_eq!(array(2).stride, stride, "{}: knots", module.name);
        assert_eq!(array(2).element, real, "{}", module.name);
        for output in 3..=5 {
            assert_eq!(
                array(output).stride,
                4 * stride,
                "{}: {output}",
                module.name
            );
        }
    }
    assert_eq!(
        shaders::BEZIER_F32
            .binding(0, 1)
            .unwrap()
            .array
            .unwrap()
            .stride,
        16
    );
    assert_eq!(
        shaders::BEZIER_F64
            .binding(0, 1)
            .unwrap()
            .array
            .unwrap()
            .stride,
        32
    );
}

#[test]
fn spec_constant_ids_match_the_interface() {
    for module in dispatch_kernels() {
        let id = |name| module.spec_constant(name).map(|c| c.id);
        // Every declared constant of the shared interface keeps its id.
        for (name, want) in [
            ("DEGREE", spec::DEGREE),
            ("MAPPING", spec::MAPPING),
            ("PASS", spec::PASS),
            ("SAMPLES_PER_ITEM", spec::SAMPLES_PER_ITEM),
        ] {
            if let Some(got) = id(name) {
                assert_eq!(got, want, "{}: {name}", module.name);
            }
        }
    }
    for module in uniform_kernels() {
        let id = |name| module.spec_constant(name).map(|c| c.id);
        assert_eq!(id("DEGREE"), Some(spec::DEGREE), "{}", module.name);
        assert_eq!(
            id("SAMPLES_PER_ITEM"),
            Some(spec::SAMPLES_PER_ITEM),
            "{}",
            module.name
        );
    }
}

#[test]
fn adaptive_and_scan_bindings() {
    use BindingKind::{StorageReadOnly, StorageReadWrite};
    for module in [
        &shaders::ADAPTIVE_F32,
        &shaders::ADAPTIVE_F64,
        &shaders::ADAPTIVE_SMALL_F32,
        &shaders::ADAPTIVE_SMALL_F64,
        &shaders::ADAPTIVE_LOW_F32,
        &shaders::ADAPTIVE_LOW_F64,
        &shaders::ADAPTIVE_CUBIC_F32,
        &shaders::ADAPTIVE_CUBIC_F64,
    ] {
        for (binding, kind) in [
            (0, StorageReadOnly),
            (1, StorageReadOnly),
            (2, StorageReadOnly),
            (3, StorageReadOnly),
            (9, StorageReadOnly),
        ]
        .into_iter()
        .chain((4..=8).chain([10]).map(|b| (b, StorageReadWrite)))
        {
            assert_eq!(
                module.binding(0, binding).map(|b| b.kind),
                Some(kind),
                "{}: binding {binding}",
                module.name
            );
        }
        assert_eq!(
            module.binding(0, 7).unwrap().array.unwrap().stride,
            16,
            "one VkDrawIndirectCommand per curve"
        );
        assert_eq!(
            module.binding(0, 9).unwrap().array.unwrap().stride,
            16,
            "(record, piece, first stored parameter, room) per work item"
        );
        let real = if module.name.ends_with("f64") { 8 } else { 4 };
        assert_eq!(
            module.binding(0, 10).unwrap().array.unwrap().stride,
            real,
            "{}: one stored parameter per vertex",
            module.name
        );
        assert_eq!(module.spec_constant("PASS").map(|c| c.id), Some(spec::PASS));
    }
    for binding in 0..2 {
        assert_eq!(
            shaders::SCAN_F32.binding(0, binding).map(|b| b.kind),
            Some(StorageReadWrite)
        );
    }
    assert_eq!(
        shaders::SCAN_F32.workgroup_size[0] as u64
            * curvetess::packing::adaptive::SCAN_VALUES_PER_INVOCATION,
        curvetess::packing::adaptive::SCAN_BLOCK,
        "the scan's block size"
    );
}

#[test]
fn workgroups_are_one_dimensional_and_within_lavapipe_limits() {
    for module in kernels() {
        let [x, y, z] = module.workgroup_size;
        assert!(
            x >= 1 && y == 1 && z == 1,
            "{}: {:?}",
            module.name,
            module.workgroup_size
        );
        assert!(
            x * y * z <= 1024,
            "{}: maxComputeWorkGroupInvocations",
            module.name
        );
    }
}

/// The uniform kernel of every degree has room for its points, in its precision, and the
/// workgroup size the planner assumes; the small modules are taken wherever they fit.
#[test]
fn uniform_kernels_have_room_for_their_degrees() {
    use curvetess::packing::batch::{Family, MAX_BEZIER_DEGREE, MAX_BSPLINE_DEGREE};
    for precision in [Precision::F32, Precision::F64] {
        for (family, max) in [
            (Family::Bezier, MAX_BEZIER_DEGREE),
            (Family::BSpline, MAX_BSPLINE_DEGREE),
        ] {
            for degree in 1..=max as u32 {
                let m = shaders::uniform_kernel(family, degree, precision);
                assert!(m.max_points() > degree, "{} at degree {degree}", m.name);
                assert_eq!(m.precision, precision);
                assert_eq!(
                    m.max_points() == shaders::SMALL_POINTS,
                    degree < shaders::SMALL_POINTS
                );
                // The dispatch planner sizes every uniform dispatch with one workgroup size.
                assert_eq!(
                    m.workgroup_size,
                    shaders::BEZIER_F32.workgroup_size,
                    "{}",
                    m.name
                );
            }
        }
    }
}
