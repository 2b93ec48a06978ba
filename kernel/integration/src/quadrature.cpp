// Quadrature tables and generators; see opd/quadrature.h.
//
// Points per rule, by requested degree (a request is served by the cheapest
// rule of at least that degree):
//
//   triangle                                  tetrahedron
//   degree  points  rule                      degree  points  rule
//   0-1      1      centroid                  0-1      1      centroid
//   2        3      Strang-Fix                2        4      Hammer-Stroud / Keast
//   3-4      6      Strang-Fix / Dunavant 4   3        8      Witherden-Vincent
//   5        7      Radon / Dunavant 5        4-5     14      Walkington / Stroud (WV)
//   6       12      Dunavant 6                6       24      Keast 6
//   7       15      Witherden-Vincent         7       35      Witherden-Vincent
//   8       16      Dunavant 8                8       46      Witherden-Vincent
//   9       19      Dunavant 9                9-10    81      Witherden-Vincent
//   10      25      Witherden-Vincent         11+     m^3     conical product, m = degree/2 + 1
//   11      28      Witherden-Vincent                 (11: 216, 12-13: 343, 14-15: 512, ...)
//   12      33      Witherden-Vincent
//   13      37      Witherden-Vincent         segment: n-point Gauss-Legendre, degree 2n - 1
//   14      42      Witherden-Vincent
//   15      49      Witherden-Vincent
//   16-17   60      Witherden-Vincent
//   18      67      Witherden-Vincent
//   19      73      Witherden-Vincent
//   20      79      Witherden-Vincent
//   21+     m^2     conical product, m = degree/2 + 1 (21: 121, 22-23: 144, ...)
//
// Tables: F. D. Witherden and P. E. Vincent, "On the identification of
// symmetric quadrature rules for finite element methods", Comput. Math. Appl.
// 69 (2015) 1232-1241, as distributed (to 38 digits) with PyFR
// (pyfr/quadrules/{tri,tet}/witherden-vincent-*.txt). Where an older name is
// given, the Witherden-Vincent rule is that classical rule (same orbits,
// points and weights). Every table entry was re-checked in 45-digit
// arithmetic against the closed-form monomial integrals before rounding to
// double. Rules skipped on purpose, because they put points on or all but on
// the boundary: the 55-point degree-16 triangle rule (an orbit at the edge
// midpoints), the 59-point degree-9 tetrahedron rule (an orbit 6e-10 from the
// vertices), and Witherden's later 79-point degree-10 and 96-point degree-11
// tetrahedron rules (orbits 1e-9 from edge midpoints, 5e-17 from a face).
// Keast's 11-point degree-4 tetrahedron rule is skipped for its negative
// weight, Gatermann's 12-point degree-7 triangle rule because it is only
// rotation-symmetric.
//
// Conical product (A. H. Stroud, "Approximate calculation of multiple
// integrals", 1971): the simplex is the image of the unit square / cube under
// the collapse a = u, b = v (1-u), c = w (1-u)(1-v), whose Jacobian
// (1-u) (resp. (1-u)^2 (1-v)) is absorbed into Gauss-Jacobi weights in u and
// v; Gauss-Legendre in the last direction. m points per direction give degree
// 2m - 1 with m^2 (m^3) positive-weight interior points: 1.5 to 3 times the
// points of a good symmetric rule, which is why the tables come first.
#include "opd/quadrature.h"
#include "opd/quadrature_families.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

