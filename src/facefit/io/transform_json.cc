#include "facefit/io/transform_json.h"

#include <Eigen/LU>
#include <cmath>

#include "facefit/io/file_bytes.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"

namespace facefit {
namespace {

// A short description of `value` for messages. Arrays and objects are never serialised: a hostile
// file can nest them deep enough to overflow the stack of nlohmann's recursive dump().
std::string Describe(const nlohmann::json& value) {
  if (value.is_array()) return "an array of " + std::to_string(value.size()) + " elements";
  if (value.is_object()) return "an object of " + std::to_string(value.size()) + " keys";
  return value.dump().substr(0, 60);
}

double FiniteNumber(const nlohmann::json& value, const std::string& field) {
  if (!value.is_number()) ThrowExpected(field, "a number", Describe(value));
  const double number = value.get<double>();
  if (!std::isfinite(number)) ThrowExpected(field, "a finite number", Describe(value));
  return number;
}

const nlohmann::json& Field(const nlohmann::json& json, const char* key, const std::string& where) {
  if (!json.is_object()) ThrowExpected(where, "a JSON object", Describe(json));
  const auto found = json.find(key);
  if (found == json.end()) ThrowExpected(where + ": " + key, std::string("a '") + key + "' key", "none");
  return *found;
}

}  // namespace

Sim3 Sim3FromJson(const nlohmann::json& json, const std::string& where) {
  Sim3 transform;
  const std::string scale_field = where + ": scale";
  transform.scale = FiniteNumber(Field(json, "scale", where), scale_field);
  if (!(transform.scale > 0)) ThrowExpected(scale_field, "a scale > 0", std::to_string(transform.scale));

  const std::string rotation_field = where + ": rotation";
  const nlohmann::json& rotation = Field(json, "rotation", where);
  if (!rotation.is_array() || rotation.size() != 3) {
    ThrowExpected(rotation_field, "3 rows of 3 numbers (row-major)", Describe(rotation));
  }
  for (int r = 0; r < 3; ++r) {
    if (!rotation[r].is_array() || rotation[r].size() != 3) {
      ThrowExpected(rotation_field + "[" + std::to_string(r) + "]", "a row of 3 numbers",
                    Describe(rotation[r]));
    }
    for (int c = 0; c < 3; ++c) {
      transform.rotation(r, c) = FiniteNumber(
          rotation[r][c], rotation_field + "[" + std::to_string(r) + "][" + std::to_string(c) + "]");
    }
  }
  const double orthogonality =
      (transform.rotation.transpose() * transform.rotation - Eigen::Matrix3d::Identity())
          .cwiseAbs()
          .maxCoeff();
  const double determinant = transform.rotation.determinant();
  if (orthogonality > kRotationJsonTolerance || std::abs(determinant - 1.0) > kRotationJsonTolerance) {
    ThrowExpected(rotation_field, "a proper rotation (orthonormal, det +1)",
                  "max |R^T R - I| " + std::to_string(orthogonality) + ", det " +
                      std::to_string(determinant));
  }

  const std::string translation_field = where + ": translation";
  const nlohmann::json& translation = Field(json, "translation", where);
  if (!translation.is_array() || translation.size() != 3) {
    ThrowExpected(translation_field, "3 numbers", Describe(translation));
  }
  for (int k = 0; k < 3; ++k) {
    transform.translation(k) =
        FiniteNumber(translation[k], translation_field + "[" + std::to_string(k) + "]");
  }
  return transform;
}

nlohmann::json Sim3ToJson(const Sim3& transform) {
  nlohmann::json json;
  json["scale"] = transform.scale;
  json["rotation"] = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) {
    json["rotation"].push_back({transform.rotation(r, 0), transform.rotation(r, 1),
                                transform.rotation(r, 2)});
  }
  json["translation"] = {transform.translation(0), transform.translation(1), transform.translation(2)};
  return json;
}

Sim3 ReadSim3Json(const std::string& path) {
  const std::string text = ReadFileBytes(path);
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& error) {
    ThrowExpected(path + ": byte " + std::to_string(error.byte), "valid JSON", error.what());
  } catch (const nlohmann::json::exception& error) {
    // Not a syntax error but still the file's fault, e.g. a number too large for a double.
    ThrowExpected(path, "valid JSON with finite numbers", error.what());
  }
  return Sim3FromJson(json, path);
}

void WriteSim3Json(const std::string& path, const Sim3& transform, const nlohmann::json& extra) {
  nlohmann::json json = extra.is_object() ? extra : nlohmann::json::object();
  json.update(Sim3ToJson(transform));
  // nlohmann prints doubles with enough digits to round-trip.
  WriteFileAtomically(path, json.dump(2) + "\n");
}

}  // namespace facefit
