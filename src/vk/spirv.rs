//! Reflection of compiled compute kernels: which descriptors a SPIR-V module binds, the byte
//! layout of every block and struct it declares, its push constants, specialization
//! constants and workgroup size. It lets the host check its side of an interface against
//! what the compiler actually laid out, instead of trusting comments.
//!
//! Self-contained (std only) because `build.rs` includes this same file to read workgroup
//! sizes at build time: one parser for both.

use std::collections::HashMap;

/// What a descriptor binding holds, as far as compute kernels go.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DescriptorKind {
    UniformBuffer,
    StorageBuffer,
    /// A uniform texel buffer read as texels of four 32-bit words (GLSL's
    /// `usamplerBuffer`, bound through an `R32G32B32A32_UINT` view). llvmpipe fetches a
    /// texel with one 16-byte load per lane, where it reads a uniform block word by word.
    UniformTexels,
}

/// The byte layout of a type as the module declares it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TypeLayout {
    /// A scalar or vector of `bytes` bytes in all (a bool has no defined size: 0).
    Plain {
        bytes: u32,
    },
    /// A fixed (`length: Some`) or runtime-sized array, with its element stride when the
    /// module decorates one (arrays in interface blocks always have it).
    Array {
        element: Box<TypeLayout>,
        length: Option<u32>,
        stride: Option<u32>,
    },
    Struct(StructLayout),
    /// Anything a compute interface block has no business holding (images, pointers).
    Other,
}

impl TypeLayout {
    /// Bytes the type occupies, where that is defined: a runtime array has no size; a
    /// struct ends at the end of its last member (std430/std140 padding after it is the
    /// array stride's business).
    pub fn size(&self) -> Option<u32> {
        match self {
            TypeLayout::Plain { bytes } => Some(*bytes),
            TypeLayout::Array {
                length: Some(n),
                stride: Some(s),
                ..
            } => Some(n * s),
            TypeLayout::Array { .. } | TypeLayout::Other => None,
            TypeLayout::Struct(s) => s.size(),
        }
    }
}

/// A struct with its members' names and offsets. Names come from the module's debug
/// names; a module stripped of them reflects with empty names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StructLayout {
    pub name: String,
    pub members: Vec<MemberLayout>,
}

impl StructLayout {
    pub fn size(&self) -> Option<u32> {
        let mut end = 0;
        for m in &self.members {
            end = end.max(m.offset? + m.layout.size()?);
        }
        Some(end)
    }
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MemberLayout {
    pub name: String,
    /// `None` when the struct is not laid out explicitly (not reached from a block).
    pub offset: Option<u32>,
    pub layout: TypeLayout,
}

/// One descriptor the module binds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BindingLayout {
    pub set: u32,
    pub binding: u32,
    pub kind: DescriptorKind,
    /// The block: its type name (`Spheres` in `buffer Spheres { ... }`) and members; for
    /// texels, the variable's name and no members.
    pub block: StructLayout,
}

/// The workgroup size the module declares: x, y, z, and for each dimension the
/// specialization constant that overrides it, if any (`local_size_x_id`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WorkgroupSize {
    pub default: [u32; 3],
    pub spec_ids: [Option<u32>; 3],
}

/// One specialization constant: its id, debug name and default value (as 32-bit words;
/// bools as 0 or 1).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpecConstant {
    pub id: u32,
    pub name: String,
    pub default: u32,
}

/// Everything reflected from one module.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Reflection {
    pub bindings: Vec<BindingLayout>,
    pub push_constants: Option<StructLayout>,
    pub spec_constants: Vec<SpecConstant>,
    pub workgroup_size: WorkgroupSize,
    /// Every struct type in the module by debug name (blocks and the structs inside them).
    pub structs: Vec<StructLayout>,
}

impl Reflection {
    pub fn binding(&self, set: u32, binding: u32) -> Option<&BindingLayout> {
        self.bindings
            .iter()
            .find(|b| b.set == set && b.binding == binding)
    }

    pub fn struct_named(&self, name: &str) -> Option<&StructLayout> {
        self.structs.iter().find(|s| s.name == name)
    }
}

const MAGIC: u32 = 0x0723_0203;

