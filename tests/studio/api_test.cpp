// The studio's HTTP API against the real server: refused requests (malformed
// JSON, oversized bodies, foreign Host or Origin, path traversal, rejected
// demonstrations, overwriting, training refusals) get their status code and
// write nothing, neither in the experiments folder nor where an escaping path
// would lead;
// saving writes a file the demonstrations loader reads and lists it in the
// index; re-saving unchanged keeps the bytes; the depth preview is the
// camera's frame; SIGTERM and SIGINT stop the server cleanly.
#include <gtest/gtest.h>
#include <httplib.h>

#include <nlohmann/json.hpp>

#include "common/hash.h"
#include "demos/demos.h"
#include "raycast/raycast.h"
#include "studio_process.h"
#include "world2d/world2d.h"

namespace {

using nlohmann::json;
using studio_test::fs::path;
using studio_test::changes;
using studio_test::snapshot;
namespace fs = studio_test::fs;

class StudioApi : public ::testing::Test {
 protected:
  void SetUp() override {
    experiments_ = studio_test::copy_experiments(::testing::UnitTest::GetInstance()->current_test_info()->name());
    root_ = studio_test::root_of(experiments_);
    start_server("/nonexistent/runner");
    before_ = snapshot(root_);
  }
  void TearDown() override {
    client_.reset();
    server_.reset();
    fs::remove_all(root_);
  }
  // A server whose "train on it" starts `runner`; snapshots are the caller's.
  void start_server(const path& runner) {
    client_.reset();
    server_.reset();
    server_ = std::make_unique<studio_test::StudioProcess>(experiments_, runner.string());
    client_ = std::make_unique<httplib::Client>("127.0.0.1", server_->port());
    client_->set_read_timeout(30, 0);  // a request that hangs fails the test
  }
  httplib::Result post(const std::string& url, const std::string& body, const httplib::Headers& headers = {}) {
    return client_->Post(url.c_str(), headers, body, "application/json");
  }
  void expect_refused(const httplib::Result& r, int status, const std::string& fragment) {
    // The root holds the experiments folder and every place a "../" could reach from it.
    const studio_test::Snapshot after = snapshot(root_);
    EXPECT_TRUE(after == before_) << "a refused request changed " << root_.string() << ":\n" << changes(before_, after);
    ASSERT_TRUE(r) << "no response";
    EXPECT_EQ(r->status, status) << r->body;
    const json body = json::parse(r->body, nullptr, false);
    ASSERT_TRUE(body.is_object() && body.contains("error") && body.at("error").is_string()) << "no error named: " << r->body;
    const std::string error = body.at("error").get<std::string>();
    EXPECT_TRUE(error.find(fragment) != std::string::npos) << "the error '" << error << "' does not say '" << fragment << "'";
  }
  json demo_json(const std::string& file) {
    auto r = client_->Get(("/api/demonstration?file=" + file).c_str());
    EXPECT_TRUE(r && r->status == 200);
    return json::parse(r->body);
  }

