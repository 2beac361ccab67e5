#include "clps/ps/integration.hpp"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <limits>
#include <cmath>

#include "clps/runtime/error.hpp"

namespace clps::ps {

IntegrationMethod parseIntegrationMethod(const std::string& name) {
  if (name == "poisson") return IntegrationMethod::Poisson;
  if (name == "bilateral") return IntegrationMethod::Bilateral;
  throw Error("unknown integration method '" + name + "' (expected poisson or bilateral)");
}

std::string integrationMethodName(IntegrationMethod method) {
  return method == IntegrationMethod::Poisson ? "poisson" : "bilateral";
}

std::array<float, 3> Surface::point(int row, int col) const {
  const float zv = z[static_cast<size_t>(row) * width + col];
  if (!camera.perspective()) return {col - 0.5f * (width - 1), 0.5f * (height - 1) - row, zv};
  const double d = -zv;
  return {static_cast<float>((col - camera.cx) * d / camera.focal), static_cast<float>((camera.cy - row) * d / camera.focal), zv};
}

namespace {

using SpMat = Eigen::SparseMatrix<double>;

// One one-sided equation c (x_a - x_b) = t; a or b is -1 for a component's pinned pixel (x = 0).
struct Equation {
  int a, b;
  double c, t;
  // Offsets into the normal matrix's values: (a, a), (b, b), (max, min); -1 where pinned.
  long aa = -1, bb = -1, ab = -1;
};

// Per pixel, its four equations (right, left, down, up): index into the list or -1.
struct PixelEquations {
  int eq[4] = {-1, -1, -1, -1};
};

double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

}  // namespace

Surface integrateNormals(const std::vector<float>& normals, const std::vector<uint8_t>& mask, int width, int height,
                         const IntegrationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const size_t plane = static_cast<size_t>(width) * height;
  if (width < 1 || height < 1 || normals.size() != 3 * plane || mask.size() != plane)
    throw Error("integrateNormals: normals or mask do not match " + std::to_string(width) + " x " + std::to_string(height));
  if (options.camera.focal < 0 || !std::isfinite(options.camera.focal)) throw Error("the focal length must be > 0 (pixels)");
  if (!(options.k > 0)) throw Error("the bilateral sharpness k must be > 0");
  Surface s;
  s.width = width, s.height = height;
  s.camera = options.camera.resolved(width, height);
  const bool persp = s.camera.perspective();

  // The domain: mask pixels with a normal; unit normals.
  std::vector<std::array<double, 3>> n(plane);
  s.component.assign(plane, -2);  // -2: in the domain, not labelled yet
  for (size_t p = 0; p < plane; ++p) {
    const double x = normals[3 * p], y = normals[3 * p + 1], zc = normals[3 * p + 2];
    const double len = std::sqrt(x * x + y * y + zc * zc);
    if (!mask[p] || !(len >= 0.5) || !std::isfinite(len)) {
      s.component[p] = -1;
      continue;
    }
    n[p] = {x / len, y / len, zc / len};
  }
  // 4-connected components; each one's first pixel (scan order) is pinned at 0.
  std::vector<int> unknown(plane, -1), stack;
  int unknowns = 0;
  for (size_t p0 = 0; p0 < plane; ++p0) {
    if (s.component[p0] != -2) continue;
    const int label = s.components++;
    s.component[p0] = label;
    stack.assign(1, static_cast<int>(p0));
    while (!stack.empty()) {
      const int p = stack.back();
      stack.pop_back();
      if (static_cast<size_t>(p) != p0) unknown[p] = unknowns++;
      const int r = p / width, c = p % width;
      const int nb[4][2] = {{r, c + 1}, {r, c - 1}, {r + 1, c}, {r - 1, c}};
      for (const auto& q : nb)
        if (q[0] >= 0 && q[0] < height && q[1] >= 0 && q[1] < width) {
          const int qi = q[0] * width + q[1];
          if (s.component[qi] == -2) s.component[qi] = label, stack.push_back(qi);
        }
    }
  }
  if (s.components == 0) throw Error("integrateNormals: no pixel of the mask has a normal");

  // The equations (header comment): per pixel right, left, down, up.
  std::vector<Equation> eqs;
  std::vector<PixelEquations> pixelEq(plane);
  for (int r = 0; r < height; ++r)
    for (int c = 0; c < width; ++c) {
      const size_t p = static_cast<size_t>(r) * width + c;
      if (s.component[p] < 0) continue;
      const auto& m = n[p];
      double cu, tu, tv;
      if (persp) {
        const double u = c - s.camera.cx, v = s.camera.cy - r;
        cu = std::max(0.0, s.camera.focal * m[2] - u * m[0] - v * m[1]);
        tu = m[0], tv = -m[1];
      } else {
        cu = std::max(0.0, m[2]);
        tu = -m[0], tv = m[1];
      }
      const int nb[4][2] = {{r, c + 1}, {r, c - 1}, {r + 1, c}, {r - 1, c}};
      for (int d = 0; d < 4; ++d) {
        const int qr = nb[d][0], qc = nb[d][1];
        if (qr < 0 || qr >= height || qc < 0 || qc >= width || s.component[static_cast<size_t>(qr) * width + qc] < 0) continue;
        const int self = unknown[p], other = unknown[static_cast<size_t>(qr) * width + qc];
        const bool forward = d == 0 || d == 2;
        pixelEq[p].eq[d] = static_cast<int>(eqs.size());
        eqs.push_back({forward ? other : self, forward ? self : other, cu, d < 2 ? tu : tv});
      }
    }

  // The normal matrix's pattern (lower triangle), built once; each iteration refills the values.
  SpMat M(std::max(unknowns, 1), std::max(unknowns, 1));
  std::vector<long> diagonal;
  {
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(3 * eqs.size() + unknowns);
    for (int i = 0; i < unknowns; ++i) t.emplace_back(i, i, 0.0);
    for (const auto& e : eqs)
      if (e.a >= 0 && e.b >= 0) t.emplace_back(std::max(e.a, e.b), std::min(e.a, e.b), 0.0);
    M.setFromTriplets(t.begin(), t.end());
    M.makeCompressed();
    const double* base = M.valuePtr();
    for (int i = 0; i < unknowns; ++i) diagonal.push_back(&M.coeffRef(i, i) - base);
    for (auto& e : eqs) {
      if (e.a >= 0) e.aa = &M.coeffRef(e.a, e.a) - base;
      if (e.b >= 0) e.bb = &M.coeffRef(e.b, e.b) - base;
      if (e.a >= 0 && e.b >= 0) e.ab = &M.coeffRef(std::max(e.a, e.b), std::min(e.a, e.b)) - base;
    }
  }
  std::vector<double> w(eqs.size(), 0.5);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(std::max(unknowns, 1)), rhs(x.size());
  auto value = [&](int i) { return i >= 0 ? x[i] : 0.0; };
  auto energy = [&] {
    double e = 0;
    for (size_t k = 0; k < eqs.size(); ++k) {
      const double res = eqs[k].c * (value(eqs[k].a) - value(eqs[k].b)) - eqs[k].t;
      e += w[k] * res * res;
    }
    return e;
  };
  auto assemble = [&] {
    double* v = M.valuePtr();
    std::fill(v, v + M.nonZeros(), 0.0);
    rhs.setZero();
    for (size_t k = 0; k < eqs.size(); ++k) {
      const auto& e = eqs[k];
      const double wc2 = w[k] * e.c * e.c, wct = w[k] * e.c * e.t;
      if (e.aa >= 0) v[e.aa] += wc2, rhs[e.a] += wct;
      if (e.bb >= 0) v[e.bb] += wc2, rhs[e.b] -= wct;
      if (e.ab >= 0) v[e.ab] -= wc2;
    }
    // A pixel whose equations all have c = 0 (grazing normals only) would leave a zero pivot.
    for (const long d : diagonal)
      if (!(v[d] > 0)) v[d] = 1e-12;
  };

  // Cholesky on the fixed pattern: analysed once, factorised per solve.
  Eigen::SimplicialLDLT<SpMat, Eigen::Lower> ldlt;
  auto solve = [&] {
    assemble();
    if (s.iterations == 0) ldlt.analyzePattern(M);
    ldlt.factorize(M);
    if (ldlt.info() != Eigen::Success) throw Error("integrateNormals: the sparse factorisation failed");
    x = ldlt.solve(rhs);
    ++s.iterations;
  };
  // BiNI's loop: solve, reweight from the new surface, stop when the energy settles.
  // Components of one pixel each have no unknown (the pinned pixel is the whole component):
  // nothing to solve, and the empty matrix has no values to fill.
  double e = energy();
  for (int it = 0; unknowns > 0 && it < std::max(1, options.maxIterations); ++it) {
    solve();
    if (options.method != IntegrationMethod::Bilateral) break;
    for (size_t p = 0; p < plane; ++p)
      for (int axis = 0; axis < 2; ++axis) {
        const int fwd = pixelEq[p].eq[2 * axis], bwd = pixelEq[p].eq[2 * axis + 1];
        auto diff = [&](int k) { return k < 0 ? 0.0 : eqs[k].c * (value(eqs[k].a) - value(eqs[k].b)); };
        const double df = diff(fwd), db = diff(bwd);
        const double wf = sigmoid(options.k * (db * db - df * df));
        if (fwd >= 0) w[fwd] = wf;
        if (bwd >= 0) w[bwd] = 1 - wf;
      }
    const double previous = e;
    e = energy();
    if (!(previous > 0) || std::fabs(e - previous) / previous < options.tolerance) break;
  }

  // Offsets (orthographic: mean 0) or scales (perspective: median distance f) per component.
  std::vector<std::vector<double>> values(s.components);
  std::vector<double> level(plane, 0.0);
  for (size_t p = 0; p < plane; ++p)
    if (s.component[p] >= 0) level[p] = value(unknown[p]), values[s.component[p]].push_back(level[p]);
  std::vector<double> shift(s.components);
  for (int k = 0; k < s.components; ++k) {
    auto& v = values[k];
    if (persp) {
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      shift[k] = std::log(s.camera.focal) - v[v.size() / 2];
    } else {
      double sum = 0;
      for (double a : v) sum += a;
      shift[k] = -sum / v.size();
    }
  }
  s.z.assign(plane, std::numeric_limits<float>::quiet_NaN());
  for (size_t p = 0; p < plane; ++p) {
    if (s.component[p] < 0) continue;
    const double a = level[p] + shift[s.component[p]];
    s.z[p] = static_cast<float>(persp ? -std::exp(a) : a);
  }
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

}  // namespace clps::ps
