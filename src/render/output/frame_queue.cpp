#include "render/output/frame_queue.hpp"

#include <chrono>

namespace gpf::render {

using Clock = std::chrono::steady_clock;

FrameQueue::FrameQueue(Consumer consume, std::size_t capacity)
    : consume_(std::move(consume)), capacity_(capacity < 1 ? 1 : capacity) {
  worker_ = std::thread([this] { run(); });
}

FrameQueue::~FrameQueue() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  worker_.join();
}

void FrameQueue::rethrow_locked() {
  if (error_) std::rethrow_exception(error_);
}

void FrameQueue::push(const Image& image, std::uint64_t index) {
  std::unique_lock lock(mutex_);
  rethrow_locked();
  if (waiting_.size() >= capacity_) {
    const auto t0 = Clock::now();
    changed_.wait(lock, [&] { return waiting_.size() < capacity_ || error_; });
    wait_seconds_ += std::chrono::duration<double>(Clock::now() - t0).count();
    rethrow_locked();
  }
  Job job;
  if (!spare_.empty()) {
    job.image = std::move(spare_.back());
    spare_.pop_back();
  }
  // Copied under the lock: a 1080p frame is ~1 ms, and the worker only needs the lock to take
  // the next frame, not while it writes one.
  job.image.width = image.width;
  job.image.height = image.height;
  job.image.rgba.assign(image.rgba.begin(), image.rgba.end());
  job.index = index;
  waiting_.push_back(std::move(job));
  lock.unlock();
  changed_.notify_all();
}

void FrameQueue::drain() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return (waiting_.empty() && !busy_) || error_; });
  rethrow_locked();
}

double FrameQueue::busy_seconds() const {
  std::lock_guard lock(mutex_);
  return busy_seconds_;
}

double FrameQueue::wait_seconds() const {
  std::lock_guard lock(mutex_);
  return wait_seconds_;
}

void FrameQueue::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return stop_ || !waiting_.empty(); });
    if (stop_) return;
    Job job = std::move(waiting_.front());
    waiting_.pop_front();
    busy_ = true;
    lock.unlock();
    const auto t0 = Clock::now();
    std::exception_ptr error;
    try {
      consume_(job.image, job.index);
    } catch (...) {
      error = std::current_exception();
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    lock.lock();
    busy_ = false;
    busy_seconds_ += seconds;
    spare_.push_back(std::move(job.image));
    if (error && !error_) {
      error_ = error;
      waiting_.clear();  // nothing after a failed frame is written: the output stops there
    }
    changed_.notify_all();
  }
}

}  // namespace gpf::render