mod op {
    pub const NAME: u32 = 5;
    pub const MEMBER_NAME: u32 = 6;
    pub const EXECUTION_MODE: u32 = 16;
    pub const TYPE_BOOL: u32 = 20;
    pub const TYPE_INT: u32 = 21;
    pub const TYPE_FLOAT: u32 = 22;
    pub const TYPE_VECTOR: u32 = 23;
    pub const TYPE_MATRIX: u32 = 24;
    pub const TYPE_IMAGE: u32 = 25;
    pub const TYPE_SAMPLED_IMAGE: u32 = 27;
    pub const TYPE_ARRAY: u32 = 28;
    pub const TYPE_RUNTIME_ARRAY: u32 = 29;
    pub const TYPE_STRUCT: u32 = 30;
    pub const TYPE_POINTER: u32 = 32;
    pub const CONSTANT: u32 = 43;
    pub const SPEC_CONSTANT_TRUE: u32 = 48;
    pub const SPEC_CONSTANT_FALSE: u32 = 49;
    pub const SPEC_CONSTANT: u32 = 50;
    pub const SPEC_CONSTANT_COMPOSITE: u32 = 51;
    pub const VARIABLE: u32 = 59;
    pub const DECORATE: u32 = 71;
    pub const MEMBER_DECORATE: u32 = 72;
    pub const EXECUTION_MODE_ID: u32 = 331;
}

mod decoration {
    pub const SPEC_ID: u32 = 1;
    pub const BLOCK: u32 = 2;
    pub const BUFFER_BLOCK: u32 = 3;
    pub const ARRAY_STRIDE: u32 = 6;
    pub const BUILT_IN: u32 = 11;
    pub const BINDING: u32 = 33;
    pub const DESCRIPTOR_SET: u32 = 34;
    pub const OFFSET: u32 = 35;
}

const BUILT_IN_WORKGROUP_SIZE: u32 = 25;
const MODE_LOCAL_SIZE: u32 = 17;
const MODE_LOCAL_SIZE_ID: u32 = 38;

mod storage {
    pub const UNIFORM_CONSTANT: u32 = 0;
    pub const UNIFORM: u32 = 2;
    pub const PUSH_CONSTANT: u32 = 9;
    pub const STORAGE_BUFFER: u32 = 12;
}

/// What the decorations and debug names say of a type: its array stride, its name, and
/// its members' names and offsets.
struct Decorated {
    stride: Option<u32>,
    name: String,
    members: Vec<(String, Option<u32>)>,
}

#[derive(Debug, Clone)]
enum Type {
    Bool,
    Scalar(u32),
    Vector(u32, u32),
    /// Matrices are laid out by decorations a compute interface here never needs.
    Matrix,
    Array(u32, u32),
    RuntimeArray(u32),
    Struct(Vec<u32>),
    /// The pointee type.
    Pointer(u32),
    /// An image's dimensionality (`Dim`) and whether it is sampled (1) or storage (2).
    Image {
        dim: u32,
        sampled: u32,
    },
    /// The image type.
    SampledImage(u32),
}

/// `Dim` of an image that is a texel buffer.
const DIM_BUFFER: u32 = 5;

impl Type {
    /// The type a type-declaring instruction (`opcode` with `args`) declares.
    fn read(
        opcode: u32,
        args: &[u32],
        arg: impl Fn(usize) -> Result<u32, String>,
    ) -> Result<Type, String> {
        Ok(match opcode {
            op::TYPE_BOOL => Type::Bool,
            op::TYPE_INT | op::TYPE_FLOAT => Type::Scalar(arg(1)? / 8),
            op::TYPE_VECTOR => Type::Vector(arg(1)?, arg(2)?),
            op::TYPE_MATRIX => Type::Matrix,
            op::TYPE_ARRAY => Type::Array(arg(1)?, arg(2)?),
            op::TYPE_RUNTIME_ARRAY => Type::RuntimeArray(arg(1)?),
            op::TYPE_STRUCT => Type::Struct(args[1..].to_vec()),
            op::TYPE_IMAGE => Type::Image {
                dim: arg(2)?,
                sampled: arg(6)?,
            },
            op::TYPE_SAMPLED_IMAGE => Type::SampledImage(arg(1)?),
            _ => Type::Pointer(arg(2)?),
        })
    }
}

