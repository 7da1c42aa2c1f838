#pragma once

#include <string>

#include "world2d/world2d.h"

namespace world2d::test {

inline std::string scenes_dir() { return std::string(PERNAV_SOURCE_DIR) + "/experiments/scenes"; }
inline Scene scene(const std::string& name) { return load_scene_by_name(scenes_dir(), name); }

}  // namespace world2d::test
