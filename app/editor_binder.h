#pragma once
// Binds off the UI thread: start() launches bind_cage_single_precision (the editor keeps W in float
// only, the precision the GPU draws with) on a worker with a progress callback that also
// carries the cancel flag; poll() hands back the finished result once. Starting a new bind cancels the
// previous one (its result is dropped). The old binding stays on screen until a new one is ready.
#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/scene/scene.h"

namespace cw::app {

class BackgroundBinder {
 public:
  struct Result {
    BindInputs inputs;
    std::shared_ptr<const CageBinding> binding;  // null on failure / cancel
    std::string error;                           // why it failed ("" on success)
    bool cancelled = false;
    double seconds = 0.0;
  };

  BackgroundBinder() = default;
  ~BackgroundBinder();  // cancels and joins every worker
  BackgroundBinder(const BackgroundBinder&) = delete;
  BackgroundBinder& operator=(const BackgroundBinder&) = delete;

  void start(const BindInputs& inputs);
  void cancel();             // the running bind stops at its next progress report
  bool busy() const;         // a bind is running (not cancelled)
  bool pending() const;      // a started bind whose result poll() has not handed back yet
  double progress() const;   // of the running bind, [0,1]
  double elapsed() const;    // seconds since the running bind started
  std::optional<Result> poll();  // the newest finished, not superseded result

 private:
  struct Job;
  void reap(bool wait_all);
  std::shared_ptr<Job> current_;
  std::vector<std::pair<std::shared_ptr<Job>, std::thread>> workers_;
};

}  // namespace cw::app
