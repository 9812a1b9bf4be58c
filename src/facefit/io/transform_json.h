#pragma once
// Similarity transforms as JSON: {"scale": s, "rotation": [[r00, r01, r02], [r10, ...], [...]],
// "translation": [tx, ty, tz]} (rotation row-major), meaning p_b = s * R * p_a + t for the
// transform b_from_a the file is named for (e.g. scan_from_template). Other keys are allowed and
// ignored by the reader. Translation is in the units of frame b.

#include <nlohmann/json.hpp>
#include <string>

#include "facefit/geometry/sim3.h"

namespace facefit {

// Tolerance on |R^T R - I| (max entry) and |det R - 1| when validating a rotation read from
// text: 1e-6 admits a matrix printed with 7 significant digits, and refuses a scaled or sheared
// one.
constexpr double kRotationJsonTolerance = 1e-6;

// Parses the keys above from `json`; `where` (a file name) prefixes messages. Throws InputError
// naming the field ("X.json: rotation: expected a 3x3 proper rotation, found det -1") for a
// missing key, a wrong shape, a non-finite number, scale <= 0, or a rotation that is not proper.
Sim3 Sim3FromJson(const nlohmann::json& json, const std::string& where);

// {"scale", "rotation", "translation"} with full double precision.
nlohmann::json Sim3ToJson(const Sim3& transform);

// Reads a JSON file with Sim3FromJson; InputError also for unreadable or malformed JSON.
Sim3 ReadSim3Json(const std::string& path);

// Writes Sim3ToJson(transform) merged into `extra` (its other keys kept), atomically.
void WriteSim3Json(const std::string& path, const Sim3& transform,
                   const nlohmann::json& extra = nlohmann::json::object());

}  // namespace facefit