  path experiments_, root_;
  std::unique_ptr<studio_test::StudioProcess> server_;
  std::unique_ptr<httplib::Client> client_;
  studio_test::Snapshot before_;
};

// A valid save request: a copy of armchair_encounter_1 (walking human) as a new file.
json save_request(json demo, const std::string& file) {
  return {{"demo", std::move(demo)}, {"file", file}};
}

TEST_F(StudioApi, MalformedJsonIsRefusedWith400) {
  expect_refused(post("/api/save", "{\"file\": \"x\", \"demo\": {"), 400, "malformed JSON");
  expect_refused(post("/api/check", "[1, 2]"), 400, "JSON object");
  expect_refused(post("/api/save", R"({"file": "new_one", "demo": {"scene": "living_room"}})"), 400, "scenario");
  json d = demo_json("couch_static_1").at("demo");
  d["robot"]["path"] = "not a list";
  expect_refused(post("/api/save", save_request(d, "new_one").dump()), 400, "robot.path");
  json typed = save_request(demo_json("couch_static_1").at("demo"), "couch_static_1");
  typed["demo"]["robot"]["cruise_speed_mps"] = 0.4;
  typed["overwrite"] = "yes";
  expect_refused(post("/api/save", typed.dump()), 400, "bad request");
}

TEST_F(StudioApi, OversizedBodyIsRefusedWith413) {
  json d = demo_json("couch_static_1").at("demo");
  d["description"] = std::string(300 * 1024, 'a');
  expect_refused(post("/api/save", save_request(d, "huge").dump()), 413, "too large");
}

TEST_F(StudioApi, ForeignHostOrOriginIsRefusedWith403) {
  const json request = save_request(demo_json("couch_static_1").at("demo"), "from_elsewhere");
  expect_refused(post("/api/save", request.dump(), {{"Origin", "http://evil.example"}}), 403, "Origin");
  expect_refused(post("/api/save", request.dump(), {{"Origin", "http://127.0.0.1:1"}}), 403, "Origin");
  // DNS rebinding: a foreign name that resolves to 127.0.0.1.
  httplib::Client rebound("127.0.0.1", server_->port());
  rebound.set_default_headers({{"Host", "evil.example:" + std::to_string(server_->port())}});
  expect_refused(rebound.Get("/"), 403, "Host");
  expect_refused(rebound.Post("/api/save", request.dump(), "application/json"), 403, "Host");
  // Its own origin passes.
  auto own = post("/api/check", json{{"demo", request.at("demo")}}.dump(),
                  {{"Origin", "http://127.0.0.1:" + std::to_string(server_->port())}});
  ASSERT_TRUE(own);
  EXPECT_EQ(own->status, 200) << own->body;
}

TEST_F(StudioApi, PathTraversalInNamesIsRefusedWith400) {
  // The traversal targets are folders this test owns: "../../evil" from
  // demonstrations/ or studio-runs/ is ROOT/evil, and the absolute names point
  // into ROOT too; expect_refused snapshots ROOT whole. The runner here starts
  // (and exits), so a train request that got through would write its manifest.
  start_server(studio_test::fake_runner(root_ / "bin" / "runner", "#!/bin/sh\nexit 0\n"));
  before_ = snapshot(root_);
  ASSERT_TRUE(before_.count("experiments/demonstrations/index.toml") == 1 && before_.count("bin/runner") == 1);
  const json d = demo_json("couch_static_1").at("demo");
  const std::string absolute = (root_ / "evil_absolute").string();
  for (const std::string& file : std::vector<std::string>{"../../evil", "../index", absolute, "a/b", "..", "Upper", ".hidden", ""}) {
    SCOPED_TRACE(file);
    expect_refused(post("/api/save", save_request(d, file).dump()), 400, "is not a name");
  }
  json bad_scenario = d;
  bad_scenario["scenario"] = "../../x";
  expect_refused(post("/api/save", save_request(bad_scenario, "fine").dump()), 400, "scenario");
  json bad_scene = d;
  bad_scene["scene"] = "../scenes/living_room";
  expect_refused(post("/api/save", save_request(bad_scene, "fine").dump()), 400, "scene");
  for (const std::string& name : std::vector<std::string>{"../../evil", "../evil", absolute, "..", "a/b"}) {
    SCOPED_TRACE("train " + name);
    expect_refused(post("/api/train", json{{"name", name}, {"scenarios", {"couch_static"}}}.dump()), 400,
                   "name '" + name + "' is not a name");
  }
  expect_refused(post("/api/train", json{{"name", "fine"}, {"scenarios", {"../../couch_static"}}}.dump()), 400,
                 "scenario '../../couch_static' is not a name");
  expect_refused(client_->Get("/api/demonstration?file=../index"), 400, "is not a name");
  expect_refused(client_->Get("/api/scene?name=..%2Fscenes%2Fliving_room"), 400, "is not a name");
  expect_refused(client_->Get("/api/episodes?run=runs/x&job=../../etc"), 400, "is not a name");
  auto r = client_->Get("/../index.toml");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 404);
}

// POST /api/train's refusals: each names its cause and writes nothing, the
// studio-runs folder included (the snapshot lists folders, even empty ones).
TEST_F(StudioApi, TrainRefusesMalformedRequestsWith400) {
  start_server(studio_test::fake_runner(root_ / "bin" / "runner", "#!/bin/sh\nexit 0\n"));
  before_ = snapshot(root_);
  expect_refused(post("/api/train", "{\"name\": \"x\", \"scenarios\": ["), 400, "malformed JSON");
  expect_refused(post("/api/train", R"(["couch_static"])"), 400, "must be a JSON object");
  expect_refused(post("/api/train", R"({"scenarios": ["couch_static"]})"), 400, "name: expected a string");
  expect_refused(post("/api/train", R"({"name": 7, "scenarios": ["couch_static"]})"), 400, "name: expected a string");
  expect_refused(post("/api/train", R"({"name": "Run", "scenarios": ["couch_static"]})"), 400, "name 'Run' is not a name");
  expect_refused(post("/api/train", R"({"name": "run"})"), 400, "scenarios: expected a list of scenario names");
  expect_refused(post("/api/train", R"({"name": "run", "scenarios": []})"), 400, "scenarios: expected a list of scenario names");
  expect_refused(post("/api/train", R"({"name": "run", "scenarios": "couch_static"})"), 400, "scenarios: expected a list");
  expect_refused(post("/api/train", R"({"name": "run", "scenarios": ["couch_static", 3]})"), 400, "scenario: expected a string");
  EXPECT_FALSE(fs::exists(experiments_ / "studio-runs"));
}

