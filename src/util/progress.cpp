#include "clps/util/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace clps {

Progress::Progress(std::string what, size_t total)
    : what_(std::move(what)), total_(total), tty_(isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()), lastDraw_(start_) {}

Progress::~Progress() { finish(); }

void Progress::advance(size_t n) { set(done_ + n); }

void Progress::set(size_t done) {
  done_ = done;
  const auto now = std::chrono::steady_clock::now();
  const auto interval = tty_ ? std::chrono::milliseconds(200) : std::chrono::milliseconds(5000);
  if (now - lastDraw_ >= interval) {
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
  if (final)
    std::fprintf(stderr, "%s%s: %zu/%zu done in %.1f s\n", tty_ ? "\r\033[K" : "", what_.c_str(), done_, total_, elapsed);
  else
    std::fprintf(stderr, "%s%s: %zu/%zu (%.0f%%), %.1f s elapsed, ~%.0f s left%s", tty_ ? "\r\033[K" : "",
                 what_.c_str(), done_, total_, 100 * frac, elapsed, left, tty_ ? "" : "\n");
  std::fflush(stderr);
}

}  // namespace clps