/// Reads a nul-terminated literal string packed little-endian into words.
fn literal_string(words: &[u32]) -> (String, usize) {
    let mut bytes = Vec::new();
    for (i, w) in words.iter().enumerate() {
        for b in w.to_le_bytes() {
            if b == 0 {
                return (String::from_utf8_lossy(&bytes).into_owned(), i + 1);
            }
            bytes.push(b);
        }
    }
    (String::from_utf8_lossy(&bytes).into_owned(), words.len())
}

/// Reflects a SPIR-V module; an error says what is malformed.
pub fn reflect(words: &[u32]) -> Result<Reflection, String> {
    let module = Module::parse(words)?;
    let (bindings, push_constants) = module.interface()?;
    Ok(Reflection {
        bindings,
        push_constants,
        spec_constants: module.spec_constants(),
        workgroup_size: module.workgroup_size()?,
        structs: module.structs(),
    })
}

/// The instructions of a module that reflection reads, by the ids they define.
#[derive(Default)]
struct Module {
    names: HashMap<u32, String>,
    member_names: HashMap<(u32, u32), String>,
    decorations: HashMap<u32, Vec<(u32, Vec<u32>)>>,
    offsets: HashMap<(u32, u32), u32>,
    types: HashMap<u32, Type>,
    constants: HashMap<u32, u32>,
    composites: HashMap<u32, Vec<u32>>,
    /// (pointer type, id, storage class)
    variables: Vec<(u32, u32, u32)>,
    /// (id of the constant, default)
    spec_defaults: Vec<(u32, u32)>,
    local_size: Option<[u32; 3]>,
    local_size_ids: Option<[u32; 3]>,
}

impl Module {
    /// Reads every instruction after the header.
    fn parse(words: &[u32]) -> Result<Module, String> {
        if words.len() < 5 || words[0] != MAGIC {
            return Err("not a SPIR-V module (bad magic number)".into());
        }
        let mut module = Module::default();
        let mut at = 5;
        while at < words.len() {
            let count = (words[at] >> 16) as usize;
            let opcode = words[at] & 0xffff;
            if count == 0 || at + count > words.len() {
                return Err(format!("truncated instruction at word {at}"));
            }
            module.read(opcode, &words[at + 1..at + count], at)?;
            at += count;
        }
        Ok(module)
    }

    /// Keeps what one instruction (`opcode` with `args`, at word `at`) says.
    fn read(&mut self, opcode: u32, args: &[u32], at: usize) -> Result<(), String> {
        let arg = |i: usize| {
            args.get(i)
                .copied()
                .ok_or_else(|| format!("opcode {opcode} at word {at} is too short"))
        };
        match opcode {
            op::NAME => {
                self.names.insert(arg(0)?, literal_string(&args[1..]).0);
            }
            op::MEMBER_NAME => {
                let member = (arg(0)?, arg(1)?);
                self.member_names
                    .insert(member, literal_string(&args[2..]).0);
            }
            op::EXECUTION_MODE if arg(1)? == MODE_LOCAL_SIZE => {
                self.local_size = Some([arg(2)?, arg(3)?, arg(4)?]);
            }
            op::EXECUTION_MODE_ID if arg(1)? == MODE_LOCAL_SIZE_ID => {
                self.local_size_ids = Some([arg(2)?, arg(3)?, arg(4)?]);
            }
            op::DECORATE => {
                let entry = self.decorations.entry(arg(0)?).or_default();
                entry.push((arg(1)?, args[2..].to_vec()));
            }
            op::MEMBER_DECORATE if arg(2)? == decoration::OFFSET => {
                self.offsets.insert((arg(0)?, arg(1)?), arg(3)?);
            }
            op::TYPE_BOOL
            | op::TYPE_INT
            | op::TYPE_FLOAT
            | op::TYPE_VECTOR
            | op::TYPE_MATRIX
            | op::TYPE_ARRAY
            | op::TYPE_RUNTIME_ARRAY
            | op::TYPE_STRUCT
            | op::TYPE_IMAGE
            | op::TYPE_SAMPLED_IMAGE
            | op::TYPE_POINTER => {
                self.types.insert(arg(0)?, Type::read(opcode, args, arg)?);
            }
            op::CONSTANT => {
                self.constants.insert(arg(1)?, arg(2)?);
            }
            op::SPEC_CONSTANT | op::SPEC_CONSTANT_TRUE | op::SPEC_CONSTANT_FALSE => {
                let value = match opcode {
                    op::SPEC_CONSTANT => arg(2)?,
                    _ => u32::from(opcode == op::SPEC_CONSTANT_TRUE),
                };
                self.constants.insert(arg(1)?, value);
                self.spec_defaults.push((arg(1)?, value));
            }
            op::SPEC_CONSTANT_COMPOSITE => {
                self.composites.insert(arg(1)?, args[2..].to_vec());
            }
            op::VARIABLE => {
                self.variables.push((arg(0)?, arg(1)?, arg(2)?));
            }
            _ => {}
        }
        Ok(())
    }

