//! The compiled shaders and what naga reflected from them.
//!
//! `build.rs` compiles every `shaders/*.comp` twice (f32, and f64 with `CURVETESS_F64`) and
//! every `*.vert` / `*.frag` once with glslang to SPIR-V 1.5 (Vulkan 1.2), validates each
//! module with naga and generates the table included below: one `pub const` per module
//! (e.g. [`BEZIER_F32`]) and [`ALL`]. Host code builds descriptor set layouts, push-constant
//! ranges and workgroup counts from this table and never restates a binding by hand; the
//! specialisation constant ids are defined in [`crate::packing::interface::spec`] and reflected here
//! as [`ShaderModuleInfo::spec_constants`] so tests can check the two agree.
//!
//! The SPIR-V is glslang's output unchanged and keeps its specialisation constants. naga's
//! SPIR-V frontend cannot read the `OpSpecConstantOp` instructions glslang emits for
//! expressions such as `DEGREE + 1u`, nor `OpCopyLogical`, so `build.rs` validates each
//! module specialised at its defaults and at several degrees and mappings, as a driver
//! would specialise it (and with `OpCopyLogical` as `OpCopyObject`); the reflection comes
//! from that module.

pub use crate::real::Precision;

/// The pipeline stage of a module.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ShaderStage {
    /// A compute kernel.
    Compute,
    /// A vertex shader (headless rendering).
    Vertex,
    /// A fragment shader (headless rendering).
    Fragment,
}

/// How a shader accesses a buffer binding, i.e. its descriptor type and access.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BindingKind {
    /// A storage buffer declared `readonly`.
    StorageReadOnly,
    /// A storage buffer the shader may write.
    StorageReadWrite,
    /// A uniform buffer.
    Uniform,
    /// A sampled image read with `texelFetch` (no sampler).
    SampledImage,
}

impl BindingKind {
    /// Whether this is a storage buffer (as opposed to a uniform buffer).
    pub const fn is_storage(self) -> bool {
        matches!(self, Self::StorageReadOnly | Self::StorageReadWrite)
    }
}

/// The runtime-sized array a buffer block ends in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ArrayInfo {
    /// Element type: a struct's name (`"CurveRecord"`) or a WGSL-style type name
    /// (`"vec4<f32>"`, `"f64"`).
    pub element: &'static str,
    /// Bytes from one element to the next.
    pub stride: u32,
}

/// One descriptor binding of a module.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BindingInfo {
    /// Descriptor set.
    pub set: u32,
    /// Binding number within the set.
    pub binding: u32,
    /// The GLSL block name (`"Records"`), or an image's variable name.
    pub name: &'static str,
    /// Descriptor type and access.
    pub kind: BindingKind,
    /// Bytes of the block before its runtime array (its whole size if it has none); the
    /// smallest range a descriptor may bind is `fixed_size` plus one array element.
    pub fixed_size: u32,
    /// The runtime array the block ends in, if any.
    pub array: Option<ArrayInfo>,
}

impl BindingInfo {
    /// Bytes a descriptor range needs for `elements` elements of the runtime array.
    pub const fn size_for(&self, elements: u64) -> u64 {
        match self.array {
            Some(array) => self.fixed_size as u64 + elements * array.stride as u64,
            None => self.fixed_size as u64,
        }
    }
}

/// One member of a reflected struct.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MemberInfo {
    /// The member's GLSL name.
    pub name: &'static str,
    /// Byte offset in the struct.
    pub offset: u32,
    /// Byte size of the member.
    pub size: u32,
    /// WGSL-style type name (`"u32"`, `"vec4<f32>"`, a struct's name).
    pub ty: &'static str,
}

/// A struct type as laid out in a buffer or push-constant block (explicit layout).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct StructInfo {
    /// The GLSL struct or block name.
    pub name: &'static str,
    /// Size in bytes (the array stride it would have).
    pub size: u32,
    /// Members in declaration order.
    pub members: &'static [MemberInfo],
}

/// A specialisation constant a module declares.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SpecConstantInfo {
    /// The GLSL name (`"DEGREE"`).
    pub name: &'static str,
    /// Its `constant_id`.
    pub id: u32,
}