namespace opd {
namespace {

constexpr int kMaxGaussLegendrePoints = 64;
constexpr int kMaxTriangleDegree = 50;
constexpr int kMaxTetrahedronDegree = 30;

// ---------------------------------------------------------------------------
// Gauss-Jacobi / Gauss-Legendre by Newton's method.

// Nodes of the n-point Gauss-Jacobi rule for the weight (1-x)^alpha on
// [-1, 1], found as angles, x = cos(theta), so that on [0, 1] (t = (1+x)/2)
// both t = cos^2(theta/2) and 1 - t = sin^2(theta/2) keep their relative
// accuracy; 1 - t is what a conical product multiplies by next to its
// collapsed vertex. The work is done in long double (64-bit mantissa on x86
// and 113-bit on aarch64 Linux): in double, rounding x = cos(theta) next to
// +-1 costs the end nodes and weights up to ~1e-13 relative at 64 points;
// in long double they come out correctly rounded or within an ulp or two.
// Where long double is double (MSVC) the rules are still exact to ~1e-16
// absolute, just not to the last bits relative at the ends.
struct JacobiNodes {
  std::vector<double> t, one_minus_t, weight;  // weight: for (alpha+1)(1-t)^alpha on [0,1]
};

using Extended = long double;

// P_n^(alpha,0)(x) by the three-term recurrence, together with
// (1 - x^2) dP_n/dx, which stays finite near x = +-1.
void jacobi_value(int n, Extended alpha, Extended x, Extended& p, Extended& one_minus_x2_dp) {
  assert(n >= 1);
  Extended p0 = 1, p1 = ((alpha + 2) * x + alpha) / 2;
  for (int k = 2; k <= n; ++k) {
    const Extended s = 2 * k + alpha;
    const Extended p2 = ((s - 1) * (s * (s - 2) * x + alpha * alpha) * p1 - 2 * (k + alpha - 1) * (k - 1) * s * p0) /
                        (2 * k * (k + alpha) * (s - 2));
    p0 = p1;
    p1 = p2;
  }
  p = p1;
  const Extended s = 2 * n + alpha;
  one_minus_x2_dp = (n * (alpha - s * x) * p1 + 2 * (n + alpha) * n * p0) / s;
}

JacobiNodes jacobi_nodes(int n, int alpha) {
  assert(n >= 1 && alpha >= 0);
  const Extended pi = std::acos(Extended(-1));
  const Extended tolerance = 4 * std::numeric_limits<Extended>::epsilon();
  JacobiNodes nodes;
  nodes.t.resize(n);
  nodes.one_minus_t.resize(n);
  nodes.weight.resize(n);
  for (int k = 1; k <= n; ++k) {
    // Near x = 1, P_n^(alpha,0)(cos theta) behaves like the Bessel function
    // J_alpha(N theta) with N = n + (alpha+1)/2; McMahon's estimate of its
    // k-th zero starts Newton close enough to converge to the k-th root
    // (the tests check that n distinct roots come out, for every n and alpha).
    Extended theta = (k + Extended(alpha) / 2 - Extended(0.25)) * pi / (n + Extended(alpha + 1) / 2);
    Extended p = 0, d = 0;
    for (int iteration = 0; iteration < 100; ++iteration) {
      jacobi_value(n, alpha, std::cos(theta), p, d);
      // d/dtheta P_n(cos theta) = -sin(theta) P_n' = -d / sin(theta).
      const Extended step = p * std::sin(theta) / d;
      theta += step;
      if (std::abs(step) <= tolerance * theta) break;
    }
    jacobi_value(n, alpha, std::cos(theta), p, d);
    const Extended sin_theta = std::sin(theta), cos_half = std::cos(theta / 2), sin_half = std::sin(theta / 2);
    const int q = n - k;  // k = 1 is the largest x, i.e. the largest t
    nodes.t[q] = double(cos_half * cos_half);
    nodes.one_minus_t[q] = double(sin_half * sin_half);
    // Christoffel weight 2^(alpha+1) / ((1-x^2) P_n'(x)^2) on [-1, 1] for
    // (1-x)^alpha, mapped to [0, 1] and normalised to the density.
    nodes.weight[q] = double((alpha + 1) * sin_theta * sin_theta / (d * d));
  }
  for (int q = 1; q < n; ++q) assert(nodes.t[q - 1] < nodes.t[q]);  // n distinct roots found
  return nodes;
}

// ---------------------------------------------------------------------------
// Tabled symmetric rules, stored as orbits.
//
// An orbit is a weight (per point, the rule's weights summing to 1) and the
// sorted barycentric coordinates of one of its points; the orbit is every
// distinct permutation of those coordinates (1, 3 or 6 points on a
// triangle; 1, 4, 6, 12 or 24 on a tetrahedron). Equal coordinates are equal
// literals, so std::next_permutation enumerates each point exactly once.
// Point (l0, l1, l2[, l3]) is v0 + l1 (v1-v0) + l2 (v2-v0) [+ l3 (v3-v0)].

struct TriangleOrbit {
  double weight;
  std::array<double, 3> barycentric;
};
struct TetrahedronOrbit {
  double weight;
  std::array<double, 4> barycentric;
};

// degree 1, 1 point: centroid
constexpr TriangleOrbit kTriangleDegree1[] = {
    {1.0, {0.3333333333333333, 0.3333333333333333, 0.3333333333333333}},
};
// degree 2, 3 points: Strang-Fix
constexpr TriangleOrbit kTriangleDegree2[] = {
    {0.3333333333333333, {0.16666666666666666, 0.16666666666666666, 0.6666666666666666}},
};
// degree 4, 6 points: Strang-Fix / Dunavant
constexpr TriangleOrbit kTriangleDegree4[] = {
    {0.22338158967801147, {0.10810301816807023, 0.4459484909159649, 0.4459484909159649}},
    {0.10995174365532187, {0.09157621350977074, 0.09157621350977074, 0.8168475729804585}},
};
// degree 5, 7 points: Radon / Dunavant
constexpr TriangleOrbit kTriangleDegree5[] = {
    {0.225, {0.3333333333333333, 0.3333333333333333, 0.3333333333333333}},
    {0.12593918054482714, {0.10128650732345634, 0.10128650732345634, 0.7974269853530873}},
    {0.1323941527885062, {0.05971587178976982, 0.4701420641051151, 0.4701420641051151}},
};
// degree 6, 12 points: Dunavant
constexpr TriangleOrbit kTriangleDegree6[] = {
    {0.05084490637020682, {0.06308901449150223, 0.06308901449150223, 0.8738219710169955}},
    {0.11678627572637937, {0.24928674517091043, 0.24928674517091043, 0.5014265096581791}},
    {0.08285107561837357, {0.053145049844816945, 0.3103524510337844, 0.6365024991213987}},
};
// degree 7, 15 points: Witherden-Vincent
constexpr TriangleOrbit kTriangleDegree7[] = {
    {0.01654505011079213, {0.03373064855458785, 0.03373064855458785, 0.9325387028908243}},
    {0.12794417123015558, {0.24157738259540357, 0.24157738259540357, 0.5168452348091929}},
    {0.07708664618598607, {0.05138061499056353, 0.4743096925047182, 0.4743096925047182}},
    {0.05587873290319978, {0.04703664465259523, 0.1986833147973516, 0.7542800405500532}},
};
// degree 8, 16 points: Dunavant
constexpr TriangleOrbit kTriangleDegree8[] = {
    {0.14431560767778717, {0.3333333333333333, 0.3333333333333333, 0.3333333333333333}},
    {0.09509163426728462, {0.0814148234145537, 0.4592925882927232, 0.4592925882927232}},
    {0.10321737053471824, {0.1705693077517602, 0.1705693077517602, 0.6588613844964796}},
    {0.03245849762319808, {0.05054722831703098, 0.05054722831703098, 0.8989055433659381}},
    {0.027230314174434993, {0.008394777409957605, 0.2631128296346381, 0.7284923929554042}},
};
// degree 9, 19 points: Dunavant
constexpr TriangleOrbit kTriangleDegree9[] = {
    {0.09713579628279884, {0.3333333333333333, 0.3333333333333333, 0.3333333333333333}},
    {0.07782754100477428, {0.12582081701412673, 0.43708959149293664, 0.43708959149293664}},
    {0.07964773892721025, {0.18820353561903272, 0.18820353561903272, 0.6235929287619345}},
    {0.03133470022713907, {0.020634961602524746, 0.4896825191987376, 0.4896825191987376}},
    {0.02557767565869803, {0.04472951339445271, 0.04472951339445271, 0.9105409732110946}},
    {0.043283539377289376, {0.036838412054736286, 0.2219629891607657, 0.741198598784498}},
};
// degree 10, 25 points: Witherden-Vincent
constexpr TriangleOrbit kTriangleDegree10[] = {
    {0.08174332914628597, {0.3333333333333333, 0.3333333333333333, 0.3333333333333333}},
    {0.013352968813149567, {0.03205537321694351, 0.03205537321694351, 0.935889253566113}},
    {0.04595796360474473, {0.14216110105656438, 0.14216110105656438, 0.7156777978868712}},
    {0.06390490639642404, {0.14813288578382056, 0.32181299528883545, 0.530054118927344}},
    {0.03418464816295943, {0.02961988948872977, 0.36914678182781097, 0.6012333286834592}},
    {0.025297757707288385, {0.02836766533993844, 0.1637017337371825, 0.807930600922879}},
};
// degree 11, 28 points: Witherden-Vincent
constexpr TriangleOrbit kTriangleDegree11[] = {
    {0.08576117973222422, {0.3333333333333333, 0.3333333333333333, 0.3333333333333333}},
    {0.010431870512894697, {0.02848541761437191, 0.02848541761437191, 0.9430291647712562}},
    {0.07051568411171658, {0.21021995670317825, 0.21021995670317825, 0.5795600865936434}},
    {0.03863075923701932, {0.10263548271224643, 0.10263548271224643, 0.7947290345755071}},
    {0.01660627305458537, {0.008216198068218173, 0.4958919009658909, 0.4958919009658909}},
    {0.0673161540794683, {0.12306814647129562, 0.4384659267643522, 0.4384659267643522}},
    {0.010290289572953278, {0.007325427686064452, 0.14932478865208237, 0.8433497836618532}},
    {0.040332476640500554, {0.04601050016542996, 0.2895811256377058, 0.6644083741968642}},
};
// degree 12, 33 points: Witherden-Vincent
constexpr TriangleOrbit kTriangleDegree12[] = {
    {0.02426683808145203, {0.023592498108916896, 0.4882037509455415, 0.4882037509455415}},
    {0.028486052068877544, {0.1092578276593543, 0.1092578276593543, 0.7814843446812915}},
    {0.06254121319590276, {0.2714625070149261, 0.2714625070149261, 0.45707498597014784}},
    {0.007931642509973639, {0.024646363436335594, 0.024646363436335594, 0.9507072731273288}},
    {0.04991833492806094, {0.11977670268281378, 0.4401116486585931, 0.4401116486585931}},
    {0.02178358503860756, {0.02303415635526714, 0.29165567973834094, 0.6853101639063919}},
    {0.04322736365941421, {0.11629601967792659, 0.25545422863851736, 0.628249751683556}},
    {0.015083677576511438, {0.02138249025617059, 0.12727971723358936, 0.85133779251024}},
};
// degree 13, 37 points: Witherden-Vincent
constexpr TriangleOrbit kTriangleDegree13[] = {
    {0.06796003658683164, {0.3333333333333333, 0.3333333333333333, 0.3333333333333333}},
    {0.02399440192889473, {0.0218461070949213, 0.48907694645253935, 0.48907694645253935}},
    {0.05827848511919998, {0.2213722862918329, 0.2213722862918329, 0.5572554274163342}},
    {0.05560196753045333, {0.14611717148039918, 0.4269414142598004, 0.4269414142598004}},
    {0.006052337103539172, {0.021509681108843184, 0.021509681108843184, 0.9569806377823137}},
    {0.02417903981159382, {0.08789548303219732, 0.16359740106785048, 0.7485071158999522}},
    {0.014965401105165668, {0.02437018690109383, 0.11092204280346339, 0.8647077702954428}},
    {0.03464127614084837, {0.06801224355420665, 0.3084417608921178, 0.6235459955536756}},
    {0.009590681003543263, {0.0051263891023823685, 0.27251581777342965, 0.722357793124188}},
};
// degree 14, 42 points: Witherden-Vincent
constexpr TriangleOrbit kTriangleDegree14[] = {
    {0.042162588736993016, {0.17720553241254344, 0.17720553241254344, 0.6455889351749131}},
    {0.03278835354412535, {0.16471056131909215, 0.41764471934045394, 0.41764471934045394}},
    {0.014433699669776668, {0.0617998830908726, 0.0617998830908726, 0.8764002338182548}},
    {0.02188358136942889, {0.02207217927564272, 0.4889639103621786, 0.4889639103621786}},
    {0.051774104507291585, {0.27347752830883865, 0.27347752830883865, 0.4530449433823227}},
    {0.004923403602400082, {0.019390961248701048, 0.019390961248701048, 0.9612180775025979}},
    {0.01443630811353384, {0.01464695005565441, 0.29837288213625773, 0.6869801678080878}},
    {0.024665753212563674, {0.05712475740364794, 0.17226668782135557, 0.7706085547749965}},
    {0.038571510787060684, {0.09291624935697182, 0.336861459796345, 0.5702222908466832}},
    {0.005010228838500672, {0.001268330932872025, 0.11897449769695685, 0.8797571713701712}},
};
// degree 15, 49 points: Witherden-Vincent
constexpr TriangleOrbit kTriangleDegree15[] = {
    {0.04433538738218407, {0.3333333333333333, 0.3333333333333333, 0.3333333333333333}},
    {0.042713781571460566, {0.18927557173204904, 0.4053622141339755, 0.4053622141339755}},
    {0.016444737562625163, {0.07017355289998602, 0.07017355289998602, 0.859652894200028}},
    {0.017396148000763414, {0.05165863712396042, 0.47417068143801977, 0.47417068143801977}},
    {0.04678336172870963, {0.2263787134203496, 0.2263787134203496, 0.5472425731593008}},
    {0.009573846182460086, {0.010006086461747632, 0.4949969567691262, 0.4949969567691262}},
    {0.0029607746379053754, {0.015811726250988645, 0.015811726250988645, 0.9683765474980227}},
    {0.015602572830575964, {0.01837611238568109, 0.3146482428124508, 0.6669756448018681}},
    {0.004029853372018099, {0.009139237037308396, 0.07094860523645553, 0.919912157726236}},
    {0.028720586925201342, {0.09424205359215536, 0.19053558947639393, 0.7152223569314508}},
    {0.011672621181575846, {0.018638713728166376, 0.16806864522241435, 0.8132926410494192}},
    {0.031315476284969286, {0.09579672364760859, 0.33895061147527716, 0.5652526648771142}},
};
// degree 17, 60 points: Witherden-Vincent
constexpr TriangleOrbit kTriangleDegree17[] = {
    {0.027310926528102106, {0.1657931112768016, 0.4171034443615992, 0.4171034443615992}},
    {0.002773887577637642, {0.014755491660753954, 0.014755491660753954, 0.9704890166784921}},
    {0.025019450950497357, {0.06880425676221939, 0.4655978716188903, 0.4655978716188903}},
    {0.026312630588017985, {0.18035811626637063, 0.18035811626637063, 0.6392837674672588}},
    {0.012459000802305442, {0.06665406347959693, 0.06665406347959693, 0.8666918730408062}},
    {0.03771623715279528, {0.28570650243658663, 0.28570650243658663, 0.42858699512682674}},
    {0.007978300205929593, {0.0160176423621193, 0.15919228747279268, 0.824790070165088}},
    {0.022487772546691067, {0.0673493778673612, 0.3062815917461865, 0.6263690303864523}},
    {0.010398439955839537, {0.013229672760086894, 0.41547545929522905, 0.5712948679446841}},
    {0.02055789832045452, {0.07804234056828242, 0.16872251349525946, 0.7532351459364581}},
    {0.008692214501001192, {0.013135870834002694, 0.2717918700553548, 0.7150722591106424}},
    {0.004584348401735867, {0.011575175903180615, 0.07250547079900242, 0.9159193532978169}},
    {0.02617162593533699, {0.1575054779268699, 0.29921894247697034, 0.5432755795961598}},
};
// degree 18, 67 points: Witherden-Vincent
constexpr TriangleOrbit kTriangleDegree18[] = {
    {0.03635573530142667, {0.3333333333333333, 0.3333333333333333, 0.3333333333333333}},
    {0.033304470033390134, {0.20008874386484754, 0.39995562806757623, 0.39995562806757623}},
    {0.012046647633999711, {0.024839396850260875, 0.48758030157486953, 0.48758030157486953}},
    {0.018949171506778866, {0.07638098718710154, 0.46180950640644924, 0.46180950640644924}},
    {0.03647508940894364, {0.24226470251427196, 0.24226470251427196, 0.5154705949714561}},
    {0.0071293260197189704, {0.038830256088685594, 0.038830256088685594, 0.9223394878226288}},
    {0.016559159952003247, {0.0919477421216432, 0.0919477421216432, 0.8161045157567136}},
    {0.013759616234942205, {0.04580491585986078, 0.183822707925464, 0.7703723762146752}},
    {0.02378191090015283, {0.12269675737192755, 0.20634925743383795, 0.6709539851942345}},
    {0.004530534502257065, {0.0038976110334733825, 0.3956834343322697, 0.6004189546342569}},
    {0.006840110119607182, {0.013462016741444989, 0.10819579379103329, 0.8783421894675217}},
    {0.017747489102020404, {0.040260283469908065, 0.31975162452537736, 0.6399880920047146}},
    {0.005010660874579722, {0.005298335186609765, 0.23577218495819174, 0.7589294798551985}},
    {0.0012229481269610898, {0.000548360042042319, 0.027090910995162015, 0.9723607289627957}},
    {0.02548217531182444, {0.12058769516392465, 0.33349352944988075, 0.5459187753861946}},
};
// degree 19, 73 points: Witherden-Vincent
constexpr TriangleOrbit kTriangleDegree19[] = {
    {0.03446939770401233, {0.3333333333333333, 0.3333333333333333, 0.3333333333333333}},
    {0.007109256597798131, {0.05252389035120897, 0.05252389035120897, 0.8949522192975821}},
    {0.010321755142944282, {0.014974649917326261, 0.4925126750413369, 0.4925126750413369}},
    {0.0152343510930183, {0.11144887332302138, 0.11144887332302138, 0.7771022533539572}},
    {0.022983590026741607, {0.08161159792091269, 0.45919420103954367, 0.45919420103954367}},
    {0.03153753489315497, {0.1920605548961976, 0.4039697225519012, 0.4039697225519012}},
    {0.024651914848190855, {0.17817010478176432, 0.17817010478176432, 0.6436597904364714}},
    {0.0017653227764428477, {0.011639461183789447, 0.011639461183789447, 0.9767210776324211}},
    {0.031753019366003075, {0.2551616329136077, 0.2551616329136077, 0.4896767341727846}},
    {0.009695484486855047, {0.03914585933169222, 0.13069767626803241, 0.8301564644002754}},
    {0.026346321977390733, {0.12931256447015782, 0.31131762980954125, 0.5593698057203009}},
    {0.0032820765518358193, {0.0020689258966048074, 0.36461778097461106, 0.6333132931287841}},
    {0.01810794493121245, {0.07456029460162668, 0.22143488543233122, 0.7040048199660421}},
    {0.0029263151034702004, {0.005007288257354491, 0.1424257573657563, 0.8525669543768892}},
    {0.016102162764024108, {0.04088801119601688, 0.35402800973527515, 0.6050839790687079}},
    {0.008455887499536496, {0.014924052081984072, 0.24189457896057956, 0.7431813689574364}},
    {0.003327201362859388, {0.009776025800888155, 0.0600862753223067, 0.9301376988768052}},
};
// degree 20, 79 points: Witherden-Vincent
constexpr TriangleOrbit kTriangleDegree20[] = {
    {0.027820221402906232, {0.3333333333333333, 0.3333333333333333, 0.3333333333333333}},
    {0.028166402615040494, {0.2545792676733391, 0.2545792676733391, 0.4908414646533218}},
    {0.0015976815821332397, {0.010976141028397763, 0.010976141028397763, 0.9780477179432044}},
    {0.015660461552149067, {0.1093835967117146, 0.1093835967117146, 0.7812328065765708}},
    {0.01834692594850583, {0.18629499774454095, 0.18629499774454095, 0.6274100045109181}},
    {0.018904799866464896, {0.10889788608815038, 0.44555105695592484, 0.44555105695592484}},
    {0.004322550821331155, {0.037310880598884696, 0.037310880598884696, 0.9253782388022306}},
    {0.027576101258140917, {0.2131493043658003, 0.39342534781709987, 0.39342534781709987}},
    {0.014203650606816881, {0.047508776919001974, 0.476245611540499, 0.476245611540499}},
    {0.004405794837116995, {0.0075707805046965285, 0.15913370765706722, 0.8332955118382362}},
    {0.01197279715790938, {0.04656036490766432, 0.19851813222878817, 0.7549215028635475}},
    {0.002259739204251731, {0.0048549376076237535, 0.06409058560843406, 0.9310544767839422}},
    {0.017334451134438666, {0.05498747914298681, 0.3331348173095875, 0.6118777035474257}},
    {0.008291423055227716, {0.03836368477537459, 0.09995229628813866, 0.8616840189364867}},
    {0.01544521564419846, {0.10622720472027004, 0.2156070573900944, 0.6781657378896355}},
    {0.007391363000510596, {0.00983154829280256, 0.42002375881622406, 0.5701446928909734}},
    {0.023383491463655474, {0.1398080719917999, 0.317860123835772, 0.5423318041724281}},
    {0.00715640047691537, {0.010737212856011088, 0.2805814114236652, 0.7086813757203236}},
};
// degree 1, 1 point: centroid
constexpr TetrahedronOrbit kTetrahedronDegree1[] = {
    {1.0, {0.25, 0.25, 0.25, 0.25}},
};
// degree 2, 4 points: Hammer-Stroud / Keast
constexpr TetrahedronOrbit kTetrahedronDegree2[] = {
    {0.25, {0.1381966011250105, 0.1381966011250105, 0.1381966011250105, 0.5854101966249684}},
};
// degree 3, 8 points: Witherden-Vincent
constexpr TetrahedronOrbit kTetrahedronDegree3[] = {
    {0.13621784253708735, {0.01551009245085494, 0.3281633025163817, 0.3281633025163817, 0.3281633025163817}},
    {0.11378215746291265, {0.10804724989842861, 0.10804724989842861, 0.10804724989842861, 0.6758582503047141}},
};
// degree 5, 14 points: Walkington
constexpr TetrahedronOrbit kTetrahedronDegree5[] = {
    {0.11268792571801585, {0.06734224221009817, 0.3108859192633006, 0.3108859192633006, 0.3108859192633006}},
    {0.07349304311636196, {0.09273525031089122, 0.09273525031089122, 0.09273525031089122, 0.7217942490673264}},
    {0.042546020777081466, {0.04550370412564965, 0.04550370412564965, 0.45449629587435036, 0.45449629587435036}},
};
// degree 6, 24 points: Keast
constexpr TetrahedronOrbit kTetrahedronDegree6[] = {
    {0.010077211055320643, {0.04067395853461135, 0.04067395853461135, 0.04067395853461135, 0.877978124396166}},
    {0.055357181543654724, {0.03298632957317347, 0.3223378901422755, 0.3223378901422755, 0.3223378901422755}},
    {0.039922750258167494, {0.21460287125915203, 0.21460287125915203, 0.21460287125915203, 0.3561913862225439}},
    {0.048214285714285716, {0.06366100187501753, 0.06366100187501753, 0.2696723314583158, 0.6030056647916492}},
};
// degree 7, 35 points: Witherden-Vincent
constexpr TetrahedronOrbit kTetrahedronDegree7[] = {
    {0.09548528946413085, {0.25, 0.25, 0.25, 0.25}},
    {0.04232958120996703, {0.0528965506653916, 0.3157011497782028, 0.3157011497782028, 0.3157011497782028}},
    {0.03189692783285758, {0.05048982259839637, 0.05048982259839637, 0.44951017740160365, 0.44951017740160365}},
    {0.03720713072833462, {0.047160700360997884, 0.18883383102600104, 0.18883383102600104, 0.5751716375870001}},
    {0.008110770829903342, {0.021265472541483248, 0.021265472541483248, 0.14663881381848495, 0.8108302410985485}},
};
// degree 8, 46 points: Witherden-Vincent
constexpr TetrahedronOrbit kTetrahedronDegree8[] = {
    {0.02642665090840883, {0.10795272496221085, 0.10795272496221085, 0.10795272496221085, 0.6761418251133674}},
    {0.05203174756373853, {0.18510948778258657, 0.18510948778258657, 0.18510948778258657, 0.4446715366522403}},
    {0.0075252561535402, {0.04231654368476728, 0.04231654368476728, 0.04231654368476728, 0.8730503689456982}},
    {0.0417637828569349, {0.057454872627883014, 0.314181709124039, 0.314181709124039, 0.314181709124039}},
    {0.036280930261308825, {0.0644086714161698, 0.0644086714161698, 0.4355913285838302, 0.4355913285838302}},
    {0.0071569028908444335, {0.021433930127130574, 0.021433930127130574, 0.23966807631943052, 0.7174640634263083}},
    {0.015453486150960335, {0.007923953945797353, 0.20413933387602912, 0.20413933387602912, 0.5837973783021444}},
};
// degree 10, 81 points: Witherden-Vincent
constexpr TetrahedronOrbit kTetrahedronDegree10[] = {
    {0.047399773556020736, {0.25, 0.25, 0.25, 0.25}},
    {0.0269370599922687, {0.06324979391443405, 0.3122500686951886, 0.3122500686951886, 0.3122500686951886}},
    {0.009869159716793384, {0.11430965385734615, 0.11430965385734615, 0.11430965385734615, 0.6570710384279616}},
    {0.011393881220195232, {0.01365249594245796, 0.16548602561961104, 0.4104307392189655, 0.4104307392189655}},
    {0.0003619443443392536, {0.006138008824790748, 0.006138008824790748, 0.04473521500521364, 0.9429887673452049}},
    {0.025739731980456072, {0.12105018114558942, 0.12105018114558942, 0.2807092578045408, 0.47719037990428037}},
    {0.010135871679755793, {0.03277946821644267, 0.03277946821644267, 0.3401847940871076, 0.594256269480007}},
    {0.006576147277035904, {0.03248528156482305, 0.03248528156482305, 0.13385215221200952, 0.8011772846583444}},
    {0.012907035798861991, {0.02196947015675594, 0.174979342183939, 0.174979342183939, 0.628071845475366}},
};

template <class Orbit>
void append_orbits(SimplexRule& rule, const Orbit* orbits, std::size_t count) {
  for (std::size_t o = 0; o < count; ++o) {
    auto bary = orbits[o].barycentric;
    std::sort(bary.begin(), bary.end());
    do {
      rule.a.push_back(bary[1]);
      rule.b.push_back(bary[2]);
      if (bary.size() == 4) rule.c.push_back(bary[3]);
      rule.weight.push_back(orbits[o].weight);
    } while (std::next_permutation(bary.begin(), bary.end()));
  }
}

template <class Orbit, std::size_t N>
SimplexRule tabled_rule(int degree, const Orbit (&orbits)[N]) {
  SimplexRule rule;
  rule.degree = degree;
  append_orbits(rule, orbits, N);
  return rule;
}

// Rules for every degree up to the largest tabled one: `rules` in increasing
// degree (and size), `by_degree[d]` the index of the cheapest with degree >= d.
struct TabledFamily {
  std::vector<SimplexRule> rules;
  std::vector<int> by_degree;
  int max_degree() const { return int(by_degree.size()) - 1; }
};

TabledFamily index_family(std::vector<SimplexRule> rules) {
  TabledFamily family;
  for (std::size_t r = 0; r < rules.size(); ++r) {
    assert(r == 0 || (rules[r].degree > rules[r - 1].degree && rules[r].size() > rules[r - 1].size()));
    while (family.max_degree() < rules[r].degree) family.by_degree.push_back(int(r));
  }
  family.rules = std::move(rules);
  return family;
}

const TabledFamily& tabled_triangles() {
  static const TabledFamily family = index_family({
      tabled_rule(1, kTriangleDegree1),
      tabled_rule(2, kTriangleDegree2),
      tabled_rule(4, kTriangleDegree4),
      tabled_rule(5, kTriangleDegree5),
      tabled_rule(6, kTriangleDegree6),
      tabled_rule(7, kTriangleDegree7),
      tabled_rule(8, kTriangleDegree8),
      tabled_rule(9, kTriangleDegree9),
      tabled_rule(10, kTriangleDegree10),
      tabled_rule(11, kTriangleDegree11),
      tabled_rule(12, kTriangleDegree12),
      tabled_rule(13, kTriangleDegree13),
      tabled_rule(14, kTriangleDegree14),
      tabled_rule(15, kTriangleDegree15),
      tabled_rule(17, kTriangleDegree17),
      tabled_rule(18, kTriangleDegree18),
      tabled_rule(19, kTriangleDegree19),
      tabled_rule(20, kTriangleDegree20),
  });
  return family;
}

const TabledFamily& tabled_tetrahedra() {
  static const TabledFamily family = index_family({
      tabled_rule(1, kTetrahedronDegree1),
      tabled_rule(2, kTetrahedronDegree2),
      tabled_rule(3, kTetrahedronDegree3),
      tabled_rule(5, kTetrahedronDegree5),
      tabled_rule(6, kTetrahedronDegree6),
      tabled_rule(7, kTetrahedronDegree7),
      tabled_rule(8, kTetrahedronDegree8),
      tabled_rule(10, kTetrahedronDegree10),
  });
  return family;
}

// The conical product with m points per direction has degree 2m - 1, so
// degree d needs m = ceil((d+1)/2) = d/2 + 1.
int conical_points_for(int degree) { return degree / 2 + 1; }

// Conical product rules for every degree from the one above the tables to
// max_degree; entry i has conical_points_for(first_degree) + i points per direction.
std::vector<SimplexRule> conical_family(int first_degree, int max_degree, SimplexRule (*build)(int)) {
  std::vector<SimplexRule> rules;
  for (int m = conical_points_for(first_degree); m <= conical_points_for(max_degree); ++m) rules.push_back(build(m));
  return rules;
}

[[noreturn]] void bad_argument(const char* function, const char* what, int value, int lo, int hi) {
  throw std::invalid_argument(std::string("opd::") + function + ": " + what + " " + std::to_string(value) +
                              " is not supported (supported: " + std::to_string(lo) + ".." +
                              std::to_string(hi) + ")");
}

}  // namespace


SegmentRule gauss_jacobi(int points, int alpha) {
  if (points < 1 || points > kMaxGaussLegendrePoints)
    bad_argument("gauss_jacobi", "point count", points, 1, kMaxGaussLegendrePoints);
  if (alpha < 0 || alpha > 2) bad_argument("gauss_jacobi", "alpha", alpha, 0, 2);
  JacobiNodes nodes = jacobi_nodes(points, alpha);
  SegmentRule rule;
  rule.degree = 2 * points - 1;
  rule.t = std::move(nodes.t);
  rule.weight = std::move(nodes.weight);
  return rule;
}

SimplexRule conical_triangle_rule(int points) {
  if (points < 1 || points > kMaxGaussLegendrePoints)
    bad_argument("conical_triangle_rule", "point count", points, 1, kMaxGaussLegendrePoints);
  const JacobiNodes u = jacobi_nodes(points, 1), v = jacobi_nodes(points, 0);
  SimplexRule rule;
  rule.degree = 2 * points - 1;
  for (int i = 0; i < points; ++i)
    for (int j = 0; j < points; ++j) {
      rule.a.push_back(u.t[i]);
      rule.b.push_back(v.t[j] * u.one_minus_t[i]);
      rule.weight.push_back(u.weight[i] * v.weight[j]);
    }
  return rule;
}

SimplexRule conical_tetrahedron_rule(int points) {
  if (points < 1 || points > kMaxGaussLegendrePoints)
    bad_argument("conical_tetrahedron_rule", "point count", points, 1, kMaxGaussLegendrePoints);
  const JacobiNodes u = jacobi_nodes(points, 2), v = jacobi_nodes(points, 1), w = jacobi_nodes(points, 0);
  SimplexRule rule;
  rule.degree = 2 * points - 1;
  for (int i = 0; i < points; ++i)
    for (int j = 0; j < points; ++j)
      for (int k = 0; k < points; ++k) {
        rule.a.push_back(u.t[i]);
        rule.b.push_back(v.t[j] * u.one_minus_t[i]);
        rule.c.push_back(w.t[k] * u.one_minus_t[i] * v.one_minus_t[j]);
        rule.weight.push_back(u.weight[i] * v.weight[j] * w.weight[k]);
      }
  return rule;
}



int max_triangle_degree() { return kMaxTriangleDegree; }
int max_tetrahedron_degree() { return kMaxTetrahedronDegree; }
int max_gauss_legendre_points() { return kMaxGaussLegendrePoints; }

const SimplexRule& triangle_rule(int degree) {
  if (degree < 0 || degree > kMaxTriangleDegree) bad_argument("triangle_rule", "degree", degree, 0, kMaxTriangleDegree);
  const TabledFamily& tabled = tabled_triangles();
  if (degree <= tabled.max_degree()) return tabled.rules[tabled.by_degree[degree]];
  static const std::vector<SimplexRule> conical =
      conical_family(tabled.max_degree() + 1, kMaxTriangleDegree, conical_triangle_rule);
  return conical[conical_points_for(degree) - conical_points_for(tabled.max_degree() + 1)];
}

const SimplexRule& tetrahedron_rule(int degree) {
  if (degree < 0 || degree > kMaxTetrahedronDegree)
    bad_argument("tetrahedron_rule", "degree", degree, 0, kMaxTetrahedronDegree);
  const TabledFamily& tabled = tabled_tetrahedra();
  if (degree <= tabled.max_degree()) return tabled.rules[tabled.by_degree[degree]];
  static const std::vector<SimplexRule> conical =
      conical_family(tabled.max_degree() + 1, kMaxTetrahedronDegree, conical_tetrahedron_rule);
  return conical[conical_points_for(degree) - conical_points_for(tabled.max_degree() + 1)];
}

const SegmentRule& gauss_legendre(int points) {
  if (points < 1 || points > kMaxGaussLegendrePoints)
    bad_argument("gauss_legendre", "point count", points, 1, kMaxGaussLegendrePoints);
  // Each rule on first use: all 64 up front cost ~0.15 s at every start.
  static std::array<SegmentRule, kMaxGaussLegendrePoints> rules;
  static std::array<std::once_flag, kMaxGaussLegendrePoints> built;
  std::call_once(built[points - 1], [points] { rules[points - 1] = gauss_jacobi(points, 0); });
  return rules[points - 1];
}

}  // namespace opd

