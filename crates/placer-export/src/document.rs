//! The glTF document being built (`gltf::json`) and its one binary buffer,
//! put in a GLB container at the end. Each accessor has its own buffer view,
//! every view starts 4-byte aligned, positions carry the exact `f32` bounds
//! the validator checks, and a material is made only when a mesh uses it.

use std::collections::BTreeMap;

use gltf::binary::{Glb, Header};
use gltf::json::{self, Index, validation::Checked::Valid, validation::USize64};

use crate::ExportError;
use crate::mesh::MeshData;

pub struct Document {
    root: json::Root,
    bin: Vec<u8>,
    materials: BTreeMap<String, Index<json::Material>>,
}

/// glTF's buffer of a GLB file is addressed with 32-bit lengths.
const MAX_GLB_BYTES: usize = u32::MAX as usize;

impl Document {
    pub fn new() -> Document {
        let root = json::Root {
            asset: json::Asset {
                generator: Some(format!("placer export {}", env!("CARGO_PKG_VERSION"))),
                ..json::Asset::default()
            },
            ..json::Root::default()
        };
        Document {
            root,
            bin: Vec::new(),
            materials: BTreeMap::new(),
        }
    }

    fn view(&mut self, bytes: &[u8], target: json::buffer::Target) -> Index<json::buffer::View> {
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.root.push(json::buffer::View {
            buffer: Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: Some(Valid(target)),
            extensions: None,
            extras: None,
        })
    }

    fn accessor(
        &mut self,
        bytes: &[u8],
        count: usize,
        component: json::accessor::ComponentType,
        type_: json::accessor::Type,
        bounds: Option<([f32; 3], [f32; 3])>,
    ) -> Index<json::Accessor> {
        use json::buffer::Target;
        let target = match type_ {
            json::accessor::Type::Scalar => Target::ElementArrayBuffer,
            _ => Target::ArrayBuffer,
        };
        let view = self.view(bytes, target);
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: None,
            type_: Valid(type_),
            min: bounds.map(|(lo, _)| json::Value::from(lo.to_vec())),
            max: bounds.map(|(_, hi)| json::Value::from(hi.to_vec())),
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    /// The material `name` of colour `rgb` (sRGB bytes), made on first use.
    pub fn material(&mut self, name: &str, rgb: [u8; 3]) -> Index<json::Material> {
        if let Some(&m) = self.materials.get(name) {
            return m;
        }
        // glTF's base colour factor is linear; the table's colours are sRGB.
        let linear = |c: u8| {
            let c = f64::from(c) / 255.0;
            (if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }) as f32
        };
        let [r, g, b] = rgb.map(linear);
        let mut material = json::Material {
            name: Some(name.to_string()),
            ..json::Material::default()
        };
        let pbr = &mut material.pbr_metallic_roughness;
        pbr.base_color_factor = json::material::PbrBaseColorFactor([r, g, b, 1.0]);
        pbr.metallic_factor = json::material::StrengthFactor(0.0);
        pbr.roughness_factor = json::material::StrengthFactor(0.9);
        let index = self.root.push(material);
        self.materials.insert(name.to_string(), index);
        index
    }

    /// A mesh of one triangle primitive.
    pub fn mesh(
        &mut self,
        name: &str,
        data: &MeshData,
        material: Index<json::Material>,
    ) -> Index<json::Mesh> {
        use json::accessor::{ComponentType, Type};
        let floats = |v: &[[f32; 3]]| -> Vec<u8> {
            v.iter().flatten().flat_map(|f| f.to_le_bytes()).collect()
        };
        let n = data.positions.len();
        let positions = self.accessor(
            &floats(&data.positions),
            n,
            ComponentType::F32,
            Type::Vec3,
            Some(data.bounds()),
        );
        let normals = self.accessor(
            &floats(&data.normals),
            n,
            ComponentType::F32,
            Type::Vec3,
            None,
        );
        let index_bytes: Vec<u8> = data.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let indices = self.accessor(
            &index_bytes,
            data.indices.len(),
            ComponentType::U32,
            Type::Scalar,
            None,
        );
        let attributes = BTreeMap::from([
            (Valid(json::mesh::Semantic::Positions), positions),
            (Valid(json::mesh::Semantic::Normals), normals),
        ]);
        self.root.push(json::Mesh {
            extensions: None,
            extras: None,
            name: Some(name.to_string()),
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: None,
                indices: Some(indices),
                material: Some(material),
                mode: Valid(json::mesh::Mode::Triangles),
                targets: None,
            }],
            weights: None,
        })
    }

    pub fn node(&mut self, node: json::Node) -> Index<json::Node> {
        self.root.push(node)
    }

    /// The GLB file: one scene of the `top` nodes, the buffer as its BIN
    /// chunk.
    pub fn finish(
        mut self,
        scene_name: &str,
        top: Vec<Index<json::Node>>,
    ) -> Result<Vec<u8>, ExportError> {
        if !self.bin.is_empty() {
            self.root.push(json::Buffer {
                byte_length: USize64::from(self.bin.len()),
                name: None,
                uri: None,
                extensions: None,
                extras: None,
            });
        }
        let scene = self.root.push(json::Scene {
            extensions: None,
            extras: None,
            name: Some(scene_name.to_string()),
            nodes: top,
        });
        self.root.scene = Some(scene);
        let text =
            json::serialize::to_vec(&self.root).map_err(|e| ExportError::Gltf(e.to_string()))?;
        let total = 12 + 8 + text.len().next_multiple_of(4) + 8 + self.bin.len();
        if total > MAX_GLB_BYTES {
            return Err(ExportError::TooLarge(total));
        }
        let bin = (!self.bin.is_empty()).then_some(std::borrow::Cow::Owned(self.bin));
        let glb = Glb {
            header: Header {
                magic: *b"glTF",
                version: 2,
                length: total as u32,
            },
            json: std::borrow::Cow::Owned(text),
            bin,
        };
        glb.to_vec().map_err(|e| ExportError::Gltf(e.to_string()))
    }
}
