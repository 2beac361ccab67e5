// The shape of a channel-last image tensor [N][H][W][C] (docs/kernels.md, "Layouts").
#pragma once

#include <cstddef>
#include <initializer_list>
#include <string>

namespace clps::nn {

struct ImageShape {
  int n = 1, h = 1, w = 1, c = 1;
  size_t pixels() const { return static_cast<size_t>(n) * h * w; }
  size_t count() const { return pixels() * c; }
  size_t bytes() const { return count() * sizeof(float); }
  // Index of element (s, y, x, ch).
  size_t at(int s, int y, int x, int ch) const { return ((static_cast<size_t>(s) * h + y) * w + x) * c + ch; }
  std::string str() const {
    return "[" + std::to_string(n) + "][" + std::to_string(h) + "][" + std::to_string(w) + "][" + std::to_string(c) + "]";
  }
  bool operator==(const ImageShape& o) const { return n == o.n && h == o.h && w == o.w && c == o.c; }
};

// The widest float vector (16, 8, 4, 2, 1) that divides every count: the channel-looping kernels
// (pool, concat) load and store vectors of this many floats.
inline int channelVectorWidth(std::initializer_list<int> counts) {
  for (int v : {16, 8, 4, 2}) {
    bool divides = true;
    for (int c : counts) divides = divides && c % v == 0;
    if (divides) return v;
  }
  return 1;
}

}  // namespace clps::nn
