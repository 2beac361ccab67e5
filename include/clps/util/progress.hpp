// A progress line on stderr for anything that takes more than a second or two: done / total, the
// rate and the time left. It redraws in place on a terminal, at most five times a second, and
// prints nothing when stderr is not a terminal (logs, CI: the tools print one line per finished
// item there instead) or when `show` is false (a tool's --quiet).
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace clps {

class Progress {
 public:
  Progress(std::string what, size_t total, bool show = true);
  // Whether a progress line is drawn at all (stderr a terminal, `show` set).
  bool drawing() const { return tty_; }
  ~Progress();
  void advance(size_t n = 1);
  void set(size_t done);
  void finish();  // prints the final line with the elapsed time; called by the destructor too

 private:
  void draw(bool final);
  std::string what_;
  size_t total_, done_ = 0;
  bool tty_, finished_ = false, drawnOnce_ = false;
  std::chrono::steady_clock::time_point start_, lastDraw_;
};

}  // namespace clps