namespace opd {

namespace {

using Vertex = std::array<double, 3>;
using Simplex = std::array<Vertex, 4>;

Vertex midpoint(const Vertex& a, const Vertex& b) { return {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])}; }

void refine(const Simplex& s, int dimension, std::vector<Simplex>& out) {
  if (dimension == 2) {
    const Vertex m01 = midpoint(s[0], s[1]), m12 = midpoint(s[1], s[2]), m02 = midpoint(s[0], s[2]);
    out.push_back({s[0], m01, m02, {}});
    out.push_back({m01, s[1], m12, {}});
    out.push_back({m02, m12, s[2], {}});
    out.push_back({m01, m12, m02, {}});
    return;
  }
  const Vertex m01 = midpoint(s[0], s[1]), m02 = midpoint(s[0], s[2]), m03 = midpoint(s[0], s[3]);
  const Vertex m12 = midpoint(s[1], s[2]), m13 = midpoint(s[1], s[3]), m23 = midpoint(s[2], s[3]);
  out.push_back({s[0], m01, m02, m03});
  out.push_back({m01, s[1], m12, m13});
  out.push_back({m02, m12, s[2], m23});
  out.push_back({m03, m13, m23, s[3]});
  // The octahedron, cut along the diagonal m02 - m13.
  out.push_back({m01, m02, m03, m13});
  out.push_back({m01, m02, m12, m13});
  out.push_back({m02, m03, m13, m23});
  out.push_back({m02, m12, m13, m23});
}

}  // namespace