    /// The operands of decoration `which` on `id`, if it has it.
    fn decorated(&self, id: u32, which: u32) -> Option<&[u32]> {
        self.decorations
            .get(&id)?
            .iter()
            .find(|(d, _)| *d == which)
            .map(|(_, v)| v.as_slice())
    }

    fn decoration_value(&self, id: u32, which: u32) -> Option<u32> {
        self.decorated(id, which).and_then(|v| v.first().copied())
    }

    fn name(&self, id: u32) -> String {
        self.names.get(&id).cloned().unwrap_or_default()
    }

    /// What the decorations and debug names say of type `id`.
    fn decorated_type(&self, id: u32) -> Decorated {
        let members = match self.types.get(&id) {
            Some(Type::Struct(m)) => (0..m.len() as u32)
                .map(|i| {
                    (
                        self.member_names.get(&(id, i)).cloned().unwrap_or_default(),
                        self.offsets.get(&(id, i)).copied(),
                    )
                })
                .collect(),
            _ => Vec::new(),
        };
        Decorated {
            stride: self.decoration_value(id, decoration::ARRAY_STRIDE),
            name: self.name(id),
            members,
        }
    }

    /// The layout of type `id`, built recursively; depth-limited against malformed cycles.
    fn layout_of(&self, id: u32, depth: u32) -> TypeLayout {
        if depth > 32 {
            return TypeLayout::Other;
        }
        match self.types.get(&id) {
            Some(Type::Bool) => TypeLayout::Plain { bytes: 0 },
            Some(Type::Scalar(bytes)) => TypeLayout::Plain { bytes: *bytes },
            Some(Type::Vector(component, n)) => match self.types.get(component) {
                Some(Type::Scalar(bytes)) => TypeLayout::Plain { bytes: bytes * n },
                _ => TypeLayout::Other,
            },
            Some(Type::Array(element, length)) => TypeLayout::Array {
                element: Box::new(self.layout_of(*element, depth + 1)),
                length: self.constants.get(length).copied(),
                stride: self.decorated_type(id).stride,
            },
            Some(Type::RuntimeArray(element)) => TypeLayout::Array {
                element: Box::new(self.layout_of(*element, depth + 1)),
                length: None,
                stride: self.decorated_type(id).stride,
            },
            Some(Type::Struct(members)) => {
                let Decorated {
                    name,
                    members: member_info,
                    ..
                } = self.decorated_type(id);
                TypeLayout::Struct(StructLayout {
                    name,
                    members: members
                        .iter()
                        .zip(member_info)
                        .map(|(&m, (name, offset))| MemberLayout {
                            name,
                            offset,
                            layout: self.layout_of(m, depth + 1),
                        })
                        .collect(),
                })
            }
            _ => TypeLayout::Other,
        }
    }

    fn struct_layout(&self, id: u32) -> Option<StructLayout> {
        match self.layout_of(id, 0) {
            TypeLayout::Struct(s) => Some(s),
            _ => None,
        }
    }

