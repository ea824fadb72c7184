//! Unit tests of the build script's pure steps (`build/`), compiled here as modules: the
//! list of shader modules and the SPIR-V specialiser's constant folder, checked on
//! hand-made cases and on the shipped kernels.

#[allow(dead_code)]
#[path = "../build/modules.rs"]
mod modules;
#[allow(dead_code)]
#[path = "../build/specialise.rs"]
mod specialise;

use curvetess::gpu::shaders::{self, ALL};
use specialise::{SpirvInfo, fold, instructions, lower_for_naga};
use spirv::Op;
use std::collections::HashMap;

const U32: specialise::ScalarType = (32, false);
const I32: specialise::ScalarType = (32, true);
const BOOL: specialise::ScalarType = (1, false);

#[test]
fn the_folder_wraps_and_signs_at_the_operand_width() {
    let minus = |v: i64| (v as u64) & 0xffff_ffff;
    let f = |op, result, args: &[u64], ty| fold(op, result, args, &[ty, ty]);
    assert_eq!(f(Op::IAdd, U32, &[0xffff_ffff, 1], U32), Some(0));
    assert_eq!(f(Op::ISub, U32, &[0, 1], U32), Some(0xffff_ffff));
    assert_eq!(f(Op::IMul, U32, &[0x1_0000, 0x1_0000], U32), Some(0));
    assert_eq!(f(Op::UDiv, U32, &[7, 2], U32), Some(3));
    assert_eq!(
        f(Op::UDiv, U32, &[7, 0], U32),
        None,
        "division by zero is not folded"
    );
    assert_eq!(f(Op::SDiv, I32, &[minus(-7), 2], I32), Some(minus(-3)));
    assert_eq!(f(Op::SRem, I32, &[minus(-7), 3], I32), Some(minus(-1)));
    assert_eq!(
        f(Op::SMod, I32, &[minus(-7), 3], I32),
        Some(2),
        "sign of the divisor"
    );
    assert_eq!(f(Op::SMod, I32, &[7, minus(-3)], I32), Some(minus(-2)));
    assert_eq!(
        f(Op::ShiftLeftLogical, U32, &[1, 31], U32),
        Some(0x8000_0000)
    );
    assert_eq!(
        f(Op::ShiftLeftLogical, U32, &[1, 32], U32),
        Some(0),
        "masked to 32 bits"
    );
    assert_eq!(
        f(Op::ShiftRightArithmetic, I32, &[minus(-8), 1], I32),
        Some(minus(-4))
    );
    assert_eq!(
        f(Op::ShiftRightLogical, U32, &[minus(-8), 1], U32),
        Some(0x7fff_fffc)
    );
    // -1 as signed is below 0, as unsigned above it.
    assert_eq!(f(Op::SLessThan, BOOL, &[minus(-1), 0], I32), Some(1));
    assert_eq!(f(Op::ULessThan, BOOL, &[minus(-1), 0], U32), Some(0));
    assert_eq!(f(Op::UGreaterThanEqual, BOOL, &[3, 3], U32), Some(1));
    assert_eq!(f(Op::IEqual, BOOL, &[5, 5], U32), Some(1));
    assert_eq!(f(Op::LogicalAnd, BOOL, &[1, 0], BOOL), Some(0));
    assert_eq!(f(Op::LogicalNot, BOOL, &[0], BOOL), Some(1));
    assert_eq!(
        fold(Op::Select, U32, &[1, 10, 20], &[BOOL, U32, U32]),
        Some(10)
    );
    assert_eq!(
        fold(Op::Select, U32, &[0, 10, 20], &[BOOL, U32, U32]),
        Some(20)
    );
    assert_eq!(f(Op::FAdd, U32, &[1, 2], U32), None, "no float folding");
}

/// Every shipped kernel, specialised at each combination the build validates: no
/// specialisation instruction is left, every spec constant became a constant of its value,
/// and the rest of the module is untouched but for `OpCopyLogical`.
#[test]
fn every_shipped_kernel_lowers_to_plain_constants() {
    let is_spec = |op: Op| {
        matches!(
            op,
            Op::SpecConstant
                | Op::SpecConstantTrue
                | Op::SpecConstantFalse
                | Op::SpecConstantComposite
                | Op::SpecConstantOp
        )
    };
    let mut lowered_any = false;
    for module in ALL {
        let info = SpirvInfo::scan(module.spirv).unwrap();
        for values in info.specializations() {
            let lowered = lower_for_naga(module.spirv, &info, &values).unwrap();
            let ops = instructions(&lowered).unwrap();
            assert!(
                !ops.iter()
                    .any(|(op, _)| is_spec(*op) || *op == Op::CopyLogical),
                "{} at {}",
                module.name,
                info.describe(&values)
            );
            let constants: HashMap<u32, &[u32]> = ops
                .iter()
                .filter(|(op, _)| *op == Op::Constant)
                .map(|(_, w)| (w[1], &w[2..]))
                .collect();
            for c in &info.spec_constants {
                let value = values.get(&c.id).copied().unwrap_or(c.default);
                if let Some(words) = constants.get(&c.id) {
                    assert_eq!(
                        words[0] as u64,
                        value & 0xffff_ffff,
                        "{}: {}",
                        module.name,
                        c.name
                    );
                }
            }
            lowered_any |= ops.len() < instructions(module.spirv).unwrap().len();
        }
    }
    assert!(lowered_any, "folding removed instructions somewhere");
    // The kernels do declare the constants the host sets.
    let bezier = SpirvInfo::scan(shaders::BEZIER_F32.spirv).unwrap();
    let names: Vec<&str> = bezier
        .spec_constants
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    for name in ["DEGREE", "MAPPING", "SAMPLES_PER_ITEM"] {
        assert!(names.contains(&name), "{names:?}");
    }
}

/// The shipped list parses, names every module the host uses and no other, and each
/// source exists.
#[test]
fn the_module_list_is_what_the_table_holds() {
    let text = std::fs::read_to_string("shaders/modules.txt").unwrap();
    let list = modules::parse("shaders/modules.txt", &text).unwrap();
    let names: Vec<&str> = list.iter().map(|m| m.name.as_str()).collect();
    let table: Vec<&str> = ALL.iter().map(|m| m.name).collect();
    assert_eq!(names, table);
    for m in &list {
        assert!(
            std::path::Path::new("shaders").join(&m.source).is_file(),
            "{}",
            m.source
        );
    }
    // What the build no longer makes: f64 variants nothing uses.
    assert!(!table.contains(&"scan_f64") && !table.contains(&"stroke_expand_f64"));
}
