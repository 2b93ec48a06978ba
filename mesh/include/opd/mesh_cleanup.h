// Short-edge clean-up of a 2D polytopal mesh for virtual-element codes, whose
// stability estimates degrade with edges much shorter than their cell.
//
// collapse_short_edges merges the two nodes of every edge shorter than
// `fraction` times the diameter of a cell it bounds, shortest edges first,
// as long as the mesh stays conforming (nodes are shared, so a merge changes
// every cell that has either node) and every changed cell is star-shaped
// with respect to a ball around its centroid (every triangle of the centroid
// and one of its edges has an area above 1e-6 of the cell's): a changed cell
// that was not (a merged cell round a reflex corner) refuses the collapse. Boundary nodes
// stay on the boundary: an edge with one boundary node collapses onto it; a
// boundary node where the boundary turns or its tag changes never moves; a
// chord (an interior edge between two boundary nodes) is kept. Collapses that
// would break a rule are skipped and counted. The cleaned cells are not a
// power diagram any more; partition_energy gives their OPD energy.
//
// 2D only. Thread safety: pure functions of their arguments.
#pragma once

#include <vector>

#include "opd/polytopal_mesh.h"
#include "opd/scalar_field.h"

namespace opd {

struct CleanupReport {
  double fraction = 0;
  int short_edges_before = 0, short_edges_after = 0;  // edges below fraction x diameter of a cell they bound
  int collapsed = 0, skipped = 0;                      // collapses done, and refused (a rule above)
  double min_edge_ratio_before = 0, min_edge_ratio_after = 0;  // min over cells of shortest edge / diameter
};

// Throws std::invalid_argument unless 0 < fraction < 1.
PolytopalMesh2 collapse_short_edges(const PolytopalMesh2& mesh, double fraction, CleanupReport* report = nullptr);

// The OPD energy of a partition: sum over cells of min over linear P of the
// integral of rho (f - P)^2 (rho = 1 if null), each cell fanned into
// triangles from its centroid (exact for star-shaped cells) and integrated
// with triangle_rule(degree). Per-cell values in `cell_energy` if given.
double partition_energy(const PolytopalMesh2& mesh, const ScalarField& f, const ScalarField* rho, int degree,
                        std::vector<double>* cell_energy = nullptr);

}  // namespace opd
