#include "facefit/io/gltf.h"

#include <glog/logging.h>
#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <sstream>
#include <utility>

#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"

namespace facefit {
namespace {

constexpr int kArrayBuffer = 34962;
constexpr int kElementArrayBuffer = 34963;
constexpr char kTemplateVertex[] = "_TEMPLATE_VERTEX";

// Appends `bytes` bytes at `data` to the buffer as a new buffer view; returns its index.
int AddView(tinygltf::Model* model, const void* data, size_t bytes, int target) {
  tinygltf::Buffer& buffer = model->buffers[0];
  const size_t offset = buffer.data.size();
  buffer.data.resize(offset + bytes);
  std::memcpy(buffer.data.data() + offset, data, bytes);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = offset;
  view.byteLength = bytes;
  view.target = target;
  model->bufferViews.push_back(view);
  return static_cast<int>(model->bufferViews.size()) - 1;
}

// Appends `values` as a float accessor of `components` per element (with min/max when asked);
// returns the accessor's index.
int AddAccessor(tinygltf::Model* model, const std::vector<float>& values, int type,
                int components, int target, bool with_bounds) {
  tinygltf::Accessor accessor;
  accessor.bufferView = AddView(model, values.data(), values.size() * sizeof(float), target);
  accessor.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  accessor.count = values.size() / components;
  accessor.type = type;
  if (with_bounds) {
    accessor.minValues.assign(components, std::numeric_limits<double>::infinity());
    accessor.maxValues.assign(components, -std::numeric_limits<double>::infinity());
    for (size_t i = 0; i < values.size(); ++i) {
      const int c = static_cast<int>(i % components);
      accessor.minValues[c] = std::min<double>(accessor.minValues[c], values[i]);
      accessor.maxValues[c] = std::max<double>(accessor.maxValues[c], values[i]);
    }
  }
  model->accessors.push_back(accessor);
  return static_cast<int>(model->accessors.size()) - 1;
}

int AddIndices(tinygltf::Model* model, const std::vector<uint32_t>& indices) {
  tinygltf::Accessor accessor;
  accessor.bufferView =
      AddView(model, indices.data(), indices.size() * sizeof(uint32_t), kElementArrayBuffer);
  accessor.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  accessor.count = indices.size();
  accessor.type = TINYGLTF_TYPE_SCALAR;
  model->accessors.push_back(accessor);
  return static_cast<int>(model->accessors.size()) - 1;
}

// Reads accessor `index` as floats (any float accessor, tightly packed or strided).
std::vector<float> FloatData(const tinygltf::Model& model, int index, int components,
                             const std::string& path, const std::string& what) {
  if (index < 0 || index >= static_cast<int>(model.accessors.size())) {
    ThrowExpected(path, "an accessor for " + what, "none");
  }
  const tinygltf::Accessor& accessor = model.accessors[index];
  if (accessor.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT ||
      tinygltf::GetNumComponentsInType(accessor.type) != components || accessor.bufferView < 0) {
    ThrowExpected(path, what + " as float x" + std::to_string(components), "another layout");
  }
  if (accessor.bufferView >= static_cast<int>(model.bufferViews.size()) ||
      model.bufferViews[accessor.bufferView].buffer < 0 ||
      model.bufferViews[accessor.bufferView].buffer >= static_cast<int>(model.buffers.size())) {
    ThrowExpected(path, what + " in an existing buffer view", "an index past the end");
  }
  const tinygltf::BufferView& view = model.bufferViews[accessor.bufferView];
  const std::vector<unsigned char>& data = model.buffers[view.buffer].data;
  const size_t stride = view.byteStride > 0 ? view.byteStride : components * sizeof(float);
  const size_t begin = view.byteOffset + accessor.byteOffset;
  if (accessor.count > 0 && begin + (accessor.count - 1) * stride + components * sizeof(float) >
                                std::min<size_t>(data.size(), view.byteOffset + view.byteLength)) {
    ThrowExpected(path, what + " inside its buffer view", "an accessor past its end");
  }
  std::vector<float> values(accessor.count * components);
  for (size_t i = 0; i < accessor.count; ++i) {
    std::memcpy(&values[i * components], data.data() + begin + i * stride, components * sizeof(float));
  }
  return values;
}

}  // namespace

void WriteRigGlb(const std::string& path, const MorphRig& rig) {
  const Mesh& base = rig.base;
  CHECK_EQ(rig.targets.size(), rig.target_names.size());
  for (const Points& target : rig.targets) CHECK_EQ(target.rows(), base.positions.rows());
  CHECK_GT(rig.metres_per_unit, 0.0);

  // One glTF vertex per (vertex, uv) corner pair; without per-corner UVs, per vertex.
  std::vector<int> vertex_of;  // glTF vertex -> template vertex.
  std::vector<int> uv_of;      // glTF vertex -> row of base.uvs (or -1).
  std::vector<uint32_t> indices;
  indices.reserve(3 * base.num_triangles());
  if (base.has_per_corner_uvs()) {
    std::map<std::pair<int, int>, int> corner_vertex;
    for (int f = 0; f < base.num_triangles(); ++f) {
      for (int c = 0; c < 3; ++c) {
        const std::pair<int, int> key(base.triangles(f, c), base.uv_triangles(f, c));
        auto [it, inserted] = corner_vertex.emplace(key, static_cast<int>(vertex_of.size()));
        if (inserted) {
          vertex_of.push_back(key.first);
          uv_of.push_back(key.second);
        }
        indices.push_back(static_cast<uint32_t>(it->second));
      }
    }
    // A vertex no triangle uses still travels, so the rig keeps every template vertex.
    std::vector<char> used(base.num_vertices(), 0);
    for (const int v : vertex_of) used[v] = 1;
    for (int i = 0; i < base.num_vertices(); ++i) {
      if (!used[i]) {
        vertex_of.push_back(i);
        uv_of.push_back(-1);
      }
    }
  } else {
    for (int i = 0; i < base.num_vertices(); ++i) {
      vertex_of.push_back(i);
      uv_of.push_back(base.has_uvs() ? i : -1);
    }
    for (int f = 0; f < base.num_triangles(); ++f) {
      for (int c = 0; c < 3; ++c) indices.push_back(static_cast<uint32_t>(base.triangles(f, c)));
    }
  }
  const size_t n = vertex_of.size();

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "facefit";
  model.buffers.resize(1);
  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  std::vector<float> values(3 * n);
  for (size_t v = 0; v < n; ++v) {
    for (int c = 0; c < 3; ++c) values[3 * v + c] = static_cast<float>(base.positions(vertex_of[v], c));
  }
  primitive.attributes["POSITION"] =
      AddAccessor(&model, values, TINYGLTF_TYPE_VEC3, 3, kArrayBuffer, /*with_bounds=*/true);
  if (base.has_uvs()) {
    std::vector<float> uv(2 * n);
    for (size_t v = 0; v < n; ++v) {
      if (uv_of[v] < 0) continue;
      uv[2 * v] = static_cast<float>(base.uvs(uv_of[v], 0));
      uv[2 * v + 1] = static_cast<float>(1.0 - base.uvs(uv_of[v], 1));
    }
    primitive.attributes["TEXCOORD_0"] =
        AddAccessor(&model, uv, TINYGLTF_TYPE_VEC2, 2, kArrayBuffer, false);
  }
  std::vector<float> template_vertex(n);
  for (size_t v = 0; v < n; ++v) template_vertex[v] = static_cast<float>(vertex_of[v]);
  primitive.attributes[kTemplateVertex] =
      AddAccessor(&model, template_vertex, TINYGLTF_TYPE_SCALAR, 1, kArrayBuffer, false);
  primitive.indices = AddIndices(&model, indices);
  for (const Points& target : rig.targets) {
    std::vector<float> delta(3 * n);
    for (size_t v = 0; v < n; ++v) {
      for (int c = 0; c < 3; ++c) {
        delta[3 * v + c] =
            static_cast<float>(target(vertex_of[v], c) - base.positions(vertex_of[v], c));
      }
    }
    primitive.targets.push_back(
        {{"POSITION", AddAccessor(&model, delta, TINYGLTF_TYPE_VEC3, 3, kArrayBuffer, true)}});
  }
  model.materials.resize(1);
  model.materials[0].name = "skin";
  model.materials[0].doubleSided = true;
  model.materials[0].pbrMetallicRoughness.metallicFactor = 0.0;
  model.materials[0].pbrMetallicRoughness.roughnessFactor = 0.7;
  model.materials[0].pbrMetallicRoughness.baseColorFactor = {0.8, 0.65, 0.55, 1.0};
  if (!rig.texture.empty() && base.has_uvs()) {
    const std::vector<std::uint8_t> png = EncodePng(rig.texture);
    tinygltf::Image image;
    image.mimeType = "image/png";
    image.bufferView = AddView(&model, png.data(), png.size(), /*target=*/0);
    model.images.push_back(image);
    tinygltf::Sampler sampler;
    sampler.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
    sampler.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
    sampler.wrapS = sampler.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
    model.samplers.push_back(sampler);
    tinygltf::Texture texture;
    texture.source = 0;
    texture.sampler = 0;
    model.textures.push_back(texture);
    model.materials[0].pbrMetallicRoughness.baseColorTexture.index = 0;
    model.materials[0].pbrMetallicRoughness.baseColorFactor = {1.0, 1.0, 1.0, 1.0};
  }
  primitive.material = 0;

  tinygltf::Mesh mesh;
  mesh.name = "face";
  mesh.primitives.push_back(primitive);
  mesh.weights.assign(rig.targets.size(), 0.0);
  tinygltf::Value::Array names;
  for (const std::string& name : rig.target_names) names.emplace_back(name);
  tinygltf::Value::Object extras;
  extras["targetNames"] = tinygltf::Value(names);
  mesh.extras = tinygltf::Value(extras);
  model.meshes.push_back(mesh);

  tinygltf::Node node;
  node.name = "face";
  node.mesh = 0;
  node.scale = {rig.metres_per_unit, rig.metres_per_unit, rig.metres_per_unit};
  model.nodes.push_back(node);
  if (rig.animation_fps > 0.0 && !rig.targets.empty()) {
    const size_t frames = rig.targets.size();
    std::vector<float> times(frames), weights(frames * frames, 0.0f);
    for (size_t k = 0; k < frames; ++k) {
      times[k] = static_cast<float>(k / rig.animation_fps);
      weights[k * frames + k] = 1.0f;  // Keyframe k: target k alone.
    }
    tinygltf::AnimationSampler sampler;
    sampler.input = AddAccessor(&model, times, TINYGLTF_TYPE_SCALAR, 1, 0, /*with_bounds=*/true);
    sampler.output = AddAccessor(&model, weights, TINYGLTF_TYPE_SCALAR, 1, 0, false);
    sampler.interpolation = "STEP";
    tinygltf::AnimationChannel channel;
    channel.sampler = 0;
    channel.target_node = 0;
    channel.target_path = "weights";
    tinygltf::Animation animation;
    animation.name = "sequence";
    animation.samplers.push_back(sampler);
    animation.channels.push_back(channel);
    model.animations.push_back(animation);
  }
  tinygltf::Scene scene;
  scene.nodes = {0};
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  std::ostringstream bytes;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, bytes, /*prettyPrint=*/false, /*writeBinary=*/true)) {
    throw InputError(path + ": the glTF writer failed");
  }
  WriteFileAtomically(path, bytes.str(), /*binary=*/true);
}

