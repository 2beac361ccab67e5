#include "clps/util/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace clps {

Progress::Progress(std::string what, size_t total, bool show)
    : what_(std::move(what)), total_(total), tty_(show && isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()), lastDraw_(start_) {}

Progress::~Progress() { finish(); }

void Progress::advance(size_t n) { set(done_ + n); }

void Progress::set(size_t done) {
  done_ = done;
  if (!tty_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - lastDraw_ >= std::chrono::milliseconds(200)) {
    lastDraw_ = now;
    draw(false);
  }
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  // Quiet for short jobs: only a job that already showed progress gets a closing line.
  if (drawnOnce_) draw(true);
}

void Progress::draw(bool final) {
  drawnOnce_ = true;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double frac = total_ ? static_cast<double>(done_) / static_cast<double>(total_) : 1.0;
  const double left = frac > 0 ? elapsed * (1 - frac) / frac : 0;
  const double rate = elapsed > 0 ? static_cast<double>(done_) / elapsed : 0;
  if (final)
    std::fprintf(stderr, "\r\033[K%s: %zu/%zu done in %.1f s (%.2f/s)\n", what_.c_str(), done_, total_, elapsed, rate);
  else if (done_ == 0)
    std::fprintf(stderr, "\r\033[K%s: 0/%zu, %.1f s elapsed", what_.c_str(), total_, elapsed);
  else
    std::fprintf(stderr, "\r\033[K%s: %zu/%zu (%.0f%%), %.2f/s, %.1f s elapsed, ETA %.0f s", what_.c_str(), done_,
                 total_, 100 * frac, rate, elapsed, left);
  std::fflush(stderr);
}

}  // namespace clps
