// The power diagram of weighted sites restricted to a domain.
//
// Power cell of site i: { x in domain : |x - x_i|^2 - w_i <= |x - x_j|^2 - w_j
// for all j }. Each cell is built on its own (Lévy's approach): start from the
// domain's bounding box, clip by the power bisectors of the sites found ring by
// ring in a uniform grid, and stop once a security radius proves no further
// site can cut; then clip by the domain's half-spaces. Cells are computed in
// parallel, and the result does not depend on the thread count, bit for bit.
//
// Non-convex domains (many convex pieces): the power cell is built in the
// domain's bounding box, then restricted. If it meets no boundary face of the
// domain (boundary index), it lies inside (kept whole) or outside (empty).
// Otherwise it is clipped by every piece whose box overlaps it (piece index):
// the restricted cell is the union of these convex parts, possibly
// disconnected. Facets between two parts of one cell are tagged kInteriorFace.
//
// Accuracy: a vertex within rounding of a clipping line or plane is taken to
// lie on it. In 2D "within rounding" is 1e-14 of the cell's extent along the
// line's normal, so cells keep their areas to rounding however thin they are.
// In 3D it is 1e-14 of the cell's radius R (the vertices, intersections of
// three planes, are rounded at that scale in every direction): a cell's volume
// may be off by up to 1e-14 R times its facets' area, which on a cell 1e5
// times longer than thick is a few 1e-9 of its volume when a vertex lies
// within that of a plane (else to rounding, ~1e-16 of the aspect ratio).
//
// Sites with exactly equal positions: the heavier one keeps the cell; at equal
// weight the lower index does, the others are empty. An empty cell (hidden by
// its neighbours' weights, a duplicate, or a site whose cell misses the
// domain) is a valid result of measure 0.
//
// Units: coordinates as given; weights in length squared. Thread safety: a
// PowerDiagram is not safe to compute() from two threads at once; const
// member functions may be called concurrently. Errors: compute() throws
// std::invalid_argument for bad input and leaves the previous cells intact.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "opd/domain.h"
#include "opd/large_page_allocator.h"
#include "opd/geometry.h"
#include "opd/weighted_sites.h"

namespace opd {

struct DiagramOptions {
  int threads = 0;                 // 0: OpenMP's default, at most one per kCellsPerThread sites (thread_count.h)
  // Resolution of the neighbour grid: about this many sites per bucket where
  // they are spread evenly; 0: the dimension's default (2 in 2D, 4 in 3D, the
  // fastest on uniform sites: docs/kernel.md). The cells are the same for any
  // value up to rounding (the clips come in another order).
  double points_per_bucket = 0;
  void check() const;              // throws std::invalid_argument
};

// A facet of a cell: an edge (2D) or a polygon (3D) shared with `neighbor`, on
// the domain boundary (neighbor == kDomainBoundary), or between two convex
// pieces of the domain (neighbor == kInteriorFace: not a boundary, no neighbour).
struct Facet {
  int neighbor;
  // Where the facet's vertices are, relative to its part (CellView::part):
  // 2D: the edge runs from vertex `first` to vertex first + 1 (mod the part's
  //     vertex count), so `first` is the edge's own index k;
  // 3D: its vertices are vertex[loop[first + 0 .. first + size)].
  int first;
  int size;       // number of vertices (2 in 2D)
  double measure; // length / area
};

// One convex part of a restricted cell: ranges in the cell's arrays.
template <int D>
struct CellPart {
  int first_vertex, vertex_count, first_facet, facet_count, first_loop;
  double measure;
  Vec<D> centroid;
};

// A cell is the union of `part_count` convex parts (1 on a convex domain, 0 if
// empty). Its vertex and facet arrays are the parts' arrays one after the
// other; `measure` and `centroid` are over all parts. Geometry (edge k's end
// vertex, Facet::first, loop indices) is relative to a part: use part(p) to
// walk a convex polygon / polyhedron. On a one-part cell part(0) is the cell.
// Lifetime: a CellView points into its PowerDiagram's storage; it is valid
// until the next compute() on that diagram or its destruction.
template <int D>
struct CellView {
  bool empty;
  // 3D only: some clip of this cell stayed topologically ambiguous even with a
  // tolerance band (PowerCell3::degenerate_clips), or its facet loops did not
  // close (PowerCell3::facets), so the cell may be wrong. The degenerate-geometry
  // suite has never seen one; callers may treat it as an error (Domain::convex does).
  bool degenerate;
  double measure;       // area / volume
  Vec<D> centroid;      // meaningless if empty
  int vertex_count;
  const Vec<D>* vertex;
  int facet_count;
  const Facet* facet;   // 2D: facet k is edge k (vertex k to vertex k+1 mod count), counter-clockwise
  const int* loop;      // 3D: facet f's vertex indices are loop[facet[f].first + 0..size), counter-clockwise seen from outside
  int part_count;
  const CellPart<D>* parts;  // nullptr when part_count <= 1