TEST_F(StudioApi, TrainRefusesAnUnknownScenarioWith422) {
  start_server(studio_test::fake_runner(root_ / "bin" / "runner", "#!/bin/sh\nexit 0\n"));
  before_ = snapshot(root_);
  expect_refused(post("/api/train", R"({"name": "run", "scenarios": ["couch_static", "no_such_scenario"]})"), 422,
                 "no scenario 'no_such_scenario' in the index");
  EXPECT_FALSE(fs::exists(experiments_ / "studio-runs"));
}

TEST_F(StudioApi, TrainRefusesWithoutAWorkingRunnerWith503) {
  const json request = {{"name", "run"}, {"scenarios", {"couch_static"}}};
  // No runner at the path (the fixture's server).
  expect_refused(post("/api/train", request.dump()), 503, "the runner /nonexistent/runner does not exist");
  // A file that may not be executed.
  const path plain = root_ / "bin" / "plain";
  fs::create_directories(plain.parent_path());
  std::ofstream(plain) << "#!/bin/sh\nexit 0\n";
  fs::permissions(plain, fs::perms::owner_read | fs::perms::owner_write);
  start_server(plain);
  before_ = snapshot(root_);
  expect_refused(post("/api/train", request.dump()), 503, "is not an executable file");
  // Executable, but no program: only starting it tells, after the manifest is
  // written; the refusal takes the folders and the manifest back, and a
  // manifest of an earlier run of that name keeps its bytes.
  start_server(studio_test::fake_runner(root_ / "bin" / "garbage", "not a program\n"));
  before_ = snapshot(root_);
  expect_refused(post("/api/train", request.dump()), 503, "cannot start the runner " + (root_ / "bin" / "garbage").string());
  EXPECT_FALSE(fs::exists(experiments_ / "studio-runs"));
  fs::create_directories(experiments_ / "studio-runs" / "earlier");
  std::ofstream(experiments_ / "studio-runs" / "earlier" / "manifest.toml") << "# an earlier run's manifest\n";
  before_ = snapshot(root_);
  expect_refused(post("/api/train", json{{"name", "earlier"}, {"scenarios", {"couch_static"}}}.dump()), 503, "cannot start the runner");
}

TEST_F(StudioApi, TrainRefusesASecondRunWith409WhileOneRuns) {
  // A runner that runs until it is stopped (exec: the studio's SIGTERM reaches it).
  start_server(studio_test::fake_runner(root_ / "bin" / "runner", "#!/bin/sh\nexec sleep 120\n"));
  auto r = post("/api/train", R"({"name": "first", "scenarios": ["couch_static"]})");
  ASSERT_TRUE(r && r->status == 200) << (r ? r->body : "no response");
  EXPECT_EQ(json::parse(r->body).at("manifest"), "studio-runs/first/manifest.toml");
  const path manifest = experiments_ / "studio-runs" / "first" / "manifest.toml";
  ASSERT_TRUE(fs::exists(manifest));
  EXPECT_FALSE(fs::exists(manifest.string() + ".tmp"));
  EXPECT_NE(studio_test::read_file(manifest).find("use = [\"couch_static\"]"), std::string::npos);
  auto status = client_->Get("/api/train");
  ASSERT_TRUE(status && status->status == 200);
  ASSERT_EQ(json::parse(status->body).at("running"), true) << status->body;

  before_ = snapshot(root_);
  expect_refused(post("/api/train", R"({"name": "second", "scenarios": ["desk_static"]})"), 409,
                 "a training run ('first') is still going");
  expect_refused(post("/api/train", R"({"name": "first", "scenarios": ["desk_static"]})"), 409, "still going");
  // 409 comes before the other checks: an unknown scenario changes nothing either.
  expect_refused(post("/api/train", R"({"name": "third", "scenarios": ["no_such_scenario"]})"), 409, "still going");
}