    /// The descriptor bindings, in (set, binding) order, and the push-constant block.
    fn interface(&self) -> Result<(Vec<BindingLayout>, Option<StructLayout>), String> {
        let mut bindings = Vec::new();
        let mut push_constants = None;
        for &(pointer, id, class) in &self.variables {
            let Some(Type::Pointer(pointee)) = self.types.get(&pointer) else {
                continue;
            };
            match class {
                storage::PUSH_CONSTANT => push_constants = self.struct_layout(*pointee),
                storage::UNIFORM | storage::STORAGE_BUFFER => {
                    bindings.extend(self.buffer_binding(id, *pointee, class)?);
                }
                storage::UNIFORM_CONSTANT => bindings.extend(self.texel_binding(id, *pointee)?),
                _ => {}
            }
        }
        bindings.sort_by_key(|b| (b.set, b.binding));
        Ok((bindings, push_constants))
    }

    /// The binding of buffer variable `id` (of block type `pointee`, in storage `class`),
    /// or `None` for a variable that is not a block.
    fn buffer_binding(
        &self,
        id: u32,
        pointee: u32,
        class: u32,
    ) -> Result<Option<BindingLayout>, String> {
        let kind = if class == storage::STORAGE_BUFFER
            || self.decorated(pointee, decoration::BUFFER_BLOCK).is_some()
        {
            DescriptorKind::StorageBuffer
        } else if self.decorated(pointee, decoration::BLOCK).is_some() {
            DescriptorKind::UniformBuffer
        } else {
            return Ok(None);
        };
        let (set, binding) = self.set_and_binding(id, "buffer variable")?;
        let block = self
            .struct_layout(pointee)
            .ok_or_else(|| format!("binding {binding} is not a block"))?;
        Ok(Some(BindingLayout {
            set,
            binding,
            kind,
            block,
        }))
    }

    /// The descriptor set and binding that variable `id` (a `what`, for the error) is
    /// decorated with.
    fn set_and_binding(&self, id: u32, what: &str) -> Result<(u32, u32), String> {
        match (
            self.decoration_value(id, decoration::DESCRIPTOR_SET),
            self.decoration_value(id, decoration::BINDING),
        ) {
            (Some(set), Some(binding)) => Ok((set, binding)),
            _ => Err(format!("{what} `{}` has no set or binding", self.name(id))),
        }
    }

    /// The binding of variable `id` of type `pointee` in UniformConstant storage when it
    /// is a sampled texel buffer (`samplerBuffer` and its kin), or `None`.
    fn texel_binding(&self, id: u32, pointee: u32) -> Result<Option<BindingLayout>, String> {
        let Some(Type::SampledImage(image)) = self.types.get(&pointee) else {
            return Ok(None);
        };
        let Some(&Type::Image {
            dim: DIM_BUFFER,
            sampled: 1,
        }) = self.types.get(image)
        else {
            return Ok(None);
        };
        let (set, binding) = self.set_and_binding(id, "texel buffer")?;
        Ok(Some(BindingLayout {
            set,
            binding,
            kind: DescriptorKind::UniformTexels,
            block: StructLayout {
                name: self.name(id),
                members: Vec::new(),
            },
        }))
    }

    /// The specialization constants, by id.
    fn spec_constants(&self) -> Vec<SpecConstant> {
        let mut spec_constants: Vec<SpecConstant> = self
            .spec_defaults
            .iter()
            .filter_map(|&(id, default)| {
                self.decoration_value(id, decoration::SPEC_ID)
                    .map(|spec| SpecConstant {
                        id: spec,
                        name: self.name(id),
                        default,
                    })
            })
            .collect();
        spec_constants.sort_by_key(|s| s.id);
        spec_constants
    }

    /// The workgroup size: a WorkgroupSize built-in overrides the execution mode; its
    /// constituents may be specialization constants (what `local_size_x_id` compiles to).
    fn workgroup_size(&self) -> Result<WorkgroupSize, String> {
        let builtin = self.composites.keys().copied().find(|&id| {
            self.decorated(id, decoration::BUILT_IN) == Some(&[BUILT_IN_WORKGROUP_SIZE])
        });
        let from_ids = |ids: &[u32]| -> Option<WorkgroupSize> {
            let mut size = WorkgroupSize {
                default: [1; 3],
                spec_ids: [None; 3],
            };
            for (i, &c) in ids.iter().take(3).enumerate() {
                size.default[i] = *self.constants.get(&c)?;
                size.spec_ids[i] = self.decoration_value(c, decoration::SPEC_ID);
            }
            Some(size)
        };
        match (builtin, self.local_size_ids, self.local_size) {
            (Some(id), _, _) => from_ids(&self.composites[&id]),
            (None, Some(ids), _) => from_ids(&ids),
            (None, None, Some(size)) => Some(WorkgroupSize {
                default: size,
                spec_ids: [None; 3],
            }),
            (None, None, None) => None,
        }
        .ok_or_else(|| "no workgroup size (LocalSize or WorkgroupSize) in the module".into())
    }