MorphRig ReadRigGlb(const std::string& path) {
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string error, warning;
  if (!loader.LoadBinaryFromFile(&model, &error, &warning, path)) {
    ThrowExpected(path, "a glTF 2.0 binary", error.empty() ? "a file that does not parse" : error);
  }
  if (model.meshes.size() != 1 || model.meshes[0].primitives.size() != 1) {
    ThrowExpected(path, "one mesh with one primitive", std::to_string(model.meshes.size()) + " meshes");
  }
  const tinygltf::Mesh& mesh = model.meshes[0];
  const tinygltf::Primitive& primitive = mesh.primitives[0];
  if (primitive.mode != TINYGLTF_MODE_TRIANGLES || primitive.indices < 0) {
    ThrowExpected(path, "an indexed triangle primitive", "another primitive");
  }
  auto attribute = [&](const std::map<std::string, int>& attributes, const std::string& name) {
    const auto it = attributes.find(name);
    return it == attributes.end() ? -1 : it->second;
  };
  const std::vector<float> positions =
      FloatData(model, attribute(primitive.attributes, "POSITION"), 3, path, "POSITION");
  const size_t n = positions.size() / 3;
  std::vector<int> vertex_of(n);
  int num_vertices = static_cast<int>(n);
  if (attribute(primitive.attributes, kTemplateVertex) >= 0) {
    const std::vector<float> index =
        FloatData(model, attribute(primitive.attributes, kTemplateVertex), 1, path, kTemplateVertex);
    num_vertices = 0;
    for (size_t v = 0; v < n; ++v) {
      // Range first: casting a NaN or a float past int's range is undefined.
      if (!(index[v] >= 0.0f && index[v] < 16777216.0f) || std::floor(index[v]) != index[v]) {
        ThrowExpected(path, std::string(kTemplateVertex) + " integers in [0, 2^24)",
                      std::to_string(index[v]));
      }
      vertex_of[v] = static_cast<int>(index[v]);
      num_vertices = std::max(num_vertices, vertex_of[v] + 1);
    }
  } else {
    for (size_t v = 0; v < n; ++v) vertex_of[v] = static_cast<int>(v);
  }

  MorphRig rig;
  rig.base.positions = Points::Zero(num_vertices, 3);
  for (size_t v = 0; v < n; ++v) {
    for (int c = 0; c < 3; ++c) rig.base.positions(vertex_of[v], c) = positions[3 * v + c];
  }
  if (primitive.indices >= static_cast<int>(model.accessors.size())) {
    ThrowExpected(path, "an accessor for the indices", "an index past the end");
  }
  const tinygltf::Accessor& index_accessor = model.accessors[primitive.indices];
  if (index_accessor.count % 3 != 0 || index_accessor.bufferView < 0 ||
      index_accessor.bufferView >= static_cast<int>(model.bufferViews.size()) ||
      index_accessor.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT ||
      model.bufferViews[index_accessor.bufferView].buffer < 0 ||
      model.bufferViews[index_accessor.bufferView].buffer >= static_cast<int>(model.buffers.size())) {
    ThrowExpected(path, "unsigned int triangle indices", "another index layout");
  }
  const tinygltf::BufferView& view = model.bufferViews[index_accessor.bufferView];
  const std::vector<unsigned char>& data = model.buffers[view.buffer].data;
  const size_t begin = view.byteOffset + index_accessor.byteOffset;
  if (begin + index_accessor.count * sizeof(uint32_t) > data.size()) {
    ThrowExpected(path, "indices inside their buffer", "an accessor past its end");
  }
  rig.base.triangles.resize(index_accessor.count / 3, 3);
  for (size_t i = 0; i < index_accessor.count; ++i) {
    uint32_t value;
    std::memcpy(&value, data.data() + begin + i * sizeof(uint32_t), sizeof(uint32_t));
    if (value >= n) ThrowExpected(path, "indices below " + std::to_string(n), std::to_string(value));
    rig.base.triangles(i / 3, i % 3) = vertex_of[value];
  }
  if (mesh.extras.Has("targetNames") && mesh.extras.Get("targetNames").IsArray()) {
    const tinygltf::Value& names = mesh.extras.Get("targetNames");
    for (size_t k = 0; k < names.ArrayLen(); ++k) rig.target_names.push_back(names.Get(k).Get<std::string>());
  }
  if (rig.target_names.size() != primitive.targets.size()) {
    ThrowExpected(path, std::to_string(primitive.targets.size()) + " names in extras.targetNames",
                  std::to_string(rig.target_names.size()));
  }
  for (const auto& target : primitive.targets) {
    const std::vector<float> delta =
        FloatData(model, attribute(target, "POSITION"), 3, path, "a morph target's POSITION");
    if (delta.size() != positions.size()) {
      ThrowExpected(path, "morph targets of " + std::to_string(n) + " vertices",
                    std::to_string(delta.size() / 3));
    }
    Points absolute = rig.base.positions;
    for (size_t v = 0; v < n; ++v) {
      for (int c = 0; c < 3; ++c) {
        absolute(vertex_of[v], c) = rig.base.positions(vertex_of[v], c) + delta[3 * v + c];
      }
    }
    rig.targets.push_back(absolute);
  }
  // The base colour texture, as tinygltf decoded it (8-bit RGB or RGBA kept as RGB).
  if (primitive.material >= 0 && primitive.material < static_cast<int>(model.materials.size())) {
    const int t = model.materials[primitive.material].pbrMetallicRoughness.baseColorTexture.index;
    const int source =
        t >= 0 && t < static_cast<int>(model.textures.size()) ? model.textures[t].source : -1;
    if (source >= 0 && source < static_cast<int>(model.images.size())) {
      const tinygltf::Image& image = model.images[source];
      if (image.bits == 8 && image.component >= 3 &&
          image.image.size() == static_cast<size_t>(image.width) * image.height * image.component) {
        rig.texture = Image(image.width, image.height, 3);
        for (size_t p = 0; p < static_cast<size_t>(image.width) * image.height; ++p) {
          std::memcpy(&rig.texture.pixels[3 * p], &image.image[image.component * p], 3);
        }
      }
    }
  }
  if (!model.nodes.empty() && model.nodes[0].scale.size() == 3) {
    rig.metres_per_unit = model.nodes[0].scale[0];
  } else {
    rig.metres_per_unit = 1.0;
  }
  return rig;
}

}  // namespace facefit
