// A seeded scene generator (issue 37, item 2): from a spec (TOML, format in
// world2d/README.md) it makes scene files in the format of experiments/scenes:
// one to three rooms in a row with doors between them, furniture from a
// catalogue of real sizes, placed without overlap and never in front of a
// door. Every scene is written to a temporary name, loaded back with
// load_scene and checked (check_scene) before it is renamed; a scene that
// fails is drawn again. Deterministic: scene k of seed S depends only on
// (spec contents, S, k).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "world2d/scene.h"

namespace world2d {

// A spec that is malformed or cannot be satisfied. what() reads
// "FILE:LINE: KEY: problem".
class SceneSpecError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One kind of furniture: footprint ranges (width along the wall it stands
// against, depth away from it) and height range, metres.
struct FurnitureKind {
  const char* name;
  double width_lo, width_hi;
  double depth_lo, depth_hi;
  double height_lo, height_hi;
  bool against_wall;  // back to a wall (couch, bed, desk, shelves, plant)
  bool round;         // an octagon of diameter `width` (plants)
  bool any_yaw;       // free-standing at any angle (armchair, chair)
};
// couch, armchair, table, coffee_table, chair, desk, bed, shelves, plant.
const std::vector<FurnitureKind>& furniture_catalogue();

struct SceneSpec {
  std::string file;  // for messages
  std::string name;  // scenes are named NAME_sSEED_KK
  int rooms_lo = 1, rooms_hi = 3;
  double room_width_lo = 3.5, room_width_hi = 6.0;  // along the row of rooms
  double room_depth_lo = 4.0, room_depth_hi = 5.5;  // shared by every room
  double wall_height_m = 2.5;
  double ceiling_height_m = 2.6;
  double wall_thickness_m = 0.12;
  double door_width_m = 0.9;
  int start_goal_pairs = 10;  // per room, checked by check_scene
  int max_tries = 40;         // drawings per scene before the spec is refused
  struct Item {
    std::string kind;
    int count_lo = 1, count_hi = 1;
    int line = 0;  // of its [[furniture]] table
  };
  std::vector<Item> furniture;
};

// Reads and checks a spec; throws SceneSpecError "FILE:LINE: KEY: problem"
// for bad keys or values and for furniture that cannot fit.
SceneSpec load_scene_spec(const std::string& path);

struct SceneCheckOptions {
  int start_goal_pairs = 10;       // per room
  double min_pair_distance_m = 2.0;
  double max_pair_distance_m = 6.0;  // the episode's d_G < 6 m
};

// The checks a generated scene must pass, with world2d's own grids and A*:
// every door open and every room reachable from the first on the grid the
// episode samples on (robot radius + kSampleMargin_m); in every room at least
// `start_goal_pairs` start/goal pairs min..max_pair_distance_m apart that A*
// connects for the robot and for the human (mode 1's path, goal to start, on
// the human's grid). Returns the problems; empty when the scene passes.
std::vector<std::string> check_scene(const Scene& scene, const SceneCheckOptions& options = {});

struct GeneratedScene {
  std::string name;
  std::string path;
  int tries = 0;         // drawings until one passed
  double seconds = 0.0;  // wall time of this scene
};

// Writes `count` scenes (k = 0..count-1) into out_dir (created if missing).
// Throws SceneSpecError when a scene cannot be made in spec.max_tries
// drawings, naming the spec line of the furniture that failed most.
std::vector<GeneratedScene> generate_scenes(const SceneSpec& spec, uint64_t seed, int count,
                                            const std::string& out_dir);

// Drawing `try_index` of scene k of seed S as the text of a scene file, or an
// empty text when a piece found no place (why_not says which, failed_item
// its index in spec.furniture). Not checked: generate_scenes does that.
std::string generate_scene_text(const SceneSpec& spec, uint64_t seed, int k, int try_index,
                                std::string* why_not = nullptr, int* failed_item = nullptr);

}  // namespace world2d
