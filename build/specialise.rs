//! Specialisation (SPIR-V → SPIR-V), for naga only: spec constants become plain constants
//! and every `OpSpecConstantOp` is folded, as a driver does at pipeline creation; and
//! `OpCopyLogical` becomes `OpCopyObject`. Depends on the `spirv` crate only, so that
//! `tests/build_support.rs` can unit-test it.

use std::collections::HashMap;

/// Specialisation-constant values (by the constant's GLSL name) that naga validates besides
/// the defaults, as a cartesian product over the constants a module declares. Degrees stay
/// within the smallest `MAX_POINTS - 1` of the kernels.
pub(crate) const SPECIALIZATIONS: &[(&str, &[u64])] = &[
    ("DEGREE", &[1, 2, 3, 4, 5, 7, 10, 15]),
    ("MAPPING", &[0, 1]),
    ("OUTPUT_LAYOUT", &[0, 1]),
];

/// A specialisation constant of a module.
#[derive(Clone, Debug)]
pub(crate) struct SpecConstant {
    /// Result id of its `OpSpecConstant*`.
    pub(crate) id: u32,
    pub(crate) spec_id: u32,
    pub(crate) name: String,
    pub(crate) default: u64,
}

/// What the specialiser needs to know about a module.
pub(crate) struct SpirvInfo {
    pub(crate) spec_constants: Vec<SpecConstant>,
    /// Whether it holds instructions naga's SPIR-V frontend cannot read (`OpSpecConstantOp`,
    /// `OpCopyLogical`); then only the lowered module is validated.
    pub(crate) needs_lowering: bool,
}

/// The instructions after the header: (opcode, operands).
pub(crate) fn instructions(words: &[u32]) -> Result<Vec<(spirv::Op, &[u32])>, String> {
    if words.len() < 5 || words[0] != spirv::MAGIC_NUMBER {
        return Err("not a SPIR-V module (magic number)".into());
    }
    let mut out = Vec::new();
    let mut at = 5;
    while at < words.len() {
        let count = (words[at] >> 16) as usize;
        let opcode = words[at] & 0xffff;
        if count == 0 || at + count > words.len() {
            return Err(format!("malformed SPIR-V instruction at word {at}"));
        }
        let op = spirv::Op::from_u32(opcode).ok_or(format!("unknown SPIR-V opcode {opcode}"))?;
        out.push((op, &words[at + 1..at + count]));
        at += count;
    }
    Ok(out)
}

