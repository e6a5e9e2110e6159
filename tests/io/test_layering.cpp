// The layout's rules, read from the sources: core/ folders include only their own or lower folders
// (base < weights < geometry < io < coordinates < deformers < animation < scene, as
// core/README.md orders them); core/ includes nothing of OpenGL, GLFW, ImGui, render/ or app/;
// render/ nothing of ImGui or app/. A file that breaks a rule fails with its name and include.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path kRoot = CAGEWARP_SOURCE_DIR;

const std::map<std::string, int> kCoreLevels = {{"base", 0},        {"weights", 1},   {"geometry", 2},
                                                {"io", 3},          {"coordinates", 4}, {"deformers", 5},
                                                {"animation", 6},   {"scene", 7}};

struct Include {
  fs::path file;
  std::string target;
};

std::vector<Include> includes_under(const fs::path& folder) {
  std::vector<Include> out;
  const std::regex line(R"(^\s*#\s*include\s*[<"]([^">]+)[">])");
  for (const auto& entry : fs::recursive_directory_iterator(folder)) {
    const std::string ext = entry.path().extension().string();
    if (ext != ".h" && ext != ".cpp") continue;
    std::ifstream in(entry.path());
    for (std::string text; std::getline(in, text);) {
      std::smatch m;
      if (std::regex_search(text, m, line)) out.push_back({fs::relative(entry.path(), kRoot), m[1]});
    }
  }
  return out;
}

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

}  // namespace

TEST(Layering, EveryCoreFileLivesInAKnownFolder) {
  for (const auto& entry : fs::recursive_directory_iterator(kRoot / "core")) {
    if (!entry.is_regular_file() || entry.path().filename() == "README.md") continue;
    const fs::path rel = fs::relative(entry.path(), kRoot / "core");
    ASSERT_GE(std::distance(rel.begin(), rel.end()), 2) << "core/" << rel.string() << " is not in a subsystem folder";
    EXPECT_TRUE(kCoreLevels.count(rel.begin()->string())) << "core/" << rel.string() << ": unknown folder";
  }
  for (const auto& [folder, level] : kCoreLevels) EXPECT_TRUE(fs::exists(kRoot / "core" / folder / "README.md")) << folder;
}

TEST(Layering, CoreFoldersIncludeOnlyTheirOwnOrLowerFolders) {
  int checked = 0;
  for (const Include& inc : includes_under(kRoot / "core")) {
    const std::string own = (++inc.file.begin())->string();
    if (starts_with(inc.target, "core/")) {
      const std::string folder = inc.target.substr(5, inc.target.find('/', 5) - 5);
      ASSERT_TRUE(kCoreLevels.count(folder)) << inc.file << " includes " << inc.target;
      EXPECT_LE(kCoreLevels.at(folder), kCoreLevels.at(own))
          << inc.file << " (" << own << ") includes " << inc.target << " from the higher folder " << folder;
      ++checked;
    }
    for (const char* banned : {"render/", "app/", "GL/", "GLFW/", "EGL/", "imgui", "glm/"})
      EXPECT_FALSE(starts_with(inc.target, banned)) << inc.file << " includes " << inc.target;
  }
  EXPECT_GT(checked, 100);  // the scan really read the sources
}

TEST(Layering, RenderKnowsNothingOfImGuiOrTheApp) {
  int checked = 0;
  for (const Include& inc : includes_under(kRoot / "render")) {
    EXPECT_FALSE(starts_with(inc.target, "app/")) << inc.file << " includes " << inc.target;
    EXPECT_EQ(inc.target.find("imgui"), std::string::npos) << inc.file << " includes " << inc.target;
    ++checked;
  }
  EXPECT_GT(checked, 20);
}
