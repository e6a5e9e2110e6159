#pragma once
// Automatic cages off the UI thread: start() runs cw::generate_cage (core/geometry/cage_generation.h)
// on a worker whose progress callback records the stage and fraction and carries the cancel flag;
// poll() hands the finished result back once. Starting again, or cancel(), stops the running job at
// its next progress report (its result is dropped / reported as cancelled). No GL, no ImGui.
#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/geometry/cage_generation.h"
#include "core/geometry/mesh.h"

namespace cw::app {

// "auto", "x", "y", "z", "none" in CageSymmetry's order (the editor's combo and script words).
extern const char* const kCageSymmetryNames[5];
// One of those words to CageSymmetry; throws cw::Error naming the accepted words.
CageSymmetry parse_cage_symmetry(const std::string& word);
const char* cage_symmetry_name(CageSymmetry symmetry);

class CageGeneratorJob {
 public:
  struct Result {
    std::shared_ptr<const Mesh> mesh;  // what the cage was generated for
    std::shared_ptr<const Mesh> cage;  // null on failure / cancel
    CageGenerationOptions options;     // as asked (without the progress callback)
    CageGenerationReport report;
    std::string error;  // one line, "" on success
    bool cancelled = false;
  };
  struct Progress {
    std::string stage;      // generate_cage's stage name ("" before the first report)
    double fraction = 0.0;  // of that stage, [0,1]
    double seconds = 0.0;   // since start
  };

  CageGeneratorJob() = default;
  ~CageGeneratorJob();  // cancels and joins every worker
  CageGeneratorJob(const CageGeneratorJob&) = delete;
  CageGeneratorJob& operator=(const CageGeneratorJob&) = delete;

  // Throws cw::Error when there is no mesh; options.progress is replaced by the job's own.
  void start(std::shared_ptr<const Mesh> mesh, CageGenerationOptions options);
  void cancel();             // the running job stops at its next progress report
  bool busy() const;         // a job is running and not cancelled
  bool pending() const;      // a started job whose result poll() has not handed back yet
  Progress progress() const;
  std::optional<Result> poll();  // the newest finished, not superseded result

 private:
  struct Task;
  void join_finished(bool all);
  std::shared_ptr<Task> current_;
  std::vector<std::pair<std::shared_ptr<Task>, std::thread>> threads_;
};

}  // namespace cw::app
