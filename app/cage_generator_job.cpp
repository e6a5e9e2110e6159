#include "app/cage_generator_job.h"

#include <algorithm>
#include <chrono>
#include <mutex>

#include "core/base/error.h"

namespace cw::app {

const char* const kCageSymmetryNames[5] = {"auto", "x", "y", "z", "none"};

CageSymmetry parse_cage_symmetry(const std::string& word) {
  for (int i = 0; i < 5; ++i)
    if (word == kCageSymmetryNames[i]) return CageSymmetry(i);
  throw Error("symmetry '" + word + "': expected auto, x, y, z or none");
}

const char* cage_symmetry_name(CageSymmetry symmetry) { return kCageSymmetryNames[int(symmetry)]; }

struct CageGeneratorJob::Task {
  std::shared_ptr<const Mesh> mesh;
  CageGenerationOptions options;
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  std::atomic<bool> stop{false}, finished{false};
  mutable std::mutex mutex;  // guards everything below
  std::string stage;
  double fraction = 0.0;
  std::optional<Result> result;
  bool handed_out = false;

  void run() {
    Result r;
    r.mesh = mesh;
    r.options = options;
    CageGenerationOptions o = options;
    o.progress = [this](const std::string& s, double f) {
      std::lock_guard<std::mutex> lock(mutex);
      stage = s;
      fraction = std::clamp(f, 0.0, 1.0);
      return !stop.load();
    };
    try {
      r.cage = std::make_shared<const Mesh>(generate_cage(*mesh, o, &r.report));
    } catch (const std::exception& e) {
      r.cancelled = stop.load();
      r.error = r.cancelled ? "cage generation cancelled" : e.what();
    } catch (...) {
      r.error = "cage generation failed";
    }
    std::lock_guard<std::mutex> lock(mutex);
    result = std::move(r);
    finished = true;
  }
};

CageGeneratorJob::~CageGeneratorJob() {
  for (auto& t : threads_) t.first->stop = true;
  join_finished(true);
}

void CageGeneratorJob::start(std::shared_ptr<const Mesh> mesh, CageGenerationOptions options) {
  if (!mesh) throw Error("there is no mesh to put a cage around");
  cancel();  // a superseded job's result is never handed out
  auto task = std::make_shared<Task>();
  task->mesh = std::move(mesh);
  options.progress = nullptr;
  task->options = std::move(options);
  current_ = task;
  threads_.emplace_back(task, std::thread([task] { task->run(); }));
  join_finished(false);
}

void CageGeneratorJob::cancel() {
  if (current_) current_->stop = true;
}

bool CageGeneratorJob::busy() const { return current_ && !current_->finished && !current_->stop; }

bool CageGeneratorJob::pending() const {
  if (!current_) return false;
  std::lock_guard<std::mutex> lock(current_->mutex);
  return !current_->handed_out;
}

CageGeneratorJob::Progress CageGeneratorJob::progress() const {
  Progress p;
  if (!current_) return p;
  std::lock_guard<std::mutex> lock(current_->mutex);
  p.stage = current_->stage;
  p.fraction = current_->fraction;
  p.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - current_->started).count();
  return p;
}

std::optional<CageGeneratorJob::Result> CageGeneratorJob::poll() {
  join_finished(false);
  if (!current_) return std::nullopt;
  std::lock_guard<std::mutex> lock(current_->mutex);
  if (!current_->finished || current_->handed_out) return std::nullopt;
  current_->handed_out = true;
  return std::move(current_->result);
}

void CageGeneratorJob::join_finished(bool all) {
  auto done = [all](std::pair<std::shared_ptr<Task>, std::thread>& t) {
    if (!all && !t.first->finished) return false;
    t.second.join();
    return true;
  };
  threads_.erase(std::remove_if(threads_.begin(), threads_.end(), done), threads_.end());
}

}  // namespace cw::app