/// One compiled module and its interface, as reflected by naga.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ShaderModuleInfo {
    /// Unique name, e.g. `"bezier_f32"` (compute) or `"curve_vert"`.
    pub name: &'static str,
    /// Source path from the crate root, e.g. `"shaders/bezier.comp"`.
    pub source: &'static str,
    /// The defines it was compiled with (`shaders/modules.txt`), `(NAME, value)`.
    pub defines: &'static [(&'static str, &'static str)],
    /// Pipeline stage (also the push-constant range's stage).
    pub stage: ShaderStage,
    /// Precision of the reals in its buffers.
    pub precision: Precision,
    /// SPIR-V words, ready for `vkCreateShaderModule` (4-byte aligned).
    pub spirv: &'static [u32],
    /// Entry point name.
    pub entry_point: &'static str,
    /// `local_size_{x,y,z}` (1, 1, 1 for graphics stages).
    pub workgroup_size: [u32; 3],
    /// Buffer and image bindings, sorted by (set, binding).
    pub bindings: &'static [BindingInfo],
    /// Size in bytes of the push-constant block, 0 if none.
    pub push_constant_size: u32,
    /// Specialisation constants, in declaration order.
    pub spec_constants: &'static [SpecConstantInfo],
    /// Named structs used inside the buffer and push-constant blocks (not the blocks
    /// themselves), with their explicit layout, sorted by name.
    pub structs: &'static [StructInfo],
}

impl ShaderModuleInfo {
    /// The value of the define `name`, if the module was compiled with it.
    pub fn define(&self, name: &str) -> Option<&'static str> {
        self.defines.iter().find(|d| d.0 == name).map(|d| d.1)
    }

    /// The most control points a piece may have in a kernel that keeps them in named
    /// variables (`MAX_POINTS`, 32 where the module does not set it).
    pub fn max_points(&self) -> u32 {
        self.define("MAX_POINTS")
            .and_then(|v| v.parse().ok())
            .unwrap_or(32)
    }

    /// The binding `binding` of set `set`.
    pub fn binding(&self, set: u32, binding: u32) -> Option<&'static BindingInfo> {
        self.bindings
            .iter()
            .find(|b| b.set == set && b.binding == binding)
    }

    /// The reflected struct called `name`.
    pub fn struct_info(&self, name: &str) -> Option<&'static StructInfo> {
        self.structs.iter().find(|s| s.name == name)
    }

    /// The specialisation constant called `name`.
    pub fn spec_constant(&self, name: &str) -> Option<&'static SpecConstantInfo> {
        self.spec_constants.iter().find(|c| c.name == name)
    }

    /// Descriptor sets the module uses: one past the highest set number.
    pub fn set_count(&self) -> u32 {
        self.bindings.iter().map(|b| b.set + 1).max().unwrap_or(0)
    }
}

/// The uniform kernel for curves of `family` at `degree`: the small module (at most 8
/// points, which lavapipe creates its pipelines for in a fraction of the time) up to
/// degree 7, the full one above.
pub fn uniform_kernel(
    family: crate::packing::batch::Family,
    degree: u32,
    precision: Precision,
) -> &'static ShaderModuleInfo {
    use crate::packing::batch::Family;
    let small = degree < SMALL_POINTS;
    match (family, precision, small) {
        (Family::Bezier, Precision::F32, true) => &BEZIER_SMALL_F32,
        (Family::Bezier, Precision::F32, false) => &BEZIER_F32,
        (Family::Bezier, Precision::F64, true) => &BEZIER_SMALL_F64,
        (Family::Bezier, Precision::F64, false) => &BEZIER_F64,
        (Family::BSpline, Precision::F32, true) => &BSPLINE_SMALL_F32,
        (Family::BSpline, Precision::F32, false) => &BSPLINE_F32,
        (Family::BSpline, Precision::F64, true) => &BSPLINE_SMALL_F64,
        (Family::BSpline, Precision::F64, false) => &BSPLINE_F64,
    }
}

/// The store-floor twin of the uniform kernels of `family` in `precision`: the same
/// mapping, loops and searches, every vertex stored as `(t, t, t, t)` without evaluating
/// anything (the bench's `store-floor` row: what the device takes to write the output).
pub fn store_floor_kernel(
    family: crate::packing::batch::Family,
    precision: Precision,
) -> &'static ShaderModuleInfo {
    use crate::packing::batch::Family;
    match (family, precision) {
        (Family::Bezier, Precision::F32) => &BEZIER_FLOOR_F32,
        (Family::Bezier, Precision::F64) => &BEZIER_FLOOR_F64,
        (Family::BSpline, Precision::F32) => &BSPLINE_FLOOR_F32,
        (Family::BSpline, Precision::F64) => &BSPLINE_FLOOR_F64,
    }
}

/// The points of the small kernel modules (`MAX_POINTS=8` in `shaders/modules.txt`).
pub const SMALL_POINTS: u32 = 8;

/// The module called `name` (e.g. `"bspline_f64"`).
pub fn by_name(name: &str) -> Option<&'static ShaderModuleInfo> {
    ALL.iter().find(|m| m.name == name)
}

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