TEST_F(StudioApi, ARejectedDemonstrationIsRefusedWith422AndPlacesTheError) {
  json d = demo_json("couch_static_1").at("demo");
  // Straight through the wall between the living room and the hall (x = 7 m), above its door.
  d["robot"]["path"] = json::array({{5.6, 3.5}, {6.6, 3.5}, {8.0, 3.5}});
  auto c = post("/api/check", json{{"demo", d}}.dump());
  ASSERT_TRUE(c && c->status == 200) << (c ? c->body : "");
  const json check = json::parse(c->body);
  EXPECT_FALSE(check.at("ok"));
  EXPECT_NE(check.at("message").get<std::string>().find("collision with wall"), std::string::npos) << check.dump();
  const json place = check.at("where").at("place");
  EXPECT_NEAR(place[0].get<double>(), 7.0 - 0.06 - world2d::kRobotRadius_m, 0.06);
  EXPECT_NEAR(place[1].get<double>(), 3.5, 0.05);
  EXPECT_GT(check.at("where").at("t_s").get<double>(), 1.0);
  expect_refused(post("/api/save", save_request(d, "through_the_wall").dump()), 422, "collision with wall");
}

TEST_F(StudioApi, WorkBeyondTheFloorPlanIsRefusedWith422) {
  json d = demo_json("armchair_encounter_1").at("demo");
  json far = d;
  far["robot"]["path"][4] = {4.9, 1e9};  // a 1e9 m path would need a 2e11-cell speed profile
  expect_refused(post("/api/check", json{{"demo", far}}.dump()), 422, "robot.path[4] lies outside the floor plan");
  json late = d;
  late["human"]["trajectory"][4][0] = 1e9;  // sampled every 25 ms
  expect_refused(post("/api/save", save_request(late, "late").dump()), 422, "human.trajectory[4]");
  json many = d;
  many["robot"]["path"] = json::array();
  for (int i = 0; i < 201; ++i) many["robot"]["path"].push_back({1.0 + 0.02 * i, 2.0});
  expect_refused(post("/api/check", json{{"demo", many}}.dump()), 422, "more than 200 points");
}

TEST_F(StudioApi, SavingWritesALoadableFileListedInTheIndex) {
  json d = demo_json("armchair_encounter_1").at("demo");
  d["scenario"] = "my_armchair";
  d["description"] = "Give the walking person room: swing wide around the armchair.";
  json request = save_request(d, "my_armchair_1");
  expect_refused(post("/api/save", request.dump()), 400, "title");  // a new scenario needs a title
  request["title"] = "My armchair encounter";
  auto r = post("/api/save", request.dump());
  ASSERT_TRUE(r && r->status == 200) << (r ? r->body : "");
  const path file = experiments_ / "demonstrations" / "my_armchair_1.toml";
  const demos::Demonstration loaded = demos::load_demonstration(file.string());
  EXPECT_EQ(loaded.scenario, "my_armchair");
  EXPECT_FALSE(loaded.human_is_static());
  const auto all = demos::load_all((experiments_ / "demonstrations" / "index.toml").string());
  ASSERT_EQ(all.back().scenario.name, "my_armchair");
  EXPECT_EQ(all.back().scenario.title, "My armchair encounter");
  ASSERT_EQ(all.back().demonstrations.size(), 1u);
  EXPECT_EQ(all.size(), 10u);

  // A second file of the same scenario joins its files list.
  json second = d;
  second["robot"]["cruise_speed_mps"] = 0.35;
  r = post("/api/save", save_request(second, "my_armchair_2").dump());
  ASSERT_TRUE(r && r->status == 200) << (r ? r->body : "");
  const auto again = demos::load_all((experiments_ / "demonstrations" / "index.toml").string());
  EXPECT_EQ(again.back().scenario.files, (std::vector<std::string>{"my_armchair_1.toml", "my_armchair_2.toml"}));

  // Overwriting needs asking: 409 and nothing changed, then overwrite = true.
  before_ = snapshot(root_);
  expect_refused(post("/api/save", save_request(second, "my_armchair_1").dump()), 409, "exists");
  json confirmed = save_request(second, "my_armchair_1");
  confirmed["overwrite"] = true;
  r = post("/api/save", confirmed.dump());
  ASSERT_TRUE(r && r->status == 200) << (r ? r->body : "");
  EXPECT_EQ(demos::load_demonstration(file.string()).cruise_speed_mps, 0.35);
}

