// Longer than most files: the cell builder (grid scans, security radius,
// hints, restriction to non-convex domains) is one pipeline per cell.
#include "opd/power_diagram.h"
#include "opd/thread_count.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "opd/domain_index.h"
#include "opd/grid.h"
#include "opd/lifted_tree.h"
#include "opd/power_cell_2d.h"
#include "opd/power_cell_3d.h"
#include "opd/prefetch.h"
#include "convex_cell_output.h"
#include "opd/neighbour_hints.h"

namespace opd {

void DiagramOptions::check() const {
  if (threads < 0) throw std::invalid_argument("threads must be >= 0, got " + std::to_string(threads));
  if (!(points_per_bucket >= 0) || !std::isfinite(points_per_bucket))
    throw std::invalid_argument("points_per_bucket must be positive (or 0: the default), got " +
                                std::to_string(points_per_bucket));
}

namespace {

template <int D>
void validate(const Points<D>& sites, const Eigen::VectorXd& weights) {
  const long n = sites.cols();
  if (n < 1) throw std::invalid_argument("power diagram: no sites (need at least one)");
  if (weights.size() != 0 && weights.size() != n)
    throw std::invalid_argument("power diagram: " + std::to_string(weights.size()) +
                                " weights for " + std::to_string(n) + " sites");
  for (long i = 0; i < n; ++i) {
    if (!sites.col(i).allFinite())
      throw std::invalid_argument("power diagram: site " + std::to_string(i) +
                                  " has a non-finite coordinate");
    if (weights.size() && !std::isfinite(weights[i]))
      throw std::invalid_argument("power diagram: site " + std::to_string(i) +
                                  " has a non-finite weight");
  }
}

// Working arrays of order_nearest_first (candidate keys and their bins).
struct OrderScratch {
  std::vector<std::uint64_t> copy;
  std::vector<std::uint8_t> bin;
};

// Per-thread working memory, reused from cell to cell.
template <int D>
struct Scratch : FacetScratch {
  CellOf<D> cell, part;
  std::vector<std::uint64_t> candidates;  // CandidateKey; the first candidate_count are in use
  std::size_t candidate_count = 0;
  OrderScratch order;  // see order_nearest_first
  std::vector<std::pair<double, int>> near;  // (squared distance, slot) of the sites within reach, see clip_by_sites
  std::vector<double> test;  // their bisectors and highest sides (clip_by_sites)
  std::vector<int> found;  // pieces or boundary faces near the cell
  std::vector<int> leaf;   // entries of a lifted-tree leaf that may cut the cell
  // Slots the cell in hand needs no clip by (itself, the hints it was clipped
  // by; see clip_by_sites): done_mark[slot] == done_stamp.
  std::vector<int> done_mark;
  int done_stamp = 0;
  // A stamp no slot of n carries yet.
  void new_stamp(int n) {
    if (int(done_mark.size()) < n || done_stamp == std::numeric_limits<int>::max()) {
      done_mark.assign(std::max(n, int(done_mark.size())), 0);
      done_stamp = 0;
    }
    ++done_stamp;
  }
};

// Typical vertex and facet counts of a cell, with a margin (uniform random
// sites: 6 and 6 in 2D, 27 and 15.5 in 3D; a 3D vertex is in 3 facet loops).
template <int D>
constexpr int kVerticesPerCell = D == 2 ? 8 : 32;
template <int D>
constexpr int kFacetsPerCell = D == 2 ? 8 : 18;

// Tag of the trial box's faces (never a site id, never kDomainBoundary), and
// the trial box's half-size in bucket widths.
constexpr int kTrialFace = -2;
// Below this many sites the duplicate scan runs on one thread.
constexpr int kParallelSlots = 20000;
constexpr double kTrialBoxBuckets = 2.0;
// After this many useless trial boxes in a row (see build_cell), cells start
// from the domain's box, with a trial again every kTrialRetry-th cell.
constexpr int kUselessTrials = 2;
constexpr int kTrialRetry = 8;
// A piece with at most this many half-spaces has them clipped before the
// sites when a cell outgrows its trial box (see build_cell).
constexpr std::size_t kAllPlanesFirst = 32;

// Per-site data in the grid's slot order, so a cell's neighbours are read
// from contiguous memory.
struct SlotData {
  LargeVector<double>& weight;
  LargeVector<std::uint8_t>& hidden;  // hidden by an exact duplicate (see fill_slots)
  bool any_hidden = false;
  // Candidates are filtered by their own weight (see clip_by_sites) only where
  // the weights spread over more than kWeightFilterSpread squared bucket
  // widths: below, the filter rejects few and its per-site test costs more
  // than it saves (docs/kernel.md "Fifth round").
  bool filter_by_weight = false;
};
constexpr double kWeightFilterSpread = 0.5;

// A cell's neighbours in the previous diagram (site ids, possibly stale or
// out of range: any set of sites is a correct start, see clip_by_sites).
struct Hints {
  const int* site = nullptr;
  int count = 0;
  // Site id -> slot; null if `site` holds slots (hints from the cells built
  // before it, neighbour_hints.h).
  const int* slot_of = nullptr;
  // The cell's max squared radius in the previous diagram; for hints from
  // neighbours (neighbour_hints.h), the farthest one's squared distance.
  double radius2 = 0;
  // Bit k: hints k and k + 1 (cyclically) meet at a vertex of a built cell
  // (NeighbourHints::ordered), which no site can cut.
  std::uint32_t vouched = 0;
};

// The lifted tree over the grid's slots (lifted_tree.h), built the first time a
// cell needs it: most diagrams never do. Shared by the threads; the tree is a
// function of the input, so the cells do not depend on which thread built it.
template <int D>
struct LazyTree {
  const Grid<D>& grid;
  const SlotData& slots;
  LiftedTree<D> tree;
  std::once_flag once;
  LazyTree(const Grid<D>& g, const SlotData& s) : grid(g), slots(s) {}
  const LiftedTree<D>& get() {
    std::call_once(once, [this] {
      tree.build(&grid.point(0), slots.weight.data(), slots.hidden.data(), int(slots.hidden.size()));
    });
    return tree;
  }
};

// Rings of the grid scanned with the security radius at most, before a cell
// that is still not proven final goes to the lifted tree: the radius bounds
// sites by their distance to x_i, which is tight only when the cell is near
// its site and the weights are close (uniform sites end within rings 0..3).
template <int D>
constexpr int kMaxRings = D == 2 ? 8 : 5;
// Rings 0..kFreeRings are scanned whatever the reach (the clips of ring 2
// still shrink it a lot); the later ones only if the reach fits in them.
constexpr int kFreeRings = 2;
// A bucket holding more sites than this sends its cells to the lifted tree's
// nearest sites (see clip_by_sites): uniform sites never fill one so (2 or 4
// per bucket on average), clustered ones do; graded ones (Fig. 12's) stay
// below it, where the rings cost less (docs/kernel.md).
constexpr int kCrowdedBucket = 64;
// Such a cell gathers the sites within a radius from the tree: the distance
// of the kCrowdedNearest-th nearest site in its tree leaf, times
// sqrt(kCrowdedRadiusScale2) = (32 / 8)^(1/2) in 2D, (64 / 16)^(1/3) in 3D,
// to hold about 32 / 64 sites at that density: about twice a cell's radius
// (the security radius of an unweighted cell).
template <int D>
constexpr int kCrowdedNearest = D == 2 ? 8 : 16;
template <int D>
constexpr double kCrowdedRadiusScale2 = D == 2 ? 4.0 : 2.52;
// A 2D crowded cell with hints that look exact scans the sites within reach
// of its open vertices only if that ball is within sqrt(kCrowdedScanSpacings2)
// local spacings (the kCrowdedNearest-th nearest site's distance): about
// kCrowdedNearest * kCrowdedScanSpacings2 = 128 sites in a uniform cluster.
constexpr double kCrowdedScanSpacings2 = 16.0;
// Depth-first stack of the tree walk: two entries per level at most, and a
// median-split tree of 2^31 sites has fewer than 32 levels.
constexpr int kTreeStack = 128;

// 2D only: a 3D cell's vertex and facet order (its quadrature fans) follow its
// clips, and the energy of given sites must not depend on the diagram's past.
// (A layout made canonical cost more than the hints saved: on 1000 random
// sites, moved 1e-3 between evaluations, the hints took 1.3% off a 3D
// evaluation's instructions, sorting planes, vertices and facets added 3.2%.)
template <int D>
constexpr bool kUseHints = D == 2;

// After its hints, a cell whose reach is within kHintedReachBuckets bucket
// widths takes the sites within reach in one unsorted scan: it is (nearly)
// final, so the order of the remaining clips does not shrink it further. So
// does a cell whose hints look exact, whose reach is within
// kExactHintsReachBuckets: every hint cut it (a hint that cuts nothing is no
// longer a neighbour) and its squared radius is at most kHintedRadiusGrowth times
// that in the previous diagram (a missing neighbour leaves it too
// large), or, for hints from the cells built before it, times the squared
// distance of the farthest hint (one open on a side keeps a corner of the
// trial box). The reach of a stretched cell (its radius) or of spread weights
// (w_max - w_i) is wide, but few sites in it can cut, and a scan finds them
// for less than the rings' sorting. Stale hints keep the rings: their cell
// may be far from final, and nearest first shrinks it faster.
constexpr double kHintedReachBuckets = 2.0;
constexpr double kExactHintsReachBuckets = 6.0;
constexpr double kHintedRadiusGrowth = 1.5;
// At most this many hints are tried as the cell's polygon directly (a 2D cell has 6 on average).
constexpr int kDirectHintsAtMost = 16;
static_assert(NeighbourHints::kAtMost <= kDirectHintsAtMost, "every cell's known neighbours can make its polygon");
// 2D blocks are tiles of buckets (neighbour_hints.h; the cells on a tile's
// sides learn less from their neighbours): bands of at most kBandRows rows, at
// least 2, about kBlocks bands where the grid has the rows for them (the
// optimizer's few hundred sites still use every core, on a grid of any
// shape), split along axis 0 into tiles at least kMinTileColumns wide:
// about kBlocks in all, or for large diagrams one per kCellsPerTile sites up
// to kTiles, so that the threads' last tiles are small against the whole
// (more tiles for small diagrams slowed the optimizer: docs/kernel.md).
constexpr int kBandRows = 8;
constexpr int kBlocks = 16;
constexpr int kTiles = 64;
constexpr int kCellsPerTile = 1000;
constexpr int kMinTileColumns = 4;

// A candidate site as one sortable integer: the high 32 bits of its squared
// distance (a double >= 0, whose bits are monotone in its value; cut off, they
// are the distance rounded down, so a key beyond the reach proves the site is)
// in the high half, its slot in the low half.
using CandidateKey = std::uint64_t;
inline CandidateKey candidate_key(double d2, int slot) {
  std::uint64_t bits;
  std::memcpy(&bits, &d2, sizeof bits);
  return (bits & ~std::uint64_t(0xffffffff)) | std::uint32_t(slot);
}
inline int key_slot(CandidateKey key) { return int(std::uint32_t(key)); }
// The squared distance of a key's high half (32 bits: the distance's with the
// low mantissa bits cleared).
inline double high_half_d2(std::uint32_t high) {
  const std::uint64_t bits = std::uint64_t(high) << 32;
  double d2;
  std::memcpy(&d2, &bits, sizeof d2);
  return d2;
}
inline double key_lower_d2(CandidateKey key) { return high_half_d2(std::uint32_t(key >> 32)); }

// Orders candidates so the nearest come first, and returns how many lead in
// sorted order. Clipping by the nearest sites first is what shrinks the
// security radius; the order among far ones matters little. Neither way has a
// branch to mispredict:
// - a short list (at most kRankedAtMost, the usual 2D case) is sorted: each
//   entry placed by its rank (the number of entries before it), by distance
//   alone, equal ones in gather order, in 32-bit lanes the compiler vectorizes;
//   returns the count;
// - a longer one (3D: 60 or so) is placed by a counting sort into
//   kDistanceBins bins of equal width in the squared distance, in gather order
//   within a bin; returns 0 (a later entry may be nearer than an earlier one).
constexpr std::size_t kRankedAtMost = 32;
constexpr int kDistanceBins = 64;
std::size_t order_nearest_first(CandidateKey* c, std::size_t count, OrderScratch& scratch) {
  if (count <= kRankedAtMost) {
    CandidateKey copy[kRankedAtMost];
    std::int32_t distance[kRankedAtMost];  // a key's high half: a non-negative double's high bits
    const int m = int(count);
    for (int i = 0; i < m; ++i) {
      copy[i] = c[i];
      distance[i] = std::int32_t(c[i] >> 32);
    }
    for (int i = 0; i < m; ++i) {
      const std::int32_t d = distance[i];
      int rank = 0;
      for (int j = 0; j < m; ++j) rank += (distance[j] < d) | ((distance[j] == d) & (j < i));
      c[rank] = copy[i];
    }
    return count;
  }
  if (scratch.copy.size() < count) {
    scratch.copy.resize(2 * count);
    scratch.bin.resize(2 * count);
  }
  CandidateKey* copy = scratch.copy.data();
  std::uint8_t* bin = scratch.bin.data();
  std::uint32_t highest = 0;  // the largest high half: the largest distance
  for (std::size_t i = 0; i < count; ++i) {
    copy[i] = c[i];
    highest = std::max(highest, std::uint32_t(c[i] >> 32));
  }
  const double top = high_half_d2(highest);
  const double scale = top > 1e-300 ? kDistanceBins / top : 0.0;  // finite
  int start[kDistanceBins + 1] = {};
  for (std::size_t i = 0; i < count; ++i) {
    const int b = std::min(kDistanceBins - 1, int(high_half_d2(std::uint32_t(copy[i] >> 32)) * scale));
    bin[i] = std::uint8_t(b);
    ++start[b + 1];
  }
  for (int b = 0; b < kDistanceBins; ++b) start[b + 1] += start[b];
  for (std::size_t i = 0; i < count; ++i) c[start[bin[i]]++] = copy[i];
  return 0;
}

// The sides of the box of rings 0..ring through which a site outside it
// might cut `cell` (local coordinates around x, the site of weight w_i;
// spread = w_max - w_i >= 0): bit 2a for the lower side along axis a, 2a + 1
// for the upper; 0 means none can. A site beyond a side lies at distance >= d
// from a vertex v, d the side's distance from v, so its power at v is >=
// d^2 - w_max: it cannot beat site i's |v|^2 - w_i there if d^2 >= |v|^2 +
// spread. Tighter than the security radius (one bound for all sides) when the
// site is off centre in its bucket or the cell leans away from a side, and it
// tells which of the next ring's buckets need a look (the row above the box,
// say, for a cell whose top vertex is near it).
template <int D>
unsigned sides_a_site_beyond_may_cut(const Grid<D>& grid, const Vec<D>& x, const typename Grid<D>::Index& center,
                                     int ring, const CellOf<D>& cell, double spread) {
  Vec<D> below, above;
  grid.side_clearances(x, center, ring, below, above);
  unsigned sides = 0;
  const int n = cell.vertex_count();
  if constexpr (D == 3) {
    // The same tests over the coordinate arrays, in loops that vectorize:
    // per side, whether some vertex fails.
    const double* c[3] = {cell.coordinates(0), cell.coordinates(1), cell.coordinates(2)};
    bool open[6] = {};
    for (int k = 0; k < n; ++k) {
      const double need = ((c[0][k] * c[0][k] + c[1][k] * c[1][k]) + c[2][k] * c[2][k] + spread) * (1 + 1e-10) + 1e-300;
      for (int a = 0; a < 3; ++a) {
        const double lo = below[a] + c[a][k], hi = above[a] - c[a][k];
        open[2 * a] |= !(lo > 0 && lo * lo >= need);
        open[2 * a + 1] |= !(hi > 0 && hi * hi >= need);
      }
    }
    for (int s = 0; s < 6; ++s) sides |= unsigned(open[s]) << s;
    return sides;
  }
  for (int k = 0; k < n; ++k) {
    const Vec<D>& v = cell.vertex(k);
    const double need = (v.squaredNorm() + spread) * (1 + 1e-10) + 1e-300;
    for (int a = 0; a < D; ++a) {
      const double lo = below[a] + v[a], hi = above[a] - v[a];
      sides |= unsigned(!(lo > 0 && lo * lo >= need)) << (2 * a);
      sides |= unsigned(!(hi > 0 && hi * hi >= need)) << (2 * a + 1);
    }
  }
  return sides;
}

// Clips s.cell (local coordinates) by the bisectors of every site that can
// cut it: first by its hints, then by the sites within the security radius,
// found in one scan if the hints made the cell small, else ring by ring
// nearest first, then (if the rings did not prove it final) by the sites
// the lifted tree cannot rule out. `from_trial`: the cell started from the
// trial box around the site (else from the domain's box). Clipping by any
// sites leaves a superset of the cell, so wrong or stale hints cost time,
// never correctness.
template <int D, bool kByWeight>
void clip_by_sites(int slot_i, const Vec<D>& x, double w_i, const Grid<D>& grid, const SlotData& slots,
                   double w_max, const Hints& hints, bool from_trial, LazyTree<D>& lazy_tree, Scratch<D>& s) {
  auto& cell = s.cell;
  // No site farther than `reach` can cut the cell: a site j cuts at vertex v
  // only if |v-x_j|^2 - w_j < |v-x_i|^2 - w_i; with R = max |v - x_i| and
  // |v - x_j| >= |x_j - x_i| - R this needs |x_j - x_i| < R + sqrt(R^2 + w_max - w_i).
  // A relative margin keeps rounding on the safe side (extra clips are no-ops).
  // Site j itself can cut only if |x_j - x_i|^2 < (R + sqrt(R^2 + w_j - w_i))^2
  // <= 4 R^2 + 2 (w_j - w_i): where weights spread (an optimizer's do), the
  // candidates are filtered by their own weight too (within_own_reach), most
  // sites within the reach of w_max being too light to cut.
  double reach2 = 0, radius2 = 0, reach2_base = 0;
  int changes = 0;  // clips that changed the cell
  // The hints' clips need only the radius; the reach is updated once after them.
  bool track_reach = true;
  auto update_reach = [&] {
    const double r2 = cell.max_squared_radius();
    if constexpr (D == 2) {
      // (R + sqrt(R^2 + s))^2 <= 4 R^2 + 2 s: no square root per clip (2D
      // clips are cheap enough for it to show), the same reach when s = 0.
      if (track_reach) reach2 = (4 * r2 + 2 * (w_max - w_i)) * (1 + 1e-10);
    } else {
      radius2 = r2;
      if (!track_reach) return;
      // Without square roots when s = 0 (unweighted sites): (2 R)^2.
      const double spread = w_max - w_i;
      if (spread > 0) {
        const double reach = std::sqrt(r2) + std::sqrt(r2 + spread);
        reach2 = reach * reach * (1 + 1e-10);
      } else {
        reach2 = 4 * r2 * (1 + 1e-10);
      }
    }
    reach2_base = 4 * r2 * (1 + 1e-10);
  };
  const double* weight = slots.weight.data();
  constexpr double kWeightReach = 2 * (1 + 1e-10);
  // Whether the site in `slot`, at squared distance d2, is within its own reach.
  const auto within_own_reach = [&](int slot, double d2) {
    if constexpr (kByWeight) return d2 <= reach2_base + kWeightReach * (weight[slot] - w_i);
    (void)slot, (void)d2;
    return true;
  };
  // Whether the site in `slot` is within the reach and its own: in 2D the
  // own reach alone (it is within the reach: w_j <= w_max).
  const auto within_reach = [&](int slot, double d2) -> bool {
    if constexpr (kByWeight && D == 2) return within_own_reach(slot, d2);
    return (d2 <= reach2) & within_own_reach(slot, d2);
  };
  update_reach();
  // The reach and the radius as they stand.
  const auto current_reach = [&] { return std::sqrt(reach2); };
  const auto current_radius = [&] { return std::sqrt(cell.max_squared_radius()); };
  const Vec<D>* point = &grid.point(0);
  const std::uint8_t* hidden = slots.hidden.data();
  // Clips by the site in `slot` (at squared distance d2); false once the cell is empty.
  auto clip_by = [&](int slot, double d2) {
    if (d2 == 0) return true;  // a duplicate that i hides: its constraint is void
    const double w_j = slots.weight[slot];
    const Vec<D> e = point[slot] - x;
    // w_i - w_j first: weights far larger than d2 (all near 1e6, say) then differ
    // exactly instead of rounding d2 away.
    const double level = 0.5 * (d2 + (w_i - w_j));  // the bisector is { y : e . y = level }
    bool changed;
    if constexpr (D == 2) {
      // Most sites a scan reaches cut nothing (Fig. 9b: ~5 per cell after its
      // hints); the vertices tell so without a square root or a division.
      changed = cell.clip(e, level, slot);
    } else {
      // The bisector is at distance level / |e| from the site; the cell lies in
      // the ball of radius R around it, so a bisector beyond R cannot cut.
      if (level > 0 && level * level > radius2 * d2 * (1 + 1e-10)) return true;
      changed = cell.clip_scaled(e, level, d2, slot);
    }
    if (changed) {
      if (cell.empty()) return false;
      ++changes;
      update_reach();
    }
    return true;
  };

  const int n = int(slots.hidden.size());
  s.new_stamp(n);
  int* done = s.done_mark.data();
  const int stamp = s.done_stamp;
  done[slot_i] = stamp;
  int hint_clips = 0;
  // The box (centre, half its side) beyond which no site can cut a cell made
  // by hints some of whose vertices are vouched for (Hints::vouched).
  Vec<D> scan_centre = x;
  double scan_half = std::numeric_limits<double>::infinity();
  // Those vertices not vouched for, where alone a site can cut (-1: unknown).
  Vec<D> open_vertex[kDirectHintsAtMost];
  int open_count = -1;
  // 2D: hints that are the cell's neighbours in counter-clockwise order (the
  // previous diagram's, when the sites moved a little) give the polygon
  // directly, a vertex where consecutive bisectors meet, instead of one clip
  // per hint (PowerCell2::set_from_lines says when they do).
  if constexpr (D == 2) {
    // Only from a box as reset made it (the trial box or the domain's, a
    // rectangle: the polygon must lie in it), as for cells far from their
    // sites, which start from the domain's.
    const auto is_box = [&] {
      return cell.size() == 4 && cell.vertex(0).y() == cell.vertex(1).y() && cell.vertex(1).x() == cell.vertex(2).x() &&
             cell.vertex(2).y() == cell.vertex(3).y() && cell.vertex(3).x() == cell.vertex(0).x();
    };
    // Hints from the cells built before it whose normals leave one gap of
    // half a turn or more (known neighbours on one side, an open fan): the
    // polygon of their lines and of the box's sides whose normals lie in the
    // gap, in that order, if they make one (instead of a clip per hint). The
    // box is the cell's (edges bottom, right, top, left). Not for a previous
    // diagram's hints: an open fan of those is stale, and clipped one by one.
    const auto open_fan = [&](const Vec2* direction, const double* level, const int* tag, int m, const Vec2& lo,
                              const Vec2& hi) {
      int gap = -1;
      for (int k = 0; k < m; ++k) {
        const Vec2& a = direction[k];
        const Vec2& b = direction[k + 1 == m ? 0 : k + 1];
        if (a.x() * b.y() - a.y() * b.x() > 0) continue;
        if (gap >= 0) return false;
        gap = k;
      }
      if (gap < 0) return false;
      const Vec2 a = direction[gap], b = direction[gap + 1 == m ? 0 : gap + 1];
      const Vec2 side_normal[4] = {Vec2(0, -1), Vec2(1, 0), Vec2(0, 1), Vec2(-1, 0)};
      const double side_level[4] = {-lo.y(), hi.x(), hi.y(), -lo.x()};
      Vec2 d[kDirectHintsAtMost + 4];
      double l[kDirectHintsAtMost + 4];
      int t[kDirectHintsAtMost + 4];
      int count = 0;
      for (int k = 0; k <= gap; ++k, ++count) {
        d[count] = direction[k];
        l[count] = level[k];
        t[count] = tag[k];
      }
      // The box's sides strictly inside the gap, counter-clockwise from a:
      // by the diamond angle of (a . n, a x n), n their normal.
      double turn[4];
      const int first = count;
      for (int e = 0; e < 4; ++e) {
        const Vec2& n = side_normal[e];
        const double from_b = b.x() * n.y() - b.y() * n.x(), to_a = n.x() * a.y() - n.y() * a.x();
        if (from_b >= 0 && to_a >= 0) continue;  // in the closed sector from b to a
        const double dx = a.dot(n), dy = a.x() * n.y() - a.y() * n.x();
        const double angle = dy >= 0 ? (dx >= 0 ? dy / (dx + dy) : 1 - dx / (dy - dx))
                                     : (dx < 0 ? 2 - dy / (-dx - dy) : 3 + dx / (dx - dy));
        int at = count++;
        for (; at > first && turn[at - 1 - first] > angle; --at) {
          turn[at - first] = turn[at - 1 - first];
          d[at] = d[at - 1];
          l[at] = l[at - 1];
          t[at] = t[at - 1];
        }
        turn[at - first] = angle;
        d[at] = n;
        l[at] = side_level[e];
        t[at] = cell.edge_tag(e);
      }
      for (int k = gap + 1; k < m; ++k, ++count) {
        d[count] = direction[k];
        l[count] = level[k];
        t[count] = tag[k];
      }
      return count > m && cell.set_from_lines(d, l, t, count, lo, hi);
    };
    if (hints.count >= 3 && hints.count <= kDirectHintsAtMost && is_box()) {
      Vec2 direction[kDirectHintsAtMost];
      double level[kDirectHintsAtMost];
      int tag[kDirectHintsAtMost], slot_of_hint[kDirectHintsAtMost];
      int m = 0;
      for (int h = 0; h < hints.count; ++h) {
        const int j = hints.site[h];
        if (j < 0 || j >= n) break;
        const int slot = hints.slot_of ? hints.slot_of[j] : j;
        if (hidden[slot] || done[slot] == stamp) break;
        const Vec2 e = point[slot] - x;
        const double d2 = e.squaredNorm();
        if (d2 == 0) break;
        done[slot] = stamp;  // undone below if the lines make no polygon
        direction[m] = e;
        level[m] = 0.5 * (d2 + (w_i - slots.weight[slot]));  // as clip_by computes it
        tag[m] = slot;
        slot_of_hint[m++] = slot;
      }
      const Vec2 lo = cell.vertex(0).cwiseMin(cell.vertex(2)), hi = cell.vertex(0).cwiseMax(cell.vertex(2));
      if (m == hints.count && cell.set_from_lines(direction, level, tag, m, lo, hi)) {
        hint_clips = changes = m;
        update_reach();
        // Only sites that have a lower power than site i at a vertex not
        // vouched for can cut the cell (one that cuts it lowers the power at
        // some vertex): those within sqrt(|v|^2 + w_max - w_i) of such a v.
        if (hints.vouched) {
          Vec2 vlo = Vec2::Constant(std::numeric_limits<double>::infinity()), vhi = -vlo;
          open_count = 0;
          for (int k = 0; k < m; ++k) {
            if ((hints.vouched >> (k == 0 ? m - 1 : k - 1)) & 1) continue;  // vertex k: lines k - 1 and k
            const Vec2& v = cell.vertex(k);
            open_vertex[open_count++] = v;
            const double r = std::sqrt((v.squaredNorm() + (w_max - w_i)) * (1 + 1e-10));
            vlo = vlo.cwiseMin(v - Vec2::Constant(r));
            vhi = vhi.cwiseMax(v + Vec2::Constant(r));
          }
          if (!(vlo.x() <= vhi.x())) return;  // every vertex vouched for: the cell is final
          scan_centre = x + 0.5 * (vlo + vhi);
          scan_half = 0.5 * (vhi - vlo).maxCoeff() * (1 + 1e-10);
        }
      } else if (m == hints.count && !hints.slot_of && open_fan(direction, level, tag, m, lo, hi)) {
        hint_clips = changes = m;  // the hints' lines, with the box's across their one open side
        update_reach();
      } else {
        for (int h = 0; h < m; ++h) done[slot_of_hint[h]] = 0;
      }
    }
  }
  if (hints.count > 0 && hint_clips == 0) {
    track_reach = false;
    for (int h = 0; h < hints.count; ++h) {
      const int j = hints.site[h];
      if (j < 0 || j >= n) continue;
      const int slot = hints.slot_of ? hints.slot_of[j] : j;
      if (hidden[slot] || done[slot] == stamp) continue;
      done[slot] = stamp;
      ++hint_clips;
      if (!clip_by(slot, (point[slot] - x).squaredNorm())) return;
    }
    track_reach = true;
    update_reach();
  }
  const bool hinted = hint_clips > 0;
  const auto center = grid.bucket_of(x);
  // Clustered sites crowd some buckets with hundreds or thousands (the grid
  // is uniform, and never finer than a few buckets per site): the rings would
  // gather them all for every cell there, quadratic in the cluster. A cell in
  // such a bucket takes its nearest sites from the lifted tree instead, and
  // the tree walk if they do not prove it final.
  const bool crowded = grid.points_in(center) > kCrowdedBucket;
  // The squared distance from site i of the tree's entry e.
  const auto entry_d2 = [&x](const LiftedTree<D>& tree, int e) {
    double d2 = 0;
    for (int a = 0; a < D; ++a) {
      const double d = tree.coordinates(a)[e] - x[a];
      d2 += d * d;
    }
    return d2;
  };
  // A crowded cell's local spacing: the squared distance of the
  // kCrowdedNearest-th nearest site of the tree leaf holding site i (about
  // that site's distance or more, the leaf being near i), computed once.
  double crowded_spacing2 = -1;
  const auto local_spacing2 = [&] {
    if (crowded_spacing2 < 0) {
      const LiftedTree<D>& tree = lazy_tree.get();
      const typename LiftedTree<D>::Node& leaf = tree.leaf_of(slot_i);
      const int in_leaf = leaf.end - leaf.begin;
      if (s.test.size() < std::size_t(in_leaf)) s.test.resize(2 * in_leaf);
      double* leaf_d2 = s.test.data();
      for (int e = leaf.begin; e < leaf.end; ++e) leaf_d2[e - leaf.begin] = entry_d2(tree, e);  // site i's own 0 among them
      const int nth = std::min(kCrowdedNearest<D>, in_leaf - 1);
      std::nth_element(leaf_d2, leaf_d2 + nth, leaf_d2 + in_leaf);
      crowded_spacing2 = leaf_d2[nth];
    }
    return crowded_spacing2;
  };
  // Clips by every visible site within reach but those done, found in one
  // unsorted scan: the sites within the reach as it stands are gathered
  // without a branch (Fig. 9b: 43% of a run's sites within reach, half of
  // those hints: branches mispredicted half the time), then all tested against
  // the cell at once in a loop over the sites that vectorizes, without the
  // clip's call and stores (most cut nothing: the cell is nearly final); those
  // that reach past it are clipped by in gather order, each against the reach
  // as it has shrunk by then. A site that cuts nothing now cuts nothing later
  // (the cell only shrinks; rounding's new vertices stay within the clip's
  // on-line tolerance), so the clips are those of clipping by each in turn.
  // The radius of the ball around the scan's centre holding every site the
  // scan needs: the box's circumscribed ball when it is narrower than the reach.
  const auto scan_ball = [&] {
    return scan_half < current_reach() ? scan_half * std::sqrt(double(D)) : current_reach();
  };
  auto clip_by_sites_within_reach = [&] {
    std::size_t m = 0;
    const bool narrow = scan_half < current_reach();
    const Vec<D> at = narrow ? scan_centre : x;
    if (crowded) {  // the tree's leaves near the box (within its circumscribed ball)
      const LiftedTree<D>& tree = lazy_tree.get();
      const double ball = scan_ball();
      tree.for_each_leaf_within(at, ball * ball, [&](int begin, int end) {
        if (s.near.size() < m + (end - begin)) s.near.resize(2 * (m + (end - begin)));
        std::pair<double, int>* near = s.near.data();
        for (int e = begin; e < end; ++e) {
          const int slot = tree.id(e);
          const double d2 = (point[slot] - x).squaredNorm();
          near[m] = {d2, slot};
          m += within_reach(slot, d2) & (done[slot] != stamp);
        }
      });
    } else {
      grid.for_each_run(at, narrow ? grid.bucket_of(at) : center, 0, 1 << 28, narrow ? scan_half : current_reach(), [&](int begin, int end) {
        if (s.near.size() < m + (end - begin)) s.near.resize(2 * (m + (end - begin)));
        std::pair<double, int>* near = s.near.data();
        for (int slot = begin; slot < end; ++slot) {
          const double d2 = (point[slot] - x).squaredNorm();
          near[m] = {d2, slot};
          m += within_reach(slot, d2) & (hidden[slot] == 0) & (done[slot] != stamp);
        }
      });
    }
    if (m == 0) return;
    if (s.test.size() < 4 * m) s.test.resize(8 * m);
    double* ex = s.test.data();
    double* ey = ex + m;
    double* level = ey + m;
    double* highest = level + m;
    const std::pair<double, int>* near = s.near.data();
    for (std::size_t c = 0; c < m; ++c) {
      const auto [d2, slot] = near[c];
      ex[c] = point[slot].x() - x.x();
      ey[c] = point[slot].y() - x.y();
      level[c] = 0.5 * (d2 + (w_i - weight[slot]));  // as clip_by computes it
      highest[c] = -std::numeric_limits<double>::infinity();
    }
    // A site that cuts the cell has a lower power than site i at some vertex
    // not vouched for (if known: the others are final).
    const int nv = open_count >= 0 ? open_count : cell.vertex_count();
    for (int k = 0; k < nv; ++k) {
      const Vec<D>& v = open_count >= 0 ? open_vertex[k] : cell.vertex(k);
      const double vx = v.x(), vy = v.y();
      for (std::size_t c = 0; c < m; ++c) highest[c] = std::max(highest[c], ex[c] * vx + ey[c] * vy - level[c]);
    }
    for (std::size_t c = 0; c < m; ++c) {
      if (!(highest[c] > 0)) continue;
      const auto [d2, slot] = near[c];
      if (!within_reach(slot, d2)) continue;
      if (!clip_by(slot, d2)) return;
    }
  };
  // The ring scans' candidates, written without a branch: every site of the
  // run is stored, the count advanced only for those within reach but site i
  // (and, when some site is hidden or done, not those).
  const bool marks = hinted || slots.any_hidden;
  // Rings 0..1 whole; a later ring only beyond the sides of the box before it
  // that sides_a_site_beyond_may_cut left open (`sides`).
  constexpr unsigned kAllSides = (1u << (2 * D)) - 1;
  unsigned sides = kAllSides;
  auto collect = [&](int first, int last) {
    const auto gather = [&](int begin, int end) {
      std::size_t count = s.candidate_count;
      if (s.candidates.size() < count + (end - begin)) s.candidates.resize(2 * (count + (end - begin)));
      CandidateKey* out = s.candidates.data();
      if (marks) {
        for (int slot = begin; slot < end; ++slot) {
          const double d2 = (point[slot] - x).squaredNorm();
          out[count] = candidate_key(d2, slot);
          count += within_reach(slot, d2) & (hidden[slot] == 0) & (done[slot] != stamp);
        }
      } else {
        for (int slot = begin; slot < end; ++slot) {
          const double d2 = (point[slot] - x).squaredNorm();
          out[count] = candidate_key(d2, slot);
          count += within_reach(slot, d2) & (slot != slot_i);
        }
      }
      s.candidate_count = count;
    };
    if (sides == kAllSides || first != last)
      grid.for_each_run(x, center, first, last, current_reach(), gather);
    else
      grid.for_each_run_beyond(x, center, first, sides, current_reach(), gather);
  };
  if constexpr (D == 2) {
    const bool exact_hints =
        hinted && changes == hint_clips && cell.max_squared_radius() <= kHintedRadiusGrowth * hints.radius2;
    const double scan_buckets = exact_hints ? kExactHintsReachBuckets : kHintedReachBuckets;
    // In a crowded bucket the buckets are no measure of the reach: only hints
    // that look exact, with a scan ball of a few local spacings (a cell far
    // from its site, e.g. of sites on a curve, has a ball holding a good part
    // of them, which the tree walk prunes instead).
    const auto crowded_scan_is_local = [&] {
      const double ball = scan_ball();
      return ball * ball <= kCrowdedScanSpacings2 * local_spacing2();
    };
    if (hinted && (crowded ? exact_hints && crowded_scan_is_local()
                           : std::min(scan_half, current_reach()) <= scan_buckets * grid.bucket_size())) {
      // Unsorted: the reach only shrinks, and no order shrinks it faster now.
      clip_by_sites_within_reach();
      return;
    }
  }
  // Whether the reach, as it stands, exceeds rings 0..kMaxRings: then the
  // rings will not prove the cell final, the tree will.
  const auto beyond_max_rings = [&] {
    const double clearance = grid.ring_clearance(x, center, kMaxRings<D>);
    return !(clearance == std::numeric_limits<double>::infinity() || clearance * clearance > reach2);
  };
  bool ring_done = false;  // the security radius proved the cell final
  s.candidate_count = 0;  // all rings' candidates are kept: the tree walk skips them
  if (crowded) {
    // The sites within a radius fitted to the local spacing, nearest first
    // (as the rings would give them: the reach shrinks fastest); once the
    // reach is inside that radius, no site beyond it can cut the cell. The
    // radius: from the kCrowdedNearest-th nearest site of the tree leaf
    // holding site i (about that site's distance or more, the leaf being
    // near i), see kCrowdedRadiusScale2.
    const LiftedTree<D>& tree = lazy_tree.get();
    const double radius2 = std::min(reach2, local_spacing2() * kCrowdedRadiusScale2<D>);
    std::size_t count = 0;
    tree.for_each_leaf_within(x, radius2, [&](int begin, int end) {
      if (s.candidates.size() < count + (end - begin)) s.candidates.resize(2 * (count + (end - begin)));
      CandidateKey* out = s.candidates.data();
      for (int e = begin; e < end; ++e) {
        const double d2 = entry_d2(tree, e);
        const int slot = tree.id(e);
        out[count] = candidate_key(d2, slot);
        count += (d2 <= radius2) & (done[slot] != stamp);
      }
    });
    CandidateKey* const candidates = s.candidates.data();
    const std::size_t sorted = order_nearest_first(candidates, count, s.order);
    for (std::size_t k = 0; k < count; ++k) {
      const CandidateKey key = candidates[k];
      if (key_lower_d2(key) > reach2) {
        if (k < sorted) break;  // so is every later one
        continue;
      }
      const int slot = key_slot(key);
      const double d2 = (point[slot] - x).squaredNorm();
      if (!within_reach(slot, d2)) continue;
      if (!clip_by(slot, d2)) return;
    }
    if (reach2 <= radius2) return;  // every site that can cut it was within the radius
    for (std::size_t k = 0; k < count; ++k) done[key_slot(candidates[k])] = stamp;
  }
  for (int ring = 0; !crowded; ++ring) {
    const std::size_t ring_begin = s.candidate_count;
    const int first = ring;
    if (ring == 0) ring = 1;  // rings 0 and 1 are sorted together
    collect(first, ring);
    CandidateKey* const candidates = s.candidates.data();
    // Sorting shrinks the reach fastest, which matters while the rings may
    // still end the scan. Once they cannot (a cell from the domain's box, or
    // the last free ring, with the reach beyond them: a cell far from its
    // site), 2D cells skip it (it gains them nothing); 3D cells still sort:
    // nearest first, fewer of their clips change the cell (docs/kernel.md,
    // "Sixteenth round").
    const bool unsorted = D == 2 && (!from_trial || ring >= kFreeRings) && beyond_max_rings();
    const std::size_t sorted =
        ring_begin + (unsorted ? 0 : order_nearest_first(candidates + ring_begin, s.candidate_count - ring_begin, s.order));
    for (std::size_t k = ring_begin; k < s.candidate_count; ++k) {
      const CandidateKey key = candidates[k];
      if (key_lower_d2(key) > reach2) {
        if (k < sorted) break;  // so is every later one (see order_nearest_first)
        continue;
      }
      const int slot = key_slot(key);
      const double d2 = (point[slot] - x).squaredNorm();
      if (!within_reach(slot, d2) || (marks && done[slot] == stamp)) continue;
      if (!clip_by(slot, d2)) return;
    }
    const double clearance = grid.ring_clearance(x, center, ring);
    if (clearance == std::numeric_limits<double>::infinity() || clearance * clearance > reach2) {
      ring_done = true;
      break;
    }
    // The next ring is gathered beyond the open sides only: a site of it beyond
    // a closed side lies beyond that side of this ring's box, so it cannot cut
    // the cell now, nor later (the cell only shrinks).
    sides = sides_a_site_beyond_may_cut(grid, x, center, ring, cell, w_max - w_i);
    if (sides == 0) {
      ring_done = true;
      break;
    }
    // Past kFreeRings, rings go on only if the reach as it stands fits in
    // rings 0..kMaxRings (large cells of uniform sites need ring 3 or 4, and
    // a tree built for them alone would cost more); otherwise the radius is
    // not tight (a cell far from its site, a heavy site far away) and the
    // lifted tree takes over.
    if (ring >= kMaxRings<D> || (ring >= kFreeRings && beyond_max_rings())) break;
  }
  if (ring_done) return;
  // Every candidate of the rings was clipped by, or beyond the reach when
  // reached (and the reach only shrinks): none can cut the cell now.
  for (std::size_t k = 0; k < s.candidate_count; ++k) done[key_slot(s.candidates[k])] = stamp;
  // The termination test that does not assume the cell is near its site: a
  // depth-first walk of the lifted tree, nearest bound first, that skips every
  // node whose bound (lifted_tree.h) proves, at each vertex of the cell as it
  // stands, that none of its sites has a lower power there than site i. The
  // cell only shrinks, so a node skipped stays skippable; the sites of the
  // nodes left are clipped (those of the rings again, cheaply rejected).
  const LiftedTree<D>& tree = lazy_tree.get();
  const auto& nodes = tree.nodes();
  if (nodes.empty()) return;
  const auto margin = [&](int at) {
    const typename LiftedTree<D>::Node& node = nodes[at];
    return LiftedTree<D>::margin(node, x - node.origin, w_i, &cell.vertex(0), cell.vertex_count(), current_radius());
  };
  struct Pending {
    int node, changes;  // the cell's clip count when `margin` was computed
    double margin;
  };
  Pending stack[kTreeStack];
  int top = 0;
  stack[top++] = {0, changes, margin(0)};
  while (top > 0) {
    const Pending p = stack[--top];
    if ((p.changes == changes ? p.margin : margin(p.node)) > 0) continue;
    const typename LiftedTree<D>::Node& node = nodes[p.node];
    if (node.child < 0) {
      if (int(s.leaf.size()) < node.end - node.begin) s.leaf.resize(node.end - node.begin);
      const int cutting = tree.may_cut(node, x, w_i, &cell.vertex(0), cell.vertex_count(), s.leaf.data());
      for (int k = 0; k < cutting; ++k) {
        const int slot = tree.id(s.leaf[k]);
        if (done[slot] == stamp) continue;
        if (!clip_by(slot, (point[slot] - x).squaredNorm())) return;
      }
      continue;
    }
    double m[2];
    const auto& n0 = nodes[node.child];
    const auto& n1 = nodes[node.child + 1];
    LiftedTree<D>::margins(n0, n1, x - n0.origin, x - n1.origin, w_i, &cell.vertex(0), cell.vertex_count(), current_radius(), m);
    const double m0 = m[0], m1 = m[1];
    const int near = m0 <= m1 ? node.child : node.child + 1;
    const double near_margin = std::min(m0, m1), far_margin = std::max(m0, m1);
    if (far_margin <= 0) stack[top++] = {near == node.child ? node.child + 1 : node.child, changes, far_margin};
    if (near_margin <= 0) stack[top++] = {near, changes, near_margin};
  }
}

// clip_by_sites with the weight filter as the slots ask.
template <int D>
void clip_by_sites(int slot_i, const Vec<D>& x, double w_i, const Grid<D>& grid, const SlotData& slots,
                   double w_max, const Hints& hints, bool from_trial, LazyTree<D>& lazy_tree, Scratch<D>& s) {
  if (slots.filter_by_weight)
    clip_by_sites<D, true>(slot_i, x, w_i, grid, slots, w_max, hints, from_trial, lazy_tree, s);
  else
    clip_by_sites<D, false>(slot_i, x, w_i, grid, slots, w_max, hints, from_trial, lazy_tree, s);
}

// A ball inside a convex piece: a cell within it needs none of the piece's
// half-spaces (a 128-gon disk made 500 cells' diagram 57% slower than a box's
// by testing every cell against every side). Centred at the piece's box centre,
// the radius its distance to the nearest plane; 0 (no ball) if the centre is
// outside or the piece has no half-spaces.
template <int D>
struct InnerBall {
  Vec<D> center = Vec<D>::Zero();
  double radius = 0;
};

template <int D>
InnerBall<D> inner_ball(const ConvexPiece<D>& piece) {
  InnerBall<D> ball;
  if (piece.halfspaces.empty()) return ball;
  ball.center = 0.5 * (piece.box.lo + piece.box.hi);
  double radius = std::numeric_limits<double>::infinity();
  for (const HalfSpace<D>& h : piece.halfspaces) radius = std::min(radius, h.offset - h.normal.dot(ball.center));
  ball.radius = radius > 0 ? radius * (1 - 1e-9) : 0;  // margin: rounding stays on the clipping side
  return ball;
}

template <int D>
void clip_by_piece(const Vec<D>& x, const ConvexPiece<D>& piece, bool with_box, CellOf<D>& cell,
                   const InnerBall<D>& ball = InnerBall<D>());

// Builds the cell of the site in grid slot `slot_i` in `s.cell` (local
// coordinates, origin at the site), first in a trial box around the site if
// `try_trial`. Returns whether a trial was made and was of no use (the cell
// reached past the trial box, or lay outside it).
template <int D>
bool build_cell(int slot_i, const Grid<D>& grid, const SlotData& slots, double w_max,
                const ConvexPiece<D>& piece, const InnerBall<D>& ball, const Hints& hints, bool try_trial,
                LazyTree<D>& lazy_tree, Scratch<D>& s) {
  auto& cell = s.cell;
  if (slots.hidden[slot_i]) {
    cell.make_empty();
    return false;
  }
  const Vec<D> x = grid.point(slot_i);
  const double w_i = slots.weight[slot_i];
  // First try inside a small box around the site (a few bucket widths): the
  // early clips are cheaper and the security radius shrinks sooner. If the
  // result still touches that box's own faces, the box was too small: redo
  // from the domain's box. Otherwise the trial box constrained nothing.
  if (try_trial) {
    int face_tag[2 * D];
    Vec<D> lo = piece.box.lo - x, hi = piece.box.hi - x;
    const double half = kTrialBoxBuckets * grid.bucket_size();
    for (int a = 0; a < D; ++a) {
      face_tag[2 * a] = -half > lo[a] ? kTrialFace : kDomainBoundary;
      face_tag[2 * a + 1] = half < hi[a] ? kTrialFace : kDomainBoundary;
      lo[a] = std::max(lo[a], -half);
      hi[a] = std::min(hi[a], half);
    }
    if (!(lo.array() < hi.array()).all()) {  // site far outside the domain's box
      lo = piece.box.lo - x;
      hi = piece.box.hi - x;
      std::fill(face_tag, face_tag + 2 * D, kDomainBoundary);
    }
    cell.reset(lo, hi, face_tag);
    clip_by_sites(slot_i, x, w_i, grid, slots, w_max, hints, true, lazy_tree, s);
  } else {
    cell.make_empty();
  }
  // The piece before the test: a cell on the domain's boundary then loses the
  // trial faces outside the domain (T ∩ P ∩ Ω with no face on T is P ∩ Ω, all
  // three convex). Tested after the sites only, the disk's boundary cells all
  // took the second pass (Fig. 8: 1.6 us per cell against 1.0 in a box).
  if (!cell.empty()) clip_by_piece<D>(x, piece, false, cell, ball);
  // An empty trial says nothing: the cell may lie away from its site.
  const bool redo = cell.empty() || cell.has_tag(kTrialFace);
  if (redo) {
    // The cell reaches past the trial box, where there may be no sites to
    // bound it (outside the domain's convex superset). A piece of few
    // half-spaces (a non-convex domain's convex superset) is clipped by them
    // first, so the security radius does not span its whole box (Fig. 11's
    // bracket: 12% of its cells took 55% of the site clipping so). Not a
    // ball's 320 or a disk's 128: every later clip of the cell pays for the
    // facets they add (Fig. 10: 5-13% more instructions, with all of them,
    // those the trial cell crosses, or the 26 facing most along the axes and
    // diagonals).
    cell.reset(piece.box.lo - x, piece.box.hi - x, nullptr);
    if (piece.halfspaces.size() <= kAllPlanesFirst) clip_by_piece<D>(x, piece, false, cell);
    if (!cell.empty()) clip_by_sites(slot_i, x, w_i, grid, slots, w_max, hints, false, lazy_tree, s);
    clip_by_piece<D>(x, piece, false, cell, ball);
  }
  return try_trial && redo;
}

// Clips `cell` (local coordinates around x) by the piece's half-spaces, and by
// its box faces if `with_box`; skips the planes that the cell's bounding ball
// (centre x, radius R) does not reach.
template <int D>
void clip_by_piece(const Vec<D>& x, const ConvexPiece<D>& piece, bool with_box, CellOf<D>& cell,
                   const InnerBall<D>& ball) {
  double r2 = cell.max_squared_radius();
  if (with_box) {
    for (int a = 0; a < D && !cell.empty(); ++a) {
      Vec<D> normal = Vec<D>::Zero();
      normal[a] = -1;
      const double lower = x[a] - piece.box.lo[a], upper = piece.box.hi[a] - x[a];
      if (!(lower >= 0 && lower * lower >= r2) && cell.clip(normal, lower, piece.box_tag[2 * a]))
        r2 = cell.max_squared_radius();
      normal[a] = 1;
      if (!cell.empty() && !(upper >= 0 && upper * upper >= r2) && cell.clip(normal, upper, piece.box_tag[2 * a + 1]))
        r2 = cell.max_squared_radius();
    }
  }
  if (cell.empty() || (ball.radius > 0 && (x - ball.center).norm() + std::sqrt(r2) <= ball.radius)) return;
  const bool tagged = !piece.halfspace_tag.empty();
  for (std::size_t k = 0; k < piece.halfspaces.size(); ++k) {
    if (cell.empty()) break;
    const HalfSpace<D>& h = piece.halfspaces[k];
    const double offset = h.offset - h.normal.dot(x);
    if (offset >= 0 && offset * offset >= r2) continue;
    cell.clip(h.normal, offset, tagged ? piece.halfspace_tag[k] : kDomainBoundary);
  }
}

// Bounding box of a cell's vertices, in local coordinates; the cell is not empty.
template <int D>
Box<D> cell_box(const CellOf<D>& cell) {
  const int n = cell.vertex_count();
  Box<D> b{cell.vertex(0), cell.vertex(0)};
  for (int k = 1; k < n; ++k) {
    b.lo = b.lo.cwiseMin(cell.vertex(k));
    b.hi = b.hi.cwiseMax(cell.vertex(k));
  }
  return b;
}

// Whether some boundary face's plane passes strictly through the cell (local
// coordinates around x, world box `box`): only then may the cell straddle the
// boundary. Conservative: a plane may cut the cell away from its face.
template <int D>
bool may_cross_boundary(const CellOf<D>& cell, const Vec<D>& x, const Box<D>& box, const Domain<D>& domain,
                        Scratch<D>& s) {
  domain.index().boundary_faces.overlapping(box, s.found);
  if (s.found.empty()) return false;
  const int n = cell.vertex_count();
  const double tolerance = 1e-12 * std::sqrt(cell.max_squared_radius());
  for (int f : s.found) {
    const HalfSpace<D>& h = domain.boundary_faces()[f].plane;
    const double offset = h.offset - h.normal.dot(x);
    bool in = false, out = false;
    for (int k = 0; k < n && !(in && out); ++k) {
      const double side = h.normal.dot(cell.vertex(k)) - offset;
      in |= side < -tolerance;
      out |= side > tolerance;
    }
    if (in && out) return true;
  }
  return false;
}

// Whether one of the piece's half-spaces has the whole cell (local
// coordinates around x) outside it: then the cell has no part in the piece,
// found without copying and clipping the cell (a cell straddling the
// boundary of a meshed domain overlaps the boxes of several pieces, most of
// which it does not meet).
template <int D>
bool outside_piece(const CellOf<D>& cell, const Vec<D>& x, const ConvexPiece<D>& piece, double tolerance) {
  const int n = cell.vertex_count();
  for (const HalfSpace<D>& h : piece.halfspaces) {
    const double offset = h.offset - h.normal.dot(x);
    int k = 0;
    while (k < n && h.normal.dot(cell.vertex(k)) - offset > tolerance) ++k;
    if (k == n) return true;
  }
  return false;
}

// Fills `slots`. A site is hidden if an exact duplicate is heavier, or as heavy
// with a lower index: its cell is empty and it never constrains another cell
// (its dominating twin imposes the same or a stronger constraint). Duplicates
// share a grid bucket, so this is one scan of each bucket.
template <int D>
void fill_slots(const Eigen::VectorXd& weights, const Grid<D>& grid, int n, SlotData& slots, int threads) {
  slots.weight.resize(n);
  slots.hidden.resize(n);
  // A cheap scan: threads pay only for large inputs (an idle team spinning
  // between regions costs more than the scan on small ones).
  long long buckets = 1;
  for (int a = 0; a < D; ++a) buckets *= grid.resolution()[a];
#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(threads) if (n >= kParallelSlots)
#else
  (void)threads;
#endif
  for (long long b = 0; b < buckets; ++b) {
    const int first = grid.bucket_begin(b), last = grid.bucket_begin(b + 1);
    for (int k = first; k < last; ++k) {
      slots.weight[k] = weights.size() ? weights[grid.point_index(k)] : 0.0;
      slots.hidden[k] = 0;
    }
    if (last - first <= kCrowdedBucket) {
      for (int k = first; k < last; ++k) {
        const Vec<D> x = grid.point(k);
        const int i = grid.point_index(k);
        for (int slot = first; slot < last; ++slot) {
          if (slot == k || grid.point(slot) != x) continue;
          const double w_i = slots.weight[k], w_j = slots.weight[slot];
          if (w_j > w_i || (w_j == w_i && grid.point_index(slot) < i)) slots.hidden[k] = 1;
        }
      }
      continue;
    }
    // A crowded bucket (clustered sites): sorted, each run of equal points
    // keeps its heaviest, lowest-index site; the same rule without the
    // quadratic scan.
    std::vector<int> order(last - first);
    for (int k = first; k < last; ++k) order[k - first] = k;
    const auto lexicographic = [&](int a, int b) {
      const Vec<D>& p = grid.point(a);
      const Vec<D>& q = grid.point(b);
      for (int c = 0; c < D; ++c)
        if (p[c] != q[c]) return p[c] < q[c];
      if (slots.weight[a] != slots.weight[b]) return slots.weight[a] > slots.weight[b];
      return grid.point_index(a) < grid.point_index(b);
    };
    std::sort(order.begin(), order.end(), lexicographic);
    for (std::size_t r = 1; r < order.size(); ++r)
      if (grid.point(order[r]) == grid.point(order[r - 1])) slots.hidden[order[r]] = 1;
  }
  slots.any_hidden = std::find(slots.hidden.begin(), slots.hidden.end(), 1) != slots.hidden.end();
}

}  // namespace

template <int D>
void PowerDiagram<D>::compute(const Points<D>& sites, const Eigen::VectorXd& weights,
                              const Domain<D>& domain, const DiagramOptions& options) {
  options.check();
  validate<D>(sites, weights);
  if constexpr (kUseHints<D>) take_hints();
  const bool convex = domain.pieces().size() == 1;
  // Cells are first built in a convex piece holding the domain (the domain itself if convex).
  const ConvexPiece<D>& shell = domain.convex_superset();
  const InnerBall<D> ball = inner_ball<D>(shell);
  const int n = int(sites.cols());
  const double w_max = weights.size() ? weights.maxCoeff() : 0.0;
  const Grid<D> grid(sites, options.points_per_bucket > 0 ? options.points_per_bucket : D == 2 ? 2.0 : 4.0);
  SlotData slots{slot_weight_, slot_hidden_};
  const double w_min = weights.size() ? weights.minCoeff() : 0.0;
  slots.filter_by_weight = w_max - w_min > kWeightFilterSpread * grid.bucket_size() * grid.bucket_size();
  // The units of parallel work, fixed by the input (see kBlock): 3D, kBlock
  // consecutive slots; 2D, tiles of whole buckets: bands of rows of them,
  // split along axis 0 where there are too few bands.
  struct Block {
    int begin, end;      // the slots of the block (2D: of its rows)
    int x0, x1, y0, y1;  // 2D: its buckets
  };
  std::vector<Block> work;
  if constexpr (D == 2) {
    const int nx = grid.resolution()[0], ny = grid.resolution()[1];
    const int rows = std::clamp(ny / kBlocks, 2, kBandRows);
    const int bands = (ny + rows - 1) / rows;
    const int tiles = std::clamp(n / kCellsPerTile, kBlocks, kTiles);
    const int splits = std::clamp((tiles + bands - 1) / bands, 1, std::max(1, nx / kMinTileColumns));
    for (int y = 0; y < ny; y += rows)
      for (int k = 0; k < splits; ++k) {
        const int y1 = std::min(ny, y + rows);
        work.push_back({grid.bucket_begin((long long)y * nx), grid.bucket_begin((long long)y1 * nx),
                         int((long long)nx * k / splits), int((long long)nx * (k + 1) / splits), y, y1});
      }
  } else {
    for (int at = 0; at < n; at += kBlock) work.push_back({at, std::min(n, at + kBlock), 0, 0, 0, 0});
  }
  const int blocks = int(work.size());
  int largest_block = 0;
  for (const Block& b : work) largest_block = std::max(largest_block, b.end - b.begin);
  // No more threads than blocks; by default few enough that each has work
  // worth waking it for (thread_count.h).
  const int threads = thread_count<D>(options.threads, n, blocks);
  fill_slots<D>(weights, grid, n, slots, threads);
  if constexpr (kUseHints<D>) {
    slot_of_.resize(n);
#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(threads) if (n >= kParallelSlots)
#endif
    for (int k = 0; k < n; ++k) slot_of_[grid.point_index(k)] = k;
  }
  const int hinted_cells = int(hint_start_.size()) - 1;
  LazyTree<D> lazy_tree(grid, slots);

  info_.resize(n);
  order_ = grid.bucket_order();
  const std::vector<int>& order = order_;  // slot -> site
  // The cells' tags are slots while they are built; the output gives sites.
  const int* const site_of = order.data();
  // Each lane sized up front for its share (with a margin for an uneven
  // schedule): pages reserved but never written cost nothing.
  if (int(lane_.size()) < threads) lane_.resize(threads);
  const std::size_t share = std::size_t(n) / threads + largest_block;
  for (Lane& lane : lane_) {
    lane.vertex.clear();
    lane.facet.clear();
    lane.loop.clear();
    lane.part.clear();
  }
  for (int t = 0; t < threads; ++t) {
    Lane& lane = lane_[t];
    lane.vertex.reserve(share * kVerticesPerCell<D>);
    lane.facet.reserve(share * kFacetsPerCell<D>);
    if constexpr (D == 3) lane.loop.reserve(share * 3 * kVerticesPerCell<D>);
  }

#ifdef _OPENMP
#pragma omp parallel num_threads(threads) if (threads > 1)
#endif
  {
    Scratch<D> s;
#ifdef _OPENMP
    const int t = omp_get_thread_num();
#else
    const int t = 0;
#endif
    Lane& block = lane_[t];
    std::vector<int> sequence;  // the block's slots in build order
    NeighbourHints neighbours;  // 2D only
    int neighbour_hint[NeighbourHints::kAtMost];
#ifdef _OPENMP
#pragma omp for schedule(dynamic, 1)
#endif
    for (int b = 0; b < blocks; ++b) {
      const int begin = work[b].begin, end = work[b].end;
      // Whether some cell of the block has no hints from the previous diagram
      // (all of them have when an optimizer moves its sites): only then are
      // the neighbours' worth recording, in an order that lets them.
      // Otherwise row by row, which reads memory in order.
      bool learn = false;
      if constexpr (D == 2) {
        const Block& tile = work[b];
        tile_sequence(grid, tile.y0, tile.y1, tile.x0, tile.x1, false, sequence);
        for (std::size_t q = 0; q < sequence.size() && !learn; ++q) {
          const int i = order[sequence[q]];
          learn = i >= hinted_cells || hint_start_[i + 1] == hint_start_[i];
        }
        if (learn) {
          tile_sequence(grid, tile.y0, tile.y1, tile.x0, tile.x1, true, sequence);
          neighbours.start(begin, end, &sequence);
        }
      } else {
        sequence.resize(end - begin);
        for (int at = begin; at < end; ++at) sequence[at - begin] = at;
      }
      // Trials of no use in a row: cells far from their sites come in
      // regions, and their trial boxes are a pass for nothing (every cell of
      // a stretched optimal diagram's generators). Counted per block, so a
      // cell's path is a function of the input, whatever the threads.
      int useless_trials = 0;
      for (std::size_t q = 0; q < sequence.size(); ++q) {
        const int at = sequence[q];
        const int i = order[at];
        // The next cell's record, fetched while this one is built: for sites
        // in no spatial order each record is a cache miss (docs/kernel.md
        // "Fifth round").
        if (q + 1 < sequence.size()) prefetch_for_write(&info_[order[sequence[q + 1]]]);
        Hints hints;
        if (kUseHints<D> && i < hinted_cells && hint_start_[i + 1] > hint_start_[i]) {
          hints.site = hint_.data() + hint_start_[i];
          hints.count = hint_start_[i + 1] - hint_start_[i];
          hints.slot_of = slot_of_.data();
          hints.radius2 = info_[i].radius2;
        } else if constexpr (D == 2) {
          if (learn) {
            hints.count = neighbours.ordered(at, grid, neighbour_hint, hints.radius2, hints.vouched);
            hints.site = neighbour_hint;
          }
        }
        const bool try_trial = useless_trials < kUselessTrials || q % kTrialRetry == 0;
        const bool useless = build_cell<D>(at, grid, slots, w_max, shell, ball, hints, try_trial, lazy_tree, s);
        if (try_trial) useless_trials = useless ? useless_trials + 1 : 0;
        if constexpr (D == 2)
          if (learn) neighbours.learn(at, s.cell.edge_tags(), s.cell.size());
        Info& info = info_[i];
        info.lane = t;
        info.first_vertex = int(block.vertex.size());
        info.first_facet = int(block.facet.size());
        info.first_loop = int(block.loop.size());
        info.first_part = int(block.part.size());
        info.vertex_count = info.facet_count = info.part_count = 0;
        info.measure = 0;
        const Vec<D> x = grid.point(at);  // site i, read in slot order
        info.centroid = x;
        info.degenerate = false;
        info.radius2 = s.cell.empty() ? 0.0f : float(s.cell.max_squared_radius());
        if constexpr (D == 3) info.degenerate = s.cell.degenerate_clips() > 0;
        if (s.cell.empty()) continue;
        CellPart<D> part;
        Box<D> box = domain.bounding_box();
        if (!convex) {
          box = cell_box<D>(s.cell);
          box.lo += x;
          box.hi += x;
        }
        // A cell split into parts keeps the vertex order append_convex gives a whole one.
        if constexpr (D == 2)
          if (!convex) s.cell.start_at_lowest_neighbor(site_of);
        if (convex || !may_cross_boundary<D>(s.cell, x, box, domain, s)) {
          if (!convex) {
            // Wholly inside or wholly outside: test an interior point.
            const int nv = s.cell.vertex_count();
            Vec<D> mean = Vec<D>::Zero();
            for (int k = 0; k < nv; ++k) mean += s.cell.vertex(k);
            if (!domain.contains(mean / nv + x)) continue;
          }
          if (!append_convex<D>(s.cell, x, block, s, part, site_of)) info.degenerate = true;
          info.vertex_count = part.vertex_count;
          info.facet_count = part.facet_count;
          info.part_count = 1;
          info.measure = part.measure;
          info.centroid = part.centroid;
          continue;
        }
        // Straddles the boundary: one part per overlapping piece, in piece order.
        domain.index().pieces.overlapping(box, s.found);
        Vec<D> moment = Vec<D>::Zero();
        const double tolerance = 1e-12 * std::sqrt(s.cell.max_squared_radius());
        for (int k : s.found) {
          if (outside_piece<D>(s.cell, x, domain.pieces()[k], tolerance)) continue;
          s.part = s.cell;
          clip_by_piece<D>(x, domain.pieces()[k], true, s.part);
          if (s.part.empty()) continue;
          if (!append_convex<D>(s.part, x, block, s, part, site_of)) info.degenerate = true;
          part.first_vertex -= info.first_vertex;
          part.first_facet -= info.first_facet;
          part.first_loop -= info.first_loop;
          block.part.push_back(part);
          info.vertex_count += part.vertex_count;
          info.facet_count += part.facet_count;
          info.measure += part.measure;
          moment += part.measure * part.centroid;
          ++info.part_count;
        }
        if (info.part_count == 1) block.part.pop_back();  // the part is the whole cell
        if (info.part_count > 1) info.centroid = info.measure > 0 ? Vec<D>(moment / info.measure) : part.centroid;
        else if (info.part_count == 1) info.centroid = part.centroid;
      }
    }
  }
  if (convex) return;
  // A restricted cell is clipped by its neighbours before the domain's pieces,
  // so a bisector that coincides with the domain boundary keeps the tag of a
  // neighbour whose own cell is empty (it lies outside). That facet is boundary
  // (the convex path, which starts from the domain, tags it so).
#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
#endif
  for (int t = 0; t < int(lane_.size()); ++t)
    for (Facet& facet : lane_[t].facet)
      if (facet.neighbor >= 0 && info_[facet.neighbor].vertex_count == 0) facet.neighbor = kDomainBoundary;
}

// The neighbours of every cell of the diagram as it stands, before compute()
// reuses its storage.
template <int D>
void PowerDiagram<D>::take_hints() {
  const int m = size();
  hint_start_.resize(m + 1);
  hint_.clear();
  hint_start_[0] = 0;
  for (int i = 0; i < m; ++i) {
    const Info& info = info_[i];
    const Facet* facet = info.facet_count ? lane_[info.lane].facet.data() + info.first_facet : nullptr;
    for (int k = 0; k < info.facet_count; ++k)
      if (facet[k].neighbor >= 0) hint_.push_back(facet[k].neighbor);
    hint_start_[i + 1] = int(hint_.size());
  }
}

template <int D>
int PowerDiagram<D>::n_empty() const {
  int count = 0;
  for (const Info& info : info_) count += info.vertex_count == 0;
  return count;
}

template <int D>
int PowerDiagram<D>::n_degenerate() const {
  int count = 0;
  for (const Info& info : info_) count += info.degenerate;
  return count;
}

template <int D>
double PowerDiagram<D>::total_measure() const {
  double sum = 0;
  for (const Info& info : info_) sum += info.measure;
  return sum;
}

template class PowerDiagram<2>;
template class PowerDiagram<3>;

}  // namespace opd
