// Scalar reference of the photometric convolution: obvious loops, double accumulation. The
// backward passes take dy w.r.t. the pre-ReLU output (as the op does).
#include "clps/nn/photometric_conv.hpp"
#include "conv_ref.hpp"

namespace clps::nn::ref {

std::vector<double> conv(ConvPass pass, const PhotometricConvShape& s, const std::vector<double>& a,
                         const std::vector<double>& b) {
  const int w = s.w;
  // Every (map m, v, u, kv, ku, plane p) whose input cell (v + kv - 1, u + ku - 1) lies inside
  // the map; plane p's cin channels are the stacked channels p * cin + ci of the weights.
  auto forEachTap = [&](auto f) {
    for (size_t m = 0; m < s.maps(); ++m)
      for (int v = 0; v < w; ++v)
        for (int u = 0; u < w; ++u)
          for (int kv = 0; kv < 3; ++kv)
            for (int ku = 0; ku < 3; ++ku) {
              const int vv = v + kv - 1, uu = u + ku - 1;
              if (vv < 0 || vv >= w || uu < 0 || uu >= w) continue;
              for (int p = 0; p < s.planes; ++p)
                f((((m * s.planes + p) * w + vv) * w + uu) * s.cin, ((m * w + v) * w + u) * s.cout,
                  (size_t(kv * 3 + ku) * s.stackedCin() + size_t(p) * s.cin) * s.cout);
            }
  };
  return detail::convPass(pass, s, detail::sizeErrors4d("photometric conv reference"), forEachTap, a, b);
}

}  // namespace clps::nn::ref