pub(crate) fn literal_string(words: &[u32]) -> String {
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

impl SpirvInfo {
    pub(crate) fn scan(words: &[u32]) -> Result<Self, String> {
        let mut names = HashMap::new();
        let mut spec_ids = HashMap::new();
        let mut defaults = HashMap::new();
        let mut order = Vec::new();
        let mut needs_lowering = false;
        for (op, operands) in instructions(words)? {
            match op {
                spirv::Op::Name if operands.len() >= 2 => {
                    names.insert(operands[0], literal_string(&operands[1..]));
                }
                spirv::Op::Decorate
                    if operands.len() >= 3 && operands[1] == spirv::Decoration::SpecId as u32 =>
                {
                    spec_ids.insert(operands[0], operands[2]);
                }
                spirv::Op::SpecConstant if operands.len() >= 3 => {
                    let low = u64::from(operands[2]);
                    let high = operands.get(3).map_or(0, |&h| u64::from(h) << 32);
                    defaults.insert(operands[1], low | high);
                    order.push(operands[1]);
                }
                spirv::Op::SpecConstantTrue | spirv::Op::SpecConstantFalse => {
                    defaults.insert(operands[1], u64::from(op == spirv::Op::SpecConstantTrue));
                    order.push(operands[1]);
                }
                spirv::Op::SpecConstantOp | spirv::Op::CopyLogical => needs_lowering = true,
                _ => {}
            }
        }
        let mut spec_constants: Vec<SpecConstant> = order
            .into_iter()
            .filter_map(|id| {
                Some(SpecConstant {
                    id,
                    spec_id: *spec_ids.get(&id)?,
                    name: names.get(&id).cloned().unwrap_or_default(),
                    default: defaults[&id],
                })
            })
            .collect();
        spec_constants.sort_by_key(|c| c.spec_id);
        Ok(SpirvInfo {
            spec_constants,
            needs_lowering,
        })
    }

    /// The defaults first, then the cartesian product of [`SPECIALIZATIONS`] over the
    /// constants this module declares. Each entry maps result id → value.
    pub(crate) fn specializations(&self) -> Vec<HashMap<u32, u64>> {
        let defaults: HashMap<u32, u64> = self
            .spec_constants
            .iter()
            .map(|c| (c.id, c.default))
            .collect();
        let mut all = vec![defaults.clone()];
        let mut product = vec![defaults];
        for (name, values) in SPECIALIZATIONS {
            let Some(constant) = self.spec_constants.iter().find(|c| c.name == *name) else {
                continue;
            };
            product = product
                .iter()
                .flat_map(|base| {
                    values.iter().map(move |&v| {
                        let mut next = base.clone();
                        next.insert(constant.id, v);
                        next
                    })
                })
                .collect();
        }
        all.extend(product);
        all
    }

    pub(crate) fn describe(&self, values: &HashMap<u32, u64>) -> String {
        let parts: Vec<String> = self
            .spec_constants
            .iter()
            .map(|c| format!("{} = {}", c.name, values.get(&c.id).unwrap_or(&c.default)))
            .collect();
        if parts.is_empty() {
            "no specialisation constants".into()
        } else {
            parts.join(", ")
        }
    }
}

/// A scalar integer or boolean type: (bit width, signed); booleans are width 1.
pub(crate) type ScalarType = (u32, bool);

/// Lowers a module for naga: replaces its specialisation constants by plain constants of the
/// given values and folds every `OpSpecConstantOp`, as `vkCreateComputePipelines` would, and
/// turns `OpCopyLogical` into `OpCopyObject`.
pub(crate) fn lower_for_naga(
    words: &[u32],
    info: &SpirvInfo,
    values: &HashMap<u32, u64>,
) -> Result<Vec<u32>, String> {
    use spirv::Op;
    let spec_ids: Vec<u32> = info.spec_constants.iter().map(|c| c.id).collect();
    let mut types: HashMap<u32, ScalarType> = HashMap::new();
    // Values and scalar types of the integer and boolean constants seen so far.
    let mut known: HashMap<u32, u64> = HashMap::new();
    let mut known_types: HashMap<u32, ScalarType> = HashMap::new();
    let mut out = words[..5].to_vec();
    let push = |out: &mut Vec<u32>, op: Op, operands: &[u32]| {
        out.push(((operands.len() as u32 + 1) << 16) | op as u32);
        out.extend_from_slice(operands);
    };
    let constant = |out: &mut Vec<u32>, ty: u32, id: u32, value: u64, t: ScalarType| match t.0 {
        1 if value != 0 => push(out, Op::ConstantTrue, &[ty, id]),
        1 => push(out, Op::ConstantFalse, &[ty, id]),
        64 => push(
            out,
            Op::Constant,
            &[ty, id, value as u32, (value >> 32) as u32],
        ),
        _ => push(out, Op::Constant, &[ty, id, value as u32]),
    };
    for (op, operands) in instructions(words)? {
        match op {
            Op::Decorate
                if operands.len() >= 3
                    && operands[1] == spirv::Decoration::SpecId as u32
                    && spec_ids.contains(&operands[0]) => {}
            Op::TypeBool => {
                types.insert(operands[0], (1, false));
                push(&mut out, op, operands);
            }
            Op::TypeInt => {
                types.insert(operands[0], (operands[1], operands[2] != 0));
                push(&mut out, op, operands);
            }
            Op::Constant | Op::ConstantTrue | Op::ConstantFalse => {
                let value = match op {
                    Op::ConstantTrue => 1,
                    Op::ConstantFalse => 0,
                    _ => {
                        u64::from(operands[2]) | operands.get(3).map_or(0, |&h| u64::from(h) << 32)
                    }
                };
                known.insert(operands[1], value);
                if let Some(&t) = types.get(&operands[0]) {
                    known_types.insert(operands[1], t);
                }
                push(&mut out, op, operands);
            }
            Op::SpecConstant | Op::SpecConstantTrue | Op::SpecConstantFalse => {
                let (ty, id) = (operands[0], operands[1]);
                let Some(&value) = values.get(&id) else {
                    // Without a SpecId it is an ordinary constant.
                    let plain = match op {
                        Op::SpecConstantTrue => Op::ConstantTrue,
                        Op::SpecConstantFalse => Op::ConstantFalse,
                        _ => Op::Constant,
                    };
                    push(&mut out, plain, operands);
                    continue;
                };
                known.insert(id, value);
                match types.get(&ty) {
                    Some(&t) => {
                        known_types.insert(id, t);
                        constant(&mut out, ty, id, value, t);
                    }
                    // A float constant: the literal words as given.
                    None if op == Op::SpecConstant => {
                        let mut v = operands.to_vec();
                        v[2] = value as u32;
                        if v.len() > 3 {
                            v[3] = (value >> 32) as u32;
                        }
                        push(&mut out, Op::Constant, &v);
                    }
                    None => return Err(format!("spec constant %{id} of unknown type")),
                }
            }
            Op::SpecConstantComposite => push(&mut out, Op::ConstantComposite, operands),
            // naga has no OpCopyLogical (SPIR-V 1.4: glslang copies a buffer struct into a
            // local this way). naga gives the explicitly laid out and the plain struct one
            // IR type when their natural layouts agree, so a plain copy is equivalent there;
            // where they differ, validation reports the mismatched types.
            Op::CopyLogical => push(&mut out, Op::CopyObject, operands),
            Op::SpecConstantOp => {
                let (ty, id, opcode) = (operands[0], operands[1], operands[2]);
                let inner = Op::from_u32(opcode).ok_or(format!("unknown opcode {opcode}"))?;
                let &t = types.get(&ty).ok_or(format!(
                    "OpSpecConstantOp %{id} ({inner:?}): result not a scalar"
                ))?;
                let args: Vec<u64> = operands[3..]
                    .iter()
                    .map(|a| {
                        known.get(a).copied().ok_or(format!(
                            "OpSpecConstantOp %{id} ({inner:?}): operand %{a} not a scalar constant"
                        ))
                    })
                    .collect::<Result<_, _>>()?;
                let arg_types: Vec<ScalarType> = operands[3..]
                    .iter()
                    .map(|a| known_types.get(a).copied().unwrap_or(t))
                    .collect();
                let value = fold(inner, t, &args, &arg_types)
                    .ok_or(format!("OpSpecConstantOp %{id}: cannot fold {inner:?}"))?;
                known.insert(id, value);
                known_types.insert(id, t);
                constant(&mut out, ty, id, value, t);
            }
            _ => push(&mut out, op, operands),
        }
    }
    Ok(out)
}

pub(crate) fn mask(value: u64, width: u32) -> u64 {
    if width >= 64 {
        value
    } else {
        value & ((1u64 << width) - 1)
    }
}

pub(crate) fn signed(value: u64, width: u32) -> i64 {
    if width >= 64 {
        value as i64
    } else {
        let shift = 64 - width;
        ((value << shift) as i64) >> shift
    }
}

/// Folds one scalar `OpSpecConstantOp` (the integer and boolean operations Shader allows).
pub(crate) fn fold(
    op: spirv::Op,
    result: ScalarType,
    args: &[u64],
    arg_types: &[ScalarType],
) -> Option<u64> {
    use spirv::Op;
    let width = arg_types.first().map_or(result.0, |t| t.0);
    let (a, b) = (args.first().copied()?, args.get(1).copied().unwrap_or(0));
    let (sa, sb) = (signed(a, width), signed(b, width));
    let bool_of = |c: bool| u64::from(c);
    let value = match op {
        Op::IAdd => a.wrapping_add(b),
        Op::ISub => a.wrapping_sub(b),
        Op::IMul => a.wrapping_mul(b),
        Op::UDiv => mask(a, width).checked_div(mask(b, width))?,
        Op::UMod => mask(a, width).checked_rem(mask(b, width))?,
        Op::SDiv => sa.checked_div(sb)? as u64,
        Op::SRem => sa.checked_rem(sb)? as u64,
        Op::SMod => {
            let r = sa.checked_rem(sb)?;
            (if r != 0 && (r < 0) != (sb < 0) {
                r + sb
            } else {
                r
            }) as u64
        }
        Op::SNegate => sa.wrapping_neg() as u64,
        Op::Not => !a,
        Op::BitwiseOr => a | b,
        Op::BitwiseAnd => a & b,
        Op::BitwiseXor => a ^ b,
        Op::ShiftLeftLogical => a.checked_shl(b as u32)?,
        Op::ShiftRightLogical => mask(a, width).checked_shr(b as u32)?,
        Op::ShiftRightArithmetic => sa.checked_shr(b as u32)? as u64,
        Op::UConvert => mask(a, width),
        Op::SConvert => sa as u64,
        Op::IEqual | Op::LogicalEqual => bool_of(mask(a, width) == mask(b, width)),
        Op::INotEqual | Op::LogicalNotEqual => bool_of(mask(a, width) != mask(b, width)),
        Op::ULessThan => bool_of(mask(a, width) < mask(b, width)),
        Op::ULessThanEqual => bool_of(mask(a, width) <= mask(b, width)),
        Op::UGreaterThan => bool_of(mask(a, width) > mask(b, width)),
        Op::UGreaterThanEqual => bool_of(mask(a, width) >= mask(b, width)),
        Op::SLessThan => bool_of(sa < sb),
        Op::SLessThanEqual => bool_of(sa <= sb),
        Op::SGreaterThan => bool_of(sa > sb),
        Op::SGreaterThanEqual => bool_of(sa >= sb),
        Op::LogicalOr => bool_of(a != 0 || b != 0),
        Op::LogicalAnd => bool_of(a != 0 && b != 0),
        Op::LogicalNot => bool_of(a == 0),
        Op::Select => {
            if a != 0 {
                b
            } else {
                *args.get(2)?
            }
        }
        _ => return None,
    };
    Some(mask(value, result.0))
}
