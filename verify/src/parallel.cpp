#include <qmpc/verify/cancel.hpp>
#include <qmpc/verify/check.hpp>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

namespace qmpc::verify {

void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& job,
                  const std::function<void(std::size_t, std::size_t)>& progress) {
  const auto count = std::min(static_cast<std::size_t>(std::max(1, threads)), n);
  if (count <= 1) { // on the calling thread
    for (std::size_t i = 0; i < n; ++i) {
      throw_if_cancelled();
      job(i);
      if (progress) progress(i + 1, n);
    }
    return;
  }
  std::atomic<std::size_t> next{0};
  std::size_t done = 0;
  std::mutex m;
  std::condition_variable cv;
  std::exception_ptr failure;
  const auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      try {
        throw_if_cancelled();
        job(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(m);
        if (!failure) failure = std::current_exception();
        next = n; // stop handing out work
      }
      {
        const std::lock_guard<std::mutex> lock(m);
        ++done;
      }
      cv.notify_one();
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t t = 0; t < count; ++t) pool.emplace_back(worker);
  {
    std::unique_lock<std::mutex> lock(m);
    std::size_t shown = 0;
    while (done < n && !failure) {
      cv.wait(lock, [&] { return done != shown || failure; });
      shown = done;
      if (progress && !failure) {
        lock.unlock();
        progress(shown, n);
        lock.lock();
      }
    }
  }
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

} // namespace qmpc::verify
