// Personas (issue 33): a name, a description and a demonstration set over the
// nine scenarios of experiments/demonstrations/index.toml. A preference spec
// (experiments/persona-specs/NAME.toml) asks, per scenario, on which side the
// robot passes the person (and a named obstacle) and how far from the person
// it keeps; the generator re-plans the robot's path in each of the paper's
// situations (start, goal, human and scene kept exactly: the situation the
// evaluation episodes of a scenario use), drives it, checks it like any
// demonstration and verifies the request with metrics::passing_of_person /
// passing_of_point. The robot's start delay is what the robot does, not part
// of the situation: a spec may set it or let the planner choose it.
// Units: metres, seconds.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "demos/demos.h"
#include "metrics/passing.h"
#include "metrics/social.h"
#include "world2d/world2d.h"

namespace personas {

// A bad spec ("FILE:LINE: KEY: problem") or a refused request
// ("FILE:LINE: scenario NAME: demonstration K: why").
class PersonaError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The side of the robot the person (or obstacle) is on while the robot passes.
enum class Side { left, right, any };
const char* to_string(Side s);

// Clearances outside this range are refused: below it the discs (0.18 m +
// 0.25 m) nearly touch; above it no room of the scenes holds the detour.
inline constexpr double kMinClearance_m = 0.5;
inline constexpr double kMaxClearance_m = 3.0;
// start_delay_s: what demonstrations accept, and the values "any" tries.
inline constexpr double kMaxStartDelay_s = 10.0;
inline constexpr double kStartDelayStep_s = 0.25;
inline constexpr double kMaxSearchedStartDelay_s = 6.0;

struct ScenarioRequest {
  std::string scenario;
  int line = 0;                      // of the [[scenario]] entry in the spec
  Side person_side = Side::any;
  std::string obstacle;              // a furniture name of the scene; empty: none
  Side obstacle_side = Side::any;    // set iff obstacle is
  std::optional<double> clearance_m;       // min robot-person centre distance
  std::optional<double> cruise_speed_mps;  // else the paper file's
  // The robot's wait before it moves: a fixed value, else the paper file's;
  // with start_delay_any the planner tries the paper's first, then the values
  // of kStartDelayGrid_s nearest to it (ties: the shorter), the first met wins.
  std::optional<double> start_delay_s;
  bool start_delay_any = false;
  std::string title, description;          // of the index entry; else generated
};

// The start delays a request tries, in order, in the situation of a paper
// file whose delay is paper_delay_s (one value unless start_delay_any).
std::vector<double> start_delays_to_try(const ScenarioRequest& request, double paper_delay_s);

struct PersonaSpec {
  std::string source_path;
  std::string name, description;
  std::vector<ScenarioRequest> scenarios;  // the ones not inherited
};

// Reads and checks a spec against the paper's index (scenario names) and the
// scenes (obstacle names); throws PersonaError "FILE:LINE: KEY: problem".
PersonaSpec load_persona_spec(const std::string& path, const std::string& paper_index, const std::string& scenes_dir);
PersonaSpec parse_persona_spec(const std::string& text, const std::string& source_name,
                               const std::string& paper_index, const std::string& scenes_dir);

// Settings of the planner (the search and what it may vary).
struct PlanSettings {
  uint64_t seed = 1;                 // jitter of the via points and tie breaking
  double jitter_m = 0.02;            // of each via point, uniform per axis
  double inflation_margin_m = 0.07;  // beyond the robot radius, for the search
  double hard_margin_m = 0.03;       // beyond the robot radius, for the smoothed path
  double resolution_m = 0.05;
  int timing_iterations = 5;         // re-placing the via as the timing changes
  double control_spacing_m = 0.45;   // of the spline's control points
};

struct PlannedDemonstration {
  demos::Demonstration demo;  // parsed back from `toml`
  demos::DrivenDemonstration driven;
  metrics::Passing person;
  std::optional<metrics::Passing> obstacle;
  std::string toml;  // the file's bytes
};

// The file text of a demonstration in today's format (demos/README.md): robot
// path, cruise, delay, human; `header` lines become comments. Numbers in the
// shortest form that reads back to the same double.
std::string demonstration_toml(const std::vector<std::string>& header, const std::string& scene,
                               const std::string& scenario, const std::string& description,
                               const std::vector<world2d::Vec2>& path, double cruise_speed_mps,
                               const demos::Demonstration& situation);

// One demonstration for `request` in the situation of `paper` (its start,
// goal and human are kept exactly; the start delay is the request's). Throws PersonaError
// "scenario NAME: why" when no candidate path is accepted and shows the request.
PlannedDemonstration plan_demonstration(const demos::Demonstration& paper, const world2d::Scene& scene,
                                        const ScenarioRequest& request, const std::string& description,
                                        const std::vector<std::string>& header, const PlanSettings& settings,
                                        uint64_t stream = 0);

// The episode record of a driven demonstration, as metrics reads it: one
// robot sample per step from the start state (plus the final state), the
// human at the same instants, the outcome.
metrics::EpisodeRecord record_of(const demos::DrivenDemonstration& d);
// The centre (vertex mean) of a piece of furniture; throws PersonaError if absent.
world2d::Vec2 furniture_centre(const world2d::Scene& scene, const std::string& name);

struct GeneratedFile {
  std::string scenario;
  std::string path;
  PlannedDemonstration planned;
};

// Plans every requested scenario's demonstrations, then writes them and
// OUT/index.toml (inherited scenarios name the paper's files by a relative
// path). Nothing is written unless every request is met.
std::vector<GeneratedFile> generate_persona(const PersonaSpec& spec, const std::string& paper_index,
                                            const std::string& scenes_dir, const std::string& out_dir,
                                            const PlanSettings& settings);

}  // namespace personas