TEST_F(StudioApi, ResavingUnchangedKeepsTheBytes) {
  for (const std::string name : {"couch_static_1", "armchair_encounter_2", "room_entrance_3"}) {
    SCOPED_TRACE(name);
    const json loaded = demo_json(name);
    auto r = post("/api/save", save_request(loaded.at("demo"), name).dump());
    ASSERT_TRUE(r && r->status == 200) << (r ? r->body : "");
    EXPECT_FALSE(json::parse(r->body).at("written"));
    EXPECT_EQ(snapshot(root_), before_);
  }
  // A file the studio wrote is reproduced exactly from its values.
  json d = demo_json("desk_static_2").at("demo");
  d["scenario"] = "desk_static";
  auto r = post("/api/save", save_request(d, "desk_static_4").dump());
  ASSERT_TRUE(r && r->status == 200) << (r ? r->body : "");
  const json written = demo_json("desk_static_4");
  auto c = post("/api/check", json{{"demo", written.at("demo")}}.dump());
  ASSERT_TRUE(c && c->status == 200);
  EXPECT_EQ(json::parse(c->body).at("text"), written.at("text"));
}

TEST_F(StudioApi, DepthPreviewIsTheCamerasFrame) {
  const world2d::Scene scene = world2d::load_scene((experiments_ / "scenes" / "living_room.toml").string());
  raycast::DepthCamera camera(scene);
  for (const auto& [pose, human] : std::vector<std::pair<world2d::Pose2, std::optional<world2d::Vec2>>>{
           {{1.2, 2.0, 0.7}, std::nullopt}, {{5.0, 3.0, -2.1}, world2d::Vec2{4.0, 2.0}}}) {
    json body = {{"scene", "living_room"}, {"x", pose.x}, {"y", pose.y}, {"yaw", pose.yaw}, {"human", nullptr}};
    raycast::HumanInView view;
    if (human) {
      body["human"] = {human->x, human->y};
      view = {true, human->x, human->y};
    }
    auto r = post("/api/depth", body.dump());
    ASSERT_TRUE(r && r->status == 200) << (r ? r->body : "");
    const json d = json::parse(r->body);
    const std::vector<float> frame = camera.render(pose, view);
    EXPECT_EQ(d.at("hash"), common::to_hex(common::xxh64_span(std::span<const float>(frame))));
    EXPECT_EQ(d.at("depth_m").get<std::vector<float>>(), frame);
  }
  expect_refused(post("/api/depth", R"({"scene": "living_room", "x": "1"})"), 400, "x");
  expect_refused(post("/api/depth", R"({"scene": "no_such_scene", "x": 1, "y": 1, "yaw": 0})"), 404, "no scene");
}

TEST_F(StudioApi, PageAndAssetsAreServedLocally) {
  auto r = client_->Get("/");
  ASSERT_TRUE(r && r->status == 200);
  EXPECT_NE(r->body.find("/studio.js"), std::string::npos);
  EXPECT_EQ(r->body.find("http://"), std::string::npos);
  EXPECT_EQ(r->body.find("https://"), std::string::npos);
  EXPECT_EQ(r->get_header_value("Content-Security-Policy").rfind("default-src 'self'", 0), 0u);
  for (const char* asset : {"/studio.js", "/studio.css"}) {
    auto a = client_->Get(asset);
    ASSERT_TRUE(a && a->status == 200) << asset;
  }
}

TEST(StudioServer, StopsCleanlyOnSigtermAndSigint) {
  const path experiments = studio_test::copy_experiments("signals");
  for (const int sig : {SIGTERM, SIGINT}) {
    studio_test::StudioProcess server(experiments);
    httplib::Client client("127.0.0.1", server.port());
    auto r = client.Get("/api/scenes");
    ASSERT_TRUE(r && r->status == 200);
    EXPECT_EQ(server.stop(sig), 0);
    EXPECT_EQ(server.line(), "studio: stopped");
  }
  // A signal right after the server says it listens (before httplib's loop has
  // begun) stops it as well: -1 would be a server that ignored it.
  for (const int sig : {SIGTERM, SIGINT, SIGTERM, SIGINT}) {
    studio_test::StudioProcess server(experiments);
    EXPECT_EQ(server.stop(sig), 0) << "signal " << sig;
    EXPECT_EQ(server.line(), "studio: stopped");
  }
  fs::remove_all(studio_test::root_of(experiments));
}

}  // namespace
