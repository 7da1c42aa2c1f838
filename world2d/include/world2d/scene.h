// A scene: the static floor plan the robot and the human move in.
// World frame: metres, x right, y up, yaw counter-clockwise from +x.
// This is the data every other module reads (raycast extrudes it, runner and
// experiments draw it); the file format and its parser live in world2d.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace world2d {

struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;  // radians, counter-clockwise from +x
};

// A simple polygon, vertices counter-clockwise, not repeating the first.
using Polygon = std::vector<Vec2>;

// A solid extruded prism: a wall piece or a piece of furniture.
// Invariant after loading: `footprint` is convex, counter-clockwise, has 3 to
// 8 vertices (what one Box2D polygon takes), and height_m > 0.
struct Block {
  std::string name;  // "wall", or the furniture's name ("couch", "desk")
  Polygon footprint;
  double height_m = 0.0;
};

// A named region used to sample start and goal in the same room.
struct Room {
  std::string name;
  Polygon area;  // simple polygon, may be non-convex
};

// A gap cut into a wall; kept so that scenarios and drawings can name it.
struct Door {
  std::string name;
  Vec2 center;
  double width_m = 0.0;
};

struct Scene {
  std::string name;         // e.g. "living_room"
  std::string source_path;  // the file it was read from, for messages
  std::vector<Block> walls;      // outer and inner walls, door gaps already cut
  std::vector<Block> furniture;  // obstacles with names and heights
  std::vector<Room> rooms;
  // The inner face of the outer walls (counter-clockwise): everything the
  // robot and the human can reach lies inside it.
  Polygon outline;
  std::vector<Door> doors;
  double wall_height_m = 2.5;     // every wall Block has this height
  double ceiling_height_m = 2.5;  // the camera module closes the room here
  double wall_thickness_m = 0.12;
};

// A scene file that is malformed. what() reads "FILE:LINE: KEY: problem".
class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace world2d
