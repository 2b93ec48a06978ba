// The 3D sums over a cell's samples (best_fit.h): eight partial sums per
// quantity in GCC vector types, compiled for SSE2, AVX2 and AVX-512
// (target_clones.h). Sample k goes to partial sum k mod 8 (a last incomplete
// group is padded with samples whose terms are exact zeros) and the partials
// are combined as ((p0 + p1) + (p2 + p3)) + ((p4 + p5) + (p6 + p7)), so every
// copy, whatever its vector width, gives the same bits. In 2D a cell has a
// few dozen samples and the inlined loops of best_fit.h are faster.
#include "opd/best_fit.h"

#include <cstring>

#include "opd/target_clones.h"

namespace opd {
namespace {

#if defined(__GNUC__)
using Lanes = double __attribute__((vector_size(8 * sizeof(double))));
#else
#error "sample_sums.cpp needs GCC vector extensions (GCC or Clang)"
#endif

constexpr int kLanes = 8;

// By reference: a vector passed by value would change the calling convention
// between the copies (-Wpsabi).
inline void load(Lanes& v, const double* p) { std::memcpy(&v, p, sizeof v); }

inline double total(const Lanes& v) {
  return ((v[0] + v[1]) + (v[2] + v[3])) + ((v[4] + v[5]) + (v[6] + v[7]));
}

// The last count % kLanes samples, padded to kLanes with `pad` (a value that makes
// the sample's terms exact zeros) and weight 0.
struct Tail {
  double x[kLanes], y[kLanes], z[kLanes], weight[kLanes], f[kLanes];
  Tail(const double* px, const double* py, const double* pz, const double* pw, const double* pf, int first,
       int count, double cx, double cy, double cz, double pad_f) {
    for (int l = 0; l < kLanes; ++l) {
      const bool real = first + l < count;
      x[l] = real ? px[first + l] : cx;
      y[l] = real ? py[first + l] : cy;
      z[l] = real ? pz[first + l] : cz;
      weight[l] = real ? pw[first + l] : 0.0;
      f[l] = real ? pf[first + l] : pad_f;
    }
  }
};

struct FitLanes {
  Lanes s1{}, su{}, sv{}, st{}, suu{}, svu{}, svv{}, stu{}, stv{}, stt{}, sf{}, suf{}, svf{}, stf{};
  inline void add(const double* x, const double* y, const double* z, const double* weight, const double* f,
                  double cx, double cy, double cz, double s) {
    Lanes w, u, v, t, fk;
    load(w, weight);
    load(u, x);
    load(v, y);
    load(t, z);
    load(fk, f);
    u = (u - cx) * s;
    v = (v - cy) * s;
    t = (t - cz) * s;
    const Lanes wu = w * u, wv = w * v, wt = w * t;
    s1 += w;
    su += wu;
    sv += wv;
    st += wt;
    suu += wu * u;
    svu += wv * u;
    svv += wv * v;
    stu += wt * u;
    stv += wt * v;
    stt += wt * t;
    sf += w * fk;
    suf += wu * fk;
    svf += wv * fk;
    stf += wt * fk;
  }
};

}  // namespace

OPD_TARGET_CLONES void fit_sums3(const double* x, const double* y, const double* z, const double* weight,
                                 const double* f, int count, double cx, double cy, double cz, double s,
                                 double* sums) {
  FitLanes a;
  int k = 0;
  for (; k + kLanes <= count; k += kLanes) a.add(x + k, y + k, z + k, weight + k, f + k, cx, cy, cz, s);
  if (k < count) {
    const Tail t(x, y, z, weight, f, k, count, cx, cy, cz, 0.0);
    a.add(t.x, t.y, t.z, t.weight, t.f, cx, cy, cz, s);
  }
  const Lanes* lanes[14] = {&a.s1, &a.su, &a.sv, &a.st, &a.suu, &a.svu, &a.svv,
                            &a.stu, &a.stv, &a.stt, &a.sf, &a.suf, &a.svf, &a.stf};
  for (int q = 0; q < 14; ++q) sums[q] = total(*lanes[q]);
}

OPD_TARGET_CLONES double squared_error_sum3(const double* x, const double* y, const double* z,
                                            const double* weight, const double* f, int count, double cx,
                                            double cy, double cz, double value, double gx, double gy,
                                            double gz) {
  Lanes sum{};
  const auto add = [&](const double* px, const double* py, const double* pz, const double* pw, const double* pf) {
    Lanes vx, vy, vz, vw, vf;
    load(vx, px);
    load(vy, py);
    load(vz, pz);
    load(vw, pw);
    load(vf, pf);
    const Lanes r = vf - (value + (gx * (vx - cx) + gy * (vy - cy) + gz * (vz - cz)));
    sum += vw * r * r;
  };
  int k = 0;
  for (; k + kLanes <= count; k += kLanes) add(x + k, y + k, z + k, weight + k, f + k);
  if (k < count) {
    const Tail t(x, y, z, weight, f, k, count, cx, cy, cz, value);  // f = value at the centre: r = 0
    add(t.x, t.y, t.z, t.weight, t.f);
  }
  return total(sum);
}

}  // namespace opd