const SimplexRule& subdivided_rule(const SimplexRule& base, int dimension, int levels) {
  if (dimension != 2 && dimension != 3)
    throw std::invalid_argument("subdivided_rule: dimension must be 2 or 3, got " + std::to_string(dimension));
  if (levels < 0 || levels > kMaxSubdivision)
    throw std::invalid_argument("subdivided_rule: levels must be in [0, " + std::to_string(kMaxSubdivision) + "], got " +
                                std::to_string(levels));
  if (levels == 0) return base;
  static std::mutex mutex;
  static std::map<std::pair<const SimplexRule*, int>, std::unique_ptr<SimplexRule>> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  std::unique_ptr<SimplexRule>& slot = cache[{&base, levels}];
  if (slot) return *slot;
  std::vector<Simplex> simplices = {
      Simplex{Vertex{0, 0, 0}, Vertex{1, 0, 0}, Vertex{0, 1, 0}, Vertex{0, 0, dimension == 3 ? 0.0 : 0.0}}};
  if (dimension == 3) simplices[0][3] = Vertex{0, 0, 1};
  for (int l = 0; l < levels; ++l) {
    std::vector<Simplex> next;
    next.reserve(simplices.size() * (dimension == 2 ? 4 : 8));
    for (const Simplex& s : simplices) refine(s, dimension, next);
    simplices.swap(next);
  }
  auto rule = std::make_unique<SimplexRule>();
  rule->degree = base.degree;
  const double share = 1.0 / double(simplices.size());
  for (const Simplex& s : simplices) {
    for (int q = 0; q < base.size(); ++q) {
      const double a = base.a[q], b = base.b[q], c = dimension == 3 ? base.c[q] : 0.0;
      Vertex p;
      for (int k = 0; k < 3; ++k)
        p[k] = s[0][k] + a * (s[1][k] - s[0][k]) + b * (s[2][k] - s[0][k]) +
               (dimension == 3 ? c * (s[3][k] - s[0][k]) : 0.0);
      rule->a.push_back(p[0]);
      rule->b.push_back(p[1]);
      if (dimension == 3) rule->c.push_back(p[2]);
      rule->weight.push_back(base.weight[q] * share);
    }
  }
  slot = std::move(rule);
  return *slot;
}

}  // namespace opd
