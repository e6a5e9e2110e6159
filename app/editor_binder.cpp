#include "app/editor_binder.h"

#include <chrono>
#include <mutex>

#include "core/base/error.h"
#include "core/coordinates/single_precision_binding.h"

namespace cw::app {

using Clock = std::chrono::steady_clock;

struct BackgroundBinder::Job {
  BindInputs inputs;
  std::atomic<bool> cancel{false};
  std::atomic<bool> done{false};
  std::atomic<double> progress{0.0};
  Clock::time_point started = Clock::now();
  std::mutex mutex;
  std::optional<Result> result;  // set once, under mutex
  bool delivered = false;
};

BackgroundBinder::~BackgroundBinder() {
  for (auto& w : workers_) w.first->cancel = true;
  reap(true);
}

void BackgroundBinder::start(const BindInputs& inputs) {
  if (current_) current_->cancel = true;
  auto job = std::make_shared<Job>();
  job->inputs = inputs;
  current_ = job;
  std::thread worker([job] {
    Result r;
    r.inputs = job->inputs;
    try {
      if (!job->inputs.mesh) throw Error("there is no mesh to bind");
      if (!job->inputs.cage) throw Error("there is no cage to bind to");
      ProgressFn progress = [job](double p) {
        job->progress = p;
        return !job->cancel.load();
      };
      r.binding = std::make_shared<const CageBinding>(bind_cage_single_precision(
          job->inputs.mesh->V, *job->inputs.cage, job->inputs.method, job->inputs.options, progress));
    } catch (const std::exception& e) {
      r.cancelled = job->cancel.load();
      r.error = r.cancelled ? "bind cancelled" : e.what();
    }
    r.seconds = std::chrono::duration<double>(Clock::now() - job->started).count();
    {
      std::lock_guard<std::mutex> lock(job->mutex);
      job->result = std::move(r);
    }
    job->done = true;
  });
  workers_.emplace_back(job, std::move(worker));
  reap(false);
}

void BackgroundBinder::cancel() {
  if (current_) current_->cancel = true;
}

bool BackgroundBinder::busy() const { return current_ && !current_->done && !current_->cancel; }

bool BackgroundBinder::pending() const {
  if (!current_) return false;
  std::lock_guard<std::mutex> lock(current_->mutex);
  return !current_->delivered;
}

double BackgroundBinder::progress() const { return current_ ? current_->progress.load() : 0.0; }

double BackgroundBinder::elapsed() const {
  return current_ ? std::chrono::duration<double>(Clock::now() - current_->started).count() : 0.0;
}

std::optional<BackgroundBinder::Result> BackgroundBinder::poll() {
  reap(false);
  if (!current_ || !current_->done) return std::nullopt;
  std::lock_guard<std::mutex> lock(current_->mutex);
  if (current_->delivered) return std::nullopt;
  current_->delivered = true;
  return current_->result;
}

void BackgroundBinder::reap(bool wait_all) {
  for (auto it = workers_.begin(); it != workers_.end();) {
    if (wait_all || it->first->done) {
      if (it->second.joinable()) it->second.join();
      it = workers_.erase(it);
    } else {
      ++it;
    }
  }
}

}  // namespace cw::app
