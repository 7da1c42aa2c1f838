// The shared TOML reading: each wrong value fails with "FILE:LINE: KEY:
// problem" naming the expected and the found type.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "common/toml.h"

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const common::TomlError& e) {
    return e.what();
  }
  return "no error";
}

const char* kText =
    "name = \"room\"\n"     // 1
    "height_m = 2.5\n"      // 2
    "count = 3\n"           // 3
    "[box]\n"               // 4
    "center = [1, 2.5]\n"   // 5
    "flag = true\n"         // 6
    "bad = nan\n";          // 7

TEST(TomlReader, ReadsTypedValues) {
  const common::TomlReader r("f.toml");
  const toml::table root = r.parse(kText);
  EXPECT_EQ(r.string(r.require(root, "", "name"), "name"), "room");
  EXPECT_EQ(r.number(r.require(root, "", "height_m"), "height_m"), 2.5);
  EXPECT_EQ(r.number(r.require(root, "", "count"), "count"), 3.0);  // an integer is a number too
  EXPECT_EQ(r.integer(r.require(root, "", "count"), "count"), 3);
  const toml::table& box = r.table(r.require(root, "", "box"), "box");
  EXPECT_EQ(r.numbers(r.require(box, "box.", "center"), "box.center", 2, "a point [x, y]"),
            (std::vector<double>{1, 2.5}));
  EXPECT_TRUE(r.boolean(r.require(box, "box.", "flag"), "box.flag"));
}

TEST(TomlReader, ProblemsNameFileLineKeyAndTypes) {
  const common::TomlReader r("f.toml");
  const toml::table root = r.parse(kText);
  const toml::table& box = *root["box"].as_table();
  EXPECT_EQ(error_of([&] { r.number(*root.get("name"), "name"); }), "f.toml:1: name: expected a float, got a string");
  EXPECT_EQ(error_of([&] { r.integer(*root.get("height_m"), "height_m"); }),
            "f.toml:2: height_m: expected an integer, got a float");
  EXPECT_EQ(error_of([&] { r.string(*root.get("count"), "count"); }), "f.toml:3: count: expected a string, got an integer");
  EXPECT_EQ(error_of([&] { r.boolean(*root.get("box"), "box"); }), "f.toml:4: box: expected a boolean, got a table");
  EXPECT_EQ(error_of([&] { r.table(*box.get("center"), "box.center"); }),
            "f.toml:5: box.center: expected a table, got an array");
  EXPECT_EQ(error_of([&] { r.array(*box.get("flag"), "box.flag"); }), "f.toml:6: box.flag: expected an array, got a boolean");
  EXPECT_EQ(error_of([&] { r.numbers(*box.get("center"), "box.center", 3, "a timed point [t, x, y]"); }),
            "f.toml:5: box.center: expected a timed point [t, x, y], got 2 values");
  EXPECT_EQ(error_of([&] { r.number(*box.get("bad"), "box.bad"); }).substr(0, 38), "f.toml:7: box.bad: expected a finite f");
  // A missing top-level key is reported on the file's first line.
  EXPECT_EQ(error_of([&] { r.require(root, "", "width_m"); }), "f.toml:1: width_m: missing key");
  EXPECT_EQ(error_of([&] { r.require(box, "box.", "size"); }), "f.toml:4: box.size: missing key");
  EXPECT_EQ(error_of([&] { r.only_keys(box, "box.", {"flag", "center"}); }),
            "f.toml:7: box.bad: unknown key (allowed: center, flag)");
  EXPECT_EQ(r.message(nullptr, "(file)", "gone"), "f.toml:0: (file): gone");
}

TEST(TomlReader, SyntaxAndMissingFiles) {
  const common::TomlReader r("s.toml");
  EXPECT_EQ(error_of([&] { r.parse("a = 1\nb = \"open\n"); }).substr(0, 20), "s.toml:2: (syntax): ");
  EXPECT_EQ(error_of([] { common::TomlReader("/nonexistent/x.toml").parse_file(); }),
            "/nonexistent/x.toml:0: (file): cannot open");
  const std::filesystem::path p = std::filesystem::temp_directory_path() / "pernav-toml-test.toml";
  std::ofstream(p) << "x = 1\ny = [\n";
  EXPECT_EQ(error_of([&] { common::TomlReader(p.string()).parse_file(); }).substr(0, p.string().size() + 12),
            p.string() + ":2: (syntax)");
  std::ofstream(p) << "x = 1\n";
  EXPECT_EQ(common::TomlReader(p.string()).parse_file()["x"].value<int64_t>(), 1);
  std::filesystem::remove(p);
}

}  // namespace