    /// Every named struct type, by name.
    fn structs(&self) -> Vec<StructLayout> {
        let mut structs: Vec<StructLayout> = self
            .types
            .iter()
            .filter(|(_, t)| matches!(t, Type::Struct(_)))
            .filter_map(|(&id, _)| self.struct_layout(id))
            .filter(|s| !s.name.is_empty())
            .collect();
        structs.sort_by(|a, b| a.name.cmp(&b.name));
        // A struct used with two layouts (std140 and std430) appears twice under one name;
        // keep the one laid out explicitly.
        structs.dedup_by(|b, a| {
            if a.name == b.name {
                if a.members.iter().any(|m| m.offset.is_none()) {
                    std::mem::swap(a, b);
                }
                true
            } else {
                false
            }
        });
        structs
    }
}

/// One member of a host struct that a kernel shares: its name (as the GLSL member is
/// named), byte offset and size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HostMember {
    pub name: &'static str,
    pub offset: u32,
    pub size: u32,
}

/// A host struct that mirrors a GLSL struct or block, described well enough to be held
/// against the compiled layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HostStruct {
    /// The GLSL struct or block type name.
    pub glsl_name: &'static str,
    pub members: &'static [HostMember],
    /// `size_of` the host struct: the array stride where the GLSL side is an array element.
    pub size: u32,
}

impl HostStruct {
    /// Every difference between this host struct and the compiled `reflected` one: member
    /// names, order, offsets and sizes. Empty when they agree.
    pub fn differences(&self, reflected: &StructLayout) -> Vec<String> {
        let mut out = Vec::new();
        let name = self.glsl_name;
        // Padding the host spells out (std430 and std140 pad implicitly) is not a member.
        let members: Vec<&HostMember> = self
            .members
            .iter()
            .filter(|m| !m.name.starts_with(HOST_PADDING_PREFIX))
            .collect();
        let n = members.len().max(reflected.members.len());
        for i in 0..n {
            match (members.get(i).copied(), reflected.members.get(i)) {
                (Some(h), Some(r)) => {
                    if h.name != r.name {
                        out.push(format!(
                            "{name} member {i}: `{}` on the host, `{}` in the kernel",
                            h.name, r.name
                        ));
                    }
                    if Some(h.offset) != r.offset {
                        out.push(format!(
                            "{name}.{}: offset {} on the host, {:?} in the kernel",
                            h.name, h.offset, r.offset
                        ));
                    }
                    if Some(h.size) != r.layout.size() {
                        out.push(format!(
                            "{name}.{}: {} bytes on the host, {:?} in the kernel",
                            h.name,
                            h.size,
                            r.layout.size()
                        ));
                    }
                }
                (Some(h), None) => out.push(format!(
                    "{name}.{}: on the host only (the kernel's struct has {} members)",
                    h.name,
                    reflected.members.len()
                )),
                (None, Some(r)) => out.push(format!(
                    "{name}.{}: in the kernel only (the host struct has {} members)",
                    r.name,
                    members.len()
                )),
                (None, None) => {}
            }
        }
        out
    }
}

/// Host struct members named with this prefix are padding that the kernels' layout rules
/// add implicitly (a `dvec3` aligned to 32 bytes, a struct's size rounded up to its
/// alignment): `differences` does not look for them in the kernel.
pub const HOST_PADDING_PREFIX: &str = "_pad";

/// A `#[repr(C)]` host type that a kernel reads or writes.
pub trait ShaderStruct: Sized {
    const LAYOUT: HostStruct;
}