  // Part p (0 <= p < part_count) as a convex cell of its own.
  CellView part(int p) const {
    if (part_count <= 1) return *this;
    const CellPart<D>& q = parts[p];
    CellView v = *this;
    v.measure = q.measure;
    v.centroid = q.centroid;
    v.vertex_count = q.vertex_count;
    v.vertex = vertex + q.first_vertex;
    v.facet_count = q.facet_count;
    v.facet = facet + q.first_facet;
    v.loop = loop + q.first_loop;
    v.part_count = 1;
    v.parts = nullptr;
    return v;
  }
};

template <int D>
class PowerDiagram {
 public:
  // Validates the input (finite, sizes, at least one site; empty `weights` means
  // all zero) and computes every cell. Throws std::invalid_argument naming the
  // problem. Reusing one PowerDiagram reuses its storage, and in 2D starts
  // each cell from its neighbours of the previous call (when the sites moved
  // a little, the cell is often its neighbours' bisectors taken in order,
  // and the rest of the search needs no sorted ring scans): the cells are the
  // same, their coordinates equal to a fresh diagram's up to rounding (on
  // 5e4 uniform sites: vertices within 1.3e-13 of the site spacing, areas
  // within 2e-14 of its square).
  void compute(const WeightedSites<D>& sites, const Domain<D>& domain, const DiagramOptions& options = {}) {
    compute(sites.positions, sites.weights, domain, options);
  }
  // The same with positions and weights apart (what an optimizer that keeps
  // them in its own arrays calls, without copying them into WeightedSites).
  void compute(const Points<D>& positions, const Eigen::VectorXd& weights, const Domain<D>& domain,
               const DiagramOptions& options = {});

  int size() const { return int(info_.size()); }
  CellView<D> cell(int i) const;
  bool empty(int i) const { return info_[i].vertex_count == 0; }  // cell(i).empty, cheaply
  int facet_count(int i) const { return info_[i].facet_count; }   // cell(i).facet_count
  // A hint, no effect on any result: cell(i) will be read soon (its record is
  // fetched into the cache meanwhile). For loops over cells in an order that
  // is not the sites' (build_order() of sites in no spatial order).
  void prefetch(int i) const;
  int n_empty() const;       // cells with CellView::empty set
  int n_degenerate() const;  // cells with CellView::degenerate set
  // The cells in the grid's bucket order (spatially coherent: neighbouring
  // cells are close in it). Iterating cells in this order is cache-friendly.
  const std::vector<int>& build_order() const { return order_; }
  double total_measure() const;  // summed in index order

 private:
  // Cells are built in blocks, the unit of parallel work (fixed by the input,
  // not by threads), of nearby cells (neighbouring cells read the same
  // memory): in 3D kBlock consecutive cells of the grid's bucket order (a few
  // hundred 3D sites still use every core); in 2D bands of rows of buckets,
  // in an order where most cells come after some of their neighbours, which
  // name the others (power_diagram.cpp). Each thread appends the cells it
  // builds to its own lane; where a cell is stored depends on the threads,
  // what it is does not.
  static constexpr int kBlock = 32;
  struct Info {
    double measure;
    Vec<D> centroid;
    int lane, first_vertex, vertex_count, first_facet, facet_count, first_loop;
    int first_part, part_count;  // part records only for cells of >= 2 parts
    float radius2;  // max |v - x_i|^2 over the convex cell's vertices (0 if empty): a hint for the next compute()
    bool degenerate;
  };
  struct alignas(64) Lane {  // a cache line of its own: each thread writes its lane's ends
    LargeVector<Vec<D>> vertex;
    LargeVector<Facet> facet;
    LargeVector<int> loop;
    std::vector<CellPart<D>> part;
  };
  void take_hints();

  UninitializedLargeVector<Info> info_;  // compute() writes every cell's
  std::vector<int> order_;
  // 2D: each cell's neighbours in the previous compute() (hint_start_[i] ..
  // hint_start_[i + 1] in hint_), clipped first: an optimizer moves sites a
  // little per step, so they make the cell (nearly) final at once.
  std::vector<int> hint_start_, hint_;
  std::vector<int> slot_of_;                // each site's slot in the grid
  std::vector<Lane> lane_;
  LargeVector<double> slot_weight_;         // weights in the grid's slot order
  LargeVector<std::uint8_t> slot_hidden_;   // sites hidden by an exact duplicate, slot order
};

// Inline: the energy asks for a neighbour's view once per facet.
template <int D>
inline CellView<D> PowerDiagram<D>::cell(int i) const {
  const Info& info = info_[i];
  const Lane& block = lane_[info.lane];
  CellView<D> view;
  view.empty = info.vertex_count == 0;
  view.degenerate = info.degenerate;
  view.measure = info.measure;
  view.centroid = info.centroid;
  view.vertex_count = info.vertex_count;
  view.vertex = block.vertex.data() + info.first_vertex;
  view.facet_count = info.facet_count;
  view.facet = block.facet.data() + info.first_facet;
  view.loop = block.loop.data() + info.first_loop;
  view.part_count = info.part_count;
  view.parts = info.part_count > 1 ? block.part.data() + info.first_part : nullptr;
  return view;
}

template <int D>
inline void PowerDiagram<D>::prefetch(int i) const {
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(&info_[i], 0);
#else
  (void)i;
#endif
}

using PowerDiagram2 = PowerDiagram<2>;
using PowerDiagram3 = PowerDiagram<3>;

}  // namespace opd
