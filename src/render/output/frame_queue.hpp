#pragma once
// A bounded queue of frames consumed in order by one worker thread: the run's thread draws the
// next frame while the worker writes (PNG) or encodes (H.264) the previous ones, so that on two
// cores simulation, rendering and encoding overlap. One worker and FIFO order keep the output
// deterministic. Frames are copied into buffers that are reused, so a long run allocates none.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "render/frame/image.hpp"

namespace gpf::render {

class FrameQueue {
 public:
  // consume(image, index) runs on the worker, once per pushed frame, in push order. The first
  // exception it throws stops the queue; push() and drain() then rethrow it.
  using Consumer = std::function<void(const Image& image, std::uint64_t index)>;
  FrameQueue(Consumer consume, std::size_t capacity);
  // Joins the worker. Frames still queued are dropped (an error path: the run is failing);
  // call drain() first to have them all consumed.
  ~FrameQueue();
  FrameQueue(const FrameQueue&) = delete;
  FrameQueue& operator=(const FrameQueue&) = delete;

  // Copies image into the queue; waits while `capacity` frames are already waiting.
  void push(const Image& image, std::uint64_t index);
  // Waits until every pushed frame has been consumed.
  void drain();
  // Wall seconds the worker spent in consume, and the main thread spent waiting in push for a
  // free slot (a full queue: the consumer is the bottleneck).
  double busy_seconds() const;
  double wait_seconds() const;

 private:
  struct Job {
    Image image;
    std::uint64_t index = 0;
  };
  void run();
  void rethrow_locked();

  Consumer consume_;
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Job> waiting_;
  std::vector<Image> spare_;  // buffers of consumed frames, for reuse
  bool busy_ = false, stop_ = false;
  std::exception_ptr error_;
  double busy_seconds_ = 0, wait_seconds_ = 0;
  std::thread worker_;
};

}  // namespace gpf::render
