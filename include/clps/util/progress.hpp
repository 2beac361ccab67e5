// A progress line on stderr for anything that takes more than a second or two. It redraws in
// place on a terminal and prints at most one line every few seconds otherwise (logs, CI).
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace clps {

class Progress {
 public:
  Progress(std::string what, size_t total);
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
