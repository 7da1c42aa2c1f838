// Scenes built in code for the raycast tests and benchmark: known geometry
// whose depth can be computed by hand.
#pragma once

#include <string>

#include "world2d/scene.h"

namespace raycast_test {

// An axis-aligned box footprint, counter-clockwise.
inline world2d::Block box(std::string name, double x0, double y0, double x1, double y1,
                          double height_m) {
  return {std::move(name), {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}, height_m};
}

// A living room of about 7 x 5 m with a door into a hall, a couch, an
// armchair, a dining table, a cupboard and a low coffee table (the paper's
// iGibson living room in spirit). Walls 2.5 m, 0.1 m thick.
inline world2d::Scene living_room() {
  world2d::Scene s;
  s.name = "living_room_in_code";
  s.source_path = "world2d/testing/include/world2d/testing/scenes.h";
  const double t = 0.1, h = 2.5;
  s.walls.push_back(box("wall", -t, -t, 7.0 + t, 0.0, h));         // south
  s.walls.push_back(box("wall", -t, 5.0, 7.0 + t, 5.0 + t, h));    // north
  s.walls.push_back(box("wall", -t, 0.0, 0.0, 5.0, h));            // west
  s.walls.push_back(box("wall", 7.0, 0.0, 7.0 + t, 2.0, h));       // east, below the door
  s.walls.push_back(box("wall", 7.0, 3.0, 7.0 + t, 5.0, h));       // east, above the door
  s.walls.push_back(box("wall", 4.5, 0.0, 4.6, 1.8, h));           // a partition
  s.furniture.push_back(box("couch", 0.3, 3.9, 2.5, 4.8, 0.85));
  s.furniture.push_back({"armchair", {{3.0, 4.0}, {3.8, 3.8}, {4.0, 4.6}, {3.2, 4.8}}, 0.9});
  s.furniture.push_back(box("coffee_table", 0.9, 2.6, 1.9, 3.2, 0.45));
  s.furniture.push_back(box("dining_table", 5.2, 3.2, 6.6, 4.2, 0.75));
  s.furniture.push_back(box("cupboard", 6.4, 0.2, 6.9, 1.6, 1.9));
  s.furniture.push_back({"plant", {{2.9, 0.3}, {3.2, 0.2}, {3.4, 0.45}, {3.2, 0.7}, {2.9, 0.6}}, 1.2});
  s.rooms.push_back({"living_room", {{0.0, 0.0}, {7.0, 0.0}, {7.0, 5.0}, {0.0, 5.0}}});
  s.outline = s.rooms.back().area;
  s.ceiling_height_m = 2.5;
  return s;
}

}  // namespace raycast_test
